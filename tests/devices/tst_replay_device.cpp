// The replay device (issue 11, "Replay review"; devices/replay/ctr/devices/replay_device.h):
// a session the test records with SessionWriter, replayed into the estimator worker (every
// sample once, in order, bit-equal); its timing at 1x and 4x on the host clock; pause; seek and
// step pushing exactly the sample; the loop; the end; above 1x the worker skipping estimates;
// the plugin from the build tree and the folders it refuses.

#include <QJsonObject>
#include <QTemporaryDir>
#include <QUrl>
#include <QtTest>

#include "qtest_ctr.h"  // QCOMPARE on ctrsense enums prints names (the toString trap)

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <memory>
#include <thread>

#include "ctr/devices/device_registry.h"
#include "ctr/devices/device_uri.h"
#include "ctr/devices/replay_device.h"
#include "ctr/sample_pipeline.h"
#include "ctr/session.h"
#include "estimator_worker.h"
#include "replay_sessions.h"

using namespace ctr;
using namespace ctr::devices;
using ctr::test::ReplaySessionData;
using ctr::test::ReplaySessionSpec;

namespace {

const QString kPluginDir = QStringLiteral(CTRSENSE_BINARY_DIR "/plugins");

bool bitEqual(double a, double b) {
    return std::memcmp(&a, &b, sizeof a) == 0;
}

/// raw_S, flags, sequence and t bit for bit (a NaN is the same NaN: the file's empty cell).
bool sameSample(const WrenchSample& got, const WrenchSample& want) {
    auto same = [](double x, double y) {
        return bitEqual(x, y) || (std::isnan(x) && std::isnan(y));
    };
    for (int k = 0; k < 3; ++k)
        if (!same(got.raw_S.force[k], want.raw_S.force[k]) ||
            !same(got.raw_S.moment[k], want.raw_S.moment[k]))
            return false;
    return got.sequence == want.sequence && bitEqual(got.t, want.t) && got.flags == want.flags;
}

ReplaySettings settingsFor(const std::string& dir, double speed = 1.0, bool autoplay = true) {
    ReplaySettings s;
    s.session = QString::fromStdString(dir);
    s.speed = speed;
    s.autoplay = autoplay;
    return s;
}

/// Drains the device's wrench queue until `n` samples arrived or `timeoutMs` passed.
std::vector<WrenchSample> collect(Device& d, std::size_t n, int timeoutMs) {
    std::vector<WrenchSample> out;
    out.reserve(n);
    const std::int64_t until = steadyNowNs() + std::int64_t(timeoutMs) * 1'000'000;
    WrenchSample s;
    while (out.size() < n && steadyNowNs() < until) {
        while (out.size() < n && d.wrenches().tryPop(s)) out.push_back(s);
        std::this_thread::sleep_for(std::chrono::microseconds(500));
    }
    return out;
}

std::vector<WrenchSample> drainNow(Device& d) {
    std::vector<WrenchSample> out;
    WrenchSample s;
    while (d.wrenches().tryPop(s)) out.push_back(s);
    return out;
}

/// Receives seeked(double) by name (SIGNAL/SLOT strings), on the test's thread.
class SeekedReceiver : public QObject {
    Q_OBJECT

public:
    std::vector<double> seeked;

public slots:
    void onSeeked(double t) { seeked.push_back(t); }
};

}  // namespace

class TestReplayDevice : public QObject {
    Q_OBJECT

private slots:
    void initTestCase();
    void roundTripIntoTheWorker();
    void timing_data();
    void timing();
    void pauseStopsPushing();
    void fullQueueWaitsNeverDrops();
    void seekAndStepPushTheExactSample();
    void seekGivesTheWorkerTheConfigurationInForce();
    void loopWraps();
    void seekRestartsTheFilterInBand();
    void recordedTaresAreReplayed();
    void endStopsOnTheLastSample();
    void aboveOneTheWorkerSkipsEstimatesNotSamples();
    void pluginLoadsFromTheBuildTree();
    void badFoldersFailStart();

private:
    QTemporaryDir m_tmp;
    std::string m_dir2k;  // 2 kHz, 4 s, configurations at 10 Hz, markers at 20 Hz
    ReplaySessionData m_2k;
};

void TestReplayDevice::initTestCase() {
    qRegisterMetaType<ctr::devices::DeviceState>();
    QVERIFY(m_tmp.isValid());
    m_dir2k = m_tmp.filePath("s2k").toStdString();
    ReplaySessionSpec spec;
    test::appendRun(spec.wrenchNs, 0, 500'000, 8000);
    test::appendRun(spec.configNs, 0, 100'000'000, 40);
    test::appendRun(spec.markerNs, 25'000'000, 50'000'000, 80);
    spec.sampleRateHz = 2000;
    m_2k = test::writeReplaySession(m_dir2k, spec);
}

void TestReplayDevice::roundTripIntoTheWorker() {
    // 8,000 samples recorded at 2 kHz, replayed at 4x (1 s) into the worker; its record tap
    // shows every sample it took, as the device pushed it.
    ReplayDevice dev(settingsFor(m_dir2k, 4.0));
    pipeline::WorkerSettings ws;
    ws.maxBacklog = std::numeric_limits<int>::max();  // estimate every sample
    pipeline::EstimatorWorker worker(test::paperTwoTubeRobot(), ws);
    pipeline::RecordTap tap;
    worker.setRecordTap(&tap);
    QVERIFY(worker.attach(&dev));
    QVERIFY2(dev.start(), qPrintable(dev.lastError()));
    QCOMPARE(dev.nominalSampleRateHz(), 2000.0);
    QVERIFY(worker.start());
    std::vector<pipeline::WrenchRecord> got;
    std::vector<pipeline::ConfigurationRecord> configs;
    std::vector<pipeline::MarkerRecord> markers;
    pipeline::WrenchRecord r;
    pipeline::ConfigurationRecord c;
    pipeline::MarkerRecord m;
    const std::int64_t until = steadyNowNs() + 15'000'000'000;
    while (got.size() < m_2k.wrench.size() && steadyNowNs() < until) {
        while (tap.wrenches().tryPop(r)) got.push_back(r);
        while (tap.configurations().tryPop(c)) configs.push_back(c);
        while (tap.markers().tryPop(m)) markers.push_back(m);
        QTest::qWait(5);
    }
    QTRY_VERIFY_WITH_TIMEOUT(dev.atEnd(), 5000);
    worker.setRecordTap(nullptr);
    worker.stop();
    while (tap.wrenches().tryPop(r)) got.push_back(r);
    while (tap.configurations().tryPop(c)) configs.push_back(c);
    while (tap.markers().tryPop(m)) markers.push_back(m);
    dev.stop();
    QCOMPARE(got.size(), m_2k.wrench.size());
    for (std::size_t i = 0; i < got.size(); ++i) {
        QVERIFY2(sameSample(got[i].sample, m_2k.wrench[i]),
                 qPrintable(QStringLiteral("sample %1").arg(i)));
        QVERIFY(got[i].sample.hostNs > 0);
        QVERIFY(!got[i].skipped);
        if (i > 0) QVERIFY(got[i].sample.hostNs >= got[i - 1].sample.hostNs);
    }
    QCOMPARE(dev.droppedSamples(), std::int64_t{0});
    QCOMPARE(tap.lost(), std::int64_t{0});
    // Configurations and marker frames: each once, in order, with their recorded values and t.
    QCOMPARE(configs.size(), m_2k.config.size());
    for (std::size_t i = 0; i < configs.size(); ++i) {
        QCOMPARE(configs[i].sample.t, m_2k.config[i].t);
        QCOMPARE(configs[i].sample.sequence, m_2k.config[i].sequence);
        QCOMPARE(configs[i].sample.q.alpha[0], m_2k.config[i].q.alpha[0]);
        QCOMPARE(configs[i].sample.q.beta[1], m_2k.config[i].q.beta[1]);
        QVERIFY(configs[i].used && !configs[i].refused);
    }
    QCOMPARE(markers.size(), m_2k.markers.size());
    for (std::size_t i = 0; i < markers.size(); ++i) {
        QCOMPARE(markers[i].frame.t, m_2k.markers[i].t);
        QCOMPARE(markers[i].frame.count, 3);
        QCOMPARE(markers[i].frame.p_W[2], m_2k.markers[i].p_W[2]);
    }
    QCOMPARE(dev.markerNames(), (std::vector<std::string>{"m1", "m2", "m3"}));
}

void TestReplayDevice::timing_data() {
    QTest::addColumn<double>("speed");
    QTest::addColumn<int>("samples");
    QTest::newRow("1x, 0.75 s") << 1.0 << 1500;
    QTest::newRow("4x, 0.75 s") << 4.0 << 6000;
}

void TestReplayDevice::timing() {
    // The host-time spacing of the pushed samples is the recorded spacing divided by the speed:
    // over 0.75 s of wall time, a drift below 1 ms (0.13 %), every sample pushed no earlier than
    // its deadline (hostNs_0 + (t_i - t_0) / speed, less the 0.2 ms the first push may lag
    // the clock's anchor), the median within 0.5 ms after it, all within 100 ms (the
    // machine's preemptions).
    QFETCH(double, speed);
    QFETCH(int, samples);
    ReplayDevice dev(settingsFor(m_dir2k, speed));
    QVERIFY2(dev.start(), qPrintable(dev.lastError()));
    const std::vector<WrenchSample> got = collect(dev, std::size_t(samples), 10000);
    dev.stop();
    QCOMPARE(got.size(), std::size_t(samples));
    const double span = double(got.back().hostNs - got.front().hostNs) * 1e-9;
    const double want = (got.back().t - got.front().t) / speed;
    QVERIFY(want >= 0.5);
    std::vector<double> late;
    for (const WrenchSample& s : got) {
        const double deadline = double(got.front().hostNs) * 1e-9 + (s.t - got.front().t) / speed;
        late.push_back(double(s.hostNs) * 1e-9 - deadline);
    }
    // The drift: the median lateness of the last tenth less that of the first tenth (a late
    // push now and then does not move a median; a wrong speed or a clock that slips does).
    auto medianOf = [](std::vector<double> v) {
        std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
        return v[v.size() / 2];
    };
    const std::size_t tenth = late.size() / 10;
    const double drift =
        medianOf(std::vector<double>(late.end() - std::ptrdiff_t(tenth), late.end())) -
        medianOf(std::vector<double>(late.begin(), late.begin() + std::ptrdiff_t(tenth)));
    QVERIFY2(std::abs(drift) < 1e-3,
             qPrintable(QStringLiteral("drift %1 s over %2 s").arg(drift).arg(want)));
    const double earliest = *std::min_element(late.begin(), late.end());
    std::sort(late.begin(), late.end());
    const double median = late[late.size() / 2];
    const double p95 = late[late.size() * 95 / 100];
    qInfo(
        "speed %gx: span %.6f s for %.6f s, drift %.1f us; lateness min %.1f us, median %.1f "
        "us, p95 %.1f us, max %.1f us",
        speed, span, want, drift * 1e6, earliest * 1e6, median * 1e6, p95 * 1e6, late.back() * 1e6);
    QVERIFY(earliest > -2e-4);
    QVERIFY2(median < 5e-4, qPrintable(QString::number(median)));
    // A shared 2-core machine (load 10 while three engineers build) preempts a normal-priority
    // thread for milliseconds now and then: the tail is the machine's (reported, p95 0.6..12 ms
    // measured), not the device's; the deadlines are absolute, so a delay never accumulates
    // (the drift above) and is caught up at once.
    QVERIFY2(late.back() < 100e-3, qPrintable(QString::number(late.back())));
    QCOMPARE(dev.queueWaits(), std::int64_t{0});
}

void TestReplayDevice::pauseStopsPushing() {
    ReplayDevice dev(settingsFor(m_dir2k, 1.0));
    QVERIFY(dev.start());
    QTRY_VERIFY_WITH_TIMEOUT(dev.wrenches().size() > 100, 5000);
    dev.pause();
    QTRY_VERIFY_WITH_TIMEOUT(!dev.playing(), 2000);
    QTest::qWait(20);
    const std::int64_t pushed = dev.pushedSamples();
    const std::vector<WrenchSample> before = drainNow(dev);
    QTest::qWait(300);  // 600 samples at 1x, had it gone on
    QCOMPARE(dev.pushedSamples(), pushed);
    QVERIFY(drainNow(dev).empty());
    QCOMPARE(int(dev.state()), int(DeviceState::Running));
    dev.play();
    QTRY_VERIFY_WITH_TIMEOUT(dev.pushedSamples() > pushed + 50, 3000);
    // It goes on from the sample after the last one pushed: nothing lost, nothing twice.
    const std::vector<WrenchSample> after = drainNow(dev);
    QVERIFY(!before.empty() && !after.empty());
    QCOMPARE(after.front().sequence, before.back().sequence + 1);
    dev.stop();
}

void TestReplayDevice::fullQueueWaitsNeverDrops() {
    // Nobody drains for 0.3 s at 4x (2,400 samples due) a queue of 511: the device waits for
    // room instead of dropping, then goes on; every sample arrives once, in order.
    ReplaySettings s = settingsFor(m_dir2k, 4.0);
    s.queueCapacity = 256;
    ReplayDevice dev(s);
    QVERIFY(dev.start());
    QTest::qWait(300);
    QCOMPARE(dev.wrenches().size(), dev.wrenches().capacity());
    QVERIFY(dev.queueWaits() >= 1);
    const std::vector<WrenchSample> got = collect(dev, m_2k.wrench.size(), 10000);
    QCOMPARE(got.size(), m_2k.wrench.size());
    for (std::size_t i = 0; i < got.size(); ++i) QVERIFY(sameSample(got[i], m_2k.wrench[i]));
    QCOMPARE(dev.drops().wrenches, std::int64_t{0});
    QTRY_VERIFY_WITH_TIMEOUT(dev.atEnd(), 2000);
    // Every item counted once: pushed or (the side queues nobody drains here) dropped.
    QCOMPARE(dev.pushedSamples() + dev.drops().configurations + dev.drops().markers,
             std::int64_t(m_2k.wrench.size() + m_2k.config.size() + m_2k.markers.size()));
    dev.stop();
}

void TestReplayDevice::seekAndStepPushTheExactSample() {
    ReplayDevice dev(settingsFor(m_dir2k, 1.0, /*autoplay=*/false));
    QObject receiver;
    std::vector<double> seeked;
    connect(
        &dev, &ReplayDevice::seeked, &receiver, [&](double t) { seeked.push_back(t); },
        Qt::QueuedConnection);
    QVERIFY(dev.start());
    // Paused on the first sample, which is pushed (the display shows it).
    QTRY_COMPARE_WITH_TIMEOUT(dev.pushedSamples() >= 1, true, 2000);
    QTest::qWait(50);
    std::vector<WrenchSample> w = drainNow(dev);
    QCOMPARE(w.size(), std::size_t{1});
    QVERIFY(sameSample(w[0], m_2k.wrench[0]));
    ConfigurationSample cfg;
    QVERIFY(dev.configurations().tryPop(cfg));  // the configuration in force at t = 0
    QCOMPARE(cfg.sequence, m_2k.config[0].sequence);

    auto expectOne = [&](std::size_t index) {
        QTRY_VERIFY_WITH_TIMEOUT(dev.wrenches().size() >= 1, 2000);
        QTest::qWait(20);
        const std::vector<WrenchSample> one = drainNow(dev);
        QCOMPARE(one.size(), std::size_t{1});
        QVERIFY2(sameSample(one[0], m_2k.wrench[index]),
                 qPrintable(QStringLiteral("index %1").arg(index)));
        QCOMPARE(dev.positionIndex(), std::uint64_t(index));
        QCOMPARE(dev.position(), m_2k.wrench[index].t);
    };
    // A seek between two samples lands on the later one, 1.23456 s -> sample 2470 (1.235 s),
    // preceded by the configuration in force (1.2 s: row 12).
    dev.seek(1.23456);
    expectOne(2470);
    QVERIFY(dev.configurations().tryPop(cfg));
    QCOMPARE(cfg.sequence, m_2k.config[12].sequence);
    QCOMPARE(cfg.t, m_2k.config[12].t);
    MarkerFrame f;
    QVERIFY(dev.markers().tryPop(f));  // the frame of 1.225 s
    QCOMPARE(f.t, m_2k.markers[24].t);
    dev.stepForward();
    expectOne(2471);
    dev.stepBack();
    expectOne(2470);
    dev.stepBack();
    expectOne(2469);
    const double target = dev.position() - 1.0;  // 0.2345 s, as the difference rounds
    dev.jump(-1.0);
    const auto at = std::lower_bound(m_2k.wrench.begin(), m_2k.wrench.end(), target,
                                     [](const WrenchSample& a, double v) { return a.t < v; });
    const std::size_t jumped = std::size_t(at - m_2k.wrench.begin());
    QVERIFY(jumped == 469 || jumped == 470);
    expectOne(jumped);
    dev.toEnd();
    expectOne(7999);
    dev.toStart();
    expectOne(0);
    QTRY_COMPARE_WITH_TIMEOUT(seeked.size(), std::size_t{7}, 2000);
    QCOMPARE(seeked[0], m_2k.wrench[2470].t);
    QCOMPARE(seeked[4], m_2k.wrench[jumped].t);
    QVERIFY(!dev.playing());
    QString reason;
    QVERIFY(!dev.setSpeed(20, &reason));
    QCOMPARE(reason, QStringLiteral("replay: speed must be in 0.1..10, got 20"));
    QVERIFY(!dev.setLoop(2, 1, &reason));
    QVERIFY(reason.contains("end after its start"));
    dev.stop();
}

void TestReplayDevice::seekGivesTheWorkerTheConfigurationInForce() {
    // Paused seeks forward and back (the worker restarts its filter by itself at each jump;
    // the test waits for each seeked signal): each time the worker's newest snapshot is the target sample, estimated at the
    // configuration recorded in force there (config.csv's last row at or before it; 2.1 s has
    // a row at the sample's own time).
    ReplayDevice dev(settingsFor(m_dir2k, 1.0, /*autoplay=*/false));
    pipeline::WorkerSettings ws;
    ws.maxBacklog = std::numeric_limits<int>::max();
    pipeline::EstimatorWorker worker(test::paperTwoTubeRobot(), ws);
    QObject receiver;
    int restarts = 0;
    connect(
        &dev, &ReplayDevice::seeked, &receiver,
        [&](double) { ++restarts; },
        Qt::QueuedConnection);
    QVERIFY(worker.attach(&dev));
    QVERIFY(dev.start());
    QVERIFY(worker.start());
    const struct {
        double target;
        std::size_t sample, config;
    } cases[] = {
        {1.23456, 2470, 12}, {0.15, 300, 1}, {3.95, 7900, 39}, {0.0, 0, 0}, {2.0999, 4200, 21}};
    int n = 0;
    for (const auto& c : cases) {
        dev.seek(c.target);
        ++n;
        QTRY_COMPARE_WITH_TIMEOUT(restarts, n, 2000);
        QTRY_VERIFY_WITH_TIMEOUT((worker.output().update(), worker.output().front().sequence ==
                                                                m_2k.wrench[c.sample].sequence),
                                 2000);
        const Snapshot& o = worker.output().front();
        QCOMPARE(o.t, m_2k.wrench[c.sample].t);
        const Configuration& want = m_2k.config[c.config].q;
        QCOMPARE(o.q.tubeCount, 2);
        for (std::size_t k = 0; k < 2; ++k) {
            QCOMPARE(o.q.alpha[k], want.alpha[k]);
            QCOMPARE(o.q.beta[k], want.beta[k]);
        }
    }
    worker.stop();
    dev.stop();
}

void TestReplayDevice::loopWraps() {
    ReplaySettings s = settingsFor(m_dir2k, 2.0);
    s.loop = true;
    s.loopFromS = 0.99999;
    s.loopToS = 1.10001;  // samples 2000..2200: 0.1 s of session, 50 ms at 2x
    s.startS = 0.99999;
    ReplayDevice dev(s);
    QObject receiver;
    int seeks = 0;
    connect(
        &dev, &ReplayDevice::seeked, &receiver, [&](double) { ++seeks; }, Qt::QueuedConnection);
    QVERIFY(dev.start());
    const std::vector<WrenchSample> got = collect(dev, 3 * 201 + 10, 5000);
    dev.stop();
    QCOMPARE(got.size(), std::size_t(3 * 201 + 10));
    for (std::size_t k = 0; k < got.size(); ++k)
        QVERIFY2(sameSample(got[k], m_2k.wrench[2000 + k % 201]),
                 qPrintable(QStringLiteral("k %1").arg(k)));
    // The wrap keeps the original spacing: it comes when sample 2201 would have, (t_2201 -
    // t_2000) / 2 = 50.25 ms after the loop's first sample, never earlier (the clock's anchor
    // may precede the first push by 0.2 ms), and on a busy machine within 20 ms after.
    const double loopWall = (m_2k.wrench[2201].t - m_2k.wrench[2000].t) / 2.0;
    for (std::size_t k : {std::size_t{201}, std::size_t{402}}) {
        const double lap = double(got[k].hostNs - got[k - 201].hostNs) * 1e-9;
        QVERIFY2(lap > loopWall - 2e-4 && lap < loopWall + 20e-3,
                 qPrintable(QStringLiteral("lap %1 s, expected %2 s").arg(lap).arg(loopWall)));
    }
    QTRY_VERIFY_WITH_TIMEOUT(seeks >= 3, 2000);  // a wrap is a navigation
}

void TestReplayDevice::seekRestartsTheFilterInBand() {
    // Issue 11, "after a seek the filter ... restart[s] cleanly (no transient from the jump)":
    // playing at 2x, a seek back (1.5 s -> 0.5 s) and one forward (-> 3.0 s), with nothing
    // wired to seeked(). The worker restarts its gate and filter at the jump in t, before the
    // first sample of the new position, so each stretch after a seek is what a fresh pipeline
    // gives on the recording from the seek's sample on: equal within 1e-12 N (the same code in
    // the same order: in fact bit for bit), and neither jump counts as out of order.
    ReplayDevice dev(settingsFor(m_dir2k, 2.0));
    pipeline::WorkerSettings ws;
    ws.maxBacklog = std::numeric_limits<int>::max();
    pipeline::EstimatorWorker worker(test::paperTwoTubeRobot(), ws);
    QVERIFY(worker.attach(&dev));
    QVERIFY(dev.start());
    QVERIFY(worker.start());
    QTRY_VERIFY_WITH_TIMEOUT(dev.position() >= 1.5, 5000);
    dev.seek(0.5);
    QTRY_VERIFY_WITH_TIMEOUT(dev.navigations() >= 1 && dev.position() >= 0.8 &&
                                 dev.position() < 1.4,
                             5000);
    dev.seek(3.0);
    QTRY_VERIFY_WITH_TIMEOUT(dev.navigations() >= 2 && dev.position() >= 3.3, 5000);
    dev.pause();
    QTest::qWait(100);
    worker.output().update();
    const Snapshot o = worker.output().front();
    worker.stop();
    dev.stop();
    QCOMPARE(o.outOfOrder, std::int64_t{0});
    QCOMPARE(o.samples, o.estimates + o.failed);

    // The plotted stretches, split where t jumps.
    std::vector<std::vector<pipeline::EstimatorWorker::PlotSample>> stretches(1);
    pipeline::EstimatorWorker::PlotSample p;
    while (worker.plotSamples().tryPop(p)) {
        if (!stretches.back().empty() &&
            (p.t < stretches.back().back().t || p.t - stretches.back().back().t > 0.1))
            stretches.emplace_back();
        stretches.back().push_back(p);
    }
    QCOMPARE(stretches.size(), std::size_t{3});
    const double targets[] = {0.5, 3.0};
    for (int k = 0; k < 2; ++k) {
        const auto& got = stretches[std::size_t(k) + 1];
        // The seek lands on the first sample at or after the target.
        std::size_t i = 0;
        while (m_2k.wrench[i].t < targets[k]) ++i;
        SamplePipeline fresh(test::paperTwoTubeRobot(),
                             pipeline::pipelineOptions(ws, dev.fullScale(), 2000));
        std::size_t n = 0;
        double worst = 0;
        for (; i < m_2k.wrench.size() && n < got.size(); ++i) {
            const WrenchSample& w = m_2k.wrench[i];
            const ConditionedSample& c = fresh.condition(w.raw_S, Configuration::home(2), w.flags);
            if (c.status != EstimateStatus::Ok) continue;
            QCOMPARE(got[n].t, w.t);
            worst = std::max(worst,
                             (got[n].filtered_B.toVec6() - c.filtered_B.toVec6()).cwiseAbs().maxCoeff());
            ++n;
        }
        qInfo("after the seek to %.1f s: %zu samples plotted, largest difference from a fresh "
              "pipeline %.3g N",
              targets[k], n, worst);
        QVERIFY(n >= 500);  // >= 0.25 s of the session
        QCOMPARE(n, got.size());
        QVERIFY2(worst <= 1e-12, qPrintable(QString::number(worst)));
    }
}

void TestReplayDevice::recordedTaresAreReplayed() {
    // Issue 11, "Replaying tares": a session recorded from a SamplePipeline run here, tared
    // twice while recording (events.csv holds each tare at the time of the sample it was
    // applied at, as the GUI now writes it), replayed into the worker with the session's tares
    // (EstimatorWorker::setRecordedTares): every estimate equals the recorded estimates.csv
    // within 1e-9 m; after seeks (past the second tare, before the first, between them) each
    // stretch equals a fresh pipeline started there with the tare in force at the target.
    const std::string dir = m_tmp.filePath("tared").toStdString();
    const session::SessionInfo info = test::replayInfo(2000);
    const Robot& robot = info.robot;
    pipeline::WorkerSettings ws;
    ws.maxBacklog = std::numeric_limits<int>::max();
    const SamplePipelineOptions options = pipeline::pipelineOptions(ws, FullScale{}, 2000);
    const Configuration home = Configuration::home(2);
    constexpr std::size_t kSamples = 6000;  // 3 s at 2 kHz
    std::vector<WrenchSample> samples;
    {
        SamplePipeline live(robot, options);
        Wrench weight;
        QVERIFY(live.ownWeight(home, weight));
        session::SessionWriter::Options wo;
        wo.estimates = true;
        session::SessionWriter w(dir, info, wo);
        int tares = 0;
        for (std::size_t i = 0; i < kSamples; ++i) {
            const double x = static_cast<double>(i);
            // The robot's weight, a slowly moving tip load and a sensor bias (what a tare
            // takes out), as a raw sensor reading.
            Wrench w_B = weight;
            w_B.force += Vec3(0.01 * std::sin(x * 0.003), 0.006 * std::cos(x * 0.002), 0) +
                         Vec3(0.04, -0.03, 0.05);
            w_B.moment += Vec3(0.001 * std::sin(x * 0.003), -0.0015, 0.0004 * std::cos(x * 0.01));
            WrenchSample s;
            s.sequence = static_cast<std::int64_t>(i);
            s.hostNs = test::kReplayStartNs + static_cast<std::int64_t>(i) * 500'000;
            s.raw_S = robot.sensor.tareOffset_S(w_B);
            s.raw_S.force += robot.sensor.tare_S.force;
            s.raw_S.moment += robot.sensor.tare_S.moment;
            if (i == 1500) live.requestTare(500);
            if (i == 4000) live.requestTare(200);
            const PipelineSample& r = live.process(s.raw_S, home);
            QVERIFY(w.appendWrench(s));
            QVERIFY(w.appendEstimate(s.hostNs, r.ok() ? live.workspace().backbone.tip_B() : Pose{},
                                     r.status));
            if (r.conditioned.tare == TareEvent::Applied) {
                ++tares;
                QVERIFY(w.appendEvent(s.hostNs, "tare", "estimator", "tare applied", &live.tare()));
            }
            s.t = w.sessionTime(s.hostNs);
            samples.push_back(s);
        }
        QCOMPARE(tares, 2);
        QVERIFY(w.close());
    }
    session::Session recorded(dir);
    const std::vector<session::RecordedTare> tares =
        session::recordedTares(recorded.readEvents());
    QCOMPARE(tares.size(), std::size_t{2});
    std::vector<double> rows;
    for (std::size_t b = 0; b < recorded.estimates()->blockCount(); ++b)
        recorded.estimates()->readBlock(b, rows);
    const std::size_t cols = recorded.estimates()->columns();
    QCOMPARE(rows.size(), kSamples * cols);

    ReplayDevice dev(settingsFor(dir, 4.0));
    pipeline::EstimatorWorker worker(robot, ws);
    worker.setRecordedTares(tares);
    pipeline::RecordTapOptions to;
    to.estimates = true;
    pipeline::RecordTap tap(to);
    worker.setRecordTap(&tap);
    QVERIFY(worker.attach(&dev));
    QVERIFY(dev.start());
    QVERIFY(worker.start());
    QTRY_VERIFY_WITH_TIMEOUT(dev.atEnd() && tap.estimateCounts().offered == std::int64_t(kSamples),
                             10000);
    // Seeks: past the second tare, before the first, between them; 0.2 s of session each.
    const double targets[] = {2.6, 0.3, 1.9};
    for (double target : targets) {
        const std::uint64_t navigations = dev.navigations();
        dev.seek(target);
        dev.play();
        QTRY_VERIFY_WITH_TIMEOUT(dev.navigations() > navigations && dev.position() >= target + 0.2 &&
                                     dev.position() < target + 1,
                                 5000);
        dev.pause();
    }
    QTest::qWait(100);
    worker.setRecordTap(nullptr);
    worker.stop();
    dev.stop();
    std::vector<pipeline::EstimateRecord> got;
    pipeline::EstimateRecord er;
    while (tap.estimates().tryPop(er)) got.push_back(er);
    QVERIFY(got.size() > kSamples);

    // The whole replay against estimates.csv.
    double worst = 0;
    std::size_t ok = 0;
    for (std::size_t i = 0; i < kSamples; ++i) {
        const double* row = &rows[i * cols];
        QCOMPARE(got[i].t, row[0]);
        QCOMPARE(int(got[i].status), int(row[13]));
        if (got[i].status != EstimateStatus::Ok) continue;
        ++ok;
        worst = std::max(worst, (got[i].p_B - Vec3(row[1], row[2], row[3])).norm());
    }
    qInfo("replay of %zu samples (%zu estimated), 2 tares: largest tip difference from "
          "estimates.csv %.3g m",
          kSamples, ok, worst);
    QVERIFY(ok > kSamples / 2);
    QVERIFY2(worst <= 1e-9, qPrintable(QString::number(worst)));

    // Each stretch after a seek: a fresh pipeline from the target's sample, the tare in force
    // there set first (none before the first tare).
    std::size_t g = kSamples;
    for (double target : targets) {
        std::size_t i = 0;
        while (samples[i].t < target) ++i;
        QVERIFY(g < got.size());
        QCOMPARE(got[g].t, samples[i].t);
        SamplePipeline fresh(robot, options);
        for (const session::RecordedTare& rt : tares)
            if (rt.t < samples[i].t) fresh.setTare(rt.tare_B);
        double d = 0;
        std::size_t n = 0;
        for (; g < got.size() && i < kSamples && got[g].t == samples[i].t; ++g, ++i, ++n) {
            // The recorded tares that come due in the stretch, as the worker applies them.
            for (const session::RecordedTare& rt : tares)
                if (rt.t < samples[i].t && (i == 0 || !(rt.t < samples[i - 1].t)))
                    fresh.setTare(rt.tare_B);
            const PipelineSample& r = fresh.process(samples[i].raw_S, home);
            QCOMPARE(int(got[g].status), int(r.status));
            if (r.ok()) d = std::max(d, (got[g].p_B - fresh.workspace().backbone.tip_B().p).norm());
        }
        qInfo("after the seek to %.1f s: %zu samples, largest tip difference from a fresh "
              "pipeline with the tare in force %.3g m",
              target, n, d);
        QVERIFY(n >= 400);
        QVERIFY2(d <= 1e-9, qPrintable(QString::number(d)));
    }
    QCOMPARE(g, got.size());
}

void TestReplayDevice::endStopsOnTheLastSample() {
    const std::string dir = m_tmp.filePath("short").toStdString();
    ReplaySessionSpec spec;
    test::appendRun(spec.wrenchNs, 0, 500'000, 200);
    spec.sampleRateHz = 2000;
    const ReplaySessionData d = test::writeReplaySession(dir, spec);
    ReplayDevice dev(settingsFor(dir, 1.0));
    QObject receiver;
    std::vector<bool> playing;
    connect(
        &dev, &ReplayDevice::playingChanged, &receiver, [&](bool p) { playing.push_back(p); },
        Qt::QueuedConnection);
    QVERIFY(dev.start());
    const std::vector<WrenchSample> got = collect(dev, 200, 5000);
    QCOMPARE(got.size(), std::size_t{200});
    QTRY_VERIFY_WITH_TIMEOUT(dev.atEnd(), 2000);
    QVERIFY(!dev.playing());
    QCOMPARE(int(dev.state()), int(DeviceState::Running));
    QCOMPARE(dev.position(), d.wrench.back().t);
    QTest::qWait(100);
    QVERIFY(drainNow(dev).empty());
    QTRY_COMPARE_WITH_TIMEOUT(playing, (std::vector<bool>{true, false}), 2000);
    dev.stop();
}

void TestReplayDevice::aboveOneTheWorkerSkipsEstimatesNotSamples() {
    // 8 kHz for 2 s, replayed at 10x (80,000 samples/s) into a worker allowed a backlog of one:
    // it skips estimates (counted), and takes every sample (its record tap sees them all).
    const std::string dir = m_tmp.filePath("s8k").toStdString();
    ReplaySessionSpec spec;
    test::appendRun(spec.wrenchNs, 0, 125'000, 16000);
    spec.sampleRateHz = 8000;
    const ReplaySessionData d = test::writeReplaySession(dir, spec);
    ReplayDevice dev(settingsFor(dir, 10.0));
    pipeline::WorkerSettings ws;
    ws.maxBacklog = 1;
    pipeline::EstimatorWorker worker(test::paperTwoTubeRobot(), ws);
    pipeline::RecordTap tap;
    worker.setRecordTap(&tap);
    QVERIFY(worker.attach(&dev));
    QVERIFY(dev.start());
    QVERIFY(worker.start());
    QTRY_VERIFY_WITH_TIMEOUT(dev.atEnd() && tap.wrenchCounts().offered == 16000, 15000);
    QTest::qWait(50);
    worker.output().update();
    const Snapshot& o = worker.output().front();
    worker.setRecordTap(nullptr);
    worker.stop();
    dev.stop();
    QCOMPARE(o.samples, std::int64_t{16000});
    QCOMPARE(o.estimates + o.skipped + o.failed, o.samples);
    QCOMPARE(o.outOfOrder, std::int64_t{0});
    std::int64_t skippedRecords = 0, n = 0;
    pipeline::WrenchRecord r;
    while (tap.wrenches().tryPop(r)) {
        QVERIFY(sameSample(r.sample, d.wrench[std::size_t(n)]));
        ++n;
        if (r.skipped) ++skippedRecords;
    }
    QCOMPARE(n, std::int64_t{16000});
    QCOMPARE(skippedRecords, o.skipped);
    // The plots get every sample the gate passed, skipped or not (issue 11: "never samples of
    // the plots"; EstimatorWorker::Loop::skip), conditioned exactly as a fresh pipeline
    // conditions the whole recording in order (the filter advanced through the skipped ones).
    SamplePipeline fresh(test::paperTwoTubeRobot(),
                         pipeline::pipelineOptions(ws, dev.fullScale(), 8000));
    const Configuration home = Configuration::home(2);
    std::int64_t plotted = 0, passed = 0;
    double worst = 0;
    pipeline::EstimatorWorker::PlotSample ps;
    for (const WrenchSample& w : d.wrench) {
        const ConditionedSample& c = fresh.condition(w.raw_S, home, w.flags);
        if (c.status != EstimateStatus::Ok) continue;
        ++passed;
        if (!worker.plotSamples().tryPop(ps)) continue;
        ++plotted;
        QCOMPARE(ps.t, w.t);
        worst = std::max(worst, (ps.filtered_B.toVec6() - c.filtered_B.toVec6()).cwiseAbs().maxCoeff());
    }
    QVERIFY2(worst <= 1e-12, qPrintable(QString::number(worst)));
    qInfo("10x: %lld samples, %lld estimated, %lld skipped, %lld failed, %lld plotted",
          qlonglong(o.samples), qlonglong(o.estimates), qlonglong(o.skipped), qlonglong(o.failed),
          qlonglong(plotted));
    QVERIFY(o.skipped > 0);  // 80 kHz with a backlog of one: skipping is certain
    QCOMPARE(plotted, passed);
    QVERIFY(passed > 15000);  // all but the NaN and flagged rows (replayWrench)
}

void TestReplayDevice::pluginLoadsFromTheBuildTree() {
    DeviceRegistry registry;
    registry.scan({kPluginDir});
    DeviceFactory* f = registry.factory(QStringLiteral("replay"));
    QVERIFY2(f, qPrintable(registry.errors().join('\n')));
    const QString dir = QString::fromStdString(m_dir2k);
    const ResolvedDeviceUri r =
        parseDeviceUri(QStringLiteral("replay://?session=%1&speed=4&autoplay=0")
                           .arg(QString::fromLatin1(QUrl::toPercentEncoding(dir))),
                       registry);
    QCOMPARE(r.factory, f);
    QCOMPARE(r.settings.value("session").toString(), dir);
    QCOMPARE(r.settings.value("speed").toDouble(), 4.0);
    QCOMPARE(int(f->probe(r.settings)), int(Presence::Yes));
    std::unique_ptr<Device> d(f->create(r.settings));
    QVERIFY(d);
    QCOMPARE(d->kind(), QStringLiteral("replay"));
    QCOMPARE(d->nominalSampleRateHz(), 2000.0);  // session.json's, before start
    QVERIFY(d->capabilities().testFlag(Capability::Wrenches));
    QVERIFY(d->capabilities().testFlag(Capability::Configurations));
    QVERIFY(d->capabilities().testFlag(Capability::Markers));
    // Driven by name, as an application that did not link ctr_device_replay would.
    SeekedReceiver receiver;
    QVERIFY(connect(d.get(), SIGNAL(seeked(double)), &receiver, SLOT(onSeeked(double)),
                    Qt::QueuedConnection));
    QVERIFY2(d->start(), qPrintable(d->lastError()));
    QTRY_VERIFY_WITH_TIMEOUT(d->wrenches().size() == 1, 2000);  // paused on the first sample
    WrenchSample first;
    QVERIFY(d->wrenches().tryPop(first));
    QVERIFY(sameSample(first, m_2k.wrench[0]));
    QVERIFY(QMetaObject::invokeMethod(d.get(), "seek", Qt::DirectConnection, Q_ARG(double, 2.0)));
    QTRY_VERIFY_WITH_TIMEOUT(d->wrenches().size() == 1, 2000);
    WrenchSample at;
    QVERIFY(d->wrenches().tryPop(at));
    QVERIFY(sameSample(at, m_2k.wrench[4000]));
    double position = -1;
    QVERIFY(QMetaObject::invokeMethod(d.get(), "position", Qt::DirectConnection,
                                      Q_RETURN_ARG(double, position)));
    QCOMPARE(position, m_2k.wrench[4000].t);
    bool ok = true;
    QVERIFY(QMetaObject::invokeMethod(d.get(), "setSpeed", Qt::DirectConnection,
                                      Q_RETURN_ARG(bool, ok), Q_ARG(double, 12.0)));
    QVERIFY(!ok);
    QTRY_COMPARE_WITH_TIMEOUT(receiver.seeked.size(), std::size_t{1}, 2000);
    QCOMPARE(receiver.seeked[0], m_2k.wrench[4000].t);
    d->stop();
    // Settings the schema refuses, by name.
    for (const QString& uri :
         {QStringLiteral("replay://?session=x&speed=20"), QStringLiteral("replay://?speed=1"),
          QStringLiteral("replay://?session=x&loop=1&loop_from_s=2&loop_to_s=1")}) {
        try {
            const ResolvedDeviceUri bad = parseDeviceUri(uri, registry);
            std::unique_ptr<Device>(bad.factory->create(bad.settings));
            QFAIL(qPrintable(uri));
        } catch (const std::exception& e) {
            QVERIFY2(QString::fromUtf8(e.what()).contains("replay"), e.what());
        }
    }
    QCOMPARE(int(f->probe(QJsonObject{{"session", "/nonexistent/session"}})), int(Presence::No));
}

void TestReplayDevice::badFoldersFailStart() {
    const QString missing = m_tmp.filePath("absent");
    const QString empty = m_tmp.filePath("empty");
    QVERIFY(QDir().mkpath(empty));
    const QString torn = m_tmp.filePath("nowrench");
    {
        ReplaySessionSpec spec;
        test::appendRun(spec.wrenchNs, 0, 1'000'000, 10);
        test::writeReplaySession(torn.toStdString(), spec);
        QVERIFY(std::filesystem::remove(torn.toStdString() + "/wrench.csv"));
    }
    const QString emptyWrench = m_tmp.filePath("nosamples");
    test::writeReplaySession(emptyWrench.toStdString(), ReplaySessionSpec{});
    const struct {
        QString dir;
        const char* reason;
    } cases[] = {{missing, "no such folder"},
                 {empty, "session.json"},
                 {torn, "wrench.csv"},
                 {emptyWrench, "no wrench samples"}};
    for (const auto& c : cases) {
        ReplayDevice dev(settingsFor(c.dir.toStdString()));
        QSignalSpy errors(&dev, &Device::errorOccurred);
        QVERIFY(!dev.start());
        QCOMPARE(int(dev.state()), int(DeviceState::Error));
        QVERIFY2(dev.lastError().startsWith(QStringLiteral("replay: ") + c.dir),
                 qPrintable(dev.lastError()));
        QVERIFY2(dev.lastError().contains(QLatin1String(c.reason)), qPrintable(dev.lastError()));
        QCOMPARE(errors.size(), 1);
    }
}

QTEST_GUILESS_MAIN(TestReplayDevice)
#include "tst_replay_device.moc"
