// The wrench plots exported (issue 12, ui/export/plot_export.h): the SVG parses and holds one
// polyline per trace asked for; the PNG has the requested size and the traces in the series
// colours between the pixel rows the data puts them on; a session's range (the conditioned
// wrench, ctr::session::conditionRange) draws the same figure as the live widget fed the same
// conditioning; decimation bounds an SVG of 10 minutes at 8 kHz.
#include <QApplication>
#include <QColor>
#include <QFontMetrics>
#include <QImage>
#include <QSvgRenderer>
#include <QTemporaryDir>
#include <QTest>
#include <QXmlStreamReader>
#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <vector>

#include "ctr/reestimate.h"
#include "ctr/sample_pipeline.h"
#include "ctr/session.h"
#include "ctr/tare_rule.h"
#include "export/plot_export.h"
#include "test_robots.h"
#include "widgets/wrench_plot.h"

using namespace ctr;
using namespace ctr::ui;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kTwoPi = 2 * std::numbers::pi;

/// Polylines (and paths) of the SVG by stroke colour ("#rrggbb"), each with its vertex count.
/// QSvgGenerator puts the pen on the enclosing <g>; an element's own stroke wins.
std::map<QString, std::vector<int>> svgStrokes(const QByteArray& svg) {
    std::map<QString, std::vector<int>> out;
    QXmlStreamReader xml(svg);
    std::vector<QString> strokes{QString()};
    while (!xml.atEnd()) {
        xml.readNext();
        if (xml.isStartElement()) {
            const QString own = xml.attributes().value("stroke").toString();
            const QString stroke = own.isEmpty() ? strokes.back() : own;
            strokes.push_back(stroke);
            if (xml.name() == QLatin1String("polyline")) {
                const QString points = xml.attributes().value("points").toString().simplified();
                out[stroke.toLower()].push_back(static_cast<int>(points.split(' ', Qt::SkipEmptyParts).size()));
            } else if (xml.name() == QLatin1String("path")) {
                const QString d = xml.attributes().value("d").toString();
                out[stroke.toLower()].push_back(static_cast<int>(d.count('L') + d.count('M')));
            }
        } else if (xml.isEndElement()) {
            strokes.pop_back();
        }
    }
    return out;
}

/// Trace elements of one colour: those with more than the legend's 2 vertices.
int traceElements(const std::map<QString, std::vector<int>>& strokes, const QColor& c, int* maxVertices = nullptr) {
    const auto it = strokes.find(c.name());
    if (it == strokes.end()) return 0;
    int n = 0;
    for (int v : it->second) {
        if (v <= 2) continue;
        ++n;
        if (maxVertices) *maxVertices = std::max(*maxVertices, v);
    }
    return n;
}

/// Every channel a sine of its own, for figures that just need data.
void fillSines(WrenchFigure& f, double rateHz, double t0, double t1) {
    const auto n = static_cast<std::int64_t>(std::llround((t1 - t0) * rateHz));
    for (std::int64_t i = 0; i <= n; ++i) {
        const double t = t0 + static_cast<double>(i) / rateHz;
        Wrench raw, filtered;
        for (int c = 0; c < 3; ++c) {
            filtered.force[c] = (1 + c) * std::sin(kTwoPi * (0.7 + 0.2 * c) * t);
            filtered.moment[c] = 0.01 * (1 + c) * std::cos(kTwoPi * (0.4 + 0.3 * c) * t);
            raw.force[c] = filtered.force[c] + 0.1 * std::sin(kTwoPi * 97.0 * t);
            raw.moment[c] = filtered.moment[c] + 0.001 * std::sin(kTwoPi * 97.0 * t);
        }
        f.add(t, raw, filtered);
    }
}

constexpr double kRate = 1000;
constexpr std::int64_t kStartNs = 1'000'000'000;
const Wrench kTare{Vec3(0.02, -0.01, 0.03), Vec3(0.001, 0, -0.002)};

/// 12 s at 1 kHz: a moving tip load, a configuration change at 4 s, a tare at 1.5 s, an outlier.
void recordSession(const std::string& dir) {
    session::SessionInfo info;
    info.ctrsenseVersion = "test";
    info.startSteadyNs = kStartNs;
    info.robot = test::paperTwoTubeRobot();
    info.estimator.sampleRateHz = kRate;
    session::SessionWriter w(dir, info, {});
    Configuration q = Configuration::home(2);
    q.alpha[0] = q.alpha[1] = 0.3;
    w.appendConfiguration(kStartNs, 0, q, nullptr);
    for (std::int64_t i = 0; i <= 12000; ++i) {
        WrenchSample s;
        s.sequence = i;
        s.hostNs = kStartNs + i * 1'000'000;
        s.t = w.sessionTime(s.hostNs);
        if (i == 4000) {
            q.alpha[0] = 1.0;
            w.appendConfiguration(s.hostNs, 1, q, nullptr);
        }
        if (i == 1500) w.appendEvent(s.hostNs, "tare", "estimator", "tare applied", &kTare);
        const Vec3 F(0.3 * std::sin(kTwoPi * 0.5 * s.t) + 0.02 * std::sin(kTwoPi * 90 * s.t),
                     0.1 * std::cos(kTwoPi * 0.3 * s.t), -0.12);
        s.raw_S.force = F + Vec3(0, 0, -0.06);
        s.raw_S.moment = Vec3(0.02, 0.0, 0.28).cross(F);
        if (i == 6000) s.raw_S.force.x() = 50;  // an outlier: the gate holds the filter
        QVERIFY(w.appendWrench(s));
    }
    QVERIFY(w.close());
}

}  // namespace

class TestPlotExport : public QObject {
    Q_OBJECT

private slots:
    void initTestCase();
    void svgHoldsOneElementPerTrace();
    void pngTracesLandWhereTheDataPutsThem();
    void decimationBoundsALongRecording();
    void settledWarmupEqualsFromStart();
    void sessionRouteEqualsLiveWidgetRoute();
    void sessionAutoscaleHoldsTheData();
    void writesAtomicallyByExtension();

private:
    QTemporaryDir m_tmp;
    std::string m_session;
};

void TestPlotExport::initTestCase() {
    QVERIFY(m_tmp.isValid());
    m_session = m_tmp.filePath("s").toStdString();
    recordSession(m_session);
}

void TestPlotExport::svgHoldsOneElementPerTrace() {
    for (const auto& plots : std::vector<std::vector<WrenchPlotKind>>{
             {WrenchPlotKind::Forces, WrenchPlotKind::Moments}, {WrenchPlotKind::Forces}, {WrenchPlotKind::Moments}}) {
        WrenchFigure f = makeWrenchFigure(QSize(900, 600), plots, 0.0, 5.0, MomentUnit::NewtonMillimetre);
        fillSines(f, 2000, 0.0, 5.0);
        fitWrenchFigure(f);
        QCOMPARE(f.traces(), 6 * static_cast<int>(plots.size()));
        const QByteArray svg = wrenchFigureSvg(f);
        QSvgRenderer renderer(svg);
        QVERIFY(renderer.isValid());
        QCOMPARE(renderer.viewBoxF(), QRectF(0, 0, 900, 600));
        const auto strokes = svgStrokes(svg);
        // fx and mx share red, fy and my green, fz and mz blue: one trace per plot per colour,
        // raw and filtered each.
        int total = 0, maxVertices = 0;
        for (int axis = 0; axis < 3; ++axis) {
            for (bool filtered : {false, true}) {
                const int n = traceElements(strokes, wrenchTraceColor(axis, filtered), &maxVertices);
                QCOMPARE(n, static_cast<int>(plots.size()));
                total += n;
            }
        }
        QCOMPARE(total, f.traces());
        // Min/max per pixel column: at most two vertices per column.
        QVERIFY2(maxVertices <= 2 * f.columns() + 4, qPrintable(QString::number(maxVertices)));
        QVERIFY(maxVertices >= f.columns());
    }
}

void TestPlotExport::pngTracesLandWhereTheDataPutsThem() {
    const QSize size(1000, 700);
    WrenchFigure f = makeWrenchFigure(size, {}, 0.0, 4.0, MomentUnit::NewtonMillimetre);
    f.view.range[0] = {-1.0, 1.0};    // N
    f.view.range[1] = {-0.1, 0.1};    // N·m
    const double A = 0.5, M = 0.04;   // fx filtered 0.5 N sine; mz filtered 40 N·mm sine
    const double rawFx = -0.75;       // fx raw: a constant line
    for (int i = 0; i <= 4000; ++i) {
        const double t = i / 1000.0;
        Wrench raw, filtered;
        raw.force = Vec3(rawFx, kNaN, kNaN);
        raw.moment = Vec3(kNaN, kNaN, kNaN);
        filtered.force = Vec3(A * std::sin(kTwoPi * 1.0 * t), kNaN, kNaN);
        filtered.moment = Vec3(kNaN, kNaN, M * std::sin(kTwoPi * 0.5 * t));
        f.add(t, raw, filtered);
    }
    fitWrenchFigure(f);
    QCOMPARE(f.view.range[0].hi, 1.0);  // fixed ranges stay
    const QImage image = renderWrenchFigure(f);
    QCOMPARE(image.size(), size);
    const std::vector<QRect> rects = layoutWrenchPlots(QFontMetrics(f.font), size, 2);
    auto rowOf = [](const QRect& r, double v, double lo, double hi) {
        return r.bottom() + 1 - (v - lo) / (hi - lo) * r.height();
    };
    struct Expect {
        QRect rect;
        QColor color;
        double top, bottom;  // rows of the extremes
    };
    const Expect traces[] = {
        {rects[0], wrenchTraceColor(0, true), rowOf(rects[0], A, -1, 1), rowOf(rects[0], -A, -1, 1)},
        {rects[0], wrenchTraceColor(0, false), rowOf(rects[0], rawFx, -1, 1), rowOf(rects[0], rawFx, -1, 1)},
        {rects[1], wrenchTraceColor(2, true), rowOf(rects[1], M * 1e3, -100, 100), rowOf(rects[1], -M * 1e3, -100, 100)},
    };
    for (const Expect& e : traces) {
        int minRow = 1 << 30, maxRow = -1, minCol = 1 << 30, maxCol = -1, count = 0;
        for (int y = e.rect.top(); y <= e.rect.bottom(); ++y) {
            for (int x = e.rect.left(); x <= e.rect.right(); ++x) {
                if (image.pixel(x, y) != e.color.rgb()) continue;
                ++count;
                minRow = std::min(minRow, y);
                maxRow = std::max(maxRow, y);
                minCol = std::min(minCol, x);
                maxCol = std::max(maxCol, x);
            }
        }
        const QString what = QStringLiteral("%1: rows %2..%3 expected %4..%5, columns %6..%7 of %8..%9")
                                 .arg(e.color.name()).arg(minRow).arg(maxRow).arg(e.top).arg(e.bottom)
                                 .arg(minCol).arg(maxCol).arg(e.rect.left()).arg(e.rect.right());
        QVERIFY2(count > 0, qPrintable(what));
        // The extremes' rows within a pixel (the bold copy adds one below), nothing beyond.
        QVERIFY2(std::abs(minRow - e.top) <= 1.5, qPrintable(what));
        QVERIFY2(std::abs(maxRow - e.bottom) <= 2.5, qPrintable(what));
        // Across the whole time span.
        QVERIFY2(minCol - e.rect.left() <= 2 && e.rect.right() - maxCol <= 2, qPrintable(what));
    }
    // The channels without data (NaN) draw nothing: no green in either plot's data area.
    int green = 0;
    for (const QRect& r : rects)
        for (int y = r.top(); y <= r.bottom(); ++y)
            for (int x = r.left(); x <= r.right(); ++x)
                green += image.pixel(x, y) == wrenchTraceColor(1, true).rgb() ||
                         image.pixel(x, y) == wrenchTraceColor(1, false).rgb();
    QCOMPARE(green, 0);
    // Nothing of the forces' red below its plot's data area, above the moments' title row.
    int stray = 0;
    for (int y = rects[0].bottom() + 6; y < rects[1].top() - QFontMetrics(f.font).height() * 3 / 2; ++y)
        for (int x = 0; x < size.width(); ++x) stray += image.pixel(x, y) == wrenchTraceColor(0, true).rgb();
    QCOMPARE(stray, 0);
}

void TestPlotExport::decimationBoundsALongRecording() {
    // 10 minutes at 8 kHz, 4.8 M samples: the SVG holds at most two vertices per column.
    WrenchFigure f = makeWrenchFigure(QSize(1600, 900), {}, 0.0, 600.0, MomentUnit::NewtonMillimetre);
    fillSines(f, 8000, 0.0, 600.0);
    QCOMPARE(f.samples, std::size_t{4'800'001});
    fitWrenchFigure(f);
    const QByteArray svg = wrenchFigureSvg(f);
    QVERIFY(QSvgRenderer(svg).isValid());
    const auto strokes = svgStrokes(svg);
    int maxVertices = 0;
    QCOMPARE(traceElements(strokes, wrenchTraceColor(0, true), &maxVertices), 2);
    QVERIFY2(maxVertices <= 2 * f.columns() + 4, qPrintable(QString::number(maxVertices)));
    // 12 traces of at most 2 x 1400-odd vertices, ~12 bytes each.
    QVERIFY2(svg.size() < 1'000'000, qPrintable(QString::number(svg.size())));
}

void TestPlotExport::settledWarmupEqualsFromStart() {
    session::Session s(m_session);
    session::ReestimateSettings settings = session::settingsOf(s);
    settings.fromT = 7.3;
    settings.toT = 8.0;
    std::vector<double> t0, t1;
    std::vector<Vec6> in0, in1, f0, f1;
    const std::size_t n0 = session::conditionRange(
        s, settings,
        [&](double t, const ConditionedSample& c) {
            t0.push_back(t);
            in0.push_back(c.input_B.toVec6());
            f0.push_back(c.filtered_B.toVec6());
        },
        session::Warmup::FromStart);
    const std::size_t n1 = session::conditionRange(
        s, settings,
        [&](double t, const ConditionedSample& c) {
            t1.push_back(t);
            in1.push_back(c.input_B.toVec6());
            f1.push_back(c.filtered_B.toVec6());
        },
        session::Warmup::Settled);
    QCOMPARE(n0, std::size_t{701});
    QCOMPARE(n1, n0);
    QVERIFY(t0 == t1);
    double worst = 0;
    for (std::size_t i = 0; i < n0; ++i) {
        QVERIFY(in0[i] == in1[i]);  // calibration and tare: exact
        worst = std::max(worst, (f0[i] - f1[i]).cwiseAbs().maxCoeff());
    }
    // The filter's transient below 1e-9 of the signal (about 0.4 N): far below float.
    QVERIFY2(worst <= 1e-9, qPrintable(QString::number(worst)));
    // A range past the data: named.
    settings.fromT = 100;
    settings.toT = 101;
    try {
        session::conditionRange(s, settings, [](double, const ConditionedSample&) {});
        QFAIL("no error");
    } catch (const session::SessionError& e) {
        QVERIFY2(QString(e.what()).contains("no wrench sample in [100, 101] s"), e.what());
    }
}

void TestPlotExport::sessionRouteEqualsLiveWidgetRoute() {
    session::Session s(m_session);
    // The live route: every sample through a SamplePipeline as the estimator worker does
    // (condition(), the recorded tare applied when in force), into the live widget.
    SamplePipelineOptions po = session::settingsOf(s).pipeline;
    po.filter.sampleRateHz = kRate;
    SamplePipeline pipeline(s.info().robot, po);
    const std::vector<session::RecordedTare> tares = session::recordedTares(s.readEvents());
    QCOMPARE(tares.size(), std::size_t{1});
    WrenchPlot plot(nullptr, 20000);
    plot.resize(900, 600);
    plot.setTimeWindow(10.0);
    plot.setFixedRange(WrenchPlot::Plot::Forces, -0.6, 0.6);
    plot.setFixedRange(WrenchPlot::Plot::Moments, -0.2, 0.2);
    session::StreamReader& w = s.wrench();
    std::vector<double> cells;
    std::size_t nextTare = 0;
    Configuration q = Configuration::home(2);
    for (std::size_t b = 0; b < w.blockCount(); ++b) {
        cells.clear();
        const std::size_t rows = w.readBlock(b, cells);
        for (std::size_t i = 0; i < rows; ++i) {
            const double* r = cells.data() + i * w.columns();
            const double t = r[0];
            while (nextTare < tares.size() && session::tareInForce(tares[nextTare], t))
                pipeline.setTare(tares[nextTare++].tare_B);
            const Wrench raw{Vec3(r[1], r[2], r[3]), Vec3(r[4], r[5], r[6])};
            const std::uint32_t flags = std::isfinite(r[8]) && r[8] >= 0 ? static_cast<std::uint32_t>(r[8]) : 0u;
            const ConditionedSample& c = pipeline.condition(raw, q, flags);
            plot.append(t, c.input_B, c.filtered_B);
        }
    }
    QVERIFY(w.header()[0] == "t" && w.header()[8] == "flags");
    plot.setPaused(true);
    QCOMPARE(plot.visibleTimeRange(), std::make_pair(2.0, 12.0));
    const QSize size(1200, 800);
    const WrenchFigure live = plot.exportFigure(size);

    SessionPlotRequest request;
    request.fromT = 2.0;
    request.toT = 12.0;
    request.size = size;
    request.range[0] = {-0.6, 0.6};
    request.range[1] = {-0.2, 0.2};
    const WrenchFigure fromSession = figureFromSession(s, request);
    QCOMPARE(fromSession.samples, std::size_t{10001});
    QCOMPARE(live.samples, fromSession.samples);
    QCOMPARE(live.bins.first(), fromSession.bins.first());
    QCOMPARE(live.bins.last(), fromSession.bins.last());
    // Column by column: the same extremes (float; the session route's filter starts from a
    // settled warm-up: within 1e-9 of the live one's, below float rounding at 0.5 N).
    for (std::int64_t k = live.bins.first(); k <= live.bins.last(); ++k) {
        const WrenchBin& a = live.bins.at(k);
        const WrenchBin& b = fromSession.bins.at(k);
        QCOMPARE(a.count, b.count);
        for (int c = 0; c < kWrenchStoredChannels; ++c) {
            QVERIFY(std::abs(a.lo[c] - b.lo[c]) <= 1e-6f);
            QVERIFY(std::abs(a.hi[c] - b.hi[c]) <= 1e-6f);
        }
    }
    const QImage a = renderWrenchFigure(live), b = renderWrenchFigure(fromSession);
    QCOMPARE(a.size(), size);
    int differ = 0;
    for (int y = 0; y < size.height(); ++y)
        for (int x = 0; x < size.width(); ++x) differ += a.pixel(x, y) != b.pixel(x, y);
    QCOMPARE(differ, 0);
    QCOMPARE(wrenchFigureSvg(live), wrenchFigureSvg(fromSession));
}

void TestPlotExport::sessionAutoscaleHoldsTheData() {
    session::Session s(m_session);
    SessionPlotRequest request;
    request.fromT = 2.0;
    request.toT = 5.0;
    request.plots = {WrenchPlotKind::Forces};
    const WrenchFigure f = figureFromSession(s, request);
    QCOMPARE(f.samples, std::size_t{3001});
    QCOMPARE(f.traces(), 6);
    float lo = 0, hi = 0;
    QVERIFY(f.bins.extent(WrenchPlotKind::Forces, lo, hi));
    const ValueRange r = f.view.range[0];
    QVERIFY(r.lo <= lo && r.hi >= hi);
    // 8 % padding each side, rounded out to half a nice step.
    QVERIFY(r.hi - r.lo <= 2.0 * (hi - lo));
    QVERIFY(hi - lo > 0.5);  // at least fx's 0.3 N sine, both ways
}

void TestPlotExport::writesAtomicallyByExtension() {
    WrenchFigure f = makeWrenchFigure(QSize(640, 480), {WrenchPlotKind::Moments}, 0.0, 2.0, MomentUnit::NewtonMetre);
    fillSines(f, 1000, 0.0, 2.0);
    fitWrenchFigure(f);
    QString error;
    const QString png = m_tmp.filePath("m.png"), svg = m_tmp.filePath("m.SVG");
    QVERIFY2(writeWrenchFigure(f, png, &error), qPrintable(error));
    QCOMPARE(QImage(png).size(), QSize(640, 480));
    QVERIFY2(writeWrenchFigure(f, svg, &error), qPrintable(error));
    QVERIFY(QSvgRenderer(svg).isValid());
    QVERIFY(!writeWrenchFigure(f, m_tmp.filePath("m.jpg"), &error));
    QVERIFY(error.contains("m.jpg") && error.contains(".png or .svg"));
    QVERIFY(!QFileInfo::exists(m_tmp.filePath("m.jpg")));
    const QString missing = m_tmp.filePath("no/such/folder/m.png");
    QVERIFY(!writeWrenchFigure(f, missing, &error));
    QVERIFY2(error.startsWith(missing + ": "), qPrintable(error));
    QVERIFY(!QFileInfo::exists(missing));
}

QTEST_MAIN(TestPlotExport)
#include "tst_plot_export.moc"
