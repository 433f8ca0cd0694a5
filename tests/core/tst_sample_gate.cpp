// The sample gate and the gated filter (issue 8, "Outliers in a stream"): full scale, the robust
// bound, the hold, and the case: one fx = 1e308 in a filtered stream.
#include <QtTest>

#include "qtest_ctr.h"  // QCOMPARE on ctrsense enums prints names (the toString trap)

#include <cmath>
#include <limits>
#include <random>

#include "ctr/estimator.h"
#include "ctr/sample_gate.h"
#include "test_robots.h"

using namespace ctr;

namespace {

Wrench wrench(double fx, double fy = 0, double fz = 0, double mx = 0, double my = 0,
              double mz = 0) {
    Wrench w;
    w.force = Vec3(fx, fy, fz);
    w.moment = Vec3(mx, my, mz);
    return w;
}

/// A smooth base wrench: a 25 g tip load swinging slowly, as the paper's sweeps do.
Wrench smooth(double t) {
    const double a = 0.5 * std::sin(2 * 3.14159265358979 * 0.7 * t);
    const Vec3 F = 0.025 * 9.81 * Vec3(std::sin(a), 0, -std::cos(a));
    return {F, Vec3(0.05 * std::sin(a), 0, 0.30).cross(F)};
}

}  // namespace

class TestSampleGate : public QObject {
    Q_OBJECT

private slots:
    void optionsAreChecked();
    void fullScaleSaturates();
    void nonFiniteIsReported();
    void noisyStreamSpikesAreOutliersAndNoiseIsNot();
    void constantStreamStepsBelowTheFloorPass();
    void genuineLargeStepIsAcceptedAfterHalfAWindow();
    void rampIsNotAnOutlier();
    void gatedFilterHoldsTheLastAcceptedSample();
    void spikeInFilteredStreamLeavesLaterTipsUnchanged();
    void spikeAmongTheFirstSamplesIsCaught_data();
    void spikeAmongTheFirstSamplesIsCaught();
};

void TestSampleGate::optionsAreChecked() {
    OutlierGateOptions o;
    o.window = 8;
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument, SampleGate({}, o));
    o = {};
    o.k = std::numeric_limits<double>::quiet_NaN();
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument, SampleGate({}, o));
    o = {};
    o.floorForce = 0;
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument, SampleGate({}, o));
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument, SampleGate(FullScale{-1, 1}));
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument,
                             SampleGate(FullScale{std::numeric_limits<double>::quiet_NaN(), 1}));
    QVERIFY(!FullScale{}.known());
    QVERIFY((FullScale{40, 2}.known()));
}

void TestSampleGate::fullScaleSaturates() {
    OutlierGateOptions fullScaleOnly;
    fullScaleOnly.enabled = false;  // these jumps would be outliers too
    SampleGate gate(FullScale{40, 2}, fullScaleOnly);
    QCOMPARE(gate.check(wrench(39.999)), EstimateStatus::Ok);
    QCOMPARE(gate.check(wrench(40)), EstimateStatus::Saturated);
    QCOMPARE(gate.check(wrench(0, -40.5)), EstimateStatus::Saturated);
    QCOMPARE(gate.check(wrench(0, 0, 0, 0, 0, 2.0)), EstimateStatus::Saturated);
    QCOMPARE(gate.check(wrench(0, 0, 0, 1.99)), EstimateStatus::Ok);
    // Without a known full scale 1e300 is not saturated (it is an outlier once there is history).
    SampleGate open;
    QCOMPARE(open.check(wrench(1e300)), EstimateStatus::Ok);
}

void TestSampleGate::nonFiniteIsReported() {
    SampleGate gate(FullScale{40, 2});
    const double bad[] = {std::numeric_limits<double>::quiet_NaN(),
                          std::numeric_limits<double>::infinity()};
    for (double v : bad) {
        for (int axis = 0; axis < 6; ++axis) {
            Vec6 x = Vec6::Zero();
            x[axis] = v;
            QCOMPARE(gate.check(Wrench::fromVec6(x)), EstimateStatus::NonFiniteWrench);
        }
    }
}

void TestSampleGate::noisyStreamSpikesAreOutliersAndNoiseIsNot() {
    // Gaussian noise of 0.02 N / 0.002 N·m (a JR3 at rest is about that) around a slow signal;
    // spikes of +3 N, -1e308 and +1e308 every 997 samples. The bound at the defaults is
    // 10 x 1.4826 x MAD + 1 N: 1.3 N here, 15 sigma past the noise.
    SampleGate gate;
    std::mt19937 rng(7);
    std::normal_distribution<double> nf(0, 0.02), nm(0, 0.002);
    int falseOutliers = 0, missed = 0, spikes = 0;
    for (int i = 0; i < 100000; ++i) {
        const Wrench base = smooth(i * 1e-3);
        Wrench w = base;
        w.force += Vec3(nf(rng), nf(rng), nf(rng));
        w.moment += Vec3(nm(rng), nm(rng), nm(rng));
        const bool spike = i > 200 && i % 997 == 0;
        if (spike) {
            const double values[] = {3.0, -1e308, 1e308};
            w.force[(i / 997) % 3] += values[(i / 997) % 3];
            ++spikes;
        }
        const EstimateStatus s = gate.check(w);
        if (spike && s != EstimateStatus::Outlier) ++missed;
        if (!spike && s != EstimateStatus::Ok) ++falseOutliers;
    }
    qInfo("%d spikes, %d missed, %d noise samples flagged of %d", spikes, missed, falseOutliers,
          100000 - spikes);
    QVERIFY(spikes > 90);
    QCOMPARE(missed, 0);
    QCOMPARE(falseOutliers, 0);
    // The robust bound is the noise's, plus the floor: 10 x 0.02 x ... within 5 %.
    QVERIFY(std::abs(gate.bound(0) - (10 * 0.02 * 1.0 + 1.0)) < 0.05 * gate.bound(0));
}

void TestSampleGate::constantStreamStepsBelowTheFloorPass() {
    // A noise-free stream has MAD = 0: only the floor separates a step from an outlier.
    SampleGate gate;
    int flagged = 0;
    for (int i = 0; i < 5000; ++i) {
        const double fx = (i / 500) % 2 ? 0.9 : 0.0;  // steps of 0.9 N < the 1 N floor
        const double my = (i / 700) % 2 ? 0.09 : 0.0;   // 0.09 N·m < 0.1 N·m
        if (gate.check(wrench(fx, 0, -0.3, 0, my, 0)) != EstimateStatus::Ok) ++flagged;
    }
    QCOMPARE(flagged, 0);
}

void TestSampleGate::genuineLargeStepIsAcceptedAfterHalfAWindow() {
    // A 5 N step (a collision) is held out while it is a minority of the window, then accepted:
    // it takes window / 2 samples plus at most updateEvery to move the median.
    SampleGate gate;
    for (int i = 0; i < 500; ++i) QCOMPARE(gate.check(wrench(0.1)), EstimateStatus::Ok);
    int refused = 0;
    for (int i = 0; i < 500; ++i) {
        if (gate.check(wrench(5.1)) == EstimateStatus::Outlier) ++refused;
    }
    const OutlierGateOptions& o = gate.options();
    qInfo("5 N step refused for %d samples (window %d, update every %d)", refused, o.window,
          o.updateEvery);
    QVERIFY(refused >= o.window / 2 - o.updateEvery);
    QVERIFY(refused <= o.window / 2 + o.updateEvery);
    QCOMPARE(gate.check(wrench(5.1)), EstimateStatus::Ok);
}

void TestSampleGate::rampIsNotAnOutlier() {
    // A fast but genuine ramp: 2 N over 0.5 s at 1 kHz (the bound grows with the window's spread).
    SampleGate gate;
    for (int i = 0; i < 3000; ++i) {
        const double fx = 2.0 * std::min(1.0, std::max(0.0, (i - 1000) / 500.0));
        QCOMPARE(gate.check(wrench(fx)), EstimateStatus::Ok);
    }
}

void TestSampleGate::gatedFilterHoldsTheLastAcceptedSample() {
    // Without a filter the hold is visible directly: a rejected sample reports the last
    // accepted input; before any, the input itself.
    SampleGate gate(FullScale{10, 1});
    GatedFilter g(gate, std::nullopt);
    Wrench out;
    QCOMPARE(g.process(wrench(20), wrench(20), out), EstimateStatus::Saturated);
    QCOMPARE(out.force.x(), 20.0);
    QCOMPARE(g.process(wrench(1), wrench(1.5), out), EstimateStatus::Ok);
    QCOMPARE(out.force.x(), 1.5);
    QCOMPARE(g.process(wrench(std::nan("")), wrench(std::nan("")), out),
             EstimateStatus::NonFiniteWrench);
    QCOMPARE(out.force.x(), 1.5);
    // With a filter: a constant stream stays exactly constant through rejected samples.
    GatedFilter f(gate, ButterworthDesign(5, 30, 1000));
    for (int i = 0; i < 300; ++i) {
        const bool bad = i % 50 == 49;
        const Wrench w = bad ? wrench(1e308) : wrench(2.0, 0, 0, 0, 0.5);
        f.process(w, w, out);
        QVERIFY(std::abs(out.force.x() - 2.0) < 1e-12);
        QVERIFY(std::abs(out.moment.y() - 0.5) < 1e-12);
    }
}

void TestSampleGate::spikeInFilteredStreamLeavesLaterTipsUnchanged() {
    // The case: one sample with fx = 1e308 in a 5th-order 30 Hz filtered stream made
    // all later tips wrong by 240-300 mm. Now: that sample is an outlier, and 200 samples later
    // every tip is within 0.01 mm of the run without the spike.
    const Robot robot = test::paperTwoTubeRobot(true);
    EstimatorWorkspace wsA(robot, EstimatorOptions{}), wsB(robot, EstimatorOptions{});
    const ButterworthDesign design(5, 30, 1000);
    GatedFilter clean(SampleGate{}, design), spiked(SampleGate{}, design);
    const Configuration q = Configuration::home(2);
    double worstAfter = 0;
    for (int i = 0; i < 1200; ++i) {
        const Wrench w = smooth(i * 1e-3);
        Wrench spikeW = w;
        if (i == 500) spikeW.force.x() = 1e308;
        Wrench fa, fb;
        QCOMPARE(clean.process(w, w, fa), EstimateStatus::Ok);
        const EstimateStatus sb = spiked.process(spikeW, spikeW, fb);
        QCOMPARE(sb, i == 500 ? EstimateStatus::Outlier : EstimateStatus::Ok);
        const EstimateResult ra = estimate(robot, q, fa, wsA);
        QVERIFY(ra.ok());
        if (sb != EstimateStatus::Ok) continue;
        QVERIFY(estimate(robot, q, fb, wsB).ok());
        const double d = (wsA.backbone.tip_B().p - wsB.backbone.tip_B().p).norm();
        if (i >= 700) worstAfter = std::max(worstAfter, d);
    }
    qInfo("largest tip difference from 200 samples after the spike on: %.3g mm", 1e3 * worstAfter);
    QVERIFY(worstAfter < 1e-5);
}

void TestSampleGate::spikeAmongTheFirstSamplesIsCaught_data() {
    QTest::addColumn<int>("index");
    for (int i : {1, 2, 3, 7, 8, 40}) QTest::addRow("sample %d", i) << i;
}

void TestSampleGate::spikeAmongTheFirstSamplesIsCaught() {
    // The stream had its spike near the start (996 later tips wrong of 1000): the gate
    // judges from the second sample on, and the filter starts only once the gate is armed.
    QFETCH(int, index);
    const Robot robot = test::paperTwoTubeRobot(true);
    EstimatorWorkspace wsA(robot, EstimatorOptions{}), wsB(robot, EstimatorOptions{});
    const ButterworthDesign design(5, 30, 1000);
    GatedFilter clean(SampleGate{}, design), spiked(SampleGate{}, design);
    double worst = 0;
    for (int i = 0; i < 600; ++i) {
        const Wrench w = smooth(i * 1e-3);
        Wrench spikeW = w;
        if (i == index) spikeW.force.x() = 1e308;
        Wrench fa, fb;
        clean.process(w, w, fa);
        const EstimateStatus sb = spiked.process(spikeW, spikeW, fb);
        QCOMPARE(sb, i == index ? EstimateStatus::Outlier : EstimateStatus::Ok);
        if (sb != EstimateStatus::Ok || i < index + 200) continue;
        QVERIFY(estimate(robot, Configuration::home(2), fa, wsA).ok());
        QVERIFY(estimate(robot, Configuration::home(2), fb, wsB).ok());
        worst = std::max(worst, (wsA.backbone.tip_B().p - wsB.backbone.tip_B().p).norm());
    }
    QVERIFY2(worst < 1e-5, qPrintable(QString::number(worst)));
}

QTEST_APPLESS_MAIN(TestSampleGate)
#include "tst_sample_gate.moc"
