# finesse::dch — intersection analysis, coloring, uv operations, m-CCH, BLI-Resolver, baselines.
add_library(finesse_dch
  coloring.cpp
  convexify.cpp
  esef.cpp
  gia.cpp
  icm.cpp
  intersection_analysis.cpp
  intersection_paths.cpp
  loop_bending.cpp
  m_cch_policy.cpp
  seam_pull.cpp
  settings.cpp
  uir.cpp
  untangler.cpp
  uv_operations.cpp)
add_library(finesse::dch ALIAS finesse_dch)
set_target_properties(finesse_dch PROPERTIES EXPORT_NAME dch OUTPUT_NAME finesse_dch)
target_sources(finesse_dch PUBLIC FILE_SET HEADERS BASE_DIRS ${PROJECT_SOURCE_DIR} FILES
  coloring.hpp
  convexify.hpp
  esef.hpp
  gia.hpp
  icm.hpp
  intersection_analysis.hpp
  intersection_paths.hpp
  loop_bending.hpp
  m_cch_policy.hpp
  seam_pull.hpp
  settings.hpp
  uir.hpp
  untangler.hpp
  uv_operations.hpp)
target_link_libraries(finesse_dch PUBLIC finesse::solver PRIVATE TBB::tbb finesse::warnings)
