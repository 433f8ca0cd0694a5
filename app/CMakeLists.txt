# ctrsense-cli: the headless tool over ctr_core; ctr_ui paints the accuracy study's PNG charts.
find_package(Qt6 6.4 REQUIRED COMPONENTS Core Gui)
add_executable(ctrsense-cli cli/main.cpp cli/cli.cpp cli/cli_model.cpp)
target_include_directories(ctrsense-cli PRIVATE cli)
target_link_libraries(ctrsense-cli PRIVATE ctr::core ctr::ui_chart Qt6::Gui)
target_compile_definitions(ctrsense-cli PRIVATE CTRSENSE_VERSION="${PROJECT_VERSION}")
ctrsense_target_defaults(ctrsense-cli)

# The estimator pipeline (worker thread, latest-value slot) and the GUI.
add_subdirectory(pipeline)
add_subdirectory(gui)
