// The operator window on the offscreen platform (label ui): it starts on the simulated robot,
// the controls change the configuration the estimator uses, invalid requests are refused with a
// reason, settings round-trip, failing plugins are reported. No wall-clock assertions.
// Issue 8: a settings value that is unparsable or out of range takes its default and is named
// in the Messages dock; a settings file that is not a regular file is not used; the status bar
// counts the statuses by their words.
#include <QDir>
#include <QDoubleSpinBox>
#include <QLabel>
#include <QLineEdit>
#include <QPointer>
#include <QPushButton>
#include <QTableWidget>
#include <QSettings>
#include <QStatusBar>
#include <QTemporaryDir>
#include <QSignalSpy>
#include <QDateTime>
#include <QDockWidget>
#include <QtTest>

#include "qtest_ctr.h"  // QCOMPARE on ctrsense enums prints names (the toString trap)
#include "ctr/session.h"
#include "widgets/session_timeline.h"
#include "session_recorder.h"
#include <sys/stat.h>

#include <cmath>

#include "ctr/devices/device.h"
#include "ctr/devices/device_registry.h"
#include "ctr/devices/device_uri.h"
#include "ctr/devices/rig.h"
#include "device_settings_form.h"
#include "estimator_worker.h"
#include "gui_settings.h"
#include "main_window.h"
#include "rig_runner.h"
#include "view3d/backbone_view.h"
#include "widgets/estimator_settings.h"
#include "widgets/tube_controls.h"

using namespace ctr;
using namespace ctr::gui;

class TestMainWindow : public QObject {
    Q_OBJECT
private slots:
    void initTestCase();
    void startsOnTheSimulatedRobot();
    void controlsChangeTheEstimatorsConfiguration();
    void invalidConfigurationIsRefused();
    void settingsRoundTrip();
    void failingPluginsAreReported();
    void lowSampleRateCapsTheFilterCutoff();
    void settingsReaderTakesDefaultsForBadValues_data();
    void settingsReaderTakesDefaultsForBadValues();
    void settingsReaderReadsGoodValues();
    void badSettingsValueIsNamedInTheMessagesDock();
    void unusableSettingsFileIsNotUsed();
    void preloadedRobotIsUsed();
    void statusBarTexts();
    void silentSourceMakesTheShapeStale();
    void rigWithAMissingDeviceRunsTheRest();
    void exampleRigRunsThreeDevicesAndTheDrive();
    void devicesFormRestartsTheDeviceWithNewSettings();
    void tareIsSavedToTheRigFile();
    void recordButtonRecordsTheRigAsASession();
    void sessionIsReviewedWithTheTimeline();

private:
    /// Writes `text` to a new INI file in the test's directory and returns its path.
    QString writeIni(const QString& name, const QByteArray& text) const {
        const QString path = m_dir.filePath(name);
        QFile f(path);
        if (!f.open(QIODevice::WriteOnly | QIODevice::Truncate)) return {};
        f.write(text);
        return path;
    }
    QTemporaryDir m_dir;
    MainWindowOptions options(const QString& ini) const {
        MainWindowOptions o;
        o.settingsPath = m_dir.filePath(ini);
        o.realisticNoise = false;
        return o;
    }
    /// Options running the rig file at rigPath with its robot, as main does for --rig.
    MainWindowOptions rigOptions(const QString& ini, const QString& rigPath) const {
        MainWindowOptions o = options(ini);
        o.rigPath = rigPath;
        o.rig = devices::loadRigFile(rigPath);
        o.robotPath = o.rig->robotPath(rigPath);
        o.robot = loadRobotFile(o.robotPath.toStdString());
        return o;
    }
    /// A writable copy of the example rig and its robot (at the same relative path) in dir;
    /// returns the rig's path, empty on failure.
    static QString copyExampleRig(const QTemporaryDir& dir) {
        const QString rig = dir.filePath("rigs/rig.json");
        const bool ok =
            dir.isValid() && QDir(dir.path()).mkpath("rigs") && QDir(dir.path()).mkpath("robots") &&
            QFile::copy(CTRSENSE_SOURCE_DIR "/resources/rigs/sim-fake-drive-tracker.json", rig) &&
            QFile::copy(CTRSENSE_SOURCE_DIR "/resources/robots/robot-paper-two-tube.json",
                        dir.filePath("robots/robot-paper-two-tube.json")) &&
            QFile::setPermissions(rig, QFile::ReadOwner | QFile::WriteOwner);
        return ok ? rig : QString();
    }
};

void TestMainWindow::initTestCase() {
    qputenv("CTRSENSE_PLUGIN_PATH", CTRSENSE_BINARY_DIR "/plugins");
    QVERIFY(m_dir.isValid());
}

void TestMainWindow::startsOnTheSimulatedRobot() {
    MainWindow w(options("a.ini"));
    w.show();
    QVERIFY(w.view()->isPlaceholder());  // offscreen: no OpenGL, the placeholder, no crash
    QCOMPARE(w.robot().tubeCount(), 2);
    QTRY_VERIFY_WITH_TIMEOUT(w.latestSnapshot().estimates > 10, 20000);
    QCOMPARE(w.latestSnapshot().status, EstimateStatus::Ok);
    QVERIFY(w.latestSnapshot().estimate.count > 100);
    QVERIFY(w.frameCount() > 0);
}

namespace {
/// The spin boxes of the tube controls in layout order: per tube alpha (deg), beta (mm).
QList<QDoubleSpinBox*> spinBoxes(QWidget* controls) {
    QList<QDoubleSpinBox*> boxes = controls->findChildren<QDoubleSpinBox*>();
    return boxes;
}
QDoubleSpinBox* boxWithSuffix(QWidget* controls, const QString& suffix, int index) {
    int seen = 0;
    for (QDoubleSpinBox* b : spinBoxes(controls))
        if (b->suffix().contains(suffix) && seen++ == index) return b;
    return nullptr;
}
}  // namespace

void TestMainWindow::controlsChangeTheEstimatorsConfiguration() {
    MainWindow w(options("b.ini"));
    w.show();
    QTRY_VERIFY_WITH_TIMEOUT(w.latestSnapshot().estimates > 0, 20000);
    const Vec3 tipBefore = w.latestSnapshot().estimate.tip_B().p;
    QDoubleSpinBox* alpha2 = boxWithSuffix(w.tubeControls(), "°", 1);
    QVERIFY2(alpha2, "no alpha spin box for tube 2");
    alpha2->setValue(90.0);  // as the operator would type it
    // The worker's published configuration follows (radians, SI inside: 1e-9 tolerance).
    QTRY_VERIFY_WITH_TIMEOUT(std::abs(w.latestSnapshot().q.alpha[1] - M_PI / 2) < 1e-9, 20000);
    QTRY_VERIFY_WITH_TIMEOUT(
        (w.latestSnapshot().estimate.tip_B().p - tipBefore).norm() > 0.01, 20000);
}

void TestMainWindow::invalidConfigurationIsRefused() {
    MainWindow w(options("c.ini"));
    w.show();
    QTRY_VERIFY_WITH_TIMEOUT(w.latestSnapshot().estimates > 0, 20000);
    QDoubleSpinBox* beta2 = boxWithSuffix(w.tubeControls(), "mm", 1);
    QVERIFY(beta2);
    // Pull the outer tube back 50 mm: beta_1 (0) > beta_2 (-50 mm) breaks beta_1 <= beta_2.
    beta2->setValue(-50.0);
    QTRY_VERIFY_WITH_TIMEOUT(w.statusBar()->currentMessage().contains("Refused"), 5000);
    QVERIFY2(w.statusBar()->currentMessage().contains("tube 1"),
             qPrintable(w.statusBar()->currentMessage()));
    // The estimator kept the last valid configuration.
    QTest::qWait(200);
    QCOMPARE(w.latestSnapshot().q.beta[1], 0.0);
}

void TestMainWindow::settingsRoundTrip() {
    QSize savedSize;
    {
        MainWindow w(options("d.ini"));
        ui::EstimatorSettings s = w.estimatorSettings()->settings();
        s.estimator.scheme = Scheme::Midpoint2;
        s.estimator.linksPerSegment = 37;
        s.filterOrder = 3;
        s.filterCutoffHz = 12.5;
        s.model = EstimatorModel::Both;
        w.estimatorSettings()->setSettings(s);
        w.resize(1234, 1001);
        savedSize = w.size();  // after the docks' minimum sizes
        w.saveSettings();
    }
    MainWindow again(options("d.ini"));
    const ui::EstimatorSettings s = again.estimatorSettings()->settings();
    QCOMPARE(s.estimator.scheme, Scheme::Midpoint2);
    QCOMPARE(s.estimator.linksPerSegment, 37);
    QCOMPARE(s.filterOrder, 3);
    QCOMPARE(s.filterCutoffHz, 12.5);
    QCOMPARE(s.model, EstimatorModel::Both);
    QCOMPARE(again.size(), savedSize);
}

void TestMainWindow::failingPluginsAreReported() {
    // The deliberately broken plugins the devices/ build makes for tests (wrong IID, wrong API
    // version, no factory interface, not a plugin at all).
    const QByteArray broken = CTRSENSE_BINARY_DIR "/test-plugins";
    qputenv("CTRSENSE_PLUGIN_PATH", CTRSENSE_BINARY_DIR "/plugins:" + broken);
    MainWindow w(options("e.ini"));
    qputenv("CTRSENSE_PLUGIN_PATH", CTRSENSE_BINARY_DIR "/plugins");
    int reported = 0;
    for (const QString& m : w.messages())
        reported += m.contains("plugin:") && m.contains("ctrsense_test_");
    // Each broken file is named in its own message (4 of them).
    QVERIFY2(reported >= 4, qPrintable(w.messages().join("\n")));
    // The good plugin still runs.
    QTRY_VERIFY_WITH_TIMEOUT(w.latestSnapshot().estimates > 0, 20000);
}

void TestMainWindow::lowSampleRateCapsTheFilterCutoff() {
    // --rate 50: the default 30 Hz cutoff is above Nyquist (25 Hz). The window caps it and the
    // estimator runs, instead of its constructor rejecting the settings.
    MainWindowOptions o = options("low_rate.ini");
    o.restoreSettings = false;
    o.sampleRateHz = 50;
    MainWindow w(o);
    QVERIFY(w.worker());
    QVERIFY(w.estimatorSettings()->settings().filterCutoffHz < 25.0);
    QTRY_VERIFY_WITH_TIMEOUT(w.latestSnapshot().estimates > 0, 30000);
}

void TestMainWindow::settingsReaderTakesDefaultsForBadValues_data() {
    QTest::addColumn<QByteArray>("ini");
    QTest::addColumn<QString>("message");
    // Each value takes its DEFAULT, not the nearest extreme, and the message quotes it.
    QTest::newRow("unknown scheme")
        << QByteArray("[estimator]\nscheme=rk4\n")
        << "settings: estimator/scheme: 'rk4' is not paper, midpoint or midpoint2; using the "
           "default midpoint2";
    QTest::newRow("links 1e9")
        << QByteArray("[estimator]\nlinks=1e9\n")
        << "settings: estimator/links: '1e9' is not a whole number in 1..1000; using the default 50";
    QTest::newRow("links 1000000000")
        << QByteArray("[estimator]\nlinks=1000000000\n")
        << "settings: estimator/links: '1000000000' is not a whole number in 1..1000; using the "
           "default 50";
    QTest::newRow("links 0") << QByteArray("[estimator]\nlinks=0\n")
                             << "settings: estimator/links: '0' is not a whole number";
    QTest::newRow("cutoff abc")
        << QByteArray("[estimator]\nfilterCutoffHz=abc\n")
        << "settings: estimator/filterCutoffHz: 'abc' is not a number in 0.1..4000 Hz; using the "
           "default 30 Hz";
    QTest::newRow("cutoff nan") << QByteArray("[estimator]\nfilterCutoffHz=nan\n")
                                << "settings: estimator/filterCutoffHz: 'nan' is not a number";
    QTest::newRow("cutoff 1e300") << QByteArray("[estimator]\nfilterCutoffHz=1e300\n")
                                  << "settings: estimator/filterCutoffHz: '1e300' is not a number";
    QTest::newRow("order 12") << QByteArray("[estimator]\nfilterOrder=12\n")
                              << "settings: estimator/filterOrder: '12' is not a whole number in "
                                 "1..8; using the default 5";
    QTest::newRow("gravity maybe") << QByteArray("[estimator]\ngravity=maybe\n")
                                   << "settings: estimator/gravity: 'maybe' is not true or false; "
                                      "using the default true";
    QTest::newRow("model") << QByteArray("[estimator]\nmodel=neural\n")
                           << "settings: estimator/model: 'neural' is not algorithm1, cosserat or "
                              "both; using the default algorithm1";
    QTest::newRow("filter on") << QByteArray("[estimator]\nfilterOn=yes please\n")
                               << "settings: estimator/filterOn: 'yes please' is not true or false";
    // An unquoted comma makes a list: not a value of ours.
    QTest::newRow("list") << QByteArray("[estimator]\nlinks=1,2\n")
                          << "settings: estimator/links: '1,2' is not a whole number";
    // Control bytes are escaped, long values cut (ctr::quoteExcerpt).
    QTest::newRow("escape sequence") << QByteArray("[estimator]\nscheme=\x1b[2Jpaper\n")
                                     << "settings: estimator/scheme: '\\x1b[2Jpaper' is not";
    QTest::newRow("long value") << QByteArray("[estimator]\nscheme=" + QByteArray(5000, 'a') + "\n")
                                << "settings: estimator/scheme: '" + QString(40, 'a') +
                                       "'... (5000 bytes) is not";
    QTest::newRow("dark theme") << QByteArray("[theme]\ndark=2\n")
                                << "settings: theme/dark: '2' is not true or false; using the "
                                   "default false";
    QTest::newRow("overlay") << QByteArray("[overlay]\ntruth=perhaps\n")
                             << "settings: overlay/truth: 'perhaps' is not true or false; using "
                                "the default (the view's)";
}

void TestMainWindow::settingsReaderTakesDefaultsForBadValues() {
    QFETCH(QByteArray, ini);
    QFETCH(QString, message);
    const QString path = writeIni(QString("bad_%1.ini").arg(QTest::currentDataTag()).replace(' ', '_'), ini);
    QSettings file(path, QSettings::IniFormat);
    const GuiSettingsRead read = readGuiSettings(file);
    QCOMPARE(read.messages.size(), 1);
    QVERIFY2(read.messages[0].startsWith(message), qPrintable(read.messages[0]));
    // Everything is the default, the bad value included.
    QVERIFY(read.settings.estimator == ui::EstimatorSettings{});
    QCOMPARE(read.settings.estimator.estimator.scheme, Scheme::Midpoint2);
    QCOMPARE(read.settings.estimator.estimator.linksPerSegment, 50);
    QCOMPARE(read.settings.estimator.filterCutoffHz, 30.0);
    QCOMPARE(read.settings.darkTheme, false);
    QVERIFY(read.settings.overlays.isEmpty());
}

void TestMainWindow::settingsReaderReadsGoodValues() {
    const QString path = writeIni("good.ini",
                                  "[estimator]\nscheme=paper\nlinks=1000\ngravity=false\n"
                                  "model=both\nfilterOn=0\nfilterOrder=1\nfilterCutoffHz=0.1\n"
                                  "[theme]\ndark=TRUE\n[overlay]\ntruth=false\ntip=1\n"
                                  "[robot]\npath=/some/robot.json\n");
    QSettings file(path, QSettings::IniFormat);
    const GuiSettingsRead read = readGuiSettings(file);
    QVERIFY2(read.messages.isEmpty(), qPrintable(read.messages.join("\n")));
    const ui::EstimatorSettings& e = read.settings.estimator;
    QCOMPARE(e.estimator.scheme, Scheme::Paper);  // still selectable
    QCOMPARE(e.estimator.linksPerSegment, 1000);  // the limits themselves are in range
    QCOMPARE(e.estimator.gravity, false);
    QCOMPARE(e.model, EstimatorModel::Both);
    QCOMPARE(e.filterOn, false);
    QCOMPARE(e.filterOrder, 1);
    QCOMPARE(e.filterCutoffHz, 0.1);
    QCOMPARE(read.settings.darkTheme, true);
    QCOMPARE(read.settings.robotPath, QString("/some/robot.json"));
    QCOMPARE(read.settings.overlays.size(), 2);
    QCOMPARE(read.settings.overlays.value("overlay/truth", true), false);
    QCOMPARE(read.settings.overlays.value("overlay/tip", false), true);
    // Written and read back: the same value.
    const QString copy = m_dir.filePath("good_copy.ini");
    {
        QSettings out(copy, QSettings::IniFormat);
        writeGuiSettings(out, read.settings);
    }
    QSettings back(copy, QSettings::IniFormat);
    const GuiSettingsRead again = readGuiSettings(back);
    QVERIFY(again.messages.isEmpty());
    QVERIFY(again.settings.estimator == e);
    QCOMPARE(again.settings.overlays, read.settings.overlays);
    QCOMPARE(again.settings.robotPath, read.settings.robotPath);
}

void TestMainWindow::badSettingsValueIsNamedInTheMessagesDock() {
    const QString path = writeIni("bad_window.ini",
                                  "[estimator]\nscheme=bogus\nfilterCutoffHz=abc\nlinks=1e9\n"
                                  "filterOrder=3\n");
    MainWindowOptions o = options("unused.ini");
    o.settingsPath = path;
    MainWindow w(o);
    const ui::EstimatorSettings s = w.estimatorSettings()->settings();
    QCOMPARE(s.estimator.scheme, Scheme::Midpoint2);
    QCOMPARE(s.filterCutoffHz, 30.0);                 // not 0.1 or 4000
    QCOMPARE(s.estimator.linksPerSegment, 50);        // not 1000
    QCOMPARE(s.filterOrder, 3);                       // the good value next to them stays
    const QString all = w.messages().join("\n");
    for (const char* expected : {"settings: estimator/scheme: 'bogus'",
                                 "settings: estimator/filterCutoffHz: 'abc' is not a number",
                                 "settings: estimator/links: '1e9'"})
        QVERIFY2(all.contains(expected), qPrintable(all));
    QTRY_VERIFY_WITH_TIMEOUT(w.latestSnapshot().estimates > 0, 20000);  // and it runs
}

void TestMainWindow::unusableSettingsFileIsNotUsed() {
    // A FIFO as the settings file: reading it would block the GUI thread. The window starts on
    // the defaults, says why, and does not write into it.
    const QString fifo = m_dir.filePath("settings.fifo");
    QCOMPARE(::mkfifo(QFile::encodeName(fifo).constData(), 0600), 0);
    MainWindowOptions o = options("unused.ini");
    o.settingsPath = fifo;
    MainWindow w(o);
    QVERIFY(w.estimatorSettings()->settings() == ui::EstimatorSettings{});
    const QString all = w.messages().join("\n");
    QVERIFY2(all.contains("settings: " + fifo + ": is a FIFO (named pipe), not a regular file; "
                          "settings are neither read nor saved"),
             qPrintable(all));
    w.saveSettings();  // must not block either
    // Still the FIFO: saving would have replaced it with a regular file (or blocked on it).
    struct stat st {};
    QCOMPARE(::stat(QFile::encodeName(fifo).constData(), &st), 0);
    QVERIFY(S_ISFIFO(st.st_mode));
    QCOMPARE(settingsFileProblem(m_dir.filePath("does-not-exist-yet.ini")), QString());
    QCOMPARE(settingsFileProblem(m_dir.path()), m_dir.path() + ": is a directory, not a regular file");
}

void TestMainWindow::preloadedRobotIsUsed() {
    // main loads --robot before the window (to exit 1 on a bad file): the window takes it as
    // it is, named by its path.
    const QString path = CTRSENSE_SOURCE_DIR "/resources/robots/robot-nitinol-three-tube.json";
    MainWindowOptions o = options("robot.ini");
    o.robot = loadRobotFile(path.toStdString());
    o.robotPath = path;
    MainWindow w(o);
    QCOMPARE(w.robot().tubeCount(), 3);
    QCOMPARE(w.robot().name, o.robot->name);
    w.saveSettings();
    QSettings saved(m_dir.filePath("robot.ini"), QSettings::IniFormat);
    QCOMPARE(saved.value("robot/path").toString(), path);
    // A remembered robot that no longer loads: the bundled example, and the reason.
    const QString gone = writeIni("gone.ini", "[robot]\npath=" + m_dir.filePath("gone.json").toUtf8() + "\n");
    MainWindowOptions g = options("unused.ini");
    g.settingsPath = gone;
    MainWindow fallback(g);
    QCOMPARE(fallback.robot().tubeCount(), 2);
    const QString all = fallback.messages().join("\n");
    QVERIFY2(all.contains("robot: " + m_dir.filePath("gone.json") +
                          ": cannot open file: No such file or directory (using the bundled example)"),
             qPrintable(all));
}

void TestMainWindow::statusBarTexts() {
    // A hand-made snapshot: 4 failed samples of 1000, the newest an outlier.
    Snapshot s;
    s.sequence = 999;
    s.skipped = 2;
    s.failed = 4;
    for (int i = 0; i < 996; ++i) s.statusCounts.add(EstimateStatus::Ok);
    for (int i = 0; i < 3; ++i) s.statusCounts.add(EstimateStatus::Outlier);
    s.statusCounts.add(EstimateStatus::Saturated);
    s.status = EstimateStatus::Outlier;
    QCOMPARE(statusCountersText(s), QString::fromUtf8("skipped 2 | failed 4 (outlier 3 · saturated 1)"));
    QCOMPARE(statusEstimateText(s), QString("estimate: outlier in the wrench stream"));
    s.plotDropped = 7;
    QCOMPARE(statusCountersText(s),
             QString::fromUtf8("skipped 2 | failed 4 (outlier 3 · saturated 1) | plot gaps 7"));
    // Nothing failed: no parenthesis; the newest ok.
    Snapshot ok;
    ok.sequence = 10;
    for (int i = 0; i < 11; ++i) ok.statusCounts.add(EstimateStatus::Ok);
    QCOMPARE(statusCountersText(ok), QString("skipped 0 | failed 0"));
    QCOMPARE(statusEstimateText(ok), QString("estimate ok"));
    QCOMPARE(statusEstimateText(Snapshot{}), QString("no estimate yet"));
    // The window shows them: on the simulated robot, all ok.
    MainWindow w(options("status.ini"));
    w.show();
    QTRY_VERIFY_WITH_TIMEOUT(w.findChild<QLabel*>("status.estimate")->text() == "estimate ok",
                             20000);
    QVERIFY(w.findChild<QLabel*>("status.counters")->text().startsWith("skipped "));
}

void TestMainWindow::silentSourceMakesTheShapeStale() {
    // Issue 9: a source that falls silent (here: stopped) greys the shape and says since when
    // within 0.5 s (ctr::kStaleAfterNs) plus a frame; live again when samples flow.
    MainWindow w(options("stale.ini"));
    w.show();
    QTRY_VERIFY_WITH_TIMEOUT(w.latestSnapshot().estimates > 10, 20000);
    QVERIFY(!w.view()->isStale());
    QVERIFY(w.source());
    w.source()->stop();
    QTRY_VERIFY_WITH_TIMEOUT(w.view()->isStale(), 5000);
    const QLabel* label = w.findChild<QLabel*>("status.estimate");
    QVERIFY(label);
    QTRY_VERIFY_WITH_TIMEOUT(label->text().startsWith("estimate: stale"), 5000);
    QVERIFY(w.source()->start());
    QTRY_VERIFY_WITH_TIMEOUT(!w.view()->isStale(), 5000);
}

void TestMainWindow::rigWithAMissingDeviceRunsTheRest() {
    // Issue 9: a rig whose tracker's plugin is missing: the window says which device and why,
    // lists both in the Devices dock, and estimates with the rest (the simulated sensor).
    MainWindowOptions o = options("rig.ini");
    devices::Rig rig;
    rig.name = "two devices";
    rig.devices = {{"sensor", "sim://?rate_hz=500&realistic_noise=0", {devices::RigRole::Wrench,
                                                                       devices::RigRole::Drive}},
                   {"tracker", "nosuchtracker://?rate_hz=100", {devices::RigRole::Tracker}}};
    o.rig = rig;
    MainWindow w(o);
    w.show();
    QTRY_VERIFY_WITH_TIMEOUT(w.latestSnapshot().estimates > 10, 20000);
    bool named = false;
    for (const QString& m : w.messages()) named = named || (m.contains("tracker") && m.contains("nosuchtracker"));
    QVERIFY2(named, qPrintable(w.messages().join("\n")));
    auto* table = w.findChild<QTableWidget*>("devices.table");
    QVERIFY(table);
    QTRY_COMPARE_WITH_TIMEOUT(table->rowCount(), 2, 5000);
    QTRY_COMPARE_WITH_TIMEOUT(table->item(0, 2)->text(), QString("running"), 5000);
    QCOMPARE(table->item(1, 2)->text(), QString("not made"));
    QVERIFY(table->item(1, 7)->text().contains("nosuchtracker"));
    // The sample rate column follows the device (500 Hz, within 20 %).
    QTRY_VERIFY_WITH_TIMEOUT(std::abs(table->item(0, 3)->text().toDouble() - 500) < 100, 5000);
    // Disconnect and connect again from the dock.
    auto* button = w.findChild<QPushButton*>("devices.connect.0");
    QVERIFY(button);
    QCOMPARE(button->text(), QString("Disconnect"));
    button->click();
    QTRY_COMPARE_WITH_TIMEOUT(table->item(0, 2)->text(), QString("stopped"), 5000);
    QCOMPARE(button->text(), QString("Connect"));
    button->click();
    QTRY_COMPARE_WITH_TIMEOUT(table->item(0, 2)->text(), QString("running"), 5000);
}

void TestMainWindow::exampleRigRunsThreeDevicesAndTheDrive() {
    // The issue's "done when": the example rig (simulated sensor, fake drive, fake tracker, as
    // plugins) runs; the Devices dock shows each; the drive moves per "Go" (real hardware's
    // default), never while the estimate is stale; Esc stops it.
    const MainWindowOptions o = rigOptions(
        "example-rig.ini", CTRSENSE_SOURCE_DIR "/resources/rigs/sim-fake-drive-tracker.json");
    MainWindow w(o);
    w.show();
    auto* table = w.findChild<QTableWidget*>("devices.table");
    QVERIFY(table);
    QTRY_COMPARE_WITH_TIMEOUT(table->rowCount(), 3, 5000);
    for (int i = 0; i < 3; ++i)
        QTRY_VERIFY2_WITH_TIMEOUT(table->item(i, 2)->text() == "running",
                                  qPrintable(table->item(i, 0)->text() + ": " +
                                             table->item(i, 2)->text() + " " +
                                             table->item(i, 7)->text()),
                                  10000);
    QTRY_VERIFY_WITH_TIMEOUT(w.latestSnapshot().estimates > 10, 20000);
    QTRY_VERIFY_WITH_TIMEOUT(w.latestSnapshot().markers.count > 0, 10000);  // the tracker's
    QVERIFY(!w.followsSliders());  // a drive device: go per move
    // A move: nothing happens until Go; then the estimator's configuration (the drive's actual
    // positions) gets there.
    QDoubleSpinBox* alpha2 = boxWithSuffix(w.tubeControls(), "°", 1);
    QVERIFY(alpha2);
    alpha2->setValue(20.0);
    QTest::qWait(300);
    QVERIFY(std::abs(w.latestSnapshot().q.alpha[1]) < 1e-9);
    auto* go = w.findChild<QAction*>("drive.go");
    QVERIFY(go && go->isEnabled());
    go->trigger();
    QTRY_VERIFY_WITH_TIMEOUT(std::abs(w.latestSnapshot().q.alpha[1] - 20.0 * M_PI / 180) < 1e-6,
                             20000);
    // Esc: the emergency stop reaches the drive.
    QTest::keyClick(&w, Qt::Key_Escape);
    QTRY_VERIFY_WITH_TIMEOUT(w.messages().join("\n").contains("EMERGENCY STOP"), 5000);
    // No set-point while the estimate is stale.
    w.source()->stop();
    QTRY_VERIFY_WITH_TIMEOUT(w.view()->isStale(), 5000);
    alpha2->setValue(-20.0);
    go->trigger();
    QTRY_VERIFY_WITH_TIMEOUT(w.messages().join("\n").contains("refused: the estimate is stale"),
                             5000);
}

void TestMainWindow::devicesFormRestartsTheDeviceWithNewSettings() {
    // Issue 9: the Devices dock's settings form, the plugin's schema: Apply restarts that device
    // with the new URI through the RigRunner while the others run on; a value the schema
    // refuses is named and changes nothing. A temporary copy of the example rig (and its robot,
    // at the same relative path).
    QTemporaryDir dir;
    const QString rigPath = copyExampleRig(dir);
    QVERIFY(!rigPath.isEmpty());
    const MainWindowOptions o = rigOptions("devices-form.ini", rigPath);
    MainWindow w(o);
    w.show();
    auto* table = w.findChild<QTableWidget*>("devices.table");
    QVERIFY(table);
    QTRY_COMPARE_WITH_TIMEOUT(table->rowCount(), 3, 5000);
    for (int i = 0; i < 3; ++i)
        QTRY_COMPARE_WITH_TIMEOUT(table->item(i, 2)->text(), QString("running"), 10000);
    QTRY_VERIFY_WITH_TIMEOUT(w.latestSnapshot().estimates > 10, 20000);
    DeviceSettingsForm* form = w.deviceSettingsForm();
    QVERIFY(form && form == w.findChild<DeviceSettingsForm*>("devices.settings"));
    // The first device's form at start: the simulator's schema, filled from its URI.
    QVERIFY(form->hasDevice());
    QCOMPARE(form->scheme(), QString("sim"));
    auto* simRate = qobject_cast<QDoubleSpinBox*>(form->editor("rate_hz"));
    QVERIFY(simRate);
    QCOMPARE(simRate->value(), 1000.0);
    QCOMPARE(qobject_cast<QDoubleSpinBox*>(form->editor("marker_rate_hz"))->value(), 0.0);

    // The drive: 100 -> 200 Hz. Its speeds in mm/s and °/s, SI in the URI.
    w.selectDevice(1);
    QCOMPARE(form->scheme(), QString("fakedrive"));
    auto* driveRate = qobject_cast<QDoubleSpinBox*>(form->editor("rate_hz"));
    QVERIFY(driveRate);
    QCOMPARE(driveRate->value(), 100.0);
    QCOMPARE(qobject_cast<QDoubleSpinBox*>(form->editor("max_speed_m_s"))->suffix(),
             QString(" mm/s"));
    QCOMPARE(qobject_cast<QDoubleSpinBox*>(form->editor("max_speed_rad_s"))->suffix(),
             QString(" °/s"));
    const QPointer<devices::Device> oldDrive = w.rig()->device(1);
    const QPointer<devices::Device> sensor = w.rig()->device(0);
    const QPointer<devices::Device> tracker = w.rig()->device(2);
    QVERIFY(oldDrive && sensor && tracker);
    driveRate->setValue(200.0);
    auto* apply = form->findChild<QPushButton*>("devices.settings.apply");
    QVERIFY(apply);
    apply->click();
    QVERIFY2(form->errorText().isEmpty(), qPrintable(form->errorText()));
    QCOMPARE(w.rig()->status(1).uri, QString("fakedrive://?rate_hz=200"));
    QCOMPARE(w.rig()->rig().devices[1].uri, QString("fakedrive://?rate_hz=200"));
    QVERIFY(oldDrive.isNull());  // replaced: the old device is gone
    QVERIFY(w.rig()->device(1) != nullptr);
    QCOMPARE(w.rig()->device(1)->kind(), QString("fakedrive"));
    QTRY_COMPARE_WITH_TIMEOUT(w.rig()->status(1).state, devices::DeviceState::Running, 5000);
    QTRY_COMPARE_WITH_TIMEOUT(table->item(1, 2)->text(), QString("running"), 5000);
    QTRY_VERIFY_WITH_TIMEOUT(std::abs(w.rig()->status(1).rateHz - 200) < 40, 10000);
    // The others ran on: the same objects, running.
    QVERIFY(w.rig()->device(0) == sensor.data() && w.rig()->device(2) == tracker.data());
    QCOMPARE(table->item(0, 2)->text(), QString("running"));
    QCOMPARE(table->item(2, 2)->text(), QString("running"));
    QVERIFY(w.messages().join("\n").contains("drive: restarted with fakedrive://?rate_hz=200"));
    // The form shows the new URI's values; the rig file is not rewritten.
    QCOMPARE(qobject_cast<QDoubleSpinBox*>(form->editor("rate_hz"))->value(), 200.0);
    QCOMPARE(devices::loadRigFile(o.rigPath).devices[1].uri, QString("fakedrive://?rate_hz=100"));
    // The new drive is the estimator's and the window's: a move per Go reaches the estimate.
    const std::int64_t before = w.latestSnapshot().estimates;
    QTRY_VERIFY_WITH_TIMEOUT(w.latestSnapshot().estimates > before + 10, 20000);
    QDoubleSpinBox* alpha2 = boxWithSuffix(w.tubeControls(), "°", 1);
    QVERIFY(alpha2);
    alpha2->setValue(15.0);
    auto* go = w.findChild<QAction*>("drive.go");
    QVERIFY(go && go->isEnabled());
    go->trigger();
    QTRY_VERIFY_WITH_TIMEOUT(std::abs(w.latestSnapshot().q.alpha[1] - 15.0 * M_PI / 180) < 1e-6,
                             20000);

    // A value the schema refuses (the fake drive's DOF list): named, nothing restarted.
    auto* dofs = qobject_cast<QLineEdit*>(form->editor("dofs"));
    QVERIFY(dofs);
    const QPointer<devices::Device> drive200 = w.rig()->device(1);
    dofs->setText("alpha_9");
    apply->click();
    QVERIFY2(form->errorText().contains("dofs"), qPrintable(form->errorText()));
    QCOMPARE(w.rig()->status(1).uri, QString("fakedrive://?rate_hz=200"));
    QVERIFY(drive200 && w.rig()->device(1) == drive200.data());
    // A URI whose device cannot be made (RigRunner::replaceUri makes it first): the old device
    // runs on, the reason is on the form and in the Messages dock.
    QVERIFY(!w.applyDeviceUri(1, "fakedrive://?rate_hz=20000"));
    QVERIFY2(form->errorText().contains("rate_hz"), qPrintable(form->errorText()));
    QVERIFY(w.messages().join("\n").contains("drive: settings not applied"));
    QCOMPARE(w.rig()->status(1).uri, QString("fakedrive://?rate_hz=200"));
    QVERIFY(drive200 && w.rig()->device(1) == drive200.data());
    QCOMPARE(w.rig()->status(1).state, devices::DeviceState::Running);

    // The wrench source: 1000 -> 500 Hz. The estimator's filter follows the new rate.
    w.selectDevice(0);
    simRate = qobject_cast<QDoubleSpinBox*>(form->editor("rate_hz"));
    QVERIFY(simRate);
    simRate->setValue(500.0);
    apply->click();
    QVERIFY2(form->errorText().isEmpty(), qPrintable(form->errorText()));
    const devices::ResolvedDeviceUri now =
        devices::parseDeviceUri(w.rig()->status(0).uri, w.registry());
    QCOMPARE(now.settings.value("rate_hz").toDouble(), 500.0);
    QCOMPARE(now.settings.value("marker_rate_hz").toDouble(), 0.0);  // kept
    QVERIFY(sensor.isNull());
    QCOMPARE(w.source()->nominalSampleRateHz(), 500.0);
    QTRY_VERIFY_WITH_TIMEOUT(w.latestSnapshot().estimates > 10, 20000);
    QTRY_VERIFY_WITH_TIMEOUT(std::abs(w.latestSnapshot().sampleRateHz - 500) < 100, 10000);
    QCOMPARE(w.latestSnapshot().status, EstimateStatus::Ok);
    QCOMPARE(table->item(2, 2)->text(), QString("running"));
    // The tracker's noise in mm.
    w.selectDevice(2);
    QCOMPARE(form->scheme(), QString("faketracker"));
    QCOMPARE(qobject_cast<QDoubleSpinBox*>(form->editor("noise_m"))->suffix(), QString(" mm"));
}


void TestMainWindow::tareIsSavedToTheRigFile() {
    // Issue 9: "the rig file also holds ... its last tare with the time it was taken, so a rig
    // reopens as it was left". A tare taken in the window becomes the rig's sensor bias, saved
    // to the file with its time; the estimator's input is the same before and after the fold;
    // a file that cannot be written is named and the tare still applies.
    QTemporaryDir dir;
    const QString rigPath = copyExampleRig(dir);
    QVERIFY(!rigPath.isEmpty());
    {
        // An ideal sensor (no noise, no bias): the input is constant while nothing moves, so the
        // fold can be checked to 1e-9. The tare then removes what Algorithm 1's own weight does
        // not explain of the simulator's Cosserat truth, plus the tip mass below.
        QFile f(rigPath);
        QVERIFY(f.open(QIODevice::ReadOnly));
        QByteArray text = f.readAll();
        f.close();
        text.replace("sim://?rate_hz=1000&marker_rate_hz=0",
                     "sim://?rate_hz=1000&marker_rate_hz=0&realistic_noise=0&tip_mass_kg=0.01");
        QVERIFY(f.open(QIODevice::WriteOnly | QIODevice::Truncate));
        f.write(text);
    }
    const MainWindowOptions o = rigOptions("tare-rig.ini", rigPath);
    QVERIFY(!o.rig->tare);  // the example has none
    MainWindow w(o);
    w.show();
    QTRY_VERIFY_WITH_TIMEOUT(w.latestSnapshot().estimates > 10, 20000);
    auto* rigLabel = w.findChild<QLabel*>("devices.rig");
    QVERIFY(rigLabel);
    QVERIFY(rigLabel->text().contains("tare: none in the rig"));

    // Tare: the worker's base-frame tare, then the file's sensor-frame bias.
    QTest::qWait(200);
    const Wrench untared = w.latestSnapshot().filtered_B;
    QSignalSpy applied(w.worker(), &pipeline::EstimatorWorker::tareApplied);
    const QDateTime before = QDateTime::currentDateTimeUtc();
    w.worker()->requestTare();
    QTRY_COMPARE_WITH_TIMEOUT(applied.count(), 1, 10000);
    const Wrench tare_B = applied.at(0).at(0).value<Wrench>();
    QVERIFY(tare_B.force.norm() > 1e-3);  // the tip mass's weight, 0.098 N
    QTRY_VERIFY_WITH_TIMEOUT(w.messages().join('\n').contains("tare saved to " + rigPath), 5000);
    const devices::Rig saved = devices::loadRigFile(rigPath);
    QVERIFY(saved.tare);
    // The bias it was taken on was the robot file's (the rig had none): the stored bias removes
    // tare_B from every calibrated reading, checked on a reading through toBase.
    SensorCalibration old = o.robot->sensor, now = o.robot->sensor;
    now.tare_S = saved.tare->wrench_S;
    const Wrench raw{Vec3(1.5, -0.7, 3.2), Vec3(0.02, -0.05, 0.01)};
    QVERIFY((now.toBase(raw).force - (old.toBase(raw).force - tare_B.force)).norm() < 1e-12);
    QVERIFY((now.toBase(raw).moment - (old.toBase(raw).moment - tare_B.moment)).norm() < 1e-12);
    const QDateTime taken = QDateTime::fromString(saved.tare->takenAt, Qt::ISODateWithMs);
    QVERIFY2(taken.isValid() && taken.timeSpec() == Qt::UTC, qPrintable(saved.tare->takenAt));
    QVERIFY(taken >= before.addSecs(-1) && taken <= QDateTime::currentDateTimeUtc().addSecs(1));
    // Nothing else in the file changed.
    devices::Rig expect = *o.rig;
    expect.tare = saved.tare;
    QVERIFY(saved == expect);
    QTRY_VERIFY_WITH_TIMEOUT(rigLabel->text().contains("tare: taken " + saved.tare->takenAt), 5000);
    // After the fold the estimator's input is where the tare put it (the worker's own tare is
    // cleared, the bias holds it): the untared input minus tare_B.
    QTRY_VERIFY_WITH_TIMEOUT(w.latestSnapshot().status == EstimateStatus::Ok, 10000);
    QTest::qWait(300);
    const Wrench filtered = w.latestSnapshot().filtered_B;
    QVERIFY2((filtered.force - (untared.force - tare_B.force)).norm() < 1e-9,
             qPrintable(QString::number((filtered.force - (untared.force - tare_B.force)).norm())));
    QVERIFY((filtered.moment - (untared.moment - tare_B.moment)).norm() < 1e-9);
    // Reopened, the rig starts with that bias: the same input without taring again.
    {
        MainWindow w2(rigOptions("tare-rig-2.ini", rigPath));
        w2.show();
        QTRY_VERIFY_WITH_TIMEOUT(w2.latestSnapshot().estimates > 10, 20000);
        QTest::qWait(300);
        const Wrench f2 = w2.latestSnapshot().filtered_B;
        QVERIFY2((f2.force - filtered.force).norm() < 1e-9,
                 qPrintable(QString::number((f2.force - filtered.force).norm())));
        QVERIFY((f2.moment - filtered.moment).norm() < 1e-9);
    }

    // A rig file that cannot be written (here: a folder in its place; root ignores modes): named
    // in the Messages dock, the tare still applies for the session, the dock keeps the old one.
    QVERIFY(QFile::remove(rigPath) && QDir().mkdir(rigPath));
    const QString labelBefore = rigLabel->text();
    QSignalSpy applied2(w.worker(), &pipeline::EstimatorWorker::tareApplied);
    w.worker()->requestTare();
    QTRY_COMPARE_WITH_TIMEOUT(applied2.count(), 1, 10000);
    QTRY_VERIFY_WITH_TIMEOUT(w.messages().join('\n').contains("tare not saved to the rig file"), 5000);
    QCOMPARE(rigLabel->text(), labelBefore);
    QVERIFY(w.latestSnapshot().status == EstimateStatus::Ok);
}

void TestMainWindow::recordButtonRecordsTheRigAsASession() {
    // Issue 11: File > Record (Ctrl+R) records the running rig into a new folder of the
    // sessions folder; the status bar shows the recording; a tare and a drive move land in it.
    // A copy of the example rig: the tare below is saved into the rig file.
    QTemporaryDir rigDir;
    const QString rigPath = copyExampleRig(rigDir);
    QVERIFY(!rigPath.isEmpty());
    const MainWindowOptions o = rigOptions("record.ini", rigPath);
    MainWindow w(o);
    w.show();
    QTRY_VERIFY_WITH_TIMEOUT(w.latestSnapshot().estimates > 10, 20000);
    QTemporaryDir sessions;
    w.setSessionsFolder(sessions.path());
    auto* record = w.findChild<QAction*>("file.record");
    QVERIFY(record && record->isCheckable());
    QCOMPARE(record->shortcut(), QKeySequence("Ctrl+R"));
    record->trigger();
    QVERIFY(w.isRecording());
    QVERIFY(record->isChecked());
    auto* label = w.findChild<QLabel*>("status.recording");
    QVERIFY(label);
    QTRY_VERIFY_WITH_TIMEOUT(label->text().contains("REC") && label->text().contains("GB free"), 5000);
    QDoubleSpinBox* alpha2 = boxWithSuffix(w.tubeControls(), "°", 1);
    QVERIFY(alpha2);
    alpha2->setValue(10.0);
    QTest::qWait(300);
    auto* go = w.findChild<QAction*>("drive.go");
    QVERIFY(go && go->isEnabled());
    go->trigger();
    QTRY_VERIFY_WITH_TIMEOUT(std::abs(w.latestSnapshot().q.alpha[1] - 10.0 * M_PI / 180) < 1e-6, 20000);
    w.worker()->requestTare();
    QTest::qWait(800);
    record->trigger();
    QVERIFY(!w.isRecording());
    QVERIFY(label->text().isEmpty());
    const QStringList made = QDir(sessions.path()).entryList(QDir::Dirs | QDir::NoDotAndDotDot);
    QCOMPARE(made.size(), 1);
    QVERIFY(made[0].startsWith("session-"));
    session::Session s(QDir(sessions.path()).filePath(made[0]).toStdString());
    QVERIFY(s.indexesComplete());
    QCOMPARE(s.info().devices.size(), std::size_t{3});
    QCOMPARE(QString::fromStdString(s.info().robot.name), QString::fromStdString(w.robot().name));
    QVERIFY(s.wrench().rowCount() > 100);
    // The drive's moves, with its set-points in the cmd_ columns.
    QVERIFY(s.config());
    QVERIFY(s.config()->column("cmd_alpha_2") >= 0);
    QVERIFY2(s.config()->rowCount() >= 2, qPrintable(QString::number(s.config()->rowCount())));
    std::vector<double> cfg;
    for (std::size_t b = 0; b < s.config()->blockCount(); ++b) s.config()->readBlock(b, cfg);
    const std::size_t cc = s.config()->columns();
    const int a2 = s.config()->column("alpha_2");
    QVERIFY(std::abs(cfg[cfg.size() - cc + static_cast<std::size_t>(a2)] - 10.0 * M_PI / 180) < 1e-6);
    QVERIFY(QFileInfo(QDir(sessions.path()).filePath(made[0] + "/markers.csv")).size() > 20);
    bool tare = false, start = false, stop = false;
    for (const session::SessionEvent& e : s.readEvents()) {
        tare = tare || (e.kind == "tare" && e.values.has_value());
        start = start || e.kind == "start";
        stop = stop || e.kind == "stop";
    }
    QVERIFY(tare && start && stop);
    // A second recording goes to a new folder; closing the window ends it cleanly.
    QVERIFY(w.startRecording());
    QTest::qWait(200);
    w.close();
    QVERIFY(!w.isRecording());
    QCOMPARE(QDir(sessions.path()).entryList(QDir::Dirs | QDir::NoDotAndDotDot).size(), 2);
}

void TestMainWindow::sessionIsReviewedWithTheTimeline() {
    // Issue 11: --session opens a recorded session for review: a replay device in every role,
    // the timeline with the session's span; play moves the shared cursor; a seek lands on the
    // recorded sample and restarts the filter; File > Recent sessions remembers it.
    QTemporaryDir tmp;
    const QString dir = tmp.filePath("review");
    {
        session::SessionInfo info;
        info.startUtc = session::utcNow();
        info.robot = loadRobotFile(CTRSENSE_SOURCE_DIR "/resources/robots/robot-paper-two-tube.json");
        info.estimator.sampleRateHz = 1000;
        session::SessionWriter w(dir.toStdString(), info, {});
        for (int i = 0; i < 4000; ++i) {  // 4 s at 1 kHz
            WrenchSample s;
            s.sequence = i;
            s.t = i * 1e-3;
            s.hostNs = std::int64_t{i} * 1'000'000;
            s.raw_S.force = Vec3(0, 0, -0.05 - 1e-6 * i);
            w.appendWrench(s);
        }
        w.appendConfiguration(0, 0, Configuration::home(2), nullptr);
        QVERIFY(w.close());
    }
    MainWindowOptions o = options("review.ini");
    o.sessionPath = dir;
    MainWindow w(o);
    w.show();
    QCOMPARE(w.sessionPath(), dir);
    QVERIFY(w.source());
    QCOMPARE(w.source()->kind(), QStringLiteral("replay"));
    auto* dock = w.findChild<QDockWidget*>("dock.timeline");
    QVERIFY(dock && dock->isVisible());
    ui::SessionTimeline* t = w.timeline();
    QCOMPARE(t->strip()->t0(), 0.0);
    QCOMPARE(t->strip()->t1(), 3.999);
    // Paused on the first sample (autoplay off); play: the cursor moves with the samples.
    QTRY_VERIFY_WITH_TIMEOUT(w.latestSnapshot().sequence >= 0, 10000);
    QVERIFY(!t->isPlaying());
    emit t->playRequested();
    QTRY_VERIFY_WITH_TIMEOUT(t->isPlaying(), 5000);  // the button follows the replay's state
    QTRY_VERIFY_WITH_TIMEOUT(w.latestSnapshot().t > 0.5, 10000);
    QTRY_VERIFY_WITH_TIMEOUT(t->strip()->cursorTime() > 0.5, 5000);
    // A seek lands exactly on the recorded sample at or after the target.
    emit t->pauseRequested();
    QTRY_VERIFY_WITH_TIMEOUT(!t->isPlaying(), 5000);
    emit t->seekRequested(2.0005);
    QTRY_VERIFY_WITH_TIMEOUT(std::abs(w.latestSnapshot().t - 2001 * 1e-3) < 1e-12, 5000);  // as recorded
    QTRY_VERIFY_WITH_TIMEOUT(std::abs(t->strip()->cursorTime() - 2001 * 1e-3) < 1e-12, 5000);
    emit t->stepRequested(+1);
    QTRY_VERIFY_WITH_TIMEOUT(std::abs(w.latestSnapshot().t - 2002 * 1e-3) < 1e-12, 5000);
    emit t->stepRequested(-1);
    emit t->stepRequested(-1);
    QTRY_VERIFY_WITH_TIMEOUT(std::abs(w.latestSnapshot().t - 2000 * 1e-3) < 1e-12, 5000);
    QCOMPARE(w.recentSessions().value(0), dir);
    // A pipeline restart (the robot applied again) keeps the timeline driving the new replay.
    QString error;
    QVERIFY2(w.setRobot(w.robot(), QString(), &error), qPrintable(error));
    QCOMPARE(w.source()->kind(), QStringLiteral("replay"));
    emit t->seekRequested(1.0);
    QTRY_VERIFY_WITH_TIMEOUT(std::abs(w.latestSnapshot().t - 1000 * 1e-3) < 1e-12, 5000);
    // A live rig again: no session, no timeline.
    QVERIFY2(w.openRig(CTRSENSE_SOURCE_DIR "/resources/rigs/sim.json", &error), qPrintable(error));
    QVERIFY(w.sessionPath().isEmpty());
    QVERIFY(!dock->isVisible());
}

QTEST_MAIN(TestMainWindow)
#include "tst_main_window.moc"
