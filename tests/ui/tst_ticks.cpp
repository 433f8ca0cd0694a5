// Axis ticks (ui/common/ticks.h, issue 8): the one routine of the wrench plot and the charts.
// Tick values against hand-computed ones; inputs that used to hang (a log axis from 0, NaN and
// infinite limits, a range of a few ulps) finish with a short, finite, increasing list.
#include <QtTest>
#include <cmath>
#include <limits>
#include <vector>

#include "common/ticks.h"

using namespace ctr::ui;

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

/// Ticks equal to the expected ones within 1e-12 relative (they are k * step, rounded once).
bool sameTicks(const std::vector<double>& got, const std::vector<double>& want) {
    if (got.size() != want.size()) return false;
    for (std::size_t i = 0; i < got.size(); ++i)
        if (std::abs(got[i] - want[i]) > 1e-12 * std::max(1.0, std::abs(want[i]))) return false;
    return true;
}

QString list(const std::vector<double>& v) {
    QStringList s;
    for (double x : v) s << QString::number(x, 'g', 17);
    return s.join(", ");
}

/// What every axis must be, whatever its input: finite, lo < hi, ticks increasing, inside
/// [lo, hi], at least 2 and at most kMaxTicks of them.
void checkWellFormed(const AxisTicks& a) {
    QVERIFY(std::isfinite(a.lo) && std::isfinite(a.hi) && a.lo < a.hi);
    QVERIFY(std::isfinite(a.step) && a.step > 0);
    bool ok = a.ticks.size() >= 2 && a.ticks.size() <= std::size_t(kMaxTicks);
    for (std::size_t i = 0; ok && i < a.ticks.size(); ++i) {
        ok = std::isfinite(a.ticks[i]) && a.ticks[i] >= a.lo - 1e-9 * a.step &&
             a.ticks[i] <= a.hi + 1e-9 * a.step && (i == 0 || a.ticks[i] > a.ticks[i - 1]);
    }
    if (!ok) QFAIL(qPrintable(QString("lo %1 hi %2 ticks %3").arg(a.lo).arg(a.hi).arg(list(a.ticks))));
}
}  // namespace

class TestTicks : public QObject {
    Q_OBJECT
private slots:
    void niceSteps_data();
    void niceSteps();
    void tickRangeValues();
    void tickRangeRefusesWhatItCannotCount();
    void tickRangeCoarsensToTheCap();
    void linearAxisValues_data();
    void linearAxisValues();
    void logAxisValues_data();
    void logAxisValues();
    void badInputsFinishWithSensibleAxes_data();
    void badInputsFinishWithSensibleAxes();
    void rangeOfAFewUlps();
    void labelsPrecision();
};

void TestTicks::niceSteps_data() {
    QTest::addColumn<double>("span");
    QTest::addColumn<double>("maxSteps");
    QTest::addColumn<double>("step");
    // The smallest of 1, 2, 5 x 10^k that is at least span / maxSteps.
    QTest::newRow("3 in 6: exactly 0.5") << 3.0 << 6.0 << 0.5;
    QTest::newRow("10 in 5: 2") << 10.0 << 5.0 << 2.0;
    QTest::newRow("7 in 8: 0.875 -> 1") << 7.0 << 8.0 << 1.0;
    QTest::newRow("0.0137 in 5: 0.00274 -> 0.005") << 0.0137 << 5.0 << 0.005;
    QTest::newRow("1000 in 1: 1000") << 1000.0 << 1.0 << 1000.0;
    QTest::newRow("1.79 in 8: 0.22 -> 0.5") << 1.79 << 8.0 << 0.5;
    QTest::newRow("600 decades in 8: 75 -> 100") << 600.0 << 8.0 << 100.0;
    QTest::newRow("maxSteps 0 counts as 1") << 100.0 << 0.0 << 100.0;
    QTest::newRow("maxSteps NaN counts as 1") << 30.0 << kNaN << 50.0;
    QTest::newRow("span 0: 1") << 0.0 << 5.0 << 1.0;
    QTest::newRow("span negative: 1") << -3.0 << 5.0 << 1.0;
    QTest::newRow("span NaN: 1") << kNaN << 5.0 << 1.0;
    QTest::newRow("span inf: 1") << kInf << 5.0 << 1.0;
}

void TestTicks::niceSteps() {
    QFETCH(double, span);
    QFETCH(double, maxSteps);
    QFETCH(double, step);
    const double got = niceStep(span, maxSteps);
    QVERIFY2(std::abs(got - step) <= 1e-12 * step, qPrintable(QString::number(got, 'g', 17)));
}

void TestTicks::tickRangeValues() {
    // Multiples of 0.5 in [0.95, 2.05]: 1, 1.5, 2 (first = 2, count = 3), either way round.
    for (auto [lo, hi] : {std::pair{0.95, 2.05}, std::pair{2.05, 0.95}}) {
        const TickRange r = tickRange(lo, hi, 0.5);
        QCOMPARE(r.count, 3);
        QCOMPARE(r.first, 2.0);
        QCOMPARE(r.at(0), 1.0);
        QCOMPARE(r.at(1), 1.5);
        QCOMPARE(r.at(2), 2.0);
    }
    // Counted, not accumulated: tick 999 of 0.1 is 999 * 0.1, not 0.1 added 999 times.
    const TickRange r = tickRange(0, 100.01, 0.1);
    QCOMPARE(r.count, 1001);
    QCOMPARE(r.at(999), 999 * 0.1);
    std::vector<double> seen;
    forEachTick(-1.0, 1.0, 0.5, [&](double v) { seen.push_back(v); });
    QVERIFY2(sameTicks(seen, {-1, -0.5, 0, 0.5, 1}), qPrintable(list(seen)));
    // Huge but finite: 33 multiples of 2^1016 in [-2^1020, 2^1020] (powers of two: exact).
    const TickRange big = tickRange(-std::ldexp(1.0, 1020), std::ldexp(1.0, 1020), std::ldexp(1.0, 1016));
    QCOMPARE(big.count, 33);
    QCOMPARE(big.at(0), -std::ldexp(1.0, 1020));
    QCOMPARE(big.at(32), std::ldexp(1.0, 1020));
}

void TestTicks::tickRangeRefusesWhatItCannotCount() {
    QCOMPARE(tickRange(kNaN, 1, 0.1).count, 0);
    QCOMPARE(tickRange(0, kInf, 0.1).count, 0);
    QCOMPARE(tickRange(-kInf, 2, 1).count, 0);  // log10(0) as a lower limit
    QCOMPARE(tickRange(0, 1, 0).count, 0);
    QCOMPARE(tickRange(0, 1, -0.5).count, 0);
    QCOMPARE(tickRange(0, 1, kNaN).count, 0);
    QCOMPARE(tickRange(0, 1e300, 1e-300).count, 0);  // hi / step overflows
    QCOMPARE(tickRange(0.2, 0.3, 0.5).count, 0);      // no multiple inside
    // A step below the values' precision (1e16 steps from 0): refused, not looped over.
    QCOMPARE(tickRange(1.0, std::nextafter(1.0, 2.0), 1e-17).count, 0);
    QCOMPARE(tickRange(1e14, 1e14 + 0.03, 0.005).count, 0);  // timestamps of 1e14 s
}

void TestTicks::tickRangeCoarsensToTheCap() {
    // 10001 multiples of 1 in [0, 10000]: every 11th (m = ceil(10001 / 1000)), 0 to 9999.
    const TickRange r = tickRange(0, 10000, 1);
    QCOMPARE(r.step, 11.0);
    QCOMPARE(r.count, 910);
    QCOMPARE(r.at(0), 0.0);
    QCOMPARE(r.at(r.count - 1), 9999.0);
    // A billion multiples: still at most kMaxTicks, still multiples of the step.
    const TickRange b = tickRange(0, 1e9, 1);
    QVERIFY(b.count > 0 && b.count <= kMaxTicks);
    QCOMPARE(std::fmod(b.step, 1.0), 0.0);
}

void TestTicks::linearAxisValues_data() {
    QTest::addColumn<double>("lo");
    QTest::addColumn<double>("hi");
    QTest::addColumn<double>("axisLo");
    QTest::addColumn<double>("axisHi");
    QTest::addColumn<double>("step");
    QTest::addColumn<std::vector<double>>("ticks");
    // span 1.79: step 0.5, rounded out to [-0.5, 1.5].
    QTest::newRow("-0.37..1.42") << -0.37 << 1.42 << -0.5 << 1.5 << 0.5
                                 << std::vector<double>{-0.5, 0, 0.5, 1, 1.5};
    // span 3, at most 8 steps: 0.375 -> 0.5, seven ticks.
    QTest::newRow("0..3") << 0.0 << 3.0 << 0.0 << 3.0 << 0.5
                          << std::vector<double>{0, 0.5, 1, 1.5, 2, 2.5, 3};
    QTest::newRow("reversed 3..1") << 3.0 << 1.0 << 1.0 << 3.0 << 0.5
                                   << std::vector<double>{1, 1.5, 2, 2.5, 3};
    // One value: +-10 % -> [4.5, 5.5], step 0.2, rounded out to [4.4, 5.6].
    QTest::newRow("5..5") << 5.0 << 5.0 << 4.4 << 5.6 << 0.2
                          << std::vector<double>{4.4, 4.6, 4.8, 5.0, 5.2, 5.4, 5.6};
    // Zero: +-1, step 0.5.
    QTest::newRow("0..0") << 0.0 << 0.0 << -1.0 << 1.0 << 0.5
                          << std::vector<double>{-1, -0.5, 0, 0.5, 1};
    // Neither end finite: [0, 1], step 0.2.
    QTest::newRow("NaN..NaN") << kNaN << kNaN << 0.0 << 1.0 << 0.2
                              << std::vector<double>{0, 0.2, 0.4, 0.6, 0.8, 1};
    QTest::newRow("-inf..inf") << -kInf << kInf << 0.0 << 1.0 << 0.2
                               << std::vector<double>{0, 0.2, 0.4, 0.6, 0.8, 1};
    // Past 1e300 clamped to it: span 2e300, step 5e299.
    QTest::newRow("-1e308..1e308") << -1e308 << 1e308 << -1e300 << 1e300 << 5e299
                                   << std::vector<double>{-1e300, -5e299, 0, 5e299, 1e300};
    // Ten 2 N steps of the wrench plot's sort: -7.3..11.2 N, span 18.5 -> 2.3 -> 5.
    QTest::newRow("-7.3..11.2") << -7.3 << 11.2 << -10.0 << 15.0 << 5.0
                                << std::vector<double>{-10, -5, 0, 5, 10, 15};
}

void TestTicks::linearAxisValues() {
    QFETCH(double, lo);
    QFETCH(double, hi);
    QFETCH(double, axisLo);
    QFETCH(double, axisHi);
    QFETCH(double, step);
    QFETCH(std::vector<double>, ticks);
    const AxisTicks a = linearAxis(lo, hi, 8);
    checkWellFormed(a);
    QVERIFY(!a.log);
    const double tol = 1e-12 * std::max(1.0, std::abs(axisHi - axisLo));
    QVERIFY2(std::abs(a.lo - axisLo) <= tol && std::abs(a.hi - axisHi) <= tol,
             qPrintable(QString("%1 %2").arg(a.lo, 0, 'g', 17).arg(a.hi, 0, 'g', 17)));
    QVERIFY(std::abs(a.step - step) <= 1e-12 * step);
    QVERIFY2(sameTicks(a.ticks, ticks), qPrintable(list(a.ticks)));
}

void TestTicks::logAxisValues_data() {
    QTest::addColumn<double>("lo");
    QTest::addColumn<double>("hi");
    QTest::addColumn<std::vector<double>>("decades");
    // 2e-3..0.5: decades -2.7..-0.3, rounded out to whole decades, one tick each.
    QTest::newRow("2e-3..0.5") << 2e-3 << 0.5 << std::vector<double>{-3, -2, -1, 0};
    // An explicit minimum of 0 (log10: -inf) gives way to the other end: 100 +- half a decade.
    QTest::newRow("0..100") << 0.0 << 100.0 << std::vector<double>{1, 2, 3};
    QTest::newRow("-1..100") << -1.0 << 100.0 << std::vector<double>{1, 2, 3};
    QTest::newRow("1..1") << 1.0 << 1.0 << std::vector<double>{-1, 0, 1};
    // Nothing usable: 1..10.
    QTest::newRow("-5..-1") << -5.0 << -1.0 << std::vector<double>{0, 1};
    QTest::newRow("NaN..inf") << kNaN << kInf << std::vector<double>{0, 1};
    QTest::newRow("0..0") << 0.0 << 0.0 << std::vector<double>{0, 1};
    // 600 decades, at most 8 steps: every 100 decades.
    QTest::newRow("1e-300..1e300") << 1e-300 << 1e300
                                   << std::vector<double>{-300, -200, -100, 0, 100, 200, 300};
    // A subnormal is clamped to 1e-300: 300 decades, 37.5 -> every 50.
    QTest::newRow("1e-320..1") << 1e-320 << 1.0
                               << std::vector<double>{-300, -250, -200, -150, -100, -50, 0};
    QTest::newRow("reversed 1e3..1e-1") << 1e3 << 1e-1 << std::vector<double>{-1, 0, 1, 2, 3};
}

void TestTicks::logAxisValues() {
    QFETCH(double, lo);
    QFETCH(double, hi);
    QFETCH(std::vector<double>, decades);
    const AxisTicks a = logAxis(lo, hi, 8);
    checkWellFormed(a);
    QVERIFY(a.log);
    QVERIFY2(a.ticks == decades, qPrintable(list(a.ticks)));  // whole numbers: exact
    QCOMPARE(a.lo, decades.front());
    QCOMPARE(a.hi, decades.back());
}

void TestTicks::badInputsFinishWithSensibleAxes_data() {
    QTest::addColumn<double>("lo");
    QTest::addColumn<double>("hi");
    QTest::addColumn<double>("maxSteps");
    const double values[] = {0.0, -0.0, 1.0, -1.0, 1e-310, 1e300, -1e300, 1e308,
                             std::numeric_limits<double>::max(), kNaN, kInf, -kInf};
    int row = 0;
    for (double lo : values)
        for (double hi : values)
            for (double steps : {8.0, 0.0, -3.0, kNaN, kInf, 1e9})
                QTest::addRow("%d: %g..%g in %g", row++, lo, hi, steps) << lo << hi << steps;
}

void TestTicks::badInputsFinishWithSensibleAxes() {
    QFETCH(double, lo);
    QFETCH(double, hi);
    QFETCH(double, maxSteps);
    checkWellFormed(linearAxis(lo, hi, maxSteps));
    checkWellFormed(logAxis(lo, hi, maxSteps));
    const TickRange r = tickRange(lo, hi, niceStep(hi - lo, maxSteps));
    QVERIFY(r.count >= 0 && r.count <= kMaxTicks);
}

void TestTicks::rangeOfAFewUlps() {
    // [1, 1 + 4 ulps]: one value for drawing, widened to 0.9..1.1, step 0.05; every tick label
    // differs (the 'g' digits follow the step).
    double hi = 1.0;
    for (int i = 0; i < 4; ++i) hi = std::nextafter(hi, 2.0);
    const AxisTicks a = linearAxis(1.0, hi, 8);
    checkWellFormed(a);
    QVERIFY(std::abs(a.step - 0.05) < 1e-15);
    QVERIFY(a.lo <= 0.9 + 1e-12 && a.hi >= 1.1 - 1e-12);
    QCOMPARE(a.ticks.size(), std::size_t(5));  // 0.9, 0.95, 1, 1.05, 1.1
    const int digits = tickSignificantDigits(a.lo, a.hi, a.step);
    QStringList labels;
    for (double t : a.ticks) labels << QString::number(t, 'g', digits);
    labels.removeDuplicates();
    QCOMPARE(labels.size(), static_cast<int>(a.ticks.size()));
    // The same few ulps around 1e14 (timestamps) and on a log axis.
    checkWellFormed(linearAxis(1e14, std::nextafter(1e14, 2e14), 8));
    checkWellFormed(logAxis(1.0, hi, 8));
    QVERIFY(logAxis(1.0, hi, 8).ticks == (std::vector<double>{-1, 0, 1}));
}

void TestTicks::labelsPrecision() {
    QCOMPARE(tickDecimals(0.2), 1);
    QCOMPARE(tickDecimals(0.05), 2);
    QCOMPARE(tickDecimals(5), 0);
    QCOMPARE(tickDecimals(1), 0);
    QCOMPARE(tickDecimals(1e-9), 6);  // capped
    QCOMPARE(tickDecimals(0), 0);
    QCOMPARE(tickDecimals(kNaN), 0);
    // 100000..100010 in steps of 2: six digits tell 100002 from 100004.
    QCOMPARE(tickSignificantDigits(100000, 100010, 2), 6);
    QCOMPARE(tickSignificantDigits(0, 3, 0.5), 4);  // two would do; at least four
    QCOMPARE(tickSignificantDigits(0.9, 1.1, 0.05), 4);
    QCOMPARE(tickSignificantDigits(1e14, 1e14 + 1, 0.2), 16);  // 100000000000000.2
    QCOMPARE(tickSignificantDigits(kNaN, 1, 0.1), 4);
}

QTEST_APPLESS_MAIN(TestTicks)
#include "tst_ticks.moc"
