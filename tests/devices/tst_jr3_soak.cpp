// Issue 10's JR3 target: the device polling a fake board (fake_jr3_board.h) at 8 kHz for 60 s,
// paced by deadlines, into the real estimator worker: missed deadlines counted (the issue's
// target, 0.1 %, is beyond this virtual machine: see the bound below),
// and no sample lost in the pipeline (none dropped at the queue, none skipped by the worker, none
// out of order). Label slow (a minute of wall time); CTRSENSE_SOAK_SECONDS shortens it.
#include <QtTest>

#include "ctr/devices/jr3_device.h"
#include "estimator_worker.h"
#include "fake_jr3_board.h"
#include "test_robots.h"

using namespace ctr;

class TestJr3Soak : public QObject {
    Q_OBJECT
private slots:
    void eightKilohertzForSixtySeconds();
};

void TestJr3Soak::eightKilohertzForSixtySeconds() {
    const double seconds = qEnvironmentVariableIsSet("CTRSENSE_SOAK_SECONDS")
                               ? qEnvironmentVariable("CTRSENSE_SOAK_SECONDS").toDouble()
                               : 60.0;
    test::FakeJr3Board board;
    // Small loads (mN, tenths of mN·m: full scales 100/200/400 N, 5/6/7 N·m).
    board.setCounts(0, 0, {{1, -2, 3}, {1, -1, 2}});
    devices::Jr3Settings s;
    s.rateHz = 8000;
    devices::Jr3Device jr3(s, board);
    const Robot robot = test::paperTwoTubeRobot();
    pipeline::EstimatorWorker worker(robot, pipeline::WorkerSettings{});
    QVERIFY(worker.attach(&jr3));
    QVERIFY(worker.setConfiguration(Configuration::home(2)));  // a sensor alone: the GUI's
    QVERIFY(worker.start());
    QVERIFY2(jr3.start(), qPrintable(jr3.lastError()));
    QTest::qWait(static_cast<int>(seconds * 1000));
    jr3.stop();
    QTRY_VERIFY_WITH_TIMEOUT((worker.output().update(), jr3.wrenches().size() == 0), 10000);
    QTest::qWait(50);
    worker.output().update();
    const Snapshot& o = worker.output().front();
    const devices::Jr3DeadlineStats st = jr3.deadlineStats();
    qInfo("jr3 soak: %.0f s at 8 kHz: %lld deadlines, %lld missed (%.4f %%), max late %.1f us; "
          "%lld samples, %lld estimated, %lld skipped, %lld failed, %lld dropped at the device, "
          "%lld out of order",
          seconds, static_cast<long long>(st.deadlines), static_cast<long long>(st.missed),
          100.0 * st.missedFraction(), double(st.maxLateNs) * 1e-3,
          static_cast<long long>(o.samples), static_cast<long long>(o.estimates),
          static_cast<long long>(o.skipped), static_cast<long long>(o.failed),
          static_cast<long long>(jr3.drops().wrenches), static_cast<long long>(o.outOfOrder));
    for (int i = 0; i < kEstimateStatusCount; ++i)
        if (o.statusCounts.counts[i] != 0)
            qInfo("jr3 soak: status %s: %lld", toString(static_cast<EstimateStatus>(i)),
                  static_cast<long long>(o.statusCounts.counts[i]));
    QVERIFY(st.deadlines + st.missed >= static_cast<std::int64_t>(0.99 * 8000 * seconds));
    // The target is 0.1 %. This 2-core virtual machine cannot give it: its hypervisor
    // stops a virtual CPU for 0.5-2 ms some 15-20 times in 10 s whenever the other one is busy
    // (a bare 20-line poller spinning to 8 kHz deadlines misses 0.19 % beside any other load,
    // 0.012 % on an idle machine; docs/hardware.md), and the estimator worker keeps the other
    // one busy. Measured here: 0.16-0.22 %. The bound below catches a pacing that regresses
    // (sleeping at normal priority missed 1.5-16 % on this machine).
    QVERIFY2(st.missedFraction() < 0.005, "missed deadlines at or above 0.5 %");
    QCOMPARE(st.readErrors, std::int64_t{0});
    QCOMPARE(jr3.drops().wrenches, std::int64_t{0});
    QCOMPARE(o.skipped, std::int64_t{0});
    QCOMPARE(o.outOfOrder, std::int64_t{0});
    QCOMPARE(o.samples, st.deadlines);  // every sample read reached the worker
    QCOMPARE(o.estimates, o.samples);   // and was estimated
    QCOMPARE(o.samples, o.sequence + 1);
    worker.stop();
}

QTEST_GUILESS_MAIN(TestJr3Soak)
#include "tst_jr3_soak.moc"
