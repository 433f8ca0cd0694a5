#include "chart/chart_painter.h"

#include <QFontMetricsF>
#include <QPainter>
#include <QPainterPath>
#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "common/ticks.h"

namespace ctr::ui {

QColor seriesColor(int index) {
    static const QColor palette[] = {QColor(31, 119, 180), QColor(255, 127, 14), QColor(44, 160, 44),
                                     QColor(214, 39, 40),  QColor(148, 103, 189), QColor(140, 86, 75),
                                     QColor(227, 119, 194), QColor(127, 127, 127), QColor(188, 189, 34),
                                     QColor(23, 190, 207)};
    return palette[static_cast<unsigned>(index) % 10];
}

namespace {

bool usable(double v, bool log) { return std::isfinite(v) && (!log || v > 0); }

/// The smallest and largest usable value on one axis (data units), of points usable on both;
/// NaN, NaN when there is none.
std::pair<double, double> dataRange(const Chart& c, bool xAxis) {
    double lo = std::numeric_limits<double>::infinity();
    double hi = -std::numeric_limits<double>::infinity();
    for (const ChartSeries& s : c.series) {
        const int n = static_cast<int>(std::min(s.x.size(), s.y.size()));
        for (int i = 0; i < n; ++i) {
            if (!usable(s.x[i], c.xAxis.log) || !usable(s.y[i], c.yAxis.log)) continue;
            const double v = xAxis ? s.x[i] : s.y[i];
            lo = std::min(lo, v);
            hi = std::max(hi, v);
        }
    }
    if (!(lo <= hi)) return {std::numeric_limits<double>::quiet_NaN(),
                             std::numeric_limits<double>::quiet_NaN()};
    return {lo, hi};
}

/// The axis in plot units (log10 for a log axis) with its ticks (common/ticks.h: counted, at
/// most kMaxTicks, whatever the limits). An explicit limit that the axis cannot show (0 or
/// less on a log axis, NaN, infinity) gives way to the data's (issue 8: a log axis with an
/// explicit minimum of 0 used to step its ticks from log10(0) = -inf for ever).
AxisTicks makeScale(const ChartAxis& axis, std::pair<double, double> data) {
    auto [lo, hi] = data;
    if (axis.min != 0 || axis.max != 0) {
        if (usable(axis.min, axis.log)) lo = axis.min;
        if (usable(axis.max, axis.log)) hi = axis.max;
    }
    // "Nice" steps: 1, 2 or 5 times a power of ten, at most 8 of them (4 to 10 ticks).
    return axis.log ? logAxis(lo, hi, 8) : linearAxis(lo, hi, 8);
}

double toPlot(const AxisTicks& a, double v) { return a.log ? std::log10(v) : v; }

QString tickLabel(const AxisTicks& a, double v) {
    if (a.log) return QString("1e%1").arg(static_cast<int>(std::lround(v)));
    if (std::abs(v) < a.step * 1e-6) return "0";
    // Enough digits that neighbouring ticks differ (a narrow range far from 0).
    return QString::number(v, 'g', tickSignificantDigits(a.lo, a.hi, a.step));
}

}  // namespace

QFont chartFont(const QFont& base, const QRectF& area) {
    QFont font = base;
    font.setPixelSize(std::max(10, static_cast<int>(area.height() / 40)));
    return font;
}

QRectF chartPlotRect(const QRectF& area, const QFont& base) {
    const double line = QFontMetricsF(chartFont(base, area)).height();
    return {area.left() + 4.5 * line, area.top() + 2.0 * line, area.width() - 6.0 * line,
            area.height() - 5.0 * line};
}

AxisTicks chartAxis(const Chart& c, bool xAxis) {
    return makeScale(xAxis ? c.xAxis : c.yAxis, dataRange(c, xAxis));
}

void paintChart(QPainter& p, const QRectF& area, const Chart& c) {
    p.save();
    p.setRenderHint(QPainter::Antialiasing, true);
    p.fillRect(area, Qt::white);
    const QFont base = p.font();
    const QFont font = chartFont(base, area);
    p.setFont(font);
    const QFontMetricsF fm(font);
    const double line = fm.height();
    const QRectF plot = chartPlotRect(area, base);

    const AxisTicks sx = chartAxis(c, true);
    const AxisTicks sy = chartAxis(c, false);
    auto X = [&](double v) { return plot.left() + (v - sx.lo) / (sx.hi - sx.lo) * plot.width(); };
    auto Y = [&](double v) { return plot.bottom() - (v - sy.lo) / (sy.hi - sy.lo) * plot.height(); };

    // Grid and ticks.
    p.setPen(QPen(QColor(225, 225, 225), 1));
    for (double t : sx.ticks) p.drawLine(QPointF(X(t), plot.top()), QPointF(X(t), plot.bottom()));
    for (double t : sy.ticks) p.drawLine(QPointF(plot.left(), Y(t)), QPointF(plot.right(), Y(t)));
    p.setPen(QPen(Qt::black, 1));
    p.drawRect(plot);
    for (double t : sx.ticks) {
        const QString s = tickLabel(sx, t);
        p.drawText(QRectF(X(t) - 3 * line, plot.bottom() + 0.2 * line, 6 * line, line),
                   Qt::AlignHCenter | Qt::AlignTop, s);
    }
    for (double t : sy.ticks) {
        const QString s = tickLabel(sy, t);
        p.drawText(QRectF(area.left(), Y(t) - 0.5 * line, 4.2 * line, line),
                   Qt::AlignRight | Qt::AlignVCenter, s);
    }
    p.drawText(QRectF(plot.left(), plot.bottom() + 1.4 * line, plot.width(), line),
               Qt::AlignHCenter, c.xAxis.label);
    p.save();
    p.translate(area.left() + 0.2 * line, plot.center().y());
    p.rotate(-90);
    p.drawText(QRectF(-plot.height() / 2, 0, plot.height(), line), Qt::AlignHCenter, c.yAxis.label);
    p.restore();
    QFont bold = font;
    bold.setBold(true);
    p.setFont(bold);
    p.drawText(QRectF(area.left(), area.top() + 0.4 * line, area.width(), line), Qt::AlignHCenter,
               c.title);
    p.setFont(font);

    // Series, clipped to the plot.
    p.setClipRect(plot);
    bool any = false;
    for (const ChartSeries& s : c.series) {
        QPen pen(s.color, 2);
        if (s.dashed) pen.setStyle(Qt::DashLine);
        p.setPen(pen);
        QPainterPath path;
        bool open = false;
        const int n = static_cast<int>(std::min(s.x.size(), s.y.size()));
        for (int i = 0; i < n; ++i) {
            if (!usable(s.x[i], sx.log) || !usable(s.y[i], sy.log)) {
                open = false;
                continue;
            }
            const QPointF pt(X(toPlot(sx, s.x[i])), Y(toPlot(sy, s.y[i])));
            if (open) path.lineTo(pt); else path.moveTo(pt);
            open = true;
            any = true;
            if (s.markers) {
                p.save();
                p.setBrush(s.color);
                p.drawEllipse(pt, 3, 3);
                p.restore();
            }
        }
        p.drawPath(path);
    }
    p.setClipping(false);
    if (!any) p.drawText(plot, Qt::AlignCenter, "no data");

    // Legend in the chosen corner inside the plot.
    double width = 0;
    for (const ChartSeries& s : c.series) width = std::max(width, fm.horizontalAdvance(s.name));
    if (!c.series.isEmpty()) {
        const double boxW = width + 3 * line;
        const double boxH = static_cast<double>(c.series.size()) * line + 0.6 * line;
        const bool right = c.legend == LegendCorner::TopRight || c.legend == LegendCorner::BottomRight;
        const bool top = c.legend == LegendCorner::TopRight || c.legend == LegendCorner::TopLeft;
        const QRectF box(right ? plot.right() - boxW - 0.5 * line : plot.left() + 0.5 * line,
                         top ? plot.top() + 0.2 * line : plot.bottom() - boxH - 0.2 * line, boxW,
                         boxH);
        double yLegend = box.top() + 0.3 * line;
        p.fillRect(box, QColor(255, 255, 255, 220));
        p.setPen(QColor(180, 180, 180));
        p.drawRect(box);
        for (const ChartSeries& s : c.series) {
            QPen pen(s.color, 2);
            if (s.dashed) pen.setStyle(Qt::DashLine);
            p.setPen(pen);
            const double yl = yLegend + 0.5 * line;
            p.drawLine(QPointF(box.left() + 0.3 * line, yl), QPointF(box.left() + 1.8 * line, yl));
            p.setPen(Qt::black);
            p.drawText(QRectF(box.left() + 2.2 * line, yLegend, width + line, line),
                       Qt::AlignLeft | Qt::AlignVCenter, s.name);
            yLegend += line;
        }
    }
    p.restore();
}

}  // namespace ctr::ui
