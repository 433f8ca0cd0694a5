// Fuzz target: ctr::parseMotiveCsv (core/src/markers.cpp), OptiTrack Motive CSV exports.
// Input: one option byte (bit 0: also Rigid Body Marker columns; the layout of
// fuzz_marker_files.h's layoutText: % 16 == 15 puts the file reader's 64 KiB boundary inside
// the text), then the file's text.
// Properties:
//  - the only exception that leaves the reader is ctr::CsvError, its message one short
//    printable line starting with the source's name;
//  - a series that parsed has the documented shape (fuzz_marker_files.h: names writable and
//    distinct, positions all finite or all NaN, times strictly increasing), is written by
//    writeMarkerCsv and read back by parseMarkerCsv bit for bit;
//  - tolerant mode: never throws for a file that parses strictly, and then gives the same
//    series with nothing skipped; otherwise its report holds at most kMaxMarkerWarnings short
//    lines, one per skipped row, each naming the source; a bad header throws in both modes
//    with the same message;
//  - readMotiveCsv on the same bytes in a file (in /dev/shm) agrees with parseMotiveCsv.
#include <cstdint>
#include <string>

#include "ctr/markers.h"
#include "fuzz_check.h"
#include "fuzz_marker_files.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size < 1) return 0;
    const std::string text =
        ctr_fuzz::layoutText(data[0], reinterpret_cast<const char*>(data) + 1, size - 1);
    const std::string source = "take.csv";
    ctr::MotiveOptions options;
    options.rigidBodyMarkers = (data[0] & 1) != 0;
    ctr_fuzz::checkFileAgrees(
        text, ctr_fuzz::scratchFile("fuzz_motive_csv"),
        [&](const std::string& t, const std::string& src) {
            return ctr::parseMotiveCsv(t, src, options);
        },
        [&](const std::string& path) { return ctr::readMotiveCsv(path, options); });

    ctr_fuzz::checkStrictAndTolerant(
        text, source,
        [&](const std::string& t, const std::string& src, bool tolerant, ctr::MarkerReadReport* report) {
            ctr::MotiveOptions o = options;
            o.tolerant = tolerant;
            return ctr::parseMotiveCsv(t, src, o, report);
        });
    return 0;
}
