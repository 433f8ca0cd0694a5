#pragma once
/// Small CSV reader/writer for the stream and shape files of CONVENTIONS.md ("Files").
/// Numeric cells only; an empty cell reads as NaN (a missing marker is never a zero).
///
/// The rules, the same for parseCsv, readCsvFile and CsvReader: an optional UTF-8 byte order
/// mark before the header; LF or CRLF line ends; blank lines (spaces and tabs only) skipped but
/// counted, so line numbers are the ones an editor shows; the first non-blank line is the
/// header (names trimmed, none empty, none twice); every other non-blank line has one cell per
/// column, a cell is trimmed and is a finite decimal number ("+1" and "-0" included, "nan",
/// "inf", hex and units refused) or empty (NaN). Messages quote a short escaped excerpt of the
/// offending text (ctr::quoteExcerpt), never a whole cell nor raw control bytes.

#include <cstddef>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace ctr {

class CsvError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// Longest line CsvReader (and so readCsvFile) accepts, in bytes without the line end: a
/// stream is read in bounded memory. A wrench row is about 100 bytes.
inline constexpr std::size_t kMaxCsvLineBytes = std::size_t{1} << 20;  // 1 MiB

struct CsvTable {
    std::vector<std::string> header;
    std::vector<std::vector<double>> rows;  ///< every row has header.size() cells

    /// Index of a column by name. Throws CsvError naming the file and column if absent.
    int column(const std::string& name, const std::string& source = "csv") const;
};

/// Reads a whole CSV file with a header row (through CsvReader: regular files only, lines of at
/// most kMaxCsvLineBytes). Throws CsvError naming the file, line and reason for an unusable or
/// unreadable file (missing, a directory, a FIFO, a device), a row with the wrong number of
/// cells or a cell that is not a number.
CsvTable readCsvFile(const std::string& path);
/// The same rules on text in memory (no line-length limit: the text is already there).
/// Throws CsvError "<source>:<line>: <reason>".
CsvTable parseCsv(const std::string& text, const std::string& source = "csv");

/// The header rules on one line's content (without its line end, CR or byte order mark): names
/// trimmed, none empty, none twice. Throws CsvError "<source>:<line>: <reason>".
std::vector<std::string> parseCsvHeader(std::string_view line, const std::string& source,
                                        std::size_t lineNumber);
/// A word column's cell: maps a word (trimmed, not empty) to a number; false if it is not one
/// of the column's words (a session's `status` column: "ok" -> 0, ctr/status.h).
using CsvWordCell = bool (*)(std::string_view word, double& value) noexcept;
/// The row rules on one data line's content (without its line end or CR) into
/// out[0 .. header.size()): one cell per column, numbers or empty (NaN); column wordColumn
/// (if >= 0) goes through `word` instead. Throws CsvError "<source>:<line>: <reason>".
void parseCsvRow(std::string_view line, const std::vector<std::string>& header,
                 const std::string& source, std::size_t lineNumber, double* out,
                 int wordColumn = -1, CsvWordCell word = nullptr);

/// Raw data lines of a CSV stream, read but not parsed (CsvReader::nextLines), so that the
/// parsing, the costly part, can run on other threads (CsvReader::parseLine). Buffers keep
/// their capacity across clear().
struct CsvLines {
    std::string bytes;               ///< the lines' contents, back to back
    std::vector<std::size_t> ends;   ///< end offset of line i in bytes (start: ends[i - 1], or 0)
    std::vector<std::size_t> lines;  ///< line number of line i, as an editor shows it

    std::size_t size() const { return ends.size(); }
    bool empty() const { return ends.empty(); }
    std::string_view line(std::size_t i) const {
        const std::size_t start = i == 0 ? 0 : ends[i - 1];
        return std::string_view(bytes).substr(start, ends[i] - start);
    }
    void clear() {
        bytes.clear();
        ends.clear();
        lines.clear();
    }
};

/// Streams a CSV file row by row in bounded memory (a 64 KiB read buffer plus the longest
/// line), for inputs too large to hold: `estimate --wrench-csv` over 10 M rows.
/// Not copyable; movable (a moved-from reader may only be destroyed or assigned to).
class CsvReader {
public:
    /// Opens `path` and reads the header. path "-" is standard input only if allowStdin (then
    /// source() is "standard input"); otherwise the file must be a regular file
    /// (ctr::openInputFile: a FIFO, device or directory is refused at once, never read; there is
    /// no size cap). Throws CsvError "<path>: <reason>" (unusable file, empty file) or
    /// "<path>:<line>: <reason>" (a bad header).
    explicit CsvReader(const std::string& path, bool allowStdin = false);
    ~CsvReader();
    CsvReader(CsvReader&&) noexcept;
    CsvReader& operator=(CsvReader&&) noexcept;
    CsvReader(const CsvReader&) = delete;
    CsvReader& operator=(const CsvReader&) = delete;

    const std::vector<std::string>& header() const;
    /// Index of a column by name. Throws CsvError "<source>: no column 'name'".
    int column(const std::string& name) const;
    /// Reads the next data row into `row` (resized to header().size() once; no allocation per
    /// row after the first). False at end of file. Throws CsvError "<file>:<line>: <reason>"
    /// for a bad row, a line longer than kMaxCsvLineBytes or a read error.
    bool next(std::vector<double>& row);
    /// Appends the next data lines (blank ones skipped, each without its line end) to `out`,
    /// at most maxRows of them, without parsing them. Returns the number appended (0 at the end
    /// of the file). Throws CsvError for a line longer than kMaxCsvLineBytes or a read error.
    std::size_t nextLines(CsvLines& out, std::size_t maxRows);
    /// Parses line i of `lines` (from nextLines()) into out[0 .. header().size()) by the rules
    /// next() applies. Const and thread-safe: several threads may parse lines at once. Throws
    /// CsvError "<file>:<line>: <reason>".
    void parseLine(const CsvLines& lines, std::size_t i, double* out) const;

    /// The line number (1-based, as an editor shows it) of the last row next() returned; of
    /// the header before the first row.
    std::size_t line() const;
    /// The name messages give the input: the path, or "standard input".
    const std::string& source() const;

private:
    struct Impl;
    std::unique_ptr<Impl> m_impl;
};

/// One cell by the rules above, for the readers of CSV files that also hold text columns
/// (ctr/markers.h): trimmed (spaces, tabs); empty reads as NaN; anything else must be a finite
/// decimal number. Returns nullptr, or the reason it is not one ("not a number", "number out of
/// range"), which the caller puts in its "<source>:<line>: ..." message.
const char* parseCsvCell(std::string_view cell, double& value);

/// Median of the steps t[i+1] - t[i] (mean of the two middle ones for an even count), s: a
/// stream's nominal sample step. Throws std::invalid_argument for fewer than two times.
double medianStep(const std::vector<double>& t);

}  // namespace ctr
