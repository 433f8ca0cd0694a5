#pragma once
/// Records a live run as a session (docs/session-format.md): the estimator worker hands every
/// sample it takes to a RecordTap (record_tap.h); the recorder's own thread drains the tap into
/// a ctr::session::SessionWriter, flushing every 100 ms and fsyncing every second. Nothing of
/// the recording runs on the estimator or the GUI thread: the worker only copies records into
/// lock-free queues, the disk is touched by the recorder thread alone.
///
/// What is written: every wrench sample the worker took (skipped and failed ones too); the
/// configurations the estimate follows (ConfigurationRecord::used, not refused ones), with the
/// drive's set-point where the recorder was given a drive (DriveDevice::commandedConfiguration,
/// read on the recorder thread); every marker frame; the estimate of every sample not skipped
/// when Options::estimates; events: start, stop, tares (with their values), device states and
/// errors, user notes (addEvent, any thread).
///
/// Failure: the first disk error (a full disk, a removed or read-only folder) stops the writing
/// with the file and the reason (failed(), status().error), keeps everything already written,
/// and never stops the live view: the tap stays attached and drained until stop(), so the
/// worker never sees a full queue.
///
/// Threads: start(), stop() and the destructor on the GUI thread (the worker's thread of
/// control); status() and addEvent() from any thread.

#include <QObject>
#include <QPointer>
#include <QString>

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "ctr/session.h"

namespace ctr::devices {
class DriveDevice;
}

namespace ctr::pipeline {

class EstimatorWorker;
class RecordTap;
class RigRunner;
struct WorkerSettings;

/// The worker's settings as session.json describes them (sampleRateHz: the wrench source's
/// nominal rate), and back (the defaults of a re-estimation). One mapping, used by the GUI, the
/// CLI and the replay.
session::EstimatorDescription describeSettings(const WorkerSettings& settings, double sampleRateHz);
/// Throws std::invalid_argument for a model or scheme name it does not know.
WorkerSettings workerSettingsFrom(const session::EstimatorDescription& d);

/// session.json's description of a live run: the worker's robot and settings (the wrench
/// source's nominal rate), the rig's name and devices (roles, URIs, kinds; none if `rig` is
/// null), the paper's marker correspondence. startUtc and startSteadyNs are the recorder's.
/// One mapping for the GUI, the CLI's record and the sweep.
session::SessionInfo describeRun(const EstimatorWorker& worker, const RigRunner* rig,
                                 const std::string& rigName, const std::string& version,
                                 const std::string& notes = {});

class SessionRecorder : public QObject {
    Q_OBJECT

public:
    struct Options {
        bool estimates = false;  ///< write estimates.csv
        /// A drive whose set-points fill config.csv's cmd_ columns (null: no cmd_ columns).
        devices::DriveDevice* drive = nullptr;
        /// The configuration in force when recording starts (the latest snapshot's q): written
        /// as config.csv's first row, at t = 0 with seq -1, so that a replay knows where the
        /// tubes were before the first reported change (a simulator or a drive at rest reports
        /// nothing new). None: no such row.
        std::optional<Configuration> initialConfiguration;
    };

    struct Status {
        bool recording = false;
        bool failed = false;
        double elapsedS = 0;
        std::uint64_t wrenchRows = 0, configRows = 0, markerRows = 0, estimateRows = 0, eventRows = 0;
        std::uint64_t bytes = 0;
        std::int64_t lost = 0;  ///< records the tap could not hold (never expected)
        QString dir;
        QString error;  ///< the disk error that stopped the writing
    };

    explicit SessionRecorder(EstimatorWorker& worker, QObject* parent = nullptr);
    ~SessionRecorder() override;

    /// Creates the session folder (`dir` must not exist or be empty), writes session.json
    /// (its startSteadyNs and startUtc are set here), attaches a tap to the (running or not)
    /// worker and starts the thread. False with the reason in *error if the folder or a file
    /// cannot be created, or a recording is already running.
    bool start(const QString& dir, session::SessionInfo info, const Options& options, QString* error);
    /// Detaches the tap (the worker lets go between two samples), writes what is left, closes
    /// the session. Returns the final status. Idempotent.
    Status stop();
    bool isRecording() const noexcept { return m_thread.joinable(); }

    /// An event row (kind: state, error, tare, note; see session.h), stamped now. Any thread.
    /// `hostNs` (ctr::steadyNowNs() clock): the event's time, 0 for now (a tare gives the
    /// time of the sample it was applied at, EstimatorWorker::tareApplied).
    void addEvent(const QString& kind, const QString& source, const QString& message,
                  const Wrench* values = nullptr, std::int64_t hostNs = 0);

    Status status() const;

signals:
    /// The writing stopped on a disk error (queued from the recorder thread). The recording
    /// stays open until stop(); the live view goes on.
    void failed(const QString& message);

private:
    struct Event {
        std::int64_t ns = 0;
        std::string kind, source, message;
        bool hasValues = false;
        Wrench values;
    };
    void run() noexcept;
    bool drainOnce(bool writing) noexcept;

    EstimatorWorker& m_worker;
    std::unique_ptr<RecordTap> m_tap;
    std::unique_ptr<session::SessionWriter> m_writer;
    QPointer<devices::DriveDevice> m_drive;
    std::thread m_thread;
    std::atomic<bool> m_stop{false};

    mutable std::mutex m_eventMutex;
    std::vector<Event> m_events, m_eventsTaken;

    mutable std::mutex m_statusMutex;
    Status m_status;
    std::int64_t m_startNs = 0;
};

}  // namespace ctr::pipeline
