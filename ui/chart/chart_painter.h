#pragma once
/// XY line charts painted with QPainter onto any paint device (a widget, a QImage for a PNG
/// report, a PDF later). Linear or log10 axes, labelled units, a legend. No chart library: Qt
/// Charts is GPL-only (see README).

#include <QColor>
#include <QFont>
#include <QRectF>
#include <QString>
#include <QVector>

#include "common/ticks.h"

class QPainter;

namespace ctr::ui {

struct ChartSeries {
    QString name;
    QVector<double> x, y;  ///< same length; non-finite or (on a log axis) non-positive points are skipped
    QColor color;
    bool dashed = false;
    bool markers = true;
};

struct ChartAxis {
    QString label;     ///< with its unit, e.g. "tip error (mm)"
    bool log = false;  ///< log10 scale
    /// Both 0: fit the data. Otherwise each limit that the axis can show is used (finite, and
    /// > 0 on a log axis); one that it cannot (0 on a log axis, NaN, infinity) is the data's.
    double min = 0, max = 0;
};

enum class LegendCorner { TopRight, TopLeft, BottomRight, BottomLeft };

struct Chart {
    QString title;
    LegendCorner legend = LegendCorner::TopRight;
    ChartAxis xAxis, yAxis;
    QVector<ChartSeries> series;
};

/// Paints the chart into `area` (device coordinates). Never throws; an empty chart shows its
/// axes and "no data".
void paintChart(QPainter& painter, const QRectF& area, const Chart& chart);

/// The font paintChart uses in `area`: `base` scaled to the area's height.
QFont chartFont(const QFont& base, const QRectF& area);
/// The data rectangle paintChart draws into `area` with the painter's font `base` (device
/// coordinates), so a widget can map a click or a cursor time onto the chart.
QRectF chartPlotRect(const QRectF& area, const QFont& base);

/// The range and ticks paintChart uses for the x axis (xAxis true) or the y axis, in plot units
/// (log10 of the values on a log axis): counted ticks, at most kMaxTicks, for any limits.
AxisTicks chartAxis(const Chart& chart, bool xAxis);

/// A colour per index, distinguishable on white (Tableau 10).
QColor seriesColor(int index);

}  // namespace ctr::ui
