# devices/netft/: the ATI Net F/T sensor (issue 10).
#   ctr_netft_protocol     the pure protocol library (C++20, std only, no Qt, no sockets): the RDT
#                          request and response over UDP 49152, counts to SI, the status word,
#                          the rdt_sequence tracker (loss, reordering, wrap, restart) and the
#                          READCALINFO request and answer over TCP 49151
#   ctr_device_netft       the device (NetFtDevice: POSIX sockets on its thread) and its factory;
#                          static and position-independent, the tests link it directly
#   ctrsense_device_netft  its Qt plugin (the factory only), kind "netft", scheme netft://, in
#                          ${PROJECT_BINARY_DIR}/plugins
ctrsense_protocol_library(netft)

add_library(ctr_device_netft STATIC netft_device.cpp ctr/devices/netft_device.h)
add_library(ctr::device_netft ALIAS ctr_device_netft)
target_include_directories(ctr_device_netft PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ctr_device_netft PUBLIC ctr::devices ctr::netft_protocol ctr::core Qt6::Core)
set_target_properties(ctr_device_netft PROPERTIES AUTOMOC ON POSITION_INDEPENDENT_CODE ON)
ctrsense_target_defaults(ctr_device_netft)

# Qt 6.4's qt_add_plugin drops sources given after CLASS_NAME: declare, then target_sources().
qt_add_plugin(ctrsense_device_netft SHARED CLASS_NAME NetFtPlugin)
target_sources(ctrsense_device_netft PRIVATE netft_plugin.cpp netft.json)
target_link_libraries(ctrsense_device_netft PRIVATE ctr::device_netft)
set_target_properties(ctrsense_device_netft PROPERTIES
  AUTOMOC ON LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/plugins)
ctrsense_target_defaults(ctrsense_device_netft)
