# ctr_core: the robot model, segments, estimator and filters. Plain C++ and Eigen; no Qt, VTK or
# OpenCV. It can be configured on its own (cmake -S core) as well as from the top level.
cmake_minimum_required(VERSION 3.25)
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  project(ctr_core VERSION 0.1.0 LANGUAGES CXX)
  set(CMAKE_CXX_STANDARD 20)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/../cmake")
  include(CtrsenseTargets)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
# Header-only JSON reader for robot files, used privately: only the internal
# ctr/detail/strict_json.h (the strict reading rig files share, devices/api/rig.cpp) shows it.
find_package(nlohmann_json 3.10 REQUIRED)

option(CTR_CORE_EIGEN_NO_MALLOC
       "Build with EIGEN_RUNTIME_NO_MALLOC so tests can forbid heap allocation in hot loops" ON)

add_library(ctr_core STATIC
  src/robot.cpp
  src/robot_json.cpp
  src/strict_json.cpp
  src/configuration.cpp
  src/segments.cpp
  src/estimator.cpp
  src/butterworth.cpp
  src/csv.cpp
  src/cosserat.cpp
  src/simulator.cpp
  src/snapshot.cpp
  src/status.cpp
  src/text.cpp
  src/file_input.cpp
  src/sample_gate.cpp
  src/sample_pipeline.cpp
  src/chunk_pipeline.cpp
  src/session_stream.cpp
  src/session.cpp
  # markers.csv a block of frames at a time (issue 11, "markers read whole").
  src/session_markers.cpp
  # Tracked markers, registration and the paper's error metrics (issue 11).
  src/markers.cpp
  src/registration.cpp
  src/marker_metrics.cpp
  src/session_registration.cpp
  src/time_offset.cpp
  # Re-estimation of a recorded session on every core (issue 11).
  src/reestimate.cpp
  # The sweep plan of the paper's experiment on the real rig (issue 11, part 2).
  src/sweep_plan.cpp
)
add_library(ctr::core ALIAS ctr_core)
target_include_directories(ctr_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# Threads: ChunkPipeline (offline streams on every core).
find_package(Threads REQUIRED)
target_link_libraries(ctr_core PUBLIC Eigen3::Eigen Threads::Threads
                      PRIVATE nlohmann_json::nlohmann_json)
target_compile_features(ctr_core PUBLIC cxx_std_17)
if(CTR_CORE_EIGEN_NO_MALLOC)
  # PUBLIC: every translation unit that sees Eigen must agree on this macro.
  target_compile_definitions(ctr_core PUBLIC EIGEN_RUNTIME_NO_MALLOC)
endif()
set_target_properties(ctr_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
ctrsense_target_defaults(ctr_core)

# The estimator's per-link recursion is bound by floating-point throughput (two SIMD lanes,
# estimator.cpp); -O3 (full unrolling of the 3x3 loops) and the machine's own instruction set
# (FMA: one instruction per multiply-add) take the two-tube estimate from 11 us to about 7.5 us
# on the CI machine (bench/bench_estimate). Only
# this file gets them, so no Eigen type changes alignment between translation units; turn
# CTR_CORE_NATIVE off to build binaries for other machines.
option(CTR_CORE_NATIVE "Compile the estimator for the build machine's CPU (-march=native)" ON)
set(_ctr_estimator_flags -O3)
if(CTR_CORE_NATIVE)
  list(APPEND _ctr_estimator_flags -march=native)
endif()
set_source_files_properties(src/estimator.cpp PROPERTIES COMPILE_OPTIONS "${_ctr_estimator_flags}")
