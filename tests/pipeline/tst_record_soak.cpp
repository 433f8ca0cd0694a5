// Issue 11's recording soak: the simulated sensor at 8 kHz (real-time pacing, the paper's sweep
// so that configurations flow too, markers at 100 Hz) into the estimator for 60 s
// (CTRSENSE_SOAK_SECONDS shortens it) with a record tap attached, estimates on, drained by a
// recorder thread that formats every record as a CSV row would be and stalls once for 2 s (an
// fsync on a slow disk): no record lost, none overflowed, every wrench sample from 0 to the
// last once and in order, and the estimator still estimates every sample (none skipped).
// It is issue 9's soak as well (8 kHz for 60 s into the estimator: none dropped at the device,
// none skipped, none out of order, every sequence number), with a recording on top: the old
// tst_soak ran the same without the tap and checked a subset of this. Label slow.
#include <QtTest>

#include "qtest_ctr.h"  // QCOMPARE on ctrsense enums prints names (the toString trap)

#include <algorithm>
#include <atomic>
#include <charconv>
#include <chrono>
#include <thread>

#include "ctr/devices/simulator_device.h"
#include "estimator_worker.h"
#include "record_tap.h"
#include "test_robots.h"

using namespace ctr;
using ctr::pipeline::RecordTap;

namespace {

/// The recorder's side: drains every queue, checks each stream's sequence numbers, and
/// formats each record's numbers into a scratch line (the cost of a CSV writer without the disk).
struct Recorder {
    Recorder(RecordTap& t, double stallAt, double stall)
        : tap(t), stallAtS(stallAt), stallS(stall) {}
    RecordTap& tap;
    double stallAtS, stallS;
    std::atomic<bool> done{false};
    std::int64_t wrenches = 0, configurations = 0, markers = 0, estimates = 0;
    std::int64_t wrenchGaps = 0, configurationGaps = 0, markerGaps = 0, estimateGaps = 0;
    std::int64_t skippedRecords = 0, okEstimates = 0;
    std::size_t maxWrenchBacklog = 0;
    std::size_t bytes = 0;  // formatted, so that the formatting is not optimised away
    char line[512] = {};

    void put(double v, char*& p) {
        p = std::to_chars(p, line + sizeof line, v).ptr;
        *p++ = ',';
    }
    void run() {
        const auto start = std::chrono::steady_clock::now();
        bool stalled = false;
        std::int64_t nextWrench = 0, nextConfiguration = 0, nextMarker = 0, nextEstimate = 0;
        pipeline::WrenchRecord w;
        pipeline::ConfigurationRecord c;
        pipeline::MarkerRecord m;
        pipeline::EstimateRecord e;
        for (;;) {
            const bool last = done.load(std::memory_order_acquire);
            const double elapsed =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
            if (!stalled && elapsed >= stallAtS) {
                stalled = true;
                std::this_thread::sleep_for(std::chrono::duration<double>(stallS));
            }
            maxWrenchBacklog = std::max(maxWrenchBacklog, tap.wrenches().size());
            while (tap.wrenches().tryPop(w)) {
                wrenchGaps += w.sample.sequence != nextWrench;
                nextWrench = w.sample.sequence + 1;
                skippedRecords += w.skipped;
                char* p = line;
                put(static_cast<double>(w.acquiredNs()) * 1e-9, p);
                for (int i = 0; i < 3; ++i) put(w.sample.raw_S.force[i], p);
                for (int i = 0; i < 3; ++i) put(w.sample.raw_S.moment[i], p);
                bytes += static_cast<std::size_t>(p - line);
                ++wrenches;
            }
            while (tap.configurations().tryPop(c)) {
                configurationGaps += c.sample.sequence != nextConfiguration;
                nextConfiguration = c.sample.sequence + 1;
                char* p = line;
                for (int i = 0; i < c.sample.q.tubeCount; ++i) {
                    put(c.sample.q.alpha[static_cast<std::size_t>(i)], p);
                    put(c.sample.q.beta[static_cast<std::size_t>(i)], p);
                }
                bytes += static_cast<std::size_t>(p - line);
                ++configurations;
            }
            while (tap.markers().tryPop(m)) {
                markerGaps += m.frame.sequence != nextMarker;
                nextMarker = m.frame.sequence + 1;
                for (int k = 0; k < m.frame.count; ++k) {
                    char* p = line;
                    for (int i = 0; i < 3; ++i) put(m.frame.p_W[static_cast<std::size_t>(k)][i], p);
                    bytes += static_cast<std::size_t>(p - line);
                }
                ++markers;
            }
            while (tap.estimates().tryPop(e)) {
                estimateGaps += e.sequence != nextEstimate;
                nextEstimate = e.sequence + 1;
                okEstimates += e.status == EstimateStatus::Ok;
                char* p = line;
                for (int i = 0; i < 3; ++i) put(e.p_B[i], p);
                for (int i = 0; i < 9; ++i) put(e.R_B.data()[i], p);
                bytes += static_cast<std::size_t>(p - line);
                ++estimates;
            }
            if (last) return;
            // A recorder wakes on a timer (the lead's flushes every <= 100 ms); 10 ms here.
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
        }
    }
};

}  // namespace

class TestRecordSoak : public QObject {
    Q_OBJECT
private slots:
    void eightKilohertzRecordedForSixtySeconds();
};

void TestRecordSoak::eightKilohertzRecordedForSixtySeconds() {
    const double seconds = qEnvironmentVariableIsSet("CTRSENSE_SOAK_SECONDS")
                               ? qEnvironmentVariable("CTRSENSE_SOAK_SECONDS").toDouble()
                               : 60.0;
    const Robot robot = test::paperTwoTubeRobot();
    devices::SimulatorSettings s;
    s.sampleRateHz = 8000;
    s.pacing = devices::Pacing::Realtime;
    s.markerRateHz = 100;
    s.script = devices::SimulatorScriptKind::PaperSweep;
    devices::SimulatorDevice sim(robot, s);
    pipeline::RecordTapOptions options;
    options.estimates = true;
    RecordTap tap(options);  // the default capacities: 16 s of wrenches at 8 kHz
    // The stall: 2 s a third of the way in (shorter runs: a third of the run).
    Recorder recorder(tap, seconds / 3, std::min(2.0, seconds / 3));
    std::thread recorderThread([&recorder] { recorder.run(); });

    pipeline::EstimatorWorker worker(robot, pipeline::WorkerSettings{});
    QVERIFY(worker.attach(&sim));
    worker.setRecordTap(&tap);  // before start: every sample from the first
    QVERIFY(worker.start());
    QVERIFY(sim.start());
    QTest::qWait(static_cast<int>(seconds * 1000));
    sim.stop();
    // Let the worker drain what is queued, then detach: the tap's counts are final.
    QTRY_VERIFY_WITH_TIMEOUT((worker.output().update(), sim.wrenches().size() == 0), 10000);
    QTest::qWait(50);
    worker.setRecordTap(nullptr);
    worker.output().update();
    const Snapshot o = worker.output().front();
    recorder.done.store(true, std::memory_order_release);
    recorderThread.join();
    const devices::DropCounts drops = sim.drops();

    qInfo(
        "record soak: %.0f s at 8 kHz, recorder stalled %.1f s once: %lld samples (%lld "
        "estimated ok, %lld skipped, %lld failed, %lld dropped at the device); records: "
        "%lld wrenches, %lld configurations, %lld marker frames, %lld estimates; lost %lld "
        "(wrenches %lld, configurations %lld, markers %lld, estimates %lld); largest wrench "
        "backlog in the tap %zu of %zu; %.0f MB formatted",
        seconds, recorder.stallS, static_cast<long long>(o.samples),
        static_cast<long long>(o.estimates), static_cast<long long>(o.skipped),
        static_cast<long long>(o.failed), static_cast<long long>(drops.wrenches),
        static_cast<long long>(recorder.wrenches), static_cast<long long>(recorder.configurations),
        static_cast<long long>(recorder.markers), static_cast<long long>(recorder.estimates),
        static_cast<long long>(tap.lost()), static_cast<long long>(tap.wrenchCounts().lost),
        static_cast<long long>(tap.configurationCounts().lost),
        static_cast<long long>(tap.markerCounts().lost),
        static_cast<long long>(tap.estimateCounts().lost), recorder.maxWrenchBacklog,
        tap.wrenches().capacity(), static_cast<double>(recorder.bytes) * 1e-6);

    QVERIFY(o.samples >= static_cast<std::int64_t>(0.95 * 8000 * seconds));
    // The estimator: every sample estimated (or failed by the gate), none skipped, none lost.
    QCOMPARE(drops.wrenches, std::int64_t{0});
    QCOMPARE(o.skipped, std::int64_t{0});
    QCOMPARE(o.outOfOrder, std::int64_t{0});
    QCOMPARE(o.samples, o.sequence + 1);
    QCOMPARE(o.estimates + o.failed, o.samples);
    // The recording: nothing lost, every record once and in order.
    QCOMPARE(tap.lost(), std::int64_t{0});
    QCOMPARE(recorder.wrenches, o.samples);
    QCOMPARE(recorder.wrenchGaps, std::int64_t{0});
    QCOMPARE(recorder.skippedRecords, std::int64_t{0});
    QCOMPARE(recorder.estimates, o.samples);
    QCOMPARE(recorder.estimateGaps, std::int64_t{0});
    QCOMPARE(recorder.okEstimates, o.estimates);
    QVERIFY(recorder.configurations > 0);
    QCOMPARE(recorder.configurationGaps, std::int64_t{0});
    QCOMPARE(recorder.configurations, tap.configurationCounts().offered);
    QVERIFY(recorder.markers >= static_cast<std::int64_t>(0.9 * 100 * seconds));
    QCOMPARE(recorder.markerGaps, std::int64_t{0});
    // The stall really filled the queue (the test would prove nothing otherwise): 2 s at 8 kHz.
    QVERIFY(recorder.maxWrenchBacklog >= static_cast<std::size_t>(0.8 * 8000 * recorder.stallS));
    worker.stop();
}

QTEST_GUILESS_MAIN(TestRecordSoak)
#include "tst_record_soak.moc"
