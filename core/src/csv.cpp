#include "ctr/csv.h"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <string_view>
#include <system_error>

namespace ctr {

namespace {

std::string_view trim(std::string_view text) {
    const auto isSpace = [](char c) { return c == ' ' || c == '\t'; };
    while (!text.empty() && isSpace(text.front())) text.remove_prefix(1);
    while (!text.empty() && isSpace(text.back())) text.remove_suffix(1);
    return text;
}

/// Splits one line at every comma; "a,,b" gives three cells and "a," two (the last empty).
std::vector<std::string_view> splitCells(std::string_view line) {
    std::vector<std::string_view> cells;
    std::size_t start = 0;
    while (true) {
        const std::size_t comma = line.find(',', start);
        if (comma == std::string_view::npos) {
            cells.push_back(trim(line.substr(start)));
            return cells;
        }
        cells.push_back(trim(line.substr(start, comma - start)));
        start = comma + 1;
    }
}

/// Parses a whole cell as a finite number, or returns false. Empty cells are handled by the
/// caller. from_chars alone would take "nan", "inf" and "infinity", which a stream must never
/// contain: a missing value is an empty cell (CONVENTIONS.md, "Files").
bool parseNumber(std::string_view cell, double& value, std::string& reason) {
    std::string_view digits = cell;
    // from_chars refuses a leading '+', which printf("%+g") and some loggers write.
    if (digits.size() > 1 && digits.front() == '+' && digits[1] != '-' && digits[1] != '+') {
        digits.remove_prefix(1);
    }
    const char* end = digits.data() + digits.size();
    const auto result = std::from_chars(digits.data(), end, value);
    if (result.ec == std::errc::result_out_of_range) {
        reason = "number out of range";
        return false;
    }
    if (result.ec != std::errc() || result.ptr != end || !std::isfinite(value)) {
        reason = "not a number";
        return false;
    }
    return true;
}

class LineError {
public:
    LineError(const std::string& source, std::size_t line) : m_source(source), m_line(line) {}
    [[noreturn]] void fail(const std::string& reason) const {
        throw CsvError(m_source + ":" + std::to_string(m_line) + ": " + reason);
    }

private:
    const std::string& m_source;
    std::size_t m_line;
};

}  // namespace

int CsvTable::column(const std::string& name, const std::string& source) const {
    for (std::size_t i = 0; i < header.size(); ++i) {
        if (header[i] == name) return static_cast<int>(i);
    }
    throw CsvError(source + ": no column '" + name + "'");
}

CsvTable parseCsv(const std::string& text, const std::string& source) {
    CsvTable table;
    std::string_view rest = text;
    // Spreadsheet programs start a UTF-8 CSV with a byte order mark; it is not part of the name.
    constexpr std::string_view kBom = "\xEF\xBB\xBF";
    if (rest.substr(0, kBom.size()) == kBom) rest.remove_prefix(kBom.size());

    bool haveHeader = false;
    std::size_t lineNumber = 0;
    while (!rest.empty()) {
        const std::size_t newline = rest.find('\n');
        std::string_view line = rest.substr(0, newline);
        rest = newline == std::string_view::npos ? std::string_view() : rest.substr(newline + 1);
        ++lineNumber;
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        // Blank lines are skipped (even in a one-column file, where one could have meant NaN).
        if (trim(line).empty()) continue;

        const LineError error(source, lineNumber);
        const std::vector<std::string_view> cells = splitCells(line);
        if (!haveHeader) {
            for (std::size_t i = 0; i < cells.size(); ++i) {
                const std::string name(cells[i]);
                if (name.empty())
                    error.fail("empty column name (column " + std::to_string(i + 1) + ")");
                for (const std::string& previous : table.header) {
                    // column() returns the first match, so a second one could never be read.
                    if (previous == name) error.fail("duplicate column '" + name + "'");
                }
                table.header.push_back(name);
            }
            haveHeader = true;
            continue;
        }

        if (cells.size() != table.header.size()) {
            error.fail("expected " + std::to_string(table.header.size()) + " cells, got " +
                       std::to_string(cells.size()));
        }
        std::vector<double> row(cells.size());
        for (std::size_t i = 0; i < cells.size(); ++i) {
            if (cells[i].empty()) {
                row[i] = std::numeric_limits<double>::quiet_NaN();
                continue;
            }
            std::string reason;
            if (!parseNumber(cells[i], row[i], reason)) {
                error.fail("column '" + table.header[i] + "' (" + std::to_string(i + 1) +
                           "): " + reason + ": '" + std::string(cells[i]) + "'");
            }
        }
        table.rows.push_back(std::move(row));
    }
    if (!haveHeader) throw CsvError(source + ": no header row (the file is empty)");
    return table;
}

CsvTable readCsvFile(const std::string& path) {
    std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "rb"),
                                                         &std::fclose);
    if (!file) {
        throw CsvError(path + ": cannot open file: " + std::generic_category().message(errno));
    }
    std::string text;
    char buffer[8192];
    std::size_t n = 0;
    while ((n = std::fread(buffer, 1, sizeof(buffer), file.get())) > 0) text.append(buffer, n);
    // fopen succeeds on a directory on Linux; the read is what fails (EISDIR).
    if (std::ferror(file.get())) {
        throw CsvError(path + ": cannot read file: " + std::generic_category().message(errno));
    }
    return parseCsv(text, path);
}

}  // namespace ctr
