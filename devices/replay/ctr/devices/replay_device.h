#pragma once
/// A recorded session played into the pipeline like a live rig (issue 11, "Replay review"):
/// kind "replay", URI `replay://?session=DIR&speed=1&autoplay=1&start_s=0&loop=0&loop_from_s=0&
/// loop_to_s=0` (DIR percent-encoded, absolute or relative to the working folder).
///
/// - start() opens the session (ctr::session::Session), builds what its indexes do not cover
///   (after a crash, or a session without them; the GUI does that beforehand, in the
///   background, with progress) and reads markers.csv; a missing or invalid folder fails start()
///   with "replay: <folder>: <reason>".
/// - The thread plays the session with its original timing (ctr/devices/replay_playback.h):
///   each item is pushed at its absolute deadline anchor + (t - t_anchor) / speed on the host's
///   steady clock (never by sleeps of a period, so lateness does not accumulate), waiting on a
///   condition variable that a control call or stop() cuts short. Wrench samples: sequence =
///   the recorded seq, t = the recorded session t, raw_S and flags as recorded, hostNs = the
///   host time at which the sample is pushed (steadyNowNs()), so that the worker's host-clock
///   alignment of configurations and markers holds. Configurations (config.csv) and marker
///   frames (markers.csv, in W, in the correspondence's order: markerNames()) in time order
///   alongside, with hostNs stamped the same way. Every sample is pushed, at any speed (above
///   1x the worker may skip estimates, EstimatorWorker::maxBacklog): when the wrench queue is
///   full the thread waits for room instead of dropping (a file can wait), and after a wait of
///   more than 50 ms the clock resumes from that sample (no burst).
/// - Paused: nothing is pushed. At the end: the last sample stays the position, playback
///   pauses (state stays Running; playingChanged(false), atEnd()) unless a loop is set.
/// - Control from any thread (the GUI's), through a small mailbox the thread drains (a mutex
///   held only to copy a command): play, pause, setSpeed, seek, stepForward, stepBack, jump,
///   toStart, toEnd, setLoop, clearLoop. Each navigation lands exactly on one recorded sample
///   and pushes it at once (paused or not), preceded by the configuration in force there and
///   the newest marker frame (<= 1 s old), then emits seeked(t) (queued to the GUI: clear the
///   plots; the estimator worker restarts its filter by itself at the jump in t). A
///   step pauses. Calls made before start() are carried out once it runs.

#include <QJsonObject>
#include <QString>
#include <QStringList>

#include <array>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>

#include "ctr/devices/device.h"
#include "ctr/devices/device_factory.h"
#include "ctr/devices/replay_playback.h"
#include "ctr/devices/settings_schema.h"

namespace ctr::devices {

/// The replay device's settings; JSON keys in brackets (replaySettingsSchema()).
struct ReplaySettings {
    QString session;       ///< ["session"] the session folder (required)
    double speed = 1.0;    ///< ["speed"] 0.1..10
    bool autoplay = true;  ///< ["autoplay"] play once started (else paused on the first sample)
    double startS = 0;     ///< ["start_s"] the first position: the first sample at or after it
    bool loop = false;     ///< ["loop"] loop [loop_from_s, loop_to_s]
    double loopFromS = 0;  ///< ["loop_from_s"]
    double loopToS = 0;    ///< ["loop_to_s"] 0: the session's end
    std::size_t queueCapacity = 16384;  ///< ["queue_capacity"] 256..1048576 wrench samples

    /// replaySettingsSchema().validate(json). Throws DeviceFactory::SettingsError naming the key.
    static ReplaySettings fromJson(const QJsonObject& json);
    QJsonObject toJson() const;
};

const SettingsSchema& replaySettingsSchema();

class ReplayDevice : public Device {
    Q_OBJECT

public:
    /// Throws DeviceFactory::SettingsError for settings out of range. Reads nothing but
    /// session.json's estimator rate (for nominalSampleRateHz() before start; silently).
    explicit ReplayDevice(const ReplaySettings& settings, QObject* parent = nullptr);
    ~ReplayDevice() override;

    QString kind() const override { return QStringLiteral("replay"); }
    /// The session's estimator.sample_rate_hz, or 1 / the median step of the first block (known
    /// once started; 0 before if session.json has no rate).
    double nominalSampleRateHz() const override { return m_rateHz.load(std::memory_order_acquire); }
    const ReplaySettings& settings() const { return m_settings; }

    // ---- Control: any thread; carried out by the device thread within a wake-up ----
    // Slots and Q_INVOKABLE, so that a device made by the plugin (whose ReplayDevice
    // meta-object is the plugin library's) is driven by name: QMetaObject::invokeMethod(dev,
    // "seek", Q_ARG(double, t)), connect(dev, SIGNAL(seeked(double)), ...).
public slots:
    void play();
    void pause();
    /// To the first sample at or after t (the last if none, the first if t is before it).
    void seek(double t);
    void stepForward();
    void stepBack();
    void jump(double seconds);
    void toStart();
    void toEnd();
    void clearLoop();

public:
    /// Refused (false, `reason` set if given) outside 0.1..10; then nothing is queued.
    Q_INVOKABLE bool setSpeed(double speed, QString* reason = nullptr);
    /// Refused (false, `reason`) if the range is not finite or t1 <= t0; a range without a
    /// sample is refused by the thread (errorOccurred with the reason, state stays Running).
    Q_INVOKABLE bool setLoop(double t0, double t1, QString* reason = nullptr);

    // ---- State: thread-safe reads ----
    /// The current sample's session t (the last pushed, or the target of a navigation).
    Q_INVOKABLE double position() const noexcept {
        return m_position.load(std::memory_order_acquire);
    }
    /// Its index among the session's samples.
    std::uint64_t positionIndex() const noexcept { return m_index.load(std::memory_order_acquire); }
    Q_INVOKABLE bool playing() const noexcept { return m_playing.load(std::memory_order_acquire); }
    Q_INVOKABLE bool atEnd() const noexcept { return m_atEnd.load(std::memory_order_acquire); }
    Q_INVOKABLE double speed() const noexcept { return m_speed.load(std::memory_order_acquire); }
    /// Known once started: the session's span and size.
    Q_INVOKABLE double firstT() const noexcept { return m_firstT.load(std::memory_order_acquire); }
    Q_INVOKABLE double lastT() const noexcept { return m_lastT.load(std::memory_order_acquire); }
    std::uint64_t sampleCount() const noexcept { return m_count.load(std::memory_order_acquire); }
    /// Navigations carried out (seeks, steps, jumps, loop wraps).
    std::uint64_t navigations() const noexcept {
        return m_navigations.load(std::memory_order_acquire);
    }
    /// Times the thread waited for room in the wrench queue.
    std::int64_t queueWaits() const noexcept {
        return m_queueWaits.load(std::memory_order_relaxed);
    }
    /// Set at start(): the marker names in the order of the frames' markers, and what the
    /// player could not use (ReplayPlayer::notes()). Read them on the thread that started it.
    const std::vector<std::string>& markerNames() const { return m_markerNames; }
    const std::vector<std::string>& notes() const { return m_notes; }

signals:
    /// After each navigation (seek, step, jump, start, end, a loop's wrap) once its sample is
    /// pushed: `t` its session time. From the device thread (queued to the GUI).
    void seeked(double t);
    /// Playback started or paused (also at the end of the session).
    void playingChanged(bool playing);

protected:
    bool open(QString& error) override;
    void run() override;
    void close() override;
    void interrupt() override;

private:
    enum class Op : std::uint8_t {
        Play,
        Pause,
        Speed,
        Seek,
        StepForward,
        StepBack,
        Jump,
        ToStart,
        ToEnd,
        Loop,
        ClearLoop
    };
    struct Command {
        Op op = Op::Play;
        double a = 0, b = 0;
    };
    void post(Op op, double a = 0, double b = 0);
    /// Device thread: carries out the queued commands.
    void applyCommands();
    /// Device thread: pushes one item (waits for room in a full wrench queue).
    void push(const ReplayItem& item);
    void publishState();

    const ReplaySettings m_settings;
    std::unique_ptr<session::Session> m_session;  // between open() and close()
    std::unique_ptr<ReplayPlayer> m_player;       // the device thread's, between open() and close()
    MarkerFrame m_frame;                          // the frame being pushed (no allocation)
    std::vector<std::string> m_markerNames, m_notes;

    static constexpr std::size_t kMailbox = 64;
    std::mutex m_mailMutex;  // held to copy a command in or out, and by the thread's wait
    std::condition_variable m_mailWake;
    std::array<Command, kMailbox> m_mail{};
    std::size_t m_mailHead = 0, m_mailCount = 0;
    bool m_wakeForStop = false;

    std::atomic<double> m_rateHz{0}, m_position{0}, m_speed{1}, m_firstT{0}, m_lastT{0};
    std::atomic<std::uint64_t> m_index{0}, m_count{0}, m_navigations{0};
    std::atomic<bool> m_playing{false}, m_atEnd{false};
    std::atomic<std::int64_t> m_queueWaits{0};
    std::uint64_t m_signalledNavigations = 0;  // device thread
    bool m_signalledPlaying = false;           // device thread
};

/// The factory (the plugin's root object derives from it).
class ReplayFactory : public QObject, public DeviceFactory {
    Q_OBJECT
    Q_INTERFACES(ctr::devices::DeviceFactory)

public:
    QString kind() const override { return QStringLiteral("replay"); }
    QString displayName() const override { return QStringLiteral("Session replay"); }
    SettingsSchema settingsSchema() const override;
    QStringList uriSchemes() const override;
    /// Yes if the folder holds a session.json that reads, No otherwise.
    Presence probe(const QJsonObject& settings) const override;
    Device* create(const QJsonObject& settings, QObject* parent = nullptr) const override;
};

}  // namespace ctr::devices
