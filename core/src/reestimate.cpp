// The session re-estimation engine (reestimate.h): a recorded session's raw wrench stream
// through the one per-sample pipeline (SamplePipeline), with the configuration in force and
// the recorded tares, on every core (ChunkPipeline).
#include "ctr/reestimate.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#include "ctr/butterworth.h"
#include "ctr/chunk_pipeline.h"
#include "ctr/csv.h"
#include "ctr/markers.h"
#include "ctr/session.h"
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
        while (m_nextTare < m_tares.size() && m_tares[m_nextTare].t <= t) {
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
    std::error_code ec;
    if (!fs::exists(markersPath, ec))
        throw SessionError(markersPath + ": missing (the evaluation needs tracked markers: 'ctrsense-cli import')");
    MarkerReadOptions mo;
    mo.tolerant = true;
    MarkerReadReport report;
    const MarkerSeries series = readMarkerCsv(markersPath, mo, &report);
    ev.run.warnings = report.warnings;
    if (report.skippedRows > report.warnings.size())
        ev.run.warnings.push_back(markersPath + ": " + std::to_string(report.skippedRows - report.warnings.size()) +
                                  " more rows skipped");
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
    const MarkerMatch match = matchMarkers(series.names, correspondence);
    const std::size_t first = series.frameAtOrAfter(settings.fromT);
    for (std::size_t f = first; f < series.frames() && series.t[f] <= settings.toT; ++f) ev.t.push_back(series.t[f]);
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
            markerErrors(info.robot.X_WB, *b, X_WT, correspondence, match, series, first + i, errors);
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

}  // namespace ctr::session
