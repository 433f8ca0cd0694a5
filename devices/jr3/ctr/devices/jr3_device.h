#pragma once
/// The JR3 PCI force/torque sensor as a device (kind "jr3", URI
/// `jr3:///dev/jr3?channel=0&filter=0&rate_hz=8000&ioctl_version=new&left_handed=0`), over the
/// jr3pci-linux character device through the protocol library (ctr/devices/jr3_protocol.h).
///
/// - start(): opens the device file and reads the channel's full scales (a missing file, a
///   channel the board lacks or the other ioctl numbering: start() fails with the reason; the
///   rest of a rig runs on and the rig retries with back-off).
/// - The thread reads one sample of the chosen DSP filter per period, paced by absolute
///   deadlines (t_k = t_0 + k / rate_hz; clock_nanosleep(TIMER_ABSTIME) on the steady clock,
///   timer slack 1 ns), never by sleeps of a period: a late read does not shift the ones after
///   it. A read that starts a whole period or more after its deadline has missed it; the slots
///   it passed are skipped (the DSP holds one value: reading it twice in a burst gives nothing)
///   and counted (deadlineStats()). Samples: sequence 0, 1, 2, ... without gaps (a missed slot
///   is a missed deadline, not a lost sample), t = the deadline in s since start(), hostNs the
///   instant the read began.
/// - Flags: an axis beyond its full scale (|counts| > 16384) sets SampleFlag::Saturated; with
///   a backend that has the DSP error word (Jr3Io::errorWord; the stock driver has none),
///   its saturation bits set Saturated and a watchdog, bad calibration CRC or busy DSP sets
///   DeviceError. A change of the condition is reported (errorOccurred, lastError(), the
///   state stays Running) at most once a second, with the bits' names.
/// - A failing read (the board gone: ENODEV, EIO): the message names the call and errno; state
///   Reconnecting; the file is closed and reopened every 0.5 s until it answers again, then
///   Running with the sequence continuing.
/// - DSP zero offsets (the DSP's own tare, ZEROOFFS): at start with zero_offsets_at_start, and
///   on request (requestZeroOffsets(), any thread: done before the next read).
/// - Waiting: `pacing=sleep` (default) sleeps to each deadline and asks for SCHED_FIFO
///   (realtime_priority, default 50; normal scheduling with a warning where the process may not
///   have it); `pacing=spin` busy-waits to each deadline (sleeping through all but the last 2 ms
///   of long periods), which keeps one core busy at 8 kHz. Measured on a 2-core virtual machine
///   at 8 kHz (docs/hardware.md): sleep with SCHED_FIFO 0.2 % of deadlines missed, idle or
///   busy; spin 0.16 % beside the estimator worker but 36 % on a busy machine.

#include <QJsonObject>
#include <QString>

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>

#include "ctr/devices/device.h"
#include "ctr/devices/device_factory.h"
#include "ctr/devices/jr3_protocol.h"
#include "ctr/devices/settings_schema.h"

namespace ctr::devices {

/// The JR3 device's settings; JSON keys in brackets, ranges and defaults are
/// jr3SettingsSchema()'s (those of this struct).
struct Jr3Settings {
    QString device = QStringLiteral("/dev/jr3");  ///< ["device"] the URI's path
    int channel = 0;                              ///< ["channel"] 0..3
    int filter = 0;                               ///< ["filter"] 0 (unfiltered)..6
    double rateHz = 8000;                         ///< ["rate_hz"] 1..8000 reads per second
    /// ["ioctl_version"] "new" (jr3pci-linux since 2017, 11 requests per channel) or "old"
    /// (10 per channel): must match the module loaded.
    Jr3IoctlVersion ioctlVersion = Jr3IoctlVersion::New;
    bool leftHanded = false;        ///< ["left_handed"] negate x and mx
    bool zeroOffsetsAtStart = false;  ///< ["zero_offsets_at_start"] ZEROOFFS once started
    /// ["pacing"] how the thread waits for a deadline: "sleep" (clock_nanosleep to the
    /// deadline with SCHED_FIFO where allowed: the core is free, and a busy machine cannot
    /// delay it) or "spin" (busy-waits to each deadline at normal priority: one core busy; the
    /// fewest missed deadlines on an otherwise idle machine, many on a busy one, where the
    /// scheduler shares that core).
    enum class Pacing { Spin, Sleep } pacing = Pacing::Sleep;
    /// ["realtime_priority"] 0..99, with "sleep" pacing: SCHED_FIFO priority of the polling
    /// thread where the process may have it (else normal scheduling, with a warning once);
    /// 0: normal. A spinning thread never takes SCHED_FIFO (it would starve its core until the
    /// kernel's real-time throttling stops it for 50 ms of every second).
    int realtimePriority = 50;
    std::size_t queueCapacity = 16384;  ///< ["queue_capacity"] 256..1048576 wrench samples

    /// jr3SettingsSchema().validate(json). Throws DeviceFactory::SettingsError naming the key.
    static Jr3Settings fromJson(const QJsonObject& json);
    QJsonObject toJson() const;
    Jr3ReaderConfig readerConfig() const;
};

const SettingsSchema& jr3SettingsSchema();

/// The pacing figures of a run (all since the device was made).
struct Jr3DeadlineStats {
    std::int64_t deadlines = 0;  ///< reads begun on time or late (one per slot taken)
    std::int64_t missed = 0;     ///< slots skipped: a read began >= one period after its deadline
    std::int64_t maxLateNs = 0;  ///< the latest start of a read after its deadline
    std::int64_t readErrors = 0;  ///< failed reads (each starts a reconnect)
    /// missed / (deadlines + missed): the fraction of slots without a read.
    double missedFraction() const {
        const std::int64_t total = deadlines + missed;
        return total > 0 ? double(missed) / double(total) : 0.0;
    }
};

class Jr3Device : public Device {
    Q_OBJECT

public:
    /// `io` is the seam in front of open/ioctl/close (posixJr3Io() for the real driver; a fake in
    /// tests); it must outlive the device. Throws DeviceFactory::SettingsError for settings out
    /// of range.
    explicit Jr3Device(const Jr3Settings& settings, Jr3Io& io = posixJr3Io(),
                       QObject* parent = nullptr);
    ~Jr3Device() override;

    QString kind() const override { return QStringLiteral("jr3"); }
    double nominalSampleRateHz() const override { return m_settings.rateHz; }
    /// The largest force and moment full scales of the channel as read at start (N, N·m), so
    /// the gate never refuses what the sensor measures; each axis beyond its own full scale is
    /// flagged Saturated by the device. Unknown (infinite) before the first start.
    FullScale fullScale() const override;
    const Jr3Settings& settings() const { return m_settings; }
    /// The full scales read at the last start (fx, fy, fz in N; mx, my, mz in dN·m).
    Jr3ForceArray hardwareFullScales() const;

    /// Any thread: the DSP's zero offsets (ZEROOFFS) before the next read.
    void requestZeroOffsets() noexcept { m_zeroRequested.store(true, std::memory_order_release); }
    /// Zero-offset requests the DSP carried out.
    std::int64_t zeroOffsetsDone() const noexcept {
        return m_zeroDone.load(std::memory_order_acquire);
    }
    /// Thread-safe.
    Jr3DeadlineStats deadlineStats() const noexcept;
    /// Whether the polling thread got SCHED_FIFO at its last start.
    bool realtimeScheduling() const noexcept { return m_realtime.load(std::memory_order_acquire); }

protected:
    bool open(QString& error) override;
    void run() override;
    void close() override;

private:
    /// Sleeps until the steady-clock instant `deadlineNs` (false: stop was requested).
    bool waitUntil(std::int64_t deadlineNs);
    /// The read failed: Reconnecting, reopen every 0.5 s; false when stopped meanwhile.
    bool reconnect(const char* message);
    void reportCondition(std::uint32_t flags, std::uint16_t errorWord, std::int64_t nowNs);
    /// After the reader opened: its full scales become fullScale() and hardwareFullScales().
    void takeFullScales();

    const Jr3Settings m_settings;
    std::unique_ptr<Jr3Reader> m_reader;  // used by the device thread between open() and close()
    mutable std::mutex m_fullScalesMutex;  // a copy of a plain value, never held longer
    Jr3ForceArray m_fullScales{};
    std::atomic<double> m_fullForce{std::numeric_limits<double>::infinity()};
    std::atomic<double> m_fullMoment{std::numeric_limits<double>::infinity()};
    std::atomic<bool> m_zeroRequested{false};
    std::atomic<bool> m_realtime{false};
    bool m_warnedRealtime = false;  // device thread
    std::atomic<std::int64_t> m_zeroDone{0};
    std::atomic<std::int64_t> m_deadlines{0}, m_missed{0}, m_maxLateNs{0}, m_readErrors{0};
    std::int64_t m_originNs = 0;  // t = 0: the first start
    std::int64_t m_sequence = 0;
    // The condition last reported (flags and error word) and when.
    std::uint32_t m_reportedFlags = 0;
    std::uint16_t m_reportedWord = 0;
    std::int64_t m_reportedNs = 0;
};

/// The factory (the plugin's root object derives from it).
class Jr3Factory : public QObject, public DeviceFactory {
    Q_OBJECT
    Q_INTERFACES(ctr::devices::DeviceFactory)

public:
    QString kind() const override { return QStringLiteral("jr3"); }
    QString displayName() const override { return QStringLiteral("JR3 PCI F/T sensor"); }
    SettingsSchema settingsSchema() const override;
    QStringList uriSchemes() const override;
    /// Yes if the device file opens and the channel's full scales read back positive; No if
    /// the file does not exist; Unknown if it exists but does not answer (permissions, the
    /// other ioctl numbering, a channel the board lacks).
    Presence probe(const QJsonObject& settings) const override;
    Device* create(const QJsonObject& settings, QObject* parent = nullptr) const override;
};

}  // namespace ctr::devices
