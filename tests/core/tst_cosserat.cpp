// The Cosserat-rod model (ctr/cosserat.h, Rucker, Jones & Webster 2010) against two reference
// solutions from independent solvers, analytic solutions, its own inverse, finite differences,
// and the torsionally rigid Algorithm 1.
#include <QtTest>

#include "qtest_ctr.h"  // QCOMPARE on ctrsense enums prints names (the toString trap)

#include <QFile>
#include <QJsonArray>
#include <QJsonDocument>
#include <QJsonObject>

#include <Eigen/Geometry>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <random>
#include <utility>
#include <vector>

#include "ctr/cosserat.h"
#include "ctr/estimator.h"
#include "ctr/simulator.h"
#include "test_robots.h"

// Heap allocations are counted in a window (solves must not allocate). Interposing malloc sees
// every allocation of the process, Eigen's (which calls std::malloc directly) and operator
// new's (libstdc++ implements it with malloc) alike. glibc exports its allocator as
// __libc_malloc & co., so the replacement only counts and forwards; free stays glibc's.
// Sanitizers bring their own allocator, which must not be bypassed (nor half replaced: Qt uses
// operator new variants that a partial replacement would pair with the wrong delete), so the
// asan and tsan builds skip the count; the dev build runs it.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__) || !defined(__GLIBC__)
#define CTR_TEST_SANITIZED 1  // or not glibc: no __libc_malloc to forward to
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || \
    __has_feature(memory_sanitizer)
#define CTR_TEST_SANITIZED 1
#endif
#endif

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
}  // namespace

#ifndef CTR_TEST_SANITIZED
namespace {
void countAllocation() {
    if (g_counting.load(std::memory_order_relaxed))
        g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace
extern "C" void* __libc_malloc(std::size_t size);
extern "C" void* __libc_calloc(std::size_t n, std::size_t size);
extern "C" void* __libc_realloc(void* p, std::size_t size);
extern "C" void* malloc(std::size_t size) {
    countAllocation();
    return __libc_malloc(size);
}
extern "C" void* calloc(std::size_t n, std::size_t size) {
    countAllocation();
    return __libc_calloc(n, size);
}
extern "C" void* realloc(void* p, std::size_t size) {
    countAllocation();
    return __libc_realloc(p, size);
}
#endif

using namespace ctr;

Q_DECLARE_METATYPE(ctr::InverseTorsion)
Q_DECLARE_METATYPE(ctr::Integrator)
Q_DECLARE_METATYPE(ctr::Vec3)

namespace {

constexpr double kPi = 3.14159265358979323846;

CosseratOptions options(int steps = 50, bool gravity = false) {
    CosseratOptions o;
    o.stepsPerSegment = steps;
    o.gravity = gravity;
    return o;
}

Configuration config(const Robot& r, std::initializer_list<double> alpha,
                     std::initializer_list<double> beta = {}) {
    Configuration q = Configuration::home(r.tubeCount());
    int i = 0;
    for (double a : alpha) q.alpha[i++] = a;
    i = 0;
    for (double b : beta) q.beta[i++] = b;
    return q;
}

/// A straight rod (zero curvature) of the paper's rod material.
Robot straightRod(double straight = 0.2, double curved = 0.1) {
    Tube t = test::paperInnerRod();
    t.straightLength = straight;
    t.curvedLength = curved;
    t.curvature = 0.0;
    return test::singleTubeRobot(t);
}

/// Exact planar arc from the origin along +z bending toward direction d (unit, in xy) with
/// curvature k, at arc length s.
Vec3 arc(double k, double s, const Vec3& d = Vec3::UnitX()) {
    if (k == 0.0) return {0, 0, s};
    return (1 - std::cos(k * s)) / k * d + Vec3(0, 0, std::sin(k * s) / k);
}

Mat3 rot(const Vec3& axis, double angle) {
    return Eigen::AngleAxisd(angle, axis).toRotationMatrix();
}

/// Largest distance between two solutions' nodes (same robot, configuration and mesh).
double maxNodeDistance(const CosseratSolution& a, const CosseratSolution& b) {
    if (a.count != b.count) return std::numeric_limits<double>::infinity();
    double e = 0;
    for (int i = 0; i < a.count; ++i) e = std::max(e, (a.p_B[i] - b.p_B[i]).norm());
    return e;
}

QJsonObject readReferenceCases() {
    // A copy of shared/reference/cosserat-cases.json inside the repository: the tests run from
    // a clean clone too, where ../shared may be absent.
    QFile f(QStringLiteral(CTRSENSE_SOURCE_DIR "/tests/data/cosserat-cases.json"));
    if (!f.open(QIODevice::ReadOnly)) return {};
    return QJsonDocument::fromJson(f.readAll()).object();
}

Vec3 vec3(const QJsonValue& v) {
    const QJsonArray a = v.toArray();
    return {a.at(0).toDouble(), a.at(1).toDouble(), a.at(2).toDouble()};
}

/// Two tubes with equal bending stiffness and curvature, fully overlapping (equal lengths).
Robot equalTwoTubeRobot() {
    Tube inner = test::paperInnerRod();
    Tube outer = test::paperOuterTube();
    outer.straightLength = inner.straightLength;
    outer.curvedLength = inner.curvedLength;
    outer.curvature = inner.curvature;
    outer.youngsModulus = inner.bendingStiffness() / outer.secondMoment();  // E2 I2 = E1 I1
    Robot r = test::paperTwoTubeRobot(false);
    r.tubes = {inner, outer};
    return r;
}

}  // namespace

class TestCosserat : public QObject {
    Q_OBJECT
private slots:
    void referenceCases_data();
    void referenceCases();
    void unloadedSingleTubeIsArc_data();
    void unloadedSingleTubeIsArc();
    void smallLoadCantilever();
    void pureTipMomentIsArc_data();
    void pureTipMomentIsArc();
    void antiAlignedEqualTubesStraighten();
    void unloadedTwoTubeTwists();
    void twistBehindTheBase();
    void roundTripForwardInverse_data();
    void roundTripForwardInverse();
    void torsionFreeTipWeighsMeasuredMz();
    void rk4ConvergesAtFourthOrder();
    void adaptiveMatchesFineRk4();
    void jacobianMatchesFiniteDifferences();
    void unconvergedIsReported();
    void pointForces();
    void gravityBaseForceIsWeight();
    void ninetyDegreesAgainstAlgorithm1_data();
    void ninetyDegreesAgainstAlgorithm1();
    void warmStart();
    void warmSolvesDoNotAllocate();
    void resampleAtFixedSpacing();
    void setupErrorsThrow();
    void solveErrorsGiveStatus();
    // Issue 8: converged is not enough.
    void largeLoadIsUnresolvedAtLowSteps();
    void normalLoadsStayConverged_data();
    void normalLoadsStayConverged();
    void resolutionEstimateMatchesFinerSolution_data();
    void resolutionEstimateMatchesFinerSolution();
    void branchPointIsNearSingular();
    void foldIsNearSingular();
    void deadlineStopsTheSolve();
    void statusesMapToEstimateStatuses();
    // The validity envelope (CONVENTIONS.md "Validity"): the bending strain.
    void strainOfPureTipMoment_data();
    void strainOfPureTipMoment();
    void strainAgreesWithAlgorithm1_data();
    void strainAgreesWithAlgorithm1();
    void largeLoadIsNeverConverged();
    void beyondStrainIsNoWarmStart();
    void simulatorTakesABeyondStrainTruth();
};

// ------------------------------------------------------------------------------------------------

void TestCosserat::referenceCases_data() {
    QTest::addColumn<int>("index");
    QTest::addColumn<Integrator>("integrator");
    QTest::newRow("a_Fmx0.05, RK4") << 0 << Integrator::Rk4;
    QTest::newRow("a_Fmx0.05, RK45") << 0 << Integrator::Rk45;
    QTest::newRow("b_d90_F0, RK4") << 1 << Integrator::Rk4;
    QTest::newRow("b_d90_F0, RK45") << 1 << Integrator::Rk45;
}

void TestCosserat::referenceCases() {
    QFETCH(int, index);
    QFETCH(Integrator, integrator);
    const QJsonObject all = readReferenceCases();
    QVERIFY2(!all.isEmpty(), "tests/data/cosserat-cases.json missing or not JSON");
    const QJsonObject c = all.value("cases").toArray().at(index).toObject();
    const std::string robotJson = QJsonDocument(c.value("robot").toObject()).toJson().toStdString();
    const Robot r = parseRobotJson(robotJson, "cosserat-cases.json");
    const QJsonArray alpha = c.value("configuration").toObject().value("alpha").toArray();
    const QJsonArray beta = c.value("configuration").toObject().value("beta").toArray();
    Configuration q = Configuration::home(r.tubeCount());
    for (int i = 0; i < r.tubeCount(); ++i) {
        q.alpha[i] = alpha.at(i).toDouble();
        q.beta[i] = beta.at(i).toDouble();
    }
    TipLoad load;
    load.force_B = vec3(c.value("tip_force"));

    CosseratOptions o = options(50, true);  // the files say gravity: off; honour the robot
    o.integrator = integrator;
    CosseratWorkspace ws(r, o);
    const CosseratSolution& sol = solveForward(r, q, load, ws);
    QVERIFY2(sol.converged, toString(sol.status));

    const QJsonObject e = c.value("expected").toObject();
    // The requirement: tip and backbone within 0.01 mm of the reference (1e-5 m). A tighter
    // guard pins this integrator's accuracy: at 50 RK4 steps per segment both cases lie within
    // 1e-9 m of the references (which agree with each other to 1e-9 m), so 2e-8 m leaves margin.
    constexpr double kSpecTolerance = 1e-5;
    constexpr double kTightTolerance = 2e-8;
    const double tipError = (sol.tipPose_B.p - vec3(e.value("tip_position"))).norm();
    const QJsonArray Rrow = e.value("tip_rotation_rowmajor").toArray();
    Mat3 Rref;
    for (int i = 0; i < 9; ++i) Rref(i / 3, i % 3) = Rrow.at(i).toDouble();
    // Frame error in rad (Frobenius norm / sqrt 2 for a small rotation): the same 2e-8 over
    // a lever of 1 m; measured 4e-9.
    const double rotError = (sol.tipPose_B.R - Rref).norm() / std::sqrt(2.0);

    Backbone samples;
    resampleCentreline(sol, 0.01, samples);
    const QJsonArray rows = e.value("backbone_every_10mm").toArray();
    QCOMPARE(samples.count, static_cast<int>(rows.size()));
    double backboneError = 0;
    for (int k = 0; k < samples.count; ++k) {
        const QJsonArray row = rows.at(k).toArray();
        QVERIFY(std::abs(samples.s[k] - row.at(0).toDouble()) < 1e-12);
        const Vec3 p(row.at(1).toDouble(), row.at(2).toDouble(), row.at(3).toDouble());
        backboneError = std::max(backboneError, (samples.p_B[k] - p).norm());
    }
    // Base wrench: the force is the sum of the loads (no weight here) up to rounding; the moment
    // p_tip x F moves by |F| times the tip error, so it gets |F| kTightTolerance, plus 1e-12 N·m
    // for the rounding of a zero moment (case b).
    const Vec3 fRef = vec3(e.value("base_force")), mRef = vec3(e.value("base_moment"));
    const double forceError = (sol.base_B.force - fRef).norm();
    const double momentError = (sol.base_B.moment - mRef).norm();
    qInfo(
        "tip %.2e m, frame %.2e rad, backbone %.2e m, base force %.1e N, moment %.1e N·m "
        "(%d iterations, %.3f ms)",
        tipError, rotError, backboneError, forceError, momentError, sol.iterations, sol.timeMs);
    QVERIFY(tipError < kSpecTolerance && backboneError < kSpecTolerance);
    QVERIFY(tipError < kTightTolerance);
    QVERIFY(backboneError < kTightTolerance);
    QVERIFY(rotError < kTightTolerance);
    QVERIFY(forceError < 1e-14);
    QVERIFY(momentError < load.force_B.norm() * kTightTolerance + 1e-12);
}

// ------------------------------------------------------------------------------------------------

void TestCosserat::unloadedSingleTubeIsArc_data() {
    QTest::addColumn<double>("alpha");
    QTest::addColumn<double>("beta");
    QTest::newRow("alpha 0") << 0.0 << 0.0;
    QTest::newRow("alpha 60 deg") << kPi / 3 << 0.0;
    QTest::newRow("alpha -135 deg, retracted 50 mm") << -0.75 * kPi << -0.05;
}

void TestCosserat::unloadedSingleTubeIsArc() {
    QFETCH(double, alpha);
    QFETCH(double, beta);
    const Tube t = test::paperInnerRod();
    const Robot r = test::singleTubeRobot(t);
    CosseratWorkspace ws(r, options());
    const CosseratSolution& sol = solveForward(r, config(r, {alpha}, {beta}), TipLoad{}, ws);
    QVERIFY(sol.converged);
    // No load: no moment anywhere, no torsion, and the centreline is the pre-curved shape: a
    // straight part up to beta + Ls, then an arc toward (cos alpha, sin alpha, 0) (CONVENTIONS).
    const Vec3 d(std::cos(alpha), std::sin(alpha), 0);
    const double sc = beta + t.straightLength;
    double dev = 0;
    for (int i = 0; i < sol.count; ++i) {
        const double s = sol.s[i];
        const Vec3 exact =
            s <= sc ? Vec3(0, 0, s) : Vec3(Vec3(0, 0, sc) + arc(t.curvature, s - sc, d));
        dev = std::max(dev, (sol.p_B[i] - exact).norm());
    }
    // RK4 on a rotation with kappa h = 0.031 (3 mm steps): the angle error per step is about
    // (kappa h)^5 / 120 = 2.5e-10 rad, 1.3e-8 rad over the 50 curved steps, i.e. ~1.2e-9 m at
    // the tip (measured). 5e-9 m leaves margin.
    QVERIFY2(dev < 5e-9, qPrintable(QString::number(dev)));
    QVERIFY(sol.base_B.force.norm() < 1e-15 && sol.base_B.moment.norm() < 1e-15);
    QVERIFY(std::abs(sol.baseTorsion[0]) < 1e-12);
    QVERIFY(std::abs(sol.baseAngle[0] - alpha) < 1e-12);
    // Unloaded: the tube takes its pre-curvature everywhere, u = u*, no bending strain.
    qInfo("unloaded strain ratio %.3g (eps %.3g)", sol.strainRatio, sol.strainRatio * t.maxStrain);
    QVERIFY2(sol.strainRatio * t.maxStrain < 1e-9, qPrintable(QString::number(sol.strainRatio)));
    QCOMPARE(sol.strainTube, 0);
}

void TestCosserat::smallLoadCantilever() {
    // A straight rod under a small tip force: Euler-Bernoulli delta = F L^3 / (3 EI). With
    // delta / L = 6e-3 the geometric nonlinearity changes delta by O((delta/L)^2) ~ 1e-4
    // relative; tolerance 1e-3 relative.
    const Robot r = straightRod();
    const double L = r.tubes[0].length(), EI = r.tubes[0].bendingStiffness();
    CosseratWorkspace ws(r, options());
    TipLoad load;
    load.force_B = Vec3(1e-3, 0, 0);
    const CosseratSolution& sol = solveForward(r, Configuration::home(1), load, ws);
    QVERIFY(sol.converged);
    const double expected = load.force_B.x() * L * L * L / (3 * EI);
    const double delta = sol.tipPose_B.p.x();
    qInfo("cantilever: delta %.6f mm, Euler-Bernoulli %.6f mm", delta * 1e3, expected * 1e3);
    QVERIFY(std::abs(delta / expected - 1) < 1e-3);
    QVERIFY(std::abs(sol.tipPose_B.p.y()) < 1e-15);
    // Base wrench: f0 = F, m0 = p_tip x F (CONVENTIONS.md "Base wrench"), exactly.
    QVERIFY((sol.base_B.force - load.force_B).norm() < 1e-15);
    QVERIFY((sol.base_B.moment - sol.tipPose_B.p.cross(load.force_B)).norm() < 1e-12 * 1e-3);
}

void TestCosserat::pureTipMomentIsArc_data() {
    QTest::addColumn<Vec3>("axis");
    QTest::newRow("about +y: toward +x") << Vec3(Vec3::UnitY());
    QTest::newRow("about +x: toward -y") << Vec3(Vec3::UnitX());
}

void TestCosserat::pureTipMomentIsArc() {
    QFETCH(Vec3, axis);
    const Robot r = straightRod();
    const double L = r.tubes[0].length();
    const double kappa = (kPi / 2) / L;  // a quarter circle
    TipLoad load;
    load.moment_B = kappa * r.tubes[0].bendingStiffness() * axis;
    CosseratWorkspace ws(r, options());
    const CosseratSolution& sol = solveForward(r, Configuration::home(1), load, ws);
    QVERIFY(sol.converged);
    const Vec3 d = axis.cross(Vec3::UnitZ());  // about y: toward +x; about x: toward -y
    double dev = 0;
    for (int i = 0; i < sol.count; ++i)
        dev = std::max(dev, (sol.p_B[i] - arc(kappa, sol.s[i], d)).norm());
    // The moment is constant in B and stays on the bending axis: an exact arc; RK4 error as in
    // unloadedSingleTubeIsArc (kappa h <= 0.021 here).
    QVERIFY2(dev < 5e-9, qPrintable(QString::number(dev)));
    QVERIFY((sol.tipPose_B.R - rot(axis, kPi / 2)).norm() < 5e-8);
    QVERIFY((sol.base_B.moment - load.moment_B).norm() < 1e-14);
}

void TestCosserat::antiAlignedEqualTubesStraighten() {
    // Equal E I and kappa, fully overlapping, at 180 deg: the curvatures cancel exactly, no
    // torsion arises (the bending is parallel to both pre-curvatures), the robot stays straight.
    const Robot r = equalTwoTubeRobot();
    CosseratWorkspace ws(r, options());
    const CosseratSolution& sol = solveForward(r, config(r, {0.3, 0.3 + kPi}), TipLoad{}, ws);
    QVERIFY(sol.converged);
    double dev = 0;
    for (int i = 0; i < sol.count; ++i)
        dev = std::max(dev, (sol.p_B[i] - Vec3(0, 0, sol.s[i])).norm());
    // Only rounding: sin(pi) is 1.2e-16, not 0.
    QVERIFY2(dev < 1e-12, qPrintable(QString::number(dev)));
    QVERIFY(std::abs(sol.baseTorsion[0]) < 1e-9 && std::abs(sol.baseTorsion[1]) < 1e-9);
}

void TestCosserat::unloadedTwoTubeTwists() {
    // The paper's robot, no load, outer tube turned 90 deg: the tubes' bending is shared, so
    // each curved tube is bent away from its own plane and twists (Rucker 2010, eq. of u_iz').
    const Robot r = test::paperTwoTubeRobot(false);
    CosseratWorkspace ws(r, options());
    const CosseratSolution& sol = solveForward(r, config(r, {0, kPi / 2}), TipLoad{}, ws);
    QVERIFY(sol.converged);
    const double GJ1 = r.tubes[0].torsionalStiffness(), GJ2 = r.tubes[1].torsionalStiffness();
    // No external load: base force and moment vanish (rounding only); in particular the base
    // torques of the two tubes cancel, G1 J1 u_1z(0) + G2 J2 u_2z(0) = m_z(0) = 0.
    QVERIFY(sol.base_B.force.norm() < 1e-15);
    QVERIFY(sol.base_B.moment.norm() < 1e-12);
    const double t1 = GJ1 * sol.baseTorsion[0], t2 = GJ2 * sol.baseTorsion[1];
    qInfo("base torques %.3e and %.3e N·m, torsions %.4f and %.4f 1/m", t1, t2, sol.baseTorsion[0],
          sol.baseTorsion[1]);
    QVERIFY(std::abs(t1) > 1e-4);  // a real twist, not rounding
    QVERIFY(std::abs(t1 + t2) < 1e-12);
    // The tubes' angles at their distal ends differ from those at the base: the outer tube's
    // relative angle at its end (s = 209.3 mm) is not 90 deg any more.
    int endOuter = 0;
    while (sol.s[endOuter] < r.tubes[1].length() - 1e-12) ++endOuter;
    const double relative = sol.angle[endOuter][1] - sol.angle[endOuter][0];
    qInfo("relative angle at the outer tube's end: %.3f deg", relative * 180 / kPi);
    QVERIFY(std::abs(relative - kPi / 2) > 5 * kPi / 180);
    // Torsion-free ends: the residual tolerance 1e-10 rad bounds G J u_z at an end to 1e-10 EI/L.
    QVERIFY(std::abs(sol.endTorsion[1]) < 1e-8 && std::abs(sol.endTorsion[0]) < 1e-8);
    QVERIFY(std::isnan(sol.torsion[sol.count - 1][1]));  // the outer tube ended before the tip
}

void TestCosserat::twistBehindTheBase() {
    // A straight tube retracted 100 mm, twisted by a pure torsional tip moment: the torsion
    // M / GJ is uniform over the whole tube, behind the base too, so the material frame at the
    // tip is turned by alpha + L M / GJ from B, while the angle at s = 0 is alpha - beta u_z.
    const Robot r = straightRod(0.25, 0.1);
    const double GJ = r.tubes[0].torsionalStiffness(), L = r.tubes[0].length();
    const double alpha = 0.4, beta = -0.1, Mz = 2e-3;
    TipLoad load;
    load.moment_B = Vec3(0, 0, Mz);
    CosseratWorkspace ws(r, options());
    const CosseratSolution& sol = solveForward(r, config(r, {alpha}, {beta}), load, ws);
    QVERIFY(sol.converged);
    QVERIFY(std::abs(sol.baseTorsion[0] - Mz / GJ) < 1e-12);
    QVERIFY(std::abs(sol.baseAngle[0] - (alpha - beta * Mz / GJ)) < 1e-12);
    // Tube 1's material frame is R_B Rot_z(psi_1).
    const Mat3 material = sol.tipPose_B.R * rot(Vec3::UnitZ(), sol.angle[sol.count - 1][0]);
    QVERIFY((material - rot(Vec3::UnitZ(), alpha + L * Mz / GJ)).norm() < 1e-12);
    QVERIFY((sol.tipPose_B.p - Vec3(0, 0, L + beta)).norm() < 1e-14);
}

// ------------------------------------------------------------------------------------------------

void TestCosserat::roundTripForwardInverse_data() {
    QTest::addColumn<int>("robot");  // 2: paper two-tube, 3: NiTi three-tube
    QTest::addColumn<bool>("gravity");
    QTest::addColumn<double>("relative");  // rotation of the outer tubes relative to tube 1
    QTest::addColumn<double>("retract");   // m, beta of the outer tube(s); tube 1 retracts half
    QTest::addColumn<Vec3>("force");
    QTest::addColumn<Vec3>("moment");
    QTest::addColumn<InverseTorsion>("mode");
    const Vec3 zero = Vec3::Zero();
    const auto mz = InverseTorsion::MeasuredMz, tf = InverseTorsion::TorsionFreeTip;
    QTest::newRow("2 tubes, lateral force")
        << 2 << false << kPi / 2 << 0.0 << Vec3(0.05, -0.02, 0.01) << zero << mz;
    QTest::newRow("2 tubes, gravity, retracted")
        << 2 << true << 2.0 << -0.03 << Vec3(-0.03, 0.04, -0.02) << zero << mz;
    QTest::newRow("2 tubes, tip moment with torsion")
        << 2 << true << 1.0 << -0.01 << Vec3(0.02, 0, 0) << Vec3(1e-3, -2e-3, 1.5e-3) << mz;
    QTest::newRow("2 tubes, torsion-free tip mode")
        << 2 << true << kPi / 2 << -0.02 << Vec3(0.05, -0.02, 0.01) << zero << tf;
    QTest::newRow("3 tubes NiTi, force")
        << 3 << true << 2.5 << -0.02 << Vec3(0.2, -0.1, 0.05) << zero << mz;
    QTest::newRow("3 tubes NiTi, torsion-free tip mode")
        << 3 << true << 2.5 << -0.02 << Vec3(0.2, -0.1, 0.05) << zero << tf;
}

void TestCosserat::roundTripForwardInverse() {
    QFETCH(int, robot);
    QFETCH(bool, gravity);
    QFETCH(double, relative);
    QFETCH(double, retract);
    QFETCH(Vec3, force);
    QFETCH(Vec3, moment);
    QFETCH(InverseTorsion, mode);
    const Robot r = robot == 2 ? test::paperTwoTubeRobot(true) : test::nitinolThreeTubeRobot();
    Configuration q = Configuration::home(r.tubeCount());
    q.alpha[0] = 0.2;
    q.beta[0] = 1.5 * retract;
    for (int i = 1; i < r.tubeCount(); ++i) {
        q.alpha[i] = 0.2 + i * relative;
        q.beta[i] = retract;
    }
    TipLoad load;
    load.force_B = force;
    load.moment_B = moment;
    CosseratOptions o = options(50, gravity);
    o.inverseTorsion = mode;
    CosseratWorkspace fws(r, o), iws(r, o);
    const CosseratSolution& fwd = solveForward(r, q, load, fws);
    QVERIFY2(fwd.converged, toString(fwd.status));
    const CosseratSolution& inv = solveInverse(r, q, fwd.base_B, iws);
    QVERIFY2(inv.converged, toString(inv.status));
    // The requirement: the same shape within 1e-6 m. Both solves run on the same mesh and
    // converge to 1e-10 rad, so in fact they agree to ~1e-11 m.
    const double dev = maxNodeDistance(fwd, inv);
    qInfo("round trip: max node distance %.2e m; inverse %d iterations, %.3f ms", dev,
          inv.iterations, inv.timeMs);
    QVERIFY(dev < 1e-6);
    QVERIFY(dev < 1e-9);
    // The inverse also recovers the tip load (1e-9 relative: the same convergence margin).
    const double scale = force.norm() + moment.norm() / 0.1;
    QVERIFY((inv.tip_B.force - force).norm() < 1e-9 * scale);
    QVERIFY((inv.tip_B.moment - moment).norm() < 1e-9 * scale);
    QCOMPARE(inv.tubesInFront, r.tubeCount());
}

void TestCosserat::torsionFreeTipWeighsMeasuredMz() {
    // A measured m_z off by 1 N·mm (sensor noise, tare drift) with a tip load that has no
    // torsional moment. MeasuredMz turns the error into a torsional tip moment; TorsionFreeTip
    // fits m_z and the torsion-free tip by least squares, and the smaller mzWeight, the closer
    // it follows the tip condition: the shape error falls with the weight (here the end
    // conditions pin the total base torque only weakly, so it takes small weights to matter).
    const Robot r = test::paperTwoTubeRobot(true);
    const Configuration q = config(r, {0, kPi / 2});
    TipLoad load;
    load.force_B = Vec3(0.05, -0.02, 0.0);
    CosseratWorkspace fws(r, options(50, true));
    const CosseratSolution& fwd = solveForward(r, q, load, fws);
    QVERIFY(fwd.converged);
    Wrench noisy = fwd.base_B;
    noisy.moment.z() += 1e-3;
    CosseratWorkspace mws(r, options(50, true));
    const double measured = maxNodeDistance(fwd, solveInverse(r, q, noisy, mws));
    double previous = std::numeric_limits<double>::infinity();
    for (double weight : {1.0, 0.1, 0.01, 0.001}) {
        CosseratOptions o = options(50, true);
        o.inverseTorsion = InverseTorsion::TorsionFreeTip;
        o.mzWeight = weight;
        CosseratWorkspace iws(r, o);
        const CosseratSolution& inv = solveInverse(r, q, noisy, iws);
        // Issue 8: the smaller the weight, the less the least-squares problem is determined
        // (the end conditions pin the total torque only weakly): its dimensionless Jacobian's
        // smallest singular value is 1.1, 0.14, 0.021 and 0.0088 for these weights, so at 0.001
        // the solution is reported NearSingular (singularTolerance 0.01). Its nodes remain.
        qInfo("weight %g: conditioning %.3g", weight, inv.conditioning);
        if (weight >= 0.01) {
            QVERIFY2(inv.converged, toString(inv.status));
        } else {
            QCOMPARE(inv.status, CosseratStatus::NearSingular);
            QVERIFY(inv.conditioning < o.singularTolerance && inv.conditioning > 1e-3);
            QVERIFY(inv.count > 0);
        }
        const double dev = maxNodeDistance(fwd, inv);
        qInfo("m_z off by 1 N·mm: MeasuredMz %.3f mm; TorsionFreeTip, weight %g: %.3f mm",
              measured * 1e3, weight, dev * 1e3);
        QVERIFY(dev < previous);
        previous = dev;
        // The fitted base m_z lies between the model's (consistent) value and the measurement.
        QVERIFY(inv.base_B.moment.z() > fwd.base_B.moment.z());
        QVERIFY(inv.base_B.moment.z() < noisy.moment.z() + 1e-12);
    }
    QVERIFY(previous < 0.6 * measured);
    // With a consistent m_z both modes are exact (roundTripForwardInverse); the weight then
    // does not matter.
}

// ------------------------------------------------------------------------------------------------

void TestCosserat::rk4ConvergesAtFourthOrder() {
    // The two-tube robot at 90 deg with a tip force and its own weight: twist, bending and
    // changing segments. The tip error against a 16x finer solution falls 2^4 = 16x per halving
    // of the step; [12, 20] allows for the next term of the error expansion.
    const Robot r = test::paperTwoTubeRobot(true);
    const Configuration q = config(r, {0, kPi / 2});
    TipLoad load;
    load.force_B = Vec3(0.05, 0.03, 0);
    auto tip = [&](int steps) {
        CosseratWorkspace ws(r, options(steps, true));
        const CosseratSolution& sol = solveForward(r, q, load, ws);
        return sol.converged ? sol.tipPose_B.p : Vec3::Constant(1e9);
    };
    const Vec3 fine = tip(320);
    double previous = 0;
    for (int steps : {5, 10, 20}) {
        const double e = (tip(steps) - fine).norm();
        qInfo("RK4, %d steps per segment: tip error %.3e m", steps, e);
        if (previous > 0) {
            const double ratio = previous / e;
            QVERIFY2(ratio > 12 && ratio < 20, qPrintable(QString::number(ratio)));
        }
        previous = e;
    }
    // And the default, 50 steps, is within 1e-8 m of it (reported accuracy).
    QVERIFY((tip(50) - fine).norm() < 1e-8);
}

void TestCosserat::adaptiveMatchesFineRk4() {
    const Robot r = test::nitinolThreeTubeRobot();
    const Configuration q = config(r, {0.1, 1.9, 4.0}, {-0.04, -0.02, -0.01});
    TipLoad load;
    load.force_B = Vec3(0.1, 0.2, -0.1);
    CosseratWorkspace fine(r, options(400, true));
    const CosseratSolution& ref = solveForward(r, q, load, fine);
    QVERIFY(ref.converged);
    CosseratOptions o = options(50, true);
    o.integrator = Integrator::Rk45;
    CosseratWorkspace ws(r, o);
    const CosseratSolution& sol = solveForward(r, q, load, ws);
    QVERIFY2(sol.converged, toString(sol.status));
    const double e = (sol.tipPose_B.p - ref.tipPose_B.p).norm();
    qInfo("RK45 (tolerances 1e-10): %d nodes, tip %.2e m from RK4 at 400 steps", sol.count, e);
    // Local errors of 1e-10 (scaled) over a few hundred steps: ~1e-9 of the length (0.35 m).
    QVERIFY(e < 1e-9);
    QVERIFY((sol.base_B.moment - ref.base_B.moment).norm() < 1e-9);
}

void TestCosserat::jacobianMatchesFiniteDifferences() {
    // The variational equations against central differences of the same discrete map. The
    // difference step 1e-6 (relative to each unknown's scale) leaves truncation ~1e-12 and
    // rounding ~1e-10 relative; the tolerance is 1e-6 of the largest entry.
    const Robot r = test::paperTwoTubeRobot(true);
    const Configuration q = config(r, {0.3, 2.0}, {-0.02, -0.01});
    TipLoad load;
    load.force_B = Vec3(0.04, -0.03, 0.02);
    load.moment_B = Vec3(1e-3, 0, 5e-4);
    load.pointForces = {{0.15, Vec3(0, 0.02, 0)}};
    CosseratWorkspace ws(r, options(20, true));
    Eigen::VectorXd x(4);
    x << 0.01, -0.015, 0.8, -0.3;
    Eigen::VectorXd r0;
    Eigen::MatrixXd J;
    QVERIFY(evaluateForwardShooting(r, q, load, x, ws, r0, J));
    QCOMPARE(J.rows(), 4);
    QCOMPARE(J.cols(), 4);
    Eigen::MatrixXd Jfd(4, 4);
    for (int k = 0; k < 4; ++k) {
        const double h = 1e-6 * (k < 2 ? 0.01 : 1.0);
        Eigen::VectorXd xp = x, xm = x, rp, rm;
        Eigen::MatrixXd unused;
        xp(k) += h;
        xm(k) -= h;
        QVERIFY(evaluateForwardShooting(r, q, load, xp, ws, rp, unused));
        QVERIFY(evaluateForwardShooting(r, q, load, xm, ws, rm, unused));
        Jfd.col(k) = (rp - rm) / (2 * h);
    }
    const double err = (J - Jfd).cwiseAbs().maxCoeff() / J.cwiseAbs().maxCoeff();
    qInfo("Jacobian vs central differences: %.2e relative", err);
    QVERIFY(err < 1e-6);
}

void TestCosserat::unconvergedIsReported() {
    const Robot r = test::paperTwoTubeRobot(true);
    const Configuration q = config(r, {0, kPi / 2});
    {
        // One Newton step from the cold guess cannot absorb a 1 N lateral load (tip deflection
        // of the order of the length).
        CosseratOptions o = options(50, true);
        o.maxIterations = 1;
        CosseratWorkspace ws(r, o);
        TipLoad load;
        load.force_B = Vec3(1.0, 0.5, 0);
        const CosseratSolution& sol = solveForward(r, q, load, ws);
        QVERIFY(!sol.converged);
        QCOMPARE(sol.status, CosseratStatus::NotConverged);
        QVERIFY(sol.residual > o.residualTolerance);
        QVERIFY(sol.count > 0);  // the best iterate is still there to look at
        // With the default budget it converges through the load continuation, to the solution
        // that a manual continuation (20 warm-started solves) reaches; 1e-9 m: both converged
        // to 1e-10 rad.
        CosseratWorkspace full(r, options(50, true)), manual(r, options(50, true));
        const CosseratSolution& a = solveForward(r, q, load, full);
        QVERIFY(a.converged);
        qInfo("1 N cold: %d iterations, %d integrations", a.iterations, a.integrations);
        TipLoad part;
        for (int k = 1; k <= 20; ++k) {
            part.force_B = load.force_B * (k / 20.0);
            QVERIFY(solveForward(r, q, part, manual).converged);
        }
        QVERIFY(maxNodeDistance(a, manual.solution) < 1e-9);
    }
    {
        // An absurd load: 1e6 N on a nylon rod.
        CosseratWorkspace ws(r, options(50, true));
        TipLoad load;
        load.force_B = Vec3(1e6, 0, 0);
        const CosseratSolution& sol = solveForward(r, q, load, ws);
        QVERIFY(!sol.converged);
        QVERIFY(sol.status != CosseratStatus::Converged);
        // Inverse with an absurd measured wrench.
        Wrench w;
        w.force = Vec3(1e6, 0, 0);
        w.moment = Vec3(0, 1e5, 0);
        QVERIFY(!solveInverse(r, q, w, ws).converged);
    }
}

void TestCosserat::pointForces() {
    const Robot r = test::paperTwoTubeRobot(false);
    const Configuration q = config(r, {0, 1.0}, {-0.01, 0});
    TipLoad load;
    load.force_B = Vec3(0.02, 0, 0.01);
    load.pointForces = {{0.25, Vec3(0, 0.03, 0)},
                        {0.1, Vec3(-0.01, 0.01, 0)},
                        {0.1093, Vec3(0.0, 0.0, -0.02)}};  // on the outer tube's transition
    CosseratWorkspace ws(r, options());
    const CosseratSolution& sol = solveForward(r, q, load, ws);
    QVERIFY(sol.converged);
    // Base force = sum of the loads, exactly (n(0) is the sum; no iteration involved).
    Vec3 sum = load.force_B;
    Vec3 moment = sol.tipPose_B.p.cross(load.force_B) + load.moment_B;
    for (const PointForce& f : load.pointForces) {
        sum += f.force_B;
        int k = 0;
        while (std::abs(sol.s[k] - f.s) > 1e-12) ++k;  // point forces are nodes
        moment += sol.p_B[k].cross(f.force_B);
        // n jumps by the point force across it (node k holds the proximal side).
        QVERIFY((sol.n_B[k] - sol.n_B[k + 1] - f.force_B).norm() < 1e-15);
    }
    QVERIFY((sol.base_B.force - sum).norm() < 1e-15);
    // Base moment = moment of every load about B's origin at the deformed positions: converged
    // to 1e-10 rad, i.e. moment errors ~1e-10 EI / L ~ 1e-12 N·m.
    QVERIFY2((sol.base_B.moment - moment).norm() < 1e-11,
             qPrintable(QString::number((sol.base_B.moment - moment).norm())));
    // A point force at the tip is the same as a tip force.
    TipLoad atTip, asTip;
    atTip.pointForces = {{r.tubes[0].length() - 0.01, Vec3(0.03, -0.02, 0)}};
    asTip.force_B = Vec3(0.03, -0.02, 0);
    CosseratWorkspace ws2(r, options());
    const Vec3 tipA = solveForward(r, q, atTip, ws).tipPose_B.p;
    const Vec3 tipB = solveForward(r, q, asTip, ws2).tipPose_B.p;
    // Both converged to 1e-10 rad: ~3e-11 m apart at most.
    QVERIFY((tipA - tipB).norm() < 1e-10);
}

void TestCosserat::gravityBaseForceIsWeight() {
    // Base pose tilted 90 deg about x: gravity acts along +y of B (g_B = R_WB^T g_W).
    Robot r = test::nitinolThreeTubeRobot();
    r.X_WB.R = rot(Vec3::UnitX(), kPi / 2);
    const Configuration q = config(r, {0.5, 2.0, 4.0}, {-0.05, -0.03, -0.02});
    CosseratWorkspace ws(r, options(50, true));
    const CosseratSolution& sol = solveForward(r, q, TipLoad{}, ws);
    QVERIFY(sol.converged);
    const Vec3 g_B = r.X_WB.R.transpose() * r.gravity_W;
    QVERIFY(std::abs(g_B.y() + 9.81) < 1e-12);
    double mass = 0;
    for (int i = 0; i < r.tubeCount(); ++i)
        mass += r.tubes[i].massPerLength() * (q.beta[i] + r.tubes[i].length());  // in front only
    QVERIFY((sol.base_B.force - mass * g_B).norm() < 1e-15 * mass * 9.81 * 10);
    // The base moment is the weight's moment about B's origin: integrate p x (rho A g) over the
    // nodes with Simpson's rule per interval (uniform steps, even count per segment).
    Vec3 m = Vec3::Zero();
    for (int i = 0; i + 2 < sol.count; i += 2) {
        if (sol.segment[i + 1] != sol.segment[i + 2]) continue;  // never: 50 steps per segment
        const double h = sol.s[i + 1] - sol.s[i];
        const Segment& sg = ws.segments.items[sol.segment[i + 1]];
        const Vec3 f = sg.massPerLength * g_B;
        m += h / 3 * (sol.p_B[i] + 4 * sol.p_B[i + 1] + sol.p_B[i + 2]).cross(f);
    }
    qInfo("base moment %.6e %.6e %.6e, Simpson %.6e %.6e %.6e", sol.base_B.moment.x(),
          sol.base_B.moment.y(), sol.base_B.moment.z(), m.x(), m.y(), m.z());
    // Simpson on 2 mm steps of a smooth curve: ~1e-10 relative.
    QVERIFY((sol.base_B.moment - m).norm() < 1e-8 * m.norm());
}

// ------------------------------------------------------------------------------------------------

void TestCosserat::ninetyDegreesAgainstAlgorithm1_data() {
    QTest::addColumn<double>("relativeDeg");
    QTest::newRow("0 deg") << 0.0;
    QTest::newRow("90 deg (issue: 31 mm, 9.5 %)") << 90.0;
    QTest::newRow("180 deg") << 180.0;
}

void TestCosserat::ninetyDegreesAgainstAlgorithm1() {
    // The figure from the issue: the paper's two-tube robot, no load (no gravity), the outer
    // tube turned against the inner one. Algorithm 1 with a zero base wrench is torsionally
    // rigid (no moment, no twist), the Cosserat model lets the tubes twist.
    QFETCH(double, relativeDeg);
    const Robot r = test::paperTwoTubeRobot(false);
    const Configuration q = config(r, {0, relativeDeg * kPi / 180});
    CosseratWorkspace ws(r, options());
    const CosseratSolution& sol = solveForward(r, q, TipLoad{}, ws);
    QVERIFY(sol.converged);
    EstimatorOptions eo;
    eo.gravity = false;
    EstimatorWorkspace ews(r, eo);
    QVERIFY(estimate(r, q, Wrench{}, ews).ok());
    const double length = ws.segments.tipArcLength();
    const double d = (sol.tipPose_B.p - ews.backbone.tip_B().p).norm();
    qInfo(
        "%.0f deg: Cosserat tip %.2f mm from Algorithm 1 (%.2f %% of the length); "
        "|base wrench| %.1e",
        relativeDeg, d * 1e3, 100 * d / length, sol.base_B.force.norm() + sol.base_B.moment.norm());
    // The base wrench is zero (rounding): a sensor sees nothing of the twist.
    QVERIFY(sol.base_B.force.norm() + sol.base_B.moment.norm() < 1e-12);
    if (relativeDeg == 90.0) {
        // The issue's figure, 31 mm (9.5 % of 328.8 mm), to its stated precision.
        QVERIFY2(std::abs(d - 31e-3) < 0.5e-3, qPrintable(QString::number(d)));
        QVERIFY(std::abs(100 * d / length - 9.5) < 0.05);
    } else {
        // Torsion-free cases: both models give the same piecewise arcs; what is left is
        // Algorithm 1's midpoint error at 50 links (0.006 mm on the single tube, CONVENTIONS).
        QVERIFY2(d < 0.02e-3, qPrintable(QString::number(d)));
    }
}

void TestCosserat::warmStart() {
    const Robot r = test::paperTwoTubeRobot(true);
    Configuration q = config(r, {0, kPi / 2});
    TipLoad load;
    load.force_B = Vec3(0.05, 0.02, 0);
    CosseratWorkspace ws(r, options(50, true));
    const int cold = solveForward(r, q, load, ws).iterations;
    // The same input again: the warm start is the solution, one integration confirms it and
    // one more (plain, steps halved) checks its resolution (issue 8).
    const CosseratSolution& again = solveForward(r, q, load, ws);
    QVERIFY(again.converged);
    QCOMPARE(again.iterations, 0);
    QCOMPARE(again.integrations, 2);
    // A small change of the configuration (1 deg): fewer iterations than cold.
    q.alpha[1] += kPi / 180;
    const CosseratSolution& next = solveForward(r, q, load, ws);
    QVERIFY(next.converged);
    qInfo("iterations: cold %d, warm after 1 deg %d", cold, next.iterations);
    QVERIFY(next.iterations < cold);
    // After clearWarmStart it is a cold solve again.
    ws.clearWarmStart();
    QCOMPARE(solveForward(r, q, load, ws).iterations, cold);
}

void TestCosserat::warmSolvesDoNotAllocate() {
#ifdef CTR_TEST_SANITIZED
    QSKIP("allocation counting needs glibc's plain allocator (sanitizer build or other libc)");
#endif
    // The counter must be able to fail: a std::vector and an Eigen vector.
    g_allocations = 0;
    g_counting = true;
    {
        std::vector<double> v(100);
        Eigen::VectorXd e(100);
        e.setZero();
        v[0] = e.sum();
    }
    g_counting = false;
    QVERIFY(g_allocations.load() >= 2);

    // Every kind of solve after the workspace is made: warm tracking (forward, both inverse
    // modes, RK4 and RK45), cold, and a cold start that needs the load continuation.
    const Robot r = test::paperTwoTubeRobot(true);
    Configuration q = config(r, {0, kPi / 2}, {-0.01, 0});
    TipLoad load;
    load.force_B = Vec3(0.05, 0.02, 0);
    load.pointForces = {{0.2, Vec3(0, 0.01, 0)}};
    TipLoad heavy;
    heavy.force_B = Vec3(1.0, 0.5, 0);  // needs the continuation from a cold start
    CosseratOptions o = options(50, true);
    CosseratWorkspace fws(r, o), iws(r, o);
    o.inverseTorsion = InverseTorsion::TorsionFreeTip;
    CosseratWorkspace lws(r, o);
    o.integrator = Integrator::Rk45;
    CosseratWorkspace aws(r, o);
    g_allocations = 0;
    g_counting = true;
    bool ok = solveForward(r, q, load, fws).converged;
    Wrench w = fws.solution.base_B;
    ok = ok && solveInverse(r, q, w, iws).converged;
    ok = ok && solveInverse(r, q, w, lws).converged;
    ok = ok && solveForward(r, q, load, aws).converged;
    for (int k = 0; k < 20; ++k) {
        q.alpha[1] += 0.01;
        load.force_B.y() += 1e-3;
        ok = ok && solveForward(r, q, load, fws).converged;
        w = fws.solution.base_B;
        ok = ok && solveInverse(r, q, w, iws).converged;
        ok = ok && solveInverse(r, q, w, lws).converged;
        ok = ok && solveForward(r, q, load, aws).converged;
    }
    fws.clearWarmStart();
    const CosseratSolution& hard = solveForward(r, q, heavy, fws);
    ok = ok && hard.converged;
    const int hardIterations = hard.iterations;
    g_counting = false;
    QVERIFY(ok);
    QVERIFY(hardIterations > 10);  // the continuation did run
    QCOMPARE(g_allocations.load(), 0L);
}

void TestCosserat::resampleAtFixedSpacing() {
    const Robot r = test::paperTwoTubeRobot(true);
    const Configuration q = config(r, {0, 1.2});
    TipLoad load;
    load.force_B = Vec3(0.03, 0, 0.02);
    CosseratWorkspace coarse(r, options(20, true)), fine(r, options(400, true));
    const CosseratSolution& a = solveForward(r, q, load, coarse);
    const CosseratSolution& b = solveForward(r, q, load, fine);
    QVERIFY(a.converged && b.converged);
    Backbone sa, sb;
    const int n = resampleCentreline(a, 1e-3, sa);
    QCOMPARE(resampleCentreline(b, 1e-3, sb), n);
    // 328.8 mm every 1 mm: 0, 1, ..., 328 mm and the tip.
    QCOMPARE(n, 330);
    QVERIFY(std::abs(sa.s[328] - 0.328) < 1e-15 && sa.s[329] == a.s[a.count - 1]);
    double e = 0, eR = 0;
    for (int k = 0; k < n; ++k) {
        e = std::max(e, (sa.p_B[k] - sb.p_B[k]).norm());
        eR = std::max(eR, (sa.R_B[k] - sb.R_B[k]).norm());
    }
    qInfo("resampled 20-step solution vs 400-step: %.2e m, frames %.2e", e, eR);
    // Hermite on ~5 mm node spacing: kappa^3 h^4 / 384 ~ 2e-9 m, plus the 20-step solution's own
    // RK4 error (~3e-9 m); geodesic frame interpolation is second order: (kappa h)^2 / 8 ~ 3e-4.
    QVERIFY(e < 2e-8);
    QVERIFY(eR < 1e-3);
    QCOMPARE(resampleCentreline(a, 0.0, sa), 0);
}

void TestCosserat::setupErrorsThrow() {
    const Robot r = test::paperTwoTubeRobot(true);
    auto throwsField = [&](const CosseratOptions& o, const char* field) {
        try {
            CosseratWorkspace ws(r, o);
        } catch (const CosseratWorkspace::OptionsError& e) {
            return e.field() == field && QString(e.what()).startsWith("CosseratOptions.");
        }
        return false;
    };
    CosseratOptions o;
    o.stepsPerSegment = 0;
    QVERIFY(throwsField(o, "stepsPerSegment"));
    o = {};
    o.maxIterations = 0;
    QVERIFY(throwsField(o, "maxIterations"));
    o = {};
    o.relTolerance = std::nan("");
    QVERIFY(throwsField(o, "relTolerance"));
    o = {};
    o.mzWeight = -1;
    QVERIFY(throwsField(o, "mzWeight"));
    o = {};
    o.resolutionTolerance = 0;
    QVERIFY(throwsField(o, "resolutionTolerance"));
    o.resolutionTolerance = std::nan("");
    QVERIFY(throwsField(o, "resolutionTolerance"));
    o = {};
    o.singularTolerance = -1;
    QVERIFY(throwsField(o, "singularTolerance"));
    o = {};
    o.resolutionTolerance = std::numeric_limits<double>::infinity();  // the check off
    o.singularTolerance = 0;
    QVERIFY(!throwsField(o, "resolutionTolerance") && !throwsField(o, "singularTolerance"));
    Robot bad = r;
    bad.tubes[0].outerDiameter = -1;
    QVERIFY_THROWS_EXCEPTION(RobotError, CosseratWorkspace(bad, CosseratOptions{}));
}

void TestCosserat::solveErrorsGiveStatus() {
    const Robot r = test::paperTwoTubeRobot(true);
    CosseratWorkspace ws(r, options());
    Configuration q = Configuration::home(2);
    q.beta[0] = 0.01;  // in front of the base
    const CosseratSolution& s1 = solveForward(r, q, TipLoad{}, ws);
    QCOMPARE(s1.status, CosseratStatus::InvalidConfiguration);
    QCOMPARE(s1.config.issue, ConfigIssue::BetaPositive);
    QVERIFY(!s1.converged && s1.count == 0);
    q = Configuration::home(2);
    TipLoad load;
    load.force_B.x() = std::nan("");
    QCOMPARE(solveForward(r, q, load, ws).status, CosseratStatus::NonFiniteInput);
    Wrench w;
    w.moment.y() = INFINITY;
    QCOMPARE(solveInverse(r, q, w, ws).status, CosseratStatus::NonFiniteInput);
    load = {};
    load.pointForces = {{0.0, Vec3(1, 0, 0)}};  // at the base: not on the robot
    QCOMPARE(solveForward(r, q, load, ws).status, CosseratStatus::InvalidLoad);
    load.pointForces = {{0.4, Vec3(1, 0, 0)}};  // beyond the tip
    QCOMPARE(solveForward(r, q, load, ws).status, CosseratStatus::InvalidLoad);
    load.pointForces.assign(9, PointForce{0.1, Vec3(0, 0, 0.01)});  // maxPointForces = 8
    QCOMPARE(solveForward(r, q, load, ws).status, CosseratStatus::InvalidLoad);
    QVERIFY(QString(toString(CosseratStatus::InvalidLoad)).contains("point force"));
    // A workspace for another robot.
    const Robot one = test::singleTubeRobot(test::paperInnerRod());
    QCOMPARE(solveForward(one, Configuration::home(1), TipLoad{}, ws).status,
             CosseratStatus::InvalidConfiguration);
}

// ------------------------------------------------------------------------------------------------
// Issue 8 ("Trustworthy results under bad input"): a solution is reported converged only when it
// is also resolved and well conditioned.

void TestCosserat::largeLoadIsUnresolvedAtLowSteps() {
    // The issue's case: estimate --wrench 1000,0,0,0,0,0 --model cosserat on the two-tube
    // robot, an absurd 1000 N on a nylon robot. At the default 50 steps Newton "converges" to
    // a shape whose tip moves 6.3 mm when the steps are halved; the tip changes with the step
    // count (-144.6 mm at 50, -150.5 at 100, -150.68 at 200 steps). Measured resolution: 6.3e-3,
    // 1.3e-3, 5.4e-5 m at 50, 100, 200 steps; 7.3e-7 m at 500, where it is Converged and
    // within 1e-6 m of the 5000-step solution.
    const Robot r = test::paperTwoTubeRobot(true);
    const Configuration q = Configuration::home(2);
    Wrench w;
    w.force = Vec3(1000, 0, 0);
    Vec3 tip500 = Vec3::Zero();
    for (int steps : {50, 100, 200, 500, 5000}) {
        CosseratOptions o = options(steps, true);
        o.strainCheck = false;  // the resolution alone here (largeLoadIsNeverConverged: strain)
        CosseratWorkspace ws(r, o);
        const CosseratSolution& sol = solveInverse(r, q, w, ws);
        qInfo("1000 N, %d steps: %s, resolution %.2e m, conditioning %.3g, tip x %.3f mm", steps,
              toString(sol.status), sol.resolution, sol.conditioning, sol.tipPose_B.p.x() * 1e3);
        if (steps <= 200) {
            QCOMPARE(sol.status, CosseratStatus::Unresolved);
            QVERIFY(!sol.converged);
            QVERIFY(sol.resolution > 5 * ws.options().resolutionTolerance);
            QVERIFY(sol.residual < ws.options().residualTolerance);  // Newton did converge
            QVERIFY(sol.count > 0);  // the shape is there to look at, flagged
            QCOMPARE(toEstimateStatus(sol.status), EstimateStatus::Unresolved);
        } else {
            QVERIFY2(sol.converged, toString(sol.status));
            QVERIFY(sol.resolution < 1e-6);
            if (steps == 500)
                tip500 = sol.tipPose_B.p;
            else
                QVERIFY((sol.tipPose_B.p - tip500).norm() < 1e-5);
        }
    }
    // Forward, 1000 N at the tip: at 100 and 200 steps a converged, unresolved solution (tip
    // moves 5.9 and 0.19 mm when the steps are halved). (At 500 steps and more the solutions
    // are resolved but not unique, the rod coiled differently at each step count: distinct
    // equilibria of the model with well-conditioned Jacobians, far beyond the tubes' strain
    // limit; neither of these checks is meant to catch that: the strain check is,
    // largeLoadIsNeverConverged.)
    for (int steps : {100, 200}) {
        CosseratWorkspace ws(r, options(steps, true));
        TipLoad load;
        load.force_B = w.force;
        const CosseratSolution& sol = solveForward(r, q, load, ws);
        qInfo("forward 1000 N, %d steps: %s, resolution %.2e m", steps, toString(sol.status),
              sol.resolution);
        QCOMPARE(sol.status, CosseratStatus::Unresolved);
        QVERIFY(sol.resolution > 1e-4);
    }
}

void TestCosserat::normalLoadsStayConverged_data() {
    QTest::addColumn<int>("robot");  // 1: the 140 mm single tube, 2: paper two-tube, 3: NiTi
    QTest::addColumn<double>("relativeDeg");
    QTest::addColumn<double>("grams");
    QTest::addColumn<Integrator>("integrator");
    QTest::newRow("two-tube, 90 deg, 25 g") << 2 << 90.0 << 25.0 << Integrator::Rk4;
    QTest::newRow("two-tube, 150 deg, 50 g") << 2 << 150.0 << 50.0 << Integrator::Rk4;
    QTest::newRow("two-tube, 90 deg, 50 g, RK45") << 2 << 90.0 << 50.0 << Integrator::Rk45;
    QTest::newRow("NiTi three-tube, 120 deg, 50 g") << 3 << 120.0 << 50.0 << Integrator::Rk4;
    QTest::newRow("single tube, 50 g") << 1 << 0.0 << 50.0 << Integrator::Rk4;
}

void TestCosserat::normalLoadsStayConverged() {
    // Example robots with a tip weight and their own weight at the default 50 steps: Converged,
    // the tip exactly where it is without the checks (they only look), resolution far below
    // its tolerance (over the example robots, every rotation, 0..50 g, at most 8e-9 m: header)
    // and conditioning far above its threshold (>= 0.036 away from a bifurcation).
    QFETCH(int, robot);
    QFETCH(double, relativeDeg);
    QFETCH(double, grams);
    QFETCH(Integrator, integrator);
    const Robot r = robot == 1   ? loadRobotFile(CTRSENSE_SOURCE_DIR
                                                 "/resources/robots/robot-paper-single-tube-140.json")
                    : robot == 2 ? test::paperTwoTubeRobot(true)
                                 : test::nitinolThreeTubeRobot();
    Configuration q = Configuration::home(r.tubeCount());
    for (int i = 1; i < r.tubeCount(); ++i) {
        q.alpha[i] = i * relativeDeg * kPi / 180;
        q.beta[i] = -0.01;
    }
    q.beta[0] = r.tubeCount() > 1 ? -0.015 : 0.0;
    TipLoad load;
    load.force_B = Vec3(0, 0.6, -0.8) * grams * 1e-3 * 9.81;
    CosseratOptions o = options(50, true);
    o.integrator = integrator;
    CosseratOptions off = o;
    off.resolutionTolerance = std::numeric_limits<double>::infinity();
    off.singularTolerance = 0;
    CosseratWorkspace ws(r, o), plain(r, off);
    const CosseratSolution& sol = solveForward(r, q, load, ws);
    const CosseratSolution& ref = solveForward(r, q, load, plain);
    qInfo("resolution %.2e m, conditioning %.3f", sol.resolution, sol.conditioning);
    QVERIFY2(sol.converged, toString(sol.status));
    QCOMPARE(toEstimateStatus(sol.status), EstimateStatus::Ok);
    QVERIFY(ref.converged && std::isnan(ref.resolution));
    QCOMPARE(sol.tipPose_B.p, ref.tipPose_B.p);  // bit for bit
    QCOMPARE(sol.iterations, ref.iterations);
    QCOMPARE(sol.integrations, ref.integrations + 1);  // the check's one plain integration
    QVERIFY(sol.resolution < 1e-8);
    QVERIFY(sol.conditioning > 0.03);
    // The inverse from its base wrench too.
    CosseratWorkspace iws(r, o);
    const CosseratSolution& inv = solveInverse(r, q, sol.base_B, iws);
    QVERIFY2(inv.converged, toString(inv.status));
    QVERIFY(inv.resolution < 1e-8);
    QVERIFY(!(inv.conditioning < 0.03));  // NaN for one tube: no unknowns
    // Below 10 steps the same loads are unresolved: the tip error grows as steps^-4.
    if (integrator == Integrator::Rk4 && robot != 3) {
        CosseratWorkspace coarse(r, options(3, true));
        const CosseratSolution& c = solveForward(r, q, load, coarse);
        qInfo("3 steps: %s, resolution %.2e m", toString(c.status), c.resolution);
        QCOMPARE(c.status, CosseratStatus::Unresolved);
    }
}

void TestCosserat::resolutionEstimateMatchesFinerSolution_data() {
    QTest::addColumn<int>("robot");  // 2: paper two-tube, 3: NiTi three-tube
    QTest::addColumn<double>("relativeDeg");
    QTest::addColumn<bool>("inverse");
    QTest::addColumn<double>("low");  // accepted ratio resolution / true tip error
    QTest::addColumn<double>("high");
    // The estimate integrates from the coarse solution's unknowns: for the inverse (only the
    // torsions unknown) it is 15/16 of the true error (measured 0.82 .. 1.08 over the example
    // robots); for the forward solve the finer solution's base moments move too, which the
    // estimate leaves out: measured 0.21 .. 2.6, the stated factor is 5.
    QTest::newRow("two-tube, 90 deg, forward") << 2 << 90.0 << false << 0.2 << 5.0;
    QTest::newRow("two-tube, 225 deg, forward") << 2 << 225.0 << false << 0.2 << 5.0;
    QTest::newRow("NiTi, 45 deg, forward") << 3 << 45.0 << false << 0.2 << 5.0;
    QTest::newRow("two-tube, 90 deg, inverse") << 2 << 90.0 << true << 0.8 << 1.25;
    QTest::newRow("NiTi, 45 deg, inverse") << 3 << 45.0 << true << 0.8 << 1.25;
}

void TestCosserat::resolutionEstimateMatchesFinerSolution() {
    QFETCH(int, robot);
    QFETCH(double, relativeDeg);
    QFETCH(bool, inverse);
    QFETCH(double, low);
    QFETCH(double, high);
    const Robot r = robot == 2 ? test::paperTwoTubeRobot(true) : test::nitinolThreeTubeRobot();
    Configuration q = Configuration::home(r.tubeCount());
    for (int i = 1; i < r.tubeCount(); ++i) {
        q.alpha[i] = i * relativeDeg * kPi / 180;
        q.beta[i] = -0.01;
    }
    q.beta[0] = -0.015;
    TipLoad load;
    load.force_B = Vec3(0.6, 0.8, 0) * 0.025 * 9.81;
    for (int steps : {5, 10, 20}) {
        CosseratWorkspace coarse(r, options(steps, true)), fine(r, options(10 * steps, true));
        const CosseratSolution* a = &solveForward(r, q, load, coarse);
        const CosseratSolution* b = &solveForward(r, q, load, fine);
        QVERIFY(a->converged && b->converged);
        if (inverse) {
            const Wrench w = a->base_B;
            a = &solveInverse(r, q, w, coarse);
            b = &solveInverse(r, q, w, fine);
            QVERIFY(a->converged && b->converged);
        }
        const double actual = (a->tipPose_B.p - b->tipPose_B.p).norm();
        const double ratio = a->resolution / actual;
        qInfo("%d steps: resolution %.3e m, tip - tip(10x finer) %.3e m, ratio %.3f", steps,
              a->resolution, actual, ratio);
        QVERIFY2(ratio > low && ratio < high, qPrintable(QString::number(ratio)));
    }
}

void TestCosserat::branchPointIsNearSingular() {
    // A real bifurcation: the two-tube robot retracted 30/20 mm, tubes at 180 deg, pointing up
    // and pushed along its axis by its own weight and a tip weight. Up to about 9.5 g the
    // symmetric, untwisted equilibrium is the robot's; there it branches (a pitchfork: two
    // twisted equilibria appear, the symmetric one becomes unstable: the robot snaps to one
    // side). The shooting Jacobian's smallest singular value falls linearly to zero at the
    // branch point (0.135 unloaded, 0.065 at 5 g, 0.0075 at 9 g, 0.0068 at 10 g).
    const Robot r = test::paperTwoTubeRobot(true);
    const Configuration q = config(r, {0, kPi}, {-0.03, -0.02});
    CosseratWorkspace ws(r, options(50, true));
    auto solveAt = [&](double grams) -> const CosseratSolution& {
        TipLoad load;
        load.force_B = Vec3(0, 0, -grams * 1e-3 * 9.81);
        return solveForward(r, q, load, ws);
    };
    double minCond = 1, atGrams = 0;
    for (double g = 8.0; g <= 11.0 + 1e-9; g += 0.1) {
        const CosseratSolution& sol = solveAt(g);
        QVERIFY(sol.residual < 1e-10);  // Newton converged each time
        if (sol.conditioning < minCond) {
            minCond = sol.conditioning;
            atGrams = g;
        }
        // Never Converged when the singular value is below the threshold, and vice versa.
        QCOMPARE(sol.status == CosseratStatus::NearSingular, sol.conditioning < 1e-2);
        QVERIFY(sol.status == CosseratStatus::NearSingular || sol.converged);
    }
    qInfo("smallest singular value %.2e at %.1f g", minCond, atGrams);
    QVERIFY(minCond < 1e-3);
    QVERIFY(atGrams > 9.0 && atGrams < 10.0);
    const CosseratSolution& at = solveAt(atGrams);
    QCOMPARE(at.status, CosseratStatus::NearSingular);
    QVERIFY(!at.converged && at.count > 0);
    QCOMPARE(toEstimateStatus(at.status), EstimateStatus::NearSingular);
    QVERIFY(at.resolution < 1e-8);  // resolved: the status is about the equilibrium, not the mesh
    // Away from it: converged.
    QVERIFY(solveAt(5.0).converged && ws.solution.conditioning > 0.05);
    QVERIFY(solveAt(15.0).converged && ws.solution.conditioning > 0.05);
}

void TestCosserat::foldIsNearSingular() {
    // A snap (a fold): the same robot with 20 g at the tip, the outer tube turned from 186 deg
    // toward 189 deg in 0.01 deg steps, each solve warm started from the last (as a stream of
    // samples does). The branch ends at a fold near 188.81 deg, where the robot snaps to the
    // mirrored equilibrium (tip y from +47 mm to -94 mm). The singular value falls as the
    // square root of the distance to the fold (0.11 at 186, 0.025 at 188.7 deg), so the last
    // solves before the snap are NearSingular; those 0.5 deg and more before it are Converged.
    const Robot r = test::paperTwoTubeRobot(true);
    TipLoad load;
    load.force_B = Vec3(0, 0, -0.020 * 9.81);
    CosseratWorkspace ws(r, options(50, true));
    double snapDeg = 0, lastBeforeSnap = 1;
    int nearSingular = 0;
    std::vector<std::pair<double, bool>> history;  // angle, converged
    double previousY = 0;
    for (int k = 0; k <= 300; ++k) {
        const double deg = 186.0 + 0.01 * k;
        const CosseratSolution& sol =
            solveForward(r, config(r, {0, deg * kPi / 180}, {-0.03, -0.02}), load, ws);
        QVERIFY(sol.residual < 1e-10);
        const double y = sol.tipPose_B.p.y();
        if (k > 0 && previousY > 0 && y < 0) {
            snapDeg = deg;
            break;
        }
        previousY = y;
        lastBeforeSnap = sol.conditioning;
        if (sol.status == CosseratStatus::NearSingular) ++nearSingular;
        history.emplace_back(deg, sol.converged);
    }
    qInfo("snap at %.2f deg; %d solves NearSingular before it, the last at conditioning %.2e",
          snapDeg, nearSingular, lastBeforeSnap);
    QVERIFY(snapDeg > 188.5 && snapDeg < 189.0);
    QVERIFY(nearSingular >= 1);
    QVERIFY(lastBeforeSnap < 1e-2);
    for (const auto& [deg, converged] : history)
        if (deg < snapDeg - 0.5) QVERIFY(converged);
}

void TestCosserat::deadlineStopsTheSolve() {
    const Robot r = test::paperTwoTubeRobot(true);
    const Configuration q = config(r, {0, kPi / 2});
    TipLoad load;
    load.force_B = Vec3(0.05, 0, 0);
    // A deadline already passed: no integration at all, no shape.
    CosseratOptions o = options(50, true);
    o.deadline = std::chrono::steady_clock::now();
    CosseratWorkspace ws(r, o);
    const CosseratSolution& sol = solveForward(r, q, load, ws);
    QCOMPARE(sol.status, CosseratStatus::TimedOut);
    QVERIFY(!sol.converged && sol.count == 0);
    QCOMPARE(sol.integrations, 0);
    QCOMPARE(toEstimateStatus(sol.status), EstimateStatus::NotConverged);
    QCOMPARE(solveInverse(r, q, Wrench{}, ws).status, CosseratStatus::TimedOut);
    // Lifted: the same workspace solves.
    ws.setDeadline(std::chrono::steady_clock::time_point::max());
    QVERIFY(solveForward(r, q, load, ws).converged);
    // A heavy solve (1000 N, 2000 steps: about 200 integrations and 1 s cold) with 5 ms left
    // stops within one integration of the deadline (one takes ~4 ms; 200 ms allows for a
    // loaded machine).
    CosseratWorkspace heavy(r, options(2000, true));
    load.force_B = Vec3(1000, 0, 0);
    heavy.setDeadline(std::chrono::steady_clock::now() + std::chrono::milliseconds(5));
    const CosseratSolution& h = solveForward(r, Configuration::home(2), load, heavy);
    qInfo("heavy solve stopped after %.1f ms, %d integrations", h.timeMs, h.integrations);
    QCOMPARE(h.status, CosseratStatus::TimedOut);
    QVERIFY(h.timeMs < 200);
}

void TestCosserat::statusesMapToEstimateStatuses() {
    // One mapping for the CLI and the GUI (cosserat.h).
    const std::pair<CosseratStatus, EstimateStatus> map[] = {
        {CosseratStatus::Converged, EstimateStatus::Ok},
        {CosseratStatus::NotConverged, EstimateStatus::NotConverged},
        {CosseratStatus::TooManySteps, EstimateStatus::NotConverged},
        {CosseratStatus::TimedOut, EstimateStatus::NotConverged},
        {CosseratStatus::Unresolved, EstimateStatus::Unresolved},
        {CosseratStatus::NearSingular, EstimateStatus::NearSingular},
        {CosseratStatus::BeyondStrain, EstimateStatus::BeyondStrain},
        {CosseratStatus::InvalidConfiguration, EstimateStatus::InvalidConfiguration},
        {CosseratStatus::InvalidLoad, EstimateStatus::InvalidConfiguration},
        {CosseratStatus::NonFiniteInput, EstimateStatus::NonFiniteWrench},
        {CosseratStatus::NonFiniteResult, EstimateStatus::NonFiniteResult},
    };
    for (const auto& [c, e] : map) {
        QCOMPARE(toEstimateStatus(c), e);
        QVERIFY(QString(toString(c)) != "unknown");
    }
    QCOMPARE(QString(statusWord(toEstimateStatus(CosseratStatus::Unresolved))), "unresolved");
    QCOMPARE(QString(statusWord(toEstimateStatus(CosseratStatus::NearSingular))), "near_singular");
    QCOMPARE(QString(statusWord(toEstimateStatus(CosseratStatus::BeyondStrain))), "beyond_strain");
}

void TestCosserat::strainOfPureTipMoment_data() {
    QTest::addColumn<double>("curvature");  // 1/m, on the 100 mm distal part
    QTest::addColumn<double>("alpha");
    QTest::addColumn<double>("ratio");  // the moment as a fraction of the strain limit's
    QTest::newRow("straight, half the limit") << 0.0 << 0.0 << 0.5;
    QTest::newRow("straight, 1.5 x the limit") << 0.0 << 0.0 << 1.5;
    QTest::newRow("pre-curved, 60 deg, bending on") << 10.47 << kPi / 3 << 0.7;
    QTest::newRow("pre-curved, 60 deg, unbending, 1.2 x") << 10.47 << kPi / 3 << -1.2;
}

void TestCosserat::strainOfPureTipMoment() {
    // One tube under a pure tip moment M about its bending axis a = (-sin alpha, cos alpha, 0)
    // (the axis of its pre-curvature u*, CONVENTIONS.md): the moment is constant in B and
    // stays on a, so u = u* + M / EI a all along the tube (u* = 0 on the straight part) and
    // the strain is the same everywhere, eps = r |u - u*| = r |M| / EI. M is chosen as
    // ratio * max_strain EI / r: strainRatio = |ratio| by hand. max_strain 1 % keeps the
    // bending (at most 1.5 x 7.1 1/m over 0.3 m) within what 50 steps resolve.
    QFETCH(double, curvature);
    QFETCH(double, alpha);
    QFETCH(double, ratio);
    Robot r = straightRod();
    r.tubes[0].curvature = curvature;
    r.tubes[0].maxStrain = 0.01;
    const Tube& t = r.tubes[0];
    const double EI = t.bendingStiffness(), radius = 0.5 * t.outerDiameter;
    const Vec3 a(-std::sin(alpha), std::cos(alpha), 0);
    TipLoad load;
    load.moment_B = ratio * t.maxStrain * EI / radius * a;
    CosseratWorkspace ws(r, options());
    const CosseratSolution& sol = solveForward(r, config(r, {alpha}), load, ws);
    const double eps = sol.strainRatio * t.maxStrain;
    const double handEps = radius * load.moment_B.norm() / EI;
    qInfo(
        "M = %.4g N·m: strain %.12g %% (by hand %.12g %%, %.1e relative), ratio %.12g at "
        "s = %.1f mm: %s",
        load.moment_B.norm(), 100 * eps, 100 * handEps, eps / handEps - 1, sol.strainRatio,
        sol.strainS * 1e3, toString(sol.status));
    QVERIFY2(std::abs(eps / handEps - 1) < 1e-9, qPrintable(QString::number(eps / handEps - 1)));
    QCOMPARE(sol.strainTube, 0);
    QVERIFY(sol.strainS >= 0 && sol.strainS <= ws.segments.tipArcLength() + 1e-12);
    QVERIFY(sol.resolution < 1e-7);
    if (std::abs(ratio) < 1) {
        QVERIFY2(sol.converged, toString(sol.status));
        QCOMPARE(toEstimateStatus(sol.status), EstimateStatus::Ok);
    } else {
        // Converged and resolved, past the limit: flagged, the shape kept for diagnostics.
        QCOMPARE(sol.status, CosseratStatus::BeyondStrain);
        QVERIFY(!sol.converged);
        QVERIFY(sol.residual < ws.options().residualTolerance);
        QVERIFY(sol.count > 0);
        QCOMPARE(toEstimateStatus(sol.status), EstimateStatus::BeyondStrain);
        // The check can be turned off: the same shape, Converged, no strain.
        CosseratOptions off = options();
        off.strainCheck = false;
        CosseratWorkspace ows(r, off);
        const CosseratSolution& o = solveForward(r, config(r, {alpha}), load, ows);
        QVERIFY(o.converged && std::isnan(o.strainRatio) && o.strainTube == -1);
        QCOMPARE(o.tipPose_B.p, ws.solution.tipPose_B.p);
    }
}

void TestCosserat::strainAgreesWithAlgorithm1_data() {
    QTest::addColumn<double>("relativeDeg");
    QTest::addColumn<double>("grams");
    QTest::newRow("0 deg, 30 g") << 0.0 << 30.0;
    QTest::newRow("180 deg, 30 g") << 180.0 << 30.0;
    QTest::newRow("0 deg, 80 g") << 0.0 << 80.0;
}

void TestCosserat::strainAgreesWithAlgorithm1() {
    // The same validity rule in both models (CONVENTIONS.md "Validity"): the paper's two-tube
    // robot with its weight and a tip load in the plane of its curvature (planar, so no
    // torsion: both models describe the same shape); Algorithm 1 estimates from the Cosserat
    // solution's base wrench. Their largest strain ratio, tube and place agree up to the
    // discretisations: the Cosserat model evaluates its nodes and both sides of each break
    // point, Algorithm 1 its links (50 per segment, midpoint2), so where the maximum sits at a
    // break point (the outer tube's curved part starting at 99.3 mm) Algorithm 1 has it one
    // link (1.2 mm) further on. Measured 3.1e-5 .. 8.8e-4 relative; tolerance 2e-3.
    QFETCH(double, relativeDeg);
    QFETCH(double, grams);
    const Robot r = test::paperTwoTubeRobot(true);
    Configuration q = config(r, {0, relativeDeg * kPi / 180}, {-0.02, -0.01});
    TipLoad load;
    load.force_B = Vec3(0.6, 0, -0.8) * grams * 1e-3 * 9.81;
    CosseratWorkspace ws(r, options(50, true));
    const CosseratSolution& sol = solveForward(r, q, load, ws);
    QVERIFY2(sol.converged, toString(sol.status));
    QVERIFY(std::abs(sol.baseTorsion[0]) + std::abs(sol.baseTorsion[1]) < 1e-9);  // planar
    EstimatorWorkspace ews(r, EstimatorOptions{});
    const EstimateResult e = estimate(r, q, sol.base_B, ews);
    const double rel = std::abs(sol.strainRatio / e.strainRatio - 1);
    qInfo(
        "strain ratio: Cosserat %.6f (tube %d, s = %.2f mm), Algorithm 1 %.6f (tube %d, "
        "s = %.2f mm): %.2e relative",
        sol.strainRatio, sol.strainTube + 1, sol.strainS * 1e3, e.strainRatio, e.strainTube + 1,
        e.strainS * 1e3, rel);
    QVERIFY(sol.strainRatio > 0.1 && sol.strainRatio < 1);  // a real load, inside the limit
    QVERIFY2(rel < 2e-3, qPrintable(QString::number(rel)));
    QCOMPARE(sol.strainTube, e.strainTube);
    QVERIFY(std::abs(sol.strainS - e.strainS) < 0.0025);  // within one link
}

void TestCosserat::largeLoadIsNeverConverged() {
    // The issue: 1000 N on the two-tube robot (estimate --wrench 1000,0,0,0,0,0 --model
    // cosserat; simulate --tip-force 1000,0,0). Where the solutions are resolved (500 steps
    // and more) they are distinct, well-conditioned equilibria of the model far past the
    // tubes' strain limit: BeyondStrain. Below, Unresolved (or, forward at 50 steps, no
    // solution). Never Converged, at any step count.
    const Robot r = test::paperTwoTubeRobot(true);
    const Configuration q = Configuration::home(2);
    for (bool forward : {false, true}) {
        for (int steps : {50, 100, 200, 500, 1000, 2000, 5000}) {
            CosseratWorkspace ws(r, options(steps, true));
            Wrench w;
            w.force = Vec3(1000, 0, 0);
            TipLoad load;
            load.force_B = w.force;
            const CosseratSolution& sol =
                forward ? solveForward(r, q, load, ws) : solveInverse(r, q, w, ws);
            qInfo(
                "%s 1000 N, %d steps: %s, resolution %.2e m, conditioning %.3g, strain ratio "
                "%.3g (tube %d, s = %.1f mm)",
                forward ? "forward" : "inverse", steps, toString(sol.status), sol.resolution,
                sol.conditioning, sol.strainRatio, sol.strainTube + 1, sol.strainS * 1e3);
            QVERIFY(!sol.converged);
            QVERIFY(sol.status != CosseratStatus::Converged);
            QVERIFY(toEstimateStatus(sol.status) != EstimateStatus::Ok);
            if (steps >= 500) {
                QCOMPARE(sol.status, CosseratStatus::BeyondStrain);
                QVERIFY(sol.resolution < ws.options().resolutionTolerance);
                QVERIFY(sol.strainRatio > 10);
                QCOMPARE(toEstimateStatus(sol.status), EstimateStatus::BeyondStrain);
            } else {
                QVERIFY2(sol.status == CosseratStatus::Unresolved ||
                             (forward && sol.status == CosseratStatus::NotConverged),
                         toString(sol.status));
                QVERIFY(std::isnan(sol.strainRatio));  // not resolved: no strain
            }
        }
    }
}

void TestCosserat::beyondStrainIsNoWarmStart() {
    // A BeyondStrain solution, like an Unresolved one, is not kept as the next warm start: the
    // same input again starts cold (the same Newton work), where a kept one would be confirmed
    // by a single integration. The forward 1000 N case at 500 steps (a cold start needs the
    // load continuation).
    const Robot r = test::paperTwoTubeRobot(true);
    const Configuration q = Configuration::home(2);
    TipLoad load;
    load.force_B = Vec3(1000, 0, 0);
    CosseratOptions o = options(500, true);
    CosseratWorkspace ws(r, o);
    const CosseratSolution& first = solveForward(r, q, load, ws);
    QCOMPARE(first.status, CosseratStatus::BeyondStrain);
    const int its = first.iterations, ints = first.integrations;
    QVERIFY(its > 10);
    const CosseratSolution& again = solveForward(r, q, load, ws);
    QCOMPARE(again.status, CosseratStatus::BeyondStrain);
    QCOMPARE(again.iterations, its);
    QCOMPARE(again.integrations, ints);
    o.strainCheck = false;  // Converged: kept
    CosseratWorkspace kept(r, o);
    QVERIFY(solveForward(r, q, load, kept).converged);
    QCOMPARE(solveForward(r, q, load, kept).iterations, 0);
}

void TestCosserat::simulatorTakesABeyondStrainTruth() {
    // The simulator is the physics, not an estimator: a simulated robot bent past its strain
    // limit is still the model's answer (simulator.cpp), so it produces samples; the estimator
    // downstream flags them (Algorithm 1 on the sample: BeyondStrain too).
    const Robot r = test::paperTwoTubeRobot(true);
    SimulatorOptions o;
    o.model.stepsPerSegment = 500;
    RobotSimulator sim(r, SimulationScript::constant(Configuration::home(2), Vec3(1000, 0, 0)), o);
    WrenchSample w;
    QVERIFY(sim.nextWrench(w));
    QCOMPARE(sim.lastStatus(), CosseratStatus::BeyondStrain);
    EstimatorWorkspace ews(r, EstimatorOptions{});
    const EstimateResult e = estimateFromSensor(r, Configuration::home(2), w.raw_S, ews);
    qInfo("simulated 1000 N: Algorithm 1 %s, strain ratio %.3g", statusWord(e.status),
          e.strainRatio);
    QCOMPARE(e.status, EstimateStatus::BeyondStrain);
}

QTEST_APPLESS_MAIN(TestCosserat)
#include "tst_cosserat.moc"
