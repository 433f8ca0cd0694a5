cmake_minimum_required(VERSION 3.25)
# C is enabled because VTK 9.1's CMake config needs MPI::MPI_C (see README, "Known traps").
project(ctrsense VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(CTRSENSE_BUILD_TESTS "Build the tests (Qt Test, run by ctest)" ON)
option(CTRSENSE_BUILD_BENCH "Build the Google Benchmark programs in bench/" ON)
option(CTRSENSE_STRICT "Treat compiler warnings as errors" OFF)
set(CTRSENSE_SANITIZER "" CACHE STRING "Sanitizers for every target, e.g. address,undefined or thread")
# libFuzzer targets in tests/fuzz (clang only; see tests/fuzz/README.md). Every other target is
# then compiled with -fsanitize=fuzzer-no-link,address,undefined unless CTRSENSE_SANITIZER says
# otherwise; build only the fuzz targets (target fuzz_targets) in such a build.
option(CTRSENSE_FUZZ "Build the libFuzzer targets in tests/fuzz (clang)" OFF)
if(CTRSENSE_FUZZ AND NOT CTRSENSE_SANITIZER)
  set(CTRSENSE_SANITIZER fuzzer-no-link,address,undefined)
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(CtrsenseTargets)
# Issue 12, install: the installed layout (GNUInstallDirs), known before the folders that use it.
include(CtrsenseInstallDirs)

if(CTRSENSE_BUILD_TESTS)
  enable_testing()
endif()

add_subdirectory(core)
add_subdirectory(ui)
add_subdirectory(devices)
add_subdirectory(app)
if(CTRSENSE_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(CTRSENSE_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(CTRSENSE_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
# Issue 12, install: what `cmake --install` ships and the Debian package (`cpack -G DEB`).
include(Packaging)
