// The session re-estimation engine (reestimate.h): a recorded session's raw wrench stream
// through the one per-sample pipeline (SamplePipeline), with the configuration in force and
// the recorded tares, on every core (ChunkPipeline).
#include "ctr/reestimate.h"

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "ctr/butterworth.h"
#include "ctr/chunk_pipeline.h"
#include "ctr/csv.h"
#include "ctr/markers.h"
#include "ctr/session.h"
#include "ctr/tare_rule.h"
#include "ctr/text.h"

namespace ctr::session {

namespace fs = std::filesystem;

namespace {

std::string join(const std::string& dir, const char* file) { return (fs::path(dir) / file).string(); }

/// The columns of wrench.csv the engine reads.
struct WrenchColumns {
    std::size_t t = 0;
    int flags = -1;
    std::array<std::size_t, 6> w{};
};

WrenchColumns wrenchColumns(const StreamReader& w) {
    WrenchColumns c;
    const int t = w.column("t");
    if (t < 0) throw SessionError(w.path() + ": no t column");
    c.t = static_cast<std::size_t>(t);
    c.flags = w.column("flags");
    const std::array<const char*, 6> names{"fx", "fy", "fz", "mx", "my", "mz"};
    for (std::size_t k = 0; k < 6; ++k) {
        const int i = w.column(names[k]);
        if (i < 0) throw SessionError(w.path() + ": no " + names[k] + " column");
        c.w[k] = static_cast<std::size_t>(i);
    }
    return c;
}

/// The filter's rate (ReestimateSettings::pipeline): given, else session.json's nominal rate,
/// else the median step of the wrench stream's first block.
double filterRate(Session& s, const ReestimateSettings& settings, const WrenchColumns& cols) {
    if (settings.pipeline.filter.sampleRateHz > 0) return settings.pipeline.filter.sampleRateHz;
    if (s.info().estimator.sampleRateHz > 0) return s.info().estimator.sampleRateHz;
    StreamReader& w = s.wrench();
    std::vector<double> cells, t;
    if (w.blockCount() > 0) w.readBlock(0, cells);
    for (std::size_t i = 0; (i + 1) * w.columns() <= cells.size(); ++i) t.push_back(cells[i * w.columns() + cols.t]);
    if (t.size() < 2) throw SessionError(w.path() + ": too few rows to measure the sample rate");
    return 1.0 / medianStep(t);
}

/// The robot a run uses: the session's, with the given sensor calibration.
Robot runRobot(const Session& s, const ReestimateSettings& settings) {
    Robot robot = s.info().robot;
    if (settings.sensor) robot.sensor = *settings.sensor;
    return robot;
}

/// The conditioning of one run, in sample order: the configuration in force, the recorded
/// tares at their times, calibration, gate and (Causal) the filter.
class Conditioner {
public:
    /// `filterInPipeline` false: the pipeline's filter is off (the zero-phase filter runs
    /// outside it).
    Conditioner(Session& s, const ReestimateSettings& settings, bool filterInPipeline)
        : m_cols(wrenchColumns(s.wrench())),
          m_configs(ConfigurationTrack::read(s)),
          m_options(pipelineOptions(s, settings, m_cols, filterInPipeline)),
          m_pipeline(runRobot(s, settings), m_options) {
        if (settings.recordedTares) m_tares = recordedTares(s.readEvents());
    }

    const WrenchColumns& columns() const { return m_cols; }
    const SamplePipelineOptions& options() const { return m_options; }
    SamplePipeline& pipeline() { return m_pipeline; }
    /// The rate the filter was designed for (0 when the filter is off).
    double rate() const { return m_rate; }

    /// One wrench row (cells of wrench.csv). restarted: a recorded tare was applied before
    /// this sample (the filter restarts from it).
    const ConditionedSample& row(const double* cells, const Configuration*& q, bool& restarted) noexcept {
        const double t = cells[m_cols.t];
        restarted = false;
        while (m_nextTare < m_tares.size() && tareInForce(m_tares[m_nextTare], t)) {
            m_pipeline.setTare(m_tares[m_nextTare++].tare_B);
            restarted = true;
        }
        q = &m_configs.at(t);
        const Wrench raw{Vec3(cells[m_cols.w[0]], cells[m_cols.w[1]], cells[m_cols.w[2]]),
                         Vec3(cells[m_cols.w[3]], cells[m_cols.w[4]], cells[m_cols.w[5]])};
        std::uint32_t flags = 0;
        if (m_cols.flags >= 0) {
            const double fl = cells[m_cols.flags];
            flags = std::isfinite(fl) && fl >= 0 ? static_cast<std::uint32_t>(fl) : 0u;
        }
        return m_pipeline.condition(raw, *q, flags);
    }

private:
    SamplePipelineOptions pipelineOptions(Session& s, const ReestimateSettings& settings, const WrenchColumns& cols,
                                          bool filterInPipeline) {
        SamplePipelineOptions po = settings.pipeline;
        po.calibrate = true;  // wrench.csv is the raw sensor frame
        if (po.filter.on) {
            m_rate = filterRate(s, settings, cols);
            po.filter.sampleRateHz = m_rate;
        }
        if (const std::string why = SamplePipeline::validate(po); !why.empty()) throw std::invalid_argument(why);
        if (!filterInPipeline) po.filter.on = false;
        return po;
    }

    WrenchColumns m_cols;
    ConfigurationTrack m_configs;
    double m_rate = 0;
    SamplePipelineOptions m_options;
    SamplePipeline m_pipeline;
    std::vector<RecordedTare> m_tares;
    std::size_t m_nextTare = 0;
};

void addReaderWarnings(const StreamReader& r, std::vector<std::string>& out) {
    out.insert(out.end(), r.warnings().begin(), r.warnings().end());
    if (r.badRows() > r.warnings().size())
        out.push_back(r.path() + ": " + std::to_string(r.badRows() - r.warnings().size()) + " more bad rows skipped");
}

}  // namespace

// ---- settings -----------------------------------------------------------------------------

SamplePipelineOptions pipelineOptionsOf(const EstimatorDescription& d) {
    SamplePipelineOptions po;
    if (d.model == "algorithm1")
        po.model = EstimatorModel::Algorithm1;
    else if (d.model == "cosserat")
        po.model = EstimatorModel::Cosserat;
    else if (d.model == "both")
        po.model = EstimatorModel::Both;
    else
        throw std::invalid_argument("unknown estimator model '" + d.model + "'");
    if (!parseScheme(d.scheme, po.estimator.scheme)) throw std::invalid_argument("unknown scheme '" + d.scheme + "'");
    po.estimator.linksPerSegment = d.links;
    po.estimator.gravity = d.gravity;
    po.filter.on = d.filterOn;
    po.filter.order = d.filterOrder;
    po.filter.cutoffHz = d.filterCutoffHz;
    po.filter.sampleRateHz = d.sampleRateHz;
    return po;
}

ReestimateSettings settingsOf(const Session& s) {
    ReestimateSettings r;
    try {
        r.pipeline = pipelineOptionsOf(s.info().estimator);
    } catch (const std::invalid_argument& e) {
        throw SessionError(join(s.dir(), kSessionJson) + ": estimator: " + e.what());
    }
    // One model per re-estimation: "both" (the live view's pair) re-estimates Algorithm 1.
    if (r.pipeline.model == EstimatorModel::Both) r.pipeline.model = EstimatorModel::Algorithm1;
    r.pipeline.calibrate = true;
    r.pipeline.filter.sampleRateHz = 0;  // resolved per run (ReestimateSettings::pipeline)
    return r;
}

// ---- configurations -----------------------------------------------------------------------

ConfigurationTrack ConfigurationTrack::read(Session& s) {
    StreamReader* r = s.config();
    if (!r) throw SessionError(join(s.dir(), kConfigCsv) + ": missing (re-estimation needs the configurations)");
    const int tubes = s.info().tubes();
    const int tCol = r->column("t");
    if (tCol < 0) throw SessionError(r->path() + ": no t column");
    std::vector<std::size_t> aCol, bCol;
    for (int i = 1; i <= tubes; ++i) {
        const int a = r->column("alpha_" + std::to_string(i)), b = r->column("beta_" + std::to_string(i));
        if (a < 0 || b < 0)
            throw SessionError(r->path() + ": no alpha_" + std::to_string(i) + " or beta_" + std::to_string(i) + " column");
        aCol.push_back(static_cast<std::size_t>(a));
        bCol.push_back(static_cast<std::size_t>(b));
    }
    ConfigurationTrack track;
    std::vector<double> cells;
    const std::size_t cols = r->columns();
    for (std::size_t blk = 0; blk < r->blockCount(); ++blk) {
        cells.clear();
        const std::size_t rows = r->readBlock(blk, cells);
        for (std::size_t i = 0; i < rows; ++i) {
            const double* row = cells.data() + i * cols;
            Configuration q;
            q.tubeCount = tubes;
            for (std::size_t k = 0; k < static_cast<std::size_t>(tubes); ++k) {
                q.alpha[k] = row[aCol[k]];
                q.beta[k] = row[bCol[k]];
            }
            track.m_t.push_back(row[tCol]);
            track.m_q.push_back(q);
        }
    }
    if (track.m_t.empty()) throw SessionError(r->path() + ": no configuration rows");
    return track;
}

const Configuration& ConfigurationTrack::at(double t) const {
    const auto it = std::upper_bound(m_t.begin(), m_t.end(), t);
    const auto i = static_cast<std::size_t>(it - m_t.begin());
    return m_q[i == 0 ? 0 : i - 1];
}

// ---- the model at query times (evaluate) --------------------------------------------------

std::size_t reestimateAt(Session& s, const ReestimateSettings& settings, const std::vector<double>& times,
                         const std::function<void(std::size_t, const Backbone*, const char*)>& at) {
    StreamReader& w = s.wrench();
    if (w.blockCount() == 0) throw SessionError(w.path() + ": no wrench rows");
    Conditioner cond(s, settings, true);
    SamplePipeline& pipeline = cond.pipeline();
    EstimatorWorkspace ws = pipeline.makeEstimatorWorkspace();
    std::optional<CosseratWorkspace> cws;
    const bool cosserat = pipeline.options().model == EstimatorModel::Cosserat;
    if (cosserat) cws.emplace(pipeline.makeCosseratWorkspace());
    Backbone cosseratBackbone;

    std::size_t samples = 0;
    // The newest conditioned sample so far.
    bool haveLast = false;
    const Configuration* lastQ = nullptr;
    Wrench lastFiltered;
    EstimateStatus lastStatus = EstimateStatus::Ok;
    std::size_t frame = 0;
    const auto evaluateFrame = [&](std::size_t f) {
        if (lastStatus != EstimateStatus::Ok) return at(f, nullptr, toString(lastStatus));
        if (cosserat) {
            const CosseratSolution& sol = pipeline.solveCosserat(*lastQ, lastFiltered, *cws);
            if (sol.converged && resampleCentreline(sol, 0.001, cosseratBackbone) > 0)
                return at(f, &cosseratBackbone, nullptr);
            return at(f, nullptr, toString(sol.status));
        }
        const EstimateResult e = pipeline.estimateAlgorithm1(*lastQ, lastFiltered, ws);
        if (e.ok()) return at(f, &ws.backbone, nullptr);
        at(f, nullptr, toString(e.status));
    };
    const char* const noSample = "no wrench sample yet";
    const auto frameDue = [&](double t) { return frame < times.size() && times[frame] < t; };
    const std::size_t cols = w.columns();
    std::vector<double> cells;
    cells.reserve(cols * kIndexBlockRows);
    for (std::size_t blk = 0; blk < w.blockCount() && frame < times.size(); ++blk) {
        cells.clear();
        const std::size_t rows = w.readBlock(blk, cells);
        for (std::size_t i = 0; i < rows; ++i) {
            const double* row = cells.data() + i * cols;
            const double t = row[cond.columns().t];
            // Frames before this sample take the previous one (the newest at or before them).
            for (; frameDue(t); ++frame) {
                if (haveLast)
                    evaluateFrame(frame);
                else
                    at(frame, nullptr, noSample);
            }
            bool restarted = false;
            const ConditionedSample& c = cond.row(row, lastQ, restarted);
            ++samples;
            haveLast = true;
            lastStatus = c.status;
            lastFiltered = c.filtered_B;
        }
    }
    // Times after the last sample: the last sample is the newest before them.
    for (; frame < times.size(); ++frame) {
        if (haveLast)
            evaluateFrame(frame);
        else
            at(frame, nullptr, noSample);
    }
    return samples;
}

// ---- evaluation against the markers ------------------------------------------------------

SessionEvaluation evaluateSession(Session& s, const ReestimateSettings& settings, const Correspondence& correspondence,
                                  const std::optional<Pose>& givenX_WT, const RunControl& control) {
    const auto start = std::chrono::steady_clock::now();
    const SessionInfo& info = s.info();
    checkCorrespondence(correspondence);
    SessionEvaluation ev;
    ev.correspondence = correspondence;
    ev.run.threads = 1;

    const std::string markersPath = join(s.dir(), kMarkersCsv);
    if (!s.markersError().empty()) throw SessionError(s.markersError());
    MarkerStream* markers = s.markers();
    if (!markers)
        throw SessionError(markersPath + ": missing (the evaluation needs tracked markers: 'ctrsense-cli import')");
    // The markers a block at a time (bounded memory), in two passes: the first learns every
    // marker (matched as over the whole file) and the frames' times, the second (in the
    // re-estimation's callback, in time order) reads each block again for the errors.
    StreamReader& markerRows = markers->rows();
    if (!markerRows.indexComplete()) markerRows.extendIndex({}, false);
    MarkerReadReport report;
    for (std::size_t b = 0; b < markerRows.blockCount(); ++b) {
        const MarkerSeries part = markers->readFrames(b, &report);
        for (const double t : part.t)
            if (t >= settings.fromT && t <= settings.toT) ev.t.push_back(t);
    }
    ev.run.warnings = report.warnings;
    if (report.skippedRows > report.warnings.size())
        ev.run.warnings.push_back(markersPath + ": " + std::to_string(report.skippedRows - report.warnings.size()) +
                                  " more rows skipped");
    // The index's own notes (a torn last line, rows outside any block), each line once.
    for (const std::string& w : markerRows.warnings()) {
        const std::size_t colon = w.find(':', markersPath.size() + 1);
        const std::string where = w.substr(0, colon == std::string::npos ? w.size() : colon + 1);
        if (std::none_of(report.warnings.begin(), report.warnings.end(),
                         [&](const std::string& r) { return r.compare(0, where.size(), where) == 0; }))
            ev.run.warnings.push_back(w);
    }
    Pose X_WT;
    if (givenX_WT) {
        X_WT = *givenX_WT;
    } else if (info.markerFrame == "tracker") {
        if (!info.registration)
            throw SessionError(join(s.dir(), kSessionJson) +
                               ": the markers are in the tracker frame but there is no registration "
                               "(run 'ctrsense-cli register')");
        X_WT = Pose{info.registration->t_WT, info.registration->R_WT};
    } else if (info.markerFrame != "world") {
        throw SessionError(join(s.dir(), kSessionJson) + ": markers frame " + quoteExcerpt(info.markerFrame) +
                           " is neither world nor tracker");
    }
    const MarkerMatch match = matchMarkers(markers->names(), correspondence);
    // The second pass's cursor: the block holding the frame at t, and the frame in it.
    MarkerSeries series;
    std::size_t block = ev.t.empty() ? 0 : markerRows.blockAt(ev.t.front()), frame = 0;
    bool loaded = false;
    const auto frameAt = [&](double t) {
        while (true) {
            if (!loaded) {
                if (block >= markerRows.blockCount())
                    throw SessionError(markersPath + ": changed during the evaluation");
                series = markers->readFrames(block);
                frame = 0;
                loaded = true;
            }
            while (frame < series.frames() && series.t[frame] < t) ++frame;
            if (frame < series.frames()) return frame;
            ++block;
            loaded = false;
        }
    };
    const std::size_t entries = correspondence.size();
    const int tip = tipEntry(correspondence);
    ev.errors_m.assign(ev.t.size() * entries, std::numeric_limits<double>::quiet_NaN());
    ev.frames.assign(ev.t.size(), frameError({}, tip));
    MarkerErrorAccumulator acc(correspondence);
    std::vector<double> errors;
    const std::size_t total = ev.t.size();
    std::size_t done = 0;
    struct Cancelled {};
    try {
    ev.run.samples = reestimateAt(s, settings, ev.t, [&](std::size_t i, const Backbone* b, const char* reason) {
        if (control.cancel && control.cancel->load(std::memory_order_relaxed)) throw Cancelled{};
        if (b) {
            markerErrors(info.robot.X_WB, *b, X_WT, correspondence, match, series, frameAt(ev.t[i]), errors);
            acc.add(errors);
            std::copy(errors.begin(), errors.end(), ev.errors_m.begin() + static_cast<std::ptrdiff_t>(i * entries));
            ev.frames[i] = frameError(errors, tip);
        } else {
            ++ev.framesWithoutEstimate;
            ++ev.noEstimate[reason];
        }
        ++done;
        if (control.progress && (done % 256 == 0 || done == total)) control.progress(done, total);
    });
    } catch (const Cancelled&) {
        ev.run.cancelled = true;
    }
    ev.summary = acc.summary();
    addReaderWarnings(s.wrench(), ev.run.warnings);
    ev.run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return ev;
}

// ---- every sample of a range, on every core ----------------------------------------------

namespace {

/// The zero-phase filter's edge transient at a chunk's end, relative (reestimate.h).
constexpr double kZeroPhaseTolerance = 1e-9;

/// Shortest text that reads back to the same double (as the session streams write numbers).
void appendShortest(std::string& out, double v) {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    out.append(buf, r.ptr);
}

/// One conditioned sample on its way to the model.
struct RunSample {
    double t = 0;
    const Configuration* q = nullptr;
    EstimateStatus status = EstimateStatus::Ok;
    Wrench filtered_B;  ///< Causal: the pipeline's output; ZeroPhase: the forward pass's
    bool restart = false;  ///< the forward filter restarted here (a tare): a record boundary
};

enum class Output { Estimates, Backbones };

constexpr std::size_t kEstimateCells = 20;  // estimateSetHeader()

struct Slot {
    std::size_t block = 0;
    bool flush = false;
    std::vector<double> cells;      ///< the wrench block's rows
    std::vector<RunSample> rows;    ///< [0, outRows) to estimate, then the zero-phase tail
    std::size_t outRows = 0;
    std::vector<Wrench> zeroPhase;  ///< per row, the backward pass's output
    std::vector<double> out;        ///< Estimates: outRows x kEstimateCells
    std::string text;               ///< Backbones; Estimates: out's rows as text
    std::vector<std::size_t> lineEnds;  ///< Estimates: where each row's text ends
    StatusCounts counts;
};

/// Per thread: the model's workspaces, the backward filter.
struct ThreadState {
    std::optional<EstimatorWorkspace> ws0, ws1;
    std::optional<CosseratWorkspace> cws;
    std::optional<WrenchFilter> backward;
    Backbone cosseratBackbone;
};

std::string rangeText(double fromT, double toT) {
    std::string r = "[";
    appendShortest(r, fromT);
    r += ", ";
    appendShortest(r, toT);
    return r + "] s";
}

/// Where the run's rows go (the Serial writing stage).
class Sink {
public:
    virtual ~Sink() = default;
    virtual void write(const Slot& slot) = 0;
};

ReestimateSummary runRange(Session& s, const ReestimateSettings& settings, const RunControl& control, Output kind,
                           Sink& sink) {
    const auto start = std::chrono::steady_clock::now();
    StreamReader& w = s.wrench();
    if (w.blockCount() == 0) throw SessionError(w.path() + ": no wrench rows");
    const double fromT = settings.fromT, toT = settings.toT;
    if (!(fromT <= toT)) throw SessionError("re-estimation: the range " + rangeText(fromT, toT) + " is empty (from after to)");
    const bool zeroPhase = settings.filterMode == FilterMode::ZeroPhase && settings.pipeline.filter.on;
    Conditioner cond(s, settings, !zeroPhase);
    const WrenchColumns& wc = cond.columns();
    const std::size_t cols = w.columns();

    // The range's samples, exactly: whole blocks from the index, the blocks at its ends read.
    std::size_t total = 0;
    {
        std::vector<double> cells;
        for (std::size_t b = 0; b < w.blockCount(); ++b) {
            const IndexBlock& blk = w.block(b);
            if (blk.t1 < fromT) continue;
            if (blk.t0 > toT) break;
            if (blk.t0 >= fromT && blk.t1 <= toT) {
                total += blk.rows;
                continue;
            }
            cells.clear();
            const std::size_t rows = w.readBlock(b, cells);
            for (std::size_t i = 0; i < rows; ++i) {
                const double t = cells[i * cols + wc.t];
                if (t >= fromT && t <= toT) ++total;
            }
        }
    }
    if (total == 0)
        throw SessionError(w.path() + ": no wrench sample in " + rangeText(fromT, toT) + " (the stream has " +
                           rangeText(w.firstT(), w.lastT()) + ")");

    // Zero phase: the forward pass runs here, in order (exact, from the session's start); the
    // backward pass per chunk, from `overlap` samples past the chunk's last one (or the end
    // of the data), so that its start transient has decayed below kZeroPhaseTolerance there.
    std::optional<ButterworthDesign> design;
    std::optional<WrenchFilter> forward;
    std::size_t overlap = 0;
    if (zeroPhase) {
        const PipelineFilter& f = settings.pipeline.filter;
        design.emplace(f.order, f.cutoffHz, cond.rate());
        forward.emplace(*design);
        overlap = design->settlingSamples(kZeroPhaseTolerance);
    }

    const int threads = settings.threads > 0 ? settings.threads : hardwareThreads();
    const ChunkPipeline chunks(threads, threads + 2);
    std::vector<Slot> slots(static_cast<std::size_t>(chunks.slotCount()));
    std::vector<ThreadState> perThread(static_cast<std::size_t>(threads));
    SamplePipeline& pipeline = cond.pipeline();
    const bool cosserat = pipeline.options().model == EstimatorModel::Cosserat;
    const std::vector<ColumnKind> kinds = columnKinds(estimateSetHeader());

    ReestimateSummary summary;
    summary.threads = threads;
    // Source: every block from the session's start (the conditioning is warm at fromT) to
    // the one past toT that completes the zero-phase tail, then one flush chunk.
    std::size_t nextBlock = 0, rowsAfter = 0;
    bool flushed = false;
    const ChunkPipeline::Source source = [&](std::size_t, std::size_t slot, int) {
        if (control.cancel && control.cancel->load(std::memory_order_relaxed)) {
            summary.cancelled = true;
            return false;
        }
        if (flushed) return false;
        Slot& c = slots[slot];
        if (nextBlock < w.blockCount()) {
            const IndexBlock& blk = w.block(nextBlock);
            if (!(blk.t0 > toT && rowsAfter >= overlap)) {
                if (blk.t0 > toT) rowsAfter += blk.rows;
                c.block = nextBlock++;
                c.flush = false;
                return true;
            }
        }
        c.flush = true;
        flushed = true;
        return true;
    };
    const auto read = [&](std::size_t, std::size_t slot, int) {
        Slot& c = slots[slot];
        c.cells.clear();
        if (!c.flush) w.readBlock(c.block, c.cells);
    };
    // Conditioning (Serial): calibration, tares, gate, filter (Causal) or the forward pass.
    std::deque<RunSample> pending;  // in range (then the zero-phase tail), not yet handed on
    std::size_t kept = 0;           // of them past toT
    const auto condition = [&](std::size_t, std::size_t slot, int) {
        Slot& c = slots[slot];
        const std::size_t rows = c.cells.size() / cols;
        for (std::size_t i = 0; i < rows; ++i) {
            const double* row = c.cells.data() + i * cols;
            RunSample r;
            r.t = row[wc.t];
            const ConditionedSample& cs = cond.row(row, r.q, r.restart);
            r.status = cs.status;
            r.filtered_B = cs.filtered_B;
            if (forward) {
                if (r.restart) forward->reset();
                // Non-finite only before any accepted sample (nothing held): not filtered.
                if (r.filtered_B.allFinite()) r.filtered_B = Wrench::fromVec6(forward->process(r.filtered_B.toVec6()));
            }
            if (r.t < fromT) continue;
            if (r.t > toT) {
                if (kept >= overlap) continue;
                ++kept;
            }
            pending.push_back(r);
        }
        // Hand on the in-range samples that have `overlap` samples after them (all at the end).
        std::size_t inRange = 0;
        for (const RunSample& r : pending) {
            if (r.t > toT) break;
            ++inRange;
        }
        const std::size_t ready = c.flush ? inRange : std::min(inRange, pending.size() > overlap ? pending.size() - overlap : 0);
        c.outRows = ready;
        c.rows.assign(pending.begin(), pending.end());
        if (!forward) c.rows.resize(ready);
        pending.erase(pending.begin(), pending.begin() + static_cast<std::ptrdiff_t>(ready));
    };
    // The model and the formatting (Parallel), each thread with its own workspaces.
    const auto estimateChunk = [&](std::size_t, std::size_t slot, int thread) {
        Slot& c = slots[slot];
        ThreadState& ts = perThread[static_cast<std::size_t>(thread)];
        c.counts = StatusCounts{};
        c.out.clear();
        c.text.clear();
        if (c.outRows == 0) return;
        if (forward) {
            // The backward pass, from the tail's end; a record boundary (a restart of the
            // forward pass) restarts it too.
            if (!ts.backward) ts.backward.emplace(*design);
            ts.backward->reset();
            c.zeroPhase.resize(c.rows.size());
            for (std::size_t j = c.rows.size(); j-- > 0;) {
                if (j + 1 < c.rows.size() && c.rows[j + 1].restart) ts.backward->reset();
                const Wrench& x = c.rows[j].filtered_B;
                c.zeroPhase[j] = x.allFinite() ? Wrench::fromVec6(ts.backward->process(x.toVec6())) : x;
            }
        }
        if (!ts.ws0) ts.ws0.emplace(pipeline.makeEstimatorWorkspace());
        if (!ts.ws1) ts.ws1.emplace(pipeline.makeEstimatorWorkspace());
        if (cosserat) {
            if (!ts.cws) ts.cws.emplace(pipeline.makeCosseratWorkspace());
            ts.cws->clearWarmStart();  // cold at each chunk's first sample: any thread count
        }
        const auto input = [&](std::size_t i) -> const Wrench& { return forward ? c.zeroPhase[i] : c.rows[i].filtered_B; };
        if (kind == Output::Estimates) c.out.resize(c.outRows * kEstimateCells);
        // One sample's output: its status and, when ok, its backbone (Backbones) or tip.
        const auto emit = [&](std::size_t i, EstimateStatus status, const Backbone* b, const Pose* tip) {
            const RunSample& r = c.rows[i];
            c.counts.add(status);
            if (kind == Output::Estimates) {
                double* o = c.out.data() + i * kEstimateCells;
                const double nan = std::numeric_limits<double>::quiet_NaN();
                o[0] = r.t;
                for (int k = 0; k < 3; ++k) o[1 + k] = tip ? tip->p[k] : nan;
                for (int a = 0; a < 3; ++a)
                    for (int bb = 0; bb < 3; ++bb) o[4 + 3 * a + bb] = tip ? tip->R(a, bb) : nan;
                o[13] = static_cast<double>(static_cast<int>(status));
                const Vec6 f = input(i).toVec6();
                for (int k = 0; k < 6; ++k) o[14 + k] = f[k];
                return;  // formatted below, in row order
            }
            if (!b) return;  // Backbones: only samples with an estimate
            for (int j = 0; j < b->count; ++j) {
                appendShortest(c.text, r.t);
                c.text += ',';
                c.text += std::to_string(j);
                c.text += ',';
                appendShortest(c.text, b->s[static_cast<std::size_t>(j)]);
                for (int k = 0; k < 3; ++k) {
                    c.text += ',';
                    appendShortest(c.text, b->p_B[static_cast<std::size_t>(j)][k]);
                }
                c.text += '\n';
            }
        };
        for (std::size_t i = 0; i < c.outRows; ++i) {
            const RunSample& r = c.rows[i];
            if (r.status != EstimateStatus::Ok) {
                emit(i, r.status, nullptr, nullptr);
            } else if (cosserat) {
                const CosseratSolution& sol = pipeline.solveCosserat(*r.q, input(i), *ts.cws);
                const EstimateStatus st = toEstimateStatus(sol.status);
                const bool ok = st == EstimateStatus::Ok;
                const bool haveBackbone = ok && kind == Output::Backbones && resampleCentreline(sol, 0.001, ts.cosseratBackbone) > 0;
                emit(i, st, haveBackbone ? &ts.cosseratBackbone : nullptr, ok ? &sol.tipPose_B : nullptr);
            } else if (i + 1 < c.outRows && c.rows[i + 1].status == EstimateStatus::Ok) {
                // Two at a time (estimatePair: bit for bit the single estimates, in about the
                // time of one); pairs start at each chunk's first sample, whatever the threads.
                const std::array<EstimateResult, 2> e = pipeline.estimateAlgorithm1Pair(
                    *r.q, input(i), *ts.ws0, *c.rows[i + 1].q, input(i + 1), *ts.ws1);
                for (std::size_t a = 0; a < 2; ++a) {
                    const Backbone& b = a == 0 ? ts.ws0->backbone : ts.ws1->backbone;
                    const Pose tip = e[a].ok() ? b.tip_B() : Pose{};
                    emit(i + a, e[a].status, e[a].ok() ? &b : nullptr, e[a].ok() ? &tip : nullptr);
                }
                ++i;
            } else {
                const EstimateResult e = pipeline.estimateAlgorithm1(*r.q, input(i), *ts.ws0);
                const Pose tip = e.ok() ? ts.ws0->backbone.tip_B() : Pose{};
                emit(i, e.status, e.ok() ? &ts.ws0->backbone : nullptr, e.ok() ? &tip : nullptr);
            }
        }
        if (kind == Output::Estimates) {
            // The text too (StreamWriter's own formatting, formatRow), here on any thread: the
            // writing stage only copies it.
            c.lineEnds.resize(c.outRows);
            for (std::size_t i = 0; i < c.outRows; ++i) {
                formatRow(c.text, kinds, c.out.data() + i * kEstimateCells);
                c.lineEnds[i] = c.text.size();
            }
        }
    };
    std::size_t done = 0;
    const auto write = [&](std::size_t, std::size_t slot, int) {
        Slot& c = slots[slot];
        if (c.outRows == 0) return;
        sink.write(c);
        for (int i = 0; i < kEstimateStatusCount; ++i) {
            const auto st = static_cast<EstimateStatus>(i);
            summary.counts.add(st, c.counts[st]);
        }
        done += c.outRows;
        if (control.progress) control.progress(done, total);
    };
    using Order = ChunkPipeline::Order;
    chunks.run(source, {{Order::Parallel, read},
                        {Order::Serial, condition},
                        {Order::Parallel, estimateChunk},
                        {Order::Serial, write}});
    summary.samples = done;
    addReaderWarnings(w, summary.warnings);
    summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return summary;
}

/// A file written under a temporary name and renamed when complete; removed (with its index)
/// unless committed.
class TemporaryOutput {
public:
    explicit TemporaryOutput(std::string path) : m_path(std::move(path)), m_tmp(m_path + ".partial") {
        std::error_code ec;
        fs::remove(m_tmp, ec);  // a run killed before
        fs::remove(m_tmp + ".index", ec);
    }
    ~TemporaryOutput() {
        if (m_committed) return;
        std::error_code ec;
        fs::remove(m_tmp, ec);
        fs::remove(m_tmp + ".index", ec);
    }
    const std::string& tmp() const { return m_tmp; }
    /// Renames the index (if any) first, then the file: a crash between leaves a file whose
    /// index the reader finds stale and rebuilds.
    void commit(bool indexed) {
        std::error_code ec;
        if (indexed) {
            fs::rename(m_tmp + ".index", m_path + ".index", ec);
            if (ec) throw SessionError(m_path + ".index: cannot be written: " + ec.message());
        } else {
            fs::remove(m_path + ".index", ec);  // an older estimate set's, stale now
        }
        fs::rename(m_tmp, m_path, ec);
        if (ec) throw SessionError(m_path + ": cannot be written: " + ec.message());
        m_committed = true;
    }

private:
    std::string m_path, m_tmp;
    bool m_committed = false;
};

class EstimateSink final : public Sink {
public:
    explicit EstimateSink(const std::string& path) : m_writer(path, estimateSetHeader(), true) {}
    void write(const Slot& c) override {
        const std::string_view text = c.text;
        std::size_t begin = 0;
        for (std::size_t i = 0; i < c.outRows; ++i) {
            m_writer.appendFormatted(text.substr(begin, c.lineEnds[i] - begin), c.out.data() + i * kEstimateCells);
            begin = c.lineEnds[i];
        }
        if (m_writer.failed()) throw SessionError(m_writer.error());
    }
    void close() {
        if (!m_writer.close()) throw SessionError(m_writer.error());
    }

private:
    StreamWriter m_writer;
};

class TextSink final : public Sink {
public:
    TextSink(const std::string& path, const std::string& header) : m_path(path), m_file(std::fopen(path.c_str(), "wb")) {
        if (!m_file) throw SessionError(path + ": cannot be written: " + std::generic_category().message(errno));
        put(header);
    }
    ~TextSink() override {
        if (m_file) std::fclose(m_file);
    }
    void write(const Slot& c) override { put(c.text); }
    void close() {
        std::FILE* f = m_file;
        m_file = nullptr;
        if (std::fclose(f) != 0) throw SessionError(m_path + ": cannot be written: " + std::generic_category().message(errno));
    }

private:
    void put(const std::string& text) {
        if (std::fwrite(text.data(), 1, text.size(), m_file) != text.size())
            throw SessionError(m_path + ": cannot be written: " + std::generic_category().message(errno));
    }
    std::string m_path;
    std::FILE* m_file;
};

}  // namespace

// ---- the conditioned wrench of a range (issue 12: plot export) -----------------------------

std::size_t conditionRange(Session& s, const ReestimateSettings& settings,
                           const std::function<void(double, const ConditionedSample&)>& each, Warmup warmup) {
    StreamReader& w = s.wrench();
    if (w.blockCount() == 0) throw SessionError(w.path() + ": no wrench rows");
    const double fromT = settings.fromT, toT = settings.toT;
    if (!(fromT <= toT))
        throw SessionError(w.path() + ": the range " + rangeText(fromT, toT) + " is empty (from after to)");
    Conditioner cond(s, settings, true);
    const std::size_t cols = w.columns();
    const std::size_t tCol = cond.columns().t;
    std::size_t firstBlock = 0;
    if (warmup == Warmup::Settled && std::isfinite(fromT)) {
        std::size_t rows = static_cast<std::size_t>(cond.options().gate.window);
        if (cond.options().filter.on) {
            const PipelineFilter& f = cond.options().filter;
            rows = std::max(rows, ButterworthDesign(f.order, f.cutoffHz, cond.rate()).settlingSamples(1e-9));
        }
        // Whole blocks before the one that holds fromT, until they hold `rows` rows.
        firstBlock = w.blockAt(fromT);
        std::uint64_t have = 0;
        while (firstBlock > 0 && have < rows) have += w.block(--firstBlock).rows;
    }
    std::size_t samples = 0;
    std::vector<double> cells;
    cells.reserve(cols * kIndexBlockRows);
    for (std::size_t b = firstBlock; b < w.blockCount(); ++b) {
        if (w.block(b).t0 > toT) break;
        cells.clear();
        const std::size_t rows = w.readBlock(b, cells);
        for (std::size_t i = 0; i < rows; ++i) {
            const double* row = cells.data() + i * cols;
            const double t = row[tCol];
            if (t > toT) break;
            const Configuration* q = nullptr;
            bool restarted = false;
            const ConditionedSample& c = cond.row(row, q, restarted);
            if (t < fromT) continue;
            each(t, c);
            ++samples;
        }
    }
    if (samples == 0)
        throw SessionError(w.path() + ": no wrench sample in " + rangeText(fromT, toT) + " (the stream has " +
                           rangeText(w.firstT(), w.lastT()) + ")");
    return samples;
}

std::vector<std::string> estimateSetHeader() {
    std::vector<std::string> h = estimatesHeader();
    for (const char* c : {"ffx", "ffy", "ffz", "fmx", "fmy", "fmz"}) h.emplace_back(c);
    return h;
}

ReestimateSummary writeEstimates(Session& s, const ReestimateSettings& settings, const std::string& path,
                                 const RunControl& control) {
    TemporaryOutput out(path);
    ReestimateSummary summary;
    {
        EstimateSink sink(out.tmp());
        summary = runRange(s, settings, control, Output::Estimates, sink);
        if (summary.cancelled) return summary;  // out removes the partial file
        sink.close();
    }
    out.commit(true);
    return summary;
}

ReestimateSummary writeBackbones(Session& s, const ReestimateSettings& settings, const std::string& path,
                                 const RunControl& control) {
    TemporaryOutput out(path);
    ReestimateSummary summary;
    {
        TextSink sink(out.tmp(), "t,joint,s,x,y,z\n");
        summary = runRange(s, settings, control, Output::Backbones, sink);
        if (summary.cancelled) return summary;
        sink.close();
    }
    out.commit(false);
    return summary;
}

// ---- an estimate set, opened for random access ---------------------------------------------

struct EstimateSet::Impl {
    Impl(Session& s, const std::string& path, const ReestimateSettings& settings)
        : reader(path), configs(ConfigurationTrack::read(s)), pipeline(runRobot(s, settings), modelOnly(settings)),
          ws(pipeline.makeEstimatorWorkspace()) {
        if (reader.header() != estimateSetHeader())
            throw SessionError(path + ": not an estimate set (its columns are not " + std::to_string(kEstimateCells) +
                               " of writeEstimates')");
        if (!reader.indexComplete()) reader.extendIndex({}, false);
        if (pipeline.options().model == EstimatorModel::Cosserat) cws.emplace(pipeline.makeCosseratWorkspace());
    }
    static SamplePipelineOptions modelOnly(const ReestimateSettings& settings) {
        SamplePipelineOptions po = settings.pipeline;
        po.filter.on = false;  // the rows hold the filtered wrench: only the model runs here
        if (po.model == EstimatorModel::Both) po.model = EstimatorModel::Algorithm1;
        return po;
    }
    StreamReader reader;
    ConfigurationTrack configs;
    SamplePipeline pipeline;
    EstimatorWorkspace ws;
    std::optional<CosseratWorkspace> cws;
    std::size_t cachedBlock = static_cast<std::size_t>(-1);
    std::vector<double> cells;
};

EstimateSet::EstimateSet(Session& s, const std::string& path, const ReestimateSettings& settings)
    : m(std::make_unique<Impl>(s, path, settings)) {}

EstimateSet::~EstimateSet() = default;

bool EstimateSet::backboneAt(double t, Backbone& out, EstimateStatus& status, double& sampleT) {
    StreamReader& r = m->reader;
    if (r.blockCount() == 0 || !(t >= r.firstT())) return false;
    const std::size_t b = r.blockAt(t);
    if (b != m->cachedBlock) {
        m->cells.clear();
        r.readBlock(b, m->cells);
        m->cachedBlock = b;
    }
    const std::size_t cols = r.columns(), rows = m->cells.size() / cols;
    std::size_t i = rows;  // the last row with t_row <= t
    while (i > 0 && m->cells[(i - 1) * cols] > t) --i;
    if (i == 0) return false;
    const double* row = m->cells.data() + (i - 1) * cols;
    sampleT = row[0];
    status = static_cast<EstimateStatus>(static_cast<int>(row[13]));
    out.count = 0;
    if (status != EstimateStatus::Ok) return false;
    const Wrench w_B{Vec3(row[14], row[15], row[16]), Vec3(row[17], row[18], row[19])};
    const Configuration& q = m->configs.at(sampleT);
    if (m->cws) {
        m->cws->clearWarmStart();  // the same answer whatever was asked before
        const CosseratSolution& sol = m->pipeline.solveCosserat(q, w_B, *m->cws);
        status = toEstimateStatus(sol.status);
        return status == EstimateStatus::Ok && resampleCentreline(sol, 0.001, out) > 0;
    }
    const EstimateResult e = m->pipeline.estimateAlgorithm1(q, w_B, m->ws);
    status = e.status;
    if (!e.ok()) return false;
    out = m->ws.backbone;
    return true;
}

}  // namespace ctr::session
