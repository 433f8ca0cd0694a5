// Fuzz target: the CSV stream readers (core/src/csv.cpp): ctr::parseCsv on the bytes in memory
// and ctr::CsvReader on the same bytes written to a temporary file.
// Input: two layout bytes, then the CSV text. fuzz_csv:
//   byte 0 % 16 == 15: the text comes after a blank line that puts the reader's 64 KiB read
//                      boundary at text byte (byte 1) + 1 (a line split across two reads);
//   otherwise          the text as it is.
// fuzz_csv_long_line (FUZZ_CSV_LONG_LINES; its own target because each run moves several MiB,
// which would make these runs most of fuzz_csv's time): a line of kMaxCsvLineBytes - (byte 0)
// bytes plus what the text puts on it, so the reader's 1 MiB line limit is just missed, met or
// passed. byte 1 even: letters 'x' before the text's first line (a long first column name);
// odd: digits '0' after its first line end (a long number in the first cell of a row). Letters
// and digits, not spaces: trimming 1 MiB of spaces costs 50 ms under the instrumentation.
// Properties:
//  - the only exception that leaves either reader is ctr::CsvError, whose message is one short
//    printable line (cells are quoted as excerpts);
//  - a table that parsed has a non-empty header of distinct, non-empty names, every row has
//    exactly header.size() cells, and every cell is a finite number or NaN (an empty cell);
//  - CsvReader agrees with parseCsv: the same header and rows (bit for bit) and line numbers
//    that increase, or the same error message; the one allowed difference is the reader's
//    line limit (parseCsv has none), which it must then report as such.
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>

#include "ctr/csv.h"
#include "fuzz_check.h"

namespace {

std::string g_path;  // the temporary file CsvReader reads, one per fuzzing process

void removeFile() {
    if (!g_path.empty()) ::unlink(g_path.c_str());
}

bool sameCell(double a, double b) {
    return (std::isnan(a) && std::isnan(b)) || std::memcmp(&a, &b, sizeof a) == 0;
}

bool sameRow(const std::vector<double>& a, const std::vector<double>& b) {
    if (a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.size(); ++i) {
        if (!sameCell(a[i], b[i])) return false;
    }
    return true;
}

/// Any physical line (without LF, without a final CR) near the reader's limit: then the reader
/// may refuse what parseCsv reads. The margin covers a byte order mark.
bool hasLongLine(const std::string& text) {
    std::size_t start = 0;
    while (start <= text.size()) {
        std::size_t end = text.find('\n', start);
        if (end == std::string::npos) end = text.size();
        std::size_t length = end - start;
        if (length > 0 && text[end - 1] == '\r') --length;
        if (length + 3 > ctr::kMaxCsvLineBytes) return true;
        start = end + 1;
    }
    return false;
}

void writeFile(const std::string& text) {
    std::FILE* f = std::fopen(g_path.c_str(), "wb");
    FUZZ_CHECK(f != nullptr, "cannot write %s", g_path.c_str());
    FUZZ_CHECK(std::fwrite(text.data(), 1, text.size(), f) == text.size(), "short write");
    FUZZ_CHECK(std::fclose(f) == 0, "close failed");
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    std::string pattern = ctr_fuzz::scratchDir() + "/fuzz_csv.XXXXXX";
    const int fd = ::mkstemp(pattern.data());
    FUZZ_CHECK(fd >= 0, "mkstemp %s failed", pattern.c_str());
    ::close(fd);
    g_path = pattern;
    std::atexit(removeFile);
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size < 2) return 0;
    const std::size_t n = data[1];
    std::string text;
#ifndef FUZZ_CSV_LONG_LINES
    if (data[0] % 16 == 15) {
        const std::size_t prefix = 65536 - 1 - n;  // a blank line of spaces, then LF
        text.assign(prefix - 1, ' ');
        text += '\n';
    }
    text.append(reinterpret_cast<const char*>(data) + 2, size - 2);
#else
    const std::size_t fill = ctr::kMaxCsvLineBytes - data[0];
    const std::string_view rest(reinterpret_cast<const char*>(data) + 2, size - 2);
    if (n % 2 == 0) {
        text.assign(fill, 'x');
        text.append(rest);
    } else {
        const std::size_t lf = rest.find('\n');
        const std::size_t split = lf == std::string_view::npos ? rest.size() : lf + 1;
        text.append(rest.substr(0, split));
        if (lf == std::string_view::npos) text += '\n';
        text.append(fill, '0');
        text.append(rest.substr(split));
    }
#endif

    // parseCsv, on the bytes in memory, under the file's name so that messages can be compared.
    ctr::CsvTable table;
    std::string parseError;
    try {
        table = ctr::parseCsv(text, g_path);
    } catch (const ctr::CsvError& e) {
        parseError = e.what();
        FUZZ_CHECK(ctr_fuzz::isShortLine(parseError, 1024), "CsvError message: %s", e.what());
    }
    if (parseError.empty()) {
        FUZZ_CHECK(!table.header.empty(), "a table without columns");
        for (std::size_t i = 0; i < table.header.size(); ++i) {
            FUZZ_CHECK(!table.header[i].empty(), "empty column name %zu", i);
            for (std::size_t j = 0; j < i; ++j)
                FUZZ_CHECK(table.header[i] != table.header[j], "duplicate column %zu/%zu", j, i);
            FUZZ_CHECK(table.column(table.header[i]) == static_cast<int>(i), "column(%zu)", i);
        }
        for (std::size_t r = 0; r < table.rows.size(); ++r) {
            const std::vector<double>& row = table.rows[r];
            FUZZ_CHECK(row.size() == table.header.size(), "row %zu has %zu cells, header %zu", r,
                       row.size(), table.header.size());
            for (double v : row) FUZZ_CHECK(!std::isinf(v), "row %zu holds an infinity", r);
        }
    }

    // CsvReader, on the same bytes in a file.
    writeFile(text);
    std::vector<std::string> header;
    std::vector<std::vector<double>> rows;
    std::string readError;
    try {
        ctr::CsvReader reader(g_path);
        header = reader.header();
        std::vector<double> row;
        std::size_t lastLine = reader.line();
        while (reader.next(row)) {
            FUZZ_CHECK(reader.line() > lastLine, "line %zu after %zu", reader.line(), lastLine);
            lastLine = reader.line();
            FUZZ_CHECK(row.size() == header.size(), "reader row of %zu cells", row.size());
            rows.push_back(row);
        }
    } catch (const ctr::CsvError& e) {
        readError = e.what();
        FUZZ_CHECK(ctr_fuzz::isShortLine(readError, 1024), "CsvError message: %s", e.what());
    }

    if (hasLongLine(text) && !readError.empty() &&
        readError.find("line longer than") != std::string::npos)
        return 0;  // the reader's limit; parseCsv may read it or fail later
    FUZZ_CHECK(readError == parseError, "CsvReader: '%s'\n  parseCsv: '%s'", readError.c_str(),
               parseError.c_str());
    if (!readError.empty()) return 0;
    FUZZ_CHECK(header == table.header, "headers differ");
    FUZZ_CHECK(rows.size() == table.rows.size(), "CsvReader %zu rows, parseCsv %zu", rows.size(),
               table.rows.size());
    for (std::size_t r = 0; r < rows.size(); ++r)
        FUZZ_CHECK(sameRow(rows[r], table.rows[r]), "row %zu differs", r);
    return 0;
}
