# mrnav: multi-robot aware navigation (LH / MH / SH decision making) with an embedded simulator.
cmake_minimum_required(VERSION 3.16)
project(mrnav VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Tests, benchmarks and examples default on only when mrnav is the top-level project.
set(MRNAV_IS_TOP_LEVEL OFF)
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(MRNAV_IS_TOP_LEVEL ON)
endif()
option(MRNAV_BUILD_TESTS "Build the unit tests" ${MRNAV_IS_TOP_LEVEL})
option(MRNAV_BUILD_BENCHMARKS "Build the Google Benchmark programs" ${MRNAV_IS_TOP_LEVEL})
option(MRNAV_BUILD_EXAMPLES "Build the mrnav program and examples" ${MRNAV_IS_TOP_LEVEL})
option(MRNAV_WERROR "Treat warnings in mrnav's own code as errors" OFF)
option(MRNAV_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

if(MRNAV_IS_TOP_LEVEL)
  set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endif()

# Unity builds by default: the sources of a target are compiled a batch at a time, so the
# templates they share (Eigen, the planners, GoogleTest) are instantiated once per batch instead
# of once per file. -DCMAKE_UNITY_BUILD=OFF compiles file by file.
if(NOT DEFINED CMAKE_UNITY_BUILD)
  set(CMAKE_UNITY_BUILD ON)
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# ---- dependencies (all from Debian packages) -------------------------------------------------
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(octomap REQUIRED)          # targets 'octomap', 'octomath' (no namespace)
find_package(ccd REQUIRED)              # config says 2.0 for the 2.1 package: ask for no version
find_package(fcl 0.7 REQUIRED)          # target 'fcl'
find_package(NLopt REQUIRED)            # NLopt::nlopt; nlopt.hpp is header-only
find_package(yaml-cpp REQUIRED)         # target 'yaml-cpp'
find_package(nlohmann_json 3 REQUIRED)  # run summaries (summary.json)
find_package(CLI11 REQUIRED)            # command line of the mrnav program
find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)          # the simulator's worker pool
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET ode)   # ODE ships no CMake config
pkg_get_variable(ODE_PRECISION ode precision)
if(NOT ODE_PRECISION STREQUAL "dDOUBLE")
  message(FATAL_ERROR "mrnav needs ODE built in double precision (found '${ODE_PRECISION}')")
endif()

# ---- flags for our own targets only ----------------------------------------------------------
add_library(mrnav_build_flags INTERFACE)
target_compile_options(mrnav_build_flags INTERFACE -Wall -Wextra -ffp-contract=off
  $<$<BOOL:${MRNAV_WERROR}>:-Werror>)
if(MRNAV_SANITIZE)
  # -O1: the sanitizers' own advice (usable stack traces, a few times slower than Release rather
  # than the ~100x of -O0 with Eigen). It comes after the build type's flags, so it wins.
  target_compile_options(mrnav_build_flags INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
    -fno-sanitize-recover=undefined -O1)
  target_link_options(mrnav_build_flags INTERFACE -fsanitize=address,undefined)
endif()

# ---- mrnav::mrnav: the templated core (LH, MH, SH, control, model) ---------------------------
file(GLOB MRNAV_CORE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/*.cpp)
add_library(mrnav_core ${MRNAV_CORE_SOURCES})
add_library(mrnav::mrnav ALIAS mrnav_core)
set_target_properties(mrnav_core PROPERTIES EXPORT_NAME mrnav OUTPUT_NAME mrnav
  POSITION_INDEPENDENT_CODE ON)
target_compile_features(mrnav_core PUBLIC cxx_std_17)
target_include_directories(mrnav_core PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(mrnav_core PUBLIC Eigen3::Eigen octomap octomath NLopt::nlopt
  PRIVATE $<BUILD_INTERFACE:mrnav_build_flags>)

# ---- mrnav::sim: the embedded simulator -------------------------------------------------------
file(GLOB MRNAV_SIM_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/sim/src/*.cpp)
add_library(mrnav_sim ${MRNAV_SIM_SOURCES})
add_library(mrnav::sim ALIAS mrnav_sim)
set_target_properties(mrnav_sim PROPERTIES EXPORT_NAME sim OUTPUT_NAME mrnav_sim
  POSITION_INDEPENDENT_CODE ON)
target_include_directories(mrnav_sim PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/sim/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(mrnav_sim PUBLIC mrnav_core yaml-cpp Threads::Threads
  PRIVATE fcl ccd PkgConfig::ODE nlohmann_json::nlohmann_json $<BUILD_INTERFACE:mrnav_build_flags>)

# ---- install and package config ---------------------------------------------------------------
install(DIRECTORY include/mrnav sim/include/mrnav DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS mrnav_core mrnav_sim EXPORT mrnavTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(EXPORT mrnavTargets NAMESPACE mrnav:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/mrnav)
configure_package_config_file(cmake/mrnavConfig.cmake.in ${PROJECT_BINARY_DIR}/mrnavConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/mrnav)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/mrnavConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/mrnavConfig.cmake ${PROJECT_BINARY_DIR}/mrnavConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/mrnav)

# ---- programs, tests, benchmarks --------------------------------------------------------------
if(MRNAV_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(MRNAV_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(MRNAV_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
