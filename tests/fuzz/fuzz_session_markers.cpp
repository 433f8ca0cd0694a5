// Fuzz target: a session's markers.csv through its index (ctr/session.h MarkerStream; the
// frames layout of core/src/session_stream.cpp's StreamReader, parseMarkerCsvRows).
// Input: byte 0 picks the layout, then the bytes:
//   byte 0 % 2 == 0: the rest is markers.csv, without an index;
//   byte 0 % 2 == 1: the rest is markers.csv, then (after the first 0x00 byte) its index.
// Properties:
//  - only SessionError leaves the reader; warnings and report lines are short printable lines;
//  - after extendIndex the blocks are contiguous and every block's frames lie inside its
//    [t0, t1], their times strictly increasing across the whole stream; names stay distinct
//    and only grow;
//  - the sidecar extendIndex writes is trusted when the stream is opened again: same rows;
//  - for a file that ends with a line end, has no double quote, and that readMarkerCsv reads
//    without skipping a row, the frames read block by block equal readMarkerCsv's, bit for bit.
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include "ctr/markers.h"
#include "ctr/session.h"
#include "fuzz_check.h"

namespace fs = std::filesystem;
using namespace ctr;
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

void checkLines(const std::vector<std::string>& w) {
    for (const std::string& m : w) FUZZ_CHECK(ctr_fuzz::isShortLine(m, 1024), "warning: %s", m.c_str());
}

bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void check(const std::string& path, std::string_view text, bool withIndex) {
    std::uint64_t rows = 0;
    {
        MarkerStream m(path);
        try {
            m.rows().extendIndex({}, true);
        } catch (const SessionError& e) {
            FUZZ_CHECK(ctr_fuzz::isShortLine(e.what(), 1024), "SessionError: %s", e.what());
            return;
        }
        checkLines(m.rows().warnings());
        MarkerReadReport report;
        double prev = -INFINITY;
        std::uint64_t offset = 0;
        std::size_t names = 0;
        std::vector<MarkerSeries> parts;
        for (std::size_t b = 0; b < m.rows().blockCount(); ++b) {
            const IndexBlock& k = m.rows().block(b);
            FUZZ_CHECK(b == 0 || k.offset == offset, "block %zu not contiguous", b);
            offset = k.end;
            MarkerSeries part = m.readFrames(b, &report);
            FUZZ_CHECK(part.names == m.names() && part.names.size() >= names, "names shrank");
            names = part.names.size();
            FUZZ_CHECK(std::set<std::string>(part.names.begin(), part.names.end()).size() == names, "names twice");
            FUZZ_CHECK(part.p.size() == part.frames() * part.markers(), "positions");
            for (std::size_t f = 0; f < part.frames(); ++f) {
                FUZZ_CHECK(part.t[f] > prev && part.t[f] >= k.t0 && part.t[f] <= k.t1, "t order in block %zu", b);
                prev = part.t[f];
            }
            rows += k.rows;
            parts.push_back(std::move(part));
        }
        checkLines(report.warnings);
        FUZZ_CHECK(rows == m.rows().rowCount(), "row count");
        // Equal to the whole-file read where both rule sets agree (see the header).
        const bool comparable = !withIndex && !text.empty() && text.back() == '\n' &&
                                text.find('"') == std::string_view::npos && m.rows().badRows() == 0;
        if (comparable) {
            MarkerReadOptions o;
            o.tolerant = true;
            MarkerReadReport whole;
            const MarkerSeries w = readMarkerCsv(path, o, &whole);
            if (whole.skippedRows == 0) {
                FUZZ_CHECK(w.names == m.names(), "names differ from the whole-file read");
                std::size_t f = 0;
                for (const MarkerSeries& part : parts)
                    for (std::size_t i = 0; i < part.frames(); ++i, ++f) {
                        FUZZ_CHECK(f < w.frames() && sameBits(part.t[i], w.t[f]), "t of frame %zu", f);
                        for (std::size_t k = 0; k < w.markers(); ++k)
                            for (int c = 0; c < 3; ++c) {
                                const double a = k < part.markers() ? part.at(i, k)[c] : NAN, b = w.at(f, k)[c];
                                FUZZ_CHECK(sameBits(a, b) || (std::isnan(a) && std::isnan(b)), "frame %zu marker %zu", f, k);
                            }
                    }
                FUZZ_CHECK(f == w.frames(), "frames %zu vs %zu", f, w.frames());
            }
        }
    }
    MarkerStream again(path);
    FUZZ_CHECK(again.rows().rowCount() == rows, "the sidecar written was not trusted: %llu of %llu rows",
               static_cast<unsigned long long>(again.rows().rowCount()), static_cast<unsigned long long>(rows));
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    std::string pattern = ctr_fuzz::scratchDir() + "/fuzz_markers_XXXXXX";
    FUZZ_CHECK(::mkdtemp(pattern.data()) != nullptr, "mkdtemp %s failed", pattern.c_str());
    g_dir = pattern;
    std::atexit(removeDir);
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size < 1) return 0;
    const bool withIndex = data[0] % 2 == 1;
    const char* rest = reinterpret_cast<const char*>(data + 1);
    const std::size_t restSize = size - 1;
    const std::string dir = g_dir + "/s";
    fs::remove_all(dir);
    fs::create_directories(dir);
    const std::string stream = dir + "/markers.csv";
    std::size_t split = restSize;
    if (withIndex) {
        for (std::size_t i = 0; i < restSize; ++i)
            if (rest[i] == '\0') {
                split = i;
                break;
            }
        if (split < restSize) put(stream + ".index", rest + split + 1, restSize - split - 1);
    }
    put(stream, rest, split);
    try {
        check(stream, std::string_view(rest, split), withIndex);
    } catch (const SessionError& e) {
        FUZZ_CHECK(ctr_fuzz::isShortLine(e.what(), 1024), "SessionError: %s", e.what());
    }
    return 0;
}
