#include "ctr/devices/settings_schema.h"

#include <QRegularExpression>
#include <QSet>

#include <cmath>
#include <stdexcept>

#include "ctr/devices/device_factory.h"
#include "ctr/text.h"
#include "detail/number_text.h"

namespace ctr::devices {

namespace {

std::string utf8(const QString& s) {
    return s.toStdString();
}

/// A key as a message shows it: as is if it is short plain text (every schema name is), else a
/// quoted excerpt, so that a 100 KB key or one holding an escape sequence never reaches a
/// message whole or raw.
std::string keyText(const QString& key) {
    const std::string bytes = utf8(key);
    bool plain = !bytes.empty() && bytes.size() <= kExcerptBytes;
    for (const char c : bytes)
        plain = plain && ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
                          (c >= '0' && c <= '9') || c == '_' || c == '-');
    return plain ? bytes : quoteExcerpt(bytes);
}

std::string number(double x) {
    return detail::formatReadable(x);
}

/// A JSON value as a message quotes it.
std::string describe(const QJsonValue& v) {
    switch (v.type()) {
        case QJsonValue::Bool:
            return v.toBool() ? "true" : "false";
        case QJsonValue::Double:
            return number(v.toDouble());
        case QJsonValue::String:
            return quoteExcerpt(utf8(v.toString()));
        case QJsonValue::Null:
            return "null";
        case QJsonValue::Array:
            return "an array";
        case QJsonValue::Object:
            return "an object";
        case QJsonValue::Undefined:
            break;
    }
    return "nothing";
}

std::string withUnit(const std::string& value, const QString& unit) {
    return unit.isEmpty() ? value : value + " " + utf8(unit);
}

std::string rangeText(const SettingSpec& spec) {
    return withUnit(number(spec.min) + ".." + number(spec.max), spec.unit);
}

std::string choicesText(const QStringList& choices) {
    return utf8(choices.join(QStringLiteral(", ")));
}

[[noreturn]] void refuse(const QString& kind, const SettingSpec& spec, const std::string& reason) {
    throw DeviceFactory::SettingsError(utf8(kind), utf8(spec.name), reason);
}

[[noreturn]] void schemaBug(const QString& kind, const QString& name, const std::string& what) {
    throw std::logic_error(utf8(kind) + " settings schema: " + utf8(name) + ": " + what);
}

bool isSnakeCase(const QString& name) {
    static const QRegularExpression re(QStringLiteral("^[a-z][a-z0-9]*(_[a-z0-9]+)*$"));
    return re.match(name).hasMatch();
}

}  // namespace

const char* toString(SettingType type) {
    switch (type) {
        case SettingType::Bool:
            return "bool";
        case SettingType::Int:
            return "int";
        case SettingType::Double:
            return "double";
        case SettingType::String:
            return "string";
        case SettingType::Choice:
            return "choice";
    }
    return "unknown";
}

const char* toString(UriPart part) {
    switch (part) {
        case UriPart::None:
            return "query";
        case UriPart::Host:
            return "host";
        case UriPart::Port:
            return "port";
        case UriPart::Path:
            return "path";
    }
    return "unknown";
}

SettingSpec SettingSpec::boolean(QString name, bool defaultValue, QString description) {
    SettingSpec s;
    s.name = std::move(name);
    s.type = SettingType::Bool;
    s.defaultValue = defaultValue;
    s.description = std::move(description);
    return s;
}

SettingSpec SettingSpec::integer(QString name, QString unit, double min, double max,
                                 double defaultValue, QString description) {
    SettingSpec s;
    s.name = std::move(name);
    s.type = SettingType::Int;
    s.unit = std::move(unit);
    s.min = min;
    s.max = max;
    // Held as an integer (exact), as validate() returns Int values.
    s.defaultValue = static_cast<qint64>(defaultValue);
    if (static_cast<double>(s.defaultValue.toInteger()) != defaultValue)
        s.defaultValue = defaultValue;  // not whole: the constructor's check says so
    s.description = std::move(description);
    return s;
}

SettingSpec SettingSpec::real(QString name, QString unit, double min, double max,
                              double defaultValue, QString description) {
    SettingSpec s;
    s.name = std::move(name);
    s.type = SettingType::Double;
    s.unit = std::move(unit);
    s.min = min;
    s.max = max;
    s.defaultValue = defaultValue;
    s.description = std::move(description);
    return s;
}

SettingSpec SettingSpec::text(QString name, QString defaultValue, QString description) {
    SettingSpec s;
    s.name = std::move(name);
    s.type = SettingType::String;
    s.defaultValue = std::move(defaultValue);
    s.description = std::move(description);
    return s;
}

SettingSpec SettingSpec::choice(QString name, QStringList choices, QString defaultValue,
                                QString description) {
    SettingSpec s;
    s.name = std::move(name);
    s.type = SettingType::Choice;
    s.choices = std::move(choices);
    s.defaultValue = std::move(defaultValue);
    s.description = std::move(description);
    return s;
}

SettingSpec SettingSpec::inUri(UriPart part) const {
    SettingSpec s = *this;
    s.uriPart = part;
    return s;
}

SettingSpec SettingSpec::mandatory() const {
    SettingSpec s = *this;
    s.required = true;
    s.defaultValue = QJsonValue();
    return s;
}

SettingSpec SettingSpec::checkedBy(std::function<std::string(const QString&)> rule) const {
    SettingSpec s = *this;
    s.check = std::move(rule);
    return s;
}

SettingsSchema::SettingsSchema(QString kind, QList<SettingSpec> specs)
    : m_kind(std::move(kind)), m_specs(std::move(specs)) {
    QSet<QString> names;
    QSet<int> parts;
    for (const SettingSpec& s : m_specs) {
        if (!isSnakeCase(s.name)) schemaBug(m_kind, s.name, "name is not snake_case");
        if (names.contains(s.name)) schemaBug(m_kind, s.name, "name repeated");
        names.insert(s.name);
        if (s.uriPart != UriPart::None) {
            if (parts.contains(static_cast<int>(s.uriPart)))
                schemaBug(m_kind, s.name,
                          std::string("a second setting in the URI's ") + toString(s.uriPart));
            parts.insert(static_cast<int>(s.uriPart));
            const bool ok = s.uriPart == UriPart::Port ? s.type == SettingType::Int
                                                       : s.type == SettingType::String;
            if (!ok) schemaBug(m_kind, s.name, "wrong type for its URI part");
        }
        if (s.type == SettingType::Int || s.type == SettingType::Double) {
            if (!(s.min <= s.max) || std::isnan(s.min) || std::isnan(s.max))
                schemaBug(m_kind, s.name, "min > max");
            if (s.type == SettingType::Int &&
                (s.min < -kMaxExactInteger || s.max > kMaxExactInteger ||
                 s.min != std::floor(s.min) || s.max != std::floor(s.max)))
                schemaBug(m_kind, s.name, "an Int range must be whole numbers within +-2^53");
        }
        if (s.type == SettingType::Choice) {
            if (s.choices.isEmpty()) schemaBug(m_kind, s.name, "a Choice without choices");
            if (QSet<QString>(s.choices.begin(), s.choices.end()).size() != s.choices.size())
                schemaBug(m_kind, s.name, "a choice repeated");
        }
        if (s.required) {
            if (!s.defaultValue.isNull()) schemaBug(m_kind, s.name, "required with a default");
            continue;
        }
        // The default must pass the spec's own rules.
        try {
            QJsonObject one;
            one.insert(s.name, s.defaultValue);
            SettingsSchema single;
            single.m_kind = m_kind;
            single.m_specs = {s};
            single.validate(one);
        } catch (const DeviceFactory::SettingsError& e) {
            schemaBug(m_kind, s.name, std::string("default refused: ") + e.what());
        }
    }
}

const SettingSpec* SettingsSchema::find(const QString& name) const {
    for (const SettingSpec& s : m_specs)
        if (s.name == name) return &s;
    return nullptr;
}

const SettingSpec* SettingsSchema::findUriPart(UriPart part) const {
    if (part == UriPart::None) return nullptr;
    for (const SettingSpec& s : m_specs)
        if (s.uriPart == part) return &s;
    return nullptr;
}

QJsonObject SettingsSchema::defaults() const {
    QJsonObject out;
    for (const SettingSpec& s : m_specs)
        if (!s.required) out.insert(s.name, s.defaultValue);
    return out;
}

QJsonObject SettingsSchema::validate(const QJsonObject& settings) const {
    const std::string kind = utf8(m_kind);
    const auto fail = [this](const SettingSpec& s, const std::string& reason) {
        refuse(m_kind, s, reason);
    };
    for (auto it = settings.begin(); it != settings.end(); ++it) {
        if (find(it.key())) continue;
        QStringList known;
        for (const SettingSpec& s : m_specs) known << s.name;
        throw DeviceFactory::SettingsError(
            kind, keyText(it.key()),
            known.isEmpty() ? std::string("unknown setting (this device has no settings)")
                            : "unknown setting (known: " + choicesText(known) + ")");
    }

    QJsonObject out;
    for (const SettingSpec& s : m_specs) {
        const QJsonValue v = settings.value(s.name);
        if (v.isUndefined()) {
            if (s.required) fail(s, "missing (a required setting: " + utf8(s.description) + ")");
            out.insert(s.name, s.defaultValue);
            continue;
        }
        switch (s.type) {
            case SettingType::Bool:
                if (!v.isBool()) fail(s, "must be true or false, got " + describe(v));
                out.insert(s.name, v.toBool());
                break;
            case SettingType::Int: {
                if (!v.isDouble()) fail(s, "must be a whole number, got " + describe(v));
                const double x = v.toDouble();
                if (!std::isfinite(x)) fail(s, "must be finite, got " + number(x));
                if (x != std::floor(x)) fail(s, "must be a whole number, got " + number(x));
                const std::string range = "must be in " + rangeText(s) + ", got ";
                if (x < s.min || x > s.max) fail(s, range + number(x));
                // A JSON integer past 2^53 rounds to a double in range: compare it exactly.
                const qint64 i = v.toInteger(static_cast<qint64>(x));
                if (static_cast<double>(i) < s.min || static_cast<double>(i) > s.max ||
                    i < static_cast<qint64>(s.min) || i > static_cast<qint64>(s.max))
                    fail(s, range + detail::formatInt64(i));
                out.insert(s.name, i);
                break;
            }
            case SettingType::Double: {
                if (!v.isDouble()) fail(s, "must be a number, got " + describe(v));
                const double x = v.toDouble();
                if (!std::isfinite(x)) fail(s, "must be finite, got " + number(x));
                if (x < s.min || x > s.max)
                    fail(s, "must be in " + rangeText(s) + ", got " + withUnit(number(x), s.unit));
                out.insert(s.name, x);
                break;
            }
            case SettingType::String: {
                if (!v.isString()) fail(s, "must be a string, got " + describe(v));
                if (s.check) {
                    const std::string why = s.check(v.toString());
                    if (!why.empty()) fail(s, why);
                }
                out.insert(s.name, v.toString());
                break;
            }
            case SettingType::Choice:
                if (!v.isString() || !s.choices.contains(v.toString()))
                    fail(s, "must be one of " + choicesText(s.choices) + "; got " + describe(v));
                out.insert(s.name, v.toString());
                break;
        }
    }
    return out;
}

QJsonValue SettingsSchema::valueFromText(const SettingSpec& s, const QString& text) const {
    const std::string bytes = utf8(text);
    const auto numberFailure = [&](detail::NumberTextError e, const char* what) -> std::string {
        switch (e) {
            case detail::NumberTextError::Empty:
                return std::string("is empty (") + what + " expected)";
            case detail::NumberTextError::OutOfRange:
                return quoteExcerpt(bytes) + " is out of range";
            case detail::NumberTextError::NotFinite:
                return quoteExcerpt(bytes) + " is not a finite number";
            case detail::NumberTextError::NotANumber:
            case detail::NumberTextError::None:
                break;
        }
        return quoteExcerpt(bytes) + " is not " + what;
    };
    switch (s.type) {
        case SettingType::Bool:
            if (bytes == "1" || bytes == "true") return true;
            if (bytes == "0" || bytes == "false") return false;
            refuse(m_kind, s, "must be 0, 1, true or false, got " + quoteExcerpt(bytes));
        case SettingType::Int: {
            std::int64_t i = 0;
            const auto e = detail::parseInt64(bytes, i);
            if (e != detail::NumberTextError::None)
                refuse(m_kind, s, numberFailure(e, "a whole number"));
            return static_cast<qint64>(i);
        }
        case SettingType::Double: {
            double x = 0;
            const auto e = detail::parseDouble(bytes, x);
            if (e != detail::NumberTextError::None) refuse(m_kind, s, numberFailure(e, "a number"));
            return x;
        }
        case SettingType::String:
        case SettingType::Choice:
            break;
    }
    return text;
}

QString SettingsSchema::valueToText(const SettingSpec& s, const QJsonValue& value) {
    switch (s.type) {
        case SettingType::Bool:
            return value.toBool() ? QStringLiteral("1") : QStringLiteral("0");
        case SettingType::Int:
            return QString::fromStdString(detail::formatInt64(value.toInteger()));
        case SettingType::Double:
            return QString::fromStdString(detail::formatDouble(value.toDouble()));
        case SettingType::String:
        case SettingType::Choice:
            break;
    }
    return value.toString();
}

}  // namespace ctr::devices
