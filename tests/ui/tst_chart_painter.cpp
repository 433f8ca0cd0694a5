// QPainter charts (ui/chart): the series are drawn where their data maps, log axes skip
// non-positive values, an empty chart still paints its frame, and limits that used to hang the
// tick loop (issue 8: a log axis from 0, NaN and infinite limits, a range of a few ulps) paint
// the ticks of common/ticks.h.
#include <QImage>
#include <QPainter>
#include <QtTest>
#include <cmath>
#include <limits>
#include <vector>

#include "chart/chart_painter.h"

using namespace ctr::ui;

class TestChartPainter : public QObject {
    Q_OBJECT
private slots:
    void seriesColourAppears();
    void logAxisSkipsNonPositive();
    void emptyChartPaintsFrame();
    void logAxisWithMinimumZero();
    void nonFiniteLimitsFallBackToTheData();
    void rangeOfAFewUlps();
};

namespace {
int countColour(const QImage& img, const QColor& c, int tolerance = 40) {
    int n = 0;
    for (int y = 0; y < img.height(); ++y)
        for (int x = 0; x < img.width(); ++x) {
            const QColor p = img.pixelColor(x, y);
            if (std::abs(p.red() - c.red()) + std::abs(p.green() - c.green()) +
                    std::abs(p.blue() - c.blue()) < tolerance)
                ++n;
        }
    return n;
}
QImage render(const Chart& c) {
    QImage img(600, 400, QImage::Format_RGB32);
    img.fill(Qt::white);
    QPainter p(&img);
    paintChart(p, QRectF(0, 0, 600, 400), c);
    return img;
}
}  // namespace

void TestChartPainter::seriesColourAppears() {
    Chart c;
    c.xAxis = {"x (mm)", false};
    c.yAxis = {"y (N)", false};
    ChartSeries a{"rising", {0, 1, 2, 3}, {0, 1, 2, 3}, QColor(214, 39, 40)};
    c.series.push_back(a);
    const QImage img = render(c);
    // A diagonal line of width 2 across a ~500 px wide plot: hundreds of red pixels.
    QVERIFY(countColour(img, a.color) > 300);
    // The line rises: red pixels in the lower left and upper right quadrants, not the others.
    auto redIn = [&](int x0, int y0) {
        return countColour(img.copy(x0, y0, 300, 200), a.color) > 20;
    };
    QVERIFY(redIn(0, 200) && redIn(300, 0));
    QVERIFY(!redIn(300, 200));
}

void TestChartPainter::logAxisSkipsNonPositive() {
    Chart c;
    c.xAxis = {"links", true};
    c.yAxis = {"error (mm)", true};
    c.series.push_back({"with zero", {0, 10, 100, 1000}, {1, 0.1, -1, 0.001}, QColor(31, 119, 180)});
    const QImage img = render(c);  // must not crash or hang on log10(0), log10(-1)
    QVERIFY(countColour(img, QColor(31, 119, 180)) > 10);
}

void TestChartPainter::emptyChartPaintsFrame() {
    Chart c;
    c.title = "nothing yet";
    const QImage img = render(c);
    int dark = 0;
    for (int y = 0; y < img.height(); ++y)
        for (int x = 0; x < img.width(); ++x) dark += qGray(img.pixel(x, y)) < 100;
    QVERIFY(dark > 500);  // axes frame, ticks, "no data"
}

namespace {
/// Horizontal grid lines: light grey (225, 225, 225), antialiased over one or two rows. Counts
/// runs of rows where most of the plot is such a grey.
int gridLines(const QImage& img) {
    int lines = 0;
    bool previous = false;
    for (int y = 0; y < img.height(); ++y) {
        int grey = 0;
        for (int x = 0; x < img.width(); ++x) {
            const QColor p = img.pixelColor(x, y);
            grey += p.red() == p.green() && p.green() == p.blue() && p.red() >= 200 && p.red() < 250;
        }
        const bool row = grey > img.width() / 2;
        lines += row && !previous;
        previous = row;
    }
    return lines;
}
}  // namespace

void TestChartPainter::logAxisWithMinimumZero() {
    // An explicit minimum of 0 on a log axis: log10(0) = -inf, and `d += 1` from -inf never
    // ended. The minimum gives way to the data's (0.01), the maximum (10) stays: decades -2..1.
    Chart c;
    c.xAxis = {"links", true};
    c.yAxis = {"error (mm)", true, 0.0, 10.0};
    c.series.push_back({"error", {10, 100, 1000}, {1, 0.1, 0.01}, QColor(214, 39, 40)});
    const AxisTicks y = chartAxis(c, false);
    QVERIFY(y.log);
    QVERIFY(y.ticks == (std::vector<double>{-2, -1, 0, 1}));
    QVERIFY(chartAxis(c, true).ticks == (std::vector<double>{1, 2, 3}));
    const QImage img = render(c);
    QVERIFY(countColour(img, c.series[0].color) > 100);
    // The two inner horizontal grid lines (1e-1, 1e0); the outer two lie on the frame.
    QCOMPARE(gridLines(img), 2);
    // Both limits 0 or less on a log axis: the data's, likewise.
    c.yAxis.min = -1;
    c.yAxis.max = 0;
    QVERIFY(chartAxis(c, false).ticks == (std::vector<double>{-2, -1, 0}));
    // No usable data either: 1..10.
    c.series[0].y = {0, -1, 0};
    QVERIFY(chartAxis(c, false).ticks == (std::vector<double>{0, 1}));
    QVERIFY(!render(c).isNull());
}

void TestChartPainter::nonFiniteLimitsFallBackToTheData() {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double inf = std::numeric_limits<double>::infinity();
    Chart c;
    c.xAxis = {"x (mm)", false, nan, inf};
    c.yAxis = {"y (N)", false, -inf, 2.0};  // the finite maximum is used
    c.series.push_back({"rising", {0, 1, 2, 3}, {0, 0.5, 1, 1.5}, QColor(214, 39, 40)});
    // x: the data's 0..3, step 0.5 (at most 8 steps); y: 0..2, step 0.5 (0.25 -> 0.5).
    const AxisTicks x = chartAxis(c, true);
    QCOMPARE(x.lo, 0.0);
    QCOMPARE(x.hi, 3.0);
    QCOMPARE(x.step, 0.5);
    QCOMPARE(x.ticks.size(), std::size_t(7));
    const AxisTicks y = chartAxis(c, false);
    QCOMPARE(y.lo, 0.0);
    QCOMPARE(y.hi, 2.0);
    QVERIFY(y.ticks == (std::vector<double>{0, 0.5, 1, 1.5, 2}));
    const QImage img = render(c);
    QVERIFY(countColour(img, c.series[0].color) > 300);
    QCOMPARE(gridLines(img), 3);  // 0.5, 1, 1.5 inside the frame
}

void TestChartPainter::rangeOfAFewUlps() {
    // A fixed range one ulp wide around a flat series: widened to 1 +- 10 %, ticks 0.05 apart,
    // the series across the middle of the plot.
    Chart c;
    c.xAxis = {"t (s)", false};
    c.yAxis = {"y", false, 1.0, std::nextafter(1.0, 2.0)};
    c.series.push_back({"flat", {0, 1, 2}, {1, 1, 1}, QColor(31, 119, 180), false, false});
    const AxisTicks y = chartAxis(c, false);
    QVERIFY(std::abs(y.step - 0.05) < 1e-15);
    QCOMPARE(y.ticks.size(), std::size_t(5));
    QVERIFY(std::abs(y.ticks[2] - 1.0) < 1e-12);
    const QImage img = render(c);
    // The line sits at the plot's middle: blue pixels in the middle band, none above it (left
    // of the legend, which shows the colour at the top right).
    QVERIFY(countColour(img.copy(0, 170, 600, 30), c.series[0].color) > 200);
    QCOMPARE(countColour(img.copy(0, 0, 400, 150), c.series[0].color), 0);
}

QTEST_MAIN(TestChartPainter)
#include "tst_chart_painter.moc"
