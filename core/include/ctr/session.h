#pragma once
/// A recorded session (docs/session-format.md): a folder holding `session.json`, written first
/// when recording starts, and append-only CSV streams in SI units (CONVENTIONS.md, "Files"):
///   wrench.csv     t,fx,fy,fz,mx,my,mz,seq,flags,t_device   raw sensor frame
///   config.csv     t,alpha_1,beta_1,...,alpha_N,beta_N[,cmd_alpha_1,cmd_beta_1,...],seq
///   markers.csv    t,marker,x,y,z                          the markers' frame (session.json)
///   estimates.csv  t,x,y,z,r11,...,r33,status               when recorded (tip, base frame)
///   events.csv     t,kind,source,message,fx,fy,fz,mx,my,mz  device states, errors, tares, notes
/// t is seconds from the session's start on the host's steady clock (start.steady_ns). The
/// numeric streams (wrench, config, estimates) and markers.csv have a sidecar index
/// (session_stream.h; markers.csv's in the frames layout, read through MarkerStream).
///
/// Crash safety: the writer flushes every stream at least every 100 ms and fsyncs every second
/// (SessionWriter::pump), so a killed recording loses at most its last second; a torn last line
/// is dropped with a warning when the session is opened.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "ctr/marker_metrics.h"
#include "ctr/markers.h"
#include "ctr/registration.h"
#include "ctr/robot.h"
#include "ctr/samples.h"
#include "ctr/session_stream.h"
#include "ctr/status.h"
#include "ctr/types.h"

namespace ctr::session {

/// The newest format this build writes and reads; a session of a newer one is refused, naming
/// both versions.
inline constexpr int kFormatVersion = 1;

inline constexpr const char* kSessionJson = "session.json";
inline constexpr const char* kWrenchCsv = "wrench.csv";
inline constexpr const char* kConfigCsv = "config.csv";
inline constexpr const char* kMarkersCsv = "markers.csv";
inline constexpr const char* kEstimatesCsv = "estimates.csv";
inline constexpr const char* kEventsCsv = "events.csv";

struct DeviceDescription {
    std::string name, uri, kind;
    std::vector<std::string> roles;  ///< "wrench", "drive", "tracker"
};

/// The estimator settings the session was recorded with (the defaults of a re-estimation).
struct EstimatorDescription {
    std::string model = "algorithm1";  ///< algorithm1, cosserat, both
    std::string scheme = "midpoint2";  ///< paper, midpoint, midpoint2
    int links = 50;
    bool gravity = true;
    bool filterOn = true;
    int filterOrder = 5;
    double filterCutoffHz = 30;
    double sampleRateHz = 0;  ///< the wrench source's nominal rate, 0 unknown
};

/// A marker's place on the robot: its name and arc length from the tip (ctr/marker_metrics.h).
using ctr::MarkerCorrespondence;

/// x_W = R_WT x_T + t_WT.
struct RegistrationDescription {
    std::string method;  ///< "unloaded", "fiducials"
    Mat3 R_WT = Mat3::Identity();
    Vec3 t_WT = Vec3::Zero();
    double rmsResidualM = 0;
    std::vector<std::pair<std::string, double>> residualsM;  ///< per marker
    double fromT = 0, toT = 0;  ///< the window it was computed on
};

struct SessionInfo {
    int formatVersion = kFormatVersion;
    std::string ctrsenseVersion;
    std::string startUtc;          ///< ISO 8601, UTC, milliseconds ("2026-12-15T12:00:00.000Z")
    std::int64_t startSteadyNs = 0;  ///< host steady clock (ctr::steadyNowNs) at t = 0
    std::string notes;
    Robot robot;  ///< its sensor block is the calibration
    std::string rigName;
    std::vector<DeviceDescription> devices;
    EstimatorDescription estimator;
    std::string markerFrame = "world";  ///< "world" or "tracker" (then registration maps it)
    std::vector<MarkerCorrespondence> correspondence;
    std::optional<RegistrationDescription> registration;
    /// Named points of known position in W (`register --method fiducials`), markers.fiducials.
    std::vector<Fiducial> fiducials;
    int tubes() const { return robot.tubeCount(); }
};

/// A stream row's t: seconds from the session's start (startSteadyNs) of a host steady-clock
/// time. The one formula of every writer (SessionWriter, the sweep's holds.csv).
inline double sessionTime(std::int64_t hostNs, std::int64_t startSteadyNs) {
    return static_cast<double>(hostNs - startSteadyNs) * 1e-9;
}

/// session.json's text (pretty, SI units).
std::string sessionToJson(const SessionInfo& info);
/// Reads session.json's text strictly: unknown fields, wrong types and a format version newer
/// than kFormatVersion are refused. Throws SessionError "<source>: <field>: <reason>".
SessionInfo parseSessionJson(const std::string& text, const std::string& source = kSessionJson);
/// Writes dir/session.json atomically (a temporary file, fsync, rename, fsync of the folder).
/// Throws SessionError naming the file.
void writeSessionJson(const std::string& dir, const SessionInfo& info);
SessionInfo readSessionJson(const std::string& dir);

/// A fiducials file, `{"fiducials": [{"name": "f1", "p_W_m": [x, y, z]}, ...]}` (m, in W; the
/// same entries as session.json's markers.fiducials, read by the same code): names non-empty
/// and distinct, positions finite. Throws SessionError "<source>: <field>: <reason>".
std::vector<Fiducial> parseFiducialsJson(const std::string& text, const std::string& source);
std::vector<Fiducial> readFiducialsFile(const std::string& path);

/// The stream headers for a robot of `tubes` tubes.
std::vector<std::string> wrenchHeader();
std::vector<std::string> configHeader(int tubes, bool commanded);
std::vector<std::string> estimatesHeader();
std::vector<std::string> eventsHeader();

/// The current UTC time in session.json's form.
std::string utcNow();

/// Records one session. One thread (the recorder's) calls everything after construction.
/// append*() format into buffers and never block on the disk except when a buffer is full;
/// pump() flushes every 100 ms and fsyncs every second. The first failure stops the recording
/// (every call then returns false) and error() names the file and the reason; everything
/// written before stays readable.
class SessionWriter {
public:
    struct Options {
        bool estimates = false;   ///< write estimates.csv
        bool commanded = false;   ///< config.csv has cmd_ columns
        std::int64_t flushIntervalNs = 100'000'000;
        std::int64_t syncIntervalNs = 1'000'000'000;
    };
    /// Creates `dir` (it must not exist, or be an empty folder), writes session.json first,
    /// then creates the streams. Throws SessionError naming the folder or file.
    SessionWriter(std::string dir, const SessionInfo& info, const Options& options);
    ~SessionWriter();

    const std::string& dir() const { return m_dir; }
    const SessionInfo& info() const { return m_info; }
    /// t in seconds from the session's start, from a host steady-clock time.
    double sessionTime(std::int64_t hostNs) const { return session::sessionTime(hostNs, m_info.startSteadyNs); }

    bool appendWrench(const WrenchSample& s) noexcept;
    /// `commanded` may be null (no set-point known: empty cmd_ cells).
    bool appendConfiguration(std::int64_t hostNs, std::int64_t sequence, const Configuration& q,
                             const Configuration* commanded) noexcept;
    bool appendMarkers(const MarkerFrame& frame) noexcept;
    /// The tip pose (base frame) and the status of one estimate.
    bool appendEstimate(std::int64_t hostNs, const Pose& tip_B, EstimateStatus status) noexcept;
    /// kind: "state", "error", "tare", "note", "start", "stop"; tare values optional.
    bool appendEvent(std::int64_t hostNs, const std::string& kind, const std::string& source,
                     const std::string& message, const Wrench* values = nullptr) noexcept;

    /// Flushes when flushIntervalNs has passed since the last flush, syncs when syncIntervalNs
    /// has; `nowNs` on the steady clock.
    bool pump(std::int64_t nowNs) noexcept;
    /// Flushes, writes the last index blocks, syncs and closes every stream. Idempotent.
    bool close() noexcept;

    bool failed() const noexcept { return !m_error.empty(); }
    const std::string& error() const noexcept { return m_error; }

    struct Counts {
        std::uint64_t wrench = 0, config = 0, markers = 0, estimates = 0, events = 0;
        std::uint64_t bytes = 0;
    };
    Counts counts() const noexcept;

private:
    bool check(StreamWriter& w) noexcept;

    std::string m_dir, m_error;
    SessionInfo m_info;
    Options m_options;
    std::unique_ptr<StreamWriter> m_wrench, m_config, m_markers, m_estimates, m_events;
    std::vector<std::string> m_markerNames;
    std::vector<double> m_row;
    std::string m_text;  // events: a quoted row
    std::int64_t m_lastFlushNs = 0, m_lastSyncNs = 0;
    bool m_closed = false;
};

/// An event row of events.csv.
struct SessionEvent {
    double t = 0;
    std::string kind, source, message;
    std::optional<Wrench> values;
};

/// A tare applied during the recording: t is the time of the sample it was computed on, tare_B
/// its value (base frame, N and N·m; SamplePipeline::setTare); it is in force for the samples
/// after t until the next one (ctr/tare_rule.h, tareInForce: the one rule).
struct RecordedTare {
    double t = 0;
    Wrench tare_B;
};
/// The tares of an events list (kind "tare" with values), in time order (a stable sort: two at
/// one time keep their order, the later wins). Events of other kinds, and tare rows without
/// values (a refused tare), are left out. Replay and re-estimation apply these, so that both
/// reproduce what the operator saw.
std::vector<RecordedTare> recordedTares(const std::vector<SessionEvent>& events);

/// markers.csv read through its index (session_stream.h, StreamLayout::frames: a frame's rows
/// are never split between blocks), a block of frames at a time: opening reads the header, the
/// index and the first block; a seek reads one block. An hour of 15 markers at 240 Hz is 13 M
/// rows (about 600 MB); a block is about 1,000 rows (45 kB). Rows are read by parseMarkerCsv's
/// tolerant rules (bad rows reported as "<file>:<line>: <reason>"; occluded markers NaN); a
/// torn last line is dropped with a warning (StreamReader).
///
/// Marker numbers: names() is the markers known so far in order of first appearance, those of
/// the first block at open, grown by every block read after it. Files ctrsense writes
/// (recording, import, crop) name every marker in every frame, so the first block has them all;
/// for a file where a marker first appears later, reading every block once (evaluateSession's
/// first pass) gives readMarkerCsv's numbering. One thread at a time.
class MarkerStream {
public:
    /// Opens markers.csv (header `t,marker,x,y,z`, t first; extra columns after) and its index.
    /// Throws SessionError naming the file: missing, unreadable, a bad header.
    explicit MarkerStream(std::string path);
    ~MarkerStream();

    const std::string& path() const { return m_rows.path(); }
    /// The stream's rows and index: blocks, blockAt(), extendIndex(), warnings.
    StreamReader& rows() { return m_rows; }
    const StreamReader& rows() const { return m_rows; }
    const std::vector<std::string>& names() const { return m_names; }

    /// Block i's frames; their names are names() after the read (markers with no row in a
    /// frame NaN there). Bad rows go to `report`. Throws SessionError for a read error or a
    /// block that is not what the index says.
    MarkerSeries readFrames(std::size_t i, MarkerReadReport* report = nullptr);
    /// The frames with from <= t <= to, from the blocks that hold them (a window: registration).
    MarkerSeries readRange(double from, double to, MarkerReadReport* report = nullptr);

private:
    StreamReader m_rows;
    std::vector<std::string> m_names;
};

/// An opened session: its description, its indexed streams (wrench always; config, estimates,
/// markers where present) and its small stream (events). Opening reads session.json, the
/// streams' headers and their indexes; buildIndexes() scans what the indexes do not cover
/// (after a crash, or a session without them).
class Session {
public:
    /// Throws SessionError: no such folder, no session.json (not a session), a bad
    /// session.json, a newer format, no wrench.csv, a stream whose columns do not match the
    /// robot (config.csv of another tube count).
    explicit Session(std::string dir);
    ~Session();

    const std::string& dir() const { return m_dir; }
    const SessionInfo& info() const { return m_info; }
    StreamReader& wrench() { return *m_wrench; }
    const StreamReader& wrench() const { return *m_wrench; }
    StreamReader* config() { return m_config.get(); }
    StreamReader* estimates() { return m_estimates.get(); }
    /// markers.csv, null if there is none or it cannot be read (then the reason is in
    /// warnings() and markersError()).
    MarkerStream* markers() { return m_markers.get(); }
    const std::string& markersError() const { return m_markersError; }
    /// Whether every stream's index reaches its file's end.
    bool indexesComplete() const;
    /// Extends every stream's index (StreamReader::extendIndex); progress over all bytes to
    /// scan. False if cancelled.
    bool buildIndexes(const std::function<bool(double)>& progress = {}, bool writeSidecars = true);

    /// events.csv (tolerant: a bad row is a warning). Empty if there is none.
    std::vector<SessionEvent> readEvents();
    /// Every warning so far (bad rows, torn lines, stale indexes), "<file>:<line>: <reason>".
    std::vector<std::string> warnings() const;

private:
    std::string m_dir;
    SessionInfo m_info;
    std::unique_ptr<StreamReader> m_wrench, m_config, m_estimates;
    std::unique_ptr<MarkerStream> m_markers;
    std::string m_markersError;
    const StreamReader* markerRows() const;
    std::vector<std::string> m_warnings;
};

/// What cropSession wrote.
struct CropCounts {
    std::uint64_t wrench = 0, config = 0, markers = 0, estimates = 0, events = 0;
};

/// Writes the part [fromT, toT] of session `src` as a new session `dst` (which must not exist
/// or be empty): session.json as it is (notes gain "cropped from <src> [from, to] s"), and of
/// each stream the rows with fromT <= t <= toT, bit for bit, t unchanged (the times stay
/// seconds from the original start, so markers and estimates stay aligned). config.csv also
/// keeps the last row before fromT (the configuration in force at the start of the range).
/// Reads one block at a time. Throws SessionError (an unreadable source, fromT > toT, a range
/// outside the session, a destination that cannot be written, naming the file).
CropCounts cropSession(const std::string& src, double fromT, double toT, const std::string& dst);

}  // namespace ctr::session
