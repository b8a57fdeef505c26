# Code the command-line tool and the tests share; not installed.
add_library(finesse_tool_support STATIC
  analysis_report.cpp
  ccd_queries.cpp
  check_report.cpp
  compare.cpp
  frame_writer.cpp
  mesh_report.cpp
  plot.cpp
  stress_cases.cpp)
target_include_directories(finesse_tool_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(finesse_tool_support PUBLIC finesse::finesse nlohmann_json::nlohmann_json PRIVATE GMP::gmpxx TBB::tbb finesse::warnings)

# The finesse command-line tool.
add_executable(finesse_cli
  main.cpp)
set_target_properties(finesse_cli PROPERTIES OUTPUT_NAME finesse RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_include_directories(finesse_cli PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(finesse_cli PRIVATE FINESSE_VERSION="${PROJECT_VERSION}")
target_link_libraries(finesse_cli PRIVATE finesse_tool_support CLI11::CLI11 TBB::tbb finesse::warnings)
install(TARGETS finesse_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# Benchmarks (docs/benchmarks.md); not installed.
add_executable(finesse_bench bench.cpp bench_clean_step.cpp bench_family.cpp bench_stall.cpp bench_stress.cpp)
set_target_properties(finesse_bench PROPERTIES OUTPUT_NAME finesse-bench RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_include_directories(finesse_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(finesse_bench PRIVATE finesse::finesse finesse_tool_support CLI11::CLI11 TBB::tbb CHOLMOD::CHOLMOD
  finesse::warnings)
