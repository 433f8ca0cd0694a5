#pragma once
/// Small CSV reader/writer for the stream and shape files of CONVENTIONS.md ("Files").
/// Numeric cells only; an empty cell reads as NaN (a missing marker is never a zero).

#include <stdexcept>
#include <string>
#include <vector>

namespace ctr {

class CsvError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

struct CsvTable {
    std::vector<std::string> header;
    std::vector<std::vector<double>> rows;  ///< every row has header.size() cells

    /// Index of a column by name. Throws CsvError naming the file and column if absent.
    int column(const std::string& name, const std::string& source = "csv") const;
};

/// Reads a CSV file with a header row. Throws CsvError naming the file, line and reason for an
/// unreadable file, a row with the wrong number of cells or a cell that is not a number.
CsvTable readCsvFile(const std::string& path);
CsvTable parseCsv(const std::string& text, const std::string& source = "csv");

}  // namespace ctr
