// WrenchPlot: decimation to pixel columns, the ring buffer, pause, scales, cursor read-out, zoom
// and offscreen rendering.

#include <QApplication>
#include <QDir>
#include <QDoubleSpinBox>
#include <QElapsedTimer>
#include <QImage>
#include <QLabel>
#include <QPushButton>
#include <QSignalSpy>
#include <QTest>
#include <QWheelEvent>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <vector>

#include "widgets/wrench_plot.h"

using ctr::Wrench;
using ctr::ui::WrenchPlot;

namespace {

constexpr double kPi = 3.14159265358979323846;
/// The plot stores floats: values of magnitude <= 10 come back within 10 * 2^-24 ~ 6e-7.
constexpr double kFloatTol = 1e-6;

/// A smooth signal per channel (N for 0-2, N·m for 3-5, moments about 100x smaller like a CTR's).
double filteredValue(int channel, double t) {
    const double amplitude = (channel < 3 ? 1.0 : 0.01) * (1.0 + 0.5 * (channel % 3));
    return amplitude * std::sin(2 * kPi * (0.5 + 0.1 * channel) * t + channel) +
           0.1 * amplitude * channel;
}

/// The filtered signal plus a deterministic 97.3 Hz ripple standing in for sensor noise.
double rawValue(int channel, double t) {
    return filteredValue(channel, t) +
           0.05 * std::sin(2 * kPi * 97.3 * t + 0.3 * channel) * (channel < 3 ? 1.0 : 0.01);
}

Wrench wrenchAt(double t, bool raw) {
    Wrench w;
    for (int c = 0; c < 3; ++c) {
        w.force[c] = raw ? rawValue(c, t) : filteredValue(c, t);
        w.moment[c] = raw ? rawValue(c + 3, t) : filteredValue(c + 3, t);
    }
    return w;
}

double timeOfSample(std::int64_t i, double rateHz) {
    return static_cast<double>(i) / rateHz;
}

/// Appends samples [first, first + count) at rateHz in batches of `batch` (as a display-rate
/// timer would), calling perBatch after each.
void feed(WrenchPlot& plot, std::int64_t first, std::int64_t count, double rateHz, int batch,
          const std::function<void()>& perBatch = {}) {
    std::vector<double> t(static_cast<std::size_t>(batch));
    std::vector<Wrench> raw(t.size()), filtered(t.size());
    for (std::int64_t start = first; start < first + count; start += batch) {
        const int n = static_cast<int>(std::min<std::int64_t>(batch, first + count - start));
        for (int i = 0; i < n; ++i) {
            const double ti = timeOfSample(start + i, rateHz);
            t[static_cast<std::size_t>(i)] = ti;
            raw[static_cast<std::size_t>(i)] = wrenchAt(ti, true);
            filtered[static_cast<std::size_t>(i)] = wrenchAt(ti, false);
        }
        plot.appendBatch(t.data(), raw.data(), filtered.data(), n);
        if (perBatch) perBatch();
    }
}

/// Min and max over both traces of a plot's three channels for samples with t in [t0, t1].
std::pair<double, double> dataRange(WrenchPlot::Plot plot, double rateHz, std::int64_t count,
                                    double t0, double t1) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    const int base = plot == WrenchPlot::Plot::Forces ? 0 : 3;
    for (std::int64_t i = 0; i < count; ++i) {
        const double t = timeOfSample(i, rateHz);
        if (t < t0 || t > t1) continue;
        for (int c = base; c < base + 3; ++c) {
            for (double v : {rawValue(c, t), filteredValue(c, t)}) {
                lo = std::min(lo, v);
                hi = std::max(hi, v);
            }
        }
    }
    return {lo, hi};
}

QString outputDir() {
    const QString dir = QStringLiteral(CTRSENSE_BINARY_DIR "/test-output");
    QDir().mkpath(dir);
    return dir;
}

}  // namespace

class TestWrenchPlot : public QObject {
    Q_OBJECT

private slots:
    void decimation_data();
    void decimation();
    void incrementalEqualsRebuild();
    void ringBufferWraps();
    void pauseKeepsRecording();
    void autoscaleContainsData_data();
    void autoscaleContainsData();
    void fixedScaleRespected();
    void cursorReadoutFromMouse_data();
    void cursorReadoutFromMouse();
    void readoutPicksNearestSample();
    void axisTitleFitsThePlot();
    void rangeOfAFewUlpsStillPaints();
    void timeWindowAndZoom();
    void momentUnitLabels();
    void timeGoingBackStartsNewRecord();
    void rendersOffscreen();
};

void TestWrenchPlot::decimation_data() {
    QTest::addColumn<int>("width");
    QTest::addColumn<double>("window");
    QTest::addColumn<double>("seconds");  // of data
    QTest::newRow("10 s window, 900 px") << 900 << 10.0 << 12.0;
    QTest::newRow("2 s window, 600 px") << 600 << 2.0 << 3.0;
    QTest::newRow("60 s window, 1200 px") << 1200 << 60.0 << 60.0;
}

void TestWrenchPlot::decimation() {
    QFETCH(int, width);
    QFETCH(double, window);
    QFETCH(double, seconds);
    int vertices[2] = {0, 0};
    int columns = 0;
    const double rates[2] = {1000.0, 8000.0};
    for (int r = 0; r < 2; ++r) {
        WrenchPlot plot;
        plot.resize(width, 600);
        plot.setTimeWindow(window);
        const auto count = static_cast<std::int64_t>(seconds * rates[r]);
        feed(plot, 0, count, rates[r], 8000);
        QElapsedTimer clock;
        clock.start();
        const QImage image = plot.canvas()->grab().toImage();
        const qint64 fullMs = clock.elapsed();
        QVERIFY(!image.isNull());
        vertices[r] = plot.lastDrawnVertexCount();
        columns = plot.plotRect(WrenchPlot::Plot::Forces).width();
        // Timing is logged, not asserted (machines differ): a full rescan, then the mean of 30
        // display frames that each fold 1/60 s of new samples into the kept bins.
        QImage frame(plot.canvas()->size(), QImage::Format_ARGB32_Premultiplied);
        const auto perFrame = static_cast<std::int64_t>(rates[r] / 60);
        std::int64_t next = count;
        qint64 frameNs = 0;
        for (int f = 0; f < 30; ++f, next += perFrame) {
            feed(plot, next, perFrame, rates[r], 8000);
            clock.restart();
            plot.canvas()->render(&frame);
            frameNs += clock.nsecsElapsed();
            // Steady scrolling folds only the new samples (exact count), never the window.
            QCOMPARE(plot.lastFoldedSampleCount(), perFrame);
        }
        qInfo(
            "%.0f Hz, %.0f s window, %d columns: %d vertices; paint %lld ms (rescan), %.2f ms "
            "(mean display frame)",
            rates[r], window, columns, vertices[r], fullMs,
            static_cast<double>(frameNs) / 30.0 / 1e6);
    }
    QVERIFY(columns > 100);
    // Bound: 6 channels x 2 traces x 2 vertices (min, max) per column, plus the two partial
    // columns at the window's edges. Exact integer bound, no tolerance.
    const int bound = 6 * 2 * 2 * (columns + 2);
    QVERIFY2(vertices[0] <= bound, qPrintable(QString::number(vertices[0])));
    QVERIFY2(vertices[1] <= bound, qPrintable(QString::number(vertices[1])));
    // Both rates have several samples per column, so each trace has a vertex in every column.
    QVERIFY(vertices[0] >= 6 * 2 * columns);
    // Eight times the samples, the same drawing: equal within the column count.
    QVERIFY2(std::abs(vertices[1] - vertices[0]) <= columns,
             qPrintable(QStringLiteral("1 kHz: %1, 8 kHz: %2, columns %3")
                            .arg(vertices[0])
                            .arg(vertices[1])
                            .arg(columns)));
}

void TestWrenchPlot::incrementalEqualsRebuild() {
    // The bins kept from frame to frame must give the very picture a full rescan gives.
    WrenchPlot live, fresh;
    live.resize(800, 500);
    fresh.resize(800, 500);
    const double rate = 2000;
    const auto count = static_cast<std::int64_t>(15 * rate);  // longer than the 10 s window
    int frame = 0;
    feed(live, 0, count, rate, static_cast<int>(rate / 60), [&] {
        if (++frame % 7 == 0) live.canvas()->grab();  // paint every 7th batch
    });
    feed(fresh, 0, count, rate, 8000);
    const QImage a = live.canvas()->grab().toImage();
    const QImage b = fresh.canvas()->grab().toImage();
    QCOMPARE(live.lastDrawnVertexCount(), fresh.lastDrawnVertexCount());
    // Exact equality (no tolerance): the same bins must produce the same pixels.
    QCOMPARE(a, b);
}

void TestWrenchPlot::ringBufferWraps() {
    WrenchPlot plot;
    plot.resize(900, 600);
    QCOMPARE(plot.capacity(), WrenchPlot::kDefaultCapacity);
    QVERIFY(plot.capacity() >= 60 * 8000);
    const double rate = 8000;
    const auto count = static_cast<std::int64_t>(70 * rate);
    feed(plot, 0, count, rate, 8000);
    QCOMPARE(plot.totalAppended(), count);
    QCOMPARE(plot.sampleCount(), plot.capacity());
    // Times are stored as doubles: exact.
    QCOMPARE(plot.newestTime(), timeOfSample(count - 1, rate));
    QCOMPARE(plot.oldestTime(), timeOfSample(count - plot.capacity(), rate));
    const auto [t0, t1] = plot.visibleTimeRange();
    QCOMPARE(t1, plot.newestTime());
    QCOMPARE(t1 - t0, 10.0);

    // Newest data reads back; overwritten data is gone (the oldest kept sample answers).
    const WrenchPlot::Readout late = plot.readoutAt(69.5);
    QVERIFY(late.valid);
    QCOMPARE(late.t, 69.5);
    QVERIFY(std::abs(late.filtered.force.x() - filteredValue(0, 69.5)) <= kFloatTol);
    QVERIFY(std::abs(late.raw.moment.z() - rawValue(5, 69.5)) <= kFloatTol);
    QCOMPARE(plot.readoutAt(1.0).t, plot.oldestTime());

    plot.canvas()->grab();
    QVERIFY(plot.lastDrawnVertexCount() > 0);
    const auto [lo, hi] = dataRange(WrenchPlot::Plot::Forces, rate, count, t0, t1);
    QVERIFY(plot.valueRange(WrenchPlot::Plot::Forces).lo <= lo + kFloatTol);
    QVERIFY(plot.valueRange(WrenchPlot::Plot::Forces).hi >= hi - kFloatTol);
}

void TestWrenchPlot::pauseKeepsRecording() {
    WrenchPlot plot;
    plot.resize(800, 500);
    const double rate = 1000;
    feed(plot, 0, 5000, rate, 100);
    QSignalSpy spy(&plot, &WrenchPlot::pausedChanged);
    plot.findChild<QPushButton*>("pauseButton")->click();
    QVERIFY(plot.isPaused());
    QCOMPARE(spy.count(), 1);
    QCOMPARE(spy.at(0).at(0).toBool(), true);
    const auto frozen = plot.visibleTimeRange();
    QCOMPARE(frozen.second, timeOfSample(4999, rate));

    feed(plot, 5000, 3000, rate, 100);
    QCOMPARE(plot.totalAppended(), std::int64_t{8000});
    QCOMPARE(plot.newestTime(), timeOfSample(7999, rate));
    QCOMPARE(plot.visibleTimeRange(), frozen);  // exact: the view does not move
    plot.canvas()->grab();
    QCOMPARE(plot.visibleTimeRange(), frozen);

    plot.setPaused(false);
    QCOMPARE(spy.count(), 2);
    QCOMPARE(plot.visibleTimeRange().second, plot.newestTime());
    QCOMPARE(plot.findChild<QPushButton*>("pauseButton")->isChecked(), false);
}

void TestWrenchPlot::autoscaleContainsData_data() {
    QTest::addColumn<double>("rate");
    QTest::addColumn<double>("seconds");
    QTest::addColumn<int>("unit");
    QTest::newRow("1 kHz, part of the window, N·mm") << 1000.0 << 4.0 << 0;
    QTest::newRow("1 kHz, scrolled, N·m") << 1000.0 << 25.0 << 1;
    QTest::newRow("8 kHz, scrolled, N·mm") << 8000.0 << 13.0 << 0;
}

void TestWrenchPlot::autoscaleContainsData() {
    QFETCH(double, rate);
    QFETCH(double, seconds);
    QFETCH(int, unit);
    WrenchPlot plot;
    plot.resize(800, 500);
    plot.setMomentUnit(unit == 0 ? WrenchPlot::MomentUnit::NewtonMillimetre
                                 : WrenchPlot::MomentUnit::NewtonMetre);
    const auto count = static_cast<std::int64_t>(seconds * rate);
    feed(plot, 0, count, rate, 500, [&] { plot.canvas()->grab(); });
    const auto [t0, t1] = plot.visibleTimeRange();
    for (auto which : {WrenchPlot::Plot::Forces, WrenchPlot::Plot::Moments}) {
        QVERIFY(plot.autoscale(which));
        const auto [lo, hi] = dataRange(which, rate, count, t0, t1);
        const WrenchPlot::Range r = plot.valueRange(which);
        // Contains the visible data, up to the float storage (relative 1e-6 of the span).
        const double tol = 1e-6 * (hi - lo);
        QVERIFY2(r.lo <= lo + tol && r.hi >= hi - tol,
                 qPrintable(QStringLiteral("range [%1, %2], data [%3, %4]")
                                .arg(r.lo)
                                .arg(r.hi)
                                .arg(lo)
                                .arg(hi)));
        // And is not uselessly wide: the hysteresis keeps at most 3x the padded data span.
        QVERIFY(r.hi - r.lo <= 4.0 * (hi - lo));
    }
}

void TestWrenchPlot::fixedScaleRespected() {
    WrenchPlot plot;
    plot.resize(800, 500);
    feed(plot, 0, 5000, 1000, 1000);
    plot.setFixedRange(WrenchPlot::Plot::Forces, -0.25, 0.25);  // the data spans about +-2 N
    plot.setFixedRange(WrenchPlot::Plot::Moments, 1.0, -1.0);   // invalid: ignored
    QVERIFY(!plot.autoscale(WrenchPlot::Plot::Forces));
    QVERIFY(plot.autoscale(WrenchPlot::Plot::Moments));
    const QImage image = plot.canvas()->grab().toImage();
    // Exactly the range set (no rounding, no autoscale).
    QCOMPARE(plot.valueRange(WrenchPlot::Plot::Forces).lo, -0.25);
    QCOMPARE(plot.valueRange(WrenchPlot::Plot::Forces).hi, 0.25);

    // The traces are clipped to the plot: no pixel of fx's raw (washed-out) colour outside it.
    const QRect inside = plot.plotRect(WrenchPlot::Plot::Forces);
    const QColor fxRaw(214 + (255 - 214) * 6 / 10, 39 + (255 - 39) * 6 / 10,
                       40 + (255 - 40) * 6 / 10);
    int outside = 0, inPlot = 0;
    const QRect forcesBand(0, 0, image.width(), plot.plotRect(WrenchPlot::Plot::Moments).top());
    for (int y = forcesBand.top(); y <= forcesBand.bottom(); ++y) {
        for (int x = 0; x < image.width(); ++x) {
            if (image.pixelColor(x, y) != fxRaw) continue;
            (inside.contains(x, y) ? inPlot : outside)++;
        }
    }
    QVERIFY(inPlot > 0);
    QCOMPARE(outside, 0);

    plot.setAutoscale(WrenchPlot::Plot::Forces, true);
    plot.canvas()->grab();
    QVERIFY(plot.valueRange(WrenchPlot::Plot::Forces).hi > 1.0);
}

void TestWrenchPlot::cursorReadoutFromMouse_data() {
    QTest::addColumn<double>("fraction");  // of the plot width
    QTest::newRow("left") << 0.1;
    QTest::newRow("middle") << 0.5;
    QTest::newRow("right") << 0.93;
}

void TestWrenchPlot::cursorReadoutFromMouse() {
    QFETCH(double, fraction);
    WrenchPlot plot;
    plot.resize(800, 500);
    plot.show();
    QVERIFY(QTest::qWaitForWindowExposed(&plot));
    const double rate = 1000;
    feed(plot, 0, 12000, rate, 1000);
    plot.canvas()->grab();

    const QRect r = plot.plotRect(WrenchPlot::Plot::Moments);
    const QPoint pos(r.left() + static_cast<int>(fraction * r.width()), r.center().y());
    QTest::mouseMove(plot.canvas(), pos);
    QTRY_VERIFY_WITH_TIMEOUT(std::isfinite(plot.cursorTime()), 2000);
    QCOMPARE(plot.cursorTime(), plot.timeAtX(pos.x()));

    const WrenchPlot::Readout got = plot.cursorReadout();
    QVERIFY(got.valid);
    // The nearest sample: the sample grid is 1 ms, so within half a step (+1e-12 rounding).
    const double expectedT = timeOfSample(std::llround(plot.cursorTime() * rate), rate);
    QCOMPARE(got.t, expectedT);
    QVERIFY(std::abs(got.t - plot.cursorTime()) <= 0.5 / rate + 1e-12);
    for (int c = 0; c < 3; ++c) {
        QVERIFY(std::abs(got.filtered.force[c] - filteredValue(c, expectedT)) <= kFloatTol);
        QVERIFY(std::abs(got.raw.force[c] - rawValue(c, expectedT)) <= kFloatTol);
        QVERIFY(std::abs(got.filtered.moment[c] - filteredValue(c + 3, expectedT)) <= kFloatTol);
        QVERIFY(std::abs(got.raw.moment[c] - rawValue(c + 3, expectedT)) <= kFloatTol);
    }
    const QString label = plot.findChild<QLabel*>("readoutLabel")->text();
    QVERIFY(label.contains(QStringLiteral("cursor t = %1 s").arg(expectedT, 0, 'f', 4)));
    QVERIFY(label.contains(QString::number(filteredValue(0, expectedT), 'f', 3)));

    // Leaving the plots hides the cursor.
    QTest::mouseMove(plot.canvas(), QPoint(2, 2));
    QTRY_VERIFY_WITH_TIMEOUT(!plot.cursorReadout().valid, 2000);
}

void TestWrenchPlot::rangeOfAFewUlpsStillPaints() {
    // A fixed range one ulp wide: the tick step is below the values' rounding. Painting must
    // finish (it used to loop for ever) and keep the range given.
    WrenchPlot plot;
    plot.resize(800, 500);
    feed(plot, 0, 2000, 1000, 1000);
    plot.setFixedRange(WrenchPlot::Plot::Forces, 1.0, std::nextafter(1.0, 2.0));
    const QImage image = plot.canvas()->grab().toImage();
    QVERIFY(!image.isNull());
    QCOMPARE(plot.valueRange(WrenchPlot::Plot::Forces).hi, std::nextafter(1.0, 2.0));
}

void TestWrenchPlot::axisTitleFitsThePlot() {
    // The longest title that fits the plot's height; the test measures with the same metrics.
    const QFontMetrics fm(QFont("DejaVu Sans", 9));
    using P = WrenchPlot::Plot;
    using U = WrenchPlot::MomentUnit;
    const int full = fm.horizontalAdvance(QStringLiteral("moment (N·mm)"));
    const int brief = fm.horizontalAdvance(QStringLiteral("M (N·mm)"));
    QVERIFY(brief < full);
    QCOMPARE(WrenchPlot::axisTitle(P::Moments, U::NewtonMillimetre, fm, 1000), QString("moment (N·mm)"));
    QCOMPARE(WrenchPlot::axisTitle(P::Moments, U::NewtonMillimetre, fm, full), QString("moment (N·mm)"));
    QCOMPARE(WrenchPlot::axisTitle(P::Moments, U::NewtonMillimetre, fm, full - 1), QString("M (N·mm)"));
    QCOMPARE(WrenchPlot::axisTitle(P::Moments, U::NewtonMillimetre, fm, brief - 1), QString("N·mm"));
    QCOMPARE(WrenchPlot::axisTitle(P::Moments, U::NewtonMetre, fm, 1000), QString("moment (N·m)"));
    QCOMPARE(WrenchPlot::axisTitle(P::Forces, U::NewtonMetre, fm, 1000), QString("force (N)"));
    QCOMPARE(WrenchPlot::axisTitle(P::Forces, U::NewtonMetre, fm, 1), QString("N"));
}

void TestWrenchPlot::readoutPicksNearestSample() {
    WrenchPlot plot;
    const double rate = 100;
    feed(plot, 0, 300, rate, 300);
    // Between samples 150 and 151 (1.50 s and 1.51 s): the nearer one answers.
    QCOMPARE(plot.readoutAt(1.5039).t, 1.50);
    QCOMPARE(plot.readoutAt(1.5061).t, 1.51);
    QCOMPARE(plot.readoutAt(-5.0).t, 0.0);   // before the record: the first sample
    QCOMPARE(plot.readoutAt(99.0).t, 2.99);  // after: the last
    plot.setCursorTime(1.2);
    QCOMPARE(plot.cursorReadout().t, 1.2);
    QVERIFY(std::abs(plot.cursorReadout().filtered.moment.y() - filteredValue(4, 1.2)) <=
            kFloatTol);
    plot.setCursorTime(std::numeric_limits<double>::quiet_NaN());
    QVERIFY(!plot.cursorReadout().valid);
    WrenchPlot empty;
    QVERIFY(!empty.readoutAt(0.0).valid);
}

void TestWrenchPlot::timeWindowAndZoom() {
    WrenchPlot plot;
    plot.resize(800, 500);
    feed(plot, 0, 30000, 1000, 1000);
    QSignalSpy spy(&plot, &WrenchPlot::timeWindowChanged);
    auto* spin = plot.findChild<QDoubleSpinBox*>("windowSpin");
    QVERIFY(spin);
    spin->setValue(20.0);
    QCOMPARE(plot.timeWindow(), 20.0);
    QCOMPARE(spy.count(), 1);
    plot.setTimeWindow(0.2);  // clamped to the 1-60 s setting
    QCOMPARE(plot.timeWindow(), 1.0);
    QCOMPARE(spin->value(), 1.0);
    plot.setTimeWindow(100.0);
    QCOMPARE(plot.timeWindow(), 60.0);
    plot.setTimeWindow(10.0);

    // One wheel notch away from the user zooms in by 20 %; the setting stays.
    const QPointF at = plot.plotRect(WrenchPlot::Plot::Forces).center();
    QWheelEvent wheel(at, plot.canvas()->mapToGlobal(at), QPoint(), QPoint(0, 120), Qt::NoButton,
                      Qt::NoModifier, Qt::NoScrollPhase, false);
    QApplication::sendEvent(plot.canvas(), &wheel);
    QVERIFY(std::abs(plot.visibleWindow() - 8.0) <= 1e-12);
    QCOMPARE(plot.timeWindow(), 10.0);
    QVERIFY(std::abs(plot.visibleTimeRange().second - plot.visibleTimeRange().first - 8.0) <= 1e-9);
    plot.zoomTime(1e-6);
    QCOMPARE(plot.visibleWindow(), WrenchPlot::kMinZoomWindowS);
    plot.canvas()->grab();  // a 50 ms window at 1 kHz: sparse columns still paint
    QVERIFY(plot.lastDrawnVertexCount() > 0);
    plot.findChild<QPushButton*>("resetZoomButton")->click();
    QCOMPARE(plot.visibleWindow(), 10.0);

    // Paused, the wheel zooms about the time under the mouse, which stays put.
    plot.setPaused(true);
    const double anchor = plot.timeAtX(at.x());
    plot.zoomTime(0.5, anchor);
    QVERIFY(std::abs(plot.timeAtX(at.x()) - anchor) <= 1e-9);
    plot.resetZoom();
    QCOMPARE(plot.visibleTimeRange().second, timeOfSample(29999, 1000));
}

void TestWrenchPlot::momentUnitLabels() {
    WrenchPlot plot;
    feed(plot, 0, 100, 1000, 100);
    auto* label = plot.findChild<QLabel*>("readoutLabel");
    QVERIFY(label->text().contains(QStringLiteral("mx (N·mm)")));
    QVERIFY(label->text().contains(QStringLiteral("fx (N)")));
    plot.setMomentUnit(WrenchPlot::MomentUnit::NewtonMetre);
    QVERIFY(label->text().contains(QStringLiteral("mx (N·m)")));
    QVERIFY(!label->text().contains(QStringLiteral("N·mm")));
}

void TestWrenchPlot::timeGoingBackStartsNewRecord() {
    WrenchPlot plot;
    plot.append(5.0, wrenchAt(5.0, true), wrenchAt(5.0, false));
    plot.append(5.0, wrenchAt(5.0, true), wrenchAt(5.0, false));  // equal time: kept
    QCOMPARE(plot.sampleCount(), 2);
    plot.append(std::numeric_limits<double>::quiet_NaN(), Wrench{}, Wrench{});  // dropped
    QCOMPARE(plot.sampleCount(), 2);
    plot.append(1.0, wrenchAt(1.0, true), wrenchAt(1.0, false));
    QCOMPARE(plot.sampleCount(), 1);
    QCOMPARE(plot.oldestTime(), 1.0);
    plot.clear();
    QCOMPARE(plot.sampleCount(), 0);
    QVERIFY(std::isnan(plot.newestTime()));
}

void TestWrenchPlot::rendersOffscreen() {
    WrenchPlot plot;
    plot.resize(1000, 640);
    feed(plot, 0, 14000, 1000, 1000);
    plot.setCursorTime(11.0);
    const QImage image = plot.grab().toImage();
    QCOMPARE(image.size(), QSize(1000, 640) * image.devicePixelRatio());
    // fx's filtered colour (bold) is on screen in quantity.
    int fx = 0;
    for (int y = 0; y < image.height(); ++y)
        for (int x = 0; x < image.width(); ++x) fx += image.pixelColor(x, y) == QColor(214, 39, 40);
    QVERIFY2(fx > 500, qPrintable(QString::number(fx)));
    QVERIFY(image.save(outputDir() + "/wrench_plot.png"));

    // Paused, zoomed to 0.2 s (sparse 1 kHz columns), fixed force range, moments in N·m.
    plot.setPaused(true);
    plot.zoomTime(0.02, plot.newestTime());
    plot.setFixedRange(WrenchPlot::Plot::Forces, -3, 3);
    plot.setMomentUnit(WrenchPlot::MomentUnit::NewtonMetre);
    plot.setCursorTime(plot.newestTime() - 0.1);
    QVERIFY(plot.grab().toImage().save(outputDir() + "/wrench_plot_paused.png"));

    WrenchPlot empty;
    empty.resize(600, 400);
    QVERIFY(!empty.grab().toImage().isNull());
    QVERIFY(empty.grab().toImage().save(outputDir() + "/wrench_plot_empty.png"));
}

QTEST_MAIN(TestWrenchPlot)
#include "tst_wrench_plot.moc"
