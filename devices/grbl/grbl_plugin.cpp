// The GRBL drive's Qt plugin: only the root object. Everything it makes lives in
// ctr_device_grbl (grbl_drive_device.cpp), which the tests link directly.
#include "ctr/devices/grbl_drive_device.h"

namespace ctr::devices {

class GrblPlugin : public GrblDriveFactory {
    Q_OBJECT
    Q_PLUGIN_METADATA(IID "org.ctrsense.DeviceFactory/2" FILE "grbl.json")
    Q_INTERFACES(ctr::devices::DeviceFactory)
};

}  // namespace ctr::devices

#include "grbl_plugin.moc"
