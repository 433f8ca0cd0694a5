#include "ctr/devices/simulator_device.h"

#include <QJsonValue>
#include <QStringList>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <thread>

#include "ctr/configuration.h"
#include "ctr/snapshot.h"

namespace ctr::devices {

namespace detail {
// The bundled robot file's text, compiled in by CMake (devices/CMakeLists.txt).
extern const char* const kBundledRobotJson;
}  // namespace detail

namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

constexpr double kTruthSpacing = 1e-3;  // m: the truth centreline every 1 mm
constexpr double kTruthRateHz = 100.0;  // simulated time; the estimator reads it at ~60 Hz
// Realtime pacing: wake at most every 0.5 ms (bursts of 4 samples at 8 kHz: the cost of a wake
// is paid per burst, and 0.5 ms is below what a display or a 1 kHz consumer can tell), never
// sleep more than 5 ms at a time (stop and setpoints stay responsive at low rates), push at most
// 256 samples per burst before looking at commands again.
constexpr auto kBurstPeriod = 500us;
constexpr auto kMaxSleep = 5ms;
constexpr int kMaxBurst = 256;
constexpr auto kResync = 500ms;
// AsFastAsPossible: how long to wait for the consumer when the queue is full.
constexpr auto kFullWait = 20us;

const char* kKind = "simulator";

[[noreturn]] void fail(const QString& field, const QString& reason) {
    throw DeviceFactory::SettingsError(kKind, field.toStdString(), reason.toStdString());
}

double number(const QJsonObject& json, const QString& key, double fallback, double lo, double hi) {
    const QJsonValue v = json.value(key);
    if (v.isUndefined()) return fallback;
    if (!v.isDouble()) fail(key, QStringLiteral("must be a number"));
    const double x = v.toDouble();
    if (!std::isfinite(x) || x < lo || x > hi)
        fail(key, QStringLiteral("must be in %1..%2, got %3").arg(lo).arg(hi).arg(x));
    return x;
}

std::int64_t integer(const QJsonObject& json, const QString& key, std::int64_t fallback, double lo,
                     double hi) {
    const double x = number(json, key, static_cast<double>(fallback), lo, hi);
    if (x != std::floor(x)) fail(key, QStringLiteral("must be a whole number, got %1").arg(x));
    return static_cast<std::int64_t>(x);
}

QString text(const QJsonObject& json, const QString& key, const QString& fallback) {
    const QJsonValue v = json.value(key);
    if (v.isUndefined()) return fallback;
    if (!v.isString()) fail(key, QStringLiteral("must be a string"));
    return v.toString();
}

bool boolean(const QJsonObject& json, const QString& key, bool fallback) {
    const QJsonValue v = json.value(key);
    if (v.isUndefined()) return fallback;
    if (!v.isBool()) fail(key, QStringLiteral("must be true or false"));
    return v.toBool();
}

void validate(const SimulatorSettings& s) {
    auto range = [](const char* field, double x, double lo, double hi) {
        if (!(std::isfinite(x) && x >= lo && x <= hi))
            fail(QString::fromLatin1(field),
                 QStringLiteral("must be in %1..%2, got %3").arg(lo).arg(hi).arg(x));
    };
    range("sampleRateHz", s.sampleRateHz, 1, 8000);
    range("markerRateHz", s.markerRateHz, 0, 1000);
    range("tipMassKg", s.tipMassKg, 0, 1);
    range("fullScaleForceN", s.fullScale.force, 0.01, 1e5);
    range("fullScaleMomentNm", s.fullScale.moment, 0.0001, 1e4);
    range("maxSamples", static_cast<double>(s.maxSamples), 0, 9.0e15);
    range("queueCapacity", static_cast<double>(s.queues.wrenches), 16, 4194304);
}

bool sameConfiguration(const Configuration& a, const Configuration& b) {
    if (a.tubeCount != b.tubeCount) return false;
    for (int i = 0; i < a.tubeCount; ++i)
        if (a.alpha[i] != b.alpha[i] || a.beta[i] != b.beta[i]) return false;
    return true;
}

Capabilities capabilitiesFor(const SimulatorSettings& s) {
    Capabilities c = Capability::Wrenches | Capability::Configurations |
                     Capability::ConfigurationSetpoint | Capability::Truth;
    if (s.markerRateHz > 0) c |= Capability::Markers;
    return c;
}

Clock::duration seconds(double s) {
    return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

}  // namespace

SimulatorSettings SimulatorSettings::fromJson(const QJsonObject& json) {
    static const QStringList known = {
        QStringLiteral("robot"),        QStringLiteral("robotJson"),
        QStringLiteral("sampleRateHz"), QStringLiteral("realisticNoise"),
        QStringLiteral("seed"),         QStringLiteral("pacing"),
        QStringLiteral("markerRateHz"), QStringLiteral("script"),
        QStringLiteral("tipMassKg"),    QStringLiteral("maxSamples"),
        QStringLiteral("queueCapacity"), QStringLiteral("fullScaleForceN"),
        QStringLiteral("fullScaleMomentNm")};
    for (auto it = json.begin(); it != json.end(); ++it)
        if (!known.contains(it.key()))
            fail(it.key(), QStringLiteral("unknown setting (known: %1)").arg(known.join(", ")));

    SimulatorSettings s;
    s.robotFile = text(json, QStringLiteral("robot"), {});
    s.robotJson = text(json, QStringLiteral("robotJson"), {});
    if (!s.robotFile.isEmpty() && !s.robotJson.isEmpty())
        fail(QStringLiteral("robotJson"), QStringLiteral("give either robot or robotJson"));
    s.sampleRateHz = number(json, QStringLiteral("sampleRateHz"), s.sampleRateHz, 1, 8000);
    s.realisticNoise = boolean(json, QStringLiteral("realisticNoise"), s.realisticNoise);
    // JSON numbers are doubles: seeds are exact up to 2^53.
    s.seed =
        static_cast<std::uint64_t>(integer(json, QStringLiteral("seed"), 1, 0, 9007199254740992.0));
    const QString pacing = text(json, QStringLiteral("pacing"), QStringLiteral("realtime"));
    if (pacing == QLatin1String("realtime"))
        s.pacing = Pacing::Realtime;
    else if (pacing == QLatin1String("asFastAsPossible"))
        s.pacing = Pacing::AsFastAsPossible;
    else
        fail(
            QStringLiteral("pacing"),
            QStringLiteral("must be \"realtime\" or \"asFastAsPossible\", got \"%1\"").arg(pacing));
    s.markerRateHz = number(json, QStringLiteral("markerRateHz"), s.markerRateHz, 0, 1000);
    const QString script = text(json, QStringLiteral("script"), QStringLiteral("constant"));
    if (script == QLatin1String("constant"))
        s.script = SimulatorScriptKind::Constant;
    else if (script == QLatin1String("paperSweep"))
        s.script = SimulatorScriptKind::PaperSweep;
    else
        fail(QStringLiteral("script"),
             QStringLiteral("must be \"constant\" or \"paperSweep\", got \"%1\"").arg(script));
    s.tipMassKg = number(json, QStringLiteral("tipMassKg"), s.tipMassKg, 0, 1);
    s.fullScale.force =
        number(json, QStringLiteral("fullScaleForceN"), s.fullScale.force, 0.01, 1e5);
    s.fullScale.moment =
        number(json, QStringLiteral("fullScaleMomentNm"), s.fullScale.moment, 0.0001, 1e4);
    s.maxSamples = integer(json, QStringLiteral("maxSamples"), 0, 0, 9.0e15);
    s.queues.wrenches = static_cast<std::size_t>(
        integer(json, QStringLiteral("queueCapacity"), static_cast<std::int64_t>(s.queues.wrenches),
                16, 4194304));
    return s;
}

QJsonObject SimulatorSettings::toJson() const {
    QJsonObject j;
    if (!robotFile.isEmpty()) j.insert(QStringLiteral("robot"), robotFile);
    if (!robotJson.isEmpty()) j.insert(QStringLiteral("robotJson"), robotJson);
    j.insert(QStringLiteral("sampleRateHz"), sampleRateHz);
    j.insert(QStringLiteral("realisticNoise"), realisticNoise);
    j.insert(QStringLiteral("seed"), static_cast<double>(seed));
    j.insert(QStringLiteral("pacing"), pacing == Pacing::Realtime
                                           ? QStringLiteral("realtime")
                                           : QStringLiteral("asFastAsPossible"));
    j.insert(QStringLiteral("markerRateHz"), markerRateHz);
    j.insert(QStringLiteral("script"), script == SimulatorScriptKind::Constant
                                           ? QStringLiteral("constant")
                                           : QStringLiteral("paperSweep"));
    j.insert(QStringLiteral("tipMassKg"), tipMassKg);
    j.insert(QStringLiteral("fullScaleForceN"), fullScale.force);
    j.insert(QStringLiteral("fullScaleMomentNm"), fullScale.moment);
    j.insert(QStringLiteral("maxSamples"), static_cast<double>(maxSamples));
    j.insert(QStringLiteral("queueCapacity"), static_cast<double>(queues.wrenches));
    return j;
}

Robot bundledRobot() {
    return parseRobotJson(detail::kBundledRobotJson, "bundled robot-paper-two-tube.json");
}

Robot robotFromSettings(const SimulatorSettings& settings) {
    try {
        if (!settings.robotJson.isEmpty())
            return parseRobotJson(settings.robotJson.toStdString(), "simulator settings robotJson");
        if (!settings.robotFile.isEmpty()) return loadRobotFile(settings.robotFile.toStdString());
        return bundledRobot();
    } catch (const RobotError& e) {
        throw DeviceFactory::SettingsError(
            kKind, settings.robotJson.isEmpty() ? "robot" : "robotJson", e.what());
    }
}

SimulatorDevice::SimulatorDevice(const Robot& robot, const SimulatorSettings& settings,
                                 QObject* parent)
    : Device(capabilitiesFor(settings), settings.queues, parent),
      m_robot(robot),
      m_settings(settings) {
    validate(m_settings);
    validateRobot(m_robot, "simulator robot");
    m_options = m_settings.realisticNoise ? realisticSensorOptions() : SimulatorOptions{};
    m_options.sampleRateHz = m_settings.sampleRateHz;
    m_options.seed = m_settings.seed;
    m_command.q = Configuration::home(m_robot.tubeCount());
    m_command.tipForce_W = m_settings.tipMassKg * m_robot.gravity_W;
    m_published = m_command.q;
    // The truth's buffers hold the longest possible centreline (the tip arc length is at most
    // the innermost tube's length, beta <= 0), so resampling never grows them.
    double longest = 0;
    for (const Tube& t : m_robot.tubes) longest = std::max(longest, t.length());
    const int points = static_cast<int>(std::ceil(longest / kTruthSpacing)) + 3;
    reserveBackbone(m_truthBack, points);
    reserveBackbone(m_truthFront, points);
}

SimulatorDevice::~SimulatorDevice() {
    stop();
}

bool SimulatorDevice::setConfigurationSetpoint(const Configuration& q) {
    const ConfigCheck check = checkConfiguration(m_robot, q);
    if (!check.ok()) {
        emit errorOccurred(QStringLiteral("simulator: setpoint rejected: ") +
                           QString::fromStdString(describe(check, m_robot, q)));
        return false;
    }
    std::lock_guard<std::mutex> lock(m_commandMutex);
    m_command.q = q;
    m_commandPending.store(true, std::memory_order_release);
    return true;
}

bool SimulatorDevice::setTipMass(double kg) {
    if (!(std::isfinite(kg) && kg >= 0 && kg <= 1)) {
        emit errorOccurred(
            QStringLiteral("simulator: tip mass must be in 0..1 kg, got %1").arg(kg));
        return false;
    }
    std::lock_guard<std::mutex> lock(m_commandMutex);
    m_command.tipForce_W = kg * m_robot.gravity_W;
    m_commandPending.store(true, std::memory_order_release);
    return true;
}

bool SimulatorDevice::latestTruth(Backbone& out) {
    std::lock_guard<std::mutex> lock(m_truthMutex);
    if (!m_truthValid) return false;
    copyBackbone(m_truthFront, out);
    return true;
}

Configuration SimulatorDevice::commandedConfiguration() const {
    std::lock_guard<std::mutex> lock(m_commandMutex);
    return m_command.q;
}

bool SimulatorDevice::open(QString& error) {
    m_publishPending = true;  // a restart reports the configuration again
    if (m_sim) return true;   // restarting: simulated time goes on where it stopped
    Command command;
    bool commanded = false;
    {
        std::lock_guard<std::mutex> lock(m_commandMutex);
        command = m_command;
        commanded = m_commandPending.exchange(false);
    }
    try {
        // A setpoint given before the first start wins over the scripted sweep.
        rebuild(command, m_settings.script == SimulatorScriptKind::PaperSweep && !commanded);
    } catch (const std::exception& e) {
        error = QString::fromUtf8(e.what());
        return false;
    }
    return true;
}

void SimulatorDevice::rebuild(const Command& command, bool scripted) {
    SimulationScript script = scripted ? SimulationScript::paperSweep(m_robot)
                                       : SimulationScript::constant(command.q, command.tipForce_W);
    SimulatorOptions options = m_options;
    // A new noise stream per rebuild: the same seed again would repeat the noise after every
    // setpoint, which a filter test would notice.
    options.seed = m_options.seed + m_rebuilds++;
    m_sim = std::make_unique<RobotSimulator>(m_robot, std::move(script), options);
    m_scripted = scripted;
    const Configuration q = scripted ? m_sim->configurationAt(0.0) : command.q;
    if (!sameConfiguration(q, m_published) || m_configSeq == 0) m_publishPending = true;
    m_published = q;
    m_modelFailed = false;
}

void SimulatorDevice::takeCommand() {
    if (!m_commandPending.load(std::memory_order_acquire)) return;
    Command command;
    {
        std::lock_guard<std::mutex> lock(m_commandMutex);
        command = m_command;
        m_commandPending.store(false, std::memory_order_relaxed);
    }
    try {
        rebuild(command, false);
    } catch (const std::exception& e) {
        m_modelFailed = true;
        reportError(QStringLiteral("simulator: cannot apply the setpoint: ") +
                    QString::fromUtf8(e.what()));
    }
}

void SimulatorDevice::updateTruth(double tLocal) {
    SimulatedTruth truth;
    if (!m_sim->truthAt(tLocal, truth) || !truth.solution) return;
    resampleCentreline(*truth.solution, kTruthSpacing, m_truthBack);
    std::lock_guard<std::mutex> lock(m_truthMutex);
    std::swap(m_truthBack, m_truthFront);
    m_truthValid = true;
}

bool SimulatorDevice::produceOne(bool waitWhenFull) {
    WrenchSample s;
    if (!m_sim->nextWrench(s)) {
        m_modelFailed = true;
        reportError(QStringLiteral("simulator: the forward model did not converge (%1); waiting "
                                   "for a new setpoint")
                        .arg(QString::fromLatin1(toString(m_sim->lastStatus()))));
        return false;
    }
    const double tLocal = s.t;  // the RobotSimulator's own clock (restarts at each rebuild)
    s.sequence = m_k;
    s.t = static_cast<double>(m_k) / m_settings.sampleRateHz;

    if (m_scripted) {
        const Configuration q = m_sim->configurationAt(tLocal);
        if (!sameConfiguration(q, m_published)) {
            m_published = q;
            m_publishPending = true;
        }
    }
    if (m_publishPending) {
        // Before the wrench sample it applies to, stamped with that sample's time: a consumer
        // applies it to every wrench sample with t >= its t.
        ConfigurationSample c;
        c.sequence = m_configSeq++;
        c.t = s.t;
        c.q = m_published;
        pushConfiguration(c);
        m_publishPending = false;
    }

    if (waitWhenFull) {
        while (!wrenches().tryPush(s))
            if (!sleepUnlessStopped(kFullWait)) return false;
    } else {
        pushWrench(s);
    }
    ++m_k;

    // Frames due at tick / rate, counted in ticks so that they land on the wrench sample of
    // that time (summing 0.01 s steps would drift past it); half a sample period absorbs the
    // rounding of k / sampleRateHz.
    const double halfPeriod = 0.5 / m_settings.sampleRateHz;
    auto nextTick = [&](std::int64_t tick, double rateHz) {
        return std::max(tick + 1, static_cast<std::int64_t>(std::floor(s.t * rateHz)) + 1);
    };
    if (s.t + halfPeriod >= static_cast<double>(m_truthTick) / kTruthRateHz) {
        updateTruth(tLocal);
        m_truthTick = nextTick(m_truthTick, kTruthRateHz);
    }
    const double markerRate = m_settings.markerRateHz;
    if (markerRate > 0 && s.t + halfPeriod >= static_cast<double>(m_markerTick) / markerRate) {
        if (m_sim->markersAt(tLocal, m_frame)) {
            m_frame.sequence = m_markerSeq++;
            m_frame.t = s.t;
            pushMarkers(m_frame);
        }
        m_markerTick = nextTick(m_markerTick, markerRate);
    }
    return true;
}

void SimulatorDevice::run() {
    const double rate = m_settings.sampleRateHz;
    Clock::time_point anchor = Clock::now();
    std::int64_t kAnchor = m_k;
    auto dueOf = [&](std::int64_t k) {
        return anchor + seconds(static_cast<double>(k - kAnchor) / rate);
    };
    while (!stopRequested()) {
        takeCommand();
        if (m_modelFailed || (m_settings.maxSamples > 0 && m_k >= m_settings.maxSamples)) {
            // Nothing to produce until a new setpoint (or ever, after maxSamples).
            sleepUnlessStopped(kMaxSleep);
            anchor = Clock::now();
            kAnchor = m_k;
            continue;
        }
        if (m_settings.pacing == Pacing::AsFastAsPossible) {
            produceOne(true);
            continue;
        }
        const Clock::time_point now = Clock::now();
        Clock::time_point due = dueOf(m_k);
        if (due > now) {
            const Clock::time_point wake =
                std::min(std::max(due, now + kBurstPeriod), now + kMaxSleep);
            sleepUnlessStopped(wake - now);
            continue;
        }
        if (now - due > kResync) {
            anchor = now;
            kAnchor = m_k;
            due = now;
        }
        for (int burst = 0; burst < kMaxBurst && due <= now; ++burst) {
            if (!produceOne(false)) break;
            due = dueOf(m_k);
        }
    }
}

Device* SimulatorFactory::create(const QJsonObject& json, QObject* parent) const {
    const SimulatorSettings settings = SimulatorSettings::fromJson(json);
    const Robot robot = robotFromSettings(settings);
    try {
        return new SimulatorDevice(robot, settings, parent);
    } catch (const RobotError& e) {
        throw SettingsError(kKind, "robot", e.what());
    }
}

}  // namespace ctr::devices
