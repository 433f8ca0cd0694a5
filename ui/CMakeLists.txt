# ui/: Qt 6 drawing and widgets over ctr_core.
#   ctr_ui_common  Qt-free logic the others share: axis ticks, status texts, the estimator
#                  settings value (common/; no Qt, so tests and fuzz targets need no GUI)
#   ctr_ui_chart   QPainter XY charts (Qt Gui only; the CLI's PNG reports use it)
#   ctr_ui_view3d  the VTK 3D backbone view in our own QOpenGLWidget (view3d/)
#   ctr_ui_widgets wrench plots, tube controls, robot editor, estimator settings (widgets/)
#   ctr_ui_export  exports for reports (issue 12): file names, atomic writes (export/), and the
#                  image, SVG, video and PDF writers the GUI and the CLI share
find_package(Qt6 6.4 REQUIRED COMPONENTS Core Gui Widgets OpenGLWidgets)

add_library(ctr_ui_common STATIC
  common/ticks.h
  common/ticks.cpp
  common/status_text.h
  common/status_text.cpp
  common/estimator_settings.h
  common/marker_error_figures.h
  common/marker_error_figures.cpp
)
add_library(ctr::ui_common ALIAS ctr_ui_common)
target_include_directories(ctr_ui_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ctr_ui_common PUBLIC ctr::core)
ctrsense_target_defaults(ctr_ui_common)

add_library(ctr_ui_chart STATIC chart/chart_painter.cpp chart/bar_chart.cpp)
add_library(ctr::ui_chart ALIAS ctr_ui_chart)
target_include_directories(ctr_ui_chart PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ctr_ui_chart PUBLIC ctr::core ctr::ui_common Qt6::Gui)
ctrsense_target_defaults(ctr_ui_chart)

add_library(ctr_ui_export STATIC export/export_file.h export/export_file.cpp
  # issue 12, 3D view: the estimate at a session time (screenshot, video, report)
  export/session_estimate.h export/session_estimate.cpp)
add_library(ctr::ui_export ALIAS ctr_ui_export)
target_include_directories(ctr_ui_export PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ctr_ui_export PUBLIC ctr::core ctr::ui_common Qt6::Gui)
ctrsense_target_defaults(ctr_ui_export)
# Issue 12, plot export: the wrench plots painted onto any device (export/plot_export.h, the
# one painter the live widget uses too), PNG and SVG (Qt Svg's QSvgGenerator: vector output).
find_package(Qt6 6.4 REQUIRED COMPONENTS Svg)
target_sources(ctr_ui_export PRIVATE export/plot_export.h export/plot_export.cpp)
target_link_libraries(ctr_ui_export PUBLIC Qt6::Svg)
# Video export (issue 12): OpenCV's VideoWriter (MJPG/AVI, H.264/MP4 through FFmpeg), linked by
# module name, never highgui (built against Qt 5) nor ${OpenCV_LIBS}; cmake/FindOpenCV.cmake
# finds the three modules where Debian's per-module -dev packages have no CMake config.
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc videoio)
target_sources(ctr_ui_export PRIVATE export/video_export.h export/video_export.cpp)
target_link_libraries(ctr_ui_export PRIVATE opencv_core opencv_imgproc opencv_videoio)
# Issue 12, PDF report (export/report.*): QPdfWriter is in Qt Gui; the charts for its plots.
target_sources(ctr_ui_export PRIVATE export/report.h export/report.cpp)
target_link_libraries(ctr_ui_export PUBLIC ctr::ui_chart)

add_subdirectory(view3d)
# The session's pictures for the video and the report (export/session_pictures.h): the export
# library over the 3D scene (ctr_ui_view3d), kept apart so that ctr_ui_export needs no VTK.
add_library(ctr_ui_session_export STATIC export/session_pictures.h export/session_pictures.cpp)
add_library(ctr::ui_session_export ALIAS ctr_ui_session_export)
target_link_libraries(ctr_ui_session_export PUBLIC ctr::ui_export ctr::ui_view3d)
ctrsense_target_defaults(ctr_ui_session_export)
add_subdirectory(widgets)
# The 3D view's text lines come from common/status_text.h (the status bar uses it too).
target_link_libraries(ctr_ui_view3d PRIVATE ctr::ui_common)
