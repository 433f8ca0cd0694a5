// The corrected Algorithm 1 (CONVENTIONS.md "Estimator") against analytic solutions, a direct
// transcription of the algorithm, and symmetry.
#include <QtTest>

#include "qtest_ctr.h"  // QCOMPARE on ctrsense enums prints names (the toString trap)

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "ctr/detail/sincos.h"
#include "ctr/estimator.h"
#include "test_robots.h"

using namespace ctr;

Q_DECLARE_METATYPE(ctr::Scheme)

namespace {

constexpr double kPi = 3.14159265358979323846;

EstimatorOptions options(int links, Scheme scheme, bool gravity = false) {
    EstimatorOptions o;
    o.linksPerSegment = links;
    o.scheme = scheme;
    o.gravity = gravity;
    return o;
}

/// A straight rod (zero curvature), split by the schema into a straight and a "curved" part.
Robot straightRod(double straight = 0.2, double curved = 0.1) {
    Tube t = test::paperInnerRod();
    t.straightLength = straight;
    t.curvedLength = curved;
    t.curvature = 0.0;
    return test::singleTubeRobot(t);
}

/// Exact planar arc from the origin along +z bending toward +x with curvature k, at arc length s.
Vec3 arc(double k, double s) {
    if (k == 0.0) return {0, 0, s};
    return {(1 - std::cos(k * s)) / k, 0, std::sin(k * s) / k};
}

/// Largest distance between the estimate's joints and a reference curve r(s).
template <class F>
double maxDeviation(const Backbone& b, F r) {
    double e = 0;
    for (int i = 0; i < b.count; ++i) e = std::max(e, (b.p_B[i] - r(b.s[i])).norm());
    return e;
}

Mat3 rot(const Vec3& axis, double angle) { return Eigen::AngleAxisd(angle, axis).toRotationMatrix(); }

/// CONVENTIONS.md's algorithm written out as directly as possible: O(n^2) sums over all links
/// passed, AngleAxis rotations, no regrouping. An independent route to the optimised estimate().
struct Direct {
    std::vector<Vec3> p;
    std::vector<Mat3> R;
};
Direct directTranscription(const Robot& robot, const Configuration& q, const Wrench& w0,
                           const EstimatorOptions& o) {
    SegmentList segs;
    computeSegments(robot, q, segs);
    const Vec3 g_B = o.gravity ? Vec3(robot.X_WB.R.transpose() * robot.gravity_W) : Vec3::Zero();
    Direct d;
    d.p.push_back(Vec3::Zero());
    d.R.push_back(Mat3::Identity());
    std::vector<Vec3> c, w;  // link midpoints and weights
    for (const Segment& sg : segs) {
        const int n = o.linksPerSegment;
        const double l = sg.length() / n;
        const double xiX = sg.EI / l, xiY = sg.EI / l, xiZ = sg.GJ / l;
        for (int k = 0; k < n; ++k) {
            const Vec3 pk = d.p.back();
            Mat3 R = d.R.back();
            Vec3 G = Vec3::Zero(), W = Vec3::Zero();
            for (size_t qi = 0; qi < c.size(); ++qi) {
                G += c[qi].cross(w[qi]);
                W += w[qi];
            }
            const Vec3 m = w0.moment + (Vec3::Zero() - pk).cross(w0.force) - G + pk.cross(W);
            if (o.scheme == Scheme::Midpoint2) {
                // Rotation vector in the joint frame, rotation exponential by AngleAxis; moment
                // at the predicted link midpoint (the half link's weight at its own middle).
                auto expo = [](const Vec3& th) -> Mat3 {
                    const double a = th.norm();
                    return a == 0 ? Mat3::Identity().eval()
                                  : Eigen::AngleAxisd(a, th / a).toRotationMatrix();
                };
                auto thetaOf = [&](const Mat3& frame, const Vec3& mm) -> Vec3 {
                    const Vec3 mJ = frame.transpose() * mm;
                    return Vec3(mJ.x() / xiX, mJ.y() / xiY, mJ.z() / xiZ) + sg.u * l;
                };
                const Mat3 Rmid = R * expo(0.5 * thetaOf(R, m));  // predicted middle frame
                const Vec3 cPred = pk + 0.5 * l * Rmid * Vec3::UnitZ();
                const Vec3 wl = sg.massPerLength * l * g_B;
                const Vec3 mMid = m - (cPred - pk).cross(w0.force - W - 0.25 * wl);
                const Vec3 th = thetaOf(Rmid, mMid);
                const Vec3 next = pk + l * R * expo(0.5 * th) * Vec3::UnitZ();
                c.push_back(0.5 * (pk + next));
                w.push_back(wl);
                d.p.push_back(next);
                d.R.push_back(R * expo(th));
                continue;
            }
            const Mat3 Rstart = R;
            const double tz = (R * Vec3::UnitZ()).dot(m) / xiZ + sg.u.z() * l;
            R = R * rot(Vec3::UnitZ(), tz);
            const double ty = (R * Vec3::UnitY()).dot(m) / xiY + sg.u.y() * l;
            R = R * rot(Vec3::UnitY(), ty);
            const double tx = (R * Vec3::UnitX()).dot(m) / xiX + sg.u.x() * l;
            R = R * rot(Vec3::UnitX(), tx);
            Vec3 next;
            if (o.scheme == Scheme::Paper) {
                next = pk + l * R * Vec3::UnitZ();
            } else {
                const Mat3 Rhalf = Rstart * rot(Vec3::UnitZ(), tz / 2) * rot(Vec3::UnitY(), ty / 2) *
                                   rot(Vec3::UnitX(), tx / 2);
                next = pk + l * Rhalf * Vec3::UnitZ();
            }
            c.push_back(0.5 * (pk + next));
            w.push_back(sg.massPerLength * l * g_B);
            d.p.push_back(next);
            d.R.push_back(R);
        }
    }
    return d;
}

Wrench randomWrench(std::mt19937& rng, double force, double moment) {
    std::uniform_real_distribution<double> u(-1, 1);
    Wrench w;
    w.force = force * Vec3(u(rng), u(rng), u(rng));
    w.moment = moment * Vec3(u(rng), u(rng), u(rng));
    return w;
}

/// Tip deflection of a straight cantilever under a tip force, with the base moment made
/// consistent with the estimated tip (m0 = p_tip x F): a sensor measures the deformed lever.
double cantileverTipDeflection(const Robot& r, double force, int links) {
    EstimatorWorkspace ws(r, options(links, Scheme::Midpoint));
    const Configuration q = Configuration::home(1);
    Wrench w;
    w.force = Vec3(force, 0, 0);
    Vec3 tip(0, 0, r.tubes[0].length());
    for (int it = 0; it < 20; ++it) {  // fixed point; converges geometrically (delta/L ~ 1e-3)
        w.moment = tip.cross(w.force);
        estimate(r, q, w, ws);
        tip = ws.backbone.tip_B().p;
    }
    return tip.x();
}

}  // namespace

class TestEstimator : public QObject {
    Q_OBJECT
private slots:
    void unloadedSingleTubeMatchesArc();
    void paperSchemeIsTheDiscreteChain();
    void pureTipMomentGivesArc_data();
    void pureTipMomentGivesArc();
    void convergenceOrder_data();
    void convergenceOrder();
    void smallTipForceMatchesEulerBernoulli();
    void selfWeightMatchesEulerBernoulli();
    void opposedIdenticalTubesCancel();
    void rotationAboutBaseAxis_data();
    void rotationAboutBaseAxis();
    void matchesDirectTranscription_data();
    void matchesDirectTranscription();
    void arcLengthsAndSegments();
    void sensorCalibrationIsApplied();
    void worldFrameAndGravityDirection();
    void nonFiniteInputGivesStatus();
    void invalidConfigurationGivesStatus();
    void workspaceRejectsBadLinkCounts();
    void fastSinCosMatchesLibm();
    void convergenceOrderInThreeDimensions_data();
    void convergenceOrderInThreeDimensions();
    void midpoint2MatchesAnalyticCases();
    void schemeNames();
    void strainMatchesHandComputedBending();
    void strainOfTwoUnloadedTubesMatchesHandComputed();
    void largeLoadIsBeyondStrain();
    void turnBound_data();
    void turnBound();
    void turnBoundFlagsCoarseLinks();
    void pairEqualsTwoSingles_data();
    void pairEqualsTwoSingles();
};

void TestEstimator::unloadedSingleTubeMatchesArc() {
    // The tube of CONVENTIONS.md: 178.8 mm straight + 150 mm at 10.47 1/m, no load, no gravity.
    const Tube t = test::paperInnerRod();
    const Robot r = test::singleTubeRobot(t);
    auto exact = [&](double s) {
        if (s <= t.straightLength) return Vec3(0, 0, s);
        return Vec3(Vec3(0, 0, t.straightLength) + arc(t.curvature, s - t.straightLength));
    };
    EstimatorWorkspace paper(r, options(50, Scheme::Paper));
    EstimatorWorkspace mid(r, options(50, Scheme::Midpoint));
    QVERIFY(estimate(r, Configuration::home(1), Wrench{}, paper).ok());
    QVERIFY(estimate(r, Configuration::home(1), Wrench{}, mid).ok());
    const double paperTipError = (paper.backbone.tip_B().p - exact(t.length())).norm();
    const double midTipError = (mid.backbone.tip_B().p - exact(t.length())).norm();
    qInfo("unloaded tip error at n = 50: paper %.4f mm, midpoint %.5f mm", paperTipError * 1e3,
          midTipError * 1e3);
    // CONVENTIONS.md: "2.1 mm at the tip ... at n = 50" (turn-then-step is O(l) off the arc).
    QVERIFY(std::abs(paperTipError - 2.1e-3) < 0.05e-3);
    // CONVENTIONS.md: 0.006 mm for the midpoint scheme; the issue asks < 0.01 mm at every joint.
    QVERIFY(std::abs(midTipError - 0.006e-3) < 0.001e-3);
    QVERIFY(maxDeviation(mid.backbone, exact) < 0.01e-3);
    // Tip orientation: the exact tip frame is Rot_y(kappa Lc); both schemes turn exactly.
    const Mat3 Rexact = rot(Vec3::UnitY(), t.curvature * t.curvedLength);
    QVERIFY((paper.backbone.tip_B().R - Rexact).norm() < 1e-12);
    QVERIFY((mid.backbone.tip_B().R - Rexact).norm() < 1e-12);
}

void TestEstimator::paperSchemeIsTheDiscreteChain() {
    // With no load the paper scheme's joints are exactly p_k = (0,0,Ls) + l sum_i (sin i th, 0,
    // cos i th) on the curved part, th = kappa l: a closed form (geometric sums) independent of
    // the recursion. Pins the O(l) error to its exact value.
    const Tube t = test::paperInnerRod();
    const Robot r = test::singleTubeRobot(t);
    for (int n : {10, 50, 137}) {
        EstimatorWorkspace ws(r, options(n, Scheme::Paper));
        QVERIFY(estimate(r, Configuration::home(1), Wrench{}, ws).joints > 0);  // computed: coarse links may be flagged (issue 8)
        const double l = t.curvedLength / n, th = t.curvature * l;
        for (int k = 0; k <= n; ++k) {
            // sum_{i=1..k} sin(i th) = sin(k th/2) sin((k+1) th/2) / sin(th/2), same with cos.
            const double a = std::sin(k * th / 2) / std::sin(th / 2);
            const Vec3 expected(l * a * std::sin((k + 1) * th / 2), 0,
                                t.straightLength + l * a * std::cos((k + 1) * th / 2));
            QVERIFY2((ws.backbone.p_B[n + k] - expected).norm() < 1e-13,
                     qPrintable(QString("n=%1 k=%2").arg(n).arg(k)));
        }
    }
}

void TestEstimator::pureTipMomentGivesArc_data() {
    QTest::addColumn<Scheme>("scheme");
    QTest::addColumn<double>("tolerance");
    // Tolerances at n = 50 per segment for a 90 degree bend of a 0.3 m rod: paper O(l) error is
    // about L th / 2 ~ 4.7 mm (th = kappa l); midpoint O(l^2) about L th^2 / 24 ~ 0.02 mm.
    QTest::newRow("paper") << Scheme::Paper << 5e-3;
    QTest::newRow("midpoint") << Scheme::Midpoint << 0.03e-3;
}

void TestEstimator::pureTipMomentGivesArc() {
    QFETCH(Scheme, scheme);
    QFETCH(double, tolerance);
    const Robot r = straightRod();
    const double L = r.tubes[0].length();
    const double kappa = (kPi / 2) / L;  // a quarter circle
    Wrench w;
    w.moment = Vec3(0, kappa * r.tubes[0].bendingStiffness(), 0);  // M = EI kappa about +y
    EstimatorWorkspace ws(r, options(50, scheme));
    QVERIFY(estimate(r, Configuration::home(1), w, ws).ok());
    const double dev = maxDeviation(ws.backbone, [&](double s) { return arc(kappa, s); });
    qInfo("pure moment, max deviation from the exact arc: %.5f mm", dev * 1e3);
    QVERIFY(dev < tolerance);
    // The moment stays on the frame's y axis: no twist, the tip frame is exactly Rot_y(pi/2).
    QVERIFY((ws.backbone.tip_B().R - rot(Vec3::UnitY(), kPi / 2)).norm() < 1e-12);
}

void TestEstimator::convergenceOrder_data() {
    QTest::addColumn<Scheme>("scheme");
    QTest::addColumn<bool>("moment");
    QTest::addColumn<double>("order");
    QTest::newRow("paper, pre-curved") << Scheme::Paper << false << 1.0;
    QTest::newRow("midpoint, pre-curved") << Scheme::Midpoint << false << 2.0;
    QTest::newRow("paper, tip moment") << Scheme::Paper << true << 1.0;
    QTest::newRow("midpoint, tip moment") << Scheme::Midpoint << true << 2.0;
}

void TestEstimator::convergenceOrder() {
    QFETCH(Scheme, scheme);
    QFETCH(bool, moment);
    QFETCH(double, order);
    const Tube t = test::paperInnerRod();
    const Robot r = moment ? straightRod() : test::singleTubeRobot(t);
    const double L = r.tubes[0].length();
    const double kappa = (kPi / 2) / L;
    Wrench w;
    if (moment) w.moment = Vec3(0, kappa * r.tubes[0].bendingStiffness(), 0);
    auto exactTip = [&]() -> Vec3 {
        if (moment) return arc(kappa, L);
        return Vec3(0, 0, t.straightLength) + arc(t.curvature, t.curvedLength);
    };
    double previous = 0;
    for (int n : {25, 50, 100, 200, 400}) {
        EstimatorWorkspace ws(r, options(n, scheme));
        QVERIFY(estimate(r, Configuration::home(1), w, ws).joints > 0);  // computed: coarse links may be flagged (issue 8)
        const double e = (ws.backbone.tip_B().p - exactTip()).norm();
        if (previous > 0) {
            const double observed = std::log2(previous / e);
            // Asymptotic order within 0.05 once n >= 50 (higher-order terms are < 3 %).
            QVERIFY2(std::abs(observed - order) < 0.05,
                     qPrintable(QString("n=%1: observed order %2").arg(n).arg(observed)));
        }
        previous = e;
    }
}

void TestEstimator::smallTipForceMatchesEulerBernoulli() {
    // Straight nylon rod, L = 0.3 m, F = 2 mN: delta = F L^3 / 3 EI = 1.05 mm (0.35 % of L), so
    // geometric nonlinearity is ~ (delta/L)^2 ~ 1e-5 relative. The estimator's load term is
    // first order in l (the moment is taken at the joint before each link): at 200 links per
    // segment (400 in all) that is ~ 1/400 relative; tolerance 0.5 %.
    const Robot r = straightRod();
    const double F = 2e-3, L = r.tubes[0].length(), EI = r.tubes[0].bendingStiffness();
    const double expected = F * L * L * L / (3 * EI);
    const double delta = cantileverTipDeflection(r, F, 200);
    qInfo("tip force: delta %.5f mm, Euler-Bernoulli %.5f mm", delta * 1e3, expected * 1e3);
    QVERIFY(std::abs(delta - expected) < 5e-3 * expected);
    // And the error shrinks like 1/n: at 50 links per segment it is about 4 x larger.
    const double coarse = cantileverTipDeflection(r, F, 50);
    QVERIFY(std::abs(coarse - expected) > 2.0 * std::abs(delta - expected));
}

void TestEstimator::selfWeightMatchesEulerBernoulli() {
    // Horizontal straight rod under its own weight: gravity along -x of B. L = 0.15 m:
    // delta = w L^4 / 8 EI = 0.85 mm (0.6 % of L). The base wrench is the weight's resultant;
    // its moment is made consistent with the estimated shape (sum c_q x w_q), as a sensor would
    // measure it. Tolerance 0.5 % (first-order discretisation at 200 links per segment).
    Robot r = straightRod(0.1, 0.05);
    r.gravity_W = Vec3(-9.81, 0, 0);
    const double L = r.tubes[0].length(), EI = r.tubes[0].bendingStiffness();
    const double wPerLength = r.tubes[0].massPerLength() * 9.81;
    const double expected = -wPerLength * L * L * L * L / (8 * EI);
    const int n = 200;
    EstimatorWorkspace ws(r, options(n, Scheme::Midpoint, true));
    const Configuration q = Configuration::home(1);
    Wrench w;
    w.force = r.tubes[0].massPerLength() * L * r.gravity_B();
    for (int it = 0; it < 20; ++it) {
        Vec3 m = Vec3::Zero();
        const Backbone& b = ws.backbone;
        for (int i = 1; i < (it == 0 ? 0 : b.count); ++i) {
            const double li = b.s[i] - b.s[i - 1];
            m += (0.5 * (b.p_B[i] + b.p_B[i - 1])).cross(r.tubes[0].massPerLength() * li *
                                                         r.gravity_B());
        }
        if (it == 0) m = Vec3(0, 0, L / 2).cross(w.force);
        w.moment = m;
        QVERIFY(estimate(r, q, w, ws).ok());
    }
    const double delta = ws.backbone.tip_B().p.x();
    qInfo("self weight: delta %.5f mm, Euler-Bernoulli %.5f mm", delta * 1e3, expected * 1e3);
    QVERIFY(std::abs(delta - expected) < 5e-3 * std::abs(expected));
    // Without the running weight sums the internal moment would fall linearly from W L / 2 at
    // the base to -W L / 2 at the tip, m(s) = W (L/2 - s), giving delta = w L^4 / 12 EI: two
    // thirds of the true sag. The estimator must not be doing that.
    EstimatorWorkspace noG(r, options(n, Scheme::Midpoint, false));
    QVERIFY(estimate(r, q, w, noG).ok());
    QVERIFY(std::abs(noG.backbone.tip_B().p.x() - 2.0 / 3.0 * expected) <
            0.01 * std::abs(expected));
}

void TestEstimator::opposedIdenticalTubesCancel() {
    // Two tubes with equal bending stiffness and curvature over the same arc lengths: at alpha
    // 0 / 180 deg their pre-curvatures cancel (eq. 5), the robot is straight; at 0 / 0 it is the
    // common arc. (Tubes cannot be identical in diameter and nest, so E compensates.)
    Tube inner = test::paperInnerRod();
    Tube outer = test::paperOuterTube();
    outer.straightLength = inner.straightLength;
    outer.curvedLength = inner.curvedLength;
    outer.curvature = inner.curvature;
    outer.youngsModulus = inner.bendingStiffness() / outer.secondMoment();
    Robot r;
    r.name = "opposed";
    r.tubes = {inner, outer};
    r.gravity_W.setZero();
    QVERIFY(std::abs(outer.bendingStiffness() - inner.bendingStiffness()) < 1e-15);
    for (Scheme scheme : {Scheme::Paper, Scheme::Midpoint}) {
        EstimatorWorkspace ws(r, options(50, scheme));
        Configuration q = Configuration::home(2);
        q.alpha = {0.0, kPi};
        QVERIFY(estimate(r, q, Wrench{}, ws).ok());
        QVERIFY(maxDeviation(ws.backbone, [](double s) { return Vec3(0, 0, s); }) < 1e-12);
        q.alpha = {0.7, 0.7 + kPi};  // any common rotation
        QVERIFY(estimate(r, q, Wrench{}, ws).ok());
        QVERIFY(maxDeviation(ws.backbone, [](double s) { return Vec3(0, 0, s); }) < 1e-12);
    }
    EstimatorWorkspace ws(r, options(50, Scheme::Midpoint));
    QVERIFY(estimate(r, Configuration::home(2), Wrench{}, ws).ok());
    const Vec3 tip = Vec3(0, 0, inner.straightLength) + arc(inner.curvature, inner.curvedLength);
    QVERIFY((ws.backbone.tip_B().p - tip).norm() < 0.01e-3);
}

void TestEstimator::rotationAboutBaseAxis_data() {
    QTest::addColumn<double>("phi");
    QTest::addColumn<Scheme>("scheme");
    QTest::newRow("180 deg, paper") << kPi << Scheme::Paper;
    QTest::newRow("180 deg, midpoint") << kPi << Scheme::Midpoint;
    QTest::newRow("37 deg, paper") << 37.0 * kPi / 180 << Scheme::Paper;
    QTest::newRow("-110 deg, midpoint") << -110.0 * kPi / 180 << Scheme::Midpoint;
}

void TestEstimator::rotationAboutBaseAxis() {
    // Turning every tube by phi and the wrench by Rot_z(phi) turns the physical shape by
    // Rot_z(phi). The discrete z-y-x joint sequence is not exactly equivariant under a rotation
    // about z (Rot_y Rot_x conjugated by Rot_z is not a y-x pair unless phi = 180 deg), so the
    // estimate is exactly equivariant at 180 deg and to O(l) otherwise: it must converge.
    QFETCH(double, phi);
    QFETCH(Scheme, scheme);
    const Robot r = test::paperTwoTubeRobot(false);
    std::mt19937 rng(7);
    Configuration q = Configuration::home(2);
    q.alpha = {0.4, -1.3};
    q.beta = {-0.03, -0.02};
    const Wrench w = randomWrench(rng, 0.05, 0.005);
    const Mat3 Rz = rot(Vec3::UnitZ(), phi);
    Configuration qr = q;
    qr.alpha = {q.alpha[0] + phi, q.alpha[1] + phi};
    const Wrench wr{Rz * w.force, Rz * w.moment};
    const bool exact = std::abs(std::abs(phi) - kPi) < 1e-12;
    double previous = 0;
    for (int n : {50, 100, 200}) {
        EstimatorWorkspace a(r, options(n, scheme)), b(r, options(n, scheme));
        QVERIFY(estimate(r, q, w, a).ok());
        QVERIFY(estimate(r, qr, wr, b).ok());
        double e = 0;
        for (int i = 0; i < a.backbone.count; ++i)
            e = std::max(e, (b.backbone.p_B[i] - Rz * a.backbone.p_B[i]).norm());
        if (exact) {
            QVERIFY2(e < 1e-12, qPrintable(QString::number(e)));
            break;
        }
        qInfo("n = %d: largest deviation from the rotated shape %.4f mm", n, e * 1e3);
        QVERIFY2(e < 0.2e-3, qPrintable(QString::number(e)));
        if (previous > 0) QVERIFY(e < 0.6 * previous);
        previous = e;
    }
}

void TestEstimator::matchesDirectTranscription_data() {
    QTest::addColumn<int>("robot");
    QTest::addColumn<Scheme>("scheme");
    QTest::addColumn<int>("seed");
    for (int robot : {2, 3})
        for (Scheme s : {Scheme::Paper, Scheme::Midpoint, Scheme::Midpoint2})
            for (int seed : {1, 2, 3})
                QTest::addRow("%d tubes, %s, seed %d", robot, toString(s), seed)
                    << robot << s << seed;
}

void TestEstimator::matchesDirectTranscription() {
    QFETCH(int, robot);
    QFETCH(Scheme, scheme);
    QFETCH(int, seed);
    Robot r = robot == 2 ? test::paperTwoTubeRobot(true) : test::nitinolThreeTubeRobot();
    std::mt19937 rng(static_cast<unsigned>(seed));
    std::uniform_real_distribution<double> u(-1, 1);
    r.X_WB.R = rot(Vec3(u(rng), u(rng), u(rng)).normalized(), 2.0 * u(rng));  // gravity not along z
    Configuration q = Configuration::home(r.tubeCount());
    for (int i = 0; i < r.tubeCount(); ++i) q.alpha[i] = kPi * u(rng);
    if (robot == 3) q.beta = {-0.05, -0.03, -0.02};
    const Wrench w = randomWrench(rng, 0.1, 0.01);
    const EstimatorOptions o = options(20, scheme, true);
    EstimatorWorkspace ws(r, o);
    QVERIFY(estimate(r, q, w, ws).joints > 0);  // computed: coarse links may be flagged (issue 8)
    const Direct d = directTranscription(r, q, w, o);
    QCOMPARE(ws.backbone.count, static_cast<int>(d.p.size()));
    double ep = 0, eR = 0;
    for (int i = 0; i < ws.backbone.count; ++i) {
        ep = std::max(ep, (ws.backbone.p_B[i] - d.p[i]).norm());
        eR = std::max(eR, (ws.backbone.R_B[i] - d.R[i]).norm());
    }
    // Same arithmetic up to reassociation and the polynomial sin/cos (about 1 ulp): 1e-12.
    QVERIFY2(ep < 1e-12 && eR < 1e-12, qPrintable(QString("%1 m, %2").arg(ep).arg(eR)));
}

void TestEstimator::arcLengthsAndSegments() {
    const Robot r = test::nitinolThreeTubeRobot();
    Configuration q = Configuration::home(3);
    q.beta = {-0.04, -0.03, -0.01};
    EstimatorWorkspace ws(r, options(7, Scheme::Midpoint, true));
    Wrench w;
    w.force = Vec3(0.01, 0, 0);
    QVERIFY(estimate(r, q, w, ws).joints > 0);  // computed: coarse links may be flagged (issue 8)
    const Backbone& b = ws.backbone;
    QCOMPARE(b.count, ws.segments.count * 7 + 1);
    QCOMPARE(b.s[0], 0.0);
    for (int i = 1; i < b.count; ++i) {
        QVERIFY(b.s[i] > b.s[i - 1]);
        // Inextensible links: joint spacing equals the arc-length step.
        QVERIFY(std::abs((b.p_B[i] - b.p_B[i - 1]).norm() - (b.s[i] - b.s[i - 1])) < 1e-15);
        // Frames stay orthonormal.
        QVERIFY((b.R_B[i].transpose() * b.R_B[i] - Mat3::Identity()).norm() < 1e-13);
    }
    for (int j = 0; j < ws.segments.count; ++j)
        QCOMPARE(b.s[(j + 1) * 7], ws.segments.items[j].sEnd);
    QVERIFY(std::abs(b.s[b.count - 1] - 0.31) < 1e-15);
}

void TestEstimator::sensorCalibrationIsApplied() {
    Robot r = test::paperTwoTubeRobot(true);
    r.sensor.R_BS = rot(Vec3(1, 2, 3).normalized(), 0.8);
    r.sensor.p_BS = Vec3(0.001, -0.002, -0.03);
    r.sensor.tare_S.force = Vec3(0.2, -0.1, 0.05);
    r.sensor.tare_S.moment = Vec3(0.003, 0.001, -0.002);
    Configuration q = Configuration::home(2);
    q.alpha[1] = 1.0;
    Wrench w_B;
    w_B.force = Vec3(0.05, -0.02, 0.01);
    w_B.moment = Vec3(0.004, 0.006, -0.0005);
    // The raw reading a sensor would give for w_B: invert f_B = R (f_S - t_f) and
    // m_B = R (m_S - t_m) + p x f_B.
    Wrench raw;
    raw.force = r.sensor.R_BS.transpose() * w_B.force + r.sensor.tare_S.force;
    raw.moment = r.sensor.R_BS.transpose() * (w_B.moment - r.sensor.p_BS.cross(w_B.force)) +
                 r.sensor.tare_S.moment;
    EstimatorWorkspace a(r, EstimatorOptions{}), b(r, EstimatorOptions{});
    QVERIFY(estimate(r, q, w_B, a).ok());
    QVERIFY(estimateFromSensor(r, q, raw, b).ok());
    QVERIFY((a.backbone.tip_B().p - b.backbone.tip_B().p).norm() < 1e-12);
}

void TestEstimator::worldFrameAndGravityDirection() {
    // A base pose maps the shape into W; gravity acts in W, so the same robot turned upside down
    // sags the other way. Route 1: base pose with R_WB = Rot_x(pi) and gravity -z_W.
    // Route 2: identity base pose, gravity +z_B. Their base-frame shapes must agree.
    Robot a = test::paperTwoTubeRobot(true);
    a.X_WB.R = rot(Vec3::UnitX(), kPi);
    a.X_WB.p = Vec3(0.1, 0.2, 0.3);
    Robot b = test::paperTwoTubeRobot(true);
    b.gravity_W = Vec3(0, 0, 9.81);
    Configuration q = Configuration::home(2);
    q.alpha = {0.5, 2.0};
    Wrench w;
    w.force = Vec3(0.01, 0.02, 0.03);
    w.moment = Vec3(-0.002, 0.001, 0.0);
    EstimatorWorkspace wa(a, EstimatorOptions{}), wb(b, EstimatorOptions{});
    QVERIFY(estimate(a, q, w, wa).ok());
    QVERIFY(estimate(b, q, w, wb).ok());
    for (int i = 0; i < wa.backbone.count; ++i) {
        QVERIFY((wa.backbone.p_B[i] - wb.backbone.p_B[i]).norm() < 1e-12);
        const Pose X = worldPose(a, wa.backbone, i);
        QVERIFY((X.p - (a.X_WB.p + a.X_WB.R * wa.backbone.p_B[i])).norm() < 1e-15);
        QVERIFY((X.R - a.X_WB.R * wa.backbone.R_B[i]).norm() < 1e-15);
    }
}

void TestEstimator::nonFiniteInputGivesStatus() {
    const Robot r = test::paperTwoTubeRobot(true);
    EstimatorWorkspace ws(r, EstimatorOptions{});
    const double values[] = {std::numeric_limits<double>::quiet_NaN(),
                             std::numeric_limits<double>::infinity(),
                             -std::numeric_limits<double>::infinity()};
    for (double v : values) {
        for (int axis = 0; axis < 6; ++axis) {
            Vec6 x = Vec6::Zero();
            x[axis] = v;
            const EstimateResult res = estimate(r, Configuration::home(2), Wrench::fromVec6(x), ws);
            QCOMPARE(res.status, EstimateStatus::NonFiniteWrench);
            QCOMPARE(ws.backbone.count, 0);
        }
    }
    // Absurd but finite loads must not produce NaN output presented as valid.
    Wrench huge;
    huge.moment = Vec3(1e308, 1e308, 1e308);
    huge.force = Vec3(1e308, -1e308, 1e308);
    const EstimateResult res = estimate(r, Configuration::home(2), huge, ws);
    // Issue 8: never ok. Either the recursion overflowed (no backbone) or the envelope says so.
    QVERIFY(!res.ok());
    if (res.status == EstimateStatus::NonFiniteResult) {
        QCOMPARE(ws.backbone.count, 0);
    } else {
        QCOMPARE(res.status, EstimateStatus::BeyondStrain);
    }
}

void TestEstimator::invalidConfigurationGivesStatus() {
    const Robot r = test::paperTwoTubeRobot(true);
    EstimatorWorkspace ws(r, EstimatorOptions{});
    Configuration q = Configuration::home(2);
    q.beta = {-0.01, -0.02};  // beta_1 > beta_2
    const EstimateResult res = estimate(r, q, Wrench{}, ws);
    QCOMPARE(res.status, EstimateStatus::InvalidConfiguration);
    QCOMPARE(res.config.issue, ConfigIssue::BetaOrder);
    QCOMPARE(res.config.tube, 0);
    QCOMPARE(ws.backbone.count, 0);
}

void TestEstimator::workspaceRejectsBadLinkCounts() {
    const Robot r = test::paperTwoTubeRobot(true);
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument, EstimatorWorkspace(r, options(0, Scheme::Paper)));
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument,
                             EstimatorWorkspace(r, options(kMaxLinksPerSegment + 1, Scheme::Paper)));
    EstimatorWorkspace ws(r, options(3, Scheme::Paper));
    QCOMPARE(ws.jointCapacity(), 2 * 2 * 3 + 1);
}

void TestEstimator::fastSinCosMatchesLibm() {
    // The polynomial tiers (|x| <= 0.1, 0.3, pi/4) and the libm fallback: within 2 ulp of
    // std::sin / std::cos (both have magnitude <= 1 here, so 4.5e-16 absolute), sampled densely
    // across every tier boundary and beyond.
    double worst = 0;
    for (int i = -200000; i <= 200000; ++i) {
        const double x = i * 1.7e-5;  // [-3.4, 3.4]
        double s, c;
        detail::sinCos(x, s, c);
        worst = std::max({worst, std::abs(s - std::sin(x)), std::abs(c - std::cos(x))});
    }
    qInfo("largest |sinCos - libm| on [-3.4, 3.4]: %.3g", worst);
    QVERIFY(worst < 4.5e-16);
}

void TestEstimator::convergenceOrderInThreeDimensions_data() {
    QTest::addColumn<Scheme>("scheme");
    QTest::addColumn<double>("order");
    QTest::newRow("paper") << Scheme::Paper << 1.0;
    QTest::newRow("midpoint") << Scheme::Midpoint << 1.0;
    QTest::newRow("midpoint2") << Scheme::Midpoint2 << 2.0;
}

void TestEstimator::convergenceOrderInThreeDimensions() {
    // Two tubes at 60 deg (the combined bending plane is not a coordinate plane), a tip force,
    // gravity across the robot: the general case. Self-convergence |tip(n) - tip(2n)| must fall
    // by 2^order per doubling. The midpoint scheme is second order only for bending about one
    // axis: splitting a link's turn into z, y, x costs O(theta^2) per link, so here it is first
    // order like the paper's; midpoint2 (moment at the link middle, one rotation exponential)
    // is second order.
    QFETCH(Scheme, scheme);
    QFETCH(double, order);
    Robot r = test::paperTwoTubeRobot(true);
    r.gravity_W = Vec3(0, -9.81, 0);
    Configuration q = Configuration::home(2);
    q.alpha = {0.0, kPi / 3};
    Wrench w;
    w.force = Vec3(0.05, 0.03, -0.02);
    w.moment = Vec3(0.2, 0.1, 0.3).cross(w.force) + Vec3(0.001, 0.0, 0.0005);
    std::vector<Vec3> tips;
    for (int n : {25, 50, 100, 200, 400}) {
        EstimatorWorkspace ws(r, options(n, scheme, true));
        QVERIFY(estimate(r, q, w, ws).joints > 0);  // computed: coarse links may be flagged (issue 8)
        tips.push_back(ws.backbone.tip_B().p);
    }
    for (size_t i = 1; i + 1 < tips.size(); ++i) {
        const double e1 = (tips[i - 1] - tips[i]).norm(), e2 = (tips[i] - tips[i + 1]).norm();
        const double observed = std::log2(e1 / e2);
        qInfo("%s: |tip(n) - tip(2n)| %.2e -> %.2e m, order %.2f", toString(scheme), e1, e2,
              observed);
        if (i >= 2) QVERIFY2(std::abs(observed - order) < 0.15, qPrintable(QString::number(observed)));
    }
}

void TestEstimator::midpoint2MatchesAnalyticCases() {
    // Unloaded pre-curved tube (exact arc) and the cantilever, as for the other schemes; for the
    // cantilever the load error is second order here: at 50 links per segment it is already
    // well inside the tolerance the midpoint scheme needs 200 for.
    const Tube t = test::paperInnerRod();
    const Robot r = test::singleTubeRobot(t);
    EstimatorWorkspace ws(r, options(50, Scheme::Midpoint2));
    QVERIFY(estimate(r, Configuration::home(1), Wrench{}, ws).ok());
    const Vec3 tip = Vec3(0, 0, t.straightLength) + arc(t.curvature, t.curvedLength);
    QVERIFY((ws.backbone.tip_B().p - tip).norm() < 0.01e-3);

    const Robot rod = straightRod();
    const double F = 2e-3, L = rod.tubes[0].length(), EI = rod.tubes[0].bendingStiffness();
    const double expected = F * L * L * L / (3 * EI);
    EstimatorWorkspace cw(rod, options(50, Scheme::Midpoint2));
    Wrench w;
    w.force = Vec3(F, 0, 0);
    Vec3 tipRod(0, 0, L);
    for (int it = 0; it < 20; ++it) {
        w.moment = tipRod.cross(w.force);
        estimate(rod, Configuration::home(1), w, cw);
        tipRod = cw.backbone.tip_B().p;
    }
    qInfo("midpoint2 cantilever at n = 50: %.5f mm, Euler-Bernoulli %.5f mm", tipRod.x() * 1e3,
          expected * 1e3);
    // Geometric nonlinearity at delta/L = 1.2 %: the large-deflection tip is lower than linear
    // theory by about (2/5)... of (delta/L)^2 relative; 0.1 % covers it.
    QVERIFY(std::abs(tipRod.x() - expected) < 1e-3 * expected);
}

void TestEstimator::schemeNames() {
    for (Scheme s : {Scheme::Paper, Scheme::Midpoint, Scheme::Midpoint2}) {
        Scheme parsed = Scheme::Paper;
        QVERIFY(parseScheme(toString(s), parsed));
        QCOMPARE(parsed, s);
    }
    Scheme parsed = Scheme::Midpoint;
    QVERIFY(!parseScheme("rk4", parsed));
    QCOMPARE(parsed, Scheme::Midpoint);
}


// Issue 8: the validity envelope (CONVENTIONS.md, "Validity").

void TestEstimator::strainMatchesHandComputedBending() {
    // A straight rod under a pure base moment M about y bends at u = M / EI everywhere, so its
    // strain is eps = r M / EI (r = OD / 2), whatever the scheme and the link count.
    const Robot r = straightRod();
    const Tube& t = r.tubes[0];
    const double EI = t.bendingStiffness();
    for (Scheme scheme : {Scheme::Paper, Scheme::Midpoint, Scheme::Midpoint2}) {
        EstimatorWorkspace ws(r, options(1000, scheme));
        for (double fraction : {0.25, 0.5, 0.99, 1.01, 1.5}) {
            const double M = fraction * t.maxStrain * EI / (0.5 * t.outerDiameter);
            Wrench w;
            w.moment = Vec3(0, M, 0);
            const EstimateResult res = estimate(r, Configuration::home(1), w, ws);
            QVERIFY2(std::abs(res.strainRatio - fraction) < 1e-9 * fraction,
                     qPrintable(QString("%1: ratio %2, expected %3")
                                    .arg(toString(scheme)).arg(res.strainRatio).arg(fraction)));
            QCOMPARE(res.strainTube, 0);
            // Bigger moments turn more per link; at 1000 links the turn bound is far away.
            QVERIFY(res.maxTurn < res.turnBound);
            QCOMPARE(res.status, fraction < 1 ? EstimateStatus::Ok : EstimateStatus::BeyondStrain);
            QVERIFY(res.joints > 0);  // the shape stays for diagnostics, flagged
        }
    }
}

void TestEstimator::strainOfTwoUnloadedTubesMatchesHandComputed() {
    // Unloaded, no gravity: each segment bends at the combined pre-curvature u_j (eq. 6), so
    // tube i strains eps_i = r_i |u_j - u*_i|. By hand, for the two-tube example at alpha = 0
    // (both bend toward +x, u* along +y) and at alpha_2 = pi (opposed).
    const Robot r = test::paperTwoTubeRobot(false);
    const Tube& t1 = r.tubes[0];
    const Tube& t2 = r.tubes[1];
    const double EI1 = t1.bendingStiffness(), EI2 = t2.bendingStiffness();
    const double r1 = 0.5 * t1.outerDiameter, r2 = 0.5 * t2.outerDiameter;
    for (double alpha2 : {0.0, kPi}) {
        const double k2 = t2.curvature * std::cos(alpha2);  // u*_2 along y
        // Segments (beta = 0): [0, Ls2) straight both; [Ls2, L2) tube 1 straight, tube 2
        // curved; [L2, Ls1) tube 1 straight alone; [Ls1, L1) tube 1 curved alone. At beta = 0
        // the inner rod's curved part starts at 178.8 mm, past the outer tube's end (209.3 mm)?
        // No: 178.8 < 209.3, so [Ls1, L2) has both curved. Break points in order:
        const double Ls1 = t1.straightLength, Ls2 = t2.straightLength, L2 = t2.length();
        QVERIFY(Ls2 < Ls1 && Ls1 < L2);
        double expected = 0;
        // [Ls2, Ls1): tube 2 curved, tube 1 straight.
        {
            const double u = EI2 * k2 / (EI1 + EI2);
            expected = std::max({expected, r1 * std::abs(u) / t1.maxStrain,
                                 r2 * std::abs(u - k2) / t2.maxStrain});
        }
        // [Ls1, L2): both curved.
        {
            const double u = (EI1 * t1.curvature + EI2 * k2) / (EI1 + EI2);
            expected = std::max({expected, r1 * std::abs(u - t1.curvature) / t1.maxStrain,
                                 r2 * std::abs(u - k2) / t2.maxStrain});
        }
        // [L2, L1): tube 1 alone and curved: no strain.
        Configuration q = Configuration::home(2);
        q.alpha[1] = alpha2;
        for (Scheme scheme : {Scheme::Paper, Scheme::Midpoint2}) {
            EstimatorWorkspace ws(r, options(50, scheme));
            const EstimateResult res = estimate(r, q, Wrench{}, ws);
            QVERIFY2(std::abs(res.strainRatio - expected) < 1e-9,
                     qPrintable(QString("alpha_2 %1 %2: %3 vs %4")
                                    .arg(alpha2).arg(toString(scheme))
                                    .arg(res.strainRatio, 0, 'g', 12).arg(expected, 0, 'g', 12)));
            QVERIFY(res.ok());
        }
    }
}

void TestEstimator::largeLoadIsBeyondStrain() {
    // The issue's example: estimate --config 0,0,0,0 --wrench 1000,0,0,0,0,0 gave a tip 170 mm
    // from the Cosserat answer with status ok.
    const Robot r = test::paperTwoTubeRobot(true);
    EstimatorWorkspace ws(r, EstimatorOptions{});
    Wrench w;
    w.force = Vec3(1000, 0, 0);
    const EstimateResult res = estimate(r, Configuration::home(2), w, ws);
    qInfo("1000 N: strain ratio %g, turn %g rad", res.strainRatio, res.maxTurn);
    QCOMPARE(res.status, EstimateStatus::BeyondStrain);
    QVERIFY(res.strainRatio > 5);  // 9.0: the rod curls up within the first links
    const std::string text = describe(res, r);
    QVERIFY2(text.find("beyond_strain") == 0 && text.find("max_strain") != std::string::npos,
             text.c_str());
    // The paper's loads (25 g at the tip) stay well inside.
    w.force = Vec3(0, 0, -0.025 * 9.81);
    w.moment = Vec3(0.3, 0, 0).cross(w.force);
    QVERIFY(estimate(r, Configuration::home(2), w, ws).ok());
}

void TestEstimator::turnBound_data() {
    QTest::addColumn<Scheme>("scheme");
    QTest::addColumn<double>("tolerance");  // of the robot's length, as estimator.cpp states
    QTest::newRow("paper") << Scheme::Paper << 0.027;
    QTest::newRow("midpoint") << Scheme::Midpoint << 0.027;
    QTest::newRow("midpoint2") << Scheme::Midpoint2 << 0.001;
}

void TestEstimator::turnBound() {
    // Every case whose largest link turn lies within the bound has a discretisation error within
    // the scheme's stated tolerance (against 4000 links per segment), and some cases do lie
    // beyond it and are flagged.
    QFETCH(Scheme, scheme);
    QFETCH(double, tolerance);
    int inside = 0, beyond = 0;
    double worst = 0;
    for (const Robot& r : {test::paperTwoTubeRobot(true), test::nitinolThreeTubeRobot()}) {
        double L = 0;
        for (const Tube& t : r.tubes) L = std::max(L, t.length());
        EstimatorWorkspace ref(r, options(4000, scheme, true));
        for (int n : {5, 10, 20, 50, 100}) {
            EstimatorWorkspace ws(r, options(n, scheme, true));
            for (double F : {0.0, 0.25, 1.0}) {
                for (const Vec3& dir : {Vec3(-1, 0, 0), Vec3(0, 1, 0)}) {
                    Configuration q = Configuration::home(r.tubeCount());
                    q.alpha[1] = 1.0;
                    estimate(r, q, Wrench{}, ref);
                    Wrench w;
                    w.force = F * dir;
                    w.moment = ref.backbone.tip_B().p.cross(w.force);
                    const EstimateResult rr = estimate(r, q, w, ref);
                    QVERIFY(rr.joints > 0);
                    const EstimateResult res = estimate(r, q, w, ws);
                    QVERIFY(res.joints > 0);
                    if (res.strainRatio > 1) continue;  // the other bound
                    const double err = (ws.backbone.tip_B().p - ref.backbone.tip_B().p).norm() / L;
                    if (res.maxTurn <= res.turnBound) {
                        ++inside;
                        worst = std::max(worst, err);
                        QVERIFY(res.ok());
                        QVERIFY2(err <= tolerance,
                                 qPrintable(QString("n %1 F %2: turn %3 within the bound %4 but "
                                                    "error %5 of the length")
                                                .arg(n).arg(F).arg(res.maxTurn)
                                                .arg(res.turnBound).arg(err)));
                    } else {
                        ++beyond;
                        QCOMPARE(res.status, EstimateStatus::BeyondLinkBound);
                    }
                }
            }
        }
    }
    qInfo("%s: %d cases inside the bound (worst error %.3g %% of the length), %d beyond",
          toString(scheme), inside, 100 * worst, beyond);
    QVERIFY(inside >= 10);
    QVERIFY(beyond >= 4);
}

void TestEstimator::turnBoundFlagsCoarseLinks() {
    // Five links per segment on the two-tube example turn ~0.28 rad per link in the curved
    // part: beyond every scheme's bound; 50 links are inside.
    const Robot r = test::paperTwoTubeRobot(false);
    for (Scheme scheme : {Scheme::Paper, Scheme::Midpoint, Scheme::Midpoint2}) {
        EstimatorWorkspace coarse(r, options(5, scheme));
        const EstimateResult res = estimate(r, Configuration::home(2), Wrench{}, coarse);
        QCOMPARE(res.status, EstimateStatus::BeyondLinkBound);
        QVERIFY(res.maxTurn > ctr::turnBound(scheme));
        QVERIFY(describe(res, r).find("beyond_link_bound") == 0);
        EstimatorWorkspace fine(r, options(50, scheme));
        QVERIFY(estimate(r, Configuration::home(2), Wrench{}, fine).ok());
    }
}


namespace {
/// Both results and backbones identical, bit for bit.
void compareBitwise(const EstimateResult& a, const EstimatorWorkspace& wa, const EstimateResult& b,
                    const EstimatorWorkspace& wb) {
    QCOMPARE(a.status, b.status);
    QCOMPARE(a.joints, b.joints);
    QCOMPARE(a.config.issue, b.config.issue);
    QCOMPARE(std::memcmp(&a.strainRatio, &b.strainRatio, sizeof(double)), 0);
    QCOMPARE(a.strainTube, b.strainTube);
    QCOMPARE(std::memcmp(&a.strainS, &b.strainS, sizeof(double)), 0);
    QCOMPARE(std::memcmp(&a.maxTurn, &b.maxTurn, sizeof(double)), 0);
    QCOMPARE(wa.backbone.count, wb.backbone.count);
    for (int i = 0; i < wa.backbone.count; ++i) {
        QCOMPARE(std::memcmp(&wa.backbone.s[i], &wb.backbone.s[i], sizeof(double)), 0);
        QCOMPARE(std::memcmp(wa.backbone.p_B[i].data(), wb.backbone.p_B[i].data(), sizeof(Vec3)), 0);
        QCOMPARE(std::memcmp(wa.backbone.R_B[i].data(), wb.backbone.R_B[i].data(), sizeof(Mat3)), 0);
        QCOMPARE(wa.backbone.segment[i], wb.backbone.segment[i]);
    }
}
}  // namespace

// estimatePair (the offline stream's two-lane walk) gives exactly what estimate() gives for each
// input: typical inputs, links turning past the small-angle polynomial in one lane only (the
// scalar route for both at those links), different segment counts, and a lane that cannot be
// walked (non-finite wrench, invalid configuration).
void TestEstimator::pairEqualsTwoSingles_data() {
    QTest::addColumn<Scheme>("scheme");
    QTest::addColumn<int>("links");
    QTest::newRow("paper/50") << Scheme::Paper << 50;
    QTest::newRow("midpoint/50") << Scheme::Midpoint << 50;
    QTest::newRow("midpoint2/50") << Scheme::Midpoint2 << 50;
    QTest::newRow("midpoint/3") << Scheme::Midpoint << 3;  // 0.1..0.3 rad per link
    QTest::newRow("midpoint2/2") << Scheme::Midpoint2 << 2;
}

void TestEstimator::pairEqualsTwoSingles() {
    QFETCH(Scheme, scheme);
    QFETCH(int, links);
    const Robot r = test::paperTwoTubeRobot(true);
    const EstimatorOptions o = options(links, scheme, true);
    EstimatorWorkspace p0(r, o), p1(r, o), s0(r, o), s1(r, o);
    Configuration qa = Configuration::home(2), qb = Configuration::home(2);
    qa.alpha = {0.3, -1.1};
    qa.beta = {-0.02, -0.01};
    qb.alpha = {2.0, 0.4};
    qb.beta = {-0.005, 0.0};
    Wrench wa, wb, big, nan;
    wa.force = Vec3(0.05, -0.02, 0.01);
    wa.moment = Vec3(0.004, 0.006, -0.0005);
    wb.force = Vec3(-0.03, 0.04, -0.2);
    wb.moment = Vec3(-0.002, 0.005, 0.0003);
    big.force = Vec3(3.0, -2.0, 0.1);  // links turn past 0.1 rad (beyond strain: still walked)
    big.moment = Vec3(0.3, 0.25, 0.001);
    nan.force = Vec3(std::nan(""), 0, 0);
    Wrench huge;  // far beyond strain: turns past every polynomial at a few links
    huge.force = 10.0 * big.force;
    huge.moment = 10.0 * big.moment;
    Configuration bad = qa;
    bad.beta = {-0.01, -0.02};  // beta_1 > beta_2
    // A configuration with another segment count than qa (searched, then checked).
    Configuration other = qa;
    SegmentList la, lb;
    computeSegments(r, qa, la);
    for (double b2 = 0.0; b2 > -0.2; b2 -= 0.001) {
        other.beta = {b2 - 0.001, b2};
        computeSegments(r, other, lb);
        if (lb.count != la.count) break;
    }
    QVERIFY2(lb.count != la.count, "no configuration with another segment count found");

    const struct {
        const char* name;
        const Configuration& q0;
        const Wrench& w0;
        const Configuration& q1;
        const Wrench& w1;
    } cases[] = {{"typical", qa, wa, qb, wb},       {"one big", qa, big, qb, wb},
                 {"both big", qa, big, qb, big},    {"segment counts", qa, wa, other, wb},
                 {"huge", qa, huge, qb, wb},        {"non-finite", qa, nan, qb, wb},   {"invalid", bad, wa, qb, wb},
                 {"invalid second", qa, wa, bad, wb}};
    bool sawFallbackAngle = false;
    for (const auto& c : cases) {
        const auto pair = estimatePair(r, c.q0, c.w0, p0, c.q1, c.w1, p1);
        const EstimateResult a = estimate(r, c.q0, c.w0, s0);
        const EstimateResult b = estimate(r, c.q1, c.w1, s1);
        // Some link's angle past the vector polynomial's range: for z-y-x, one axis past 0.1 rad
        // (certain when |theta| > 0.1 sqrt 3); for midpoint2, |theta| / 4 past 0.3 rad.
        const double past = scheme == Scheme::Midpoint2 ? 1.2 : detail::kSmallAngle * std::sqrt(3.0);
        if (a.maxTurn > past || b.maxTurn > past) sawFallbackAngle = true;
        compareBitwise(pair[0], p0, a, s0);
        compareBitwise(pair[1], p1, b, s1);
        if (QTest::currentTestFailed()) QFAIL(c.name);
    }
    QVERIFY(sawFallbackAngle);  // the scalar route was exercised
}

QTEST_APPLESS_MAIN(TestEstimator)
#include "tst_estimator.moc"
