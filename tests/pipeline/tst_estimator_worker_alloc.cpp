// The worker's real-time loop allocates nothing (STYLE.md): while it estimates the samples a
// fake device's thread pushes, with every stream in use (configuration samples, marker frames,
// the truth slot the device publishes into every 10 samples, the filter, a tare, the Cosserat
// inverse), every heap allocation in the process is counted (the device thread's too):
// the global operator new is replaced, and on glibc malloc/calloc/realloc too, which also sees
// Eigen's allocations (they bypass operator new). The counting window opens after the first
// estimates (start() allocates, on purpose) and closes when all samples are in; meanwhile this
// thread only sleeps and reads the snapshot (and, in the recording row, drains the record tap:
// issue 11, the tap's pushes on the worker allocate nothing either).
#include <QtTest>

#include "qtest_ctr.h"  // QCOMPARE on ctrsense enums prints names (the toString trap)

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <new>
#include <thread>

#include "ctr/simulator.h"
#include "estimator_worker.h"
#include "fake_device.h"
#include "counting_malloc.h"
#include "test_robots.h"

using ctr::test::g_allocations;


using namespace ctr;
using ctr::devices::Capability;
using ctr::pipeline::EstimatorWorker;
using ctr::pipeline::WorkerSettings;
using ctr::test::FakeDevice;

class TestEstimatorWorkerAlloc : public QObject {
    Q_OBJECT
private slots:
    void counterWorks();
    void loopAllocatesNothing_data();
    void loopAllocatesNothing();
};

void TestEstimatorWorkerAlloc::counterWorks() {
    // The test must be able to fail: a vector's growth is seen, and so is a plain malloc.
    long before = g_allocations.load();
    std::vector<double> v(100);
    QVERIFY(g_allocations.load() > before);
    QCOMPARE(v.size(), std::size_t(100));
#ifdef CTR_COUNT_MALLOC
    before = g_allocations.load();
    void* volatile p = std::malloc(64);
    QVERIFY(g_allocations.load() > before);
    std::free(p);
#else
    qInfo("malloc is not counted in this build (sanitizer or not glibc): operator new only");
#endif
}

void TestEstimatorWorkerAlloc::loopAllocatesNothing_data() {
    QTest::addColumn<int>("model");
    QTest::addColumn<bool>("record");
    QTest::addColumn<int>("maxBacklog");
    constexpr int kNoSkip = std::numeric_limits<int>::max();
    QTest::newRow("algorithm1") << static_cast<int>(EstimatorModel::Algorithm1) << false
                                << kNoSkip;
    QTest::newRow("both (Cosserat inverse every 1 ms)")
        << static_cast<int>(EstimatorModel::Both) << false << kNoSkip;
    QTest::newRow("algorithm1, recording (record tap with estimates)")
        << static_cast<int>(EstimatorModel::Algorithm1) << true << kNoSkip;
    // Issue 11: skipped samples are conditioned and plotted (Loop::skip), allocation-free too.
    QTest::newRow("algorithm1, skipping (maxBacklog 1)")
        << static_cast<int>(EstimatorModel::Algorithm1) << false << 1;
}

void TestEstimatorWorkerAlloc::loopAllocatesNothing() {
    QFETCH(int, model);
    QFETCH(bool, record);
    QFETCH(int, maxBacklog);
    const Robot robot = test::paperTwoTubeRobot(true);
    const Configuration home = Configuration::home(2);

    // Realistic inputs from the simulator, made before anything is counted.
    SimulatorOptions options = realisticSensorOptions();
    RobotSimulator sim(robot, SimulationScript::paperSweep(robot, 3, 0.01), options);
    constexpr std::int64_t kSamples = 20000;
    FakeDevice dev(
        Capability::Wrenches | Capability::Configurations | Capability::Markers | Capability::Truth,
        static_cast<std::size_t>(kSamples));
    // Pushed by the device's thread while the worker runs, with a new truth every 10 samples.
    dev.script.reserve(static_cast<std::size_t>(kSamples));
    for (std::int64_t k = 0; k < kSamples; ++k) {
        WrenchSample s;
        QVERIFY(sim.nextWrench(s));
        dev.script.push_back(s);
    }
    // Configuration samples spread over the record (the worker applies them by time).
    for (int i = 0; i < 50; ++i) {
        ConfigurationSample c;
        c.sequence = i;
        c.t = i * 0.4;
        c.q = home;
        c.q.alpha[1] = 0.01 * i;
        QVERIFY(dev.configurations().tryPush(c));
    }
    MarkerFrame frame;
    for (int i = 0; i < 40; ++i) {
        QVERIFY(sim.markersAt(19.99, frame));
        frame.sequence = i;
        QVERIFY(dev.markers().tryPush(frame));
    }
    SimulatedTruth truth;
    QVERIFY(sim.truthAt(19.99, truth));
    resampleCentreline(*truth.solution, 1e-3, dev.truth);
    dev.truthEvery = 10;  // publishing and taking the truth must not allocate either
    if (maxBacklog == 1) {
        // Then 10 samples a millisecond in bursts, for ever: with a backlog of one the worker
        // skips in every burst, inside the window as well.
        dev.endless = true;
        dev.endlessRaw_S = dev.script.back().raw_S;
        dev.nextSequence = kSamples;
    }

    WorkerSettings settings;
    settings.maxBacklog = maxBacklog;
    settings.model = static_cast<EstimatorModel>(model);
    settings.cosseratIntervalMs = 1;
    settings.tareSamples = 1000;
    EstimatorWorker w(robot, settings);
    QVERIFY(w.attach(&dev));
    pipeline::RecordTapOptions tapOptions;
    tapOptions.estimates = true;
    pipeline::RecordTap tap(tapOptions);  // its queues allocated here, before the window
    QVERIFY(w.start());
    QVERIFY(dev.start());

    // The recorder's side, in this thread: pops into records made here (no allocation).
    std::int64_t popped = 0, firstSequence = -1;
    pipeline::WrenchRecord wr;
    pipeline::ConfigurationRecord cr;
    pipeline::MarkerRecord mr;
    pipeline::EstimateRecord er;
    auto latest = [&]() -> const Snapshot& {
        while (tap.wrenches().tryPop(wr)) {
            if (firstSequence < 0) firstSequence = wr.sample.sequence;
            ++popped;
        }
        while (tap.configurations().tryPop(cr)) ++popped;
        while (tap.markers().tryPop(mr)) ++popped;
        while (tap.estimates().tryPop(er)) ++popped;
        w.output().update();
        return w.output().front();
    };
    // Warm up outside the window: the first snapshots and Cosserat solve. Only sleep and read
    // here (a QTRY macro would allocate).
    while (latest().estimates < 1000 && latest().samples < kSamples / 2)
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    const std::int64_t skippedBefore = latest().skipped, samplesBefore = latest().samples;
    const long before = g_allocations.load();
    // Attached and, below, detached inside the window, while the worker runs: the GUI's
    // record button.
    if (record) w.setRecordTap(&tap);
    w.requestTare();  // an atomic store; the worker computes the tare (and the weight) in-loop
    while (latest().samples < kSamples + (maxBacklog == 1 ? 20000 : 0))
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    if (record) w.setRecordTap(nullptr);
    const long allocations = g_allocations.load() - before;
    const Snapshot& s = latest();
    const std::int64_t estimates = s.estimates, failed = s.failed, skipped = s.skipped;
    const std::int64_t samples = s.samples;
    const int truthCount = s.truth.count, markerCount = s.markers.count;
    const CosseratStatus cosserat = s.cosseratStatus;
    latest();  // the rest of the records
    w.stop();

    QCOMPARE(allocations, 0L);
    QCOMPARE(estimates + failed + skipped, samples);
    QCOMPARE(failed, std::int64_t(0));
    if (maxBacklog == 1) {
        // The window saw samples skipped (and so conditioned and plotted without estimates).
        qInfo("in the window: %lld samples, %lld skipped",
              static_cast<long long>(samples - samplesBefore),
              static_cast<long long>(skipped - skippedBefore));
        QVERIFY(skipped - skippedBefore > 0);
    } else {
        QCOMPARE(samples, kSamples);
        QCOMPARE(skipped, std::int64_t(0));
    }
    QVERIFY(truthCount > 0);
    QVERIFY(markerCount > 0);
    if (settings.model != EstimatorModel::Algorithm1) QCOMPARE(cosserat, CosseratStatus::Converged);
    if (record) {
        // Every wrench sample from the attachment on, and its estimate, all popped.
        QVERIFY(firstSequence >= 1000);
        const std::int64_t recorded = kSamples - firstSequence;
        qInfo("recorded %lld samples while counting", static_cast<long long>(recorded));
        QCOMPARE(tap.lost(), std::int64_t{0});
        QCOMPARE(tap.wrenchCounts().offered, recorded);
        QCOMPARE(tap.estimateCounts().offered, recorded);
        QCOMPARE(popped, 2 * recorded + tap.configurationCounts().offered +
                             tap.markerCounts().offered);
    }
}

QTEST_APPLESS_MAIN(TestEstimatorWorkerAlloc)
#include "tst_estimator_worker_alloc.moc"
