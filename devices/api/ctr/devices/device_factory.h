#pragma once
/// The root object of a device plugin: a factory, so that one plugin can make several devices
/// (a lab may run two drives). A plugin class derives from QObject and DeviceFactory, declares
///
///     Q_PLUGIN_METADATA(IID "org.ctrsense.DeviceFactory/2" FILE "<kind>.json")
///     Q_INTERFACES(ctr::devices::DeviceFactory)
///
/// and its JSON file holds {"kind": "...", "apiVersion": 2, "displayName": "...",
/// "description": "..."}, and "kinds": ["sensor" | "drive" | "tracker", ...] when a device cannot
/// be made with the default settings (a setting without a default, the Net F/T's address), so
/// that `ctrsense-cli devices` can still say what its devices are. DeviceRegistry reads that metadata before it loads the library and
/// loads only plugins whose IID and apiVersion match this build.
///
/// A factory describes its settings (settingsSchema(): names, types, units, ranges, defaults)
/// and the URI schemes it answers to (uriSchemes()); that one description parses device URIs
/// (ctr/devices/device_uri.h), checks rig files' devices and builds the GUI's settings form.

#include <QJsonObject>
#include <QString>
#include <QStringList>
#include <QtPlugin>

#include <stdexcept>
#include <string>

#include "ctr/devices/device.h"
#include "ctr/devices/export.h"
#include "ctr/devices/settings_schema.h"

namespace ctr::devices {

/// Version of the device API (device.h, this header). Bump it, and the IID's "/N", together
/// whenever a change breaks plugins built against the previous headers.
/// 2: settingsSchema(), uriSchemes(), probe() (the rig, issue 9).
inline constexpr int kDeviceApiVersion = 2;
inline constexpr char kDeviceFactoryIid[] = "org.ctrsense.DeviceFactory/2";

/// Whether a device's hardware is there, as far as a plugin can tell without starting it.
enum class Presence {
    Yes,      ///< found (the device file exists and answers, the simulator)
    No,       ///< looked for and not found
    Unknown,  ///< cannot tell without starting it (a network sensor before it is asked)
};

/// "yes", "no", "unknown" (ctrsense-cli devices).
CTR_DEVICES_EXPORT const char* toString(Presence presence);

class CTR_DEVICES_EXPORT DeviceFactory {
public:
    /// A setting the factory cannot use. what() reads "<kind> settings: <field>: <reason>".
    class CTR_DEVICES_EXPORT SettingsError : public std::runtime_error {
    public:
        SettingsError(const std::string& kind, std::string field, const std::string& reason);
        ~SettingsError() override;
        const std::string& field() const { return m_field; }
        const std::string& reason() const { return m_reason; }

    private:
        std::string m_field, m_reason;
    };

    virtual ~DeviceFactory();

    /// Identifier, equal to the metadata's "kind" ("simulator", "jr3", ...).
    virtual QString kind() const = 0;
    virtual QString displayName() const = 0;
    /// The settings the factory understands (ctr/devices/settings_schema.h). Default: none.
    virtual SettingsSchema settingsSchema() const;
    /// The URI schemes that name this kind of device, the canonical one first (the simulator:
    /// "sim", "simulator"). Lower case. Default: {kind()}.
    virtual QStringList uriSchemes() const;
    /// Every setting that has a default, at its default: settingsSchema().defaults().
    QJsonObject defaultSettings() const;
    /// settingsSchema().validate(settings): the settings complete, defaults filled in. Throws
    /// SettingsError naming the key and the reason.
    QJsonObject validateSettings(const QJsonObject& settings) const;
    /// Whether the hardware that `settings` name is present, without starting a device (no
    /// thread, no stream; it may open and close a device file). Throws SettingsError for
    /// settings create() would refuse. Default: Unknown.
    virtual Presence probe(const QJsonObject& settings) const;
    /// Makes a stopped device. The caller owns it (through `parent`, or delete it / hold it in a
    /// std::unique_ptr when parent is null). Throws SettingsError naming the field for a setting
    /// that is unknown, of the wrong type or out of range, or a file it cannot read.
    virtual Device* create(const QJsonObject& settings, QObject* parent = nullptr) const = 0;
};

}  // namespace ctr::devices

#define CTR_DEVICE_FACTORY_IID "org.ctrsense.DeviceFactory/2"
Q_DECLARE_INTERFACE(ctr::devices::DeviceFactory, CTR_DEVICE_FACTORY_IID)
