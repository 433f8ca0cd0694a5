// SceneRenderer (issue 12, "3D view" export) under Xvfb with Mesa's OpenGL (label render),
// with a QGuiApplication only (no widget: the CLI's situation). Checks the export's size, the
// tubes in their colours where the camera puts the backbone, real alpha, the tiled path
// (forced by CTRSENSE_TEST_MAX_RENDER_SIZE) against the one-pass image, the burnt-in time
// stamp and scale bar, that the live settings survive an export, and that no Qt 5 is loaded.

#include <QFile>
#include <QGuiApplication>
#include <QtTest>
#include <algorithm>
#include <cmath>
#include <vector>

#include "ctr/configuration.h"
#include "ctr/estimator.h"
#include "ctr/robot.h"
#include "ctr/snapshot.h"
#include "view3d/backbone_view.h"
#include "view3d/scene_renderer.h"

using ctr::ui::BackboneView;
using ctr::ui::CameraPreset;
using ctr::ui::ExportOptions;
using ctr::ui::SceneOverlay;
using ctr::ui::SceneRenderer;

namespace {

/// A tube's hue within 10 degrees and saturated (as tst_backbone_view judges its pixels).
bool matchesColor(QRgb px, const QColor& ref) {
    float h, s, v, rh, rs, rv;
    QColor::fromRgb(px).getHsvF(&h, &s, &v);
    ref.getHsvF(&rh, &rs, &rv);
    if (h < 0 || rh < 0) return false;
    double dh = std::abs(double(h) - double(rh)) * 360.0;
    dh = std::min(dh, 360.0 - dh);
    return dh <= 10.0 && s >= 0.45 * rs && v >= 0.15;
}

double distanceToPolyline(const QPointF& p, const QVector<QPointF>& line) {
    double best = std::numeric_limits<double>::infinity();
    for (int k = 1; k < line.size(); ++k) {
        const QPointF d = line[k] - line[k - 1];
        const double l2 = QPointF::dotProduct(d, d);
        const double t = l2 > 0 ? std::clamp(QPointF::dotProduct(p - line[k - 1], d) / l2, 0.0, 1.0) : 0.0;
        const QPointF c = line[k - 1] + t * d;
        best = std::min(best, std::hypot(p.x() - c.x(), p.y() - c.y()));
    }
    return best;
}

/// Pixels whose colour channels differ by more than `threshold` (sum of |dR|+|dG|+|dB|+|dA|).
int differingPixels(const QImage& a, const QImage& b, int threshold) {
    if (a.size() != b.size()) return a.width() * a.height();
    int n = 0;
    for (int y = 0; y < a.height(); ++y) {
        const auto* la = reinterpret_cast<const QRgb*>(a.constScanLine(y));
        const auto* lb = reinterpret_cast<const QRgb*>(b.constScanLine(y));
        for (int x = 0; x < a.width(); ++x) {
            const int d = std::abs(qRed(la[x]) - qRed(lb[x])) + std::abs(qGreen(la[x]) - qGreen(lb[x])) +
                          std::abs(qBlue(la[x]) - qBlue(lb[x])) + std::abs(qAlpha(la[x]) - qAlpha(lb[x]));
            if (d > threshold) ++n;
        }
    }
    return n;
}

}  // namespace

class TstSceneRenderer : public QObject {
    Q_OBJECT

private slots:
    void initTestCase();
    void noWidgetNoQt5();
    void badSizeIsRefused();
    void tubesInTheirColoursWhereTheCameraPutsThem();
    void transparentBackgroundIsRealAlpha();
    void tiledEqualsUntiled();
    void timestampAndScaleBarAreBurntIn();
    void exportLeavesTheLiveSettings();
    void cleanup() { qunsetenv("CTRSENSE_TEST_MAX_RENDER_SIZE"); }

private:
    /// Checks the tube pixels of `image` against the backbone's projection with the renderer's
    /// camera now: returns how many pixels are in either tube's colour, and how many of them
    /// lie farther than the tube's radius + 4 px from the projected backbone.
    void tubePixels(const QImage& image, int& inColour, int& offArc, bool opaqueOnly = false) const;

    ctr::Robot m_robot;
    ctr::Snapshot m_snapshot;
    std::unique_ptr<SceneRenderer> m_scene;
};

void TstSceneRenderer::initTestCase() {
    if (QGuiApplication::platformName() == QLatin1String("offscreen"))
        QSKIP("the offscreen platform has no OpenGL: run under xvfb-run with QT_QPA_PLATFORM=xcb");
    QVERIFY2(SceneRenderer::openGLAvailable(), qPrintable(SceneRenderer::openGLProblem()));
    qInfo("OpenGL renderer: %s, largest pass %d px", qPrintable(SceneRenderer::openGLRenderer()),
          SceneRenderer::maxRenderSize());
    QVERIFY(SceneRenderer::maxRenderSize() >= 4096);

    m_robot = ctr::loadRobotFile(CTRSENSE_SOURCE_DIR "/resources/robots/robot-paper-two-tube.json");
    const ctr::Configuration q = ctr::Configuration::home(2);
    ctr::EstimatorOptions options;
    options.gravity = false;
    ctr::EstimatorWorkspace ws(m_robot, options);
    const ctr::EstimateResult r = ctr::estimate(m_robot, q, ctr::Wrench{}, ws);
    QCOMPARE(int(r.status), int(ctr::EstimateStatus::Ok));
    m_snapshot.q = q;
    m_snapshot.sequence = 0;
    m_snapshot.t = 12.345;
    m_snapshot.estimate = ws.backbone;
    QVERIFY(m_snapshot.estimate.count > 100);

    m_scene = std::make_unique<SceneRenderer>();
    m_scene->setRobot(m_robot);
    m_scene->showSnapshot(m_snapshot);
    m_scene->setCameraPreset(CameraPreset::Front, 1280.0 / 720.0);
}

void TstSceneRenderer::noWidgetNoQt5() {
    QVERIFY(!QCoreApplication::instance()->inherits("QApplication"));  // a QGuiApplication
    ExportOptions o;
    o.size = QSize(320, 240);
    QVERIFY(!m_scene->render(o).isNull());
    QFile maps(QStringLiteral("/proc/self/maps"));
    QVERIFY(maps.open(QIODevice::ReadOnly));
    const QByteArray text = maps.readAll();
    QVERIFY2(!text.contains("libQt5"), "a Qt 5 library is mapped (Debian's VTK Qt module?)");
    QVERIFY(text.contains("libvtkRenderingOpenGL2"));
}

void TstSceneRenderer::badSizeIsRefused() {
    for (const QSize size : {QSize(0, 100), QSize(100, -1), QSize(3841, 100), QSize(100, 2161)}) {
        ExportOptions o;
        o.size = size;
        QString error;
        QVERIFY(m_scene->render(o, &error).isNull());
        QVERIFY2(error.contains(QLatin1String("outside 1 x 1 to 3840 x 2160")), qPrintable(error));
    }
}

void TstSceneRenderer::tubePixels(const QImage& image, int& inColour, int& offArc, bool opaqueOnly) const {
    const ctr::Backbone& b = m_snapshot.estimate;
    QVector<QPointF> arc;
    for (int k = 0; k < b.count; ++k)
        arc.push_back(m_scene->projectWorldPoint(ctr::worldPose(m_robot, b, k).p, image.size()));
    const ctr::Vec3 p0 = ctr::worldPose(m_robot, b, b.count / 2).p;
    const QPointF a = m_scene->projectWorldPoint(p0, image.size());
    const QPointF c = m_scene->projectWorldPoint(p0 + ctr::Vec3(0.01, 0, 0), image.size());
    const double pxPerM = std::hypot(c.x() - a.x(), c.y() - a.y()) / 0.01;
    const double tolerance = 0.5 * m_robot.tubes[1].outerDiameter * pxPerM + 4.0;
    inColour = offArc = 0;
    for (int y = 0; y < image.height(); ++y) {
        const auto* line = reinterpret_cast<const QRgb*>(image.constScanLine(y));
        for (int x = 0; x < image.width(); ++x) {
            if (opaqueOnly && qAlpha(line[x]) != 255) continue;
            if (!matchesColor(line[x], BackboneView::tubeColor(0)) &&
                !matchesColor(line[x], BackboneView::tubeColor(1)))
                continue;
            ++inColour;
            if (distanceToPolyline(QPointF(x + 0.5, y + 0.5), arc) > tolerance) ++offArc;
        }
    }
}

void TstSceneRenderer::tubesInTheirColoursWhereTheCameraPutsThem() {
    ExportOptions o;
    o.size = QSize(1280, 720);  // the aspect the camera was fitted for (initTestCase)
    QString error;
    const QImage image = m_scene->render(o, &error);
    QVERIFY2(!image.isNull(), qPrintable(error));
    QCOMPARE(image.size(), QSize(1280, 720));
    image.save(QStringLiteral(CTRSENSE_BINARY_DIR "/tests/render/scene_export_front.png"));
    // Each tube in its own colour, both along the projected backbone.
    for (int tube : {0, 1}) {
        int n = 0;
        for (int y = 0; y < image.height(); ++y)
            for (int x = 0; x < image.width(); ++x)
                if (matchesColor(image.pixel(x, y), BackboneView::tubeColor(tube))) ++n;
        QVERIFY2(n >= 500, qPrintable(QStringLiteral("tube %1: %2 pixels").arg(tube).arg(n)));
    }
    int inColour = 0, off = 0;
    tubePixels(image, inColour, off);
    QVERIFY2(off <= inColour / 100, qPrintable(QStringLiteral("%1 of %2 tube pixels off the arc").arg(off).arg(inColour)));
    // The base is near the bottom, the tip above it: the front preset framed the whole robot.
    const ctr::Backbone& b = m_snapshot.estimate;
    const QPointF base = m_scene->projectWorldPoint(m_robot.X_WB.p, image.size());
    const QPointF tip = m_scene->projectWorldPoint(ctr::worldPose(m_robot, b, b.count - 1).p, image.size());
    QVERIFY(QRectF(0, 0, 1280, 720).contains(base) && QRectF(0, 0, 1280, 720).contains(tip));
    QVERIFY(tip.y() < base.y() - 200);
}

void TstSceneRenderer::transparentBackgroundIsRealAlpha() {
    ExportOptions o;
    o.size = QSize(1280, 720);
    o.transparent = true;
    const QImage image = m_scene->render(o);
    QVERIFY(!image.isNull());
    QCOMPARE(image.format(), QImage::Format_ARGB32);
    QVERIFY(image.hasAlphaChannel());
    image.save(QStringLiteral(CTRSENSE_BINARY_DIR "/tests/render/scene_export_transparent.png"));
    // The corners are background (no text there in the front view at this size): alpha 0.
    for (const QPoint p : {QPoint(10, 360), QPoint(1270, 360), QPoint(10, 200)})
        QCOMPARE(qAlpha(image.pixel(p)), 0);
    int transparent = 0, opaque = 0;
    for (int y = 0; y < image.height(); ++y)
        for (int x = 0; x < image.width(); ++x) {
            const int a = qAlpha(image.pixel(x, y));
            transparent += a == 0;
            opaque += a == 255;
        }
    QVERIFY2(transparent > image.width() * image.height() / 2, qPrintable(QString::number(transparent)));
    // The tubes are opaque: every pixel inside a tube (the 5 x 5 pixels around it in a tube's
    // colour; edge pixels are antialiased, partly transparent by design, and keep the tube's
    // hue) has alpha 255, and the
    // opaque tube pixels lie on the projected backbone.
    const int w = image.width(), h = image.height();
    std::vector<char> tube(static_cast<std::size_t>(w * h), 0);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const QRgb px = image.pixel(x, y);
            tube[static_cast<std::size_t>(y * w + x)] =
                qAlpha(px) > 0 && (matchesColor(px, BackboneView::tubeColor(0)) ||
                                   matchesColor(px, BackboneView::tubeColor(1)));
        }
    int inside = 0, insideOpaque = 0;
    for (int y = 2; y + 2 < h; ++y)
        for (int x = 2; x + 2 < w; ++x) {
            bool all = true;
            for (int dy = -2; dy <= 2 && all; ++dy)
                for (int dx = -2; dx <= 2 && all; ++dx) all = tube[static_cast<std::size_t>((y + dy) * w + x + dx)];
            if (!all) continue;
            ++inside;
            insideOpaque += qAlpha(image.pixel(x, y)) == 255;
        }
    QVERIFY2(inside >= 500, qPrintable(QString::number(inside)));
    QCOMPARE(insideOpaque, inside);
    int opaqueTube = 0, off = 0;
    tubePixels(image, opaqueTube, off, true);
    QVERIFY(opaqueTube >= inside);
    QVERIFY2(off <= opaqueTube / 100, qPrintable(QStringLiteral("%1 of %2 off the arc").arg(off).arg(opaqueTube)));
    QVERIFY(opaque >= opaqueTube);
}

void TstSceneRenderer::tiledEqualsUntiled() {
    // 1000 x 600 in passes of at most 256: 5 x 3 tiles of 200 x 200 kept, 232 x 232 rendered.
    for (const bool aa : {false, true}) {
        ExportOptions o;
        o.size = QSize(1000, 600);
        o.antiAliasing = aa;
        o.scaleBar = true;
        o.timestamp = 1.5;
        qunsetenv("CTRSENSE_TEST_MAX_RENDER_SIZE");
        const QImage whole = m_scene->render(o);
        qputenv("CTRSENSE_TEST_MAX_RENDER_SIZE", "256");
        QCOMPARE(SceneRenderer::maxRenderSize(), 256);
        const QImage tiled = m_scene->render(o);
        o.transparent = true;
        const QImage tiledAlpha = m_scene->render(o);
        qunsetenv("CTRSENSE_TEST_MAX_RENDER_SIZE");
        const QImage wholeAlpha = m_scene->render(o);
        QVERIFY(!whole.isNull() && !tiled.isNull() && !tiledAlpha.isNull() && !wholeAlpha.isNull());
        QCOMPARE(tiled.size(), whole.size());
        tiled.save(QStringLiteral(CTRSENSE_BINARY_DIR "/tests/render/scene_export_tiled.png"));
        whole.save(QStringLiteral(CTRSENSE_BINARY_DIR "/tests/render/scene_export_untiled.png"));
        // Tolerance: a pixel differs if its channels differ by more than 24 in sum; at most
        // 0.01 % of the pixels may (60 of 600,000: rasterisation at the seams). Measured: none.
        const int total = whole.width() * whole.height();
        const int limit = total / 10000;
        const int d = differingPixels(whole, tiled, 24);
        const int da = differingPixels(wholeAlpha, tiledAlpha, 24);
        qInfo("FXAA %s: %d opaque and %d transparent pixels of %d differ", aa ? "on" : "off", d, da, total);
        QVERIFY2(d <= limit, qPrintable(QStringLiteral("%1 pixels differ").arg(d)));
        QVERIFY2(da <= limit, qPrintable(QStringLiteral("%1 pixels differ (transparent)").arg(da)));
    }
}

void TstSceneRenderer::timestampAndScaleBarAreBurntIn() {
    m_scene->setOverlayVisible(SceneOverlay::Grid, false);
    ExportOptions o;
    o.size = QSize(1280, 720);
    const QImage plain = m_scene->render(o);
    o.timestamp = 12.345;
    const QImage stamped = m_scene->render(o);
    o.timestamp.reset();
    o.scaleBar = true;
    const QImage scaled = m_scene->render(o);
    m_scene->setOverlayVisible(SceneOverlay::Grid, true);
    // The time stamp: only the bottom-right corner changes, and there by text-sized pixels.
    const QRect corner(900, 620, 380, 100);
    int inCorner = 0, elsewhere = 0;
    for (int y = 0; y < 720; ++y)
        for (int x = 0; x < 1280; ++x)
            if (plain.pixel(x, y) != stamped.pixel(x, y)) ++(corner.contains(x, y) ? inCorner : elsewhere);
    QVERIFY2(inCorner >= 100, qPrintable(QString::number(inCorner)));
    QCOMPARE(elsewhere, 0);
    // The scale bar with the grid off: the bar and its label appear.
    QVERIFY(differingPixels(plain, scaled, 24) >= 100);
}

void TstSceneRenderer::exportLeavesTheLiveSettings() {
    const ctr::Vec3 p = ctr::worldPose(m_robot, m_snapshot.estimate, m_snapshot.estimate.count - 1).p;
    const QPointF before = m_scene->projectWorldPoint(p, QSize(800, 600));
    m_scene->setAntiAliasing(false);
    ExportOptions o;
    o.size = QSize(400, 300);
    o.camera = CameraPreset::Top;
    o.antiAliasing = true;
    o.scaleBar = true;
    qputenv("CTRSENSE_TEST_MAX_RENDER_SIZE", "128");  // the tiled path moves the camera's window
    QVERIFY(!m_scene->render(o).isNull());
    qunsetenv("CTRSENSE_TEST_MAX_RENDER_SIZE");
    const QPointF after = m_scene->projectWorldPoint(p, QSize(800, 600));
    QCOMPARE(after, before);
    QCOMPARE(m_scene->cameraPreset(), CameraPreset::Front);
    QVERIFY(!m_scene->antiAliasing());
    // The live view's image (VTK's text, no FXAA) is still the opaque one of before.
    const QImage view = m_scene->renderView(QSize(400, 300));
    QCOMPARE(view.format(), QImage::Format_RGB32);
}

int main(int argc, char** argv) {
    BackboneView::setDefaultSurfaceFormat();
    QGuiApplication app(argc, argv);
    TstSceneRenderer t;
    return QTest::qExec(&t, argc, argv);
}

#include "tst_scene_renderer.moc"
