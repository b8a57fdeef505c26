cmake_minimum_required(VERSION 3.25)
project(finesse VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Multi-core cloth simulation with continuous collision handling and convergence-guaranteed untangling")

# Tests are built only when finesse is the top-level project.
if(PROJECT_IS_TOP_LEVEL)
  option(FINESSE_BUILD_TESTS "Build the finesse test suite" ON)
else()
  option(FINESSE_BUILD_TESTS "Build the finesse test suite" OFF)
endif()
option(FINESSE_BUILD_TOOLS "Build the finesse command-line tool" ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

list(APPEND CMAKE_MODULE_PATH "${PROJECT_SOURCE_DIR}/cmake")
include(GNUInstallDirs)
include(FinesseWarnings)

# Every dependency comes from Debian 12 (see tools/setup-debian.sh).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
find_package(CHOLMOD REQUIRED)
find_package(LAPACK REQUIRED)  # the BLAS and LAPACK under CHOLMOD; SplitCholesky calls them for its dense separator
find_package(nlohmann_json 3 REQUIRED)
find_package(GMP REQUIRED)  # exact predicates (geometry) and exact parsing of the CCD queries (tools)
if(FINESSE_BUILD_TOOLS)
  find_package(CLI11 REQUIRED)
endif()

# Layers, each one target; a layer links only the layers to its left:
#   geometry -> solver -> dch -> engine -> tools
add_subdirectory(geometry)
add_subdirectory(solver)
add_subdirectory(dch)
add_subdirectory(engine)

add_library(finesse INTERFACE)
add_library(finesse::finesse ALIAS finesse)
target_link_libraries(finesse INTERFACE finesse::engine)

if(FINESSE_BUILD_TOOLS)
  add_subdirectory(tools)
endif()

if(FINESSE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# ---- install and package config -------------------------------------------
include(CMakePackageConfigHelpers)
install(TARGETS finesse_warnings finesse_geometry finesse_solver finesse_dch finesse_engine finesse
        EXPORT finesseTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
        FILE_SET HEADERS DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/finesse)
install(EXPORT finesseTargets NAMESPACE finesse::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/finesse)
configure_package_config_file(cmake/finesseConfig.cmake.in
        ${PROJECT_BINARY_DIR}/finesseConfig.cmake
        INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/finesse)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/finesseConfigVersion.cmake
        COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/finesseConfig.cmake
              ${PROJECT_BINARY_DIR}/finesseConfigVersion.cmake
              cmake/FindCHOLMOD.cmake
              cmake/FindGMP.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/finesse)
