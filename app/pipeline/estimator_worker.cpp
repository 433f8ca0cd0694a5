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
#include "ctr/segments.h"

namespace ctr::pipeline {

namespace {

constexpr double kLineSpacing = 1e-3;  // m: truth and Cosserat centrelines, every 1 mm
// Idle back-off: idleSleepUs for the first 200 empty polls (~20 ms at 100 us: a live source
// never lets it get further), then 1 ms while the source is silent.
constexpr int kIdleFastRounds = 200;
constexpr auto kIdleSlow = std::chrono::milliseconds(1);
// The own-weight fixed point (requestTare): the weight's lever arms move with the sag, which
// moves with the weight; the sag is small, so each iteration gains several digits.
constexpr int kWeightIterations = 10;
// Rather run the Cosserat inverse on a sample that is not the newest than never, if the worker
// stays behind: after this many intervals it runs anyway.
constexpr std::int64_t kCosseratOverdue = 4;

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

CosseratOptions cosseratOptionsFor(const WorkerSettings& s) {
    CosseratOptions o = s.cosserat;
    o.gravity = s.estimator.gravity;
    return o;
}

/// Base wrench (in B, about B's origin) of the robot's own weight on a backbone: each link's
/// weight lambda_j l g_B at its midpoint, as Algorithm 1 loads it (CONVENTIONS.md, step 1).
Wrench weightOf(const Backbone& b, const SegmentList& segments, const Vec3& g_B) noexcept {
    Wrench w;
    for (int k = 0; k + 1 < b.count; ++k) {
        const int j = b.segment[k + 1];
        if (j < 0 || j >= segments.count) continue;
        const double l = b.s[k + 1] - b.s[k];
        const Vec3 weight = segments.items[j].massPerLength * l * g_B;
        const Vec3 c = 0.5 * (b.p_B[k] + b.p_B[k + 1]);
        w.force += weight;
        w.moment += c.cross(weight);
    }
    return w;
}

QString field(const char* name, const QString& reason) {
    return QStringLiteral("WorkerSettings.%1: %2").arg(QString::fromLatin1(name), reason);
}

}  // namespace

// Everything that depends on the robot and the settings, built together (start(), or on the
// worker thread when either changes) and replaced as a whole.
struct EstimatorWorker::Engine {
    Engine(const Robot& r, const WorkerSettings& s, const FullScale& fullScale)
        : robot(r),
          settings(s),
          ws(robot, s.estimator),
          gated(SampleGate(fullScale, s.outlierGate),
                s.filterOn ? std::optional<ButterworthDesign>(std::in_place, s.filterOrder,
                                                              s.filterCutoffHz, s.sampleRateHz)
                           : std::nullopt) {
        if (s.model != EstimatorModel::Algorithm1) cosserat.emplace(robot, cosseratOptionsFor(s));
        const int line = lineCapacity(robot);
        reserveBackbone(cosseratLine, line);
        joints = std::max(ws.jointCapacity(), line);
    }

    Robot robot;
    WorkerSettings settings;
    EstimatorWorkspace ws;
    GatedFilter gated;  // the gate (full scale, outliers) and the filter (sample_gate.h)
    std::optional<CosseratWorkspace> cosserat;
    Backbone cosseratLine;  // the last Cosserat estimate, resampled
    int joints = 0;         // snapshot backbone capacity
};

// The worker thread's state. Touched by start() before the thread exists and by the thread.
struct EstimatorWorker::Loop {
    std::unique_ptr<Engine> engine;

    devices::Device* wrenchSource = nullptr;
    FullScale fullScale;  // the wrench source's, taken at start()
    std::array<devices::Device*, kMaxDevices> configSources{};  // other than wrenchSource
    int configSourceCount = 0;
    std::array<devices::Device*, kMaxDevices> markerSources{};
    int markerSourceCount = 0;
    devices::Device* truthSource = nullptr;

    Configuration guiQ;     // setConfiguration()
    Configuration sourceQ;  // from a device
    bool haveSourceQ = false;
    ConfigurationSample pendingConfig;  // from the wrench source, waiting for its time
    bool havePendingConfig = false;

    Wrench tare;  // base frame
    int tareTarget = 0, tareCount = 0;
    Vec6 tareSum = Vec6::Zero();

    std::int64_t samples = 0, estimates = 0, skipped = 0, outOfOrder = 0, failed = 0;
    StatusCounts statusCounts;
    std::int64_t plotDropped = 0;
    std::int64_t lastSequence = 0;
    bool haveSequence = false;

    Backbone truth;
    std::int64_t truthVersion = 0;
    std::int64_t lastTruthNs = std::numeric_limits<std::int64_t>::min() / 2;
    CosseratStatus cosseratStatus = CosseratStatus::NotConverged;
    std::int64_t cosseratVersion = 0;
    std::int64_t lastCosseratNs = std::numeric_limits<std::int64_t>::min() / 2;
    MarkerFrame markers;
    std::int64_t markersVersion = 0;

    // The truth, the Cosserat line and the markers change far less often than once a sample, so
    // each of the three snapshot slots copies them only when its copy is out of date.
    std::array<const Snapshot*, 3> slotPtrs{};
    std::array<std::array<std::int64_t, 3>, 3> slotVersions{};

    std::int64_t rateNs = 0, rateSamples = 0, rateEstimates = 0;
    double sampleRateHz = 0, estimateRateHz = 0;
    int idleRounds = 0;

    void applyPending(EstimatorWorker& w);
    void rebuild(EstimatorWorker& w, const Robot& robot, const WorkerSettings& settings,
                 bool robotChanged);
    void pollSideStreams() noexcept;
    bool step(EstimatorWorker& w);
    void idle() const noexcept;
    void checkOrder(std::int64_t sequence) noexcept;
    void updateConfiguration(double t) noexcept;
    void accumulateTare(EstimatorWorker& w, const Wrench& calibrated, const Configuration& q);
    bool ownWeight(const Configuration& q, Wrench& out) noexcept;
    void process(EstimatorWorker& w, const WrenchSample& s, bool newest);
    void runCosserat(const Configuration& q, const Wrench& w_B, std::int64_t now,
                     bool newest) noexcept;
    void refreshTruth(std::int64_t now);
    int prepareSlot(Snapshot& o);
    void resetFilter() noexcept { engine->gated.resetFilter(); }
};

void EstimatorWorker::Loop::applyPending(EstimatorWorker& w) {
    if (w.m_tareCleared.load(std::memory_order_relaxed) && w.m_tareCleared.exchange(false)) {
        tare = Wrench{};
        tareTarget = 0;
        resetFilter();
    }
    if (w.m_tareRequested.load(std::memory_order_relaxed) && w.m_tareRequested.exchange(false)) {
        tareTarget = engine->settings.tareSamples;
        tareCount = 0;
        tareSum.setZero();
    }
    if (w.m_guiConfiguration.update()) guiQ = w.m_guiConfiguration.front();
    if (!w.m_pending.load(std::memory_order_acquire)) return;
    // Never wait for the thread that holds the lock (the GUI copying new settings in): try
    // again after the next sample.
    std::unique_lock<std::mutex> lock(w.m_pendingMutex, std::try_to_lock);
    if (!lock.owns_lock()) return;
    const bool robotChanged = w.m_robotChanged;
    // Copies (they allocate): this is the one moment the worker thread may.
    const Robot robot = robotChanged ? w.m_robot : engine->robot;
    const WorkerSettings settings = w.m_settings;
    w.m_robotChanged = false;
    w.m_pending.store(false, std::memory_order_relaxed);
    lock.unlock();
    rebuild(w, robot, settings, robotChanged);
}

void EstimatorWorker::Loop::rebuild(EstimatorWorker& w, const Robot& robot,
                                    const WorkerSettings& settings, bool robotChanged) {
    try {
        auto next = std::make_unique<Engine>(robot, settings, fullScale);
        const bool tubesChanged = robot.tubeCount() != engine->robot.tubeCount();
        engine = std::move(next);
        if (robotChanged) {
            tare = Wrench{};
            tareTarget = 0;
            if (truth.s.size() < static_cast<std::size_t>(lineCapacity(robot)))
                reserveBackbone(truth, lineCapacity(robot));
            if (tubesChanged) guiQ = Configuration::home(robot.tubeCount());
        }
        if (tareTarget > 0) {
            tareTarget = engine->settings.tareSamples;  // start over with the new calibration
            tareCount = 0;
            tareSum.setZero();
        }
        cosseratStatus = CosseratStatus::NotConverged;
        lastCosseratNs = std::numeric_limits<std::int64_t>::min() / 2;
        ++cosseratVersion;
    } catch (const std::exception& e) {
        emit w.errorOccurred(QStringLiteral("estimator: new settings not applied: %1")
                                 .arg(QString::fromUtf8(e.what())));
    }
}

void EstimatorWorker::Loop::pollSideStreams() noexcept {
    for (int i = 0; i < markerSourceCount; ++i)
        while (markerSources[i]->markers().tryPop(markers)) ++markersVersion;
    ConfigurationSample c;
    for (int i = 0; i < configSourceCount; ++i) {
        while (configSources[i]->configurations().tryPop(c)) {
            sourceQ = c.q;
            haveSourceQ = true;
        }
    }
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
        // Behind: take all but the newest without estimating them.
        for (std::size_t i = 0; i + 1 < waiting && queue.tryPop(s); ++i) {
            ++samples;
            ++skipped;
            checkOrder(s.sequence);
        }
    }
    if (!queue.tryPop(s)) return false;
    process(w, s, queue.size() == 0);
    return true;
}

void EstimatorWorker::Loop::checkOrder(std::int64_t sequence) noexcept {
    if (haveSequence && sequence != lastSequence + 1) ++outOfOrder;
    lastSequence = sequence;
    haveSequence = true;
}

void EstimatorWorker::Loop::updateConfiguration(double t) noexcept {
    // The wrench source's own configuration samples share its clock: apply each to the wrench
    // samples from its time on.
    SpscQueue<ConfigurationSample>& queue = wrenchSource->configurations();
    for (;;) {
        if (!havePendingConfig) {
            if (!queue.tryPop(pendingConfig)) return;
            havePendingConfig = true;
        }
        if (pendingConfig.t > t) return;
        sourceQ = pendingConfig.q;
        haveSourceQ = true;
        havePendingConfig = false;
    }
}

bool EstimatorWorker::Loop::ownWeight(const Configuration& q, Wrench& out) noexcept {
    Engine& e = *engine;
    out = Wrench{};
    if (!e.settings.estimator.gravity) return true;
    const Vec3 g_B = e.robot.gravity_B();
    for (int i = 0; i < kWeightIterations; ++i) {
        if (!estimate(e.robot, q, out, e.ws).ok()) return false;
        const Wrench next = weightOf(e.ws.backbone, e.ws.segments, g_B);
        const double change = (next.toVec6() - out.toVec6()).norm();
        out = next;
        if (change <= 1e-14 * (1.0 + out.toVec6().norm())) break;
    }
    return true;
}

void EstimatorWorker::Loop::accumulateTare(EstimatorWorker& w, const Wrench& calibrated,
                                           const Configuration& q) {
    tareSum += calibrated.toVec6();
    if (++tareCount < tareTarget) return;
    tareTarget = 0;
    const Wrench mean = Wrench::fromVec6(tareSum / static_cast<double>(tareCount));
    Wrench weight;
    if (!ownWeight(q, weight)) {
        // Without the weight the tare would take it out of every later estimate: keep the old
        // tare. Rare (the configuration is invalid) and not per sample, so a signal is fine.
        emit w.errorOccurred(
            QStringLiteral("estimator: tare not applied: the robot's weight "
                           "cannot be estimated at this configuration"));
        return;
    }
    tare.force = mean.force - weight.force;
    tare.moment = mean.moment - weight.moment;
    resetFilter();  // the input steps by the change of tare: start from the new level
}

void EstimatorWorker::Loop::runCosserat(const Configuration& q, const Wrench& w_B, std::int64_t now,
                                        bool newest) noexcept {
    Engine& e = *engine;
    if (!e.cosserat) return;
    const auto interval = static_cast<std::int64_t>(e.settings.cosseratIntervalMs * 1e6);
    const std::int64_t since = now - lastCosseratNs;
    if (since < interval || (!newest && since < kCosseratOverdue * interval)) return;
    const CosseratSolution& sol = solveInverse(e.robot, q, w_B, *e.cosserat);
    cosseratStatus = sol.status;
    if (sol.converged)
        resampleCentreline(sol, kLineSpacing, e.cosseratLine);  // sized for the longest line
    else
        e.cosseratLine.count = 0;
    ++cosseratVersion;
    lastCosseratNs = nowNs();
}

void EstimatorWorker::Loop::refreshTruth(std::int64_t now) {
    if (!truthSource) return;
    const auto period = static_cast<std::int64_t>(1e9 / engine->settings.truthRateHz);
    if (now - lastTruthNs < period) return;
    lastTruthNs = now;
    if (truthSource->latestTruth(truth)) ++truthVersion;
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
    ++samples;
    checkOrder(s.sequence);
    updateConfiguration(s.t);
    const Configuration& q = haveSourceQ ? sourceQ : guiQ;

    const Wrench calibrated = e.robot.sensor.toBase(s.raw_S);
    Wrench w_B;
    w_B.force = calibrated.force - tare.force;
    w_B.moment = calibrated.moment - tare.moment;

    Snapshot& o = w.m_output.back();
    const int slot = prepareSlot(o);
    o.sequence = s.sequence;
    o.t = s.t;
    o.receivedNs = received;
    o.q = q;
    o.raw_S = s.raw_S;
    o.model = e.settings.model;
    // The gate (non-finite, saturated, outlier) before anything uses the sample: a sample that
    // does not pass is counted, never estimated, never averaged into a tare, and the filter
    // holds the last good sample in its place (sample_gate.h).
    const EstimateStatus gate = e.gated.process(s.raw_S, w_B, o.filtered_B);
    if (gate != EstimateStatus::Ok) {
        ++failed;
        statusCounts.add(gate);
        o.status = gate;
        o.estimate.count = 0;
    } else {
        if (tareTarget > 0) accumulateTare(w, calibrated, q);
        const EstimateResult r = estimate(e.robot, q, o.filtered_B, e.ws);
        o.status = r.status;
        statusCounts.add(r.status);
        if (r.ok()) {
            ++estimates;
            copyBackbone(e.ws.backbone, o.estimate);
        } else {
            // Outside the envelope (or invalid): never published as a shape.
            ++failed;
            o.estimate.count = 0;
        }
        runCosserat(q, o.filtered_B, received, newest);
        // Full (the GUI is behind or hidden): the plot gets a gap, counted; the worker never waits.
        if (!w.m_plotSamples.tryPush({s.t, w_B, o.filtered_B})) ++plotDropped;
    }
    refreshTruth(received);

    std::array<std::int64_t, 3>& v = slotVersions[slot];
    if (v[0] != truthVersion) {
        copyBackbone(truth, o.truth);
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
    o.sampleRateHz = sampleRateHz;
    o.estimateRateHz = estimateRateHz;
    o.publishedNs = nowNs();
    w.m_output.publish();
}

EstimatorWorker::EstimatorWorker(const Robot& robot, const WorkerSettings& settings,
                                 QObject* parent)
    : QObject(parent), m_robot(robot), m_settings(settings) {
    validateRobot(robot, "robot");
    const QString error = validate(settings);
    if (!error.isEmpty()) throw std::invalid_argument(error.toStdString());
}

EstimatorWorker::~EstimatorWorker() {
    stop();
}

QString EstimatorWorker::validate(const WorkerSettings& s) {
    const int links = s.estimator.linksPerSegment;
    if (links < 1 || links > kMaxLinksPerSegment)
        return field(
            "estimator.linksPerSegment",
            QStringLiteral("must be in 1..%1, got %2").arg(kMaxLinksPerSegment).arg(links));
    if (s.model != EstimatorModel::Algorithm1 && s.model != EstimatorModel::Cosserat &&
        s.model != EstimatorModel::Both)
        return field("model", QStringLiteral("unknown model"));
    if (!(std::isfinite(s.sampleRateHz) && s.sampleRateHz > 0))
        return field("sampleRateHz", QStringLiteral("must be > 0 Hz, got %1").arg(s.sampleRateHz));
    if (s.filterOn) {
        if (s.filterOrder < 1 || s.filterOrder > 8)
            return field("filterOrder",
                         QStringLiteral("must be in 1..8, got %1").arg(s.filterOrder));
        if (!(std::isfinite(s.filterCutoffHz) && s.filterCutoffHz > 0 &&
              s.filterCutoffHz < s.sampleRateHz / 2))
            return field("filterCutoffHz",
                         QStringLiteral("must be in (0, %1) Hz, below half the sample rate; got %2")
                             .arg(s.sampleRateHz / 2)
                             .arg(s.filterCutoffHz));
    }
    if (s.maxBacklog < 1)
        return field("maxBacklog", QStringLiteral("must be >= 1, got %1").arg(s.maxBacklog));
    if (s.tareSamples < 1 || s.tareSamples > 10'000'000)
        return field("tareSamples",
                     QStringLiteral("must be in 1..10000000, got %1").arg(s.tareSamples));
    // Bounded: both become integer nanoseconds on the worker thread, and a value past int64
    // would turn the rate limits off.
    if (!(std::isfinite(s.truthRateHz) && s.truthRateHz >= 0.01 && s.truthRateHz <= 10000))
        return field("truthRateHz",
                     QStringLiteral("must be in 0.01..10000 Hz, got %1").arg(s.truthRateHz));
    if (!(std::isfinite(s.cosseratIntervalMs) && s.cosseratIntervalMs > 0 &&
          s.cosseratIntervalMs <= 60000))
        return field("cosseratIntervalMs", QStringLiteral("must be in (0, 60000] ms, got %1")
                                               .arg(s.cosseratIntervalMs));
    if (s.idleSleepUs < 1 || s.idleSleepUs > 100000)
        return field("idleSleepUs",
                     QStringLiteral("must be in 1..100000 us, got %1").arg(s.idleSleepUs));
    try {
        const SampleGate probe(FullScale{}, s.outlierGate);
    } catch (const std::invalid_argument& e) {
        return field("outlierGate", QString::fromUtf8(e.what()));
    }
    return {};
}

bool EstimatorWorker::attach(devices::Device* device) {
    if (isRunning() || !device) return false;
    for (const QPointer<devices::Device>& d : m_devices)
        if (d == device) return false;
    for (QPointer<devices::Device>& d : m_devices) {
        if (!d) {
            d = device;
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
        o.markers.count = 0;
        o.samples = o.estimates = o.skipped = o.outOfOrder = o.failed = o.plotDropped = 0;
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
    for (const QPointer<devices::Device>& p : m_devices) {
        devices::Device* d = p.data();
        if (!d) continue;  // never attached, or destroyed since
        const devices::Capabilities caps = d->capabilities();
        if (!loop->wrenchSource && caps.testFlag(devices::Capability::Wrenches))
            loop->wrenchSource = d;
        else if (caps.testFlag(devices::Capability::Configurations))
            loop->configSources[loop->configSourceCount++] = d;
        if (caps.testFlag(devices::Capability::Markers))
            loop->markerSources[loop->markerSourceCount++] = d;
        if (!loop->truthSource && caps.testFlag(devices::Capability::Truth)) loop->truthSource = d;
    }
    if (!loop->wrenchSource) {
        emit errorOccurred(QStringLiteral("estimator: no attached device provides wrench samples"));
        return false;
    }
    // The sensor's range is the device's (a setting, or read from the hardware).
    loop->fullScale = loop->wrenchSource->fullScale();
    try {
        Robot robot;
        WorkerSettings settings;
        {
            std::lock_guard<std::mutex> lock(m_pendingMutex);
            robot = m_robot;
            settings = m_settings;
            if (m_robotChanged) m_savedTare = Wrench{};
            m_robotChanged = false;
            m_pending.store(false);
        }
        loop->engine = std::make_unique<Engine>(robot, settings, loop->fullScale);
        loop->tare = m_savedTare;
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
    try {
        m_thread = std::thread([this] { run(); });
    } catch (const std::system_error& e) {
        m_loop.reset();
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
    m_savedTare = m_loop->tare;
    m_loop.reset();
    emit stateChanged(false);
}

void EstimatorWorker::run() noexcept {
    Loop& loop = *m_loop;
    try {
        while (!m_stop.load(std::memory_order_acquire)) {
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
    QString error = validate(settings);
    if (error.isEmpty() && settings.model != EstimatorModel::Algorithm1) {
        try {
            // The Cosserat options are checked by the workspace that uses them.
            const CosseratWorkspace probe(robot(), cosseratOptionsFor(settings));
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
    m_pending.store(true, std::memory_order_release);
    return true;
}

void EstimatorWorker::requestTare() {
    m_tareRequested.store(true, std::memory_order_release);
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

}  // namespace ctr::pipeline
