#pragma once
/// The wrench plots (forces in N, moments in N·mm or N·m; raw and filtered traces of x, y, z)
/// painted with QPainter onto any paint device: the live widget (ui/widgets/wrench_plot.h), a
/// QImage (PNG) and a QSvgGenerator (SVG) (issue 12, "Plots"). ONE drawing code: the live widget
/// paints through paintWrenchPlots() too, so a file shows what the screen shows: the same axes,
/// ticks, units, legends and colours.
///
/// Drawing cost does not grow with the sample rate: samples are folded into one min/max bin per
/// pixel column (WrenchBins), so a trace is at most two vertices per column: an hour at 8 kHz
/// draws as fast as a second, and its SVG holds a few thousand points per trace.
///
/// A WrenchFigure is what a file holds: its size, the plots it shows (each alone or all at
/// once), the bins and the view. It is made from a recorded session (figureFromSession: the
/// conditioned wrench of a range, ctr/reestimate.h conditionRange) or from what the live plot
/// shows now (WrenchPlot::exportFigure), then painted or written (writeWrenchFigure).

#include <QByteArray>
#include <QColor>
#include <QFont>
#include <QPointF>
#include <QRect>
#include <QSize>
#include <QString>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "ctr/types.h"

class QFontMetrics;
class QImage;
class QPainter;

namespace ctr::session {
class Session;
}

namespace ctr::ui {

/// Which plot: forces (fx, fy, fz) or moments (mx, my, mz).
enum class WrenchPlotKind { Forces = 0, Moments = 1 };
/// The unit the moments are shown in (the live plot's setting).
enum class MomentUnit { NewtonMillimetre, NewtonMetre };

/// A value range in SI (N for forces, N·m for moments).
struct ValueRange {
    double lo = 0;
    double hi = 0;
    bool usable() const { return lo < hi && hi - lo < std::numeric_limits<double>::infinity(); }
};

/// Stored channels per sample: fx..mz raw (0..5), then fx..mz filtered (6..11).
inline constexpr int kWrenchStoredChannels = 12;

/// Min/max of every stored channel in one pixel column.
struct WrenchBin {
    int count = 0;
    float lo[kWrenchStoredChannels];
    float hi[kWrenchStoredChannels];
    std::uint16_t hiFirst = 0;  ///< bit c: channel c's max came before its min
};

/// Min/max bins on absolute time: bin k covers [k w, (k + 1) w), w = width(). A ring of
/// ringSize() bins holds the bins first()..last(); folding allocates nothing.
class WrenchBins {
public:
    /// No bins yet, `width` s wide, room for `ringSize` consecutive bins from bin `first`.
    /// Allocates only when `ringSize` changes.
    void reset(double width, std::int64_t first, std::size_t ringSize);
    void invalidate() { m_valid = false; }
    bool valid() const { return m_valid; }
    double width() const { return m_width; }
    std::int64_t first() const { return m_first; }
    std::int64_t last() const { return m_last; }
    std::size_t ringSize() const { return m_ring.size(); }
    /// The bin that holds time t (s).
    std::int64_t binOf(double t) const;
    /// Forgets the bins before k (they scrolled out).
    void dropBefore(std::int64_t k) { m_first = k; }
    /// Folds one sample into bin k (first() <= k < first() + ringSize()): channel c's value is
    /// values[c * stride]. Non-finite values are left out (a gap, not a spike). Bins between
    /// last() and k become empty.
    void fold(std::int64_t k, const float* values, std::size_t stride = 1);
    const WrenchBin& at(std::int64_t k) const { return m_ring[slot(k)]; }
    /// The smallest and largest value of a plot's six channels (raw and filtered) over the
    /// bins, SI; false when there is none.
    bool extent(WrenchPlotKind plot, float& lo, float& hi) const;

private:
    std::size_t slot(std::int64_t k) const {
        const auto n = static_cast<std::int64_t>(m_ring.size());
        return static_cast<std::size_t>(((k % n) + n) % n);
    }
    bool m_valid = false;
    double m_width = 1;
    std::int64_t m_first = 0, m_last = -1;
    std::vector<WrenchBin> m_ring;
};

/// x red, y green, z blue (the axes of the 3D view); the raw trace washed towards white so that
/// the bold filtered trace on top stays readable. axis 0..2.
QColor wrenchTraceColor(int axis, bool filtered);
/// "N", "N·mm" or "N·m".
QString wrenchUnitText(WrenchPlotKind plot, MomentUnit unit);
/// Display units per SI unit: 1 for forces, 1000 for N·mm.
double wrenchDisplayScale(WrenchPlotKind plot, MomentUnit unit);
/// The vertical axis title that fits `available` pixels: "moment (N·mm)", else "M (N·mm)", else
/// the unit alone.
QString wrenchAxisTitle(WrenchPlotKind plot, MomentUnit unit, const QFontMetrics& fm, int available);
/// The range a plot shows before any data: +-1 N, +-0.1 N·m.
ValueRange defaultWrenchRange(WrenchPlotKind plot);
/// The autoscaled range (SI) of a plot's data in `bins`, padded 8 % and rounded out to half
/// a nice step in display units. `current` is kept while it holds the data and is at most 3
/// times too wide (the live axis does not jitter with the noise); a current range that is not
/// usable (NaN: an export) is never kept. No data: `current`.
ValueRange autoscaleWrenchRange(const WrenchBins& bins, WrenchPlotKind plot, MomentUnit unit,
                                const ValueRange& current);

/// What the plots show besides the bins.
struct WrenchPlotView {
    double t0 = 0, t1 = 1;          ///< the time span, s
    ValueRange range[2];            ///< per plot (index WrenchPlotKind), SI
    MomentUnit unit = MomentUnit::NewtonMillimetre;
    bool hasData = true;            ///< false: "no data" in each plot
    QColor background = Qt::white;  ///< around the plots (the live widget: its palette)
    QColor text = Qt::black;        ///< frame, ticks, labels
    // The live widget's decorations; an export has none.
    QString titleNote[2];           ///< after the title: "(autoscale)"
    QString timeNote;               ///< after "t (s)": "[zoomed: 3 s shown]"
    double cursorT = std::numeric_limits<double>::quiet_NaN();
    bool paused = false;            ///< "PAUSED" in the first plot
};

/// The plot rectangles (data areas) of `count` plots stacked in `size`, top first, for the
/// font `fm`: a title row above each, tick labels below, "t (s)" under the last.
std::vector<QRect> layoutWrenchPlots(const QFontMetrics& fm, const QSize& size, int count);

/// Paints `plots` (top to bottom) into the rectangle (0, 0, size) with the painter's font, from
/// `bins` (one bin per pixel column of the plots, width (t1 - t0) / columns) and `view`.
/// On a raster device the bold filtered trace is the 1 px line drawn three times (a 2 px pen
/// costs the raster stroker 20 times as much); on a vector device (SVG, PDF) it is one 2 px
/// line, so each trace is one polyline. `scratch` holds the vertices (no allocation once it
/// has 2 * bins.ringSize()). Returns the trace vertices drawn.
int paintWrenchPlots(QPainter& painter, const QSize& size, const std::vector<WrenchPlotKind>& plots,
                     const WrenchBins& bins, const WrenchPlotView& view, std::vector<QPointF>& scratch);

/// A figure for a file.
struct WrenchFigure {
    QSize size;
    QFont font;
    std::vector<WrenchPlotKind> plots;
    WrenchBins bins;
    WrenchPlotView view;
    std::size_t samples = 0;  ///< samples folded
    int columns() const;      ///< pixel columns of the plots
    /// Traces drawn: three raw and three filtered per plot.
    int traces() const { return static_cast<int>(plots.size()) * 6; }
    /// Folds one sample (t in s, SI) if t lies in [t0, t1].
    void add(double t, const Wrench& raw, const Wrench& filtered);
    void add(double t, const float* values, std::size_t stride);
};

/// The font of a figure of `size` with `plots` plots: DejaVu Sans (fonts-dejavu-core), its pixel
/// size grown with the plots' height, so text keeps its proportion at any size.
QFont wrenchFigureFont(const QSize& size, int plots);
/// An empty figure of `size` over [t0, t1] (t0 < t1, finite) showing `plots` (none: both),
/// bins one per pixel column; the ranges are the defaults until set.
WrenchFigure makeWrenchFigure(const QSize& size, std::vector<WrenchPlotKind> plots, double t0, double t1,
                              MomentUnit unit);
/// Autoscales each plot whose range is not usable (autoscaleWrenchRange from NaN), after the
/// samples are folded; default ranges where there is no data.
void fitWrenchFigure(WrenchFigure& figure);

/// What figureFromSession draws.
struct SessionPlotRequest {
    double fromT = -std::numeric_limits<double>::infinity();  ///< s from the session's start
    double toT = std::numeric_limits<double>::infinity();     ///< infinite: the stream's ends
    std::vector<WrenchPlotKind> plots;  ///< empty: both
    QSize size{1600, 900};
    MomentUnit unit = MomentUnit::NewtonMillimetre;
    /// Fixed ranges (SI); unusable (the default): autoscaled.
    ValueRange range[2] = {{std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()},
                           {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()}};
};

/// The raw and filtered base wrench of a session over [fromT, toT] as the live plot shows it:
/// calibrated and tared (raw) and filtered with the session's own settings (settingsOf:
/// session.json's estimator, the recorded tares), the filter and the gate warm at fromT
/// (ctr::session::conditionRange). Throws ctr::session::SessionError naming the file, or
/// std::invalid_argument (a size below 200x150 or above 16384 pixels a side, an empty range).
WrenchFigure figureFromSession(session::Session& s, const SessionPlotRequest& request);

/// Paints the figure at the painter's origin (QImage, QSvgGenerator, QPdfWriter, a widget).
void paintWrenchFigure(QPainter& painter, const WrenchFigure& figure);
/// The figure as an image of its size (opaque white background).
QImage renderWrenchFigure(const WrenchFigure& figure);
/// The figure as SVG text (vector: one polyline per trace).
QByteArray wrenchFigureSvg(const WrenchFigure& figure, const QString& title = {});

/// The formats writeWrenchFigure knows: "png", "svg" (from the path's suffix, any case); empty
/// for another suffix.
QString wrenchFigureFormat(const QString& path);
/// Writes the figure as PNG or SVG by the path's suffix, atomically (export_file.h: the complete
/// file or none, an existing file replaced only when the new one is complete). False with a
/// one-line `error` naming the path ("<path>: <reason>").
bool writeWrenchFigure(const WrenchFigure& figure, const QString& path, QString* error);

}  // namespace ctr::ui
