#include "gui_settings.h"

#include <QCoreApplication>
#include <QFile>
#include <QFileInfo>
#include <QSettings>
#include <QStandardPaths>
#include <QVariant>
#include <cmath>
#include <string>
#include <string_view>

#include "ctr/file_input.h"
#include "ctr/text.h"

namespace ctr::gui {

namespace {

/// One value of the file as text, or nothing: missing, or a list (an unquoted comma in an INI
/// value makes QSettings return a QStringList), which no key of ours takes.
struct Text {
    bool present = false;
    bool list = false;
    QString text;
};

Text textOf(const QSettings& file, const char* key) {
    const QVariant v = file.value(QLatin1String(key));
    Text t;
    if (!v.isValid()) return t;
    t.present = true;
    if (v.typeId() == QMetaType::QStringList) {
        t.list = true;
        t.text = v.toStringList().join(QLatin1Char(','));
    } else {
        // Text from an INI file; a typed value (int, bool, double) when this process wrote it.
        t.text = v.toString().trimmed();
    }
    return t;
}

class Reader {
public:
    explicit Reader(const QSettings& file) : m_file(file) {}

    /// Calls parse(text, value) for a present value; on false keeps the default and says so.
    /// True when the file set the value.
    template <class T, class Parse>
    bool read(const char* key, T& value, const QString& expected, const QString& defaultText,
              Parse&& parse) {
        const Text t = textOf(m_file, key);
        if (!t.present) return false;
        T parsed = value;
        if (!t.list && parse(t.text, parsed)) {
            value = parsed;
            return true;
        }
        messages << QStringLiteral("settings: %1: %2 is not %3; using the default %4")
                        .arg(QLatin1String(key), gui::quoteExcerpt(t.text), expected, defaultText);
        return false;
    }

    bool readBool(const char* key, bool& value, const QString& defaultText = {}) {
        return read(key, value, QStringLiteral("true or false"),
                    defaultText.isEmpty() ? QString::fromLatin1(value ? "true" : "false")
                                          : defaultText,
                    [](const QString& s, bool& out) {
                        // What QSettings writes, and what people type.
                        if (s.compare(QLatin1String("true"), Qt::CaseInsensitive) == 0 ||
                            s == QLatin1String("1")) {
                            out = true;
                            return true;
                        }
                        if (s.compare(QLatin1String("false"), Qt::CaseInsensitive) == 0 ||
                            s == QLatin1String("0")) {
                            out = false;
                            return true;
                        }
                        return false;
                    });
    }

    void readInt(const char* key, int& value, int lo, int hi) {
        read(key, value, QStringLiteral("a whole number in %1..%2").arg(lo).arg(hi),
             QString::number(value), [lo, hi](const QString& s, int& out) {
                 bool ok = false;
                 const qlonglong v = s.toLongLong(&ok);
                 if (!ok || v < lo || v > hi) return false;
                 out = static_cast<int>(v);
                 return true;
             });
    }

    void readDouble(const char* key, double& value, double lo, double hi, const char* unit) {
        read(key, value,
             QStringLiteral("a number in %1..%2 %3").arg(lo).arg(hi).arg(QLatin1String(unit)),
             QStringLiteral("%1 %2").arg(value).arg(QLatin1String(unit)),
             [lo, hi](const QString& s, double& out) {
                 bool ok = false;
                 const double v = s.toDouble(&ok);
                 if (!ok || !(v >= lo && v <= hi)) return false;  // NaN fails here
                 out = v;
                 return true;
             });
    }

    QStringList messages;

private:
    const QSettings& m_file;
};

}  // namespace

GuiSettingsRead readGuiSettings(QSettings& file) {
    GuiSettingsRead out;
    GuiSettings& g = out.settings;
    ui::EstimatorSettings& e = g.estimator;
    using Limits = ui::EstimatorSettings;
    Reader r(file);

    r.read("estimator/scheme", e.estimator.scheme, QStringLiteral("paper, midpoint or midpoint2"),
           QString::fromLatin1(toString(e.estimator.scheme)), [](const QString& s, Scheme& scheme) {
               return parseScheme(s.toStdString(), scheme);
           });
    r.readInt("estimator/links", e.estimator.linksPerSegment, Limits::kMinLinks, Limits::kMaxLinks);
    r.readBool("estimator/gravity", e.estimator.gravity);
    r.read("estimator/model", e.model, QStringLiteral("algorithm1, cosserat or both"),
           QString::fromLatin1(toString(e.model)), [](const QString& s, EstimatorModel& model) {
               for (EstimatorModel m :
                    {EstimatorModel::Algorithm1, EstimatorModel::Cosserat, EstimatorModel::Both}) {
                   if (s == QLatin1String(toString(m))) {
                       model = m;
                       return true;
                   }
               }
               return false;
           });
    r.readBool("estimator/filterOn", e.filterOn);
    r.readInt("estimator/filterOrder", e.filterOrder, Limits::kMinOrder, Limits::kMaxOrder);
    r.readDouble("estimator/filterCutoffHz", e.filterCutoffHz, Limits::kMinCutoffHz,
                 Limits::kMaxCutoffHz, "Hz");

    r.read("robot/path", g.robotPath, QStringLiteral("a file name"), QStringLiteral("(the bundled robot)"),
           [](const QString& s, QString& path) {
               // A NUL cannot be in a path; a file name of 4096 bytes is the Linux limit.
               if (s.contains(QChar(0)) || s.size() > 4096) return false;
               path = s;
               return true;
           });
    r.readBool("theme/dark", g.darkTheme);
    for (const char* key : kOverlayKeys) {
        bool on = true;
        if (r.readBool(key, on, QStringLiteral("(the view's)"))) g.overlays.insert(QLatin1String(key), on);
    }
    // Binary blobs that only QMainWindow can judge: the window reports one it cannot restore.
    const QVariant geometry = file.value(QStringLiteral("window/geometry"));
    const QVariant state = file.value(QStringLiteral("window/state"));
    if (geometry.typeId() == QMetaType::QByteArray) g.geometry = geometry.toByteArray();
    if (state.typeId() == QMetaType::QByteArray) g.state = state.toByteArray();
    out.messages = r.messages;
    return out;
}

void writeGuiSettings(QSettings& file, const GuiSettings& g) {
    const ui::EstimatorSettings& e = g.estimator;
    file.setValue("window/geometry", g.geometry);
    file.setValue("window/state", g.state);
    file.setValue("theme/dark", g.darkTheme);
    file.setValue("robot/path", g.robotPath);
    file.setValue("estimator/scheme", QString::fromLatin1(toString(e.estimator.scheme)));
    file.setValue("estimator/links", e.estimator.linksPerSegment);
    file.setValue("estimator/gravity", e.estimator.gravity);
    file.setValue("estimator/model", QString::fromLatin1(toString(e.model)));
    file.setValue("estimator/filterOn", e.filterOn);
    file.setValue("estimator/filterOrder", e.filterOrder);
    file.setValue("estimator/filterCutoffHz", e.filterCutoffHz);
    for (auto it = g.overlays.cbegin(); it != g.overlays.cend(); ++it)
        file.setValue(it.key(), it.value());
}

QString quoteExcerpt(const QString& text) {
    const QByteArray bytes = text.toUtf8();
    return QString::fromStdString(ctr::quoteExcerpt(
        std::string_view(bytes.constData(), static_cast<std::size_t>(bytes.size()))));
}

QString userSettingsPath() {
    return QStandardPaths::writableLocation(QStandardPaths::GenericConfigLocation) +
           QLatin1Char('/') + QCoreApplication::organizationName() + QLatin1Char('/') +
           QCoreApplication::applicationName() + QStringLiteral(".conf");
}

QString settingsFileProblem(const QString& path) {
    // Not there yet: QSettings creates it when saving. (A dangling symlink counts as absent.)
    if (!QFileInfo::exists(path)) return {};
    try {
        checkInputFile(QFile::encodeName(path).toStdString(), kMaxDescriptionBytes);
    } catch (const InputFileError& e) {
        return QString::fromLocal8Bit(e.what());
    }
    return {};
}

}  // namespace ctr::gui
