#pragma once
/// Live plot of the six wrench channels, raw and filtered: forces (N) above, moments (N·mm or
/// N·m) below, over a scrolling time window. Fed in batches at display rate from the GUI thread.
///
/// Drawing cost does not grow with the sample rate: samples are folded into one min/max bin per
/// pixel column, so a trace is at most two vertices per column. The bins are kept from frame to
/// frame on absolute time (bin k covers [k w, (k + 1) w), w = window / columns), so a frame only
/// folds the samples that arrived since the last one; the whole window is rescanned only when the
/// window, the width or the data epoch changes. GUI thread only, like every widget.
///
/// The painting itself is ui/export/plot_export.h's paintWrenchPlots, which the PNG and SVG
/// exports call too; exportFigure() hands what the plot shows now to it at any size.

#include <QElapsedTimer>
#include <QPointF>
#include <QFontMetrics>
#include <QWidget>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "ctr/types.h"
#include "export/plot_export.h"  // the one painter of the plots, screen and files (issue 12)

class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QPainter;
class QPushButton;

namespace ctr::ui {

class WrenchPlot : public QWidget {
    Q_OBJECT

public:
    using Plot = WrenchPlotKind;
    using MomentUnit = ctr::ui::MomentUnit;

    /// One stored sample: t in s, wrenches in SI (N, N·m), as stored (float precision).
    struct Readout {
        bool valid = false;  ///< false when there is no sample (or no cursor)
        double t = 0;
        Wrench raw;
        Wrench filtered;
    };

    /// A value range in SI (N for forces, N·m for moments).
    using Range = ValueRange;

    static constexpr double kMinWindowS = 1.0;  ///< the time-window setting's range, s
    static constexpr double kMaxWindowS = 60.0;
    static constexpr double kMinZoomWindowS = 0.05;  ///< the wheel may zoom in below 1 s, s
    /// 60 s at 8 kHz (the JR3's rate) plus one second, so a full 60 s window stays whole when
    /// the sensor clock runs slightly fast.
    static constexpr int kDefaultCapacity = 61 * 8000;

    /// `capacity` samples are allocated here, once.
    explicit WrenchPlot(QWidget* parent = nullptr, int capacity = kDefaultCapacity);
    ~WrenchPlot() override;

    /// Appends one sample (t in s, non-decreasing; wrenches in N and N·m). A non-finite t is
    /// dropped; a t earlier than the newest sample starts a new record (a restarted stream).
    void append(double t, const ctr::Wrench& raw, const ctr::Wrench& filtered);
    /// Appends n samples (arrays of n), then schedules one repaint.
    void appendBatch(const double* t, const ctr::Wrench* raw, const ctr::Wrench* filtered, int n);
    /// Forgets every sample.
    void clear();

    int capacity() const { return m_capacity; }
    /// Samples held (at most capacity()).
    int sampleCount() const;
    /// Samples appended since the last clear, including those the ring has overwritten.
    std::int64_t totalAppended() const { return m_total; }
    double oldestTime() const;  ///< s, NaN when empty
    double newestTime() const;  ///< s, NaN when empty

    /// The scrolling window, s, clamped to [kMinWindowS, kMaxWindowS]. Also resets the zoom.
    void setTimeWindow(double seconds);
    double timeWindow() const { return m_baseWindow; }
    /// The window shown after wheel zooming, s.
    double visibleWindow() const { return m_window; }
    /// Multiplies the visible window by `factor` (< 1 zooms in), clamped to
    /// [kMinZoomWindowS, kMaxWindowS]. Anchored at the newest sample, or at `anchorT` (s) when
    /// paused and anchorT is finite.
    void zoomTime(double factor, double anchorT = std::numeric_limits<double>::quiet_NaN());
    /// Back to timeWindow() and, when paused, to the instant of pausing.
    void resetZoom();
    /// The time span shown, [t0, t1] in s.
    std::pair<double, double> visibleTimeRange() const;

    /// While paused the view stands still; samples are still recorded.
    void setPaused(bool paused);
    bool isPaused() const { return m_paused; }

    /// Autoscale (the default) fits the visible data of both traces.
    void setAutoscale(Plot plot, bool on);
    bool autoscale(Plot plot) const;
    /// Fixed value range in SI (N for Forces, N·m for Moments); turns autoscale off. Ignored
    /// unless lo < hi, both finite.
    void setFixedRange(Plot plot, double lo, double hi);
    /// The range the last paint used, SI.
    Range valueRange(Plot plot) const;

    void setMomentUnit(MomentUnit unit);
    MomentUnit momentUnit() const { return m_momentUnit; }

    /// The stored sample nearest to time t (s).
    Readout readoutAt(double t) const;
    /// The sample nearest to the cursor; invalid when the cursor is not over a plot.
    Readout cursorReadout() const;
    /// Puts the cursor at time t (s), as a mouse move over the plot does; NaN hides it.
    void setCursorTime(double t);
    double cursorTime() const { return m_cursorT; }

    /// Vertices of all traces drawn by the last paint (a debug counter for the decimation).
    int lastDrawnVertexCount() const { return m_lastVertexCount; }
    /// Samples folded into pixel columns by the last paint: the new ones in steady scrolling,
    /// the whole window after a change of window, width or record (a debug counter).
    std::int64_t lastFoldedSampleCount() const { return m_lastFolded; }
    /// The widget the plots are painted on (mouse events go here).
    QWidget* canvas() const;
    /// The data area of a plot in canvas() coordinates, for its current size.
    QRect plotRect(Plot plot) const;
    /// The vertical axis title that fits `available` pixels in `fm`: "moment (N·mm)", else
    /// "M (N·mm)", else the unit alone.
    static QString axisTitle(Plot plot, MomentUnit unit, const QFontMetrics& fm, int available);
    /// What the plot shows now, as a figure of `size` for a file (plot_export.h): its visible
    /// time range and data, folded again for the figure's pixel columns, its value ranges and
    /// moment unit; `plots` empty: both. Without the screen's decorations (cursor, PAUSED, the
    /// autoscale and zoom notes) and in black on white whatever the theme.
    WrenchFigure exportFigure(const QSize& size, const std::vector<Plot>& plots = {}) const;
    /// Canvas x coordinate <-> time (s) for the current view.
    double timeAtX(double x) const;
    double xAtTime(double t) const;

signals:
    void pausedChanged(bool paused);
    void timeWindowChanged(double seconds);

private:
    class Canvas;  // the painted child; as a nested class it may call the private painters

    struct PlotState {
        bool autoscale = true;
        Range fixed;
        Range shown;  ///< SI, of the last paint
    };

    double timeOf(std::int64_t seq) const { return m_t[slot(seq)]; }
    float valueOf(int channel, std::int64_t seq) const {
        return m_values[static_cast<std::size_t>(channel) * m_capacity + slot(seq)];
    }
    std::size_t slot(std::int64_t seq) const { return static_cast<std::size_t>(seq % m_capacity); }
    std::int64_t oldestSeq() const { return m_total - sampleCount(); }
    /// First stored sample with t >= time (m_total if none).
    std::int64_t lowerBound(double time) const;
    void store(double t, const ctr::Wrench& raw, const ctr::Wrench& filtered);
    void afterAppend();
    double viewEnd() const;

    void updateBins(double t0, double t1, int columns);
    const float* valuesAt(std::int64_t seq) const { return &m_values[slot(seq)]; }

    double displayScale(Plot plot) const;
    QString unitText(Plot plot) const;
    void layoutPlots(const QSize& size, QRect& forces, QRect& moments) const;
    void paintCanvas(QPainter& painter, const QSize& size);
    void updateReadoutLabel();
    void showContextMenu(Plot plot, const QPoint& globalPos);
    void editFixedRange(Plot plot);

    int m_capacity;
    std::vector<double> m_t;      ///< s, ring of m_capacity
    std::vector<float> m_values;  ///< 12 rings of m_capacity: fx..mz raw, then fx..mz filtered
    std::int64_t m_total = 0;
    int m_epoch = 0;

    double m_baseWindow = 10.0;
    double m_window = 10.0;
    bool m_paused = false;
    double m_pausedEnd = 0;  ///< view end while paused, s
    double m_viewEnd = 0;    ///< view end while paused after zooming, s
    /// Before any data: +-1 N and +-0.1 N·m (+-100 N·mm), the order of a CTR's loads.
    PlotState m_plots[2] = {{true, {-1, 1}, {-1, 1}}, {true, {-0.1, 0.1}, {-0.1, 0.1}}};
    MomentUnit m_momentUnit = MomentUnit::NewtonMillimetre;
    double m_cursorT;

    /// The min/max columns of the visible window, kept from frame to frame on absolute time.
    WrenchBins m_bins;
    int m_binsEpoch = -1;
    std::int64_t m_binsNextSeq = 0;  ///< first sample not folded yet
    std::vector<QPointF> m_points;  ///< polyline scratch, sized once per width
    int m_lastVertexCount = 0;
    std::int64_t m_lastFolded = 0;
    QElapsedTimer m_labelClock;  ///< throttles the read-out label while data streams

    Canvas* m_canvas = nullptr;
    QDoubleSpinBox* m_windowSpin = nullptr;
    QPushButton* m_pauseButton = nullptr;
    QComboBox* m_unitCombo = nullptr;
    QLabel* m_readout = nullptr;
};

}  // namespace ctr::ui
