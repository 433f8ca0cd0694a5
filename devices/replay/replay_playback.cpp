#include "ctr/devices/replay_playback.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numeric>
#include <stdexcept>

#include "ctr/marker_metrics.h"

namespace ctr::devices {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string number(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return buf;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// ReplayCursor

ReplayCursor::ReplayCursor(const session::StreamReader& stream)
    : m_stream(&stream), m_columns(stream.columns()), m_rows(stream.rowCount()) {
    m_cells.reserve(session::kIndexBlockRows * m_columns);
    if (m_rows > 0) place(0, 0);
}

double ReplayCursor::t() const {
    return atEnd() ? kNaN : cells()[0];
}

double ReplayCursor::firstT() const {
    return m_stream->firstT();
}

double ReplayCursor::lastT() const {
    return m_stream->lastT();
}

void ReplayCursor::load(std::size_t block) {
    if (block == m_block) return;
    m_cells.clear();
    m_blockRows = m_stream->readBlock(block, m_cells);
    ++m_blockReads;
    m_block = block;
    if (m_blockRows != m_stream->block(block).rows)
        throw session::SessionError(m_stream->path() + ": block " + std::to_string(block) +
                                    " read " + std::to_string(m_blockRows) +
                                    " rows, its index says " +
                                    std::to_string(m_stream->block(block).rows));
}

void ReplayCursor::place(std::size_t block, std::uint32_t local) {
    load(block);
    m_local = local;
    m_row = m_stream->block(block).firstRow + local;
}

void ReplayCursor::seekRow(std::uint64_t row) {
    if (row >= m_rows) {
        m_row = m_rows;
        return;
    }
    // The block whose rows hold `row`: the last with firstRow <= row (blocks are contiguous).
    std::size_t lo = 0, hi = m_stream->blockCount();
    while (hi - lo > 1) {
        const std::size_t mid = lo + (hi - lo) / 2;
        if (m_stream->block(mid).firstRow <= row)
            lo = mid;
        else
            hi = mid;
    }
    place(lo, static_cast<std::uint32_t>(row - m_stream->block(lo).firstRow));
}

void ReplayCursor::seekTime(double t) {
    if (m_rows == 0) return;
    if (!(t > m_stream->firstT())) {  // before the first row (or NaN): the first row
        seekRow(0);
        return;
    }
    const std::size_t b = m_stream->blockAt(t);
    if (t > m_stream->block(b).t1) {  // in the gap after block b: the next block's first row
        if (b + 1 < m_stream->blockCount())
            place(b + 1, 0);
        else
            m_row = m_rows;
        return;
    }
    load(b);
    // The first row of the block with its t >= t; past the block's rows: the next block's first.
    const double* begin = m_cells.data();
    std::size_t lo = 0, hi = m_blockRows;  // first local row with t >= target in [lo, hi]
    while (lo < hi) {
        const std::size_t mid = lo + (hi - lo) / 2;
        if (begin[mid * m_columns] < t)
            lo = mid + 1;
        else
            hi = mid;
    }
    if (lo < m_blockRows) {
        place(b, static_cast<std::uint32_t>(lo));
    } else if (b + 1 < m_stream->blockCount()) {
        place(b + 1, 0);
    } else {
        m_row = m_rows;
    }
}

bool ReplayCursor::seekAtOrBefore(double t) {
    if (m_rows == 0 || !(t >= m_stream->firstT())) return false;
    seekTime(t);
    if (!atEnd() && this->t() == t) return true;
    return prev();
}

bool ReplayCursor::next() {
    if (m_row + 1 >= m_rows) return false;
    if (m_local + 1 < m_blockRows) {
        ++m_local;
        ++m_row;
    } else {
        place(m_block + 1, 0);
    }
    return true;
}

bool ReplayCursor::prev() {
    if (m_rows == 0) return false;
    if (atEnd()) {
        seekRow(m_rows - 1);
        return true;
    }
    if (m_row == 0) return false;
    if (m_local > 0) {
        --m_local;
        --m_row;
    } else {
        const std::size_t b = m_block - 1;
        place(b, m_stream->block(b).rows - 1);
    }
    return true;
}

// ---------------------------------------------------------------------------------------------
// PlaybackClock

std::string checkReplaySpeed(double speed) {
    if (!(std::isfinite(speed) && speed >= kMinReplaySpeed && speed <= kMaxReplaySpeed))
        return "speed must be in " + number(kMinReplaySpeed) + ".." + number(kMaxReplaySpeed) +
               ", got " + number(speed);
    return {};
}

void PlaybackClock::setSpeed(double speed) {
    const std::string reason = checkReplaySpeed(speed);
    if (!reason.empty()) throw std::invalid_argument(reason);
    m_speed = speed;
}

double PlaybackClock::sessionTimeAt(std::int64_t wallNs) const {
    return m_anchorT + static_cast<double>(wallNs - m_anchorNs) * 1e-9 * m_speed;
}

std::int64_t PlaybackClock::wallNsOf(double t) const {
    return m_anchorNs + std::llround((t - m_anchorT) / m_speed * 1e9);
}

// ---------------------------------------------------------------------------------------------
// ReplayMarkers

namespace {
constexpr std::size_t blockOf(std::uint64_t h) { return static_cast<std::size_t>(h >> 32); }
constexpr std::size_t placeOf(std::uint64_t h) { return static_cast<std::size_t>(h & 0xffffffffu); }
constexpr std::uint64_t handle(std::size_t b, std::size_t i) {
    return (static_cast<std::uint64_t>(b) << 32) | static_cast<std::uint64_t>(i);
}
}  // namespace

ReplayMarkers::ReplayMarkers(session::MarkerStream& stream, std::vector<std::size_t> order,
                             const Mat3& R, const Vec3& p0)
    : m_stream(&stream), m_order(std::move(order)), m_R(R), m_p0(p0) {}

const ReplayMarkers::Block& ReplayMarkers::load(std::size_t block) {
    for (std::size_t k = 0; k < 2; ++k)
        if (m_blocks[k].index == block) return m_blocks[k];
    const MarkerSeries series = m_stream->readFrames(block);
    ++m_reads;
    m_newest = 1 - m_newest;  // replace the older one
    Block& b = m_blocks[m_newest];
    b.index = block;
    b.t = series.t;
    b.p.clear();
    b.p.reserve(series.frames() * m_order.size());
    for (std::size_t f = 0; f < series.frames(); ++f)
        for (std::size_t k : m_order) {
            const Vec3 x = k < series.markers() ? Vec3(series.at(f, k)) : Vec3(Vec3::Constant(kNaN));
            b.p.push_back(x.allFinite() ? Vec3(m_R * x + m_p0) : Vec3::Constant(kNaN));
        }
    return b;
}

std::uint64_t ReplayMarkers::from(std::size_t b, std::size_t i) {
    for (; b < m_stream->rows().blockCount(); ++b, i = 0)
        if (i < load(b).t.size()) return handle(b, i);
    return kNone;
}

std::uint64_t ReplayMarkers::after(double t) {
    const std::size_t b = m_stream->rows().blockAt(t);
    const Block& block = load(b);
    const auto it = std::upper_bound(block.t.begin(), block.t.end(), t);
    return from(b, static_cast<std::size_t>(it - block.t.begin()));
}

std::uint64_t ReplayMarkers::atOrBefore(double t) {
    std::size_t b = m_stream->rows().blockAt(t);
    const Block& block = load(b);
    const auto i = static_cast<std::size_t>(std::upper_bound(block.t.begin(), block.t.end(), t) - block.t.begin());
    if (i > 0) return handle(b, i - 1);
    while (b-- > 0) {  // t before the block's frames: the newest frame of an earlier block
        const std::size_t n = load(b).t.size();
        if (n > 0) return handle(b, n - 1);
    }
    return kNone;
}

std::uint64_t ReplayMarkers::next(std::uint64_t h) { return from(blockOf(h), placeOf(h) + 1); }

double ReplayMarkers::t(std::uint64_t h) { return load(blockOf(h)).t.at(placeOf(h)); }

void ReplayMarkers::fill(std::uint64_t h, MarkerFrame& out) {
    const Block& b = load(blockOf(h));
    const std::size_t f = placeOf(h), n = m_order.size();
    out.t = b.t.at(f);
    out.sequence = static_cast<std::int64_t>(h);
    out.count = static_cast<int>(n);
    for (std::size_t k = 0; k < n; ++k) {
        out.p_W[k] = b.p[f * n + k];
        out.s[k] = kNaN;
    }
}

// ---------------------------------------------------------------------------------------------
// ReplayPlayer

ReplayPlayer::ReplayPlayer(session::Session& session)
    : m_session(&session), m_tubes(session.info().tubes()), m_wrench(session.wrench()) {
    const session::StreamReader& w = session.wrench();
    if (!w.indexComplete())
        throw session::SessionError(w.path() +
                                    ": its index does not cover the file (build the "
                                    "indexes first: Session::buildIndexes)");
    if (m_wrench.empty()) throw session::SessionError(w.path() + ": no wrench samples");
    m_seqColumn = w.column("seq");
    m_flagsColumn = w.column("flags");

    if (session::StreamReader* c = session.config()) {
        if (!c->indexComplete())
            throw session::SessionError(c->path() +
                                        ": its index does not cover the file (build "
                                        "the indexes first: Session::buildIndexes)");
        if (c->rowCount() > 0) {
            m_config.emplace(*c);
            m_configSeqColumn = c->column("seq");
            for (int i = 1; i <= m_tubes; ++i) {
                m_configColumns.push_back(c->column("alpha_" + std::to_string(i)));
                m_configColumns.push_back(c->column("beta_" + std::to_string(i)));
            }
        }
    }

    // Markers, a block at a time, in the correspondence's order, in W.
    if (session::MarkerStream* markers = session.markers()) {
        session::StreamReader& rows = markers->rows();
        if (!rows.indexComplete()) rows.extendIndex({}, false);
        for (const std::string& warning : rows.warnings()) m_notes.push_back(warning);
        MarkerReadReport report;
        if (markers->names().empty() && rows.blockCount() > 0) markers->readFrames(0, &report);
        for (const std::string& warning : report.warnings) m_notes.push_back(warning);
        const std::vector<std::string>& names = markers->names();
        const session::SessionInfo& info = session.info();
        const bool tracker = info.markerFrame == "tracker";
        if (tracker && !info.registration) {
            m_notes.push_back(markers->path() +
                              ": in the tracker frame and the session has no registration: "
                              "markers not replayed (register the session first)");
        } else if (rows.blockCount() > 0 && !names.empty()) {
            Correspondence correspondence;
            for (const session::MarkerCorrespondence& c : info.correspondence)
                correspondence.push_back({c.name, c.sFromTipM});
            std::vector<std::size_t> order(names.size());
            std::iota(order.begin(), order.end(), std::size_t{0});
            if (!correspondence.empty()) {
                const MarkerMatch match = matchMarkers(names, correspondence);
                const auto key = [&](std::size_t k) {
                    const int e = match.entryOf[k];
                    return e >= 0 ? static_cast<std::size_t>(e)
                                  : correspondence.size() + k;  // unmatched after, file order
                };
                std::stable_sort(order.begin(), order.end(),
                                 [&](std::size_t a, std::size_t b) { return key(a) < key(b); });
            }
            if (order.size() > static_cast<std::size_t>(kMaxMarkers)) {
                m_notes.push_back(markers->path() + ": " + std::to_string(order.size()) +
                                  " markers; the first " + std::to_string(kMaxMarkers) +
                                  " replayed");
                order.resize(static_cast<std::size_t>(kMaxMarkers));
            }
            for (std::size_t k : order) m_markerNames.push_back(names[k]);
            const Mat3 R = tracker ? info.registration->R_WT : Mat3::Identity();
            const Vec3 p0 = tracker ? info.registration->t_WT : Vec3::Zero();
            m_markers.emplace(*markers, std::move(order), R, p0);
        }
    } else if (!session.markersError().empty()) {
        m_notes.push_back(session.markersError());
    }

    // The nominal rate: session.json's, else the median step of the first block.
    m_nominalRateHz = session.info().estimator.sampleRateHz;
    if (!(m_nominalRateHz > 0)) {
        m_nominalRateHz = 0;
        std::vector<double> cells;
        const std::size_t n = w.readBlock(0, cells);
        std::vector<double> steps;
        for (std::size_t i = 1; i < n; ++i)
            steps.push_back(cells[i * w.columns()] - cells[(i - 1) * w.columns()]);
        if (!steps.empty()) {
            auto mid = steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2);
            std::nth_element(steps.begin(), mid, steps.end());
            if (*mid > 0) m_nominalRateHz = 1.0 / *mid;
        }
    }
    land(0);
    m_navigations = 0;  // the opening position is no navigation
}

WrenchSample ReplayPlayer::currentSample() const {
    ReplayItem item;
    fillWrench(item);
    return item.wrench;
}

bool ReplayPlayer::atEnd() const {
    return !m_currentDue && index() + 1 >= sampleCount();
}

void ReplayPlayer::fillWrench(ReplayItem& out) const {
    const double* c = m_wrench.cells();
    out.kind = ReplayItem::Kind::Wrench;
    out.t = c[0];
    out.resent = false;
    WrenchSample& s = out.wrench;
    s.t = c[0];
    s.hostNs = 0;
    s.raw_S.force = Vec3(c[1], c[2], c[3]);
    s.raw_S.moment = Vec3(c[4], c[5], c[6]);
    const double seq = m_seqColumn >= 0 ? c[m_seqColumn] : kNaN;
    s.sequence = std::isfinite(seq) ? static_cast<std::int64_t>(seq)
                                    : static_cast<std::int64_t>(m_wrench.row());
    const double flags = m_flagsColumn >= 0 ? c[m_flagsColumn] : kNaN;
    s.flags = std::isfinite(flags) ? static_cast<std::uint32_t>(flags) : 0u;
}

void ReplayPlayer::fillConfiguration(ReplayItem& out) const {
    const double* c = m_config->cells();
    out.kind = ReplayItem::Kind::Configuration;
    out.t = c[0];
    ConfigurationSample& s = out.configuration;
    s.t = c[0];
    s.hostNs = 0;
    s.q = Configuration::home(m_tubes);
    for (int i = 0; i < m_tubes; ++i) {
        const auto k = static_cast<std::size_t>(i);
        s.q.alpha[k] = c[m_configColumns[2 * k]];
        s.q.beta[k] = c[m_configColumns[2 * k + 1]];
    }
    const double seq = m_configSeqColumn >= 0 ? c[m_configSeqColumn] : kNaN;
    s.sequence = std::isfinite(seq) ? static_cast<std::int64_t>(seq)
                                    : static_cast<std::int64_t>(m_config->row());
}

void ReplayPlayer::markerFrame(std::size_t frame, MarkerFrame& out) {
    if (!m_markers) throw std::logic_error("ReplayPlayer::markerFrame: no markers");
    m_markers->fill(frame, out);
}

void ReplayPlayer::land(std::int64_t nowNs) {
    const double t = m_wrench.t();
    if (m_config) {
        m_resendConfig = m_config->seekAtOrBefore(t);
        if (!m_resendConfig) m_config->seekRow(0);
        m_configPending = !m_resendConfig;  // row 0, after t: emitted in the course of play
    }
    m_nextMarker = ReplayMarkers::kNone;
    m_resendMarkers.reset();
    if (m_markers) {
        m_nextMarker = m_markers->after(t);
        const std::uint64_t before = m_markers->atOrBefore(t);
        if (before != ReplayMarkers::kNone && t - m_markers->t(before) <= kMarkerHoldS)
            m_resendMarkers = before;
    }
    m_currentDue = true;
    ++m_navigations;
    if (m_playing) m_clock.anchor(nowNs, t);
}

void ReplayPlayer::seek(double t, std::int64_t nowNs) {
    m_wrench.seekTime(t);
    if (m_wrench.atEnd()) m_wrench.seekRow(sampleCount() - 1);
    land(nowNs);
}

void ReplayPlayer::seekIndex(std::uint64_t index, std::int64_t nowNs) {
    m_wrench.seekRow(std::min(index, sampleCount() - 1));
    land(nowNs);
}

bool ReplayPlayer::stepForward(std::int64_t nowNs) {
    if (index() + 1 >= sampleCount()) return false;
    m_playing = false;
    m_wrench.next();
    land(nowNs);
    return true;
}

bool ReplayPlayer::stepBack(std::int64_t nowNs) {
    if (index() == 0) return false;
    m_playing = false;
    m_wrench.prev();
    land(nowNs);
    return true;
}

void ReplayPlayer::jump(double seconds, std::int64_t nowNs) {
    if (!std::isfinite(seconds)) return;
    seek(time() + seconds, nowNs);
}

std::string ReplayPlayer::setLoop(double t0, double t1) {
    if (!(std::isfinite(t0) && std::isfinite(t1)))
        return "loop: the range must be finite, got " + number(t0) + ".." + number(t1);
    if (!(t1 > t0))
        return "loop: the end must be after the start, got " + number(t0) + ".." + number(t1) +
               " s";
    if (t0 > lastT() || t1 < firstT())
        return "loop: no sample in " + number(t0) + ".." + number(t1) + " s (the session spans " +
               number(firstT()) + ".." + number(lastT()) + " s)";
    // At least one sample in [t0, t1]: the first at or after t0 must be <= t1.
    ReplayCursor probe(m_session->wrench());
    probe.seekTime(t0);
    if (probe.atEnd() || probe.t() > t1)
        return "loop: no sample in " + number(t0) + ".." + number(t1) + " s";
    m_loop = true;
    m_loopFrom = t0;
    m_loopTo = t1;
    return {};
}

void ReplayPlayer::play(std::int64_t nowNs) {
    m_playing = true;
    m_clock.anchor(nowNs, time());
}

std::string ReplayPlayer::setSpeed(double speed, std::int64_t nowNs) {
    std::string reason = checkReplaySpeed(speed);
    if (!reason.empty()) return reason;
    if (m_playing) m_clock.anchor(nowNs, std::max(time(), m_clock.sessionTimeAt(nowNs)));
    m_clock.setSpeed(speed);
    return {};
}

bool ReplayPlayer::nextWrenchRow(std::uint64_t& row) const {
    row = index() + 1;
    if (row >= sampleCount()) return false;
    if (!m_loop) return true;
    // The next sample's t without moving the cursor: in the held block, or the next block's t0.
    const session::StreamReader& w = m_wrench.stream();
    const std::size_t b = m_wrench.heldBlock();
    const session::IndexBlock& blk = w.block(b);
    const double tNext =
        row < blk.firstRow + blk.rows ? m_wrench.cells()[m_wrench.columns()] : w.block(b + 1).t0;
    return tNext <= m_loopTo;
}

namespace {

/// The t of the row after the cursor's (it has one).
double tAfter(const ReplayCursor& c) {
    const session::StreamReader& s = c.stream();
    const std::size_t b = c.heldBlock();
    const session::IndexBlock& blk = s.block(b);
    return c.row() + 1 < blk.firstRow + blk.rows ? c.cells()[c.columns()] : s.block(b + 1).t0;
}

}  // namespace

std::int64_t ReplayPlayer::nextDueNs() {
    if (m_currentDue) return std::numeric_limits<std::int64_t>::min();
    if (!m_playing) return std::numeric_limits<std::int64_t>::max();
    std::uint64_t row = 0;
    if (!nextWrenchRow(row)) {
        if (!m_loop) return std::numeric_limits<std::int64_t>::min();  // the end: now
        // The wrap is due when the next sample would have been (the original spacing), or a
        // nominal period after the last one.
        const double tWrap = row < sampleCount()
                                 ? tAfter(m_wrench)
                                 : time() + (m_nominalRateHz > 0 ? 1.0 / m_nominalRateHz : 0.0);
        return m_clock.wallNsOf(tWrap);
    }
    double t = tAfter(m_wrench);
    if (m_configPending && m_config->t() <= t) t = m_config->t();
    if (m_nextMarker != ReplayMarkers::kNone && m_markers->t(m_nextMarker) < t) t = m_markers->t(m_nextMarker);
    return m_clock.wallNsOf(t);
}

bool ReplayPlayer::takeDue(std::int64_t nowNs, ReplayItem& out) {
    if (m_currentDue) {
        // A navigation's items: the configuration in force, the marker frame, the sample.
        if (m_resendConfig) {
            fillConfiguration(out);
            out.resent = true;
            m_resendConfig = false;
            m_configPending = m_config->next();
            return true;
        }
        if (m_resendMarkers) {
            out = ReplayItem{};
            out.kind = ReplayItem::Kind::Markers;
            out.markerFrame = *m_resendMarkers;
            out.t = m_markers->t(out.markerFrame);
            out.resent = true;
            m_resendMarkers.reset();
            return true;
        }
        fillWrench(out);
        out.resent = true;
        m_currentDue = false;
        return true;
    }
    if (!m_playing) return false;
    std::uint64_t row = 0;
    if (!nextWrenchRow(row)) {
        if (!m_loop) {  // the end: stay on the last sample, paused
            m_playing = false;
            return false;
        }
        if (nowNs < nextDueNs()) return false;
        ++m_wraps;
        m_wrench.seekTime(m_loopFrom);
        land(nowNs);
        return takeDue(nowNs, out);
    }
    const double tw = tAfter(m_wrench);
    // Side rows at or before the next sample first (configuration, then markers, on ties).
    const bool config = m_configPending && m_config->t() <= tw;
    const double tm = m_nextMarker != ReplayMarkers::kNone ? m_markers->t(m_nextMarker) : kNaN;
    const bool markers = tm <= tw;  // false for NaN (no more frames)
    if (config && (!markers || m_config->t() <= tm)) {
        if (nowNs < m_clock.wallNsOf(m_config->t())) return false;
        fillConfiguration(out);
        out.resent = false;
        m_configPending = m_config->next();
        return true;
    }
    if (markers) {
        if (nowNs < m_clock.wallNsOf(tm)) return false;
        out = ReplayItem{};
        out.kind = ReplayItem::Kind::Markers;
        out.markerFrame = m_nextMarker;
        out.t = tm;
        m_nextMarker = m_markers->next(m_nextMarker);
        return true;
    }
    if (nowNs < m_clock.wallNsOf(tw)) return false;
    m_wrench.next();
    fillWrench(out);
    return true;
}

}  // namespace ctr::devices
