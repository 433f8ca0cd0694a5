# ctrsense: the operator GUI.
find_package(Qt6 6.4 REQUIRED COMPONENTS Core Gui Widgets)

# The settings file's reader and writer (gui_settings.h): Qt Core only, no widgets, so that a
# fuzz target can link it alone.
add_library(ctr_gui_settings STATIC gui_settings.h gui_settings.cpp)
add_library(ctr::gui_settings ALIAS ctr_gui_settings)
target_include_directories(ctr_gui_settings PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ctr_gui_settings PUBLIC ctr::core ctr::ui_common Qt6::Core)
ctrsense_target_defaults(ctr_gui_settings)

add_library(ctr_gui STATIC main_window.cpp device_settings_form.cpp run_stats.cpp session_dialogs.cpp session_evaluation.cpp
            sweep_dialog.cpp sweep_dialog.h
            # issue 12: File > Export (3D view, whole window)
            export_dialogs.cpp export_dialogs.h
            ${PROJECT_SOURCE_DIR}/resources/ctrsense.qrc)
add_library(ctr::gui ALIAS ctr_gui)
set_target_properties(ctr_gui PROPERTIES AUTOMOC ON AUTORCC ON)
target_include_directories(ctr_gui PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ctr_gui PUBLIC ctr::core ctr::devices ctr::pipeline ctr::ui_view3d
                                     ctr::ui_widgets ctr::gui_settings Qt6::Widgets)
target_link_libraries(ctr_gui PUBLIC ctr::ui_export)  # issue 12: File > Export
ctrsense_target_defaults(ctr_gui)
# Issue 12: File > Export > Plots... (the plot export dialog).
target_sources(ctr_gui PRIVATE plot_export_dialog.h plot_export_dialog.cpp)

add_executable(ctrsense main.cpp)
target_link_libraries(ctrsense PRIVATE ctr::gui)
# In bin/, so that the device registry's <appDir>/../plugins is the build's plugins/ folder.
set_target_properties(ctrsense PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
# The plugins the default and example rigs use (resources/rigs/), built with the app.
add_dependencies(ctrsense ctrsense_device_simulator ctrsense_device_fakedrive
                 ctrsense_device_faketracker)
target_compile_definitions(ctrsense PRIVATE CTRSENSE_VERSION="${PROJECT_VERSION}")
ctrsense_target_defaults(ctrsense)
