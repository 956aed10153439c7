cmake_minimum_required(VERSION 3.25)
project(agglo VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(AGGLO_BUILD_TESTS "Build the GoogleTest suites" ON)
option(AGGLO_BUILD_BENCH "Build the benchmark programs in bench/" ON)
option(AGGLO_NATIVE "Compile for the build machine's CPU (-march=native; OFF for binaries that must run elsewhere)" ON)
option(AGGLO_FUZZ "Build the libFuzzer targets of tests/fuzz (Clang; instruments everything with ASan and UBSan)" OFF)

include(cmake/AggloDependencies.cmake)
include(cmake/AggloVersion.cmake)

# Warnings for our own targets only; third-party headers are included as SYSTEM.
add_library(agglo_warnings INTERFACE)
target_compile_options(agglo_warnings INTERFACE -Wall -Wextra -Wpedantic)
if(AGGLO_NATIVE)
  target_compile_options(agglo_warnings INTERFACE -march=native)
endif()

if(AGGLO_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "AGGLO_FUZZ needs Clang's libFuzzer: configure with CC=clang CXX=clang++")
  endif()
  # Every library is instrumented, so that a finding inside a reader's callees is caught too.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(model)
add_subdirectory(flow)
add_subdirectory(dem)
add_subdirectory(tools)

if(AGGLO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
  add_subdirectory(validation)
endif()
if(AGGLO_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(AGGLO_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
