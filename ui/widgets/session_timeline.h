#pragma once
/// The replay's timeline (issue 11): the whole session's overview (the force channels' min/max
/// per pixel column, from the session's index alone: ctr::session::overview), the shared
/// cursor, the loop range, and the transport controls beside it. The widget only shows and
/// asks: clicking or dragging on the overview emits seekRequested (dragging scrubs), the
/// buttons emit their commands; whoever plays the session (the replay device) moves the cursor
/// with setCursorTime. Times are seconds from the session's start, shown with "s".
///
/// Keys (when the timeline or the window forwards them): Space play/pause, Left/Right one
/// sample back/forward, Shift+Left/Right one second, Home/End start/end.

#include <QWidget>

#include <utility>
#include <vector>

class QComboBox;
class QLabel;
class QToolButton;

namespace ctr::ui {

/// The overview strip: bands of fx, fy, fz (N) over the session, the cursor, the loop range.
class TimelineStrip : public QWidget {
    Q_OBJECT

public:
    struct Band {
        std::vector<std::pair<double, double>> minMax;  ///< per bin (NaN: no data there)
    };
    explicit TimelineStrip(QWidget* parent = nullptr);

    /// The session's time span and up to three bands (fx, fy, fz), each with the same bins.
    void setOverview(double t0, double t1, std::vector<Band> bands);
    void setCursorTime(double t);
    double cursorTime() const { return m_cursor; }
    /// The loop range, shaded; from > to: none.
    void setLoopRange(double from, double to);
    double t0() const { return m_t0; }
    double t1() const { return m_t1; }
    /// The time at widget x (clamped to the span) and back.
    double timeAt(double x) const;
    double xAt(double t) const;

    QSize sizeHint() const override { return {600, 56}; }
    QSize minimumSizeHint() const override { return {120, 40}; }

signals:
    /// A click or a drag (scrubbing) on the strip. Shift+drag selects a loop range instead.
    void seekRequested(double t);
    void loopRangeSelected(double from, double to);

protected:
    void paintEvent(QPaintEvent*) override;
    void mousePressEvent(QMouseEvent*) override;
    void mouseMoveEvent(QMouseEvent*) override;
    void mouseReleaseEvent(QMouseEvent*) override;

private:
    double m_t0 = 0, m_t1 = 1, m_cursor = 0;
    double m_loopFrom = 1, m_loopTo = 0;
    double m_dragFrom = 0;
    bool m_selecting = false;
    std::vector<Band> m_bands;
};

/// The strip with the transport controls: start, -1 s, step back, play/pause, step forward,
/// +1 s, end, speed (0.1x .. 10x), loop, and the time read-out.
class SessionTimeline : public QWidget {
    Q_OBJECT

public:
    explicit SessionTimeline(QWidget* parent = nullptr);

    TimelineStrip* strip() const { return m_strip; }
    void setOverview(double t0, double t1, std::vector<TimelineStrip::Band> bands);
    /// The cursor and the read-out "12.345 s / 3600.000 s"; `skipped` estimates skipped so far.
    void setCursorTime(double t);
    void setSkippedEstimates(long long skipped);
    bool isPlaying() const { return m_playing; }
    double speed() const;
    /// The speeds offered, 0.1x .. 10x.
    static const std::vector<double>& speeds();

public slots:
    /// The play button's state; the replay device's playingChanged(bool) drives it (a slot:
    /// MainWindow connects it by name, the plugin's class being unknown to the application).
    void setPlaying(bool playing);

signals:
    void playRequested();
    void pauseRequested();
    void stepRequested(int direction);   ///< +1 next sample, -1 previous
    void jumpRequested(double seconds);  ///< +-1 s
    void seekRequested(double t);        ///< the strip, start and end
    void speedChanged(double speed);
    /// loop on a range (on) or off.
    void loopChanged(bool on, double from, double to);
    /// The shared cursor moved (setCursorTime: a seek, the replay's position), s; the error
    /// read-outs and the error-vs-time plot follow it.
    void cursorMoved(double t);

protected:
    void keyPressEvent(QKeyEvent*) override;

private:
    void togglePlay();

    TimelineStrip* m_strip = nullptr;
    QToolButton* m_play = nullptr;
    QToolButton* m_loop = nullptr;
    QComboBox* m_speed = nullptr;
    QLabel* m_time = nullptr;
    QLabel* m_skipped = nullptr;
    bool m_playing = false;
    double m_loopFrom = 0, m_loopTo = 0;
};

}  // namespace ctr::ui
