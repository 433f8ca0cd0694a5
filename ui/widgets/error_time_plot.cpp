#include "widgets/error_time_plot.h"

#include <QMouseEvent>
#include <QPainter>
#include <algorithm>
#include <cmath>
#include <limits>

namespace ctr::ui {

ErrorTimePlot::ErrorTimePlot(QWidget* parent)
    : QWidget(parent), m_cursorT(std::numeric_limits<double>::quiet_NaN()) {
    setMinimumSize(240, 140);
    rebuildChart();
}

ErrorTimePlot::~ErrorTimePlot() = default;

void ErrorTimePlot::setEvaluation(std::shared_ptr<const session::SessionEvaluation> e, const QString& label) {
    m_a = std::move(e);
    m_labelA = label;
    if (!m_a) m_b.reset();
    rebuildChart();
}

void ErrorTimePlot::setComparison(std::shared_ptr<const session::SessionEvaluation> e, const QString& label) {
    m_b = m_a ? std::move(e) : nullptr;
    m_labelB = label;
    rebuildChart();
}

void ErrorTimePlot::rebuildChart() {
    m_chart = Chart{};
    m_chart.title = tr("Marker error vs time");
    m_chart.xAxis.label = tr("time (s)");
    m_chart.yAxis.label = tr("error (mm)");
    // A session without errors keeps the axes at [0, 1] mm; errors start at 0 mm.
    const auto add = [&](const session::SessionEvaluation& e, const QString& label, int colour, bool dashed) {
        ChartSeries mean{label + tr(": backbone mean"), {}, {}, seriesColor(colour), dashed, false};
        ChartSeries tip{label + tr(": tip"), {}, {}, seriesColor(colour + 1), dashed, false};
        for (std::size_t i = 0; i < e.frames.size() && i < e.t.size(); ++i) {
            mean.x.push_back(e.t[i]);
            mean.y.push_back(e.frames[i].mean_m * 1e3);
            tip.x.push_back(e.t[i]);
            tip.y.push_back(e.frames[i].tip_m * 1e3);
        }
        m_chart.series.push_back(mean);
        m_chart.series.push_back(tip);
    };
    if (m_a) add(*m_a, m_labelA, 0, false);
    if (m_b) add(*m_b, m_labelB, 2, true);
    // The error axis from 0: a distance, whose size against zero is what is read.
    const AxisTicks y = chartAxis(m_chart, false);
    m_chart.yAxis.min = 0;
    m_chart.yAxis.max = (m_a && y.hi > 0) ? y.hi : 1;
    m_cache = QPixmap();
    update();
}

std::pair<double, double> ErrorTimePlot::timeRange() const {
    const AxisTicks x = chartAxis(m_chart, true);
    return {x.lo, x.hi};
}

std::pair<double, double> ErrorTimePlot::errorRangeMm() const {
    const AxisTicks y = chartAxis(m_chart, false);
    return {y.lo, y.hi};
}

QRectF ErrorTimePlot::plotRect() const { return chartPlotRect(QRectF(rect()), font()); }

double ErrorTimePlot::timeAtX(double x) const {
    const QRectF r = plotRect();
    const auto [lo, hi] = timeRange();
    const double f = r.width() > 0 ? std::clamp((x - r.left()) / r.width(), 0.0, 1.0) : 0.0;
    return lo + f * (hi - lo);
}

double ErrorTimePlot::xAtTime(double t) const {
    const QRectF r = plotRect();
    const auto [lo, hi] = timeRange();
    return r.left() + (t - lo) / (hi - lo) * r.width();
}

void ErrorTimePlot::setCursorTime(double t) {
    if (t == m_cursorT || (std::isnan(t) && std::isnan(m_cursorT))) return;
    m_cursorT = t;
    update();
}

void ErrorTimePlot::paintEvent(QPaintEvent*) {
    const qreal dpr = devicePixelRatioF();
    if (m_cache.isNull() || m_cache.size() != size() * dpr) {
        m_cache = QPixmap(size() * dpr);
        m_cache.setDevicePixelRatio(dpr);
        QPainter cp(&m_cache);
        cp.setFont(font());
        paintChart(cp, QRectF(rect()), m_chart);
    }
    QPainter p(this);
    p.drawPixmap(0, 0, m_cache);
    const QRectF r = plotRect();
    const auto [lo, hi] = timeRange();
    if (m_a && std::isfinite(m_cursorT) && m_cursorT >= lo && m_cursorT <= hi) {
        const double x = xAtTime(m_cursorT);
        p.setPen(QPen(QColor(200, 30, 30), 1.5));
        p.drawLine(QPointF(x, r.top()), QPointF(x, r.bottom()));
    }
}

void ErrorTimePlot::resizeEvent(QResizeEvent*) { m_cache = QPixmap(); }

void ErrorTimePlot::mousePressEvent(QMouseEvent* e) {
    if (m_a && e->button() == Qt::LeftButton) emit seekRequested(timeAtX(e->position().x()));
}

void ErrorTimePlot::mouseMoveEvent(QMouseEvent* e) {
    if (m_a && (e->buttons() & Qt::LeftButton)) emit seekRequested(timeAtX(e->position().x()));
}

}  // namespace ctr::ui
