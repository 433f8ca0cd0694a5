// ctr::devices::FakeTrackerDevice (devices/fakes/): frames at rate_hz (within 5 %, measured on
// their host times), markers on a straight line (the robot's home centreline in the world frame
// when it has one), noise of the set standard deviation, dropped markers as NaN (never zero),
// the faults (silent, garbage, flood) and the disconnect/reconnect, and its settings.
#include <QtTest>

#include "qtest_ctr.h"  // QCOMPARE on ctrsense enums prints names (the toString trap)

#include <Eigen/Geometry>
#include <cmath>
#include <functional>
#include <vector>

#include "ctr/devices/fake_tracker_device.h"
#include "fake_device_helpers.h"
#include "test_robots.h"

using namespace ctr;
using namespace ctr::devices;
using namespace ctr::test;

namespace {

/// Frames popped as a consumer would; at most a few thousand are kept (2.6 kB each).
struct Collector {
    FakeTrackerDevice& d;
    std::vector<MarkerFrame> frames;
    QList<DeviceState> states;

    void drain() {
        MarkerFrame f;
        while (d.markers().tryPop(f)) frames.push_back(f);
    }
    bool waitFor(const std::function<bool()>& done, int timeoutMs = kDeviceTimeoutMs) {
        return pollUntil(
            done,
            [this] {
                drain();
                const DeviceState s = d.state();
                if (states.isEmpty() || states.back() != s) states << s;
            },
            timeoutMs);
    }
    void collect(int ms) {
        waitFor([] { return false; }, ms);
    }
};

FakeTrackerSettings at(double rateHz, int markers = 4) {
    FakeTrackerSettings s;
    s.rateHz = rateHz;
    s.markers = markers;
    return s;
}

}  // namespace

class TestFakeTracker : public QObject {
    Q_OBJECT
private slots:
    void framesAtTheirRate();
    void markersOnTheWorldZAxis();
    void markersOnTheRobotsHomeLine();
    void noiseHasItsStandardDeviation();
    void droppedMarkersAreNaN();
    void silentKeepsRunningWithoutFrames();
    void garbageIsNonFiniteAndOutOfSequence();
    void floodIsCountedAsDrops();
    void disconnectsAndReconnects();
    void settingsFromJson();
    void settingsErrors_data();
    void settingsErrors();
};

void TestFakeTracker::framesAtTheirRate() {
    FakeTrackerDevice d(at(200));
    Collector c{d, {}, {}};
    QVERIFY(d.start());
    c.collect(1000);
    d.stop();
    c.drain();
    QVERIFY(c.frames.size() > 100);
    for (std::size_t i = 0; i < c.frames.size(); ++i) {
        QCOMPARE(c.frames[i].sequence, static_cast<std::int64_t>(i));
        QCOMPARE(c.frames[i].count, 4);
        if (i > 0) {
            QVERIFY(c.frames[i].hostNs > c.frames[i - 1].hostNs);
            QVERIFY(c.frames[i].t > c.frames[i - 1].t);
        }
    }
    const double span = seconds(c.frames.back().hostNs - c.frames.front().hostNs);
    const double rate = static_cast<double>(c.frames.size() - 1) / span;
    qInfo("fake tracker: %.1f frames/s at rate_hz 200 (%zu frames)", rate, c.frames.size());
    QVERIFY2(std::abs(rate - 200) <= 0.05 * 200, qPrintable(QString::number(rate)));
    QCOMPARE(d.droppedSamples(), std::int64_t{0});
}

void TestFakeTracker::markersOnTheWorldZAxis() {
    FakeTrackerSettings s = at(100, 5);
    s.lengthM = 0.25;
    FakeTrackerDevice d(s);
    Collector c{d, {}, {}};
    QVERIFY(d.start());
    QVERIFY(c.waitFor([&] { return c.frames.size() >= 3; }));
    d.stop();
    for (const MarkerFrame& f : c.frames) {
        QCOMPARE(f.count, 5);
        for (int k = 0; k < 5; ++k) {
            const auto i = static_cast<std::size_t>(k);
            const double sk = 0.25 * (k + 1) / 5;
            QCOMPARE(f.s[i], sk);
            QCOMPARE(f.p_W[i], Vec3(0, 0, sk));  // no noise: exact
        }
    }
}

void TestFakeTracker::markersOnTheRobotsHomeLine() {
    Robot robot = test::paperTwoTubeRobot();
    robot.X_WB.p = Vec3(0.1, -0.2, 0.3);
    robot.X_WB.R = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
    FakeTrackerDevice d(at(100, 4));
    // By name, as an application that has only the plugin's Device* calls it.
    bool ok = false;
    QVERIFY(QMetaObject::invokeMethod(&d, "setRobotJson", Qt::DirectConnection,
                                      Q_RETURN_ARG(bool, ok),
                                      Q_ARG(QString, QString::fromStdString(robotToJson(robot)))));
    QVERIFY(ok);
    QSignalSpy errors(&d, &Device::errorOccurred);
    QVERIFY(!d.setRobotJson(QStringLiteral("{\"name\": 1}")));
    QCOMPARE(errors.count(), 1);
    Collector c{d, {}, {}};
    QVERIFY(d.start());
    QVERIFY(c.waitFor([&] { return c.frames.size() >= 2; }));
    d.stop();
    const double length = robot.tubes.front().length();  // 328.8 mm
    for (int k = 0; k < 4; ++k) {
        const auto i = static_cast<std::size_t>(k);
        const double sk = length * (k + 1) / 4;
        QCOMPARE(c.frames.back().s[i], sk);
        const Vec3 expected = robot.X_WB.apply(Vec3(0, 0, sk));
        QVERIFY((c.frames.back().p_W[i] - expected).norm() < 1e-12);  // the JSON round trip
    }
}

void TestFakeTracker::noiseHasItsStandardDeviation() {
    FakeTrackerSettings s = at(1000, 8);
    s.noiseM = 0.002;
    s.queueCapacity = 4096;
    FakeTrackerDevice d(s);
    std::array<Vec3, kMaxMarkers> p;
    std::array<double, kMaxMarkers> arc;
    d.nominalMarkers(p, arc);
    Collector c{d, {}, {}};
    QVERIFY(d.start());
    QVERIFY(c.waitFor([&] { return c.frames.size() >= 1000; }));
    d.stop();
    double sum = 0, sum2 = 0;
    int n = 0;
    for (const MarkerFrame& f : c.frames) {
        for (int k = 0; k < f.count; ++k) {
            const Vec3 e = f.p_W[static_cast<std::size_t>(k)] - p[static_cast<std::size_t>(k)];
            for (int a = 0; a < 3; ++a) {
                sum += e[a];
                sum2 += e[a] * e[a];
                ++n;
            }
        }
    }
    const double mean = sum / n;
    const double sd = std::sqrt(sum2 / n - mean * mean);
    qInfo("noise: sd %.5f m (set 0.002 m) over %d coordinates", sd, n);
    // n >= 24000: the sample sd's relative standard error is 1 / sqrt(2 n) < 0.5 %, so 5 % is
    // 10 standard errors; the mean's is 0.002 / sqrt(n) < 1.3e-5 m.
    QVERIFY(std::abs(sd - 0.002) < 0.05 * 0.002);
    QVERIFY(std::abs(mean) < 0.0002);
}

void TestFakeTracker::droppedMarkersAreNaN() {
    FakeTrackerSettings s = at(1000, 10);
    s.dropout = 0.3;
    s.queueCapacity = 4096;
    FakeTrackerDevice d(s);
    Collector c{d, {}, {}};
    QVERIFY(d.start());
    QVERIFY(c.waitFor([&] { return c.frames.size() >= 200; }));
    d.stop();
    int dropped = 0, total = 0;
    for (const MarkerFrame& f : c.frames) {
        for (int k = 0; k < f.count; ++k) {
            const Vec3& p = f.p_W[static_cast<std::size_t>(k)];
            ++total;
            QVERIFY(p != Vec3::Zero());  // never zero
            if (std::isnan(p.x())) {
                ++dropped;
                QVERIFY(std::isnan(p.y()) && std::isnan(p.z()));
            } else {
                QVERIFY(std::isfinite(p.y()) && std::isfinite(p.z()));
            }
        }
    }
    const double fraction = static_cast<double>(dropped) / total;
    qInfo("dropout: %.3f of %d markers (set 0.3)", fraction, total);
    // total >= 2000: 5 standard errors (sqrt(0.21 / 2000) = 1 %) is 0.05.
    QVERIFY(std::abs(fraction - 0.3) < 0.05);
}

void TestFakeTracker::silentKeepsRunningWithoutFrames() {
    FakeTrackerDevice d(withFault(at(200), FakeFault::Silent, 0.2));
    Collector c{d, {}, {}};
    QVERIFY(d.start());
    c.collect(500);
    const std::size_t before = c.frames.size();
    QVERIFY(before > 10);
    c.collect(300);
    QCOMPARE(c.frames.size(), before);
    QCOMPARE(d.state(), DeviceState::Running);
    d.stop();
}

void TestFakeTracker::garbageIsNonFiniteAndOutOfSequence() {
    FakeTrackerDevice d(withFault(at(200), FakeFault::Garbage));
    Collector c{d, {}, {}};
    QVERIFY(d.start());
    QVERIFY(c.waitFor([&] { return c.frames.size() >= 20; }));
    d.stop();
    int outOfOrder = 0;
    for (std::size_t i = 0; i < c.frames.size(); ++i) {
        const MarkerFrame& f = c.frames[i];
        QVERIFY(f.count >= 0 && f.count <= kMaxMarkers);  // the count stays valid
        QVERIFY(!std::isfinite(f.p_W[0].x()) || std::abs(f.p_W[0].x()) >= 1e300);
        if (i > 0 && f.sequence != c.frames[i - 1].sequence + 1) ++outOfOrder;
    }
    QVERIFY(outOfOrder >= static_cast<int>(c.frames.size()) - 2);
}

void TestFakeTracker::floodIsCountedAsDrops() {
    FakeTrackerSettings s = withFault(at(100), FakeFault::Flood);
    s.queueCapacity = 16;
    FakeTrackerDevice d(s);
    Collector c{d, {}, {}};
    QVERIFY(d.start());
    c.collect(200);
    QCOMPARE(d.state(), DeviceState::Running);
    d.stop();
    QVERIFY(d.drops().markers > 500);
    QVERIFY(!c.frames.empty());
}

void TestFakeTracker::disconnectsAndReconnects() {
    FakeTrackerSettings s = at(200);
    s.faults.disconnectAfterS = 0.2;
    s.faults.reconnectAfterS = 0.3;
    FakeTrackerDevice d(s);
    QSignalSpy states(&d, &Device::stateChanged);
    Collector c{d, {}, {}};
    QVERIFY(d.start());
    QVERIFY(c.waitFor([&] { return d.state() == DeviceState::Reconnecting; }));
    QVERIFY(c.waitFor([&] { return d.state() == DeviceState::Running; }));
    c.collect(100);
    d.stop();
    QVERIFY(c.states.mid(0, 3) ==
            (QList<DeviceState>{DeviceState::Running, DeviceState::Reconnecting,
                                DeviceState::Running}));
    const double gap = seconds(largestGapNs(c.frames));
    QVERIFY2(gap >= 0.3, qPrintable(QString::number(gap)));
    // Once per start: it stays running afterwards.
    QVERIFY(c.frames.back().hostNs - c.frames.front().hostNs > 500'000'000);
}

void TestFakeTracker::settingsFromJson() {
    const FakeTrackerSettings d = FakeTrackerSettings::fromJson({});
    QCOMPARE(d.rateHz, 100.0);
    QCOMPARE(d.markers, 4);
    QCOMPARE(d.noiseM, 0.0);
    QCOMPARE(d.dropout, 0.0);
    const QJsonObject j{{"rate_hz", 120},        {"markers", 64}, {"noise_m", 0.001},
                        {"dropout", 0.5},        {"seed", 7},     {"fault", "silent"},
                        {"reconnect_after_s", 2}};
    const FakeTrackerSettings s = FakeTrackerSettings::fromJson(j);
    QCOMPARE(s.rateHz, 120.0);
    QCOMPARE(s.markers, 64);
    QCOMPARE(s.seed, std::uint64_t{7});
    QCOMPARE(s.faults.fault, FakeFault::Silent);
    QCOMPARE(s.faults.reconnectAfterS, 2.0);
    QCOMPARE(FakeTrackerSettings::fromJson(s.toJson()).toJson(), s.toJson());
    FakeTrackerFactory f;
    QCOMPARE(f.probe({}), Presence::Yes);
    QCOMPARE(f.uriSchemes(), QStringList{"faketracker"});
}

void TestFakeTracker::settingsErrors_data() {
    QTest::addColumn<QJsonObject>("json");
    QTest::addColumn<QString>("field");
    QTest::newRow("markers") << QJsonObject{{"markers", 65}} << "markers";
    QTest::newRow("rate") << QJsonObject{{"rate_hz", 2000}} << "rate_hz";
    QTest::newRow("noise") << QJsonObject{{"noise_m", -1}} << "noise_m";
    QTest::newRow("dropout") << QJsonObject{{"dropout", 1.5}} << "dropout";
    QTest::newRow("unknown") << QJsonObject{{"cameras", 3}} << "cameras";
}

void TestFakeTracker::settingsErrors() {
    QFETCH(QJsonObject, json);
    QFETCH(QString, field);
    QCOMPARE(refusedField<FakeTrackerSettings>(json), field);
}

QTEST_GUILESS_MAIN(TestFakeTracker)
#include "tst_fake_tracker.moc"
