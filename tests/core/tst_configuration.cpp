// Configuration validity rules (CONVENTIONS.md, "Tubes and configuration").
#include <QtTest>

#include <cmath>
#include <limits>

#include "ctr/configuration.h"
#include "test_robots.h"

using namespace ctr;

class TestConfiguration : public QObject {
    Q_OBJECT
private slots:
    void validConfigurations_data();
    void validConfigurations();
    void invalidConfigurations_data();
    void invalidConfigurations();
    void throwingVariant();
};

Q_DECLARE_METATYPE(ctr::ConfigIssue)

namespace {
Configuration threeTube(double b1, double b2, double b3) {
    Configuration q = Configuration::home(3);
    q.beta = {b1, b2, b3};
    return q;
}
}  // namespace

void TestConfiguration::validConfigurations_data() {
    QTest::addColumn<double>("b1");
    QTest::addColumn<double>("b2");
    QTest::addColumn<double>("b3");
    // NiTi lengths: inner 0.35, middle 0.27, outer 0.19 m.
    QTest::newRow("fully extended") << 0.0 << 0.0 << 0.0;
    QTest::newRow("staggered") << -0.05 << -0.03 << -0.01;
    QTest::newRow("all retracted to the outer length") << -0.19 << -0.19 << -0.19;
    QTest::newRow("equal ends allowed") << -0.08 << 0.0 << 0.0;  // 0.35-0.08 = 0.27 = L_2
}

void TestConfiguration::validConfigurations() {
    QFETCH(double, b1);
    QFETCH(double, b2);
    QFETCH(double, b3);
    const Robot r = test::nitinolThreeTubeRobot();
    const ConfigCheck c = checkConfiguration(r, threeTube(b1, b2, b3));
    QVERIFY2(c.ok(), describe(c, r, threeTube(b1, b2, b3)).c_str());
}

void TestConfiguration::invalidConfigurations_data() {
    QTest::addColumn<double>("b1");
    QTest::addColumn<double>("b2");
    QTest::addColumn<double>("b3");
    QTest::addColumn<ConfigIssue>("issue");
    QTest::addColumn<int>("tube");
    QTest::addColumn<QString>("words");
    const double nan = std::numeric_limits<double>::quiet_NaN();
    QTest::newRow("positive beta") << 0.0 << 0.0 << 0.001 << ConfigIssue::BetaPositive << 2
                                   << "tube 3 (outer): beta must be <= 0";
    QTest::newRow("order") << -0.02 << -0.03 << -0.01 << ConfigIssue::BetaOrder << 0
                           << "tube 1 (inner): beta_1 <= beta_2";
    QTest::newRow("inner too short") << -0.09 << 0.0 << 0.0 << ConfigIssue::InnerTooShort << 0
                                     << "must reach at least as far as tube 2 (middle)";
    QTest::newRow("NaN") << 0.0 << nan << 0.0 << ConfigIssue::NonFinite << 1
                         << "tube 2 (middle): alpha and beta must be finite";
    QTest::newRow("nothing extended") << -0.36 << -0.35 << -0.30 << ConfigIssue::NothingExtended
                                      << 0 << "fully retracted";
}

void TestConfiguration::invalidConfigurations() {
    QFETCH(double, b1);
    QFETCH(double, b2);
    QFETCH(double, b3);
    QFETCH(ConfigIssue, issue);
    QFETCH(int, tube);
    QFETCH(QString, words);
    const Robot r = test::nitinolThreeTubeRobot();
    const Configuration q = threeTube(b1, b2, b3);
    const ConfigCheck c = checkConfiguration(r, q);
    QCOMPARE(c.issue, issue);
    QCOMPARE(c.tube, tube);
    const QString message = QString::fromStdString(describe(c, r, q));
    QVERIFY2(message.contains(words), qPrintable(message));
}

void TestConfiguration::throwingVariant() {
    const Robot r = test::nitinolThreeTubeRobot();
    Configuration q = Configuration::home(2);  // wrong tube count
    try {
        validateConfiguration(r, q);
        QFAIL("validateConfiguration accepted a 2-tube configuration for a 3-tube robot");
    } catch (const ConfigurationError& e) {
        QCOMPARE(e.check().issue, ConfigIssue::WrongTubeCount);
        QVERIFY(QString(e.what()).contains("configuration has 2 tubes, the robot has 3"));
    }
    q = Configuration::home(3);
    q.alpha[0] = std::numeric_limits<double>::infinity();
    QVERIFY_THROWS_EXCEPTION(ConfigurationError, validateConfiguration(r, q));
    q.alpha[0] = 12.0;  // any finite rotation is valid (angles wrap)
    validateConfiguration(r, q);
}

QTEST_APPLESS_MAIN(TestConfiguration)
#include "tst_configuration.moc"
