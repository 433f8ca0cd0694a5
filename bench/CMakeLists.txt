find_package(benchmark REQUIRED)
# bench_parsers (issue 8): robot JSON and CSV on hostile input, CsvReader throughput and memory.
foreach(b estimate cosserat parsers)
  add_executable(bench_${b} bench_${b}.cpp)
  target_link_libraries(bench_${b} PRIVATE ctr::core benchmark::benchmark)
  target_include_directories(bench_${b} PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  target_compile_definitions(bench_${b} PRIVATE CTRSENSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  ctrsense_target_defaults(bench_${b})
endforeach()

# Issue 8: the CLI's stream over 0.1 / 1 / 10 M rows as a child process: time and peak memory.
add_executable(bench_cli_stream bench_cli_stream.cpp)
target_link_libraries(bench_cli_stream PRIVATE benchmark::benchmark)
target_compile_definitions(bench_cli_stream PRIVATE CTRSENSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           CTRSENSE_CLI="$<TARGET_FILE:ctrsense-cli>")
add_dependencies(bench_cli_stream ctrsense-cli)
ctrsense_target_defaults(bench_cli_stream)

# Smoke run (label bench): the benchmarks start, load the example robots and finish. Speed is
# read from the benchmark's own output, never asserted in a test.
if(CTRSENSE_BUILD_TESTS)
  add_test(NAME bench_estimate_smoke COMMAND bench_estimate --benchmark_min_time=0.001)
  set_tests_properties(bench_estimate_smoke PROPERTIES LABELS bench TIMEOUT 120)
endif()

# Issue 11: a generated 1-hour, 8 kHz session: open with its index, overview and first frame;
# a seek (one block read). The session is generated once into bench-data/ (about 4 GB).
add_executable(bench_session bench_session.cpp)
target_link_libraries(bench_session PRIVATE ctr::core benchmark::benchmark)
target_include_directories(bench_session PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(bench_session PRIVATE CTRSENSE_BENCH_BINARY_DIR="${CMAKE_CURRENT_BINARY_DIR}")
ctrsense_target_defaults(bench_session)

# Issue 12, plot export: an hour at 8 kHz folded into a figure's pixel columns, then painted as
# PNG and SVG (bounded by the pixels, not the samples).
add_executable(bench_plot_export bench_plot_export.cpp)
target_link_libraries(bench_plot_export PRIVATE ctr::ui_export benchmark::benchmark)
ctrsense_target_defaults(bench_plot_export)
# Issue 12: video export at 1280x720, 30 fps with nearly free producers: the engine's frames per
# second (compose, convert, encode, check), the encoders alone, MJPG/AVI and H.264/MP4.
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc videoio)
add_executable(bench_video bench_video.cpp)
target_link_libraries(bench_video PRIVATE ctr::ui_export opencv_core opencv_imgproc opencv_videoio
                      benchmark::benchmark)
ctrsense_target_defaults(bench_video)
# Issue 12: the PDF report of a generated 10-minute, 8 kHz session with 15 markers at 100 Hz
# (target < 10 s; cheap injected painters). The session is generated once into bench-data/.
add_executable(bench_report bench_report.cpp)
target_link_libraries(bench_report PRIVATE ctr::ui_export benchmark::benchmark)
target_include_directories(bench_report PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(bench_report PRIVATE CTRSENSE_BENCH_BINARY_DIR="${CMAKE_CURRENT_BINARY_DIR}")
ctrsense_target_defaults(bench_report)
