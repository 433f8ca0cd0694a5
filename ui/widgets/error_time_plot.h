#pragma once
/// The error-vs-time plot of a session review (issue 11): the mean error along the backbone and
/// the tip error of each marker frame (FrameError, in mm) against the session's time, for one
/// evaluation and optionally a second one (a re-estimate, dashed), with the shared cursor drawn
/// as a vertical line; a click or a drag seeks there (seekRequested). Painted with the reports'
/// chart painter (chart/chart_painter.h). The chart is drawn once per data or size change into
/// a pixmap; a cursor move only draws the line over it, so scrubbing an hour stays cheap.
/// GUI thread only.

#include <QPixmap>
#include <QString>
#include <QWidget>
#include <memory>
#include <utility>

#include "chart/chart_painter.h"
#include "ctr/reestimate.h"

namespace ctr::ui {

class ErrorTimePlot : public QWidget {
    Q_OBJECT

public:
    explicit ErrorTimePlot(QWidget* parent = nullptr);
    ~ErrorTimePlot() override;

    /// null clears the plot (and the comparison).
    void setEvaluation(std::shared_ptr<const session::SessionEvaluation> e, const QString& label);
    /// A second evaluation, dashed, in other colours; null removes it.
    void setComparison(std::shared_ptr<const session::SessionEvaluation> e, const QString& label);
    void setCursorTime(double t);
    double cursorTime() const { return m_cursorT; }

    /// What is painted: the series (x s, y mm) and the axes' labels.
    const Chart& chart() const { return m_chart; }
    /// The plotted ranges, [lo, hi]: time in s, error in mm (the chart painter's axes).
    std::pair<double, double> timeRange() const;
    std::pair<double, double> errorRangeMm() const;
    /// The chart's data rectangle in widget coordinates, and the mapping of its x axis.
    QRectF plotRect() const;
    double timeAtX(double x) const;  ///< clamped to timeRange()
    double xAtTime(double t) const;

signals:
    void seekRequested(double t);

protected:
    void paintEvent(QPaintEvent*) override;
    void resizeEvent(QResizeEvent*) override;
    void mousePressEvent(QMouseEvent*) override;
    void mouseMoveEvent(QMouseEvent*) override;

private:
    void rebuildChart();

    std::shared_ptr<const session::SessionEvaluation> m_a, m_b;
    QString m_labelA, m_labelB;
    Chart m_chart;
    QPixmap m_cache;  ///< the chart without the cursor; null when stale
    double m_cursorT;
};

}  // namespace ctr::ui
