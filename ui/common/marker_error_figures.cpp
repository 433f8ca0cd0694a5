#include "common/marker_error_figures.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace ctr::ui {

std::ptrdiff_t frameAtOrBefore(std::span<const double> t, double cursor) {
    if (std::isnan(cursor)) return -1;
    // upper_bound: the first frame after the cursor; the one before it is at or before.
    const auto it = std::upper_bound(t.begin(), t.end(), cursor);
    return (it - t.begin()) - 1;
}

std::vector<EntryFigures> entryFigures(const session::SessionEvaluation& e) {
    const std::size_t entries = e.correspondence.size();
    constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
    std::vector<EntryFigures> out(entries, EntryFigures{kNaN, kNaN, 0});
    if (entries == 0) return out;
    const std::size_t frames = e.errors_m.size() / entries;
    for (std::size_t k = 0; k < entries; ++k) {
        EntryFigures& f = out[k];
        if (k < e.summary.mae_marker_mm.size()) f.mean_mm = e.summary.mae_marker_mm[k];
        if (k < e.summary.count_marker.size()) f.count = e.summary.count_marker[k];
        double max = -1;
        for (std::size_t i = 0; i < frames; ++i) {
            const double v = e.errors_m[i * entries + k];
            if (std::isfinite(v)) max = std::max(max, v);
        }
        if (max >= 0) f.max_mm = max * 1e3;
        if (f.count == 0) f.mean_mm = kNaN;
    }
    return out;
}

std::string formatMm(double mm, int decimals) {
    if (!std::isfinite(mm)) return "\u2013";
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*f", decimals, mm);
    return buf;
}

std::string summaryText(const MarkerErrorSummary& s) {
    const auto three = [](const char* what, double mean, double sd, double max, std::size_t n) {
        return std::string(what) + ": mean " + formatMm(mean) + " mm, std " + formatMm(sd) +
               " mm, max " + formatMm(max) + " mm (" + std::to_string(n) + " errors)";
    };
    return three("backbone", s.mae_backbone_mm, s.std_backbone_mm, s.max_backbone_mm, s.backbone_count) +
           "; " + three("tip", s.mae_tip_mm, s.std_tip_mm, s.max_tip_mm, s.tip_count) + "; " +
           std::to_string(s.samples) + " frames";
}

}  // namespace ctr::ui
