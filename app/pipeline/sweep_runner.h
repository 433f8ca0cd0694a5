#pragma once
/// The sweep (issue 11, "the paper's experiment on the real rig"; docs/sweep.md): a drive visits
/// each configuration of a plan (ctr/sweep_plan.h) in order; at each it waits until the drive
/// reports the move done, settles for settle_s, then averages the base wrench over average_s
/// and records the hold. The whole run is recorded as one session (SessionRecorder: the raw
/// streams, with the drive's set-points) plus `holds.csv` in the session folder, one row per
/// hold: t_start, t_end (s from the session's start: the first and last averaged sample), the
/// drive's actual configuration when the window closed, the plan's target (cmd_), the mean
/// conditioned base wrench and its sample standard deviation, and the samples averaged, refused
/// by the gate and skipped by the worker.
///
/// One place for every rule: moves go through DriveDevice::moveTo (its safety checks: state,
/// limits, the robot's rules; nothing bypasses them), the wrench is the estimator worker's own
/// conditioned input (EstimatorWorker::wrenchWindows(): calibration and tare of the one
/// SamplePipeline), times are session::sessionTime.
///
/// Before the first move every hold's target is checked (checkPlan): the tube count, the
/// drive's checks (DriveDevice::checkSetpoint: limits, robot rules), the robot's rules
/// (checkConfiguration) and that the drive moves every DOF the plan changes; a plan that
/// breaks one is refused naming the entry, and nothing moves.
///
/// Control: pause() lets the hold in progress finish and then stops before the next move (if
/// the drive is moving, it is feed-held at once; resume() continues that move); abort() stops
/// the drive now (stopMotion), drops the hold in progress and closes the session, which stays
/// valid with everything recorded. A drive that leaves Running (error, disconnect, stopped),
/// goes into alarm, rejects or cancels the move, a move not done within move_timeout_s, a window
/// that gets no sample (a silent sensor) or a disk error of the recording abort the sweep with
/// the reason (reason()), keeping what was recorded.
///
/// A wrench source that takes set-points and is not the drive (the simulator of a rig with a
/// fake drive) is given each target when the drive reaches it (Setup::follower), so that the
/// simulated wrench belongs to the configuration reached.
///
/// Threads: the controlling thread (the GUI's or the CLI's, with an event loop): the drive's
/// commands are called there, its signals arrive there.

#include <QFile>
#include <QList>
#include <QObject>
#include <QPointer>
#include <QString>
#include <QTimer>

#include <cstdint>
#include <memory>
#include <vector>

#include "ctr/configuration.h"
#include "ctr/devices/rig.h"
#include "ctr/robot.h"
#include "ctr/session.h"
#include "ctr/sweep_plan.h"
#include "ctr/types.h"
#include "session_recorder.h"
#include "wrench_window.h"

namespace ctr::devices {
class Device;
class DriveDevice;
}  // namespace ctr::devices

namespace ctr::pipeline {

class EstimatorWorker;
class RigRunner;

/// One recorded hold.
struct SweepHold {
    int index = 0;  ///< 0-based, in the run
    int entry = 0;  ///< 0-based, in the plan's configurations
    int pass = 0;   ///< 0-based (repeats)
    double tStartS = 0, tEndS = 0;  ///< session time of the first and last averaged sample
    Configuration target;           ///< the plan's
    Configuration actual;           ///< the drive's report when the window closed
    Wrench mean_B, std_B;           ///< base frame, N and N·m; std: sample (n - 1)
    int samples = 0, refused = 0, skipped = 0;
};

/// holds.csv's columns for `tubes` tubes.
std::vector<std::string> holdsHeader(int tubes);
inline constexpr const char* kHoldsCsv = "holds.csv";

/// Seconds the plan should take on a drive that moves each DOF at the rig's speed limit
/// (DofLimits::maxSpeed; DOFs without one count as instantaneous), coordinated as the drives
/// move (the slowest DOF sets a move's time), from `start`: the moves plus the holds. A lower
/// bound when the drive is slower than the rig allows.
double estimateSweepSeconds(const SweepPlan& plan, const QList<devices::DofLimits>& limits,
                            const Configuration& start);

/// The rig's wrench source when it should follow the drive (see the header): it takes
/// set-points, is not the drive, and the rig has a drive. Null otherwise.
devices::Device* sweepFollower(const RigRunner& rig);

class SweepRunner : public QObject {
    Q_OBJECT

public:
    enum class State { Idle, Moving, Settling, Paused, Finished, Aborted };
    static const char* toString(State s);

    struct Setup {
        EstimatorWorker* worker = nullptr;     ///< running, fed by the rig (not owned)
        devices::DriveDevice* drive = nullptr; ///< running, Idle (not owned)
        devices::Device* follower = nullptr;   ///< sweepFollower(), or null
        Robot robot;                           ///< the rig's robot (the rules of checkPlan)
        QString dir;                           ///< the session folder: must not exist or be empty
        session::SessionInfo info;             ///< as the record command describes the rig
        bool estimates = false;                ///< also record estimates.csv
        /// Grace after a window's end for the sample that closes it, before "no sample".
        double windowGraceS = 2.0;
    };

    SweepRunner(SweepPlan plan, Setup setup, QObject* parent = nullptr);
    /// Aborts a run in progress ("the sweep was destroyed").
    ~SweepRunner() override;

    /// Why the plan cannot run on this drive and robot (checked for every hold before the first
    /// move), or an empty string: "entry 7 (alpha_1 = ... rad, ...): <reason>".
    static QString checkPlan(const SweepPlan& plan, const devices::DriveDevice& drive,
                             const Robot& robot);

    /// Checks the plan, starts the recording and the first move. False with the reason (nothing
    /// moved; no folder is created when the plan is refused).
    bool start(QString* error = nullptr);
    void pause();
    void resume();
    /// Stops the drive now and ends the run (state Aborted, finished(true, reason)).
    void abort(const QString& reason = QStringLiteral("aborted by the user"));

    State state() const { return m_state; }
    bool isRunning() const {
        return m_state == State::Moving || m_state == State::Settling || m_state == State::Paused;
    }
    /// A pause was asked for and the current hold is still being recorded.
    bool pauseRequested() const { return m_pauseRequested; }
    const SweepPlan& plan() const { return m_plan; }
    int holdCount() const { return static_cast<int>(m_plan.holdCount()); }
    int holdsDone() const { return static_cast<int>(m_holds.size()); }
    /// The hold in progress (0-based), or holdsDone() when between holds.
    int currentHold() const { return m_next; }
    const std::vector<SweepHold>& holds() const { return m_holds; }
    /// Why the run aborted (empty otherwise).
    const QString& reason() const { return m_reason; }
    /// Seconds since start() (to the end when it ended).
    double elapsedS() const;
    /// The recording's final status (after the run ended).
    const SessionRecorder::Status& recordStatus() const { return m_recordStatus; }
    /// The recorder while the run lasts (to add events), else null.
    SessionRecorder* recorder() const { return m_recorder.get(); }

signals:
    void stateChanged(int state);  ///< State as int
    /// After each hold: holds done, of total.
    void progress(int done, int total);
    /// A line for a log ("hold 3/441 entry 3: moving to ...").
    void message(const QString& text);
    void finished(bool aborted, const QString& reason);

private:
    void setState(State s);
    void beginMove();
    void onReached(qint64 id);
    void onPoll();
    void onTimeout();
    void completeHold(const WrenchWindowResult& r);
    bool writeHold(const SweepHold& h, QString* error);
    void endRun(bool aborted, const QString& reason);
    QString holdLabel() const;
    /// What is wrong with the drive now (not running, in alarm), with its last error; or empty.
    QString driveTrouble() const;

    SweepPlan m_plan;
    Setup m_setup;
    QPointer<devices::DriveDevice> m_drive;
    std::unique_ptr<SessionRecorder> m_recorder;
    SessionRecorder::Status m_recordStatus;
    std::unique_ptr<QObject> m_context;  // the run's connections
    QFile m_holdsFile;
    QTimer m_timer, m_poll;
    State m_state = State::Idle;
    QString m_reason;
    std::vector<SweepHold> m_holds;
    int m_next = 0;
    qint64 m_activeId = 0;
    std::uint64_t m_windowId = 0;
    std::int64_t m_sessionStartNs = 0, m_startNs = 0, m_endNs = 0;
    bool m_pauseRequested = false, m_pausedWhileMoving = false;
    bool m_submitting = false;
    QString m_rejected;
};

}  // namespace ctr::pipeline
