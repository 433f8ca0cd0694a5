// What the GUI says about statuses (ui/common/status_text.h, issue 8): the status bar's counts
// by statusWord, and the 3D view's read-out, which never gives a tip beside an invalid estimate
// and never prints "inf".
#include <QtTest>

#include "qtest_ctr.h"  // QCOMPARE on ctrsense enums prints names (the toString trap)
#include <limits>

#include "common/status_text.h"
#include "ctr/snapshot.h"

#include <cmath>

using ctr::EstimateStatus;
using ctr::StatusCounts;
using ctr::Vec3;
using ctr::Snapshot;
using ctr::isStale;
using namespace ctr::ui;

class TestStatusText : public QObject {
    Q_OBJECT
private slots:
    void countsOnlyThoseThatOccurred();
    void readoutOfAValidEstimate();
    void noTipBesideAnInvalidEstimate_data();
    void noTipBesideAnInvalidEstimate();
    void cosseratShapeWhenAlgorithm1Failed();
    void nonFiniteTipIsNotPrinted();
    void staleness();
};

void TestStatusText::countsOnlyThoseThatOccurred() {
    StatusCounts c;
    QCOMPARE(QString::fromStdString(statusCountsText(c)), QString());
    for (int i = 0; i < 1000; ++i) c.add(EstimateStatus::Ok);  // ok is never listed
    QCOMPARE(QString::fromStdString(statusCountsText(c)), QString());
    for (int i = 0; i < 3; ++i) c.add(EstimateStatus::Outlier);
    c.add(EstimateStatus::Saturated);
    // In the enum's order (outlier before saturated), joined by a middle dot.
    QCOMPARE(QString::fromStdString(statusCountsText(c)), QString::fromUtf8("outlier 3 · saturated 1"));
    c.add(EstimateStatus::Stale);
    c.counts[static_cast<int>(EstimateStatus::NonFiniteWrench)] = 12345678901LL;
    QCOMPARE(QString::fromStdString(statusCountsText(c)),
             QString::fromUtf8("non_finite 12345678901 · outlier 3 · saturated 1 · stale 1"));
}

void TestStatusText::readoutOfAValidEstimate() {
    const SceneText t =
        sceneText(EstimateStatus::Ok, DrawnShape::Algorithm1, Vec3(12.34, -4.0, 300.06), 1.25);
    QCOMPARE(QString::fromStdString(t.readout),
             QString("tip  x 12.3  y -4.0  z 300.1 mm   Algorithm 1   t 1.250 s"));
    QCOMPARE(QString::fromStdString(t.warning), QString());
}

void TestStatusText::noTipBesideAnInvalidEstimate_data() {
    QTest::addColumn<int>("status");
    for (int i = 1; i < ctr::kEstimateStatusCount; ++i)
        QTest::newRow(ctr::statusWord(static_cast<EstimateStatus>(i))) << i;
}

void TestStatusText::noTipBesideAnInvalidEstimate() {
    QFETCH(int, status);
    const auto s = static_cast<EstimateStatus>(status);
    // Even when a snapshot carries the failed sample's shape, its tip is not read out.
    for (DrawnShape shape : {DrawnShape::Algorithm1, DrawnShape::None}) {
        const SceneText t = sceneText(s, shape, Vec3(1, 2, 3), 0.5);
        QCOMPARE(QString::fromStdString(t.readout), QString("no valid shape   t 0.500 s"));
        QCOMPARE(QString::fromStdString(t.warning), QString("Algorithm 1: ") + ctr::toString(s));
        QVERIFY(!QString::fromStdString(t.readout + t.warning).contains("ok"));
    }
}

void TestStatusText::cosseratShapeWhenAlgorithm1Failed() {
    // The Cosserat estimate (published only when converged) keeps its read-out, named as such.
    const SceneText t =
        sceneText(EstimateStatus::BeyondStrain, DrawnShape::Cosserat, Vec3(0, 0, 250), 2);
    QCOMPARE(QString::fromStdString(t.readout),
             QString("tip  x 0.0  y 0.0  z 250.0 mm   Cosserat   t 2.000 s"));
    QCOMPARE(QString::fromStdString(t.warning), QString("Algorithm 1: beyond a tube's strain limit"));
}

void TestStatusText::nonFiniteTipIsNotPrinted() {
    const double inf = std::numeric_limits<double>::infinity();
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (const Vec3& tip : {Vec3(inf, 0, 0), Vec3(0, nan, 0), Vec3(0, 0, -inf)}) {
        const SceneText t = sceneText(EstimateStatus::Ok, DrawnShape::Algorithm1, tip, nan);
        QCOMPARE(QString::fromStdString(t.readout), QString("no valid shape"));
        QCOMPARE(QString::fromStdString(t.warning), QString("no estimate in this snapshot"));
    }
    // A wild but finite tip keeps the line short: 3 significant digits.
    const SceneText w = sceneText(EstimateStatus::Ok, DrawnShape::Cosserat, Vec3(1e300, 0, 0), 0);
    QCOMPARE(QString::fromStdString(w.readout),
             QString("tip  x 1e+300  y 0.0  z 0.0 mm   Cosserat   t 0.000 s"));
}

void TestStatusText::staleness() {
    Snapshot s;
    QVERIFY(!isStale(s, 10'000'000'000));  // no sample yet: nothing to be stale
    s.sequence = 5;
    s.receivedNs = 1'000'000'000;
    QVERIFY(!isStale(s, 1'500'000'000));  // exactly 0.5 s: not yet
    QVERIFY(isStale(s, 1'500'000'001));
    QVERIFY(isStale(s, 1'200'000'000, 100'000'000));  // a shorter limit
    QCOMPARE(QString::fromStdString(staleText(2.44, 12.3456)),
             QString("STALE: no sensor data for 2.4 s (last sample t 12.346 s); the shape is not live"));
    QCOMPARE(QString::fromStdString(staleText(std::nan(""), std::nan(""))),
             QString("STALE: no sensor data for 0.0 s; the shape is not live"));
}

QTEST_APPLESS_MAIN(TestStatusText)
#include "tst_status_text.moc"
