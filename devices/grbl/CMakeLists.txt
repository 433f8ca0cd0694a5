# devices/grbl/: the GRBL 1.1 stepper drive (issue 10).
#   ctr_grbl_protocol     the pure protocol library (C++20, std only, no Qt): line parser,
#                         position tracker, character-counting send window, command builders,
#                         error and alarm meanings
#   ctr_device_grbl       GrblDriveDevice (a ctr::devices::DriveDevice on a QSerialPort) and its
#                         factory (static; the tests link it directly)
#   ctrsense_device_grbl  its Qt plugin (kind "grbl", grbl://), in ${PROJECT_BINARY_DIR}/plugins
ctrsense_protocol_library(grbl)

find_package(Qt6 6.4 REQUIRED COMPONENTS Core SerialPort)

ctrsense_device_plugin(grbl CLASS GrblPlugin
  SOURCES grbl_drive_device.cpp ctr/devices/grbl_drive_device.h PRIVATE_LIBS Qt6::SerialPort)
