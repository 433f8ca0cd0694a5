#pragma once
/// The one list of per-sample statuses (issue 8). Every estimate, every recorded or written
/// sample, the CLI's files and summaries and the GUI use these values and these words; nothing
/// else says whether a shape is valid. Only Ok is a valid estimate: any other status means the
/// shape is not shown or recorded as valid (it may be absent, or kept for diagnostics only).
///
/// | word                   | meaning                                                        |
/// |------------------------|----------------------------------------------------------------|
/// | ok                     | inside the model's envelope: a valid estimate                  |
/// | non_finite             | the input (wrench or configuration) has NaN or infinity        |
/// | invalid_configuration  | the tube configuration breaks a rule (CONVENTIONS.md)          |
/// | outlier                | the sample lies beyond the robust bound of the recent stream   |
/// | saturated              | the sample lies beyond the sensor's full scale (or the device  |
/// |                        | flagged saturation)                                            |
/// | beyond_strain          | a tube's bending strain r_i |u - u*_i| exceeds its max_strain  |
/// | beyond_link_bound      | a link turns more than the scheme's bound (discretisation      |
/// |                        | error above its stated tolerance)                              |
/// | not_converged          | the Cosserat solver found no solution                          |
/// | unresolved             | the Cosserat solution converged but is not resolved: its tip   |
/// |                        | moves more than the tolerance when the steps are halved        |
/// | near_singular          | the Cosserat shooting Jacobian is near-singular (snapping,     |
/// |                        | several equilibria): the solution may not be the robot's       |
/// | non_finite_result      | the computation produced NaN or infinity                       |
/// | stale                  | the inputs are older than allowed (a device fell silent)       |
/// | device_error           | the device flagged the sample (an error bit of the sensor:     |
/// |                        | watchdog, calibration, busy)                                   |

#include <cstdint>
#include <string_view>

namespace ctr {

enum class EstimateStatus : std::uint8_t {
    Ok,
    NonFiniteWrench,       ///< "non_finite": NaN or infinity in the input
    InvalidConfiguration,  ///< see EstimateResult::config
    Outlier,
    Saturated,
    BeyondStrain,
    BeyondLinkBound,
    NotConverged,
    Unresolved,
    NearSingular,
    NonFiniteResult,
    Stale,
    DeviceError,  ///< "device_error": the device flagged the sample (ctr::SampleFlag)
};

/// Number of statuses (for per-status counters indexed by the enum's value).
inline constexpr int kEstimateStatusCount = 13;

/// The file and command-line word of a status ("ok", "non_finite", ...; table above).
const char* statusWord(EstimateStatus status) noexcept;
/// A short sentence for people ("beyond a tube's strain limit").
const char* toString(EstimateStatus status) noexcept;
/// Parses statusWord()'s words; false for anything else.
bool parseStatusWord(std::string_view word, EstimateStatus& out) noexcept;

/// Per-status counts, plain value (no heap): counts[i] is the number of samples with status i.
struct StatusCounts {
    std::int64_t counts[kEstimateStatusCount] = {};
    void add(EstimateStatus s) noexcept { ++counts[static_cast<int>(s)]; }
    void add(EstimateStatus s, std::int64_t n) noexcept { counts[static_cast<int>(s)] += n; }
    std::int64_t operator[](EstimateStatus s) const noexcept { return counts[static_cast<int>(s)]; }
    /// Every sample that is not ok.
    std::int64_t notOk() const noexcept {
        std::int64_t n = 0;
        for (int i = 1; i < kEstimateStatusCount; ++i) n += counts[i];
        return n;
    }
};

}  // namespace ctr
