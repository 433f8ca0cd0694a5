#pragma once
/// Grouped bar charts painted with QPainter onto any paint device (a QImage for a PNG report):
/// one group of bars per category, one bar per series in each group, a linear value axis from
/// 0 (common/ticks.h), each bar labelled with its value, a legend. `study table5`'s chart.

#include <QColor>
#include <QRectF>
#include <QString>
#include <QStringList>
#include <QVector>

class QPainter;

namespace ctr::ui {

struct BarSeries {
    QString name;
    QVector<double> values;  ///< one per group; NaN or negative: no bar (shown as "-")
    QColor color;
};

struct BarChart {
    QString title;
    QString valueLabel;  ///< the value axis, with its unit, e.g. "mean tip error (mm)"
    QStringList groups;  ///< category labels under the groups
    QVector<BarSeries> series;
    int valueDecimals = 1;  ///< digits after the point in the bars' labels
};

/// Paints the chart into `area` (device coordinates). Never throws; a chart without a finite
/// value shows its axes and "no data".
void paintBarChart(QPainter& painter, const QRectF& area, const BarChart& chart);

}  // namespace ctr::ui
