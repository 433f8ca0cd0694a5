#include "ctr/devices/device_uri.h"

#include <QSet>
#include <QStringDecoder>

#include <string_view>

#include "ctr/text.h"

namespace ctr::devices {

namespace {

/// Longest excerpt of the URI a message quotes: the examples above are under 80 bytes.
constexpr std::size_t kUriExcerptBytes = 80;

std::string utf8(const QString& s) {
    return s.toStdString();
}

/// A key as a message shows it (see SettingsSchema's messages): plain short keys as they are.
std::string keyText(const QString& key) {
    const std::string bytes = utf8(key);
    bool plain = !bytes.empty() && bytes.size() <= kExcerptBytes;
    for (const char c : bytes)
        plain = plain && ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
                          (c >= '0' && c <= '9') || c == '_' || c == '-');
    return plain ? bytes : quoteExcerpt(bytes);
}

std::string queryPart(const QString& key) {
    return "query." + keyText(key);
}

bool isAlpha(char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z');
}
bool isDigit(char c) {
    return c >= '0' && c <= '9';
}
bool isHex(char c) {
    return isDigit(c) || (c >= 'a' && c <= 'f') || (c >= 'A' && c <= 'F');
}
bool isUnreserved(char c) {
    return isAlpha(c) || isDigit(c) || c == '-' || c == '.' || c == '_' || c == '~';
}
bool isSubDelim(char c) {
    return std::string_view("!$&'()*+,;=").find(c) != std::string_view::npos;
}
int hexValue(char c) {
    if (isDigit(c)) return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    return c - 'A' + 10;
}

/// Splits and decodes one URI; every failure names the part.
class Splitter {
public:
    explicit Splitter(const QString& uri) : m_uri(uri), m_bytes(uri.toUtf8().toStdString()) {}

    [[noreturn]] void fail(const std::string& part, const std::string& reason) const {
        throw DeviceUriError(m_uri, part, reason);
    }

    /// Percent-decodes `raw` (one part, or one key or value) to text.
    QString decode(std::string_view raw, const std::string& part) const {
        std::string bytes;
        bytes.reserve(raw.size());
        for (std::size_t i = 0; i < raw.size(); ++i) {
            if (raw[i] != '%') {
                bytes += raw[i];
                continue;
            }
            if (i + 2 >= raw.size() || !isHex(raw[i + 1]) || !isHex(raw[i + 2]))
                fail(part, "bad percent-encoding " + quoteExcerpt(raw.substr(i, 3)) +
                               " ('%' and two hex digits)");
            const char byte = static_cast<char>(hexValue(raw[i + 1]) * 16 + hexValue(raw[i + 2]));
            if (byte == '\0') fail(part, "a NUL byte (%00)");
            bytes += byte;
            i += 2;
        }
        QStringDecoder decoder(QStringDecoder::Utf8, QStringDecoder::Flag::Stateless);
        QString text = decoder(QByteArrayView(bytes.data(), static_cast<qsizetype>(bytes.size())));
        if (decoder.hasError())
            fail(part, "percent-encoded bytes are not UTF-8: " + quoteExcerpt(raw));
        return text;
    }

    DeviceUriParts split() const {
        const std::string_view s = m_bytes;
        for (std::size_t i = 0; i < s.size(); ++i) {
            const auto c = static_cast<unsigned char>(s[i]);
            if (c <= 0x20 || c == 0x7f)
                fail("uri", "a raw space or control character " + quoteExcerpt(s.substr(i, 1)) +
                                " at byte " + std::to_string(i + 1) + " (percent-encode it)");
        }
        DeviceUriParts parts;

        // scheme "://"
        const std::size_t colon = s.find(':');
        if (colon == std::string_view::npos || colon == 0) {
            fail("scheme", s.empty() ? "missing (the URI is empty; e.g. sim://)"
                                     : "missing (a device URI starts with scheme://, e.g. sim://)");
        }
        const std::string_view scheme = s.substr(0, colon);
        bool schemeOk = isAlpha(scheme[0]);
        for (const char c : scheme)
            schemeOk = schemeOk && (isAlpha(c) || isDigit(c) || c == '+' || c == '-' || c == '.');
        if (!schemeOk)
            fail("scheme", quoteExcerpt(scheme) +
                               " is not a scheme (a letter, then letters, digits, '+', '-', '.')");
        parts.scheme = QString::fromStdString(std::string(scheme)).toLower();
        if (s.substr(colon + 1, 2) != "//")
            fail("uri", "'//' expected after " + quoteExcerpt(s.substr(0, colon + 1)) + " (e.g. " +
                            utf8(parts.scheme) + "://)");

        // Fragment: refused wherever it starts (it would hold nothing a device uses).
        std::size_t end = s.size();
        if (const std::size_t hash = s.find('#', colon + 3); hash != std::string_view::npos) {
            fail("fragment", "not supported: " + quoteExcerpt(s.substr(hash)));
        }

        // Authority: up to the path or the query.
        const std::size_t authorityStart = colon + 3;
        std::size_t authorityEnd = s.find_first_of("/?", authorityStart);
        if (authorityEnd == std::string_view::npos) authorityEnd = end;
        splitAuthority(s.substr(authorityStart, authorityEnd - authorityStart), parts);

        // Path: up to the query.
        std::size_t queryStart = s.find('?', authorityEnd);
        const std::size_t pathEnd = queryStart == std::string_view::npos ? end : queryStart;
        parts.path = decode(s.substr(authorityEnd, pathEnd - authorityEnd), "path");

        if (queryStart != std::string_view::npos)
            splitQuery(s.substr(queryStart + 1, end - queryStart - 1), parts);
        return parts;
    }

private:
    void splitAuthority(std::string_view a, DeviceUriParts& parts) const {
        if (a.find('@') != std::string_view::npos)
            fail("userinfo", "not supported (no user name or password in a device URI): " +
                                 quoteExcerpt(a.substr(0, a.find('@') + 1)));
        std::string_view host = a;
        std::string_view port;
        bool hasPort = false;
        if (!a.empty() && a.front() == '[') {
            const std::size_t close = a.find(']');
            if (close == std::string_view::npos)
                fail("host", "IPv6 address without its closing ']': " + quoteExcerpt(a));
            const std::string_view inside = a.substr(1, close - 1);
            bool ok = !inside.empty() && inside.find(':') != std::string_view::npos;
            for (const char c : inside) ok = ok && (isHex(c) || c == ':' || c == '.');
            if (!ok) fail("host", quoteExcerpt(a.substr(0, close + 1)) + " is not an IPv6 address");
            const std::string_view rest = a.substr(close + 1);
            if (!rest.empty() && rest.front() != ':')
                fail("host", "unexpected " + quoteExcerpt(rest) + " after the IPv6 address");
            if (!rest.empty()) {
                hasPort = true;
                port = rest.substr(1);
            }
            parts.host = QString::fromLatin1(inside.data(), static_cast<qsizetype>(inside.size()));
        } else {
            if (const std::size_t c = a.rfind(':'); c != std::string_view::npos) {
                host = a.substr(0, c);
                port = a.substr(c + 1);
                hasPort = true;
            }
            for (std::size_t i = 0; i < host.size(); ++i) {
                const char c = host[i];
                if (!(isUnreserved(c) || isSubDelim(c) || c == '%'))
                    fail("host", "character " + quoteExcerpt(host.substr(i, 1)) +
                                     " is not allowed in a host name (percent-encode it)");
            }
            parts.host = decode(host, "host");
        }
        if (hasPort) {
            if (port.empty()) fail("port", "empty (digits expected after ':')");
            for (const char c : port)
                if (!isDigit(c)) fail("port", quoteExcerpt(port) + " is not a number");
            if (host.empty()) fail("host", "missing before the port");
            parts.hasPort = true;
            parts.port = QString::fromLatin1(port.data(), static_cast<qsizetype>(port.size()));
        }
    }

    void splitQuery(std::string_view q, DeviceUriParts& parts) const {
        if (q.empty()) return;  // "sim://?" is "sim://"
        std::size_t start = 0;
        for (std::size_t item = 1;; ++item) {
            const std::size_t amp = q.find('&', start);
            const std::string_view text = q.substr(
                start, amp == std::string_view::npos ? std::string_view::npos : amp - start);
            const std::string where = "item " + std::to_string(item);
            if (text.empty()) fail("query", where + " is empty (a stray '&')");
            const std::size_t eq = text.find('=');
            if (eq == std::string_view::npos)
                fail("query", where + " " + quoteExcerpt(text) + " has no '=' (key=value)");
            if (eq == 0) fail("query", where + " " + quoteExcerpt(text) + " has no key");
            const QString key = decode(text.substr(0, eq), "query");
            const QString value = decode(text.substr(eq + 1), queryPart(key));
            parts.query.append({key, value});
            if (amp == std::string_view::npos) break;
            start = amp + 1;
        }
    }

    const QString& m_uri;
    const std::string m_bytes;
};

/// The part a setting comes from, for messages.
std::string partOf(const SettingsSchema& schema, const QString& name) {
    const SettingSpec* spec = schema.find(name);
    if (spec && spec->uriPart != UriPart::None) return toString(spec->uriPart);
    return queryPart(name);
}

/// Percent-encodes `text`'s UTF-8 bytes except unreserved characters and those in `keep`.
QString encode(const QString& text, std::string_view keep) {
    static constexpr char kHex[] = "0123456789ABCDEF";
    const QByteArray bytes = text.toUtf8();
    QString out;
    out.reserve(bytes.size());
    for (const char ch : bytes) {
        if (isUnreserved(ch) || (ch != '\0' && keep.find(ch) != std::string_view::npos)) {
            out += QLatin1Char(ch);
        } else {
            const auto c = static_cast<unsigned char>(ch);
            out += QLatin1Char('%');
            out += QLatin1Char(kHex[c >> 4]);
            out += QLatin1Char(kHex[c & 0xf]);
        }
    }
    return out;
}

bool isIpv6Literal(const QString& host) {
    if (!host.contains(QLatin1Char(':'))) return false;
    for (const QChar c : host) {
        const char l = c.toLatin1();
        if (c.unicode() > 0x7f || !(isHex(l) || l == ':' || l == '.')) return false;
    }
    return true;
}

QStringList knownSchemes(const DeviceRegistry& registry) {
    QStringList out;
    for (const FactoryInfo& f : registry.factories()) out << f.factory->uriSchemes();
    return out;
}

}  // namespace

DeviceUriError::DeviceUriError(const QString& uri, std::string part, std::string reason)
    : std::runtime_error("device URI " + quoteExcerpt(utf8(uri), kUriExcerptBytes) + ": " + part +
                         ": " + reason),
      m_part(std::move(part)),
      m_reason(std::move(reason)) {}

DeviceUriError::~DeviceUriError() = default;

DeviceUriParts splitDeviceUri(const QString& uri) {
    return Splitter(uri).split();
}

QJsonObject settingsFromUri(const DeviceUriParts& parts, const SettingsSchema& schema,
                            const QString& uri) {
    const auto fail = [&uri](const std::string& part, const std::string& reason) {
        throw DeviceUriError(uri, part, reason);
    };
    const std::string scheme = utf8(parts.scheme);
    QJsonObject settings;
    // One URI part into its setting, read by the spec's type.
    const auto take = [&](UriPart part, const QString& text) {
        const SettingSpec* spec = schema.findUriPart(part);
        try {
            settings.insert(spec->name, schema.valueFromText(*spec, text));
        } catch (const DeviceFactory::SettingsError& e) {
            fail(toString(part), e.reason());
        }
    };

    if (!parts.host.isEmpty()) {
        if (!schema.findUriPart(UriPart::Host)) {
            std::string reason = scheme + " takes no host, got " + quoteExcerpt(utf8(parts.host));
            if (schema.findUriPart(UriPart::Path))
                reason +=
                    " (a path after an empty host takes three slashes: " + scheme + ":///dev/...)";
            fail("host", reason);
        }
        take(UriPart::Host, parts.host);
    }
    if (parts.hasPort) {
        if (!schema.findUriPart(UriPart::Port)) fail("port", scheme + " takes no port");
        take(UriPart::Port, parts.port);
    }
    if (!parts.path.isEmpty()) {
        if (schema.findUriPart(UriPart::Path))
            take(UriPart::Path, parts.path);
        else if (parts.path != QLatin1String("/"))
            fail("path", scheme + " takes no path, got " + quoteExcerpt(utf8(parts.path)));
    }

    QSet<QString> seen;
    for (const auto& [key, value] : parts.query) {
        const SettingSpec* spec = schema.find(key);
        if (!spec) {
            QStringList known;
            for (const SettingSpec& s : schema.specs())
                if (s.uriPart == UriPart::None) known << s.name;
            fail(queryPart(key), known.isEmpty()
                                     ? "unknown setting (" + scheme + " takes no query keys)"
                                     : "unknown setting (known: " + utf8(known.join(", ")) + ")");
        }
        if (spec->uriPart != UriPart::None)
            fail(queryPart(key), std::string("is given by the URI's ") + toString(spec->uriPart) +
                                     ", not as a query key");
        if (seen.contains(key)) fail(queryPart(key), "given twice");
        seen.insert(key);
        try {
            settings.insert(key, schema.valueFromText(*spec, value));
        } catch (const DeviceFactory::SettingsError& e) {
            fail(queryPart(key), e.reason());
        }
    }

    try {
        return schema.validate(settings);
    } catch (const DeviceFactory::SettingsError& e) {
        fail(partOf(schema, QString::fromStdString(e.field())), e.reason());
    }
    return {};  // not reached
}

DeviceFactory* factoryForScheme(const DeviceRegistry& registry, const QString& scheme) {
    for (const FactoryInfo& f : registry.factories())
        if (f.factory->uriSchemes().contains(scheme)) return f.factory;
    return nullptr;
}

ResolvedDeviceUri parseDeviceUri(const QString& uri, const DeviceRegistry& registry) {
    const DeviceUriParts parts = splitDeviceUri(uri);
    ResolvedDeviceUri out;
    out.scheme = parts.scheme;
    out.factory = factoryForScheme(registry, parts.scheme);
    if (!out.factory) {
        const QStringList known = knownSchemes(registry);
        throw DeviceUriError(uri, "scheme",
                             "unknown " + quoteExcerpt(utf8(parts.scheme)) +
                                 (known.isEmpty() ? std::string(" (no device plugins found)")
                                                  : " (known: " + utf8(known.join(", ")) + ")"));
    }
    out.settings = settingsFromUri(parts, out.factory->settingsSchema(), uri);
    return out;
}

QJsonObject parseDeviceUri(const QString& uri, const DeviceFactory& factory) {
    const DeviceUriParts parts = splitDeviceUri(uri);
    const QStringList schemes = factory.uriSchemes();
    if (!schemes.contains(parts.scheme))
        throw DeviceUriError(uri, "scheme",
                             quoteExcerpt(utf8(parts.scheme)) + " is not a scheme of " +
                                 utf8(factory.kind()) + " (" + utf8(schemes.join(", ")) + ")");
    return settingsFromUri(parts, factory.settingsSchema(), uri);
}

QString deviceUri(const SettingsSchema& schema, const QString& scheme,
                  const QJsonObject& settings) {
    const QJsonObject s = schema.validate(settings);
    const std::string kind = utf8(schema.kind());
    const auto refuse = [&kind](const SettingSpec& spec, const std::string& reason) {
        throw DeviceFactory::SettingsError(kind, utf8(spec.name), reason);
    };
    // An empty part is not written, and reads back as the default: it must be the default.
    const auto emptyIsDefault = [](const SettingSpec& spec) {
        return !spec.required && spec.defaultValue.toString().isEmpty();
    };

    QString uri = scheme + QStringLiteral("://");
    bool hostWritten = false;
    if (const SettingSpec* spec = schema.findUriPart(UriPart::Host)) {
        const QString host = s.value(spec->name).toString();
        if (host.isEmpty()) {
            if (!emptyIsDefault(*spec)) refuse(*spec, "cannot be empty in a URI");
        } else {
            uri += isIpv6Literal(host) ? QStringLiteral("[") + host + QStringLiteral("]")
                                       : encode(host, {});
            hostWritten = true;
        }
    }
    if (const SettingSpec* spec = schema.findUriPart(UriPart::Port)) {
        const QJsonValue port = s.value(spec->name);
        if (hostWritten)
            uri += QStringLiteral(":") + SettingsSchema::valueToText(*spec, port);
        else if (spec->required || port != spec->defaultValue)
            refuse(*spec, "a port cannot be written in a URI without a host");
    }
    if (const SettingSpec* spec = schema.findUriPart(UriPart::Path)) {
        const QString path = s.value(spec->name).toString();
        if (path.isEmpty()) {
            if (!emptyIsDefault(*spec)) refuse(*spec, "cannot be empty in a URI");
        } else if (!path.startsWith(QLatin1Char('/'))) {
            refuse(*spec,
                   "must start with '/' to be written in a URI, got " + quoteExcerpt(utf8(path)));
        } else {
            uri += encode(path, "/:@!$'()*,;");
        }
    }
    QStringList items;
    for (const SettingSpec& spec : schema.specs()) {
        if (spec.uriPart != UriPart::None) continue;
        const QJsonValue value = s.value(spec.name);
        if (!spec.required && value == spec.defaultValue) continue;
        items << spec.name + QStringLiteral("=") +
                     encode(SettingsSchema::valueToText(spec, value), ":/,@!$'()*;");
    }
    if (!items.isEmpty()) uri += QStringLiteral("?") + items.join(QLatin1Char('&'));
    return uri;
}

QString deviceUri(const DeviceFactory& factory, const QJsonObject& settings) {
    const QStringList schemes = factory.uriSchemes();
    return deviceUri(factory.settingsSchema(), schemes.isEmpty() ? factory.kind() : schemes.first(),
                     settings);
}

}  // namespace ctr::devices
