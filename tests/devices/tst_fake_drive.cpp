// ctr::devices::FakeDriveDevice (devices/fakes/): it reaches a set-point at its speed limit,
// coordinated, in the time distance / speed, measured on the samples' host times (never on the
// test's own clock); homing; feed hold and resume; stop; the alarm; the rig's speed limits;
// only mapped DOFs move; the faults (silent, garbage, flood) and the disconnect/reconnect; its
// settings. Set-points are refused by the base class (tst_drive_device); here they run.
#include <QtTest>

#include "qtest_ctr.h"  // QCOMPARE on ctrsense enums prints names (the toString trap)

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include "ctr/devices/fake_drive_device.h"
#include "fake_device_helpers.h"
#include "test_robots.h"

using namespace ctr;
using namespace ctr::devices;
using namespace ctr::test;

namespace {

/// What a drive said, collected on the test's thread (signals from the device thread arrive
/// queued), and its configuration samples, popped as a consumer would.
class Watcher : public QObject {
public:
    explicit Watcher(FakeDriveDevice& d) : m_d(d) {
        connect(&d, &DriveDevice::setpointReached, this, [this](SetpointId id) { reached << id; });
        connect(&d, &DriveDevice::setpointCancelled, this,
                [this](SetpointId id, const QString& why) {
                    cancelled << id;
                    cancelReasons << why;
                });
        connect(&d, &DriveDevice::motionStateChanged, this,
                [this](MotionState s) { motions << s; });
        connect(&d, &Device::stateChanged, this, [this](DeviceState s) { states << s; });
        connect(&d, &Device::errorOccurred, this, [this](const QString& e) { errors << e; });
    }
    void drain() {
        ConfigurationSample s;
        while (m_d.configurations().tryPop(s)) samples.push_back(s);
    }
    /// Processes events and drains until `done` holds; false on timeout.
    bool waitFor(const std::function<bool()>& done, int timeoutMs = kDeviceTimeoutMs) {
        return pollUntil(
            done, [this] { drain(); }, timeoutMs);
    }
    /// Collects for `ms` milliseconds.
    void collect(int ms) {
        waitFor([] { return false; }, ms);
    }

    QList<SetpointId> reached, cancelled;
    QStringList cancelReasons, errors;
    QList<MotionState> motions;
    QList<DeviceState> states;
    std::vector<ConfigurationSample> samples;

private:
    FakeDriveDevice& m_d;
};

FakeDriveSettings settingsAt(double rateHz, double radS = 1.0, double mS = 0.01) {
    FakeDriveSettings s;
    s.rateHz = rateHz;
    s.maxSpeedRadS = radS;
    s.maxSpeedMS = mS;
    return s;
}

/// Samples strictly inside a motion along `dof` from `from` to `to`.
std::vector<ConfigurationSample> during(const std::vector<ConfigurationSample>& all, const Dof& dof,
                                        double from, double to) {
    std::vector<ConfigurationSample> out;
    for (const ConfigurationSample& s : all) {
        const double v = dof.isRotation() ? s.q.alpha[static_cast<std::size_t>(dof.tube - 1)]
                                          : s.q.beta[static_cast<std::size_t>(dof.tube - 1)];
        if (std::min(from, to) < v && v < std::max(from, to)) out.push_back(s);
    }
    return out;
}

}  // namespace

class TestFakeDrive : public QObject {
    Q_OBJECT
private slots:
    void reachesASetpointAtItsSpeedLimit();
    void rigSpeedLimitCapsTheSetting();
    void reportsAtItsRate();
    void homesToTheHomeConfiguration();
    void feedHoldAndResume();
    void stopMotionStopsWhereItIs();
    void alarmRefusesUntilUnlocked();
    void onlyMappedDofsMove();
    void robotGivesTheTubeCount();
    void silentKeepsRunningWithoutSamples();
    void garbageIsNonFiniteAndOutOfSequence();
    void floodIsCountedAsDrops();
    void disconnectsAndReconnects();
    void settingsFromJson();
    void settingsErrors_data();
    void settingsErrors();
};

void TestFakeDrive::reachesASetpointAtItsSpeedLimit() {
    // alpha_1 0 -> 0.6 rad at 2 rad/s (0.3 s) and beta_1 0 -> -1 mm at 10 mm/s (0.1 s alone):
    // coordinated, both take 0.3 s, the rotation at its limit, the translation at a third of it.
    FakeDriveDevice d(settingsAt(200, 2.0, 0.01));
    d.setRobot(test::paperTwoTubeRobot());
    Watcher w(d);
    QVERIFY(d.start());
    QVERIFY(w.waitFor([&] { return !w.samples.empty(); }));
    const Configuration target = config(0.6, -0.001, 0, 0);
    const SetpointId id = d.moveTo(target);
    QVERIFY(w.waitFor([&] { return w.reached.contains(id); }));
    w.collect(20);
    d.stop();
    QVERIFY(w.cancelled.isEmpty());
    QVERIFY(w.motions.contains(MotionState::Moving));
    QCOMPARE(d.motionState(), MotionState::Idle);

    const double distance = 0.6, speed = 2.0, expected = distance / speed;
    // The motion began at the last sample still at the start, ended at the first at the target.
    std::int64_t startNs = 0, endNs = 0;
    for (const ConfigurationSample& s : w.samples) {
        if (s.q.alpha[0] == 0.0) startNs = s.hostNs;
        if (same(s.q, target) && endNs == 0) endNs = s.hostNs;
    }
    QVERIFY(startNs > 0 && endNs > startNs);
    const std::vector<ConfigurationSample> moving = during(w.samples, alpha(1), 0.0, distance);
    QVERIFY2(moving.size() >= 40, qPrintable(QString::number(moving.size())));
    for (const ConfigurationSample& s : moving) {
        // On the line from the start at the speed limit: alpha = v (t - t0), the host clock's
        // nanoseconds (the position is computed for the sample's hostNs), within 1e-9 rad.
        QVERIFY(std::abs(s.q.alpha[0] - speed * seconds(s.hostNs - startNs)) < 1e-9);
        // Coordinated: beta_1 / alpha_1 stays -0.001 / 0.6.
        QVERIFY(std::abs(s.q.beta[0] / s.q.alpha[0] - (-0.001 / 0.6)) < 1e-9);
        QVERIFY(seconds(s.hostNs - startNs) < expected);
    }
    // Reached no earlier than distance / speed, and at the first report after it: within one
    // period (5 ms) plus scheduling delay; 50 ms allowed for a loaded machine.
    const double measured = seconds(endNs - startNs);
    qInfo(
        "reach time %.6f s, expected %.6f s (distance %.3f rad at %.1f rad/s), %zu samples "
        "moving",
        measured, expected, distance, speed, moving.size());
    QVERIFY2(measured >= expected - 1e-9 && measured <= expected + 0.005 + 0.050,
             qPrintable(QString::number(measured)));
    QVERIFY(same(d.actualConfiguration()->q, target));
}

void TestFakeDrive::rigSpeedLimitCapsTheSetting() {
    FakeDriveDevice d(settingsAt(200, 2.0, 0.01));
    d.setDriveLimits({DofLimits{alpha(2), -1, 1, 0.5}});
    QCOMPARE(d.speedOf(alpha(1)), 2.0);
    QCOMPARE(d.speedOf(alpha(2)), 0.5);
    QCOMPARE(d.speedOf(beta(1)), 0.01);
    Watcher w(d);
    QVERIFY(d.start());
    QVERIFY(w.waitFor([&] { return !w.samples.empty(); }));
    const SetpointId id = d.moveTo(config(0, 0, 0.1, 0));  // 0.2 s at 0.5 rad/s
    QVERIFY(w.waitFor([&] { return w.reached.contains(id); }));
    d.stop();
    std::int64_t startNs = 0;
    for (const ConfigurationSample& s : w.samples)
        if (s.q.alpha[1] == 0.0) startNs = s.hostNs;
    const auto moving = during(w.samples, alpha(2), 0.0, 0.1);
    QVERIFY(moving.size() >= 20);
    for (const ConfigurationSample& s : moving)
        QVERIFY(std::abs(s.q.alpha[1] - 0.5 * seconds(s.hostNs - startNs)) < 1e-9);
}

void TestFakeDrive::reportsAtItsRate() {
    FakeDriveDevice d(settingsAt(250));
    Watcher w(d);
    QVERIFY(d.start());
    w.collect(1000);
    d.stop();
    w.drain();
    QVERIFY(w.samples.size() > 100);
    for (std::size_t i = 0; i < w.samples.size(); ++i) {
        QCOMPARE(w.samples[i].sequence, static_cast<std::int64_t>(i));
        if (i > 0) QVERIFY(w.samples[i].hostNs > w.samples[i - 1].hostNs);
    }
    const double span = seconds(w.samples.back().hostNs - w.samples.front().hostNs);
    const double rate = static_cast<double>(w.samples.size() - 1) / span;
    qInfo("fake drive: %.1f reports/s at rate_hz 250", rate);
    QVERIFY2(std::abs(rate - 250) < 0.05 * 250, qPrintable(QString::number(rate)));
    QCOMPARE(d.drops().configurations, std::int64_t{0});
}

void TestFakeDrive::homesToTheHomeConfiguration() {
    FakeDriveDevice d(settingsAt(200, 4.0, 0.05));
    d.setRobot(test::paperTwoTubeRobot());
    Watcher w(d);
    QVERIFY(d.start());
    const Configuration away = config(0.4, -0.01, -0.2, -0.005);
    const SetpointId move = d.moveTo(away);
    QVERIFY(w.waitFor([&] { return w.reached.contains(move); }));
    const SetpointId home = d.home();
    QVERIFY(w.waitFor([&] { return w.motions.contains(MotionState::Homing); }));
    QVERIFY(w.waitFor([&] { return w.reached.contains(home); }));
    QCOMPARE(d.motionState(), MotionState::Idle);
    QVERIFY(same(d.actualConfiguration()->q, Configuration::home(2)));
    QVERIFY(same(d.commandedConfiguration(), Configuration::home(2)));
    // Homing took max(0.4 / 4, 0.01 / 0.05) = 0.2 s (beta_1 is the slow one).
    std::int64_t startNs = 0, endNs = 0;
    for (const ConfigurationSample& s : w.samples) {
        if (same(s.q, away)) startNs = s.hostNs;
        if (same(s.q, Configuration::home(2)) && startNs > 0 && endNs == 0) endNs = s.hostNs;
    }
    const double measured = seconds(endNs - startNs);
    qInfo("homing %.6f s, expected 0.2 s", measured);
    QVERIFY(measured >= 0.2 - 1e-9 && measured <= 0.2 + 0.055);
    d.stop();
}

void TestFakeDrive::feedHoldAndResume() {
    FakeDriveDevice d(settingsAt(200, 1.0));
    Watcher w(d);
    QVERIFY(d.start());
    const SetpointId id = d.moveTo(config(0.5, 0, 0, 0));  // 0.5 s
    QVERIFY(w.waitFor([&] { return !w.samples.empty() && w.samples.back().q.alpha[0] > 0.1; }));
    d.feedHold();
    QVERIFY(w.waitFor([&] { return d.motionState() == MotionState::Holding; }));
    w.collect(20);  // the report of the moment it held
    const std::size_t held = w.samples.size();
    const double where = w.samples.back().q.alpha[0];
    QVERIFY(where > 0.1 && where < 0.5);
    // Set-points are refused while holding (the base class), the hold keeps its place.
    QSignalSpy rejected(&d, &DriveDevice::setpointRejected);
    d.moveTo(config(0.2, 0, 0, 0));
    QCOMPARE(rejected.count(), 1);
    w.collect(200);
    QVERIFY(w.samples.size() > held + 20);
    for (std::size_t i = held; i < w.samples.size(); ++i) QCOMPARE(w.samples[i].q.alpha[0], where);
    QVERIFY(!w.reached.contains(id));
    d.resume();
    QVERIFY(w.waitFor([&] { return w.reached.contains(id); }));
    QVERIFY(w.motions.lastIndexOf(MotionState::Moving) > w.motions.indexOf(MotionState::Holding));
    QCOMPARE(d.actualConfiguration()->q.alpha[0], 0.5);
    // After the resume it moves at its speed again, from where it held.
    std::int64_t resumedNs = 0;
    for (const ConfigurationSample& s : w.samples)
        if (s.q.alpha[0] == where) resumedNs = s.hostNs;
    for (const ConfigurationSample& s : during(w.samples, alpha(1), where, 0.5))
        if (s.hostNs > resumedNs)
            QVERIFY(std::abs(s.q.alpha[0] - where - 1.0 * seconds(s.hostNs - resumedNs)) < 1e-9);
    d.stop();
}

void TestFakeDrive::stopMotionStopsWhereItIs() {
    FakeDriveDevice d(settingsAt(200, 1.0));
    Watcher w(d);
    QVERIFY(d.start());
    const SetpointId id = d.moveTo(config(1.0, 0, 0, 0));
    QVERIFY(w.waitFor([&] { return !w.samples.empty() && w.samples.back().q.alpha[0] > 0.05; }));
    d.stopMotion();
    QVERIFY(w.cancelled.contains(id));
    QVERIFY(w.waitFor([&] { return d.motionState() == MotionState::Idle; }));
    w.collect(50);
    const double where = w.samples.back().q.alpha[0];
    QVERIFY(where > 0.05 && where < 1.0);
    QCOMPARE(d.commandedConfiguration().alpha[0], where);  // the drive's own word on it
    w.collect(50);
    QCOMPARE(w.samples.back().q.alpha[0], where);
    QVERIFY(!w.reached.contains(id));
    // An emergency stop while moving: feed hold, reset, idle where it stopped.
    const SetpointId again = d.moveTo(config(1.0, 0, 0, 0));
    QVERIFY(w.waitFor([&] { return w.samples.back().q.alpha[0] > where + 0.05; }));
    d.emergencyStop();
    QVERIFY(w.cancelled.contains(again));
    QVERIFY(w.waitFor([&] { return d.motionState() == MotionState::Idle; }));
    w.collect(30);
    QVERIFY(w.samples.back().q.alpha[0] < 1.0);
    d.stop();
}

void TestFakeDrive::alarmRefusesUntilUnlocked() {
    FakeDriveSettings s = settingsAt(200, 0.5);
    s.alarmAfterS = 0.2;
    FakeDriveDevice d(s);
    Watcher w(d);
    QVERIFY(d.start());
    const SetpointId id = d.moveTo(config(1.0, 0, 0, 0));  // 2 s: the alarm comes first
    QVERIFY(w.waitFor([&] { return d.motionState() == MotionState::Alarm; }));
    QVERIFY(w.waitFor([&] { return w.cancelled.contains(id); }));
    QCOMPARE(w.cancelReasons.back(), QStringLiteral("drive in alarm"));
    QVERIFY(w.waitFor([&] { return !w.errors.isEmpty(); }));
    QVERIFY2(w.errors.back().contains("ALARM:1"), qPrintable(w.errors.back()));
    QCOMPARE(d.state(), DeviceState::Running);
    w.collect(30);
    const double where = w.samples.back().q.alpha[0];
    QVERIFY(where > 0.05 && where < 0.2);
    QSignalSpy rejected(&d, &DriveDevice::setpointRejected);
    d.moveTo(config(0.2, 0, 0, 0));
    d.jog(alpha(1), 0.1);
    QCOMPARE(rejected.count(), 2);
    d.unlock();
    QVERIFY(w.waitFor([&] { return d.motionState() == MotionState::Idle; }));
    const SetpointId after = d.moveTo(config(0.3, 0, 0, 0));
    QCOMPARE(rejected.count(), 2);
    QVERIFY(w.waitFor([&] { return w.reached.contains(after); }));
    d.stop();
}

void TestFakeDrive::onlyMappedDofsMove() {
    FakeDriveSettings s = settingsAt(200, 4.0, 0.05);
    s.dofs = QStringLiteral("alpha_2,alpha_1");
    FakeDriveDevice d(s);
    QCOMPARE(d.mappedDofs(), (QList<Dof>{alpha(1), alpha(2)}));
    Watcher w(d);
    QVERIFY(d.start());
    const SetpointId id = d.moveTo(config(0.2, -0.05, -0.2, -0.02));
    QVERIFY(w.waitFor([&] { return w.reached.contains(id); }));
    QVERIFY(same(d.actualConfiguration()->q, config(0.2, 0, -0.2, 0)));
    for (const ConfigurationSample& c : w.samples) {
        QCOMPARE(c.q.beta[0], 0.0);
        QCOMPARE(c.q.beta[1], 0.0);
    }
    d.stop();
}

void TestFakeDrive::robotGivesTheTubeCount() {
    FakeDriveDevice d(settingsAt(100));
    d.setRobot(test::nitinolThreeTubeRobot());
    QCOMPARE(d.mappedDofs().size(), 6);
    Watcher w(d);
    QVERIFY(d.start());
    QVERIFY(w.waitFor([&] { return !w.samples.empty(); }));
    QCOMPARE(w.samples.front().q.tubeCount, 3);
    d.stop();
}

void TestFakeDrive::silentKeepsRunningWithoutSamples() {
    FakeDriveDevice d(withFault(settingsAt(200), FakeFault::Silent, 0.2));
    Watcher w(d);
    QVERIFY(d.start());
    w.collect(600);
    QVERIFY(w.samples.size() > 10);
    const std::size_t before = w.samples.size();
    w.collect(300);
    QCOMPARE(w.samples.size(), before);  // silent for 0.3 s
    QCOMPARE(d.state(), DeviceState::Running);
    QVERIFY(seconds(w.samples.back().hostNs - w.samples.front().hostNs) < 0.25);
    d.stop();
}

void TestFakeDrive::garbageIsNonFiniteAndOutOfSequence() {
    FakeDriveDevice d(withFault(settingsAt(200), FakeFault::Garbage, 0.1));
    Watcher w(d);
    QVERIFY(d.start());
    w.collect(400);
    d.stop();
    w.drain();
    int valid = 0, nan = 0, inf = 0, outOfOrder = 0;
    for (std::size_t i = 0; i < w.samples.size(); ++i) {
        const ConfigurationSample& c = w.samples[i];
        if (std::isnan(c.q.alpha[0]))
            ++nan;
        else if (std::isinf(c.q.alpha[0]))
            ++inf;
        else
            ++valid;
        if (i > 0 && c.sequence != w.samples[i - 1].sequence + 1) ++outOfOrder;
        QCOMPARE(c.q.tubeCount, 2);
    }
    QVERIFY(valid >= 5);
    QVERIFY(nan >= 10 && inf >= 10);
    QVERIFY(outOfOrder >= 20);
    // The getter keeps the last valid report.
    QVERIFY(std::isfinite(d.actualConfiguration()->q.alpha[0]));
    QCOMPARE(d.state(), DeviceState::Stopped);
}

void TestFakeDrive::floodIsCountedAsDrops() {
    FakeDriveSettings s = withFault(settingsAt(100), FakeFault::Flood);
    s.queueCapacity = 64;
    FakeDriveDevice d(s);
    Watcher w(d);
    QVERIFY(d.start());
    w.collect(300);
    QCOMPARE(d.state(), DeviceState::Running);
    d.stop();
    w.drain();
    const DropCounts drops = d.drops();
    qInfo("flood: %zu samples taken, %lld dropped", w.samples.size(),
          static_cast<long long>(drops.configurations));
    QVERIFY(drops.configurations > 1000);
    QVERIFY(w.samples.size() > 64);
    QCOMPARE(d.pushedSamples(), static_cast<std::int64_t>(w.samples.size()));
}

void TestFakeDrive::disconnectsAndReconnects() {
    FakeDriveSettings s = settingsAt(200, 0.5);
    s.faults.disconnectAfterS = 0.2;
    s.faults.reconnectAfterS = 0.3;
    FakeDriveDevice d(s);
    Watcher w(d);
    QVERIFY(d.start());
    const SetpointId id = d.moveTo(config(1.0, 0, 0, 0));
    QVERIFY(w.waitFor([&] { return d.state() == DeviceState::Reconnecting; }));
    QVERIFY(w.waitFor([&] { return w.cancelled.contains(id); }));
    QCOMPARE(w.cancelReasons.back(), QStringLiteral("device reconnecting"));
    QSignalSpy rejected(&d, &DriveDevice::setpointRejected);
    d.moveTo(config(0.1, 0, 0, 0));
    QCOMPARE(rejected.count(), 1);
    QVERIFY(rejected.at(0).at(1).toString().contains("reconnecting"));
    // The state is read at once, its stateChanged signal arrives queued: wait for both (under
    // ASan on a loaded machine the signal came after the state, and the compare failed).
    QVERIFY(w.waitFor([&] {
        return d.state() == DeviceState::Running && !w.states.isEmpty() &&
               w.states.back() == DeviceState::Running;
    }));
    QVERIFY(w.states.contains(DeviceState::Reconnecting));
    w.collect(100);
    // No report while the link was down: a gap of at least reconnect_after_s.
    const double gap = seconds(largestGapNs(w.samples));
    QVERIFY2(gap >= 0.3, qPrintable(QString::number(gap)));
    // Stopped where the link dropped; commands work again.
    const SetpointId after = d.moveTo(config(0.0, 0, 0, 0));
    QVERIFY(w.waitFor([&] { return w.reached.contains(after); }));
    d.stop();
}

void TestFakeDrive::settingsFromJson() {
    const FakeDriveSettings d = FakeDriveSettings::fromJson({});
    QCOMPARE(d.rateHz, 100.0);
    QCOMPARE(d.tubes, 2);
    QCOMPARE(d.maxSpeedRadS, 1.0);
    QCOMPARE(d.maxSpeedMS, 0.01);
    QCOMPARE(d.faults.fault, FakeFault::None);
    QCOMPARE(d.mappedDofs(2).size(), 4);
    const QJsonObject j{{"rate_hz", 50},
                        {"tubes", 3},
                        {"dofs", "beta_3,alpha_1"},
                        {"max_speed_rad_s", 0.5},
                        {"fault", "flood"},
                        {"fault_after_s", 2},
                        {"alarm_after_s", 5},
                        {"disconnect_after_s", 1}};
    const FakeDriveSettings s = FakeDriveSettings::fromJson(j);
    QCOMPARE(s.rateHz, 50.0);
    QCOMPARE(s.tubes, 3);
    QCOMPARE(s.mappedDofs(3), (QList<Dof>{alpha(1), beta(3)}));
    QCOMPARE(s.mappedDofs(2), QList<Dof>{alpha(1)});
    QCOMPARE(s.faults.fault, FakeFault::Flood);
    QCOMPARE(s.faults.faultAfterS, 2.0);
    QCOMPARE(s.faults.disconnectAfterS, 1.0);
    QCOMPARE(s.alarmAfterS, 5.0);
    const FakeDriveSettings back = FakeDriveSettings::fromJson(s.toJson());
    QCOMPARE(back.toJson(), s.toJson());
    FakeDriveFactory f;
    QCOMPARE(f.probe({}), Presence::Yes);
    QCOMPARE(f.uriSchemes(), QStringList{"fakedrive"});
}

void TestFakeDrive::settingsErrors_data() {
    QTest::addColumn<QJsonObject>("json");
    QTest::addColumn<QString>("field");
    QTest::newRow("rate") << QJsonObject{{"rate_hz", 0}} << "rate_hz";
    QTest::newRow("tubes") << QJsonObject{{"tubes", 9}} << "tubes";
    QTest::newRow("dof name") << QJsonObject{{"dofs", "alpha_1,gamma_2"}} << "dofs";
    QTest::newRow("dof twice") << QJsonObject{{"dofs", "alpha_1,alpha_1"}} << "dofs";
    QTest::newRow("speed") << QJsonObject{{"max_speed_m_s", 0}} << "max_speed_m_s";
    QTest::newRow("fault") << QJsonObject{{"fault", "fire"}} << "fault";
    QTest::newRow("unknown") << QJsonObject{{"speed", 1}} << "speed";
}

void TestFakeDrive::settingsErrors() {
    QFETCH(QJsonObject, json);
    QFETCH(QString, field);
    QString what;
    QCOMPARE(refusedField<FakeDriveSettings>(json, &what), field);
    QVERIFY(what.startsWith("fakedrive settings: "));
    FakeDriveFactory f;
    QVERIFY_THROWS_EXCEPTION(DeviceFactory::SettingsError, f.probe(json));
}

QTEST_GUILESS_MAIN(TestFakeDrive)
#include "tst_fake_drive.moc"
