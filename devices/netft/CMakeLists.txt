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

ctrsense_device_plugin(netft CLASS NetFtPlugin
  SOURCES netft_device.cpp ctr/devices/netft_device.h)
