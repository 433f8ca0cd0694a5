// The operator window on the offscreen platform (label ui): it starts on the simulated robot,
// the controls change the configuration the estimator uses, invalid requests are refused with a
// reason, settings round-trip, failing plugins are reported. No wall-clock assertions.
#include <QDoubleSpinBox>
#include <QLabel>
#include <QSettings>
#include <QStatusBar>
#include <QTemporaryDir>
#include <QtTest>

#include "ctr/devices/device_registry.h"
#include "main_window.h"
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

private:
    QTemporaryDir m_dir;
    MainWindowOptions options(const QString& ini) const {
        MainWindowOptions o;
        o.settingsPath = m_dir.filePath(ini);
        o.realisticNoise = false;
        return o;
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

QTEST_MAIN(TestMainWindow)
#include "tst_main_window.moc"
