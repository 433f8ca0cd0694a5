# devices/jr3/: the JR3 PCI force/torque sensor over the jr3pci-linux character device (issue 10).
#   ctr_jr3_protocol   the pure protocol library (C++20 and POSIX headers, no Qt): the ioctl
#                      numbers of both driver header versions, the open/ioctl/close seam and its
#                      libc backend, counts to N and N·m, the DSP error word, the filter
#                      cut-offs, and a reader.
#   ctr_device_jr3     the device (Jr3Device: the deadline-paced polling thread, flags, reconnect)
#                      and its factory (static; the tests link it and inject a fake seam)
#   ctrsense_device_jr3  its Qt plugin (the factory only), in ${PROJECT_BINARY_DIR}/plugins
ctrsense_protocol_library(jr3)

ctrsense_device_plugin(jr3 CLASS Jr3Plugin SOURCES jr3_device.cpp ctr/devices/jr3_device.h)
