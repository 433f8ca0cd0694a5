#pragma once
/// The GRBL 1.1 stepper drive (kind "grbl", URI `grbl:///dev/ttyUSB0?map=X:alpha_1,Y:alpha_2`):
/// a DriveDevice talking to a GRBL controller over a serial port (QSerialPort). The protocol
/// itself (line parser, position tracker, send window, command builders, meanings) is the pure
/// library ctr/devices/grbl_protocol.h; the axis map is ctr/devices/grbl_axis_map.h.
///
/// - Port and thread: open() only checks that the port exists and is readable and writable (a
///   clear error naming the path). The QSerialPort is made inside run(), on the device thread
///   (its thread affinity), and used with its blocking API: waitForReadyRead() with 5 ms timeouts,
///   so commands and stop() are taken within ~5 ms (stop() returns in well under 50 ms).
/// - Start: open the port (8N1 at `baud`), wait `greeting_timeout_s` for the greeting
///   `Grbl 1.1x [...]`; none: a soft reset (0x18) and the same wait again; none again: Error
///   ("no GRBL greeting on <path>"). Then `?` at `status_rate_hz`. `unlock_on_connect` (default
///   off) sends `$X` after each greeting: unlocking without homing is unsafe on a real robot
///   (GRBL no longer knows where the axes are), so it is a setting a user turns on knowingly.
/// - Status reports: the state gives the motion state (Idle, Check -> Idle; Run, Jog -> Moving;
///   Hold, Door -> Holding; Home -> Homing; Alarm, Sleep -> Alarm); MPos (or WPos + the last WCO)
///   gives, through the axis map, the actual configuration, pushed with reportActual() and stamped
///   (hostNs) when the line's last byte was read. DOFs the map does not move keep their commanded
///   value. The first complete report after a greeting becomes the commanded configuration too
///   (GRBL knows where its axes are: a jog right after connecting starts there, not at home).
/// - Commands: the do*() hooks post into a fixed mailbox (64 entries) that the device thread
///   empties every loop once GRBL has greeted and sent its first status report (start() returns
///   Running at once, as every device; a command given before the link is up waits for it). Lines
///   go out under character counting (GrblSendWindow: never more than 128 bytes unanswered); the
///   real-time bytes (?, !, ~, 0x18, 0x85) bypass the window.
/// - Moves and jogs: both are GRBL jogs, `$J=G90 X.. Y.. F..` to the absolute target. Why a jog
///   and not `G90 G1`: a jog is cancelled by 0x85 at once and GRBL keeps its position (a G1 can
///   only be stopped by a feed hold and a reset, which loses the position unless the hold has
///   completed), so a set-point that replaces one in progress (a slider dragged) is a jog cancel
///   and a new jog; a jog beyond the soft limits is refused (error:15) where a G1 raises
///   ALARM:2; a jog leaves the g-code parser's modal state alone. The feed rate F makes every
///   axis arrive together with none faster than its limit: the rig's DofLimits::maxSpeed of the
///   DOF, else `max_speed_rad_s` / `max_speed_m_s`. Reached: GRBL Idle, the jog's `ok` received,
///   every mapped axis within `reach_tolerance` (GRBL units; more than half a step) of the
///   target. Idle short of the target for three reports: cancelled ("stopped short").
/// - Feed hold (`!`): GRBL ends a jog on a feed hold (it decelerates, flushes the jog and goes
///   Idle); the drive keeps the set-point held (Holding) and resume() (`~`) sends the jog to the
///   same target again. stopMotion(): jog cancel 0x85 (`~` first if held). home(): `$H`
///   (reached on its `ok`, which GRBL sends when the cycle is done). unlock(): `$X` (a reset
///   first when GRBL said "Reset to continue", after a critical alarm). emergencyStop(): `!` at
///   once, then 0x18 as soon as a report shows the axes at rest (Hold:0, Idle, Alarm), at the
///   latest 5 s later: a reset while the axes still move would lose the position (ALARM:3), and
///   the hold decelerates at GRBL's own acceleration ($120..), which may take seconds.
/// - Answers: `error:N` cancels the set-point its line belonged to (reason "GRBL error:N
///   (meaning) for '<line>'") and is reported with reportError(..., Running): errorOccurred and
///   lastError() carry the meaning, the device keeps running. `ALARM:N`: reportError(Running)
///   with its meaning and MotionState::Alarm (the set-point is cancelled: "drive in alarm").
/// - A greeting while running that the drive did not cause (GRBL reset by its button, a power
///   glitch): the set-point is cancelled ("GRBL reset"), reportError(Running) says so, the send
///   window and the WCO are forgotten and the position comes again from the next report.
/// - A vanished port (a read or write error, the device removed, or no status report for
///   `status_timeout_s`): the drive says so (reportError, state Reconnecting: no more actual
///   configurations, so the estimate goes stale; the set-point is cancelled), closes the port
///   and tries to open it again every 100 ms; once open, the greeting dance above, then Running.

#include <QJsonObject>
#include <QList>
#include <QString>

#include <array>
#include <atomic>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>

#include "ctr/devices/device_factory.h"
#include "ctr/devices/dof.h"
#include "ctr/devices/drive.h"
#include "ctr/devices/grbl_axis_map.h"
#include "ctr/devices/grbl_protocol.h"

class QSerialPort;

namespace ctr::devices {

/// The GRBL drive's settings; JSON keys in brackets, ranges and defaults are
/// grblSettingsSchema()'s (those of this struct).
struct GrblDriveSettings {
    QString serialPort = QStringLiteral("/dev/ttyUSB0");  ///< ["serial_port"] the URI's path
    int baud = 115200;                                    ///< ["baud"] 1200..2000000, 8N1
    QString map = QStringLiteral("X:alpha_1,Y:alpha_2");  ///< ["map"] grbl_axis_map.h
    double statusRateHz = 10;         ///< ["status_rate_hz"] 1..50 status polls per second
    int tubes = 2;                    ///< ["tubes"] 1..6, until setRobot() gives the robot's
    double maxSpeedRadS = 0.5;        ///< ["max_speed_rad_s"] rotation speed without a rig limit
    double maxSpeedMS = 0.005;        ///< ["max_speed_m_s"] translation speed without a rig limit
    double reachTolerance = 0.01;     ///< ["reach_tolerance"] GRBL units: "at the target"
    double greetingTimeoutS = 1.5;    ///< ["greeting_timeout_s"] wait, then reset, wait again
    double statusTimeoutS = 2.0;      ///< ["status_timeout_s"] no report this long: link lost
    bool unlockOnConnect = false;     ///< ["unlock_on_connect"] `$X` after each greeting (unsafe)
    std::size_t queueCapacity = 256;  ///< ["queue_capacity"] 16..65536 configuration samples

    /// grblSettingsSchema().validate(json), then the map (GrblAxisMap::parse). Throws
    /// DeviceFactory::SettingsError naming the key.
    static GrblDriveSettings fromJson(const QJsonObject& json);
    QJsonObject toJson() const;
};

/// The schema (kind "grbl"): serial_port (URI path), baud, map, status_rate_hz, tubes,
/// max_speed_rad_s, max_speed_m_s, reach_tolerance, greeting_timeout_s, status_timeout_s,
/// unlock_on_connect, queue_capacity.
const SettingsSchema& grblSettingsSchema();

class GrblDriveDevice : public MailboxDriveDevice {
    Q_OBJECT

public:
    /// Throws DeviceFactory::SettingsError for settings out of range or a bad map.
    explicit GrblDriveDevice(const GrblDriveSettings& settings, QObject* parent = nullptr);
    ~GrblDriveDevice() override;

    QString kind() const override { return QStringLiteral("grbl"); }
    QList<Dof> mappedDofs() const override;
    const GrblDriveSettings& settings() const { return m_settings; }
    const GrblAxisMap& axisMap() const { return m_map; }

    /// The version of the last greeting ("1.1h"), empty before one. Thread-safe.
    QString firmwareVersion() const;
    /// The most bytes ever unanswered in GRBL's receive buffer (<= 128). Thread-safe.
    std::size_t maxBytesInFlight() const noexcept { return m_maxInFlight.load(); }
    /// Status reports taken since construction. Thread-safe.
    std::int64_t statusReports() const noexcept { return m_statusReports.load(); }
    /// Times the link was re-established after a loss. Thread-safe.
    std::int64_t reconnects() const noexcept { return m_reconnects.load(); }

protected:
    bool open(QString& error) override;
    void run() override;

private:

    // What a line sent belongs to, to match its ok / error:N.
    enum class LineKind { Move, Home, Unlock, Other };
    struct Line {
        std::string text;
        LineKind kind = LineKind::Other;
        SetpointId id = 0;
    };
    // The set-point the device thread is driving.
    struct Motion {
        SetpointId id = 0;
        enum class Kind { None, Move, Home } kind = Kind::None;
        GrblAxes target;     // GRBL units, the mapped axes
        std::string line;    // the jog, sent again on resume
        bool acked = false;  // its ok arrived
        bool held = false;   // feed hold ended the jog; resume sends it again
        int shortReports = 0;
    };

    // Device thread.
    enum class LinkResult { Up, Down, Stopped };
    LinkResult connectLink();
    void closeLink();
    bool waitGreeting(double seconds);
    bool serve();  // false: the link is lost
    void takeMail(std::int64_t nowNs);
    void apply(const Command& command, std::int64_t nowNs);
    void queueLine(std::string text, LineKind kind, SetpointId id);
    bool pumpLines();
    bool writeBytes(const char* data, std::int64_t n);
    bool writeRealtime(char c) { return writeBytes(&c, 1); }
    bool readAvailable();
    void handleLine(std::string_view text, std::int64_t hostNs);
    void handleAnswer(bool ok, int code);
    void handleStatus(const GrblStatus& status, std::int64_t hostNs);
    void handleGreeting(const std::string& version);
    void resync();
    void dropQueuedMoves();
    std::string jogLine(const Configuration& target, GrblAxes& grblTarget) const;
    void lost(const QString& why);

    const GrblDriveSettings m_settings;
    const GrblAxisMap m_map;

    // Device thread only.
    std::unique_ptr<QSerialPort> m_port;
    GrblSendWindow m_window;
    GrblPositionTracker m_tracker;
    std::deque<Line> m_queue;     // waiting for room in the window
    std::deque<Line> m_inFlight;  // sent, unanswered, oldest first
    std::array<char, kGrblMaxLineBytes + 1> m_lineBuf{};
    std::size_t m_lineLen = 0;
    bool m_lineOverlong = false;
    std::array<char, 512> m_readBuf{};
    Motion m_motion;
    bool m_greeted = false;        // a greeting arrived on this link
    bool m_haveStatus = false;     // a status report arrived on this link
    bool m_syncCommanded = false;  // the next position report becomes the commanded one
    bool m_expectReset = false;    // we sent 0x18: its greeting is no surprise
    bool m_needsReset = false;     // GRBL said "Reset to continue"
    bool m_unlockAfterGreeting = false;
    bool m_resetPending = false;  // emergency stop: 0x18 once the axes are at rest
    std::int64_t m_resetDeadlineNs = 0;
    bool m_alarmReported = false;  // this alarm was already explained
    std::int64_t m_lastStatusNs = 0;
    std::int64_t m_nextPollNs = 0;
    std::int64_t m_firstStartNs = 0;
    std::int64_t m_sequence = 0;
    bool m_axesWarned = false;
    QString m_lostReason;

    std::atomic<std::size_t> m_maxInFlight{0};
    std::atomic<std::int64_t> m_statusReports{0};
    std::atomic<std::int64_t> m_reconnects{0};
    mutable std::mutex m_versionMutex;
    QString m_version;

};

/// The plugin's factory (kind "grbl", scheme "grbl"). probe(): Yes when the port exists and
/// opens (read-write, not as the controlling terminal), No otherwise.
class GrblDriveFactory : public QObject, public DeviceFactory {
    Q_OBJECT
    Q_INTERFACES(ctr::devices::DeviceFactory)

public:
    QString kind() const override { return QStringLiteral("grbl"); }
    QString displayName() const override { return QStringLiteral("GRBL stepper drive"); }
    SettingsSchema settingsSchema() const override;
    QStringList uriSchemes() const override;
    Presence probe(const QJsonObject& settings) const override;
    Device* create(const QJsonObject& settings, QObject* parent = nullptr) const override;
};

}  // namespace ctr::devices
