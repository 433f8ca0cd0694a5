# ctr_ui_widgets: the operator application's 2D widgets (wrench plots, tube controls, robot editor,
# estimator settings). Qt Widgets over ctr_core; the plot axes reuse nothing from Qt Charts (GPL).
find_package(Qt6 6.4 REQUIRED COMPONENTS Core Gui Widgets)

add_library(ctr_ui_widgets STATIC
  metatypes.h
  wrench_plot.h
  wrench_plot.cpp
  tube_controls.h
  tube_controls.cpp
  robot_editor.h
  robot_editor.cpp
  estimator_settings.h
  estimator_settings.cpp
  session_timeline.h
  session_timeline.cpp
  marker_error_table.h
  marker_error_table.cpp
  error_time_plot.h
  error_time_plot.cpp
)
add_library(ctr::ui_widgets ALIAS ctr_ui_widgets)
# Includes read "widgets/wrench_plot.h", like "chart/chart_painter.h".
target_include_directories(ctr_ui_widgets PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(ctr_ui_widgets PUBLIC ctr::core ctr::ui_common ctr::ui_chart Qt6::Widgets)
# The wrench plot paints through export/plot_export.h (one drawing code for screen and files).
target_link_libraries(ctr_ui_widgets PUBLIC ctr::ui_export)
set_target_properties(ctr_ui_widgets PROPERTIES AUTOMOC ON)
ctrsense_target_defaults(ctr_ui_widgets)
