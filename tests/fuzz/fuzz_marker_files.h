#pragma once
// What fuzz_motive_csv and fuzz_marker_csv check of a MarkerSeries that parsed, and of the
// reports the tolerant readers give (ctr/markers.h).
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <optional>
#include <string>
#include <unordered_set>

#include "ctr/markers.h"
#include "fuzz_check.h"

namespace ctr_fuzz {

inline bool sameBits(double a, double b) {
    return (std::isnan(a) && std::isnan(b)) || std::memcmp(&a, &b, sizeof a) == 0;
}

/// The documented shape of a series: names non-empty, distinct, writable (no comma, quote,
/// control byte, surrounding space); frames * markers positions, each all finite or all NaN;
/// times finite and strictly increasing.
inline void checkSeries(const ctr::MarkerSeries& s) {
    std::unordered_set<std::string> names;
    for (const std::string& name : s.names) {
        FUZZ_CHECK(!name.empty(), "an empty marker name");
        FUZZ_CHECK(names.insert(name).second, "marker name twice");
        FUZZ_CHECK(name.front() != ' ' && name.back() != ' ', "name with surrounding spaces");
        for (char ch : name) {
            const auto c = static_cast<unsigned char>(ch);
            FUZZ_CHECK(ch != ',' && ch != '"' && c >= 0x20 && c != 0x7f, "unwritable name");
        }
    }
    FUZZ_CHECK(s.p.size() == s.t.size() * s.names.size(), "%zu positions, %zu x %zu",
               s.p.size(), s.t.size(), s.names.size());
    for (std::size_t f = 0; f < s.t.size(); ++f) {
        FUZZ_CHECK(std::isfinite(s.t[f]), "frame %zu: time not finite", f);
        FUZZ_CHECK(f == 0 || s.t[f] > s.t[f - 1], "frame %zu: time does not increase", f);
    }
    for (const ctr::Vec3& p : s.p)
        FUZZ_CHECK(p.allFinite() || p.array().isNaN().all(), "a partly occluded position");
}

/// writeMarkerCsv accepts the series and parseMarkerCsv reads it back bit for bit. The readers
/// never give a series without markers; one without frames writes no marker rows, so its
/// names do not come back.
inline void checkRoundTrip(const ctr::MarkerSeries& s) {
    FUZZ_CHECK(s.t.empty() || !s.names.empty(), "%zu frames without markers", s.t.size());
    std::ostringstream out;
    try {
        ctr::writeMarkerCsv(out, s);
    } catch (const std::invalid_argument& e) {
        FUZZ_CHECK(false, "writeMarkerCsv refused a parsed series: %s", e.what());
    }
    ctr::MarkerSeries back;
    try {
        back = ctr::parseMarkerCsv(out.str(), "written");
    } catch (const ctr::CsvError& e) {
        FUZZ_CHECK(false, "the written series does not parse: %s", e.what());
    }
    FUZZ_CHECK(back.t.size() == s.t.size(), "%zu frames back for %zu", back.t.size(), s.t.size());
    if (s.t.empty()) return;
    FUZZ_CHECK(back.names == s.names, "names differ after the round trip");
    for (std::size_t f = 0; f < s.t.size(); ++f)
        FUZZ_CHECK(sameBits(back.t[f], s.t[f]), "frame %zu: time differs", f);
    for (std::size_t i = 0; i < s.p.size(); ++i)
        for (int a = 0; a < 3; ++a)
            FUZZ_CHECK(sameBits(back.p[i][a], s.p[i][a]), "position %zu differs", i);
}

/// Two series are the same, bit for bit.
inline bool sameSeries(const ctr::MarkerSeries& a, const ctr::MarkerSeries& b) {
    if (a.names != b.names || a.t.size() != b.t.size() || a.p.size() != b.p.size()) return false;
    for (std::size_t f = 0; f < a.t.size(); ++f)
        if (!sameBits(a.t[f], b.t[f])) return false;
    for (std::size_t i = 0; i < a.p.size(); ++i)
        for (int k = 0; k < 3; ++k)
            if (!sameBits(a.p[i][k], b.p[i][k])) return false;
    return true;
}

/// A tolerant read's report: at most kMaxMarkerWarnings short lines naming the source.
inline void checkReport(const ctr::MarkerReadReport& r, const std::string& source) {
    FUZZ_CHECK(r.warnings.size() <= ctr::kMaxMarkerWarnings, "%zu warnings", r.warnings.size());
    FUZZ_CHECK(r.warnings.size() == std::min(r.skippedRows, ctr::kMaxMarkerWarnings),
               "%zu warnings for %zu skipped rows", r.warnings.size(), r.skippedRows);
    for (const std::string& w : r.warnings) {
        FUZZ_CHECK(isShortLine(w, 1024), "warning: %s", w.c_str());
        FUZZ_CHECK(w.rfind(source + ":", 0) == 0, "warning without its source: %s", w.c_str());
    }
}

/// The temporary file the readers on a path read, one per fuzzing process (scratchDir()).
inline const std::string& scratchFile(const char* name) {
    static const std::string path = [name] {
        std::string pattern = scratchDir() + "/" + name + ".XXXXXX";
        const int fd = ::mkstemp(pattern.data());
        FUZZ_CHECK(fd >= 0, "mkstemp %s failed", pattern.c_str());
        ::close(fd);
        return pattern;
    }();
    static const bool registered = [] {
        std::atexit([] { ::unlink(path.c_str()); });
        return true;
    }();
    (void)registered;
    return path;
}

inline void writeScratch(const std::string& path, const std::string& text) {
    std::FILE* f = std::fopen(path.c_str(), "wb");
    FUZZ_CHECK(f != nullptr, "cannot write %s", path.c_str());
    FUZZ_CHECK(std::fwrite(text.data(), 1, text.size(), f) == text.size(), "short write");
    FUZZ_CHECK(std::fclose(f) == 0, "close failed");
}

/// The layout byte of both targets: when byte % 16 == 15 the text comes after a blank line of
/// spaces that puts the file reader's 64 KiB chunk boundary at text byte (byte / 16) * 17, a
/// line split across two reads; otherwise the text is as it is.
inline std::string layoutText(unsigned char layout, const char* data, std::size_t size) {
    std::string text;
    if (layout % 16 == 15) {
        const std::size_t prefix = 65536 - 1 - std::size_t{layout / 16u} * 17;
        text.assign(prefix - 1, ' ');
        text += '\n';
    }
    text.append(data, size);
    return text;
}

/// The reader on a path agrees with the one on text: the same series bit for bit, or the same
/// message. The only difference allowed is the file reader's line limit, which it must then
/// name as such.
template <class Parse, class Read>
void checkFileAgrees(const std::string& text, const std::string& path, Parse parse, Read read) {
    writeScratch(path, text);
    ctr::MarkerSeries fromText, fromFile;
    std::string textError, fileError;
    try {
        fromText = parse(text, path);
    } catch (const ctr::CsvError& e) {
        textError = e.what();
    }
    try {
        fromFile = read(path);
    } catch (const ctr::CsvError& e) {
        fileError = e.what();
        FUZZ_CHECK(isShortLine(fileError, 1024), "CsvError message: %s", e.what());
    }
    if (fileError.find("line longer than") != std::string::npos) return;
    FUZZ_CHECK(fileError == textError, "file: '%s'\n  text: '%s'", fileError.c_str(),
               textError.c_str());
    if (fileError.empty()) FUZZ_CHECK(sameSeries(fromText, fromFile), "file and text differ");
}

/// The properties both marker readers share, on `text` read as `source`: the strict read's
/// only exception is a short CsvError naming the source, and a series it gives has the
/// documented shape and round-trips; the tolerant read gives the same series with nothing
/// skipped for a file that parses strictly, fails the same way on a bad header, and otherwise
/// reports short lines (the first the strict error) beside a series of the documented shape.
/// parse(text, source, tolerant, report) reads either way (report null for strict). Returns the
/// strict series, or nothing when the strict read failed.
template <class Parse>
std::optional<ctr::MarkerSeries> checkStrictAndTolerant(const std::string& text,
                                                         const std::string& source, Parse parse) {
    std::optional<ctr::MarkerSeries> strict;
    std::string strictError;
    try {
        strict = parse(text, source, false, nullptr);
    } catch (const ctr::CsvError& e) {
        strictError = e.what();
        FUZZ_CHECK(isShortLine(strictError, 1024), "CsvError message: %s", e.what());
        FUZZ_CHECK(strictError.rfind(source + ":", 0) == 0, "message without source: %s",
                   e.what());
    }
    if (strict) {
        checkSeries(*strict);
        checkRoundTrip(*strict);
    }
    ctr::MarkerReadReport report;
    ctr::MarkerSeries tolerant;
    std::string tolerantError;
    try {
        tolerant = parse(text, source, true, &report);
    } catch (const ctr::CsvError& e) {
        tolerantError = e.what();
        FUZZ_CHECK(isShortLine(tolerantError, 1024), "CsvError message: %s", e.what());
    }
    if (strict) {
        FUZZ_CHECK(tolerantError.empty(), "tolerant refused what strict read: %s",
                   tolerantError.c_str());
        FUZZ_CHECK(report.skippedRows == 0, "tolerant skipped %zu rows strict read",
                   report.skippedRows);
        FUZZ_CHECK(sameSeries(*strict, tolerant), "strict and tolerant differ");
        return strict;
    }
    if (!tolerantError.empty()) {
        // Only the header can fail a tolerant read, and then the strict one fails the same way.
        FUZZ_CHECK(tolerantError == strictError, "tolerant: '%s'\n  strict: '%s'",
                   tolerantError.c_str(), strictError.c_str());
        return strict;
    }
    FUZZ_CHECK(report.skippedRows > 0, "strict failed (%s), tolerant skipped nothing",
               strictError.c_str());
    checkReport(report, source);
    FUZZ_CHECK(report.warnings[0] == strictError, "first warning '%s', strict error '%s'",
               report.warnings[0].c_str(), strictError.c_str());
    checkSeries(tolerant);
    checkRoundTrip(tolerant);
    return strict;
}

}  // namespace ctr_fuzz
