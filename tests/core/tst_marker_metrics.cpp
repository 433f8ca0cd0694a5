// The paper's error metrics against tracked markers (issue 11, "Markers"; the paper's Table 5):
// correspondences and matching, points on the backbone by arc length, per-frame Euclidean
// errors through the base pose and the registration, and the session figures against values
// computed by hand; then the simulated rig's tracker noise seen through them (the mean of a
// Euclidean error of isotropic noise is sigma sqrt(8 / pi), not zero).
#include <QtTest>

#include <cmath>
#include <vector>

#include "ctr/estimator.h"
#include "ctr/marker_metrics.h"
#include "ctr/simulator.h"
#include "test_robots.h"

using namespace ctr;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// A straight backbone along z of B, joints every 10 mm from 0 to 70 mm.
Backbone straightBackbone() {
    Backbone b;
    for (int i = 0; i <= 7; ++i) {
        b.s.push_back(0.01 * i);
        b.p_B.push_back(Vec3(0, 0, 0.01 * i));
        b.R_B.push_back(Mat3::Identity());
        b.segment.push_back(0);
    }
    b.count = 8;
    return b;
}

}  // namespace

class TestMarkerMetrics : public QObject {
    Q_OBJECT
private slots:
    void defaultCorrespondenceIsThePapers();
    void correspondenceChecks();
    void matchByNameOrInOrderFromTheTip();
    void pointAtArcLength();
    void handComputedErrorsAndSummary();
    void accumulatorEdges();
    void simulatedTrackerNoise();
};

void TestMarkerMetrics::defaultCorrespondenceIsThePapers() {
    const Correspondence c = defaultCorrespondence();
    QCOMPARE(c.size(), std::size_t{15});
    for (std::size_t k = 0; k < 15; ++k) {
        QCOMPARE(c[k].name, "m" + std::to_string(k + 1));
        QCOMPARE(c[k].sFromTipM, 0.005 * static_cast<double>(k));
    }
    QCOMPARE(tipEntry(c), 0);
    // The simulator's markers use the same layout: 15, 5 mm apart from the tip.
    const SimulatorOptions o;
    QCOMPARE(o.markerCount, 15);
    QCOMPARE(o.markerSpacing, 0.005);
    QCOMPARE(defaultCorrespondence(3, 0.01).back().sFromTipM, 0.02);
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument, defaultCorrespondence(0));
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument, defaultCorrespondence(3, 0));
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument, defaultCorrespondence(3, kNaN));
}

void TestMarkerMetrics::correspondenceChecks() {
    checkCorrespondence(defaultCorrespondence());
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument, checkCorrespondence({{"a", 0}, {"a", 0.01}}));
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument, checkCorrespondence({{"", 0}}));
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument, checkCorrespondence({{"a", -0.001}}));
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument, checkCorrespondence({{"a", kNaN}}));
    // The tip is the entry at arc length 0 (within 1 um), wherever it is in the list.
    QCOMPARE(tipEntry({{"a", 0.01}, {"b", 0.005}, {"tip", 0.5e-6}, {"c", 0.0}}), 3);
    QCOMPARE(tipEntry({{"a", 0.01}, {"b", 2e-6}}), -1);
}

void TestMarkerMetrics::matchByNameOrInOrderFromTheTip() {
    const Correspondence c = defaultCorrespondence(4);
    // By name: a stray marker is never taken for a robot marker.
    const MarkerMatch byName = matchMarkers({"stray", "m3", "m1"}, c);
    QVERIFY(byName.byName);
    QCOMPARE(byName.entryOf, (std::vector<int>{-1, 2, 0}));
    QCOMPARE(byName.unmatched, (std::vector<std::string>{"stray"}));
    // No name matches: in the series' order from the tip back (entries listed in any order).
    const Correspondence shuffled{{"far", 0.01}, {"tip", 0.0}, {"mid", 0.005}};
    const MarkerMatch inOrder =
        matchMarkers({"Unlabeled 1000", "Unlabeled 1001", "Unlabeled 1002", "Unlabeled 1003"},
                     shuffled);
    QVERIFY(!inOrder.byName);
    QCOMPARE(inOrder.entryOf, (std::vector<int>{1, 2, 0, -1}));
    QCOMPARE(inOrder.unmatched, (std::vector<std::string>{"Unlabeled 1003"}));
    // Ties keep the list's order.
    const MarkerMatch ties = matchMarkers({"1", "2"}, {{"a", 0.0}, {"b", 0.0}});
    QCOMPARE(ties.entryOf, (std::vector<int>{0, 1}));
}

void TestMarkerMetrics::pointAtArcLength() {
    Backbone b;
    b.s = {0, 0.01, 0.03, 99};  // capacity beyond count is ignored
    b.p_B = {Vec3(0, 0, 0), Vec3(0, 0, 0.01), Vec3(0.02, 0, 0.01), Vec3(9, 9, 9)};
    b.count = 3;
    QCOMPARE(*ctr::pointAtArcLength(b, 0.0), Vec3(0, 0, 0));
    QVERIFY((*ctr::pointAtArcLength(b, 0.005) - Vec3(0, 0, 0.005)).norm() < 1e-18);
    QVERIFY((*ctr::pointAtArcLength(b, 0.02) - Vec3(0.01, 0, 0.01)).norm() < 1e-17);
    QVERIFY((*ctr::pointAtArcLength(b, 0.025) - Vec3(0.015, 0, 0.01)).norm() < 1e-17);
    QCOMPARE(*ctr::pointAtArcLength(b, 0.01), Vec3(0, 0, 0.01));
    QCOMPARE(*ctr::pointAtArcLength(b, 0.03), Vec3(0.02, 0, 0.01));
    // Within the rounding tolerance: the end joint; beyond it: refused, never clamped.
    QCOMPARE(*ctr::pointAtArcLength(b, 0.03 + 0.5e-9), Vec3(0.02, 0, 0.01));
    QCOMPARE(*ctr::pointAtArcLength(b, -0.5e-9), Vec3(0, 0, 0));
    QVERIFY(!ctr::pointAtArcLength(b, 0.03 + 2e-9));
    QVERIFY(!ctr::pointAtArcLength(b, -2e-9));
    QVERIFY(!ctr::pointAtArcLength(b, 50.0));
    QVERIFY(!ctr::pointAtArcLength(b, kNaN));
    b.count = 0;
    QVERIFY(!ctr::pointAtArcLength(b, 0.0));
}

void TestMarkerMetrics::handComputedErrorsAndSummary() {
    // The straight backbone (70 mm along z of B), base pose: p0 = (0.1, 0, 0), R0 = Rot_x(90
    // deg) (B's z is W's -y), so the point at s is (0.1, -s, 0) in W. Registration X_WT: a
    // shift by (0, 0, 1) m. Entries: the tip, 20 mm back (s = 50 mm), and 80 mm back (beyond
    // the backbone: no error).
    const Backbone b = straightBackbone();
    Pose X_WB;
    X_WB.p = Vec3(0.1, 0, 0);
    X_WB.R = Eigen::AngleAxisd(M_PI / 2, Vec3::UnitX()).toRotationMatrix();
    Pose X_WT;
    X_WT.p = Vec3(0, 0, 1);
    const Correspondence c{{"tip", 0.0}, {"mid", 0.02}, {"far", 0.08}};
    MarkerSeries s;
    s.names = {"mid", "far", "tip", "stray"};
    const Vec3 shift(0, 0, 1);
    const Vec3 tip_W(0.1, -0.07, 0), mid_W(0.1, -0.05, 0);
    const Vec3 nan = Vec3::Constant(kNaN);
    s.t = {0, 1, 2};
    s.p = {
        // frame 0: mid 10 mm off (6-8-10), far anywhere, tip 5 mm off (3-4-5), the stray
        mid_W + Vec3(0, 0.006, 0.008) - shift, Vec3(0, 0, 0), tip_W + Vec3(0.003, 0, 0.004) - shift,
        Vec3(1, 1, 1),
        // frame 1: mid occluded, tip 1 mm off
        nan, nan, tip_W + Vec3(0.001, 0, 0) - shift, Vec3(1, 1, 1),
        // frame 2: every robot marker occluded
        nan, nan, nan, Vec3(1, 1, 1)};
    const MarkerMatch match = matchMarkers(s.names, c);
    QCOMPARE(match.entryOf, (std::vector<int>{1, 2, 0, -1}));

    std::vector<double> e;
    markerErrors(X_WB, b, X_WT, c, match, s, 0, e);
    QCOMPARE(e.size(), std::size_t{3});
    QVERIFY(std::abs(e[0] - 0.005) < 1e-15);
    QVERIFY(std::abs(e[1] - 0.010) < 1e-15);
    QVERIFY(std::isnan(e[2]));  // beyond the backbone: skipped, not zero, not clamped
    const FrameError f0 = frameError(e, tipEntry(c));
    QCOMPARE(f0.matched, std::size_t{2});
    QVERIFY(std::abs(f0.mean_m - 0.0075) < 1e-15);
    QVERIFY(std::abs(f0.max_m - 0.010) < 1e-15);
    QVERIFY(std::abs(f0.tip_m - 0.005) < 1e-15);

    MarkerErrorAccumulator acc(c);
    acc.add(e);
    markerErrors(X_WB, b, X_WT, c, match, s, 1, e);
    QVERIFY(std::abs(e[0] - 0.001) < 1e-15);
    QVERIFY(std::isnan(e[1]) && std::isnan(e[2]));
    acc.add(e);
    markerErrors(X_WB, b, X_WT, c, match, s, 2, e);
    QCOMPARE(frameError(e, 0).matched, std::size_t{0});
    QVERIFY(std::isnan(frameError(e, 0).mean_m));
    acc.add(e);

    // By hand: backbone errors {5, 10, 1} mm: mean 16/3, sample variance
    // ((5 - 16/3)^2 + (10 - 16/3)^2 + (1 - 16/3)^2) / 2 = 61/3, max 10; tip {5, 1}: mean 3,
    // variance 8, max 5. Two frames have a matched marker.
    const MarkerErrorSummary r = acc.summary();
    constexpr double tol = 1e-12;  // mm
    QCOMPARE(r.samples, std::size_t{2});
    QCOMPARE(r.backbone_count, std::size_t{3});
    QCOMPARE(r.tip_count, std::size_t{2});
    QVERIFY(std::abs(r.mae_backbone_mm - 16.0 / 3) < tol);
    QVERIFY(std::abs(r.std_backbone_mm - std::sqrt(61.0 / 3)) < tol);
    QVERIFY(std::abs(r.max_backbone_mm - 10) < tol);
    QVERIFY(std::abs(r.mae_tip_mm - 3) < tol);
    QVERIFY(std::abs(r.std_tip_mm - std::sqrt(8.0)) < tol);
    QVERIFY(std::abs(r.max_tip_mm - 5) < tol);
    QCOMPARE(r.mae_marker_mm.size(), std::size_t{3});
    QVERIFY(std::abs(r.mae_marker_mm[0] - 3) < tol);
    QVERIFY(std::abs(r.mae_marker_mm[1] - 10) < tol);
    QVERIFY(std::isnan(r.mae_marker_mm[2]));
    QCOMPARE(r.count_marker, (std::vector<std::size_t>{2, 1, 0}));

    // The predicted positions (the "unloaded" registration's pairs) are the same points.
    const std::vector<Vec3> predicted = predictMarkers_W(X_WB, b, c, match);
    QVERIFY((predicted[0] - mid_W).norm() < 1e-15);
    QVERIFY((predicted[2] - tip_W).norm() < 1e-15);
    QVERIFY(predicted[1].array().isNaN().all() && predicted[3].array().isNaN().all());

    QVERIFY_THROWS_EXCEPTION(std::invalid_argument, markerErrors(X_WB, b, X_WT, c, match, s, 3, e));
    MarkerMatch shortMatch = match;
    shortMatch.entryOf.pop_back();
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument,
                             markerErrors(X_WB, b, X_WT, c, shortMatch, s, 0, e));
}

void TestMarkerMetrics::accumulatorEdges() {
    MarkerErrorAccumulator none(2, 0);
    MarkerErrorSummary r = none.summary();
    QCOMPARE(r.samples, std::size_t{0});
    QVERIFY(std::isnan(r.mae_backbone_mm) && std::isnan(r.std_backbone_mm) &&
            std::isnan(r.max_backbone_mm) && std::isnan(r.mae_tip_mm));
    const std::vector<double> one{0.002, kNaN};
    none.add(one);
    r = none.summary();
    QCOMPARE(r.samples, std::size_t{1});
    QVERIFY(std::abs(r.mae_backbone_mm - 2) < 1e-12 && std::abs(r.max_tip_mm - 2) < 1e-12);
    QVERIFY(std::isnan(r.std_backbone_mm));  // one error: no sample standard deviation
    // Without a tip entry the tip figures stay NaN.
    MarkerErrorAccumulator noTip(2, -1);
    noTip.add(one);
    QVERIFY(std::isnan(noTip.summary().mae_tip_mm));
    QCOMPARE(noTip.summary().tip_count, std::size_t{0});
    const std::vector<double> three{1, 2, 3};
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument, noTip.add(three));
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument, MarkerErrorAccumulator(2, 2));
    // Welford stays exact where a sum of squares cancels: errors of 1 m +- 1 um.
    MarkerErrorAccumulator big(1, 0);
    for (int i = 0; i < 1000; ++i) {
        const std::vector<double> x{1.0 + (i % 2 ? 1e-6 : -1e-6)};
        big.add(x);
    }
    QVERIFY(std::abs(big.summary().std_backbone_mm - 1e-3 * std::sqrt(1000.0 / 999)) < 1e-9);
}

void TestMarkerMetrics::simulatedTrackerNoise() {
    // The simulated rig, no load, no gravity, both tubes turned together (no torsion, which
    // Algorithm 1 does not model): the estimate and the true shape agree to within 0.01 mm, so
    // the markers' errors are the tracker's noise. |N(0, sigma^2 I_3)| has mean sigma
    // sqrt(8 / pi) = 0.375 mm and standard deviation sigma sqrt(3 - 8 / pi) = 0.158 mm for the
    // paper's 0.235 mm: a metric that averaged signed components would give 0.
    Robot robot = test::paperTwoTubeRobot(false);
    robot.X_WB.p = Vec3(0.1, 0.2, 0.3);
    robot.X_WB.R = Eigen::AngleAxisd(0.4, Vec3(1, 1, 0).normalized()).toRotationMatrix();
    Configuration q = Configuration::home(2);
    q.alpha[0] = q.alpha[1] = 0.6;
    SimulatorOptions o;  // the paper's tracker: 0.235 mm, 2 % dropouts
    RobotSimulator sim(robot, SimulationScript::constant(q), o);
    EstimatorWorkspace ws(robot, EstimatorOptions{});
    QVERIFY(estimate(robot, q, Wrench{}, ws).ok());

    const Correspondence c = defaultCorrespondence();
    MarkerSeries s;
    for (const MarkerCorrespondence& m : c) s.names.push_back(m.name);
    const int frames = 400;
    std::size_t seen = 0;
    for (int f = 0; f < frames; ++f) {
        MarkerFrame m;
        QVERIFY(sim.markersAt(f / 120.0, m));
        s.t.push_back(m.t);
        for (int k = 0; k < m.count; ++k) {
            s.p.push_back(m.p_W[static_cast<std::size_t>(k)]);
            seen += m.p_W[static_cast<std::size_t>(k)].allFinite();
        }
    }
    const MarkerMatch match = matchMarkers(s.names, c);
    MarkerErrorAccumulator acc(c);
    std::vector<double> e;
    for (std::size_t f = 0; f < s.frames(); ++f) {
        markerErrors(robot.X_WB, ws.backbone, Pose{}, c, match, s, f, e);
        acc.add(e);
    }
    const MarkerErrorSummary r = acc.summary();
    const double sigmaMm = 0.235;
    const double mean = sigmaMm * std::sqrt(8 / M_PI), sd = sigmaMm * std::sqrt(3 - 8 / M_PI);
    qInfo("%zu errors: mean %.4f mm (Maxwell %.4f), std %.4f (%.4f), max %.3f; tip mean %.4f "
          "over %zu",
          r.backbone_count, r.mae_backbone_mm, mean, r.std_backbone_mm, sd, r.max_backbone_mm,
          r.mae_tip_mm, r.tip_count);
    QCOMPARE(r.backbone_count, seen);  // dropped markers skipped, never counted as zero
    QVERIFY(seen < 15u * frames && seen > 15u * frames * 95 / 100);
    QCOMPARE(r.samples, std::size_t{frames});
    // About 5900 errors: the mean's standard error is 0.158 / sqrt(5900) = 0.002 mm; allow
    // 0.01 mm (the models' 0.01 mm disagreement adds in quadrature, well below that).
    QVERIFY(std::abs(r.mae_backbone_mm - mean) < 0.01);
    QVERIFY(std::abs(r.std_backbone_mm - sd) < 0.01);
    // The tip alone: about 390 errors, standard error 0.008 mm; allow 0.03 mm.
    QVERIFY(std::abs(r.mae_tip_mm - mean) < 0.03);
    QVERIFY(r.max_backbone_mm > r.mae_backbone_mm && r.max_backbone_mm < 6 * sigmaMm);
}

QTEST_APPLESS_MAIN(TestMarkerMetrics)
#include "tst_marker_metrics.moc"
