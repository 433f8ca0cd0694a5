#include "export/plot_export.h"

#include <QBuffer>
#include <QFileInfo>
#include <QFontMetrics>
#include <QImage>
#include <QPaintEngine>
#include <QPainter>
#include <QSvgGenerator>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "common/ticks.h"  // niceStep, forEachTick, tickDecimals: counted ticks (issue 8)
#include "ctr/reestimate.h"
#include "ctr/session.h"
#include "export/export_file.h"

namespace ctr::ui {

namespace {

constexpr int kChannels = 6;  // fx fy fz mx my mz
constexpr float kInf = std::numeric_limits<float>::infinity();
const char* const kChannelNames[kChannels] = {"fx", "fy", "fz", "mx", "my", "mz"};

QString tr(const char* text) { return QString::fromUtf8(text); }

double componentOf(const Wrench& w, int channel) {
    return channel < 3 ? w.force[channel] : w.moment[channel - 3];
}

/// One plot of paintWrenchPlots.
int paintPlot(QPainter& p, WrenchPlotKind plot, const QRect& area, const WrenchBins& bins,
              const WrenchPlotView& view, bool timeLabel, std::vector<QPointF>& points) {
    const double t0 = view.t0, t1 = view.t1;
    const int index = static_cast<int>(plot);
    ValueRange range = view.range[index];
    if (!range.usable()) range = defaultWrenchRange(plot);
    const double s = wrenchDisplayScale(plot, view.unit);
    const double lo = range.lo * s, hi = range.hi * s;
    const QFontMetrics fm(p.font());
    const int h = fm.height();
    // Raster: the bold trace is three 1 px copies; vector: one 2 px line, inside the plot.
    const bool raster = p.paintEngine() && p.paintEngine()->type() == QPaintEngine::Raster;

    auto X = [&](double t) { return area.left() + (t - t0) / (t1 - t0) * area.width(); };
    // Clamped a little outside the plot: a wild value must not reach the rasteriser as a huge
    // coordinate; the clip hides the clamp (a vector file is clamped to the plot itself).
    const double below = raster ? 4.0 : 0.0, above = raster ? 5.0 : 1.0;
    auto Y = [&](double v) {
        const double y = area.bottom() + 1 - (v * s - lo) / (hi - lo) * area.height();
        return std::clamp(y, area.top() - below, area.bottom() + above);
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
    int vertices = 0;
    p.save();
    p.setClipRect(area);
    const int base = index * 3;
    if (bins.valid()) {
        if (points.size() < 2 * bins.ringSize()) points.resize(2 * bins.ringSize());
        const double width = bins.width();
        for (int trace = 0; trace < 2; ++trace) {
            for (int axis = 0; axis < 3; ++axis) {
                const int c = base + axis + trace * kChannels;
                const bool bold = trace == 1;
                p.setPen(QPen(wrenchTraceColor(axis, bold), bold && !raster ? 2 : 0));
                int n = 0;
                for (std::int64_t k = bins.first(); k <= bins.last(); ++k) {
                    const WrenchBin& bin = bins.at(k);
                    if (bin.count == 0 || !(bin.lo[c] <= bin.hi[c])) continue;
                    const double x = X((static_cast<double>(k) + 0.5) * width);
                    const double yLo = Y(bin.lo[c]), yHi = Y(bin.hi[c]);
                    if (bin.lo[c] == bin.hi[c]) {
                        points[static_cast<std::size_t>(n++)] = QPointF(x, yLo);
                    } else if (bin.hiFirst & (1u << c)) {
                        points[static_cast<std::size_t>(n++)] = QPointF(x, yHi);
                        points[static_cast<std::size_t>(n++)] = QPointF(x, yLo);
                    } else {
                        points[static_cast<std::size_t>(n++)] = QPointF(x, yLo);
                        points[static_cast<std::size_t>(n++)] = QPointF(x, yHi);
                    }
                }
                // Bold on a raster device is the 1 px line drawn again one pixel right and one
                // down: a 2 px pen goes through the stroker and costs 20 times as much (22 ms
                // instead of 1 ms for 12 polylines of 1600 vertices on the CI machine).
                const int copies = bold && raster ? 3 : 1;
                for (int copy = 0; copy < copies; ++copy) {
                    const QPointF shift(copy == 1 ? 1 : 0, copy == 2 ? 1 : 0);
                    if (copy > 0) p.translate(shift);
                    if (n == 1) p.drawPoint(points[0]);
                    if (n > 1) p.drawPolyline(points.data(), n);
                    if (copy > 0) p.translate(-shift);
                }
                vertices += n;  // distinct vertices, not the bold copies
            }
        }
    }
    if (std::isfinite(view.cursorT) && view.cursorT >= t0 && view.cursorT <= t1) {
        p.setPen(QPen(QColor(60, 60, 60), 0, Qt::DashLine));
        const double x = X(view.cursorT);
        p.drawLine(QPointF(x, area.top()), QPointF(x, area.bottom()));
    }
    if (!view.hasData) {
        p.setPen(Qt::gray);
        p.drawText(area, Qt::AlignCenter, tr("no data"));
    }
    p.restore();

    // Frame, ticks, labels.
    p.setPen(QPen(view.text, 0));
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
    const QString axisLabel = wrenchAxisTitle(plot, view.unit, p.fontMetrics(), area.height());
    p.save();
    p.translate(2, area.center().y());
    p.rotate(-90);
    p.drawText(QRectF(-area.height() / 2.0, 0, area.height(), h), Qt::AlignHCenter, axisLabel);
    p.restore();
    if (timeLabel) {
        const QString label = view.timeNote.isEmpty() ? tr("t (s)") : tr("t (s)   ") + view.timeNote;
        p.drawText(QRectF(area.left(), area.bottom() + 4 + h, area.width(), h), Qt::AlignHCenter,
                   label);
    }

    // Title and legend in the row above the plot.
    const QRect row(area.left(), area.top() - h * 3 / 2, area.width(), h * 3 / 2);
    QFont bold = p.font();
    bold.setBold(true);
    QString title = plot == WrenchPlotKind::Forces ? tr("Forces") : tr("Moments");
    if (!view.titleNote[index].isEmpty()) title += QStringLiteral("  ") + view.titleNote[index];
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
    if (titleWidth + h + legendWidth > row.width()) return vertices;
    for (int axis = 2; axis >= 0; --axis) {
        const QString name = QString::fromLatin1(kChannelNames[base + axis]);
        const int w = fm.horizontalAdvance(name);
        x -= w;
        p.drawText(QRect(x, row.top(), w, row.height()), Qt::AlignVCenter, name);
        x -= h * 2 + 4;
        const int y = row.center().y();
        p.setPen(QPen(wrenchTraceColor(axis, true), 2));
        p.drawLine(x, y, x + h * 2, y);
        p.setPen(QPen(view.text, 0));
        x -= h;
    }
    return vertices;
}

}  // namespace

// ---- bins -------------------------------------------------------------------------------------

void WrenchBins::reset(double width, std::int64_t first, std::size_t ringSize) {
    if (m_ring.size() != std::max<std::size_t>(ringSize, 1)) m_ring.assign(std::max<std::size_t>(ringSize, 1), WrenchBin{});
    m_valid = true;
    m_width = width;
    m_first = first;
    m_last = first - 1;
}

std::int64_t WrenchBins::binOf(double t) const {
    return static_cast<std::int64_t>(std::floor(t / m_width));
}

void WrenchBins::fold(std::int64_t k, const float* values, std::size_t stride) {
    if (k > m_last) {
        for (std::int64_t j = std::max(m_last + 1, m_first); j <= k; ++j) m_ring[slot(j)].count = 0;
        m_last = k;
    }
    WrenchBin& bin = m_ring[slot(k)];
    if (bin.count == 0) {
        std::fill(std::begin(bin.lo), std::end(bin.lo), kInf);
        std::fill(std::begin(bin.hi), std::end(bin.hi), -kInf);
        bin.hiFirst = 0;
    }
    for (int c = 0; c < kWrenchStoredChannels; ++c) {
        const float v = values[static_cast<std::size_t>(c) * stride];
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

bool WrenchBins::extent(WrenchPlotKind plot, float& lo, float& hi) const {
    const int base = static_cast<int>(plot) * 3;
    lo = kInf;
    hi = -kInf;
    if (!m_valid) return false;
    for (std::int64_t k = m_first; k <= m_last; ++k) {
        const WrenchBin& bin = at(k);
        if (bin.count == 0) continue;
        for (int c : {base, base + 1, base + 2, base + 6, base + 7, base + 8}) {
            lo = std::min(lo, bin.lo[c]);
            hi = std::max(hi, bin.hi[c]);
        }
    }
    return lo <= hi;
}

// ---- units, colours, ranges -----------------------------------------------------------------

QColor wrenchTraceColor(int axis, bool filtered) {
    static const QColor colors[3] = {QColor(214, 39, 40), QColor(44, 160, 44), QColor(31, 119, 180)};
    const QColor c = colors[((axis % 3) + 3) % 3];
    if (filtered) return c;
    auto wash = [](int v) { return v + (255 - v) * 6 / 10; };
    return QColor(wash(c.red()), wash(c.green()), wash(c.blue()));
}

QString wrenchUnitText(WrenchPlotKind plot, MomentUnit unit) {
    if (plot == WrenchPlotKind::Forces) return QStringLiteral("N");
    return unit == MomentUnit::NewtonMillimetre ? QStringLiteral("N·mm") : QStringLiteral("N·m");
}

double wrenchDisplayScale(WrenchPlotKind plot, MomentUnit unit) {
    if (plot == WrenchPlotKind::Forces) return 1.0;
    return unit == MomentUnit::NewtonMillimetre ? 1e3 : 1.0;
}

QString wrenchAxisTitle(WrenchPlotKind plot, MomentUnit unit, const QFontMetrics& fm, int available) {
    const QString u = wrenchUnitText(plot, unit);
    const bool forces = plot == WrenchPlotKind::Forces;
    const QString full = QStringLiteral("%1 (%2)").arg(forces ? tr("force") : tr("moment"), u);
    if (fm.horizontalAdvance(full) <= available) return full;
    const QString brief = QStringLiteral("%1 (%2)").arg(forces ? tr("F") : tr("M"), u);
    if (fm.horizontalAdvance(brief) <= available) return brief;
    return u;
}

ValueRange defaultWrenchRange(WrenchPlotKind plot) {
    return plot == WrenchPlotKind::Forces ? ValueRange{-1, 1} : ValueRange{-0.1, 0.1};
}

ValueRange autoscaleWrenchRange(const WrenchBins& bins, WrenchPlotKind plot, MomentUnit unit,
                                const ValueRange& current) {
    float lo = kInf, hi = -kInf;
    if (!bins.extent(plot, lo, hi)) return current;
    // Work in display units, so the rounding gives round tick numbers on screen.
    const double s = wrenchDisplayScale(plot, unit);
    const double dLo = lo * s, dHi = hi * s;
    const double span = dHi - dLo;
    const double pad = span > 0 ? 0.08 * span : std::max(std::abs(dHi) * 0.1, 1e-3);
    const double wantLo = dLo - pad, wantHi = dHi + pad;
    const double curLo = current.lo * s, curHi = current.hi * s;
    // Hysteresis: keep the current range while it holds the data and is not far too wide, so
    // the axis does not jitter with the noise.
    if (current.usable() && curLo <= dLo && curHi >= dHi && curHi - curLo <= 3.0 * (wantHi - wantLo))
        return current;
    const double step = niceStep(wantHi - wantLo, 5) / 2;
    return {std::floor(wantLo / step) * step / s, std::ceil(wantHi / step) * step / s};
}

// ---- painting ---------------------------------------------------------------------------------

std::vector<QRect> layoutWrenchPlots(const QFontMetrics& fm, const QSize& size, int count) {
    count = std::max(1, count);
    const int h = fm.height();
    const int left = fm.horizontalAdvance(QStringLiteral("-00000.00")) + 2 * h;
    const int right = h;
    const int title = h * 3 / 2;
    const int ticks = h * 13 / 10;
    const int xLabel = h * 12 / 10;
    const int width = std::max(1, size.width() - left - right);
    const int each = std::max(1, (size.height() - count * (title + ticks) - xLabel) / count);
    std::vector<QRect> rects;
    rects.reserve(static_cast<std::size_t>(count));
    for (int i = 0; i < count; ++i) rects.emplace_back(left, title + i * (each + ticks + title), width, each);
    return rects;
}

int paintWrenchPlots(QPainter& p, const QSize& size, const std::vector<WrenchPlotKind>& plots,
                     const WrenchBins& bins, const WrenchPlotView& view, std::vector<QPointF>& scratch) {
    p.fillRect(QRect(QPoint(0, 0), size), view.background);
    if (plots.empty()) return 0;
    const std::vector<QRect> rects = layoutWrenchPlots(p.fontMetrics(), size, static_cast<int>(plots.size()));
    int vertices = 0;
    for (std::size_t i = 0; i < plots.size(); ++i)
        vertices += paintPlot(p, plots[i], rects[i], bins, view, i + 1 == plots.size(), scratch);
    if (view.paused) {
        p.save();
        QFont bold = p.font();
        bold.setBold(true);
        p.setFont(bold);
        p.setPen(QColor(200, 0, 0));
        p.drawText(rects.front().adjusted(0, 4, -6, 0), Qt::AlignRight | Qt::AlignTop, tr("PAUSED"));
        p.restore();
    }
    return vertices;
}

// ---- figures ----------------------------------------------------------------------------------

int WrenchFigure::columns() const {
    return layoutWrenchPlots(QFontMetrics(font), size, static_cast<int>(plots.size())).front().width();
}

void WrenchFigure::add(double t, const float* values, std::size_t stride) {
    if (!(t >= view.t0 && t <= view.t1)) return;
    const std::int64_t k = bins.binOf(t);
    if (k < bins.first() || k >= bins.first() + static_cast<std::int64_t>(bins.ringSize())) return;
    bins.fold(k, values, stride);
    ++samples;
}

void WrenchFigure::add(double t, const Wrench& raw, const Wrench& filtered) {
    // As the live plot stores them: float (wrench_plot.h), so both routes fold the same numbers.
    float v[kWrenchStoredChannels];
    for (int c = 0; c < kChannels; ++c) {
        v[c] = static_cast<float>(componentOf(raw, c));
        v[c + kChannels] = static_cast<float>(componentOf(filtered, c));
    }
    add(t, v, 1);
}

QFont wrenchFigureFont(const QSize& size, int plots) {
    QFont font(QStringLiteral("DejaVu Sans"));
    const int perPlot = size.height() / std::max(1, plots);
    font.setPixelSize(std::clamp(std::min(perPlot / 24, size.width() / 80), 11, 96));
    return font;
}

WrenchFigure makeWrenchFigure(const QSize& size, std::vector<WrenchPlotKind> plots, double t0, double t1,
                              MomentUnit unit) {
    if (plots.empty()) plots = {WrenchPlotKind::Forces, WrenchPlotKind::Moments};
    WrenchFigure f;
    f.size = size;
    f.plots = std::move(plots);
    f.font = wrenchFigureFont(size, static_cast<int>(f.plots.size()));
    f.view.t0 = t0;
    f.view.t1 = t1;
    f.view.unit = unit;
    f.view.range[0] = f.view.range[1] = {std::numeric_limits<double>::quiet_NaN(),
                                         std::numeric_limits<double>::quiet_NaN()};
    const int columns = std::max(1, f.columns());
    // Bin k covers [k w, (k + 1) w): at most columns + 2 of them meet [t0, t1].
    f.bins.reset((t1 - t0) / columns, 0, static_cast<std::size_t>(columns) + 4);
    const double w = f.bins.width();
    f.bins.reset(w, f.bins.binOf(t0), static_cast<std::size_t>(columns) + 4);
    return f;
}

void fitWrenchFigure(WrenchFigure& f) {
    f.view.hasData = f.samples > 0;
    for (WrenchPlotKind plot : {WrenchPlotKind::Forces, WrenchPlotKind::Moments}) {
        ValueRange& r = f.view.range[static_cast<int>(plot)];
        if (r.usable()) continue;
        r = autoscaleWrenchRange(f.bins, plot, f.view.unit, r);
        if (!r.usable()) r = defaultWrenchRange(plot);
    }
}

WrenchFigure figureFromSession(session::Session& s, const SessionPlotRequest& request) {
    const QSize size = request.size;
    if (size.width() < 200 || size.height() < 150 || size.width() > 16384 || size.height() > 16384)
        throw std::invalid_argument("size " + std::to_string(size.width()) + "x" + std::to_string(size.height()) +
                                    ": must be 200x150 to 16384x16384 pixels");
    session::StreamReader& w = s.wrench();
    if (w.blockCount() == 0) throw session::SessionError(w.path() + ": no wrench rows");
    const double t0 = std::isfinite(request.fromT) ? request.fromT : w.firstT();
    const double t1 = std::isfinite(request.toT) ? request.toT : w.lastT();
    if (!(t0 < t1))
        throw std::invalid_argument("the range [" + std::to_string(t0) + ", " + std::to_string(t1) +
                                    "] s is empty: from must be before to");
    session::ReestimateSettings settings = session::settingsOf(s);
    settings.fromT = t0;
    settings.toT = t1;
    WrenchFigure f = makeWrenchFigure(size, request.plots, t0, t1, request.unit);
    f.view.range[0] = request.range[0];
    f.view.range[1] = request.range[1];
    session::conditionRange(s, settings, [&](double t, const ConditionedSample& c) {
        f.add(t, c.input_B, c.filtered_B);
    });
    fitWrenchFigure(f);
    return f;
}

void paintWrenchFigure(QPainter& p, const WrenchFigure& f) {
    p.save();
    p.setFont(f.font);
    std::vector<QPointF> scratch;
    paintWrenchPlots(p, f.size, f.plots, f.bins, f.view, scratch);
    p.restore();
}

QImage renderWrenchFigure(const WrenchFigure& f) {
    QImage image(f.size, QImage::Format_RGB32);
    image.fill(Qt::white);
    QPainter p(&image);
    paintWrenchFigure(p, f);
    p.end();
    return image;
}

QByteArray wrenchFigureSvg(const WrenchFigure& f, const QString& title) {
    QByteArray bytes;
    QBuffer buffer(&bytes);
    buffer.open(QIODevice::WriteOnly);
    QSvgGenerator svg;
    svg.setOutputDevice(&buffer);
    svg.setSize(f.size);
    svg.setViewBox(QRect(QPoint(0, 0), f.size));
    svg.setResolution(96);
    svg.setTitle(title.isEmpty() ? QStringLiteral("ctrsense wrench plots") : title);
    svg.setDescription(QStringLiteral("Forces (N) and moments, raw and filtered, from ctrsense"));
    QPainter p(&svg);
    paintWrenchFigure(p, f);
    p.end();
    return bytes;
}

QString wrenchFigureFormat(const QString& path) {
    const QString suffix = QFileInfo(path).suffix().toLower();
    return suffix == QLatin1String("png") || suffix == QLatin1String("svg") ? suffix : QString();
}

bool writeWrenchFigure(const WrenchFigure& f, const QString& path, QString* error) {
    const QString format = wrenchFigureFormat(path);
    if (format.isEmpty()) {
        if (error) *error = path + QStringLiteral(": the file name must end in .png or .svg");
        return false;
    }
    if (format == QLatin1String("png")) return saveImageAtomically(renderWrenchFigure(f), path, error);
    const QByteArray svg = wrenchFigureSvg(f);
    return writeFileAtomically(
        path,
        [&](QIODevice& device, QString* why) {
            if (device.write(svg) == svg.size()) return true;
            *why = device.errorString();
            return false;
        },
        error);
}

}  // namespace ctr::ui
