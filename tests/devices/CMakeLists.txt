# Device API, plugin registry and the simulated robot device (label devices).

# Debian's Qt is not built with ThreadSanitizer: suppress its internal false positives (the QtTest
# watchdog thread) in a TSan build; see tsan-qt.supp.
set(_ctr_test_env "")
if(CTRSENSE_SANITIZER MATCHES "thread")
  set(_ctr_test_env
      "TSAN_OPTIONS=suppressions=${CMAKE_CURRENT_LIST_DIR}/../pipeline/tsan-qt.supp")
endif()

ctrsense_add_test(NAME tst_device SOURCES tst_device.cpp LIBS ctr::devices LABELS devices
                  ENV ${_ctr_test_env})

# Loads the real plugin from ${PROJECT_BINARY_DIR}/plugins and the broken ones from
# ${PROJECT_BINARY_DIR}/test-plugins (devices/CMakeLists.txt builds both).
ctrsense_add_test(NAME tst_device_registry SOURCES tst_device_registry.cpp LIBS ctr::devices
                  LABELS devices ENV ${_ctr_test_env})
add_dependencies(tst_device_registry ctrsense_plugins ctrsense_test_plugins)

ctrsense_add_test(NAME tst_simulator_device SOURCES tst_simulator_device.cpp
                  LIBS ctr::device_simulator LABELS devices ENV ${_ctr_test_env})
target_compile_definitions(tst_simulator_device PRIVATE
  CTRSENSE_RESOURCES_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../../resources")
# Its own executable: it replaces the global operator new (and malloc) to count the simulator
# thread's allocations on its real-time path (issue 9).
ctrsense_add_test(NAME tst_simulator_device_alloc SOURCES tst_simulator_device_alloc.cpp
                  LIBS ctr::device_simulator LABELS devices ENV ${_ctr_test_env})

# The settings schema, device URIs, the GRBL axis map and rig files (issue 9). The simulator's
# real factory and schema take part; JR3, Net F/T and GRBL schemas are test-only
# (example_factories.h, shared with tests/fuzz/fuzz_device_uri).
ctrsense_add_test(NAME tst_settings_schema SOURCES tst_settings_schema.cpp
                  LIBS ctr::device_simulator LABELS devices ENV ${_ctr_test_env})
ctrsense_add_test(NAME tst_device_uri SOURCES tst_device_uri.cpp
                  LIBS ctr::device_simulator LABELS devices ENV ${_ctr_test_env})
ctrsense_add_test(NAME tst_grbl_axis_map SOURCES tst_grbl_axis_map.cpp
                  LIBS ctr::devices LABELS devices ENV ${_ctr_test_env})
ctrsense_add_test(NAME tst_rig SOURCES tst_rig.cpp
                  LIBS ctr::device_simulator LABELS devices ENV ${_ctr_test_env})

# The drive interface (DriveDevice: validity, limits, alarm, set-point signals) with a drive that
# records what reaches it; the fake drive and tracker of devices/fakes/ (linked directly), and
# their plugins loaded from ${PROJECT_BINARY_DIR}/plugins with the example rig's URIs (issue 9).
ctrsense_add_test(NAME tst_drive_device SOURCES tst_drive_device.cpp LIBS ctr::devices
                  LABELS devices ENV ${_ctr_test_env})
foreach(t tst_fake_drive tst_fake_tracker)
  ctrsense_add_test(NAME ${t} SOURCES ${t}.cpp LIBS ctr::device_fakes LABELS devices
                    ENV ${_ctr_test_env})
endforeach()
ctrsense_add_test(NAME tst_fake_plugins SOURCES tst_fake_plugins.cpp LIBS ctr::devices
                  LABELS devices ENV ${_ctr_test_env})
target_compile_definitions(tst_fake_plugins PRIVATE
  CTRSENSE_RESOURCES_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../../resources")
add_dependencies(tst_fake_plugins ctrsense_device_simulator ctrsense_device_fakes)

# devices::makeRigDevice with the real simulator and fakes linked directly (issue 9).
ctrsense_add_test(NAME tst_rig_devices SOURCES tst_rig_devices.cpp
                  LIBS ctr::device_simulator ctr::device_fakes LABELS devices ENV ${_ctr_test_env})

# The GRBL 1.1 protocol library (issue 10): plain C++, no Qt beyond Qt Test.
ctrsense_add_test(NAME tst_grbl_protocol SOURCES tst_grbl_protocol.cpp
                  LIBS ctr::grbl_protocol LABELS devices ENV ${_ctr_test_env})

# The ATI Net F/T protocol library (issue 10): plain C++, no Qt beyond Qt Test.
ctrsense_add_test(NAME tst_netft_protocol SOURCES tst_netft_protocol.cpp
                  LIBS ctr::netft_protocol LABELS devices ENV ${_ctr_test_env})

# The JR3 PCI protocol library (issue 10): ioctl numbers, scaling, error word, the reader with an
# injected fake of open/ioctl/close. Plain C++, no Qt beyond Qt Test.
ctrsense_add_test(NAME tst_jr3_protocol SOURCES tst_jr3_protocol.cpp
                  LIBS ctr::jr3_protocol LABELS devices ENV ${_ctr_test_env})

# The JR3 device with a fake board behind the ioctl seam (fake_jr3_board.h), and its plugin
# from ${PROJECT_BINARY_DIR}/plugins (issue 10).
ctrsense_add_test(NAME tst_jr3_device SOURCES tst_jr3_device.cpp fake_jr3_board.h
                  LIBS ctr::device_jr3 LABELS devices ENV ${_ctr_test_env})
add_dependencies(tst_jr3_device ctrsense_device_jr3)
# Its soak: 8 kHz for 60 s into the estimator worker, missed deadlines counted (label slow).
ctrsense_add_test(NAME tst_jr3_soak SOURCES tst_jr3_soak.cpp fake_jr3_board.h
                  LIBS ctr::device_jr3 ctr::pipeline LABELS slow ENV ${_ctr_test_env})
# Alone: its target is the poller's timing, which two tests sharing two cores would measure.
set_tests_properties(tst_jr3_soak PROPERTIES RUN_SERIAL TRUE)

# The ATI Net F/T device (issue 10) against the loopback fake sensor of devices/fakes/netft
# (linked directly), and its plugin from ${PROJECT_BINARY_DIR}/plugins; the 7 kHz soak into the
# real estimator worker (label slow).
ctrsense_add_test(NAME tst_netft_device SOURCES tst_netft_device.cpp
                  LIBS ctr::device_netft ctr::fake_netft LABELS devices ENV ${_ctr_test_env})
add_dependencies(tst_netft_device ctrsense_device_netft)
# Its own executable: it replaces the global operator new and malloc to count allocations.
ctrsense_add_test(NAME tst_netft_device_alloc SOURCES tst_netft_device_alloc.cpp
                  LIBS ctr::device_netft ctr::fake_netft LABELS devices ENV ${_ctr_test_env})
ctrsense_add_test(NAME tst_netft_soak SOURCES tst_netft_soak.cpp
                  LIBS ctr::device_netft ctr::fake_netft ctr::pipeline LABELS slow
                  ENV ${_ctr_test_env})
# Alone, as the JR3 soak: it counts estimates skipped for lack of CPU (0 allowed), which a
# CPU-heavy neighbour on the other core (tst_install_deb's dpkg-shlibdeps, a build) can cause.
set_tests_properties(tst_netft_soak PROPERTIES RUN_SERIAL TRUE)

# The GRBL drive plugin (issue 10) against the GRBL 1.1h emulator on a pseudo-terminal
# (devices/fakes/grbl/), its plugin loaded from ${PROJECT_BINARY_DIR}/plugins, and the actual
# configuration's latency into the estimator thread (ctr::pipeline, with the pipeline tests'
# scripted wrench source).
ctrsense_add_test(NAME tst_grbl_device SOURCES tst_grbl_device.cpp
                  LIBS ctr::device_grbl ctr::fake_grbl ctr::pipeline LABELS devices
                  ENV ${_ctr_test_env})
target_include_directories(tst_grbl_device PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../pipeline)
target_compile_definitions(tst_grbl_device PRIVATE
                           CTRSENSE_FAKE_GRBL="$<TARGET_FILE:ctrsense-fake-grbl>")
add_dependencies(tst_grbl_device ctrsense_device_grbl ctrsense-fake-grbl)

# The session replay (issue 11, "Replay review"): its pure playback library on sessions the test
# writes (steps, seeks at block boundaries, the side streams in time order, speed, loop), and
# the device: record -> replay round trip into the estimator worker, timing at 1x and 4x,
# pause, seek, step, loop, and its plugin from ${PROJECT_BINARY_DIR}/plugins.
ctrsense_add_test(NAME tst_replay_playback SOURCES tst_replay_playback.cpp replay_sessions.h
                  LIBS ctr::replay_playback LABELS devices ENV ${_ctr_test_env})
ctrsense_add_test(NAME tst_replay_device SOURCES tst_replay_device.cpp replay_sessions.h
                  LIBS ctr::device_replay ctr::pipeline LABELS devices ENV ${_ctr_test_env})
add_dependencies(tst_replay_device ctrsense_device_replay)

# Issue 11: the QtTest toString trap closed once in tests/support/qtest_ctr.h; a failing QCOMPARE
# on each named enum prints the names (checked in a child process) instead of crashing.
ctrsense_add_test(NAME tst_qtest_ctr SOURCES tst_qtest_ctr.cpp ../support/qtest_ctr.h
                  LIBS ctr::devices LABELS devices ENV ${_ctr_test_env})
