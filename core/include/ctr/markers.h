#pragma once
/// Tracked marker data (issue 11, "Markers"): a series of marker positions over time, read from
/// an OptiTrack Motive CSV export or from the plain marker CSV of CONVENTIONS.md ("Files"), and
/// written as the plain CSV (a session's markers.csv).
///
/// Positions are in metres, in whatever frame the file gives (a tracker's own frame T for a
/// Motive export; a session's markers.csv is in T too and the registration X_WT, ctr/
/// registration.h, maps it into W). An occluded marker is NaN in all three coordinates, never
/// zero: a marker with only some coordinates in the file is occluded as a whole.
///
/// Errors: every reader throws CsvError (ctr/csv.h) reading "<source>:<line>: <reason>" (or
/// "<source>: <reason>" for the file as a whole: unusable, empty, a column missing). In
/// tolerant mode (MarkerReadOptions::tolerant) a bad *data* row is skipped instead and reported
/// in MarkerReadReport as "<source>:<line>: <reason>"; a bad header still throws.
///
/// Memory: the readers on a path stream the file (64 KiB at a time, lines of at most
/// kMaxCsvLineBytes) and hold only the series, 24 bytes per marker per frame (an hour at
/// 240 Hz of 15 markers: 311 MB); they refuse a file larger than kMaxMarkerFileBytes before
/// reading it. The readers on text hold the text and the series.

#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <string>
#include <string_view>
#include <vector>

#include "ctr/csv.h"
#include "ctr/types.h"

namespace ctr {

/// Marker positions over time. Frame-major: the position of marker k in frame f is
/// p[f * names.size() + k]. Times strictly increase.
struct MarkerSeries {
    std::vector<std::string> names;  ///< one per marker, distinct, non-empty, no comma
    std::vector<double> t;           ///< s, one per frame (the file's clock)
    std::vector<Vec3> p;             ///< m, frames() * markers() of them; NaN = occluded

    std::size_t markers() const { return names.size(); }
    std::size_t frames() const { return t.size(); }
    const Vec3& at(std::size_t frame, std::size_t marker) const {
        return p[frame * names.size() + marker];
    }
    /// Index of the marker called `name`, or -1.
    int find(const std::string& name) const;
    /// Index of the first frame with t >= time (frames() if none).
    std::size_t frameAtOrAfter(double time) const;
};

/// Largest marker file readMotiveCsv and readMarkerCsv read (checked before reading).
inline constexpr std::uint64_t kMaxMarkerFileBytes = std::uint64_t{4} << 30;  // 4 GiB
/// At most this many warnings are kept in a MarkerReadReport (skippedRows counts them all).
inline constexpr std::size_t kMaxMarkerWarnings = 100;

struct MarkerReadOptions {
    /// false: the first bad data row throws CsvError. true: it is skipped and reported.
    bool tolerant = false;
};

/// What a tolerant read skipped.
struct MarkerReadReport {
    std::vector<std::string> warnings;  ///< "<source>:<line>: <reason>", the first kMaxMarkerWarnings
    std::size_t skippedRows = 0;        ///< every data row skipped
};

// ---- OptiTrack Motive CSV export (format 1.2x, DEVICES.md "OptiTrack") --------------------

struct MotiveOptions : MarkerReadOptions {
    /// Also take the `Rigid Body Marker` columns (a rigid body's solved marker positions), not
    /// only `Marker` (measured markers, labelled or not). Motive usually exports a rigid body's
    /// markers under both types with the same name; such a Rigid Body Marker is then named
    /// "<name> (rigid body marker)".
    bool rigidBodyMarkers = false;
};

/// Reads a Motive CSV export held in `text`; `source` names it in messages.
///
/// The layout: row 1 holds metadata pairs ("Format Version", "1.23", ..., "Length Units",
/// "Millimeters", ...); the header rows that follow (blank ones skipped) are told apart by
/// their second cell: "Type" (Marker, Rigid Body, Rigid Body Marker, Bone, ...), "Name", "ID"
/// (read, not used), a component row whose first two cells are empty ("Position", "Rotation",
/// "Mean Marker Error", ...), and the axis row "Frame,Time (Seconds),X,Y,Z,..."; then one data
/// row per frame. Cells may be double-quoted (Motive quotes a name with a comma; "" is a quote).
///
/// Columns are keyed by (Type, Name, component, axis), never by position: for each Marker
/// (and Rigid Body Marker on request) the Position X, Y and Z columns, in the order the
/// markers first appear. Every other column (rotations, errors, bones) is ignored. Positions
/// are converted from the file's Length Units (Meters, Centimeters, Millimeters) to metres. A
/// blank (or absent trailing) cell is occluded; a marker with any coordinate blank is NaN in
/// all three. Names are kept, except that a comma, a double quote or a control byte becomes
/// '_' (a name must be writable to a markers.csv).
///
/// Throws CsvError "<source>:<line>: <reason>" for: no "Format Version" first, a format other
/// than 1.2x, no or unknown Length Units, a header row missing (Type, Name, component, axis
/// row), no "Time (Seconds)" column, no marker at all, a Marker without all of X, Y, Z, a
/// column twice, two
/// markers with the same name, an unterminated quote; and, unless tolerant, for a data row with
/// more cells than the header, a time or position that is not a finite number, a time that does
/// not increase.
MarkerSeries parseMotiveCsv(const std::string& text, const std::string& source = "motive csv",
                            const MotiveOptions& options = {}, MarkerReadReport* report = nullptr);
/// parseMotiveCsv on a file (ctr::openInputFile: a regular file of at most
/// kMaxMarkerFileBytes), streamed. Throws CsvError "<path>: <reason>" for a file that cannot be
/// read, "<path>:<line>: line longer than 1048576 bytes", and as parseMotiveCsv.
MarkerSeries readMotiveCsv(const std::string& path, const MotiveOptions& options = {},
                           MarkerReadReport* report = nullptr);

// ---- Plain marker CSV (CONVENTIONS.md "Files"; a session's markers.csv) -------------------

/// Reads the plain marker CSV: header `t,marker,x,y,z` (columns found by name; extra columns,
/// after these, ignored), then one row per marker per frame: t in seconds, `marker` a name
/// (text without commas, trimmed; a number such as "3" is the name "3"), x, y, z in metres.
/// An empty x, y or z means the marker is missing (occluded) in that frame; a marker with no
/// row in a frame is occluded there too. Rows of one frame carry the same t (bit for bit) and
/// follow each other; frames are in increasing t. Markers are numbered in the order they first
/// appear. The CSV rules of ctr/csv.h apply otherwise (BOM, CRLF, blank lines, number syntax).
///
/// Throws CsvError "<source>:<line>: <reason>" for a bad header (a column missing, an empty or
/// repeated name), and, unless tolerant, for a row with the wrong number of cells, an empty t
/// or marker, a cell that is not a number, a t smaller than the previous row's, a marker twice
/// in one frame.
MarkerSeries parseMarkerCsv(const std::string& text, const std::string& source = "markers csv",
                            const MarkerReadOptions& options = {},
                            MarkerReadReport* report = nullptr);
/// parseMarkerCsv on a file (regular, at most kMaxMarkerFileBytes), streamed. Throws CsvError
/// as readMotiveCsv and parseMarkerCsv.
MarkerSeries readMarkerCsv(const std::string& path, const MarkerReadOptions& options = {},
                           MarkerReadReport* report = nullptr);

/// A marker name as the plain marker CSV takes it (trimmed by the caller): not empty, no comma,
/// double quote or control byte. The `marker` cell of a session's indexed markers.csv
/// (ctr/session.h, MarkerStream): `value` is set to NaN (the index keeps no text).
bool markerNameCell(std::string_view name, double& value) noexcept;

/// parseMarkerCsv's row rules on a piece of a plain marker CSV (a session's markers.csv read
/// block by block, ctr/session.h MarkerStream): `text` holds whole data lines (no header; a
/// last line without its line end is read as a line), the first of them line `firstLine` of
/// the file whose header is `header`. `names` is the markers known before the piece: they keep
/// their numbers, markers new in the piece are appended to it in order of appearance, and the
/// result's names are `names` afterwards (a marker with no row in a frame is NaN there). The
/// piece must begin at a frame's first row (a frame's rows are never split between pieces).
/// Errors and tolerance as parseMarkerCsv, "<source>:<line>: <reason>" with the file's lines.
MarkerSeries parseMarkerCsvRows(std::string_view text, const std::vector<std::string>& header,
                                std::vector<std::string>& names, const std::string& source,
                                std::size_t firstLine, const MarkerReadOptions& options = {},
                                MarkerReadReport* report = nullptr);

/// Writes `series` as the plain marker CSV: the header `t,marker,x,y,z`, then for each frame one
/// row per marker in the series' order, numbers in the shortest form that reads back to the
/// same double (std::to_chars), an occluded marker with x, y and z empty: a position with any
/// coordinate not finite is written as occluded. parseMarkerCsv reads the result back to an
/// equal series (occluded as NaN). Throws std::invalid_argument for a series it cannot write
/// faithfully: a name that is empty, has a comma, a double quote, a control byte or surrounding
/// spaces, two equal names, p of the wrong size, a time that is not finite or does not
/// increase.
void writeMarkerCsv(std::ostream& out, const MarkerSeries& series);
/// One row of the plain marker CSV as writeMarkerCsv writes it (line end included), appended
/// to `out`; `name` must be writable (writeMarkerCsv's rules, not checked here).
void appendMarkerCsvRow(std::string& out, double t, std::string_view name, const Vec3& p);
/// writeMarkerCsv to a new or truncated file. Throws std::runtime_error naming the path when it
/// cannot be written.
void writeMarkerCsvFile(const std::string& path, const MarkerSeries& series);

}  // namespace ctr
