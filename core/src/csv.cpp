#include "ctr/csv.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <set>
#include <string_view>
#include <system_error>
#include <utility>

#include "ctr/file_input.h"
#include "ctr/text.h"

namespace ctr {

namespace {

// ---- The rules (csv.h), in one place for parseCsv and CsvReader ----------------------------

constexpr std::string_view kBom = "\xEF\xBB\xBF";

std::string_view trim(std::string_view text) {
    const auto isSpace = [](char c) { return c == ' ' || c == '\t'; };
    while (!text.empty() && isSpace(text.front())) text.remove_prefix(1);
    while (!text.empty() && isSpace(text.back())) text.remove_suffix(1);
    return text;
}

/// Physical line `number` without its CR (CRLF files) and, on line 1, without the byte order
/// mark spreadsheet programs start a UTF-8 CSV with (it is not part of the first name). True
/// if it holds a row or the header.
bool contentOf(std::string_view& line, std::size_t number) {
    if (number == 1 && line.substr(0, kBom.size()) == kBom) line.remove_prefix(kBom.size());
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    // Blank lines are skipped (even in a one-column file, where one could have meant NaN).
    return !trim(line).empty();
}

/// Parses a whole cell as a finite number, or returns the reason it is not one. Empty cells are
/// handled by the caller. from_chars alone would take "nan", "inf" and "infinity", which a
/// stream must never contain: a missing value is an empty cell (CONVENTIONS.md, "Files").
const char* parseNumber(std::string_view cell, double& value) {
    std::string_view digits = cell;
    // from_chars refuses a leading '+', which printf("%+g") and some loggers write.
    if (digits.size() > 1 && digits.front() == '+' && digits[1] != '-' && digits[1] != '+') {
        digits.remove_prefix(1);
    }
    const char* end = digits.data() + digits.size();
    const auto result = std::from_chars(digits.data(), end, value);
    // "1e400x" is not a number at all; only a whole cell that is a number can be out of range
    // (from_chars sets ptr past the pattern in both cases).
    if (result.ec == std::errc::invalid_argument || result.ptr != end) return "not a number";
    if (result.ec == std::errc::result_out_of_range) return "number out of range";
    if (result.ec != std::errc() || !std::isfinite(value)) return "not a number";
    return nullptr;
}

/// Where a rule is checked: messages read "<source>:<line>: <reason>".
struct LineContext {
    const std::string& source;
    std::size_t line;

    [[noreturn]] void fail(const std::string& reason) const {
        throw CsvError(source + ":" + std::to_string(line) + ": " + reason);
    }
};

/// Splits `line` (the header's content) into trimmed, non-empty, distinct names.
std::vector<std::string> parseHeader(std::string_view line, const LineContext& at) {
    std::vector<std::string> header;
    // column() returns the first match, so a second one could never be read. A set of the
    // names seen: O(n log n) for n columns (a scan of the list per name took 36 s for 200k).
    std::set<std::string_view> seen;
    std::size_t start = 0;
    while (true) {
        const std::size_t comma = line.find(',', start);
        const std::string_view name = trim(line.substr(start, comma - start));
        if (name.empty())
            at.fail("empty column name (column " + std::to_string(header.size() + 1) + ")");
        if (!seen.insert(name).second) at.fail("duplicate column " + quoteExcerpt(name));
        header.emplace_back(name);
        if (comma == std::string_view::npos) return header;
        start = comma + 1;
    }
}

/// Parses a data row's content into out[0 .. header.size()).
void parseRow(std::string_view line, const LineContext& at, const std::vector<std::string>& header,
              double* out, int wordColumn = -1, CsvWordCell word = nullptr) {
    // Count first: a row with a cell too many is reported as such, whatever its cells hold.
    const auto cells = static_cast<std::size_t>(std::count(line.begin(), line.end(), ',')) + 1;
    if (cells != header.size()) {
        at.fail("expected " + std::to_string(header.size()) + " cells, got " +
                std::to_string(cells));
    }
    std::size_t start = 0;
    for (std::size_t i = 0; i < cells; ++i) {
        const std::size_t comma = line.find(',', start);
        const std::string_view cell = trim(line.substr(start, comma - start));
        start = comma + 1;
        if (cell.empty()) {
            out[i] = std::numeric_limits<double>::quiet_NaN();
            continue;
        }
        if (static_cast<int>(i) == wordColumn && word) {
            if (!word(cell, out[i])) {
                at.fail("column " + quoteExcerpt(header[i]) + " (" + std::to_string(i + 1) +
                        "): unknown word " + quoteExcerpt(cell));
            }
            continue;
        }
        if (const char* reason = parseNumber(cell, out[i])) {
            at.fail("column " + quoteExcerpt(header[i]) + " (" + std::to_string(i + 1) +
                    "): " + reason + ": " + quoteExcerpt(cell));
        }
    }
}

int findColumn(const std::vector<std::string>& header, const std::string& name,
               const std::string& source) {
    for (std::size_t i = 0; i < header.size(); ++i) {
        if (header[i] == name) return static_cast<int>(i);
    }
    throw CsvError(source + ": no column " + quoteExcerpt(name));
}

[[noreturn]] void failEmpty(const std::string& source) {
    throw CsvError(source + ": no header row (the file is empty)");
}

constexpr std::size_t kChunkBytes = 64 * 1024;

}  // namespace

std::vector<std::string> parseCsvHeader(std::string_view line, const std::string& source,
                                        std::size_t lineNumber) {
    return parseHeader(line, LineContext{source, lineNumber});
}

void parseCsvRow(std::string_view line, const std::vector<std::string>& header,
                 const std::string& source, std::size_t lineNumber, double* out, int wordColumn,
                 CsvWordCell word) {
    parseRow(line, LineContext{source, lineNumber}, header, out, wordColumn, word);
}

int CsvTable::column(const std::string& name, const std::string& source) const {
    return findColumn(header, name, source);
}

CsvTable parseCsv(const std::string& text, const std::string& source) {
    CsvTable table;
    std::string_view rest = text;
    bool haveHeader = false;
    std::size_t lineNumber = 0;
    while (!rest.empty()) {
        const std::size_t newline = rest.find('\n');
        std::string_view line = rest.substr(0, newline);
        rest = newline == std::string_view::npos ? std::string_view() : rest.substr(newline + 1);
        ++lineNumber;
        if (!contentOf(line, lineNumber)) continue;
        const LineContext at{source, lineNumber};
        if (!haveHeader) {
            table.header = parseHeader(line, at);
            haveHeader = true;
            continue;
        }
        std::vector<double> row(table.header.size());
        parseRow(line, at, table.header, row.data());
        table.rows.push_back(std::move(row));
    }
    if (!haveHeader) failEmpty(source);
    return table;
}

CsvTable readCsvFile(const std::string& path) {
    CsvReader reader(path);
    CsvTable table;
    table.header = reader.header();
    std::vector<double> row;
    while (reader.next(row)) table.rows.push_back(row);
    return table;
}

// ---- CsvReader ------------------------------------------------------------------------------

struct CsvReader::Impl {
    std::string source;
    InputFilePtr owned;  ///< the file, unless it is standard input (never closed)
    std::FILE* file = nullptr;
    std::unique_ptr<char[]> buffer{new char[kChunkBytes]};
    std::size_t pos = 0, end = 0;
    bool eof = false;
    std::string carry;             ///< a line split across reads; its capacity is kept
    std::size_t physicalLine = 0;  ///< lines read so far, blank ones included
    std::size_t rowLine = 0;       ///< line of the last row (or of the header)
    std::vector<std::string> header;

    /// The limit is on the content: the CR of a CRLF is not counted.
    static constexpr std::size_t kMaxRawLine = kMaxCsvLineBytes + 1;

    /// A complete line (counted already) of kMaxRawLine bytes is too long unless it ends in CR.
    void checkLength(std::string_view line) const {
        if (line.size() > kMaxCsvLineBytes && line.back() != '\r') failLong(physicalLine);
    }

    [[noreturn]] void failLong(std::size_t lineNumber) const {
        LineContext{source, lineNumber}.fail(
            "line longer than " + std::to_string(kMaxCsvLineBytes) +
            " bytes (the reader's limit, which keeps its memory bounded)");
    }

    /// The next physical line without its LF, or false at the end of the input. The view stays
    /// valid until the next call.
    bool readLine(std::string_view& line) {
        carry.clear();
        while (true) {
            if (pos < end) {
                const char* start = buffer.get() + pos;
                const std::size_t available = end - pos;
                const auto* newline = static_cast<const char*>(std::memchr(start, '\n', available));
                if (newline) {
                    const auto length = static_cast<std::size_t>(newline - start);
                    pos += length + 1;
                    if (carry.size() + length > kMaxRawLine) failLong(physicalLine + 1);
                    ++physicalLine;
                    if (carry.empty()) {
                        line = std::string_view(start, length);  // no copy: the usual case
                    } else {
                        carry.append(start, length);
                        line = carry;
                    }
                    checkLength(line);
                    return true;
                }
                if (carry.size() + available > kMaxRawLine) failLong(physicalLine + 1);
                carry.append(start, available);
                pos = end;
            }
            if (eof) {
                if (carry.empty()) return false;
                ++physicalLine;  // a last line without a line end
                line = carry;
                checkLength(line);
                return true;
            }
            end = std::fread(buffer.get(), 1, kChunkBytes, file);
            pos = 0;
            if (end < kChunkBytes) {
                if (std::ferror(file)) {
                    LineContext{source, physicalLine + 1}.fail(
                        "cannot read file: " + std::generic_category().message(errno));
                }
                eof = true;
            }
        }
    }

    /// The next line that holds content (skipping blank ones), or false at the end.
    bool readContent(std::string_view& line) {
        while (readLine(line)) {
            if (contentOf(line, physicalLine)) return true;
        }
        return false;
    }
};

CsvReader::CsvReader(const std::string& path, bool allowStdin) : m_impl(std::make_unique<Impl>()) {
    Impl& d = *m_impl;
    if (allowStdin && path == "-") {
        d.source = "standard input";
        d.file = stdin;
    } else {
        d.source = path;
        try {
            d.owned = openInputFile(path);
        } catch (const InputFileError& e) {
            throw CsvError(e.what());
        }
        d.file = d.owned.get();
    }
    std::string_view line;
    if (!d.readContent(line)) failEmpty(d.source);
    d.rowLine = d.physicalLine;
    d.header = parseHeader(line, LineContext{d.source, d.physicalLine});
}

CsvReader::~CsvReader() = default;
CsvReader::CsvReader(CsvReader&&) noexcept = default;
CsvReader& CsvReader::operator=(CsvReader&&) noexcept = default;

const std::vector<std::string>& CsvReader::header() const {
    return m_impl->header;
}

int CsvReader::column(const std::string& name) const {
    return findColumn(m_impl->header, name, m_impl->source);
}

bool CsvReader::next(std::vector<double>& row) {
    Impl& d = *m_impl;
    std::string_view line;
    if (!d.readContent(line)) return false;
    if (row.size() != d.header.size()) row.resize(d.header.size());
    parseRow(line, LineContext{d.source, d.physicalLine}, d.header, row.data());
    d.rowLine = d.physicalLine;
    return true;
}

std::size_t CsvReader::nextLines(CsvLines& out, std::size_t maxRows) {
    Impl& d = *m_impl;
    std::size_t n = 0;
    std::string_view line;
    while (n < maxRows && d.readContent(line)) {
        out.bytes.append(line);
        out.ends.push_back(out.bytes.size());
        out.lines.push_back(d.physicalLine);
        d.rowLine = d.physicalLine;
        ++n;
    }
    return n;
}

void CsvReader::parseLine(const CsvLines& lines, std::size_t i, double* out) const {
    parseRow(lines.line(i), LineContext{m_impl->source, lines.lines[i]}, m_impl->header, out);
}

std::size_t CsvReader::line() const {
    return m_impl->rowLine;
}

const std::string& CsvReader::source() const {
    return m_impl->source;
}

const char* parseCsvCell(std::string_view cell, double& value) {
    cell = trim(cell);
    if (cell.empty()) {
        value = std::numeric_limits<double>::quiet_NaN();
        return nullptr;
    }
    return parseNumber(cell, value);
}

double medianStep(const std::vector<double>& t) {
    if (t.size() < 2) throw std::invalid_argument("medianStep: needs at least two times");
    std::vector<double> dt(t.size() - 1);
    for (std::size_t i = 0; i + 1 < t.size(); ++i) dt[i] = t[i + 1] - t[i];
    const std::size_t mid = dt.size() / 2;
    std::nth_element(dt.begin(), dt.begin() + static_cast<std::ptrdiff_t>(mid), dt.end());
    const double upper = dt[mid];
    if (dt.size() % 2) return upper;
    // nth_element leaves the smaller half in front: its largest is the other middle value.
    const double lower = *std::max_element(dt.begin(), dt.begin() + static_cast<std::ptrdiff_t>(mid));
    return 0.5 * (lower + upper);
}

}  // namespace ctr
