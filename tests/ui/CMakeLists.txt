# ui widgets (ctr::ui_widgets), offscreen. tst_chart_painter is registered in tests/CMakeLists.txt.
foreach(unit wrench_plot tube_controls robot_editor estimator_settings session_timeline)
  ctrsense_add_test(NAME tst_${unit} SOURCES tst_${unit}.cpp LIBS ctr::ui_widgets LABELS ui)
endforeach()
# The Qt-free logic the ui libraries share (ctr::ui_common): ticks, status texts.
foreach(unit ticks status_text)
  ctrsense_add_test(NAME tst_${unit} SOURCES tst_${unit}.cpp LIBS ctr::ui_common LABELS ui)
endforeach()
# Issue 11 (gui-eval): the marker error table and the error-vs-time plot.
ctrsense_add_test(NAME tst_marker_error_table SOURCES tst_marker_error_table.cpp LIBS ctr::ui_widgets LABELS ui)
# Issue 12: the wrench plots exported (ui/export/plot_export.h): SVG, PNG, a session's range
# against the live widget's route.
ctrsense_add_test(NAME tst_plot_export SOURCES tst_plot_export.cpp LIBS ctr::ui_widgets LABELS ui)
