#include "ctr/markers.h"

#include <algorithm>
#include <cstdio>
#include <charconv>
#include <cmath>
#include <deque>
#include <fstream>
#include <limits>
#include <map>
#include <ostream>
#include <stdexcept>
#include <string_view>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include "ctr/file_input.h"
#include "ctr/text.h"

namespace ctr {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::string_view kBom = "\xEF\xBB\xBF";

std::string_view trim(std::string_view text) {
    const auto isSpace = [](char c) { return c == ' ' || c == '\t'; };
    while (!text.empty() && isSpace(text.front())) text.remove_prefix(1);
    while (!text.empty() && isSpace(text.back())) text.remove_suffix(1);
    return text;
}

/// A failure of one line; the readers add "<source>:<line>: " (or skip the row when tolerant).
struct LineError {
    std::string reason;
};

[[noreturn]] void fail(const std::string& source, std::size_t line, const std::string& reason) {
    throw CsvError(source + ":" + std::to_string(line) + ": " + reason);
}

/// The physical lines of an input, as an editor numbers them: LF or CRLF ends, the UTF-8 byte
/// order mark of line 1 dropped (the rules of ctr/csv.h). A line's view stays valid until the
/// next call of next().
class Lines {
public:
    virtual ~Lines() = default;
    /// Numbers the lines from `first` on (a piece of a file): the next line is line `first`.
    void startAt(std::size_t first) { m_number = first - 1; }
    /// The next line without its end; false at the end of the input.
    bool next(std::string_view& line) {
        if (!raw(line)) return false;
        ++m_number;
        if (m_number == 1 && line.substr(0, kBom.size()) == kBom) line.remove_prefix(kBom.size());
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        return true;
    }
    std::size_t number() const { return m_number; }

protected:
    /// The next physical line without its LF; false at the end (a last line end ends no line).
    virtual bool raw(std::string_view& line) = 0;

private:
    std::size_t m_number = 0;
};

/// The lines of a text in memory (no length limit: the text is already there).
class TextLines final : public Lines {
public:
    explicit TextLines(std::string_view text) : m_rest(text) {}

private:
    bool raw(std::string_view& line) override {
        if (m_done) return false;
        const std::size_t newline = m_rest.find('\n');
        line = m_rest.substr(0, newline);
        if (newline == std::string_view::npos) {
            m_done = true;
            if (line.empty() && m_started) return false;  // the text ended with a line end
        } else {
            m_rest.remove_prefix(newline + 1);
        }
        m_started = true;
        return true;
    }
    std::string_view m_rest;
    bool m_done = false, m_started = false;
};

/// The lines of a file read in 64 KiB chunks: memory holds one chunk and the longest line,
/// which may be at most kMaxCsvLineBytes (as CsvReader's).
class FileLines final : public Lines {
public:
    explicit FileLines(const std::string& path) : m_path(path) {
        try {
            m_file = openInputFile(path, kMaxMarkerFileBytes);
        } catch (const InputFileError& e) {
            throw CsvError(e.what());
        }
    }

private:
    bool raw(std::string_view& line) override {
        if (m_done) return false;
        while (true) {
            const std::size_t newline = m_buffer.find('\n', m_pos);
            const std::size_t length =
                (newline == std::string::npos ? m_buffer.size() : newline) - m_pos;
            if (length > kMaxCsvLineBytes)
                throw CsvError(m_path + ":" + std::to_string(number() + 1) +
                               ": line longer than " + std::to_string(kMaxCsvLineBytes) +
                               " bytes");
            if (newline != std::string::npos) {
                line = std::string_view(m_buffer).substr(m_pos, length);
                m_pos = newline + 1;
                m_started = true;
                return true;
            }
            if (m_eof) {
                m_done = true;
                if (m_pos == m_buffer.size() && m_started) return false;  // ended with a line end
                line = std::string_view(m_buffer).substr(m_pos);
                return true;
            }
            m_buffer.erase(0, m_pos);
            m_pos = 0;
            const std::size_t had = m_buffer.size();
            m_buffer.resize(had + kChunk);
            const std::size_t got = std::fread(m_buffer.data() + had, 1, kChunk, m_file.get());
            m_buffer.resize(had + got);
            if (got < kChunk) {
                if (std::ferror(m_file.get()))
                    throw CsvError(m_path + ": read error after line " + std::to_string(number()));
                m_eof = true;
            }
        }
    }
    static constexpr std::size_t kChunk = 64 * 1024;
    std::string m_path;
    InputFilePtr m_file;
    std::string m_buffer;
    std::size_t m_pos = 0;
    bool m_eof = false, m_started = false, m_done = false;
};

bool isBlank(std::string_view line) { return trim(line).empty(); }

/// Splits one line into cells. A cell is either plain text up to the next comma, or (after
/// optional spaces) a double-quoted text in which "" stands for one quote, followed only by
/// spaces. Quoted cells are kept as they are (no trimming inside the quotes); plain ones are
/// trimmed. Views point into `line` or into `storage` (cleared at each call).
class CellSplitter {
public:
    const std::vector<std::string_view>& split(std::string_view line) {
        m_cells.clear();
        m_storage.clear();
        std::size_t i = 0;
        while (true) {
            std::size_t j = i;
            while (j < line.size() && (line[j] == ' ' || line[j] == '\t')) ++j;
            if (j < line.size() && line[j] == '"') {
                std::string unquoted;
                bool escaped = false;
                std::size_t k = j + 1;
                const std::size_t start = k;
                while (true) {
                    if (k >= line.size()) throw LineError{"a quoted cell is not closed"};
                    if (line[k] == '"') {
                        if (k + 1 < line.size() && line[k + 1] == '"') {
                            if (!escaped) unquoted.assign(line.substr(start, k - start));
                            escaped = true;
                            unquoted += '"';
                            k += 2;
                            continue;
                        }
                        break;
                    }
                    if (escaped) unquoted += line[k];
                    ++k;
                }
                std::string_view cell = line.substr(start, k - start);
                if (escaped) cell = m_storage.emplace_back(std::move(unquoted));
                ++k;  // past the closing quote
                while (k < line.size() && (line[k] == ' ' || line[k] == '\t')) ++k;
                if (k < line.size() && line[k] != ',')
                    throw LineError{"text after a quoted cell: " + quoteExcerpt(line.substr(k))};
                m_cells.push_back(cell);
                if (k >= line.size()) return m_cells;
                i = k + 1;
            } else {
                const std::size_t comma = line.find(',', i);
                m_cells.push_back(trim(line.substr(i, comma - i)));
                if (comma == std::string_view::npos) return m_cells;
                i = comma + 1;
            }
        }
    }

private:
    std::vector<std::string_view> m_cells;
    std::deque<std::string> m_storage;  // a deque: its elements never move, views stay valid
};

/// A cell as a finite number or NaN (empty), by ctr/csv.h's rules; `what` names it in the
/// reason.
double numberCell(std::string_view cell, const std::string& what) {
    double value = 0;
    if (const char* reason = parseCsvCell(cell, value))
        throw LineError{what + ": " + reason + ": " + quoteExcerpt(cell)};
    return value;
}

void warn(MarkerReadReport* report, const std::string& source, std::size_t line,
          const std::string& reason) {
    if (!report) return;
    ++report->skippedRows;
    if (report->warnings.size() < kMaxMarkerWarnings)
        report->warnings.push_back(source + ":" + std::to_string(line) + ": " + reason);
}

/// A Motive name as a marker name: trimmed, a comma, a double quote or a control byte as '_'.
std::string markerName(std::string_view name) {
    std::string out(trim(name));
    for (char& c : out) {
        const auto u = static_cast<unsigned char>(c);
        if (c == ',' || c == '"' || u < 0x20 || u == 0x7f) c = '_';
    }
    return out;
}

std::string lower(std::string_view text) {
    std::string out(text);
    for (char& c : out)
        if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
    return out;
}

/// "<name> X" for messages: the name as is when it is short (it has no control bytes), else as
/// an excerpt.
std::string markerAxis(const std::string& name, int axis) {
    std::string out = name.size() <= kExcerptBytes ? name : quoteExcerpt(name);
    out += ' ';
    out += "XYZ"[axis];
    return out;
}

/// "1.2", "1.21", ..., "1.29" and longer decimals of the form 1.2x.
bool isFormat12x(std::string_view version) {
    if (version.substr(0, 3) != "1.2") return false;
    return std::all_of(version.begin() + 3, version.end(),
                       [](char c) { return c >= '0' && c <= '9'; });
}

}  // namespace

int MarkerSeries::find(const std::string& name) const {
    for (std::size_t k = 0; k < names.size(); ++k)
        if (names[k] == name) return static_cast<int>(k);
    return -1;
}

std::size_t MarkerSeries::frameAtOrAfter(double time) const {
    return static_cast<std::size_t>(std::lower_bound(t.begin(), t.end(), time) - t.begin());
}

// ---- Motive ---------------------------------------------------------------------------------

namespace {

MarkerSeries parseMotive(Lines& lines, const std::string& source, const MotiveOptions& options,
                         MarkerReadReport* report) {
    CellSplitter splitter;
    std::string_view line;
    const auto cellsOf = [&](std::string_view l) -> const std::vector<std::string_view>& {
        try {
            return splitter.split(l);
        } catch (const LineError& e) {
            fail(source, lines.number(), e.reason);
        }
    };

    // Row 1: metadata pairs.
    bool any = false;
    while (lines.next(line)) {
        if (!isBlank(line)) {
            any = true;
            break;
        }
    }
    if (!any) throw CsvError(source + ": empty file (no Motive metadata row)");
    const std::size_t metaLine = lines.number();
    double unitM = 0;
    {
        const auto& cells = cellsOf(line);
        if (cells[0] != "Format Version")
            fail(source, metaLine,
                 "not a Motive CSV export: the first row starts with " + quoteExcerpt(cells[0]) +
                     ", not 'Format Version'");
        std::map<std::string, std::string, std::less<>> meta;
        for (std::size_t i = 0; i + 1 < cells.size(); i += 2) {
            if (!cells[i].empty()) meta.emplace(std::string(cells[i]), std::string(cells[i + 1]));
        }
        const std::string& version = meta["Format Version"];
        if (!isFormat12x(version))
            fail(source, metaLine,
                 "Format Version " + quoteExcerpt(version) + " is not supported (1.2x only)");
        const auto units = meta.find("Length Units");
        if (units == meta.end())
            fail(source, metaLine, "no 'Length Units' in the metadata row");
        const std::string u = lower(trim(units->second));
        if (u == "meters" || u == "metres") unitM = 1.0;
        else if (u == "centimeters" || u == "centimetres") unitM = 0.01;
        else if (u == "millimeters" || u == "millimetres") unitM = 0.001;
        else
            fail(source, metaLine,
                 "unknown Length Units " + quoteExcerpt(units->second) +
                     " (Meters, Centimeters or Millimeters)");
    }

    // Header rows, told apart by their second cell, up to the axis row "Frame,Time (Seconds),...".
    std::vector<std::string> typeRow, nameRow, componentRow, axisRow;
    std::size_t typeLine = 0, nameLine = 0, componentLine = 0, axisLine = 0;
    const auto keep = [](const std::vector<std::string_view>& cells) {
        return std::vector<std::string>(cells.begin(), cells.end());
    };
    while (lines.next(line)) {
        if (isBlank(line)) continue;
        const auto& cells = cellsOf(line);
        const std::string_view second = cells.size() > 1 ? cells[1] : std::string_view();
        const auto once = [&](std::vector<std::string>& row, std::size_t& at, const char* what) {
            if (at != 0)
                fail(source, lines.number(),
                     std::string("a second ") + what + " row (the first is line " +
                         std::to_string(at) + ")");
            row = keep(cells);
            at = lines.number();
        };
        if (cells[0] == "Frame") {
            axisRow = keep(cells);
            axisLine = lines.number();
            break;
        }
        if (!cells[0].empty())
            fail(source, lines.number(),
                 "not a Motive header row: it starts with " + quoteExcerpt(cells[0]) +
                     " (expected an empty cell, or 'Frame' on the axis row)");
        if (second == "Type") once(typeRow, typeLine, "Type");
        else if (second == "Name") once(nameRow, nameLine, "Name");
        else if (second == "ID") continue;
        else if (second.empty()) once(componentRow, componentLine, "component");
        else
            fail(source, lines.number(),
                 "unknown Motive header row " + quoteExcerpt(second) +
                     " (expected Type, Name, ID or a component row)");
    }
    if (axisLine == 0)
        throw CsvError(source + ": no axis row 'Frame,Time (Seconds),X,Y,Z,...' (no data)");
    if (typeLine == 0) fail(source, axisLine, "no Type row before the axis row");
    if (nameLine == 0) fail(source, axisLine, "no Name row before the axis row");
    if (componentLine == 0)
        fail(source, axisLine, "no component row (Position, Rotation, ...) before the axis row");

    const std::size_t columns = std::max({typeRow.size(), nameRow.size(), componentRow.size(),
                                          axisRow.size()});
    const auto cellOf = [](const std::vector<std::string>& row, std::size_t i) -> std::string {
        return i < row.size() ? row[i] : std::string();
    };
    std::size_t timeColumn = columns;
    for (std::size_t i = 0; i < axisRow.size(); ++i) {
        // The first two cells of the Type row are its label: the time is not an asset's column.
        if (axisRow[i] == "Time (Seconds)" && (i < 2 || cellOf(typeRow, i).empty())) {
            timeColumn = i;
            break;
        }
    }
    if (timeColumn == columns) fail(source, axisLine, "no 'Time (Seconds)' column");

    // The markers: (type, name) -> its X, Y, Z columns.
    struct Source {
        bool rigidBody = false;
        std::string name;  // as in the file
        std::size_t column[3];  // `columns` until found
    };
    std::vector<Source> found;
    std::map<std::pair<bool, std::string>, std::size_t> index;
    for (std::size_t i = 2; i < columns; ++i) {
        const std::string type = cellOf(typeRow, i);
        const bool rigid = type == "Rigid Body Marker";
        if (type != "Marker" && !(rigid && options.rigidBodyMarkers)) continue;
        if (cellOf(componentRow, i) != "Position") continue;
        const std::string axis = cellOf(axisRow, i);
        const int a = axis == "X" ? 0 : axis == "Y" ? 1 : axis == "Z" ? 2 : -1;
        const std::string name = cellOf(nameRow, i);
        if (a < 0)
            fail(source, axisLine,
                 "column " + std::to_string(i + 1) + " (" + type + " " + quoteExcerpt(name) +
                     " Position): axis " + quoteExcerpt(axis) + ", expected X, Y or Z");
        if (trim(name).empty())
            fail(source, nameLine, "column " + std::to_string(i + 1) + " (" + type + "): no Name");
        auto [it, added] = index.emplace(std::make_pair(rigid, name), found.size());
        if (added) {
            found.push_back(Source{rigid, name, {columns, columns, columns}});
        }
        Source& s = found[it->second];
        if (s.column[a] != columns)
            fail(source, axisLine,
                 type + " " + quoteExcerpt(name) + " Position " + axis + " twice (columns " +
                     std::to_string(s.column[a] + 1) + " and " + std::to_string(i + 1) + ")");
        s.column[a] = i;
    }

    if (found.empty()) {
        // A file of rigid bodies only imports nothing: say so, and where the markers may be.
        const bool rigid = std::find(typeRow.begin(), typeRow.end(), "Rigid Body Marker") !=
                           typeRow.end();
        fail(source, typeLine,
             std::string("no Marker columns with a Position") +
                 (rigid && !options.rigidBodyMarkers
                      ? " (there are Rigid Body Marker columns: ask for those)"
                      : ""));
    }
    MarkerSeries series;
    std::unordered_map<std::string, std::size_t> byName;
    for (const Source& s : found) {
        for (int a = 0; a < 3; ++a) {
            if (s.column[a] == columns)
                fail(source, axisLine,
                     std::string(s.rigidBody ? "Rigid Body Marker " : "Marker ") +
                         quoteExcerpt(s.name) + " has no Position " + "XYZ"[a] + " column");
        }
        std::string name = markerName(s.name);
        if (s.rigidBody && index.count({false, s.name})) name += " (rigid body marker)";
        if (!byName.emplace(name, series.names.size()).second)
            fail(source, nameLine,
                 "two markers named " + quoteExcerpt(name) +
                     " (after a comma, quote or control byte became '_')");
        series.names.push_back(std::move(name));
    }

    // Data rows.
    const std::size_t n = found.size();
    std::vector<Vec3> row(n);
    while (lines.next(line)) {
        if (isBlank(line)) continue;
        try {
            const auto& cells = splitter.split(line);
            if (cells.size() > columns)
                throw LineError{"expected at most " + std::to_string(columns) + " cells, got " +
                                std::to_string(cells.size())};
            if (timeColumn >= cells.size() || cells[timeColumn].empty())
                throw LineError{"no time (column " + std::to_string(timeColumn + 1) + ")"};
            const double t = numberCell(cells[timeColumn], "Time (Seconds)");
            if (!series.t.empty() && !(t > series.t.back()))
                throw LineError{"time " + quoteExcerpt(cells[timeColumn]) +
                                " does not increase (the previous frame is at " +
                                std::to_string(series.t.back()) + " s)"};
            for (std::size_t k = 0; k < n; ++k) {
                Vec3 p;
                bool occluded = false;
                for (int a = 0; a < 3; ++a) {
                    const std::size_t c = found[k].column[a];
                    const std::string_view cell = c < cells.size() ? cells[c] : std::string_view();
                    double v = 0;
                    if (const char* reason = parseCsvCell(cell, v))
                        throw LineError{markerAxis(series.names[k], a) + ": " + reason + ": " +
                                        quoteExcerpt(cell)};
                    p[a] = v * unitM;
                    if (std::isnan(p[a])) occluded = true;
                    else if (!std::isfinite(p[a]))
                        throw LineError{markerAxis(series.names[k], a) +
                                        ": out of range in metres: " + quoteExcerpt(cell)};
                }
                row[k] = occluded ? Vec3::Constant(kNaN) : p;
            }
            series.t.push_back(t);
            series.p.insert(series.p.end(), row.begin(), row.end());
        } catch (const LineError& e) {
            if (!options.tolerant) fail(source, lines.number(), e.reason);
            warn(report, source, lines.number(), e.reason);
        }
    }
    return series;
}

}  // namespace

MarkerSeries parseMotiveCsv(const std::string& text, const std::string& source,
                            const MotiveOptions& options, MarkerReadReport* report) {
    TextLines lines(text);
    return parseMotive(lines, source, options, report);
}

MarkerSeries readMotiveCsv(const std::string& path, const MotiveOptions& options,
                           MarkerReadReport* report) {
    FileLines lines(path);
    return parseMotive(lines, path, options, report);
}

// ---- Plain marker CSV -----------------------------------------------------------------------

namespace {

const char* const kPlainColumns[5] = {"t", "marker", "x", "y", "z"};

/// The columns t, marker, x, y, z of a plain marker CSV's header.
void plainColumns(const std::vector<std::string>& header, const std::string& source,
                  std::size_t headerLine, std::size_t (&col)[5]) {
    for (int c = 0; c < 5; ++c) {
        const auto it = std::find(header.begin(), header.end(), kPlainColumns[c]);
        if (it == header.end())
            fail(source, headerLine,
                 std::string("no column '") + kPlainColumns[c] + "' (the header must name t,marker,x,y,z)");
        col[c] = static_cast<std::size_t>(it - header.begin());
    }
}

/// The data rows of a plain marker CSV from `lines` on (the header read), markers `names`
/// known before (kept in their order, new ones appended).
MarkerSeries parsePlainRows(Lines& lines, const std::vector<std::string>& header,
                            const std::size_t (&col)[5], std::vector<std::string>& names,
                            const std::string& source, const MarkerReadOptions& options,
                            MarkerReadReport* report) {
    CellSplitter splitter;
    std::string_view line;
    // Frame-major as rows come, with room for `stride` markers per frame: a new marker beyond it
    // doubles the stride (a copy, a few times per file); compacted to the markers at the end.
    MarkerSeries series;
    series.names = names;
    std::size_t stride = series.names.size();
    std::unordered_map<std::string, std::size_t> byName;
    for (std::size_t k = 0; k < series.names.size(); ++k) byName.emplace(series.names[k], k);
    std::vector<std::size_t> lastFrame(series.names.size(), 0);  // per marker: 1 + its last frame
    while (lines.next(line)) {
        if (isBlank(line)) continue;
        try {
            const auto& cells = splitter.split(line);
            if (cells.size() != header.size())
                throw LineError{"expected " + std::to_string(header.size()) + " cells, got " +
                                std::to_string(cells.size())};
            if (cells[col[0]].empty()) throw LineError{"no time (column 't' is empty)"};
            const double t = numberCell(cells[col[0]], "column 't'");
            const std::string_view name = trim(cells[col[1]]);
            if (name.empty()) throw LineError{"no marker name (column 'marker' is empty)"};
            double unused = 0;
            if (!markerNameCell(name, unused))
                throw LineError{"marker name " + quoteExcerpt(name) +
                                " has a comma, a quote or a control byte"};
            Vec3 p;
            bool occluded = false;
            for (int a = 0; a < 3; ++a) {
                p[a] = numberCell(cells[col[2 + a]], std::string("column '") + kPlainColumns[2 + a] + "'");
                if (std::isnan(p[a])) occluded = true;
            }
            if (occluded) p.setConstant(kNaN);
            bool newFrame = series.t.empty();
            if (!newFrame) {
                if (t < series.t.back())
                    throw LineError{"t " + quoteExcerpt(cells[col[0]]) +
                                    " goes back (the previous row is at " +
                                    std::to_string(series.t.back()) + " s)"};
                newFrame = t != series.t.back();
            }
            const std::size_t frame = series.t.size() - (newFrame ? 0 : 1);
            std::size_t marker;
            const auto it = byName.find(std::string(name));
            if (it == byName.end()) {
                marker = series.names.size();
            } else {
                marker = it->second;
                if (lastFrame[marker] == frame + 1)
                    throw LineError{"marker " + quoteExcerpt(name) + " twice at t = " +
                                    quoteExcerpt(cells[col[0]])};
            }
            // Every check passed: commit the row.
            if (it == byName.end()) {
                if (marker == stride) {
                    const std::size_t wider = std::max<std::size_t>(4, 2 * stride);
                    std::vector<Vec3> p2(series.t.size() * wider, Vec3::Constant(kNaN));
                    for (std::size_t f = 0; f < series.t.size(); ++f)
                        std::copy_n(series.p.begin() + static_cast<std::ptrdiff_t>(f * stride),
                                    stride, p2.begin() + static_cast<std::ptrdiff_t>(f * wider));
                    series.p = std::move(p2);
                    stride = wider;
                }
                byName.emplace(std::string(name), marker);
                series.names.emplace_back(name);
                lastFrame.push_back(0);
            }
            if (newFrame) {
                series.t.push_back(t);
                series.p.resize(series.t.size() * stride, Vec3::Constant(kNaN));
            }
            lastFrame[marker] = frame + 1;
            series.p[frame * stride + marker] = p;
        } catch (const LineError& e) {
            if (!options.tolerant) fail(source, lines.number(), e.reason);
            warn(report, source, lines.number(), e.reason);
        }
    }
    // Compact in place: frame f moves from f * stride to f * n <= f * stride.
    const std::size_t n = series.names.size();
    for (std::size_t f = 0; f < series.t.size(); ++f)
        for (std::size_t k = 0; k < n; ++k) series.p[f * n + k] = series.p[f * stride + k];
    series.p.resize(series.t.size() * n);
    series.p.shrink_to_fit();
    names = series.names;
    return series;
}

MarkerSeries parsePlain(Lines& lines, const std::string& source, const MarkerReadOptions& options,
                        MarkerReadReport* report) {
    std::string_view line;
    bool any = false;
    while (lines.next(line)) {
        if (!isBlank(line)) {
            any = true;
            break;
        }
    }
    if (!any) throw CsvError(source + ": no header row (the file is empty)");
    const std::size_t headerLine = lines.number();
    // The header rules of every CSV stream (ctr/csv.h): names trimmed, none empty, none twice.
    const std::vector<std::string> header = parseCsvHeader(line, source, headerLine);
    std::size_t col[5];
    plainColumns(header, source, headerLine, col);
    std::vector<std::string> names;
    return parsePlainRows(lines, header, col, names, source, options, report);
}

}  // namespace

MarkerSeries parseMarkerCsv(const std::string& text, const std::string& source,
                            const MarkerReadOptions& options, MarkerReadReport* report) {
    TextLines lines(text);
    return parsePlain(lines, source, options, report);
}

MarkerSeries readMarkerCsv(const std::string& path, const MarkerReadOptions& options,
                           MarkerReadReport* report) {
    FileLines lines(path);
    return parsePlain(lines, path, options, report);
}

bool markerNameCell(std::string_view name, double& value) noexcept {
    value = kNaN;
    return !name.empty() && std::none_of(name.begin(), name.end(), [](char c) {
        const auto u = static_cast<unsigned char>(c);
        return c == ',' || c == '"' || u < 0x20 || u == 0x7f;
    });
}

MarkerSeries parseMarkerCsvRows(std::string_view text, const std::vector<std::string>& header,
                                std::vector<std::string>& names, const std::string& source,
                                std::size_t firstLine, const MarkerReadOptions& options,
                                MarkerReadReport* report) {
    std::size_t col[5];
    plainColumns(header, source, firstLine > 1 ? firstLine - 1 : 1, col);
    TextLines lines(text);
    lines.startAt(firstLine);
    return parsePlainRows(lines, header, col, names, source, options, report);
}

namespace {

void appendNumber(std::string& out, double value) {
    char buffer[32];
    const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
    out.append(buffer, result.ptr);
}

}  // namespace

void appendMarkerCsvRow(std::string& out, double t, std::string_view name, const Vec3& p) {
    appendNumber(out, t);
    out += ',';
    out += name;
    if (p.allFinite()) {
        for (int a = 0; a < 3; ++a) {
            out += ',';
            appendNumber(out, p[a]);
        }
    } else {
        out += ",,,";
    }
    out += '\n';
}

void writeMarkerCsv(std::ostream& out, const MarkerSeries& series) {
    const std::size_t n = series.names.size();
    std::unordered_set<std::string_view> seen;
    for (std::size_t k = 0; k < n; ++k) {
        const std::string& name = series.names[k];
        const bool bad = name.empty() || trim(name).size() != name.size() ||
                         std::any_of(name.begin(), name.end(), [](char c) {
                             const auto u = static_cast<unsigned char>(c);
                             return c == ',' || c == '"' || u < 0x20 || u == 0x7f;
                         });
        if (bad)
            throw std::invalid_argument("marker " + std::to_string(k + 1) + ": name " +
                                        quoteExcerpt(name) +
                                        " cannot be written (empty, a comma, a quote, a control "
                                        "byte or surrounding spaces)");
        if (!seen.insert(name).second)
            throw std::invalid_argument("two markers named " + quoteExcerpt(name));
    }
    if (series.p.size() != series.t.size() * n)
        throw std::invalid_argument("marker series: " + std::to_string(series.p.size()) +
                                    " positions for " + std::to_string(series.t.size()) +
                                    " frames of " + std::to_string(n) + " markers");
    for (std::size_t f = 0; f < series.t.size(); ++f) {
        if (!std::isfinite(series.t[f]) || (f > 0 && !(series.t[f] > series.t[f - 1])))
            throw std::invalid_argument("marker series: frame " + std::to_string(f) +
                                        ": time not finite or not increasing");
    }
    std::string text = "t,marker,x,y,z\n";
    for (std::size_t f = 0; f < series.t.size(); ++f) {
        for (std::size_t k = 0; k < n; ++k) appendMarkerCsvRow(text, series.t[f], series.names[k], series.p[f * n + k]);
        if (text.size() > (1u << 16)) {
            out.write(text.data(), static_cast<std::streamsize>(text.size()));
            text.clear();
        }
    }
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
}

void writeMarkerCsvFile(const std::string& path, const MarkerSeries& series) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(path + ": cannot open for writing");
    writeMarkerCsv(out, series);
    out.flush();
    if (!out) throw std::runtime_error(path + ": write failed");
}

}  // namespace ctr
