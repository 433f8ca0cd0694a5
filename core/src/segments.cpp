#include "ctr/segments.h"

#include <algorithm>
#include <cmath>

namespace ctr {

Vec3 precurvature(const Tube& tube, double alpha) {
    return tube.curvature * Vec3(-std::sin(alpha), std::cos(alpha), 0.0);
}

ConfigCheck computeSegments(const Robot& robot, const Configuration& q, SegmentList& out) noexcept {
    out.count = 0;
    const ConfigCheck check = checkConfiguration(robot, q);
    if (!check.ok()) return check;

    const int n = robot.tubeCount();
    const double sTip = q.beta[0] + robot.tubes[0].length();

    // Break points: 0, s_tip, and every tube's straight/curved transition and distal end that
    // lies strictly inside (0, s_tip). At most 2 N + 1 of them.
    std::array<double, 2 * kMaxTubes + 2> breaks{};
    int nb = 0;
    breaks[nb++] = 0.0;
    breaks[nb++] = sTip;
    for (int i = 0; i < n; ++i) {
        const double ends[2] = {q.beta[i] + robot.tubes[i].straightLength,
                                q.beta[i] + robot.tubes[i].length()};
        for (double e : ends)
            if (e > 0.0 && e < sTip) breaks[nb++] = e;
    }
    std::sort(breaks.begin(), breaks.begin() + nb);

    double sPrev = breaks[0];
    for (int b = 1; b < nb; ++b) {
        const double sNext = breaks[b];
        if (sNext - sPrev < kSegmentMergeTolerance) continue;  // coincident break points
        Segment seg;
        seg.sBegin = sPrev;
        seg.sEnd = sNext;
        const double sMid = 0.5 * (sPrev + sNext);
        Vec3 weighted = Vec3::Zero();
        for (int i = 0; i < n; ++i) {
            const Tube& t = robot.tubes[i];
            if (sMid < q.beta[i] || sMid > q.beta[i] + t.length()) continue;
            const double ei = t.bendingStiffness();
            seg.present |= 1u << i;
            seg.EI += ei;
            seg.GJ += t.torsionalStiffness();
            seg.massPerLength += t.massPerLength();
            if (sMid > q.beta[i] + t.straightLength) {
                seg.curved |= 1u << i;
                weighted += ei * precurvature(t, q.alpha[i]);  // eq. 5, convention's u*_i
            }
        }
        seg.u = weighted / seg.EI;  // EI > 0: tube 1 is present everywhere in (0, s_tip)
        out.items[out.count++] = seg;
        sPrev = sNext;
    }
    // A final sliver shorter than the tolerance was merged away: end the last segment at s_tip.
    if (out.count > 0) out.items[out.count - 1].sEnd = sTip;
    return check;
}

}  // namespace ctr
