# ctrsense-cli: the headless tool over ctr_core; ctr_ui paints the accuracy study's PNG charts.
find_package(Qt6 6.4 REQUIRED COMPONENTS Core Gui)
# The command-line parsing alone (ctr_core only): the tool, its tests and the fuzz targets.
add_library(ctrsense_cli_parse STATIC cli/cli_parse.cpp)
target_include_directories(ctrsense_cli_parse PUBLIC cli)
target_link_libraries(ctrsense_cli_parse PUBLIC ctr::core)
ctrsense_target_defaults(ctrsense_cli_parse)
# cli_devices.cpp: the device commands (devices, stream, drive) over the device plugins.
# The bundled robot (resources/ctrsense.qrc): `record --source sim://` needs no robot file.
add_executable(ctrsense-cli cli/main.cpp cli/cli.cpp cli/cli_model.cpp cli/cli_devices.cpp cli/cli_session.cpp cli/cli_markers.cpp
               cli/cli_reestimate.cpp
               cli/cli_study.cpp
               # issue 12: the 3D view export (screenshot)
               cli/cli_export.cpp
               cli/cli_video.cpp  # issue 12: video
               ${PROJECT_SOURCE_DIR}/resources/ctrsense.qrc)
set_target_properties(ctrsense-cli PROPERTIES AUTORCC ON)
target_link_libraries(ctrsense-cli PRIVATE ctrsense_cli_parse ctr::ui_chart ctr::devices ctr::pipeline
                      Qt6::Gui)
# Issue 12: the 3D scene offscreen, the atomic writes, and the session's pictures for the video
# and the report (ctr_ui_session_export).
target_link_libraries(ctrsense-cli PRIVATE ctr::ui_view3d ctr::ui_export ctr::ui_session_export)
target_compile_definitions(ctrsense-cli PRIVATE CTRSENSE_VERSION="${PROJECT_VERSION}")
# Issue 12: `plot` (cli_plot.cpp) paints through ctr_ui_export (PNG, SVG).
target_sources(ctrsense-cli PRIVATE cli/cli_plot.cpp)
target_link_libraries(ctrsense-cli PRIVATE ctr::ui_export)
ctrsense_target_defaults(ctrsense-cli)
# Issue 12: the PDF report command (cli_report.cpp).
target_sources(ctrsense-cli PRIVATE cli/cli_report.cpp)
target_link_libraries(ctrsense-cli PRIVATE ctr::ui_export)

# The estimator pipeline (worker thread, latest-value slot) and the GUI.
add_subdirectory(pipeline)
add_subdirectory(gui)
