// The marker file's clock offset (issue 11, `import --offset` when not given): a simulated
// sweep's tip seen by the session (the estimate, 100 Hz) and by a tracker (its own frame,
// 120 Hz, 0.235 mm noise, 2 % dropouts) whose clock is off by a known offset; the
// cross-correlation of the two speeds finds it.
#include <QtTest>

#include <cmath>
#include <random>
#include <vector>

#include "ctr/time_offset.h"

using namespace ctr;

namespace {

/// A sweep's tip: 1 s holds and 0.3 s moves (a raised-cosine speed profile) of 10 to 40 mm in
/// random directions, from t = 0 to `duration`.
struct Sweep {
    std::vector<double> start;
    std::vector<Vec3> from, move;
    Sweep(std::uint64_t seed, double duration) {
        std::mt19937_64 rng(seed);
        std::normal_distribution<double> n(0.0, 1.0);
        std::uniform_real_distribution<double> u(0.01, 0.04), hold(0.6, 1.4);
        Vec3 p(0.1, 0.0, 0.3);
        for (double t = 0.5; t < duration; t += 0.3 + hold(rng)) {
            start.push_back(t);
            from.push_back(p);
            move.push_back(Vec3(n(rng), n(rng), n(rng)).normalized() * u(rng));
            p += move.back();
        }
    }
    Vec3 at(double t) const {
        Vec3 p(0.1, 0.0, 0.3);
        for (std::size_t k = 0; k < start.size(); ++k) {
            if (t < start[k]) break;
            const double x = std::min(1.0, (t - start[k]) / 0.3);
            p = from[k] + move[k] * (x - std::sin(2 * M_PI * x) / (2 * M_PI));
        }
        return p;
    }
};

}  // namespace

class TestTimeOffset : public QObject {
    Q_OBJECT
private slots:
    void pointSpeedByDifferences();
    void findsAKnownOffset_data();
    void findsAKnownOffset();
    void refusals();
};

void TestTimeOffset::pointSpeedByDifferences() {
    const std::vector<double> t{0, 1, 3, 4};
    const std::vector<Vec3> p{Vec3(0, 0, 0), Vec3(3, 4, 0), Vec3(NAN, 0, 0), Vec3(0, 0, 8)};
    const std::vector<double> v = pointSpeed(t, p);
    QCOMPARE(v[0], 5.0);            // (p1 - p0) / 1
    QVERIFY(std::isnan(v[1]) && std::isnan(v[3]));  // a NaN neighbour
    QCOMPARE(v[2], std::sqrt(89.0) / 3);  // (p3 - p1) / 3: the occluded sample is not needed
    const std::vector<double> w = pointSpeed({0, 2, 4}, {Vec3(0, 0, 0), Vec3(0, 0, 1), Vec3(0, 0, 4)});
    QCOMPARE(w[1], 1.0);            // central: 4 / 4
    QCOMPARE(w[2], 1.5);            // one-sided at the end: 3 / 2
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument, pointSpeed({0, 1}, {Vec3::Zero()}));
}

void TestTimeOffset::findsAKnownOffset_data() {
    QTest::addColumn<double>("offset");
    QTest::newRow("+1.2345 s") << 1.2345;
    QTest::newRow("-3.0071 s") << -3.0071;
    QTest::newRow("0") << 0.0;
}

void TestTimeOffset::findsAKnownOffset() {
    QFETCH(double, offset);
    const Sweep sweep(5, 40.0);
    std::mt19937_64 rng(17);
    std::normal_distribution<double> noise(0.0, 0.235e-3);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    // Session: the estimated tip every 10 ms for 30 s (t_session from 2 s).
    std::vector<double> tS;
    std::vector<Vec3> pS;
    for (int i = 0; i < 3000; ++i) {
        tS.push_back(2.0 + 0.01 * i);
        pS.push_back(sweep.at(tS.back()));
    }
    // Tracker: 120 Hz from t_file = 0, in its own frame, t_session = t_file + offset.
    const Mat3 R_TW = Eigen::AngleAxisd(1.0, Vec3(1, 2, 3).normalized()).toRotationMatrix();
    std::vector<double> tF;
    std::vector<Vec3> pF;
    for (int i = 0; i < 120 * 34; ++i) {
        const double tf = i / 120.0;
        tF.push_back(tf);
        Vec3 p = R_TW * sweep.at(tf + offset) + Vec3(0.5, 0.5, 0.5) +
                 Vec3(noise(rng), noise(rng), noise(rng));
        if (u(rng) < 0.02) p.setConstant(NAN);
        pF.push_back(p);
    }
    const TimeOffset r = estimateTimeOffset(tF, pointSpeed(tF, pF), tS, pointSpeed(tS, pS));
    qInfo("offset %.5f s found %.5f s (error %.2f ms), correlation %.3f over %zu samples",
          offset, r.offset, (r.offset - offset) * 1e3, r.correlation, r.samples);
    // The grid is 5 ms; the parabola refines it: within 1 ms.
    QVERIFY(std::abs(r.offset - offset) < 1e-3);
    QVERIFY(r.correlation > 0.9);
}

void TestTimeOffset::refusals() {
    const std::vector<double> t{0, 1, 2, 3, 4, 5};
    const std::vector<double> flat(6, 1.0), moving{0, 1, 0, 2, 0, 1};
    QVERIFY_THROWS_EXCEPTION(std::runtime_error, estimateTimeOffset(t, flat, t, moving));
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument, estimateTimeOffset(t, flat, {0, 1}, moving));
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument,
                             estimateTimeOffset({0, 2, 1, 3, 4, 5}, flat, t, moving));
    TimeOffsetOptions bad;
    bad.step = 0;
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument, estimateTimeOffset(t, moving, t, moving, bad));
    // Far outside the searched range: refused rather than a wrong answer.
    std::vector<double> late = t;
    for (double& x : late) x += 100;
    QVERIFY_THROWS_EXCEPTION(std::runtime_error, estimateTimeOffset(t, moving, late, moving));
}

QTEST_APPLESS_MAIN(TestTimeOffset)
#include "tst_time_offset.moc"
