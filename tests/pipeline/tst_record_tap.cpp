// Issue 11: the recording tap of the estimator worker (app/pipeline/record_tap.h). A scripted
// fake device feeds the worker wrench samples with sequence gaps, NaN readings, flagged samples
// and a backlog the worker skips, configurations from two devices and marker frames; every
// record must arrive once, in order, bit for bit what the device pushed; the estimate stream's
// tips must be the snapshot's and the one sample pipeline's; taps attach and detach while the
// worker runs, and a full queue counts what it lost. No wall-clock timing in any assertion.
#include <QtTest>

#include "qtest_ctr.h"  // QCOMPARE on ctrsense enums prints names (the toString trap)

#include <atomic>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <random>
#include <thread>
#include <vector>

#include "ctr/sample_pipeline.h"
#include "estimator_worker.h"
#include "fake_device.h"
#include "record_tap.h"
#include "test_robots.h"

using namespace ctr;
using ctr::devices::Capability;
using ctr::pipeline::ConfigurationRecord;
using ctr::pipeline::EstimateRecord;
using ctr::pipeline::EstimatorWorker;
using ctr::pipeline::MarkerRecord;
using ctr::pipeline::RecordTap;
using ctr::pipeline::RecordTapOptions;
using ctr::pipeline::WorkerSettings;
using ctr::pipeline::WrenchRecord;
using ctr::test::FakeDevice;

namespace ctr::pipeline {
// The worker's settings -> pipeline options (estimator_worker.cpp, not in its header): the
// replay below must build the very pipeline the worker runs.
SamplePipelineOptions pipelineOptions(const WorkerSettings& s, const FullScale& fullScale,
                                      double sampleRateHz);
}  // namespace ctr::pipeline

namespace {

constexpr int kTimeoutMs = 60000;  // generous: the sanitizer builds run several times slower
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

const Snapshot& latest(EstimatorWorker& w) {
    w.output().update();
    return w.output().front();
}

// Bit-equality: NaN equals the same NaN, -0 differs from 0.
bool same(double a, double b) {
    return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}
bool same(const Vec3& a, const Vec3& b) {
    return same(a.x(), b.x()) && same(a.y(), b.y()) && same(a.z(), b.z());
}
bool same(const Mat3& a, const Mat3& b) {
    for (int i = 0; i < 9; ++i)
        if (!same(a.data()[i], b.data()[i])) return false;
    return true;
}
bool same(const WrenchSample& a, const WrenchSample& b) {
    return a.sequence == b.sequence && same(a.t, b.t) && a.hostNs == b.hostNs &&
           same(a.raw_S.force, b.raw_S.force) && same(a.raw_S.moment, b.raw_S.moment) &&
           a.flags == b.flags;
}
bool same(const ConfigurationSample& a, const ConfigurationSample& b) {
    if (a.sequence != b.sequence || !same(a.t, b.t) || a.hostNs != b.hostNs ||
        a.q.tubeCount != b.q.tubeCount)
        return false;
    for (int i = 0; i < kMaxTubes; ++i)
        if (!same(a.q.alpha[static_cast<std::size_t>(i)], b.q.alpha[static_cast<std::size_t>(i)]) ||
            !same(a.q.beta[static_cast<std::size_t>(i)], b.q.beta[static_cast<std::size_t>(i)]))
            return false;
    return true;
}
bool same(const MarkerFrame& a, const MarkerFrame& b) {
    if (a.sequence != b.sequence || !same(a.t, b.t) || a.hostNs != b.hostNs || a.count != b.count)
        return false;
    for (std::size_t k = 0; k < static_cast<std::size_t>(kMaxMarkers); ++k)
        if (!same(a.p_W[k], b.p_W[k]) || !same(a.s[k], b.s[k])) return false;
    return true;
}

Wrench tipLoadWrench(const Robot& robot, const Vec3& tipForce_B) {
    // A plausible base wrench: a tip force at the unloaded tip of the home configuration.
    EstimatorWorkspace ws(robot, {});
    estimate(robot, Configuration::home(robot.tubeCount()), Wrench{}, ws);
    Wrench w;
    w.force = tipForce_B;
    w.moment = ws.backbone.tip_B().p.cross(tipForce_B);
    return w;
}

template <class T>
std::vector<T> drain(SpscQueue<T>& q) {
    std::vector<T> out;
    T r;
    while (q.tryPop(r)) out.push_back(r);
    return out;
}

/// Wrench samples 0..n-1 around w_B (a different value each, small enough for the gate), with
/// a sequence gap every 1000th, a NaN force every 777th, a device-flagged sample every 1500th
/// and a device stamp on all but every 5th (those carry 0: unstamped).
std::vector<WrenchSample> scriptedSamples(std::int64_t n, const Wrench& w_B) {
    std::mt19937_64 rng(11);
    std::normal_distribution<double> noise(0.0, 1e-4);
    std::vector<WrenchSample> out;
    std::int64_t sequence = 0;
    const std::int64_t stamp0 = steadyNowNs();
    for (std::int64_t k = 0; k < n; ++k, ++sequence) {
        if (k > 0 && k % 1000 == 0) ++sequence;  // a sample the device lost
        Wrench raw = w_B;
        raw.force += Vec3(noise(rng), noise(rng), noise(rng));
        raw.moment += 1e-2 * Vec3(noise(rng), noise(rng), noise(rng));
        if (k % 777 == 500) raw.force.x() = kNaN;
        WrenchSample s = FakeDevice::sample(sequence, raw);
        if (k % 1500 == 700) s.flags = SampleFlag::DeviceError;
        s.hostNs = k % 5 == 0 ? 0 : stamp0 + k * 1'000'000;
        out.push_back(s);
    }
    return out;
}

ConfigurationSample configurationSample(std::int64_t sequence, double t, std::int64_t hostNs,
                                        double alpha) {
    ConfigurationSample c;
    c.sequence = sequence;
    c.t = t;
    c.hostNs = hostNs;
    c.q = Configuration::home(2);
    c.q.alpha[1] = alpha;
    return c;
}

MarkerFrame markerFrame(std::int64_t sequence, double t) {
    MarkerFrame f;
    f.sequence = sequence;
    f.t = t;
    f.hostNs = sequence % 3 == 0 ? 0 : steadyNowNs();
    f.count = 3;
    for (int k = 0; k < 3; ++k) {
        const auto i = static_cast<std::size_t>(k);
        f.p_W[i] = Vec3(0.001 * static_cast<double>(sequence), 0.01 * k, 0.1 + 1e-6 * k);
        f.s[i] = -0.005 * k;
    }
    if (sequence % 10 == 4) f.p_W[1] = Vec3::Constant(kNaN);  // occluded
    if (sequence % 10 == 7)  // garbage: the worker shows it dropped, the recording keeps it
        f.p_W[2] = Vec3(std::numeric_limits<double>::infinity(), 0, 0);
    return f;
}

/// Pushes into a queue the test thread produces for, waiting while it is full.
template <class T>
bool pushWaiting(SpscQueue<T>& q, const T& v) {
    QElapsedTimer timer;
    timer.start();
    while (!q.tryPush(v)) {
        if (timer.elapsed() > kTimeoutMs) return false;
        std::this_thread::sleep_for(std::chrono::microseconds(100));
    }
    return true;
}

}  // namespace

class TestRecordTap : public QObject {
    Q_OBJECT
private slots:
    void optionsChecked();
    void everySampleRecordedOnceInOrderBitEqual();
    void estimateTipsAreTheSnapshotsAndThePipelines();
    void attachDetachWhileRunning();
    void recordingSurvivesRestart();
    void overflowCountedWhenNotDrained();
    void pushCost();
    void throughput_data();
    void throughput();
};

void TestRecordTap::optionsChecked() {
    RecordTapOptions o;
    o.wrenchCapacity = 0;
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument, RecordTap{o});
    RecordTap tap;  // the defaults: the capacities the header argues for
    QCOMPARE(tap.wrenches().capacity(), std::size_t{(1u << 17) - 1});
    QCOMPARE(tap.configurations().capacity(), std::size_t{(1u << 16) - 1});
    QCOMPARE(tap.markers().capacity(), std::size_t{(1u << 12) - 1});
    QVERIFY(!tap.recordsEstimates());
    // Seconds of 8 kHz a stalled recorder may lose nothing for (the brief: >= 2 s).
    QVERIFY(static_cast<double>(tap.wrenches().capacity()) / 8000.0 > 16.0);
    qInfo("record sizes: wrench %zu B, configuration %zu B, marker %zu B, estimate %zu B",
          sizeof(WrenchRecord), sizeof(ConfigurationRecord), sizeof(MarkerRecord),
          sizeof(EstimateRecord));
    QCOMPARE(tap.attachedNs(), std::int64_t{0});
    QCOMPARE(tap.lost(), std::int64_t{0});
}

void TestRecordTap::everySampleRecordedOnceInOrderBitEqual() {
    const Robot robot = test::paperTwoTubeRobot();
    const Wrench w_B = tipLoadWrench(robot, Vec3(0.0, 0.03, 0.0));
    constexpr std::int64_t kSamples = 30000, kBacklog = 6000;
    const std::vector<WrenchSample> script = scriptedSamples(kSamples, w_B);

    // The wrench source (slot 0) also pushes configurations, unused: a drive (slot 1) says
    // where the tubes are. Markers from the wrench source.
    FakeDevice dev(Capability::Wrenches | Capability::Configurations | Capability::Markers, 8192);
    FakeDevice drive(Capability::Configurations);
    // A backlog far past maxBacklog before the worker starts: skipping is certain.
    for (std::int64_t k = 0; k < kBacklog; ++k)
        QVERIFY(dev.wrenches().tryPush(script[static_cast<std::size_t>(k)]));
    std::vector<ConfigurationSample> ownConfigs, driveConfigs;
    for (int i = 0; i < 200; ++i) {
        ownConfigs.push_back(configurationSample(i, 0.1 * i, 0, 0.001 * i));
        QVERIFY(dev.configurations().tryPush(ownConfigs.back()));
    }
    const std::int64_t drive0 = steadyNowNs();
    for (int i = 0; i < 400; ++i) {
        ConfigurationSample c =
            configurationSample(i, 0.05 * i, i % 4 == 0 ? 0 : drive0 + i, -0.002 * i);
        if (i == 37) c.q.beta[0] = kNaN;  // garbage: refused by the worker, recorded as is
        driveConfigs.push_back(c);
    }
    for (std::size_t i = 0; i < 200; ++i) QVERIFY(drive.configurations().tryPush(driveConfigs[i]));
    std::vector<MarkerFrame> frames;
    for (int i = 0; i < 160; ++i) frames.push_back(markerFrame(i, 0.01 * i));
    for (std::size_t i = 0; i < 60; ++i) QVERIFY(dev.markers().tryPush(frames[i]));

    RecordTapOptions options;
    options.estimates = true;
    RecordTap tap(options);
    WorkerSettings settings;
    settings.maxBacklog = 2000;
    EstimatorWorker w(robot, settings);
    QVERIFY(w.attach(&dev, Capability::Wrenches | Capability::Markers));
    QVERIFY(w.attach(&drive));
    w.setRecordTap(&tap);  // while stopped: adopted by the first round of the loop
    QCOMPARE(w.recordTap(), &tap);
    QVERIFY(w.start());
    // The rest while the worker runs, from this thread (every queue's one producer): wrenches
    // kept below maxBacklog waiting, so that only the first backlog is skipped, and the side
    // streams in between.
    std::size_t nextConfig = 200, nextFrame = 60;
    for (std::size_t k = kBacklog; k < script.size(); ++k) {
        while (dev.wrenches().size() >= 1000)
            std::this_thread::sleep_for(std::chrono::microseconds(50));
        QVERIFY(dev.wrenches().tryPush(script[k]));
        if (k % 100 == 0 && nextConfig < driveConfigs.size())
            QVERIFY(pushWaiting(drive.configurations(), driveConfigs[nextConfig++]));
        if (k % 200 == 0 && nextFrame < frames.size())
            QVERIFY(pushWaiting(dev.markers(), frames[nextFrame++]));
    }
    for (; nextConfig < driveConfigs.size(); ++nextConfig)
        QVERIFY(pushWaiting(drive.configurations(), driveConfigs[nextConfig]));
    for (; nextFrame < frames.size(); ++nextFrame)
        QVERIFY(pushWaiting(dev.markers(), frames[nextFrame]));
    QTRY_COMPARE_WITH_TIMEOUT(latest(w).samples, kSamples, kTimeoutMs);
    QTRY_VERIFY_WITH_TIMEOUT(drive.configurations().size() == 0 && dev.markers().size() == 0 &&
                                 dev.configurations().size() == 0,
                             kTimeoutMs);
    const Snapshot snap = latest(w);
    w.setRecordTap(nullptr);  // while running: from here on the worker never touches the tap
    QVERIFY(tap.releasedNs() >= tap.attachedNs());
    QVERIFY(tap.attachedNs() > 0);

    const std::vector<WrenchRecord> wrenches = drain(tap.wrenches());
    const std::vector<ConfigurationRecord> configs = drain(tap.configurations());
    const std::vector<MarkerRecord> markers = drain(tap.markers());
    const std::vector<EstimateRecord> estimates = drain(tap.estimates());
    qInfo(
        "%zu wrench records (%lld skipped, %lld failed), %zu configurations, %zu marker "
        "frames, %zu estimates",
        wrenches.size(), static_cast<long long>(snap.skipped), static_cast<long long>(snap.failed),
        configs.size(), markers.size(), estimates.size());

    // Wrenches: all of them, skipped and failed included, in order, as pushed.
    QCOMPARE(static_cast<std::int64_t>(wrenches.size()), kSamples);
    std::int64_t skipped = 0;
    for (std::size_t i = 0; i < wrenches.size(); ++i) {
        QVERIFY2(same(wrenches[i].sample, script[i]), qPrintable(QString::number(i)));
        QVERIFY(wrenches[i].takenNs >= tap.attachedNs());
        if (i > 0) QVERIFY(wrenches[i].takenNs >= wrenches[i - 1].takenNs);
        skipped += wrenches[i].skipped ? 1 : 0;
    }
    QVERIFY(snap.skipped > 0);
    QVERIFY(snap.failed > 0);
    QVERIFY(snap.outOfOrder > 0);  // the sequence gaps reached the worker, and the recording
    QCOMPARE(skipped, snap.skipped);
    QCOMPARE(snap.skipped, kBacklog - 1);      // the first backlog but its newest, and only that
    QVERIFY(wrenches[kBacklog - 2].skipped);   // the first backlog but its newest
    QVERIFY(!wrenches[kSamples - 1].skipped);  // the newest is never skipped

    // Estimates: one per sample not skipped, in the same order; statuses as the snapshot
    // counted them; a pose only when ok.
    QCOMPARE(static_cast<std::int64_t>(estimates.size()), kSamples - snap.skipped);
    StatusCounts counts;
    std::size_t e = 0;
    for (const WrenchRecord& r : wrenches) {
        if (r.skipped) continue;
        const EstimateRecord& est = estimates[e++];
        QCOMPARE(est.sequence, r.sample.sequence);
        QVERIFY(same(est.t, r.sample.t));
        QCOMPARE(est.hostNs, r.acquiredNs());
        counts.add(est.status);
        if (std::isnan(r.sample.raw_S.force.x()))
            QCOMPARE(static_cast<int>(est.status),
                     static_cast<int>(EstimateStatus::NonFiniteWrench));
        if (r.sample.flags == SampleFlag::DeviceError)
            QCOMPARE(static_cast<int>(est.status), static_cast<int>(EstimateStatus::DeviceError));
        const bool ok = est.status == EstimateStatus::Ok;
        QCOMPARE(est.p_B.allFinite() && est.R_B.allFinite(), ok);
        if (!ok) QVERIFY(est.p_B.array().isNaN().all() && est.R_B.array().isNaN().all());
    }
    for (int i = 0; i < kEstimateStatusCount; ++i)
        QCOMPARE(counts.counts[i], snap.statusCounts.counts[i]);
    QCOMPARE(counts[EstimateStatus::Ok], snap.estimates);
    // The last sample's tip is the snapshot's, bit for bit.
    QCOMPARE(snap.sequence, estimates.back().sequence);
    QVERIFY(snap.estimate.count > 0);
    QVERIFY(same(estimates.back().p_B, snap.estimate.tip_B().p));
    QVERIFY(same(estimates.back().R_B, snap.estimate.tip_B().R));

    // Configurations: each device's, in its order, as pushed; which stream the estimate
    // follows; the garbage one flagged (and counted refused by the worker).
    std::vector<ConfigurationRecord> fromDev, fromDrive;
    for (const ConfigurationRecord& c : configs) (c.device == 0 ? fromDev : fromDrive).push_back(c);
    QCOMPARE(fromDev.size(), ownConfigs.size());
    QCOMPARE(fromDrive.size(), driveConfigs.size());
    for (std::size_t i = 0; i < fromDev.size(); ++i) {
        QVERIFY(same(fromDev[i].sample, ownConfigs[i]));
        QVERIFY(!fromDev[i].used);
        QVERIFY(!fromDev[i].refused);
        QVERIFY(!fromDev[i].hasCommanded);
    }
    for (std::size_t i = 0; i < fromDrive.size(); ++i) {
        QCOMPARE(fromDrive[i].device, 1);
        QVERIFY2(same(fromDrive[i].sample, driveConfigs[i]), qPrintable(QString::number(i)));
        QVERIFY(fromDrive[i].used);
        QCOMPARE(fromDrive[i].refused, i == 37);
    }
    QVERIFY(snap.refusedSideSamples >= 1);

    // Marker frames: all, in order, as pushed (the NaN and the infinite position too).
    QCOMPARE(markers.size(), frames.size());
    for (std::size_t i = 0; i < markers.size(); ++i) {
        QCOMPARE(markers[i].device, 0);
        QVERIFY2(same(markers[i].frame, frames[i]), qPrintable(QString::number(i)));
    }

    // Nothing lost, and the counts say what arrived.
    QCOMPARE(tap.lost(), std::int64_t{0});
    QCOMPARE(tap.wrenchCounts().offered, kSamples);
    QCOMPARE(tap.configurationCounts().offered, static_cast<std::int64_t>(configs.size()));
    QCOMPARE(tap.markerCounts().offered, static_cast<std::int64_t>(markers.size()));
    QCOMPARE(tap.estimateCounts().offered, static_cast<std::int64_t>(estimates.size()));
    w.stop();
}

void TestRecordTap::estimateTipsAreTheSnapshotsAndThePipelines() {
    // Without skipping, every EstimateRecord's tip equals, bit for bit, the tip of the one
    // sample pipeline (core, sample_pipeline.h) run over the same samples with the options the
    // worker builds: the recording holds what the estimator estimated, not a copy of it made
    // some other way.
    const Robot robot = test::paperTwoTubeRobot();
    std::vector<WrenchSample> script;
    for (std::int64_t k = 0; k < 3000; ++k) {
        // A tip force turning slowly: every tip differs.
        const double a = 2e-3 * static_cast<double>(k);
        script.push_back(FakeDevice::sample(
            k, tipLoadWrench(robot, Vec3(0.03 * std::cos(a), 0.03 * std::sin(a), 0.0))));
    }
    FakeDevice dev(Capability::Wrenches, 4096);
    dev.script = script;
    WorkerSettings settings;
    settings.maxBacklog = std::numeric_limits<int>::max();
    RecordTapOptions options;
    options.estimates = true;
    RecordTap tap(options);
    EstimatorWorker w(robot, settings);
    QVERIFY(w.attach(&dev));
    QVERIFY(w.start());
    w.setRecordTap(&tap);  // while running, before the first sample
    QVERIFY(tap.attachedNs() > 0);
    QVERIFY(dev.start());
    QTRY_COMPARE_WITH_TIMEOUT(latest(w).samples, std::int64_t{3000}, kTimeoutMs);
    const Snapshot snap = latest(w);
    w.setRecordTap(nullptr);
    const std::vector<EstimateRecord> estimates = drain(tap.estimates());
    QCOMPARE(estimates.size(), script.size());
    QCOMPARE(snap.estimates, std::int64_t{3000});
    QVERIFY(same(estimates.back().p_B, snap.estimate.tip_B().p));
    QVERIFY(same(estimates.back().R_B, snap.estimate.tip_B().R));

    SamplePipeline replay(
        robot, pipeline::pipelineOptions(settings, FullScale{}, dev.nominalSampleRateHz()));
    const Configuration home = Configuration::home(2);
    double turn = 0;
    for (std::size_t k = 0; k < script.size(); ++k) {
        const PipelineSample& r = replay.process(script[k].raw_S, home, script[k].flags);
        QCOMPARE(static_cast<int>(estimates[k].status), static_cast<int>(r.status));
        QVERIFY(r.ok());
        const Pose tip = replay.workspace().backbone.tip_B();
        QVERIFY2(same(estimates[k].p_B, tip.p) && same(estimates[k].R_B, tip.R),
                 qPrintable(QString::number(k)));
        if (k > 0) turn = std::max(turn, (estimates[k].p_B - estimates[0].p_B).norm());
    }
    QVERIFY(turn > 1e-4);  // the tips do move: an equality of constants would prove little
    w.stop();
}

void TestRecordTap::attachDetachWhileRunning() {
    // The GUI's record button: taps attached, swapped and detached while the worker estimates
    // an endless stream (~10 kHz), each drained by its own consumer thread. After
    // setRecordTap() returns the old tap gets nothing more (it is then destroyed: a sanitizer
    // build sees any later touch); within a tap nothing is lost; a direct swap loses nothing
    // between the two taps and puts nothing in both.
    const Robot robot = test::paperTwoTubeRobot();
    FakeDevice dev(Capability::Wrenches, 8192);
    dev.endless = true;
    dev.stampEndless = true;
    dev.endlessRaw_S = tipLoadWrench(robot, Vec3(0.0, 0.0, -0.05));
    struct Recording {
        std::unique_ptr<RecordTap> tap;
        std::atomic<bool> done{false};
        std::vector<WrenchRecord> wrenches;
        std::vector<EstimateRecord> estimates;
        std::thread consumer;
        bool swappedIn = false;  // replaced its predecessor directly (no detach between)
        explicit Recording(bool withEstimates) {
            RecordTapOptions o;
            o.estimates = withEstimates;
            o.wrenchCapacity = o.estimateCapacity = (1u << 15) - 1;  // 3 s at 10 kHz
            o.configurationCapacity = o.markerCapacity = 15;
            tap = std::make_unique<RecordTap>(o);
            wrenches.reserve(1u << 15);
            consumer = std::thread([this] {
                WrenchRecord r;
                EstimateRecord e;
                for (;;) {
                    const bool last = done.load(std::memory_order_acquire);
                    while (tap->wrenches().tryPop(r)) wrenches.push_back(r);
                    while (tap->estimates().tryPop(e)) estimates.push_back(e);
                    if (last) return;
                    std::this_thread::sleep_for(std::chrono::microseconds(200));
                }
            });
        }
        void finish() {
            done.store(true, std::memory_order_release);
            if (consumer.joinable()) consumer.join();
        }
        ~Recording() { finish(); }
    };
    // Before the worker: a failed check returns early, and the worker (destroyed first) must
    // stop before the tap it may still hold goes.
    std::unique_ptr<Recording> current;
    EstimatorWorker w(robot, WorkerSettings{});
    QVERIFY(w.attach(&dev));
    QVERIFY(w.start());
    QVERIFY(dev.start());
    QTRY_VERIFY_WITH_TIMEOUT(latest(w).samples > 100, kTimeoutMs);

    constexpr int kRounds = 150;
    std::mt19937 rng(7);
    std::int64_t lastSequence = -1, records = 0, swaps = 0, checkedSwaps = 0, late = 0;
    bool lastWasEmpty = true;
    // Finishes a released recording and checks what it holds.
    auto check = [&](Recording& r) {
        r.finish();
        const RecordTap& tap = *r.tap;
        QCOMPARE(tap.lost(), std::int64_t{0});
        QCOMPARE(static_cast<std::int64_t>(r.wrenches.size()), tap.wrenchCounts().offered);
        // Contiguous within the tap (the device numbers its samples 0, 1, 2, ...).
        std::size_t notSkipped = 0;
        for (std::size_t i = 0; i < r.wrenches.size(); ++i) {
            if (i > 0)
                QCOMPARE(r.wrenches[i].sample.sequence, r.wrenches[i - 1].sample.sequence + 1);
            notSkipped += r.wrenches[i].skipped ? 0 : 1;
        }
        if (tap.options().estimates) QCOMPARE(r.estimates.size(), notSkipped);
        if (r.wrenches.empty()) {
            lastWasEmpty = true;
            return;
        }
        const std::int64_t first = r.wrenches.front().sample.sequence;
        QVERIFY(first > lastSequence);  // nothing in two taps
        if (r.swappedIn && !lastWasEmpty) {
            QCOMPARE(first, lastSequence + 1);  // nothing lost between two taps
            ++checkedSwaps;
        }
        lastSequence = r.wrenches.back().sample.sequence;
        lastWasEmpty = false;
        records += static_cast<std::int64_t>(r.wrenches.size());
    };
    for (int round = 0; round < kRounds; ++round) {
        // Every third round detaches to nothing before attaching the next tap; the others swap
        // directly.
        const bool swap = current && round % 3 != 0;
        auto next = std::make_unique<Recording>(round % 2 == 0);
        next->swappedIn = swap;
        if (current) {
            w.setRecordTap(swap ? next->tap.get() : nullptr);
            // Released: its counts are final, and stay so.
            QVERIFY(current->tap->releasedNs() > 0);
            const std::int64_t wrenchesAt = current->tap->wrenchCounts().offered;
            const std::int64_t estimatesAt = current->tap->estimateCounts().offered;
            std::this_thread::sleep_for(std::chrono::microseconds(500));
            late += current->tap->wrenchCounts().offered - wrenchesAt;
            late += current->tap->estimateCounts().offered - estimatesAt;
            check(*current);
            current.reset();  // destroyed: the worker must never touch it again
        }
        if (!swap) w.setRecordTap(next->tap.get());
        QVERIFY(next->tap->attachedNs() > 0);  // in use once setRecordTap() returns
        swaps += swap ? 1 : 0;
        current = std::move(next);
        std::this_thread::sleep_for(
            std::chrono::microseconds(std::uniform_int_distribution<int>(0, 2000)(rng)));
    }
    w.setRecordTap(nullptr);
    check(*current);
    current.reset();
    QCOMPARE(late, std::int64_t{0});
    QVERIFY(records > 0);
    QVERIFY(checkedSwaps > 0);
    qInfo(
        "%d rounds (%lld direct swaps, %lld of them checked seamless): %lld wrench records, "
        "none after a release",
        kRounds, static_cast<long long>(swaps), static_cast<long long>(checkedSwaps),
        static_cast<long long>(records));
    w.stop();
}

void TestRecordTap::recordingSurvivesRestart() {
    // A tap stays attached across stop() / start() (RigRunner restarts the worker to swap a
    // device): the recording goes on, every sample once.
    const Robot robot = test::paperTwoTubeRobot();
    const Wrench w_B = tipLoadWrench(robot, Vec3(0.02, 0.0, 0.0));
    FakeDevice dev(Capability::Wrenches, 8192);
    auto push = [&](std::int64_t from, std::int64_t to) {
        for (std::int64_t k = from; k < to; ++k)
            if (!pushWaiting(dev.wrenches(), FakeDevice::sample(k, w_B))) return false;
        return true;
    };
    RecordTap tap;
    WorkerSettings settings;
    settings.maxBacklog = std::numeric_limits<int>::max();
    EstimatorWorker w(robot, settings);
    QVERIFY(w.attach(&dev));
    w.setRecordTap(&tap);
    QVERIFY(w.start());
    QVERIFY(push(0, 5000));
    QTRY_COMPARE_WITH_TIMEOUT(latest(w).samples, std::int64_t{5000}, kTimeoutMs);
    w.stop();
    QVERIFY(push(5000, 10000));  // wait in the device's queue meanwhile
    const std::int64_t before = tap.wrenchCounts().offered;
    QVERIFY(w.start());
    QVERIFY(push(10000, 20000));
    QTRY_COMPARE_WITH_TIMEOUT(tap.wrenchCounts().offered, std::int64_t{20000}, kTimeoutMs);
    w.setRecordTap(nullptr);
    const std::vector<WrenchRecord> records = drain(tap.wrenches());
    QCOMPARE(records.size(), std::size_t{20000});
    for (std::size_t i = 0; i < records.size(); ++i)
        QCOMPARE(records[i].sample.sequence, static_cast<std::int64_t>(i));
    QCOMPARE(before, std::int64_t{5000});
    QCOMPARE(latest(w).samples, std::int64_t{15000});  // the worker's counters restarted
    QCOMPARE(tap.lost(), std::int64_t{0});
    w.stop();
}

void TestRecordTap::overflowCountedWhenNotDrained() {
    // Nobody drains: each queue keeps its first `capacity` records and counts the rest lost,
    // exactly; the worker neither waits nor stops estimating.
    const Robot robot = test::paperTwoTubeRobot();
    const Wrench w_B = tipLoadWrench(robot, Vec3(0.0, 0.02, 0.0));
    FakeDevice dev(Capability::Wrenches | Capability::Configurations | Capability::Markers, 2048);
    for (std::int64_t k = 0; k < 1000; ++k) dev.script.push_back(FakeDevice::sample(k, w_B));
    for (int i = 0; i < 40; ++i)
        QVERIFY(dev.configurations().tryPush(configurationSample(i, 0.02 * i, 0, 0.001 * i)));
    for (int i = 0; i < 20; ++i) QVERIFY(dev.markers().tryPush(markerFrame(i, 0.03 * i)));
    RecordTapOptions o;
    o.estimates = true;
    o.wrenchCapacity = 127;
    o.estimateCapacity = 63;
    o.configurationCapacity = 15;
    o.markerCapacity = 7;
    RecordTap tap(o);
    WorkerSettings settings;
    settings.maxBacklog = std::numeric_limits<int>::max();
    EstimatorWorker w(robot, settings);
    QVERIFY(w.attach(&dev));
    w.setRecordTap(&tap);
    QVERIFY(w.start());
    QVERIFY(dev.start());
    QTRY_COMPARE_WITH_TIMEOUT(latest(w).samples, std::int64_t{1000}, kTimeoutMs);
    QTRY_VERIFY_WITH_TIMEOUT(dev.configurations().size() == 0 && dev.markers().size() == 0,
                             kTimeoutMs);
    const Snapshot snap = latest(w);
    w.setRecordTap(nullptr);
    QCOMPARE(snap.estimates, std::int64_t{1000});  // the estimator did not notice
    QCOMPARE(tap.wrenchCounts().offered, std::int64_t{1000});
    QCOMPARE(tap.wrenchCounts().lost, std::int64_t{1000 - 127});
    QCOMPARE(tap.estimateCounts().lost, std::int64_t{1000 - 63});
    QCOMPARE(tap.configurationCounts().lost, std::int64_t{40 - 15});
    QCOMPARE(tap.markerCounts().lost, std::int64_t{20 - 7});
    QCOMPARE(tap.lost(), std::int64_t{(1000 - 127) + (1000 - 63) + (40 - 15) + (20 - 7)});
    const std::vector<WrenchRecord> kept = drain(tap.wrenches());
    QCOMPARE(kept.size(), std::size_t{127});
    for (std::size_t i = 0; i < kept.size(); ++i)
        QCOMPARE(kept[i].sample.sequence, static_cast<std::int64_t>(i));  // the first ones
    QCOMPARE(drain(tap.configurations()).size(), std::size_t{15});
    QCOMPARE(drain(tap.markers()).size(), std::size_t{7});
    QCOMPARE(drain(tap.estimates()).size(), std::size_t{63});
    w.stop();
}

void TestRecordTap::pushCost() {
    // Not an assertion on speed: what one sample's records cost the worker (a wrench record and
    // an estimate record), measured here without the worker around it, for the report.
    RecordTapOptions options;
    options.estimates = true;
    RecordTap tap(options);
    const Pose tip{Vec3(0.01, 0.02, 0.1), Mat3::Identity()};
    WrenchSample s = FakeDevice::sample(0, Wrench{});
    constexpr std::int64_t kRecords = 100000;  // fits: nothing lost, every push a copy
    QElapsedTimer timer;
    timer.start();
    for (std::int64_t k = 0; k < kRecords; ++k) {
        s.sequence = k;
        tap.pushWrench(s, k, false);
        tap.pushEstimate(k, s.t, k, EstimateStatus::Ok, tip);
    }
    const double ns = static_cast<double>(timer.nsecsElapsed()) / static_cast<double>(kRecords);
    QCOMPARE(tap.lost(), std::int64_t{0});
    QCOMPARE(tap.wrenches().size(), static_cast<std::size_t>(kRecords));
    qInfo("recording costs the worker %.0f ns per sample (a wrench and an estimate record)", ns);
}

void TestRecordTap::throughput_data() {
    QTest::addColumn<int>("mode");
    QTest::newRow("no tap") << 0;
    QTest::newRow("tap") << 1;
    QTest::newRow("tap with estimates") << 2;
}

void TestRecordTap::throughput() {
    // Not an assertion on speed: what recording costs the worker, for the report (as
    // tst_estimator_worker's throughput: Algorithm 1, 50 links per segment, filter on), with a
    // consumer thread draining the tap meanwhile.
    QFETCH(int, mode);
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
    QSKIP("a number for the report, meaningless (and slow) under a sanitizer");
#endif
    const Robot robot = test::paperTwoTubeRobot(true);
    constexpr std::int64_t kSamples = 50000;
    FakeDevice dev(Capability::Wrenches, static_cast<std::size_t>(kSamples));
    const Wrench w_B = tipLoadWrench(robot, Vec3(0.02, 0.03, 0.0));
    for (std::int64_t k = 0; k < kSamples; ++k)
        QVERIFY(dev.wrenches().tryPush(FakeDevice::sample(k, w_B)));
    RecordTapOptions options;
    options.estimates = mode == 2;
    RecordTap tap(options);
    std::atomic<bool> done{false};
    std::int64_t popped = 0;
    std::thread consumer([&] {
        WrenchRecord r;
        EstimateRecord e;
        for (;;) {
            const bool last = done.load(std::memory_order_acquire);
            while (tap.wrenches().tryPop(r)) ++popped;
            while (tap.estimates().tryPop(e)) ++popped;
            if (last) return;
            std::this_thread::sleep_for(std::chrono::milliseconds(1));
        }
    });
    WorkerSettings settings;
    settings.maxBacklog = std::numeric_limits<int>::max();
    EstimatorWorker w(robot, settings);
    QVERIFY(w.attach(&dev));
    if (mode > 0) w.setRecordTap(&tap);
    QElapsedTimer timer;
    timer.start();
    QVERIFY(w.start());
    while (latest(w).samples < kSamples && timer.elapsed() < kTimeoutMs)
        std::this_thread::sleep_for(std::chrono::microseconds(200));
    const double seconds = static_cast<double>(timer.nsecsElapsed()) * 1e-9;
    w.setRecordTap(nullptr);
    done.store(true, std::memory_order_release);
    consumer.join();
    QCOMPARE(latest(w).estimates, kSamples);
    QCOMPARE(popped, mode == 0 ? 0 : (mode == 1 ? 1 : 2) * kSamples);
    qInfo("worker throughput: %.0f samples/s (%.2f us per sample)",
          static_cast<double>(kSamples) / seconds, seconds / static_cast<double>(kSamples) * 1e6);
    w.stop();
}

QTEST_GUILESS_MAIN(TestRecordTap)
#include "tst_record_tap.moc"
