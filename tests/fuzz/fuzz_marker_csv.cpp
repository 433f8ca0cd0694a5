// Fuzz target: ctr::parseMarkerCsv and ctr::writeMarkerCsv (core/src/markers.cpp), the plain
// marker CSV t,marker,x,y,z of CONVENTIONS.md and a session's markers.csv.
// Input: one layout byte (fuzz_marker_files.h's layoutText: % 16 == 15 puts the file reader's
// 64 KiB boundary inside the text), then the file's text.
// Properties:
//  - the only exception that leaves the reader is ctr::CsvError, its message one short
//    printable line starting with the source's name;
//  - a series that parsed has the documented shape (fuzz_marker_files.h), is written by
//    writeMarkerCsv and read back bit for bit, and that text is written again identically
//    (the writer's form is a fixed point);
//  - tolerant mode: the same series with nothing skipped for a file that parses strictly;
//    otherwise a header error identical to the strict one, or a report of short lines (the
//    first the strict error) and a series of the documented shape;
//  - readMarkerCsv on the same bytes in a file (in /dev/shm) agrees with parseMarkerCsv.
#include <cstdint>
#include <sstream>
#include <string>

#include "ctr/markers.h"
#include "fuzz_check.h"
#include "fuzz_marker_files.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size < 1) return 0;
    const std::string text =
        ctr_fuzz::layoutText(data[0], reinterpret_cast<const char*>(data) + 1, size - 1);
    const std::string source = "markers.csv";
    ctr_fuzz::checkFileAgrees(
        text, ctr_fuzz::scratchFile("fuzz_marker_csv"),
        [](const std::string& t, const std::string& src) { return ctr::parseMarkerCsv(t, src); },
        [](const std::string& path) { return ctr::readMarkerCsv(path); });

    ctr::MarkerSeries strict;
    std::string strictError;
    try {
        strict = ctr::parseMarkerCsv(text, source);
    } catch (const ctr::CsvError& e) {
        strictError = e.what();
        FUZZ_CHECK(ctr_fuzz::isShortLine(strictError, 1024), "CsvError message: %s", e.what());
        FUZZ_CHECK(strictError.rfind(source + ":", 0) == 0, "message without source: %s",
                   e.what());
    }
    if (strictError.empty()) {
        ctr_fuzz::checkSeries(strict);
        ctr_fuzz::checkRoundTrip(strict);
        std::ostringstream once, twice;
        ctr::writeMarkerCsv(once, strict);
        ctr::writeMarkerCsv(twice, ctr::parseMarkerCsv(once.str(), "written"));
        FUZZ_CHECK(once.str() == twice.str(), "the written form is not a fixed point");
    }

    ctr::MarkerReadOptions options;
    options.tolerant = true;
    ctr::MarkerReadReport report;
    ctr::MarkerSeries tolerant;
    std::string tolerantError;
    try {
        tolerant = ctr::parseMarkerCsv(text, source, options, &report);
    } catch (const ctr::CsvError& e) {
        tolerantError = e.what();
    }
    if (strictError.empty()) {
        FUZZ_CHECK(tolerantError.empty() && report.skippedRows == 0 &&
                       ctr_fuzz::sameSeries(strict, tolerant),
                   "tolerant differs from strict on a good file");
        return 0;
    }
    if (!tolerantError.empty()) {
        FUZZ_CHECK(tolerantError == strictError, "tolerant: '%s'\n  strict: '%s'",
                   tolerantError.c_str(), strictError.c_str());
        return 0;
    }
    FUZZ_CHECK(report.skippedRows > 0, "strict failed (%s), tolerant skipped nothing",
               strictError.c_str());
    ctr_fuzz::checkReport(report, source);
    FUZZ_CHECK(report.warnings[0] == strictError, "first warning '%s', strict error '%s'",
               report.warnings[0].c_str(), strictError.c_str());
    ctr_fuzz::checkSeries(tolerant);
    ctr_fuzz::checkRoundTrip(tolerant);
    return 0;
}
