// Issue 10's Net F/T soak target: the loopback fake sensor (ctr/devices/fake_netft.h) at 7 kHz
// for 60 s through the real NetFtDevice into the real estimator worker: no sample lost anywhere
// (none lost on the wire, none late or duplicated, none garbage, none dropped at the device's
// queue, none skipped by the worker, none out of order), and the snapshots the GUI would see
// carry the fake's wrench of their time exactly. CTRSENSE_SOAK_SECONDS shortens it. Label slow.
#include <QtTest>

#include <algorithm>
#include <cmath>

#include "ctr/devices/fake_netft.h"
#include "ctr/devices/netft_device.h"
#include "estimator_worker.h"
#include "test_robots.h"

using namespace ctr;

class TestNetFtSoak : public QObject {
    Q_OBJECT
private slots:
    void sevenKilohertzForSixtySeconds();
};

void TestNetFtSoak::sevenKilohertzForSixtySeconds() {
    const double seconds = qEnvironmentVariableIsSet("CTRSENSE_SOAK_SECONDS")
                               ? qEnvironmentVariable("CTRSENSE_SOAK_SECONDS").toDouble()
                               : 60.0;
    const Robot robot = test::paperTwoTubeRobot();
    devices::FakeNetFtOptions fo;
    fo.rateHz = 7000;
    fo.ftRateHz = 7000;
    devices::FakeNetFt fake(fo);
    devices::NetFtSettings s;
    s.address = QStringLiteral("127.0.0.1");
    s.port = fake.port();
    s.rateHz = 7000;
    s.ftRateHz = 7000;
    devices::NetFtDevice netft(s);
    pipeline::EstimatorWorker worker(robot, pipeline::WorkerSettings{});
    QVERIFY(worker.attach(&netft));
    QVERIFY(worker.start());
    QVERIFY(netft.start());

    // Look at the newest snapshot five times a second, as the GUI would: its raw reading is the
    // fake's record of its time.
    QElapsedTimer clock;
    clock.start();
    int looked = 0;
    double worst = 0;
    while (clock.elapsed() < static_cast<qint64>(seconds * 1000)) {
        QTest::qWait(200);
        if (!worker.output().update()) continue;
        const Snapshot& o = worker.output().front();
        if (o.sequence < 0) continue;
        const auto c = fake.countsAt(o.t);
        for (int i = 0; i < 3; ++i) {
            const auto k = static_cast<std::size_t>(i);
            worst = std::max(worst, std::fabs(o.raw_S.force[i] - c[k] / fo.countsPerForce));
            worst = std::max(worst, std::fabs(o.raw_S.moment[i] - c[k + 3] / fo.countsPerTorque));
        }
        ++looked;
    }
    netft.stop();
    QTRY_VERIFY_WITH_TIMEOUT((worker.output().update(), netft.wrenches().size() == 0), 10000);
    QTest::qWait(50);
    worker.output().update();
    const Snapshot& o = worker.output().front();
    const devices::NetFtStats st = netft.stats();
    const devices::FakeNetFtCounts fc = fake.counts();
    const double elapsed = static_cast<double>(clock.elapsed()) / 1000.0;
    qInfo(
        "netft soak: %.0f s at 7 kHz: the fake sent %llu records (%llu late bursts), the device "
        "received %llu and pushed %llu; lost %llu, late %llu, duplicates %llu, garbage %llu, "
        "dropped at the queue %lld; the worker took %lld, estimated %lld, skipped %lld, failed "
        "%lld, %lld out of order; received / wall time %.1f Hz; %d snapshots checked, largest raw "
        "error %.3g",
        seconds, static_cast<unsigned long long>(fc.sent),
        static_cast<unsigned long long>(fc.lateBursts),
        static_cast<unsigned long long>(st.received), static_cast<unsigned long long>(st.pushed),
        static_cast<unsigned long long>(st.lost), static_cast<unsigned long long>(st.late),
        static_cast<unsigned long long>(st.duplicates), static_cast<unsigned long long>(st.garbage),
        static_cast<long long>(netft.drops().wrenches), static_cast<long long>(o.samples),
        static_cast<long long>(o.estimates), static_cast<long long>(o.skipped),
        static_cast<long long>(o.failed), static_cast<long long>(o.outOfOrder),
        static_cast<double>(st.received) / elapsed, looked, worst);
    QVERIFY(o.samples >= static_cast<std::int64_t>(0.95 * 7000 * seconds));
    // Nothing lost on the wire: no gap in rdt_sequence (lost == 0 below) and every record the
    // fake sent was received, but for those still in flight when stop() closed the socket
    // (the fake stops streaming when the Stop request arrives, a period or two later).
    QVERIFY2(fc.sent >= st.received && fc.sent - st.received <= 3,
             qPrintable(QString("sent %1, received %2").arg(fc.sent).arg(st.received)));
    QCOMPARE(st.lost + st.late + st.duplicates + st.garbage + st.restarts, std::uint64_t{0});
    QCOMPARE(netft.lostSamples(), std::int64_t{0});
    QCOMPARE(netft.drops().wrenches, std::int64_t{0});
    QCOMPARE(o.skipped, std::int64_t{0});
    QCOMPARE(o.outOfOrder, std::int64_t{0});
    QCOMPARE(o.samples, static_cast<std::int64_t>(st.pushed));
    QCOMPARE(o.samples, o.sequence + 1);  // every sample from 0 to the last
    if (o.failed != 0)
        for (int i = 0; i < kEstimateStatusCount; ++i)
            if (o.statusCounts.counts[i] != 0)
                qInfo("status %s: %lld", toString(static_cast<EstimateStatus>(i)),
                      static_cast<long long>(o.statusCounts.counts[i]));
    QCOMPARE(o.failed, std::int64_t{0});
    QVERIFY(looked >= static_cast<int>(seconds * 4));
    QVERIFY2(worst <= 1e-9, qPrintable(QString::number(worst)));
    worker.stop();
}

QTEST_GUILESS_MAIN(TestNetFtSoak)
#include "tst_netft_soak.moc"
