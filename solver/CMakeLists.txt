# finesse::solver — energies, integration, CHOLMOD solve, collision response.
add_library(finesse_solver
  bending.cpp
  cholmod_process.cpp
  cholmod_solver.cpp
  collision_candidates.cpp
  collision_filters.cpp
  collision_handler.cpp
  constraint_filter.cpp
  energy_guard.cpp
  implicit_solver.cpp
  inelastic_projection.cpp
  linear_solver.cpp
  material.cpp
  matrix_checks.cpp
  membrane.cpp
  obstacle_contacts.cpp
  rest_state.cpp
  split_cholesky.cpp)
add_library(finesse::solver ALIAS finesse_solver)
set_target_properties(finesse_solver PROPERTIES EXPORT_NAME solver OUTPUT_NAME finesse_solver)
target_sources(finesse_solver PUBLIC FILE_SET HEADERS BASE_DIRS ${PROJECT_SOURCE_DIR} FILES
  bending.hpp
  cholmod_solver.hpp
  collision_candidate.hpp
  collision_candidates.hpp
  collision_contact.hpp
  collision_filters.hpp
  collision_handler.hpp
  constraint_filter.hpp
  element_energy.hpp
  energy_guard.hpp
  implicit_solver.hpp
  inelastic_projection.hpp
  linear_solver.hpp
  material.hpp
  matrix_checks.hpp
  pair_policy.hpp
  membrane.hpp
  obstacle_contacts.hpp
  rest_state.hpp
  split_cholesky.hpp)
target_link_libraries(finesse_solver PUBLIC finesse::geometry PRIVATE CHOLMOD::CHOLMOD LAPACK::LAPACK ${CMAKE_DL_LIBS} TBB::tbb nlohmann_json::nlohmann_json finesse::warnings)
