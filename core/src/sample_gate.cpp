#include "ctr/sample_gate.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace ctr {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMadToSigma = 1.4826;  // 1 / Phi^-1(3/4): MAD -> sigma for Gaussian noise

void require(bool ok, const char* field, const std::string& reason) {
    if (!ok) throw std::invalid_argument(std::string(field) + ": " + reason);
}

}  // namespace

void validateFullScale(const FullScale& fs) {
    require(fs.force > 0, "full scale force", "must be > 0 N");
    require(fs.moment > 0, "full scale moment", "must be > 0 N·m");
}

SampleGate::SampleGate(const FullScale& fullScale, const OutlierGateOptions& o)
    : m_fullScale(fullScale), m_options(o) {
    validateFullScale(fullScale);
    require(o.window >= 16 && o.window <= 4096, "window", "must be in 16..4096 samples");
    require(o.updateEvery >= 1 && o.updateEvery <= o.window, "updateEvery",
            "must be in 1..window");
    require(o.minimumHistory >= 1 && o.minimumHistory <= o.window, "minimumHistory",
            "must be in 1..window");
    require(o.k > 0 && std::isfinite(o.k), "k", "must be finite and > 0");
    require(o.floorForce > 0 && std::isfinite(o.floorForce), "floorForce", "must be > 0 N");
    require(o.floorMoment > 0 && std::isfinite(o.floorMoment), "floorMoment",
            "must be > 0 N·m");
    m_ring.assign(static_cast<std::size_t>(6 * o.window), 0.0);
    m_scratch.assign(static_cast<std::size_t>(o.window), 0.0);
    reset();
}

void SampleGate::reset() noexcept {
    m_next = m_filled = m_sinceUpdate = 0;
    m_median.fill(0.0);
    m_bound.fill(kInf);
}

EstimateStatus SampleGate::check(const Wrench& raw_S) noexcept {
    const double x[6] = {raw_S.force.x(),  raw_S.force.y(),  raw_S.force.z(),
                         raw_S.moment.x(), raw_S.moment.y(), raw_S.moment.z()};
    for (double v : x) {
        if (!std::isfinite(v)) return EstimateStatus::NonFiniteWrench;
    }
    for (int i = 0; i < 6; ++i) {
        const double limit = i < 3 ? m_fullScale.force : m_fullScale.moment;
        if (std::abs(x[i]) >= limit) return EstimateStatus::Saturated;
    }
    bool outlier = false;
    if (m_options.enabled) {
        for (int i = 0; i < 6; ++i) {
            const auto a = static_cast<std::size_t>(i);
            // Written so that an infinite bound (no history yet) never flags.
            if (std::abs(x[i] - m_median[a]) > m_bound[a]) outlier = true;
        }
        const std::size_t w = static_cast<std::size_t>(m_options.window);
        for (std::size_t i = 0; i < 6; ++i) m_ring[i * w + static_cast<std::size_t>(m_next)] = x[i];
        m_next = m_next + 1 == m_options.window ? 0 : m_next + 1;
        if (m_filled < m_options.window) ++m_filled;
        // While the window fills (the stream's start) the bound follows every sample, so that a
        // spike among the first samples is judged too; then every updateEvery samples.
        if (++m_sinceUpdate >= m_options.updateEvery || m_filled < m_options.window) update();
    }
    return outlier ? EstimateStatus::Outlier : EstimateStatus::Ok;
}

void SampleGate::update() noexcept {
    m_sinceUpdate = 0;
    const std::size_t w = static_cast<std::size_t>(m_options.window);
    const auto n = static_cast<std::ptrdiff_t>(m_filled);
    // The lower median for an even count: with two samples, one of them a spike, the bound is
    // centred on the other one.
    const auto mid = (n - 1) / 2;
    for (std::size_t i = 0; i < 6; ++i) {
        const double* axis = m_ring.data() + i * w;
        double* s = m_scratch.data();
        std::copy(axis, axis + n, s);
        std::nth_element(s, s + mid, s + n);
        const double median = s[mid];
        for (std::ptrdiff_t k = 0; k < n; ++k) s[k] = std::abs(s[k] - median);
        std::nth_element(s, s + mid, s + n);
        // Fewer than three samples have no meaningful spread: the floor alone bounds them.
        const double mad = n >= 3 ? s[mid] : 0.0;
        const double floor = i < 3 ? m_options.floorForce : m_options.floorMoment;
        m_median[i] = median;
        m_bound[i] = m_options.k * kMadToSigma * mad + floor;
    }
}

GatedFilter::GatedFilter(const SampleGate& gate, const std::optional<ButterworthDesign>& design)
    : m_gate(gate) {
    if (design) m_filter.emplace(*design);
}

EstimateStatus GatedFilter::process(const Wrench& reading, const Wrench& input,
                                    Wrench& filtered) noexcept {
    EstimateStatus status = m_gate.check(reading);
    // A finite reading can still calibrate to a non-finite input (a tare of 1e308 is refused by
    // the robot loader, but keep the filter safe whatever the caller computes).
    if (status == EstimateStatus::Ok && !input.allFinite()) status = EstimateStatus::NonFiniteWrench;
    if (status == EstimateStatus::Ok) {
        m_held = input;
        m_haveHeld = true;
        // Until the gate has judged minimumHistory samples the filter is not started: a spike
        // among the very first samples must not become its initial state. Those few samples
        // (1 ms at 8 kHz) go out unfiltered.
        const bool run = m_filter && (m_filterStarted || m_gate.armed());
        if (run) m_filterStarted = true;
        filtered = run ? Wrench::fromVec6(m_filter->process(input.toVec6())) : input;
        return status;
    }
    refuse(input, filtered);
    return status;
}

void GatedFilter::refuse(const Wrench& input, Wrench& filtered) noexcept {
    if (!m_haveHeld) {
        filtered = input;
        return;
    }
    filtered = m_filter && m_filterStarted ? Wrench::fromVec6(m_filter->process(m_held.toVec6()))
                                           : m_held;
}

void GatedFilter::resetFilter() noexcept {
    if (m_filter) m_filter->reset();
    m_haveHeld = false;
    m_filterStarted = false;
}

void GatedFilter::reset() noexcept {
    resetFilter();
    m_gate.reset();
}

}  // namespace ctr
