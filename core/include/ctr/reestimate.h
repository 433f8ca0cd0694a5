#pragma once
/// Re-estimation of a recorded session (issue 11): the session's raw wrench stream through the
/// one per-sample pipeline (SamplePipeline: calibration, tare, flags, gate, filter, model) with
/// the configuration in force from config.csv, on every core (ChunkPipeline: conditioning is
/// one Serial stage, the model a Parallel one, so N threads give the same bytes as one), with
/// progress and cancel. One engine serves every consumer: `ctrsense-cli evaluate`, `reestimate`,
/// `export-backbone`, `study table5`, the GUI's re-estimate dialog and its comparison of two
/// estimates.
///
/// The API below is the contract between the engine (core/src/reestimate.cpp) and its
/// consumers; see docs/session-format.md "Re-estimates" for the files.

#include <atomic>
#include <cstddef>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "ctr/marker_metrics.h"
#include "ctr/registration.h"
#include "ctr/robot.h"
#include "ctr/sample_pipeline.h"
#include "ctr/status.h"

namespace ctr::session {

class Session;
struct EstimatorDescription;

/// How the wrench is filtered before the model.
enum class FilterMode {
    Causal,     ///< the live pipeline's Butterworth low-pass (what the operator saw)
    ZeroPhase,  ///< forward-backward (filtfilt) over the range: no lag; offline only
};

/// What a re-estimation runs. settingsOf() gives the session's own; a consumer changes fields.
struct ReestimateSettings {
    /// model, scheme, links, gravity, gate, full scale, filter order and cutoff.
    /// pipeline.filter.sampleRateHz 0: session.json's nominal rate, else the median step of the
    /// wrench stream's first block. pipeline.calibrate is forced true (wrench.csv is raw, S).
    SamplePipelineOptions pipeline;
    FilterMode filterMode = FilterMode::Causal;
    /// The sensor calibration to use instead of the session robot's (R_BS, p_BS, tare_S).
    std::optional<SensorCalibration> sensor;
    /// Apply the tares recorded in events.csv at the times they were applied live, so a
    /// re-estimation with the session's settings reproduces the live estimate.
    bool recordedTares = true;
    /// The range, s from the session's start (inclusive). Samples before fromT still pass the
    /// conditioning (the filter and the gate are warm at fromT); only the range is estimated
    /// and output.
    double fromT = -std::numeric_limits<double>::infinity();
    double toT = std::numeric_limits<double>::infinity();
    int threads = 0;  ///< 0: hardwareThreads()
};

/// session.json's estimator block as pipeline options: model (algorithm1, cosserat, both),
/// scheme, links, gravity, filter on/order/cutoff and the nominal rate (filter.sampleRateHz, 0
/// unknown). The one mapping of the names: the app's workerSettingsFrom() calls it. Throws
/// std::invalid_argument "unknown estimator model 'x'" / "unknown scheme 'x'".
SamplePipelineOptions pipelineOptionsOf(const EstimatorDescription& d);

/// The session's own settings (session.json's estimator through pipelineOptionsOf; model
/// "both" re-estimates with Algorithm 1; calibrate true). Throws SessionError naming
/// session.json.
ReestimateSettings settingsOf(const Session& s);

/// config.csv held in memory (a drive's rate: small): the configuration in force at t is the
/// last row with t_row <= t, the first row before them all.
class ConfigurationTrack {
public:
    /// Throws SessionError naming config.csv: missing ("re-estimation needs the
    /// configurations"), a missing alpha_i/beta_i/t column, no rows.
    static ConfigurationTrack read(Session& s);
    /// O(log rows).
    const Configuration& at(double t) const;
    std::size_t size() const { return m_t.size(); }
    const std::vector<double>& times() const { return m_t; }

private:
    std::vector<double> m_t;
    std::vector<Configuration> m_q;
};

/// Progress and cancel for a long run. progress(done, total) is called after each chunk is
/// written, one call at a time and in order, from the run's serial writing stage (on one of the
/// run's threads, not necessarily the calling one: a GUI posts it to its own thread); done and
/// total count wrench samples of the range, and the last call has done == total. A cancel flag
/// that becomes true stops the run at the next chunk (the result says cancelled, and the
/// writers below remove what they wrote).
struct RunControl {
    std::function<void(std::size_t done, std::size_t total)> progress;
    const std::atomic<bool>* cancel = nullptr;
};

struct ReestimateSummary {
    std::size_t samples = 0;   ///< wrench samples estimated (in the range)
    StatusCounts counts;       ///< by status
    double seconds = 0;        ///< wall time of the run
    int threads = 1;
    bool cancelled = false;
    std::vector<std::string> warnings;  ///< the tolerant reader's, "<file>:<line>: <reason>"
};

/// The columns of an estimate set: estimates.csv's (t, x..r33, status), then the filtered base
/// wrench the model was given, ffx,ffy,ffz (N), fmx,fmy,fmz (N·m), in B.
std::vector<std::string> estimateSetHeader();

/// The run, for writeEstimates and writeBackbones: every wrench sample from the session's start
/// through the conditioning in order (so the filter and the gate are warm at fromT), the model
/// on the range's samples only. Chunks are the wrench index's blocks (not the thread count), so
/// any settings.threads gives the same bytes. A range with no sample, fromT > toT, no wrench
/// rows, no config.csv: SessionError naming the file and the range. Options the pipeline
/// refuses (a cutoff at or above half the rate): std::invalid_argument naming the field.
/// FilterMode::ZeroPhase with the filter off runs unfiltered.
///
/// Every wrench sample of the range, estimated, written to `path` in estimates.csv's columns
/// (t, the tip pose, status) followed by the filtered base wrench (ffx..fmz) it was estimated
/// from, with a sidecar index (session_stream.h), atomically (a temporary name, renamed when
/// complete; nothing is left on error or cancel). Throws SessionError / std::runtime_error
/// naming the file.
ReestimateSummary writeEstimates(Session& s, const ReestimateSettings& settings,
                                 const std::string& path, const RunControl& control = {});

/// The backbone of every sample of the range as CSV `t,joint,s,x,y,z` (B, m; s from the base;
/// joint 0 at the base; one row per joint of every sample with an estimate, none for a sample
/// without; Cosserat: its centreline every 1 mm), atomically as writeEstimates (no index).
ReestimateSummary writeBackbones(Session& s, const ReestimateSettings& settings,
                                 const std::string& path, const RunControl& control = {});

/// Evaluation against the session's markers (markers.csv), at each marker frame with the newest
/// wrench sample at or before it (`ctrsense-cli evaluate`; the GUI's table and error plot).
struct SessionEvaluation {
    Correspondence correspondence;
    std::vector<double> t;         ///< s, one per marker frame in the range
    std::vector<double> errors_m;  ///< t.size() x correspondence.size(), NaN = no error
    std::vector<FrameError> frames;  ///< one per marker frame (frameError())
    MarkerErrorSummary summary;      ///< Table 5's figures
    /// Frames whose sample has no estimate, by reason: the status word (toString) of the gate's
    /// or the model's verdict, or "no wrench sample yet".
    std::map<std::string, std::size_t> noEstimate;
    std::size_t framesWithoutEstimate = 0;
    /// run.samples: the wrench samples conditioned (up to the last marker frame's time).
    ReestimateSummary run;
    double error(std::size_t frame, std::size_t entry) const {
        return errors_m[frame * correspondence.size() + entry];
    }
};
/// X_WT: the session's registration (session.json) unless given. Throws naming the file when
/// the session has no markers.
SessionEvaluation evaluateSession(Session& s, const ReestimateSettings& settings,
                                  const Correspondence& correspondence,
                                  const std::optional<Pose>& X_WT = std::nullopt,
                                  const RunControl& control = {});

/// The model at given times: every wrench sample in order through the conditioning (the
/// configuration in force, the recorded tares when settings.recordedTares), and for each query
/// time times[i] (non-decreasing) the model on the newest sample at or before it:
/// at(i, backbone in B, nullptr), or at(i, nullptr, why) when that sample has no estimate (why:
/// the gate's or the model's status word, or "no wrench sample yet"). The model runs only at
/// the query times (Cosserat: one inverse solve each, warm started from the previous); the
/// range fields of `settings` are not used. Reading stops after the last query time. Returns
/// the wrench samples conditioned. Single-threaded (evaluate, import's offset search).
/// Throws SessionError naming the file, std::invalid_argument naming the option.
std::size_t reestimateAt(Session& s, const ReestimateSettings& settings,
                         const std::vector<double>& times,
                         const std::function<void(std::size_t, const Backbone*, const char*)>& at);

// ---- issue 12 (plot export): the conditioned wrench of a range ----------------------------

/// Where conditionRange() starts conditioning before its range.
enum class Warmup {
    FromStart,  ///< every sample from the session's start (as re-estimation: exact)
    /// The last samples before fromT that the filter needs to settle (its transient below 1e-9
    /// of a step, ButterworthDesign::settlingSamples) and the gate needs to fill its window,
    /// at least a whole index block more: the same values as FromStart to that tolerance,
    /// without reading an hour of data to plot its last minute.
    Settled,
};

/// The wrench the live plots show, of every wrench sample in [settings.fromT, settings.toT] in
/// order: `each(t, c)` with c.input_B the calibrated and tared base wrench (the raw trace) and
/// c.filtered_B the filter's output (the filtered trace), from SamplePipeline::condition with
/// the configuration in force and the recorded tares, as in a re-estimation (the same
/// conditioning: settings.pipeline's filter and gate, settings.sensor, recordedTares). Only the
/// conditioning runs (no model). Returns the samples of the range. Throws SessionError naming
/// the file (no wrench rows, no config.csv, fromT > toT, no sample in the range) and
/// std::invalid_argument naming an option the pipeline refuses.
std::size_t conditionRange(Session& s, const ReestimateSettings& settings,
                           const std::function<void(double t, const ConditionedSample& c)>& each,
                           Warmup warmup = Warmup::Settled);

/// An estimate set written by writeEstimates, opened for random access (the GUI's second
/// estimate): the backbone at any time, from the row at or before it, by re-running the model
/// on that row's filtered wrench (microseconds), so no backbone is stored.
class EstimateSet {
public:
    /// `path` from writeEstimates; `settings` the ones it was written with. Throws SessionError.
    EstimateSet(Session& s, const std::string& path, const ReestimateSettings& settings);
    ~EstimateSet();
    /// The sample at or before t: true when `out` holds its backbone (B). False when there is
    /// no such row (t before the set's first) or the row has no estimate; status and sampleT
    /// are set whenever a row exists. Algorithm 1 gives the backbone writeEstimates' row was
    /// estimated with, bit for bit; Cosserat solves cold (the set was warm started within a
    /// chunk: the same solution within the solver's tolerance). Not thread-safe (one reader).
    bool backboneAt(double t, Backbone& out, EstimateStatus& status, double& sampleT);

private:
    struct Impl;
    std::unique_ptr<Impl> m;
};

}  // namespace ctr::session
