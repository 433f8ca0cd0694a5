#pragma once
/// The ATI Net F/T sensor (kind "netft", URI `netft://192.168.1.1:49152?counts_per_force=1000000`):
/// RDT over UDP with POSIX sockets on the device thread (issue 10; protocol facts:
/// ../shared/spec/DEVICES.md, "ATI Net F/T"; the bytes: ctr/devices/netft_protocol.h).
///
/// Start: the address is resolved and a UDP socket connect()ed to address:port in open() (an
/// unresolvable name fails start() with the name and the resolver's reason). With
/// read_calibration, the thread first reads the counts per unit over TCP (READCALINFO at
/// address:calibration_port, netFtScaleSI) and uses them instead of counts_per_force/torque; a
/// refused, silent or broken answer is an Error naming the address and what was wrong. Then it
/// sends the start request (StartRealTime, sample_count 0 = endless). If no record arrives
/// within 4 x timeout_s (the start resent every timeout_s), or the host refuses (ICMP port
/// unreachable), the device goes to Error with a message naming address:port: the rig restarts
/// it with back-off (pipeline/rig_runner.h).
///
/// Per datagram (allocates nothing, never throws): stamped hostNs = steadyNowNs() at receive
/// (SO_TIMESTAMP is not used: its clock is CLOCK_REALTIME, not the steady clock every device
/// shares); then RdtStream (ctr/devices/netft_protocol.h, the pure part of this path) decides:
/// a datagram that is not 36 bytes is garbage: counted (stats().garbage), never pushed (at most
/// one message a second says so); otherwise its RdtSequenceTracker classifies rdt_sequence:
/// - Next, Gap: pushed; a gap of d counts d - 1 lost (reportLost, lostSamples());
/// - Reordered (late, within the window) and Duplicate: counted, not pushed. A late record is
///   dropped because the estimator's filter takes samples in time order and wants the present
///   (its out-of-order counter then stays a count of gaps);
/// - First (after each start request) and Restart (the sensor's sequence jumped, e.g. back to 1
///   after a reboot): pushed, a new stream, nothing counted lost. A restart less than the
///   tracker's window (1024) behind the old stream's newest number first looks like duplicates:
///   three in a row that count up by one are taken as the new stream (the first two of it are
///   counted as duplicates and not pushed).
/// The sample: sequence = the stream's position extended to 64 bits, continuing across wraps,
/// restarts and reconnections (from 0; a gap of d skips d - 1 numbers, so the estimator's
/// out-of-order counter sees every loss); t = ft_sequence (the sensor's internal sample counter,
/// unwrapped with 32-bit serial arithmetic) / ft_rate_hz, the sensor's clock; raw_S =
/// rdtWrench() in N and N·m; status word non-zero -> SampleFlag::DeviceError (the estimate is
/// then marked, never valid), and on each change of the word an errorOccurred with
/// rdtStatusText() (lastError()), and one when it is back to 0.
///
/// Silence: no record for timeout_s -> state Reconnecting, errorOccurred saying so, the start
/// request resent every timeout_s (the sensor serves one client: a second client that sent
/// start took the stream, and this resend takes it back; a sensor power-cycled needs it too).
/// When records come back: state Running, a message giving the outage and the time from the
/// last resend (stats().lastOutageS, stats().reconnects).
///
/// Stop: interrupt() writes an eventfd the thread polls beside the socket, so stop() returns at
/// once; the thread sends the Stop request before it returns.

#include <QJsonObject>
#include <QString>

#include <atomic>
#include <cstdint>
#include <mutex>
#include <optional>

#include "ctr/devices/device.h"
#include "ctr/devices/device_factory.h"
#include "ctr/devices/netft_protocol.h"

namespace ctr::devices {

/// The Net F/T's settings; JSON keys in brackets, ranges and defaults those of
/// netftSettingsSchema() (this struct's).
struct NetFtSettings {
    QString address;               ///< ["address"] URI host, mandatory: IP or host name
    int port = kNetFtRdtPort;      ///< ["port"] URI port, RDT UDP port, 1..65535
    double countsPerForce = 1e6;   ///< ["counts_per_force"] 1/N, 1..1e9
    double countsPerTorque = 1e6;  ///< ["counts_per_torque"] 1/(N·m), 1..1e9
    double rateHz = 1000;          ///< ["rate_hz"] 1..7000, the RDT output rate set on the sensor
    bool readCalibration = false;  ///< ["read_calibration"] counts per unit from READCALINFO
    int calibrationPort = kNetFtTcpPort;  ///< ["calibration_port"] TCP port, 1..65535
    double timeoutS = 0.25;        ///< ["timeout_s"] 0.01..10 s of silence before resending start
    double ftRateHz = 7000;        ///< ["ft_rate_hz"] 1..1e6, ft_sequence counts per second
    double fullScaleForceN = 0;    ///< ["full_scale_force_n"] 0..1e6 N per axis, 0: unknown
    double fullScaleMomentNm = 0;  ///< ["full_scale_moment_nm"] 0..1e5 N·m per axis, 0: unknown

    /// netftSettingsSchema().validate(json). Throws DeviceFactory::SettingsError.
    static NetFtSettings fromJson(const QJsonObject& json);
    QJsonObject toJson() const;
};

/// The schema (kind "netft"): the keys of the planned schema (tests/devices/example_factories.h:
/// address, port, counts_per_force, counts_per_torque, rate_hz) and read_calibration,
/// calibration_port, timeout_s, ft_rate_hz, full_scale_force_n, full_scale_moment_nm.
const SettingsSchema& netftSettingsSchema();

/// What the device thread has seen since start(). Read with NetFtDevice::stats(), any thread.
struct NetFtStats {
    std::uint64_t received = 0;    ///< 36-byte records received
    std::uint64_t pushed = 0;      ///< records pushed as samples (or dropped at a full queue)
    std::uint64_t garbage = 0;     ///< datagrams of another size, ignored
    std::uint64_t lost = 0;        ///< sequence numbers skipped by gaps (late ones included)
    std::uint64_t late = 0;        ///< arrived late within the window (reordered), not pushed
    std::uint64_t duplicates = 0;  ///< seen twice, not pushed
    std::uint64_t restarts = 0;    ///< sequence jumps taken as a new stream
    std::uint64_t flagged = 0;     ///< samples pushed with a non-zero status word
    std::uint64_t starts = 0;      ///< start requests sent
    std::uint64_t reconnects = 0;  ///< silences that ended with data again
    double lastOutageS = 0;        ///< the last silence: last record -> next record, s
    double lastReconnectS = 0;     ///< the last silence: last start resent -> next record, s
    std::uint32_t status = 0;      ///< the newest record's status word
};

class NetFtDevice : public Device {
    Q_OBJECT

public:
    /// Throws DeviceFactory::SettingsError for settings the schema refuses.
    explicit NetFtDevice(const NetFtSettings& settings, QObject* parent = nullptr);
    ~NetFtDevice() override;

    QString kind() const override { return QStringLiteral("netft"); }
    double nominalSampleRateHz() const override { return m_settings.rateHz; }
    /// full_scale_force_n / full_scale_moment_nm; unknown (infinite) where 0.
    FullScale fullScale() const override;
    const NetFtSettings& settings() const { return m_settings; }

    NetFtStats stats() const;
    /// The counts per N and N·m in use: the settings', or READCALINFO's once read.
    NetFtScale scale() const;
    /// The READCALINFO answer, once read (read_calibration).
    std::optional<NetFtCalibration> calibration() const;

protected:
    bool open(QString& error) override;
    void run() override;
    void close() override;
    void interrupt() override;

private:
    bool readCalibration();
    void sendRequest(RdtCommand command) noexcept;
    void handleDatagram(const std::uint8_t* data, std::size_t size, std::int64_t nowNs) noexcept;
    void statusChanged(std::uint32_t status);
    QString peer() const;

    const NetFtSettings m_settings;
    int m_socket = -1;
    int m_wake = -1;  // eventfd: interrupt() -> the thread's poll

    mutable std::mutex m_scaleMutex;  // m_scale, m_calibration (written once per start)
    NetFtScale m_scale;
    std::optional<NetFtCalibration> m_calibration;

    // Counters: written by the device thread, read by stats().
    struct Atomics {
        std::atomic<std::uint64_t> received{0}, pushed{0}, garbage{0}, lost{0}, late{0},
            duplicates{0}, restarts{0}, flagged{0}, starts{0}, reconnects{0};
        std::atomic<double> lastOutageS{0}, lastReconnectS{0};
        std::atomic<std::uint32_t> status{0};
    } m_stats;

    // Device thread only.
    NetFtScale m_threadScale;
    RdtStream m_stream;  // decode, sequence tracking, positions, ft_sequence unwrapped
    std::uint32_t m_lastStatus = 0;
    std::int64_t m_lastDataNs = 0;
    std::int64_t m_lastGarbageMessageNs = 0;
};

/// The plugin's factory (kind "netft", scheme "netft"). probe(): with read_calibration, a
/// READCALINFO exchange (0.3 s at most): Yes if it answers, No if not; without it, No for a name
/// that does not resolve and otherwise Unknown: RDT cannot be asked without starting a stream,
/// which would take it from a client already reading it.
class NetFtFactory : public QObject, public DeviceFactory {
    Q_OBJECT
    Q_INTERFACES(ctr::devices::DeviceFactory)

public:
    QString kind() const override { return QStringLiteral("netft"); }
    QString displayName() const override { return QStringLiteral("ATI Net F/T"); }
    SettingsSchema settingsSchema() const override;
    QStringList uriSchemes() const override;
    Presence probe(const QJsonObject& settings) const override;
    Device* create(const QJsonObject& settings, QObject* parent = nullptr) const override;
};

}  // namespace ctr::devices
