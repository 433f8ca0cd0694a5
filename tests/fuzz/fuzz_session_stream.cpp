// Fuzz target: a session's indexed stream (core/src/session_stream.cpp, StreamReader) and its
// events (Session::readEvents), on files written from the input.
// Input: byte 0 picks the layout, then the bytes:
//   byte 0 % 3 == 0: the rest is wrench.csv, without an index;
//   byte 0 % 3 == 1: the rest is wrench.csv, then (after the first 0x00 byte) its index;
//   byte 0 % 3 == 2: the rest is events.csv of a valid session.
// Properties:
//  - only SessionError leaves the readers (a stale or broken index is never an exception: it is
//    dropped and rebuilt); warnings are short printable lines;
//  - after extendIndex the blocks are contiguous, their row counts add up, every block reads
//    back exactly its rows with t strictly increasing across the whole stream and inside each
//    block's [t0, t1], and every cell of a block the reader indexed itself lies in its
//    block's [min, max] (or is NaN);
//  - the sidecar extendIndex writes is trusted when the stream is opened again: same rows.
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "ctr/session.h"
#include "fuzz_check.h"

namespace fs = std::filesystem;
using namespace ctr::session;

namespace {

std::string g_dir;

void removeDir() {
    if (!g_dir.empty()) fs::remove_all(g_dir);
}

void put(const std::string& path, const char* data, std::size_t size) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(data, static_cast<std::streamsize>(size));
}

void checkWarnings(const std::vector<std::string>& w) {
    for (const std::string& m : w) FUZZ_CHECK(ctr_fuzz::isShortLine(m, 1024), "warning: %s", m.c_str());
}

void checkStream(const std::string& path) {
    std::uint64_t rows = 0;
    {
        StreamReader r(path);
        // Blocks taken from a sidecar that passed the structural checks: their min/max are the
        // sidecar's word (a tampered one draws a wrong overview, never reads wrong rows).
        const std::size_t trusted = r.blockCount();
        try {
            r.extendIndex({}, true);
        } catch (const SessionError& e) {
            FUZZ_CHECK(ctr_fuzz::isShortLine(e.what(), 1024), "SessionError: %s", e.what());
            return;
        }
        checkWarnings(r.warnings());
        FUZZ_CHECK(r.indexNote().empty() || ctr_fuzz::isShortLine(r.indexNote(), 1024), "note: %s",
                   r.indexNote().c_str());
        const std::size_t n = r.columns();
        double prev = -INFINITY;
        std::uint64_t offset = 0;
        for (std::size_t b = 0; b < r.blockCount(); ++b) {
            const IndexBlock& k = r.block(b);
            FUZZ_CHECK(b == 0 || k.offset == offset, "block %zu not contiguous", b);
            FUZZ_CHECK(k.firstRow == rows, "block %zu first row", b);
            offset = k.end;
            std::vector<double> cells;
            const std::size_t got = r.readBlock(b, cells);
            FUZZ_CHECK(got == k.rows && cells.size() == got * n, "block %zu rows", b);
            for (std::size_t i = 0; i < got; ++i) {
                const double t = cells[i * n];
                FUZZ_CHECK(t > prev && t >= k.t0 && t <= k.t1, "t order in block %zu", b);
                prev = t;
                for (std::size_t c = 0; c < n; ++c) {
                    const double v = cells[i * n + c];
                    FUZZ_CHECK(b < trusted || std::isnan(v) || (v >= r.blockMin(b, c) && v <= r.blockMax(b, c)),
                               "cell outside its block's range");
                }
            }
            rows += got;
        }
        FUZZ_CHECK(rows == r.rowCount(), "row count");
    }
    StreamReader again(path);
    FUZZ_CHECK(again.rowCount() == rows, "the sidecar written was not trusted: %llu of %llu rows",
               static_cast<unsigned long long>(again.rowCount()), static_cast<unsigned long long>(rows));
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    std::string pattern = ctr_fuzz::scratchDir() + "/fuzz_session_XXXXXX";
    FUZZ_CHECK(::mkdtemp(pattern.data()) != nullptr, "mkdtemp %s failed", pattern.c_str());
    g_dir = pattern;
    std::atexit(removeDir);
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size < 1) return 0;
    const int mode = data[0] % 3;
    const char* rest = reinterpret_cast<const char*>(data + 1);
    const std::size_t restSize = size - 1;
    const std::string dir = g_dir + "/s";
    fs::remove_all(dir);
    if (mode == 2) {
        SessionInfo info;
        info.startUtc = "2026-12-15T00:00:00.000Z";
        info.robot.tubes.resize(1);
        ctr::Tube& t = info.robot.tubes[0];
        t.name = "rod";
        t.outerDiameter = 1e-3;
        t.innerDiameter = 0;
        t.straightLength = 0.1;
        t.curvedLength = 0.05;
        t.curvature = 5;
        t.youngsModulus = 50e9;
        t.poissonRatio = 0.33;
        t.density = 6450;
        {
            SessionWriter w(dir, info, {});
            w.close();
        }
        put(dir + "/events.csv", rest, restSize);
        try {
            Session s(dir);
            const auto events = s.readEvents();
            for (const SessionEvent& e : events) FUZZ_CHECK(std::isfinite(e.t), "event time");
            checkWarnings(s.warnings());
        } catch (const SessionError& e) {
            FUZZ_CHECK(false, "a valid session with a bad events.csv did not open: %s", e.what());
        }
        return 0;
    }
    fs::create_directories(dir);
    const std::string stream = dir + "/wrench.csv";
    std::size_t split = restSize;
    if (mode == 1) {
        for (std::size_t i = 0; i < restSize; ++i)
            if (rest[i] == '\0') {
                split = i;
                break;
            }
        if (split < restSize) put(stream + ".index", rest + split + 1, restSize - split - 1);
    }
    put(stream, rest, split);
    try {
        checkStream(stream);
    } catch (const SessionError& e) {
        FUZZ_CHECK(ctr_fuzz::isShortLine(e.what(), 1024), "SessionError: %s", e.what());
    }
    return 0;
}
