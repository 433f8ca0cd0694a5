#pragma once
/// What a device plugin's settings are: one description per plugin that drives the three places
/// settings come from, so that their names, types, ranges and defaults are written once:
/// - device URIs (`sim://?rate_hz=8000`, ctr/devices/device_uri.h): the URI's host, port and
///   path and its query keys become settings through the schema;
/// - rig files (ctr/devices/rig.h): each device is given by such a URI;
/// - the GUI's settings form: a field per spec, with its label, unit, range, choices and
///   default.
///
/// Names are snake_case, in SI, with the unit in the name (`rate_hz`, `tip_mass_kg`,
/// `full_scale_force_n`); `unit` is the label the form shows next to the field ("Hz", "kg").
/// Settings are a QJsonObject whose values have the spec's JSON type: Bool a JSON bool, Int and
/// Double a JSON number (Int a whole number, exact up to 2^53), String and Choice a JSON string.

#include <QJsonObject>
#include <QJsonValue>
#include <QList>
#include <QString>
#include <QStringList>

#include <functional>
#include <limits>
#include <string>

#include "ctr/devices/export.h"

namespace ctr::devices {

enum class SettingType { Bool, Int, Double, String, Choice };

/// "bool", "int", "double", "string", "choice".
CTR_DEVICES_EXPORT const char* toString(SettingType type);

/// The part of a device URI a setting is written in, instead of a query key.
enum class UriPart {
    None,  ///< a query key `?<name>=<value>`
    Host,  ///< `scheme://<host>` (a String): a network address
    Port,  ///< `scheme://host:<port>` (an Int)
    Path,  ///< `scheme://<path>` (a String that starts with '/'): a device file
};

/// "query", "host", "port", "path".
CTR_DEVICES_EXPORT const char* toString(UriPart part);

/// Exact range of an Int setting: JSON numbers are doubles, exact up to 2^53.
inline constexpr double kMaxExactInteger = 9007199254740992.0;  // 2^53

/// One setting. Build it with the named constructors (boolean(), integer(), ...) and the
/// modifiers, e.g. `SettingSpec::integer("port", "", 1, 65535, 49152, "UDP port").inUri(
/// UriPart::Port)`.
struct CTR_DEVICES_EXPORT SettingSpec {
    QString name;  ///< snake_case, the unit in the name (`rate_hz`)
    SettingType type = SettingType::Double;
    QString unit;  ///< the label the form shows ("Hz", "N·m"); empty for none
    /// Inclusive range of an Int or Double (min <= value <= max); Int within +-2^53.
    double min = -std::numeric_limits<double>::max();
    double max = std::numeric_limits<double>::max();
    /// The value when the setting is not given, of the spec's JSON type. Null for a required
    /// setting.
    QJsonValue defaultValue;
    QStringList choices;  ///< a Choice's allowed values (snake_case), in the order to show
    QString description;  ///< one line for the form's tool tip and `ctrsense-cli devices`
    UriPart uriPart = UriPart::None;
    /// Must be given (there is no sensible default: a sensor's network address).
    bool required = false;
    /// A String's further rule (the GRBL axis map's syntax): returns the reason the value is
    /// refused, or an empty string. Called after the type check.
    std::function<std::string(const QString& value)> check;

    static SettingSpec boolean(QString name, bool defaultValue, QString description);
    static SettingSpec integer(QString name, QString unit, double min, double max,
                               double defaultValue, QString description);
    static SettingSpec real(QString name, QString unit, double min, double max, double defaultValue,
                            QString description);
    static SettingSpec text(QString name, QString defaultValue, QString description);
    static SettingSpec choice(QString name, QStringList choices, QString defaultValue,
                              QString description);

    /// This spec, written in URI part `part` instead of a query key.
    SettingSpec inUri(UriPart part) const;
    /// This spec without a default: it must be given.
    SettingSpec mandatory() const;
    /// This spec with a further rule for a String (see check).
    SettingSpec checkedBy(std::function<std::string(const QString&)> rule) const;
};

/// The settings of one device kind: an ordered list of specs (the form's order, the canonical
/// URI's query order).
class CTR_DEVICES_EXPORT SettingsSchema {
public:
    /// A schema of no settings (validate() refuses every key).
    SettingsSchema() = default;
    /// `kind` names the device kind in messages ("simulator settings: rate_hz: ..."). Throws
    /// std::logic_error for a schema that is itself wrong (a plugin bug): a name that is not
    /// snake_case or is repeated, a default of the wrong type or outside its range or choices,
    /// min > max, an Int range past +-2^53, a Choice without choices, two specs in one URI
    /// part, a Port that is not an Int or a Host / Path that is not a String.
    SettingsSchema(QString kind, QList<SettingSpec> specs);

    const QString& kind() const { return m_kind; }
    const QList<SettingSpec>& specs() const { return m_specs; }
    /// The spec named `name`, or null.
    const SettingSpec* find(const QString& name) const;
    /// The spec written in URI part `part` (not None), or null.
    const SettingSpec* findUriPart(UriPart part) const;

    /// Every setting that has a default, at its default (required ones are absent).
    QJsonObject defaults() const;

    /// Checks `settings` and returns them complete: every given value checked, every absent one
    /// at its default. Throws DeviceFactory::SettingsError (ctr/devices/device_factory.h) naming
    /// the key and the reason for an unknown key ("unknown setting (known: ...)"), a value of
    /// the wrong JSON type, an Int that is not a whole number, a number that is not finite or is
    /// outside min..max ("must be in 1..8000 Hz, got 9000"), a Choice not among its choices
    /// ("must be one of realtime, as_fast_as_possible; got 'fast'"), a String its check refuses,
    /// or a required setting that is absent. Unknown keys are reported first (the
    /// alphabetically first of them), then the specs in order. Values quoted from the input are
    /// short escaped excerpts (ctr::quoteExcerpt).
    QJsonObject validate(const QJsonObject& settings) const;

    /// The value that `text` (a URI's query value, host, port or path, percent-decoded) means
    /// for `spec`: Bool from 0 / 1 / true / false, Int and Double strictly by std::from_chars
    /// (the whole text, no white space, no '+', no NaN or infinity), String and Choice as they
    /// are. Only the syntax is checked here (validate() checks ranges and choices). Throws
    /// DeviceFactory::SettingsError naming spec.name ("'8k' is not a number").
    QJsonValue valueFromText(const SettingSpec& spec, const QString& text) const;
    /// The text valueFromText() reads back to `value` exactly: "1"/"0" for a Bool, the shortest
    /// exact decimal for a number (std::to_chars), a String or Choice as it is.
    static QString valueToText(const SettingSpec& spec, const QJsonValue& value);

private:
    QString m_kind;
    QList<SettingSpec> m_specs;
};

}  // namespace ctr::devices
