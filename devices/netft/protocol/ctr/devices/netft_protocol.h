#pragma once
/// The ATI Net F/T protocol as plain C++20 (no Qt, no sockets): what the Net F/T sensor plugin
/// sends and reads, tested without hardware (issue 10; protocol facts: ../shared/spec/DEVICES.md,
/// "ATI Net F/T"). Every field on the wire is big-endian.
///
/// - RDT over UDP port 49152: encodeRdtRequest() makes the 8-byte request (start, stop, bias),
///   decodeRdtResponse() reads the 36-byte record (sequences, status, six int32 counts);
///   rdtWrench() turns counts into SI with a checked NetFtScale.
/// - rdtStatusIsError() / rdtStatusText(): the status word (non-zero = an error condition).
/// - RdtSequenceTracker: loss, reordering, duplicates, the uint32 wrap and sensor restarts from
///   the stream of rdt_sequence values.
/// - READCALINFO over TCP port 49151: encodeCalInfoRequest() (20 bytes) and
///   decodeCalInfoResponse() (24 bytes: units, counts per unit, scale factors); netFtScaleSI()
///   turns it into counts per newton and per newton-metre.
///
/// Decoders never throw and allocate only the message of an error; setup values (NetFtScale)
/// throw NetFtScale::Error when invalid.

#include <array>
#include <bitset>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>

namespace ctr::devices {

/// UDP port of RDT (raw data transfer) and TCP port of the calibration/command interface.
inline constexpr std::uint16_t kNetFtRdtPort = 49152;
inline constexpr std::uint16_t kNetFtTcpPort = 49151;
/// The first field of every RDT request and of the READCALINFO answer.
inline constexpr std::uint16_t kNetFtHeader = 0x1234;
inline constexpr std::size_t kRdtRequestBytes = 8;
inline constexpr std::size_t kRdtResponseBytes = 36;

/// RDT commands. Stop and StartRealTime are the documented pair (DEVICES.md); StartBuffered and
/// SetSoftwareBias are taken from third-party drivers (DEVICES.md marks them *check*).
enum class RdtCommand : std::uint16_t {
    Stop = 0x0000,
    StartRealTime = 0x0002,
    StartBuffered = 0x0003,
    SetSoftwareBias = 0x0042
};

/// The 8-byte RDT request: uint16 0x1234, uint16 command, uint32 sample_count (0 = endless),
/// big-endian. The count is 32 bits on the wire: a known third-party bug packs it as 16 bits,
/// so 70000 arrives as 4464.
std::array<std::uint8_t, kRdtRequestBytes> encodeRdtRequest(RdtCommand command,
                                                            std::uint32_t sampleCount);

/// One RDT record, as sent. counts: Fx, Fy, Fz, Tx, Ty, Tz in the sensor frame S, in counts
/// (rdtWrench() scales them).
struct RdtRecord {
    std::uint32_t rdtSequence = 0;  ///< per UDP packet, wraps at 2^32 (RdtSequenceTracker)
    std::uint32_t ftSequence = 0;   ///< per internal F/T sample of the sensor
    std::uint32_t status = 0;       ///< 0 = healthy (rdtStatusIsError)
    std::array<std::int32_t, 6> counts{};
    bool operator==(const RdtRecord&) const = default;
};

/// A packet or answer that breaks the format; `what` names the part and, for a wrong size, the
/// length received ("RDT response: 35 bytes, want 36").
struct NetFtDecodeError {
    std::string what;
};

using RdtDecodeResult = std::variant<RdtRecord, NetFtDecodeError>;

/// Reads one RDT response. Exactly kRdtResponseBytes bytes, else a NetFtDecodeError naming the
/// length (a null `data` is read as zero bytes). Never throws.
RdtDecodeResult decodeRdtResponse(const std::uint8_t* data, std::size_t size);

/// The sensor's side of RDT, for a fake sensor (devices/fakes/netft): the request as read and
/// the record as sent.
struct RdtRequest {
    std::uint16_t command = 0;  ///< RdtCommand value (an unknown one is kept as sent)
    std::uint32_t sampleCount = 0;
    bool operator==(const RdtRequest&) const = default;
};
using RdtRequestDecodeResult = std::variant<RdtRequest, NetFtDecodeError>;

/// Reads an 8-byte RDT request: exactly kRdtRequestBytes bytes with the 0x1234 header, else a
/// NetFtDecodeError naming the length or the header. The command is not judged. Never throws.
RdtRequestDecodeResult decodeRdtRequest(const std::uint8_t* data, std::size_t size);

/// The 36 bytes of `record` (the inverse of decodeRdtResponse). Never throws.
std::array<std::uint8_t, kRdtResponseBytes> encodeRdtResponse(const RdtRecord& record);

/// Counts per force unit and per torque unit, both finite and > 0 (typically 1,000,000; the
/// sensor publishes them in netftapi2.xml and through READCALINFO, netFtScaleSI()). For SI
/// results they must be counts per newton and counts per newton-metre.
class NetFtScale {
public:
    /// Thrown by the constructor for a value that is not finite and > 0; the message names it.
    class Error : public std::invalid_argument {
    public:
        using std::invalid_argument::invalid_argument;
    };
    /// Throws Error if countsPerForce or countsPerTorque is not finite and > 0.
    NetFtScale(double countsPerForce, double countsPerTorque);
    double countsPerForce() const { return m_countsPerForce; }
    double countsPerTorque() const { return m_countsPerTorque; }

private:
    double m_countsPerForce;
    double m_countsPerTorque;
};

/// The wrench of a record in the sensor frame S: f_S = counts[0..2] / countsPerForce (N),
/// tau_S = counts[3..5] / countsPerTorque (N·m), as {fx, fy, fz, tx, ty, tz}. Never throws.
std::array<double, 6> rdtWrench(const RdtRecord& record, const NetFtScale& scale);

/// True when the status word reports an error condition (any bit set: DEVICES.md, "non-zero
/// status = error condition").
constexpr bool rdtStatusIsError(std::uint32_t status) {
    return status != 0;
}
/// "ok" for 0, else "sensor status 0x80010000" (the raw word, 8 hex digits). The individual
/// bits are not named: no public source we could check gives the Net F/T's bit list (the
/// Ethernet Axia manual only says its 16-bit status is the upper half of this word), so the
/// word is shown as sent for the user to look up in the sensor's manual.
std::string rdtStatusText(std::uint32_t status);

/// What one rdt_sequence value was, relative to the stream so far (RdtSequenceTracker::feed).
enum class RdtSequenceEvent {
    First,      ///< the first value after construction or reset()
    Next,       ///< the one after the last (wrap 0xFFFFFFFF -> 0 included)
    Gap,        ///< ahead of the last by 2 .. kRdtMaxForwardGap: the ones between are lost
    Reordered,  ///< behind the last, within the window, and missing until now (late)
    Duplicate,  ///< the last again, or behind it within the window and already seen (or older
                ///< than the first value of this stream)
    Restart     ///< too far behind (beyond the window) or too far ahead: the sensor restarted
};

/// The totals of a tracker since construction or reset().
struct RdtSequenceCounts {
    std::uint64_t received = 0;    ///< values fed
    std::uint64_t lost = 0;        ///< skipped by gaps and not (yet) arrived late
    std::uint64_t reordered = 0;   ///< arrived late within the window (no longer lost)
    std::uint64_t duplicates = 0;  ///< seen twice (see RdtSequenceEvent::Duplicate)
    std::uint64_t restarts = 0;    ///< jumps treated as a new stream, no loss counted
    bool operator==(const RdtSequenceCounts&) const = default;
};

/// Late packets are recognised up to this many sequence numbers behind the newest (a power of
/// two, so that `sequence % window` stays consistent across the 2^32 wrap).
inline constexpr std::uint32_t kRdtReorderWindow = 1024;
/// The largest forward step counted as a gap (RFC 1982 serial-number arithmetic for 32 bits:
/// a is ahead of b when (a - b) mod 2^32 is in 1 .. 2^31 - 1).
inline constexpr std::uint32_t kRdtMaxForwardGap = 0x7FFF'FFFFu;

/// Loss and reordering from rdt_sequence, which counts UDP packets and wraps at 2^32.
/// The rule, with d = (sequence - last) mod 2^32 and b = (last - sequence) mod 2^32:
/// - d == 1: Next (0xFFFFFFFF -> 0 is Next, not a loss);
/// - 2 <= d <= kRdtMaxForwardGap: Gap, d - 1 counted lost (remembered as missing while they
///   stay within the window);
/// - d == 0: Duplicate;
/// - 1 <= b < kRdtReorderWindow: Reordered if that number was missing (lost - 1, reordered + 1),
///   else Duplicate; the newest value is unchanged;
/// - otherwise (b >= kRdtReorderWindow, i.e. d > kRdtMaxForwardGap and not within the window):
///   Restart, a new stream from this value: no loss is counted, the missing set is cleared.
///   A rebooted sensor starts again at small numbers, far behind the last one, so it is a
///   restart and never "four billion lost". Limitation: a reboot less than kRdtReorderWindow
///   packets into the old stream looks like late duplicates; the plugin calls reset() whenever
///   it (re)sends the start command, which covers that case.
/// O(1) per value amortised (a gap of n clears min(n, window) bits), no allocation, never
/// throws.
class RdtSequenceTracker {
public:
    /// Classifies `sequence` and updates the counts.
    RdtSequenceEvent feed(std::uint32_t sequence);
    const RdtSequenceCounts& counts() const { return m_counts; }
    /// The newest value in serial order, if any.
    std::optional<std::uint32_t> last() const;
    /// Forgets the stream and the counts.
    void reset();

private:
    RdtSequenceCounts m_counts;
    std::uint32_t m_last = 0;
    bool m_started = false;
    std::bitset<kRdtReorderWindow> m_missing;  ///< bit (n % window) for n in (last-window, last]
};

/// What RdtStream::feed() made of one datagram.
enum class RdtStreamOutcome {
    Push,       ///< a record to use: RdtStreamStep::sequence and ftSequence are set
    Garbage,    ///< not kRdtResponseBytes long: ignored
    Late,       ///< a record that arrived after a newer one (Reordered): dropped
    Duplicate,  ///< a record seen before: dropped
};

struct RdtStreamStep {
    RdtStreamOutcome outcome = RdtStreamOutcome::Garbage;
    /// The tracker's verdict on a 36-byte record (Restart also for a run of duplicates taken as
    /// a new stream, see RdtStream); First for garbage (not used).
    RdtSequenceEvent event = RdtSequenceEvent::First;
    RdtRecord record;             ///< the decoded record (36-byte datagrams)
    std::int64_t sequence = -1;   ///< Push: the record's position in the whole stream
    std::int64_t ftSequence = 0;  ///< Push: ft_sequence unwrapped to 64 bits
    std::uint32_t lost = 0;       ///< Push after a Gap of d: d - 1 numbers skipped
};

/// The plugin's per-datagram logic over the life of one device run, std only so that it is
/// tested and fuzzed without sockets: decode, RdtSequenceTracker, a position that numbers the
/// records pushed, and ft_sequence unwrapped.
/// - A datagram that is not 36 bytes is Garbage (checked before decoding: no message made).
/// - Next, Gap: Push; a gap of d advances the position by d (d - 1 lost), so that a consumer
///   sees the loss as a jump; Reordered: Late, Duplicate: Duplicate, neither pushed (a
///   consumer's filter wants time order and the present).
/// - First (the first record, and the first after newStream()) and Restart: Push, position + 1
///   (the first record ever: position 0), nothing lost.
/// - A restart less than kRdtReorderWindow behind the old stream's newest number reads as late
///   records or duplicates (RdtSequenceTracker's limitation). Two rules tell it apart: a record
///   behind by rdt_sequence but ahead by ft_sequence (the sensor's clock went on: a new stream
///   of a sensor that kept running) is a Restart at once, pushed; and, for a sensor that
///   rebooted (ft_sequence back near 0 too), kDuplicateRunRestart duplicates in a row that
///   count up by one are taken as the new stream (a Restart, pushed; the ones before it in the
///   run stay Duplicate). Genuine duplicates and late records are never ahead by ft_sequence,
///   and duplicates come between the records they repeat, never as such a run.
/// - ft_sequence unwraps by 32-bit serial arithmetic (steps up to 2^31 either way, 3.5 days at
///   7 kHz), from its first value; the position and ft_sequence continue across newStream().
/// O(1) per datagram, no allocation, never throws.
class RdtStream {
public:
    static constexpr int kDuplicateRunRestart = 3;

    RdtStreamStep feed(const std::uint8_t* data, std::size_t size) noexcept;
    /// The start request was sent again: the sensor numbers the new stream from 1, so the
    /// tracker forgets the old one; the position and ft_sequence carry on.
    void newStream() noexcept;
    /// Everything forgotten (a new run of the device).
    void reset() noexcept;
    /// True once a record was pushed since reset().
    bool pushedAny() const noexcept { return m_pushedAny; }
    /// The tracker's counts since the last newStream() or reset().
    const RdtSequenceCounts& trackerCounts() const noexcept { return m_tracker.counts(); }

private:
    RdtSequenceTracker m_tracker;
    bool m_pushedAny = false;
    std::int64_t m_position = -1;
    bool m_haveFt = false;
    std::uint32_t m_lastFt = 0;
    std::int64_t m_ft = 0;
    int m_dupRun = 0;
    std::uint32_t m_dupLast = 0;
};

/// READCALINFO over TCP port 49151. The layout below is the one ATI's Ethernet Axia manual
/// (document 9610-05-Ethernet Axia-09, sections 10.4 and 10.5) gives for its Net F/T-compatible
/// TCP interface; the Net F/T manual itself could not be checked, so the layout stays *check*
/// for the Net F/T (DEVICES.md):
///   request,  20 bytes: uint8 command = 1 (READCALINFO), uint8 reserved[19] = 0;
///   answer,   24 bytes: uint16 header = 0x1234, uint8 forceUnits, uint8 torqueUnits,
///             uint32 countsPerForce, uint32 countsPerTorque, uint16 scaleFactors[6]
///             (big-endian; scaleFactors scale the 16-bit values of the TCP force reply and
///             are not used for RDT's 32-bit counts).
inline constexpr std::uint8_t kNetFtReadCalInfo = 1;
inline constexpr std::size_t kCalInfoRequestBytes = 20;
inline constexpr std::size_t kCalInfoResponseBytes = 24;

std::array<std::uint8_t, kCalInfoRequestBytes> encodeCalInfoRequest();

/// The READCALINFO answer, as sent. Unit codes (same source): force 1 lbf, 2 N, 3 klbf, 4 kN,
/// 5 kgf, 6 gf; torque 1 lbf·in, 2 lbf·ft, 3 N·m, 4 N·mm, 5 kgf·cm, 6 kN·m.
struct NetFtCalibration {
    std::uint8_t forceUnits = 0;
    std::uint8_t torqueUnits = 0;
    std::uint32_t countsPerForce = 0;   ///< counts per force unit
    std::uint32_t countsPerTorque = 0;  ///< counts per torque unit
    std::array<std::uint16_t, 6> scaleFactors{};
    bool operator==(const NetFtCalibration&) const = default;
};

using CalInfoDecodeResult = std::variant<NetFtCalibration, NetFtDecodeError>;

/// Reads the READCALINFO answer: exactly kCalInfoResponseBytes bytes and the 0x1234 header,
/// else a NetFtDecodeError naming the length or the header. Units and counts are not judged
/// here (netFtScaleSI does). Never throws.
CalInfoDecodeResult decodeCalInfoResponse(const std::uint8_t* data, std::size_t size);

/// The 24 bytes of a READCALINFO answer (the inverse of decodeCalInfoResponse, 0x1234 header).
std::array<std::uint8_t, kCalInfoResponseBytes> encodeCalInfoResponse(
    const NetFtCalibration& calibration);

/// Newtons per force unit for a unit code 1..6 (exact by the definitions of the pound-force,
/// 0.45359237 kg x 9.80665 m/s², and of the kilogram-force); nullopt for another code.
std::optional<double> netFtForceUnitNewtons(std::uint8_t code);
/// Newton-metres per torque unit for a unit code 1..6 (inch = 0.0254 m, foot = 0.3048 m);
/// nullopt for another code.
std::optional<double> netFtTorqueUnitNewtonMetres(std::uint8_t code);
/// Counts per newton and per newton-metre from a calibration (counts per unit / SI per unit);
/// nullopt when a unit code is unknown or a count is 0. Never throws.
std::optional<NetFtScale> netFtScaleSI(const NetFtCalibration& calibration);

}  // namespace ctr::devices
