#include "chart/bar_chart.h"

#include <QFontMetricsF>
#include <QPainter>
#include <algorithm>
#include <cmath>

#include "common/ticks.h"

namespace ctr::ui {

namespace {

bool isBar(double v) { return std::isfinite(v) && v >= 0; }

}  // namespace

void paintBarChart(QPainter& p, const QRectF& area, const BarChart& c) {
    p.save();
    p.setRenderHint(QPainter::Antialiasing, true);
    p.fillRect(area, Qt::white);
    QFont font = p.font();
    font.setPixelSize(std::max(10, static_cast<int>(area.height() / 40)));
    p.setFont(font);
    const QFontMetricsF fm(font);
    const double line = fm.height();
    const QRectF plot(area.left() + 4.5 * line, area.top() + 2.0 * line, area.width() - 5.5 * line,
                      area.height() - 4.5 * line);

    double hi = 0;
    for (const BarSeries& s : c.series)
        for (double v : s.values)
            if (isBar(v)) hi = std::max(hi, v);
    // Room above the tallest bar for its label.
    const AxisTicks axis = linearAxis(0.0, hi > 0 ? hi * 1.08 : 1.0, 8);
    auto Y = [&](double v) {
        return plot.bottom() - (v - axis.lo) / (axis.hi - axis.lo) * plot.height();
    };

    p.setPen(QPen(QColor(225, 225, 225), 1));
    for (double t : axis.ticks) p.drawLine(QPointF(plot.left(), Y(t)), QPointF(plot.right(), Y(t)));
    p.setPen(QPen(Qt::black, 1));
    p.drawRect(plot);
    for (double t : axis.ticks)
        p.drawText(QRectF(area.left(), Y(t) - 0.5 * line, 4.2 * line, line),
                   Qt::AlignRight | Qt::AlignVCenter,
                   QString::number(t, 'g', tickSignificantDigits(axis.lo, axis.hi, axis.step)));
    p.save();
    p.translate(area.left() + 0.2 * line, plot.center().y());
    p.rotate(-90);
    p.drawText(QRectF(-plot.height() / 2, 0, plot.height(), line), Qt::AlignHCenter, c.valueLabel);
    p.restore();
    QFont bold = font;
    bold.setBold(true);
    p.setFont(bold);
    p.drawText(QRectF(area.left(), area.top() + 0.4 * line, area.width(), line), Qt::AlignHCenter,
               c.title);

    const auto groups = static_cast<int>(c.groups.size());
    const auto series = static_cast<int>(c.series.size());
    bool any = false;
    if (groups > 0 && series > 0) {
        const double groupW = plot.width() / groups;
        const double barW = groupW * 0.8 / series;
        QFont small = font;
        small.setPixelSize(std::max(8, static_cast<int>(font.pixelSize() * 0.75)));
        for (int g = 0; g < groups; ++g) {
            const double x0 = plot.left() + g * groupW + groupW * 0.1;
            p.setFont(font);
            p.setPen(Qt::black);
            p.drawText(QRectF(plot.left() + g * groupW, plot.bottom() + 0.2 * line, groupW, line),
                       Qt::AlignHCenter | Qt::AlignTop, c.groups[g]);
            p.setFont(small);
            for (int k = 0; k < series; ++k) {
                const BarSeries& s = c.series[k];
                const double v = g < s.values.size() ? s.values[g] : NAN;
                const QRectF slot(x0 + k * barW, plot.top(), barW, plot.height());
                if (!isBar(v)) {
                    p.drawText(QRectF(slot.left(), plot.bottom() - line, barW, line),
                               Qt::AlignHCenter | Qt::AlignBottom, "-");
                    continue;
                }
                any = true;
                const QRectF bar(QPointF(slot.left() + 1, Y(std::min(v, axis.hi))),
                                 QPointF(slot.right() - 1, plot.bottom()));
                p.fillRect(bar, s.color);
                p.drawText(QRectF(slot.left() - barW, bar.top() - line, 3 * barW, line),
                           Qt::AlignHCenter | Qt::AlignBottom,
                           QString::number(v, 'f', c.valueDecimals));
            }
        }
    }
    p.setFont(font);
    if (!any) p.drawText(plot, Qt::AlignCenter, "no data");

    // Legend, top left inside the plot.
    double width = 0;
    for (const BarSeries& s : c.series) width = std::max(width, fm.horizontalAdvance(s.name));
    if (series > 0) {
        const QRectF box(plot.left() + 0.5 * line, plot.top() + 0.2 * line, width + 2.6 * line,
                         series * line + 0.6 * line);
        p.fillRect(box, QColor(255, 255, 255, 230));
        p.setPen(QColor(180, 180, 180));
        p.drawRect(box);
        double y = box.top() + 0.3 * line;
        for (const BarSeries& s : c.series) {
            p.fillRect(QRectF(box.left() + 0.3 * line, y + 0.2 * line, 1.4 * line, 0.6 * line),
                       s.color);
            p.setPen(Qt::black);
            p.drawText(QRectF(box.left() + 2.0 * line, y, width + line, line),
                       Qt::AlignLeft | Qt::AlignVCenter, s.name);
            y += line;
        }
    }
    p.restore();
}

}  // namespace ctr::ui
