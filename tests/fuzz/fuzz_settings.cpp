// Fuzz target: the operator window's settings file (ctr::gui::readGuiSettings,
// app/gui/gui_settings.cpp), read as the window reads it: the input bytes are an INI file
// opened with QSettings(path, QSettings::IniFormat).
// Properties:
//  - nothing escapes readGuiSettings (it never throws), and it does not write the file;
//  - every value is in its range (links 1..1000, filter order 1..8, cutoff 0.1..4000 Hz,
//    a scheme and a model that exist, a robot path without NUL of at most 4096 characters);
//  - at most one message per key, each one short printable line (values quoted as excerpts);
//  - what was read, written by writeGuiSettings to a new file and read again, is the same,
//    without messages.
#include <unistd.h>

#include <QCoreApplication>
#include <QFile>
#include <QSettings>
#include <QString>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "fuzz_check.h"
#include "gui_settings.h"

namespace {

QString g_dir;            // a private temporary directory, one per fuzzing process
unsigned long g_count = 0;

void removeDir() {
    if (!g_dir.isEmpty()) {
        const std::string cmd = "rm -rf '" + g_dir.toStdString() + "'";
        if (std::system(cmd.c_str()) != 0) std::fprintf(stderr, "cannot remove %s\n", cmd.c_str());
    }
}

/// A new name per file: QSettings caches parsed files by name and re-reads one only when its
/// size or time stamp changed, which two inputs written within a second can share.
QString freshPath() { return g_dir + QStringLiteral("/s%1.ini").arg(++g_count); }

QByteArray readAll(const QString& path) {
    QFile f(path);
    FUZZ_CHECK(f.open(QIODevice::ReadOnly), "cannot read %s", qPrintable(path));
    return f.readAll();
}

void writeAll(const QString& path, const QByteArray& bytes) {
    QFile f(path);
    FUZZ_CHECK(f.open(QIODevice::WriteOnly | QIODevice::Truncate), "cannot write %s",
               qPrintable(path));
    FUZZ_CHECK(f.write(bytes) == bytes.size(), "short write");
}

bool sameSettings(const ctr::gui::GuiSettings& a, const ctr::gui::GuiSettings& b) {
    return a.estimator == b.estimator && a.robotPath == b.robotPath &&
           a.darkTheme == b.darkTheme && a.geometry == b.geometry && a.state == b.state &&
           a.overlays == b.overlays;
}

void checkRead(const ctr::gui::GuiSettingsRead& read) {
    using Limits = ctr::ui::EstimatorSettings;
    const Limits& e = read.settings.estimator;
    FUZZ_CHECK(e.estimator.linksPerSegment >= Limits::kMinLinks &&
                   e.estimator.linksPerSegment <= Limits::kMaxLinks,
               "links %d", e.estimator.linksPerSegment);
    FUZZ_CHECK(e.filterOrder >= Limits::kMinOrder && e.filterOrder <= Limits::kMaxOrder,
               "filter order %d", e.filterOrder);
    FUZZ_CHECK(std::isfinite(e.filterCutoffHz) && e.filterCutoffHz >= Limits::kMinCutoffHz &&
                   e.filterCutoffHz <= Limits::kMaxCutoffHz,
               "cutoff %g", e.filterCutoffHz);
    ctr::Scheme scheme{};
    FUZZ_CHECK(ctr::parseScheme(ctr::toString(e.estimator.scheme), scheme) &&
                   scheme == e.estimator.scheme,
               "scheme %d", static_cast<int>(e.estimator.scheme));
    FUZZ_CHECK(e.model == ctr::EstimatorModel::Algorithm1 ||
                   e.model == ctr::EstimatorModel::Cosserat ||
                   e.model == ctr::EstimatorModel::Both,
               "model %d", static_cast<int>(e.model));
    FUZZ_CHECK(!read.settings.robotPath.contains(QChar(0)) &&
                   read.settings.robotPath.size() <= 4096,
               "robot path of %lld characters", static_cast<long long>(read.settings.robotPath.size()));
    for (const QString& key : read.settings.overlays.keys()) {
        bool known = false;
        for (const char* k : ctr::gui::kOverlayKeys) known = known || key == QLatin1String(k);
        FUZZ_CHECK(known, "overlay key %s", qPrintable(key));
    }
    // 13 keys of the table can be wrong (the window blobs are judged by the window).
    FUZZ_CHECK(read.messages.size() <= 13, "%lld messages", static_cast<long long>(read.messages.size()));
    for (const QString& m : read.messages) {
        const QByteArray utf8 = m.toUtf8();
        FUZZ_CHECK(ctr_fuzz::isShortLine(std::string_view(utf8.constData(), utf8.size()), 512),
                   "message: %s", utf8.constData());
    }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv) {
    // QSettings needs no application object, but Qt's text codecs and paths behave as in the
    // app with one.
    static QCoreApplication* app = new QCoreApplication(*argc, *argv);
    (void)app;
    std::string pattern = ctr_fuzz::scratchDir() + "/fuzz_settings.XXXXXX";
    FUZZ_CHECK(::mkdtemp(pattern.data()) != nullptr, "mkdtemp %s failed", pattern.c_str());
    g_dir = QString::fromStdString(pattern);
    std::atexit(removeDir);
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const QByteArray input(reinterpret_cast<const char*>(data), static_cast<qsizetype>(size));
    const QString path = freshPath();
    writeAll(path, input);
    ctr::gui::GuiSettingsRead read;
    {
        QSettings file(path, QSettings::IniFormat);
        read = ctr::gui::readGuiSettings(file);
    }  // the destructor would write back what was changed: nothing may have been
    FUZZ_CHECK(readAll(path) == input, "readGuiSettings changed the file");
    QFile::remove(path);
    checkRead(read);

    // Round trip: what the window would save, read again.
    const QString out = freshPath();
    {
        QSettings file(out, QSettings::IniFormat);
        ctr::gui::writeGuiSettings(file, read.settings);
        file.sync();
        FUZZ_CHECK(file.status() == QSettings::NoError, "cannot write %s", qPrintable(out));
    }
    ctr::gui::GuiSettingsRead again;
    {
        QSettings file(out, QSettings::IniFormat);
        again = ctr::gui::readGuiSettings(file);
    }
    const QByteArray written = readAll(out);
    QFile::remove(out);
    FUZZ_CHECK(again.messages.isEmpty(), "reading what was written: %s\n%s",
               qPrintable(again.messages.join(QLatin1Char('\n'))), written.constData());
    FUZZ_CHECK(sameSettings(read.settings, again.settings), "round trip differs:\n%s",
               written.constData());
    return 0;
}
