#include "record_tap.h"

#include <stdexcept>
#include <string>

namespace ctr::pipeline {

namespace {

std::size_t checked(std::size_t capacity, const char* name) {
    if (capacity < 1)
        throw std::invalid_argument(std::string("RecordTapOptions.") + name + ": must be >= 1");
    return capacity;
}

}  // namespace

RecordTap::RecordTap(const RecordTapOptions& options)
    : m_options(options),
      m_wrenches(checked(options.wrenchCapacity, "wrenchCapacity")),
      m_configurations(checked(options.configurationCapacity, "configurationCapacity")),
      m_markers(checked(options.markerCapacity, "markerCapacity")),
      // Without estimates the queue stays at its smallest (one slot) and is never pushed to.
      m_estimates(options.estimates ? checked(options.estimateCapacity, "estimateCapacity") : 1) {}

std::int64_t RecordTap::lost() const noexcept {
    return wrenchCounts().lost + configurationCounts().lost + markerCounts().lost +
           estimateCounts().lost;
}

void RecordTap::pushWrench(const WrenchSample& s, std::int64_t takenNs, bool skipped) noexcept {
    WrenchRecord r;
    r.sample = s;
    r.takenNs = takenNs;
    r.skipped = skipped;
    m_wrenchCounts.add(m_wrenches.tryPush(r));
}

void RecordTap::pushConfiguration(int device, bool used, bool refused, const ConfigurationSample& c,
                                  std::int64_t takenNs) noexcept {
    m_config.device = device;
    m_config.used = used;
    m_config.refused = refused;
    m_config.sample = c;
    m_config.takenNs = takenNs;
    m_configCounts.add(m_configurations.tryPush(m_config));
}

void RecordTap::pushMarkers(int device, const MarkerFrame& f, std::int64_t takenNs) noexcept {
    m_marker.device = device;
    m_marker.frame = f;
    m_marker.takenNs = takenNs;
    m_markerCounts.add(m_markers.tryPush(m_marker));
}

void RecordTap::pushEstimate(std::int64_t sequence, double t, std::int64_t hostNs,
                             EstimateStatus status, const Pose& tip_B) noexcept {
    if (!m_options.estimates) return;
    EstimateRecord r;  // pose NaN by default
    r.sequence = sequence;
    r.t = t;
    r.hostNs = hostNs;
    r.status = status;
    if (status == EstimateStatus::Ok) {
        r.p_B = tip_B.p;
        r.R_B = tip_B.R;
    }
    m_estimateCounts.add(m_estimates.tryPush(r));
}

void RecordTap::markAttached(std::int64_t nowNs) noexcept {
    if (m_attachedNs.load(std::memory_order_relaxed) == 0)
        m_attachedNs.store(nowNs, std::memory_order_release);
    m_releasedNs.store(0, std::memory_order_release);
}

void RecordTap::markReleased(std::int64_t nowNs) noexcept {
    m_releasedNs.store(nowNs, std::memory_order_release);
}

}  // namespace ctr::pipeline
