#include "widgets/wrench_plot.h"

#include <QComboBox>
#include <QContextMenuEvent>
#include <QDialog>
#include <QDialogButtonBox>
#include <QDoubleSpinBox>
#include <QFontDatabase>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QMenu>
#include <QMouseEvent>
#include <QPainter>
#include <QPushButton>
#include <QVBoxLayout>
#include <QWheelEvent>
#include <algorithm>
#include <cmath>

#include "common/ticks.h"  // niceStep, forEachTick, tickDecimals: counted ticks (issue 8)

namespace ctr::ui {

namespace {

constexpr int kChannels = 6;  // fx fy fz mx my mz
constexpr int kStored = 12;   // raw then filtered
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();
/// The read-out label is text layout: a few updates a second are plenty while data streams.
constexpr qint64 kLabelIntervalMs = 100;

/// The read-out: its size never depends on the numbers in it. Every setText asks the layouts
/// again (the plot's, the dock's, the main window's), and a rich-text label answers by laying
/// its table out, milliseconds each time (--benchmark: 2.5-6 ms per update, 10 per second). The
/// hint is computed once per font and style instead.
class ReadoutLabel : public QLabel {
public:
    using QLabel::QLabel;
    QSize sizeHint() const override {
        if (!m_hint.isValid()) m_hint = QLabel::sizeHint();
        return m_hint;
    }
    QSize minimumSizeHint() const override { return {0, sizeHint().height()}; }
    bool hasHeightForWidth() const override { return false; }
    /// Measure again at the next layout (the table's shape changed).
    void resetHint() {
        m_hint = QSize();
        updateGeometry();
    }

protected:
    void changeEvent(QEvent* e) override {
        if (e->type() == QEvent::FontChange || e->type() == QEvent::StyleChange) m_hint = QSize();
        QLabel::changeEvent(e);
    }

private:
    mutable QSize m_hint;
};

const char* const kChannelNames[kChannels] = {"fx", "fy", "fz", "mx", "my", "mz"};

/// x red, y green, z blue: the axis colours of every 3D view the operator also looks at.
QColor axisColor(int axis) {
    static const QColor colors[3] = {QColor(214, 39, 40), QColor(44, 160, 44),
                                     QColor(31, 119, 180)};
    return colors[axis % 3];
}

/// The raw trace: the channel colour washed out towards white, so the bold filtered trace on
/// top of it stays readable.
QColor rawColor(int axis) {
    const QColor c = axisColor(axis);
    auto wash = [](int v) { return v + (255 - v) * 6 / 10; };
    return QColor(wash(c.red()), wash(c.green()), wash(c.blue()));
}

double componentOf(const Wrench& w, int channel) {
    return channel < 3 ? w.force[channel] : w.moment[channel - 3];
}

}  // namespace

/// The painted area: hands its events to the plot, which owns all state.
class WrenchPlot::Canvas : public QWidget {
public:
    explicit Canvas(WrenchPlot* plot) : QWidget(plot), m_plot(plot) {
        setMouseTracking(true);
        setAttribute(Qt::WA_OpaquePaintEvent);
        setMinimumSize(320, 240);
        setSizePolicy(QSizePolicy::Expanding, QSizePolicy::Expanding);
    }
    QSize sizeHint() const override { return {900, 520}; }

protected:
    void paintEvent(QPaintEvent*) override {
        QPainter painter(this);
        m_plot->paintCanvas(painter, size());
    }
    void mouseMoveEvent(QMouseEvent* e) override {
        QRect f, m;
        m_plot->layoutPlots(size(), f, m);
        const QPointF pos = e->position();
        const bool inside = pos.x() >= f.left() && pos.x() <= f.right() + 1 && pos.y() >= f.top() &&
                            pos.y() <= m.bottom() + 1;
        m_plot->setCursorTime(inside ? m_plot->timeAtX(pos.x()) : kNaN);
    }
    void leaveEvent(QEvent*) override { m_plot->setCursorTime(kNaN); }
    void wheelEvent(QWheelEvent* e) override {
        const double notches = e->angleDelta().y() / 120.0;
        if (notches == 0) return;
        // One notch away from the user zooms in by 20 %.
        m_plot->zoomTime(std::pow(0.8, notches), m_plot->timeAtX(e->position().x()));
        e->accept();
    }
    void contextMenuEvent(QContextMenuEvent* e) override {
        QRect f, m;
        m_plot->layoutPlots(size(), f, m);
        m_plot->showContextMenu(e->pos().y() < m.top() ? Plot::Forces : Plot::Moments,
                                e->globalPos());
    }

private:
    WrenchPlot* m_plot;
};

WrenchPlot::WrenchPlot(QWidget* parent, int capacity)
    : QWidget(parent), m_capacity(std::max(2, capacity)), m_cursorT(kNaN) {
    m_t.assign(static_cast<std::size_t>(m_capacity), 0.0);
    m_values.assign(static_cast<std::size_t>(m_capacity) * kStored, 0.0f);
    m_labelClock.start();

    m_windowSpin = new QDoubleSpinBox(this);
    m_windowSpin->setObjectName("windowSpin");
    m_windowSpin->setRange(kMinWindowS, kMaxWindowS);
    m_windowSpin->setDecimals(1);
    m_windowSpin->setSingleStep(1.0);
    m_windowSpin->setSuffix(" s");
    m_windowSpin->setKeyboardTracking(false);
    m_windowSpin->setValue(m_baseWindow);
    m_windowSpin->setToolTip(tr("Time window shown (1-60 s); the mouse wheel zooms"));
    connect(m_windowSpin, &QDoubleSpinBox::valueChanged, this, &WrenchPlot::setTimeWindow);

    m_pauseButton = new QPushButton(tr("Pause"), this);
    m_pauseButton->setObjectName("pauseButton");
    m_pauseButton->setCheckable(true);
    m_pauseButton->setToolTip(tr("Freeze the view; samples are still recorded"));
    connect(m_pauseButton, &QPushButton::toggled, this, &WrenchPlot::setPaused);

    auto* reset = new QPushButton(tr("Reset zoom"), this);
    reset->setObjectName("resetZoomButton");
    connect(reset, &QPushButton::clicked, this, &WrenchPlot::resetZoom);

    m_unitCombo = new QComboBox(this);
    m_unitCombo->setObjectName("momentUnitCombo");
    m_unitCombo->addItem(QStringLiteral("N·mm"));
    m_unitCombo->addItem(QStringLiteral("N·m"));
    connect(m_unitCombo, &QComboBox::currentIndexChanged, this, [this](int index) {
        setMomentUnit(index == 1 ? MomentUnit::NewtonMetre : MomentUnit::NewtonMillimetre);
    });

    auto* bar = new QHBoxLayout;
    bar->addWidget(new QLabel(tr("Window:"), this));
    bar->addWidget(m_windowSpin);
    bar->addWidget(m_pauseButton);
    bar->addWidget(reset);
    bar->addStretch(1);
    bar->addWidget(new QLabel(tr("Moments in:"), this));
    bar->addWidget(m_unitCombo);

    m_canvas = new Canvas(this);

    m_readout = new ReadoutLabel(this);
    m_readout->setObjectName("readoutLabel");
    m_readout->setTextFormat(Qt::RichText);
    m_readout->setFont(QFontDatabase::systemFont(QFontDatabase::FixedFont));
    m_readout->setTextInteractionFlags(Qt::TextSelectableByMouse);
    // The numbers change width as they stream; the label must never resize the canvas (a new
    // width means a full rescan of the window).
    m_readout->setSizePolicy(QSizePolicy::Ignored, QSizePolicy::Fixed);

    auto* layout = new QVBoxLayout(this);
    layout->setContentsMargins(4, 4, 4, 4);
    layout->addLayout(bar);
    layout->addWidget(m_canvas, 1);
    layout->addWidget(m_readout);
    updateReadoutLabel();
    static_cast<ReadoutLabel*>(m_readout)->resetHint();  // measured with its table in it
}

WrenchPlot::~WrenchPlot() = default;

// ---- data -------------------------------------------------------------------------------------

int WrenchPlot::sampleCount() const {
    return static_cast<int>(std::min<std::int64_t>(m_total, m_capacity));
}

double WrenchPlot::oldestTime() const {
    return m_total == 0 ? kNaN : timeOf(oldestSeq());
}

double WrenchPlot::newestTime() const {
    return m_total == 0 ? kNaN : timeOf(m_total - 1);
}

void WrenchPlot::store(double t, const Wrench& raw, const Wrench& filtered) {
    if (!std::isfinite(t)) return;
    if (m_total > 0 && t < timeOf(m_total - 1)) {
        // Time ran backwards: a new stream. Mixing it into the old record would break the
        // binary searches, which need non-decreasing time.
        m_total = 0;
        ++m_epoch;
    }
    const std::size_t s = slot(m_total);
    m_t[s] = t;
    // Float storage halves the ring (27 MB instead of 51 MB at capacity); its 7 significant
    // digits are far below any F/T sensor's resolution.
    for (int c = 0; c < kChannels; ++c) {
        m_values[static_cast<std::size_t>(c) * m_capacity + s] =
            static_cast<float>(componentOf(raw, c));
        m_values[static_cast<std::size_t>(c + kChannels) * m_capacity + s] =
            static_cast<float>(componentOf(filtered, c));
    }
    ++m_total;
}

void WrenchPlot::append(double t, const Wrench& raw, const Wrench& filtered) {
    store(t, raw, filtered);
    afterAppend();
}

void WrenchPlot::appendBatch(const double* t, const Wrench* raw, const Wrench* filtered, int n) {
    for (int i = 0; i < n; ++i) store(t[i], raw[i], filtered[i]);
    if (n > 0) afterAppend();
}

void WrenchPlot::afterAppend() {
    // update() only marks the canvas dirty: Qt paints once per event-loop pass, however many
    // batches arrived. A paused view does not move, so it need not repaint at all.
    if (!m_paused) m_canvas->update();
    if (m_labelClock.elapsed() >= kLabelIntervalMs) updateReadoutLabel();
}

void WrenchPlot::clear() {
    m_total = 0;
    ++m_epoch;
    m_bins.valid = false;
    m_canvas->update();
    updateReadoutLabel();
}

std::int64_t WrenchPlot::lowerBound(double time) const {
    std::int64_t lo = oldestSeq(), hi = m_total;
    while (lo < hi) {
        const std::int64_t mid = lo + (hi - lo) / 2;
        if (timeOf(mid) < time)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo;
}

WrenchPlot::Readout WrenchPlot::readoutAt(double t) const {
    Readout r;
    if (m_total == 0 || !std::isfinite(t)) return r;
    std::int64_t seq = lowerBound(t);
    if (seq == m_total || (seq > oldestSeq() && t - timeOf(seq - 1) <= timeOf(seq) - t)) --seq;
    r.valid = true;
    r.t = timeOf(seq);
    for (int c = 0; c < 3; ++c) {
        r.raw.force[c] = valueOf(c, seq);
        r.raw.moment[c] = valueOf(c + 3, seq);
        r.filtered.force[c] = valueOf(c + kChannels, seq);
        r.filtered.moment[c] = valueOf(c + 3 + kChannels, seq);
    }
    return r;
}

WrenchPlot::Readout WrenchPlot::cursorReadout() const {
    return std::isfinite(m_cursorT) ? readoutAt(m_cursorT) : Readout{};
}

// ---- view -------------------------------------------------------------------------------------

void WrenchPlot::setTimeWindow(double seconds) {
    if (!std::isfinite(seconds)) return;
    seconds = std::clamp(seconds, kMinWindowS, kMaxWindowS);
    const bool changed = seconds != m_baseWindow;
    m_baseWindow = seconds;
    m_window = seconds;
    m_viewEnd = m_pausedEnd;
    {
        const QSignalBlocker block(m_windowSpin);
        m_windowSpin->setValue(seconds);
    }
    m_canvas->update();
    if (changed) emit timeWindowChanged(seconds);
}

void WrenchPlot::zoomTime(double factor, double anchorT) {
    if (!(factor > 0) || !std::isfinite(factor)) return;
    const double window = std::clamp(m_window * factor, kMinZoomWindowS, kMaxWindowS);
    if (m_paused && std::isfinite(anchorT)) {
        // Keep the instant under the mouse where it is.
        m_viewEnd = anchorT + (m_viewEnd - anchorT) * (window / m_window);
    }
    m_window = window;
    m_canvas->update();
}

void WrenchPlot::resetZoom() {
    m_window = m_baseWindow;
    m_viewEnd = m_pausedEnd;
    m_canvas->update();
}

double WrenchPlot::viewEnd() const {
    if (m_paused) return m_viewEnd;
    return m_total == 0 ? 0.0 : newestTime();
}

std::pair<double, double> WrenchPlot::visibleTimeRange() const {
    const double end = viewEnd();
    return {end - m_window, end};
}

void WrenchPlot::setPaused(bool paused) {
    if (paused == m_paused) return;
    m_paused = paused;
    if (paused) {
        m_pausedEnd = m_total == 0 ? 0.0 : newestTime();
        m_viewEnd = m_pausedEnd;
    }
    {
        const QSignalBlocker block(m_pauseButton);
        m_pauseButton->setChecked(paused);
    }
    m_pauseButton->setText(paused ? tr("Resume") : tr("Pause"));
    m_canvas->update();
    updateReadoutLabel();
    emit pausedChanged(paused);
}

void WrenchPlot::setAutoscale(Plot plot, bool on) {
    m_plots[static_cast<int>(plot)].autoscale = on;
    m_canvas->update();
}

bool WrenchPlot::autoscale(Plot plot) const {
    return m_plots[static_cast<int>(plot)].autoscale;
}

void WrenchPlot::setFixedRange(Plot plot, double lo, double hi) {
    if (!std::isfinite(lo) || !std::isfinite(hi) || !(lo < hi)) return;
    PlotState& s = m_plots[static_cast<int>(plot)];
    s.fixed = {lo, hi};
    s.autoscale = false;
    m_canvas->update();
}

WrenchPlot::Range WrenchPlot::valueRange(Plot plot) const {
    return m_plots[static_cast<int>(plot)].shown;
}

void WrenchPlot::setMomentUnit(MomentUnit unit) {
    m_momentUnit = unit;
    {
        const QSignalBlocker block(m_unitCombo);
        m_unitCombo->setCurrentIndex(unit == MomentUnit::NewtonMetre ? 1 : 0);
    }
    m_canvas->update();
    updateReadoutLabel();
}

void WrenchPlot::setCursorTime(double t) {
    if (t == m_cursorT || (std::isnan(t) && std::isnan(m_cursorT))) return;
    m_cursorT = t;
    m_canvas->update();
    updateReadoutLabel();
}

QWidget* WrenchPlot::canvas() const {
    return m_canvas;
}

QRect WrenchPlot::plotRect(Plot plot) const {
    QRect f, m;
    layoutPlots(m_canvas->size(), f, m);
    return plot == Plot::Forces ? f : m;
}

double WrenchPlot::timeAtX(double x) const {
    const QRect r = plotRect(Plot::Forces);
    const auto [t0, t1] = visibleTimeRange();
    return t0 + (x - r.left()) / std::max(1, r.width()) * (t1 - t0);
}

double WrenchPlot::xAtTime(double t) const {
    const QRect r = plotRect(Plot::Forces);
    const auto [t0, t1] = visibleTimeRange();
    return r.left() + (t - t0) / (t1 - t0) * r.width();
}

double WrenchPlot::displayScale(Plot plot) const {
    if (plot == Plot::Forces) return 1.0;
    return m_momentUnit == MomentUnit::NewtonMillimetre ? 1e3 : 1.0;
}

QString WrenchPlot::axisTitle(Plot plot, MomentUnit unit, const QFontMetrics& fm, int available) {
    const QString u = unitText(plot, unit);
    const bool forces = plot == Plot::Forces;
    const QString full = QStringLiteral("%1 (%2)").arg(forces ? tr("force") : tr("moment"), u);
    if (fm.horizontalAdvance(full) <= available) return full;
    const QString brief = QStringLiteral("%1 (%2)").arg(forces ? tr("F") : tr("M"), u);
    if (fm.horizontalAdvance(brief) <= available) return brief;
    return u;
}

QString WrenchPlot::unitText(Plot plot, MomentUnit unit) {
    if (plot == Plot::Forces) return QStringLiteral("N");
    return unit == MomentUnit::NewtonMillimetre ? QStringLiteral("N·mm") : QStringLiteral("N·m");
}

QString WrenchPlot::unitText(Plot plot) const {
    return unitText(plot, m_momentUnit);
}

// ---- decimation -------------------------------------------------------------------------------

void WrenchPlot::updateBins(double t0, double t1, int columns) {
    m_lastFolded = 0;
    if (m_total == 0 || columns < 1) {
        m_bins.valid = false;
        return;
    }
    BinCache& b = m_bins;
    // From the window, not from t1 - t0: the bin width must compare equal from frame to frame.
    const double width = m_window / columns;
    const auto kFirst = static_cast<std::int64_t>(std::floor(t0 / width));
    const auto kLast = static_cast<std::int64_t>(std::floor(t1 / width));
    // At most columns + 2 bins are visible; two spare slots keep the ring from wrapping onto
    // itself through rounding at the edges.
    const std::size_t ringSize = static_cast<std::size_t>(columns) + 4;

    const bool reuse = b.valid && b.epoch == m_epoch && b.width == width &&
                       b.ring.size() == ringSize && b.nextSeq >= oldestSeq() && kFirst >= b.first &&
                       kFirst <= b.last + 1 && kLast >= b.last;
    if (reuse) {
        b.first = kFirst;  // bins that scrolled out are simply forgotten
    } else {
        if (b.ring.size() != ringSize) {
            b.ring.assign(ringSize, Bin{});
            m_points.assign(2 * ringSize, QPointF());
        }
        b.valid = true;
        b.epoch = m_epoch;
        b.width = width;
        b.first = kFirst;
        b.last = kFirst - 1;
        b.nextSeq = lowerBound(static_cast<double>(kFirst) * width);
    }
    for (; b.nextSeq < m_total; ++b.nextSeq) {
        const auto k = static_cast<std::int64_t>(std::floor(timeOf(b.nextSeq) / width));
        if (k > kLast) break;  // paused: newer samples wait until the view reaches them
        if (k < b.first) continue;
        if (k > b.last) {
            for (std::int64_t j = std::max(b.last + 1, b.first); j <= k; ++j) binAt(j).count = 0;
            b.last = k;
        }
        foldSample(b.nextSeq, k);
        ++m_lastFolded;
    }
}

void WrenchPlot::foldSample(std::int64_t seq, std::int64_t k) {
    Bin& bin = binAt(k);
    if (bin.count == 0) {
        std::fill(std::begin(bin.lo), std::end(bin.lo), kInf);
        std::fill(std::begin(bin.hi), std::end(bin.hi), -kInf);
        bin.hiFirst = 0;
    }
    const std::size_t s = slot(seq);
    for (int c = 0; c < kStored; ++c) {
        const float v = m_values[static_cast<std::size_t>(c) * m_capacity + s];
        if (!std::isfinite(v)) continue;  // a dropped reading leaves a gap, not a spike
        const auto bit = static_cast<std::uint16_t>(1u << c);
        // Whichever extreme was set last comes second in the column's two vertices.
        if (v < bin.lo[c]) {
            bin.lo[c] = v;
            bin.hiFirst = static_cast<std::uint16_t>(bin.hiFirst | bit);
        }
        if (v > bin.hi[c]) {
            bin.hi[c] = v;
            bin.hiFirst = static_cast<std::uint16_t>(bin.hiFirst & ~bit);
        }
    }
    ++bin.count;
}

WrenchPlot::Range WrenchPlot::autoscaleRange(Plot plot, const Range& current) const {
    const int base = static_cast<int>(plot) * 3;
    float lo = kInf, hi = -kInf;
    if (m_bins.valid) {
        for (std::int64_t k = m_bins.first; k <= m_bins.last; ++k) {
            const Bin& bin = binAt(k);
            if (bin.count == 0) continue;
            for (int c : {base, base + 1, base + 2, base + 6, base + 7, base + 8}) {
                lo = std::min(lo, bin.lo[c]);
                hi = std::max(hi, bin.hi[c]);
            }
        }
    }
    if (!(lo <= hi)) return current;
    // Work in display units, so the rounding gives round tick numbers on screen.
    const double s = displayScale(plot);
    const double dLo = lo * s, dHi = hi * s;
    const double span = dHi - dLo;
    const double pad = span > 0 ? 0.08 * span : std::max(std::abs(dHi) * 0.1, 1e-3);
    const double wantLo = dLo - pad, wantHi = dHi + pad;
    const double curLo = current.lo * s, curHi = current.hi * s;
    // Hysteresis: keep the current range while it holds the data and is not far too wide, so
    // the axis does not jitter with the noise.
    if (curLo <= dLo && curHi >= dHi && curHi - curLo <= 3.0 * (wantHi - wantLo)) return current;
    const double step = niceStep(wantHi - wantLo, 5) / 2;
    return {std::floor(wantLo / step) * step / s, std::ceil(wantHi / step) * step / s};
}

// ---- painting ---------------------------------------------------------------------------------

void WrenchPlot::layoutPlots(const QSize& size, QRect& forces, QRect& moments) const {
    const QFontMetrics fm(m_canvas->font());
    const int h = fm.height();
    const int left = fm.horizontalAdvance(QStringLiteral("-00000.00")) + 2 * h;
    const int right = h;
    const int title = h * 3 / 2;
    const int ticks = h * 13 / 10;
    const int xLabel = h * 12 / 10;
    const int width = std::max(1, size.width() - left - right);
    const int each = std::max(1, (size.height() - 2 * (title + ticks) - xLabel) / 2);
    forces = QRect(left, title, width, each);
    moments = QRect(left, title + each + ticks + title, width, each);
}

void WrenchPlot::paintCanvas(QPainter& p, const QSize& size) {
    p.fillRect(QRect(QPoint(0, 0), size), palette().window());
    QRect f, m;
    layoutPlots(size, f, m);
    const auto [t0, t1] = visibleTimeRange();
    updateBins(t0, t1, f.width());
    m_lastVertexCount = 0;
    paintPlot(p, Plot::Forces, f, t0, t1, false);
    paintPlot(p, Plot::Moments, m, t0, t1, true);

    if (m_paused) {
        QFont bold = p.font();
        bold.setBold(true);
        p.setFont(bold);
        p.setPen(QColor(200, 0, 0));
        p.drawText(f.adjusted(0, 4, -6, 0), Qt::AlignRight | Qt::AlignTop, tr("PAUSED"));
    }
}

void WrenchPlot::paintPlot(QPainter& p, Plot plot, const QRect& area, double t0, double t1,
                           bool timeLabel) {
    PlotState& state = m_plots[static_cast<int>(plot)];
    state.shown = state.autoscale ? autoscaleRange(plot, state.shown) : state.fixed;
    const double s = displayScale(plot);
    const double lo = state.shown.lo * s, hi = state.shown.hi * s;
    const QFontMetrics fm(p.font());
    const int h = fm.height();

    auto X = [&](double t) { return area.left() + (t - t0) / (t1 - t0) * area.width(); };
    // Clamped a little outside the plot: a wild value must not reach the rasteriser as a huge
    // coordinate; the clip hides the clamp.
    auto Y = [&](double v) {
        const double y = area.bottom() + 1 - (v * s - lo) / (hi - lo) * area.height();
        return std::clamp(y, area.top() - 4.0, area.bottom() + 5.0);
    };

    p.fillRect(area, Qt::white);

    // Grid.
    const double tStep = niceStep(t1 - t0, std::max(2.0, area.width() / (6.0 * h)));
    const double vStep = niceStep(hi - lo, std::max(2.0, area.height() / (2.2 * h)));
    p.setPen(QPen(QColor(228, 228, 228), 0));
    forEachTick(t0, t1, tStep, [&](double t) {
        p.drawLine(QPointF(X(t), area.top()), QPointF(X(t), area.bottom()));
    });
    forEachTick(lo, hi, vStep, [&](double v) {
        const double y = area.bottom() + 1 - (v - lo) / (hi - lo) * area.height();
        p.drawLine(QPointF(area.left(), y), QPointF(area.right(), y));
    });

    // Traces: raw first, filtered (bold) on top. Antialiasing stays off: the min/max columns are
    // pixel-aligned, and aliased lines are the raster engine's fast path.
    p.save();
    p.setClipRect(area);
    const int base = static_cast<int>(plot) * 3;
    if (m_bins.valid) {
        const double width = m_bins.width;
        for (int trace = 0; trace < 2; ++trace) {
            for (int axis = 0; axis < 3; ++axis) {
                const int c = base + axis + trace * kChannels;
                p.setPen(QPen(trace == 0 ? rawColor(axis) : axisColor(axis), 0));
                int n = 0;
                for (std::int64_t k = m_bins.first; k <= m_bins.last; ++k) {
                    const Bin& bin = binAt(k);
                    if (bin.count == 0 || !(bin.lo[c] <= bin.hi[c])) continue;
                    const double x = X((static_cast<double>(k) + 0.5) * width);
                    const double yLo = Y(bin.lo[c]), yHi = Y(bin.hi[c]);
                    if (bin.lo[c] == bin.hi[c]) {
                        m_points[static_cast<std::size_t>(n++)] = QPointF(x, yLo);
                    } else if (bin.hiFirst & (1u << c)) {
                        m_points[static_cast<std::size_t>(n++)] = QPointF(x, yHi);
                        m_points[static_cast<std::size_t>(n++)] = QPointF(x, yLo);
                    } else {
                        m_points[static_cast<std::size_t>(n++)] = QPointF(x, yLo);
                        m_points[static_cast<std::size_t>(n++)] = QPointF(x, yHi);
                    }
                }
                // Bold is the 1 px line drawn again one pixel right and one down: a 2 px pen
                // goes through the stroker and costs 20 times as much (22 ms instead of 1 ms
                // for 12 polylines of 1600 vertices on the CI machine).
                const int copies = trace == 0 ? 1 : 3;
                for (int copy = 0; copy < copies; ++copy) {
                    const QPointF shift(copy == 1 ? 1 : 0, copy == 2 ? 1 : 0);
                    p.translate(shift);
                    if (n == 1) p.drawPoint(m_points[0]);
                    if (n > 1) p.drawPolyline(m_points.data(), n);
                    p.translate(-shift);
                }
                m_lastVertexCount += n;  // distinct vertices, not the bold copies
            }
        }
    }
    if (std::isfinite(m_cursorT) && m_cursorT >= t0 && m_cursorT <= t1) {
        p.setPen(QPen(QColor(60, 60, 60), 0, Qt::DashLine));
        const double x = X(m_cursorT);
        p.drawLine(QPointF(x, area.top()), QPointF(x, area.bottom()));
    }
    if (m_total == 0) {
        p.setPen(Qt::gray);
        p.drawText(area, Qt::AlignCenter, tr("no data"));
    }
    p.restore();

    // Frame, ticks, labels.
    const QColor text = palette().color(QPalette::WindowText);
    p.setPen(QPen(text, 0));
    p.drawRect(area.adjusted(0, 0, -1, -1));
    const int tDecimals = tickDecimals(tStep);
    forEachTick(t0, t1, tStep, [&](double t) {
        const double x = X(t);
        p.drawLine(QPointF(x, area.bottom()), QPointF(x, area.bottom() + 4));
        p.drawText(QRectF(x - 4 * h, area.bottom() + 4, 8 * h, h), Qt::AlignHCenter | Qt::AlignTop,
                   QString::number(std::abs(t) < tStep * 1e-6 ? 0.0 : t, 'f', tDecimals));
    });
    const int vDecimals = tickDecimals(vStep);
    forEachTick(lo, hi, vStep, [&](double v) {
        const double y = area.bottom() + 1 - (v - lo) / (hi - lo) * area.height();
        p.drawLine(QPointF(area.left() - 4, y), QPointF(area.left(), y));
        p.drawText(QRectF(h * 1.5, y - h / 2.0, area.left() - 6 - h * 1.5, h),
                   Qt::AlignRight | Qt::AlignVCenter,
                   QString::number(std::abs(v) < vStep * 1e-6 ? 0.0 : v, 'f', vDecimals));
    });
    const QString axisLabel = axisTitle(plot, m_momentUnit, p.fontMetrics(), area.height());
    p.save();
    p.translate(2, area.center().y());
    p.rotate(-90);
    p.drawText(QRectF(-area.height() / 2.0, 0, area.height(), h), Qt::AlignHCenter, axisLabel);
    p.restore();
    if (timeLabel) {
        // The window spin box shows the setting; say so when the wheel has zoomed away from it.
        const QString label = m_window == m_baseWindow
                                  ? tr("t (s)")
                                  : tr("t (s)   [zoomed: %1 s shown]").arg(m_window, 0, 'g', 3);
        p.drawText(QRectF(area.left(), area.bottom() + 4 + h, area.width(), h), Qt::AlignHCenter,
                   label);
    }

    // Title and legend in the row above the plot.
    const QRect row(area.left(), area.top() - h * 3 / 2, area.width(), h * 3 / 2);
    QFont bold = p.font();
    bold.setBold(true);
    const QString title = (plot == Plot::Forces ? tr("Forces") : tr("Moments")) +
                          QStringLiteral("  ") +
                          (state.autoscale ? tr("(autoscale)") : tr("(fixed range)"));
    p.save();
    p.setFont(bold);
    p.drawText(row, Qt::AlignLeft | Qt::AlignVCenter, title);
    const int titleWidth = QFontMetrics(bold).horizontalAdvance(title);
    p.restore();
    // Legend from the right: "-- fx -- fy -- fz   thin: raw  bold: filtered"; the note goes
    // first when the row is too narrow for all of it.
    auto itemWidth = [&](int axis) {
        return fm.horizontalAdvance(QString::fromLatin1(kChannelNames[base + axis])) + 3 * h + 4;
    };
    const int legendWidth = itemWidth(0) + itemWidth(1) + itemWidth(2);
    const QString note = tr("thin: raw   bold: filtered");
    const int noteWidth = fm.horizontalAdvance(note) + 2 * h;
    int x = row.right();
    if (titleWidth + h + legendWidth + noteWidth <= row.width()) {
        x -= fm.horizontalAdvance(note);
        p.drawText(QRect(x, row.top(), fm.horizontalAdvance(note), row.height()), Qt::AlignVCenter,
                   note);
        x -= 2 * h;
    }
    if (titleWidth + h + legendWidth > row.width()) return;
    for (int axis = 2; axis >= 0; --axis) {
        const QString name = QString::fromLatin1(kChannelNames[base + axis]);
        const int w = fm.horizontalAdvance(name);
        x -= w;
        p.drawText(QRect(x, row.top(), w, row.height()), Qt::AlignVCenter, name);
        x -= h * 2 + 4;
        const int y = row.center().y();
        p.setPen(QPen(axisColor(axis), 2));
        p.drawLine(x, y, x + h * 2, y);
        p.setPen(QPen(text, 0));
        x -= h;
    }
}

void WrenchPlot::updateReadoutLabel() {
    m_labelClock.restart();
    const bool atCursor = std::isfinite(m_cursorT);
    const Readout r = atCursor ? readoutAt(m_cursorT) : readoutAt(visibleTimeRange().second);
    const double ms = displayScale(Plot::Moments);
    const int momentDecimals = m_momentUnit == MomentUnit::NewtonMillimetre ? 2 : 5;
    QString html = QStringLiteral("<table cellspacing=\"0\" cellpadding=\"1\"><tr><td>");
    if (r.valid) {
        html += (atCursor ? tr("cursor") : tr("latest")) +
                QStringLiteral(" t = %1 s").arg(r.t, 0, 'f', 4);
    } else {
        html += tr("no sample");
    }
    html += QStringLiteral("</td>");
    for (int c = 0; c < kChannels; ++c) {
        html += QStringLiteral("<td align=\"right\" style=\"color:%1\">&nbsp;&nbsp;%2 (%3)</td>")
                    .arg(axisColor(c % 3).name(), QString::fromLatin1(kChannelNames[c]),
                         unitText(c < 3 ? Plot::Forces : Plot::Moments));
    }
    html += QStringLiteral("</tr>");
    for (int trace = 1; trace >= 0; --trace) {
        html += QStringLiteral("<tr><td>%1</td>").arg(trace == 1 ? tr("filtered") : tr("raw"));
        const Wrench& w = trace == 1 ? r.filtered : r.raw;
        for (int c = 0; c < kChannels; ++c) {
            const QString v =
                r.valid ? (c < 3 ? QString::number(componentOf(w, c), 'f', 3)
                                 : QString::number(componentOf(w, c) * ms, 'f', momentDecimals))
                        : QStringLiteral("-");
            html += QStringLiteral("<td align=\"right\">%1</td>").arg(v);
        }
        html += QStringLiteral("</tr>");
    }
    html += QStringLiteral("</table>");
    m_readout->setText(html);
}

void WrenchPlot::showContextMenu(Plot plot, const QPoint& globalPos) {
    QMenu menu(this);
    QAction* autoAction = menu.addAction(tr("Autoscale"));
    autoAction->setCheckable(true);
    autoAction->setChecked(autoscale(plot));
    connect(autoAction, &QAction::toggled, this, [this, plot](bool on) { setAutoscale(plot, on); });
    menu.addAction(tr("Fixed range..."), this, [this, plot] { editFixedRange(plot); });
    menu.addSeparator();
    menu.addAction(tr("Reset zoom"), this, &WrenchPlot::resetZoom);
    menu.addAction(m_paused ? tr("Resume") : tr("Pause"), this, [this] { setPaused(!m_paused); });
    menu.exec(globalPos);
}

void WrenchPlot::editFixedRange(Plot plot) {
    const double s = displayScale(plot);
    const Range current = valueRange(plot);
    QDialog dialog(this);
    dialog.setWindowTitle(plot == Plot::Forces ? tr("Force range") : tr("Moment range"));
    auto* form = new QFormLayout(&dialog);
    auto makeSpin = [&](double value) {
        auto* spin = new QDoubleSpinBox(&dialog);
        spin->setRange(-1e6, 1e6);
        spin->setDecimals(3);
        spin->setSuffix(QStringLiteral(" ") + unitText(plot));
        spin->setValue(value * s);
        return spin;
    };
    QDoubleSpinBox* lo = makeSpin(current.lo);
    QDoubleSpinBox* hi = makeSpin(current.hi);
    form->addRow(tr("Minimum:"), lo);
    form->addRow(tr("Maximum:"), hi);
    auto* buttons = new QDialogButtonBox(QDialogButtonBox::Ok | QDialogButtonBox::Cancel, &dialog);
    connect(buttons, &QDialogButtonBox::accepted, &dialog, &QDialog::accept);
    connect(buttons, &QDialogButtonBox::rejected, &dialog, &QDialog::reject);
    form->addRow(buttons);
    if (dialog.exec() == QDialog::Accepted) setFixedRange(plot, lo->value() / s, hi->value() / s);
}

}  // namespace ctr::ui
