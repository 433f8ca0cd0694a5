#include "ctr/devices/fake_drive_device.h"

#include <QStringList>

#include <algorithm>
#include <cmath>
#include <limits>

namespace ctr::devices {

namespace {

const char* kKind = "fakedrive";

double valueOf(const Configuration& q, const Dof& dof) {
    const auto i = static_cast<std::size_t>(dof.tube - 1);
    return dof.isRotation() ? q.alpha[i] : q.beta[i];
}

double& valueOf(Configuration& q, const Dof& dof) {
    const auto i = static_cast<std::size_t>(dof.tube - 1);
    return dof.isRotation() ? q.alpha[i] : q.beta[i];
}

/// The DOFs of a `dofs` setting, or the reason it is refused.
std::string parseDofList(const QString& text, QList<Dof>& out) {
    out.clear();
    if (text.isEmpty()) {
        for (int tube = 1; tube <= kMaxTubes; ++tube) {
            out.push_back(Dof{Dof::Kind::Alpha, tube});
            out.push_back(Dof{Dof::Kind::Beta, tube});
        }
        return {};
    }
    for (const QString& item : text.split(QLatin1Char(','))) {
        const std::optional<Dof> dof = parseDof(item.toStdString());
        if (!dof)
            return "'" + item.left(40).toStdString() +
                   "' is not a DOF name (alpha_<i> or beta_<i>, i = 1..8)";
        if (out.contains(*dof)) return dof->name() + " is given twice";
        out.push_back(*dof);
    }
    std::sort(out.begin(), out.end(),
              [](const Dof& a, const Dof& b) { return a.order() < b.order(); });
    return {};
}

QList<Dof> dofsOfSetting(const QString& text) {
    QList<Dof> dofs;
    parseDofList(text, dofs);  // checked by the schema before
    return dofs;
}

QueueCapacities queuesFor(const FakeDriveSettings& s) {
    QueueCapacities q;
    q.wrenches = 2;  // streams it does not have stay tiny
    q.configurations = s.queueCapacity;
    q.markers = 2;
    return q;
}

}  // namespace

const SettingsSchema& fakeDriveSettingsSchema() {
    using S = SettingSpec;
    const FakeDriveSettings d;
    QList<SettingSpec> specs{
        S::real(QStringLiteral("rate_hz"), QStringLiteral("Hz"), 1, 10000, d.rateHz,
                QStringLiteral("actual-position reports per second")),
        S::integer(QStringLiteral("tubes"), {}, 1, kMaxTubes, d.tubes,
                   QStringLiteral("tubes until the rig's robot gives their number")),
        S::text(QStringLiteral("dofs"), d.dofs,
                QStringLiteral("the DOFs it moves, e.g. alpha_1,alpha_2; empty: all"))
            .checkedBy([](const QString& text) {
                QList<Dof> dofs;
                return parseDofList(text, dofs);
            }),
        S::real(QStringLiteral("max_speed_rad_s"), QStringLiteral("rad/s"), 1e-9, 1000,
                d.maxSpeedRadS, QStringLiteral("speed of each rotation (the rig may lower it)")),
        S::real(QStringLiteral("max_speed_m_s"), QStringLiteral("m/s"), 1e-9, 10, d.maxSpeedMS,
                QStringLiteral("speed of each translation (the rig may lower it)")),
        S::real(QStringLiteral("alarm_after_s"), QStringLiteral("s"), 0, 1e6, d.alarmAfterS,
                QStringLiteral("goes into alarm (ALARM:1) this long after start; 0: never")),
        S::integer(QStringLiteral("queue_capacity"), QStringLiteral("samples"), 16, 65536,
                   static_cast<double>(d.queueCapacity),
                   QStringLiteral("configuration queue size")),
    };
    specs += fakeFaultSettingSpecs();
    static const SettingsSchema schema(QString::fromLatin1(kKind), specs);
    return schema;
}

FakeDriveSettings FakeDriveSettings::fromJson(const QJsonObject& json) {
    const QJsonObject j = fakeDriveSettingsSchema().validate(json);
    FakeDriveSettings s;
    s.rateHz = j.value(QStringLiteral("rate_hz")).toDouble();
    s.tubes = j.value(QStringLiteral("tubes")).toInt();
    s.dofs = j.value(QStringLiteral("dofs")).toString();
    s.maxSpeedRadS = j.value(QStringLiteral("max_speed_rad_s")).toDouble();
    s.maxSpeedMS = j.value(QStringLiteral("max_speed_m_s")).toDouble();
    s.alarmAfterS = j.value(QStringLiteral("alarm_after_s")).toDouble();
    s.queueCapacity =
        static_cast<std::size_t>(j.value(QStringLiteral("queue_capacity")).toInteger());
    s.faults = FakeFaultSettings::fromJson(j);
    return s;
}

QJsonObject FakeDriveSettings::toJson() const {
    QJsonObject j;
    j.insert(QStringLiteral("rate_hz"), rateHz);
    j.insert(QStringLiteral("tubes"), tubes);
    j.insert(QStringLiteral("dofs"), dofs);
    j.insert(QStringLiteral("max_speed_rad_s"), maxSpeedRadS);
    j.insert(QStringLiteral("max_speed_m_s"), maxSpeedMS);
    j.insert(QStringLiteral("alarm_after_s"), alarmAfterS);
    j.insert(QStringLiteral("queue_capacity"), static_cast<qint64>(queueCapacity));
    faults.toJson(j);
    return j;
}

QList<Dof> FakeDriveSettings::mappedDofs(int tubeCount) const {
    QList<Dof> out;
    for (const Dof& dof : dofsOfSetting(dofs))
        if (dof.tube <= tubeCount) out.push_back(dof);
    return out;
}

FakeDriveDevice::FakeDriveDevice(const FakeDriveSettings& settings, QObject* parent)
    : FakeDevice(settings.faults, QStringLiteral("fakedrive"), settings.tubes, queuesFor(settings), parent),
      m_settings(FakeDriveSettings::fromJson(settings.toJson())),  // held to the schema
      m_dofSetting(dofsOfSetting(settings.dofs)) {
    m_q = Configuration::home(tubeCount());
}

FakeDriveDevice::~FakeDriveDevice() {
    stop();
}

QList<Dof> FakeDriveDevice::mappedDofs() const {
    const int tubes = tubeCount();
    QList<Dof> out;
    for (const Dof& dof : m_dofSetting)
        if (dof.tube <= tubes) out.push_back(dof);
    return out;
}

double FakeDriveDevice::speedOf(const Dof& dof) const {
    double v = dof.isRotation() ? m_settings.maxSpeedRadS : m_settings.maxSpeedMS;
    if (const std::optional<DofLimits> limits = limitsOf(dof)) v = std::min(v, limits->maxSpeed);
    return v;
}

bool FakeDriveDevice::open(QString& error) {
    FakeDevice::open(error);
    // A restarted drive keeps its position (a robot given meanwhile with another tube count
    // starts at home).
    if (m_q.tubeCount != tubeCount()) m_q = Configuration::home(tubeCount());
    m_motion = Motion{};
    m_alarmed = false;
    clearMailbox();
    setMotionState(MotionState::Idle);
    setCommandedConfiguration(m_q);
    return true;
}

Configuration FakeDriveDevice::positionAt(std::int64_t nowNs) const {
    if (!m_motion.active || m_motion.held) return m_q;
    const std::int64_t elapsed = nowNs - m_motion.startNs;
    if (elapsed >= m_motion.durationNs) return m_motion.to;
    const double f = static_cast<double>(elapsed) / static_cast<double>(m_motion.durationNs);
    Configuration q = m_motion.from;
    for (int i = 0; i < q.tubeCount; ++i) {
        const auto k = static_cast<std::size_t>(i);
        q.alpha[k] += (m_motion.to.alpha[k] - m_motion.from.alpha[k]) * f;
        q.beta[k] += (m_motion.to.beta[k] - m_motion.from.beta[k]) * f;
    }
    return q;
}

void FakeDriveDevice::plan(const Configuration& target, std::int64_t nowNs) {
    const Configuration from = positionAt(nowNs);
    Configuration to = from;  // DOFs it does not map stay where they are
    double seconds = 0;
    for (const Dof& dof : mappedDofs()) {
        valueOf(to, dof) = valueOf(target, dof);
        seconds = std::max(seconds, std::abs(valueOf(to, dof) - valueOf(from, dof)) / speedOf(dof));
    }
    m_q = from;
    m_motion.active = true;
    m_motion.held = false;
    m_motion.from = from;
    m_motion.to = to;
    m_motion.startNs = nowNs;
    // Rounded up: no DOF ever exceeds its speed.
    m_motion.durationNs = static_cast<std::int64_t>(std::ceil(seconds * 1e9));
}

void FakeDriveDevice::haltAt(std::int64_t nowNs) {
    m_q = positionAt(nowNs);
    m_motion.active = false;
    m_motion.held = false;
}

void FakeDriveDevice::apply(const Command& c, std::int64_t nowNs) {
    switch (c.kind) {
        case CommandKind::Move:
            if (motionState() == MotionState::Alarm) {
                // The alarm came after the base class's check.
                cancelSetpoint(c.id, QStringLiteral("drive in alarm"));
                return;
            }
            plan(c.target, nowNs);
            m_motion.id = c.id;
            m_motion.homing = false;
            setMotionState(MotionState::Moving);
            return;
        case CommandKind::Home:
            plan(c.target, nowNs);
            m_motion.id = c.id;
            m_motion.homing = true;
            setMotionState(MotionState::Homing);
            return;
        case CommandKind::Hold:
            if (m_motion.active && !m_motion.held) {
                m_q = positionAt(nowNs);
                m_motion.held = true;
                setMotionState(MotionState::Holding);
            }
            return;
        case CommandKind::Resume:
            if (m_motion.active && m_motion.held) {
                const Motion held = m_motion;
                plan(held.to, nowNs);
                m_motion.id = held.id;
                m_motion.homing = held.homing;
                setMotionState(held.homing ? MotionState::Homing : MotionState::Moving);
            }
            return;
        case CommandKind::Stop:
        case CommandKind::Reset:
            haltAt(nowNs);
            setCommandedConfiguration(m_q);
            if (motionState() != MotionState::Alarm) setMotionState(MotionState::Idle);
            return;
        case CommandKind::Unlock:
            if (motionState() == MotionState::Alarm) setMotionState(MotionState::Idle);
            return;
    }
}

void FakeDriveDevice::take(std::int64_t nowNs) {
    Command c;
    while (takeCommand(c)) apply(c, nowNs);
}

void FakeDriveDevice::publish(std::int64_t nowNs) {
    const FakeFault fault = m_faults.faultAt(nowNs);
    if (fault == FakeFault::Silent) return;
    ConfigurationSample s;
    s.t = sampleTimeS(nowNs);
    s.hostNs = nowNs;  // the instant the position is computed for
    s.q = positionAt(nowNs);
    pushWithFault(
        fault, s, configurations().capacity(),
        [this](const ConfigurationSample& c) { reportActual(c); },
        [this](ConfigurationSample& c, bool odd) {
            const double bad = odd ? std::numeric_limits<double>::quiet_NaN()
                                   : std::numeric_limits<double>::infinity();
            // Every DOF (mappedDofs() would allocate a list per sample).
            for (int i = 0; i < c.q.tubeCount; ++i) {
                c.q.alpha[static_cast<std::size_t>(i)] = bad;
                c.q.beta[static_cast<std::size_t>(i)] = bad;
            }
            // Pushed as it arrived; actualConfiguration() keeps the last valid report.
            pushConfiguration(c);
        });
}

void FakeDriveDevice::linkDown(std::int64_t nowNs) {
    haltAt(nowNs);
    setCommandedConfiguration(m_q);
    if (motionState() != MotionState::Alarm) setMotionState(MotionState::Idle);
    // The state Reconnecting that follows cancels the set-point in progress.
}

void FakeDriveDevice::linkUp() {
    clearMailbox();  // nothing reaches a drive whose link is down
}

void FakeDriveDevice::period(std::int64_t now) {
    if (m_settings.alarmAfterS > 0 && !m_alarmed &&
        m_faults.elapsedS(now) >= m_settings.alarmAfterS) {
        m_alarmed = true;
        haltAt(now);
        setCommandedConfiguration(m_q);
        // The message first, so that whoever learns of the alarm can read why (lastError()).
        reportError(QStringLiteral("fakedrive: ALARM:1 (hard limit; alarm_after_s = %1 s): "
                                   "unlock or home")
                        .arg(m_settings.alarmAfterS),
                    DeviceState::Running);
        setMotionState(MotionState::Alarm);  // cancels the set-point in progress
    }
    take(now);
    SetpointId reached = 0;
    if (m_motion.active && !m_motion.held && now - m_motion.startNs >= m_motion.durationNs) {
        m_q = m_motion.to;
        reached = m_motion.id;
        m_motion.active = false;
        setMotionState(MotionState::Idle);
    }
    publish(now);
    if (reached != 0 && m_faults.faultAt(now) != FakeFault::Silent) reportReached(reached);
}

SettingsSchema FakeDriveFactory::settingsSchema() const {
    return fakeDriveSettingsSchema();
}

QStringList FakeDriveFactory::uriSchemes() const {
    return {QStringLiteral("fakedrive")};
}

Presence FakeDriveFactory::probe(const QJsonObject& settings) const {
    FakeDriveSettings::fromJson(settings);  // throws for settings create() refuses
    return Presence::Yes;
}

Device* FakeDriveFactory::create(const QJsonObject& settings, QObject* parent) const {
    return new FakeDriveDevice(FakeDriveSettings::fromJson(settings), parent);
}

}  // namespace ctr::devices
