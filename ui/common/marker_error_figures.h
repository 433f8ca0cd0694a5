#pragma once
/// The figures the GUI shows of a session's evaluation against its markers (issue 11, "A table
/// in the GUI, the error-vs-time plot"): the marker frame at a cursor time, each
/// correspondence entry's session figures, and the Table 5 summary line. Qt-free, so tests
/// drive it without a window; the widgets (MarkerErrorTable, ErrorTimePlot) only lay it out.
/// Every figure is shown in mm; inside, as everywhere, metres.

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "ctr/marker_metrics.h"
#include "ctr/reestimate.h"

namespace ctr::ui {

/// The marker frame the cursor shows: the newest frame at or before `cursor` (s), -1 when
/// every frame is later (or there is none, or cursor is NaN). `t` increasing.
std::ptrdiff_t frameAtOrBefore(std::span<const double> t, double cursor);

/// One correspondence entry's figures over a session: mean (the accumulator's,
/// MarkerErrorSummary::mae_marker_mm) and max of its finite errors, and how many there are.
struct EntryFigures {
    double mean_mm = 0;  ///< NaN when count is 0
    double max_mm = 0;   ///< NaN when count is 0
    std::size_t count = 0;
};
/// One per correspondence entry of `e` (e.errors_m is frames x entries).
std::vector<EntryFigures> entryFigures(const session::SessionEvaluation& e);

/// "2.703" (mm, `decimals` places) or "–" for NaN: an absent figure is never shown as 0.
std::string formatMm(double mm, int decimals = 3);

/// Table 5's line, named as the paper's figures are meant (a mean, never "MAE" alone):
/// "backbone: mean 2.703 mm, std 1.210 mm, max 5.116 mm (1800 errors); tip: mean 4.000 mm,
/// std 0.500 mm, max 5.000 mm (120 errors); 120 frames".
std::string summaryText(const MarkerErrorSummary& s);

}  // namespace ctr::ui
