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

    const auto strict = ctr_fuzz::checkStrictAndTolerant(
        text, source,
        [](const std::string& t, const std::string& src, bool tolerant, ctr::MarkerReadReport* report) {
            ctr::MarkerReadOptions options;
            options.tolerant = tolerant;
            return ctr::parseMarkerCsv(t, src, options, report);
        });
    if (strict) {
        std::ostringstream once, twice;
        ctr::writeMarkerCsv(once, *strict);
        ctr::writeMarkerCsv(twice, ctr::parseMarkerCsv(once.str(), "written"));
        FUZZ_CHECK(once.str() == twice.str(), "the written form is not a fixed point");
    }
    return 0;
}
