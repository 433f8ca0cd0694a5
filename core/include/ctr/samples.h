#pragma once
/// Typed, timestamped samples that devices produce and the estimator consumes. Plain values
/// (no heap), so they travel through lock-free queues between threads. Times are the device's
/// sample times in seconds; `sequence` counts a device's samples from 0 so that a consumer can
/// see loss and order.

#include <array>
#include <cstdint>

#include "ctr/configuration.h"

namespace ctr {

struct WrenchSample {
    std::int64_t sequence = 0;
    double t = 0;  ///< s
    Wrench raw_S;  ///< as the sensor reports it (sensor frame, before calibration)
};

/// The tube configuration a drive reports (or a simulator commands), from time t on.
struct ConfigurationSample {
    std::int64_t sequence = 0;
    double t = 0;
    Configuration q;
};

inline constexpr int kMaxMarkers = 64;

/// Tracked marker positions, world frame.
struct MarkerFrame {
    std::int64_t sequence = 0;
    double t = 0;
    int count = 0;
    std::array<Vec3, kMaxMarkers> p_W{};   ///< m, NaN for a dropped marker (never zero)
    std::array<double, kMaxMarkers> s{};   ///< arc length on the robot (simulated truth), m
};

}  // namespace ctr
