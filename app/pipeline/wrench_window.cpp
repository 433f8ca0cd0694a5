#include "wrench_window.h"

#include <cmath>

namespace ctr::pipeline {

bool WrenchWindows::reach(std::int64_t acquiredNs) noexcept {
    for (;;) {
        if (!m_active) {
            if (!m_requests.tryPop(m_current)) return false;
            m_active = true;
            m_acc = WrenchWindowResult{};
            m_acc.id = m_current.id;
            m_m2.setZero();
        }
        if (m_current.id <= m_cancelled.load(std::memory_order_acquire)) {
            m_active = false;  // dropped without a result
            continue;
        }
        if (acquiredNs < m_current.fromNs) return false;
        if (acquiredNs < m_current.toNs) return true;
        finish();  // this sample is past the window: it may belong to the next one
    }
}

void WrenchWindows::finish() noexcept {
    if (m_acc.samples >= 2) {
        for (int i = 0; i < 6; ++i)
            m_acc.std_B[i] = std::sqrt(m_m2[i] / static_cast<double>(m_acc.samples - 1));
    }
    // Full (the controller stopped taking results): dropped; the controller times out instead.
    m_results.tryPush(m_acc);
    m_active = false;
}

void WrenchWindows::add(std::int64_t acquiredNs, EstimateStatus status, const Wrench& input_B) noexcept {
    if (!reach(acquiredNs)) return;
    if (status != EstimateStatus::Ok) {
        ++m_acc.refused;
        return;
    }
    Vec6 x;
    x << input_B.force, input_B.moment;
    if (m_acc.samples == 0) m_acc.firstNs = acquiredNs;
    m_acc.lastNs = acquiredNs;
    ++m_acc.samples;
    // Welford: the mean and the squared deviations in one pass, without the cancellation of
    // sum(x^2) - n mean^2.
    const Vec6 d = x - m_acc.mean_B;
    m_acc.mean_B += d / static_cast<double>(m_acc.samples);
    m_m2 += d.cwiseProduct(x - m_acc.mean_B);
}

void WrenchWindows::skip(std::int64_t acquiredNs) noexcept {
    if (reach(acquiredNs)) ++m_acc.skipped;
}

}  // namespace ctr::pipeline
