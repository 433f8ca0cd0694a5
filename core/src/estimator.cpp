#include "ctr/estimator.h"

#include <cmath>
#include <cstdio>

#include "ctr/detail/sincos.h"

namespace ctr {

const char* toString(Scheme scheme) {
    switch (scheme) {
        case Scheme::Paper: return "paper";
        case Scheme::Midpoint: return "midpoint";
        case Scheme::Midpoint2: return "midpoint2";
    }
    return "unknown";
}

bool parseScheme(const std::string& name, Scheme& out) {
    for (Scheme s : {Scheme::Paper, Scheme::Midpoint, Scheme::Midpoint2}) {
        if (name == toString(s)) {
            out = s;
            return true;
        }
    }
    return false;
}

// Turn-per-link bounds (CONVENTIONS.md, "Validity"). Each scheme's stated tolerance is its
// discretisation error at the tip (against the same scheme with 4000 links per segment) as a
// fraction of the robot's length:
//   paper and midpoint: 2.7 %, the paper's reported accuracy (both are first order in the
//                       turn per link for bending out of the pre-curvature's plane);
//   midpoint2:          0.1 % (second order in any plane).
// Measured over the three example robots, 5..200 links per segment, tip forces 0..4 N in and
// out of the bending plane, outer tubes at 0, 1 and 2.5 rad (5616 cases; tst_estimator
// "turnBound" repeats a subset): the worst error is 0.73 theta (paper), 0.51 theta (midpoint)
// and 0.25 theta^2 (midpoint2), theta the largest turn of one link (rad). The bounds solve
// error = tolerance with those constants, rounded down: 0.037 -> 0.035, 0.053 -> 0.05,
// 0.063 -> 0.06 rad. At the default 50 links the examples turn 0.014-0.028 rad per link.
double turnBound(Scheme scheme) noexcept {
    switch (scheme) {
        case Scheme::Paper: return 0.035;
        case Scheme::Midpoint: return 0.05;
        case Scheme::Midpoint2: return 0.06;
    }
    return 0.0;
}

std::string describe(const EstimateResult& result, const Robot& robot) {
    char text[256];
    if (result.status == EstimateStatus::BeyondStrain && result.strainTube >= 0 &&
        result.strainTube < robot.tubeCount()) {
        const Tube& tube = robot.tubes[static_cast<std::size_t>(result.strainTube)];
        std::snprintf(text, sizeof text,
                      "%s: tube %d '%.40s': bending strain %.3g %% > max_strain %.3g %% at s = "
                      "%.1f mm",
                      statusWord(result.status), result.strainTube + 1, tube.name.c_str(),
                      100.0 * result.strainRatio * tube.maxStrain, 100.0 * tube.maxStrain,
                      1000.0 * result.strainS);
        return text;
    }
    if (result.status == EstimateStatus::BeyondLinkBound) {
        std::snprintf(text, sizeof text,
                      "%s: a link turns %.3g rad, more than the scheme's bound %.3g rad (use more "
                      "links)",
                      statusWord(result.status), result.maxTurn, result.turnBound);
        return text;
    }
    return std::string(statusWord(result.status)) + ": " + toString(result.status);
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

/// The per-link recursion for one segment, written on scalars so that the serial chain (moment
/// -> angles -> next moment) stays in registers; the compiler keeps Eigen's 3x3 temporaries on
/// the stack, which costs store-to-load latency on that chain (measured: about 10 %).
///
/// Step 1's internal moment m_k = m0 - p_k x f0 - G_k + p_k x W_k (G_k = sum c_q x w_q,
/// W_k = sum w_q over the links passed) obeys, link by link (c_k = p_k + l t / 2,
/// p_{k+1} = p_k + l t, t the step direction):
///     m_{k+1} = m_k - t x B_k,   B_k = l (d_k - w / 2),   d_k = f0 - W_k.
/// Carried in the joint's own frame, mJ = R_k^T m_k, this is
///     mJ_{k+1} = Q^T (mJ_k - v x R_k^T B_k),   R_{k+1} = R_k Q,   v = R_k^T t,
/// with Q = Rot_z Rot_y Rot_x of the link: the same O(total links) arithmetic as running sums,
/// but R, p and d are updated off the serial chain. The recursion is latency bound.
struct ChainState {
    double p[3];     // joint position, B
    double r[3][3];  // joint frame R (row, column), B
    double d[3];     // f0 - W_k, B
    double mJ[3];    // internal moment in the joint frame
};

/// cos(x) and sin(x)/x from y = x^2 (no square root, no division at small angles): the
/// rotation exponential through its half-angle quaternion needs exactly these.
inline void cosSincFromSquare(double y, double& c, double& sinc) noexcept {
    if (y <= 0.09) {  // |x| <= 0.3: Taylor to x^14, truncation < 0.3^14 / 14! < 1e-18
        c = 1.0 + y * (-0.5 + y * (1.0 / 24 + y * (-1.0 / 720 + y * (1.0 / 40320 + y * (
                -1.0 / 3628800 + y * (1.0 / 479001600 + y * (-1.0 / 87178291200)))))));
        sinc = 1.0 + y * (-1.0 / 6 + y * (1.0 / 120 + y * (-1.0 / 5040 + y * (1.0 / 362880 + y * (
                -1.0 / 39916800 + y * (1.0 / 6227020800 + y * (-1.0 / 1307674368000)))))));
    } else {
        const double x = std::sqrt(y);
        c = std::cos(x);
        sinc = std::sin(x) / x;
    }
}

/// The quaternion of exp(theta^ / 2): (cos(|theta|/4), sin(|theta|/4) theta / |theta|).
inline void halfQuaternion(const double th[3], double h[4]) noexcept {
    double c, sinc;
    cosSincFromSquare((th[0] * th[0] + th[1] * th[1] + th[2] * th[2]) / 16.0, c, sinc);
    const double k = 0.25 * sinc;  // sin(x) / |theta| with x = |theta| / 4
    h[0] = c, h[1] = k * th[0], h[2] = k * th[1], h[3] = k * th[2];
}

/// Rotation matrix (row-major) of a unit quaternion (w, x, y, z).
inline void quaternionMatrix(const double h[4], double q[3][3]) noexcept {
    const double w = h[0], x = h[1], y = h[2], z = h[3];
    q[0][0] = 1 - 2 * (y * y + z * z), q[0][1] = 2 * (x * y - w * z), q[0][2] = 2 * (x * z + w * y);
    q[1][0] = 2 * (x * y + w * z), q[1][1] = 1 - 2 * (x * x + z * z), q[1][2] = 2 * (y * z - w * x);
    q[2][0] = 2 * (x * z - w * y), q[2][1] = 2 * (y * z + w * x), q[2][2] = 1 - 2 * (x * x + y * y);
}

/// exp(theta^) as Q and exp(theta^ / 2) e_z as v, through the half-angle quaternion h and its
/// square h^2 = (w^2 - |xyz|^2, 2 w xyz): one cos/sinc pair for both rotations.
inline void expAndHalfStep(const double th[3], double q[3][3], double v[3]) noexcept {
    double h[4];
    halfQuaternion(th, h);
    const double w = h[0], x = h[1], y = h[2], z = h[3];
    v[0] = 2.0 * (x * z + w * y);  // third column of R(h)
    v[1] = 2.0 * (y * z - w * x);
    v[2] = 1.0 - 2.0 * (x * x + y * y);
    const double full[4] = {w * w - (x * x + y * y + z * z), 2 * w * x, 2 * w * y, 2 * w * z};
    quaternionMatrix(full, q);
}

/// What the validity envelope needs of one segment (CONVENTIONS.md, "Validity"): for each tube
/// present, its pre-curvature u*_i here (0 on a straight part; x, y in the untwisted link frame
/// that Algorithm 1 carries) and c_i = (r_i / max_strain_i)^2, so that the strain ratio of a
/// link of bending curvature u is sqrt(c_i |u - u*_i|^2).
struct SegmentEnvelope {
    int count = 0;
    int tube[kMaxTubes] = {};
    double ux[kMaxTubes] = {}, uy[kMaxTubes] = {}, c[kMaxTubes] = {};
};

/// The largest strain ratio^2 and turn^2 seen so far, and where.
struct EnvelopeTrack {
    double strain2 = 0;
    int strainTube = -1;
    int strainJoint = 0;
    double turn2 = 0;
};

/// Strain and turn of one link: u = theta_xy / l is the link's bending curvature.
inline void trackLink(const SegmentEnvelope& env, double invL, double thx, double thy, double thz,
                      int joint, EnvelopeTrack& t) noexcept {
    const double turn2 = thx * thx + thy * thy + thz * thz;
    t.turn2 = turn2 > t.turn2 ? turn2 : t.turn2;
    const double ux = thx * invL, uy = thy * invL;
    for (int i = 0; i < env.count; ++i) {
        const double dx = ux - env.ux[i], dy = uy - env.uy[i];
        const double r2 = env.c[i] * (dx * dx + dy * dy);
        if (r2 > t.strain2) {
            t.strain2 = r2;
            t.strainTube = env.tube[i];
            t.strainJoint = joint;
        }
    }
}

template <Scheme kScheme>
inline void walkSegment(const Segment& sg, int n, const Vec3& g_B, const SegmentEnvelope& env,
                        ChainState& c, Backbone& b, int& j, int segIndex,
                        EnvelopeTrack& track) noexcept {
    const double l = sg.length() / n;
    // Virtual joint springs xi = EI / l, GJ / l (the paper's eq. 3 writes EI: a typo).
    const double invXiB = l / sg.EI, invXiT = l / sg.GJ;
    const double ulx = sg.u.x() * l, uly = sg.u.y() * l, ulz = sg.u.z() * l;  // eq. 4
    const double ml = sg.massPerLength * l;                                   // eq. 8
    const double invL = 1.0 / l;
    const double w[3] = {ml * g_B.x(), ml * g_B.y(), ml * g_B.z()};
    double(&r)[3][3] = c.r;
    double* const mJ = c.mJ;
    for (int k = 0; k < n; ++k) {
        // R_k^T B_k, off the chain.
        double B[3], bJ[3];
        for (int i = 0; i < 3; ++i) B[i] = l * (c.d[i] - 0.5 * w[i]);
        for (int i = 0; i < 3; ++i) bJ[i] = r[0][i] * B[0] + r[1][i] * B[1] + r[2][i] * B[2];
        double q[3][3];  // the link's rotation Q: R_{k+1} = R_k Q
        double v[3];     // step direction in the joint frame
        if constexpr (kScheme == Scheme::Midpoint2) {
            // Predictor: the link's rotation vector from the joint's moment gives the link's
            // middle frame R_k H, H = exp(theta/2), and point c~ = p_k + (l/2) R_k H e_z. The
            // moment there is m(c~) = m_k - (c~ - p_k) x (d_k - w/4) (the half link's weight w/2
            // acts at its own middle). The corrector turns by theta = K^-1 m(c~) + u l, with
            // m(c~) in the middle frame, as one rotation exponential: splitting a turn into
            // z, y, x, or taking the moment in the joint frame, costs O(theta^2) per link.
            const double th0[3] = {mJ[0] * invXiB + ulx, mJ[1] * invXiB + uly,
                                   mJ[2] * invXiT + ulz};
            double h0[4], H[3][3];
            halfQuaternion(th0, h0);
            quaternionMatrix(h0, H);
            const double vPred[3] = {H[0][2], H[1][2], H[2][2]};
            double D[3], dJ[3];
            for (int i = 0; i < 3; ++i) D[i] = 0.5 * l * (c.d[i] - 0.25 * w[i]);
            for (int i = 0; i < 3; ++i) dJ[i] = r[0][i] * D[0] + r[1][i] * D[1] + r[2][i] * D[2];
            const double mMid[3] = {mJ[0] - (vPred[1] * dJ[2] - vPred[2] * dJ[1]),
                                    mJ[1] - (vPred[2] * dJ[0] - vPred[0] * dJ[2]),
                                    mJ[2] - (vPred[0] * dJ[1] - vPred[1] * dJ[0])};
            double mC[3];  // H^T mMid: the moment in the link's middle frame
            for (int i = 0; i < 3; ++i) mC[i] = H[0][i] * mMid[0] + H[1][i] * mMid[1] + H[2][i] * mMid[2];
            const double th[3] = {mC[0] * invXiB + ulx, mC[1] * invXiB + uly, mC[2] * invXiT + ulz};
            expAndHalfStep(th, q, v);
            trackLink(env, invL, th[0], th[1], th[2], j + 1, track);
        } else {
        // Steps 2-4 in the joint frame: after turning by theta_z the frame's y axis sees
        // cos(tz) mJy - sin(tz) mJx; after theta_y its x axis sees cos(ty) mx1 - sin(ty) mJz.
        const double tz = mJ[2] * invXiT + ulz;
        double sz, cz, sy, cy, sx, cx;
        sinCos(tz, sz, cz);
        const double ty = (cz * mJ[1] - sz * mJ[0]) * invXiB + uly;
        sinCos(ty, sy, cy);
        const double mx1 = cz * mJ[0] + sz * mJ[1];  // x after the z turn
        const double tx = (cy * mx1 - sy * mJ[2]) * invXiB + ulx;
        sinCos(tx, sx, cx);
        trackLink(env, invL, tx, ty, tz, j + 1, track);
        // Q = Rot_z(tz) Rot_y(ty) Rot_x(tx).
        const double czsy = cz * sy, szsy = sz * sy;
        q[0][0] = cz * cy, q[0][1] = czsy * sx - sz * cx, q[0][2] = czsy * cx + sz * sx;
        q[1][0] = sz * cy, q[1][1] = szsy * sx + cz * cx, q[1][2] = szsy * cx - cz * sx;
        q[2][0] = -sy, q[2][1] = cy * sx, q[2][2] = cy * cx;
        if constexpr (kScheme == Scheme::Paper) {
            // Step 5, the paper's order: along the new z axis, Q e_z.
            v[0] = q[0][2], v[1] = q[1][2], v[2] = q[2][2];
        } else {
            // Midpoint: along Rot_z(tz/2) Rot_y(ty/2) Rot_x(tx/2) e_z. The half angles'
            // sines/cosines are evaluated beside the full ones (not derived from them), which
            // keeps them off the serial chain.
            double hsz, hcz, hsy, hcy, hsx, hcx;
            sinCos(0.5 * tz, hsz, hcz);
            sinCos(0.5 * ty, hsy, hcy);
            sinCos(0.5 * tx, hsx, hcx);
            v[0] = hcz * hsy * hcx + hsz * hsx;
            v[1] = hsz * hsy * hcx - hcz * hsx;
            v[2] = hcy * hcx;
        }
        }
        // mJ <- Q^T (mJ - v x bJ)
        const double u0 = mJ[0] - (v[1] * bJ[2] - v[2] * bJ[1]);
        const double u1 = mJ[1] - (v[2] * bJ[0] - v[0] * bJ[2]);
        const double u2 = mJ[2] - (v[0] * bJ[1] - v[1] * bJ[0]);
        for (int i = 0; i < 3; ++i) mJ[i] = q[0][i] * u0 + q[1][i] * u1 + q[2][i] * u2;
        // p <- p + l R v;  R <- R Q;  d <- d - w.
        for (int i = 0; i < 3; ++i) {
            c.p[i] += l * (r[i][0] * v[0] + r[i][1] * v[1] + r[i][2] * v[2]);
            const double r0 = r[i][0], r1 = r[i][1], r2 = r[i][2];
            for (int col = 0; col < 3; ++col)
                r[i][col] = r0 * q[0][col] + r1 * q[1][col] + r2 * q[2][col];
            c.d[i] -= w[i];
        }
        ++j;
        b.s[j] = sg.sBegin + (k + 1) * l;
        b.p_B[j] = Vec3(c.p[0], c.p[1], c.p[2]);
        Mat3& R = b.R_B[j];
        for (int i = 0; i < 3; ++i)
            for (int col = 0; col < 3; ++col) R(i, col) = r[i][col];
        b.segment[j] = segIndex;
    }
    b.s[j] = sg.sEnd;  // exact segment end, free of rounding in (k + 1) l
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
    const Vec3 g_B = opt.gravity ? robot.gravity_B() : Vec3::Zero();
    const Vec3& f0 = w_B.force;
    const Vec3& m0 = w_B.moment;

    ChainState c{{0, 0, 0}, {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, {f0.x(), f0.y(), f0.z()},
                 {m0.x(), m0.y(), m0.z()}};  // R_0 = I, so mJ_0 = m0
    EnvelopeTrack track;
    int j = 0;
    b.s[0] = 0.0;
    b.p_B[0].setZero();
    b.R_B[0].setIdentity();
    b.segment[0] = 0;
    for (int seg = 0; seg < ws.segments.count; ++seg) {
        const Segment& sg = ws.segments.items[seg];
        SegmentEnvelope env;
        for (int i = 0; i < robot.tubeCount(); ++i) {
            if (!(sg.present & (1u << i))) continue;
            const Tube& tube = robot.tubes[static_cast<std::size_t>(i)];
            const double k = (sg.curved & (1u << i)) ? tube.curvature : 0.0;
            const double a = q.alpha[static_cast<std::size_t>(i)];
            const double rOverEps = 0.5 * tube.outerDiameter / tube.maxStrain;
            env.tube[env.count] = i;
            env.ux[env.count] = -k * std::sin(a);  // u*_i, CONVENTIONS.md
            env.uy[env.count] = k * std::cos(a);
            env.c[env.count] = rOverEps * rOverEps;
            ++env.count;
        }
        switch (opt.scheme) {
            case Scheme::Paper:
                walkSegment<Scheme::Paper>(sg, n, g_B, env, c, b, j, seg, track);
                break;
            case Scheme::Midpoint:
                walkSegment<Scheme::Midpoint>(sg, n, g_B, env, c, b, j, seg, track);
                break;
            case Scheme::Midpoint2:
                walkSegment<Scheme::Midpoint2>(sg, n, g_B, env, c, b, j, seg, track);
                break;
        }
    }
    b.count = j + 1;
    result.strainRatio = std::sqrt(track.strain2);
    result.strainTube = track.strainTube;
    result.strainS = b.s[track.strainJoint];
    result.maxTurn = std::sqrt(track.turn2);
    result.turnBound = turnBound(opt.scheme);
    if (!b.p_B[j].allFinite() || !b.R_B[j].allFinite() || !std::isfinite(track.turn2) ||
        !std::isfinite(track.strain2)) {
        b.count = 0;
        result.status = EstimateStatus::NonFiniteResult;
        return result;
    }
    result.joints = b.count;
    // The envelope (CONVENTIONS.md, "Validity"): strain first, it is the physical bound.
    if (result.strainRatio > 1.0) {
        result.status = EstimateStatus::BeyondStrain;
    } else if (result.maxTurn > result.turnBound) {
        result.status = EstimateStatus::BeyondLinkBound;
    }
    return result;
}

EstimateResult estimateFromSensor(const Robot& robot, const Configuration& q, const Wrench& raw_S,
                                  EstimatorWorkspace& ws) noexcept {
    return estimate(robot, q, robot.sensor.toBase(raw_S), ws);
}

}  // namespace ctr
