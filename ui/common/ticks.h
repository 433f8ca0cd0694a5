#pragma once
/// Axis ticks for every plot of the GUI and the reports (issue 8): the wrench plot
/// (ui/widgets) and the QPainter charts (ui/chart) both step their ticks here. Plain C++, no Qt,
/// so that tests drive it without a window.
///
/// Ticks are counted, never accumulated: tick k is (first + k) * step, computed afresh, so a
/// step below the rounding of the values (a range of a few ulps, timestamps of 1e14 s) cannot
/// leave `v += step` where it was for ever. Any input, NaN, infinity, a reversed or a
/// zero-width range included, gives a finite, increasing list of at most kMaxTicks ticks.

#include <vector>

namespace ctr::ui {

/// Most ticks any call produces (a bound on the painter's work, whatever the input).
inline constexpr int kMaxTicks = 1001;

/// 1, 2 or 5 times a power of ten: the smallest such step that divides `span` into at most
/// `maxSteps` steps (maxSteps below 1 counts as 1). 1 for a span that is not positive and
/// finite. Units: those of span.
double niceStep(double span, double maxSteps) noexcept;

/// The multiples of a step inside a range: tick i is (first + i) * step, i in [0, count).
struct TickRange {
    double first = 0;  ///< an integer: the first tick is first * step
    double step = 1;
    int count = 0;     ///< 0 when the range holds no tick (or the input is unusable)
    double at(int i) const { return (first + i) * step; }
};

/// The multiples of `step` in [lo, hi] (swapped when lo > hi). At most kMaxTicks: when more
/// multiples lie in the range, every m-th one (step * m, m the smallest whole number that
/// fits). count 0 when lo, hi or step is not finite, step <= 0, or the multiples cannot be
/// told apart at the values' precision (|lo / step| beyond 2^52).
TickRange tickRange(double lo, double hi, double step) noexcept;

/// Calls f(v) for each tick of tickRange(lo, hi, step), in increasing order.
template <class F>
void forEachTick(double lo, double hi, double step, F&& f) {
    const TickRange r = tickRange(lo, hi, step);
    for (int i = 0; i < r.count; ++i) f(r.at(i));
}

/// An axis ready to draw: its range rounded out to whole steps and its ticks, in plot units
/// (the values themselves on a linear axis, decades, log10 of the values, on a log axis).
struct AxisTicks {
    double lo = 0, hi = 1;      ///< finite, lo < hi
    double step = 1;            ///< between ticks; on a log axis a whole number of decades
    bool log = false;
    std::vector<double> ticks;  ///< increasing, inside [lo, hi], at most kMaxTicks
};

/// A linear axis that holds [lo, hi] (data units), rounded out to multiples of
/// niceStep(span, maxSteps). Robust to anything: a reversed range is swapped; a non-finite end
/// is replaced by the other end (both: [0, 1]); magnitudes beyond 1e300 are clamped to it; a
/// range narrower than 1e-9 of its magnitude (a single value, a few ulps) is widened to
/// +-10 % around its middle (+-1 around 0).
/// Example: linearAxis(-0.37, 1.42, 8) is [-0.5, 1.5] with ticks -0.5, 0, 0.5, 1, 1.5.
AxisTicks linearAxis(double lo, double hi, double maxSteps) noexcept;

/// A log10 axis that holds [lo, hi] (data units, > 0), rounded out to whole decades, a tick
/// every niceStep(decades, maxSteps) decades (at least 1). A non-positive or non-finite end (an
/// explicit minimum of 0) is replaced by the other end (both: 1..10); values are clamped to
/// [1e-300, 1e300]; a range narrower than 1e-9 decades is widened by half a decade each way.
/// Example: logAxis(2e-3, 0.5, 8) is decades [-3, 0] with ticks -3, -2, -1, 0.
AxisTicks logAxis(double lo, double hi, double maxSteps) noexcept;

/// Decimals that show ticks `step` apart in fixed notation, for steps of 1, 2 or 5 times a power
/// of ten (0.2 -> 1, 0.05 -> 2, 5 -> 0), within 0..maxDecimals; 0 for a step that is not
/// positive and finite.
int tickDecimals(double step, int maxDecimals = 6) noexcept;

/// Significant digits that tell ticks `step` apart anywhere in [lo, hi] in 'g' notation, at
/// least minDigits, at most 17 (a double's).
int tickSignificantDigits(double lo, double hi, double step, int minDigits = 4) noexcept;

}  // namespace ctr::ui
