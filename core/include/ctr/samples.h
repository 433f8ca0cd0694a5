#pragma once
/// Typed, timestamped samples that devices produce and the estimator consumes. Plain values
/// (no heap), so they travel through lock-free queues between threads. Each carries two times:
/// `t`, the device's own sample time in seconds (its clock: simulated time, a sensor's sample
/// counter), and `hostNs`, the host's steady clock (steadyNowNs()) when the sample was acquired,
/// the one clock every device of a rig shares, so that samples of different devices can be
/// aligned. `sequence` counts a device's samples from 0 so that a consumer can see loss and
/// order.

#include <array>
#include <chrono>
#include <cstdint>

#include "ctr/configuration.h"

namespace ctr {

/// The host's steady clock in nanoseconds: the time base of hostNs for every device.
inline std::int64_t steadyNowNs() noexcept {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

/// Per-sample flags a device sets (WrenchSample::flags); they travel with the sample and make
/// its status (never an estimate): Saturated -> EstimateStatus::Saturated (an axis at the
/// sensor's limit, as the hardware reports it), DeviceError -> EstimateStatus::DeviceError.
namespace SampleFlag {
inline constexpr std::uint32_t Saturated = 1u << 0;
inline constexpr std::uint32_t DeviceError = 1u << 1;
}  // namespace SampleFlag

struct WrenchSample {
    std::int64_t sequence = 0;
    double t = 0;             ///< s, the device's clock
    std::int64_t hostNs = 0;  ///< host steady clock at acquisition; 0: stamped when pushed
    Wrench raw_S;  ///< as the sensor reports it (sensor frame, before calibration)
    std::uint32_t flags = 0;  ///< SampleFlag bits
};

/// The tube configuration a drive reports (or a simulator commands), from time t on.
struct ConfigurationSample {
    std::int64_t sequence = 0;
    double t = 0;             ///< s, the device's clock
    std::int64_t hostNs = 0;  ///< host steady clock at acquisition; 0: stamped when pushed
    Configuration q;
};

inline constexpr int kMaxMarkers = 64;

/// Tracked marker positions, world frame.
struct MarkerFrame {
    std::int64_t sequence = 0;
    double t = 0;             ///< s, the device's clock
    std::int64_t hostNs = 0;  ///< host steady clock at acquisition; 0: stamped when pushed
    int count = 0;
    std::array<Vec3, kMaxMarkers> p_W{};   ///< m, NaN for a dropped marker (never zero)
    std::array<double, kMaxMarkers> s{};   ///< arc length on the robot (simulated truth), m
};

}  // namespace ctr
