// Issue 9's soak target: the simulated sensor at 8 kHz (real-time pacing) into the estimator
// for 60 s: no sample lost anywhere in the pipeline (none dropped at the device's queue, none
// skipped by the worker, none out of order). Label slow (a minute of wall time).
#include <QtTest>

#include "ctr/devices/simulator_device.h"
#include "estimator_worker.h"
#include "test_robots.h"

using namespace ctr;

class TestSoak : public QObject {
    Q_OBJECT
private slots:
    void eightKilohertzForSixtySeconds();
};

void TestSoak::eightKilohertzForSixtySeconds() {
    const double seconds = qEnvironmentVariableIsSet("CTRSENSE_SOAK_SECONDS")
                               ? qEnvironmentVariable("CTRSENSE_SOAK_SECONDS").toDouble()
                               : 60.0;
    const Robot robot = test::paperTwoTubeRobot();
    devices::SimulatorSettings s;
    s.sampleRateHz = 8000;
    s.pacing = devices::Pacing::Realtime;
    s.markerRateHz = 100;
    devices::SimulatorDevice sim(robot, s);
    pipeline::EstimatorWorker worker(robot, pipeline::WorkerSettings{});
    QVERIFY(worker.attach(&sim));
    QVERIFY(worker.start());
    QVERIFY(sim.start());
    QTest::qWait(static_cast<int>(seconds * 1000));
    sim.stop();
    // Let the worker drain what is queued.
    QTRY_VERIFY_WITH_TIMEOUT((worker.output().update(), sim.wrenches().size() == 0), 10000);
    QTest::qWait(50);
    worker.output().update();
    const Snapshot& o = worker.output().front();
    const devices::DropCounts drops = sim.drops();
    qInfo("soak: %.0f s at 8 kHz: %lld samples, %lld estimated, %lld skipped, %lld failed, "
          "%lld dropped at the device, %lld out of order",
          seconds, static_cast<long long>(o.samples), static_cast<long long>(o.estimates),
          static_cast<long long>(o.skipped), static_cast<long long>(o.failed),
          static_cast<long long>(drops.wrenches), static_cast<long long>(o.outOfOrder));
    QVERIFY(o.samples >= static_cast<std::int64_t>(0.95 * 8000 * seconds));
    QCOMPARE(drops.wrenches, std::int64_t{0});
    QCOMPARE(o.skipped, std::int64_t{0});
    QCOMPARE(o.outOfOrder, std::int64_t{0});
    QCOMPARE(o.samples, o.sequence + 1);  // every sample from 0 to the last
    worker.stop();
}

QTEST_GUILESS_MAIN(TestSoak)
#include "tst_soak.moc"
