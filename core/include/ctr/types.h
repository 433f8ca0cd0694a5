#pragma once
/// Basic value types shared by all of ctr_core. SI units throughout (m, N, N·m, rad, s).
/// Frame names follow Drake's habit: p_BT is the tip position in the base frame B, R_WB the base
/// orientation in the world frame W, f_S a force expressed in the sensor frame S.

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace ctr {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;

/// Maximum number of tubes of one robot. Fixed so that configurations, segment lists and samples
/// are plain values that never touch the heap.
inline constexpr int kMaxTubes = 8;

/// A force and a moment, in one frame, moment about that frame's origin (unless stated).
struct Wrench {
    Vec3 force = Vec3::Zero();   ///< N
    Vec3 moment = Vec3::Zero();  ///< N·m

    static Wrench fromVec6(const Vec6& v) { return {v.head<3>(), v.tail<3>()}; }
    Vec6 toVec6() const {
        Vec6 v;
        v << force, moment;
        return v;
    }
    bool allFinite() const { return force.allFinite() && moment.allFinite(); }
};

/// A rigid transform x_A = p + R x_B (position in metres, R orthonormal).
struct Pose {
    Vec3 p = Vec3::Zero();
    Mat3 R = Mat3::Identity();

    Vec3 apply(const Vec3& x) const { return p + R * x; }
    Pose compose(const Pose& other) const { return {p + R * other.p, R * other.R}; }
};

}  // namespace ctr
