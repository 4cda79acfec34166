cmake_minimum_required(VERSION 3.25)
project(breakup VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(BREAKUP_BUILD_TESTS "Build the GoogleTest suites" ON)
option(BREAKUP_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(BREAKUP_BUILD_FUZZERS "Build the libFuzzer targets of tests/fuzz (clang; the fuzz preset)" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake /usr/share/cmake/geographiclib)
include(BreakupTargets)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(embree 3.13 REQUIRED)
find_package(GeographicLib REQUIRED)
find_package(assimp 5.2 REQUIRED)
find_package(HDF5 1.10 REQUIRED COMPONENTS C)
find_package(tomlplusplus 3.3 REQUIRED)
find_package(Boost 1.74 REQUIRED COMPONENTS program_options filesystem)
find_package(Threads REQUIRED)

add_subdirectory(engine)
add_subdirectory(samplers)
# The dependency direction: engine and samplers <- io <- statistics <- campaign (docs/architecture.md).
add_subdirectory(io)
add_subdirectory(statistics)
add_subdirectory(campaign)

if(BREAKUP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(BREAKUP_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
