#include "common/ticks.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace ctr::ui {

namespace {

/// 2^52: below it consecutive whole numbers are distinct doubles, so (first + i) * step are
/// distinct, increasing ticks; above it the step is below the values' precision.
constexpr double kExactIntegers = 4503599627370496.0;
/// Magnitudes the axes work with: a span of two of them still fits a double (1.8e308), and a
/// value below the smaller is zero for drawing (no subnormal steps).
constexpr double kMaxMagnitude = 1e300;
constexpr double kMinMagnitude = 1e-300;
/// A range narrower than this fraction of its magnitude (linear) or than this many decades
/// (log) is a single value: about 2^-30, far above the ulps of a double, so that the steps of the
/// widened range are exact multiples (|first| stays below 1e12) and the labels differ.
constexpr double kMinRelativeSpan = 1e-9;

double clampMagnitude(double v) {
    if (std::abs(v) < kMinMagnitude) return 0.0;
    return std::clamp(v, -kMaxMagnitude, kMaxMagnitude);
}

/// maxSteps as the axes use it: whole, 1 .. kMaxTicks - 3 (so that the rounded-out ends, one
/// step each at most, keep the count within kMaxTicks); NaN counts as 1.
double stepBudget(double maxSteps) {
    if (!(maxSteps >= 1)) return 1.0;
    return std::min(std::floor(maxSteps), static_cast<double>(kMaxTicks - 3));
}

/// Ticks (kLo + i) * step for i in [0, kHi - kLo], the axis from kLo * step to kHi * step.
/// An end within 1e-9 steps of a multiple is that multiple: 1e300 / 5e299 may come out a hair
/// above 2, and the axis must not grow by a whole step for it.
AxisTicks roundedOut(double lo, double hi, double step, bool log) {
    AxisTicks a;
    a.log = log;
    a.step = step;
    const double kLo = std::floor(lo / step + 1e-9);
    const double kHi = std::max(std::ceil(hi / step - 1e-9), kLo + 1);
    a.lo = kLo * step;
    a.hi = kHi * step;
    const int n = static_cast<int>(std::min(kHi - kLo + 1, static_cast<double>(kMaxTicks)));
    a.ticks.reserve(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) a.ticks.push_back((kLo + i) * step);
    return a;
}

}  // namespace

double niceStep(double span, double maxSteps) noexcept {
    if (!(span > 0) || !std::isfinite(span)) return 1.0;
    const double steps = maxSteps >= 1 ? std::min(maxSteps, 1e15) : 1.0;  // NaN: 1
    const double raw = span / steps;
    double mag = std::pow(10.0, std::floor(std::log10(raw)));
    if (!(mag > 0) || !std::isfinite(mag)) return raw;  // below the smallest power of ten
    if (mag * 10 <= raw) mag *= 10;                     // log10 rounded down a power of ten
    // The tolerance keeps an exact fit (span 3, 6 steps: 0.5) from going up to the next step
    // because 5 * 0.1 rounds a hair below 0.5.
    const double want = raw * (1 - 1e-12);
    for (double m : {1.0, 2.0, 5.0})
        if (m * mag >= want) return m * mag;
    return 10 * mag;
}

TickRange tickRange(double lo, double hi, double step) noexcept {
    TickRange r;
    r.step = step;
    if (!(step > 0) || !std::isfinite(step) || !std::isfinite(lo) || !std::isfinite(hi)) return r;
    if (lo > hi) std::swap(lo, hi);
    // Coarsen by whole factors until the count fits: ticks stay multiples of the step given.
    // Each pass divides the count by about m, so this ends in two or three passes.
    double m = 1;
    for (int pass = 0; pass < 64; ++pass) {
        const double s = step * m;
        if (!std::isfinite(s)) return r;
        const double first = std::ceil(lo / s);
        const double last = std::floor(hi / s);
        if (!std::isfinite(first) || !std::isfinite(last)) return r;
        if (std::abs(first) > kExactIntegers || std::abs(last) > kExactIntegers) return r;
        if (last < first) return r;
        const double n = last - first + 1;
        if (n <= kMaxTicks) {
            r.first = first;
            r.step = s;
            r.count = static_cast<int>(n);
            return r;
        }
        m = std::max(m + 1, std::ceil(m * n / (kMaxTicks - 1)));
    }
    return r;
}

AxisTicks linearAxis(double lo, double hi, double maxSteps) noexcept {
    const bool loOk = std::isfinite(lo), hiOk = std::isfinite(hi);
    if (!loOk && !hiOk) {
        lo = 0;
        hi = 1;
    } else if (!loOk) {
        lo = hi;
    } else if (!hiOk) {
        hi = lo;
    }
    lo = clampMagnitude(lo);
    hi = clampMagnitude(hi);
    if (lo > hi) std::swap(lo, hi);
    const double magnitude = std::max(std::abs(lo), std::abs(hi));
    if (!(hi - lo > kMinRelativeSpan * magnitude)) {
        const double mid = lo / 2 + hi / 2;
        const double half = mid != 0 ? 0.1 * std::abs(mid) : 1.0;
        lo = mid - half;
        hi = mid + half;
    }
    return roundedOut(lo, hi, niceStep(hi - lo, stepBudget(maxSteps)), false);
}

AxisTicks logAxis(double lo, double hi, double maxSteps) noexcept {
    auto usable = [](double v) { return std::isfinite(v) && v > 0; };
    const bool loOk = usable(lo), hiOk = usable(hi);
    if (!loOk && !hiOk) {
        lo = 1;
        hi = 10;
    } else if (!loOk) {
        lo = hi;
    } else if (!hiOk) {
        hi = lo;
    }
    double d0 = std::log10(std::clamp(lo, kMinMagnitude, kMaxMagnitude));
    double d1 = std::log10(std::clamp(hi, kMinMagnitude, kMaxMagnitude));
    if (d0 > d1) std::swap(d0, d1);
    if (!(d1 - d0 > kMinRelativeSpan)) {
        d0 -= 0.5;
        d1 += 0.5;
    }
    // niceStep's steps of 1 and more are whole numbers (1, 2, 5, 10, ...): ticks on decades.
    const double step = std::max(1.0, niceStep(d1 - d0, stepBudget(maxSteps)));
    return roundedOut(d0, d1, step, true);
}

int tickDecimals(double step, int maxDecimals) noexcept {
    if (!(step > 0) || !std::isfinite(step)) return 0;
    return std::clamp(static_cast<int>(-std::floor(std::log10(step) + 1e-9)), 0,
                      std::max(0, maxDecimals));
}

int tickSignificantDigits(double lo, double hi, double step, int minDigits) noexcept {
    const int least = std::clamp(minDigits, 1, 17);
    const double magnitude = std::max(std::abs(lo), std::abs(hi));
    if (!(step > 0) || !std::isfinite(step) || !(magnitude > 0) || !std::isfinite(magnitude))
        return least;
    const double digits =
        std::floor(std::log10(magnitude) + 1e-9) - std::floor(std::log10(step) + 1e-9) + 1;
    return std::clamp(static_cast<int>(std::clamp(digits, 1.0, 17.0)), least, 17);
}

}  // namespace ctr::ui
