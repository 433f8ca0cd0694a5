#pragma once
/// A drive: the device that moves the tubes and reports where they are (a GRBL stepper drive,
/// the fake drive of devices/fakes/). Distinct from a sensor: asynchronous set-points that are
/// accepted, rejected with a reason, reached or cancelled; a motion state; jog, feed hold,
/// resume, stop, home, unlock and an emergency stop; the commanded and the actual configuration
/// both reported.
///
/// Safety lives here, not in each plugin: the public commands are non-virtual and check, before
/// anything reaches the hardware (the protected do*() hooks),
/// - the drive's state: a set-point or jog is refused unless the device is Running and its
///   motion state is Idle or Moving (never in Alarm, Homing or Holding);
/// - the tube count (the robot's, else the plugin's own);
/// - finiteness of every DOF the drive maps;
/// - the rig's per-DOF travel limits (DofLimits::min..max; DofLimits::maxSpeed is the plugin's
///   to respect: it plans the motion);
/// - the configuration validity rules of core (ctr::checkConfiguration, CONVENTIONS.md "Tubes
///   and configuration") for the robot given with setRobot(). Without a robot only the rules
///   that need no tube lengths are checked (beta_i <= 0, beta_i <= beta_{i+1}).
/// A refused command never reaches the hardware: setpointRejected(id, reason) is emitted and
/// no hook is called.
///
/// Unmapped DOFs: a drive maps some DOFs to its axes (mappedDofs(): the paper's drive turns
/// alpha_1 and alpha_2 only). The value a set-point gives for a DOF the drive does not map is
/// ignored: the target keeps the commanded value of that DOF (its initial value: the home
/// configuration's, unless the plugin sets another), and the rules above are checked on that
/// target.
///
/// Threads: the commands are called on one controlling thread (the GUI's, or the CLI's), like
/// start() and stop(); the getters are thread-safe. setpointAccepted, setpointRejected and the
/// cancellations caused by a command are emitted on the calling thread before the command
/// returns; setpointReached, motionStateChanged and the cancellations caused by the hardware
/// (an alarm) are emitted on the device thread (queued to receivers living elsewhere).

#include <QList>
#include <QString>

#include <array>
#include <atomic>
#include <mutex>
#include <optional>

#include "ctr/configuration.h"
#include "ctr/devices/device.h"
#include "ctr/devices/dof.h"
#include "ctr/devices/export.h"
#include "ctr/devices/rig.h"
#include "ctr/robot.h"
#include "ctr/samples.h"

namespace ctr::devices {

/// Identifies one set-point (a move, a jog or a homing cycle) of one drive: 1, 2, 3, ... in the
/// order they were given; 0 is none.
using SetpointId = qint64;

/// What the drive's axes are doing.
enum class MotionState {
    Idle,     ///< at rest, ready for a set-point
    Moving,   ///< moving toward a set-point (a move or a jog)
    Homing,   ///< running its homing cycle toward the home configuration
    Holding,  ///< paused by feedHold(); resume() continues, stopMotion() ends the motion
    Alarm,    ///< stopped by a fault (limit switch, lost position); unlock() or home() clears it
};

/// "idle", "moving", "homing", "holding", "alarm".
CTR_DEVICES_EXPORT const char* toString(MotionState state);

class CTR_DEVICES_EXPORT DriveDevice : public Device {
    Q_OBJECT

public:
    ~DriveDevice() override;

    /// The robot whose validity rules every set-point must keep (ctr::checkConfiguration); its
    /// tube count becomes the drive's. Call it before start() (a rig sets it when it opens);
    /// later set-points use the new robot.
    void setRobot(const Robot& robot);
    /// Whether a robot was given.
    bool hasRobot() const;
    /// The rig's per-DOF limits (Rig::driveLimits): a set-point outside min..max of a mapped
    /// DOF is refused. A DOF without an entry has no travel limit beyond the robot's rules.
    void setDriveLimits(const QList<DofLimits>& limits);
    QList<DofLimits> driveLimits() const;
    /// The limits of `dof`, if the rig gave some. Thread-safe (the plugin's thread reads the
    /// speed limit here).
    std::optional<DofLimits> limitsOf(const Dof& dof) const;

    /// Tubes of the configurations it takes and reports: the robot's when one was given, else
    /// the plugin's own (a setting).
    int tubeCount() const noexcept { return m_tubeCount.load(std::memory_order_acquire); }
    /// The DOFs the drive moves, in the configuration CSV's order, each with tube <=
    /// tubeCount(). Values for other DOFs are ignored (see the header's note).
    virtual QList<Dof> mappedDofs() const = 0;
    /// Whether `dof` is among mappedDofs().
    bool maps(const Dof& dof) const;

    /// The motion state the hardware last reported. Thread-safe.
    MotionState motionState() const noexcept {
        return static_cast<MotionState>(m_motion.load(std::memory_order_acquire));
    }
    /// The target of the last accepted set-point (a home cycle's: the home configuration), or,
    /// after stopMotion() or emergencyStop(), where the drive then was. Thread-safe.
    Configuration commandedConfiguration() const;
    /// The last actual configuration the drive reported (also pushed into configurations()),
    /// with its host time; empty before the first report. Thread-safe.
    std::optional<ConfigurationSample> actualConfiguration() const;
    /// The set-point in progress (accepted, neither reached nor cancelled), or 0.
    SetpointId activeSetpoint() const noexcept { return m_active.load(std::memory_order_acquire); }

    /// Why the drive would refuse to move to `q` now, or an empty string: the checks of the
    /// header's note, in that order (state, tube count, finiteness, limits, robot rules), with
    /// unmapped DOFs taken from the commanded configuration. No side effect.
    QString checkSetpoint(const Configuration& q) const;
    /// The configuration a set-point `q` targets: q's values for mapped DOFs, the commanded
    /// configuration's for the others (tube count tubeCount()).
    Configuration effectiveTarget(const Configuration& q) const;

    /// Moves to `q` (rad and m, tube 1 innermost) and returns its id at once. The checks pass:
    /// the hardware gets the target, setpointAccepted(id) and commandedConfiguration() becomes
    /// the target; a set-point still in progress is cancelled ("replaced by set-point <id>").
    /// They fail, or the hardware refuses: setpointRejected(id, reason), nothing else changes.
    SetpointId moveTo(const Configuration& q);
    /// Moves one mapped DOF by `delta` (rad or m) from its commanded value: a set-point to that
    /// target, checked as moveTo(). Refused for a DOF the drive does not map or a non-finite
    /// delta.
    SetpointId jog(const Dof& dof, double delta);
    /// Runs the homing cycle toward the home configuration (Configuration::home: every alpha 0,
    /// every beta 0, fully extended); reached when it is done. Accepted while Running in Idle
    /// or Alarm (homing is the drive's way out of an alarm, as GRBL's $H), refused while
    /// Moving, Homing or Holding ("stopMotion() first"). A set-point in progress is cancelled.
    SetpointId home();
    /// Pauses the motion (Holding); resumable. Always reaches the hardware while Running.
    void feedHold();
    /// Continues the motion paused by feedHold().
    void resume();
    /// Ends the motion and discards its set-point (cancelled: "motion stopped"); the commanded
    /// configuration becomes the last actual one.
    void stopMotion();
    /// Clears an alarm (GRBL's $X): Idle at the position the drive believes it has.
    void unlock();
    /// Feed hold, then reset (the hardware's way to stop at once without losing its position):
    /// never refused while the device runs; the set-point in progress is cancelled
    /// ("emergency stop"), the commanded configuration becomes the last actual one.
    void emergencyStop();

    /// moveTo(q); true if it was accepted (Device's generic set-point entry).
    bool setConfigurationSetpoint(const Configuration& q) override;

signals:
    void setpointAccepted(ctr::devices::SetpointId id);
    void setpointRejected(ctr::devices::SetpointId id, const QString& reason);
    void setpointReached(ctr::devices::SetpointId id);
    /// An accepted set-point that will not be reached: replaced by a newer one, stopped, an
    /// emergency stop, an alarm, or the device stopped.
    void setpointCancelled(ctr::devices::SetpointId id, const QString& reason);
    void motionStateChanged(ctr::devices::MotionState state);

protected:
    /// `tubes`: the tube count until setRobot() gives one (1..kMaxTubes). Capabilities
    /// Configurations | ConfigurationSetpoint.
    explicit DriveDevice(int tubes, const QueueCapacities& capacities = {},
                         QObject* parent = nullptr);

    /// The hooks: called on the controlling thread, only after every check passed. Hand the
    /// command to the hardware (or the device thread) without blocking for long; return an
    /// empty string when it was taken, else the reason it was not (the set-point is then
    /// rejected with it).
    virtual QString doMoveTo(SetpointId id, const Configuration& target) = 0;
    /// Default: doMoveTo(id, target) (a drive without a jog command of its own).
    virtual QString doJog(SetpointId id, const Dof& dof, double delta, const Configuration& target);
    virtual QString doHome(SetpointId id) = 0;
    virtual void doFeedHold() = 0;
    virtual void doResume() = 0;
    virtual void doStopMotion() = 0;
    virtual void doUnlock() = 0;
    /// The hardware's reset (GRBL's 0x18), called by emergencyStop() right after doFeedHold().
    virtual void doReset() = 0;

    /// Any thread (the device thread): the hardware's motion state. Entering Alarm cancels the
    /// set-point in progress ("drive in alarm"). Emits motionStateChanged if it changed.
    void setMotionState(MotionState state);
    /// Device thread: the actual configuration. A sample with hostNs 0 is stamped with
    /// steadyNowNs() (stamp it at acquisition when the device can); it becomes
    /// actualConfiguration() and is pushed into configurations() (or counted as a drop).
    /// Never blocks for long or allocates.
    bool reportActual(const ConfigurationSample& sample) noexcept;
    /// Device thread: set-point `id` is reached (after the report of the configuration that
    /// reached it). Emits setpointReached(id) unless it was cancelled meanwhile.
    void reportReached(SetpointId id);
    /// Cancels set-point `id` if it is the active one: setpointCancelled(id, reason).
    void cancelSetpoint(SetpointId id, const QString& reason);
    /// Sets the commanded configuration (a plugin that knows better, e.g. after a reset).
    void setCommandedConfiguration(const Configuration& q);

private:
    enum class Command { Move, Jog, Home };
    /// The checks common to every set-point: "" or the reason.
    QString checkState(Command command) const;
    QString checkTarget(const Configuration& target) const;
    SetpointId submit(Command command, const Configuration& target, const Dof* dof, double delta,
                      QString reason);
    void cancelActive(const QString& reason);

    std::atomic<int> m_tubeCount;
    std::atomic<int> m_motion{static_cast<int>(MotionState::Idle)};
    std::atomic<SetpointId> m_nextId{1};
    std::atomic<SetpointId> m_active{0};

    mutable std::mutex m_rulesMutex;  // the robot, the limits, the commanded configuration
    std::optional<Robot> m_robot;
    QList<DofLimits> m_limits;
    Configuration m_commanded;

    mutable std::mutex m_actualMutex;  // held for a copy of a plain value, never longer
    ConfigurationSample m_actual;
    bool m_haveActual = false;
};

/// A drive whose hardware is served by its own device thread: the controlling thread's hooks
/// (doMoveTo, doHome, doFeedHold, ...) post commands into a bounded mailbox, and the device
/// thread takes them in order (takeCommand) and applies them. The one mailbox of the fake drive
/// and the GRBL drive. Moves leave room for the others (kMailbox - kMailboxForMoves entries),
/// so that a hold, a stop or a reset always fits.
class CTR_DEVICES_EXPORT MailboxDriveDevice : public DriveDevice {
public:
    enum class CommandKind { Move, Home, Hold, Resume, Stop, Unlock, Reset };
    struct Command {
        CommandKind kind = CommandKind::Stop;
        SetpointId id = 0;
        Configuration target;
    };
    static constexpr int kMailbox = 64;
    static constexpr int kMailboxForMoves = 48;

protected:
    /// `name` starts the refusal of a full mailbox ("grbl: busy (48 commands waiting)").
    MailboxDriveDevice(QString name, int tubes, const QueueCapacities& capacities = {},
                       QObject* parent = nullptr);

    QString doMoveTo(SetpointId id, const Configuration& target) override;
    QString doHome(SetpointId id) override;
    void doFeedHold() override;
    void doResume() override;
    void doStopMotion() override;
    void doUnlock() override;
    void doReset() override;

    /// Device thread: the oldest command waiting, if any.
    bool takeCommand(Command& out);
    /// Forgets every command waiting (a restarted or reconnected drive: nothing said before
    /// reaches it). Any thread.
    void clearMailbox();

private:
    bool post(const Command& command);

    const QString m_name;
    std::mutex m_mailMutex;
    std::array<Command, kMailbox> m_mail{};
    int m_mailHead = 0, m_mailCount = 0;
};

}  // namespace ctr::devices
