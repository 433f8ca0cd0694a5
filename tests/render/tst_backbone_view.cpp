// BackboneView rendering real pixels: runs under Xvfb on the xcb platform with Mesa's OpenGL
// (ctest label render). Checks that each tube is drawn in its colour where the estimated
// backbone projects, that overlays change the picture, that resizing and offscreen rendering at
// any size work, that no Qt 5 library is loaded, and prints the live loop's frame rate.

#include <QApplication>
#include <QElapsedTimer>
#include <QEventLoop>
#include <QFile>
#include <QOpenGLWidget>
#include <QSignalSpy>
#include <QTimer>
#include <QVBoxLayout>
#include <QtTest>

#include "qtest_ctr.h"  // QCOMPARE on ctrsense enums prints names (the toString trap)
#include <cmath>
#include <memory>

#include "ctr/configuration.h"
#include "ctr/estimator.h"
#include "ctr/robot.h"
#include "ctr/snapshot.h"
#include "view3d/backbone_view.h"

using ctr::ui::BackboneView;

namespace {

const QString kOutDir = QStringLiteral(CTRSENSE_BINARY_DIR "/tests/render");

/// Shading scales a tube's colour (ambient + diffuse light) and the specular highlight whitens
/// it: the hue survives, saturation only drops in the highlight. 10 degrees keeps the base
/// frame's blue z axis (15 degrees from tube 1's sky blue) out.
bool matchesColor(QRgb px, const QColor& ref) {
    float h, s, v, rh, rs, rv;
    QColor::fromRgb(px).getHsvF(&h, &s, &v);
    ref.getHsvF(&rh, &rs, &rv);
    if (h < 0 || rh < 0) return false;  // achromatic
    double dh = std::abs(double(h) - double(rh)) * 360.0;
    dh = std::min(dh, 360.0 - dh);
    return dh <= 10.0 && s >= 0.45 * rs && v >= 0.15;
}

QVector<QPoint> pixelsOf(const QImage& image, const QColor& ref) {
    QVector<QPoint> out;
    for (int y = 0; y < image.height(); ++y) {
        const auto* line = reinterpret_cast<const QRgb*>(image.constScanLine(y));
        for (int x = 0; x < image.width(); ++x)
            if (matchesColor(line[x], ref)) out.push_back({x, y});
    }
    return out;
}

int differingPixels(const QImage& a, const QImage& b) {
    if (a.size() != b.size()) return a.width() * a.height();
    int n = 0;
    for (int y = 0; y < a.height(); ++y) {
        const auto* la = reinterpret_cast<const QRgb*>(a.constScanLine(y));
        const auto* lb = reinterpret_cast<const QRgb*>(b.constScanLine(y));
        for (int x = 0; x < a.width(); ++x) {
            const int d = std::abs(qRed(la[x]) - qRed(lb[x])) +
                          std::abs(qGreen(la[x]) - qGreen(lb[x])) +
                          std::abs(qBlue(la[x]) - qBlue(lb[x]));
            if (d > 30) ++n;
        }
    }
    return n;
}

double distanceToPolyline(const QPointF& p, const QVector<QPointF>& line) {
    double best = std::numeric_limits<double>::infinity();
    for (int k = 1; k < line.size(); ++k) {
        const QPointF d = line[k] - line[k - 1];
        const double l2 = QPointF::dotProduct(d, d);
        const double t =
            l2 > 0 ? std::clamp(QPointF::dotProduct(p - line[k - 1], d) / l2, 0.0, 1.0) : 0.0;
        const QPointF c = line[k - 1] + t * d;
        best = std::min(best, std::hypot(p.x() - c.x(), p.y() - c.y()));
    }
    return best;
}

ctr::Snapshot makeSnapshot(const ctr::Robot& robot, const ctr::Configuration& q,
                           const ctr::Wrench& w) {
    ctr::EstimatorOptions options;
    options.gravity = false;  // the pure pre-curved shape: easy to reason about in pixels
    ctr::EstimatorWorkspace ws(robot, options);
    ctr::Snapshot s;
    s.reserve(ws.jointCapacity());
    const ctr::EstimateResult r = ctr::estimate(robot, q, w, ws);
    s.status = r.status;
    s.q = q;
    s.sequence = 0;
    ctr::copyBackbone(ws.backbone, s.estimate);
    return s;
}

}  // namespace

class TstBackboneView : public QObject {
    Q_OBJECT

private slots:
    void initTestCase();
    void cleanupTestCase();
    void noQt5LibraryMapped();
    void tubesInTheirColoursWhereTheBackboneProjects();
    void widgetFramebufferShowsTheTubes();
    void truthOverlayChangesPixels();
    void comparisonOverlayInItsColour();
    void overlayScreenshot();
    void resizeThenRenderAgain();
    void renderImageAtFullHd();
    void cameraKeysAndMouse();
    void reparentToAnotherWindow();
    void liveLoopFrameRate();
    void imageViewRepaintsWithoutRendering();

private:
    /// Empty if every pixel of tube `tube`'s colour lies on the projection of the arc lengths
    /// the tube occupies and the arc is covered with it; otherwise what went wrong.
    QString checkTubePlacement(const QImage& image, int tube, int minPixels);
    QOpenGLWidget* glWidget() const { return m_view->findChild<QOpenGLWidget*>(); }
    /// The widget the live view draws in (a QOpenGLWidget or the image widget).
    QWidget* surface() const { return m_view->findChild<QWidget*>("backboneViewSurface"); }
    /// What the surface shows now, device pixels.
    QImage grabSurface() const {
        if (QOpenGLWidget* gl = glWidget())
            return gl->grabFramebuffer().convertToFormat(QImage::Format_RGB32);
        return surface()->grab().toImage().convertToFormat(QImage::Format_RGB32);
    }
    void settle();

    ctr::Robot m_robot;
    ctr::Configuration m_q;
    ctr::Snapshot m_snapshot;
    std::unique_ptr<QWidget> m_window;
    BackboneView* m_view = nullptr;
};

void TstBackboneView::initTestCase() {
    if (QGuiApplication::platformName() == QLatin1String("offscreen"))
        QSKIP("the offscreen platform has no OpenGL: run under xvfb-run with QT_QPA_PLATFORM=xcb");
    QVERIFY2(BackboneView::openGLAvailable(), "no OpenGL 3.2 core context on this display");
    QDir().mkpath(kOutDir);

    m_robot = ctr::loadRobotFile(CTRSENSE_SOURCE_DIR "/resources/robots/robot-paper-two-tube.json");
    QCOMPARE(m_robot.tubeCount(), 2);
    m_q = ctr::Configuration::home(2);
    m_snapshot = makeSnapshot(m_robot, m_q, ctr::Wrench{});
    QCOMPARE(m_snapshot.status, ctr::EstimateStatus::Ok);
    QVERIFY(m_snapshot.estimate.count > 100);

    m_window = std::make_unique<QWidget>();
    auto* layout = new QVBoxLayout(m_window.get());
    layout->setContentsMargins(0, 0, 0, 0);
    m_view = new BackboneView(m_window.get());
    layout->addWidget(m_view);
    m_window->resize(800, 600);
    m_window->show();
    QVERIFY(QTest::qWaitForWindowExposed(m_window.get()));
    QVERIFY(!m_view->isPlaceholder());
    // ctest runs this twice, once per way of presenting the view (tests/render/CMakeLists.txt).
    const QByteArray forced = qgetenv("CTRSENSE_3D_PRESENTATION");
    qInfo("OpenGL renderer: %s; presentation: %s", qPrintable(BackboneView::openGLRenderer()),
          m_view->presentation() == BackboneView::Presentation::Image ? "image" : "OpenGL widget");
    if (forced == "gl") QCOMPARE(m_view->presentation(), BackboneView::Presentation::OpenGLWidget);
    if (forced == "image") QCOMPARE(m_view->presentation(), BackboneView::Presentation::Image);
    QVERIFY(surface());
    // Only the OpenGL-widget way puts a QOpenGLWidget in the window (and with it, OpenGL
    // composition of the whole window).
    QCOMPARE(glWidget() != nullptr,
             m_view->presentation() == BackboneView::Presentation::OpenGLWidget);

    m_view->setRobot(m_robot);
    m_view->showSnapshot(m_snapshot);
    m_view->setCameraPreset(BackboneView::CameraPreset::Front);
    settle();
    QVERIFY(!m_view->isPlaceholder());  // the context Qt made is good enough for VTK
}

void TstBackboneView::cleanupTestCase() {
    m_window.reset();
}

void TstBackboneView::settle() {
    QSignalSpy frames(m_view, &BackboneView::frameRendered);
    QVERIFY(QTest::qWaitFor([&] { return !frames.isEmpty(); }, 3000));
}

void TstBackboneView::noQt5LibraryMapped() {
    QFile maps(QStringLiteral("/proc/self/maps"));
    QVERIFY(maps.open(QIODevice::ReadOnly));
    const QByteArray text = maps.readAll();
    QVERIFY2(!text.contains("libQt5"), "a Qt 5 library is mapped (Debian's VTK Qt module?)");
    QVERIFY(text.contains("libQt6OpenGLWidgets"));
    QVERIFY(text.contains("libvtkRenderingOpenGL2"));
}

QString TstBackboneView::checkTubePlacement(const QImage& image, int tube, int minPixels) {
    const ctr::Backbone& b = m_snapshot.estimate;
    const double sTip = b.s[b.count - 1];
    const double outerEnd = m_q.beta[1] + m_robot.tubes[1].length();
    // Tube 1 (outer) covers [0, its end]; tube 0 shows beyond it (inside it, it is hidden).
    const double s0 = tube == 1 ? 0.0 : outerEnd - 0.003;
    const double s1 = tube == 1 ? outerEnd : sTip;
    QVector<QPointF> arc;
    QVector<QPointF> samples;
    for (int k = 0; k < b.count; ++k) {
        if (b.s[k] < s0 || b.s[k] > s1) continue;
        const QPointF p = m_view->projectWorldPoint(ctr::worldPose(m_robot, b, k).p, image.size());
        arc.push_back(p);
        if (b.s[k] > s0 + 0.006 && b.s[k] < s1 - 0.003 && k % 4 == 0) samples.push_back(p);
    }
    if (arc.size() < 2) return QStringLiteral("no arc");
    // Pixels per metre at the robot: in the front view world x runs along the image rows.
    const ctr::Vec3 p0 = ctr::worldPose(m_robot, b, b.count / 2).p;
    const QPointF a = m_view->projectWorldPoint(p0, image.size());
    const QPointF c = m_view->projectWorldPoint(p0 + ctr::Vec3(0.01, 0, 0), image.size());
    const double pxPerM = std::hypot(c.x() - a.x(), c.y() - a.y()) / 0.01;
    const double tolerance = 0.5 * m_robot.tubes[tube].outerDiameter * pxPerM + 4.0;

    const QVector<QPoint> px = pixelsOf(image, BackboneView::tubeColor(tube));
    if (px.size() < minPixels)
        return QStringLiteral("tube %1: %2 pixels of its colour, expected >= %3")
            .arg(tube)
            .arg(px.size())
            .arg(minPixels);
    int off = 0;
    for (const QPoint& p : px)
        if (distanceToPolyline(QPointF(p) + QPointF(0.5, 0.5), arc) > tolerance) ++off;
    if (off > px.size() / 100)
        return QStringLiteral("tube %1: %2 of %3 pixels off its arc (tolerance %4 px)")
            .arg(tube)
            .arg(off)
            .arg(px.size())
            .arg(tolerance);
    int covered = 0;
    for (const QPointF& s : samples) {
        for (const QPoint& p : px) {
            if (std::hypot(p.x() + 0.5 - s.x(), p.y() + 0.5 - s.y()) <= tolerance) {
                ++covered;
                break;
            }
        }
    }
    if (covered < 0.9 * double(samples.size()))
        return QStringLiteral("tube %1: only %2 of %3 arc samples have its colour nearby")
            .arg(tube)
            .arg(covered)
            .arg(samples.size());
    return {};
}

void TstBackboneView::tubesInTheirColoursWhereTheBackboneProjects() {
    m_view->showSnapshot(m_snapshot);
    m_view->setCameraPreset(BackboneView::CameraPreset::Front);
    const QImage image = m_view->renderImage(QSize(800, 600));
    QCOMPARE(image.size(), QSize(800, 600));
    image.save(kOutDir + "/backbone_view_front.png");
    for (int tube : {0, 1}) {
        const QString error = checkTubePlacement(image, tube, 300);
        QVERIFY2(error.isEmpty(), qPrintable(error));
    }
    // Base at the bottom, tip above it and to the right (alpha = 0 bends toward +x, up is +z).
    const ctr::Backbone& b = m_snapshot.estimate;
    const QPointF base = m_view->projectWorldPoint(m_robot.X_WB.p, image.size());
    const QPointF tip =
        m_view->projectWorldPoint(ctr::worldPose(m_robot, b, b.count - 1).p, image.size());
    QVERIFY(tip.y() < base.y() - 200);
    QVERIFY(tip.x() > base.x() + 50);
    QVERIFY(base.y() < image.height() && tip.y() > 0 && tip.x() < image.width());
}

void TstBackboneView::widgetFramebufferShowsTheTubes() {
    QWidget* w = surface();
    QVERIFY(w);
    const QImage fb = grabSurface();
    const qreal dpr = w->devicePixelRatioF();
    QCOMPARE(fb.size(), (QSizeF(w->size()) * dpr).toSize());
    fb.save(kOutDir + "/backbone_view_widget.png");
    for (int tube : {0, 1}) {
        const QString error = checkTubePlacement(fb, tube, 300);
        QVERIFY2(error.isEmpty(), qPrintable(error));
    }
}

void TstBackboneView::truthOverlayChangesPixels() {
    // Truth: the same robot under a 0.1 N tip force toward -x (base frame), estimated alike.
    const ctr::Backbone& b = m_snapshot.estimate;
    const ctr::Vec3 pTip = b.p_B[b.count - 1];
    ctr::Wrench w;
    w.force = ctr::Vec3(-0.1, 0, 0);
    w.moment = pTip.cross(w.force);
    const ctr::Snapshot loaded = makeSnapshot(m_robot, m_q, w);
    QCOMPARE(loaded.status, ctr::EstimateStatus::Ok);
    ctr::Snapshot s = m_snapshot;
    ctr::copyBackbone(loaded.estimate, s.truth);
    QVERIFY(s.truth.count > 100);
    QVERIFY((s.truth.p_B[s.truth.count - 1] - pTip).norm() > 0.01);  // visibly different

    m_view->showSnapshot(s);
    m_view->setCameraPreset(BackboneView::CameraPreset::Front);
    m_view->setOverlayVisible(BackboneView::Overlay::Truth, true);
    const QImage with = m_view->renderImage(QSize(800, 600));
    m_view->setOverlayVisible(BackboneView::Overlay::Truth, false);
    QVERIFY(!m_view->overlayVisible(BackboneView::Overlay::Truth));
    const QImage without = m_view->renderImage(QSize(800, 600));
    m_view->setOverlayVisible(BackboneView::Overlay::Truth, true);
    const QImage again = m_view->renderImage(QSize(800, 600));
    with.save(kOutDir + "/backbone_view_truth.png");
    const int changed = differingPixels(with, without);
    qInfo("truth overlay changes %d pixels", changed);
    QVERIFY2(changed > 200, qPrintable(QString::number(changed)));
    QVERIFY(differingPixels(with, again) < 10);  // the same scene renders the same
    m_view->showSnapshot(m_snapshot);
}

void TstBackboneView::comparisonOverlayInItsColour() {
    // A second estimate of the same sample (a re-estimated set): the shape under a 0.1 N tip
    // force toward -x, drawn as a magenta line where it projects, with its label in the legend.
    const ctr::Backbone& b = m_snapshot.estimate;
    ctr::Wrench w;
    w.force = ctr::Vec3(-0.1, 0, 0);
    w.moment = b.p_B[b.count - 1].cross(w.force);
    const ctr::Snapshot other = makeSnapshot(m_robot, m_q, w);
    QCOMPARE(other.status, ctr::EstimateStatus::Ok);
    const QColor magenta = BackboneView::overlayColor(BackboneView::Overlay::Comparison);
    m_view->showSnapshot(m_snapshot);
    m_view->setCameraPreset(BackboneView::CameraPreset::Front);
    const QSize size(800, 600);
    const qsizetype before = pixelsOf(m_view->renderImage(size), magenta).size();
    m_view->showComparison(other.estimate, QStringLiteral("zero-phase"));
    QVERIFY(m_view->hasComparison());
    m_view->showSnapshot(m_snapshot);  // a new frame keeps the comparison until it is replaced
    QVERIFY(m_view->hasComparison());
    const QImage with = m_view->renderImage(size);
    with.save(kOutDir + "/backbone_view_comparison.png");
    const QVector<QPoint> px = pixelsOf(with, magenta);
    qInfo("comparison overlay: %lld magenta pixels (%lld before)", static_cast<long long>(px.size()), static_cast<long long>(before));
    QCOMPARE(before, qsizetype{0});
    QVERIFY2(px.size() > 150, qPrintable(QString::number(px.size())));
    // Where the camera puts the comparison's joints (legend text excluded: the top 12 %).
    QVector<QPointF> line;
    for (int k = 0; k < other.estimate.count; ++k)
        line.push_back(m_view->projectWorldPoint(ctr::worldPose(m_robot, other.estimate, k).p, size));
    int onLine = 0, body = 0, legend = 0;
    for (const QPoint& p : px) {
        if (p.y() < size.height() * 0.12 && p.x() > size.width() * 0.6) {
            ++legend;
            continue;
        }
        ++body;
        if (distanceToPolyline(QPointF(p), line) <= 4.0) ++onLine;
    }
    QVERIFY2(onLine >= 0.95 * body, qPrintable(QStringLiteral("%1 of %2 on the line").arg(onLine).arg(body)));
    QVERIFY2(legend > 20, qPrintable(QString::number(legend)));  // "--- zero-phase", top right
    // Its overlay switch hides it; clearComparison removes it.
    m_view->setOverlayVisible(BackboneView::Overlay::Comparison, false);
    QCOMPARE(pixelsOf(m_view->renderImage(size), magenta).size(), qsizetype{0});
    m_view->setOverlayVisible(BackboneView::Overlay::Comparison, true);
    m_view->clearComparison();
    QVERIFY(!m_view->hasComparison());
    QCOMPARE(pixelsOf(m_view->renderImage(size), magenta).size(), qsizetype{0});
}

void TstBackboneView::overlayScreenshot() {
    // Everything at once, for a person to look at (saved next to the test's build files).
    ctr::Snapshot s = m_snapshot;
    ctr::Configuration q = m_q;
    q.alpha[1] = 0.8;
    q.beta[0] = -0.03;  // beta_1 <= beta_2 <= 0: the inner tube starts behind the outer one
    q.beta[1] = -0.02;
    const ctr::Snapshot est = makeSnapshot(m_robot, q, ctr::Wrench{});
    QCOMPARE(est.status, ctr::EstimateStatus::Ok);
    ctr::Wrench w;
    w.force = ctr::Vec3(0, -0.08, 0);
    w.moment = est.estimate.p_B[est.estimate.count - 1].cross(w.force);
    const ctr::Snapshot truth = makeSnapshot(m_robot, q, w);
    ctr::Wrench w2 = w;
    w2.force *= 0.7;
    w2.moment *= 0.7;
    const ctr::Snapshot coss = makeSnapshot(m_robot, q, w2);
    s.q = q;
    ctr::copyBackbone(est.estimate, s.estimate);
    ctr::copyBackbone(truth.estimate, s.truth);
    ctr::copyBackbone(coss.estimate, s.cosserat);
    s.model = ctr::EstimatorModel::Both;
    const ctr::Backbone& t = s.truth;
    s.markers.count = 15;
    for (int m = 0; m < s.markers.count; ++m) {
        const int k = std::max(0, t.count - 1 - m * 12);
        s.markers.p_W[m] =
            ctr::worldPose(m_robot, t, k).p + ctr::Vec3(0.0002, -0.0002, 0.0001) * (m % 3);
    }
    s.markers.p_W[4] = ctr::Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
    s.t = 12.5;
    m_view->showSnapshot(s);
    m_view->setCameraPreset(BackboneView::CameraPreset::Iso);
    const QImage iso = m_view->renderImage(QSize(1280, 800));
    QCOMPARE(iso.size(), QSize(1280, 800));
    iso.save(kOutDir + "/backbone_view_overlays_iso.png");
    QVERIFY(pixelsOf(iso, BackboneView::tubeColor(0)).size() > 300);
    QVERIFY(pixelsOf(iso, BackboneView::overlayColor(BackboneView::Overlay::Cosserat)).size() > 50);
    m_view->setCameraPreset(BackboneView::CameraPreset::Top);
    m_view->renderImage(QSize(800, 600)).save(kOutDir + "/backbone_view_overlays_top.png");
    m_view->setCameraPreset(BackboneView::CameraPreset::Side);
    m_view->renderImage(QSize(800, 600)).save(kOutDir + "/backbone_view_overlays_side.png");
    m_view->showSnapshot(m_snapshot);
    m_view->setCameraPreset(BackboneView::CameraPreset::Front);
}

void TstBackboneView::resizeThenRenderAgain() {
    QWidget* gl = surface();
    m_window->resize(400, 300);
    QTRY_COMPARE(gl->size(), QSize(400, 300));
    m_view->resetView();
    settle();
    const QImage fb = grabSurface();
    QCOMPARE(fb.size(), (QSizeF(400, 300) * gl->devicePixelRatioF()).toSize());
    fb.save(kOutDir + "/backbone_view_widget_400x300.png");
    QVERIFY(pixelsOf(fb, BackboneView::tubeColor(0)).size() > 50);
    QVERIFY(pixelsOf(fb, BackboneView::tubeColor(1)).size() > 50);
    // The offscreen image does not depend on the widget's size.
    QCOMPARE(m_view->renderImage(QSize(800, 600)).size(), QSize(800, 600));
    m_window->resize(800, 600);
    QTRY_COMPARE(gl->size(), QSize(800, 600));
    m_view->resetView();
}

void TstBackboneView::renderImageAtFullHd() {
    m_view->setCameraPreset(BackboneView::CameraPreset::Iso);
    const QImage image = m_view->renderImage(QSize(1920, 1080));
    QCOMPARE(image.size(), QSize(1920, 1080));
    image.save(kOutDir + "/backbone_view_iso_1920x1080.png");
    QVERIFY(pixelsOf(image, BackboneView::tubeColor(0)).size() > 1000);
    QVERIFY(pixelsOf(image, BackboneView::tubeColor(1)).size() > 1000);
    m_view->setCameraPreset(BackboneView::CameraPreset::Front);
}

void TstBackboneView::cameraKeysAndMouse() {
    QWidget* gl = surface();
    gl->setFocus();
    QTest::keyClick(gl, Qt::Key_4);
    QCOMPARE(m_view->cameraPreset(), BackboneView::CameraPreset::Top);
    QTest::keyClick(gl, Qt::Key_3);
    QCOMPARE(m_view->cameraPreset(), BackboneView::CameraPreset::Side);
    QTest::keyClick(gl, Qt::Key_1);
    QCOMPARE(m_view->cameraPreset(), BackboneView::CameraPreset::Iso);
    QTest::keyClick(gl, Qt::Key_2);
    QCOMPARE(m_view->cameraPreset(), BackboneView::CameraPreset::Front);

    const ctr::Backbone& b = m_snapshot.estimate;
    const ctr::Vec3 tip = ctr::worldPose(m_robot, b, b.count - 1).p;
    const QSize size(800, 600);
    const QPointF before = m_view->projectWorldPoint(tip, size);

    // Left drag rotates the camera (the trackball style, fed from Qt events).
    auto send = [gl](QEvent::Type type, QPointF pos, Qt::MouseButton button,
                     Qt::MouseButtons buttons) {
        QMouseEvent e(type, pos, gl->mapToGlobal(pos), button, buttons, Qt::NoModifier);
        QCoreApplication::sendEvent(gl, &e);
    };
    send(QEvent::MouseButtonPress, {400, 300}, Qt::LeftButton, Qt::LeftButton);
    for (int i = 1; i <= 10; ++i)
        send(QEvent::MouseMove, {400.0 + 15 * i, 300}, Qt::NoButton, Qt::LeftButton);
    send(QEvent::MouseButtonRelease, {550, 300}, Qt::LeftButton, Qt::NoButton);
    const QPointF rotated = m_view->projectWorldPoint(tip, size);
    QVERIFY2(std::hypot(rotated.x() - before.x(), rotated.y() - before.y()) > 20,
             "dragging did not move the camera");

    // R fits again from the preset's direction: back where it was.
    QTest::keyClick(gl, Qt::Key_R);
    const QPointF reset = m_view->projectWorldPoint(tip, size);
    QVERIFY(std::hypot(reset.x() - before.x(), reset.y() - before.y()) < 1.0);

    // The wheel zooms: points move away from the image centre.
    const QPointF centre(400, 300);
    QWheelEvent wheel(centre, gl->mapToGlobal(centre), QPoint(), QPoint(0, 120), Qt::NoButton,
                      Qt::NoModifier, Qt::NoScrollPhase, false);
    QCoreApplication::sendEvent(gl, &wheel);
    const QPointF zoomed = m_view->projectWorldPoint(tip, size);
    QVERIFY(std::hypot(zoomed.x() - 400, zoomed.y() - 300) >
            std::hypot(reset.x() - 400, reset.y() - 300) + 5);

    // Panning: the scene follows the pointer. In the front view the robot lies in the plane of
    // the focal point (x-z, looking along +y), so a point on it moves with the pointer, pixel
    // for pixel, up to perspective: shift+left drag 150 px right, middle drag 100 px down.
    m_view->resetView();
    QCOMPARE(gl->size(), size);  // the projection below is for the surface's own size
    auto drag = [&](Qt::MouseButton button, Qt::KeyboardModifiers mods, QPointF delta) {
        const QPointF from(400, 300);
        auto sendMod = [&](QEvent::Type type, QPointF pos, Qt::MouseButton btn,
                           Qt::MouseButtons btns) {
            QMouseEvent e(type, pos, gl->mapToGlobal(pos), btn, btns, mods);
            QCoreApplication::sendEvent(gl, &e);
        };
        sendMod(QEvent::MouseButtonPress, from, button, button);
        for (int i = 1; i <= 10; ++i)
            sendMod(QEvent::MouseMove, from + delta * (i / 10.0), Qt::NoButton, button);
        sendMod(QEvent::MouseButtonRelease, from + delta, button, Qt::NoButton);
    };
    const QPointF p0 = m_view->projectWorldPoint(tip, size);
    drag(Qt::LeftButton, Qt::ShiftModifier, QPointF(150, 0));
    const QPointF p1 = m_view->projectWorldPoint(tip, size);
    qInfo("shift+left drag 150 px right: the tip moved (%.1f, %.1f) px", p1.x() - p0.x(),
          p1.y() - p0.y());
    QVERIFY2(std::abs(p1.x() - p0.x() - 150) < 30 && std::abs(p1.y() - p0.y()) < 5,
             "shift+left drag did not pan with the pointer");
    drag(Qt::MiddleButton, Qt::NoModifier, QPointF(0, 100));
    const QPointF p2 = m_view->projectWorldPoint(tip, size);
    qInfo("middle drag 100 px down: the tip moved (%.1f, %.1f) px", p2.x() - p1.x(),
          p2.y() - p1.y());
    QVERIFY2(std::abs(p2.y() - p1.y() - 100) < 20 && std::abs(p2.x() - p1.x()) < 5,
             "middle drag did not pan with the pointer");
    m_view->resetView();
}

void TstBackboneView::reparentToAnotherWindow() {
    // Docking the view into another top-level window gives the GL widget a new context: VTK
    // must let go of the old one's objects and set up again on the new one.
    QWidget other;
    auto* layout = new QVBoxLayout(&other);
    layout->setContentsMargins(0, 0, 0, 0);
    other.resize(640, 480);
    layout->addWidget(m_view);
    other.show();
    QVERIFY(QTest::qWaitForWindowExposed(&other));
    m_view->resetView();
    settle();
    QVERIFY(!m_view->isPlaceholder());
    const QImage there = grabSurface();
    QVERIFY(pixelsOf(there, BackboneView::tubeColor(0)).size() > 100);
    QVERIFY(pixelsOf(there, BackboneView::tubeColor(1)).size() > 100);

    m_window->layout()->addWidget(m_view);
    other.hide();
    QTRY_COMPARE(surface()->size(), QSize(800, 600));
    m_view->resetView();
    settle();
    const QImage back = grabSurface();
    QVERIFY(pixelsOf(back, BackboneView::tubeColor(0)).size() > 300);
    QVERIFY(pixelsOf(back, BackboneView::tubeColor(1)).size() > 300);
}

void TstBackboneView::imageViewRepaintsWithoutRendering() {
    if (m_view->presentation() != BackboneView::Presentation::Image)
        QSKIP("the image presentation's frame cache (a QOpenGLWidget caches its own framebuffer)");
    m_view->showSnapshot(m_snapshot);
    settle();
    const QImage before = grabSurface();
    // A repaint with nothing changed (the view exposed again): the last frame, no VTK render.
    QSignalSpy frames(m_view, &BackboneView::frameRendered);
    surface()->repaint();
    const QImage again = grabSurface();
    QCOMPARE(frames.size(), 0);
    QCOMPARE(differingPixels(before, again), 0);
    // A change renders a new frame.
    m_view->setCameraPreset(BackboneView::CameraPreset::Top);
    QVERIFY(QTest::qWaitFor([&] { return !frames.isEmpty(); }, 3000));
    QVERIFY(differingPixels(before, grabSurface()) > 100);
    m_view->setCameraPreset(BackboneView::CameraPreset::Front);
    settle();
}

void TstBackboneView::liveLoopFrameRate() {
    // showSnapshot + an on-screen frame, a few hundred times, the outer tube turning: what the
    // GUI's 60 Hz timer asks for. Reported, not asserted (Xvfb + llvmpipe vary by machine).
    ctr::EstimatorOptions options;
    options.gravity = false;
    ctr::EstimatorWorkspace ws(m_robot, options);
    ctr::Snapshot s;
    s.reserve(ws.jointCapacity());
    ctr::Configuration q = m_q;
    m_view->setCameraPreset(BackboneView::CameraPreset::Iso);
    settle();

    QSignalSpy frames(m_view, &BackboneView::frameRendered);
    constexpr int kFrames = 300;
    QElapsedTimer timer;
    timer.start();
    int missed = 0;
    for (int i = 0; i < kFrames; ++i) {
        q.alpha[1] = 2.0 * M_PI * i / kFrames;
        const ctr::EstimateResult r = ctr::estimate(m_robot, q, ctr::Wrench{}, ws);
        QVERIFY(r.ok());
        s.q = q;
        ctr::copyBackbone(ws.backbone, s.estimate);
        m_view->showSnapshot(s);
        const qsizetype before = frames.size();
        QEventLoop loop;
        QTimer::singleShot(2000, &loop, &QEventLoop::quit);
        connect(m_view, &BackboneView::frameRendered, &loop, &QEventLoop::quit);
        if (frames.size() == before) loop.exec();
        if (frames.size() == before) ++missed;
    }
    const double seconds = static_cast<double>(timer.nsecsElapsed()) * 1e-9;
    double vtkMs = 0;
    for (const QList<QVariant>& f : frames) vtkMs += f.at(0).toDouble();
    const QWidget* gl = surface();
    qInfo("live loop: %d frames at %dx%d in %.2f s = %.1f fps; VTK render %.2f ms/frame mean",
          int(frames.size()), gl->width(), gl->height(), seconds, double(frames.size()) / seconds,
          frames.isEmpty() ? 0.0 : vtkMs / double(frames.size()));
    QCOMPARE(missed, 0);
    m_view->showSnapshot(m_snapshot);
}

int main(int argc, char** argv) {
    // Before the QApplication: the window composing the GL widget shares its context.
    BackboneView::setDefaultSurfaceFormat();
    QApplication app(argc, argv);
    TstBackboneView test;
    return QTest::qExec(&test, argc, argv);
}

#include "tst_backbone_view.moc"
