// Registration of the tracker frame into W (issue 11, "Markers"): Eigen::umeyama without
// scaling recovers a known transform exactly on exact data and within the least-squares
// statistics under the paper's tracker noise; degenerate sets (coincident, collinear: a
// straight robot) are refused with the reason; the "unloaded" and "fiducials" pairings.
#include <QtTest>

#include <cmath>
#include <random>
#include <vector>

#include "ctr/estimator.h"
#include "ctr/marker_metrics.h"
#include "ctr/registration.h"
#include "ctr/simulator.h"
#include "test_robots.h"

using namespace ctr;

namespace {

constexpr double kNoise = 0.235e-3;  // m per axis, the paper's tracker

Mat3 randomRotation(std::mt19937_64& rng) {
    std::normal_distribution<double> n(0.0, 1.0);
    return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
}

/// `count` markers 5 mm apart from the tip back along an arc of radius `radius` (m) bending in
/// the plane at angle `plane` about z, starting at `start`: the paper's markers on a bent
/// robot. radius = inf gives a straight line along z.
std::vector<Vec3> arcMarkers(double radius, double plane, int count = 15,
                             const Vec3& start = Vec3(0.01, -0.02, 0.2)) {
    std::vector<Vec3> out;
    const Vec3 bend(std::cos(plane), std::sin(plane), 0);
    for (int k = 0; k < count; ++k) {
        const double s = 0.005 * k;
        const double lateral = std::isinf(radius) ? 0.0 : radius * (1 - std::cos(s / radius));
        const double along = std::isinf(radius) ? s : radius * std::sin(s / radius);
        out.push_back(start + lateral * bend - along * Vec3::UnitZ());
    }
    return out;
}

std::vector<Vec3> transformed(const std::vector<Vec3>& x, const Mat3& R, const Vec3& t) {
    std::vector<Vec3> out;
    for (const Vec3& p : x) out.push_back(R * p + t);
    return out;
}

/// The message of the RegistrationError registerRigid throws, or "".
QString refusal(const std::vector<Vec3>& x_T, const std::vector<Vec3>& x_W) {
    try {
        registerRigid(x_T, x_W);
    } catch (const RegistrationError& e) {
        return QString::fromStdString(e.what());
    }
    return {};
}

/// rms distance of points from their best-fit line (registration.h's "across" figure).
double rmsFromLine(const std::vector<Vec3>& x) {
    Eigen::Matrix3Xd m(3, static_cast<Eigen::Index>(x.size()));
    for (std::size_t i = 0; i < x.size(); ++i) m.col(static_cast<Eigen::Index>(i)) = x[i];
    m = m.colwise() - m.rowwise().mean();
    const Vec3 s = Eigen::JacobiSVD<Eigen::Matrix3Xd>(m).singularValues();
    return std::sqrt((s[1] * s[1] + s[2] * s[2]) / static_cast<double>(x.size()));
}

}  // namespace

class TestRegistration : public QObject {
    Q_OBJECT
private slots:
    void exactDataRecoversTheTransform();
    void noiseWithinTheLeastSquaresBound();
    void nanPairsAreSkipped();
    void reflectionIsNeverReturned();
    void degenerateSetsAreRefused();
    void badArguments();
    void framePairsAndResidualPerMarker();
    void fiducialsAveragedOverTheWindow();
    void unloadedMethodOnTheSimulatedRig();
};

void TestRegistration::exactDataRecoversTheTransform() {
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> u(-0.5, 0.5);
    for (int trial = 0; trial < 20; ++trial) {
        const Mat3 R = randomRotation(rng);
        const Vec3 t(u(rng), u(rng), u(rng));
        // Three bent configurations of the paper's markers (45 points), tracker coordinates of
        // a metre's scale.
        std::vector<Vec3> x_T;
        for (double plane : {0.0, 2.0, 4.0})
            for (const Vec3& p : arcMarkers(0.0955, plane + trial)) x_T.push_back(p);
        const std::vector<Vec3> x_W = transformed(x_T, R, t);
        const Registration reg = registerRigid(x_T, x_W);
        QVERIFY2((reg.R_WT - R).lpNorm<Eigen::Infinity>() < 1e-12, qPrintable(QString::number(trial)));
        QVERIFY((reg.t_WT - t).lpNorm<Eigen::Infinity>() < 1e-12);
        QVERIFY(std::abs(reg.R_WT.determinant() - 1) < 1e-12);
        QCOMPARE(reg.pairsUsed, x_T.size());
        QCOMPARE(reg.residuals.size(), x_T.size());
        QVERIFY(reg.rmsResidual < 1e-12);
        for (double r : reg.residuals) QVERIFY(r < 1e-12);
        QVERIFY((reg.apply(x_T[7]) - x_W[7]).norm() < 1e-12);
        QVERIFY((reg.X_WT().apply(x_T[7]) - x_W[7]).norm() < 1e-12);
    }
}

void TestRegistration::noiseWithinTheLeastSquaresBound() {
    // Least squares with isotropic noise sigma per axis on n points and 6 parameters: the
    // transform's error at the points, sum |X_est x - X x|^2, is sigma^2 chi^2_6 (mean 6
    // sigma^2), and the residual sum of squares sigma^2 chi^2_(3n-6) (to first order in the
    // rotation error). Noise on the tracker side only, as in use.
    std::mt19937_64 rng(3);
    std::normal_distribution<double> noise(0.0, kNoise);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const int trials = 300;
    double sumError2 = 0, sumResidual2 = 0, worstError2 = 0;
    std::size_t n = 0;
    for (int trial = 0; trial < trials; ++trial) {
        const Mat3 R = randomRotation(rng);
        const Vec3 t(u(rng), u(rng), u(rng));
        std::vector<Vec3> x_W;
        for (double plane : {0.0, 2.1, 4.2})
            for (const Vec3& p : arcMarkers(0.0955, plane + 0.1 * trial)) x_W.push_back(p);
        n = x_W.size();
        std::vector<Vec3> x_T;
        for (const Vec3& p : x_W)
            x_T.push_back(R.transpose() * (p - t) + Vec3(noise(rng), noise(rng), noise(rng)));
        const Registration reg = registerRigid(x_T, x_W);
        double e2 = 0;
        for (const Vec3& p : x_W) {
            const Vec3 p_T = R.transpose() * (p - t);  // the noise-free tracker point
            e2 += (reg.apply(p_T) - p).squaredNorm();
        }
        sumError2 += e2;
        worstError2 = std::max(worstError2, e2);
        sumResidual2 += reg.rmsResidual * reg.rmsResidual * static_cast<double>(n);
    }
    const double s2 = kNoise * kNoise;
    const double meanError = sumError2 / trials / s2;          // expect 6
    const double meanResidual = sumResidual2 / trials / s2;    // expect 3n - 6 = 129
    qInfo("n = %zu: mean sum of squared transform errors %.3f sigma^2 (expect 6), worst %.2f; "
          "residual %.2f sigma^2 (expect %zu); rms transform error at the markers %.4f mm",
          n, meanError, worstError2 / s2, meanResidual, 3 * n - 6,
          std::sqrt(sumError2 / trials / static_cast<double>(n)) * 1e3);
    // chi^2_6 over 300 trials: the mean's standard deviation is sqrt(12 / 300) = 0.2.
    QVERIFY(std::abs(meanError - 6) < 1.0);
    QVERIFY(std::abs(meanResidual - static_cast<double>(3 * n - 6)) < 0.05 * static_cast<double>(3 * n - 6));
    // Each trial: P(chi^2_6 > 40) = 5e-7. So the paper's markers in three configurations fix
    // every point to within sqrt(40 / 45) sigma = 0.22 mm rms, whatever the seed.
    QVERIFY(worstError2 / s2 < 40);
}

void TestRegistration::nanPairsAreSkipped() {
    std::mt19937_64 rng(5);
    const Mat3 R = randomRotation(rng);
    const Vec3 t(0.1, 0.2, 0.3);
    std::vector<Vec3> x_T = arcMarkers(0.0955, 0.3);
    std::vector<Vec3> x_W = transformed(x_T, R, t);
    const Registration clean = registerRigid(x_T, x_W);
    x_T.insert(x_T.begin() + 3, Vec3(NAN, 0, 0));
    x_W.insert(x_W.begin() + 3, Vec3(1, 2, 3));
    x_T.push_back(Vec3(1, 2, 3));
    x_W.push_back(Vec3(1, NAN, 3));
    const Registration reg = registerRigid(x_T, x_W);
    QCOMPARE(reg.pairsUsed, std::size_t{15});
    QCOMPARE(reg.residuals.size(), std::size_t{17});
    QVERIFY(std::isnan(reg.residuals[3]) && std::isnan(reg.residuals[16]));
    QVERIFY(reg.R_WT == clean.R_WT && reg.t_WT == clean.t_WT);  // the same pairs, bit for bit
    QCOMPARE(reg.rmsResidual, clean.rmsResidual);
}

void TestRegistration::reflectionIsNeverReturned() {
    // A mirror image cannot be reached by a rotation: Umeyama's sign correction keeps det = +1
    // and the residual shows the mismatch.
    std::vector<Vec3> x_T;
    for (double plane : {0.0, 2.0}) {
        for (const Vec3& p : arcMarkers(0.0955, plane)) x_T.push_back(p);
    }
    std::vector<Vec3> x_W;
    for (const Vec3& p : x_T) x_W.push_back(Vec3(-p.x(), p.y(), p.z()));
    const Registration reg = registerRigid(x_T, x_W);
    QVERIFY(std::abs(reg.R_WT.determinant() - 1) < 1e-12);
    QVERIFY(reg.rmsResidual > 1e-3);
}

void TestRegistration::degenerateSetsAreRefused() {
    std::mt19937_64 rng(9);
    std::normal_distribution<double> noise(0.0, kNoise);
    const Mat3 R = randomRotation(rng);
    const Vec3 t(0.3, 0.1, -0.2);
    const auto noisy = [&](std::vector<Vec3> x) {
        for (Vec3& p : x) p += Vec3(noise(rng), noise(rng), noise(rng));
        return x;
    };

    // Fewer than three usable pairs.
    std::vector<Vec3> few_T{Vec3(0, 0, 0), Vec3(0.1, 0, 0), Vec3(NAN, 0, 0), Vec3(0, 0.1, 0)};
    std::vector<Vec3> few_W{Vec3(0, 0, 0), Vec3(0.1, 0, 0), Vec3(0, 0, 0), Vec3(0, NAN, 0)};
    QCOMPARE(refusal(few_T, few_W),
             QString("fewer than 3 usable point pairs (2 of 4; 2 skipped for NaN)"));

    // A straight robot, exactly and under tracker noise: collinear, refused.
    const std::vector<Vec3> straight = arcMarkers(INFINITY, 0);
    QVERIFY(refusal(straight, transformed(straight, R, t))
                .startsWith("the markers (tracker frame) are collinear: rms distance "));
    const std::vector<Vec3> straightNoisy = noisy(straight);
    const double across = rmsFromLine(straightNoisy);
    qInfo("straight robot under 0.235 mm noise: %.3f mm rms from the line", across * 1e3);
    QVERIFY(across > 0.1e-3 && across < 0.6e-3);
    const QString e = refusal(straightNoisy, transformed(straight, R, t));
    QVERIFY2(e.startsWith("the markers (tracker frame) are collinear") &&
                 e.contains("a straight robot needs two or more configurations"),
             qPrintable(e));
    // A straight robot in any configuration is the same line; two configurations that bend
    // it apart (here two lines 30 mm apart) pass.
    std::vector<Vec3> twoLines = straight;
    for (Vec3 p : arcMarkers(INFINITY, 0, 15, Vec3(0.03, 0, 0.2))) twoLines.push_back(p);
    QVERIFY(refusal(twoLines, transformed(twoLines, R, t)).isEmpty());

    // One bent configuration of the paper's robot (15 markers on a 95.5 mm radius) passes,
    // with tracker noise: its points sit 2.15 mm rms off their best-fit line.
    const std::vector<Vec3> bent = arcMarkers(0.0955, 0.7);
    qInfo("one bent configuration: %.3f mm rms from the line", rmsFromLine(bent) * 1e3);
    QVERIFY(std::abs(rmsFromLine(bent) - 2.147e-3) < 0.005e-3);
    QVERIFY(refusal(noisy(bent), transformed(bent, R, t)).isEmpty());

    // Coincident: every point within a tenth of a millimetre.
    std::vector<Vec3> blob;
    for (int i = 0; i < 10; ++i) blob.push_back(Vec3(0.1, 0.1, 0.1) + 0.2 * Vec3(noise(rng), noise(rng), noise(rng)));
    QVERIFY(refusal(blob, transformed(blob, R, t)).startsWith("the markers (tracker frame) are coincident"));
    // The world side is checked as well.
    QVERIFY(refusal(bent, straight).startsWith("the reference points (world frame) are collinear"));
}

void TestRegistration::badArguments() {
    const std::vector<Vec3> a = arcMarkers(0.0955, 0);
    std::vector<Vec3> b = a;
    b.pop_back();
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument, registerRigid(a, b));
    b = a;
    b[2].x() = INFINITY;
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument, registerRigid(a, b));
}

void TestRegistration::framePairsAndResidualPerMarker() {
    MarkerSeries s;
    s.names = {"a", "b", "c"};
    s.t = {0, 1};
    s.p = {Vec3(1, 0, 0), Vec3(NAN, NAN, NAN), Vec3(0, 0, 1),  // frame 0: b occluded
           Vec3(2, 0, 0), Vec3(0, 2, 0), Vec3(0, 0, 2)};
    RegistrationPairs pairs;
    const std::vector<Vec3> predicted{Vec3(10, 0, 0), Vec3(0, 10, 0), Vec3(NAN, NAN, NAN)};
    addFramePairs(pairs, s, 0, predicted);
    addFramePairs(pairs, s, 1, predicted);
    QCOMPARE(pairs.size(), std::size_t{3});  // (0,a), (1,a), (1,b); c has no prediction
    QCOMPARE(pairs.marker, (std::vector<std::size_t>{0, 0, 1}));
    QCOMPARE(pairs.x_T[1], Vec3(2, 0, 0));
    QCOMPARE(pairs.x_W[2], Vec3(0, 10, 0));
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument, addFramePairs(pairs, s, 2, predicted));
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument,
                             addFramePairs(pairs, s, 0, std::span(predicted).first(2)));

    // Hand-computed: marker 0 has residuals 3 and 4 (rms sqrt(12.5)), marker 1 has 5, marker 2
    // none.
    Registration reg;
    reg.residuals = {3, 4, 5};
    const std::vector<double> perMarker = residualPerMarker(pairs, reg, 3);
    QCOMPARE(perMarker[0], std::sqrt(12.5));
    QCOMPARE(perMarker[1], 5.0);
    QVERIFY(std::isnan(perMarker[2]));
    reg.residuals.pop_back();
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument, residualPerMarker(pairs, reg, 3));
}

void TestRegistration::fiducialsAveragedOverTheWindow() {
    // Four fiducials on a plate, seen for 100 frames with tracker noise and dropouts, a fifth
    // never in the file; frames outside the window hold a far-off position that must not count.
    std::mt19937_64 rng(21);
    std::normal_distribution<double> noise(0.0, kNoise);
    const Mat3 R = randomRotation(rng);
    const Vec3 t(0.5, -0.25, 1.0);
    const std::vector<Fiducial> fiducials{{"f1", Vec3(0, 0, 0)},       {"f2", Vec3(0.1, 0, 0)},
                                          {"f3", Vec3(0, 0.08, 0)},    {"f4", Vec3(0.05, 0.05, 0.03)},
                                          {"f5", Vec3(1, 1, 1)}};
    MarkerSeries s;
    s.names = {"f4", "stray", "f2", "f1", "f3"};
    std::vector<Vec3> sum(5, Vec3::Zero());
    std::vector<int> seen(5, 0);
    for (int f = 0; f < 120; ++f) {
        s.t.push_back(f / 120.0);
        for (std::size_t k = 0; k < 5; ++k) {
            const int fi = k == 1 ? -1 : s.names[k][1] - '1';
            Vec3 p_W = fi < 0 ? Vec3(0.3, 0.3, 0.3) : fiducials[static_cast<std::size_t>(fi)].p_W;
            Vec3 p_T = R.transpose() * (p_W - t) + Vec3(noise(rng), noise(rng), noise(rng));
            if (f < 10 || f >= 110) p_T = Vec3(9, 9, 9);      // outside the window
            else if ((f + static_cast<int>(k)) % 7 == 0) p_T.setConstant(NAN);  // dropped
            else if (fi >= 0) {
                sum[k] += p_T;
                ++seen[k];
            }
            s.p.push_back(p_T);
        }
    }
    std::vector<std::string> missing;
    const RegistrationPairs pairs = fiducialPairs(s, 10, 110, fiducials, &missing);
    QCOMPARE(missing, (std::vector<std::string>{"f5"}));
    QCOMPARE(pairs.size(), std::size_t{4});
    QCOMPARE(pairs.marker, (std::vector<std::size_t>{3, 2, 4, 0}));  // fiducial order
    QVERIFY((pairs.x_T[0] - sum[3] / seen[3]).norm() < 1e-15);      // the window's mean
    QCOMPARE(pairs.x_W[1], fiducials[1].p_W);
    const Registration reg = registerRigid(pairs);
    // About 86 frames averaged: noise / sqrt(86) = 0.025 mm per axis; allow 0.1 mm at the
    // fiducials and 1e-3 rad.
    for (const Fiducial& f : std::vector<Fiducial>(fiducials.begin(), fiducials.begin() + 4))
        QVERIFY((reg.apply(R.transpose() * (f.p_W - t)) - f.p_W).norm() < 0.1e-3);
    QVERIFY(Eigen::AngleAxisd(reg.R_WT * R.transpose()).angle() < 1e-3);
    QVERIFY(reg.rmsResidual < 0.1e-3);
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument, fiducialPairs(s, 10, 121, fiducials));
    // Three of them only on a line: refused.
    const std::vector<Fiducial> line{{"f1", Vec3(0, 0, 0)}, {"f2", Vec3(0.1, 0, 0)}};
    QVERIFY_THROWS_EXCEPTION(RegistrationError, registerRigid(fiducialPairs(s, 10, 110, line)));
}

void TestRegistration::unloadedMethodOnTheSimulatedRig() {
    // The "unloaded" method end to end: the simulated rig's markers (Cosserat model, no load,
    // no gravity, no noise) seen by a tracker placed at a known X_TW, paired with where
    // Algorithm 1 (midpoint2, 50 links, the robot file's unloaded shape) puts them; three
    // configurations, both tubes turned together (tubes turned against each other twist in
    // the Cosserat model, which Algorithm 1 does not model: 9 mm rms at +-1 rad). X_WT comes
    // back to within the two models' difference (0.01 % of the length, CONVENTIONS.md:
    // 0.03 mm; measured 0.003 mm).
    Robot robot = test::paperTwoTubeRobot(false);
    robot.X_WB.p = Vec3(0.05, 0.0, 0.3);
    robot.X_WB.R = Eigen::AngleAxisd(M_PI, Vec3::UnitX()).toRotationMatrix();  // hanging down
    std::mt19937_64 rng(4);
    const Mat3 R_WT = randomRotation(rng);  // Motive's y-up frame, somewhere in the room
    const Vec3 t_WT(1.2, -0.4, 0.9);

    SimulatorOptions quiet;
    quiet.markerNoiseStd = 0;
    quiet.dropProbability = 0;
    const Correspondence c = defaultCorrespondence();
    std::vector<std::string> names;
    for (const MarkerCorrespondence& m : c) names.push_back(m.name);
    const MarkerMatch match = matchMarkers(names, c);
    EstimatorWorkspace ws(robot, EstimatorOptions{});
    RegistrationPairs pairs;
    MarkerSeries series;
    series.names = names;
    for (double alpha : {-1.0, 0.0, 1.0}) {
        Configuration q = Configuration::home(2);
        q.alpha[0] = alpha;
        q.alpha[1] = alpha;
        RobotSimulator sim(robot, SimulationScript::constant(q), quiet);
        MarkerFrame frame;
        QVERIFY(sim.markersAt(0.0, frame));
        QCOMPARE(frame.count, 15);
        series.t.push_back(static_cast<double>(series.t.size()));
        for (int k = 0; k < frame.count; ++k)
            series.p.push_back(R_WT.transpose() * (frame.p_W[static_cast<std::size_t>(k)] - t_WT));
        QVERIFY(estimate(robot, q, Wrench{}, ws).ok());
        const std::vector<Vec3> predicted = predictMarkers_W(robot.X_WB, ws.backbone, c, match);
        addFramePairs(pairs, series, series.frames() - 1, predicted);
    }
    QCOMPARE(pairs.size(), std::size_t{45});
    const Registration reg = registerRigid(pairs);
    const double angle = Eigen::AngleAxisd(reg.R_WT * R_WT.transpose()).angle();
    double worst = 0;
    for (std::size_t i = 0; i < pairs.size(); ++i)
        worst = std::max(worst, (reg.apply(pairs.x_T[i]) - (R_WT * pairs.x_T[i] + t_WT)).norm());
    qInfo("unloaded registration: rms residual %.4f mm, rotation error %.2e rad, worst marker "
          "moved %.4f mm",
          reg.rmsResidual * 1e3, angle, worst * 1e3);
    // Measured: 0.0028 mm rms residual, markers moved by 0.0033 mm at most.
    QVERIFY(reg.rmsResidual < 0.01e-3);
    QVERIFY(worst < 0.01e-3);
    const std::vector<double> perMarker = residualPerMarker(pairs, reg, series.markers());
    for (double r : perMarker) QVERIFY(r < 0.02e-3);
}

QTEST_APPLESS_MAIN(TestRegistration)
#include "tst_registration.moc"
