#include "ctr/devices/drive.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "detail/number_text.h"

namespace ctr::devices {

namespace {

QString dofName(const Dof& dof) {
    return QString::fromStdString(dof.name());
}

QString unitOf(const Dof& dof) {
    return dof.isRotation() ? QStringLiteral("rad") : QStringLiteral("m");
}

/// The shortest text that reads back to v (NaN and infinity as "nan", "inf", "-inf").
QString number(double v) {
    return QString::fromStdString(detail::formatReadable(v));
}

double& valueOf(Configuration& q, const Dof& dof) {
    const auto i = static_cast<std::size_t>(dof.tube - 1);
    return dof.isRotation() ? q.alpha[i] : q.beta[i];
}

double valueOf(const Configuration& q, const Dof& dof) {
    const auto i = static_cast<std::size_t>(dof.tube - 1);
    return dof.isRotation() ? q.alpha[i] : q.beta[i];
}

}  // namespace

const char* toString(MotionState state) {
    switch (state) {
        case MotionState::Idle:
            return "idle";
        case MotionState::Moving:
            return "moving";
        case MotionState::Homing:
            return "homing";
        case MotionState::Holding:
            return "holding";
        case MotionState::Alarm:
            return "alarm";
    }
    return "unknown";
}

DriveDevice::DriveDevice(int tubes, const QueueCapacities& capacities, QObject* parent)
    : Device(Capability::Configurations | Capability::ConfigurationSetpoint, capacities, parent),
      m_tubeCount(tubes) {
    if (tubes < 1 || tubes > kMaxTubes)
        throw std::invalid_argument("DriveDevice: tube count must be in 1.." +
                                    std::to_string(kMaxTubes));
    m_commanded = Configuration::home(tubes);
    // A device that stops, fails or loses its link will not report the set-point reached.
    // Direct: stateChanged may come from the device thread; cancelActive() is thread-safe.
    connect(
        this, &Device::stateChanged, this,
        [this](DeviceState state) {
            if (state == DeviceState::Stopped)
                cancelActive(QStringLiteral("device stopped"));
            else if (state == DeviceState::Error)
                cancelActive(QStringLiteral("device error"));
            else if (state == DeviceState::Reconnecting)
                cancelActive(QStringLiteral("device reconnecting"));
        },
        Qt::DirectConnection);
}

DriveDevice::~DriveDevice() = default;

void DriveDevice::setRobot(const Robot& robot) {
    std::lock_guard<std::mutex> lock(m_rulesMutex);
    m_robot = robot;
    const int tubes = robot.tubeCount();
    if (tubes != m_tubeCount.load()) m_commanded = Configuration::home(tubes);
    m_tubeCount.store(tubes, std::memory_order_release);
}

bool DriveDevice::hasRobot() const {
    std::lock_guard<std::mutex> lock(m_rulesMutex);
    return m_robot.has_value();
}

void DriveDevice::setDriveLimits(const QList<DofLimits>& limits) {
    std::lock_guard<std::mutex> lock(m_rulesMutex);
    m_limits = limits;
}

QList<DofLimits> DriveDevice::driveLimits() const {
    std::lock_guard<std::mutex> lock(m_rulesMutex);
    return m_limits;
}

std::optional<DofLimits> DriveDevice::limitsOf(const Dof& dof) const {
    std::lock_guard<std::mutex> lock(m_rulesMutex);
    for (const DofLimits& l : m_limits)
        if (l.dof == dof) return l;
    return std::nullopt;
}

bool DriveDevice::maps(const Dof& dof) const {
    return mappedDofs().contains(dof);
}

Configuration DriveDevice::commandedConfiguration() const {
    std::lock_guard<std::mutex> lock(m_rulesMutex);
    return m_commanded;
}

std::optional<ConfigurationSample> DriveDevice::actualConfiguration() const {
    std::lock_guard<std::mutex> lock(m_actualMutex);
    if (!m_haveActual) return std::nullopt;
    return m_actual;
}

Configuration DriveDevice::effectiveTarget(const Configuration& q) const {
    Configuration target = commandedConfiguration();
    const int tubes = tubeCount();
    if (target.tubeCount != tubes) target = Configuration::home(tubes);
    for (const Dof& dof : mappedDofs())
        if (dof.tube <= tubes && dof.tube <= q.tubeCount) valueOf(target, dof) = valueOf(q, dof);
    return target;
}

QString DriveDevice::checkState(Command command) const {
    if (state() != DeviceState::Running) {
        return QStringLiteral("drive is %1, not running")
            .arg(QString::fromLatin1(ctr::devices::toString(state())));
    }
    const MotionState motion = motionState();
    switch (motion) {
        case MotionState::Idle:
            return {};
        case MotionState::Moving:
            if (command == Command::Home)
                return QStringLiteral("drive is moving: stopMotion() first, then home");
            return {};
        case MotionState::Alarm:
            if (command == Command::Home) return {};
            return QStringLiteral(
                "drive in alarm: no set-point is accepted until unlock() or "
                "home()");
        case MotionState::Homing:
            return QStringLiteral("drive is homing: wait until it is done");
        case MotionState::Holding:
            return QStringLiteral("drive is holding: resume() or stopMotion() first");
    }
    return QStringLiteral("drive in an unknown motion state");
}

QString DriveDevice::checkTarget(const Configuration& target) const {
    const QList<Dof> mapped = mappedDofs();
    for (const Dof& dof : mapped) {
        if (dof.tube > target.tubeCount) continue;
        const double v = valueOf(target, dof);
        if (!std::isfinite(v))
            return QStringLiteral("%1: %2 is not finite").arg(dofName(dof), number(v));
    }
    std::lock_guard<std::mutex> lock(m_rulesMutex);
    for (const Dof& dof : mapped) {
        if (dof.tube > target.tubeCount) continue;
        for (const DofLimits& l : m_limits) {
            if (!(l.dof == dof)) continue;
            const double v = valueOf(target, dof);
            if (v < l.min || v > l.max) {
                return QStringLiteral("%1: %2 %3 is outside the rig's drive limits %4..%5 %3")
                    .arg(dofName(dof), number(v), unitOf(dof), number(l.min), number(l.max));
            }
        }
    }
    if (m_robot) {
        const ConfigCheck check = checkConfiguration(*m_robot, target);
        if (!check.ok()) return QString::fromStdString(describe(check, *m_robot, target));
        return {};
    }
    // No robot: the rules that need no tube lengths (CONVENTIONS.md).
    for (int i = 0; i < target.tubeCount; ++i) {
        const auto k = static_cast<std::size_t>(i);
        if (!std::isfinite(target.alpha[k]) || !std::isfinite(target.beta[k]))
            return QStringLiteral("tube %1: alpha or beta is not finite").arg(i + 1);
        if (target.beta[k] > 0) {
            return QStringLiteral("tube %1: beta = %2 m > 0 (beta <= 0: 0 is fully extended)")
                .arg(i + 1)
                .arg(number(target.beta[k]));
        }
        if (i + 1 < target.tubeCount && target.beta[k] > target.beta[k + 1]) {
            return QStringLiteral(
                       "tube %1: beta = %2 m > beta_%3 = %4 m (an inner tube must not "
                       "start in front of its outer tube)")
                .arg(i + 1)
                .arg(number(target.beta[k]))
                .arg(i + 2)
                .arg(number(target.beta[k + 1]));
        }
    }
    return {};
}

QString DriveDevice::checkSetpoint(const Configuration& q) const {
    QString reason = checkState(Command::Move);
    if (!reason.isEmpty()) return reason;
    if (q.tubeCount != tubeCount()) {
        return QStringLiteral("the set-point has %1 tubes, the drive %2")
            .arg(q.tubeCount)
            .arg(tubeCount());
    }
    return checkTarget(effectiveTarget(q));
}

SetpointId DriveDevice::submit(Command command, const Configuration& target, const Dof* dof,
                               double delta, QString reason) {
    const SetpointId id = m_nextId.fetch_add(1, std::memory_order_relaxed);
    if (!reason.isEmpty()) {
        emit setpointRejected(id, reason);
        return id;
    }
    // Active (and commanded) before the hardware has it: a device thread that reaches the
    // target at once finds it active. Undone if the hardware refuses it.
    const SetpointId previous = m_active.exchange(id, std::memory_order_acq_rel);
    Configuration before;
    {
        std::lock_guard<std::mutex> lock(m_rulesMutex);
        before = m_commanded;
        m_commanded = target;
    }
    {
        try {
            switch (command) {
                case Command::Move:
                    reason = doMoveTo(id, target);
                    break;
                case Command::Jog:
                    reason = doJog(id, *dof, delta, target);
                    break;
                case Command::Home:
                    reason = doHome(id);
                    break;
            }
        } catch (const std::exception& e) {
            reason = QString::fromUtf8(e.what());
            if (reason.isEmpty()) reason = QStringLiteral("the drive failed");
        }
    }
    if (!reason.isEmpty()) {
        // The previous set-point (if any) goes on as if this one had never been given.
        SetpointId expected = id;
        m_active.compare_exchange_strong(expected, previous, std::memory_order_acq_rel);
        {
            std::lock_guard<std::mutex> lock(m_rulesMutex);
            m_commanded = before;
        }
        emit setpointRejected(id, reason);
        return id;
    }
    if (previous != 0)
        emit setpointCancelled(previous, QStringLiteral("replaced by set-point %1").arg(id));
    emit setpointAccepted(id);
    return id;
}

SetpointId DriveDevice::moveTo(const Configuration& q) {
    QString reason = checkState(Command::Move);
    Configuration target;
    if (reason.isEmpty() && q.tubeCount != tubeCount()) {
        reason = QStringLiteral("the set-point has %1 tubes, the drive %2")
                     .arg(q.tubeCount)
                     .arg(tubeCount());
    }
    if (reason.isEmpty()) {
        target = effectiveTarget(q);
        reason = checkTarget(target);
    }
    return submit(Command::Move, target, nullptr, 0.0, reason);
}

SetpointId DriveDevice::jog(const Dof& dof, double delta) {
    QString reason = checkState(Command::Jog);
    Configuration target;
    if (reason.isEmpty() && (dof.tube < 1 || dof.tube > tubeCount()))
        reason = QStringLiteral("%1: the drive has %2 tubes").arg(dofName(dof)).arg(tubeCount());
    if (reason.isEmpty() && !maps(dof))
        reason = QStringLiteral("%1 is not mapped by this drive").arg(dofName(dof));
    if (reason.isEmpty() && !std::isfinite(delta))
        reason = QStringLiteral("%1: jog by %2 is not finite").arg(dofName(dof), number(delta));
    if (reason.isEmpty()) {
        target = effectiveTarget(commandedConfiguration());
        valueOf(target, dof) += delta;
        reason = checkTarget(target);
    }
    return submit(Command::Jog, target, &dof, delta, reason);
}

SetpointId DriveDevice::home() {
    return submit(Command::Home, Configuration::home(tubeCount()), nullptr, 0.0,
                  checkState(Command::Home));
}

QString DriveDevice::doJog(SetpointId id, const Dof&, double, const Configuration& target) {
    return doMoveTo(id, target);
}

void DriveDevice::feedHold() {
    if (state() == DeviceState::Running) doFeedHold();
}

void DriveDevice::resume() {
    if (state() == DeviceState::Running) doResume();
}

void DriveDevice::stopMotion() {
    if (state() != DeviceState::Running) return;
    doStopMotion();
    cancelActive(QStringLiteral("motion stopped"));
    if (const auto actual = actualConfiguration()) setCommandedConfiguration(actual->q);
}

void DriveDevice::unlock() {
    if (state() == DeviceState::Running) doUnlock();
}

void DriveDevice::emergencyStop() {
    if (state() != DeviceState::Running && state() != DeviceState::Reconnecting) return;
    doFeedHold();
    doReset();
    cancelActive(QStringLiteral("emergency stop"));
    if (const auto actual = actualConfiguration()) setCommandedConfiguration(actual->q);
}

bool DriveDevice::setConfigurationSetpoint(const Configuration& q) {
    // The id is new and only this call's: accepted if it is the one in progress now, or if it
    // was reached or replaced meanwhile; rejected ids are never active.
    bool rejected = false;
    const auto connection = connect(
        this, &DriveDevice::setpointRejected, this,
        [&rejected](SetpointId, const QString&) { rejected = true; }, Qt::DirectConnection);
    moveTo(q);
    disconnect(connection);
    return !rejected;
}

void DriveDevice::setMotionState(MotionState state) {
    const int old = m_motion.exchange(static_cast<int>(state), std::memory_order_acq_rel);
    if (old == static_cast<int>(state)) return;
    if (state == MotionState::Alarm) cancelActive(QStringLiteral("drive in alarm"));
    emit motionStateChanged(state);
}

bool DriveDevice::reportActual(const ConfigurationSample& sample) noexcept {
    ConfigurationSample stamped = sample;
    if (stamped.hostNs == 0) stamped.hostNs = steadyNowNs();
    {
        std::lock_guard<std::mutex> lock(m_actualMutex);
        m_actual = stamped;
        m_haveActual = true;
    }
    return pushConfiguration(stamped);
}

void DriveDevice::reportReached(SetpointId id) {
    SetpointId expected = id;
    if (id != 0 && m_active.compare_exchange_strong(expected, 0, std::memory_order_acq_rel))
        emit setpointReached(id);
}

void DriveDevice::cancelSetpoint(SetpointId id, const QString& reason) {
    SetpointId expected = id;
    if (id != 0 && m_active.compare_exchange_strong(expected, 0, std::memory_order_acq_rel))
        emit setpointCancelled(id, reason);
}

void DriveDevice::cancelActive(const QString& reason) {
    const SetpointId id = m_active.exchange(0, std::memory_order_acq_rel);
    if (id != 0) emit setpointCancelled(id, reason);
}

void DriveDevice::setCommandedConfiguration(const Configuration& q) {
    std::lock_guard<std::mutex> lock(m_rulesMutex);
    m_commanded = q;
}

// ---- MailboxDriveDevice -------------------------------------------------------------------

MailboxDriveDevice::MailboxDriveDevice(QString name, int tubes, const QueueCapacities& capacities,
                                       QObject* parent)
    : DriveDevice(tubes, capacities, parent), m_name(std::move(name)) {}

bool MailboxDriveDevice::post(const Command& command) {
    const bool motion = command.kind == CommandKind::Move || command.kind == CommandKind::Home;
    std::lock_guard<std::mutex> lock(m_mailMutex);
    if (m_mailCount >= (motion ? kMailboxForMoves : kMailbox)) return false;
    m_mail[static_cast<std::size_t>((m_mailHead + m_mailCount) % kMailbox)] = command;
    ++m_mailCount;
    return true;
}

bool MailboxDriveDevice::takeCommand(Command& out) {
    std::lock_guard<std::mutex> lock(m_mailMutex);
    if (m_mailCount == 0) return false;
    out = m_mail[static_cast<std::size_t>(m_mailHead)];
    m_mailHead = (m_mailHead + 1) % kMailbox;
    --m_mailCount;
    return true;
}

void MailboxDriveDevice::clearMailbox() {
    std::lock_guard<std::mutex> lock(m_mailMutex);
    m_mailCount = 0;
}

QString MailboxDriveDevice::doMoveTo(SetpointId id, const Configuration& target) {
    if (!post({CommandKind::Move, id, target}))
        return QStringLiteral("%1: busy (%2 commands waiting)").arg(m_name).arg(kMailboxForMoves);
    return {};
}

QString MailboxDriveDevice::doHome(SetpointId id) {
    if (!post({CommandKind::Home, id, Configuration::home(tubeCount())}))
        return QStringLiteral("%1: busy (%2 commands waiting)").arg(m_name).arg(kMailboxForMoves);
    return {};
}

void MailboxDriveDevice::doFeedHold() { post({CommandKind::Hold, 0, {}}); }
void MailboxDriveDevice::doResume() { post({CommandKind::Resume, 0, {}}); }
void MailboxDriveDevice::doStopMotion() { post({CommandKind::Stop, 0, {}}); }
void MailboxDriveDevice::doUnlock() { post({CommandKind::Unlock, 0, {}}); }
void MailboxDriveDevice::doReset() { post({CommandKind::Reset, 0, {}}); }

}  // namespace ctr::devices
