set(CMAKE_AUTOMOC ON)
find_package(Qt6 6.4 REQUIRED COMPONENTS Core Gui Test)

# Core: numerical tests of ctr_core (label core; the ASan/UBSan build runs exactly these).
include_directories(${CMAKE_CURRENT_SOURCE_DIR}/support)
foreach(unit robot csv file_input configuration segments estimator butterworth cosserat simulator sample_gate)
  ctrsense_add_test(NAME tst_${unit} SOURCES core/tst_${unit}.cpp LIBS ctr::core LABELS core)
endforeach()
# The allocation test replaces the global operator new to count heap allocations.
ctrsense_add_test(NAME tst_estimator_alloc SOURCES core/tst_estimator_alloc.cpp LIBS ctr::core
                  LABELS core)

# The headless tool, run as a process (label app).
foreach(t tst_cli tst_cli_model)
  ctrsense_add_test(NAME ${t} SOURCES app/${t}.cpp LIBS ctr::core Qt6::Gui LABELS app)
  target_compile_definitions(${t} PRIVATE CTRSENSE_CLI="$<TARGET_FILE:ctrsense-cli>")
  add_dependencies(${t} ctrsense-cli)
endforeach()

# Everything labelled core, for the sanitizer build (scripts/test.sh builds only this).
add_custom_target(core_tests)
get_property(_ctr_tests DIRECTORY PROPERTY TESTS)
foreach(t ${_ctr_tests})
  get_test_property(${t} LABELS _labels)
  if("core" IN_LIST _labels)
    add_dependencies(core_tests ${t})
  endif()
endforeach()

# ui: drawing and widgets, offscreen (label ui).
ctrsense_add_test(NAME tst_chart_painter SOURCES ui/tst_chart_painter.cpp LIBS ctr::ui_chart LABELS ui)

# Issue 4 areas, one CMakeLists each.
add_subdirectory(ui)
add_subdirectory(render)
add_subdirectory(devices)
add_subdirectory(pipeline)

# The operator window (offscreen) and its rendering (xvfb).
ctrsense_add_test(NAME tst_main_window SOURCES app/tst_main_window.cpp LIBS ctr::gui LABELS ui
                  TIMEOUT 600)
add_dependencies(tst_main_window ctrsense_device_simulator)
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
