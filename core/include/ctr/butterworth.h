#pragma once
/// Butterworth low-pass filters for the 6-axis wrench stream, designed in code as cascaded
/// second-order sections (bilinear transform with pre-warping, so the -3 dB point is exactly at
/// the cutoff). The paper used a 5th-order filter.

#include <array>
#include <complex>
#include <stdexcept>
#include <vector>

#include "ctr/types.h"

namespace ctr {

/// One biquad: y = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2) x.
/// A first-order section has b2 = a2 = 0.
struct Biquad {
    double b0 = 1, b1 = 0, b2 = 0, a1 = 0, a2 = 0;
};

/// Butterworth low-pass design. Throws std::invalid_argument if order is outside 1..8, or
/// unless 0 < cutoffHz < sampleRateHz / 2 (all finite).
class ButterworthDesign {
public:
    ButterworthDesign(int order, double cutoffHz, double sampleRateHz);

    int order() const { return m_order; }
    double cutoffHz() const { return m_cutoffHz; }
    double sampleRateHz() const { return m_sampleRateHz; }
    /// ceil(order / 2) sections; the first-order one (odd order) comes last.
    const std::vector<Biquad>& sections() const { return m_sections; }
    /// H(e^{j 2 pi f / fs}) evaluated from the sections.
    std::complex<double> response(double frequencyHz) const;
    /// Poles of the digital filter (z-plane), one per order.
    std::vector<std::complex<double>> poles() const;
    /// Samples after which a start transient has decayed below `tolerance` (relative): the
    /// step response of the filter primed at 0 stays within tolerance of 1 from this sample on.
    /// Found by running the filter over a horizon of 4 x log(tolerance) / log(max |pole|)
    /// samples (past it the error is below tolerance^4 by the slowest pole's envelope). The
    /// zero-phase re-estimation's chunk overlap (reestimate.h). Throws std::invalid_argument
    /// unless 0 < tolerance < 1.
    std::size_t settlingSamples(double tolerance) const;

private:
    int m_order;
    double m_cutoffHz, m_sampleRateHz;
    std::vector<Biquad> m_sections;
};

/// Causal filter over K independent channels (transposed direct form II per section).
/// process() neither allocates nor throws: safe on the real-time path.
template <int K>
class ButterworthFilter {
public:
    using Sample = Eigen::Matrix<double, K, 1>;

    explicit ButterworthFilter(const ButterworthDesign& design);

    /// Filters one sample of all channels. The first sample after reset() initialises the
    /// state to steady state at that value (no start-up transient from zero). A non-finite
    /// sample poisons the state until reset(): callers check samples first (the pipeline
    /// drops and counts them).
    Sample process(const Sample& x) noexcept;
    void reset() noexcept { m_primed = false; }

private:
    static constexpr int kMaxSections = 4;
    std::array<Biquad, kMaxSections> m_sec{};
    int m_count = 0;
    // Transposed direct form II state: two per section and channel.
    std::array<Sample, kMaxSections> m_z1{}, m_z2{};
    bool m_primed = false;
};

using WrenchFilter = ButterworthFilter<6>;
extern template class ButterworthFilter<1>;
extern template class ButterworthFilter<6>;

/// Zero-phase (forward-backward) filtering of a whole record, for offline data: the magnitude
/// response is |H|^2, no phase lag. Pads each end by reflection (odd extension of
/// 3 x (2 x sections + 1) samples, limited by the record's length) to suppress edge
/// transients. `x` is one channel; returns a record of the same length.
std::vector<double> filtfilt(const ButterworthDesign& design, const std::vector<double>& x);

}  // namespace ctr
