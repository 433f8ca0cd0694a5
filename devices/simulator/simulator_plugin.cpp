// The simulator's Qt plugin: only the root object. Everything it makes lives in
// ctr_device_simulator (simulator_device.cpp), which the tests link directly.
#include "ctr/devices/simulator_device.h"

namespace ctr::devices {

class SimulatorPlugin : public SimulatorFactory {
    Q_OBJECT
    Q_PLUGIN_METADATA(IID "org.ctrsense.DeviceFactory/2" FILE "simulator.json")
    Q_INTERFACES(ctr::devices::DeviceFactory)
};

}  // namespace ctr::devices

#include "simulator_plugin.moc"
