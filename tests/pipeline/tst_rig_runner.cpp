// Issue 9: a rig of several devices (the simulated sensor, a test drive and a test tracker)
// made from URIs, wired to the estimator by their roles, watched and reconnected
// (app/pipeline/rig_runner.h). The devices here are test factories registered in the registry.
#include <QtTest>

#include "qtest_ctr.h"  // QCOMPARE on ctrsense enums prints names (the toString trap)

#include <atomic>
#include <chrono>
#include <cmath>

#include "ctr/devices/device_factory.h"
#include "ctr/devices/device_registry.h"
#include "ctr/devices/rig.h"
#include "ctr/devices/settings_schema.h"
#include "ctr/devices/simulator_device.h"
#include "estimator_worker.h"
#include "rig_runner.h"
#include "test_robots.h"

using namespace ctr;
using namespace ctr::devices;
using ctr::pipeline::EstimatorWorker;
using ctr::pipeline::RigRunner;

namespace {

/// Configurations (a drive) or markers (a tracker) at rate_hz; fails its first `fail_starts`
/// starts (an unplugged device) and falls silent after `silent_after` samples if > 0.
class TestDevice : public Device {
public:
    TestDevice(Capabilities caps, double rateHz, int failStarts, int silentAfter,
               std::atomic<int>* starts)
        : Device(caps), m_rateHz(rateHz), m_failStarts(failStarts), m_silentAfter(silentAfter),
          m_starts(starts) {}
    ~TestDevice() override { stop(); }
    QString kind() const override { return QStringLiteral("testdevice"); }

protected:
    bool open(QString& error) override {
        if (m_starts->fetch_add(1) < m_failStarts) {
            error = QStringLiteral("no such device (unplugged)");
            return false;
        }
        return true;
    }
    void run() override {
        std::int64_t k = 0;
        const auto period = std::chrono::nanoseconds(static_cast<std::int64_t>(1e9 / m_rateHz));
        while (!stopRequested()) {
            if (m_silentAfter <= 0 || k < m_silentAfter) {
                if (capabilities() & Capability::Configurations) {
                    ConfigurationSample c;
                    c.sequence = k;
                    c.q = Configuration::home(2);
                    c.q.alpha[1] = 0.25;
                    pushConfiguration(c);
                } else {
                    MarkerFrame f;
                    f.sequence = k;
                    f.count = 1;
                    f.p_W[0] = Vec3(0, 0, 0.1);
                    pushMarkers(f);
                }
            }
            ++k;
            sleepUnlessStopped(period);
        }
    }

private:
    double m_rateHz;
    int m_failStarts, m_silentAfter;
    std::atomic<int>* m_starts;
};

class TestFactory : public DeviceFactory {
public:
    TestFactory(QString kind, Capabilities caps) : m_kind(std::move(kind)), m_caps(caps) {}
    QString kind() const override { return m_kind; }
    QString displayName() const override { return m_kind; }
    SettingsSchema settingsSchema() const override {
        return SettingsSchema(m_kind, {SettingSpec::real("rate_hz", "Hz", 1, 10000, 100, "rate"),
                                       SettingSpec::integer("fail_starts", "", 0, 100, 0, "fails"),
                                       SettingSpec::integer("silent_after", "", 0, 1e9, 0, "stop")});
    }
    Device* create(const QJsonObject& s, QObject* parent) const override {
        auto* d = new TestDevice(m_caps, s.value("rate_hz").toDouble(),
                                 s.value("fail_starts").toInt(), s.value("silent_after").toInt(),
                                 &starts);
        d->setParent(parent);
        return d;
    }
    mutable std::atomic<int> starts{0};

private:
    QString m_kind;
    Capabilities m_caps;
};

Rig threeDeviceRig(const QString& driveQuery = {}) {
    Rig rig;
    rig.name = "test rig";
    rig.devices = {
        {"sensor", "sim://?rate_hz=1000&marker_rate_hz=0&realistic_noise=0", {RigRole::Wrench}},
        {"drive", "testdrive://?rate_hz=100" + driveQuery, {RigRole::Drive}},
        {"tracker", "testtracker://?rate_hz=50", {RigRole::Tracker}},
    };
    return rig;
}

}  // namespace

class TestRigRunner : public QObject {
    Q_OBJECT
private slots:
    void threeDevicesRunAndAreWiredByRole();
    void missingPluginIsNamedAndTheRestRuns();
    void unpluggedDeviceReconnectsWithBackoff();
    void silentDeviceIsShownSilent();

private:
    void registerAll(DeviceRegistry& r) {
        r.registerFactory(&m_sim);
        r.registerFactory(&m_drive);
        r.registerFactory(&m_tracker);
    }
    SimulatorFactory m_sim;
    TestFactory m_drive{"testdrive", Capability::Configurations};
    TestFactory m_tracker{"testtracker", Capability::Markers};
};

void TestRigRunner::threeDevicesRunAndAreWiredByRole() {
    DeviceRegistry registry;
    registerAll(registry);
    const Robot robot = test::paperTwoTubeRobot();
    RigRunner rig(registry, threeDeviceRig(), robot);
    QCOMPARE(rig.count(), 3);
    for (int i = 0; i < 3; ++i) QVERIFY2(rig.status(i).made, qPrintable(rig.status(i).lastError));
    QCOMPARE(rig.status(0).kind, QString("simulator"));
    EstimatorWorker worker(robot, pipeline::WorkerSettings{});
    QVERIFY(rig.attachTo(worker));
    QVERIFY(worker.start());
    rig.startAll();
    // The estimate uses the drive's configuration (alpha_2 = 0.25), not the simulator's own
    // commanded one (home): the drive holds that role. Markers come from the tracker.
    QTRY_VERIFY_WITH_TIMEOUT((worker.output().update(), worker.output().front().estimates > 200),
                             20000);
    QTRY_VERIFY_WITH_TIMEOUT(
        (worker.output().update(), worker.output().front().q.alpha[1] == 0.25 &&
                                       worker.output().front().markers.count == 1),
        5000);
    QTest::qWait(1100);
    rig.poll(steadyNowNs());
    QTest::qWait(1000);
    rig.poll(steadyNowNs());
    for (int i = 0; i < 3; ++i)
        QCOMPARE(pipeline::stateText(rig.status(i)), QString("running"));
    // Rates over the last second: the sensor 1 kHz, the drive 100 Hz, the tracker 50 Hz
    // (within 20 %: the test machine is loaded).
    QVERIFY2(std::abs(rig.status(0).rateHz - 1000) < 200, qPrintable(QString::number(rig.status(0).rateHz)));
    QVERIFY2(std::abs(rig.status(1).rateHz - 100) < 20, qPrintable(QString::number(rig.status(1).rateHz)));
    QVERIFY2(std::abs(rig.status(2).rateHz - 50) < 10, qPrintable(QString::number(rig.status(2).rateHz)));
    QCOMPARE(rig.status(0).drops, std::int64_t{0});
    worker.stop();
    rig.stopAll();
    QCOMPARE(rig.status(1).state, DeviceState::Stopped);
}

void TestRigRunner::missingPluginIsNamedAndTheRestRuns() {
    DeviceRegistry registry;
    registerAll(registry);
    Rig rig = threeDeviceRig();
    rig.devices[2].uri = "nosuch://?x=1";
    rig.devices[1].uri = "testdrive://?rate_hz=100&speed=3";  // a setting it does not know
    RigRunner runner(registry, rig, test::paperTwoTubeRobot());
    QVERIFY(runner.status(0).made);
    QVERIFY(!runner.status(1).made);
    QVERIFY2(runner.status(1).lastError.contains("speed"), qPrintable(runner.status(1).lastError));
    QVERIFY(!runner.status(2).made);
    QVERIFY2(runner.status(2).lastError.contains("nosuch"), qPrintable(runner.status(2).lastError));
    QCOMPARE(pipeline::stateText(runner.status(2)), QString("not made"));
    runner.startAll();
    QTRY_COMPARE_WITH_TIMEOUT(runner.device(0)->state(), DeviceState::Running, 5000);
    runner.stopAll();
}

void TestRigRunner::unpluggedDeviceReconnectsWithBackoff() {
    // The drive fails its first two starts (unplugged at start, still unplugged at the first
    // retry 0.5 s later), then runs: back within 2 s, without a restart, and said so.
    DeviceRegistry registry;
    registerAll(registry);
    m_drive.starts = 0;
    RigRunner rig(registry, threeDeviceRig("&fail_starts=2"), test::paperTwoTubeRobot());
    QSignalSpy messages(&rig, &RigRunner::message);
    rig.startAll();
    QCOMPARE(rig.device(1)->state(), DeviceState::Error);
    QVERIFY(rig.status(1).lastError.contains("unplugged"));
    const std::int64_t t0 = steadyNowNs();
    QTRY_VERIFY_WITH_TIMEOUT((rig.poll(steadyNowNs()), rig.device(1)->state() == DeviceState::Running),
                             5000);
    const double seconds = static_cast<double>(steadyNowNs() - t0) * 1e-9;
    qInfo("drive running again after %.2f s (%d attempts)", seconds, m_drive.starts.load());
    QCOMPARE(m_drive.starts.load(), 3);
    QVERIFY(seconds < 2.0);  // 0.5 s + 1 s back-off
    bool said = false;
    for (const QList<QVariant>& m : messages) said = said || m.at(0).toString().contains("running again");
    QVERIFY(said);
    // A device the user stopped is not restarted.
    rig.stop(1);
    rig.poll(steadyNowNs() + 60'000'000'000);
    QCOMPARE(rig.device(1)->state(), DeviceState::Stopped);
    rig.stopAll();
}

void TestRigRunner::silentDeviceIsShownSilent() {
    // The drive stops sending after 20 samples (0.2 s) while its thread runs: shown silent
    // within 0.5 s of its last sample.
    DeviceRegistry registry;
    registerAll(registry);
    RigRunner rig(registry, threeDeviceRig("&silent_after=20"), test::paperTwoTubeRobot());
    rig.startAll();
    QTRY_VERIFY_WITH_TIMEOUT((rig.poll(steadyNowNs()), rig.status(1).silent), 5000);
    QCOMPARE(pipeline::stateText(rig.status(1)), QString("silent"));
    QCOMPARE(rig.status(1).samples, std::int64_t{20});
    QVERIFY(!rig.status(2).silent);
    rig.stopAll();
}

QTEST_GUILESS_MAIN(TestRigRunner)
#include "tst_rig_runner.moc"
