#include "common/status_text.h"

#include <cmath>
#include <cstdio>

namespace ctr::ui {

namespace {
/// "%.1f" for what a robot's tip can be; a wild value (a diverging model) in "%.3g", so the
/// line keeps its length.
std::string coordinate(double mm) {
    char text[32];
    std::snprintf(text, sizeof text, std::abs(mm) < 1e6 ? "%.1f" : "%.3g", mm);
    return text;
}
}  // namespace

std::string statusCountsText(const StatusCounts& counts) {
    std::string text;
    for (int i = 1; i < kEstimateStatusCount; ++i) {  // 0 is ok
        const std::int64_t n = counts.counts[i];
        if (n <= 0) continue;
        if (!text.empty()) text += " \u00b7 ";
        text += statusWord(static_cast<EstimateStatus>(i));
        text += ' ';
        text += std::to_string(n);
    }
    return text;
}

std::string staleText(double silentSeconds, double lastSampleT) {
    char text[160];
    if (!std::isfinite(silentSeconds) || silentSeconds < 0) silentSeconds = 0;
    if (std::isfinite(lastSampleT))
        std::snprintf(text, sizeof text,
                      "STALE: no sensor data for %.1f s (last sample t %.3f s); the shape is not "
                      "live",
                      silentSeconds, lastSampleT);
    else
        std::snprintf(text, sizeof text, "STALE: no sensor data for %.1f s; the shape is not live",
                      silentSeconds);
    return text;
}

SceneText sceneText(EstimateStatus status, DrawnShape shape, const Vec3& tip_W_mm, double t) {
    SceneText out;
    // An Algorithm 1 shape with a status other than ok is not an estimate (status.h): no tip.
    const bool valid = (shape == DrawnShape::Cosserat ||
                        (shape == DrawnShape::Algorithm1 && status == EstimateStatus::Ok)) &&
                       tip_W_mm.allFinite();
    char time[32] = "";
    if (std::isfinite(t)) std::snprintf(time, sizeof time, "   t %.3f s", t);
    if (valid)
        out.readout = "tip  x " + coordinate(tip_W_mm.x()) + "  y " + coordinate(tip_W_mm.y()) +
                       "  z " + coordinate(tip_W_mm.z()) + " mm   " +
                       (shape == DrawnShape::Cosserat ? "Cosserat" : "Algorithm 1") + time;
    else
        out.readout = std::string("no valid shape") + time;
    if (status != EstimateStatus::Ok)
        out.warning = std::string("Algorithm 1: ") + toString(status);
    else if (!valid)
        out.warning = "no estimate in this snapshot";
    return out;
}

}  // namespace ctr::ui
