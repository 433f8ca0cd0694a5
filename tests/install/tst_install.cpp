// The installed tree (issue 12, "Ship it: install and package"; label install). Two test classes
// in one program:
//
// `tst_install` installs the already-built tree (`cmake --install`, no build) into a temporary
// prefix, copies that prefix elsewhere and deletes the first one, then runs the copy with a
// scrubbed environment (no CTRSENSE_* or LD_* variables, HOME in the temporary folder, the
// working folder elsewhere): every ELF file resolves its libraries inside the prefix or the
// system (ldd, RUNPATHs relative to $ORIGIN); `ctrsense-cli estimate` writes the same bytes as the
// build tree's; `ctrsense-cli devices` lists every plugin the build makes, each loaded from the
// prefix; the example rig from the installed share folder runs its three devices; and
// `ctrsense --demo --screenshot` under xvfb-run saves a PNG of the window's size with the tubes
// drawn in their colours. No file under the source or the build folder is opened by the dynamic
// loader (LD_DEBUG) or mapped into a running program (/proc/<pid>/maps). The desktop entry
// passes desktop-file-validate (skipped where it is missing) and names the installed program and
// icon; the icon is SVG that renders the three tube colours.
//
// `tst_install deb` (ctest tst_install_deb; skipped without cpack, dpkg-deb or dpkg-shlibdeps)
// builds the Debian package with `cpack -G DEB` and checks its control fields, that it holds the
// programs, every plugin, the desktop entry and the icon, and that its Depends are exactly the
// packages of the libraries its ELF files link (readelf NEEDED, resolved by ldd, dpkg -S).
#include <QApplication>
#include <QDirIterator>
#include <QElapsedTimer>
#include <QImage>
#include <QImageReader>
#include <QJsonArray>
#include <QJsonDocument>
#include <QJsonObject>
#include <QProcess>
#include <QRegularExpression>
#include <QSet>
#include <QStandardPaths>
#include <QTemporaryDir>
#include <QXmlStreamReader>
#include <QtTest>

#include <functional>

#include "image_hue.h"
#include "view3d/backbone_view.h"

namespace {

const QString kSourceDir = QDir::cleanPath(QStringLiteral(CTRSENSE_SOURCE_DIR));
const QString kBinaryDir = QDir::cleanPath(QStringLiteral(CTRSENSE_BINARY_DIR));
const QString kBuildPluginDir = kBinaryDir + QStringLiteral("/plugins");
// The installed layout (cmake/CtrsenseInstallDirs.cmake), relative to the prefix.
const QString kBinDir = QStringLiteral(CTRSENSE_INSTALL_BINDIR);
const QString kLibDir = QStringLiteral(CTRSENSE_INSTALL_LIBDIR);
const QString kPluginDir = QStringLiteral(CTRSENSE_INSTALL_PLUGINDIR);
const QString kDataDir = QStringLiteral(CTRSENSE_INSTALL_DATADIR);
const QString kDataRootDir = QStringLiteral(CTRSENSE_INSTALL_DATAROOTDIR);
/// The programs the install ships (cmake/Packaging.cmake).
const QStringList kPrograms = {"ctrsense", "ctrsense-cli", "ctrsense-fake-netft",
                               "ctrsense-fake-grbl"};
/// What the example rig's devices are (resources/rigs/sim-fake-drive-tracker.json).
const QStringList kRigRoles = {"wrench", "drive", "tracker"};

struct Run {
    bool started = false;
    bool finished = false;
    int exitCode = -1;
    QByteArray out, err;
    bool ok() const { return finished && exitCode == 0; }
    QString show() const {
        return QStringLiteral("exit %1\nstdout: %2\nstderr: %3")
            .arg(exitCode)
            .arg(QString::fromUtf8(out.left(4000)), QString::fromUtf8(err.left(4000)));
    }
};

/// Runs `program args` in `workDir` with `env` (the test's own when empty) and waits at most
/// `timeoutMs`; `whileRunning` is called every 20 ms until it exits.
Run runProgram(const QString& program, const QStringList& args, const QProcessEnvironment& env,
               const QString& workDir, int timeoutMs,
               const std::function<void(qint64 pid)>& whileRunning = {}) {
    QProcess p;
    if (!env.isEmpty()) p.setProcessEnvironment(env);
    if (!workDir.isEmpty()) p.setWorkingDirectory(workDir);
    p.start(program, args);
    Run r;
    r.started = p.waitForStarted(30000);
    if (!r.started) {
        r.err = p.errorString().toUtf8();
        return r;
    }
    QElapsedTimer clock;
    clock.start();
    while (!p.waitForFinished(20)) {
        if (whileRunning) whileRunning(p.processId());
        if (clock.elapsed() > timeoutMs) {
            p.kill();
            p.waitForFinished(5000);
            r.err = p.readAllStandardError() + "\n(killed after the timeout)";
            return r;
        }
    }
    r.finished = p.exitStatus() == QProcess::NormalExit;
    r.exitCode = p.exitCode();
    r.out = p.readAllStandardOutput();
    r.err = p.readAllStandardError();
    return r;
}

QByteArray readAll(const QString& path) {
    QFile f(path);
    return f.open(QIODevice::ReadOnly) ? f.readAll() : QByteArray();
}

bool isElf(const QString& path) {
    QFile f(path);
    return f.open(QIODevice::ReadOnly) && f.read(4) == QByteArray("\x7f" "ELF", 4);
}

/// Every ELF file under `root`, sorted.
QStringList elfFilesUnder(const QString& root) {
    QStringList files;
    QDirIterator it(root, QDir::Files | QDir::NoSymLinks, QDirIterator::Subdirectories);
    while (it.hasNext()) {
        const QString f = it.next();
        if (isElf(f)) files << f;
    }
    files.sort();
    return files;
}

/// The names of the files in `dir` matching `filter`, sorted.
QStringList fileNames(const QString& dir, const QString& filter) {
    QStringList names = QDir(dir).entryList({filter}, QDir::Files, QDir::Name);
    return names;
}

/// Whether `text` names a path inside the source or the build folder.
QString buildTreePathIn(const QString& text) {
    for (const QString& d : {kSourceDir, kBinaryDir}) {
        const qsizetype at = text.indexOf(d + QLatin1Char('/'));
        if (at >= 0) return text.mid(at, 160).section(QLatin1Char('\n'), 0, 0);
    }
    return {};
}

/// ldd's output as soname -> path ("libx.so.1 => /path (0x...)", and the dynamic loader's
/// "/lib64/ld-linux-x86-64.so.2 (0x...)" under its file name), and the names it could not find.
QMap<QString, QString> lddMap(const QByteArray& out, QStringList* notFound) {
    QMap<QString, QString> m;
    static const QRegularExpression line(QStringLiteral(R"(^\s*(\S+)\s+=>\s+(\S+))"));
    static const QRegularExpression loader(QStringLiteral(R"(^\s*(/\S+)\s+\(0x)"));
    for (const QByteArray& raw : out.split('\n')) {
        const QString l = QString::fromUtf8(raw);
        if (l.contains(QLatin1String("not found"))) {
            *notFound << l.trimmed();
            continue;
        }
        if (const auto match = line.match(l); match.hasMatch())
            m.insert(match.captured(1), match.captured(2));
        else if (const auto direct = loader.match(l); direct.hasMatch())
            m.insert(QFileInfo(direct.captured(1)).fileName(), direct.captured(1));
    }
    return m;
}

/// readelf -d's NEEDED sonames and RUNPATH / RPATH entries of one file.
void dynamicSection(const QByteArray& readelf, QStringList* needed, QStringList* runpath) {
    static const QRegularExpression neededRe(QStringLiteral(R"(\(NEEDED\).*\[(.+)\])"));
    static const QRegularExpression pathRe(QStringLiteral(R"(\((?:RUNPATH|RPATH)\).*\[(.*)\])"));
    for (const QByteArray& raw : readelf.split('\n')) {
        const QString l = QString::fromUtf8(raw);
        if (const auto m = neededRe.match(l); m.hasMatch()) *needed << m.captured(1);
        if (const auto m = pathRe.match(l); m.hasMatch())
            *runpath << m.captured(1).split(QLatin1Char(':'), Qt::SkipEmptyParts);
    }
}

/// The mapped files of process `pid` (/proc/<pid>/maps), added to `files`.
void addMappedFiles(qint64 pid, QSet<QString>* files) {
    QFile maps(QStringLiteral("/proc/%1/maps").arg(pid));
    if (!maps.open(QIODevice::ReadOnly)) return;
    for (const QByteArray& raw : maps.readAll().split('\n')) {
        const qsizetype slash = raw.indexOf('/');
        if (slash >= 0) files->insert(QString::fromUtf8(raw.mid(slash)));
    }
}

/// The processes whose executable is `exe` (canonical path).
QList<qint64> processesOf(const QString& exe) {
    QList<qint64> pids;
    const QStringList entries = QDir(QStringLiteral("/proc")).entryList(QDir::Dirs);
    for (const QString& e : entries) {
        bool numeric = false;
        const qint64 pid = e.toLongLong(&numeric);
        if (!numeric) continue;
        if (QFileInfo(QStringLiteral("/proc/%1/exe").arg(pid)).canonicalFilePath() == exe)
            pids << pid;
    }
    return pids;
}

}  // namespace

// ---------------------------------------------------------------------------------------------

class TestInstall : public QObject {
    Q_OBJECT
private slots:
    void initTestCase();
    void layout();
    void librariesResolveInsideThePrefix();
    void estimateMatchesTheBuildTree();
    void installedPluginsLoad();
    void exampleRigRunsFromTheShareFolder();
    void guiScreenshot();
    void desktopEntry();
    void icon();

private:
    /// The scrubbed environment the installed programs run in.
    QProcessEnvironment installedEnvironment(const QString& ldDebugName = {}) const;
    /// What the dynamic loader logged (LD_DEBUG) under `name`: every file it tried or loaded.
    QString ldDebugLog(const QString& name) const;
    QString installed(const QString& relative) const { return m_prefix + '/' + relative; }

    QTemporaryDir m_tmp;
    QString m_prefix;   ///< the copy of the installed tree the programs run from
    QString m_workDir;  ///< the working folder of the installed programs
};

void TestInstall::initTestCase() {
    QVERIFY(m_tmp.isValid());
    const QString tmp = QDir(m_tmp.path()).canonicalPath();
    QVERIFY2(buildTreePathIn(tmp + '/').isEmpty(),
             qPrintable("the temporary folder " + tmp + " is inside the source or build folder"));
    for (const QString& d : {kBinDir, kLibDir, kPluginDir, kDataDir})
        if (QDir::isAbsolutePath(d)) QSKIP("an absolute install folder: the prefix cannot move");

    // Install the built tree (cmake --install builds nothing), then move it: copy the prefix
    // and delete the first one, so that no path of the first install can be used either.
    const QString staged = tmp + QStringLiteral("/staged");
    const Run install = runProgram(QStringLiteral(CTRSENSE_CMAKE),
                                   {"--install", kBinaryDir, "--prefix", staged},
                                   QProcessEnvironment(), tmp, 120000);
    QVERIFY2(install.ok(), qPrintable(install.show()));
    m_prefix = tmp + QStringLiteral("/moved");
    const Run copy = runProgram(QStringLiteral("cp"), {"-a", staged, m_prefix},
                                QProcessEnvironment(), tmp, 60000);
    QVERIFY2(copy.ok(), qPrintable(copy.show()));
    QVERIFY(QDir(staged).removeRecursively());
    m_workDir = tmp + QStringLiteral("/elsewhere");
    for (const QString& d : {m_workDir, tmp + "/home", tmp + "/runtime", tmp + "/ld"})
        QVERIFY(QDir().mkpath(d));
    QFile::setPermissions(tmp + "/runtime",
                          QFile::ReadOwner | QFile::WriteOwner | QFile::ExeOwner);
}

QProcessEnvironment TestInstall::installedEnvironment(const QString& ldDebugName) const {
    const QString tmp = QDir(m_tmp.path()).canonicalPath();
    QProcessEnvironment env;  // empty: nothing of the test's own (no CTRSENSE_*, LD_*, QT_*)
    env.insert("PATH", "/usr/bin:/bin");
    env.insert("HOME", tmp + "/home");
    env.insert("XDG_RUNTIME_DIR", tmp + "/runtime");
    env.insert("TMPDIR", tmp);
    env.insert("LANG", "C.UTF-8");
    env.insert("QT_QPA_PLATFORM", "offscreen");
    if (!ldDebugName.isEmpty()) {
        // Every library the loader looks for (with each path it tries) and every file it loads,
        // dlopen()ed plugins included; one file per process, <name>.<pid>.
        env.insert("LD_DEBUG", "libs,files");
        env.insert("LD_DEBUG_OUTPUT", tmp + "/ld/" + ldDebugName);
    }
    return env;
}

QString TestInstall::ldDebugLog(const QString& name) const {
    QString log;
    const QString dir = QDir(m_tmp.path()).canonicalPath() + "/ld";
    for (const QString& f : QDir(dir).entryList({name + ".*"}, QDir::Files))
        log += QString::fromUtf8(readAll(dir + '/' + f));
    return log;
}

namespace {
/// The files of an LD_DEBUG=libs,files log ("trying file=/a/bin/../lib/x.so", "file=/a/x.so
/// [0]; dynamically loaded by ..."), paths cleaned ("/a/lib/x.so").
QSet<QString> filesIn(const QString& ldDebugLog) {
    QSet<QString> files;
    static const QRegularExpression re(QStringLiteral(R"(file=(/[^\s;]+))"));
    for (auto it = re.globalMatch(ldDebugLog); it.hasNext();)
        files.insert(QDir::cleanPath(it.next().captured(1)));
    return files;
}

/// "" when the loader neither tried nor loaded a file of the source or build folder (in the
/// log's own words or after cleaning its paths), else that file.
QString buildTreeFileLoaded(const QString& ldDebugLog) {
    if (const QString raw = buildTreePathIn(ldDebugLog); !raw.isEmpty()) return raw;
    for (const QString& f : filesIn(ldDebugLog))
        if (!buildTreePathIn(f).isEmpty()) return f;
    return {};
}
}  // namespace

void TestInstall::layout() {
    for (const QString& p : kPrograms) {
        const QFileInfo f(installed(kBinDir + '/' + p));
        QVERIFY2(f.isFile() && f.isExecutable(), qPrintable(f.filePath() + ": missing"));
    }
    QVERIFY(QFileInfo(installed(kLibDir + "/libctr_devices.so")).isFile());
    // Every plugin the build makes, none of the broken test plugins.
    const QStringList built = fileNames(kBuildPluginDir, "*.so");
    QVERIFY2(built.size() >= 7, qPrintable(built.join(' ')));
    QCOMPARE(fileNames(installed(kPluginDir), "*.so"), built);
    // The example files, byte for byte, in the source's folders (a rig names ../robots/...).
    for (const QString dir : {"robots", "rigs", "plans"}) {
        const QString source = kSourceDir + "/resources/" + dir;
        const QStringList files = fileNames(source, "*.json");
        QVERIFY(!files.isEmpty());
        QCOMPARE(fileNames(installed(kDataDir + '/' + dir), "*.json"), files);
        for (const QString& f : files)
            QVERIFY2(readAll(installed(kDataDir + '/' + dir + '/' + f)) ==
                         readAll(source + '/' + f),
                     qPrintable(dir + '/' + f + " differs"));
    }
    QVERIFY(QFileInfo(installed(kDataRootDir + "/applications/ctrsense.desktop")).isFile());
    QVERIFY(QFileInfo(installed(kDataRootDir + "/icons/hicolor/scalable/apps/ctrsense.svg"))
                .isFile());
    // Nothing for building against ctrsense: no headers, no static libraries.
    QVERIFY(!QFileInfo::exists(installed("include")));
    QDirIterator it(m_prefix, QDir::Files, QDirIterator::Subdirectories);
    while (it.hasNext()) {
        const QString f = it.next();
        QVERIFY2(!f.endsWith(".a") && !f.contains("ctrsense_test_"), qPrintable(f));
    }
}

void TestInstall::librariesResolveInsideThePrefix() {
    const QStringList elves = elfFilesUnder(m_prefix);
    // The programs, libctr_devices.so and the plugins.
    QCOMPARE(elves.size(), kPrograms.size() + 1 + fileNames(kBuildPluginDir, "*.so").size());
    const QString devicesLib = QFileInfo(installed(kLibDir + "/libctr_devices.so")).canonicalFilePath();
    const bool haveReadelf = !QStandardPaths::findExecutable("readelf").isEmpty();
    int linkingDevices = 0;
    for (const QString& file : elves) {
        const Run ldd = runProgram("ldd", {file}, installedEnvironment(), m_workDir, 30000);
        QVERIFY2(ldd.ok(), qPrintable(file + ": " + ldd.show()));
        QStringList notFound;
        const QMap<QString, QString> libs = lddMap(ldd.out, &notFound);
        QVERIFY2(notFound.isEmpty(), qPrintable(file + ": " + notFound.join("; ")));
        const QString leak = buildTreePathIn(QString::fromUtf8(ldd.out));
        QVERIFY2(leak.isEmpty(), qPrintable(file + " resolves " + leak));
        QVERIFY2(!ldd.out.contains("libQt5"), qPrintable(file + " links Qt 5"));
        if (libs.contains("libctr_devices.so")) {
            ++linkingDevices;
            QCOMPARE(QFileInfo(libs.value("libctr_devices.so")).canonicalFilePath(), devicesLib);
        }
        if (!haveReadelf) continue;
        // RUNPATHs relative to the file ($ORIGIN), never an absolute folder of this machine.
        const Run readelf = runProgram("readelf", {"-d", file}, installedEnvironment(), m_workDir,
                                       30000);
        QVERIFY2(readelf.ok(), qPrintable(readelf.show()));
        QStringList needed, runpath;
        dynamicSection(readelf.out, &needed, &runpath);
        for (const QString& entry : runpath)
            QVERIFY2(entry.startsWith("$ORIGIN"), qPrintable(file + ": RUNPATH " + entry));
        QCOMPARE(needed.contains("libctr_devices.so"), libs.contains("libctr_devices.so"));
    }
    // ctrsense, ctrsense-cli and every plugin.
    QCOMPARE(linkingDevices, 2 + static_cast<int>(fileNames(kBuildPluginDir, "*.so").size()));
    if (!haveReadelf) qWarning("readelf missing: RUNPATHs not checked");
}

void TestInstall::estimateMatchesTheBuildTree() {
    const QString tmp = QDir(m_tmp.path()).canonicalPath();
    const QStringList common = {"estimate", "--config", "0deg,-20mm,90deg,-10mm", "--wrench",
                                "0.12,-0.05,0.2,0.003,-0.002,0.0001", "--links", "40"};
    const QString installedOut = tmp + "/shape-installed.csv";
    const Run inst = runProgram(
        installed(kBinDir + "/ctrsense-cli"),
        common + QStringList{"--robot", installed(kDataDir + "/robots/robot-paper-two-tube.json"),
                             "--out", installedOut},
        installedEnvironment("estimate"), m_workDir, 60000);
    QVERIFY2(inst.ok(), qPrintable(inst.show()));
    const QString buildOut = tmp + "/shape-build.csv";
    const Run build = runProgram(
        QStringLiteral(CTRSENSE_CLI),
        common + QStringList{"--robot", kSourceDir + "/resources/robots/robot-paper-two-tube.json",
                             "--out", buildOut},
        QProcessEnvironment(), tmp, 60000);
    QVERIFY2(build.ok(), qPrintable(build.show()));
    const QByteArray a = readAll(installedOut), b = readAll(buildOut);
    QVERIFY(a.startsWith("s,x,y,z,"));
    // The two tubes' 4 segments of 40 links: 161 joints and the header.
    QCOMPARE(a.count('\n'), qsizetype(162));
    QVERIFY2(a == b, "the installed ctrsense-cli wrote another shape than the build tree's");

    // The loader found libctr_devices.so in the prefix, and tried nothing of the build tree.
    const QString log = ldDebugLog("estimate");
    QVERIFY2(filesIn(log).contains(installed(kLibDir + "/libctr_devices.so")),
             qPrintable(log.left(3000)));
    const QString leak = buildTreeFileLoaded(log);
    QVERIFY2(leak.isEmpty(), qPrintable("the loader tried " + leak));
}

void TestInstall::installedPluginsLoad() {
    const Run inst = runProgram(installed(kBinDir + "/ctrsense-cli"), {"devices", "--json"},
                                installedEnvironment("devices"), m_workDir, 60000);
    QVERIFY2(inst.ok(), qPrintable(inst.show()));
    QVERIFY2(inst.err.isEmpty(), qPrintable(inst.show()));  // no plugin rejected
    QProcessEnvironment buildEnv = QProcessEnvironment::systemEnvironment();
    buildEnv.remove("CTRSENSE_PLUGIN_PATH");
    const Run build = runProgram(QStringLiteral(CTRSENSE_CLI), {"devices", "--json"}, buildEnv,
                                 m_workDir, 60000);
    QVERIFY2(build.ok(), qPrintable(build.show()));

    const auto kinds = [](const QByteArray& json, QStringList* files) {
        QStringList ids;
        for (const QJsonValue& v : QJsonDocument::fromJson(json).array()) {
            ids << v.toObject().value("id").toString();
            if (files) *files << v.toObject().value("file").toString();
        }
        ids.sort();
        return ids;
    };
    QStringList files;
    const QStringList ids = kinds(inst.out, &files);
    QCOMPARE(ids, kinds(build.out, nullptr));
    for (const char* kind : {"simulator", "fakedrive", "faketracker", "jr3", "netft", "grbl",
                             "replay"})
        QVERIFY2(ids.contains(kind), qPrintable(ids.join(' ')));
    const QString pluginDir = QDir(installed(kPluginDir)).canonicalPath() + '/';
    for (const QString& f : files) QVERIFY2(f.startsWith(pluginDir), qPrintable(f));
    QCOMPARE(files.size(), fileNames(kBuildPluginDir, "*.so").size());
    const QString log = ldDebugLog("devices");
    for (const QString& f : files) QVERIFY2(filesIn(log).contains(f), qPrintable(f));
    const QString leak = buildTreeFileLoaded(log);
    QVERIFY2(leak.isEmpty(), qPrintable("the loader tried " + leak));
}

void TestInstall::exampleRigRunsFromTheShareFolder() {
    // The rig names its robot as ../robots/...: the installed share folder keeps that layout.
    QSet<QString> mapped;
    const Run r = runProgram(
        installed(kBinDir + "/ctrsense-cli"),
        {"stream", "--rig", installed(kDataDir + "/rigs/sim-fake-drive-tracker.json"),
         "--duration", "1", "--json"},
        installedEnvironment("stream"), m_workDir, 60000,
        [&mapped](qint64 pid) { addMappedFiles(pid, &mapped); });
    QVERIFY2(r.ok(), qPrintable(r.show()));
    const QJsonObject o =
        QJsonDocument::fromJson(r.out.trimmed().split('\n').constLast()).object();
    QVERIFY2(o.value("samples").toDouble() > 100, qPrintable(r.show()));  // 1 s of the simulator
    for (const QString& role : kRigRoles)
        QCOMPARE(o.value("state").toObject().value(role).toString(), QStringLiteral("running"));
    QVERIFY2(o.value("errors").toArray().isEmpty(), qPrintable(r.show()));
    // While it ran: the three plugins and libctr_devices.so of the prefix were mapped, and no
    // file of the source or build folder.
    const QString pluginDir = QDir(installed(kPluginDir)).canonicalPath();
    for (const char* p : {"simulator", "fakedrive", "faketracker"}) {
        const QString file = pluginDir + "/libctrsense_device_" + p + ".so";
        QVERIFY2(mapped.contains(file), qPrintable(file + " not mapped"));
    }
    QVERIFY(mapped.contains(QDir(installed(kLibDir)).canonicalPath() + "/libctr_devices.so"));
    for (const QString& f : mapped) QVERIFY2(buildTreePathIn(f).isEmpty(), qPrintable(f));
    const QString leak = buildTreeFileLoaded(ldDebugLog("stream"));
    QVERIFY2(leak.isEmpty(), qPrintable("the loader tried " + leak));
}

void TestInstall::guiScreenshot() {
    const QString xvfbRun = QStringLiteral(CTRSENSE_XVFB_RUN);
    if (xvfbRun.isEmpty()) QSKIP("xvfb-run missing (package xvfb)");
    const QString tmp = QDir(m_tmp.path()).canonicalPath();
    // The render label's way (tests/CMakeLists.txt): a 1600x1000 screen, the xcb platform.
    const QStringList xvfb = {"-a", "-s", "-screen 0 1600x1000x24"};
    const QString program = QFileInfo(installed(kBinDir + "/ctrsense")).canonicalFilePath();
    QProcessEnvironment env = installedEnvironment("gui");
    env.insert("QT_QPA_PLATFORM", "xcb");
    QSet<QString> mapped;
    const QString shotInstalled = tmp + "/installed.png";
    const Run inst = runProgram(
        xvfbRun, xvfb + QStringList{program, "--demo", "--screenshot", shotInstalled}, env,
        m_workDir, 120000, [&](qint64) {
            for (const qint64 pid : processesOf(program)) addMappedFiles(pid, &mapped);
        });
    QVERIFY2(inst.ok(), qPrintable(inst.show()));
    QVERIFY2(inst.out.contains("saved " + shotInstalled.toUtf8()), qPrintable(inst.show()));

    // The build tree's, with its own fresh settings: the window at its default size.
    QProcessEnvironment buildEnv = QProcessEnvironment::systemEnvironment();
    buildEnv.remove("CTRSENSE_PLUGIN_PATH");
    buildEnv.insert("HOME", tmp + "/home-build");
    buildEnv.insert("QT_QPA_PLATFORM", "xcb");
    const QString shotBuild = tmp + "/build.png";
    const Run build = runProgram(
        xvfbRun, xvfb + QStringList{QStringLiteral(CTRSENSE_GUI), "--demo", "--screenshot", shotBuild},
        buildEnv, tmp, 120000);
    QVERIFY2(build.ok(), qPrintable(build.show()));

    const QImage a(shotInstalled), b(shotBuild);
    QVERIFY(!a.isNull());
    QVERIFY(!b.isNull());
    // The window's grab: the size of the build tree's window at its defaults (no saved
    // geometry in either HOME), and one that holds the 3D view and the plots.
    QCOMPARE(a.size(), b.size());
    QVERIFY2(a.width() >= 800 && a.height() >= 600,
             qPrintable(QString("%1x%2").arg(a.width()).arg(a.height())));
    // The demo robot's two tubes, drawn in their colours (tst_app_render's threshold).
    for (int tube = 0; tube < 2; ++tube) {
        const int n = ctr::test::countHue(a, ctr::ui::BackboneView::tubeColor(tube));
        qInfo("tube %d: %d pixels of its colour in the installed program's window "
              "(the build tree's: %d)",
              tube + 1, n, ctr::test::countHue(b, ctr::ui::BackboneView::tubeColor(tube)));
        QVERIFY2(n > 100, qPrintable(QString("tube %1: %2 pixels").arg(tube + 1).arg(n)));
    }

    // The installed program mapped the prefix's simulator plugin and nothing of the build tree.
    QVERIFY2(!mapped.isEmpty(), "the installed ctrsense process was never seen running");
    const QString simulator =
        QDir(installed(kPluginDir)).canonicalPath() + "/libctrsense_device_simulator.so";
    QVERIFY2(mapped.contains(simulator), qPrintable(QStringList(mapped.values()).join('\n')));
    for (const QString& f : mapped) QVERIFY2(buildTreePathIn(f).isEmpty(), qPrintable(f));
    const QString log = ldDebugLog("gui");
    QVERIFY2(filesIn(log).contains(simulator), qPrintable(log.left(3000)));
    const QString leak = buildTreeFileLoaded(log);
    QVERIFY2(leak.isEmpty(), qPrintable("the loader tried " + leak));
}

void TestInstall::desktopEntry() {
    const QString file = installed(kDataRootDir + "/applications/ctrsense.desktop");
    // The keys that tie it to the installed files (freedesktop.org Desktop Entry 1.4: the newest
    // version that Debian 12's desktop-file-validate 0.26 knows).
    QMap<QString, QString> entry;
    const QList<QByteArray> lines = readAll(file).split('\n');
    QCOMPARE(lines.value(0), QByteArray("[Desktop Entry]"));
    for (const QByteArray& l : lines.mid(1)) {
        QVERIFY2(!l.startsWith('['), "one group only");
        const qsizetype eq = l.indexOf('=');
        if (eq > 0) entry.insert(QString::fromUtf8(l.left(eq)), QString::fromUtf8(l.mid(eq + 1)));
    }
    QCOMPARE(entry.value("Type"), QStringLiteral("Application"));
    const QString exec = entry.value("Exec").section(' ', 0, 0);
    QVERIFY2(QFileInfo(installed(kBinDir + '/' + exec)).isExecutable(), qPrintable(exec));
    QCOMPARE(exec, QStringLiteral("ctrsense"));
    QCOMPARE(entry.value("Icon"), QStringLiteral("ctrsense"));  // .../apps/ctrsense.svg
    QVERIFY(entry.value("Categories").split(';').contains("Science"));

    const QString validate = QStandardPaths::findExecutable("desktop-file-validate");
    if (validate.isEmpty()) QSKIP("desktop-file-validate missing (package desktop-file-utils)");
    const Run r = runProgram(validate, {file}, QProcessEnvironment(), m_workDir, 30000);
    QVERIFY2(r.ok() && r.out.trimmed().isEmpty() && r.err.trimmed().isEmpty(),
             qPrintable(r.show()));
}

void TestInstall::icon() {
    const QString file = installed(kDataRootDir + "/icons/hicolor/scalable/apps/ctrsense.svg");
    QXmlStreamReader xml(readAll(file));
    QString rootName, viewBox;
    int paths = 0;
    while (!xml.atEnd()) {
        if (xml.readNext() != QXmlStreamReader::StartElement) continue;
        if (rootName.isEmpty()) {
            rootName = xml.name().toString();
            viewBox = xml.attributes().value("viewBox").toString();
        }
        if (xml.name() == QLatin1String("path")) ++paths;
    }
    QVERIFY2(!xml.hasError(), qPrintable(xml.errorString()));
    QCOMPARE(rootName, QStringLiteral("svg"));
    QCOMPARE(viewBox, QStringLiteral("0 0 64 64"));  // square: an application icon
    QVERIFY(paths >= 3);

    QImageReader reader(file, "svg");
    if (!reader.canRead()) QSKIP("Qt's SVG image plugin missing (package libqt6svg6)");
    reader.setScaledSize(QSize(128, 128));
    const QImage img = reader.read().convertToFormat(QImage::Format_ARGB32);
    QCOMPARE(img.size(), QSize(128, 128));
    img.save(QDir(m_tmp.path()).filePath("icon.png"));
    // Transparent around the drawing, and the three tubes in the 3D view's colours.
    QCOMPARE(qAlpha(img.pixel(0, 0)), 0);
    QCOMPARE(qAlpha(img.pixel(127, 127)), 0);
    for (int tube = 0; tube < 3; ++tube) {
        const int n = ctr::test::countHue(img, ctr::ui::BackboneView::tubeColor(tube));
        QVERIFY2(n > 100, qPrintable(QString("tube %1: %2 pixels").arg(tube + 1).arg(n)));
    }
}

// ---------------------------------------------------------------------------------------------

class TestDebPackage : public QObject {
    Q_OBJECT
private slots:
    void initTestCase();
    void controlFields();
    void contents();
    void dependsAreTheLinkedLibrariesPackages();

private:
    QTemporaryDir m_tmp;
    QString m_deb;
    QMap<QString, QString> m_fields;
};

void TestDebPackage::initTestCase() {
    for (const char* tool : {"dpkg-deb", "dpkg-shlibdeps", "dpkg", "file", "readelf"})
        if (QStandardPaths::findExecutable(tool).isEmpty())
            QSKIP(qPrintable(QString("%1 missing (packages dpkg-dev, file, binutils)").arg(tool)));
    QVERIFY(m_tmp.isValid());
    const QString out = QDir(m_tmp.path()).canonicalPath() + "/package";
    const Run cpack = runProgram(QStringLiteral(CTRSENSE_CPACK),
                                 {"-G", "DEB", "--config", kBinaryDir + "/CPackConfig.cmake", "-B",
                                  out},
                                 QProcessEnvironment(), m_tmp.path(), 300000);
    QVERIFY2(cpack.ok(), qPrintable(cpack.show()));
    const QStringList debs = fileNames(out, "*.deb");
    QCOMPARE(debs.size(), qsizetype(1));
    m_deb = out + '/' + debs.first();
    qInfo("%s: %lld bytes", qPrintable(debs.first()), QFileInfo(m_deb).size());
    const Run info = runProgram("dpkg-deb", {"-f", m_deb}, QProcessEnvironment(), {}, 30000);
    QVERIFY2(info.ok(), qPrintable(info.show()));
    // "Field: value" lines; a continuation line starts with a space (the long Description).
    for (const QByteArray& l : info.out.split('\n')) {
        const qsizetype colon = l.indexOf(':');
        if (!l.startsWith(' ') && colon > 0)
            m_fields.insert(QString::fromUtf8(l.left(colon)), QString::fromUtf8(l.mid(colon + 1)).trimmed());
    }
}

void TestDebPackage::controlFields() {
    const Run info = runProgram("dpkg-deb", {"-I", m_deb}, QProcessEnvironment(), {}, 30000);
    QVERIFY2(info.ok(), qPrintable(info.show()));
    qInfo("%s", info.out.constData());
    QCOMPARE(m_fields.value("Package"), QStringLiteral("ctrsense"));
    QCOMPARE(m_fields.value("Version"), QStringLiteral(CTRSENSE_VERSION));
    QCOMPARE(m_fields.value("Section"), QStringLiteral("science"));
    QVERIFY2(QRegularExpression(R"(^.+ <[^@ ]+@[^@ ]+>$)").match(m_fields.value("Maintainer")).hasMatch(),
             qPrintable(m_fields.value("Maintainer")));
    QVERIFY(m_fields.value("Description").contains("continuum robot"));
    QVERIFY(!m_fields.value("Architecture").isEmpty());
    // The runtime libraries, never a development package.
    const QString depends = m_fields.value("Depends");
    for (const char* p : {"libc6", "libqt6core6", "libqt6widgets6", "libqt6serialport6"})
        QVERIFY2(depends.contains(QLatin1String(p)), qPrintable(depends));
    QVERIFY2(!depends.contains("-dev"), qPrintable(depends));
}

void TestDebPackage::contents() {
    const Run list = runProgram("dpkg-deb", {"-c", m_deb}, QProcessEnvironment(), {}, 30000);
    QVERIFY2(list.ok(), qPrintable(list.show()));
    QSet<QString> paths;
    for (const QByteArray& l : list.out.split('\n')) {
        const qsizetype dot = l.indexOf(" ./");
        if (dot >= 0) paths.insert(QString::fromUtf8(l.mid(dot + 1)).trimmed());
    }
    // The package installs under /usr (CPACK_PACKAGING_INSTALL_PREFIX).
    QStringList expected;
    for (const QString& p : kPrograms) expected << "./usr/" + kBinDir + '/' + p;
    expected << "./usr/" + kLibDir + "/libctr_devices.so";
    for (const QString& p : fileNames(kBuildPluginDir, "*.so"))
        expected << "./usr/" + kPluginDir + '/' + p;
    expected << "./usr/" + kDataRootDir + "/applications/ctrsense.desktop"
             << "./usr/" + kDataRootDir + "/icons/hicolor/scalable/apps/ctrsense.svg"
             << "./usr/" + kDataDir + "/robots/robot-paper-two-tube.json"
             << "./usr/" + kDataDir + "/rigs/sim-fake-drive-tracker.json";
    for (const QString& e : expected)
        QVERIFY2(paths.contains(e), qPrintable(e + " is not in the package"));
}

void TestDebPackage::dependsAreTheLinkedLibrariesPackages() {
    // Unpack, then for every ELF file: the libraries it links (NEEDED), resolved where this
    // machine resolves them (ldd), and the installed package of each (dpkg -S).
    const QString root = QDir(m_tmp.path()).canonicalPath() + "/root";
    const Run x = runProgram("dpkg-deb", {"-x", m_deb, root}, QProcessEnvironment(), {}, 60000);
    QVERIFY2(x.ok(), qPrintable(x.show()));
    const QStringList elves = elfFilesUnder(root);
    QVERIFY(elves.size() >= kPrograms.size() + 1 + 7);
    QSet<QString> libraries;
    for (const QString& file : elves) {
        const Run readelf = runProgram("readelf", {"-d", file}, QProcessEnvironment(), {}, 30000);
        const Run ldd = runProgram("ldd", {file}, QProcessEnvironment(), {}, 30000);
        QVERIFY2(readelf.ok() && ldd.ok(), qPrintable(readelf.show() + ldd.show()));
        QStringList needed, runpath, notFound;
        dynamicSection(readelf.out, &needed, &runpath);
        const QMap<QString, QString> resolved = lddMap(ldd.out, &notFound);
        QVERIFY2(notFound.isEmpty(), qPrintable(file + ": " + notFound.join("; ")));
        for (const QString& soname : needed) {
            const QString path = resolved.value(soname);
            QVERIFY2(!path.isEmpty(), qPrintable(file + ": " + soname + " not resolved"));
            if (!QFileInfo(path).canonicalFilePath().startsWith(root + '/')) libraries.insert(path);
        }
    }
    // dpkg knows a file by the path its package installed it at: with merged /usr, ldd's
    // /lib/x86_64-linux-gnu/libc.so.6 may be registered as that or as /usr/lib/..., and a
    // soname link as itself or only its target.
    const auto spellings = [](const QString& lib) {
        QStringList all;
        for (const QString& p : {lib, QFileInfo(lib).canonicalFilePath()}) {
            all << p;
            if (p.startsWith("/usr/lib/")) all << p.mid(4);
            else if (p.startsWith("/lib/")) all << "/usr" + p;
        }
        all.removeDuplicates();
        return all;
    };
    QStringList queries;
    for (const QString& lib : libraries) queries << spellings(lib);
    queries.removeDuplicates();
    // Exit 1 when some spellings are unknown to dpkg: each library needs one that is known.
    const Run s = runProgram("dpkg", QStringList{"-S"} + queries, QProcessEnvironment(), {}, 60000);
    QVERIFY2(s.finished, qPrintable(s.show()));
    QMap<QString, QStringList> owners;  // path -> packages
    for (const QByteArray& l : s.out.split('\n')) {
        const qsizetype sep = l.indexOf(": ");
        if (sep < 0) continue;
        for (const QString& pkg : QString::fromUtf8(l.left(sep)).split(", "))
            owners[QString::fromUtf8(l.mid(sep + 2)).trimmed()] << pkg.section(':', 0, 0);
    }
    QSet<QString> packages;
    for (const QString& lib : libraries) {
        QStringList pkgs;
        for (const QString& p : spellings(lib)) pkgs << owners.value(p);
        QVERIFY2(!pkgs.isEmpty(), qPrintable(lib + ": no package owns it\n" + s.show()));
        for (const QString& p : pkgs) packages.insert(p);
    }

    QSet<QString> depends;
    for (const QString& item : m_fields.value("Depends").split(',', Qt::SkipEmptyParts))
        for (const QString& alternative : item.split('|'))
            depends.insert(alternative.trimmed().section(' ', 0, 0).section('(', 0, 0));
    QStringList want(packages.values()), have(depends.values());
    want.sort();
    have.sort();
    qInfo("the linked libraries' packages: %s", qPrintable(want.join(", ")));
    QCOMPARE(have, want);
}

// ---------------------------------------------------------------------------------------------

int main(int argc, char** argv) {
    QApplication app(argc, argv);  // QImageReader's SVG plugin and QImage need a Gui app
    // `tst_install deb [QtTest options]`: the package; otherwise the installed tree.
    if (argc > 1 && qstrcmp(argv[1], "deb") == 0) {
        TestDebPackage t;
        QStringList args = app.arguments();
        args.removeAt(1);
        return QTest::qExec(&t, args);
    }
    TestInstall t;
    return QTest::qExec(&t, argc, argv);
}

#include "tst_install.moc"
