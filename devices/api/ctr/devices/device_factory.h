#pragma once
/// The root object of a device plugin: a factory, so that one plugin can make several devices
/// (a lab may run two drives). A plugin class derives from QObject and DeviceFactory, declares
///
///     Q_PLUGIN_METADATA(IID "org.ctrsense.DeviceFactory/1" FILE "<kind>.json")
///     Q_INTERFACES(ctr::devices::DeviceFactory)
///
/// and its JSON file holds {"kind": "...", "apiVersion": 1, "displayName": "...",
/// "description": "..."}. DeviceRegistry reads that metadata before it loads the library and
/// loads only plugins whose IID and apiVersion match this build.

#include <QJsonObject>
#include <QString>
#include <QtPlugin>

#include <stdexcept>
#include <string>

#include "ctr/devices/device.h"
#include "ctr/devices/export.h"

namespace ctr::devices {

/// Version of the device API (device.h, this header). Bump it, and the IID's "/N", together
/// whenever a change breaks plugins built against the previous headers.
inline constexpr int kDeviceApiVersion = 1;
inline constexpr char kDeviceFactoryIid[] = "org.ctrsense.DeviceFactory/1";

class CTR_DEVICES_EXPORT DeviceFactory {
public:
    /// A setting the factory cannot use. what() reads "<kind> settings: <field>: <reason>".
    class CTR_DEVICES_EXPORT SettingsError : public std::runtime_error {
    public:
        SettingsError(const std::string& kind, std::string field, const std::string& reason);
        ~SettingsError() override;
        const std::string& field() const { return m_field; }

    private:
        std::string m_field;
    };

    virtual ~DeviceFactory();

    /// Identifier, equal to the metadata's "kind" ("simulator", "jr3", ...).
    virtual QString kind() const = 0;
    virtual QString displayName() const = 0;
    /// The settings the factory understands, each with its default value.
    virtual QJsonObject defaultSettings() const { return {}; }
    /// Makes a stopped device. The caller owns it (through `parent`, or delete it / hold it in a
    /// std::unique_ptr when parent is null). Throws SettingsError naming the field for a setting
    /// that is unknown, of the wrong type or out of range, or a file it cannot read.
    virtual Device* create(const QJsonObject& settings, QObject* parent = nullptr) const = 0;
};

}  // namespace ctr::devices

#define CTR_DEVICE_FACTORY_IID "org.ctrsense.DeviceFactory/1"
Q_DECLARE_INTERFACE(ctr::devices::DeviceFactory, CTR_DEVICE_FACTORY_IID)
