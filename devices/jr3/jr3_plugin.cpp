// The JR3 PCI sensor's Qt plugin: only the root object. Everything it makes lives in
// ctr_device_jr3 (jr3_device.cpp), which the tests link directly.
#include "ctr/devices/jr3_device.h"

namespace ctr::devices {

class Jr3Plugin : public Jr3Factory {
    Q_OBJECT
    Q_PLUGIN_METADATA(IID "org.ctrsense.DeviceFactory/2" FILE "jr3.json")
    Q_INTERFACES(ctr::devices::DeviceFactory)
};

}  // namespace ctr::devices

#include "jr3_plugin.moc"
