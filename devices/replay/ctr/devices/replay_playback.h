#pragma once
/// Playing a recorded session back (issue 11, "Replay review"): the pure part of the replay
/// device (ctr/devices/replay_device.h), plain C++20 over ctr::core, no Qt, no threads, no
/// clock of its own (every call that needs the time is given it), so that it is tested to the
/// sample.
///
/// - ReplayCursor: a position in one indexed stream of a session (session_stream.h) that holds
///   ONE block in memory (1,000 rows; an hour at 8 kHz is 28.8 M rows, never read whole): a
///   seek costs one block read, a step one block read when it crosses a block boundary.
/// - PlaybackClock: maps wall time (host steady clock, ns) to session time (s) at a speed of
///   0.1x..10x: a sample of session time t is due at anchorWall + (t - anchorT) / speed.
/// - ReplayMarkers: markers.csv's frames a block at a time (session::MarkerStream; an hour of
///   15 markers at 240 Hz is 13 M rows, never read whole), in W and in the player's order.
/// - ReplayPlayer: the wrench stream's cursor with the side streams (config.csv and markers.csv
///   read block by block like the wrench stream) merged in time order, the loop range, the
///   clock, and what is due when.
///
/// The player's position is a wrench sample, the *current* one: the sample last emitted (or
/// about to be, right after a seek). Playing emits the following samples at their deadlines;
/// every navigation (seek, step, jump, start, end, a loop's wrap) lands exactly on one recorded
/// sample and makes it due at once, paused or not, with the configuration in force there (the
/// last config.csv row at or before it) and the newest marker frame at or before it (if no
/// older than kMarkerHoldS) emitted first: the estimator then knows where the tubes were.
/// Between samples, side rows are emitted in time order before the first wrench sample at or
/// after their time (ties: configuration, markers, wrench), never after the last sample played
/// (the end, or the loop's end): a consumer that applies a configuration from its time on
/// (EstimatorWorker) never holds one from the future.

#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "ctr/markers.h"
#include "ctr/samples.h"
#include "ctr/session.h"
#include "ctr/types.h"

namespace ctr::devices {

/// A position in one indexed stream (StreamReader), one block in memory. The reader must
/// outlive the cursor; only its const, thread-safe readBlock() is used. Rows are the stream's
/// usable rows (StreamReader::rowCount()), numbered from 0; row() == rows() is past the end.
/// Reading throws session::SessionError (a read error, a file changed under the index).
class ReplayCursor {
public:
    explicit ReplayCursor(const session::StreamReader& stream);

    const session::StreamReader& stream() const { return *m_stream; }
    std::size_t columns() const { return m_columns; }
    std::uint64_t rows() const { return m_rows; }
    bool empty() const { return m_rows == 0; }
    std::uint64_t row() const { return m_row; }
    bool atEnd() const { return m_row >= m_rows; }
    /// The current row's cells (columns() of them). Requires !atEnd().
    const double* cells() const { return &m_cells[m_local * m_columns]; }
    /// The current row's t (column 0); NaN past the end.
    double t() const;
    double firstT() const;
    double lastT() const;

    /// To row `row` (clamped to rows(): past the end).
    void seekRow(std::uint64_t row);
    /// To the first row with t >= `t` (past the end if none): blockAt(t), then that block (or
    /// the next one's first row).
    void seekTime(double t);
    /// To the last row with t <= `t`; false (and the position unchanged) if there is none.
    bool seekAtOrBefore(double t);
    /// The next row; false (and the position unchanged) at the last row or past the end.
    bool next();
    /// The previous row; false at row 0. From past the end: the last row.
    bool prev();

    /// Blocks read so far (each a pread of the block's bytes): what a seek costs.
    std::uint64_t blockReads() const { return m_blockReads; }
    /// The block held, or SIZE_MAX for none.
    std::size_t heldBlock() const { return m_block; }

private:
    void load(std::size_t block);
    void place(std::size_t block, std::uint32_t local);

    const session::StreamReader* m_stream;
    std::size_t m_columns = 0;
    std::uint64_t m_rows = 0;
    std::vector<double> m_cells;  // the held block, row-major
    std::size_t m_block = SIZE_MAX;
    std::size_t m_blockRows = 0;
    std::uint32_t m_local = 0;  // row within the held block
    std::uint64_t m_row = 0;
    std::uint64_t m_blockReads = 0;
};

/// The speeds a replay plays at (inclusive).
inline constexpr double kMinReplaySpeed = 0.1;
inline constexpr double kMaxReplaySpeed = 10.0;

/// Empty if `speed` is playable, else the reason ("speed must be in 0.1..10, got 20").
std::string checkReplaySpeed(double speed);

/// Wall time (host steady clock, ns) to session time (s): t(w) = anchorT + (w - anchorWall) *
/// speed * 1e-9, and back. Re-anchored by the player at every play, seek and speed change, so
/// that a change never jumps.
class PlaybackClock {
public:
    /// Throws std::invalid_argument with checkReplaySpeed()'s reason.
    void setSpeed(double speed);
    double speed() const { return m_speed; }
    /// Session time `t` is now, wall time `wallNs`.
    void anchor(std::int64_t wallNs, double t) {
        m_anchorNs = wallNs;
        m_anchorT = t;
    }
    double sessionTimeAt(std::int64_t wallNs) const;
    /// The wall time at which session time `t` is due (rounded to the nanosecond).
    std::int64_t wallNsOf(double t) const;
    std::int64_t anchorNs() const { return m_anchorNs; }
    double anchorT() const { return m_anchorT; }

private:
    std::int64_t m_anchorNs = 0;
    double m_anchorT = 0;
    double m_speed = 1.0;
};

/// markers.csv's frames for the player, read a block at a time through the session's
/// MarkerStream (whose index must be complete), in W (x_W = R x_T + p0) and in a given marker
/// order. A frame is named by a handle, (its block << 32) | its place in the block, which grows
/// with t. Two blocks are held (the one last read and the one before): a frame just emitted
/// stays readable while the next block loads. Reading throws session::SessionError.
class ReplayMarkers {
public:
    static constexpr std::uint64_t kNone = std::numeric_limits<std::uint64_t>::max();
    /// `order`: the stream's marker numbers in the frames' order (at most kMaxMarkers).
    ReplayMarkers(session::MarkerStream& stream, std::vector<std::size_t> order, const Mat3& R,
                  const Vec3& p0);
    /// The first frame after t, kNone if none.
    std::uint64_t after(double t);
    /// The newest frame at or before t, kNone if none.
    std::uint64_t atOrBefore(double t);
    /// The frame after h, kNone at the end.
    std::uint64_t next(std::uint64_t h);
    /// Frame h's t, and the frame itself (count = order's size, s NaN, sequence = h).
    double t(std::uint64_t h);
    void fill(std::uint64_t h, MarkerFrame& out);
    /// Blocks read so far (a seek costs one).
    std::uint64_t blockReads() const { return m_reads; }

private:
    struct Block {
        std::size_t index = std::numeric_limits<std::size_t>::max();
        std::vector<double> t;
        std::vector<Vec3> p;  // frame-major, order's size per frame, in W
    };
    const Block& load(std::size_t block);
    /// The first frame at or after place i of block b (later blocks when b has no more).
    std::uint64_t from(std::size_t b, std::size_t i);

    session::MarkerStream* m_stream;
    std::vector<std::size_t> m_order;
    Mat3 m_R;
    Vec3 m_p0;
    Block m_blocks[2];
    std::size_t m_newest = 0;  // which of m_blocks was read last
    std::uint64_t m_reads = 0;
};

/// The newest marker frame at or before a navigation target is emitted with it if it is at
/// most this much older (s); an older one would show markers of another pose.
inline constexpr double kMarkerHoldS = 1.0;

/// One thing the player emits.
struct ReplayItem {
    enum class Kind { Wrench, Configuration, Markers };
    Kind kind = Kind::Wrench;
    double t = 0;  ///< session time (s)
    /// Kind::Wrench: sequence = the recorded seq (the row number if the column is empty), t =
    /// the recorded session t, raw_S and flags as recorded, hostNs 0 (the device stamps it).
    WrenchSample wrench;
    /// Kind::Configuration: sequence = the recorded seq (row number if empty), t, q (actual).
    ConfigurationSample configuration;
    /// Kind::Markers: the frame's handle (ReplayPlayer::markerFrame() fills a MarkerFrame).
    std::size_t markerFrame = 0;
    /// Emitted because of a navigation (the state at the target), not in the course of play.
    bool resent = false;
};

/// A replayed session's content and timing. The session must outlive the player and have its
/// indexes complete (Session::buildIndexes()); the player reads its streams' blocks (thread-
/// safe reads), so one thread (the replay device's) uses the player while another may use the
/// session's overview. Not thread-safe itself.
class ReplayPlayer {
public:
    /// Reads markers.csv's first block if present (its names; tolerant: bad rows are notes; a
    /// markers.csv without a complete index is indexed here, no sidecar written, so call
    /// buildIndexes() first; one that cannot be read is a note). Throws session::SessionError
    /// naming the file: no wrench samples, an index that does not cover wrench.csv or
    /// config.csv (call buildIndexes() first), a read error.
    explicit ReplayPlayer(session::Session& session);

    // ---- Position (the current wrench sample) ----
    std::uint64_t sampleCount() const { return m_wrench.rows(); }
    std::uint64_t index() const { return m_wrench.row(); }
    /// The current sample's session t.
    double time() const { return m_wrench.t(); }
    double firstT() const { return m_wrench.firstT(); }
    double lastT() const { return m_wrench.lastT(); }
    /// The current sample as it will be emitted (hostNs 0).
    WrenchSample currentSample() const;
    /// The current sample is the last one and has been emitted (and no loop): playback ended.
    bool atEnd() const;
    /// The session's nominal wrench rate: estimator.sample_rate_hz of session.json if > 0, else
    /// 1 / the median step of the first block (0 for a session of one sample).
    double nominalRateHz() const { return m_nominalRateHz; }

    // ---- Navigation: each lands on exactly one recorded sample and makes it due at once ----
    /// To the first sample with t >= `t` (the last sample if none; the first if t is before
    /// it). One block read (plus the side streams' state at the target).
    void seek(double t, std::int64_t nowNs);
    void seekIndex(std::uint64_t index, std::int64_t nowNs);
    /// The next / previous recorded sample (whatever the spacing, across blocks); pauses.
    /// False (nothing changes) at the last / first sample.
    bool stepForward(std::int64_t nowNs);
    bool stepBack(std::int64_t nowNs);
    /// seek(time() + seconds): a jump forward lands on the first sample at or after the target,
    /// a jump back too (so -1 s then +1 s returns to the same sample when there is one there).
    void jump(double seconds, std::int64_t nowNs);
    void toStart(std::int64_t nowNs) { seekIndex(0, nowNs); }
    void toEnd(std::int64_t nowNs) { seekIndex(sampleCount() - 1, nowNs); }
    /// Incremented by every navigation, a loop's wrap included (a consumer restarts its filter).
    std::uint64_t navigations() const { return m_navigations; }
    /// Loop wraps so far.
    std::uint64_t wraps() const { return m_wraps; }

    // ---- Loop ----
    /// Loop [t0, t1] while playing: when the next sample would be after t1 (or there is none),
    /// play goes on from the first sample at or after t0. Empty if set, else the reason (the
    /// range not finite, t1 <= t0, or no sample in it); the previous loop stays then.
    std::string setLoop(double t0, double t1);
    void clearLoop() { m_loop = false; }
    bool looping() const { return m_loop; }
    double loopFrom() const { return m_loopFrom; }
    double loopTo() const { return m_loopTo; }

    // ---- Playback clock ----
    /// From the current sample on: the next sample is due (t_next - t_current) / speed later.
    void play(std::int64_t nowNs);
    void pause() { m_playing = false; }
    bool playing() const { return m_playing; }
    /// Empty if set, else checkReplaySpeed()'s reason (the speed stays). While playing, the
    /// clock is re-anchored at `nowNs` so that the session time does not jump.
    std::string setSpeed(double speed, std::int64_t nowNs);
    double speed() const { return m_clock.speed(); }
    const PlaybackClock& clock() const { return m_clock; }

    // ---- Emission ----
    /// If the next item is due at `nowNs`, fills `out`, advances past it and returns true. A
    /// navigation's items are due at once; others only while playing, at the clock's wall time
    /// of their t. Reaching the end pauses (the current sample stays the last); reaching the
    /// loop's end wraps (a navigation).
    bool takeDue(std::int64_t nowNs, ReplayItem& out);
    /// When the next item is due (nowNs-independent): INT64_MIN for at once, INT64_MAX for
    /// never (paused, or ended). Wrapping a loop counts as due at the loop end's deadline.
    std::int64_t nextDueNs();

    // ---- Markers ----
    /// The markers of a frame, in the order of markerNames(): the session's correspondence
    /// order where the names (or, failing any name, the order from the tip back) match it
    /// (ctr::matchMarkers), then the others in the file's order; at most kMaxMarkers. In W
    /// (a tracker-frame session's registration applied). `s` NaN (unknown).
    /// `frame` a handle (ReplayMarkers) from a ReplayItem; reads its block if it is not held.
    void markerFrame(std::size_t frame, MarkerFrame& out);
    /// Whether marker frames are replayed.
    bool hasMarkers() const { return m_markers.has_value(); }
    /// Marker blocks read so far (0 without markers).
    std::uint64_t markerBlockReads() const { return m_markers ? m_markers->blockReads() : 0; }
    const std::vector<std::string>& markerNames() const { return m_markerNames; }
    /// The config rows (0 if no config.csv).
    std::uint64_t configurationRows() const { return m_config ? m_config->rows() : 0; }

    /// What the player could not use (markers in the tracker frame without a registration,
    /// more than kMaxMarkers markers, markers.csv's bad rows), one line each.
    const std::vector<std::string>& notes() const { return m_notes; }

private:
    void land(std::int64_t nowNs);
    /// The next wrench sample to emit, or false at the end / the loop's end.
    bool nextWrenchRow(std::uint64_t& row) const;
    void fillConfiguration(ReplayItem& out) const;
    void fillWrench(ReplayItem& out) const;

    session::Session* m_session;
    int m_tubes = 0;
    ReplayCursor m_wrench;
    int m_seqColumn = -1, m_flagsColumn = -1;
    std::optional<ReplayCursor> m_config;
    int m_configSeqColumn = -1;
    std::vector<int> m_configColumns;  // alpha_1, beta_1, ...
    // Markers, a block at a time, in markerNames() order, in W.
    std::optional<ReplayMarkers> m_markers;
    std::vector<std::string> m_markerNames;
    std::vector<std::string> m_notes;
    double m_nominalRateHz = 0;

    PlaybackClock m_clock;
    bool m_playing = false;
    bool m_loop = false;
    double m_loopFrom = 0, m_loopTo = 0;
    std::uint64_t m_navigations = 0, m_wraps = 0;

    // Emission state.
    bool m_currentDue = true;     // the current wrench sample is still to be emitted
    bool m_resendConfig = false;  // m_config's current row is the one in force: resend it
    std::optional<std::uint64_t> m_resendMarkers;
    std::uint64_t m_nextMarker = ReplayMarkers::kNone;  // the next frame to emit in the course of play
    bool m_configPending = false;  // m_config's current row is still to be emitted
};

}  // namespace ctr::devices
