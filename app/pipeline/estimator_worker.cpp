#include "ctr/snapshot.h"
#include "estimator_worker.h"

#include "ctr/sample_gate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <optional>
#include <stdexcept>
#include <system_error>

#include "ctr/butterworth.h"
#include "ctr/configuration.h"
#include "ctr/sample_pipeline.h"
#include "ctr/segments.h"
#include "ctr/tare_rule.h"

namespace ctr::pipeline {

namespace {

constexpr double kLineSpacing = 1e-3;  // m: truth and Cosserat centrelines, every 1 mm
// Idle back-off: idleSleepUs for the first 200 empty polls (~20 ms at 100 us: a live source
// never lets it get further), then 1 ms while the source is silent.
constexpr int kIdleFastRounds = 200;
constexpr auto kIdleSlow = std::chrono::milliseconds(1);
// Rather run the Cosserat inverse on a sample that is not the newest than never, if the worker
// stays behind: after this many intervals it runs anyway.
constexpr std::int64_t kCosseratOverdue = 4;
// The wrench stream restarts (Loop::checkContinuity) when its t goes backwards (a replay's
// seek back, step back or loop wrap) or forwards by more than this: a replay's seek or jump,
// or a live source silent this long. 0.1 s is 200 periods at 2 kHz and 10 at the slowest
// replayed stretch of interest (100 Hz); the paper's 30 Hz filter forgets its state within
// ~0.05 s, so after a longer gap the old state says nothing about the new level anyway.
constexpr double kRestartGapS = 0.1;

std::int64_t nowNs() noexcept {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

/// Points of the longest centreline resampled every kLineSpacing: the tip arc length is at most
/// the longest tube (beta <= 0); +3 for the tip sample and rounding.
int lineCapacity(const Robot& robot) {
    double longest = 0;
    for (const Tube& t : robot.tubes) longest = std::max(longest, t.length());
    return static_cast<int>(std::ceil(longest / kLineSpacing)) + 3;
}

}  // namespace

SamplePipelineOptions pipelineOptions(const WorkerSettings& s, const FullScale& fullScale,
                                      double sampleRateHz) {
    SamplePipelineOptions o;
    o.estimator = s.estimator;
    o.model = s.model;
    o.cosserat = s.cosserat;
    o.calibrate = true;  // devices give raw sensor readings
    o.filter.on = s.filterOn;
    o.filter.order = s.filterOrder;
    o.filter.cutoffHz = s.filterCutoffHz;
    o.filter.sampleRateHz = sampleRateHz;
    o.gate = s.outlierGate;
    o.fullScale = fullScale;
    return o;
}

QString resolveSampleRate(const WorkerSettings& s, double sourceRateHz, double& rateHz) {
    rateHz = 0;
    if (!(std::isfinite(s.sampleRateHz) && s.sampleRateHz >= 0))
        return QStringLiteral("WorkerSettings.sampleRateHz: must be >= 0 Hz (0: the wrench "
                              "source's own rate), got %1")
            .arg(s.sampleRateHz);
    if (s.sampleRateHz > 0 && sourceRateHz > 0 &&
        std::abs(s.sampleRateHz - sourceRateHz) > 1e-9 * sourceRateHz)
        return QStringLiteral("WorkerSettings.sampleRateHz: the filter would be designed for "
                              "%1 Hz but the wrench source runs at %2 Hz (its cutoff would be "
                              "wrong by the same factor); set 0 to follow the source")
            .arg(s.sampleRateHz)
            .arg(sourceRateHz);
    rateHz = s.sampleRateHz > 0 ? s.sampleRateHz : sourceRateHz;
    return {};
}

namespace {

QString field(const char* name, const QString& reason) {
    return QStringLiteral("WorkerSettings.%1: %2").arg(QString::fromLatin1(name), reason);
}

}  // namespace

// Everything that depends on the robot and the settings, built together (start(), or on the
// worker thread when either changes) and replaced as a whole.
struct EstimatorWorker::Engine {
    Engine(const Robot& r, const WorkerSettings& s, const FullScale& fullScale, double rateHz)
        : settings(s), pipeline(r, pipelineOptions(s, fullScale, rateHz)) {
        const int line = lineCapacity(r);
        reserveBackbone(cosseratLine, line);
        joints = std::max(pipeline.workspace().jointCapacity(), line);
    }

    const Robot& robot() const { return pipeline.robot(); }

    WorkerSettings settings;
    SamplePipeline pipeline;  // calibration, tare, gate, filter, estimators (sample_pipeline.h)
    Backbone cosseratLine;    // the last Cosserat estimate, resampled
    int joints = 0;           // snapshot backbone capacity
};

// The worker thread's state. Touched by start() before the thread exists and by the thread.
struct EstimatorWorker::Loop {
    std::unique_ptr<Engine> engine;

    devices::Device* wrenchSource = nullptr;
    bool ownConfigurations = true;  // the wrench source's configuration stream is used
    FullScale fullScale;       // the wrench source's, taken at start()
    double sourceRateHz = 0;   // the wrench source's nominal rate, taken at start()
    std::array<devices::Device*, kMaxDevices> configSources{};  // other than wrenchSource
    int configSourceCount = 0;
    std::array<devices::Device*, kMaxDevices> markerSources{};
    int markerSourceCount = 0;
    TruthSlot* truthSlot = nullptr;  // the first truth device's (Device::truthSlot())

    Configuration guiQ;     // setConfiguration()
    Configuration sourceQ;  // from a device
    bool haveSourceQ = false;
    // Configurations from other devices (a drive), waiting for the first wrench sample acquired
    // at or after them (host clock): a wrench sample uses the drive's latest configuration at
    // or before its own time, not whatever arrived last. A ring; when it is full, the oldest is
    // applied at once (it is older than anything still to come).
    static constexpr int kDrivePending = 64;
    std::array<ConfigurationSample, kDrivePending> drivePending{};
    int driveHead = 0, driveCount = 0;
    ConfigurationSample pendingConfig;  // from the wrench source, waiting for its time
    bool havePendingConfig = false;

    std::int64_t samples = 0, estimates = 0, skipped = 0, outOfOrder = 0, failed = 0;
    std::int64_t refusedSide = 0;  // garbage side-stream samples (Snapshot::refusedSideSamples)
    StatusCounts statusCounts;
    std::int64_t plotDropped = 0;
    std::int64_t lastSequence = 0;
    bool haveSequence = false;
    double lastT = 0;  // the previous wrench sample's t (checkContinuity)
    bool haveT = false;
    // A replayed session's tares (setRecordedTares), in time order, and the index of the first
    // not yet in force (kTareUnknown: find the one in force at the next sample's t).
    static constexpr std::size_t kTareUnknown = std::numeric_limits<std::size_t>::max();
    std::vector<session::RecordedTare> tares;
    std::size_t tareNext = kTareUnknown;

    // The truth shown: copied from the slot's front() once the wrench stream has reached the
    // sample it belongs to (a truth taken ahead of it waits in front(), and the slot is not
    // looked at again until then).
    Backbone truth;
    std::int64_t truthSequence = -1, truthHostNs = 0;
    std::int64_t truthVersion = 0;
    bool truthWaiting = false;
    CosseratStatus cosseratStatus = CosseratStatus::NotConverged;
    std::int64_t cosseratVersion = 0;
    std::int64_t lastCosseratNs = std::numeric_limits<std::int64_t>::min() / 2;
    MarkerFrame markers;
    std::int64_t markersVersion = 0;
    // The newest marker frame not yet shown: it joins the snapshot of the first wrench sample
    // acquired at or after it (host clock), so that markers are compared with the estimate
    // nearest in time (within one wrench sample period), not with whatever is newest.
    MarkerFrame pendingMarkers;
    bool havePendingMarkers = false;
    // Delays (receive time - acquisition time, host clock) of the newest sample of the wrench
    // stream and of each side stream, for the lag check once a second.
    std::int64_t wrenchDelayNs = 0;
    std::array<std::int64_t, kMaxDevices> configDelayNs{}, markerDelayNs{};
    std::array<bool, kMaxDevices> configLagging{}, markerLagging{};

    // The truth, the Cosserat line and the markers change far less often than once a sample, so
    // each of the three snapshot slots copies them only when its copy is out of date.
    std::array<const Snapshot*, 3> slotPtrs{};
    std::array<std::array<std::int64_t, 3>, 3> slotVersions{};

    std::int64_t rateNs = 0, rateSamples = 0, rateEstimates = 0;
    double sampleRateHz = 0, estimateRateHz = 0;
    int idleRounds = 0;

    // Recording (record_tap.h): the tap in use, the request generation it answers (none yet:
    // the first round adopts whatever setRecordTap() left), and each stream's attach slot.
    RecordTap* tap = nullptr;
    std::uint64_t tapGen = std::numeric_limits<std::uint64_t>::max();
    int wrenchSlot = 0;
    std::array<int, kMaxDevices> configSlots{}, markerSlots{};

    void adoptTap(EstimatorWorker& w) noexcept;
    void applyPending(EstimatorWorker& w);
    void rebuild(EstimatorWorker& w, const Robot& robot, const WorkerSettings& settings,
                 bool robotChanged);
    void pollSideStreams() noexcept;
    bool usableConfiguration(const Configuration& q) const noexcept;
    bool step(EstimatorWorker& w);
    void idle() const noexcept;
    void checkOrder(std::int64_t sequence) noexcept;
    enum class Jump { None, Forward, Back };
    Jump checkContinuity(const WrenchSample& s) noexcept;
    void applyRecordedTares(double t, bool jumped) noexcept;
    void updateConfiguration(double t, std::int64_t hostNs, bool jumpedBack) noexcept;
    void checkLag(EstimatorWorker& w);
    const Configuration& take(const WrenchSample& s, std::int64_t received,
                              std::int64_t& acquired) noexcept;
    void tareEvent(EstimatorWorker& w, TareEvent event, std::int64_t acquired);
    // The tare last published to tareInForce() and the previous sample's host time.
    Wrench publishedTare;
    std::int64_t previousAcquired = 0;
    void skip(EstimatorWorker& w, const WrenchSample& s, std::int64_t received);
    void process(EstimatorWorker& w, const WrenchSample& s, bool newest);
    void runCosserat(const Configuration& q, const Wrench& w_B, std::int64_t now,
                     bool newest) noexcept;
    void refreshTruth(std::int64_t acquired) noexcept;
    int prepareSlot(Snapshot& o);
};

void EstimatorWorker::Loop::applyPending(EstimatorWorker& w) {
    if (w.m_tareCleared.load(std::memory_order_relaxed) && w.m_tareCleared.exchange(false))
        engine->pipeline.clearTare();
    if (w.m_tareRequested.load(std::memory_order_relaxed) && w.m_tareRequested.exchange(false))
        engine->pipeline.requestTare(engine->settings.tareSamples);
    if (w.m_guiConfiguration.update()) guiQ = w.m_guiConfiguration.front();
    if (!w.m_pending.load(std::memory_order_acquire)) return;
    // Never wait for the thread that holds the lock (the GUI copying new settings in): try
    // again after the next sample.
    std::unique_lock<std::mutex> lock(w.m_pendingMutex, std::try_to_lock);
    if (!lock.owns_lock()) return;
    if (w.m_taresChanged) {
        // A swap, no allocation: the old list goes back, to be freed on the GUI thread.
        tares.swap(w.m_taresHandOver);
        w.m_taresChanged = false;
        tareNext = kTareUnknown;  // the one in force at the next sample
    }
    const bool engineChanged = w.m_engineChanged;
    const bool robotChanged = w.m_robotChanged;
    w.m_engineChanged = w.m_robotChanged = false;
    w.m_pending.store(false, std::memory_order_relaxed);
    if (!engineChanged) return;
    // Copies (they allocate): this is the one moment the worker thread may.
    const Robot robot = robotChanged ? w.m_robot : engine->robot();
    const WorkerSettings settings = w.m_settings;
    lock.unlock();
    rebuild(w, robot, settings, robotChanged);
    tareNext = kTareUnknown;  // the new engine (a new robot clears the tare): the one in force
}

void EstimatorWorker::Loop::rebuild(EstimatorWorker& w, const Robot& robot,
                                    const WorkerSettings& settings, bool robotChanged) {
    try {
        double rateHz = 0;
        resolveSampleRate(settings, sourceRateHz, rateHz);  // setSettings() checked it
        auto next = std::make_unique<Engine>(robot, settings, fullScale, rateHz);
        const bool tubesChanged = robot.tubeCount() != engine->robot().tubeCount();
        const bool taring = engine->pipeline.tareInProgress();
        if (robotChanged) {
            // Another robot weighs something else: the tare is cleared.
            if (truth.s.size() < static_cast<std::size_t>(lineCapacity(robot)))
                reserveBackbone(truth, lineCapacity(robot));
            if (tubesChanged) guiQ = Configuration::home(robot.tubeCount());
        } else {
            next->pipeline.setTare(engine->pipeline.tare());
        }
        // A tare in progress starts over with the new calibration.
        if (taring) next->pipeline.requestTare(next->settings.tareSamples);
        engine = std::move(next);
        cosseratStatus = CosseratStatus::NotConverged;
        lastCosseratNs = std::numeric_limits<std::int64_t>::min() / 2;
        ++cosseratVersion;
    } catch (const std::exception& e) {
        emit w.errorOccurred(QStringLiteral("estimator: new settings not applied: %1")
                                 .arg(QString::fromUtf8(e.what())));
    }
}

bool EstimatorWorker::Loop::usableConfiguration(const Configuration& q) const noexcept {
    if (q.tubeCount != engine->robot().tubeCount()) return false;
    for (int i = 0; i < q.tubeCount; ++i) {
        const auto k = static_cast<std::size_t>(i);
        if (!std::isfinite(q.alpha[k]) || !std::isfinite(q.beta[k])) return false;
    }
    return true;
}

void EstimatorWorker::Loop::pollSideStreams() noexcept {
    for (int i = 0; i < markerSourceCount; ++i)
        while (markerSources[i]->markers().tryPop(pendingMarkers)) {
            const std::int64_t now = nowNs();
            if (tap)
                tap->pushMarkers(markerSlots[static_cast<std::size_t>(i)], pendingMarkers, now);
            // Garbage positions become dropped markers (NaN), counted; a count out of range
            // empties the frame.
            if (pendingMarkers.count < 0 || pendingMarkers.count > kMaxMarkers) {
                pendingMarkers.count = 0;
                ++refusedSide;
            }
            for (int k = 0; k < pendingMarkers.count; ++k) {
                Vec3& p = pendingMarkers.p_W[static_cast<std::size_t>(k)];
                if (std::isnan(p.x()) || std::isnan(p.y()) || std::isnan(p.z())) continue;
                if (!p.allFinite() || p.norm() > kMaxMarkerDistance) {
                    p = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
                    ++refusedSide;
                }
            }
            if (pendingMarkers.hostNs == 0) pendingMarkers.hostNs = now;  // unstamped: arrival
            markerDelayNs[static_cast<std::size_t>(i)] = now - pendingMarkers.hostNs;
            havePendingMarkers = true;
        }
    ConfigurationSample c;
    for (int i = 0; i < configSourceCount; ++i) {
        while (configSources[i]->configurations().tryPop(c)) {
            const bool usable = usableConfiguration(c.q);
            const std::int64_t now = nowNs();
            if (tap)
                tap->pushConfiguration(configSlots[static_cast<std::size_t>(i)], true, !usable, c,
                                       now);
            if (!usable) {
                ++refusedSide;  // the last good configuration stays in force
                continue;
            }
            if (c.hostNs == 0) c.hostNs = now;  // pushed unstamped: its arrival
            configDelayNs[static_cast<std::size_t>(i)] = now - c.hostNs;
            if (driveCount == kDrivePending) {
                sourceQ = drivePending[static_cast<std::size_t>(driveHead)].q;
                haveSourceQ = true;
                driveHead = (driveHead + 1) % kDrivePending;
                --driveCount;
            }
            drivePending[static_cast<std::size_t>((driveHead + driveCount) % kDrivePending)] = c;
            ++driveCount;
        }
    }
}

void EstimatorWorker::Loop::checkLag(EstimatorWorker& w) {
    // Once a second: a side stream whose samples arrive more than kLagLimitNs later than the
    // wrench stream's (relative to their acquisition) is said once, and again when it recovers.
    // Not per sample: a signal, which allocates, is fine here.
    constexpr std::int64_t kLagLimitNs = 50'000'000;
    const auto check = [&](devices::Device* d, std::int64_t delay, bool& lagging) {
        const bool now = delay - wrenchDelayNs > kLagLimitNs;
        if (now == lagging) return;
        lagging = now;
        emit w.errorOccurred(
            now ? QStringLiteral("%1 lags the wrench stream by %2 ms")
                      .arg(d->kind())
                      .arg(static_cast<double>(delay - wrenchDelayNs) * 1e-6, 0, 'f', 0)
                : QStringLiteral("%1 keeps up with the wrench stream again").arg(d->kind()));
    };
    for (int i = 0; i < configSourceCount; ++i)
        check(configSources[i], configDelayNs[static_cast<std::size_t>(i)],
              configLagging[static_cast<std::size_t>(i)]);
    for (int i = 0; i < markerSourceCount; ++i)
        check(markerSources[i], markerDelayNs[static_cast<std::size_t>(i)],
              markerLagging[static_cast<std::size_t>(i)]);
}

void EstimatorWorker::Loop::idle() const noexcept {
    if (idleRounds <= kIdleFastRounds)
        std::this_thread::sleep_for(std::chrono::microseconds(engine->settings.idleSleepUs));
    else
        std::this_thread::sleep_for(kIdleSlow);
}

bool EstimatorWorker::Loop::step(EstimatorWorker& w) {
    SpscQueue<WrenchSample>& queue = wrenchSource->wrenches();
    const std::size_t waiting = queue.size();
    if (waiting == 0) {
        if (idleRounds <= kIdleFastRounds) ++idleRounds;
        return false;
    }
    idleRounds = 0;
    WrenchSample s;
    if (waiting > static_cast<std::size_t>(engine->settings.maxBacklog)) {
        // Behind: take all but the newest without estimating them. Each is still conditioned
        // (calibration, tare, gate, filter: ~0.1 us against ~14 us for the estimate) and
        // plotted, so that the plots and the filter see every sample (issue 11: "skip
        // estimates, never samples of the plots").
        const std::int64_t taken = nowNs();
        for (std::size_t i = 0; i + 1 < waiting && queue.tryPop(s); ++i) skip(w, s, taken);
    }
    if (!queue.tryPop(s)) return false;
    process(w, s, queue.size() == 0);
    return true;
}

const Configuration& EstimatorWorker::Loop::take(const WrenchSample& s, std::int64_t received,
                                                 std::int64_t& acquired) noexcept {
    ++samples;
    const Jump jump = checkContinuity(s);
    applyRecordedTares(s.t, jump != Jump::None);
    // A sample the device did not stamp counts as acquired when the worker took it.
    acquired = s.hostNs != 0 ? s.hostNs : received;
    wrenchDelayNs = received - acquired;
    updateConfiguration(s.t, acquired, jump == Jump::Back);
    return haveSourceQ ? sourceQ : guiQ;
}

void EstimatorWorker::Loop::applyRecordedTares(double t, bool jumped) noexcept {
    if (tares.empty()) return;
    SamplePipeline& p = engine->pipeline;
    if (jumped || tareNext == kTareUnknown) {
        // After a seek (or the first sample, or new tares): the tare in force at t, the last
        // recorded before t (none before the first). setTare restarts the filter, as the jump
        // did already.
        const auto it = std::lower_bound(
            tares.begin(), tares.end(), t,
            [](const session::RecordedTare& a, double v) { return session::tareInForce(a, v); });
        tareNext = static_cast<std::size_t>(it - tares.begin());
        p.setTare(tareNext > 0 ? tares[tareNext - 1].tare_B : Wrench{});
        return;
    }
    // A tare recorded at sample t_k was applied live after that sample was conditioned
    // (SamplePipeline::condition: "this sample was filtered with the old tare"): in force
    // for the samples after t_k, so t_k < t.
    while (tareNext < tares.size() && session::tareInForce(tares[tareNext], t))
        p.setTare(tares[tareNext++].tare_B);
}

void EstimatorWorker::Loop::tareEvent(EstimatorWorker& w, TareEvent event, std::int64_t acquired) {
    // Once per tare; `acquired` is the host time of the sample it was applied at, the time a
    // recording gives the tare (the recorder's events are stamped on the host clock).
    if (event == TareEvent::Applied) emit w.tareApplied(engine->pipeline.tare(), acquired);
    // tareInForce(): whatever changed the tare (a tare, a clear, a new robot, a recorded tare
    // of a replay), published with the sample after which it is in force (tare_rule.h): this
    // one for a tare computed on it, the one before for a tare set before this sample.
    const Wrench& now = engine->pipeline.tare();
    if (now.force != publishedTare.force || now.moment != publishedTare.moment) {
        publishedTare = now;
        w.publishTare(now, event == TareEvent::Applied ? acquired : previousAcquired);
    }
    previousAcquired = acquired;
    if (event == TareEvent::Refused) {
        // Rare (the configuration is invalid) and not per sample, so a signal is fine.
        emit w.errorOccurred(
            QStringLiteral("estimator: tare not applied: the robot's weight "
                           "cannot be estimated at this configuration"));
    }
}

void EstimatorWorker::Loop::skip(EstimatorWorker& w, const WrenchSample& s,
                                 std::int64_t received) {
    if (tap) tap->pushWrench(s, received, true);  // recorded all the same
    std::int64_t acquired = 0;
    const Configuration& q = take(s, received, acquired);
    ++skipped;
    // Steps 1-3 only: a tare in progress counts it, the filter advances through it, and the
    // plots get it; no estimate, so statusCounts leaves it out (skipped, not failed).
    const ConditionedSample& c = engine->pipeline.condition(s.raw_S, q, s.flags);
    // Conditioned like any other, so a sweep's averaging window takes it too.
    w.m_windows.add(acquired, c.status, c.input_B);
    tareEvent(w, c.tare, acquired);
    if (c.status == EstimateStatus::Ok &&
        !w.m_plotSamples.tryPush({s.t, c.input_B, c.filtered_B}))
        ++plotDropped;
}

EstimatorWorker::Loop::Jump EstimatorWorker::Loop::checkContinuity(const WrenchSample& s) noexcept {
    // In band with the samples, before this one is conditioned: no sample of the new position
    // meets the old filter state (the GUI's queued seeked() signal would come a few samples
    // late). A NaN t compares false: no restart, and the next finite t is compared with it.
    const bool back = haveT && s.t < lastT;
    const bool jumped = back || (haveT && s.t - lastT > kRestartGapS);
    lastT = s.t;
    haveT = true;
    if (jumped) {
        engine->pipeline.reset();  // the gate's history and the filter; the tare stays
        haveSequence = false;      // a jump is not disorder: the order check starts again here
    }
    checkOrder(s.sequence);
    return back ? Jump::Back : jumped ? Jump::Forward : Jump::None;
}

void EstimatorWorker::Loop::checkOrder(std::int64_t sequence) noexcept {
    if (haveSequence && sequence != lastSequence + 1) ++outOfOrder;
    lastSequence = sequence;
    haveSequence = true;
}

void EstimatorWorker::Loop::updateConfiguration(double t, std::int64_t hostNs,
                                               bool jumpedBack) noexcept {
    // A drive's configurations, by the host clock they share with the wrench source.
    while (driveCount > 0 && drivePending[static_cast<std::size_t>(driveHead)].hostNs <= hostNs) {
        sourceQ = drivePending[static_cast<std::size_t>(driveHead)].q;
        haveSourceQ = true;
        driveHead = (driveHead + 1) % kDrivePending;
        --driveCount;
    }
    // The wrench source's own configuration samples share its clock: apply each to the wrench
    // samples from its time on.
    SpscQueue<ConfigurationSample>& queue = wrenchSource->configurations();
    if (!ownConfigurations) {
        // Not its role (a rig's drive says where the tubes are): drained, so that the device
        // does not count drops.
        while (queue.tryPop(pendingConfig)) {
            if (tap)
                tap->pushConfiguration(wrenchSlot, false, !usableConfiguration(pendingConfig.q),
                                       pendingConfig, nowNs());
        }
        return;
    }
    for (;;) {
        if (!havePendingConfig) {
            if (!queue.tryPop(pendingConfig)) return;
            havePendingConfig = true;
            if (tap)
                tap->pushConfiguration(wrenchSlot, true, !usableConfiguration(pendingConfig.q),
                                       pendingConfig, nowNs());
        }
        if (pendingConfig.t > t) {
            if (!jumpedBack) return;  // its time has not come yet
            // The stream jumped back (a replay's seek): a configuration from later than this
            // sample belongs to the stretch the source left, and waiting for its time would
            // hold back the one in force here, which a replay pushes right after it. Dropped,
            // until the first at or before the sample: from there on the stream is in step.
            havePendingConfig = false;
            continue;
        }
        jumpedBack = false;
        havePendingConfig = false;
        if (!usableConfiguration(pendingConfig.q)) {
            ++refusedSide;
            continue;
        }
        sourceQ = pendingConfig.q;
        haveSourceQ = true;
    }
}

void EstimatorWorker::Loop::runCosserat(const Configuration& q, const Wrench& w_B, std::int64_t now,
                                        bool newest) noexcept {
    Engine& e = *engine;
    if (!e.pipeline.cosseratWorkspace()) return;
    const auto interval = static_cast<std::int64_t>(e.settings.cosseratIntervalMs * 1e6);
    const std::int64_t since = now - lastCosseratNs;
    if (since < interval || (!newest && since < kCosseratOverdue * interval)) return;
    const CosseratSolution& sol = e.pipeline.solveCosserat(q, w_B, *e.pipeline.cosseratWorkspace());
    cosseratStatus = sol.status;
    if (sol.converged)
        resampleCentreline(sol, kLineSpacing, e.cosseratLine);  // sized for the longest line
    else
        e.cosseratLine.count = 0;
    ++cosseratVersion;
    lastCosseratNs = nowNs();
}

void EstimatorWorker::Loop::refreshTruth(std::int64_t acquired) noexcept {
    if (!truthSlot) return;
    // One atomic load when nothing is new; never a lock, never an allocation (the copy stays
    // within truth's capacity, sized per robot in start() and rebuild()).
    if (!truthWaiting) truthWaiting = truthSlot->update();
    if (!truthWaiting) return;
    const TruthSample& t = truthSlot->front();
    if (t.hostNs > acquired) return;  // the truth of a sample still to come: wait for it
    copyBackbone(t.centreline_B, truth);
    truthSequence = t.sequence;
    truthHostNs = t.hostNs;
    truthWaiting = false;
    ++truthVersion;
}

int EstimatorWorker::Loop::prepareSlot(Snapshot& o) {
    int index = 0;
    for (; index < 3; ++index) {
        if (slotPtrs[index] == &o) break;
        if (!slotPtrs[index]) {
            slotPtrs[index] = &o;
            slotVersions[index].fill(-1);
            break;
        }
    }
    if (o.estimate.p_B.size() < static_cast<std::size_t>(engine->joints)) {
        // After a settings or robot change that lengthened the estimate: the one allocation the
        // loop makes, once per slot. This slot is the writer's alone (TripleBuffer::back()).
        o.reserve(engine->joints);
        slotVersions[index].fill(-1);
    }
    return index;
}

void EstimatorWorker::Loop::process(EstimatorWorker& w, const WrenchSample& s, bool newest) {
    Engine& e = *engine;
    const std::int64_t received = nowNs();
    if (tap) tap->pushWrench(s, received, false);
    std::int64_t acquired = 0;
    const Configuration& q = take(s, received, acquired);
    if (havePendingMarkers && pendingMarkers.hostNs <= acquired) {
        markers = pendingMarkers;
        havePendingMarkers = false;
        ++markersVersion;
    }

    Snapshot& o = w.m_output.back();
    const int slot = prepareSlot(o);
    o.sequence = s.sequence;
    o.t = s.t;
    o.receivedNs = received;
    o.q = q;
    o.raw_S = s.raw_S;
    o.model = e.settings.model;
    // Calibration, tare, the gate (non-finite, saturated, outlier), the filter and Algorithm 1,
    // in the one order every consumer uses (ctr/sample_pipeline.h).
    const PipelineSample& r = e.pipeline.process(s.raw_S, q, s.flags);
    const ConditionedSample& c = r.conditioned;
    w.m_windows.add(acquired, c.status, c.input_B);
    o.filtered_B = c.filtered_B;
    o.status = r.status;
    statusCounts.add(r.status);
    if (tap && tap->recordsEstimates())
        tap->pushEstimate(s.sequence, s.t, acquired, r.status,
                          r.ok() ? e.pipeline.workspace().backbone.tip_B() : Pose{});
    tareEvent(w, c.tare, acquired);
    if (r.ok()) {
        ++estimates;
        copyBackbone(e.pipeline.workspace().backbone, o.estimate);
    } else {
        // Refused by the gate, or outside the envelope (or invalid): never published as a shape.
        ++failed;
        o.estimate.count = 0;
    }
    if (c.status == EstimateStatus::Ok) {
        runCosserat(q, c.filtered_B, received, newest);
        // Full (the GUI is behind or hidden): the plot gets a gap, counted; the worker never waits.
        if (!w.m_plotSamples.tryPush({s.t, c.input_B, c.filtered_B})) ++plotDropped;
    }
    refreshTruth(acquired);

    std::array<std::int64_t, 3>& v = slotVersions[slot];
    if (v[0] != truthVersion) {
        copyBackbone(truth, o.truth);
        o.truthSequence = truthSequence;
        o.truthHostNs = truthHostNs;
        v[0] = truthVersion;
    }
    if (v[1] != cosseratVersion) {
        copyBackbone(e.cosseratLine, o.cosserat);
        o.cosseratStatus = cosseratStatus;
        v[1] = cosseratVersion;
    }
    if (v[2] != markersVersion) {
        o.markers = markers;
        v[2] = markersVersion;
    }

    if (rateNs == 0) {
        rateNs = received;
        rateSamples = samples;
        rateEstimates = estimates;
    } else if (received - rateNs >= 1'000'000'000) {
        const double dt = static_cast<double>(received - rateNs) * 1e-9;
        sampleRateHz = static_cast<double>(samples - rateSamples) / dt;
        checkLag(w);
        estimateRateHz = static_cast<double>(estimates - rateEstimates) / dt;
        rateNs = received;
        rateSamples = samples;
        rateEstimates = estimates;
    }
    o.samples = samples;
    o.estimates = estimates;
    o.skipped = skipped;
    o.outOfOrder = outOfOrder;
    o.failed = failed;
    o.statusCounts = statusCounts;
    o.plotDropped = plotDropped;
    o.refusedSideSamples = refusedSide;
    o.sampleRateHz = sampleRateHz;
    o.estimateRateHz = estimateRateHz;
    o.publishedNs = nowNs();
    w.m_output.publish();
}

EstimatorWorker::EstimatorWorker(const Robot& robot, const WorkerSettings& settings,
                                 QObject* parent)
    : QObject(parent), m_robot(robot), m_settings(settings) {
    qRegisterMetaType<ctr::Wrench>();  // tareApplied, queued
    validateRobot(robot, "robot");
    const QString error = validate(settings);
    if (!error.isEmpty()) throw std::invalid_argument(error.toStdString());
}

EstimatorWorker::~EstimatorWorker() {
    stop();
}

QString EstimatorWorker::validate(const WorkerSettings& s, double sourceRateHz) {
    // The pipeline's own rules (links, model, filter, gate) live in SamplePipeline::validate.
    double rateHz = 0;
    const QString rateError = resolveSampleRate(s, sourceRateHz, rateHz);
    if (!rateError.isEmpty()) return rateError;
    const std::string pipelineError =
        SamplePipeline::validate(pipelineOptions(s, FullScale{}, rateHz), sourceRateHz > 0);
    if (!pipelineError.empty()) return QString::fromStdString(pipelineError);
    if (s.maxBacklog < 1)
        return field("maxBacklog", QStringLiteral("must be >= 1, got %1").arg(s.maxBacklog));
    if (s.tareSamples < 1 || s.tareSamples > 10'000'000)
        return field("tareSamples",
                     QStringLiteral("must be in 1..10000000, got %1").arg(s.tareSamples));
    // Bounded: it becomes integer nanoseconds on the worker thread, and a value past int64
    // would turn the rate limit off.
    if (!(std::isfinite(s.cosseratIntervalMs) && s.cosseratIntervalMs > 0 &&
          s.cosseratIntervalMs <= 60000))
        return field("cosseratIntervalMs", QStringLiteral("must be in (0, 60000] ms, got %1")
                                               .arg(s.cosseratIntervalMs));
    if (s.idleSleepUs < 1 || s.idleSleepUs > 100000)
        return field("idleSleepUs",
                     QStringLiteral("must be in 1..100000 us, got %1").arg(s.idleSleepUs));
    return {};
}

bool EstimatorWorker::attach(devices::Device* device) {
    return device && attach(device, device->capabilities());
}

bool EstimatorWorker::attach(devices::Device* device, devices::Capabilities streams) {
    if (isRunning() || !device) return false;
    for (const QPointer<devices::Device>& d : m_devices)
        if (d == device) return false;
    for (std::size_t i = 0; i < m_devices.size(); ++i) {
        if (!m_devices[i]) {
            m_devices[i] = device;
            m_streams[i] = streams & device->capabilities();
            return true;
        }
    }
    return false;  // kMaxDevices reached
}

void EstimatorWorker::detachAll() {
    if (isRunning()) return;
    for (QPointer<devices::Device>& d : m_devices) d.clear();
}

void EstimatorWorker::reserveAllSlots(int joints) {
    // The caller is both the writer and the reader here (the thread is not running and the
    // reader is this thread): publish and take each slot in turn so that all three get sized
    // and reset, on this thread, before the loop starts.
    auto reset = [joints](Snapshot& o) {
        if (o.estimate.p_B.size() < static_cast<std::size_t>(joints)) o.reserve(joints);
        o.sequence = -1;
        o.t = 0;
        o.receivedNs = o.publishedNs = 0;
        o.q = Configuration{};
        o.raw_S = o.filtered_B = Wrench{};
        o.status = EstimateStatus::Ok;
        o.cosseratStatus = CosseratStatus::NotConverged;
        o.estimate.count = o.cosserat.count = o.truth.count = 0;
        o.truthSequence = -1;
        o.truthHostNs = 0;
        o.markers.count = 0;
        o.samples = o.estimates = o.skipped = o.outOfOrder = o.failed = o.plotDropped = 0;
        o.refusedSideSamples = 0;
        o.statusCounts = StatusCounts{};
        o.sampleRateHz = o.estimateRateHz = 0;
    };
    for (int i = 0; i < 3; ++i) {
        reset(m_output.back());
        m_output.publish();
        m_output.update();
        reset(m_output.frontMutable());
    }
}

bool EstimatorWorker::start() {
    if (m_thread.joinable()) return true;
    auto loop = std::make_unique<Loop>();
    for (std::size_t i = 0; i < m_devices.size(); ++i) {
        devices::Device* d = m_devices[i].data();
        if (!d) continue;  // never attached, or destroyed since
        const devices::Capabilities caps = m_streams[i];
        const int slot = static_cast<int>(i);  // RecordTap's device index
        if (!loop->wrenchSource && caps.testFlag(devices::Capability::Wrenches)) {
            loop->wrenchSource = d;
            loop->wrenchSlot = slot;
            loop->ownConfigurations = caps.testFlag(devices::Capability::Configurations);
        } else if (caps.testFlag(devices::Capability::Configurations)) {
            loop->configSlots[static_cast<std::size_t>(loop->configSourceCount)] = slot;
            loop->configSources[loop->configSourceCount++] = d;
        }
        if (caps.testFlag(devices::Capability::Markers)) {
            loop->markerSlots[static_cast<std::size_t>(loop->markerSourceCount)] = slot;
            loop->markerSources[loop->markerSourceCount++] = d;
        }
        if (!loop->truthSlot && caps.testFlag(devices::Capability::Truth))
            loop->truthSlot = d->truthSlot();
    }
    if (!loop->wrenchSource) {
        emit errorOccurred(QStringLiteral("estimator: no attached device provides wrench samples"));
        return false;
    }
    // The sensor's range and rate are the device's (settings, or read from the hardware).
    loop->fullScale = loop->wrenchSource->fullScale();
    loop->sourceRateHz = loop->wrenchSource->nominalSampleRateHz();
    try {
        Robot robot;
        WorkerSettings settings;
        {
            std::lock_guard<std::mutex> lock(m_pendingMutex);
            robot = m_robot;
            settings = m_settings;
            if (m_robotChanged) m_savedTare = Wrench{};
            m_robotChanged = m_engineChanged = m_taresChanged = false;
            m_pending.store(false);
            loop->tares = m_recordedTares;  // in force from the first sample (tareNext unknown)
        }
        // The filter is designed for the wrench source's own rate; a setting that disagrees is
        // an error, never a silently wrong cutoff.
        const QString error = validate(settings, loop->sourceRateHz);
        if (!error.isEmpty()) throw std::invalid_argument(error.toStdString());
        double rateHz = 0;
        resolveSampleRate(settings, loop->sourceRateHz, rateHz);
        loop->engine = std::make_unique<Engine>(robot, settings, loop->fullScale, rateHz);
        loop->engine->pipeline.setTare(m_savedTare);
        loop->publishedTare = tareInForce().tare_B;  // a change at the first sample is published
        reserveBackbone(loop->truth, lineCapacity(robot));
        loop->guiQ = Configuration::home(robot.tubeCount());
        m_guiConfiguration.update();
        if (m_guiConfiguration.front().tubeCount == robot.tubeCount())
            loop->guiQ = m_guiConfiguration.front();
        reserveAllSlots(loop->engine->joints);
    } catch (const std::exception& e) {
        emit errorOccurred(
            QStringLiteral("estimator: cannot start: %1").arg(QString::fromUtf8(e.what())));
        return false;
    }
    m_loop = std::move(loop);
    m_stop.store(false, std::memory_order_release);
    m_loopEnded.store(false, std::memory_order_release);
    try {
        m_thread = std::thread([this] { run(); });
    } catch (const std::system_error& e) {
        m_loop.reset();
        m_loopEnded.store(true, std::memory_order_release);
        emit errorOccurred(QStringLiteral("estimator: cannot start its thread: %1")
                               .arg(QString::fromUtf8(e.what())));
        return false;
    }
    emit stateChanged(true);
    return true;
}

void EstimatorWorker::stop() {
    if (!m_thread.joinable()) return;
    m_stop.store(true, std::memory_order_release);
    m_thread.join();
    m_savedTare = m_loop->engine->pipeline.tare();
    m_loop.reset();
    emit stateChanged(false);
}

void EstimatorWorker::run() noexcept {
    Loop& loop = *m_loop;
    try {
        while (!m_stop.load(std::memory_order_acquire)) {
            loop.adoptTap(*this);
            loop.applyPending(*this);
            loop.pollSideStreams();
            if (!loop.step(*this)) loop.idle();
        }
    } catch (const std::exception& e) {
        // Only the rebuild path can throw, and it catches; this is the last line of defence so
        // that the thread never ends in std::terminate.
        try {
            emit errorOccurred(
                QStringLiteral("estimator: thread stopped: %1").arg(QString::fromUtf8(e.what())));
        } catch (...) {
        }
    } catch (...) {
        try {
            emit errorOccurred(QStringLiteral("estimator: thread stopped (unknown exception)"));
        } catch (...) {
        }
    }
    // From here on the thread touches no tap: a setRecordTap() waiting for it returns.
    m_loopEnded.store(true, std::memory_order_release);
}

bool EstimatorWorker::setConfiguration(const Configuration& q) {
    const int tubes = robot().tubeCount();
    QString error;
    if (q.tubeCount != tubes) {
        error = QStringLiteral("estimator: configuration refused: it has %1 tubes, the robot %2")
                    .arg(q.tubeCount)
                    .arg(tubes);
    } else {
        for (int i = 0; i < tubes && error.isEmpty(); ++i) {
            const auto k = static_cast<std::size_t>(i);
            if (!std::isfinite(q.alpha[k]) || !std::isfinite(q.beta[k])) {
                error = QStringLiteral("estimator: configuration refused: tube %1 has alpha %2, "
                                       "beta %3 (not finite)")
                            .arg(i + 1)
                            .arg(q.alpha[k])
                            .arg(q.beta[k]);
            }
        }
    }
    if (!error.isEmpty()) {
        emit errorOccurred(error);
        return false;
    }
    std::lock_guard<std::mutex> lock(m_configWriteMutex);
    m_guiConfiguration.back() = q;
    m_guiConfiguration.publish();
    return true;
}

bool EstimatorWorker::setSettings(const WorkerSettings& settings) {
    // While running, against the wrench source's rate (start() took it); m_loop is only
    // replaced on this thread.
    QString error = validate(settings, m_loop ? m_loop->sourceRateHz : 0.0);
    if (error.isEmpty() && settings.model != EstimatorModel::Algorithm1) {
        try {
            // The Cosserat options are checked by the workspace that uses them.
            const CosseratWorkspace probe(
                robot(), cosseratOptionsOf(pipelineOptions(settings, FullScale{}, 0)));
        } catch (const std::exception& e) {
            error = QString::fromUtf8(e.what());
        }
    }
    if (!error.isEmpty()) {
        emit errorOccurred(QStringLiteral("estimator: settings rejected: ") + error);
        return false;
    }
    std::lock_guard<std::mutex> lock(m_pendingMutex);
    m_settings = settings;
    m_engineChanged = true;
    m_pending.store(true, std::memory_order_release);
    return true;
}

bool EstimatorWorker::setRobot(const Robot& robot) {
    try {
        validateRobot(robot, "robot");
    } catch (const RobotError& e) {
        emit errorOccurred(QStringLiteral("estimator: robot rejected: ") +
                           QString::fromUtf8(e.what()));
        return false;
    }
    std::lock_guard<std::mutex> lock(m_pendingMutex);
    m_robot = robot;
    m_robotChanged = true;
    m_engineChanged = true;
    m_pending.store(true, std::memory_order_release);
    return true;
}

void EstimatorWorker::setRecordedTares(std::vector<session::RecordedTare> tares) {
    std::stable_sort(tares.begin(), tares.end(),
                     [](const session::RecordedTare& a, const session::RecordedTare& b) {
                         return a.t < b.t;
                     });
    std::lock_guard<std::mutex> lock(m_pendingMutex);
    m_recordedTares = tares;
    m_taresHandOver = std::move(tares);
    m_taresChanged = true;
    m_pending.store(true, std::memory_order_release);
}

void EstimatorWorker::requestTare() {
    m_tareRequested.store(true, std::memory_order_release);
}

void EstimatorWorker::publishTare(const Wrench& tare_B, std::int64_t sinceHostNs) noexcept {
    // A sequence lock: odd while writing; one writer (the worker thread, or the GUI thread
    // while no worker thread runs).
    const std::uint64_t seq = m_tareSeq.load(std::memory_order_relaxed);
    m_tareSeq.store(seq + 1, std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_release);
    for (int a = 0; a < 3; ++a) {
        m_tareValues[static_cast<std::size_t>(a)].store(tare_B.force[a], std::memory_order_relaxed);
        m_tareValues[static_cast<std::size_t>(a + 3)].store(tare_B.moment[a], std::memory_order_relaxed);
    }
    m_tareSince.store(sinceHostNs, std::memory_order_relaxed);
    m_tareSeq.store(seq + 2, std::memory_order_release);
}

EstimatorWorker::TareInForce EstimatorWorker::tareInForce() const noexcept {
    TareInForce out;
    for (;;) {
        const std::uint64_t seq = m_tareSeq.load(std::memory_order_acquire);
        if (seq & 1u) continue;  // a write in progress: a few stores, never long
        for (int a = 0; a < 3; ++a) {
            out.tare_B.force[a] = m_tareValues[static_cast<std::size_t>(a)].load(std::memory_order_relaxed);
            out.tare_B.moment[a] = m_tareValues[static_cast<std::size_t>(a + 3)].load(std::memory_order_relaxed);
        }
        out.sinceHostNs = m_tareSince.load(std::memory_order_relaxed);
        std::atomic_thread_fence(std::memory_order_acquire);
        if (m_tareSeq.load(std::memory_order_relaxed) == seq) break;
    }
    out.set = !out.tare_B.force.isZero(0) || !out.tare_B.moment.isZero(0);
    return out;
}

void EstimatorWorker::clearTare() {
    m_tareCleared.store(true, std::memory_order_release);
}

WorkerSettings EstimatorWorker::settings() const {
    std::lock_guard<std::mutex> lock(m_pendingMutex);
    return m_settings;
}

Robot EstimatorWorker::robot() const {
    std::lock_guard<std::mutex> lock(m_pendingMutex);
    return m_robot;
}

// --- Recording (record_tap.h) ---

void EstimatorWorker::Loop::adoptTap(EstimatorWorker& w) noexcept {
    // One acquire load per round when nothing changed.
    const std::uint64_t gen = w.m_tapRequestGen.load(std::memory_order_acquire);
    if (gen == tapGen) return;
    // The pointer was stored before the generation was bumped: this load sees it (or a later
    // one, whose own generation the next round acknowledges).
    RecordTap* next = w.m_tapRequest.load(std::memory_order_acquire);
    if (next != tap) {
        const std::int64_t now = nowNs();
        if (tap) tap->markReleased(now);
        tap = next;
        if (tap) tap->markAttached(now);
    }
    tapGen = gen;
    // Release: every push into the old tap happens before setRecordTap() returns.
    w.m_tapAckGen.store(gen, std::memory_order_release);
}

void EstimatorWorker::setRecordTap(RecordTap* tap) {
    m_tapRequest.store(tap, std::memory_order_release);
    const std::uint64_t gen = m_tapRequestGen.fetch_add(1, std::memory_order_acq_rel) + 1;
    // Not running: the next start() adopts it in its first round. (start() and stop() run on
    // this thread, so the thread cannot appear meanwhile.)
    if (!m_thread.joinable()) return;
    while (m_tapAckGen.load(std::memory_order_acquire) < gen &&
           !m_loopEnded.load(std::memory_order_acquire))
        std::this_thread::sleep_for(std::chrono::microseconds(20));
}

}  // namespace ctr::pipeline
