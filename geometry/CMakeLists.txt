# finesse::geometry — meshes, topology, IO, generators, exact predicates and triangle intersection, CCD, broad phase.
add_library(finesse_geometry
  atomic_file.cpp
  body_intersections.cpp
  broad_phase.cpp
  ccd.cpp
  distance.cpp
  generate.cpp
  mesh.cpp
  obj_io.cpp
  perturbation.cpp
  point_in_surface.cpp
  predicates.cpp
  topology.cpp
  transform.cpp
  triangle_intersection.cpp
  validate.cpp)
add_library(finesse::geometry ALIAS finesse_geometry)
set_target_properties(finesse_geometry PROPERTIES EXPORT_NAME geometry OUTPUT_NAME finesse_geometry)
target_sources(finesse_geometry PUBLIC FILE_SET HEADERS BASE_DIRS ${PROJECT_SOURCE_DIR} FILES
  atomic_file.hpp
  body_intersections.hpp
  broad_phase.hpp
  ccd.hpp
  disjoint_sets.hpp
  distance.hpp
  error.hpp
  generate.hpp
  mesh.hpp
  obj_io.hpp
  perturbation.hpp
  point_in_surface.hpp
  predicates.hpp
  radix_sort.hpp
  random.hpp
  topology.hpp
  transform.hpp
  triangle_intersection.hpp
  types.hpp
  validate.hpp)
target_compile_features(finesse_geometry PUBLIC cxx_std_20)
target_link_libraries(finesse_geometry PUBLIC Eigen3::Eigen PRIVATE TBB::tbb GMP::gmpxx finesse::warnings)
# The orientation filter's and the CCD's error bounds assume each product and
# sum is rounded separately; a contracted fused multiply-add would change the
# analysis.
set_source_files_properties(predicates.cpp perturbation.cpp ccd.cpp PROPERTIES COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU,Clang>:-ffp-contract=off>")
