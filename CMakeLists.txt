# coopnav: one build for the whole system.
cmake_minimum_required(VERSION 3.22)
project(coopnav LANGUAGES CXX VERSION 0.1.0)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# Build types: Release (default), Debug, and Sanitize (address + undefined behaviour).
set(CMAKE_CXX_FLAGS_SANITIZE "-O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined"
    CACHE STRING "" FORCE)
set(CMAKE_EXE_LINKER_FLAGS_SANITIZE "-fsanitize=address,undefined" CACHE STRING "" FORCE)
set(CMAKE_SHARED_LINKER_FLAGS_SANITIZE "-fsanitize=address,undefined" CACHE STRING "" FORCE)

option(COOPNAV_BUILD_TESTS "Build the tests" ON)
option(COOPNAV_BUILD_BENCHMARKS "Build the benchmarks" ON)
option(COOPNAV_BUILD_FUZZERS "Build only the libFuzzer targets in fuzz/ (clang; see deploy/fuzz.sh)" OFF)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(Boost 1.74 REQUIRED)  # headers only: Boost.Math (coopnav_stats)

# Every executable in build/bin, so the launcher finds the agents next to itself.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

# Warnings for our own code only (generated IDL code is compiled without them).
set(COOPNAV_WARNINGS -Wall -Wextra)

if(COOPNAV_BUILD_FUZZERS)
  # A build of its own (deploy/fuzz.sh): every file instrumented for libFuzzer, ASan and UBSan (UB aborts).
  add_compile_options(-g -O1 -fno-omit-frame-pointer -fsanitize=fuzzer-no-link,address,undefined
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  add_subdirectory(idl)
  add_subdirectory(fuzz)
  return()
endif()

include(cmake/SimdLevel.cmake)
add_subdirectory(idl)
add_subdirectory(common)
add_subdirectory(agent)
add_subdirectory(fusion_center)
add_subdirectory(tools)

include(cmake/LayerCheck.cmake)
foreach(pure coopnav_stats coopnav_models coopnav_estimation coopnav_vio coopnav_frontend)
  coopnav_forbid_links(${pure} coopnav_msgs coopnav_transport coopnav_convert fastrtps fastcdr)
endforeach()

if(COOPNAV_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(COOPNAV_BUILD_BENCHMARKS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
