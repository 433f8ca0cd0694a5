// The fake tracker's Qt plugin: only the root object. Everything it makes lives in
// ctr_device_fakes (fake_tracker_device.cpp), which the tests link directly.
#include "ctr/devices/fake_tracker_device.h"

namespace ctr::devices {

class FakeTrackerPlugin : public FakeTrackerFactory {
    Q_OBJECT
    Q_PLUGIN_METADATA(IID "org.ctrsense.DeviceFactory/2" FILE "faketracker.json")
    Q_INTERFACES(ctr::devices::DeviceFactory)
};

}  // namespace ctr::devices

#include "faketracker_plugin.moc"
