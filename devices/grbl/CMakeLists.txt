# devices/grbl/: the GRBL 1.1 stepper drive (issue 10).
#   ctr_grbl_protocol     the pure protocol library (C++20, std only, no Qt): line parser,
#                         position tracker, character-counting send window, command builders,
#                         error and alarm meanings
#   ctr_device_grbl       GrblDriveDevice (a ctr::devices::DriveDevice on a QSerialPort) and its
#                         factory (static; the tests link it directly)
#   ctrsense_device_grbl  its Qt plugin (kind "grbl", grbl://), in ${PROJECT_BINARY_DIR}/plugins
ctrsense_protocol_library(grbl)

find_package(Qt6 6.4 REQUIRED COMPONENTS Core SerialPort)

add_library(ctr_device_grbl STATIC
  grbl_drive_device.cpp
  ctr/devices/grbl_drive_device.h
)
add_library(ctr::device_grbl ALIAS ctr_device_grbl)
target_include_directories(ctr_device_grbl PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ctr_device_grbl PUBLIC ctr::devices ctr::grbl_protocol ctr::core Qt6::Core
                                      PRIVATE Qt6::SerialPort)
set_target_properties(ctr_device_grbl PROPERTIES AUTOMOC ON POSITION_INDEPENDENT_CODE ON)
ctrsense_target_defaults(ctr_device_grbl)

# Qt 6.4's qt_add_plugin drops sources given after CLASS_NAME: declare, then target_sources().
qt_add_plugin(ctrsense_device_grbl SHARED CLASS_NAME GrblPlugin)
target_sources(ctrsense_device_grbl PRIVATE grbl_plugin.cpp grbl.json)
target_link_libraries(ctrsense_device_grbl PRIVATE ctr::device_grbl)
set_target_properties(ctrsense_device_grbl PROPERTIES
  AUTOMOC ON LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/plugins)
ctrsense_target_defaults(ctrsense_device_grbl)
