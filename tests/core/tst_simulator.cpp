// The simulated rig (issue 3): deterministic, the sensor model's statistics, calibration round
// trip, script timing, markers, and an end-to-end check of Algorithm 1 against the model.
#include <QtTest>

#include "qtest_ctr.h"  // QCOMPARE on ctrsense enums prints names (the toString trap)

#include <cmath>

#include "ctr/estimator.h"
#include "ctr/simulator.h"
#include "test_robots.h"

using namespace ctr;

class TestSimulator : public QObject {
    Q_OBJECT
private slots:
    void deterministicForASeed();
    void sensorNoiseStatistics();
    void couplingAndBiasAreExact();
    void calibrationRoundTrip();
    void baseWrenchIsTheModelsResultant();
    void scriptTimingRampsAndLoop();
    void paperSweep();
    void markersLieOnTheTrueShape();
    void markerNoiseAndDropouts();
    void endToEndWithAlgorithm1();
    void badOptionsAreNamed();
};

namespace {

Configuration twoTube(double alpha2) {
    Configuration q = Configuration::home(2);
    q.alpha[1] = alpha2;
    return q;
}

SimulatorOptions quiet() {
    SimulatorOptions o;
    o.dropProbability = 0;
    o.markerNoiseStd = 0;
    return o;
}

}  // namespace

void TestSimulator::deterministicForASeed() {
    const Robot r = test::paperTwoTubeRobot(true);
    const SimulationScript script = SimulationScript::paperSweep(r, 3, 0.01);
    SimulatorOptions o = realisticSensorOptions();
    RobotSimulator a(r, script, o), b(r, script, o);
    o.seed = 2;
    RobotSimulator c(r, script, o);
    bool differs = false;
    for (int i = 0; i < 200; ++i) {  // crosses several holds (10 samples each)
        WrenchSample wa, wb, wc;
        QVERIFY(a.nextWrench(wa) && b.nextWrench(wb) && c.nextWrench(wc));
        QCOMPARE(wa.t, wb.t);
        QVERIFY(wa.raw_S.toVec6() == wb.raw_S.toVec6());  // bit for bit
        differs |= wa.raw_S.toVec6() != wc.raw_S.toVec6();
    }
    QVERIFY(differs);
}

void TestSimulator::sensorNoiseStatistics() {
    // 20,000 samples of a constant load: the sample mean is the ideal reading plus the bias
    // within 5 standard errors, the sample standard deviation the configured one within 3 %
    // (its standard error is 1 / sqrt(2 N) = 0.5 %).
    const Robot r = test::paperTwoTubeRobot(true);
    SimulatorOptions o = quiet();
    o.noiseStd_S << 0.002, 0.004, 0.003, 1e-4, 2e-4, 5e-5;
    o.bias_S << 0.01, -0.02, 0.0, 0.001, 0.0, -0.0005;
    RobotSimulator sim(r, SimulationScript::constant(twoTube(0.5)), o);
    SimulatedTruth truth;
    QVERIFY(sim.truthAt(0, truth));
    const Vec6 ideal = idealSensorReading(r.sensor, truth.base_B).toVec6();
    const int N = 20000;
    Vec6 sum = Vec6::Zero(), sum2 = Vec6::Zero();
    for (int i = 0; i < N; ++i) {
        WrenchSample w;
        QVERIFY(sim.nextWrench(w));
        const Vec6 e = w.raw_S.toVec6() - ideal - o.bias_S;
        sum += e;
        sum2 += e.cwiseProduct(e);
    }
    const Vec6 mean = sum / N;
    const Vec6 stdev = (sum2 / N - mean.cwiseProduct(mean)).cwiseSqrt();
    for (int i = 0; i < 6; ++i) {
        QVERIFY2(std::abs(mean[i]) < 5 * o.noiseStd_S[i] / std::sqrt(double(N)),
                 qPrintable(QString("axis %1 mean %2").arg(i).arg(mean[i])));
        QVERIFY2(std::abs(stdev[i] / o.noiseStd_S[i] - 1) < 0.03,
                 qPrintable(QString("axis %1 std %2").arg(i).arg(stdev[i])));
    }
}

void TestSimulator::couplingAndBiasAreExact() {
    const Robot r = test::paperTwoTubeRobot(true);
    SimulatorOptions o = realisticSensorOptions();
    o.noiseStd_S.setZero();
    RobotSimulator sim(r, SimulationScript::constant(twoTube(1.0), Vec3(0, 0, -0.1)), o);
    SimulatedTruth truth;
    QVERIFY(sim.truthAt(0, truth));
    WrenchSample w;
    QVERIFY(sim.nextWrench(w));
    const Vec6 expected =
        o.coupling * idealSensorReading(r.sensor, truth.base_B).toVec6() + o.bias_S;
    QVERIFY((w.raw_S.toVec6() - expected).norm() < 1e-15);
}

void TestSimulator::calibrationRoundTrip() {
    // A sensor mounted rotated and offset, its bias tared: toBase(raw) recovers the model's base
    // wrench (no noise, no coupling) to rounding.
    Robot r = test::paperTwoTubeRobot(true);
    r.sensor.R_BS = Eigen::AngleAxisd(0.7, Vec3(1, -2, 0.5).normalized()).toRotationMatrix();
    r.sensor.p_BS = Vec3(0.002, 0.001, -0.025);
    SimulatorOptions o = quiet();
    o.bias_S << 0.05, -0.02, 0.1, 0.002, -0.001, 0.0004;
    r.sensor.tare_S = Wrench::fromVec6(o.bias_S);
    RobotSimulator sim(r, SimulationScript::constant(twoTube(2.0), Vec3(0.05, 0, -0.2)), o);
    SimulatedTruth truth;
    QVERIFY(sim.truthAt(0, truth));
    WrenchSample w;
    QVERIFY(sim.nextWrench(w));
    const Wrench back = r.sensor.toBase(w.raw_S);
    QVERIFY((back.toVec6() - truth.base_B.toVec6()).norm() < 1e-14);
}

void TestSimulator::baseWrenchIsTheModelsResultant() {
    // With gravity: f0 = tip force + total weight of what lies in front of the base.
    const Robot r = test::paperTwoTubeRobot(true);
    const Vec3 F_W(0.02, -0.01, -0.15);
    RobotSimulator sim(r, SimulationScript::constant(twoTube(0.3), F_W), quiet());
    SimulatedTruth truth;
    QVERIFY(sim.truthAt(0.5, truth));
    QVERIFY(truth.solution && truth.solution->converged);
    double weight = 0;
    for (const Tube& t : r.tubes) weight += t.massPerLength() * t.length();
    const Vec3 expected = F_W + weight * r.gravity_W;  // identity base pose: W = B
    QVERIFY2((truth.base_B.force - expected).norm() < 1e-12,
             qPrintable(QString::number((truth.base_B.force - expected).norm())));
}

void TestSimulator::scriptTimingRampsAndLoop() {
    const Robot r = test::paperTwoTubeRobot(false);
    SimulationScript script;
    ScriptStep a;
    a.duration = 1.0;
    a.q = twoTube(0.0);
    ScriptStep b;
    b.duration = 2.0;
    b.q = twoTube(1.0);
    b.ramp = true;
    script.steps = {a, b};
    SimulatorOptions o = quiet();
    o.modelRateHz = 10;
    RobotSimulator sim(r, script, o);
    QCOMPARE(sim.configurationAt(0.5).alpha[1], 0.0);
    // Ramp over 2 s at 10 holds per second: at t = 1.0 + 0.55 s the hold is number 5 (0-based),
    // whose value is the one at its end, (5 + 1) / 20 of the way.
    QVERIFY(std::abs(sim.configurationAt(1.55).alpha[1] - 6.0 / 20.0) < 1e-12);
    QVERIFY(std::abs(sim.configurationAt(2.999).alpha[1] - 1.0) < 1e-12);
    // Looping: t = 3.5 is t = 0.5 of the second cycle.
    QCOMPARE(sim.configurationAt(3.5).alpha[1], 0.0);
    // A script that does not loop ends.
    script.loop = false;
    SimulatorOptions fast = quiet();
    fast.sampleRateHz = 10;
    RobotSimulator once(r, script, fast);
    int n = 0;
    WrenchSample w;
    while (once.nextWrench(w) && n < 1000) ++n;
    QCOMPARE(n, 30);  // 3 s at 10 Hz
}

void TestSimulator::paperSweep() {
    const Robot r = test::paperTwoTubeRobot(true);
    const SimulationScript s = SimulationScript::paperSweep(r, 7, 1.0);
    QCOMPARE(int(s.steps.size()), 21);
    QVERIFY(std::abs(s.steps.front().q.alpha[1] + M_PI / 2) < 1e-15);
    QVERIFY(std::abs(s.steps.back().q.alpha[1] - M_PI / 2) < 1e-15);
    QVERIFY(std::abs(s.steps[1].tipForce_W.z() + 0.015 * 9.81) < 1e-12);  // 15 g hanging
    QVERIFY(std::abs(s.steps[2].tipForce_W.z() + 0.025 * 9.81) < 1e-12);  // 25 g
    QCOMPARE(s.steps[0].tipForce_W.norm(), 0.0);
    QCOMPARE(s.duration(), 21.0);
}

void TestSimulator::markersLieOnTheTrueShape() {
    Robot r = test::paperTwoTubeRobot(true);
    r.X_WB.p = Vec3(0.1, -0.2, 0.3);
    r.X_WB.R = Eigen::AngleAxisd(M_PI / 2, Vec3::UnitX()).toRotationMatrix();
    RobotSimulator sim(r, SimulationScript::constant(twoTube(0.8)), quiet());
    MarkerFrame m;
    QVERIFY(sim.markersAt(0.25, m));
    QCOMPARE(m.count, 15);
    SimulatedTruth truth;
    QVERIFY(sim.truthAt(0.25, truth));
    const CosseratSolution& sol = *truth.solution;
    // Marker 0 is the tip; the others every 5 mm back along the centreline: each within 1e-6 m
    // of the model's centreline in W (interpolation error of the 0.5 mm resampling).
    QVERIFY((m.p_W[0] - r.X_WB.apply(sol.p_B[sol.count - 1])).norm() < 1e-6);
    // Independent route: cubic Hermite interpolation of the model's own nodes (positions and
    // tangents R e_z, error O(h^4) ~ 1e-9 m at its ~3 mm node spacing) at each marker's arc
    // length. The simulator interpolates linearly on a 0.5 mm resampling: within 1e-6 m.
    for (int k = 0; k < m.count; ++k) {
        if (k > 0) QVERIFY(std::abs(m.s[k - 1] - m.s[k] - 0.005) < 1e-12);
        int b = 1;
        while (b < sol.count - 1 && sol.s[b] < m.s[k]) ++b;
        const int a = b - 1;
        const double h = sol.s[b] - sol.s[a], x = (m.s[k] - sol.s[a]) / h;
        const double h00 = 2 * x * x * x - 3 * x * x + 1, h10 = x * x * x - 2 * x * x + x;
        const double h01 = -2 * x * x * x + 3 * x * x, h11 = x * x * x - x * x;
        const Vec3 p = h00 * sol.p_B[a] + h10 * h * sol.R_B[a].col(2) + h01 * sol.p_B[b] +
                       h11 * h * sol.R_B[b].col(2);
        const double e = (r.X_WB.apply(p) - m.p_W[k]).norm();
        QVERIFY2(e < 1e-6, qPrintable(QString("marker %1: %2 m").arg(k).arg(e)));
    }
}

void TestSimulator::markerNoiseAndDropouts() {
    const Robot r = test::paperTwoTubeRobot(true);
    SimulatorOptions noisy = quiet();
    noisy.markerNoiseStd = 0.235e-3;
    noisy.dropProbability = 0.05;
    RobotSimulator a(r, SimulationScript::constant(twoTube(0.2)), quiet());
    RobotSimulator b(r, SimulationScript::constant(twoTube(0.2)), noisy);
    int visible = 0, dropped = 0;
    double sum2 = 0;
    for (int f = 0; f < 400; ++f) {
        MarkerFrame ma, mb;
        QVERIFY(a.markersAt(f * 0.01, ma) && b.markersAt(f * 0.01, mb));
        for (int k = 0; k < mb.count; ++k) {
            if (!mb.p_W[k].allFinite()) {
                QVERIFY(std::isnan(mb.p_W[k].x()));  // a missing marker is NaN, never zero
                ++dropped;
                continue;
            }
            sum2 += (mb.p_W[k] - ma.p_W[k]).squaredNorm();
            ++visible;
        }
    }
    const int total = visible + dropped;  // 6000
    // Drop rate 5 %: binomial standard deviation sqrt(0.05 * 0.95 / 6000) = 0.28 %; allow 4 sd.
    QVERIFY2(std::abs(double(dropped) / total - 0.05) < 0.0112,
             qPrintable(QString::number(double(dropped) / total)));
    // Per-axis standard deviation from 3 x ~5700 squared deviations: within 3 %.
    const double perAxis = std::sqrt(sum2 / (3.0 * visible));
    QVERIFY2(std::abs(perAxis / 0.235e-3 - 1) < 0.03, qPrintable(QString::number(perAxis)));
}

void TestSimulator::endToEndWithAlgorithm1() {
    // The estimator fed the simulator's sensor stream (no noise; bias tared) against the model's
    // truth. With both tubes' curvatures in one plane (outer at 0 deg) torsion plays no role and
    // Algorithm 1 (midpoint2, 50 links) matches the Cosserat tip within 1 mm under a 15 g tip
    // load; at 90 deg it is off by centimetres (the torsionally rigid assumption), which the
    // accuracy study reports and the inverse model removes.
    Robot r = test::paperTwoTubeRobot(true);
    SimulatorOptions o = quiet();
    o.bias_S << 0.03, 0.01, -0.02, 0.001, 0.002, 0.0;
    r.sensor.tare_S = Wrench::fromVec6(o.bias_S);
    EstimatorOptions eo;
    eo.scheme = Scheme::Midpoint2;
    EstimatorWorkspace ws(r, eo);
    for (double alpha : {0.0, M_PI / 2}) {
        RobotSimulator sim(r, SimulationScript::constant(twoTube(alpha), Vec3(0, 0, -0.015 * 9.81)), o);
        WrenchSample w;
        QVERIFY(sim.nextWrench(w));
        SimulatedTruth truth;
        QVERIFY(sim.truthAt(w.t, truth));
        QVERIFY(estimateFromSensor(r, truth.q, w.raw_S, ws).ok());
        const Vec3 tipTrue = truth.solution->tipPose_B.p;
        const double e = (ws.backbone.tip_B().p - tipTrue).norm();
        qInfo("outer tube at %.0f deg, 15 g: Algorithm 1 tip %.3f mm from the Cosserat tip",
              alpha * 180 / M_PI, e * 1e3);
        if (alpha == 0.0)
            QVERIFY(e < 1e-3);
        else
            QVERIFY(e > 10e-3);
    }
}

void TestSimulator::badOptionsAreNamed() {
    const Robot r = test::paperTwoTubeRobot(true);
    SimulatorOptions o;
    o.sampleRateHz = 9000;
    try {
        RobotSimulator sim(r, SimulationScript::constant(twoTube(0)), o);
        QFAIL("9 kHz accepted");
    } catch (const std::invalid_argument& e) {
        QVERIFY(QString(e.what()).contains("sampleRateHz"));
    }
    SimulationScript bad = SimulationScript::constant(twoTube(0));
    bad.steps[0].q.beta = {-0.01, -0.02};
    try {
        RobotSimulator sim(r, bad, SimulatorOptions{});
        QFAIL("invalid configuration accepted");
    } catch (const std::invalid_argument& e) {
        QVERIFY2(QString(e.what()).contains("step 1") && QString(e.what()).contains("tube 1"),
                 e.what());
    }
    SimulationScript empty;
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument, RobotSimulator(r, empty, SimulatorOptions{}));
}

QTEST_APPLESS_MAIN(TestSimulator)
#include "tst_simulator.moc"
