// The ATI Net F/T's Qt plugin: only the root object. Everything it makes lives in
// ctr_device_netft (netft_device.cpp), which the tests link directly.
#include "ctr/devices/netft_device.h"

namespace ctr::devices {

class NetFtPlugin : public NetFtFactory {
    Q_OBJECT
    Q_PLUGIN_METADATA(IID "org.ctrsense.DeviceFactory/2" FILE "netft.json")
    Q_INTERFACES(ctr::devices::DeviceFactory)
};

}  // namespace ctr::devices

#include "netft_plugin.moc"
