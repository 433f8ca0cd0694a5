# The lock-free hand-over (core, no Qt in the code under test) and the estimator worker
# (offscreen, label ui), fed by a fake device or the simulated robot.

# Debian's Qt is not built with ThreadSanitizer: suppress its internal false positives (the QtTest
# watchdog thread) in a TSan build; see tsan-qt.supp.
set(_ctr_test_env "")
if(CTRSENSE_SANITIZER MATCHES "thread")
  set(_ctr_test_env "TSAN_OPTIONS=suppressions=${CMAKE_CURRENT_LIST_DIR}/tsan-qt.supp")
endif()

ctrsense_add_test(NAME tst_lockfree SOURCES tst_lockfree.cpp LIBS ctr::core LABELS core
                  ENV ${_ctr_test_env})

ctrsense_add_test(NAME tst_estimator_worker SOURCES tst_estimator_worker.cpp fake_device.h
                  LIBS ctr::pipeline ctr::device_simulator LABELS ui ENV ${_ctr_test_env})
# Its own executable: it replaces the global operator new (and malloc) to count allocations.
ctrsense_add_test(NAME tst_estimator_worker_alloc SOURCES tst_estimator_worker_alloc.cpp
                  fake_device.h LIBS ctr::pipeline LABELS ui ENV ${_ctr_test_env})
foreach(t tst_estimator_worker tst_estimator_worker_alloc)
  target_include_directories(${t} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
endforeach()

# tst_lockfree carries the core label: the sanitizer run (scripts/test.sh) builds only the
# core_tests target and then runs every core-labelled test, so it must build this one too.
if(TARGET core_tests)
  add_dependencies(core_tests tst_lockfree)
endif()

# Issue 9: the estimator thread and ctrsense-cli (run as a process) against each other: the one
# sample pipeline, bit-identical estimates.
ctrsense_add_test(NAME tst_pipeline_consumers SOURCES tst_pipeline_consumers.cpp fake_device.h
                  LIBS ctr::pipeline LABELS app ENV ${_ctr_test_env})
target_include_directories(tst_pipeline_consumers PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(tst_pipeline_consumers PRIVATE
                           CTRSENSE_CLI="$<TARGET_FILE:ctrsense-cli>")
add_dependencies(tst_pipeline_consumers ctrsense-cli)

# Issue 9: a rig of several devices made from URIs, wired by role, watched and reconnected.
ctrsense_add_test(NAME tst_rig_runner SOURCES tst_rig_runner.cpp LIBS ctr::pipeline
                  ctr::device_simulator LABELS app ENV ${_ctr_test_env})
target_include_directories(tst_rig_runner PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# Issue 9's soak (60 s of the simulated sensor at 8 kHz into the estimator, nothing lost) is
# tst_record_soak below: the same run and the same checks, with a recording attached.

# Issue 11: the recording tap of the estimator worker (record_tap.h): every sample taken
# recorded once, in order, bit-equal; attach/detach while running; overflow counted.
ctrsense_add_test(NAME tst_record_tap SOURCES tst_record_tap.cpp fake_device.h
                  LIBS ctr::pipeline LABELS ui ENV ${_ctr_test_env})
target_include_directories(tst_record_tap PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# Issue 11: a live run recorded as a session through the tap (session_recorder.h): bit-equal
# read-back, a full disk (a file-size limit) stops the writing but not the estimator.
ctrsense_add_test(NAME tst_session_recorder SOURCES tst_session_recorder.cpp fake_device.h
                  LIBS ctr::pipeline LABELS app ENV ${_ctr_test_env})
target_include_directories(tst_session_recorder PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# Its soak: 60 s at 8 kHz recorded with a stalling recorder, nothing lost (label slow;
# CTRSENSE_SOAK_SECONDS shortens it).
ctrsense_add_test(NAME tst_record_soak SOURCES tst_record_soak.cpp LIBS ctr::pipeline
                  ctr::device_simulator LABELS slow ENV ${_ctr_test_env})
target_include_directories(tst_record_soak PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# Alone (as the device soaks): it allows no estimate skipped for lack of CPU.
set_tests_properties(tst_record_soak PROPERTIES RUN_SERIAL TRUE)

# Issue 11, part 2: the sweep engine (sweep_runner.h) on the simulated sensor and the fake drive.
ctrsense_add_test(NAME tst_sweep_runner SOURCES tst_sweep_runner.cpp LIBS ctr::pipeline
                  ctr::device_simulator ctr::device_fakes LABELS app ENV ${_ctr_test_env})
target_include_directories(tst_sweep_runner PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
