#include "ctr/devices/netft_protocol.h"

#include <cmath>
#include <cstdio>

namespace ctr::devices {

namespace {

void putU16(std::uint8_t* out, std::uint16_t v) {
    out[0] = static_cast<std::uint8_t>(v >> 8);
    out[1] = static_cast<std::uint8_t>(v & 0xFFu);
}

void putU32(std::uint8_t* out, std::uint32_t v) {
    out[0] = static_cast<std::uint8_t>(v >> 24);
    out[1] = static_cast<std::uint8_t>((v >> 16) & 0xFFu);
    out[2] = static_cast<std::uint8_t>((v >> 8) & 0xFFu);
    out[3] = static_cast<std::uint8_t>(v & 0xFFu);
}

std::uint16_t getU16(const std::uint8_t* in) {
    return static_cast<std::uint16_t>((unsigned{in[0]} << 8) | unsigned{in[1]});
}

std::uint32_t getU32(const std::uint8_t* in) {
    return (std::uint32_t{in[0]} << 24) | (std::uint32_t{in[1]} << 16) |
           (std::uint32_t{in[2]} << 8) | std::uint32_t{in[3]};
}

// Two's complement on the wire; the conversion of a uint32 above INT32_MAX to int32 is
// well-defined modular arithmetic since C++20.
std::int32_t getI32(const std::uint8_t* in) {
    return static_cast<std::int32_t>(getU32(in));
}

NetFtDecodeError sizeError(std::string_view what, std::size_t size, std::size_t want) {
    return {std::string(what) + ": " + std::to_string(size) + " bytes, want " +
            std::to_string(want)};
}

}  // namespace

std::array<std::uint8_t, kRdtRequestBytes> encodeRdtRequest(RdtCommand command,
                                                            std::uint32_t sampleCount) {
    std::array<std::uint8_t, kRdtRequestBytes> out{};
    putU16(&out[0], kNetFtHeader);
    putU16(&out[2], static_cast<std::uint16_t>(command));
    putU32(&out[4], sampleCount);  // all 32 bits (the third-party bug packs 16)
    return out;
}

RdtDecodeResult decodeRdtResponse(const std::uint8_t* data, std::size_t size) {
    if (data == nullptr) size = 0;
    if (size != kRdtResponseBytes) return sizeError("RDT response", size, kRdtResponseBytes);
    RdtRecord r;
    r.rdtSequence = getU32(data);
    r.ftSequence = getU32(data + 4);
    r.status = getU32(data + 8);
    for (std::size_t i = 0; i < r.counts.size(); ++i) r.counts[i] = getI32(data + 12 + 4 * i);
    return r;
}

RdtRequestDecodeResult decodeRdtRequest(const std::uint8_t* data, std::size_t size) {
    if (data == nullptr) size = 0;
    if (size != kRdtRequestBytes) return sizeError("RDT request", size, kRdtRequestBytes);
    if (const std::uint16_t header = getU16(data); header != kNetFtHeader) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "RDT request: header 0x%04X, want 0x1234", unsigned{header});
        return NetFtDecodeError{buf};
    }
    return RdtRequest{getU16(data + 2), getU32(data + 4)};
}

std::array<std::uint8_t, kRdtResponseBytes> encodeRdtResponse(const RdtRecord& record) {
    std::array<std::uint8_t, kRdtResponseBytes> out{};
    putU32(&out[0], record.rdtSequence);
    putU32(&out[4], record.ftSequence);
    putU32(&out[8], record.status);
    for (std::size_t i = 0; i < record.counts.size(); ++i)
        putU32(&out[12 + 4 * i], static_cast<std::uint32_t>(record.counts[i]));
    return out;
}

NetFtScale::NetFtScale(double countsPerForce, double countsPerTorque)
    : m_countsPerForce(countsPerForce), m_countsPerTorque(countsPerTorque) {
    // !(x > 0) also catches NaN.
    if (!(countsPerForce > 0) || !std::isfinite(countsPerForce))
        throw Error("Net F/T counts per force: " + std::to_string(countsPerForce) +
                    " is not finite and > 0");
    if (!(countsPerTorque > 0) || !std::isfinite(countsPerTorque))
        throw Error("Net F/T counts per torque: " + std::to_string(countsPerTorque) +
                    " is not finite and > 0");
}

std::array<double, 6> rdtWrench(const RdtRecord& record, const NetFtScale& scale) {
    std::array<double, 6> w{};
    for (std::size_t i = 0; i < 3; ++i) {
        w[i] = static_cast<double>(record.counts[i]) / scale.countsPerForce();
        w[i + 3] = static_cast<double>(record.counts[i + 3]) / scale.countsPerTorque();
    }
    return w;
}

std::string rdtStatusText(std::uint32_t status) {
    if (status == 0) return "ok";
    char buf[32];
    std::snprintf(buf, sizeof buf, "sensor status 0x%08X", static_cast<unsigned>(status));
    return buf;
}

RdtSequenceEvent RdtSequenceTracker::feed(std::uint32_t sequence) {
    ++m_counts.received;
    constexpr std::uint32_t mask = kRdtReorderWindow - 1;
    auto restartAt = [&](std::uint32_t s) {
        m_missing.reset();
        m_last = s;
        m_started = true;
    };
    if (!m_started) {
        restartAt(sequence);
        return RdtSequenceEvent::First;
    }
    const std::uint32_t ahead = sequence - m_last;   // mod 2^32
    const std::uint32_t behind = m_last - sequence;  // mod 2^32
    if (ahead == 0) {
        ++m_counts.duplicates;
        return RdtSequenceEvent::Duplicate;
    }
    if (ahead <= kRdtMaxForwardGap) {
        // Sequences last+1 .. sequence-1 are missing; their bits replace those that fall out of
        // the window (a step of a whole window or more replaces every bit).
        if (ahead >= kRdtReorderWindow) {
            m_missing.set();
        } else {
            for (std::uint32_t i = 1; i < ahead; ++i) m_missing.set((m_last + i) & mask);
        }
        m_missing.reset(sequence & mask);
        m_counts.lost += ahead - 1;
        m_last = sequence;
        return ahead == 1 ? RdtSequenceEvent::Next : RdtSequenceEvent::Gap;
    }
    if (behind < kRdtReorderWindow) {
        const std::size_t bit = sequence & mask;
        if (m_missing.test(bit)) {
            m_missing.reset(bit);
            --m_counts.lost;
            ++m_counts.reordered;
            return RdtSequenceEvent::Reordered;
        }
        ++m_counts.duplicates;
        return RdtSequenceEvent::Duplicate;
    }
    ++m_counts.restarts;
    restartAt(sequence);
    return RdtSequenceEvent::Restart;
}

std::optional<std::uint32_t> RdtSequenceTracker::last() const {
    if (!m_started) return std::nullopt;
    return m_last;
}

void RdtSequenceTracker::reset() {
    m_counts = {};
    m_last = 0;
    m_started = false;
    m_missing.reset();
}

RdtStreamStep RdtStream::feed(const std::uint8_t* data, std::size_t size) noexcept {
    RdtStreamStep step;
    if (data == nullptr || size != kRdtResponseBytes) return step;     // Garbage
    step.record = std::get<RdtRecord>(decodeRdtResponse(data, size));  // 36 bytes decode
    const RdtRecord& r = step.record;
    const std::optional<std::uint32_t> before = m_tracker.last();
    step.event = m_tracker.feed(r.rdtSequence);
    const bool behind =
        step.event == RdtSequenceEvent::Duplicate || step.event == RdtSequenceEvent::Reordered;
    if (behind && m_haveFt && static_cast<std::int32_t>(r.ftSequence - m_lastFt) > 0) {
        // Behind by rdt_sequence but newer by the sensor's clock: a new stream, not old data.
        m_tracker.reset();
        m_tracker.feed(r.rdtSequence);
        step.event = RdtSequenceEvent::Restart;
    } else if (step.event == RdtSequenceEvent::Duplicate) {
        m_dupRun = m_dupRun > 0 && r.rdtSequence == m_dupLast + 1 ? m_dupRun + 1 : 1;
        m_dupLast = r.rdtSequence;
        if (m_dupRun >= kDuplicateRunRestart) {
            m_tracker.reset();
            m_tracker.feed(r.rdtSequence);
            step.event = RdtSequenceEvent::Restart;
        }
    }
    if (step.event != RdtSequenceEvent::Duplicate) m_dupRun = 0;
    switch (step.event) {
        case RdtSequenceEvent::First:
        case RdtSequenceEvent::Next:
        case RdtSequenceEvent::Restart:
            m_position = m_pushedAny ? m_position + 1 : 0;
            break;
        case RdtSequenceEvent::Gap:
            step.lost = r.rdtSequence - *before - 1;
            m_position += std::int64_t{step.lost} + 1;
            break;
        case RdtSequenceEvent::Reordered:
            step.outcome = RdtStreamOutcome::Late;
            return step;
        case RdtSequenceEvent::Duplicate:
            step.outcome = RdtStreamOutcome::Duplicate;
            return step;
    }
    if (!m_haveFt) {
        m_ft = r.ftSequence;
        m_haveFt = true;
    } else {
        m_ft += static_cast<std::int32_t>(r.ftSequence - m_lastFt);  // modular, C++20
    }
    m_lastFt = r.ftSequence;
    m_pushedAny = true;
    step.outcome = RdtStreamOutcome::Push;
    step.sequence = m_position;
    step.ftSequence = m_ft;
    return step;
}

void RdtStream::newStream() noexcept {
    m_tracker.reset();
    m_dupRun = 0;
}

void RdtStream::reset() noexcept {
    *this = RdtStream();
}

std::array<std::uint8_t, kCalInfoRequestBytes> encodeCalInfoRequest() {
    std::array<std::uint8_t, kCalInfoRequestBytes> out{};  // reserved[19] stay 0
    out[0] = kNetFtReadCalInfo;
    return out;
}

CalInfoDecodeResult decodeCalInfoResponse(const std::uint8_t* data, std::size_t size) {
    if (data == nullptr) size = 0;
    if (size != kCalInfoResponseBytes)
        return sizeError("READCALINFO answer", size, kCalInfoResponseBytes);
    if (const std::uint16_t header = getU16(data); header != kNetFtHeader) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "READCALINFO answer: header 0x%04X, want 0x1234",
                      unsigned{header});
        return NetFtDecodeError{buf};
    }
    NetFtCalibration c;
    c.forceUnits = data[2];
    c.torqueUnits = data[3];
    c.countsPerForce = getU32(data + 4);
    c.countsPerTorque = getU32(data + 8);
    for (std::size_t i = 0; i < c.scaleFactors.size(); ++i)
        c.scaleFactors[i] = getU16(data + 12 + 2 * i);
    return c;
}

std::array<std::uint8_t, kCalInfoResponseBytes> encodeCalInfoResponse(
    const NetFtCalibration& calibration) {
    std::array<std::uint8_t, kCalInfoResponseBytes> out{};
    putU16(&out[0], kNetFtHeader);
    out[2] = calibration.forceUnits;
    out[3] = calibration.torqueUnits;
    putU32(&out[4], calibration.countsPerForce);
    putU32(&out[8], calibration.countsPerTorque);
    for (std::size_t i = 0; i < calibration.scaleFactors.size(); ++i)
        putU16(&out[12 + 2 * i], calibration.scaleFactors[i]);
    return out;
}

namespace {
constexpr double kGravity = 9.80665;                   // m/s², standard gravity (kgf, lbf)
constexpr double kPoundForce = 0.45359237 * kGravity;  // N
constexpr double kInch = 0.0254;                       // m
}  // namespace

std::optional<double> netFtForceUnitNewtons(std::uint8_t code) {
    switch (code) {
        case 1:
            return kPoundForce;
        case 2:
            return 1.0;
        case 3:
            return 1000.0 * kPoundForce;
        case 4:
            return 1000.0;
        case 5:
            return kGravity;
        case 6:
            return 1e-3 * kGravity;
        default:
            return std::nullopt;
    }
}

std::optional<double> netFtTorqueUnitNewtonMetres(std::uint8_t code) {
    switch (code) {
        case 1:
            return kPoundForce * kInch;
        case 2:
            return kPoundForce * 12.0 * kInch;
        case 3:
            return 1.0;
        case 4:
            return 1e-3;
        case 5:
            return kGravity * 1e-2;
        case 6:
            return 1000.0;
        default:
            return std::nullopt;
    }
}

std::optional<NetFtScale> netFtScaleSI(const NetFtCalibration& calibration) {
    const auto n = netFtForceUnitNewtons(calibration.forceUnits);
    const auto nm = netFtTorqueUnitNewtonMetres(calibration.torqueUnits);
    if (!n || !nm || calibration.countsPerForce == 0 || calibration.countsPerTorque == 0)
        return std::nullopt;
    // counts per N = (counts per unit) / (N per unit); finite and > 0 for these inputs, so the
    // constructor cannot throw.
    return NetFtScale(static_cast<double>(calibration.countsPerForce) / *n,
                      static_cast<double>(calibration.countsPerTorque) / *nm);
}

}  // namespace ctr::devices
