// TubeControls: set-points in SI, validity checks with refusal and revert, limits from the robot.

#include <QDir>
#include <QDoubleSpinBox>
#include <QLabel>
#include <QLineEdit>
#include <QSignalSpy>
#include <QSlider>
#include <QTest>
#include <cmath>

#include "test_robots.h"
#include "widgets/tube_controls.h"

using ctr::Configuration;
using ctr::ui::TubeControls;

namespace {

constexpr double kPi = 3.14159265358979323846;
/// deg -> rad and mm -> m are one multiplication or division: a few ulp, far inside 1e-12.
constexpr double kSiTol = 1e-12;

QDoubleSpinBox* spin(TubeControls& w, const char* kind, int tube) {
    return w.findChild<QDoubleSpinBox*>(QStringLiteral("%1Spin_%2").arg(kind).arg(tube));
}
QSlider* slider(TubeControls& w, const char* kind, int tube) {
    return w.findChild<QSlider*>(QStringLiteral("%1Slider_%2").arg(kind).arg(tube));
}

Configuration config(double beta1Mm, double beta2Mm) {
    Configuration q = Configuration::home(2);
    q.beta[0] = beta1Mm * 1e-3;
    q.beta[1] = beta2Mm * 1e-3;
    return q;
}

}  // namespace

class TestTubeControls : public QObject {
    Q_OBJECT

private slots:
    void limitsFromRobot();
    void spinBoxRequestsSi_data();
    void spinBoxRequestsSi();
    void typedValueRequestedOnce();
    void sliderDrivesSpinBox();
    void invalidChangeRefused_data();
    void invalidChangeRefused();
    void setConfigurationShowsWithoutEmitting();
    void actualPositions();
    void newRobotRebuildsRows();
    void renders();
};

void TestTubeControls::limitsFromRobot() {
    TubeControls w;
    w.setRobot(ctr::test::paperTwoTubeRobot());
    // L_1 = 178.8 + 150 = 328.8 mm, L_2 = 109.3 + 100 = 209.3 mm; the spin boxes round their
    // limits to their 2 decimals, so 1e-9 mm.
    QVERIFY(std::abs(spin(w, "beta", 0)->minimum() - -328.8) <= 1e-9);
    QCOMPARE(spin(w, "beta", 0)->maximum(), 0.0);
    QVERIFY(std::abs(spin(w, "beta", 1)->minimum() - -209.3) <= 1e-9);
    QCOMPARE(slider(w, "beta", 0)->minimum(), -3288);  // 0.1 mm steps
    QCOMPARE(slider(w, "beta", 1)->minimum(), -2093);
    QCOMPARE(slider(w, "beta", 1)->maximum(), 0);
    QCOMPARE(spin(w, "alpha", 1)->minimum(), -180.0);
    QCOMPARE(spin(w, "alpha", 1)->maximum(), 180.0);
    QVERIFY(spin(w, "alpha", 1)->wrapping());
    QVERIFY(spin(w, "alpha", 0)->suffix().contains(QStringLiteral("°")));
    QVERIFY(spin(w, "beta", 0)->suffix().contains(QStringLiteral("mm")));
    QCOMPARE(w.configuration().tubeCount, 2);
    QCOMPARE(w.configuration().beta[0], 0.0);

    // Wrapping: one step up from 180 deg continues at -180 deg (the same rotation).
    QSignalSpy spy(&w, &TubeControls::configurationRequested);
    spin(w, "alpha", 0)->setValue(180.0);
    spin(w, "alpha", 0)->stepBy(1);
    QCOMPARE(spin(w, "alpha", 0)->value(), -180.0);
    QCOMPARE(spy.count(), 2);
    QVERIFY(std::abs(spy.last().at(0).value<Configuration>().alpha[0] - -kPi) <= kSiTol);
}

void TestTubeControls::spinBoxRequestsSi_data() {
    QTest::addColumn<Configuration>("start");
    QTest::addColumn<int>("tube");
    QTest::addColumn<bool>("alpha");
    QTest::addColumn<double>("shown");     // deg or mm, as typed
    QTest::addColumn<double>("expected");  // rad or m
    const Configuration home = Configuration::home(2);
    QTest::newRow("alpha_1 45 deg") << home << 0 << true << 45.0 << kPi / 4;
    QTest::newRow("alpha_2 -90 deg") << home << 1 << true << -90.0 << -kPi / 2;
    QTest::newRow("alpha_1 12.34 deg") << home << 0 << true << 12.34 << 12.34 * kPi / 180;
    QTest::newRow("beta_1 -12.5 mm") << home << 0 << false << -12.5 << -0.0125;
    QTest::newRow("beta_2 -20.25 mm behind beta_1 -50 mm")
        << config(-50, 0) << 1 << false << -20.25 << -0.02025;
}

void TestTubeControls::spinBoxRequestsSi() {
    QFETCH(Configuration, start);
    QFETCH(int, tube);
    QFETCH(bool, alpha);
    QFETCH(double, shown);
    QFETCH(double, expected);
    TubeControls w;
    w.setRobot(ctr::test::paperTwoTubeRobot());
    QVERIFY(w.setConfiguration(start));
    QSignalSpy requested(&w, &TubeControls::configurationRequested);
    QSignalSpy refused(&w, &TubeControls::configurationRefused);
    spin(w, alpha ? "alpha" : "beta", tube)->setValue(shown);
    QCOMPARE(refused.count(), 0);
    QCOMPARE(requested.count(), 1);
    const Configuration q = requested.at(0).at(0).value<Configuration>();
    QCOMPARE(q.tubeCount, 2);
    const auto k = static_cast<std::size_t>(tube);
    const double got = alpha ? q.alpha[k] : q.beta[k];
    QVERIFY2(std::abs(got - expected) <= kSiTol, qPrintable(QString::number(got, 'g', 17)));
    // Everything else is the start configuration, bit for bit.
    for (std::size_t i = 0; i < 2; ++i) {
        if (i != k || !alpha) QCOMPARE(q.alpha[i], start.alpha[i]);
        if (i != k || alpha) QCOMPARE(q.beta[i], start.beta[i]);
    }
    QCOMPARE(w.configuration().alpha, q.alpha);
    QCOMPARE(w.configuration().beta, q.beta);
    // The slider follows, in 0.1 steps.
    QCOMPARE(slider(w, alpha ? "alpha" : "beta", tube)->value(),
             static_cast<int>(std::lround(shown * 10)));
}

void TestTubeControls::typedValueRequestedOnce() {
    TubeControls w;
    w.setRobot(ctr::test::paperTwoTubeRobot());
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    QSignalSpy requested(&w, &TubeControls::configurationRequested);
    QDoubleSpinBox* box = spin(w, "beta", 0);
    box->setFocus();
    box->selectAll();
    // While typing "-20.5" nothing is requested (no "-2" on the way); Enter requests once.
    QTest::keyClicks(box, QStringLiteral("-20.5"));
    QCOMPARE(requested.count(), 0);
    QTest::keyClick(box, Qt::Key_Return);
    QCOMPARE(requested.count(), 1);
    QVERIFY(std::abs(requested.at(0).at(0).value<Configuration>().beta[0] - -0.0205) <= kSiTol);
}

void TestTubeControls::sliderDrivesSpinBox() {
    TubeControls w;
    w.setRobot(ctr::test::paperTwoTubeRobot());
    QSignalSpy requested(&w, &TubeControls::configurationRequested);
    slider(w, "alpha", 1)->setValue(-305);  // -30.5 deg
    QCOMPARE(spin(w, "alpha", 1)->value(), -30.5);
    QCOMPARE(requested.count(), 1);
    QVERIFY(std::abs(requested.at(0).at(0).value<Configuration>().alpha[1] - -30.5 * kPi / 180) <=
            kSiTol);
    slider(w, "beta", 0)->setValue(-1000);  // -100.0 mm
    QCOMPARE(requested.count(), 2);
    QVERIFY(std::abs(requested.at(1).at(0).value<Configuration>().beta[0] - -0.1) <= kSiTol);
}

void TestTubeControls::invalidChangeRefused_data() {
    QTest::addColumn<Configuration>("start");
    QTest::addColumn<int>("tube");
    QTest::addColumn<double>("betaMm");
    QTest::addColumn<QString>("mustContain");  // in ctr::describe's message
    // beta_2 below beta_1: the inner tube would start in front of the outer one.
    QTest::newRow("beta_1 > beta_2") << config(0, 0) << 1 << -5.0 << "tube 1 (inner rod)";
    QTest::newRow("beta_1 > beta_2 (rule)") << config(-10, -10) << 1 << -20.0 << "beta_1 <= beta_2";
    // beta_1 + L_1 = 328.8 - 150 = 178.8 mm < beta_2 + L_2 = 209.3 mm.
    QTest::newRow("inner too short") << config(0, 0) << 0 << -150.0 << "must reach at least as far";
    // beta_1 = -L_1: nothing of tube 1 lies in front of the base.
    QTest::newRow("inner fully retracted")
        << config(-300, -209.3) << 0 << -328.8 << "tube 1 (inner rod): is fully retracted";
}

void TestTubeControls::invalidChangeRefused() {
    QFETCH(Configuration, start);
    QFETCH(int, tube);
    QFETCH(double, betaMm);
    QFETCH(QString, mustContain);
    TubeControls w;
    w.setRobot(ctr::test::paperTwoTubeRobot());
    QVERIFY(w.setConfiguration(start));
    QSignalSpy requested(&w, &TubeControls::configurationRequested);
    QSignalSpy refused(&w, &TubeControls::configurationRefused);
    spin(w, "beta", tube)->setValue(betaMm);
    QCOMPARE(requested.count(), 0);
    QCOMPARE(refused.count(), 1);
    const QString reason = refused.at(0).at(0).toString();
    QVERIFY2(reason.contains(mustContain), qPrintable(reason));
    QVERIFY2(reason.contains(QStringLiteral("tube")), qPrintable(reason));
    // The control is back at the last valid value, and so is the slider; nothing changed.
    const auto k = static_cast<std::size_t>(tube);
    QVERIFY(std::abs(spin(w, "beta", tube)->value() - start.beta[k] * 1e3) <= 1e-9);
    QCOMPARE(slider(w, "beta", tube)->value(), static_cast<int>(std::lround(start.beta[k] * 1e4)));
    QCOMPARE(w.configuration().beta, start.beta);
}

void TestTubeControls::setConfigurationShowsWithoutEmitting() {
    TubeControls w;
    w.setRobot(ctr::test::paperTwoTubeRobot());
    QSignalSpy requested(&w, &TubeControls::configurationRequested);
    Configuration q = config(-40, -10);
    q.alpha[0] = 200.0 * kPi / 180;  // shown wrapped, kept as given
    q.alpha[1] = -0.123456789;
    QVERIFY(w.setConfiguration(q));
    QCOMPARE(requested.count(), 0);
    QVERIFY(std::abs(spin(w, "alpha", 0)->value() - -160.0) <= 1e-9);
    QVERIFY(std::abs(spin(w, "beta", 0)->value() - -40.0) <= 1e-9);
    // configuration() is exactly q, not the spin boxes' rounded 2 decimals.
    QCOMPARE(w.configuration().alpha, q.alpha);
    QCOMPARE(w.configuration().beta, q.beta);
    QVERIFY(!w.setConfiguration(Configuration::home(3)));  // wrong tube count
    QCOMPARE(w.configuration().beta, q.beta);
}

void TestTubeControls::actualPositions() {
    TubeControls w;
    w.setRobot(ctr::test::paperTwoTubeRobot());
    auto* label = w.findChild<QLabel*>("actual_0");
    QVERIFY(label);
    QCOMPARE(label->text(), QStringLiteral("no drive"));
    Configuration actual = config(-4.0, 0);
    actual.alpha[0] = 12.3 * kPi / 180;
    w.setActualConfiguration(actual);
    QCOMPARE(label->text(), QStringLiteral("no drive"));  // not shown until connected
    w.setDriveConnected(true);
    QVERIFY(w.isDriveConnected());
    QCOMPARE(label->text(), QStringLiteral("actual: 12.3° / -4.0 mm"));
    QCOMPARE(w.findChild<QLabel*>("actual_1")->text(), QStringLiteral("actual: 0.0° / 0.0 mm"));
    // The set-points are untouched by the actual positions.
    QCOMPARE(w.configuration().beta[0], 0.0);
    w.setDriveConnected(false);
    QCOMPARE(label->text(), QStringLiteral("no drive"));
}

void TestTubeControls::newRobotRebuildsRows() {
    TubeControls w;
    w.setRobot(ctr::test::paperTwoTubeRobot());
    QVERIFY(!spin(w, "beta", 2));
    w.setRobot(ctr::test::nitinolThreeTubeRobot());
    QCOMPARE(w.findChildren<QDoubleSpinBox*>(QStringLiteral("betaSpin_0")).size(), 1);
    QVERIFY(spin(w, "beta", 2));
    // Outer NiTi tube: 130 + 60 mm.
    QVERIFY(std::abs(spin(w, "beta", 2)->minimum() - -190.0) <= 1e-9);
    QCOMPARE(w.configuration().tubeCount, 3);
    w.setTubeColors({QColor(Qt::red)});
    QSignalSpy requested(&w, &TubeControls::configurationRequested);
    spin(w, "alpha", 2)->setValue(10.0);
    QCOMPARE(requested.count(), 1);
    QCOMPARE(requested.at(0).at(0).value<Configuration>().tubeCount, 3);
}

void TestTubeControls::renders() {
    TubeControls w;
    w.setRobot(ctr::test::nitinolThreeTubeRobot());
    w.setDriveConnected(true);
    Configuration actual = Configuration::home(3);
    actual.alpha[1] = 0.5;
    actual.beta[0] = -0.02;
    w.setActualConfiguration(actual);
    w.resize(w.sizeHint().expandedTo(QSize(900, 0)));
    const QImage image = w.grab().toImage();
    QVERIFY(!image.isNull());
    const QString dir = QStringLiteral(CTRSENSE_BINARY_DIR "/test-output");
    QDir().mkpath(dir);
    QVERIFY(image.save(dir + "/tube_controls.png"));
}

QTEST_MAIN(TestTubeControls)
#include "tst_tube_controls.moc"
