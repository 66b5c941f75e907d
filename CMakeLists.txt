cmake_minimum_required(VERSION 3.25)
project(dyntraj VERSION 0.1.0 DESCRIPTION "Quadrotor trajectories that can change while they are flown"
        LANGUAGES CXX)

option(DYNTRAJ_BUILD_TESTS "Build the tests" ${PROJECT_IS_TOP_LEVEL})
option(DYNTRAJ_BUILD_BENCHMARKS "Build the benchmarks" ${PROJECT_IS_TOP_LEVEL})
option(DYNTRAJ_BUILD_TOOLS "Build the dyntraj command-line program" ${PROJECT_IS_TOP_LEVEL})
option(DYNTRAJ_BUILD_EXAMPLES "Build the examples" ${PROJECT_IS_TOP_LEVEL})
option(DYNTRAJ_INSTALL "Generate the install target" ${PROJECT_IS_TOP_LEVEL})
option(DYNTRAJ_BUILD_FUZZERS "Build the libFuzzer targets in tests/fuzz (clang only)" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(PROJECT_IS_TOP_LEVEL AND NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)
include(cmake/Dependencies.cmake)

configure_file(cmake/version.hpp.in ${PROJECT_BINARY_DIR}/generated/include/dyntraj/version.hpp @ONLY)

# The library: headers plus the compiled parts that need NLopt or threads (src/).
file(GLOB DYNTRAJ_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/*.cpp)
add_library(dyntraj ${DYNTRAJ_SOURCES})
add_library(dyntraj::dyntraj ALIAS dyntraj)
target_compile_features(dyntraj PUBLIC cxx_std_20)
target_include_directories(dyntraj PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
find_package(Threads REQUIRED)
target_link_libraries(dyntraj PUBLIC Eigen3::Eigen Threads::Threads PRIVATE ${DYNTRAJ_NLOPT_TARGET})
set_target_properties(dyntraj PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
                                         EXPORT_NAME dyntraj POSITION_INDEPENDENT_CODE ON)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(dyntraj PRIVATE -Wall -Wextra -Wpedantic)
endif()

if(DYNTRAJ_BUILD_TESTS)
  enable_testing()  # before any add_subdirectory that registers tests (tools/, examples/)
endif()
# The race simulator (sim/): a library the tool's `race` command links.
option(DYNTRAJ_BUILD_SIM "Build the race simulator (needed by the dyntraj program)" ${PROJECT_IS_TOP_LEVEL})
if(DYNTRAJ_BUILD_SIM OR DYNTRAJ_BUILD_TOOLS)
  add_subdirectory(sim)
endif()
if(DYNTRAJ_BUILD_TOOLS)
  add_subdirectory(tools)
endif()
if(DYNTRAJ_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(DYNTRAJ_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
if(DYNTRAJ_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(DYNTRAJ_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
if(DYNTRAJ_INSTALL)
  include(cmake/Install.cmake)
endif()
