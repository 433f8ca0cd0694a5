# devices/jr3/: the JR3 PCI force/torque sensor over the jr3pci-linux character device (issue 10).
#   ctr_jr3_protocol   the pure protocol library (C++20 and POSIX headers, no Qt): the ioctl
#                      numbers of both driver header versions, the open/ioctl/close seam and its
#                      libc backend, counts to N and N·m, the DSP error word, the filter
#                      cut-offs, and a reader.
#   ctr_device_jr3     the device (Jr3Device: the deadline-paced polling thread, flags, reconnect)
#                      and its factory (static; the tests link it and inject a fake seam)
#   ctrsense_device_jr3  its Qt plugin (the factory only), in ${PROJECT_BINARY_DIR}/plugins
ctrsense_protocol_library(jr3)

add_library(ctr_device_jr3 STATIC jr3_device.cpp ctr/devices/jr3_device.h)
add_library(ctr::device_jr3 ALIAS ctr_device_jr3)
target_include_directories(ctr_device_jr3 PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ctr_device_jr3 PUBLIC ctr::jr3_protocol ctr::devices ctr::core Qt6::Core)
set_target_properties(ctr_device_jr3 PROPERTIES AUTOMOC ON POSITION_INDEPENDENT_CODE ON)
ctrsense_target_defaults(ctr_device_jr3)

# Qt 6.4's qt_add_plugin drops sources given after CLASS_NAME: declare, then target_sources().
qt_add_plugin(ctrsense_device_jr3 SHARED CLASS_NAME Jr3Plugin)
target_sources(ctrsense_device_jr3 PRIVATE jr3_plugin.cpp jr3.json)
target_link_libraries(ctrsense_device_jr3 PRIVATE ctr::device_jr3)
set_target_properties(ctrsense_device_jr3 PROPERTIES
  AUTOMOC ON LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/plugins)
ctrsense_target_defaults(ctrsense_device_jr3)
