// Segmentation into piecewise-constant segments (paper eq. 5-6 and 8; CONVENTIONS.md "Segments").
#include <QtTest>

#include <cmath>

#include "ctr/segments.h"
#include "test_robots.h"

using namespace ctr;

class TestSegments : public QObject {
    Q_OBJECT
private slots:
    void twoTubeFullyExtended();
    void twoTubeRetracted();
    void coincidentBreakPointsMerge();
    void precurvatureConvention();
    void threeTubeBreakPointsAndMass();
    void invalidConfigurationGivesNoSegments();
};

namespace {
constexpr double kTol = 1e-12;  // exact arithmetic up to rounding
}

void TestSegments::twoTubeFullyExtended() {
    const Robot r = test::paperTwoTubeRobot();
    Configuration q = Configuration::home(2);
    q.alpha = {0.3, -1.1};
    SegmentList segs;
    QVERIFY(computeSegments(r, q, segs).ok());
    // Break points: 0, outer straight end 0.1093, inner straight end 0.1788, outer end 0.2093,
    // tip 0.3288.
    const double expected[] = {0.0, 0.1093, 0.1788, 0.2093, 0.3288};
    QCOMPARE(segs.count, 4);
    for (int j = 0; j < 4; ++j) {
        QVERIFY(std::abs(segs.items[j].sBegin - expected[j]) < kTol);
        QVERIFY(std::abs(segs.items[j].sEnd - expected[j + 1]) < kTol);
    }
    const Tube& t1 = r.tubes[0];
    const Tube& t2 = r.tubes[1];
    const double ei1 = t1.bendingStiffness(), ei2 = t2.bendingStiffness();
    // Segment 0: both straight. Segment 1: outer curved only. Segment 2: both curved.
    // Segment 3: inner alone, curved.
    QCOMPARE(segs.items[0].present, 3u);
    QCOMPARE(segs.items[0].curved, 0u);
    QVERIFY(segs.items[0].u.norm() < kTol);
    QCOMPARE(segs.items[1].curved, 2u);
    const Vec3 u1 = (ei2 * t2.curvature * Vec3(-std::sin(-1.1), std::cos(-1.1), 0)) / (ei1 + ei2);
    QVERIFY((segs.items[1].u - u1).norm() < kTol);
    QCOMPARE(segs.items[2].curved, 3u);
    const Vec3 u2 = (ei1 * t1.curvature * Vec3(-std::sin(0.3), std::cos(0.3), 0) +
                     ei2 * t2.curvature * Vec3(-std::sin(-1.1), std::cos(-1.1), 0)) /
                    (ei1 + ei2);
    QVERIFY((segs.items[2].u - u2).norm() < kTol);
    QCOMPARE(segs.items[3].present, 1u);
    QVERIFY(std::abs(segs.items[3].EI - ei1) < kTol * ei1);
    QVERIFY(std::abs(segs.items[3].u.norm() - t1.curvature) < kTol);
    // Combined stiffness and mass (eq. 8 as mass per metre).
    QVERIFY(std::abs(segs.items[0].EI - (ei1 + ei2)) < kTol * ei1);
    QVERIFY(std::abs(segs.items[0].GJ - (t1.torsionalStiffness() + t2.torsionalStiffness())) <
            kTol * ei1);
    QVERIFY(std::abs(segs.items[0].massPerLength - (t1.massPerLength() + t2.massPerLength())) <
            kTol);
    QVERIFY(std::abs(segs.tipArcLength() - 0.3288) < kTol);
}

void TestSegments::twoTubeRetracted() {
    const Robot r = test::paperTwoTubeRobot();
    Configuration q = Configuration::home(2);
    // Both pulled back 150 mm: the inner tube's straight part ends at 0.0288, the outer tube's
    // curved part starts behind the base (-0.0407) and ends at 0.0593; the tip is at 0.1788.
    q.beta = {-0.15, -0.15};
    SegmentList segs;
    QVERIFY(computeSegments(r, q, segs).ok());
    QCOMPARE(segs.count, 3);
    QVERIFY(std::abs(segs.items[0].sEnd - 0.0288) < kTol);
    QCOMPARE(segs.items[0].present, 3u);
    QCOMPARE(segs.items[0].curved, 2u);
    QVERIFY(std::abs(segs.items[1].sEnd - 0.0593) < kTol);
    QCOMPARE(segs.items[1].curved, 3u);
    QCOMPARE(segs.items[2].present, 1u);
    QCOMPARE(segs.items[2].curved, 1u);
    QVERIFY(std::abs(segs.tipArcLength() - 0.1788) < kTol);
}

void TestSegments::coincidentBreakPointsMerge() {
    Tube a = test::paperInnerRod();
    Tube b = test::paperOuterTube();
    b.straightLength = a.straightLength;  // both transitions at the same arc length
    b.curvedLength = a.curvedLength;
    Robot r;
    r.name = "coincident";
    r.tubes = {a, b};
    SegmentList segs;
    QVERIFY(computeSegments(r, Configuration::home(2), segs).ok());
    QCOMPARE(segs.count, 2);  // tip and outer end coincide, transitions coincide
    QCOMPARE(segs.items[1].curved, 3u);
}

void TestSegments::precurvatureConvention() {
    // At alpha = 0 a tube bends toward +x: u* about +y. At alpha it bends toward
    // (cos alpha, sin alpha, 0), so u* = kappa (-sin alpha, cos alpha, 0) is perpendicular to it.
    const Tube t = test::paperInnerRod();
    QVERIFY((precurvature(t, 0.0) - Vec3(0, t.curvature, 0)).norm() < kTol);
    for (double alpha : {0.4, 1.7, -2.9}) {
        const Vec3 u = precurvature(t, alpha);
        const Vec3 bendDir(std::cos(alpha), std::sin(alpha), 0);
        // e_z x bend direction is the rotation axis that turns z toward the bend direction.
        QVERIFY((u - t.curvature * Vec3::UnitZ().cross(bendDir)).norm() < kTol);
    }
}

void TestSegments::threeTubeBreakPointsAndMass() {
    const Robot r = test::nitinolThreeTubeRobot();
    Configuration q = Configuration::home(3);
    q.beta = {-0.04, -0.03, -0.01};
    SegmentList segs;
    QVERIFY(computeSegments(r, q, segs).ok());
    // Ends: inner 0.26 (straight) 0.31 (tip); middle 0.17, 0.24; outer 0.12, 0.18.
    const double expected[] = {0.0, 0.12, 0.17, 0.18, 0.24, 0.26, 0.31};
    QCOMPARE(segs.count, 6);
    double mass = 0, massExpected = 0;
    for (int j = 0; j < segs.count; ++j) {
        QVERIFY(std::abs(segs.items[j].sBegin - expected[j]) < kTol);
        mass += segs.items[j].massPerLength * segs.items[j].length();
    }
    for (int i = 0; i < 3; ++i) {
        const double inFront = std::max(0.0, q.beta[i] + r.tubes[i].length());
        massExpected += r.tubes[i].massPerLength() * inFront;
    }
    QVERIFY(std::abs(mass - massExpected) < 1e-12);
}

void TestSegments::invalidConfigurationGivesNoSegments() {
    const Robot r = test::nitinolThreeTubeRobot();
    Configuration q = Configuration::home(3);
    q.beta[0] = 0.01;
    SegmentList segs;
    segs.count = 5;
    const ConfigCheck c = computeSegments(r, q, segs);
    QCOMPARE(c.issue, ConfigIssue::BetaPositive);
    QCOMPARE(segs.count, 0);
}

QTEST_APPLESS_MAIN(TestSegments)
#include "tst_segments.moc"
