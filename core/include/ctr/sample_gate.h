#pragma once
/// The gate every wrench sample passes before the filter (issue 8): a sample is either let
/// through (Ok) or classified as NonFiniteWrench, Saturated or Outlier (ctr/status.h). A
/// sample that does not pass is counted, never estimated and never fed to the filter: the
/// caller gives the filter the last sample that passed in its place (a hold), so the filter's
/// timing is kept and a finite but huge value (fx = 1e308) can never poison its state.
///
/// Two bounds, per axis of the raw reading (sensor frame, N and N·m):
///  - the sensor's full scale (a property of the sensor, not the robot: a device setting, read
///    from the hardware where it can be; `--full-scale F,M` for offline streams): |x| >= full
///    scale is Saturated (a saturated sensor reports its full scale, or clips near it);
///  - a robust bound on the recent stream: with m the median and MAD the median absolute
///    deviation of the last `window` finite, unsaturated samples of that axis,
///        |x - m| > k * 1.4826 * MAD + floor
///    is an Outlier (1.4826 MAD is the standard deviation of Gaussian noise). The absolute
///    floor keeps a constant or noise-free stream (MAD = 0) from flagging every genuine step;
///    it is larger than any step a CTR's own loads make from one sample to the next (the
///    paper's 25 g tip mass weighs 0.25 N). Outliers enter the window too, so a genuine step
///    larger than the bound is accepted once it fills half the window (64 samples: 8 ms at
///    8 kHz) instead of being refused for ever; a lone spike is always refused.
/// The median and MAD are recomputed every `updateEvery` samples (cost ~0.2 us a sample at
/// the defaults; bench_estimate), and after every sample while the window fills, so that the
/// bound applies from the second sample of a stream on (with fewer than three samples the
/// floor alone, around the lower median). Never allocates after construction, never throws
/// from check().

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include "ctr/butterworth.h"

#include "ctr/status.h"
#include "ctr/types.h"

namespace ctr {

/// A sensor's measuring range per axis: |f_i| < force (N), |m_i| < moment (N·m). Infinite
/// means unknown (no saturation check).
struct FullScale {
    double force = std::numeric_limits<double>::infinity();
    double moment = std::numeric_limits<double>::infinity();
    bool known() const { return force < std::numeric_limits<double>::infinity() ||
                                moment < std::numeric_limits<double>::infinity(); }
};

struct OutlierGateOptions {
    bool enabled = true;        ///< the robust bound (the full-scale check is always on)
    int window = 128;           ///< samples per axis in the running window, 16..4096
    int updateEvery = 16;       ///< median and MAD recomputed every this many samples, 1..window
    /// Samples judged before the gate counts as armed (GatedFilter starts the filter then).
    int minimumHistory = 8;
    double k = 10.0;            ///< multiple of 1.4826 MAD, > 0
    double floorForce = 1.0;    ///< N, the bound's absolute floor for forces, > 0
    double floorMoment = 0.1;   ///< N·m, for moments, > 0
};

class SampleGate {
public:
    /// Throws std::invalid_argument naming the option if an option is out of range (or a full
    /// scale is not > 0).
    explicit SampleGate(const FullScale& fullScale = {}, const OutlierGateOptions& options = {});

    /// Classifies one raw reading (sensor frame): Ok, NonFiniteWrench, Saturated or Outlier.
    /// Outliers (and Ok samples) enter the window; non-finite and saturated ones do not.
    EstimateStatus check(const Wrench& raw_S) noexcept;
    /// Forgets the history (e.g. after a tare or a new sensor).
    void reset() noexcept;

    const FullScale& fullScale() const { return m_fullScale; }
    const OutlierGateOptions& options() const { return m_options; }
    /// The current robust bound of axis i (0..5: fx fy fz mx my mz) around `median(i)`;
    /// infinite before the first sample.
    double bound(int axis) const { return m_bound[static_cast<std::size_t>(axis)]; }
    double median(int axis) const { return m_median[static_cast<std::size_t>(axis)]; }
    /// At least minimumHistory samples judged since construction or reset().
    bool armed() const { return m_filled >= m_options.minimumHistory; }

private:
    void update() noexcept;

    FullScale m_fullScale;
    OutlierGateOptions m_options;
    std::vector<double> m_ring;     // 6 x window, axis-major
    std::vector<double> m_scratch;  // window
    int m_next = 0, m_filled = 0, m_sinceUpdate = 0;
    std::array<double, 6> m_median{}, m_bound{};
};

/// The gate and the low-pass filter of one wrench stream, in the one order every consumer uses
/// (the GUI's estimator thread and ctrsense-cli's streams): gate, then filter, with the last
/// accepted sample held in place of one that does not pass.
class GatedFilter {
public:
    /// No design: no filtering (filtered = input for accepted samples).
    GatedFilter(const SampleGate& gate, const std::optional<ButterworthDesign>& design);

    /// `reading` is what the gate judges (the raw reading, in the frame of the full scale);
    /// `input` is the value to filter (the same reading calibrated and tared). Returns the
    /// gate's status. Ok: `filtered` is the filter's output for `input`. Otherwise the filter
    /// advances with the last accepted input instead (its output goes to `filtered`, for
    /// plots; the sample itself has no estimate), or, before any sample was accepted, leaves
    /// the filter alone and sets filtered = input.
    EstimateStatus process(const Wrench& reading, const Wrench& input, Wrench& filtered) noexcept;
    /// A sample refused before the gate (the device flagged it): it does not enter the gate's
    /// window, and the filter advances with the last accepted input, as for a refused sample.
    void refuse(const Wrench& input, Wrench& filtered) noexcept;
    /// Restarts the filter from the next accepted sample (after a change of tare); the gate's
    /// history stays (it judges raw readings, which a tare does not change).
    void resetFilter() noexcept;
    /// Both: a new stream.
    void reset() noexcept;
    const SampleGate& gate() const { return m_gate; }
    bool filtering() const { return m_filter.has_value(); }

private:
    SampleGate m_gate;
    std::optional<WrenchFilter> m_filter;
    Wrench m_held;
    bool m_haveHeld = false;
    bool m_filterStarted = false;
};

/// Throws std::invalid_argument if a FullScale value is not > 0 (NaN included).
void validateFullScale(const FullScale& fullScale);

}  // namespace ctr
