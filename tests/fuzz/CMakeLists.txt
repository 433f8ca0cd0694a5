# libFuzzer targets (issue 8): robot JSON, CSV, the CLI's parsers, the GUI's estimator settings.
# Configured from the top level with -DCTRSENSE_FUZZ=ON and clang (CC=clang-14 CXX=clang++-14):
# every library is then compiled with -fsanitize=fuzzer-no-link,address,undefined (top-level
# CMakeLists.txt) and each target below links -fsanitize=fuzzer,address,undefined. Build only
# the target fuzz_targets in such a build. How to run them: README.md beside this file.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "CTRSENSE_FUZZ needs clang (libFuzzer): CC=clang-14 CXX=clang++-14; "
                      "the runtime is in Debian's libclang-rt-14-dev")
endif()

add_custom_target(fuzz_targets)

# ctrsense_add_fuzzer(NAME name SOURCES a.cpp ... LIBS lib ...)
function(ctrsense_add_fuzzer)
  cmake_parse_arguments(F "" "NAME" "SOURCES;LIBS" ${ARGN})
  add_executable(${F_NAME} ${F_SOURCES})
  ctrsense_target_defaults(${F_NAME})
  target_compile_options(${F_NAME} PRIVATE -fsanitize=fuzzer,address,undefined
                                           -fno-sanitize-recover=all -fno-omit-frame-pointer)
  target_link_options(${F_NAME} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_include_directories(${F_NAME} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${F_NAME} PRIVATE ${F_LIBS})
  add_dependencies(fuzz_targets ${F_NAME})
endfunction()

ctrsense_add_fuzzer(NAME fuzz_robot_json SOURCES fuzz_robot_json.cpp LIBS ctr::core)
ctrsense_add_fuzzer(NAME fuzz_csv SOURCES fuzz_csv.cpp LIBS ctr::core)
# The same target near CsvReader's 1 MiB line limit (fuzz_csv.cpp says why it is apart).
ctrsense_add_fuzzer(NAME fuzz_csv_long_line SOURCES fuzz_csv.cpp LIBS ctr::core)
target_compile_definitions(fuzz_csv_long_line PRIVATE FUZZ_CSV_LONG_LINES)
ctrsense_add_fuzzer(NAME fuzz_cli_numbers SOURCES fuzz_cli_numbers.cpp LIBS ctrsense_cli_parse)
ctrsense_add_fuzzer(NAME fuzz_cli_args SOURCES fuzz_cli_args.cpp LIBS ctrsense_cli_parse)
# The settings file's reader: Qt Core (QSettings) and the Qt-free settings value; Debian's Qt is
# not instrumented, our code is.
ctrsense_add_fuzzer(NAME fuzz_settings SOURCES fuzz_settings.cpp LIBS ctr::gui_settings)
# Device URIs and rig files (issue 9): the device API library (Qt Core) and, for the URI target,
# the simulator's real settings schema with the tests' JR3, Net F/T and GRBL schemas.
ctrsense_add_fuzzer(NAME fuzz_device_uri SOURCES fuzz_device_uri.cpp LIBS ctr::device_simulator)
target_include_directories(fuzz_device_uri PRIVATE ${PROJECT_SOURCE_DIR}/tests/devices)
ctrsense_add_fuzzer(NAME fuzz_rig SOURCES fuzz_rig.cpp LIBS ctr::devices)
# GRBL 1.1 lines, the position tracker and the send window (issue 10): the pure protocol
# library, no Qt.
ctrsense_add_fuzzer(NAME fuzz_grbl_line SOURCES fuzz_grbl_line.cpp LIBS ctr::grbl_protocol)
# ATI Net F/T RDT responses, READCALINFO answers and the rdt_sequence tracker (issue 10): the
# pure protocol library, no Qt.
ctrsense_add_fuzzer(NAME fuzz_netft_response SOURCES fuzz_netft_response.cpp LIBS ctr::netft_protocol)
# The Net F/T plugin's per-datagram logic (RdtStream: garbage, late, duplicate, restart, positions,
# ft_sequence unwrapped) on a stream of datagrams (issue 10): the pure protocol library, no Qt.
ctrsense_add_fuzzer(NAME fuzz_netft_stream SOURCES fuzz_netft_stream.cpp LIBS ctr::netft_protocol)
# Tracked marker files (issue 11): OptiTrack Motive CSV exports and the plain t,marker,x,y,z
# CSV (a session's markers.csv), read strictly and tolerantly, written and read back; pure core.
ctrsense_add_fuzzer(NAME fuzz_motive_csv SOURCES fuzz_motive_csv.cpp LIBS ctr::core)
ctrsense_add_fuzzer(NAME fuzz_marker_csv SOURCES fuzz_marker_csv.cpp LIBS ctr::core)
# Sessions (issue 11): session.json, the indexed streams with their sidecar, events.csv.
ctrsense_add_fuzzer(NAME fuzz_session_json SOURCES fuzz_session_json.cpp LIBS ctr::core)
ctrsense_add_fuzzer(NAME fuzz_session_stream SOURCES fuzz_session_stream.cpp LIBS ctr::core)
# markers.csv through its index, a block of frames at a time (issue 11, "markers read whole").
ctrsense_add_fuzzer(NAME fuzz_session_markers SOURCES fuzz_session_markers.cpp LIBS ctr::core)
# The sweep plan (issue 11, part 2): strict JSON, grids expanded; pure core.
ctrsense_add_fuzzer(NAME fuzz_sweep_plan SOURCES fuzz_sweep_plan.cpp LIBS ctr::core)
