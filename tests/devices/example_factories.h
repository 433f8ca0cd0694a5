#pragma once
// Test-only factories whose schemas are shaped like the JR3, ATI Net F/T and GRBL plugins' (a
// URI path, a mandatory host with a port, a checked text), fixtures for the device-URI parser
// that stay fixed while the plugins' own schemas grow (those are tested by each plugin's tests:
// tst_jr3_device, tst_netft_device, tst_grbl_device). They make no devices. Shared by
// tests/devices and tests/fuzz/fuzz_device_uri.
#include <QJsonObject>
#include <QStringList>

#include "ctr/devices/device_factory.h"
#include "ctr/devices/device_registry.h"
#include "ctr/devices/grbl_axis_map.h"
#include "ctr/devices/settings_schema.h"

namespace ctr::test {

class ExampleFactory : public devices::DeviceFactory {
public:
    ExampleFactory(QString kind, QStringList schemes, devices::SettingsSchema schema)
        : m_kind(std::move(kind)), m_schemes(std::move(schemes)), m_schema(std::move(schema)) {}
    QString kind() const override { return m_kind; }
    QString displayName() const override { return QStringLiteral("Example ") + m_kind; }
    devices::SettingsSchema settingsSchema() const override { return m_schema; }
    QStringList uriSchemes() const override { return m_schemes; }
    devices::Device* create(const QJsonObject&, QObject*) const override { return nullptr; }

private:
    QString m_kind;
    QStringList m_schemes;
    devices::SettingsSchema m_schema;
};

/// jr3:///dev/jr3?channel=0&filter=1&rate_hz=8000&ioctl_version=new&left_handed=0
inline ExampleFactory jr3Factory() {
    using S = devices::SettingSpec;
    return ExampleFactory(
        QStringLiteral("jr3"), {QStringLiteral("jr3")},
        devices::SettingsSchema(
            QStringLiteral("jr3"),
            {S::text("device", "/dev/jr3", "the jr3pci driver's character device")
                 .inUri(devices::UriPart::Path),
             S::integer("channel", {}, 0, 3, 0, "sensor channel of the board"),
             S::integer("filter", {}, 0, 6, 0, "0: unfiltered; 1..6: the DSP's low-passes"),
             S::real("rate_hz", "Hz", 1, 8000, 8000, "read rate"),
             S::choice("ioctl_version", {"new", "old"}, "new", "driver header numbering"),
             S::boolean("left_handed", false, "negate x and mx (left-handed sensor frame)")}));
}

/// netft://192.168.1.1:49152?counts_per_force=1000000&counts_per_torque=1000000
inline ExampleFactory netftFactory() {
    using S = devices::SettingSpec;
    return ExampleFactory(
        QStringLiteral("netft"), {QStringLiteral("netft")},
        devices::SettingsSchema(
            QStringLiteral("netft"),
            {S::text("address", {}, "the sensor's IP address")
                 .inUri(devices::UriPart::Host)
                 .mandatory(),
             S::integer("port", {}, 1, 65535, 49152, "RDT UDP port").inUri(devices::UriPart::Port),
             S::real("counts_per_force", "1/N", 1, 1e9, 1e6, "counts per newton"),
             S::real("counts_per_torque", "1/(N·m)", 1, 1e9, 1e6, "counts per newton-metre"),
             S::real("rate_hz", "Hz", 1, 7000, 1000, "RDT output rate set on the sensor")}));
}

/// grbl:///dev/ttyUSB0?baud=115200&map=X:alpha_1,Y:alpha_2,Z:beta_2
inline ExampleFactory grblFactory() {
    using S = devices::SettingSpec;
    const auto mapRule = [](const QString& text) -> std::string {
        try {
            devices::GrblAxisMap::parse(text.toStdString());
            return {};
        } catch (const devices::GrblAxisMap::Error& e) {
            return e.reason();
        }
    };
    return ExampleFactory(
        QStringLiteral("grbl"), {QStringLiteral("grbl")},
        devices::SettingsSchema(
            QStringLiteral("grbl"),
            {S::text("serial_port", "/dev/ttyUSB0", "the controller's serial port")
                 .inUri(devices::UriPart::Path),
             S::integer("baud", "Bd", 1200, 2000000, 115200, "serial speed (8N1)"),
             S::text("map", "X:alpha_1,Y:alpha_2", "axis map AXIS:DOF[:SCALE[:OFFSET]],...")
                 .checkedBy(mapRule),
             S::real("status_rate_hz", "Hz", 1, 50, 10, "status polls per second")}));
}

/// The simulator's factory and the three above, registered in `registry`. The factories live
/// as long as the returned holder.
struct ExampleRegistry {
    ExampleFactory jr3 = jr3Factory();
    ExampleFactory netft = netftFactory();
    ExampleFactory grbl = grblFactory();
    void registerAll(devices::DeviceRegistry& registry) {
        registry.registerFactory(&jr3);
        registry.registerFactory(&netft);
        registry.registerFactory(&grbl);
    }
};

}  // namespace ctr::test
