// ctr::pipeline::EstimatorWorker, fed by a scripted fake device or the simulated robot. No
// wall-clock timing in any assertion: waits are QTRY on the counters of the latest snapshot.
#include <QtTest>

#include "qtest_ctr.h"  // QCOMPARE on ctrsense enums prints names (the toString trap)

#include <cmath>
#include <limits>
#include <memory>

#include "ctr/devices/simulator_device.h"
#include "ctr/segments.h"
#include "ctr/simulator.h"
#include "estimator_worker.h"
#include "fake_device.h"
#include "test_robots.h"

using namespace ctr;
using ctr::devices::Capability;
using ctr::pipeline::EstimatorWorker;
using ctr::pipeline::WorkerSettings;
using ctr::test::FakeDevice;

namespace {

constexpr int kTimeoutMs = 60000;  // generous: the sanitizer builds run several times slower

const Snapshot& latest(EstimatorWorker& w) {
    w.output().update();
    return w.output().front();
}

WorkerSettings noSkipSettings() {
    WorkerSettings s;
    s.maxBacklog = std::numeric_limits<int>::max();
    return s;
}

Wrench tipLoadWrench(const Robot& robot, const Vec3& tipForce_B) {
    // A plausible base wrench: a tip force at the unloaded tip of the home configuration.
    EstimatorWorkspace ws(robot, {});
    Wrench none;
    estimate(robot, Configuration::home(robot.tubeCount()), none, ws);
    Wrench w;
    w.force = tipForce_B;
    w.moment = ws.backbone.tip_B().p.cross(tipForce_B);
    return w;
}

int jointsFor(const Robot& robot, const Configuration& q, int links) {
    SegmentList seg;
    computeSegments(robot, q, seg);
    return seg.count * links + 1;
}

/// Largest joint position difference between a snapshot's estimate and ctr::estimate on the
/// snapshot's own inputs, or infinity if they differ in length or status.
double differenceFromCore(const Robot& robot, const Snapshot& snap, const EstimatorOptions& o) {
    EstimatorWorkspace ws(robot, o);
    const EstimateResult r = estimate(robot, snap.q, snap.filtered_B, ws);
    if (!r.ok() || ws.backbone.count != snap.estimate.count)
        return std::numeric_limits<double>::infinity();
    double d = 0;
    for (int i = 0; i < snap.estimate.count; ++i) {
        d = std::max(d, (ws.backbone.p_B[i] - snap.estimate.p_B[i]).cwiseAbs().maxCoeff());
        d = std::max(d, (ws.backbone.R_B[i] - snap.estimate.R_B[i]).cwiseAbs().maxCoeff());
        d = std::max(d, std::abs(ws.backbone.s[i] - snap.estimate.s[i]));
    }
    return d;
}

devices::SimulatorSettings fastSimulator(std::int64_t samples, bool noise) {
    devices::SimulatorSettings s;
    s.pacing = devices::Pacing::AsFastAsPossible;
    s.maxSamples = samples;
    s.realisticNoise = noise;
    return s;
}

/// Attaches the source, then starts the worker and the source (in that order: no sample is
/// pushed before the worker listens).
bool attachAndStart(EstimatorWorker& w, devices::Device& source) {
    return w.attach(&source) && w.start() && source.start();
}

}  // namespace

class TestEstimatorWorker : public QObject {
    Q_OBJECT
private slots:
    void startWithoutWrenchSourceFails();
    void invalidSettingsRejected();
    void filterFollowsTheSourceRate();
    void driveConfigurationAlignedByHostClock();
    void markersJoinTheEstimateNearestInTime();
    void laggingStreamIsReported();
    void garbageSideSamplesAreRefused();
    void estimatesEverySampleOnceInOrder();
    void skipsToNewestWhenBehind();
    void plotGapsCounted();
    void setConfigurationMovesTheEstimate();
    void sourceConfigurationOverridesSetConfiguration();
    void nanSampleCountedFailedNextOnesFine();
    void invalidConfigurationCountedFailed();
    void settingsChangeApplied();
    void robotChangeApplied();
    void tareRemovesBiasKeepsWeight();
    void tareWithoutGravityRemovesEverything();
    void simulatorEndToEnd();
    void snapshotEstimateMatchesCore();
    void cosseratRunsOnTheNewestSample();
    void truthStreamFollowsWhileRunning();
    void throughput();
    // Issue 8.
    void spikesAndSaturationAreGatedAndCounted();
    void estimateOutsideTheEnvelopeIsNotPublished();
    void setConfigurationRefusesBadValues();
    void tareAppliedCarriesTheSampleTime();
    void configurationAfterASeekBack_data();
    void configurationAfterASeekBack();
};

void TestEstimatorWorker::startWithoutWrenchSourceFails() {
    EstimatorWorker w(test::paperTwoTubeRobot(), WorkerSettings{});
    QSignalSpy errors(&w, &EstimatorWorker::errorOccurred);
    QVERIFY(!w.start());
    QCOMPARE(errors.count(), 1);
    QVERIFY(errors.at(0).at(0).toString().contains("no attached device provides wrench"));
    FakeDevice markersOnly(Capability::Markers);
    QVERIFY(w.attach(&markersOnly));
    QVERIFY(!w.attach(&markersOnly));  // once
    QVERIFY(!w.start());
    QVERIFY(!w.isRunning());
}

void TestEstimatorWorker::invalidSettingsRejected() {
    WorkerSettings bad;
    bad.filterCutoffHz = 600;  // above Nyquist at 1 kHz
    QVERIFY(EstimatorWorker::validate(bad, 1000.0).contains("filter.cutoffHz"));
    // The source's rate not known yet (0: follow the source): checked when it is.
    QVERIFY(EstimatorWorker::validate(bad).isEmpty());
    bad.sampleRateHz = 1000;  // a rate given: checked at once
    QVERIFY(EstimatorWorker::validate(bad).contains("filter.cutoffHz"));
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument,
                             EstimatorWorker(test::paperTwoTubeRobot(), bad));
    EstimatorWorker w(test::paperTwoTubeRobot(), WorkerSettings{});
    QSignalSpy errors(&w, &EstimatorWorker::errorOccurred);
    QVERIFY(!w.setSettings(bad));
    QCOMPARE(errors.count(), 1);
    QVERIFY(errors.at(0).at(0).toString().contains("filter.cutoffHz"));
    QCOMPARE(w.settings().filterCutoffHz, 30.0);  // the old ones stay
    WorkerSettings links;
    links.estimator.linksPerSegment = 0;
    QVERIFY(!w.setSettings(links));
    QVERIFY(errors.at(1).at(0).toString().contains("estimator.linksPerSegment"));
    Robot broken = test::paperTwoTubeRobot();
    broken.tubes[0].outerDiameter = -1;
    QVERIFY(!w.setRobot(broken));
    QCOMPARE(errors.count(), 3);
    // A value whose nanoseconds would overflow an int64 (and so switch the rate limit off).
    WorkerSettings rareCosserat;
    rareCosserat.cosseratIntervalMs = 1e13;
    QVERIFY(EstimatorWorker::validate(rareCosserat).contains("cosseratIntervalMs"));
    QVERIFY(EstimatorWorker::validate(WorkerSettings{}).isEmpty());
}

void TestEstimatorWorker::filterFollowsTheSourceRate() {
    // Issue 9: the filter is designed for the wrench source's own rate (the fake: 1 kHz). A
    // setting that disagrees is refused at start, naming both rates; 0 follows the source.
    const Robot robot = test::paperTwoTubeRobot();
    WorkerSettings wrongRate;
    wrongRate.sampleRateHz = 8000;
    {
        EstimatorWorker w(robot, wrongRate);
        test::FakeDevice source;
        QSignalSpy errors(&w, &EstimatorWorker::errorOccurred);
        QVERIFY(w.attach(&source));
        QVERIFY(!w.start());
        QCOMPARE(errors.count(), 1);
        const QString message = errors.at(0).at(0).toString();
        QVERIFY2(message.contains("8000 Hz") && message.contains("1000 Hz"), qPrintable(message));
    }
    {
        // 0 (the default): runs; a cutoff above the source's Nyquist is refused while running.
        EstimatorWorker w(robot, WorkerSettings{});
        test::FakeDevice source;
        source.endless = true;
        QSignalSpy errors(&w, &EstimatorWorker::errorOccurred);
        QVERIFY(attachAndStart(w, source));
        WorkerSettings high;
        high.filterCutoffHz = 600;
        QVERIFY(!w.setSettings(high));
        QCOMPARE(errors.count(), 1);
        QVERIFY2(errors.at(0).at(0).toString().contains("filter.cutoffHz"),
                 qPrintable(errors.at(0).at(0).toString()));
        WorkerSettings low;
        low.filterCutoffHz = 400;  // below 500 Hz: fine at 1 kHz
        QVERIFY(w.setSettings(low));
        w.stop();
    }
}

void TestEstimatorWorker::driveConfigurationAlignedByHostClock() {
    // Issue 9: a wrench sample acquired at host time h is estimated with the drive's newest
    // configuration acquired at or before h, whatever arrived since. Three drive positions
    // at 0.5, 2.5 and 4.5 ms, all queued before any wrench sample; wrench samples every 1 ms.
    const Robot robot = test::paperTwoTubeRobot();
    EstimatorWorker w(robot, noSkipSettings());
    FakeDevice sensor(Capability::Wrenches | Capability::Configurations);
    FakeDevice drive(Capability::Configurations);
    // The sensor also reports configurations (as the simulator does) but the rig gives that
    // role to the drive: its own stream must be ignored.
    QVERIFY(w.attach(&sensor, Capability::Wrenches));
    QVERIFY(w.attach(&drive));
    const std::int64_t base = 1'000'000'000;
    const auto config = [](double a2) {
        Configuration q = Configuration::home(2);
        q.alpha[1] = a2;
        return q;
    };
    const double alphas[3] = {0.1, 0.2, 0.3};
    for (int i = 0; i < 3; ++i) {
        ConfigurationSample c;
        c.sequence = i;
        c.hostNs = base + 500'000 + 2'000'000 * i;
        c.q = config(alphas[i]);
        QVERIFY(drive.configurations().tryPush(c));
    }
    ConfigurationSample ignored;
    ignored.q = config(-1.0);
    ignored.hostNs = base;
    QVERIFY(sensor.configurations().tryPush(ignored));
    QVERIFY(w.start());
    const double expected[6] = {0.0, 0.1, 0.1, 0.2, 0.2, 0.3};
    for (int k = 0; k < 6; ++k) {
        WrenchSample s = FakeDevice::sample(k, Wrench{});
        s.hostNs = base + 1'000'000 * k;
        QVERIFY(sensor.wrenches().tryPush(s));
        QTRY_VERIFY_WITH_TIMEOUT(latest(w).sequence == k, kTimeoutMs);
        QCOMPARE(latest(w).q.alpha[1], expected[k]);
    }
    w.stop();
}

void TestEstimatorWorker::markersJoinTheEstimateNearestInTime() {
    // A marker frame acquired at 2.5 ms (host clock) joins the snapshot of the wrench sample
    // acquired at 3 ms, the first at or after it, although it arrived before any of them.
    const Robot robot = test::paperTwoTubeRobot();
    EstimatorWorker w(robot, noSkipSettings());
    FakeDevice sensor;
    FakeDevice tracker(Capability::Markers);
    QVERIFY(w.attach(&sensor));
    QVERIFY(w.attach(&tracker));
    const std::int64_t base = 2'000'000'000;
    MarkerFrame f;
    f.sequence = 7;
    f.count = 2;
    f.hostNs = base + 2'500'000;
    QVERIFY(tracker.markers().tryPush(f));
    QVERIFY(w.start());
    for (int k = 0; k < 5; ++k) {
        WrenchSample s = FakeDevice::sample(k, Wrench{});
        s.hostNs = base + 1'000'000 * k;
        QVERIFY(sensor.wrenches().tryPush(s));
        QTRY_VERIFY_WITH_TIMEOUT(latest(w).sequence == k, kTimeoutMs);
        QCOMPARE(latest(w).markers.count, k < 3 ? 0 : 2);
        if (k >= 3) QCOMPARE(latest(w).markers.sequence, std::int64_t{7});
    }
    w.stop();
}

void TestEstimatorWorker::laggingStreamIsReported() {
    // Issue 9: a tracker whose frames arrive 200 ms after they were acquired, while the wrench
    // samples arrive at once: the worker says so (once), within a second or two.
    const Robot robot = test::paperTwoTubeRobot();
    EstimatorWorker w(robot, WorkerSettings{});
    FakeDevice sensor;
    sensor.endless = true;
    FakeDevice tracker(Capability::Markers);
    QVERIFY(w.attach(&sensor));
    QVERIFY(w.attach(&tracker));
    QSignalSpy errors(&w, &EstimatorWorker::errorOccurred);
    QVERIFY(w.start() && sensor.start());
    const auto lagged = [&] {
        for (const QList<QVariant>& e : errors)
            if (e.at(0).toString().contains("lags the wrench stream by")) return true;
        return false;
    };
    for (int i = 0; i < 400 && !lagged(); ++i) {
        MarkerFrame f;
        f.sequence = i;
        f.count = 1;
        f.hostNs = steadyNowNs() - 200'000'000;
        tracker.markers().tryPush(f);
        QTest::qWait(10);
    }
    QVERIFY2(lagged(), "no lag message");
    w.stop();
}

void TestEstimatorWorker::garbageSideSamplesAreRefused() {
    // A drive that sends a NaN configuration or one for another tube count, and a tracker that
    // sends infinite and absurd positions: refused and counted; the last good configuration
    // stays in force, the bad markers become dropped ones (NaN), the good marker stays.
    const Robot robot = test::paperTwoTubeRobot();
    EstimatorWorker w(robot, noSkipSettings());
    FakeDevice sensor;
    FakeDevice drive(Capability::Configurations);
    FakeDevice tracker(Capability::Markers);
    QVERIFY(w.attach(&sensor) && w.attach(&drive) && w.attach(&tracker));
    ConfigurationSample good;
    good.q = Configuration::home(2);
    good.q.alpha[1] = 0.4;
    good.hostNs = 1;
    ConfigurationSample nan = good;
    nan.q.alpha[0] = std::numeric_limits<double>::quiet_NaN();
    nan.hostNs = 2;
    ConfigurationSample three = good;
    three.q = Configuration::home(3);
    three.hostNs = 3;
    QVERIFY(drive.configurations().tryPush(good) && drive.configurations().tryPush(nan) &&
            drive.configurations().tryPush(three));
    MarkerFrame f;
    f.count = 3;
    f.hostNs = 1;
    f.p_W[0] = Vec3(0, 0, 0.1);
    f.p_W[1] = Vec3(std::numeric_limits<double>::infinity(), 0, 0);
    f.p_W[2] = Vec3(1e300, 0, 0);
    QVERIFY(tracker.markers().tryPush(f));
    QVERIFY(w.start());
    WrenchSample s = FakeDevice::sample(0, Wrench{});
    s.hostNs = 10;
    QVERIFY(sensor.wrenches().tryPush(s));
    QTRY_VERIFY_WITH_TIMEOUT(latest(w).sequence == 0, kTimeoutMs);
    const Snapshot& o = latest(w);
    QCOMPARE(o.q.alpha[1], 0.4);
    QCOMPARE(o.status, EstimateStatus::Ok);
    QCOMPARE(o.refusedSideSamples, std::int64_t{4});
    QCOMPARE(o.markers.count, 3);
    QVERIFY(o.markers.p_W[0].allFinite());
    QVERIFY(std::isnan(o.markers.p_W[1].x()) && std::isnan(o.markers.p_W[2].x()));
    w.stop();
}

void TestEstimatorWorker::estimatesEverySampleOnceInOrder() {
    const Robot robot = test::paperTwoTubeRobot();
    FakeDevice dev(Capability::Wrenches, 1024);  // small queue: the device waits on it often
    const Wrench w_B = tipLoadWrench(robot, Vec3(0.05, -0.02, 0.0));
    for (std::int64_t k = 0; k < 40000; ++k) {
        Wrench raw = w_B;
        raw.force.x() += 1e-4 * std::sin(0.01 * static_cast<double>(k));  // not constant
        dev.script.push_back(FakeDevice::sample(k, raw));
    }
    EstimatorWorker w(robot, noSkipSettings());
    QVERIFY(attachAndStart(w, dev));
    QTRY_COMPARE_WITH_TIMEOUT(latest(w).samples, std::int64_t(40000), kTimeoutMs);
    const Snapshot& s = latest(w);
    QCOMPARE(s.estimates, std::int64_t(40000));
    QCOMPARE(s.skipped, std::int64_t(0));
    QCOMPARE(s.outOfOrder, std::int64_t(0));
    QCOMPARE(s.failed, std::int64_t(0));
    QCOMPARE(s.sequence, std::int64_t(39999));
    QCOMPARE(s.status, EstimateStatus::Ok);
    QCOMPARE(dev.droppedSamples(), std::int64_t(0));
    w.stop();
    QVERIFY(!w.isRunning());
}

void TestEstimatorWorker::plotGapsCounted() {
    // Nobody drains the plot queue (a hidden window): it fills, the rest are counted as plot
    // gaps, and the estimator still takes every sample. What the plot got plus what it missed
    // is every estimated sample, and what it got is the oldest ones, in order.
    const Robot robot = test::paperTwoTubeRobot();
    EstimatorWorker w(robot, noSkipSettings());
    const auto capacity = static_cast<std::int64_t>(w.plotSamples().capacity());
    QVERIFY(capacity >= 8 * 8000);  // 8 s at 8 kHz
    const std::int64_t n = capacity + 10000;  // more than the plot queue holds
    FakeDevice dev(Capability::Wrenches, 4096);
    const Wrench w_B = tipLoadWrench(robot, Vec3(0.05, 0.0, 0.0));
    for (std::int64_t k = 0; k < n; ++k) dev.script.push_back(FakeDevice::sample(k, w_B));
    QVERIFY(attachAndStart(w, dev));
    QTRY_COMPARE_WITH_TIMEOUT(latest(w).samples, n, kTimeoutMs);
    const Snapshot& s = latest(w);
    QCOMPARE(s.estimates, n);
    EstimatorWorker::PlotSample p;
    std::int64_t got = 0;
    bool inOrder = true;
    while (w.plotSamples().tryPop(p)) {
        inOrder = inOrder && std::abs(p.t - static_cast<double>(got) / 1000.0) < 1e-12;
        ++got;
    }
    QVERIFY(inOrder);
    QVERIFY2(s.plotDropped > 0, "the queue never filled");
    QCOMPARE(got + s.plotDropped, n);
    QCOMPARE(got, capacity);
    w.stop();
}

void TestEstimatorWorker::skipsToNewestWhenBehind() {
    const Robot robot = test::paperTwoTubeRobot();
    FakeDevice dev(Capability::Wrenches, 8192);
    const Wrench w_B = tipLoadWrench(robot, Vec3(0.0, 0.05, 0.0));
    // 8000 samples wait before the worker starts: far more than maxBacklog, so skipping is
    // certain, not a matter of thread timing.
    for (std::int64_t k = 0; k < 8000; ++k)
        QVERIFY(dev.wrenches().tryPush(FakeDevice::sample(k, w_B)));
    for (std::int64_t k = 8000; k < 40000; ++k) dev.script.push_back(FakeDevice::sample(k, w_B));
    WorkerSettings settings;
    settings.maxBacklog = 4;
    EstimatorWorker w(robot, settings);
    QVERIFY(attachAndStart(w, dev));
    QTRY_COMPARE_WITH_TIMEOUT(latest(w).samples, std::int64_t(40000), kTimeoutMs);
    const Snapshot& s = latest(w);
    QVERIFY(s.skipped > 0);
    QVERIFY(s.estimates > 0);
    QCOMPARE(s.estimates + s.skipped + s.failed, s.samples);
    QCOMPARE(s.outOfOrder, std::int64_t(0));    // skipped samples still count for the order
    QCOMPARE(s.sequence, std::int64_t(39999));  // the newest is never skipped
    qInfo("estimated %lld, skipped %lld of 40000", static_cast<long long>(s.estimates),
          static_cast<long long>(s.skipped));
    // Issue 11, "never samples of the plots": every sample, skipped or not, reached the plots,
    // conditioned as a fresh pipeline conditions the whole stream (the filter advanced through
    // the skipped ones). Same code, same order: equal to 1e-12 N (in fact bit for bit).
    SamplePipeline fresh(robot, pipeline::pipelineOptions(settings, dev.fullScale(),
                                                          dev.nominalSampleRateHz()));
    const Configuration home = Configuration::home(robot.tubeCount());
    EstimatorWorker::PlotSample p;
    std::int64_t plotted = 0;
    double worst = 0;
    while (w.plotSamples().tryPop(p)) {
        const ConditionedSample& c = fresh.condition(w_B, home);
        QCOMPARE(p.t, static_cast<double>(plotted) / 1000.0);
        worst = std::max(worst, (p.filtered_B.toVec6() - c.filtered_B.toVec6()).cwiseAbs().maxCoeff());
        ++plotted;
    }
    QCOMPARE(plotted, std::int64_t(40000));
    QVERIFY2(worst <= 1e-12, qPrintable(QString::number(worst)));
}

void TestEstimatorWorker::setConfigurationMovesTheEstimate() {
    const Robot robot = test::paperTwoTubeRobot(false);
    FakeDevice dev;
    dev.endless = true;  // zero wrench: the unloaded shape
    WorkerSettings settings;
    settings.estimator.gravity = false;
    EstimatorWorker w(robot, settings);
    QVERIFY(attachAndStart(w, dev));
    QTRY_VERIFY_WITH_TIMEOUT(latest(w).estimates > 10, kTimeoutMs);
    const Configuration home = Configuration::home(2);
    QCOMPARE(latest(w).q.alpha[1], home.alpha[1]);
    const Vec3 tipHome = latest(w).estimate.tip_B().p;

    Configuration q = home;
    q.alpha[1] = M_PI / 2;  // turn the outer tube: the tip swings sideways
    q.beta[0] = -0.01;
    q.beta[1] = -0.01;
    w.setConfiguration(q);
    QTRY_COMPARE_WITH_TIMEOUT(latest(w).q.alpha[1], M_PI / 2, kTimeoutMs);
    const Snapshot& s = latest(w);
    QCOMPARE(s.q.beta[0], -0.01);
    const Vec3 tip = s.estimate.tip_B().p;
    QVERIFY2((tip - tipHome).norm() > 0.01, "the tip should move by more than 10 mm");
    EstimatorWorkspace ws(robot, settings.estimator);
    QVERIFY(estimate(robot, q, s.filtered_B, ws).ok());
    QVERIFY((ws.backbone.tip_B().p - tip).norm() < 1e-12);
}

void TestEstimatorWorker::sourceConfigurationOverridesSetConfiguration() {
    const Robot robot = test::paperTwoTubeRobot(false);
    FakeDevice dev(Capability::Wrenches | Capability::Configurations);
    dev.endless = true;
    WorkerSettings settings;
    settings.estimator.gravity = false;
    EstimatorWorker w(robot, settings);
    Configuration gui = Configuration::home(2);
    gui.alpha[1] = 0.5;
    w.setConfiguration(gui);
    QVERIFY(attachAndStart(w, dev));
    QTRY_COMPARE_WITH_TIMEOUT(latest(w).q.alpha[1], 0.5, kTimeoutMs);

    ConfigurationSample c;
    c.t = 0.0;  // applies to every wrench sample from t = 0 on
    c.q = Configuration::home(2);
    c.q.alpha[1] = -1.0;
    QVERIFY(dev.configurations().tryPush(c));
    QTRY_COMPARE_WITH_TIMEOUT(latest(w).q.alpha[1], -1.0, kTimeoutMs);
    // From now on the source decides; a GUI value is ignored.
    gui.alpha[1] = 1.5;
    w.setConfiguration(gui);
    const std::int64_t after = latest(w).estimates;
    QTRY_VERIFY_WITH_TIMEOUT(latest(w).estimates > after + 100, kTimeoutMs);
    QCOMPARE(latest(w).q.alpha[1], -1.0);
}

void TestEstimatorWorker::nanSampleCountedFailedNextOnesFine() {
    const Robot robot = test::paperTwoTubeRobot();
    FakeDevice dev;
    const Wrench w_B = tipLoadWrench(robot, Vec3(0.02, 0.0, 0.0));
    for (std::int64_t k = 0; k < 1000; ++k) {
        Wrench raw = w_B;
        if (k == 500) raw.force.y() = std::numeric_limits<double>::quiet_NaN();
        dev.script.push_back(FakeDevice::sample(k, raw));
    }
    EstimatorWorker w(robot, noSkipSettings());  // filter on: a NaN would poison it
    QVERIFY(attachAndStart(w, dev));
    QTRY_COMPARE_WITH_TIMEOUT(latest(w).samples, std::int64_t(1000), kTimeoutMs);
    const Snapshot& s = latest(w);
    QCOMPARE(s.failed, std::int64_t(1));
    QCOMPARE(s.estimates, std::int64_t(999));
    QCOMPARE(s.status, EstimateStatus::Ok);
    QVERIFY(s.filtered_B.allFinite());
    // The filter never saw the NaN: constant input, so its output is the input.
    QVERIFY((s.filtered_B.toVec6() - w_B.toVec6()).norm() < 1e-12);
}

void TestEstimatorWorker::invalidConfigurationCountedFailed() {
    const Robot robot = test::paperTwoTubeRobot();
    FakeDevice dev;
    for (std::int64_t k = 0; k < 100; ++k) dev.script.push_back(FakeDevice::sample(k, Wrench{}));
    EstimatorWorker w(robot, noSkipSettings());
    Configuration bad = Configuration::home(2);
    bad.beta[0] = 0.01;  // beta > 0
    w.setConfiguration(bad);
    QVERIFY(attachAndStart(w, dev));
    QTRY_COMPARE_WITH_TIMEOUT(latest(w).samples, std::int64_t(100), kTimeoutMs);
    QCOMPARE(latest(w).failed, std::int64_t(100));
    QCOMPARE(latest(w).status, EstimateStatus::InvalidConfiguration);
    QCOMPARE(latest(w).estimate.count, 0);
}

void TestEstimatorWorker::settingsChangeApplied() {
    const Robot robot = test::paperTwoTubeRobot();
    const Configuration home = Configuration::home(2);
    FakeDevice dev;
    dev.endless = true;
    dev.endlessRaw_S = tipLoadWrench(robot, Vec3(0.03, 0.01, 0.0));
    EstimatorWorker w(robot, WorkerSettings{});
    QVERIFY(attachAndStart(w, dev));
    QTRY_COMPARE_WITH_TIMEOUT(latest(w).estimate.count, jointsFor(robot, home, 50), kTimeoutMs);

    WorkerSettings changed;
    changed.estimator.scheme = Scheme::Paper;
    changed.estimator.linksPerSegment = 40;  // fewer would turn past the paper scheme's bound
    changed.filterOn = false;
    QVERIFY(w.setSettings(changed));
    QTRY_COMPARE_WITH_TIMEOUT(latest(w).estimate.count, jointsFor(robot, home, 40), kTimeoutMs);
    QVERIFY(differenceFromCore(robot, latest(w), changed.estimator) <= 1e-12);
    // Unfiltered now: the estimator's input is the calibrated sample itself.
    QVERIFY((latest(w).filtered_B.toVec6() - dev.endlessRaw_S.toVec6()).norm() < 1e-15);

    // More links than at start: the snapshot buffers grow on the worker thread.
    changed.estimator.linksPerSegment = 120;
    changed.estimator.scheme = Scheme::Midpoint;
    QVERIFY(w.setSettings(changed));
    QTRY_COMPARE_WITH_TIMEOUT(latest(w).estimate.count, jointsFor(robot, home, 120), kTimeoutMs);
    QVERIFY(differenceFromCore(robot, latest(w), changed.estimator) <= 1e-12);
    QCOMPARE(w.settings().estimator.linksPerSegment, 120);
}

void TestEstimatorWorker::robotChangeApplied() {
    FakeDevice dev;
    dev.endless = true;
    EstimatorWorker w(test::paperTwoTubeRobot(), WorkerSettings{});
    QVERIFY(attachAndStart(w, dev));
    QTRY_COMPARE_WITH_TIMEOUT(latest(w).q.tubeCount, 2, kTimeoutMs);
    const Robot three = test::nitinolThreeTubeRobot();
    QVERIFY(w.setRobot(three));
    // Tube count changed: the worker's own configuration returns to home of the new robot.
    QTRY_COMPARE_WITH_TIMEOUT(latest(w).q.tubeCount, 3, kTimeoutMs);
    QTRY_COMPARE_WITH_TIMEOUT(latest(w).estimate.count,
                              jointsFor(three, Configuration::home(3), 50), kTimeoutMs);
    QVERIFY(differenceFromCore(three, latest(w), EstimatorOptions{}) <= 1e-12);
    QCOMPARE(w.robot().tubeCount(), 3);
}

void TestEstimatorWorker::tareRemovesBiasKeepsWeight() {
    const Robot robot = test::paperTwoTubeRobot(true);
    const Configuration home = Configuration::home(2);
    // The model's true base wrench of the robot's own weight (Cosserat forward, no tip load).
    RobotSimulator sim(robot, SimulationScript::constant(home));
    SimulatedTruth truth;
    QVERIFY(sim.truthAt(0.0, truth));
    const Wrench weight = truth.base_B;
    Wrench bias;
    bias.force = Vec3(0.3, -0.2, 0.5);
    bias.moment = Vec3(0.01, 0.02, -0.005);
    Wrench raw = idealSensorReading(robot.sensor, weight);
    raw.force += bias.force;
    raw.moment += bias.moment;

    FakeDevice dev;
    dev.endless = true;
    dev.endlessRaw_S = raw;
    WorkerSettings settings;
    settings.tareSamples = 200;
    EstimatorWorker w(robot, settings);
    QVERIFY(attachAndStart(w, dev));
    QTRY_VERIFY_WITH_TIMEOUT(latest(w).estimates > 0, kTimeoutMs);
    QVERIFY((latest(w).filtered_B.force - (weight.force + bias.force)).norm() < 1e-12);

    w.requestTare();
    const std::int64_t requested = latest(w).samples;
    QTRY_VERIFY_WITH_TIMEOUT(latest(w).samples > requested + 400, kTimeoutMs);
    const Snapshot& s = latest(w);
    // The weight's resultant force is the robot's mass times g, whatever the shape: exact in
    // both models. Its moment depends on the sag, and Algorithm 1's sag differs slightly from
    // the Cosserat model's.
    QVERIFY((s.filtered_B.force - weight.force).norm() < 1e-9);
    const double momentError = (s.filtered_B.moment - weight.moment).norm();
    qInfo("after tare: moment differs from the Cosserat weight moment by %.3g N*m (of %.3g)",
          momentError, weight.moment.norm());
    QVERIFY(momentError < 0.02 * weight.moment.norm());
    QVERIFY(s.filtered_B.force.norm() > 0.01);  // the weight was not tared away

    // The tare survives a restart.
    w.stop();
    QVERIFY(w.start());
    const std::int64_t restarted = 0;
    QTRY_VERIFY_WITH_TIMEOUT(latest(w).samples > restarted + 10, kTimeoutMs);
    QVERIFY((latest(w).filtered_B.force - weight.force).norm() < 1e-9);
    w.clearTare();
    QTRY_VERIFY_WITH_TIMEOUT(
        (latest(w).filtered_B.force - (weight.force + bias.force)).norm() < 1e-12, kTimeoutMs);
}

void TestEstimatorWorker::tareWithoutGravityRemovesEverything() {
    const Robot robot = test::paperTwoTubeRobot(false);
    FakeDevice dev;
    dev.endless = true;
    dev.endlessRaw_S.force = Vec3(0.1, 0.2, 0.3);
    dev.endlessRaw_S.moment = Vec3(-0.01, 0.0, 0.02);
    WorkerSettings settings;
    settings.estimator.gravity = false;
    settings.tareSamples = 50;
    EstimatorWorker w(robot, settings);
    w.requestTare();  // before start: taken at the first samples
    QVERIFY(attachAndStart(w, dev));
    QTRY_VERIFY_WITH_TIMEOUT(latest(w).samples > 100, kTimeoutMs);
    QVERIFY(latest(w).filtered_B.toVec6().norm() < 1e-12);
}

void TestEstimatorWorker::simulatorEndToEnd() {
    const Robot robot = test::paperTwoTubeRobot(true);
    devices::SimulatorDevice sim(robot, fastSimulator(40000, false));
    EstimatorWorker w(robot, noSkipSettings());
    QVERIFY(attachAndStart(w, sim));
    QTRY_COMPARE_WITH_TIMEOUT(latest(w).samples, std::int64_t(40000), kTimeoutMs);
    const Snapshot& s = latest(w);
    QCOMPARE(s.estimates, std::int64_t(40000));
    QCOMPARE(s.skipped, std::int64_t(0));
    QCOMPARE(s.outOfOrder, std::int64_t(0));
    QCOMPARE(s.failed, std::int64_t(0));
    QCOMPARE(s.t, 39999.0 / 1000.0);
    QCOMPARE(s.q.tubeCount, 2);  // from the simulator's configuration sample
    QVERIFY(s.truth.count > 100);
    // The simulator's truth at 100 Hz of simulated time: the last one is sample 39990's.
    QCOMPARE(s.truthSequence, std::int64_t(39990));
    QVERIFY(s.truthHostNs > 0);
    QVERIFY(s.markers.count > 0);
    // Algorithm 1 on the model's own base wrench against the model's shape: the two models
    // differ by the discretisation (50 links per segment, midpoint) and Algorithm 1's
    // lumped torsion.
    const double tipError = (s.estimate.tip_B().p - s.truth.tip_B().p).norm();
    qInfo("end to end, no load: Algorithm 1 tip %.3f mm from the Cosserat truth", tipError * 1e3);
    QVERIFY(tipError < 2e-3);
}

void TestEstimatorWorker::snapshotEstimateMatchesCore() {
    const Robot robot = test::paperTwoTubeRobot(true);
    devices::SimulatorDevice sim(robot, fastSimulator(5000, true));  // noise: the filter works
    EstimatorWorker w(robot, noSkipSettings());
    QVERIFY(attachAndStart(w, sim));
    QTRY_COMPARE_WITH_TIMEOUT(latest(w).estimates, std::int64_t(5000), kTimeoutMs);
    const Snapshot& s = latest(w);
    QVERIFY(s.estimate.count > 0);
    QVERIFY((s.filtered_B.toVec6() - robot.sensor.toBase(s.raw_S).toVec6()).norm() > 0);
    QVERIFY(differenceFromCore(robot, s, EstimatorOptions{}) <= 1e-12);
}

void TestEstimatorWorker::cosseratRunsOnTheNewestSample() {
    const Robot robot = test::paperTwoTubeRobot(true);
    devices::SimulatorSettings simSettings;
    simSettings.realisticNoise = false;
    simSettings.tipMassKg = 0.015;
    devices::SimulatorDevice sim(robot, simSettings);  // realtime, 1 kHz
    WorkerSettings settings;
    settings.model = EstimatorModel::Both;
    settings.cosseratIntervalMs = 5;
    EstimatorWorker w(robot, settings);
    QVERIFY(attachAndStart(w, sim));
    QTRY_VERIFY_WITH_TIMEOUT(
        latest(w).cosserat.count > 0 && latest(w).truth.count > 0 && latest(w).estimates > 500,
        kTimeoutMs);
    const Snapshot& s = latest(w);
    QCOMPARE(s.model, EstimatorModel::Both);
    QCOMPARE(s.cosseratStatus, CosseratStatus::Converged);
    // The inverse of the simulator's own (noise-free) forward model: it finds the truth again.
    const double cosseratError = (s.cosserat.tip_B().p - s.truth.tip_B().p).norm();
    const double algorithm1Error = (s.estimate.tip_B().p - s.truth.tip_B().p).norm();
    qInfo("15 g at the tip: Cosserat tip %.4f mm, Algorithm 1 tip %.3f mm from the truth",
          cosseratError * 1e3, algorithm1Error * 1e3);
    QVERIFY(cosseratError < 1e-4);
    QCOMPARE(s.failed, std::int64_t(0));
}

void TestEstimatorWorker::truthStreamFollowsWhileRunning() {
    // Issue 9: the truth is a stream taken from the device's lock-free slot as it is published
    // (no pull at a display rate under a mutex). Each truth the fake publishes (with every 20th
    // wrench sample) has every point's x equal to its sample's sequence: a snapshot whose truth
    // mixes two, or that shows the truth of a sample after its own, fails.
    const Robot robot = test::paperTwoTubeRobot(true);
    FakeDevice dev(Capability::Wrenches | Capability::Truth);
    dev.endless = true;
    dev.stampEndless = true;
    reserveBackbone(dev.truth, 200);
    dev.truth.count = 200;
    dev.truthEvery = 20;
    dev.truthStamp = [](Backbone& b, std::int64_t sequence) {
        for (int i = 0; i < b.count; ++i)
            b.p_B[static_cast<std::size_t>(i)].x() = static_cast<double>(sequence);
    };
    EstimatorWorker w(robot, WorkerSettings{});
    QVERIFY(attachAndStart(w, dev));
    QTRY_VERIFY_WITH_TIMEOUT(latest(w).truthSequence >= 0, kTimeoutMs);
    std::int64_t first = latest(w).truthSequence, last = first;
    int distinct = 1, bad = 0;
    // Poll while it runs: the truth keeps changing, always whole and never ahead of the sample.
    QTRY_VERIFY_WITH_TIMEOUT(
        [&] {
            const Snapshot& s = latest(w);
            if (s.truthSequence != last) ++distinct;
            last = s.truthSequence;
            if (s.truthSequence % 20 != 0 || s.truthSequence > s.sequence || s.truth.count != 200 ||
                s.truthHostNs <= 0 || s.truthHostNs > s.receivedNs)
                ++bad;
            for (int i = 0; i < s.truth.count; ++i)
                if (s.truth.p_B[static_cast<std::size_t>(i)].x() !=
                    static_cast<double>(s.truthSequence))
                    ++bad;
            return distinct >= 5 && last > first;
        }(),
        kTimeoutMs);
    w.stop();
    QCOMPARE(bad, 0);
}

void TestEstimatorWorker::throughput() {
    // Not an assertion on speed: a number for the report (samples/s with Algorithm 1 at 50
    // links per segment, filter on, a snapshot published per sample).
    const Robot robot = test::paperTwoTubeRobot(true);
    constexpr std::int64_t kSamples = 100000;
    FakeDevice dev(Capability::Wrenches, static_cast<std::size_t>(kSamples));
    const Wrench w_B = tipLoadWrench(robot, Vec3(0.02, 0.03, 0.0));
    for (std::int64_t k = 0; k < kSamples; ++k)
        QVERIFY(dev.wrenches().tryPush(FakeDevice::sample(k, w_B)));
    EstimatorWorker w(robot, noSkipSettings());
    QVERIFY(w.attach(&dev));
    QElapsedTimer timer;
    timer.start();
    QVERIFY(w.start());
    while (latest(w).samples < kSamples && timer.elapsed() < kTimeoutMs)
        std::this_thread::sleep_for(std::chrono::microseconds(200));
    const double seconds = static_cast<double>(timer.nsecsElapsed()) * 1e-9;
    QCOMPARE(latest(w).estimates, kSamples);
    qInfo(
        "worker throughput: %.0f samples/s (Algorithm 1, two tubes, 50 links per segment, "
        "5th-order filter, one snapshot per sample; %.2f us per sample)",
        static_cast<double>(kSamples) / seconds, seconds / static_cast<double>(kSamples) * 1e6);
}

void TestEstimatorWorker::spikesAndSaturationAreGatedAndCounted() {
    // A fake sensor of 10 N / 1 N·m range: one reading at 12 N and one at 1e308 (saturated),
    // one 3 N spike (an outlier: past the 1 N floor of the recent stream), the rest constant. Both are counted
    // by status, published with no shape, and the filter never sees them: its output stays the
    // constant input.
    class RangedFake : public FakeDevice {
    public:
        FullScale fullScale() const override { return {10.0, 1.0}; }
    };
    const Robot robot = test::paperTwoTubeRobot();
    RangedFake dev;
    const Wrench w_B = tipLoadWrench(robot, Vec3(0.02, 0.0, 0.0));
    for (std::int64_t k = 0; k < 1000; ++k) {
        Wrench raw = w_B;
        if (k == 300) raw.force.z() = 12.0;
        if (k == 600) raw.force.x() = 1e308;
        if (k == 800) raw.moment.y() += 3.0 * 0.3;  // 0.9 N·m: past 0.1 N·m, inside 1 N·m
        dev.script.push_back(FakeDevice::sample(k, raw));
    }
    EstimatorWorker w(robot, noSkipSettings());
    QVERIFY(attachAndStart(w, dev));
    QTRY_COMPARE_WITH_TIMEOUT(latest(w).samples, std::int64_t(1000), kTimeoutMs);
    const Snapshot& s = latest(w);
    QCOMPARE(s.statusCounts[EstimateStatus::Saturated], std::int64_t(2));
    QCOMPARE(s.statusCounts[EstimateStatus::Outlier], std::int64_t(1));
    QCOMPARE(s.statusCounts[EstimateStatus::Ok], std::int64_t(997));
    QCOMPARE(s.failed, std::int64_t(3));
    QCOMPARE(s.failed, s.statusCounts.notOk());
    QCOMPARE(s.estimates, std::int64_t(997));
    QCOMPARE(s.status, EstimateStatus::Ok);
    QVERIFY((s.filtered_B.toVec6() - w_B.toVec6()).norm() < 1e-12);
}

void TestEstimatorWorker::estimateOutsideTheEnvelopeIsNotPublished() {
    // 1000 N at the base (the case): beyond the tubes' strain, never a shape.
    const Robot robot = test::paperTwoTubeRobot();
    FakeDevice dev;
    Wrench huge;
    huge.force = Vec3(1000, 0, 0);
    for (std::int64_t k = 0; k < 50; ++k) dev.script.push_back(FakeDevice::sample(k, huge));
    EstimatorWorker w(robot, noSkipSettings());
    QVERIFY(attachAndStart(w, dev));
    QTRY_COMPARE_WITH_TIMEOUT(latest(w).samples, std::int64_t(50), kTimeoutMs);
    const Snapshot& s = latest(w);
    QCOMPARE(s.status, EstimateStatus::BeyondStrain);
    QCOMPARE(s.estimate.count, 0);
    QCOMPARE(s.statusCounts[EstimateStatus::BeyondStrain], std::int64_t(50));
    QCOMPARE(s.estimates, std::int64_t(0));
}

void TestEstimatorWorker::setConfigurationRefusesBadValues() {
    const Robot robot = test::paperTwoTubeRobot();
    EstimatorWorker w(robot, noSkipSettings());
    QSignalSpy errors(&w, &EstimatorWorker::errorOccurred);
    Configuration nan = Configuration::home(2);
    nan.beta[1] = std::numeric_limits<double>::quiet_NaN();
    QVERIFY(!w.setConfiguration(nan));
    QCOMPARE(errors.size(), 1);
    QVERIFY2(errors.takeFirst().at(0).toString().contains("tube 2"), "names the tube");
    QVERIFY(!w.setConfiguration(Configuration::home(3)));
    QVERIFY(errors.takeFirst().at(0).toString().contains("3 tubes, the robot 2"));
    // A good one is taken, and estimates use it (not the refused ones).
    Configuration q = Configuration::home(2);
    q.alpha[1] = 1.0;
    QVERIFY(w.setConfiguration(q));
    QCOMPARE(errors.size(), 0);
    FakeDevice dev;
    for (std::int64_t k = 0; k < 20; ++k) dev.script.push_back(FakeDevice::sample(k, Wrench{}));
    QVERIFY(attachAndStart(w, dev));
    QTRY_COMPARE_WITH_TIMEOUT(latest(w).samples, std::int64_t(20), kTimeoutMs);
    QCOMPARE(latest(w).q.alpha[1], 1.0);
    QVERIFY(std::isfinite(latest(w).q.beta[1]));
}

void TestEstimatorWorker::tareAppliedCarriesTheSampleTime() {
    // Issue 11: a recording gives a tare event the time of the sample it was applied at (a
    // replay applies it from the next sample on), not the time the GUI heard of it. Requested
    // before start(), the tare averages the first 100 samples and is applied at the 100th:
    // tareApplied carries that sample's host stamp.
    const Robot robot = test::paperTwoTubeRobot();
    FakeDevice dev(Capability::Wrenches, 4096);
    const Wrench w_B = tipLoadWrench(robot, Vec3(0.0, 0.05, 0.0));
    constexpr std::int64_t kBaseNs = 1'000'000'000;
    for (std::int64_t k = 0; k < 300; ++k) {
        WrenchSample s = FakeDevice::sample(k, w_B);
        s.hostNs = kBaseNs + k * 1'000'000;
        QVERIFY(dev.wrenches().tryPush(s));
    }
    WorkerSettings settings = noSkipSettings();
    settings.tareSamples = 100;
    EstimatorWorker w(robot, settings);
    QSignalSpy applied(&w, &EstimatorWorker::tareApplied);
    w.requestTare();
    QVERIFY(w.attach(&dev));
    QVERIFY(w.start());
    QTRY_COMPARE_WITH_TIMEOUT(applied.count(), 1, kTimeoutMs);
    QCOMPARE(applied.at(0).at(1).value<qint64>(), kBaseNs + 99 * 1'000'000);
    w.stop();
}

void TestEstimatorWorker::configurationAfterASeekBack_data() {
    QTest::addColumn<int>("maxBacklog");
    QTest::newRow("in step") << std::numeric_limits<int>::max();
    QTest::newRow("skipping (maxBacklog 4)") << 4;
}

void TestEstimatorWorker::configurationAfterASeekBack() {
    // Issue 11: a replay seeks back from 1.5 s to 0.5 s. Before the seek the worker holds the
    // configuration recorded at 2.0 s (the first one later than its sample) waiting for its
    // time; after it the replay pushes the configuration in force at 0.5 s (recorded at 0 s)
    // and the samples from 0.5 s. The one held from later must not stick (it did: it blocked
    // the queue until t reached 2.0 s again, so 0.5-0.6 s was estimated at 1.0 s's).
    QFETCH(int, maxBacklog);
    const Robot robot = test::paperTwoTubeRobot(false);
    FakeDevice dev(Capability::Wrenches | Capability::Configurations, 4096);
    const Wrench w_B = tipLoadWrench(robot, Vec3(0.0, 0.02, 0.0));
    auto config = [](double t, double alpha1) {
        ConfigurationSample c;
        c.t = t;
        c.q = Configuration::home(2);
        c.q.alpha[1] = alpha1;
        return c;
    };
    QVERIFY(dev.configurations().tryPush(config(0.0, 0.1)));
    QVERIFY(dev.configurations().tryPush(config(1.0, 0.2)));
    QVERIFY(dev.configurations().tryPush(config(2.0, 0.3)));
    for (std::int64_t k = 0; k <= 1500; ++k)
        QVERIFY(dev.wrenches().tryPush(FakeDevice::sample(k, w_B)));
    WorkerSettings settings;
    settings.maxBacklog = maxBacklog;
    settings.estimator.gravity = false;
    EstimatorWorker w(robot, settings);
    QVERIFY(w.attach(&dev));
    QVERIFY(w.start());  // the device thread is not started: this thread is the producer
    QTRY_COMPARE_WITH_TIMEOUT(latest(w).samples, std::int64_t(1501), kTimeoutMs);
    QCOMPARE(latest(w).q.alpha[1], 0.2);  // 1.5 s: the row of 1.0 s; 2.0 s's is held
    // The seek: the configuration in force at 0.5 s first, then the samples from 0.5 s.
    QVERIFY(dev.configurations().tryPush(config(0.0, 0.1)));
    for (std::int64_t k = 500; k <= 600; ++k)
        QVERIFY(dev.wrenches().tryPush(FakeDevice::sample(k, w_B)));
    QTRY_COMPARE_WITH_TIMEOUT(latest(w).samples, std::int64_t(1501 + 101), kTimeoutMs);
    const Snapshot& s = latest(w);
    QCOMPARE(s.t, 0.6);
    QCOMPARE(s.q.alpha[1], 0.1);
    QCOMPARE(s.outOfOrder, std::int64_t(0));
    // And the stream goes on in step: 2.0 s's row (pushed again by the replay as it plays on)
    // applies from 2.0 s, not before.
    QVERIFY(dev.configurations().tryPush(config(1.0, 0.2)));
    QVERIFY(dev.configurations().tryPush(config(2.0, 0.3)));
    for (std::int64_t k = 601; k <= 1999; ++k)
        QVERIFY(dev.wrenches().tryPush(FakeDevice::sample(k, w_B)));
    QTRY_COMPARE_WITH_TIMEOUT(latest(w).samples, std::int64_t(1501 + 101 + 1399), kTimeoutMs);
    QCOMPARE(latest(w).q.alpha[1], 0.2);
    QVERIFY(dev.wrenches().tryPush(FakeDevice::sample(2000, w_B)));
    QTRY_COMPARE_WITH_TIMEOUT(latest(w).q.alpha[1], 0.3, kTimeoutMs);
    w.stop();
}

QTEST_GUILESS_MAIN(TestEstimatorWorker)
#include "tst_estimator_worker.moc"
