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


namespace ctr::ui {

namespace {

constexpr int kChannels = 6;  // fx fy fz mx my mz
constexpr int kStored = 12;   // raw then filtered
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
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

QColor axisColor(int axis) { return wrenchTraceColor(axis, true); }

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
    m_bins.invalidate();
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
    return wrenchDisplayScale(plot, m_momentUnit);
}

QString WrenchPlot::axisTitle(Plot plot, MomentUnit unit, const QFontMetrics& fm, int available) {
    return wrenchAxisTitle(plot, unit, fm, available);
}

QString WrenchPlot::unitText(Plot plot) const {
    return wrenchUnitText(plot, m_momentUnit);
}

// ---- decimation -------------------------------------------------------------------------------

void WrenchPlot::updateBins(double t0, double t1, int columns) {
    m_lastFolded = 0;
    if (m_total == 0 || columns < 1) {
        m_bins.invalidate();
        return;
    }
    WrenchBins& b = m_bins;
    // From the window, not from t1 - t0: the bin width must compare equal from frame to frame.
    const double width = m_window / columns;
    const auto kFirst = static_cast<std::int64_t>(std::floor(t0 / width));
    const auto kLast = static_cast<std::int64_t>(std::floor(t1 / width));
    // At most columns + 2 bins are visible; two spare slots keep the ring from wrapping onto
    // itself through rounding at the edges.
    const std::size_t ringSize = static_cast<std::size_t>(columns) + 4;

    const bool reuse = b.valid() && m_binsEpoch == m_epoch && b.width() == width &&
                       b.ringSize() == ringSize && m_binsNextSeq >= oldestSeq() && kFirst >= b.first() &&
                       kFirst <= b.last() + 1 && kLast >= b.last();
    if (reuse) {
        b.dropBefore(kFirst);  // bins that scrolled out are simply forgotten
    } else {
        if (b.ringSize() != ringSize) m_points.assign(2 * ringSize, QPointF());
        b.reset(width, kFirst, ringSize);
        m_binsEpoch = m_epoch;
        m_binsNextSeq = lowerBound(static_cast<double>(kFirst) * width);
    }
    for (; m_binsNextSeq < m_total; ++m_binsNextSeq) {
        const auto k = static_cast<std::int64_t>(std::floor(timeOf(m_binsNextSeq) / width));
        if (k > kLast) break;  // paused: newer samples wait until the view reaches them
        if (k < b.first()) continue;
        b.fold(k, valuesAt(m_binsNextSeq), static_cast<std::size_t>(m_capacity));
        ++m_lastFolded;
    }
}

WrenchFigure WrenchPlot::exportFigure(const QSize& size, const std::vector<Plot>& plots) const {
    const auto [t0, t1] = visibleTimeRange();
    WrenchFigure f = makeWrenchFigure(size, plots, t0, t1, m_momentUnit);
    if (m_total > 0) {
        for (std::int64_t seq = lowerBound(t0); seq < m_total && timeOf(seq) <= t1; ++seq)
            f.add(timeOf(seq), valuesAt(seq), static_cast<std::size_t>(m_capacity));
    }
    // What the screen shows: the fixed range, or the autoscaled one of the last paint (the same
    // rule with the same hysteresis, so a plot not painted since new data came still fits it).
    for (Plot plot : {Plot::Forces, Plot::Moments}) {
        const PlotState& state = m_plots[static_cast<int>(plot)];
        f.view.range[static_cast<int>(plot)] =
            state.autoscale ? autoscaleWrenchRange(f.bins, plot, m_momentUnit, state.shown) : state.fixed;
    }
    fitWrenchFigure(f);
    return f;
}

// ---- painting ---------------------------------------------------------------------------------

void WrenchPlot::layoutPlots(const QSize& size, QRect& forces, QRect& moments) const {
    const std::vector<QRect> rects = layoutWrenchPlots(QFontMetrics(m_canvas->font()), size, 2);
    forces = rects[0];
    moments = rects[1];
}

void WrenchPlot::paintCanvas(QPainter& p, const QSize& size) {
    QRect f, m;
    layoutPlots(size, f, m);
    const auto [t0, t1] = visibleTimeRange();
    updateBins(t0, t1, f.width());
    WrenchPlotView view;
    view.t0 = t0;
    view.t1 = t1;
    view.unit = m_momentUnit;
    view.hasData = m_total > 0;
    view.background = palette().window().color();
    view.text = palette().color(QPalette::WindowText);
    for (Plot plot : {Plot::Forces, Plot::Moments}) {
        PlotState& state = m_plots[static_cast<int>(plot)];
        state.shown = state.autoscale ? autoscaleWrenchRange(m_bins, plot, m_momentUnit, state.shown) : state.fixed;
        view.range[static_cast<int>(plot)] = state.shown;
        view.titleNote[static_cast<int>(plot)] = state.autoscale ? tr("(autoscale)") : tr("(fixed range)");
    }
    // The window spin box shows the setting; say so when the wheel has zoomed away from it.
    if (m_window != m_baseWindow) view.timeNote = tr("[zoomed: %1 s shown]").arg(m_window, 0, 'g', 3);
    view.cursorT = m_cursorT;
    view.paused = m_paused;
    static const std::vector<Plot> kBoth{Plot::Forces, Plot::Moments};
    m_lastVertexCount = paintWrenchPlots(p, size, kBoth, m_bins, view, m_points);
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
