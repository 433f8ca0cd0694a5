#include "export/session_estimate.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <vector>

#include "ctr/butterworth.h"
#include "ctr/cosserat.h"
#include "ctr/csv.h"
#include "ctr/sample_pipeline.h"
#include "ctr/session.h"
#include "ctr/session_stream.h"
#include "ctr/tare_rule.h"

namespace ctr::ui {

namespace {

int requireColumn(const session::StreamReader& r, const std::string& name) {
    const int c = r.column(name);
    if (c < 0) throw session::SessionError(r.path() + ": no " + name + " column");
    return c;
}

/// The filter's rate as the re-estimation engine resolves it (reestimate.h,
/// ReestimateSettings::pipeline): given, else session.json's nominal rate, else the median step
/// of the wrench stream's first block.
double filterRate(session::Session& s, const SamplePipelineOptions& po, std::size_t tCol) {
    if (po.filter.sampleRateHz > 0) return po.filter.sampleRateHz;
    if (s.info().estimator.sampleRateHz > 0) return s.info().estimator.sampleRateHz;
    session::StreamReader& w = s.wrench();
    std::vector<double> cells, t;
    w.readBlock(0, cells);
    for (std::size_t i = 0; (i + 1) * w.columns() <= cells.size(); ++i) t.push_back(cells[i * w.columns() + tCol]);
    if (t.size() < 2) throw session::SessionError(w.path() + ": too few rows to measure the sample rate");
    return 1.0 / medianStep(t);
}

}  // namespace

Snapshot SessionEstimate::snapshot() const {
    Snapshot s;
    s.sequence = static_cast<std::int64_t>(firstRow + conditioned) - 1;
    s.t = std::isfinite(sampleT) ? sampleT : t;
    s.q = q;
    s.filtered_B = filtered_B;
    s.status = status;
    if (ok) s.estimate = backbone_B;
    return s;
}

std::size_t warmupSamples(const SamplePipelineOptions& options, double rateHz) {
    std::size_t n = static_cast<std::size_t>(std::max(options.gate.window, options.gate.minimumHistory));
    if (options.filter.on && rateHz > 0)
        n = std::max(n, ButterworthDesign(options.filter.order, options.filter.cutoffHz, rateHz)
                            .settlingSamples(kWarmupTolerance));
    return n + 1;
}

SessionEstimate estimateAtSessionTime(session::Session& s, double t,
                                      const session::ReestimateSettings& settings,
                                      std::optional<std::size_t> warmup) {
    if (!std::isfinite(t)) throw std::invalid_argument("time: not a finite number");
    session::StreamReader& w = s.wrench();
    if (w.blockCount() == 0) throw session::SessionError(w.path() + ": no wrench rows");
    const std::size_t tCol = static_cast<std::size_t>(requireColumn(w, "t"));
    const int flagsCol = w.column("flags");
    std::array<std::size_t, 6> wCol{};
    const std::array<const char*, 6> names{"fx", "fy", "fz", "mx", "my", "mz"};
    for (std::size_t k = 0; k < 6; ++k) wCol[k] = static_cast<std::size_t>(requireColumn(w, names[k]));
    const session::ConfigurationTrack configs = session::ConfigurationTrack::read(s);

    SamplePipelineOptions po = settings.pipeline;
    po.calibrate = true;  // wrench.csv is the raw sensor frame
    double rate = 0;
    if (po.filter.on) po.filter.sampleRateHz = rate = filterRate(s, po, tCol);
    if (const std::string why = SamplePipeline::validate(po); !why.empty()) throw std::invalid_argument(why);
    Robot robot = s.info().robot;
    if (settings.sensor) robot.sensor = *settings.sensor;
    SamplePipeline pipeline(robot, po);

    // The first block to condition: warmup samples before the block that holds t.
    // Counted from the first row of t's block (rows of it before t are extra warm-up).
    const std::size_t need = warmup ? *warmup : warmupSamples(po, rate);
    std::size_t first = w.blockAt(t);
    const std::uint64_t tRow = w.block(first).firstRow;
    const std::uint64_t target = tRow > need ? tRow - need : 0;
    while (first > 0 && w.block(first).firstRow > target) --first;

    SessionEstimate out;
    out.t = t;
    out.firstRow = static_cast<std::size_t>(w.block(first).firstRow);
    std::vector<session::RecordedTare> tares;
    if (settings.recordedTares) tares = session::recordedTares(s.readEvents());
    std::size_t nextTare = 0;
    // The tare in force at the first sample conditioned, as if applied before it.
    const double firstT = w.block(first).t0;
    while (nextTare < tares.size() && tareInForce(tares[nextTare], firstT)) ++nextTare;
    if (nextTare > 0) pipeline.setTare(tares[nextTare - 1].tare_B);

    bool have = false;
    EstimateStatus lastStatus = EstimateStatus::Ok;
    const Configuration* lastQ = nullptr;
    std::vector<double> cells;
    const std::size_t cols = w.columns();
    bool done = false;
    for (std::size_t blk = first; blk < w.blockCount() && !done; ++blk) {
        cells.clear();
        const std::size_t rows = w.readBlock(blk, cells);
        for (std::size_t i = 0; i < rows; ++i) {
            const double* row = cells.data() + i * cols;
            const double ts = row[tCol];
            if (ts > t) {
                done = true;
                break;
            }
            // The one rule of when a recorded tare applies (tare_rule.h), as the engine does.
            while (nextTare < tares.size() && tareInForce(tares[nextTare], ts))
                pipeline.setTare(tares[nextTare++].tare_B);
            const Configuration& q = configs.at(ts);
            const Wrench raw{Vec3(row[wCol[0]], row[wCol[1]], row[wCol[2]]),
                             Vec3(row[wCol[3]], row[wCol[4]], row[wCol[5]])};
            std::uint32_t flags = 0;
            if (flagsCol >= 0) {
                const double fl = row[static_cast<std::size_t>(flagsCol)];
                flags = std::isfinite(fl) && fl >= 0 ? static_cast<std::uint32_t>(fl) : 0u;
            }
            const ConditionedSample& c = pipeline.condition(raw, q, flags);
            ++out.conditioned;
            have = true;
            lastStatus = c.status;
            lastQ = &q;
            out.filtered_B = c.filtered_B;
            out.sampleT = ts;
        }
    }
    if (!have) {
        out.status = EstimateStatus::Stale;
        out.why = "no wrench sample yet";
        return out;
    }
    out.q = *lastQ;
    out.status = lastStatus;
    if (lastStatus != EstimateStatus::Ok) {
        out.why = toString(lastStatus);
        return out;
    }
    if (po.model == EstimatorModel::Cosserat) {
        CosseratWorkspace cws = pipeline.makeCosseratWorkspace();
        const CosseratSolution& sol = pipeline.solveCosserat(out.q, out.filtered_B, cws);
        out.ok = sol.converged && resampleCentreline(sol, 0.001, out.backbone_B) > 0;
        if (!out.ok) {
            out.status = EstimateStatus::NotConverged;
            out.why = toString(sol.status);
        }
        return out;
    }
    EstimatorWorkspace ws = pipeline.makeEstimatorWorkspace();
    const EstimateResult e = pipeline.estimateAlgorithm1(out.q, out.filtered_B, ws);
    out.ok = e.ok();
    out.status = e.status;
    if (out.ok)
        out.backbone_B = ws.backbone;
    else
        out.why = toString(e.status);
    return out;
}

}  // namespace ctr::ui
