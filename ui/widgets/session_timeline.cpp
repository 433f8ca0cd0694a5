#include "widgets/session_timeline.h"

#include <QComboBox>
#include <QHBoxLayout>
#include <QKeyEvent>
#include <QLabel>
#include <QMouseEvent>
#include <QPainter>
#include <QToolButton>
#include <QVBoxLayout>

#include <algorithm>
#include <cmath>

namespace ctr::ui {

namespace {
// The wrench plot's axis colours (x red, y green, z blue).
const QColor kBand[3] = {QColor(214, 39, 40, 150), QColor(44, 160, 44, 150), QColor(31, 119, 180, 150)};
}  // namespace

TimelineStrip::TimelineStrip(QWidget* parent) : QWidget(parent) {
    setObjectName("timeline.strip");
    setMouseTracking(false);
    setCursor(Qt::PointingHandCursor);
    setToolTip("Click or drag to seek; Shift+drag to select a loop range");
}

void TimelineStrip::setOverview(double t0, double t1, std::vector<Band> bands) {
    m_t0 = t0;
    m_t1 = t1 > t0 ? t1 : t0 + 1e-9;
    m_bands = std::move(bands);
    update();
}

void TimelineStrip::setCursorTime(double t) {
    if (t == m_cursor) return;
    m_cursor = t;
    update();
}

void TimelineStrip::setLoopRange(double from, double to) {
    m_loopFrom = from;
    m_loopTo = to;
    update();
}

double TimelineStrip::timeAt(double x) const {
    const double w = std::max(1, width() - 1);
    return m_t0 + std::clamp(x / w, 0.0, 1.0) * (m_t1 - m_t0);
}

double TimelineStrip::xAt(double t) const {
    return (t - m_t0) / (m_t1 - m_t0) * std::max(1, width() - 1);
}

void TimelineStrip::paintEvent(QPaintEvent*) {
    QPainter p(this);
    p.fillRect(rect(), QColor(250, 250, 250));
    const int h = height();
    if (m_loopFrom <= m_loopTo) {
        const double a = xAt(m_loopFrom), b = xAt(m_loopTo);
        p.fillRect(QRectF(a, 0, std::max(1.0, b - a), h), QColor(255, 220, 120, 120));
    }
    // Bands: all on one scale (N), each bin a vertical bar from min to max.
    double lo = INFINITY, hi = -INFINITY;
    for (const Band& band : m_bands)
        for (const auto& [a, b] : band.minMax)
            if (std::isfinite(a) && std::isfinite(b)) {
                lo = std::min(lo, a);
                hi = std::max(hi, b);
            }
    if (lo <= hi) {
        if (hi - lo < 1e-9) {
            lo -= 0.5;
            hi += 0.5;
        }
        const double top = 3, bottom = h - 3;
        auto yOf = [&](double v) { return bottom - (v - lo) / (hi - lo) * (bottom - top); };
        for (std::size_t k = 0; k < m_bands.size() && k < 3; ++k) {
            const auto& bins = m_bands[k].minMax;
            if (bins.empty()) continue;
            p.setPen(QPen(kBand[k], 1));
            const double colW = static_cast<double>(std::max(1, width() - 1)) / static_cast<double>(bins.size());
            for (std::size_t i = 0; i < bins.size(); ++i) {
                const auto& [a, b] = bins[i];
                if (!std::isfinite(a) || !std::isfinite(b)) continue;
                const double x = (static_cast<double>(i) + 0.5) * colW;
                p.drawLine(QPointF(x, yOf(a)), QPointF(x, std::min(yOf(b), yOf(a) - 0.5)));
            }
        }
    }
    p.setPen(QPen(QColor(0, 0, 0), 2));
    const double x = xAt(m_cursor);
    p.drawLine(QPointF(x, 0), QPointF(x, h));
    p.setPen(QColor(160, 160, 160));
    p.drawRect(rect().adjusted(0, 0, -1, -1));
}

void TimelineStrip::mousePressEvent(QMouseEvent* e) {
    if (e->button() != Qt::LeftButton) return;
    m_selecting = e->modifiers() & Qt::ShiftModifier;
    m_dragFrom = timeAt(e->position().x());
    if (!m_selecting) emit seekRequested(m_dragFrom);
}

void TimelineStrip::mouseMoveEvent(QMouseEvent* e) {
    if (!(e->buttons() & Qt::LeftButton)) return;
    const double t = timeAt(e->position().x());
    if (m_selecting)
        setLoopRange(std::min(m_dragFrom, t), std::max(m_dragFrom, t));
    else
        emit seekRequested(t);  // scrubbing
}

void TimelineStrip::mouseReleaseEvent(QMouseEvent* e) {
    if (e->button() != Qt::LeftButton || !m_selecting) return;
    m_selecting = false;
    const double t = timeAt(e->position().x());
    const double a = std::min(m_dragFrom, t), b = std::max(m_dragFrom, t);
    if (b > a) {
        setLoopRange(a, b);
        emit loopRangeSelected(a, b);
    }
}

const std::vector<double>& SessionTimeline::speeds() {
    static const std::vector<double> s{0.1, 0.25, 0.5, 1.0, 2.0, 4.0, 10.0};
    return s;
}

SessionTimeline::SessionTimeline(QWidget* parent) : QWidget(parent) {
    setObjectName("timeline");
    setFocusPolicy(Qt::StrongFocus);
    auto* layout = new QVBoxLayout(this);
    layout->setContentsMargins(4, 2, 4, 2);
    m_strip = new TimelineStrip(this);
    layout->addWidget(m_strip);
    auto* row = new QHBoxLayout;
    layout->addLayout(row);
    auto button = [&](const QString& text, const QString& name, const QString& tip) {
        auto* b = new QToolButton(this);
        b->setText(text);
        b->setObjectName(name);
        b->setToolTip(tip);
        row->addWidget(b);
        return b;
    };
    connect(button("|<", "timeline.start", "Start (Home)"), &QToolButton::clicked, this,
            [this] { emit seekRequested(m_strip->t0()); });
    connect(button("-1 s", "timeline.back1s", "One second back (Shift+Left)"), &QToolButton::clicked, this,
            [this] { emit jumpRequested(-1.0); });
    connect(button("<", "timeline.stepBack", "Previous sample (Left)"), &QToolButton::clicked, this,
            [this] { emit stepRequested(-1); });
    m_play = button("Play", "timeline.play", "Play / pause (Space)");
    connect(m_play, &QToolButton::clicked, this, &SessionTimeline::togglePlay);
    connect(button(">", "timeline.stepForward", "Next sample (Right)"), &QToolButton::clicked, this,
            [this] { emit stepRequested(+1); });
    connect(button("+1 s", "timeline.forward1s", "One second forward (Shift+Right)"), &QToolButton::clicked,
            this, [this] { emit jumpRequested(+1.0); });
    connect(button(">|", "timeline.end", "End (End)"), &QToolButton::clicked, this,
            [this] { emit seekRequested(m_strip->t1()); });
    m_speed = new QComboBox(this);
    m_speed->setObjectName("timeline.speed");
    m_speed->setToolTip("Replay speed: above 1x estimates may be skipped (counted), plot samples never");
    for (double s : speeds()) m_speed->addItem(QString::number(s) + "x", s);
    m_speed->setCurrentIndex(3);
    connect(m_speed, &QComboBox::currentIndexChanged, this, [this] { emit speedChanged(speed()); });
    row->addWidget(m_speed);
    m_loop = button("Loop", "timeline.loop", "Loop the selected range (Shift+drag on the timeline)");
    m_loop->setCheckable(true);
    connect(m_loop, &QToolButton::toggled, this,
            [this](bool on) { emit loopChanged(on && m_loopTo > m_loopFrom, m_loopFrom, m_loopTo); });
    connect(m_strip, &TimelineStrip::loopRangeSelected, this, [this](double a, double b) {
        m_loopFrom = a;
        m_loopTo = b;
        if (m_loop->isChecked()) emit loopChanged(true, a, b);
    });
    connect(m_strip, &TimelineStrip::seekRequested, this, &SessionTimeline::seekRequested);
    m_time = new QLabel(this);
    m_time->setObjectName("timeline.time");
    row->addWidget(m_time, 1);
    m_skipped = new QLabel(this);
    m_skipped->setObjectName("timeline.skipped");
    row->addWidget(m_skipped);
    setCursorTime(0);
}

void SessionTimeline::setOverview(double t0, double t1, std::vector<TimelineStrip::Band> bands) {
    m_strip->setOverview(t0, t1, std::move(bands));
    setCursorTime(m_strip->cursorTime());
}

void SessionTimeline::setCursorTime(double t) {
    m_strip->setCursorTime(t);
    m_time->setText(QString("%1 s / %2 s").arg(t, 0, 'f', 3).arg(m_strip->t1(), 0, 'f', 3));
    emit cursorMoved(t);
}

void SessionTimeline::setSkippedEstimates(long long skipped) {
    m_skipped->setText(skipped > 0 ? QString("estimates skipped: %1").arg(skipped) : QString());
}

void SessionTimeline::setPlaying(bool playing) {
    m_playing = playing;
    m_play->setText(playing ? "Pause" : "Play");
}

double SessionTimeline::speed() const { return m_speed->currentData().toDouble(); }

void SessionTimeline::togglePlay() {
    if (m_playing)
        emit pauseRequested();
    else
        emit playRequested();
    setPlaying(!m_playing);
}

void SessionTimeline::keyPressEvent(QKeyEvent* e) {
    const bool shift = e->modifiers() & Qt::ShiftModifier;
    switch (e->key()) {
    case Qt::Key_Space: togglePlay(); break;
    case Qt::Key_Left: shift ? emit jumpRequested(-1.0) : emit stepRequested(-1); break;
    case Qt::Key_Right: shift ? emit jumpRequested(+1.0) : emit stepRequested(+1); break;
    case Qt::Key_Home: emit seekRequested(m_strip->t0()); break;
    case Qt::Key_End: emit seekRequested(m_strip->t1()); break;
    default: QWidget::keyPressEvent(e); return;
    }
    e->accept();
}

}  // namespace ctr::ui
