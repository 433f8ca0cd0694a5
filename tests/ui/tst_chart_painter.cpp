// QPainter charts (ui/chart): the series are drawn where their data maps, log axes skip
// non-positive values, an empty chart still paints its frame.
#include <QImage>
#include <QPainter>
#include <QtTest>

#include "chart/chart_painter.h"

using namespace ctr::ui;

class TestChartPainter : public QObject {
    Q_OBJECT
private slots:
    void seriesColourAppears();
    void logAxisSkipsNonPositive();
    void emptyChartPaintsFrame();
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

QTEST_MAIN(TestChartPainter)
#include "tst_chart_painter.moc"
