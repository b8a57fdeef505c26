# finesse::engine — scenes, the per-step flow graph, stats.
add_library(finesse_engine
  scene.cpp
  simulation.cpp
  stats.cpp
  tangle_family.cpp)
add_library(finesse::engine ALIAS finesse_engine)
set_target_properties(finesse_engine PROPERTIES EXPORT_NAME engine OUTPUT_NAME finesse_engine)
target_sources(finesse_engine PUBLIC FILE_SET HEADERS BASE_DIRS ${PROJECT_SOURCE_DIR} FILES
  scene.hpp
  simulation.hpp
  stats.hpp
  tangle_family.hpp)
target_link_libraries(finesse_engine PUBLIC finesse::dch PRIVATE TBB::tbb nlohmann_json::nlohmann_json finesse::warnings)
