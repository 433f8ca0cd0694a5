#pragma once
/// A sweep plan (docs/sweep.md): the configurations a drive visits in order, and how each is
/// held (settle, then average the base wrench), for the paper's experiment on the real rig
/// (`ctrsense-cli sweep`, the GUI's Sweep dialog; app/pipeline/sweep_runner.h runs it).
///
///     {
///       "tubes": 2,
///       "settle_s": 2.0,
///       "average_s": 1.0,
///       "repeats": 1,
///       "order": "serpentine",
///       "move_timeout_s": 60,
///       "grid": [
///         {"dof": "alpha_1", "from": -1.5707963267948966, "to": 1.5707963267948966,
///          "step": 0.15707963267948966},
///         {"dof": "alpha_2", "from": -1.5707963267948966, "to": 1.5707963267948966,
///          "step": 0.15707963267948966}
///       ]
///     }
///
/// or, instead of "grid", "configurations": [[alpha_1, beta_1, ..., alpha_N, beta_N], ...]
/// visited as listed. SI units throughout (rad, m, s). A grid's first DOF varies slowest, its
/// last fastest; DOFs it does not name stay at their "fixed" value (default 0: the home
/// configuration's). Read as strictly as a robot or rig file (ctr/detail/strict_json.h): an
/// unknown or repeated field, a wrong type or a value out of range is a SweepPlanError naming
/// the file, the field's path and the reason. Plain C++ (no Qt): the rules a drive or a robot
/// adds (limits, the configuration rules) are checked by the runner before the first move.

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "ctr/configuration.h"

namespace ctr {

/// How a grid is walked.
enum class SweepOrder {
    /// Boustrophedon: each DOF runs forward, then backward on the next pass of the DOF before
    /// it, so consecutive entries differ by one step of one DOF (the fewest and shortest moves;
    /// a 21 x 21 grid: 440 moves of one step).
    Serpentine,
    /// Every DOF always forward (the faster DOF jumps back at the end of each row).
    Raster,
};

/// "serpentine", "raster".
const char* toString(SweepOrder order);

/// Bounds of a plan's numbers (SI).
struct SweepPlanLimits {
    static constexpr std::size_t kMaxEntries = 100000;  ///< configurations after expansion x repeats
    static constexpr double kMaxSeconds = 3600.0;       ///< settle_s, average_s
    static constexpr double kMaxTimeoutS = 86400.0;     ///< move_timeout_s
    static constexpr int kMaxRepeats = 1000;
    static constexpr double kMaxAngle = 1000.0;  ///< |alpha| <= 1000 rad (as the rig's limits)
    static constexpr double kMaxTranslation = 5.0;  ///< beta in [-5 m, 0] (PlausibleRange)
    /// A grid's (to - from) / step must be this close to a whole number (relative to 1 step).
    static constexpr double kStepTolerance = 1e-9;
};

/// One DOF of a grid: values from, from + step, ..., to (the last exactly `to`).
struct SweepGridAxis {
    std::string dof;  ///< "alpha_<i>" or "beta_<i>"
    double from = 0, to = 0, step = 0;  ///< rad or m; step > 0 (or from == to, one value)
    /// The values in increasing order (from <= to) or decreasing (from > to).
    std::vector<double> values() const;
};

struct SweepPlan {
    int tubes = 0;         ///< the robot's tube count (1..kMaxTubes)
    double settleS = 0;    ///< after the drive reports the move done, before averaging; 0..3600
    double averageS = 0;   ///< the averaging window; (0, 3600]
    int repeats = 1;       ///< passes over the sequence, 1..1000 (every other one backwards)
    SweepOrder order = SweepOrder::Serpentine;
    double moveTimeoutS = 60;  ///< a move not done within this is stopped and the sweep aborted
    /// The configurations of one pass, in visiting order (a grid expanded in `order`).
    std::vector<Configuration> configurations;
    /// The grid it came from (empty for explicit configurations), for the description.
    std::vector<SweepGridAxis> grid;

    /// Holds of the whole run: configurations.size() x repeats.
    std::size_t holdCount() const { return configurations.size() * static_cast<std::size_t>(repeats); }
    /// Hold k (0-based) of the run: pass k / n, forward on even passes and backward on odd ones
    /// (so the next pass starts where the last ended: no long move back).
    std::size_t entryOfHold(std::size_t k) const;
    /// Seconds of settling and averaging alone: holdCount() x (settle_s + average_s).
    double holdSeconds() const;
};

/// A plan that breaks a rule. what() reads "<file>: <field>: <reason>" (without "<field>: "
/// when the whole file is concerned).
class SweepPlanError : public std::runtime_error {
public:
    SweepPlanError(std::string file, std::string field, std::string reason);
    ~SweepPlanError() override;
    const std::string& file() const { return m_file; }
    /// "grid[1].step", "configurations[3][2]", "" for the whole file.
    const std::string& field() const { return m_field; }
    const std::string& reason() const { return m_reason; }

private:
    std::string m_file, m_field, m_reason;
};

/// Parses a plan's text (UTF-8 JSON): strict as above, NUL bytes and trailing text refused,
/// nesting deeper than 16 levels refused. Throws SweepPlanError.
SweepPlan parseSweepPlan(const std::string& text, const std::string& source = "plan");
/// Reads (ctr::readInputFile: a regular file of at most 16 MiB) and parses a plan file.
SweepPlan loadSweepPlanFile(const std::string& path);

/// "alpha_1 = 0.1 rad, beta_1 = 0 m, ...": a configuration for messages (SI).
std::string describeConfiguration(const Configuration& q);

}  // namespace ctr
