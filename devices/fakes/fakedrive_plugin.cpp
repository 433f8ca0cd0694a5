// The fake drive's Qt plugin: only the root object. Everything it makes lives in
// ctr_device_fakes (fake_drive_device.cpp), which the tests link directly.
#include "ctr/devices/fake_drive_device.h"

namespace ctr::devices {

class FakeDrivePlugin : public FakeDriveFactory {
    Q_OBJECT
    Q_PLUGIN_METADATA(IID "org.ctrsense.DeviceFactory/2" FILE "fakedrive.json")
    Q_INTERFACES(ctr::devices::DeviceFactory)
};

}  // namespace ctr::devices

#include "fakedrive_plugin.moc"
