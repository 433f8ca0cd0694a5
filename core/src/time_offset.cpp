#include "ctr/time_offset.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace ctr {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void checkTimes(const std::vector<double>& t, std::size_t values, const char* what) {
    if (t.size() != values)
        throw std::invalid_argument(std::string(what) + ": " + std::to_string(t.size()) +
                                    " times for " + std::to_string(values) + " values");
    for (std::size_t i = 0; i < t.size(); ++i) {
        if (!std::isfinite(t[i]) || (i > 0 && !(t[i] > t[i - 1])))
            throw std::invalid_argument(std::string(what) + ": time " + std::to_string(i) +
                                        " is not finite or does not increase");
    }
}

/// A signal on a uniform grid: value i at t0 + i * step, NaN where it is unknown.
struct Grid {
    double t0 = 0;
    std::vector<double> v;
    std::size_t valid = 0;
};

/// Linear interpolation between consecutive finite samples, across gaps of at most
/// 4 * max(step, median sample interval).
Grid resample(const std::vector<double>& t, const std::vector<double>& v, double step) {
    std::vector<std::size_t> ok;
    for (std::size_t i = 0; i < v.size(); ++i)
        if (std::isfinite(v[i])) ok.push_back(i);
    Grid g;
    if (ok.size() < 2) return g;
    std::vector<double> dt;
    for (std::size_t i = 1; i < t.size(); ++i) dt.push_back(t[i] - t[i - 1]);
    std::nth_element(dt.begin(), dt.begin() + static_cast<std::ptrdiff_t>(dt.size() / 2), dt.end());
    const double maxGap = 4 * std::max(step, dt[dt.size() / 2]);
    g.t0 = t[ok.front()];
    const auto n = static_cast<std::size_t>(std::floor((t[ok.back()] - g.t0) / step)) + 1;
    g.v.assign(n, kNaN);
    std::size_t a = 0;  // index into ok: the pair (ok[a], ok[a + 1]) brackets the grid time
    for (std::size_t i = 0; i < n; ++i) {
        const double ti = g.t0 + static_cast<double>(i) * step;
        while (a + 2 < ok.size() && t[ok[a + 1]] < ti) ++a;
        const double ta = t[ok[a]], tb = t[ok[a + 1]];
        if (ti < ta || ti > tb || tb - ta > maxGap) continue;
        const double f = (ti - ta) / (tb - ta);
        g.v[i] = (1 - f) * v[ok[a]] + f * v[ok[a + 1]];
        ++g.valid;
    }
    return g;
}

}  // namespace

std::vector<double> pointSpeed(const std::vector<double>& t, const std::vector<Vec3>& p) {
    if (t.size() != p.size())
        throw std::invalid_argument("pointSpeed: " + std::to_string(t.size()) + " times for " +
                                    std::to_string(p.size()) + " positions");
    const std::size_t n = t.size();
    std::vector<double> out(n, kNaN);
    if (n < 2) return out;
    for (std::size_t i = 0; i < n; ++i) {
        const std::size_t a = i == 0 ? 0 : i - 1, b = i + 1 == n ? i : i + 1;
        out[i] = (p[b] - p[a]).norm() / (t[b] - t[a]);  // NaN if either position is NaN
    }
    return out;
}

TimeOffset estimateTimeOffset(const std::vector<double>& tFile, const std::vector<double>& vFile,
                              const std::vector<double>& tSession,
                              const std::vector<double>& vSession,
                              const TimeOffsetOptions& options) {
    checkTimes(tFile, vFile.size(), "estimateTimeOffset (file)");
    checkTimes(tSession, vSession.size(), "estimateTimeOffset (session)");
    if (!(options.step > 0) || !std::isfinite(options.step) || !(options.maxAbsOffset >= 0) ||
        !std::isfinite(options.maxAbsOffset) || !(options.minOverlap > 0) ||
        !(options.minOverlap <= 1))
        throw std::invalid_argument(
            "estimateTimeOffset: step must be > 0 s, maxAbsOffset >= 0 s, minOverlap in (0, 1]");
    const double step = options.step;
    const Grid f = resample(tFile, vFile, step), s = resample(tSession, vSession, step);

    // Lag d pairs session sample j with file sample j - d: offset base + d * step.
    const double base = s.t0 - f.t0;
    const auto dMin = static_cast<long>(std::ceil((-options.maxAbsOffset - base) / step));
    const auto dMax = static_cast<long>(std::floor((options.maxAbsOffset - base) / step));
    const double need = std::max(3.0, options.minOverlap *
                                          static_cast<double>(std::min(f.valid, s.valid)));
    const auto nf = static_cast<long>(f.v.size()), ns = static_cast<long>(s.v.size());
    const auto correlationAt = [&](long d, std::size_t& count) {
        double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
        count = 0;
        const long jBegin = std::max(0L, d), jEnd = std::min(ns, nf + d);
        for (long j = jBegin; j < jEnd; ++j) {
            const double x = s.v[static_cast<std::size_t>(j)];
            const double y = f.v[static_cast<std::size_t>(j - d)];
            if (std::isnan(x) || std::isnan(y)) continue;
            ++count;
            sx += x;
            sy += y;
            sxx += x * x;
            syy += y * y;
            sxy += x * y;
        }
        if (static_cast<double>(count) < need) return kNaN;
        const double c = static_cast<double>(count);
        const double vx = sxx - sx * sx / c, vy = syy - sy * sy / c;
        if (!(vx > 0) || !(vy > 0)) return kNaN;
        return (sxy - sx * sy / c) / std::sqrt(vx * vy);
    };

    long best = 0;
    double bestC = -2;
    std::size_t bestCount = 0;
    for (long d = dMin; d <= dMax; ++d) {
        std::size_t count = 0;
        const double c = correlationAt(d, count);
        if (!std::isnan(c) && c > bestC) {
            bestC = c;
            best = d;
            bestCount = count;
        }
    }
    if (bestC < -1.5)
        throw std::runtime_error("no offset in [-" + std::to_string(options.maxAbsOffset) + ", " +
                                 std::to_string(options.maxAbsOffset) +
                                 "] s gives an overlap of both signals of at least " +
                                 std::to_string(options.minOverlap) +
                                 " of the shorter one with motion in it");
    TimeOffset out;
    out.offset = base + static_cast<double>(best) * step;
    out.correlation = bestC;
    out.samples = bestCount;
    // Sub-step: the vertex of the parabola through the peak and its two neighbours.
    std::size_t unused = 0;
    const double cm = correlationAt(best - 1, unused), cp = correlationAt(best + 1, unused);
    const double curvature = cm - 2 * bestC + cp;
    if (std::isfinite(cm) && std::isfinite(cp) && curvature < 0) {
        const double delta = std::clamp(0.5 * (cm - cp) / curvature, -0.5, 0.5);
        out.offset += delta * step;
    }
    return out;
}

}  // namespace ctr
