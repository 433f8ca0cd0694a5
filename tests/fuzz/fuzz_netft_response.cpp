// Fuzz target: the ATI Net F/T protocol (ctr/devices/netft_protocol.h, devices/netft/protocol/):
// the whole input as an RDT response and as a READCALINFO answer, the first 36 and 24 bytes as
// each, and the input as a stream of rdt_sequence values fed to an RdtSequenceTracker (the
// first byte picks raw big-endian uint32 values or small signed steps from a start value, which
// makes gaps, reorders, duplicates and wraps common). Properties:
//  - the decoders never throw; a size other than 36 (24) is an error whose message is one short
//    line naming that size; a calibration answer without the 0x1234 header is an error;
//  - what decodes reads back field by field from the bytes (an independent big-endian read),
//    and the wrench of a record with a valid scale is finite and equals counts / scale;
//  - netFtScaleSI gives a finite positive scale exactly when both unit codes are 1..6 and both
//    counts are non-zero;
//  - the first 8 bytes as an RDT request (the fake sensor's input): decoded exactly when 8
//    bytes with the 0x1234 header, fields read back; a record and a calibration that decoded
//    encode back to the same bytes (encodeRdtResponse, encodeCalInfoResponse);
//  - the tracker's counts match its events: received = values fed, duplicates, reordered and
//    restarts = their events, lost = sum of (gap - 1) over Gap events - reordered (never
//    negative); last() is the value fed after First, Next, Gap and Restart and is unchanged
//    after Reordered and Duplicate.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

#include "ctr/devices/netft_protocol.h"
#include "fuzz_check.h"

using namespace ctr::devices;

namespace {

std::uint32_t be32(const std::uint8_t* p) {
    return std::uint32_t(p[0]) << 24 | std::uint32_t(p[1]) << 16 | std::uint32_t(p[2]) << 8 | p[3];
}

void checkSizeError(const NetFtDecodeError& e, std::size_t size) {
    FUZZ_CHECK(ctr_fuzz::isShortLine(e.what, 80), "message '%s'", e.what.c_str());
    FUZZ_CHECK(e.what.find(std::to_string(size) + " bytes") != std::string::npos,
               "message '%s' does not name %zu bytes", e.what.c_str(), size);
}

void checkRdt(const std::uint8_t* data, std::size_t size) {
    const RdtDecodeResult r = decodeRdtResponse(data, size);
    if (size != kRdtResponseBytes) {
        const auto* e = std::get_if<NetFtDecodeError>(&r);
        FUZZ_CHECK(e != nullptr, "%zu bytes decoded as a record", size);
        checkSizeError(*e, size);
        return;
    }
    const auto* rec = std::get_if<RdtRecord>(&r);
    FUZZ_CHECK(rec != nullptr, "36 bytes refused");
    FUZZ_CHECK(rec->rdtSequence == be32(data), "rdt_sequence");
    FUZZ_CHECK(rec->ftSequence == be32(data + 4), "ft_sequence");
    FUZZ_CHECK(rec->status == be32(data + 8), "status");
    FUZZ_CHECK(rdtStatusIsError(rec->status) == (rec->status != 0), "status error flag");
    const std::string text = rdtStatusText(rec->status);
    FUZZ_CHECK(ctr_fuzz::isShortLine(text, 40), "status text '%s'", text.c_str());
    for (std::size_t i = 0; i < 6; ++i)
        FUZZ_CHECK(rec->counts[i] == static_cast<std::int32_t>(be32(data + 12 + 4 * i)),
                   "count %zu", i);
    const auto again = encodeRdtResponse(*rec);
    FUZZ_CHECK(std::equal(again.begin(), again.end(), data), "encodeRdtResponse round trip");
    const double cpf = 1.0 + double(data[0]) * 1e4, cpt = 1.0 + double(data[1]) * 1e3;
    const auto w = rdtWrench(*rec, NetFtScale(cpf, cpt));
    for (std::size_t i = 0; i < 6; ++i) {
        FUZZ_CHECK(std::isfinite(w[i]), "wrench %zu not finite", i);
        FUZZ_CHECK(w[i] == double(rec->counts[i]) / (i < 3 ? cpf : cpt), "wrench %zu", i);
    }
}

// The sensor's side (the fake's input and output): the 8-byte request, and the encoders as the
// decoders' inverses.
void checkRequest(const std::uint8_t* data, std::size_t size) {
    const RdtRequestDecodeResult r = decodeRdtRequest(data, size);
    const bool good = size == kRdtRequestBytes && data[0] == 0x12 && data[1] == 0x34;
    const auto* req = std::get_if<RdtRequest>(&r);
    FUZZ_CHECK((req != nullptr) == good, "request of %zu bytes decoded %d", size, req != nullptr);
    if (!req) {
        const auto& e = std::get<NetFtDecodeError>(r);
        FUZZ_CHECK(ctr_fuzz::isShortLine(e.what, 80), "message '%s'", e.what.c_str());
        if (size != kRdtRequestBytes) checkSizeError(e, size);
        return;
    }
    FUZZ_CHECK(req->command == (data[2] << 8 | data[3]) && req->sampleCount == be32(data + 4),
               "request fields");
}

void checkCal(const std::uint8_t* data, std::size_t size) {
    const CalInfoDecodeResult r = decodeCalInfoResponse(data, size);
    if (size != kCalInfoResponseBytes) {
        const auto* e = std::get_if<NetFtDecodeError>(&r);
        FUZZ_CHECK(e != nullptr, "%zu bytes decoded as a calibration", size);
        checkSizeError(*e, size);
        return;
    }
    const bool header = data[0] == 0x12 && data[1] == 0x34;
    const auto* c = std::get_if<NetFtCalibration>(&r);
    FUZZ_CHECK((c != nullptr) == header, "header %02x%02x, decoded %d", data[0], data[1],
               c != nullptr);
    if (!c) {
        const auto& e = std::get<NetFtDecodeError>(r);
        FUZZ_CHECK(ctr_fuzz::isShortLine(e.what, 80), "message '%s'", e.what.c_str());
        return;
    }
    FUZZ_CHECK(c->forceUnits == data[2] && c->torqueUnits == data[3], "units");
    FUZZ_CHECK(c->countsPerForce == be32(data + 4) && c->countsPerTorque == be32(data + 8),
               "counts");
    for (std::size_t i = 0; i < 6; ++i)
        FUZZ_CHECK(c->scaleFactors[i] == (data[12 + 2 * i] << 8 | data[13 + 2 * i]), "scale %zu",
                   i);
    const auto again = encodeCalInfoResponse(*c);
    FUZZ_CHECK(std::equal(again.begin(), again.end(), data), "encodeCalInfoResponse round trip");
    const auto s = netFtScaleSI(*c);
    const bool valid = c->forceUnits >= 1 && c->forceUnits <= 6 && c->torqueUnits >= 1 &&
                       c->torqueUnits <= 6 && c->countsPerForce != 0 && c->countsPerTorque != 0;
    FUZZ_CHECK(s.has_value() == valid, "SI scale %d for units %d/%d", s.has_value(), c->forceUnits,
               c->torqueUnits);
    if (s)
        FUZZ_CHECK(std::isfinite(s->countsPerForce()) && s->countsPerForce() > 0 &&
                       std::isfinite(s->countsPerTorque()) && s->countsPerTorque() > 0,
                   "SI scale");
}

void checkTracker(const std::uint8_t* data, std::size_t size) {
    if (size < 5) return;
    const bool raw = data[0] & 1;
    RdtSequenceTracker t;
    std::uint64_t fed = 0, gapSum = 0, dups = 0, reordered = 0, restarts = 0;
    std::uint32_t seq = be32(data + 1);
    auto feed = [&](std::uint32_t s) {
        const auto before = t.last();
        const RdtSequenceEvent e = t.feed(s);
        ++fed;
        switch (e) {
            case RdtSequenceEvent::First:
                FUZZ_CHECK(!before, "First with a last");
                break;
            case RdtSequenceEvent::Next:
                FUZZ_CHECK(before && s - *before == 1, "Next");
                break;
            case RdtSequenceEvent::Gap: {
                FUZZ_CHECK(before, "Gap without a last");
                const std::uint32_t d = s - *before;
                FUZZ_CHECK(d >= 2 && d <= kRdtMaxForwardGap, "gap %u", d);
                gapSum += d - 1;
                break;
            }
            case RdtSequenceEvent::Reordered:
                FUZZ_CHECK(before && *before - s >= 1 && *before - s < kRdtReorderWindow,
                           "Reordered");
                ++reordered;
                break;
            case RdtSequenceEvent::Duplicate:
                ++dups;
                break;
            case RdtSequenceEvent::Restart:
                ++restarts;
                break;
        }
        const bool moves = e == RdtSequenceEvent::First || e == RdtSequenceEvent::Next ||
                           e == RdtSequenceEvent::Gap || e == RdtSequenceEvent::Restart;
        FUZZ_CHECK(t.last() && *t.last() == (moves ? s : *before), "last()");
        const RdtSequenceCounts& c = t.counts();
        FUZZ_CHECK(c.received == fed && c.duplicates == dups && c.reordered == reordered &&
                       c.restarts == restarts,
                   "counts %llu/%llu dup %llu/%llu reo %llu/%llu rst %llu/%llu",
                   (unsigned long long)c.received, (unsigned long long)fed,
                   (unsigned long long)c.duplicates, (unsigned long long)dups,
                   (unsigned long long)c.reordered, (unsigned long long)reordered,
                   (unsigned long long)c.restarts, (unsigned long long)restarts);
        FUZZ_CHECK(reordered <= gapSum && c.lost == gapSum - reordered,
                   "lost %llu, gaps %llu, reordered %llu", (unsigned long long)c.lost,
                   (unsigned long long)gapSum, (unsigned long long)reordered);
    };
    feed(seq);
    if (raw) {
        for (std::size_t i = 5; i + 4 <= size; i += 4) feed(be32(data + i));
    } else {
        // Signed steps of -128..127; 0x7F and 0x80 also jump far (restart or long gap).
        for (std::size_t i = 5; i < size; ++i) {
            const auto step = static_cast<std::int8_t>(data[i]);
            if (step == 127)
                seq += 0x40000000u;
            else if (step == -128)
                seq += 0x90000000u;
            else
                seq += static_cast<std::uint32_t>(static_cast<std::int32_t>(step));
            feed(seq);
        }
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    checkRdt(data, size);
    checkCal(data, size);
    if (size >= kRdtResponseBytes) checkRdt(data, kRdtResponseBytes);
    if (size >= kCalInfoResponseBytes) checkCal(data, kCalInfoResponseBytes);
    checkTracker(data, size);
    checkRequest(data, size);
    if (size >= kRdtRequestBytes) checkRequest(data, kRdtRequestBytes);
    return 0;
}
