#pragma once
/// The fake drive (kind "fakedrive", URI `fakedrive://?rate_hz=100&...`): a DriveDevice with no
/// hardware behind it, so that a rig of several devices can be tried anywhere and the
/// application's drive handling tested. It behaves like a stepper drive:
///
/// - Motion: a set-point is reached in a straight line in configuration space, coordinated
///   (every DOF arrives together) at the speed limit of the DOF that needs longest: duration
///   T = max_i |q_i - q0_i| / v_i, v_i = min(max_speed_rad_s or max_speed_m_s, the rig's
///   DofLimits::maxSpeed of that DOF). A straight line keeps every intermediate configuration
///   valid: the validity rules and the travel limits are linear inequalities (a convex set), so
///   a segment between two valid configurations never leaves it (DOFs moving independently
///   could pass through an invalid one, an inner tube behind its outer tube). The fake starts
///   and stops at full speed (no acceleration ramp). Position at time t is
///   q0 + (q - q0) min(1, (t - t0) / T), t on the host's steady clock: exact, not integrated.
/// - Reports: the actual configuration at rate_hz (ConfigurationSample, t = seconds since the
///   first start, hostNs = the instant the position was computed for, sequence 0, 1, ...), the
///   sample at the target first, then setpointReached. Only mapped DOFs move (setting `dofs`);
///   the others stay at their home value, 0.
/// - Motion states: Idle, Moving, Homing (to the home configuration at the same speeds, then
///   Idle and reached), Holding (feedHold(): stops where it is; resume() re-plans from there),
///   Alarm (setting alarm_after_s: once per start, motion stops, "ALARM:1" as the device's
///   error message while it keeps running; unlock() -> Idle, home() homes). stopMotion() and
///   the reset of emergencyStop() stop where it is: Idle (an alarm stays).
/// - Faults (ctr/devices/fake_faults.h): silent also withholds setpointReached; garbage makes
///   every DOF of the reports NaN or infinite (the motion itself goes on, and
///   actualConfiguration() keeps the last valid report); a disconnect stops the motion (the
///   set-point is cancelled by the base class) and refuses commands until it is Running again.
/// - Commands reach the device thread through a small mailbox (64 entries, fixed) and take
///   effect at its next period (<= 1 / rate_hz).

#include <QJsonObject>
#include <QList>
#include <QString>

#include <array>
#include <cstdint>
#include <mutex>

#include "ctr/devices/device_factory.h"
#include "ctr/devices/dof.h"
#include "ctr/devices/drive.h"
#include "ctr/devices/fake_device.h"
#include "ctr/devices/fake_faults.h"

namespace ctr::devices {

/// The fake drive's settings; JSON keys in brackets, ranges and defaults are
/// fakeDriveSettingsSchema()'s (those of this struct).
struct FakeDriveSettings {
    double rateHz = 100.0;  ///< ["rate_hz"] 1..10000 Hz: actual-position reports per second
    int tubes = 2;          ///< ["tubes"] 1..8, until setRobot() gives the robot's
    /// ["dofs"] the mapped DOFs, comma-separated names ("alpha_1,alpha_2": the paper's drive);
    /// empty: every DOF of every tube.
    QString dofs;
    double maxSpeedRadS = 1.0;        ///< ["max_speed_rad_s"] (0, 1000] rad/s, each rotation
    double maxSpeedMS = 0.01;         ///< ["max_speed_m_s"] (0, 10] m/s, each translation
    double alarmAfterS = 0;           ///< ["alarm_after_s"] 0 (never)..1e6 s after start: ALARM:1
    std::size_t queueCapacity = 256;  ///< ["queue_capacity"] 16..65536 configuration samples
    FakeFaultSettings faults;         ///< fault, fault_after_s, disconnect_after_s, ...

    /// fakeDriveSettingsSchema().validate(json), then the `dofs` list (each name once). Throws
    /// DeviceFactory::SettingsError naming the key.
    static FakeDriveSettings fromJson(const QJsonObject& json);
    QJsonObject toJson() const;
    /// The DOFs `dofs` names (every DOF of `tubes` tubes when empty), in CSV order, those of
    /// tubes past `tubes` left out.
    QList<Dof> mappedDofs(int tubes) const;
};

/// The schema (kind "fakedrive").
const SettingsSchema& fakeDriveSettingsSchema();

class FakeDriveDevice : public FakeDevice<MailboxDriveDevice> {
    Q_OBJECT

public:
    /// Throws DeviceFactory::SettingsError for settings out of range.
    explicit FakeDriveDevice(const FakeDriveSettings& settings, QObject* parent = nullptr);
    ~FakeDriveDevice() override;

    QString kind() const override { return QStringLiteral("fakedrive"); }
    QList<Dof> mappedDofs() const override;
    const FakeDriveSettings& settings() const { return m_settings; }
    /// The speed the fake moves `dof` at: the setting, capped by the rig's limit. rad/s or m/s.
    double speedOf(const Dof& dof) const;

protected:
    bool open(QString& error) override;
    double rateHz() const override { return m_settings.rateHz; }
    void period(std::int64_t nowNs) override;
    void linkDown(std::int64_t nowNs) override;
    void linkUp() override;

private:
    // Device thread (the commands come through MailboxDriveDevice's mailbox).
    void take(std::int64_t nowNs);
    void apply(const Command& command, std::int64_t nowNs);
    void plan(const Configuration& target, std::int64_t nowNs);
    void haltAt(std::int64_t nowNs);
    Configuration positionAt(std::int64_t nowNs) const;
    void publish(std::int64_t nowNs);

    const FakeDriveSettings m_settings;
    const QList<Dof> m_dofSetting;  // the setting's DOFs for kMaxTubes tubes

    // Device thread only (and open(), before the thread exists).
    Configuration m_q;  // where the axes are when no motion is active (or its start)
    struct Motion {
        bool active = false;
        bool held = false;
        bool homing = false;
        SetpointId id = 0;
        Configuration from, to;
        std::int64_t startNs = 0;
        std::int64_t durationNs = 0;
    } m_motion;
    bool m_alarmed = false;  // alarm_after_s fired in this run
};

/// The plugin's factory (kind "fakedrive", scheme "fakedrive"). probe(): Yes.
class FakeDriveFactory : public QObject, public DeviceFactory {
    Q_OBJECT
    Q_INTERFACES(ctr::devices::DeviceFactory)

public:
    QString kind() const override { return QStringLiteral("fakedrive"); }
    QString displayName() const override { return QStringLiteral("Fake drive"); }
    SettingsSchema settingsSchema() const override;
    QStringList uriSchemes() const override;
    /// Yes (no hardware); throws SettingsError as FakeDriveSettings::fromJson().
    Presence probe(const QJsonObject& settings) const override;
    Device* create(const QJsonObject& settings, QObject* parent = nullptr) const override;
};

}  // namespace ctr::devices
