find_package(doctest REQUIRED)
include(${doctest_DIR}/doctest.cmake)

# Real data the team did not write; tests that read it are in the doctest
# suite "external" (CTest label `external`) and skip with a message without it.
set(FINESSE_SHARED_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "finesse's external test data")

add_executable(finesse_tests
  main.cpp
  external_data.cpp
  dch/coloring.cpp
  dch/loop_bending.cpp
  dch/esef.cpp
  dch/gia.cpp
  dch/icm.cpp
  dch/uir.cpp
  dch/intersection_paths.cpp
  dch/settings.cpp
  dch/convexify.cpp
  dch/seam_pull.cpp
  dch/uv_operations.cpp
  engine/scene.cpp
  engine/esef_seams.cpp
  engine/simulation.cpp
  engine/tangle_maker.cpp
  engine/stress.cpp
  engine/tangle_family.cpp
  geometry/atomic_file.cpp
  geometry/body_intersections.cpp
  geometry/broad_phase.cpp
  geometry/ccd.cpp
  geometry/distance.cpp
  geometry/generate.cpp
  geometry/obj_io.cpp
  geometry/perturbation.cpp
  geometry/point_in_surface.cpp
  geometry/predicates.cpp
  geometry/radix_sort.cpp
  geometry/topology.cpp
  geometry/transform.cpp
  geometry/triangle_intersection.cpp
  geometry/validate.cpp
  solver/bending.cpp
  solver/cholmod_solver.cpp
  solver/collision_candidates.cpp
  solver/collision_filters.cpp
  solver/inelastic_projection.cpp
  solver/obstacle_contacts.cpp
  solver/collision_handler.cpp
  solver/constraint_filter.cpp
  solver/energy_guard.cpp
  solver/implicit_solver.cpp
  solver/linear_solver.cpp
  solver/split_cholesky.cpp
  solver/material.cpp
  solver/membrane.cpp
  tools/ccd_queries.cpp
  tools/cli.cpp
  tools/compare.cpp
  tools/plot.cpp)
target_include_directories(finesse_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(finesse_tests PRIVATE
  FINESSE_SHARED_DATA_DIR="${FINESSE_SHARED_DATA_DIR}"
  FINESSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  FINESSE_CLI="$<TARGET_FILE:finesse_cli>"
  FINESSE_BENCH="$<TARGET_FILE:finesse_bench>")
target_link_libraries(finesse_tests PRIVATE finesse_tool_support GMP::gmpxx doctest::doctest finesse::warnings)
add_dependencies(finesse_tests finesse_cli finesse_bench)
doctest_discover_tests(finesse_tests ADD_LABELS 1)

# Install the project into the build tree, then build and run a tiny outside
# project against it with find_package(finesse).
add_test(NAME install_and_consume
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${PROJECT_BINARY_DIR}
    -DCONSUMER_DIR=${CMAKE_CURRENT_SOURCE_DIR}/install/consumer
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_test
    -DBUILD_TYPE=$<CONFIG>
    -P ${CMAKE_CURRENT_SOURCE_DIR}/install/install_and_consume.cmake)
set_tests_properties(install_and_consume PROPERTIES LABELS install TIMEOUT 600)

# The benchmark still runs (small sizes; its numbers are not checked).
add_test(NAME bench_smoke COMMAND finesse_bench --quick)
set_tests_properties(bench_smoke PROPERTIES LABELS bench TIMEOUT 300)
# The stall report (not part of --quick): a few steps of demo seed 44 and family seed 5.
add_test(NAME bench_explain_stall_smoke COMMAND finesse_bench --explain-stall --seed-list 44 --family-seed-list 5 --steps 3)
set_tests_properties(bench_explain_stall_smoke PROPERTIES LABELS bench TIMEOUT 300)

# The collision benchmark with the external data: its CCD table reads every
# sample query and its second scene the body mesh. Given those paths the
# benchmark fails when a file is missing or empty; without the data folder
# (at configure time) the test is not registered.
if(IS_DIRECTORY "${FINESSE_SHARED_DATA_DIR}")
  add_test(NAME bench_collision_external
    COMMAND finesse_bench --collision --quick
      --ccd-queries ${FINESSE_SHARED_DATA_DIR}/ccd-sample-queries
      --body ${FINESSE_SHARED_DATA_DIR}/bodies/garmentcode-mean_all.obj)
  set_tests_properties(bench_collision_external PROPERTIES LABELS "bench;external" TIMEOUT 300)
else()
  message(STATUS "finesse: no data at ${FINESSE_SHARED_DATA_DIR}: bench_collision_external not registered")
endif()
