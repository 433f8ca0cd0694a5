#pragma once
/// The estimate at one time of a recorded session (issue 12: `ctrsense-cli screenshot
/// --session DIR --time T`, later the video's frames and the report's 3D views), with the
/// session's settings (ctr::session::settingsOf). estimates.csv stores only the tip, so the
/// backbone is re-estimated from the recorded wrench: the same conditioning as the
/// re-estimation engine (calibration, recorded tares, gate, causal filter, configuration in
/// force from config.csv), but warmed from a bounded stretch before t instead of the session's
/// start, so the answer for a 1-hour session comes at once. No Qt.

#include <cstddef>
#include <limits>
#include <optional>
#include <string>

#include "ctr/reestimate.h"
#include "ctr/snapshot.h"

namespace ctr::session {
class Session;
}

namespace ctr::ui {

/// The filter's settling tolerance the warm-up is sized for: its step response primed at 0 is
/// within this fraction of 1 after warmupSamples(), so the filtered wrench matches a run from
/// the session's start to about this fraction of the wrench (ButterworthDesign::settlingSamples).
inline constexpr double kWarmupTolerance = 1e-10;

struct SessionEstimate {
    double t = 0;  ///< the time asked, s from the session's start
    /// The wrench sample estimated: the newest at or before t (NaN if t is before them all).
    double sampleT = std::numeric_limits<double>::quiet_NaN();
    Configuration q;         ///< in force at sampleT
    Wrench filtered_B;       ///< the model's input
    bool ok = false;         ///< backbone_B holds the estimate
    /// The gate's or Algorithm 1's verdict (NotConverged for a Cosserat solve that failed).
    EstimateStatus status = EstimateStatus::Ok;
    std::string why;         ///< else: the status word, or "no wrench sample yet"
    Backbone backbone_B;     ///< base frame B, m
    std::size_t conditioned = 0;  ///< wrench samples run through the conditioning
    std::size_t firstRow = 0;     ///< the first of them (0-based row of wrench.csv)

    /// A snapshot the 3D scene can show (t, q, filtered wrench, status, estimate).
    Snapshot snapshot() const;
};

/// Wrench samples the warm-up needs: the filter's settling (kWarmupTolerance) and the gate's
/// window, whichever is longer, plus one. `rateHz` the filter's rate.
std::size_t warmupSamples(const SamplePipelineOptions& options, double rateHz);

/// The estimate at time t with `settings` (settingsOf(s) for the session's own; the range
/// fields are not used). The conditioning starts warmupSamples() samples before t (at a block
/// boundary of the wrench index, so a little earlier), the tare in force there already set;
/// `warmup` overrides the count (SIZE_MAX: from the session's start, the reference). Throws
/// SessionError naming the file (no wrench rows, no config.csv), std::invalid_argument naming
/// the option.
SessionEstimate estimateAtSessionTime(session::Session& s, double t,
                                      const session::ReestimateSettings& settings,
                                      std::optional<std::size_t> warmup = std::nullopt);

}  // namespace ctr::ui
