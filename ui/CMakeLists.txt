# ctr_ui: Qt 6 drawing and widgets over ctr_core. Charts are painted with QPainter (no GPL chart
# library); the VTK 3D view comes with the operator application.
find_package(Qt6 6.4 REQUIRED COMPONENTS Core Gui)
add_library(ctr_ui STATIC chart/chart_painter.cpp)
add_library(ctr::ui ALIAS ctr_ui)
target_include_directories(ctr_ui PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ctr_ui PUBLIC ctr::core Qt6::Gui)
ctrsense_target_defaults(ctr_ui)
