#include "ctr/marker_metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <set>

namespace ctr {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

Correspondence defaultCorrespondence(int count, double spacing) {
    if (count < 1) throw std::invalid_argument("correspondence: count must be >= 1");
    if (!std::isfinite(spacing) || !(spacing > 0))
        throw std::invalid_argument("correspondence: spacing must be finite and > 0 m");
    Correspondence c;
    for (int k = 0; k < count; ++k)
        c.push_back({"m" + std::to_string(k + 1), static_cast<double>(k) * spacing});
    return c;
}

void checkCorrespondence(const Correspondence& correspondence) {
    std::set<std::string> seen;
    for (std::size_t e = 0; e < correspondence.size(); ++e) {
        const MarkerCorrespondence& c = correspondence[e];
        const std::string where = "correspondence entry " + std::to_string(e + 1);
        if (c.name.empty()) throw std::invalid_argument(where + ": empty name");
        if (!seen.insert(c.name).second)
            throw std::invalid_argument(where + ": name '" + c.name + "' twice");
        if (!std::isfinite(c.sFromTipM) || c.sFromTipM < 0)
            throw std::invalid_argument(where + " ('" + c.name +
                                        "'): arc length from the tip must be finite and >= 0 m");
    }
}

int tipEntry(const Correspondence& correspondence) {
    int best = -1;
    for (std::size_t e = 0; e < correspondence.size(); ++e) {
        const double a = correspondence[e].sFromTipM;
        if (a <= kTipArcTolerance &&
            (best < 0 || a < correspondence[static_cast<std::size_t>(best)].sFromTipM))
            best = static_cast<int>(e);
    }
    return best;
}

MarkerMatch matchMarkers(const std::vector<std::string>& names,
                         const Correspondence& correspondence) {
    MarkerMatch m;
    m.entryOf.assign(names.size(), -1);
    for (std::size_t k = 0; k < names.size(); ++k) {
        for (std::size_t e = 0; e < correspondence.size(); ++e) {
            if (correspondence[e].name == names[k]) {
                m.entryOf[k] = static_cast<int>(e);
                m.byName = true;
                break;
            }
        }
    }
    if (!m.byName) {
        std::vector<std::size_t> fromTip(correspondence.size());
        std::iota(fromTip.begin(), fromTip.end(), std::size_t{0});
        std::stable_sort(fromTip.begin(), fromTip.end(), [&](std::size_t a, std::size_t b) {
            return correspondence[a].sFromTipM < correspondence[b].sFromTipM;
        });
        for (std::size_t k = 0; k < names.size() && k < fromTip.size(); ++k)
            m.entryOf[k] = static_cast<int>(fromTip[k]);
    }
    for (std::size_t k = 0; k < names.size(); ++k)
        if (m.entryOf[k] < 0) m.unmatched.push_back(names[k]);
    return m;
}

std::optional<Vec3> pointAtArcLength(const Backbone& b, double s) {
    if (b.count < 1 || !std::isfinite(s)) return std::nullopt;
    const auto n = static_cast<std::size_t>(b.count);
    const double s0 = b.s[0], s1 = b.s[n - 1];
    if (s < s0 - kArcLengthTolerance || s > s1 + kArcLengthTolerance) return std::nullopt;
    if (s <= s0) return b.p_B[0];
    if (s >= s1) return b.p_B[n - 1];
    // The first joint beyond s: 1 <= hi <= n - 1 (s0 < s < s1).
    const auto hi = static_cast<std::size_t>(
        std::upper_bound(b.s.begin(), b.s.begin() + static_cast<std::ptrdiff_t>(n), s) -
        b.s.begin());
    const std::size_t lo = hi - 1;
    const double span = b.s[hi] - b.s[lo];
    const double f = span > 0 ? (s - b.s[lo]) / span : 0.0;
    return ((1 - f) * b.p_B[lo] + f * b.p_B[hi]).eval();
}

std::vector<Vec3> predictMarkers_W(const Pose& X_WB, const Backbone& b,
                                   const Correspondence& correspondence, const MarkerMatch& match) {
    std::vector<Vec3> out(match.entryOf.size(), Vec3::Constant(kNaN));
    if (b.count < 1) return out;
    const double sTip = b.s[static_cast<std::size_t>(b.count) - 1];
    for (std::size_t k = 0; k < out.size(); ++k) {
        const int e = match.entryOf[k];
        if (e < 0 || static_cast<std::size_t>(e) >= correspondence.size()) continue;
        const auto p_B =
            pointAtArcLength(b, sTip - correspondence[static_cast<std::size_t>(e)].sFromTipM);
        if (p_B) out[k] = X_WB.apply(*p_B);
    }
    return out;
}

void markerErrors(const Pose& X_WB, const Backbone& b, const Pose& X_WT,
                  const Correspondence& correspondence, const MarkerMatch& match,
                  const MarkerSeries& series, std::size_t frame, std::vector<double>& errors_m) {
    if (frame >= series.frames())
        throw std::invalid_argument("markerErrors: frame " + std::to_string(frame) + " of " +
                                    std::to_string(series.frames()));
    if (match.entryOf.size() != series.markers())
        throw std::invalid_argument("markerErrors: a match of " +
                                    std::to_string(match.entryOf.size()) + " markers for " +
                                    std::to_string(series.markers()));
    errors_m.assign(correspondence.size(), kNaN);
    if (b.count < 1) return;
    const double sTip = b.s[static_cast<std::size_t>(b.count) - 1];
    for (std::size_t k = 0; k < series.markers(); ++k) {
        const int e = match.entryOf[k];
        if (e < 0 || static_cast<std::size_t>(e) >= correspondence.size()) continue;
        const Vec3& x_T = series.at(frame, k);
        if (!x_T.allFinite()) continue;  // occluded
        const auto p_B =
            pointAtArcLength(b, sTip - correspondence[static_cast<std::size_t>(e)].sFromTipM);
        if (!p_B) continue;
        errors_m[static_cast<std::size_t>(e)] = (X_WB.apply(*p_B) - X_WT.apply(x_T)).norm();
    }
}

FrameError frameError(std::span<const double> errors_m, int tipEntry) {
    FrameError f;
    double sum = 0, max = 0;
    for (double e : errors_m) {
        if (std::isnan(e)) continue;
        ++f.matched;
        sum += e;
        max = std::max(max, e);
    }
    f.mean_m = f.matched ? sum / static_cast<double>(f.matched) : kNaN;
    f.max_m = f.matched ? max : kNaN;
    f.tip_m = tipEntry >= 0 && static_cast<std::size_t>(tipEntry) < errors_m.size()
                  ? errors_m[static_cast<std::size_t>(tipEntry)]
                  : kNaN;
    return f;
}

void MarkerErrorAccumulator::Stats::add(double x) {
    ++n;
    const double delta = x - mean;
    mean += delta / static_cast<double>(n);
    m2 += delta * (x - mean);
    max = n == 1 ? x : std::max(max, x);
}

MarkerErrorAccumulator::MarkerErrorAccumulator(std::size_t entries, int tip)
    : m_marker(entries), m_tipEntry(tip) {
    if (tip >= 0 && static_cast<std::size_t>(tip) >= entries)
        throw std::invalid_argument("MarkerErrorAccumulator: tip entry " + std::to_string(tip) +
                                    " of " + std::to_string(entries));
}

void MarkerErrorAccumulator::add(std::span<const double> errors_m) {
    if (errors_m.size() != m_marker.size())
        throw std::invalid_argument("MarkerErrorAccumulator: " + std::to_string(errors_m.size()) +
                                    " errors for " + std::to_string(m_marker.size()) +
                                    " markers");
    bool any = false;
    for (std::size_t e = 0; e < errors_m.size(); ++e) {
        const double x = errors_m[e];
        if (std::isnan(x)) continue;
        any = true;
        m_marker[e].add(x);
        m_backbone.add(x);
        if (static_cast<int>(e) == m_tipEntry) m_tip.add(x);
    }
    if (any) ++m_samples;
}

MarkerErrorSummary MarkerErrorAccumulator::summary() const {
    const auto mean = [](const Stats& s) { return s.n ? s.mean * 1e3 : kNaN; };
    const auto sd = [](const Stats& s) {
        return s.n >= 2 ? std::sqrt(s.m2 / static_cast<double>(s.n - 1)) * 1e3 : kNaN;
    };
    const auto max = [](const Stats& s) { return s.n ? s.max * 1e3 : kNaN; };
    MarkerErrorSummary out;
    out.samples = m_samples;
    out.backbone_count = m_backbone.n;
    out.tip_count = m_tip.n;
    out.mae_backbone_mm = mean(m_backbone);
    out.std_backbone_mm = sd(m_backbone);
    out.max_backbone_mm = max(m_backbone);
    out.mae_tip_mm = mean(m_tip);
    out.std_tip_mm = sd(m_tip);
    out.max_tip_mm = max(m_tip);
    for (const Stats& s : m_marker) {
        out.mae_marker_mm.push_back(mean(s));
        out.count_marker.push_back(s.n);
    }
    return out;
}

}  // namespace ctr
