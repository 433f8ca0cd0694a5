// The session replay's Qt plugin: only the root object. Everything it makes lives in
// ctr_device_replay (replay_device.cpp), which the tests link directly.
#include "ctr/devices/replay_device.h"

namespace ctr::devices {

class ReplayPlugin : public ReplayFactory {
    Q_OBJECT
    Q_PLUGIN_METADATA(IID "org.ctrsense.DeviceFactory/2" FILE "replay.json")
    Q_INTERFACES(ctr::devices::DeviceFactory)
};

}  // namespace ctr::devices

#include "replay_plugin.moc"
