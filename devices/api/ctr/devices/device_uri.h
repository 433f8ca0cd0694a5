#pragma once
/// Device URIs: one line that names a device and its settings, for `--source`, rig files and
/// the GUI. `scheme://host:port/path?key=value&...`; the scheme picks the factory
/// (DeviceFactory::uriSchemes()), and the host, port, path and query keys become the factory's
/// settings through its SettingsSchema (ctr/devices/settings_schema.h):
///
///     sim://?rate_hz=8000&tip_mass_kg=0.015
///     jr3:///dev/jr3?channel=0&filter=1&rate_hz=8000&ioctl_version=2&left_handed=0
///     netft://192.168.1.1:49152?counts_per_force=1000000&counts_per_torque=1000000
///     grbl:///dev/ttyUSB0?baud=115200&map=X:alpha_1,Y:alpha_2,Z:beta_2
///
/// Syntax (RFC 3986's, narrowed):
/// - scheme: a letter, then letters, digits, '+', '-', '.'; case-insensitive (read as lower
///   case); then "://" (required: `sim://`, never `sim:`);
/// - host: a name or IPv4 address (unreserved characters, sub-delimiters, percent-encoded
///   bytes), or an IPv6 address in brackets (`[fe80::1]`, the value without them); given only
///   to a schema with a Host setting. No user name or password (`user@host` is refused);
/// - port: decimal digits after the host, to a schema with a Port setting;
/// - path: from the first '/' after the authority (`jr3:///dev/jr3` has host "" and path
///   "/dev/jr3"), to a schema with a Path setting; a lone "/" is ignored by a schema without;
/// - query: `key=value` items separated by '&'; each key is a setting of the schema that is not
///   a URI part, given at most once; '+' is a plus sign, not a space; values are read by the
///   spec's type (SettingsSchema::valueFromText: bools as 0/1/true/false, numbers strictly);
/// - no fragment ('#'); no raw space or control character (percent-encode them); percent-
///   encoded bytes must form UTF-8 and must not be NUL.
/// Settings that the URI does not give take their defaults; the result is checked by
/// SettingsSchema::validate().

#include <QJsonObject>
#include <QList>
#include <QString>

#include <stdexcept>
#include <string>
#include <utility>

#include "ctr/devices/device_factory.h"
#include "ctr/devices/device_registry.h"
#include "ctr/devices/export.h"
#include "ctr/devices/settings_schema.h"

namespace ctr::devices {

/// A device URI that cannot be used. what() reads "device URI '<uri>': <part>: <reason>", the
/// URI as a short escaped excerpt (ctr::quoteExcerpt), user text in the reason likewise.
class CTR_DEVICES_EXPORT DeviceUriError : public std::runtime_error {
public:
    DeviceUriError(const QString& uri, std::string part, std::string reason);
    ~DeviceUriError() override;
    /// Where the URI is wrong: "scheme", "userinfo", "host", "port", "path", "query" (an item's
    /// syntax), "fragment", "uri" (the "://"), or "query.<key>" for a query key's value (the key
    /// itself quoted when it is not plain text).
    const std::string& part() const { return m_part; }
    const std::string& reason() const { return m_reason; }

private:
    std::string m_part, m_reason;
};

/// A URI split into its parts and percent-decoded, before any factory is asked.
struct CTR_DEVICES_EXPORT DeviceUriParts {
    QString scheme;  ///< lower case
    QString host;    ///< empty if none; an IPv6 address without its brackets
    QString port;    ///< the port's digits, empty if none
    bool hasPort = false;
    QString path;                              ///< empty, or starts with '/'
    QList<std::pair<QString, QString>> query;  ///< in the URI's order, repeats kept
};

/// Splits and decodes `uri` by the syntax above; no factory is asked, so a rig file's URIs can
/// be checked without their plugins. Throws DeviceUriError naming the part.
CTR_DEVICES_EXPORT DeviceUriParts splitDeviceUri(const QString& uri);

/// The complete settings (defaults filled in, validated) that `parts` give for `schema`.
/// `uri` is quoted in messages. Throws DeviceUriError naming the part: a host, port or path
/// the schema has no setting for, a query key it does not know, one that is a URI part's
/// setting, one given twice, a value its type cannot read, or any SettingsError of
/// SettingsSchema::validate() (its key mapped back to the part it came from).
CTR_DEVICES_EXPORT QJsonObject settingsFromUri(const DeviceUriParts& parts,
                                               const SettingsSchema& schema, const QString& uri);

/// The factory whose uriSchemes() holds `scheme` (lower case), the first registered if several
/// do, or null.
CTR_DEVICES_EXPORT DeviceFactory* factoryForScheme(const DeviceRegistry& registry,
                                                   const QString& scheme);

/// A URI resolved against the plugins.
struct CTR_DEVICES_EXPORT ResolvedDeviceUri {
    DeviceFactory* factory = nullptr;  ///< owned by the registry
    QString scheme;                    ///< as written (lower case)
    QJsonObject settings;              ///< complete, for factory->create()
};

/// splitDeviceUri, factoryForScheme, settingsFromUri. Throws DeviceUriError ("scheme: unknown
/// 'foo' (known: ...)" when no factory takes the scheme).
CTR_DEVICES_EXPORT ResolvedDeviceUri parseDeviceUri(const QString& uri,
                                                    const DeviceRegistry& registry);
/// The settings `uri` gives for `factory`; its scheme must be one of factory.uriSchemes().
/// Throws DeviceUriError.
CTR_DEVICES_EXPORT QJsonObject parseDeviceUri(const QString& uri, const DeviceFactory& factory);

/// The canonical URI of `settings`: the scheme `scheme`, the host (an IPv6 address in
/// brackets), port and path when the schema has them and they are not empty (the port only
/// after a host), then the query keys whose values differ from their defaults (required ones
/// always), in the schema's order; bytes outside the unreserved set and a few readable
/// delimiters (':', ',', '/', '@' in paths and values) percent-encoded, numbers in their
/// shortest exact form. parseDeviceUri() reads it back to the same settings, and writing those
/// again gives the same text. Throws DeviceFactory::SettingsError for settings validate()
/// refuses, or for a value a URI cannot hold: an empty host, port-without-host or path whose
/// default is not empty, or a path that does not start with '/'.
CTR_DEVICES_EXPORT QString deviceUri(const SettingsSchema& schema, const QString& scheme,
                                     const QJsonObject& settings);
/// deviceUri(factory.settingsSchema(), factory.uriSchemes().first(), settings).
CTR_DEVICES_EXPORT QString deviceUri(const DeviceFactory& factory, const QJsonObject& settings);

}  // namespace ctr::devices
