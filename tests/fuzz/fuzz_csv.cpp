// Fuzz target: the CSV stream readers (core/src/csv.cpp): ctr::parseCsv on the input bytes.
// Properties:
//  - the only exception that leaves the reader is ctr::CsvError, whose message is one short
//    printable line (cells are quoted as excerpts);
//  - a table that parsed has a non-empty header of distinct, non-empty names, every row has
//    exactly header.size() cells, and every cell is a finite number or NaN (an empty cell);
//    never an infinity.
#include <cmath>
#include <cstdint>
#include <string>

#include "ctr/csv.h"
#include "fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    ctr::CsvTable table;
    try {
        table = ctr::parseCsv(text, "fuzz.csv");
    } catch (const ctr::CsvError& e) {
        FUZZ_CHECK(ctr_fuzz::isShortLine(e.what(), 1024), "CsvError message: %s", e.what());
        return 0;
    }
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
    return 0;
}
