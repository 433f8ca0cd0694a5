#pragma once
/// One CSV stream of a session (docs/session-format.md): written append-only while recording,
/// read back block by block through a sidecar index, so that an hour at 8 kHz (28.8 M rows,
/// about 2 GB) opens in bounded memory and a seek costs one block read.
///
/// The index (`<stream>.index`, beside the stream) is itself an append-only CSV:
///   first_row,offset,end,first_line,rows,t0,t1,min_<column>,max_<column>,...
/// one row per block of kIndexBlockRows data rows (a block at the end of a recording or of a
/// rebuild may hold fewer): `offset`..`end` the block's bytes in the stream file (end just past
/// its last line end), `first_line` the file line of its first row (as an editor counts),
/// `rows` its usable rows, t0/t1 the first and last row's t, then the minimum and maximum of
/// each column of the stream over the block (NaN cells ignored; both empty if the column has no
/// finite value in the block): the whole-session overview is drawn from these alone.
///
/// The index always covers a prefix of the stream: the writer appends an index row only after
/// the block's bytes are written, so a killed recording leaves an index that is valid as far as
/// it goes. A reader trusts it after checking it against the file (the columns match the
/// stream's header, the blocks are contiguous, the last block lies inside the file and ends at
/// a line end, and its first line's t is the indexed t0) and scans only what follows
/// (extendIndex), appending what it finds to the sidecar: it extends what is valid rather than
/// starting over. A stale index (a file rewritten or cut) is dropped whole and rebuilt.
///
/// Tolerant reading (a recorded session, never the CLI's plain `estimate` streams, which stay
/// strict): a bad row (wrong cell count, a cell that is not a number, a t that is not finite,
/// or not after the previous row's t) is reported as "<file>:<line>: <reason>" and skipped; the
/// rest loads. A last line without its line end is a line torn by a killed recording: dropped
/// with a warning.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "ctr/csv.h"

namespace ctr::session {

/// A session file that cannot be written or read. what() names the file and the reason.
class SessionError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

inline constexpr std::size_t kIndexBlockRows = 1000;

/// How a stream's rows are read and indexed. The default: numeric cells (a `status` column as
/// its words), one row per sample, t strictly increasing, a block every kIndexBlockRows rows.
/// The frames layout (markers.csv, one row per marker per frame): rows of equal t are one
/// frame, t may repeat but never goes back, and a block ends only between frames, at the first
/// frame end at or after kIndexBlockRows rows (a seek lands on a frame's first row). The same
/// index format: a text column's min and max are empty.
struct StreamLayout {
    bool frames = false;
    /// A text column (markers.csv's `marker`): its cells must pass `word` and read as NaN.
    std::string wordColumn;
    CsvWordCell word = nullptr;
};

/// How a column's cells are written: a real (shortest text that reads back to the same double;
/// NaN as an empty cell), an integer (seq, flags) or a status word (ctr/status.h: "ok", ...).
enum class ColumnKind : std::uint8_t { Real, Integer, Status };

/// The column kinds a stream's header implies: `status` is a word column, `seq`, `flags` and
/// `source` integers, everything else real.
std::vector<ColumnKind> columnKinds(const std::vector<std::string>& header);

/// Appends one row's text as StreamWriter::append writes it (cells[0 .. kinds.size()), the
/// line end included) to `out`: for formatting on other threads (StreamWriter::appendFormatted).
void formatRow(std::string& out, const std::vector<ColumnKind>& kinds, const double* cells);

/// Appends rows to a new stream file and its index (if indexed). Built and used on one thread
/// (the recorder's). append() formats into a buffer reserved at construction and never
/// allocates; flush() writes the buffered rows (complete lines only) and then the index rows of
/// the blocks they completed; sync() also fsyncs both files. After the first failure (a full
/// disk, a read-only or removed folder) every call returns false and error() names the file and
/// the reason; what was written before stays.
class StreamWriter {
public:
    /// Creates `path` (it must not exist) and writes the header line (flushed at once).
    /// Throws SessionError "<path>: <reason>".
    StreamWriter(std::string path, std::vector<std::string> header, bool indexed);
    /// An indexed writer of the frames layout (StreamLayout::frames): rows are appended with
    /// appendFormatted, a frame's rows one after the other; a block ends before the first row
    /// of a new t once kIndexBlockRows rows are in it.
    struct FramesTag {};
    StreamWriter(std::string path, std::vector<std::string> header, FramesTag);
    ~StreamWriter();
    StreamWriter(const StreamWriter&) = delete;
    StreamWriter& operator=(const StreamWriter&) = delete;

    const std::string& path() const { return m_path; }
    const std::vector<std::string>& header() const { return m_header; }
    /// Appends one row: cells[0 .. header().size()). Real cells that are not finite are
    /// written empty. False once the writer has failed. Flushes by itself when the buffer is
    /// full (256 KiB).
    bool append(const double* cells) noexcept;
    /// append() of a row whose text formatRow(kinds(), cells) made (on any thread): `line` is
    /// that text, `cells` the row (for the index's t and min/max). The same bytes as append().
    bool appendFormatted(std::string_view line, const double* cells) noexcept;
    const std::vector<ColumnKind>& kinds() const { return m_kinds; }
    /// Appends one complete line (ending in '\n') formatted by the caller, for the unindexed
    /// streams with text cells (markers, events). Only for a writer made without an index.
    bool appendRaw(const std::string& line) noexcept;
    /// Writes the buffered rows and the index rows of the blocks they completed.
    bool flush() noexcept;
    /// flush(), then fsync of the stream and the index; also notices a stream file that was
    /// removed (its folder deleted) while being written.
    bool sync() noexcept;
    /// flush(), the last (partial) block's index row, sync() and close. Idempotent.
    bool close() noexcept;

    bool failed() const noexcept { return !m_error.empty(); }
    const std::string& error() const noexcept { return m_error; }
    std::uint64_t rows() const noexcept { return m_rows; }
    std::uint64_t bytesWritten() const noexcept { return m_written; }

private:
    bool fail(const std::string& file, const char* what, int error) noexcept;
    bool writeAll(int fd, const std::string& data, const std::string& file) noexcept;
    void closeBlock() noexcept;
    void account(const double* cells) noexcept;

    std::string m_path, m_indexPath, m_error;
    std::vector<std::string> m_header;
    std::vector<ColumnKind> m_kinds;
    int m_fd = -1, m_indexFd = -1;
    std::string m_buffer, m_indexBuffer;
    std::uint64_t m_rows = 0, m_written = 0;
    // The block being filled.
    std::uint64_t m_blockFirstRow = 0, m_blockOffset = 0, m_blockFirstLine = 2;
    std::uint64_t m_blockRows = 0;
    double m_blockT0 = 0, m_blockT1 = 0;
    std::vector<double> m_min, m_max;
    std::size_t m_maxRowBytes = 0;
    bool m_closed = false;
    bool m_frames = false;
};

/// One block of an indexed stream.
struct IndexBlock {
    std::uint64_t firstRow = 0;   ///< 0-based number of its first usable row in the stream
    std::uint64_t offset = 0;     ///< byte offset of its first line
    std::uint64_t end = 0;        ///< byte offset just past its last line end
    std::uint64_t firstLine = 0;  ///< file line of its first row (1 is the header)
    std::uint32_t rows = 0;       ///< usable rows
    double t0 = 0, t1 = 0;        ///< first and last row's t
};

/// Reads one stream through its index. Blocks read with pread: readBlock() is const and may be
/// called from several threads at once (re-estimation on every core).
class StreamReader {
public:
    /// Opens the stream and reads its header and its index if present and valid (else the
    /// reason is in indexNote(), and the index starts empty). Reads nothing else of the data.
    /// Throws SessionError naming the file (missing, unreadable, no header, a bad header).
    explicit StreamReader(std::string path, StreamLayout layout = {});
    ~StreamReader();
    StreamReader(StreamReader&&) noexcept;
    StreamReader& operator=(StreamReader&&) noexcept;

    const std::string& path() const;
    const std::vector<std::string>& header() const;
    /// Index of a column, -1 if absent.
    int column(std::string_view name) const;
    std::size_t columns() const { return header().size(); }

    /// Bytes of the file the index covers, and the file's size.
    std::uint64_t indexedBytes() const;
    std::uint64_t fileBytes() const;
    /// Whether the index reaches the end of the file (nothing to scan).
    bool indexComplete() const;
    /// Why the sidecar was not used or not all of it ("missing", "stale: ..."), empty if it was.
    const std::string& indexNote() const;

    /// Scans the part of the file the index does not cover, in blocks, adding them to the
    /// index (and appending them to the sidecar if writeSidecar; a sidecar that cannot be
    /// written is noted in the warnings, never an error). `progress` (may be empty) gets the
    /// fraction of the file covered after each block and may return false to cancel: the
    /// blocks made so far are kept. Returns false if cancelled. Bad rows and a torn last line
    /// go to warnings() (the first kMaxWarnings of them, then a count). Throws SessionError for
    /// a read error.
    bool extendIndex(const std::function<bool(double)>& progress = {}, bool writeSidecar = true);

    std::size_t blockCount() const;
    const IndexBlock& block(std::size_t i) const;
    /// The minimum and maximum of column c over block i (NaN if it has no finite value).
    double blockMin(std::size_t i, std::size_t c) const;
    double blockMax(std::size_t i, std::size_t c) const;
    /// Usable rows indexed so far.
    std::uint64_t rowCount() const;
    /// The first and last indexed t (NaN if nothing is indexed).
    double firstT() const;
    double lastT() const;
    /// The block that holds time t: the last block whose t0 <= t (0 if t is before them all).
    /// Requires blockCount() > 0.
    std::size_t blockAt(double t) const;
    /// Reads block i's usable rows (one pread of its bytes), appending them to `out`
    /// (row-major, columns() cells per row); returns their number. Thread-safe. Throws
    /// SessionError for a read error or a file changed under the index.
    std::size_t readBlock(std::size_t i, std::vector<double>& out) const;
    /// Block i's bytes as they are in the file (one pread), for a stream with text cells
    /// (MarkerStream parses them). Thread-safe. Throws SessionError for a read error or a file
    /// shorter than its index.
    std::string readBlockBytes(std::size_t i) const;

    static constexpr std::size_t kMaxWarnings = 100;
    /// Messages about bad rows, a torn line or an unwritable sidecar, "<file>:<line>: <reason>".
    const std::vector<std::string>& warnings() const;
    /// Every bad row found, including those past kMaxWarnings.
    std::uint64_t badRows() const;

private:
    struct Impl;
    std::unique_ptr<Impl> m_impl;
};

/// The whole-stream overview of column `c` in `bins` equal time bins over [firstT, lastT], from
/// the index alone (no data read): bin i holds the min and max of the blocks whose first t
/// falls in it (NaN, NaN where none does: a gap). The timeline draws it.
struct OverviewBin {
    double min = 0, max = 0;
};
std::vector<OverviewBin> overview(const StreamReader& stream, std::size_t c, std::size_t bins);

}  // namespace ctr::session
