#pragma once
/// The estimator thread: device queues in, one immutable ctr::Snapshot per wrench sample out,
/// through a latest-value slot (TripleBuffer) that the GUI polls on its display timer.
///
/// Per wrench sample, on the worker thread:
///  1. the configuration: the wrench source's own configuration samples by its own clock (the
///     newest with t <= the wrench sample's t: the simulator's commanded configuration); a drive's
///     (another device's) by the host clock all devices share (ctr::steadyNowNs(), the samples'
///     hostNs): the newest acquired at or before the wrench sample was, never simply the last
///     that arrived. While no attached device has delivered one, the last setConfiguration()
///     value (initially home). A device's configuration overrides setConfiguration() for good.
///  2-6. the one per-sample pipeline of core (ctr::SamplePipeline, sample_pipeline.h; the CLI's
///     streams call the same unit): calibration, tare (requestTare()), the gate (a non-finite
///     raw reading, one at or past the wrench device's full scale (Device::fullScale()) or one
///     past the robust bound of the recent stream is counted failed, published with its status
///     and no estimate, and never reaches the filter or a tare), the Butterworth filter
///     (designed for the wrench device's own rate, Device::nominalSampleRateHz(); see
///     WorkerSettings::sampleRateHz) and Algorithm 1 on every sample; an estimate outside the
///     validity envelope (BeyondStrain, BeyondLinkBound) is published with its status and no
///     shape. The Cosserat inverse (model Cosserat or Both) runs only on the newest sample and
///     at most every cosseratIntervalMs: it takes ~0.2 ms and more, longer than a sample period
///     at 8 kHz, so running it per sample would put the worker behind for good;
///  7. publish: the snapshot (inputs, estimates, the truth device's newest true centreline
///     belonging to a wrench sample acquired at or before this one (host clock; taken from its
///     lock-free slot, Device::truthSlot(), as soon as it is published), the marker frame nearest in time (a frame joins the snapshot of the first wrench sample
///     acquired at or after it, host clock), counters, measured rates, steady-clock times).
///     Garbage side samples (a non-finite drive configuration, an infinite marker) are refused
///     and counted (Snapshot::refusedSideSamples); a side stream arriving more than 50 ms later
///     than the wrench stream is reported through errorOccurred (once, and when it recovers).
/// When more than maxBacklog samples wait, all but the newest are taken and counted skipped:
/// the display wants the present, not a late replay. A skipped sample still goes through steps
/// 1-3 (calibration, tare, gate, filter: cheap) and reaches the plots (plotSamples()) and the
/// record tap: only its estimate is skipped (issue 11: "skip estimates, never samples of the
/// plots").
/// Seeks: when the wrench source's t goes backwards or jumps forward by more than 0.1 s (a
/// replay's seek, step back, jump or loop wrap; a live source silent that long), the gate's
/// history and the filter restart before that sample (SamplePipeline::reset(); the tare
/// stays), in band with the samples, so the first samples after a seek equal a fresh
/// pipeline's; such a jump is not counted out of order (Snapshot::outOfOrder counts sequence
/// breaks where t runs on: a lost, repeated or swapped sample). After a jump back, the
/// source's own configurations from later than the sample (one held for its time, and any
/// queued before the seek) are dropped until the first at or before it (a replay pushes the
/// one in force at the target first), so none from the stretch left sticks. Every sample taken is exactly one of
/// estimated, skipped or failed: estimates + skipped + failed == samples, and
/// Snapshot::statusCounts counts every sample not skipped by its status (ctr/status.h).
///
/// The loop allocates nothing (tst_estimator_worker_alloc counts every operator new and malloc
/// while it runs), never throws and never waits for the GUI: hand-overs are a TripleBuffer
/// (configuration), atomics (tare) and a mutex the worker only try_locks (settings, robot).
/// Applying new settings or a new robot rebuilds the workspaces and the filter on the worker
/// thread, between two samples: the only moment it allocates (and the next three snapshots each
/// grow their buffers once if the estimate got longer).
///
/// Idle: with nothing queued it sleeps idleSleepUs (default 100 us), after 20 ms without data
/// 1 ms: a sample waits at most that long plus the kernel's timer slack (~50 us) before the
/// worker looks, and an idle worker costs a few thousand wake-ups a second at first, a thousand
/// later, instead of a busy core.
///
/// Threads: construct, start(), stop(), attach(), setRecordTap() and read output() on one
/// thread (the GUI thread); setConfiguration(), setSettings(), setRobot(), requestTare() from any thread.
/// No signal per sample: stateChanged on start/stop, errorOccurred on failures.
///
/// Recording (record_tap.h): setRecordTap() hands every sample the worker takes (wrenches,
/// skipped and failed ones included, configurations, marker frames, and per sample the tip of
/// the estimate) to a RecordTap that a recorder thread drains; it attaches and detaches while
/// the worker runs.

#include <QObject>
#include <QPointer>
#include <QString>

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "ctr/cosserat.h"
#include "ctr/devices/device.h"
#include "ctr/estimator.h"
#include "ctr/lockfree.h"
#include "ctr/robot.h"
#include "ctr/sample_gate.h"
#include "ctr/sample_pipeline.h"
#include "ctr/session.h"
#include "ctr/snapshot.h"
#include "record_tap.h"
#include "wrench_window.h"

namespace ctr::pipeline {

struct WorkerSettings {
    EstimatorOptions estimator;  ///< links per segment, scheme, gravity
    EstimatorModel model = EstimatorModel::Algorithm1;
    /// The inverse Cosserat model's options (model Cosserat or Both); its gravity follows
    /// estimator.gravity so that both estimators see the same loads.
    CosseratOptions cosserat;
    double cosseratIntervalMs = 20.0;  ///< at most one Cosserat inverse per interval, (0, 60000]
    bool filterOn = true;
    int filterOrder = 5;           ///< 1..8 (the paper: 5)
    double filterCutoffHz = 30.0;  ///< 0 < cutoff < sampleRateHz / 2
    OutlierGateOptions outlierGate;  ///< the robust bound of the gate (sample_gate.h)
    /// The rate the filter is designed for: 0 (default) follows the wrench source's own rate
    /// (Device::nominalSampleRateHz()); any other value must equal it (else start() and
    /// setSettings() refuse, naming both rates): a cutoff designed for another rate would be
    /// wrong by the ratio of the two. Needed only for a source that does not know its rate.
    double sampleRateHz = 0;
    int maxBacklog = 512;          ///< >= 1 samples waiting before skipping to the newest
    int tareSamples = 500;         ///< requestTare() averages this many samples, 1..10^7
    int idleSleepUs = 100;         ///< 1..100000
};

/// The one mapping of the worker's settings to the per-sample pipeline's options (calibrate
/// on: devices give raw readings), for a source of this full scale and rate; a replay or a test
/// that must build the very pipeline the worker runs calls it.
SamplePipelineOptions pipelineOptions(const WorkerSettings& s, const FullScale& fullScale,
                                      double sampleRateHz);

class EstimatorWorker : public QObject {
    Q_OBJECT

public:
    static constexpr int kMaxDevices = 4;  ///< e.g. an F/T sensor, a drive and a tracker

    /// Throws RobotError for an invalid robot, std::invalid_argument with validate()'s message
    /// for invalid settings.
    EstimatorWorker(const Robot& robot, const WorkerSettings& settings, QObject* parent = nullptr);
    /// Stops and joins.
    ~EstimatorWorker() override;

    /// Empty if the settings are usable, else a message naming the field and the reason.
    /// `sourceRateHz`: the wrench source's nominal rate, 0 if not known yet (then the filter's
    /// bound by the rate is checked at start()).
    static QString validate(const WorkerSettings& settings, double sourceRateHz = 0);

    /// Reads the device's queues it has capabilities for: wrenches from the first attached
    /// device that has them, configurations and markers from any, the truth from the first with
    /// Capability::Truth. Not owned: stop the worker before destroying the device (a device
    /// destroyed while the worker is stopped is forgotten). Only while stopped; false if
    /// running, null, already attached or kMaxDevices reached.
    bool attach(devices::Device* device);
    /// The same, using only the streams in `streams` (Wrenches, Configurations, Markers,
    /// Truth): a rig gives each device its roles (a simulator as the wrench source only, when
    /// the rig has a drive).
    bool attach(devices::Device* device, devices::Capabilities streams);
    /// Forgets every device (only while stopped).
    void detachAll();

    /// Builds the workspaces, sizes the snapshot buffers (Snapshot::reserve) and starts the
    /// thread. Counters restart at 0. False (and errorOccurred) if no attached device provides
    /// wrenches or a workspace cannot be built. True if already running.
    bool start();
    /// Asks the thread to stop and joins it. Idempotent.
    void stop();
    bool isRunning() const noexcept { return m_thread.joinable(); }

    /// The configuration to estimate with while the source provides none (latest value wins).
    /// Refused (false, and errorOccurred naming the reason) if its tube count is not the
    /// robot's or an alpha or beta is not finite; the previous one stays.
    bool setConfiguration(const Configuration& q);
    /// Applied between two samples (the filter restarts; the tare is kept). False (and
    /// errorOccurred) if validate() rejects the settings; the old ones stay.
    bool setSettings(const WorkerSettings& settings);
    /// Applied between two samples. The tare is cleared (another robot weighs something else)
    /// and the setConfiguration() value returns to home if the tube count changed. False (and
    /// errorOccurred naming the rule) if validateRobot rejects it.
    bool setRobot(const Robot& robot);
    /// The mean base wrench of the next tareSamples finite samples (calibrated, before the old
    /// tare) becomes the tare, minus the robot's own weight: the estimator's input must keep the
    /// weight (CONVENTIONS.md, "Base wrench"), so the tare removes only what the model does not
    /// explain, i.e. the sensor's bias and anything hanging on the robot while taring. Tare with
    /// nothing but the robot on the sensor. The weight is the base wrench of the robot's own
    /// weight on its Algorithm 1 shape at the configuration of that moment (a fixed point:
    /// weight -> shape -> weight, a few iterations). With estimator.gravity off the model has no
    /// weight and the tare removes everything. The filter restarts when the tare changes.
    void requestTare();
    /// Back to no tare (the sensor's own calibration tare still applies). A tare survives
    /// stop() / start(), not setRobot().
    void clearTare();
    /// Replay: the tares of the session being replayed (session::recordedTares(events)), applied
    /// in band by sample time, so a replay reproduces what the operator saw: before each
    /// sample, the tare in force at its t is set (SamplePipeline::setTare): the last recorded
    /// at a time before t (a tare recorded at sample t_k was applied live after that sample,
    /// SamplePipeline::condition), none before the first. After a jump in t (a seek, see
    /// "Seeks") the one in force at the target. Empty: off (the default; a live rig). Any
    /// thread; it takes effect between two samples, without restarting anything else, and
    /// holds across stop() / start(). requestTare() / clearTare() still act, until the next
    /// recorded tare or seek.
    void setRecordedTares(std::vector<session::RecordedTare> tares);

    /// The tare the estimator applies now (base frame; zero: none) and the host time of the
    /// sample after which it is in force (ctr/tare_rule.h). Any thread, lock-free; follows
    /// every change (requestTare, clearTare, a new robot, a replay's recorded tares) within a
    /// sample. The recorder writes it as the session's first tare event, so that a recording
    /// started after a tare replays tared from its first sample.
    struct TareInForce {
        bool set = false;
        Wrench tare_B;
        std::int64_t sinceHostNs = 0;
    };
    TareInForce tareInForce() const noexcept;

    /// The settings and robot last given (applied, or about to be). Thread-safe copies.
    WorkerSettings settings() const;
    Robot robot() const;

    /// The latest-value slot. One reader (the GUI thread): update(), then read front().
    TripleBuffer<Snapshot>& output() noexcept { return m_output; }

    /// Every processed sample's wrench for the plots: the calibrated, tared input and the
    /// filtered one, base frame. One reader (the GUI thread) drains it at display rate; when
    /// nobody drains it (window hidden) the newest samples are dropped, never waited for.
    struct PlotSample {
        double t = 0;
        Wrench input_B;
        Wrench filtered_B;
    };
    SpscQueue<PlotSample>& plotSamples() noexcept { return m_plotSamples; }

    // --- Recording (record_tap.h) ---
    /// From now on every sample the worker takes is copied into `tap` (null: recording stops).
    /// Works while running, without stopping the worker: returns once the worker has adopted
    /// `tap` and let go of the previous tap, which it never touches again (at most one round of
    /// the loop: one sample, a settings rebuild, or an idle sleep of <= 1 ms; the calling
    /// thread polls every 20 us meanwhile); while stopped, at once. Replacing one tap by
    /// another hands over between two samples: each sample lands in exactly one. The tap stays
    /// attached across stop() / start() (RigRunner restarts the worker to swap a device; a
    /// recording goes on), so detach it (setRecordTap(nullptr)) before destroying it. Call on
    /// the thread that calls start() and stop().
    void setRecordTap(RecordTap* tap);
    /// The tap last given to setRecordTap() (null: none).
    RecordTap* recordTap() const noexcept { return m_tapRequest.load(std::memory_order_relaxed); }

    /// Averaging windows over the conditioned base wrench (wrench_window.h; the sweep's holds):
    /// every sample taken is offered to them, skipped ones counted. One controlling thread.
    WrenchWindows& wrenchWindows() noexcept { return m_windows; }

signals:
    void stateChanged(bool running);
    void errorOccurred(const QString& message);
    /// A requestTare() finished: tare_B (base frame, moment about B's origin, N and N·m) is
    /// now subtracted from every calibrated sample after the one at host time sampleHostNs
    /// (ctr::steadyNowNs() clock: the sample's stamp, else when the worker took it), the
    /// time a recording gives the tare event (SessionRecorder::addEvent). Once per tare,
    /// from the worker thread (connect queued), never per sample.
    void tareApplied(const ctr::Wrench& tare_B, qint64 sampleHostNs);

private:
    struct Engine;
    struct Loop;
    void run() noexcept;
    void reserveAllSlots(int joints);

    TripleBuffer<Snapshot> m_output;
    WrenchWindows m_windows;
    SpscQueue<PlotSample> m_plotSamples{(1 << 16) - 1};  // 8 s at 8 kHz
    std::unique_ptr<Loop> m_loop;  // the worker thread's state (between start and stop)

    std::array<QPointer<devices::Device>, kMaxDevices> m_devices{};  // GUI thread only
    std::array<devices::Capabilities, kMaxDevices> m_streams{};     // what each is used for

    std::thread m_thread;
    std::atomic<bool> m_stop{false};

    // Hand-over to the worker. Writers lock m_pendingMutex; the worker only try_locks it.
    mutable std::mutex m_pendingMutex;
    Robot m_robot;
    WorkerSettings m_settings;
    bool m_robotChanged = false;
    bool m_engineChanged = false;  // settings or robot: the worker rebuilds its engine
    std::vector<session::RecordedTare> m_recordedTares;  // setRecordedTares(), for start()
    std::vector<session::RecordedTare> m_taresHandOver;  // swapped with the loop's
    bool m_taresChanged = false;
    std::atomic<bool> m_pending{false};

    std::mutex m_configWriteMutex;  // TripleBuffer has one writer: serialise setConfiguration()
    TripleBuffer<Configuration> m_guiConfiguration;

    std::atomic<bool> m_tareRequested{false}, m_tareCleared{false};
    Wrench m_savedTare;  // the tare across stop() / start() (GUI thread, thread not running)
    // tareInForce(): a sequence lock over the tare and its time (publishTare).
    void publishTare(const Wrench& tare_B, std::int64_t sinceHostNs) noexcept;
    std::atomic<std::uint64_t> m_tareSeq{0};
    std::array<std::atomic<double>, 6> m_tareValues{};
    std::atomic<std::int64_t> m_tareSince{0};

    // Recording hand-over (setRecordTap): the GUI thread stores the tap, then bumps the
    // request generation; the worker, at the top of each loop round, adopts the tap of a new
    // generation and acknowledges it. setRecordTap waits for the acknowledgement (or the end of
    // the loop), so the worker never uses a tap after it returns.
    std::atomic<RecordTap*> m_tapRequest{nullptr};
    std::atomic<std::uint64_t> m_tapRequestGen{0}, m_tapAckGen{0};
    std::atomic<bool> m_loopEnded{true};  // the thread no longer runs the loop
};

}  // namespace ctr::pipeline

Q_DECLARE_METATYPE(ctr::Wrench)
