#pragma once
/// Piecewise-constant segments of the robot in front of the base (paper eq. 5-6 and 8,
/// CONVENTIONS.md "Segments"): in each segment the set of tubes present and their
/// curved/straight state is constant.

#include <array>
#include <cstdint>

#include "ctr/configuration.h"

namespace ctr {

struct Segment {
    double sBegin = 0;          ///< m, arc length from the base
    double sEnd = 0;            ///< m
    double EI = 0;              ///< N·m^2, sum of E_i I_i of the tubes present
    double GJ = 0;              ///< N·m^2, sum of G_i J_i
    Vec3 u = Vec3::Zero();      ///< 1/m, combined pre-curvature (sum E_i I_i u*_i) / EI, z = 0
    double massPerLength = 0;   ///< kg/m, sum rho_i A_i
    std::uint32_t present = 0;  ///< bit i set: tube i (0-based) is present
    std::uint32_t curved = 0;   ///< bit i set: tube i is in its curved part here

    double length() const { return sEnd - sBegin; }
};

/// At most 2 N segments: break points are 0, s_tip and at most 2 N - 1 ends in between.
inline constexpr int kMaxSegments = 2 * kMaxTubes;

struct SegmentList {
    std::array<Segment, kMaxSegments> items{};
    int count = 0;

    const Segment* begin() const { return items.data(); }
    const Segment* end() const { return items.data() + count; }
    double tipArcLength() const { return count ? items[count - 1].sEnd : 0.0; }
};

/// Break points closer than this (m) are merged: a segment shorter than 1 nm is noise.
inline constexpr double kSegmentMergeTolerance = 1e-9;

/// Fills `out` for a configuration. Checks the configuration first and returns the failed check
/// (with `out.count = 0`) if it is invalid. Never allocates or throws.
ConfigCheck computeSegments(const Robot& robot, const Configuration& q, SegmentList& out) noexcept;

/// u*_i = kappa_i (-sin alpha_i, cos alpha_i, 0): tube i's pre-curvature in the untwisted frame.
Vec3 precurvature(const Tube& tube, double alpha);

}  // namespace ctr
