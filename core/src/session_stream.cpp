#include "ctr/session_stream.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <system_error>

#include "ctr/status.h"
#include "ctr/text.h"

namespace ctr::session {

namespace {

constexpr std::size_t kWriteBufferBytes = 256 * 1024;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const char* const kIndexFixed[] = {"first_row", "offset", "end", "first_line", "rows", "t0", "t1"};
constexpr std::size_t kIndexFixedCount = 7;

std::string errnoText(int error) { return std::generic_category().message(error); }

bool statusCell(std::string_view word, double& value) noexcept {
    EstimateStatus s{};
    if (!parseStatusWord(word, s)) return false;
    value = static_cast<double>(static_cast<int>(s));
    return true;
}

/// Appends a real in its shortest round-trip form (nothing for NaN or infinity).
void appendReal(std::string& out, double v) {
    if (!std::isfinite(v)) return;
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    out.append(buf, static_cast<std::size_t>(r.ptr - buf));
}

void appendInteger(std::string& out, double v) {
    if (!std::isfinite(v)) return;
    char buf[24];
    const auto r = std::to_chars(buf, buf + sizeof buf, static_cast<long long>(v));
    out.append(buf, static_cast<std::size_t>(r.ptr - buf));
}

void appendCell(std::string& out, ColumnKind kind, double v) {
    switch (kind) {
    case ColumnKind::Real: appendReal(out, v); break;
    case ColumnKind::Integer: appendInteger(out, v); break;
    case ColumnKind::Status: {
        if (!std::isfinite(v) || v < 0 || v >= kEstimateStatusCount) return;
        out += statusWord(static_cast<EstimateStatus>(static_cast<int>(v)));
        break;
    }
    }
}

std::vector<std::string> indexHeader(const std::vector<std::string>& header) {
    std::vector<std::string> h(kIndexFixed, kIndexFixed + kIndexFixedCount);
    for (const std::string& c : header) {
        h.push_back("min_" + c);
        h.push_back("max_" + c);
    }
    return h;
}

std::string joinLine(const std::vector<std::string>& names) {
    std::string line;
    for (std::size_t i = 0; i < names.size(); ++i) {
        if (i) line += ',';
        line += names[i];
    }
    line += '\n';
    return line;
}

void appendIndexRow(std::string& out, const IndexBlock& b, const double* minmax,
                    std::size_t columns) {
    appendInteger(out, static_cast<double>(b.firstRow));
    out += ',';
    appendInteger(out, static_cast<double>(b.offset));
    out += ',';
    appendInteger(out, static_cast<double>(b.end));
    out += ',';
    appendInteger(out, static_cast<double>(b.firstLine));
    out += ',';
    appendInteger(out, b.rows);
    out += ',';
    appendReal(out, b.t0);
    out += ',';
    appendReal(out, b.t1);
    for (std::size_t c = 0; c < 2 * columns; ++c) {
        out += ',';
        appendReal(out, minmax[c]);
    }
    out += '\n';
}

int openNew(const std::string& path) {
    return ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
}

}  // namespace

std::vector<ColumnKind> columnKinds(const std::vector<std::string>& header) {
    std::vector<ColumnKind> kinds;
    kinds.reserve(header.size());
    for (const std::string& c : header) {
        if (c == "status")
            kinds.push_back(ColumnKind::Status);
        else if (c == "seq" || c == "flags" || c == "source")
            kinds.push_back(ColumnKind::Integer);
        else
            kinds.push_back(ColumnKind::Real);
    }
    return kinds;
}

// ---- StreamWriter ---------------------------------------------------------------------------

StreamWriter::StreamWriter(std::string path, std::vector<std::string> header, bool indexed)
    : m_path(std::move(path)), m_header(std::move(header)), m_kinds(columnKinds(m_header)) {
    if (m_header.empty() || m_header.front() != "t")
        throw SessionError(m_path + ": a stream's first column must be t");
    m_fd = openNew(m_path);
    if (m_fd < 0) throw SessionError(m_path + ": cannot create: " + errnoText(errno));
    const std::string line = joinLine(m_header);
    if (!writeAll(m_fd, line, m_path)) {
        ::close(m_fd);
        m_fd = -1;
        throw SessionError(m_error);
    }
    m_blockOffset = m_written;
    if (indexed) {
        m_indexPath = m_path + ".index";
        m_indexFd = openNew(m_indexPath);
        if (m_indexFd < 0) {
            const int e = errno;
            ::close(m_fd);
            m_fd = -1;
            throw SessionError(m_indexPath + ": cannot create: " + errnoText(e));
        }
        const std::string ih = joinLine(indexHeader(m_header));
        if (!writeAll(m_indexFd, ih, m_indexPath)) throw SessionError(m_error);
    }
    m_min.assign(m_header.size(), kNaN);
    m_max.assign(m_header.size(), kNaN);
    m_maxRowBytes = 32 * m_header.size() + 2;
    m_buffer.reserve(kWriteBufferBytes + m_maxRowBytes);
    m_indexBuffer.reserve(64 * 1024);
}

StreamWriter::StreamWriter(std::string path, std::vector<std::string> header, FramesTag)
    : StreamWriter(std::move(path), std::move(header), true) {
    m_frames = true;
}

StreamWriter::~StreamWriter() {
    close();
    if (m_fd >= 0) ::close(m_fd);
    if (m_indexFd >= 0) ::close(m_indexFd);
}

bool StreamWriter::fail(const std::string& file, const char* what, int error) noexcept {
    if (m_error.empty()) {
        m_error = file + ": " + what;
        if (error) m_error += ": " + errnoText(error);
    }
    return false;
}

bool StreamWriter::writeAll(int fd, const std::string& data, const std::string& file) noexcept {
    const char* p = data.data();
    std::size_t left = data.size();
    while (left > 0) {
        const ssize_t n = ::write(fd, p, left);
        if (n < 0) {
            if (errno == EINTR) continue;
            return fail(file, "cannot write", errno);
        }
        p += n;
        left -= static_cast<std::size_t>(n);
        if (fd == m_fd) m_written += static_cast<std::uint64_t>(n);
    }
    return true;
}

void formatRow(std::string& out, const std::vector<ColumnKind>& kinds, const double* cells) {
    for (std::size_t c = 0; c < kinds.size(); ++c) {
        if (c) out += ',';
        appendCell(out, kinds[c], cells[c]);
    }
    out += '\n';
}

bool StreamWriter::append(const double* cells) noexcept {
    if (failed() || m_closed) return false;
    if (m_buffer.size() + m_maxRowBytes > kWriteBufferBytes && !flush()) return false;
    formatRow(m_buffer, m_kinds, cells);  // the buffer is reserved: no allocation
    account(cells);
    return true;
}

bool StreamWriter::appendFormatted(std::string_view line, const double* cells) noexcept {
    if (failed() || m_closed) return false;
    // Frames: a block ends before a new frame's first row, never inside a frame.
    if (m_frames && m_blockRows >= kIndexBlockRows && cells[0] != m_blockT1) closeBlock();
    if (m_buffer.size() + line.size() > kWriteBufferBytes && !flush()) return false;
    m_buffer.append(line);
    account(cells);
    return true;
}

/// The index's bookkeeping of one appended row.
void StreamWriter::account(const double* cells) noexcept {
    for (std::size_t c = 0; c < m_header.size(); ++c) {
        const double v = cells[c];
        if (std::isfinite(v)) {
            if (!(m_min[c] <= v)) m_min[c] = v;
            if (!(m_max[c] >= v)) m_max[c] = v;
        }
    }
    if (m_blockRows == 0) m_blockT0 = cells[0];
    m_blockT1 = cells[0];
    ++m_blockRows;
    ++m_rows;
    if (m_indexFd >= 0 && !m_frames && m_blockRows == kIndexBlockRows) closeBlock();
}

bool StreamWriter::appendRaw(const std::string& line) noexcept {
    if (failed() || m_closed || m_indexFd >= 0) return false;
    if (m_buffer.size() + line.size() > kWriteBufferBytes && !flush()) return false;
    if (line.size() > kWriteBufferBytes) {
        if (!writeAll(m_fd, line, m_path)) return false;
    } else {
        m_buffer += line;
    }
    ++m_rows;
    return true;
}

void StreamWriter::closeBlock() noexcept {
    if (m_blockRows == 0) return;
    IndexBlock b;
    b.firstRow = m_blockFirstRow;
    b.offset = m_blockOffset;
    b.end = m_written + m_buffer.size();
    b.firstLine = m_blockFirstLine;
    b.rows = static_cast<std::uint32_t>(m_blockRows);
    b.t0 = m_blockT0;
    b.t1 = m_blockT1;
    double mm[2 * 64];
    std::vector<double> big;
    double* minmax = mm;
    if (m_header.size() > 64) {
        big.resize(2 * m_header.size());
        minmax = big.data();
    }
    for (std::size_t c = 0; c < m_header.size(); ++c) {
        minmax[2 * c] = m_min[c];
        minmax[2 * c + 1] = m_max[c];
    }
    appendIndexRow(m_indexBuffer, b, minmax, m_header.size());
    m_blockFirstRow += m_blockRows;
    m_blockFirstLine += m_blockRows;
    m_blockOffset = b.end;
    m_blockRows = 0;
    std::fill(m_min.begin(), m_min.end(), kNaN);
    std::fill(m_max.begin(), m_max.end(), kNaN);
}

bool StreamWriter::flush() noexcept {
    if (failed()) return false;
    if (m_fd < 0) return !m_closed ? false : true;
    if (!m_buffer.empty()) {
        if (!writeAll(m_fd, m_buffer, m_path)) return false;
        m_buffer.clear();
    }
    // Index rows only after the bytes they point at: the index never runs ahead of the data.
    if (m_indexFd >= 0 && !m_indexBuffer.empty()) {
        if (!writeAll(m_indexFd, m_indexBuffer, m_indexPath)) return false;
        m_indexBuffer.clear();
    }
    return true;
}

bool StreamWriter::sync() noexcept {
    if (!flush()) return false;
    if (m_fd < 0) return true;
    if (::fsync(m_fd) != 0) return fail(m_path, "cannot sync to disk", errno);
    if (m_indexFd >= 0 && ::fsync(m_indexFd) != 0) return fail(m_indexPath, "cannot sync to disk", errno);
    struct stat st {};
    if (::fstat(m_fd, &st) == 0 && st.st_nlink == 0)
        return fail(m_path, "was removed while recording (its folder deleted?)", 0);
    return true;
}

bool StreamWriter::close() noexcept {
    if (m_closed) return !failed();
    bool ok = true;
    if (!failed()) {
        if (m_indexFd >= 0) closeBlock();
        ok = sync();
    }
    m_closed = true;
    if (m_fd >= 0 && ::close(m_fd) != 0 && ok) ok = fail(m_path, "cannot close", errno);
    if (m_indexFd >= 0 && ::close(m_indexFd) != 0 && ok) ok = fail(m_indexPath, "cannot close", errno);
    m_fd = m_indexFd = -1;
    return ok && !failed();
}

// ---- StreamReader ---------------------------------------------------------------------------

struct StreamReader::Impl {
    std::string path, indexPath, note;
    int fd = -1;
    std::vector<std::string> header;
    StreamLayout layout;
    int wordColumn = -1;  // its cells go through `word`
    CsvWordCell word = nullptr;
    std::uint64_t headerEnd = 0;  // byte offset just past the header line
    std::uint64_t fileSize = 0;
    std::vector<IndexBlock> blocks;
    std::vector<double> minmax;  // 2 * columns per block
    std::vector<std::string> warnings;
    std::uint64_t badRows = 0;
    bool sidecarStale = false;  // rewrite it whole on the next extendIndex

    ~Impl() {
        if (fd >= 0) ::close(fd);
    }

    std::size_t cols() const { return header.size(); }

    void warn(std::string message) {
        if (warnings.size() < kMaxWarnings) warnings.push_back(std::move(message));
    }

    /// Reads [offset, offset + size) with pread; throws for a read error. Short at the end.
    std::string readRange(std::uint64_t offset, std::uint64_t size) const {
        std::string buf(size, '\0');
        std::size_t got = 0;
        while (got < size) {
            const ssize_t n = ::pread(fd, buf.data() + got, size - got,
                                      static_cast<off_t>(offset + got));
            if (n < 0) {
                if (errno == EINTR) continue;
                throw SessionError(path + ": cannot read: " + errnoText(errno));
            }
            if (n == 0) break;
            got += static_cast<std::size_t>(n);
        }
        buf.resize(got);
        return buf;
    }

    /// Parses one line's content (no LF) by the tolerant rules. True if usable; else `why`.
    bool parse(std::string_view line, std::uint64_t lineNumber, double prevT, double* out,
               std::string* why) const {
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        try {
            parseCsvRow(line, header, path, lineNumber, out, wordColumn, word);
        } catch (const CsvError& e) {
            if (why) *why = e.what();
            return false;
        }
        const double t = out[0];
        if (!std::isfinite(t)) {
            if (why) *why = path + ":" + std::to_string(lineNumber) + ": t is empty";
            return false;
        }
        if (layout.frames ? !(t >= prevT) : !(t > prevT)) {
            if (why) {
                char buf[64];
                auto r = std::to_chars(buf, buf + sizeof buf, t);
                std::string tt(buf, r.ptr);
                r = std::to_chars(buf, buf + sizeof buf, prevT);
                *why = path + ":" + std::to_string(lineNumber) + ": t " + tt +
                       (t == prevT ? " repeats the previous row's t" : " is before the previous row's t ") +
                       (t == prevT ? std::string() : std::string(buf, r.ptr)) + ": row skipped";
            }
            return false;
        }
        return true;
    }

    static bool blank(std::string_view line) {
        for (char c : line)
            if (c != ' ' && c != '\t' && c != '\r') return false;
        return true;
    }

    void loadIndex();
    bool checkIndex(std::string& why);
};

StreamReader::StreamReader(std::string path, StreamLayout layout) : m_impl(std::make_unique<Impl>()) {
    Impl& d = *m_impl;
    d.path = std::move(path);
    d.layout = std::move(layout);
    d.indexPath = d.path + ".index";
    d.fd = ::open(d.path.c_str(), O_RDONLY | O_CLOEXEC);
    if (d.fd < 0) throw SessionError(d.path + ": cannot open: " + errnoText(errno));
    struct stat st {};
    if (::fstat(d.fd, &st) != 0) throw SessionError(d.path + ": cannot open: " + errnoText(errno));
    if (!S_ISREG(st.st_mode)) throw SessionError(d.path + ": not a regular file");
    d.fileSize = static_cast<std::uint64_t>(st.st_size);
    // The header: the first line (at most kMaxCsvLineBytes).
    const std::string head = d.readRange(0, std::min<std::uint64_t>(d.fileSize, kMaxCsvLineBytes + 2));
    const std::size_t nl = head.find('\n');
    if (head.empty()) throw SessionError(d.path + ": no header row (the file is empty)");
    if (nl == std::string::npos)
        throw SessionError(d.path + ":1: the header has no line end (a recording cut short?)");
    std::string_view line(head.data(), nl);
    if (line.substr(0, 3) == "\xEF\xBB\xBF") line.remove_prefix(3);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    try {
        d.header = parseCsvHeader(line, d.path, 1);
    } catch (const CsvError& e) {
        throw SessionError(e.what());
    }
    if (d.header.front() != "t") throw SessionError(d.path + ":1: the first column must be t");
    for (std::size_t c = 0; c < d.header.size(); ++c) {
        if (!d.layout.wordColumn.empty() ? d.header[c] == d.layout.wordColumn : d.header[c] == "status") {
            d.wordColumn = static_cast<int>(c);
            d.word = d.layout.wordColumn.empty() ? &statusCell : d.layout.word;
        }
    }
    if (!d.layout.wordColumn.empty() && d.wordColumn < 0)
        throw SessionError(d.path + ":1: no column '" + d.layout.wordColumn + "'");
    d.headerEnd = nl + 1;
    d.loadIndex();
}

StreamReader::~StreamReader() = default;
StreamReader::StreamReader(StreamReader&&) noexcept = default;
StreamReader& StreamReader::operator=(StreamReader&&) noexcept = default;

void StreamReader::Impl::loadIndex() {
    struct stat st {};
    if (::stat(indexPath.c_str(), &st) != 0) {
        note = "no index";
        sidecarStale = true;
        return;
    }
    std::string why;
    if (!checkIndex(why)) {
        note = "stale index (" + why + "): rebuilt";
        blocks.clear();
        minmax.clear();
        sidecarStale = true;
    }
}

bool StreamReader::Impl::checkIndex(std::string& why) {
    CsvTable table;
    try {
        table = readCsvFile(indexPath);
    } catch (const std::exception& e) {
        why = e.what();
        return false;
    }
    if (table.header != indexHeader(header)) {
        why = "its columns are not the stream's";
        return false;
    }
    const std::size_t n = cols();
    std::uint64_t expectOffset = headerEnd, expectRow = 0;
    blocks.reserve(table.rows.size());
    minmax.reserve(table.rows.size() * 2 * n);
    for (const std::vector<double>& r : table.rows) {
        IndexBlock b;
        for (std::size_t k = 0; k < kIndexFixedCount; ++k) {
            if (!std::isfinite(r[k]) || (k < 5 && r[k] < 0)) {
                why = "a block without its " + std::string(kIndexFixed[k]);
                return false;
            }
        }
        b.firstRow = static_cast<std::uint64_t>(r[0]);
        b.offset = static_cast<std::uint64_t>(r[1]);
        b.end = static_cast<std::uint64_t>(r[2]);
        b.firstLine = static_cast<std::uint64_t>(r[3]);
        b.rows = static_cast<std::uint32_t>(r[4]);
        b.t0 = r[5];
        b.t1 = r[6];
        if (b.offset != expectOffset || b.firstRow != expectRow || b.end <= b.offset ||
            b.rows == 0 || !(b.t1 >= b.t0) || (!blocks.empty() && !(b.t0 > blocks.back().t1))) {
            why = "block " + std::to_string(blocks.size()) + " does not follow the one before";
            return false;
        }
        expectOffset = b.end;
        expectRow += b.rows;
        blocks.push_back(b);
        minmax.insert(minmax.end(), r.begin() + kIndexFixedCount, r.end());
    }
    if (blocks.empty()) return true;
    const IndexBlock& last = blocks.back();
    if (last.end > fileSize) {
        why = "it covers " + std::to_string(last.end) + " bytes, the file has " +
              std::to_string(fileSize);
        return false;
    }
    // The last block must still be what was indexed: it ends at a line end and its first row
    // has the indexed t.
    const std::string tail = readRange(last.end - 1, 1);
    if (tail != "\n") {
        why = "its last block does not end at a line end";
        return false;
    }
    const std::string bytes = readRange(last.offset, last.end - last.offset);
    std::vector<double> row(n);
    const double prevT = blocks.size() > 1 ? blocks[blocks.size() - 2].t1
                                           : -std::numeric_limits<double>::infinity();
    std::size_t start = 0;
    std::uint64_t lineNumber = last.firstLine;
    while (start < bytes.size()) {
        const std::size_t nl = bytes.find('\n', start);
        const std::string_view line(bytes.data() + start, nl - start);
        start = nl + 1;
        if (!blank(line) && parse(line, lineNumber, prevT, row.data(), nullptr)) {
            if (row[0] == last.t0) return true;
            break;
        }
        ++lineNumber;
    }
    why = "its last block's first row is not the indexed one";
    return false;
}

const std::string& StreamReader::path() const { return m_impl->path; }
const std::vector<std::string>& StreamReader::header() const { return m_impl->header; }
int StreamReader::column(std::string_view name) const {
    const auto& h = m_impl->header;
    for (std::size_t i = 0; i < h.size(); ++i)
        if (h[i] == name) return static_cast<int>(i);
    return -1;
}
std::uint64_t StreamReader::indexedBytes() const {
    return m_impl->blocks.empty() ? m_impl->headerEnd : m_impl->blocks.back().end;
}
std::uint64_t StreamReader::fileBytes() const { return m_impl->fileSize; }
bool StreamReader::indexComplete() const { return indexedBytes() >= m_impl->fileSize; }
const std::string& StreamReader::indexNote() const { return m_impl->note; }
std::size_t StreamReader::blockCount() const { return m_impl->blocks.size(); }
const IndexBlock& StreamReader::block(std::size_t i) const { return m_impl->blocks[i]; }
double StreamReader::blockMin(std::size_t i, std::size_t c) const {
    return m_impl->minmax[(i * m_impl->cols() + c) * 2];
}
double StreamReader::blockMax(std::size_t i, std::size_t c) const {
    return m_impl->minmax[(i * m_impl->cols() + c) * 2 + 1];
}
std::uint64_t StreamReader::rowCount() const {
    const auto& b = m_impl->blocks;
    return b.empty() ? 0 : b.back().firstRow + b.back().rows;
}
double StreamReader::firstT() const { return m_impl->blocks.empty() ? kNaN : m_impl->blocks.front().t0; }
double StreamReader::lastT() const { return m_impl->blocks.empty() ? kNaN : m_impl->blocks.back().t1; }
const std::vector<std::string>& StreamReader::warnings() const { return m_impl->warnings; }
std::uint64_t StreamReader::badRows() const { return m_impl->badRows; }

std::size_t StreamReader::blockAt(double t) const {
    const auto& b = m_impl->blocks;
    const auto it = std::upper_bound(b.begin(), b.end(), t,
                                     [](double v, const IndexBlock& x) { return v < x.t0; });
    return it == b.begin() ? 0 : static_cast<std::size_t>(it - b.begin() - 1);
}

bool StreamReader::extendIndex(const std::function<bool(double)>& progress, bool writeSidecar) {
    Impl& d = *m_impl;
    struct stat st {};
    if (::fstat(d.fd, &st) == 0) d.fileSize = static_cast<std::uint64_t>(st.st_size);
    const std::size_t n = d.cols();
    std::uint64_t pos = indexedBytes();
    // The line number at pos: the last block's first line plus its lines.
    std::uint64_t lineNumber = 1;
    double prevT = -std::numeric_limits<double>::infinity();
    if (!d.blocks.empty()) {
        const IndexBlock& last = d.blocks.back();
        const std::string bytes = d.readRange(last.offset, last.end - last.offset);
        lineNumber = last.firstLine - 1 +
                     static_cast<std::uint64_t>(std::count(bytes.begin(), bytes.end(), '\n'));
        prevT = last.t1;
    }
    std::string sidecar;
    if (writeSidecar && d.sidecarStale) sidecar = joinLine(indexHeader(d.header));

    IndexBlock cur;
    std::vector<double> mm(2 * n, kNaN), row(n);
    auto startBlock = [&](std::uint64_t offset) {
        cur = IndexBlock{};
        cur.firstRow = rowCount();
        cur.offset = offset;
        cur.firstLine = lineNumber + 1;  // bad lines before its first row belong to it
        std::fill(mm.begin(), mm.end(), kNaN);
    };
    auto finishBlock = [&](std::uint64_t end) {
        cur.end = end;
        d.blocks.push_back(cur);
        d.minmax.insert(d.minmax.end(), mm.begin(), mm.end());
        if (writeSidecar) appendIndexRow(sidecar, cur, mm.data(), n);
        startBlock(end);
    };
    startBlock(pos);

    constexpr std::uint64_t kChunk = 4u << 20;
    std::string carry;
    bool cancelled = false;
    std::uint64_t lineStart = pos;  // file offset of the first byte of `carry`
    while (pos < d.fileSize && !cancelled) {
        std::string chunk = d.readRange(pos, std::min(kChunk, d.fileSize - pos));
        if (chunk.empty()) break;
        pos += chunk.size();
        carry += chunk;
        std::size_t start = 0;
        while (true) {
            const std::size_t nl = carry.find('\n', start);
            if (nl == std::string::npos) break;
            const std::string_view line(carry.data() + start, nl - start);
            const std::uint64_t lineBegin = lineStart + start, lineEnd = lineStart + nl + 1;
            ++lineNumber;
            start = nl + 1;
            if (Impl::blank(line)) continue;
            std::string why;
            if (!d.parse(line, lineNumber, prevT, row.data(), &why)) {
                ++d.badRows;
                d.warn(why);
                continue;
            }
            if (d.layout.frames && cur.rows >= kIndexBlockRows && row[0] != cur.t1) {
                // A new frame after a full block: the block ends at this row's line.
                finishBlock(lineBegin);
                cur.firstLine = lineNumber;
            }
            if (cur.rows == 0) cur.t0 = row[0];
            cur.t1 = row[0];
            prevT = row[0];
            ++cur.rows;
            for (std::size_t c = 0; c < n; ++c) {
                const double v = row[c];
                if (!std::isfinite(v)) continue;
                if (!(mm[2 * c] <= v)) mm[2 * c] = v;
                if (!(mm[2 * c + 1] >= v)) mm[2 * c + 1] = v;
            }
            if (!d.layout.frames && cur.rows == kIndexBlockRows) finishBlock(lineEnd);
        }
        carry.erase(0, start);
        lineStart += start;
        if (carry.size() > kMaxCsvLineBytes) {
            throw SessionError(d.path + ":" + std::to_string(lineNumber + 1) + ": line longer than " +
                               std::to_string(kMaxCsvLineBytes) + " bytes");
        }
        if (progress && !progress(static_cast<double>(pos) / static_cast<double>(d.fileSize)))
            cancelled = true;
    }
    if (!cancelled) {
        if (cur.rows > 0) finishBlock(lineStart);
        if (!carry.empty() && !Impl::blank(carry)) {
            d.warn(d.path + ":" + std::to_string(lineNumber + 1) +
                   ": the last line has no line end (a recording cut short): dropped");
            ++d.badRows;
        }
    }
    // Lines after the last block that hold no usable row stay outside the index; the next
    // extension reads them again (cheap: they are few).
    if (writeSidecar && !sidecar.empty()) {
        const int flags = O_WRONLY | O_CREAT | O_CLOEXEC | (d.sidecarStale ? O_TRUNC : O_APPEND);
        const int fd = ::open(d.indexPath.c_str(), flags, 0644);
        bool ok = fd >= 0;
        if (ok) {
            const char* p = sidecar.data();
            std::size_t left = sidecar.size();
            while (left > 0) {
                const ssize_t w = ::write(fd, p, left);
                if (w < 0 && errno == EINTR) continue;
                if (w <= 0) {
                    ok = false;
                    break;
                }
                p += w;
                left -= static_cast<std::size_t>(w);
            }
            ok = (::close(fd) == 0) && ok;
        }
        if (!ok) d.warn(d.indexPath + ": cannot write the index (" + errnoText(errno) + "); it is kept in memory");
        else d.sidecarStale = false;
    }
    return !cancelled;
}

std::size_t StreamReader::readBlock(std::size_t i, std::vector<double>& out) const {
    const Impl& d = *m_impl;
    const IndexBlock& b = d.blocks.at(i);
    const std::string bytes = d.readRange(b.offset, b.end - b.offset);
    if (bytes.size() != b.end - b.offset)
        throw SessionError(d.path + ": the file is shorter than its index (changed while open?)");
    const std::size_t n = d.cols();
    double prevT = i > 0 ? d.blocks[i - 1].t1 : -std::numeric_limits<double>::infinity();
    std::uint64_t lineNumber = b.firstLine - 1;
    std::size_t rows = 0, start = 0;
    const std::size_t base = out.size();
    std::vector<double> row(n);
    // Lines before the block's first row (bad ones) are counted from the block's first line
    // backwards only approximately; messages are not given here (extendIndex gave them).
    while (start < bytes.size()) {
        std::size_t nl = bytes.find('\n', start);
        if (nl == std::string::npos) nl = bytes.size();
        const std::string_view line(bytes.data() + start, nl - start);
        start = nl + 1;
        ++lineNumber;
        if (Impl::blank(line)) continue;
        if (!d.parse(line, lineNumber, prevT, row.data(), nullptr)) continue;
        prevT = row[0];
        out.insert(out.end(), row.begin(), row.end());
        ++rows;
    }
    // The rows must be the indexed ones: the count, and the first and last t (a sidecar that
    // passed the structural checks but does not describe this file is an error, never rows
    // under the wrong time).
    if (rows != b.rows || out[base] != b.t0 || out[out.size() - n] != b.t1) {
        out.resize(base);
        throw SessionError(d.path + ": block " + std::to_string(i) + " is not what its index says (" +
                           std::to_string(rows) + " rows, the index " + std::to_string(b.rows) +
                           "; the file or its index changed?)");
    }
    return rows;
}

std::string StreamReader::readBlockBytes(std::size_t i) const {
    const Impl& d = *m_impl;
    const IndexBlock& b = d.blocks.at(i);
    std::string bytes = d.readRange(b.offset, b.end - b.offset);
    if (bytes.size() != b.end - b.offset)
        throw SessionError(d.path + ": the file is shorter than its index (changed while open?)");
    return bytes;
}

std::vector<OverviewBin> overview(const StreamReader& stream, std::size_t c, std::size_t bins) {
    std::vector<OverviewBin> out(bins, OverviewBin{kNaN, kNaN});
    if (bins == 0 || stream.blockCount() == 0 || c >= stream.columns()) return out;
    const double t0 = stream.firstT(), span = stream.lastT() - t0;
    for (std::size_t b = 0; b < stream.blockCount(); ++b) {
        const double f = span > 0 ? (stream.block(b).t0 - t0) / span : 0.0;
        const auto i = std::min(bins - 1, static_cast<std::size_t>(std::max(0.0, f) * static_cast<double>(bins)));
        const double lo = stream.blockMin(b, c), hi = stream.blockMax(b, c);
        if (std::isnan(lo)) continue;
        OverviewBin& o = out[i];
        if (!(o.min <= lo)) o.min = lo;
        if (!(o.max >= hi)) o.max = hi;
    }
    return out;
}

}  // namespace ctr::session
