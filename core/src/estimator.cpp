#include "ctr/estimator.h"

#include <cmath>

#include "ctr/detail/sincos.h"

namespace ctr {

const char* toString(EstimateStatus status) {
    switch (status) {
        case EstimateStatus::Ok:
            return "ok";
        case EstimateStatus::NonFiniteWrench:
            return "base wrench is not finite (NaN or infinity)";
        case EstimateStatus::InvalidConfiguration:
            return "invalid tube configuration";
        case EstimateStatus::NonFiniteResult:
            return "estimate is not finite (absurd load?)";
    }
    return "unknown";
}

EstimatorWorkspace::EstimatorWorkspace(const Robot& robot, const EstimatorOptions& options)
    : m_options(options) {
    if (options.linksPerSegment < 1 || options.linksPerSegment > kMaxLinksPerSegment)
        throw std::invalid_argument("links per segment must be in 1.." +
                                    std::to_string(kMaxLinksPerSegment) + ", got " +
                                    std::to_string(options.linksPerSegment));
    const int tubes = robot.tubeCount() > 0 ? robot.tubeCount() : 1;
    m_capacity = 2 * tubes * options.linksPerSegment + 1;
    backbone.s.resize(m_capacity);
    backbone.p_B.resize(m_capacity);
    backbone.R_B.resize(m_capacity);
    backbone.segment.resize(m_capacity);
}

namespace {

using detail::sinCos;

/// Q = Rot_z(a) Rot_y(b) Rot_x(c) from the angles' sines and cosines.
inline Mat3 rotZYX(double sz, double cz, double sy, double cy, double sx, double cx) {
    Mat3 Q;
    Q << cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx,  //
        sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx,   //
        -sy, cy * sx, cy * cx;
    return Q;
}

}  // namespace

EstimateResult estimate(const Robot& robot, const Configuration& q, const Wrench& w_B,
                        EstimatorWorkspace& ws) noexcept {
    EstimateResult result;
    Backbone& b = ws.backbone;
    b.count = 0;
    if (!w_B.allFinite()) {
        result.status = EstimateStatus::NonFiniteWrench;
        return result;
    }
    result.config = computeSegments(robot, q, ws.segments);
    if (!result.config.ok()) {
        result.status = EstimateStatus::InvalidConfiguration;
        return result;
    }

    const EstimatorOptions& opt = ws.options();
    const int n = opt.linksPerSegment;
    const bool midpoint = opt.scheme == Scheme::Midpoint;
    const Vec3 g_B = opt.gravity ? robot.gravity_B() : Vec3::Zero();
    const Vec3& f0 = w_B.force;
    const Vec3& m0 = w_B.moment;

    Vec3 p = Vec3::Zero();
    Mat3 R = Mat3::Identity();
    // Step 1's m_k = m0 - p_k x f0 - G_k + p_k x W_k, with G_k = sum c_q x w_q and W_k = sum w_q
    // over the links passed, regrouped as (m0 - G_k) - p_k x (f0 - W_k): the two running sums
    // are kept as a = m0 - G_k and d = f0 - W_k, so the estimate stays O(total links).
    Vec3 a = m0;
    Vec3 d = f0;
    int j = 0;
    b.s[0] = 0.0;
    b.p_B[0] = p;
    b.R_B[0] = R;
    b.segment[0] = 0;

    for (int seg = 0; seg < ws.segments.count; ++seg) {
        const Segment& sg = ws.segments.items[seg];
        const double l = sg.length() / n;
        // Virtual joint springs xi = EI / l, GJ / l (the paper's eq. 3 writes EI: a typo).
        const double invXiB = l / sg.EI;
        const double invXiT = l / sg.GJ;
        const Vec3 ul = sg.u * l;                   // pre-curvature angles per link (eq. 4)
        const Vec3 w = sg.massPerLength * l * g_B;  // weight of one link (eq. 8)
        for (int k = 0; k < n; ++k) {
            // Step 1: internal moment at the joint, from the base wrench minus the loads passed.
            const Vec3 m = a - p.cross(d);
            // Steps 2-4 with the moment in the joint's own frame, m_J = R^T m: after turning by
            // theta_z the frame's y axis sees -sin(tz) m_Jx + cos(tz) m_Jy, and so on. This keeps
            // the sequential dependency (z, then y, then x) a chain of scalars; R is updated once.
            const Vec3 mJ = R.transpose() * m;
            const double tz = mJ.z() * invXiT + ul.z();
            double sz, cz, sy, cy, sx, cx;
            Vec3 tangent;
            if (!midpoint) {
                sinCos(tz, sz, cz);
                const double ty = (cz * mJ.y() - sz * mJ.x()) * invXiB + ul.y();
                sinCos(ty, sy, cy);
                const double mx1 = cz * mJ.x() + sz * mJ.y();  // x after the z turn
                const double tx = (cy * mx1 - sy * mJ.z()) * invXiB + ul.x();
                sinCos(tx, sx, cx);
                R = (R * rotZYX(sz, cz, sy, cy, sx, cx)).eval();
                tangent = R.col(2);  // step 5: along the new z axis
            } else {
                // Same angles; step along R Rot_z(tz/2) Rot_y(ty/2) Rot_x(tx/2) e_z. Half-angle
                // sines/cosines are computed and doubled (sin 2a = 2 s c, cos 2a = 1 - 2 s^2),
                // so the scheme costs the same three sinCos per link as the paper's.
                double hsz, hcz, hsy, hcy, hsx, hcx;
                sinCos(0.5 * tz, hsz, hcz);
                sz = 2.0 * hsz * hcz;
                cz = 1.0 - 2.0 * hsz * hsz;
                const double ty = (cz * mJ.y() - sz * mJ.x()) * invXiB + ul.y();
                sinCos(0.5 * ty, hsy, hcy);
                sy = 2.0 * hsy * hcy;
                cy = 1.0 - 2.0 * hsy * hsy;
                const double mx1 = cz * mJ.x() + sz * mJ.y();
                const double tx = (cy * mx1 - sy * mJ.z()) * invXiB + ul.x();
                sinCos(0.5 * tx, hsx, hcx);
                sx = 2.0 * hsx * hcx;
                cx = 1.0 - 2.0 * hsx * hsx;
                // Rot_z(a) Rot_y(b) Rot_x(c) e_z = (cz sy cx + sz sx, sz sy cx - cz sx, cy cx).
                const Vec3 halfZ(hcz * hsy * hcx + hsz * hsx, hsz * hsy * hcx - hcz * hsx,
                                 hcy * hcx);
                tangent = R * halfZ;
                R = (R * rotZYX(sz, cz, sy, cy, sx, cx)).eval();
            }
            const Vec3 pNext = p + l * tangent;
            a -= (0.5 * (p + pNext)).cross(w);
            d -= w;
            p = pNext;
            ++j;
            b.s[j] = sg.sBegin + (k + 1) * l;
            b.p_B[j] = p;
            b.R_B[j] = R;
            b.segment[j] = seg;
        }
        b.s[j] = sg.sEnd;  // exact segment end, free of rounding in (k + 1) l
    }
    b.count = j + 1;
    if (!p.allFinite() || !R.allFinite()) {
        b.count = 0;
        result.status = EstimateStatus::NonFiniteResult;
        return result;
    }
    result.joints = b.count;
    return result;
}

EstimateResult estimateFromSensor(const Robot& robot, const Configuration& q, const Wrench& raw_S,
                                  EstimatorWorkspace& ws) noexcept {
    return estimate(robot, q, robot.sensor.toBase(raw_S), ws);
}

}  // namespace ctr
