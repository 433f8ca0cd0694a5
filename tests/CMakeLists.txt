set(CMAKE_AUTOMOC ON)
find_package(Qt6 6.4 REQUIRED COMPONENTS Core Gui Test)

# Core: numerical tests of ctr_core (label core; the ASan/UBSan build runs exactly these).
include_directories(${CMAKE_CURRENT_SOURCE_DIR}/support)
foreach(unit robot csv file_input configuration segments estimator butterworth cosserat simulator sample_gate
    sample_pipeline chunk_pipeline session session_markers)
  ctrsense_add_test(NAME tst_${unit} SOURCES core/tst_${unit}.cpp LIBS ctr::core LABELS core)
endforeach()
# The allocation test replaces the global operator new to count heap allocations.
ctrsense_add_test(NAME tst_estimator_alloc SOURCES core/tst_estimator_alloc.cpp LIBS ctr::core
                  LABELS core)
# The simulator truth's latest-value slot between two threads (issue 9); counts allocations too.
ctrsense_add_test(NAME tst_truth_slot SOURCES core/tst_truth_slot.cpp LIBS ctr::core LABELS core)
# Tracked markers: Motive and plain marker files, registration, the paper's error metrics
# (issue 11).
foreach(unit markers registration marker_metrics time_offset)
  ctrsense_add_test(NAME tst_${unit} SOURCES core/tst_${unit}.cpp LIBS ctr::core LABELS core)
endforeach()

# The headless tool, run as a process (label app).
foreach(t tst_cli tst_cli_model)
  ctrsense_add_test(NAME ${t} SOURCES app/${t}.cpp LIBS ctr::core Qt6::Gui LABELS app)
  target_compile_definitions(${t} PRIVATE CTRSENSE_CLI="$<TARGET_FILE:ctrsense-cli>")
  add_dependencies(${t} ctrsense-cli)
endforeach()
# The device commands (devices, stream, drive) with the build's plugins (issue 9).
ctrsense_add_test(NAME tst_cli_devices SOURCES app/tst_cli_devices.cpp LIBS Qt6::Core LABELS app)
target_compile_definitions(tst_cli_devices PRIVATE CTRSENSE_CLI="$<TARGET_FILE:ctrsense-cli>"
  CTRSENSE_FAKE_NETFT="$<TARGET_FILE:ctrsense-fake-netft>"
  CTRSENSE_FAKE_GRBL="$<TARGET_FILE:ctrsense-fake-grbl>")
add_dependencies(tst_cli_devices ctrsense-cli ctrsense_plugins ctrsense-fake-netft ctrsense-fake-grbl)

# Everything labelled core (the asan preset's tests; the sanitizer set below holds them all).
add_custom_target(core_tests)
get_property(_ctr_tests DIRECTORY PROPERTY TESTS)
foreach(t ${_ctr_tests})
  get_test_property(${t} LABELS _labels)
  if("core" IN_LIST _labels)
    add_dependencies(core_tests ${t})
  endif()
endforeach()

# The sanitizer set: what scripts/test.sh runs again in its ASan + UBSan build (it builds the
# target asan_tests, then runs the tests named in <build>/tests/asan-tests.txt). Every offscreen
# test (ctrsense_add_test, any folder) labelled core, app, ui or devices: the numerical core, the
# CLI run as a process (built with the sanitizers too), the estimator worker, the device
# registry and plugins, the widgets and the main window. Not the render tests: they run under
# Xvfb through Mesa's llvmpipe, whose JIT and threads the sanitizers cannot see into; what they
# test beyond pixels, the main window covers offscreen. All of these pass under ASan (leak
# checks included, no suppressions needed with Debian 12's Qt 6.4) and UBSan. Cost measured on
# the 2-core CI machine kind, beyond the core tests alone: about 16 CPU-minutes of sanitizer
# build (the CLI, devices, pipeline, widgets, view3d, GUI) and about 220 s of test time
# (summed over the tests; ctest -j2 halves it).
set(CTRSENSE_SANITIZER_LABELS core app ui devices)
# Tests taken whatever their labels (none: the labels above hold them all).
set(CTRSENSE_SANITIZER_EXTRA)
# Tests left out, each with its reason (none so far).
set(CTRSENSE_SANITIZER_EXCLUDE)
function(ctrsense_sanitizer_set)
  add_custom_target(asan_tests)
  get_property(_all GLOBAL PROPERTY CTRSENSE_OFFSCREEN_TESTS)
  set(_set)
  foreach(t ${_all})
    get_property(_labels GLOBAL PROPERTY CTRSENSE_TEST_LABELS_${t})
    set(_take FALSE)
    foreach(l ${CTRSENSE_SANITIZER_LABELS})
      if(l IN_LIST _labels)
        set(_take TRUE)
      endif()
    endforeach()
    if(t IN_LIST CTRSENSE_SANITIZER_EXTRA)
      set(_take TRUE)
    endif()
    if(_take AND NOT t IN_LIST CTRSENSE_SANITIZER_EXCLUDE)
      list(APPEND _set ${t})
      add_dependencies(asan_tests ${t})  # the test's target has its name
    endif()
  endforeach()
  list(JOIN _set "\n" _text)
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/asan-tests.txt "${_text}\n")
endfunction()
# Deferred to the end of this folder, when the subfolders' tests exist too.
cmake_language(DEFER CALL ctrsense_sanitizer_set)

# ui: drawing and widgets, offscreen (label ui).
ctrsense_add_test(NAME tst_chart_painter SOURCES ui/tst_chart_painter.cpp LIBS ctr::ui_chart LABELS ui)
# Issue 12: export file names and atomic writes (ui/export/export_file.h).
ctrsense_add_test(NAME tst_export_file SOURCES ui/tst_export_file.cpp LIBS ctr::ui_export LABELS ui)
# Issue 12's video export: written, read back with OpenCV's VideoCapture, every frame decoded.
find_package(OpenCV 4.6 REQUIRED COMPONENTS core videoio)
ctrsense_add_test(NAME tst_video_export SOURCES ui/tst_video_export.cpp
                  LIBS ctr::ui_export opencv_core opencv_videoio LABELS ui)
# Issue 12, PDF report (ui/export/report.h): read back with poppler-utils (pdfinfo, pdftotext).
ctrsense_add_test(NAME tst_report SOURCES ui/tst_report.cpp LIBS ctr::ui_export LABELS ui)

# Issue 4 areas, one CMakeLists each.
add_subdirectory(ui)
add_subdirectory(render)
add_subdirectory(devices)
add_subdirectory(pipeline)
# Issue 12, install: the installed tree and the Debian package (label install).
add_subdirectory(install)

# The Devices dock's settings form, driven by a plugin's settings schema (issue 9).
ctrsense_add_test(NAME tst_device_settings_form SOURCES app/tst_device_settings_form.cpp
                  LIBS ctr::gui LABELS ui)
# The operator window (offscreen) and its rendering (xvfb).
ctrsense_add_test(NAME tst_main_window SOURCES app/tst_main_window.cpp LIBS ctr::gui LABELS ui
                  TIMEOUT 600)
add_dependencies(tst_main_window ctrsense_device_simulator ctrsense_device_replay ctrsense_device_fakedrive
                 ctrsense_device_faketracker)
if(TARGET ctrsense_test_wrong_iid)
  add_dependencies(tst_main_window ctrsense_test_wrong_iid ctrsense_test_wrong_api
                   ctrsense_test_no_interface)
endif()
# The app as it starts under Xvfb (the 3D view presented as an image: software OpenGL), and
# once more with the view in a QOpenGLWidget, the way for hardware OpenGL.
ctrsense_add_render_test(NAME tst_app_render SOURCES app/tst_app_render.cpp LIBS ctr::gui
                         LABELS app TIMEOUT 600)
ctrsense_add_render_run(NAME tst_app_render_gl TARGET tst_app_render LABELS app TIMEOUT 600
                        ENVIRONMENT CTRSENSE_3D_PRESENTATION=gl)
add_dependencies(tst_app_render ctrsense_device_simulator)
set_target_properties(tst_app_render PROPERTIES AUTOMOC ON)
ctrsense_add_test(NAME tst_run_stats SOURCES app/tst_run_stats.cpp LIBS ctr::gui LABELS app)
# It also runs the ctrsense executable for its command-line errors.
target_compile_definitions(tst_run_stats PRIVATE CTRSENSE_GUI="$<TARGET_FILE:ctrsense>")
add_dependencies(tst_run_stats ctrsense)

# ctrsense-cli import and evaluate (issue 11, "Markers"), on sessions the test records.
ctrsense_add_test(NAME tst_cli_markers SOURCES app/tst_cli_markers.cpp LIBS ctr::core Qt6::Core LABELS app)
target_compile_definitions(tst_cli_markers PRIVATE CTRSENSE_CLI="$<TARGET_FILE:ctrsense-cli>")
add_dependencies(tst_cli_markers ctrsense-cli)

# Issue 12, "3D view": ctrsense-cli screenshot under Xvfb on a session the test records, and the
# estimate at a session time (ui/export/session_estimate.h) against full-length runs.
# And (issue 12, "Headless") ctrsense-cli video and report on the same session: the video read
# back with OpenCV (frame count, size, the scene beside the plots), the report's views.
find_package(OpenCV 4.6 REQUIRED COMPONENTS core videoio)
ctrsense_add_render_test(NAME tst_cli_screenshot SOURCES app/tst_cli_screenshot.cpp
                         LIBS ctr::ui_view3d ctr::ui_export ctr::core Qt6::Gui opencv_core opencv_videoio LABELS app)
target_compile_definitions(tst_cli_screenshot PRIVATE CTRSENSE_CLI="$<TARGET_FILE:ctrsense-cli>")
add_dependencies(tst_cli_screenshot ctrsense-cli)

# The session re-estimation engine (issue 11, "Re-estimate a session ... on all cores").
ctrsense_add_test(NAME tst_reestimate SOURCES core/tst_reestimate.cpp LIBS ctr::core LABELS core)
# ctrsense-cli reestimate and export-backbone (issue 11), against the engine in process.
ctrsense_add_test(NAME tst_cli_reestimate SOURCES app/tst_cli_reestimate.cpp LIBS ctr::core Qt6::Core LABELS app)
target_compile_definitions(tst_cli_reestimate PRIVATE CTRSENSE_CLI="$<TARGET_FILE:ctrsense-cli>")
add_dependencies(tst_cli_reestimate ctrsense-cli)

# Issue 11 (gui-eval): the session review's evaluation GUI (correspondence, registration,
# evaluation in the background, the comparison of two estimates), offscreen.
ctrsense_add_test(NAME tst_session_evaluation_gui SOURCES app/tst_session_evaluation_gui.cpp LIBS ctr::gui
                  LABELS app ui)
set_target_properties(tst_session_evaluation_gui PROPERTIES AUTOMOC ON)
add_dependencies(tst_session_evaluation_gui ctrsense_device_replay)
# ctrsense-cli study table5 (issue 11, "The paper's Table 5, on the simulated rig"): coarse grids.
ctrsense_add_test(NAME tst_cli_study SOURCES app/tst_cli_study.cpp LIBS ctr::core Qt6::Gui LABELS app)
target_compile_definitions(tst_cli_study PRIVATE CTRSENSE_CLI="$<TARGET_FILE:ctrsense-cli>")
add_dependencies(tst_cli_study ctrsense-cli)
# Issue 11, part 2: the sweep. The plan's parser (core) and `ctrsense-cli sweep` as a process on
# the shipped rig of the simulator and the fake drive.
ctrsense_add_test(NAME tst_sweep_plan SOURCES core/tst_sweep_plan.cpp LIBS ctr::core LABELS core)
ctrsense_add_test(NAME tst_cli_sweep SOURCES app/tst_cli_sweep.cpp LIBS ctr::core Qt6::Core LABELS app)
target_compile_definitions(tst_cli_sweep PRIVATE CTRSENSE_CLI="$<TARGET_FILE:ctrsense-cli>")
add_dependencies(tst_cli_sweep ctrsense-cli ctrsense_plugins)
# The Sweep dialog offscreen, on the simulated sensor and the fake drive.
ctrsense_add_test(NAME tst_sweep_dialog SOURCES app/tst_sweep_dialog.cpp LIBS ctr::gui
                  ctr::device_simulator ctr::device_fakes LABELS ui)
# Issue 11: a session with an incomplete index is indexed on a background thread (progress and
# Cancel in the status bar) before its replay starts; Cancel leaves it closed.
ctrsense_add_test(NAME tst_session_open SOURCES app/tst_session_open.cpp LIBS ctr::gui LABELS ui
                  TIMEOUT 300)
add_dependencies(tst_session_open ctrsense_device_simulator ctrsense_device_replay)
# Issue 12, plot export: `ctrsense-cli plot` as a process on a session the test records; the
# File > Export > Plots dialog offscreen.
find_package(Qt6 6.4 REQUIRED COMPONENTS Svg)
ctrsense_add_test(NAME tst_cli_plot SOURCES app/tst_cli_plot.cpp LIBS ctr::core Qt6::Gui Qt6::Svg LABELS app)
target_compile_definitions(tst_cli_plot PRIVATE CTRSENSE_CLI="$<TARGET_FILE:ctrsense-cli>")
add_dependencies(tst_cli_plot ctrsense-cli)
ctrsense_add_test(NAME tst_plot_export_dialog SOURCES app/tst_plot_export_dialog.cpp LIBS ctr::gui LABELS ui)
