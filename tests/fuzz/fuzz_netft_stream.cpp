// Fuzz target: ctr::devices::RdtStream (ctr/devices/netft_protocol.h), the Net F/T plugin's
// per-datagram logic, on a stream of datagrams the input describes. Each step starts with a
// control byte c:
//   0xFF          newStream() (the plugin sent start again);
//   0x80..0xFE    a datagram of (c & 0x7F) bytes taken from the input as they are (garbage,
//                 or a record when that is 36);
//   0x00..0x7F    a 36-byte record: rdt_sequence = the last one + a signed step (next byte;
//                 127 and -128 jump by 2^30 and 2^31 + 5, so restarts and long gaps occur),
//                 ft_sequence = the last one + 7 x a signed step (next byte; c & 1 puts it back
//                 to a small value, a reboot), status from c, counts from the next 4 bytes.
// Properties (an independent model of the documented rules):
//  - never throws; Garbage exactly when the size is not 36; a record decodes to the fields
//    written;
//  - every step is exactly one of Push, Garbage, Late, Duplicate; Late only for Reordered,
//    Duplicate only for Duplicate;
//  - pushed positions: the first 0, then strictly increasing: + 1 after First, Next, Restart,
//    + 1 + lost after a Gap; lost > 0 only on a Gap, equal to the rdt_sequence step - 1;
//  - pushed ft_sequence: the first raw value, then + the int32 difference of the raw values;
//  - pushedAny() once something was pushed.
#include <cstdint>
#include <vector>

#include "ctr/devices/netft_protocol.h"
#include "fuzz_check.h"

using namespace ctr::devices;

namespace {

void putU32(std::uint8_t* out, std::uint32_t v) {
    out[0] = static_cast<std::uint8_t>(v >> 24);
    out[1] = static_cast<std::uint8_t>(v >> 16);
    out[2] = static_cast<std::uint8_t>(v >> 8);
    out[3] = static_cast<std::uint8_t>(v);
}
std::uint32_t getU32(const std::uint8_t* p) {
    return std::uint32_t(p[0]) << 24 | std::uint32_t(p[1]) << 16 | std::uint32_t(p[2]) << 8 | p[3];
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    RdtStream stream;
    std::size_t i = 0;
    auto next = [&]() -> std::uint8_t { return i < size ? data[i++] : 0; };
    std::uint32_t rdt = 1, ft = 0;
    bool pushedBefore = false;
    std::int64_t lastPosition = -1, lastFt64 = 0;
    std::uint32_t lastPushedRdt = 0, lastPushedFt = 0;
    int steps = 0;
    while (i < size && steps < 4096) {
        ++steps;
        const std::uint8_t c = next();
        if (c == 0xFF) {
            stream.newStream();
            continue;
        }
        std::vector<std::uint8_t> dgram;
        if (c & 0x80) {
            const std::size_t n = c & 0x7Fu;
            for (std::size_t k = 0; k < n && i < size; ++k) dgram.push_back(next());
        } else {
            const auto rs = static_cast<std::int8_t>(next());
            if (rs == 127)
                rdt += 0x40000000u;
            else if (rs == -128)
                rdt += 0x80000005u;
            else
                rdt += static_cast<std::uint32_t>(static_cast<std::int32_t>(rs));
            const auto fs = static_cast<std::int8_t>(next());
            ft = (c & 1) ? static_cast<std::uint32_t>(static_cast<std::uint8_t>(fs))
                         : ft + static_cast<std::uint32_t>(7 * static_cast<std::int32_t>(fs));
            dgram.assign(kRdtResponseBytes, 0);
            putU32(&dgram[0], rdt);
            putU32(&dgram[4], ft);
            putU32(&dgram[8], (c & 0x40) ? 0x80000000u | c : 0);
            for (std::size_t k = 0; k < 4; ++k) dgram[12 + k] = next();
        }
        const RdtStreamStep s = stream.feed(dgram.data(), dgram.size());
        if (dgram.size() != kRdtResponseBytes) {
            FUZZ_CHECK(s.outcome == RdtStreamOutcome::Garbage, "%zu bytes not garbage",
                       dgram.size());
            FUZZ_CHECK(s.sequence == -1, "garbage with a position");
            continue;
        }
        FUZZ_CHECK(s.outcome != RdtStreamOutcome::Garbage, "36 bytes taken as garbage");
        FUZZ_CHECK(s.record.rdtSequence == getU32(&dgram[0]) &&
                       s.record.ftSequence == getU32(&dgram[4]) &&
                       s.record.status == getU32(&dgram[8]) &&
                       s.record.counts[0] == static_cast<std::int32_t>(getU32(&dgram[12])),
                   "record fields");
        switch (s.outcome) {
            case RdtStreamOutcome::Late:
                FUZZ_CHECK(s.event == RdtSequenceEvent::Reordered, "Late without Reordered");
                FUZZ_CHECK(s.sequence == -1, "late with a position");
                continue;
            case RdtStreamOutcome::Duplicate:
                FUZZ_CHECK(s.event == RdtSequenceEvent::Duplicate, "Duplicate outcome, event %d",
                           static_cast<int>(s.event));
                FUZZ_CHECK(s.sequence == -1, "duplicate with a position");
                continue;
            case RdtStreamOutcome::Garbage:
                continue;
            case RdtStreamOutcome::Push:
                break;
        }
        FUZZ_CHECK(s.event != RdtSequenceEvent::Reordered && s.event != RdtSequenceEvent::Duplicate,
                   "pushed a %d", static_cast<int>(s.event));
        if (!pushedBefore) {
            FUZZ_CHECK(s.sequence == 0, "first position %lld", static_cast<long long>(s.sequence));
            FUZZ_CHECK(s.ftSequence == std::int64_t{s.record.ftSequence}, "first ft");
            FUZZ_CHECK(s.lost == 0, "first lost %u", s.lost);
        } else {
            if (s.event == RdtSequenceEvent::Gap) {
                const std::uint32_t d = s.record.rdtSequence - lastPushedRdt;
                FUZZ_CHECK(s.lost == d - 1 && d >= 2 && d <= kRdtMaxForwardGap, "gap %u, lost %u",
                           d, s.lost);
            } else {
                FUZZ_CHECK(s.lost == 0, "lost %u on event %d", s.lost, static_cast<int>(s.event));
            }
            FUZZ_CHECK(s.sequence == lastPosition + 1 + std::int64_t{s.lost},
                       "position %lld after %lld, lost %u", static_cast<long long>(s.sequence),
                       static_cast<long long>(lastPosition), s.lost);
            FUZZ_CHECK(s.ftSequence ==
                           lastFt64 + static_cast<std::int32_t>(s.record.ftSequence - lastPushedFt),
                       "ft unwrapped");
        }
        pushedBefore = true;
        lastPosition = s.sequence;
        lastFt64 = s.ftSequence;
        lastPushedRdt = s.record.rdtSequence;
        lastPushedFt = s.record.ftSequence;
        FUZZ_CHECK(stream.pushedAny(), "pushedAny");
    }
    FUZZ_CHECK(stream.pushedAny() == pushedBefore, "pushedAny %d", stream.pushedAny());
    return 0;
}
