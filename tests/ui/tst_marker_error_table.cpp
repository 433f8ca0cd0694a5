// Tests of the session review's marker error table and error-vs-time plot (issue 11, "A table
// in the GUI, the error-vs-time plot"), fed an evaluation the test generates: entry k's error
// in frame i is (k + 1) mm + i * 0.1 mm, so every cell has a hand-computed value.
#include <QLabel>
#include <QSignalSpy>
#include <QTableWidget>
#include <QtTest>

#include <cmath>
#include <limits>
#include <memory>

#include "common/marker_error_figures.h"
#include "widgets/error_time_plot.h"
#include "widgets/marker_error_table.h"

using ctr::ui::ErrorTimePlot;
using ctr::ui::MarkerErrorTable;
using ctr::session::SessionEvaluation;

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// `frames` frames 0.1 s apart from t0; entries m1 (tip), m2, m3 at 0, 5, 10 mm from the tip
/// (in `order`); entry k of frame i: (k + 1 + 0.1 i) mm + offsetMm, m3 occluded in odd frames.
std::shared_ptr<SessionEvaluation> generated(int frames, double t0 = 1.0, double offsetMm = 0,
                                             bool reversed = false) {
    auto e = std::make_shared<SessionEvaluation>();
    e->correspondence = {{"m1", 0.0}, {"m2", 0.005}, {"m3", 0.010}};
    if (reversed) std::reverse(e->correspondence.begin(), e->correspondence.end());
    ctr::MarkerErrorAccumulator acc(e->correspondence);
    const int tip = ctr::tipEntry(e->correspondence);
    for (int i = 0; i < frames; ++i) {
        e->t.push_back(t0 + 0.1 * i);
        std::vector<double> row;
        for (const auto& c : e->correspondence) {
            const int k = c.name == "m1" ? 0 : c.name == "m2" ? 1 : 2;
            row.push_back(k == 2 && i % 2 ? kNaN : (k + 1 + 0.1 * i + offsetMm) * 1e-3);
        }
        e->errors_m.insert(e->errors_m.end(), row.begin(), row.end());
        e->frames.push_back(ctr::frameError(row, tip));
        acc.add(row);
    }
    e->summary = acc.summary();
    return e;
}

double cellMm(const QTableWidget* t, int row, int col) {
    const QTableWidgetItem* it = t->item(row, col);
    return it ? it->text().toDouble() : kNaN;
}

int redPixels(const QImage& img, int x) {
    int n = 0;
    for (int y = 0; y < img.height(); ++y) {
        const QColor c = img.pixelColor(x, y);
        if (c.red() > 150 && c.green() < 90 && c.blue() < 90) ++n;
    }
    return n;
}
}  // namespace

class TestMarkerErrorTable : public QObject {
    Q_OBJECT

private slots:
    void figuresAreTheHandComputedOnes();
    void tableRowsCellsAndSummary();
    void cursorShowsTheFrameAtOrBefore();
    void comparisonIsMatchedByName();
    void plotRangesCursorAndSeek();
};

void TestMarkerErrorTable::figuresAreTheHandComputedOnes() {
    const auto e = generated(10);
    const std::vector<double> t = e->t;
    QCOMPARE(ctr::ui::frameAtOrBefore(t, 0.99), std::ptrdiff_t(-1));
    QCOMPARE(ctr::ui::frameAtOrBefore(t, 1.0), std::ptrdiff_t(0));    // at: that frame
    QCOMPARE(ctr::ui::frameAtOrBefore(t, 1.25), std::ptrdiff_t(2));
    QCOMPARE(ctr::ui::frameAtOrBefore(t, 99.0), std::ptrdiff_t(9));
    QCOMPARE(ctr::ui::frameAtOrBefore(t, kNaN), std::ptrdiff_t(-1));
    const auto f = ctr::ui::entryFigures(*e);
    QCOMPARE(f.size(), std::size_t(3));
    // m1: 1 + 0.1 i, i = 0..9: mean 1.45, max 1.9 mm. m3: even frames only: 3 + 0.1 {0,2,4,6,8}.
    QVERIFY(std::abs(f[0].mean_mm - 1.45) < 1e-12);
    QVERIFY(std::abs(f[0].max_mm - 1.9) < 1e-12);
    QCOMPARE(f[0].count, std::size_t(10));
    QVERIFY(std::abs(f[2].mean_mm - 3.4) < 1e-12);
    QVERIFY(std::abs(f[2].max_mm - 3.8) < 1e-12);
    QCOMPARE(f[2].count, std::size_t(5));  // occluded frames skipped, never zero
    QCOMPARE(QString::fromStdString(ctr::ui::formatMm(kNaN)), QString::fromUtf8("\u2013"));
    QCOMPARE(QString::fromStdString(ctr::ui::formatMm(2.70349)), QString("2.703"));
}

void TestMarkerErrorTable::tableRowsCellsAndSummary() {
    MarkerErrorTable w;
    const auto e = generated(10);
    w.setEvaluation(e, "recorded");
    const QTableWidget* t = w.table();
    QCOMPARE(t->columnCount(), int(MarkerErrorTable::kColumns));
    QCOMPARE(t->rowCount(), 4);  // 3 entries and the tip row
    QCOMPARE(w.tipRow(), 3);
    QCOMPARE(t->item(1, MarkerErrorTable::Name)->text(), QString("m2"));
    QCOMPARE(cellMm(t, 2, MarkerErrorTable::SFromTip), 10.0);
    QVERIFY(t->horizontalHeaderItem(MarkerErrorTable::SFromTip)->text().contains("(mm)"));
    QVERIFY(t->horizontalHeaderItem(MarkerErrorTable::Mean)->text().contains("mean (mm)"));
    // m2: 2 + 0.1 i: mean 2.45, max 2.9; 3 decimals shown.
    QVERIFY(std::abs(cellMm(t, 1, MarkerErrorTable::Mean) - 2.45) < 5e-4);
    QVERIFY(std::abs(cellMm(t, 1, MarkerErrorTable::Max) - 2.9) < 5e-4);
    QCOMPARE(t->item(2, MarkerErrorTable::Count)->text(), QString("5"));
    // The tip row: the tip marker's session figures (Table 5's tip columns).
    QVERIFY(t->item(3, MarkerErrorTable::Name)->text().contains("tip"));
    QVERIFY(std::abs(cellMm(t, 3, MarkerErrorTable::Mean) - e->summary.mae_tip_mm) < 5e-4);
    QVERIFY(std::abs(cellMm(t, 3, MarkerErrorTable::Max) - 1.9) < 5e-4);
    // The summary line: Table 5's figures, named "mean", never "MAE".
    const QString s = w.summaryText();
    QVERIFY2(s.contains(QString("backbone: mean %1 mm").arg(e->summary.mae_backbone_mm, 0, 'f', 3)), qPrintable(s));
    QVERIFY(s.contains(QString("std %1 mm").arg(e->summary.std_backbone_mm, 0, 'f', 3)));
    QVERIFY(s.contains("max 3.800 mm"));
    QVERIFY(s.contains("tip: mean 1.450 mm"));
    QVERIFY(s.contains("25 errors"));  // 10 + 10 + 5
    QVERIFY(!s.contains("MAE"));
    w.setEvaluation(nullptr, {});
    QCOMPARE(w.table()->rowCount(), 0);
}

void TestMarkerErrorTable::cursorShowsTheFrameAtOrBefore() {
    MarkerErrorTable w;
    w.setEvaluation(generated(10), "recorded");
    const QTableWidget* t = w.table();
    w.setCursorTime(1.25);  // frame 2 (t = 1.2): m1 1.2, m2 2.2, m3 3.2 mm
    QVERIFY(std::abs(cellMm(t, 0, MarkerErrorTable::AtCursor) - 1.2) < 5e-4);
    QVERIFY(std::abs(cellMm(t, 2, MarkerErrorTable::AtCursor) - 3.2) < 5e-4);
    QVERIFY(std::abs(cellMm(t, 3, MarkerErrorTable::AtCursor) - 1.2) < 5e-4);  // tip
    QVERIFY2(w.cursorText().contains("frame at 1.200 s, backbone mean 2.200 mm, tip 1.200 mm"),
             qPrintable(w.cursorText()));
    w.setCursorTime(1.3);  // exactly frame 3 (at, not before): m3 occluded there
    QVERIFY(std::abs(cellMm(t, 0, MarkerErrorTable::AtCursor) - 1.3) < 5e-4);
    QCOMPARE(t->item(2, MarkerErrorTable::AtCursor)->text(), QString::fromUtf8("\u2013"));
    w.setCursorTime(0.5);  // before the first frame: nothing, never 0
    QCOMPARE(t->item(0, MarkerErrorTable::AtCursor)->text(), QString::fromUtf8("\u2013"));
    QVERIFY(w.cursorText().contains("no marker frame"));
}

void TestMarkerErrorTable::comparisonIsMatchedByName() {
    MarkerErrorTable w;
    w.setEvaluation(generated(10), "recorded");
    // The second estimate: 0.5 mm worse everywhere, its correspondence in reverse order.
    const auto b = generated(10, 1.0, 0.5, true);
    w.setComparison(b, "zero-phase");
    const QTableWidget* t = w.table();
    QCOMPARE(t->columnCount(), MarkerErrorTable::kColumns + MarkerErrorTable::kComparisonColumns);
    QVERIFY(t->horizontalHeaderItem(MarkerErrorTable::kColumns + 1)->text().startsWith("zero-phase: mean"));
    QVERIFY(t->horizontalHeaderItem(MarkerErrorTable::Mean)->text().startsWith("recorded: mean"));
    const int meanB = MarkerErrorTable::kColumns + 1;
    QVERIFY(std::abs(cellMm(t, 0, meanB) - 1.95) < 5e-4);  // m1's row, b's entry 2
    QVERIFY(std::abs(cellMm(t, 1, meanB) - 2.95) < 5e-4);
    QVERIFY(std::abs(cellMm(t, 3, meanB) - 1.95) < 5e-4);  // b's tip
    w.setCursorTime(1.25);
    QVERIFY(std::abs(cellMm(t, 0, MarkerErrorTable::kColumns) - 1.7) < 5e-4);
    QVERIFY(w.summaryText().contains("zero-phase: backbone: mean"));
    w.setComparison(nullptr, {});
    QCOMPARE(t->columnCount(), int(MarkerErrorTable::kColumns));
}

void TestMarkerErrorTable::plotRangesCursorAndSeek() {
    ErrorTimePlot p;
    p.resize(600, 300);
    const auto e = generated(41, 2.0);  // t 2..6 s; tip up to 5 mm, mean up to 6.5 mm
    p.setEvaluation(e, "recorded");
    QCOMPARE(p.chart().series.size(), 2);
    QVERIFY(p.chart().yAxis.label.contains("(mm)"));
    QVERIFY(p.chart().xAxis.label.contains("(s)"));
    // The mean of frame 40 (m3 seen): (5 + 6 + 7) / 3 = 6 mm; the tip 5 mm.
    QVERIFY(std::abs(p.chart().series[0].y.back() - 6.0) < 1e-12);
    QVERIFY(std::abs(p.chart().series[1].y.back() - 5.0) < 1e-12);
    const auto [t0, t1] = p.timeRange();
    QVERIFY(t0 <= 2.0 && t1 >= 6.0 && t1 - t0 < 6.0);
    const auto [y0, y1] = p.errorRangeMm();
    QCOMPARE(y0, 0.0);  // errors from 0 mm
    QVERIFY(y1 >= 6.0 && y1 <= 10.0);
    // The cursor: a red vertical line at its time.
    p.setCursorTime(4.0);
    const QImage img = p.grab().toImage();
    const int x = static_cast<int>(std::lround(p.xAtTime(4.0)));
    QVERIFY2(redPixels(img, x) > static_cast<int>(p.plotRect().height() * 0.8),
             qPrintable(QString::number(redPixels(img, x))));
    QCOMPARE(redPixels(img, x + 30), 0);
    // Click to seek: the time under the mouse, to a pixel's worth.
    QSignalSpy seek(&p, &ErrorTimePlot::seekRequested);
    const double xs = p.xAtTime(3.0);
    QTest::mouseClick(&p, Qt::LeftButton, {}, QPoint(static_cast<int>(std::lround(xs)), 100));
    QCOMPARE(seek.count(), 1);
    const double pixelS = (t1 - t0) / p.plotRect().width();
    QVERIFY(std::abs(seek.at(0).at(0).toDouble() - 3.0) <= pixelS);
    // A comparison adds two dashed series.
    p.setComparison(generated(41, 2.0, 0.5), "zero-phase");
    QCOMPARE(p.chart().series.size(), 4);
    QVERIFY(p.chart().series[2].dashed);
    p.setEvaluation(nullptr, {});
    QCOMPARE(p.chart().series.size(), 0);
}

QTEST_MAIN(TestMarkerErrorTable)
#include "tst_marker_error_table.moc"
