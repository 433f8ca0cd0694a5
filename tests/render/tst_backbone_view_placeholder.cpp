// BackboneView without OpenGL: on Qt's offscreen platform (ctest label ui) the view must show
// its placeholder and every method must stay safe to call: VTK crashes if it renders without a
// context (shared/spec/VTK-IN-QT6.md, step 8).

#include <QApplication>
#include <QLabel>
#include <QOpenGLWidget>
#include <QSignalSpy>
#include <QtTest>

#include "qtest_ctr.h"  // QCOMPARE on ctrsense enums prints names (the toString trap)
#include <cmath>
#include <limits>

#include "ctr/configuration.h"
#include "ctr/estimator.h"
#include "ctr/robot.h"
#include "ctr/snapshot.h"
#include "view3d/backbone_view.h"

using ctr::ui::BackboneView;
Q_DECLARE_METATYPE(BackboneView::Overlay)
Q_DECLARE_METATYPE(BackboneView::CameraPreset)

class TstBackboneViewPlaceholder : public QObject {
    Q_OBJECT

private slots:
    void initTestCase();
    void offscreenShowsThePlaceholder();
    void everyMethodIsSafe();
    void overlayToggles_data();
    void overlayToggles();
    void cameraPresets_data();
    void cameraPresets();
    void frontViewGeometryWithoutOpenGL();
    void tubeColoursAreDistinct();
    void emptyAndInconsistentSnapshots();

private:
    ctr::Snapshot fullSnapshot() const;

    ctr::Robot m_robot;
};

void TstBackboneViewPlaceholder::initTestCase() {
    QCOMPARE(QGuiApplication::platformName(), QStringLiteral("offscreen"));
    m_robot = ctr::loadRobotFile(CTRSENSE_SOURCE_DIR "/resources/robots/robot-paper-two-tube.json");
}

ctr::Snapshot TstBackboneViewPlaceholder::fullSnapshot() const {
    ctr::EstimatorWorkspace ws(m_robot, {});
    ctr::Snapshot s;
    s.reserve(ws.jointCapacity());
    s.q = ctr::Configuration::home(m_robot.tubeCount());
    const ctr::EstimateResult r = ctr::estimate(m_robot, s.q, ctr::Wrench{}, ws);
    s.status = r.status;
    ctr::copyBackbone(ws.backbone, s.estimate);
    ctr::copyBackbone(ws.backbone, s.cosserat);
    ctr::copyBackbone(ws.backbone, s.truth);
    s.model = ctr::EstimatorModel::Both;
    s.markers.count = 3;
    s.markers.p_W[0] = ctr::Vec3(0.01, 0, 0.2);
    s.markers.p_W[1] = ctr::Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
    s.markers.p_W[2] = ctr::Vec3(0.05, 0.001, 0.3);
    return s;
}

void TstBackboneViewPlaceholder::offscreenShowsThePlaceholder() {
    QVERIFY(!BackboneView::openGLAvailable());
    BackboneView view;
    QVERIFY(view.isPlaceholder());
    QVERIFY(!view.findChild<QOpenGLWidget*>());  // no GL widget, so nothing can call Render()
    auto* label = view.findChild<QLabel*>();
    QVERIFY(label);
    QVERIFY(label->text().contains(QStringLiteral("3D view unavailable (no OpenGL)")));
    QVERIFY(label->text().contains(QStringLiteral("offscreen")));  // says why
}

void TstBackboneViewPlaceholder::everyMethodIsSafe() {
    QWidget window;
    auto* view = new BackboneView(&window);
    QSignalSpy frames(view, &BackboneView::frameRendered);
    window.resize(640, 480);
    window.show();
    view->setRobot(m_robot);
    const ctr::Snapshot s = fullSnapshot();
    for (int i = 0; i < 5; ++i) view->showSnapshot(s);
    for (int o = 0; o < 8; ++o) {
        view->setOverlayVisible(static_cast<BackboneView::Overlay>(o), false);
        view->setOverlayVisible(static_cast<BackboneView::Overlay>(o), true);
    }
    view->setCameraPreset(BackboneView::CameraPreset::Top);
    view->resetView();
    view->setAntiAliasing(true);
    QVERIFY(view->antiAliasing());
    view->setFocus();
    QTest::keyClick(view, Qt::Key_2);
    QCOMPARE(view->cameraPreset(), BackboneView::CameraPreset::Front);
    QTest::keyClick(view, Qt::Key_R);
    QTest::mouseClick(view, Qt::LeftButton);
    QVERIFY(view->renderImage(QSize(640, 480)).isNull());
    QVERIFY(view->renderImage(QSize(1920, 1080)).isNull());
    QVERIFY(view->renderImage(QSize()).isNull());
    window.resize(320, 200);
    QCoreApplication::processEvents();
    view->setRobot(ctr::Robot{});  // no tubes at all
    view->showSnapshot(s);
    view->setRobot(m_robot);
    QCOMPARE(frames.size(), 0);
}

void TstBackboneViewPlaceholder::overlayToggles_data() {
    QTest::addColumn<BackboneView::Overlay>("overlay");
    QTest::newRow("cosserat") << BackboneView::Overlay::Cosserat;
    QTest::newRow("truth") << BackboneView::Overlay::Truth;
    QTest::newRow("markers") << BackboneView::Overlay::Markers;
    QTest::newRow("tip frame") << BackboneView::Overlay::TipFrame;
    QTest::newRow("base frame") << BackboneView::Overlay::BaseFrame;
    QTest::newRow("grid") << BackboneView::Overlay::Grid;
    QTest::newRow("gravity") << BackboneView::Overlay::Gravity;
    QTest::newRow("comparison") << BackboneView::Overlay::Comparison;
}

void TstBackboneViewPlaceholder::overlayToggles() {
    QFETCH(BackboneView::Overlay, overlay);
    BackboneView view;
    QVERIFY(view.overlayVisible(overlay));  // everything on by default
    view.setOverlayVisible(overlay, false);
    QVERIFY(!view.overlayVisible(overlay));
    for (int o = 0; o < 8; ++o) {
        const auto other = static_cast<BackboneView::Overlay>(o);
        if (other != overlay) QVERIFY(view.overlayVisible(other));
    }
    view.setOverlayVisible(overlay, true);
    QVERIFY(view.overlayVisible(overlay));
}

void TstBackboneViewPlaceholder::cameraPresets_data() {
    QTest::addColumn<BackboneView::CameraPreset>("preset");
    QTest::addColumn<int>("key");
    QTest::newRow("iso") << BackboneView::CameraPreset::Iso << int(Qt::Key_1);
    QTest::newRow("front") << BackboneView::CameraPreset::Front << int(Qt::Key_2);
    QTest::newRow("side") << BackboneView::CameraPreset::Side << int(Qt::Key_3);
    QTest::newRow("top") << BackboneView::CameraPreset::Top << int(Qt::Key_4);
}

void TstBackboneViewPlaceholder::cameraPresets() {
    QFETCH(BackboneView::CameraPreset, preset);
    QFETCH(int, key);
    BackboneView view;
    view.setRobot(m_robot);
    view.showSnapshot(fullSnapshot());
    view.setCameraPreset(preset == BackboneView::CameraPreset::Top
                             ? BackboneView::CameraPreset::Iso
                             : BackboneView::CameraPreset::Top);
    QTest::keyClick(&view, static_cast<Qt::Key>(key));
    QCOMPARE(view.cameraPreset(), preset);
    // Whatever the direction, the fitted robot is in the picture: base and tip project inside.
    const ctr::Snapshot s = fullSnapshot();
    const QSize size(800, 600);
    for (const ctr::Vec3& p :
         {m_robot.X_WB.p, ctr::worldPose(m_robot, s.estimate, s.estimate.count - 1).p}) {
        const QPointF px = view.projectWorldPoint(p, size);
        QVERIFY(std::isfinite(px.x()) && std::isfinite(px.y()));
        QVERIFY(px.x() >= 0 && px.x() <= size.width());
        QVERIFY(px.y() >= 0 && px.y() <= size.height());
    }
}

void TstBackboneViewPlaceholder::frontViewGeometryWithoutOpenGL() {
    // The camera is plain geometry: Front looks along +y_W with z up, so the robot (along +z,
    // bending toward +x at alpha = 0) rises from the base and leans right.
    BackboneView view;
    view.setRobot(m_robot);
    const ctr::Snapshot s = fullSnapshot();
    view.showSnapshot(s);
    view.setCameraPreset(BackboneView::CameraPreset::Front);
    const QSize size(800, 600);
    const QPointF base = view.projectWorldPoint(m_robot.X_WB.p, size);
    const QPointF tip =
        view.projectWorldPoint(ctr::worldPose(m_robot, s.estimate, s.estimate.count - 1).p, size);
    QVERIFY(tip.y() < base.y() - 200);
    QVERIFY(tip.x() > base.x() + 50);
    // A point behind the camera has no pixel.
    const QPointF behind = view.projectWorldPoint(ctr::Vec3(0, -100, 0.15), size);
    QVERIFY(std::isnan(behind.x()));
}

void TstBackboneViewPlaceholder::tubeColoursAreDistinct() {
    // The palette's hues are far apart (legend and pixel tests rely on it) and away from the
    // Cosserat overlay's red and the comparison's magenta.
    float cosseratHue, comparisonHue, s, v;
    BackboneView::overlayColor(BackboneView::Overlay::Cosserat).getHsvF(&cosseratHue, &s, &v);
    BackboneView::overlayColor(BackboneView::Overlay::Comparison).getHsvF(&comparisonHue, &s, &v);
    const double dcc = std::abs(double(comparisonHue) - double(cosseratHue)) * 360;
    QVERIFY(std::min(dcc, 360 - dcc) >= 25);
    for (int i = 0; i < 8; ++i) {
        float hi, si, vi;
        BackboneView::tubeColor(i).getHsvF(&hi, &si, &vi);
        QVERIFY(si > 0.4);
        for (const float overlayHue : {cosseratHue, comparisonHue}) {
            const double dc = std::abs(double(hi) - double(overlayHue)) * 360;
            QVERIFY2(std::min(dc, 360 - dc) >= 25, qPrintable(QString::number(i)));
        }
        for (int j = 0; j < i; ++j) {
            float hj, sj, vj;
            BackboneView::tubeColor(j).getHsvF(&hj, &sj, &vj);
            double d = std::abs(double(hi) - double(hj)) * 360;
            QVERIFY2(std::min(d, 360 - d) >= 25, qPrintable(QStringLiteral("%1 %2").arg(i).arg(j)));
        }
    }
    QCOMPARE(BackboneView::tubeColor(8), BackboneView::tubeColor(0));
    QCOMPARE(BackboneView::tubeColor(-1), BackboneView::tubeColor(7));
}

void TstBackboneViewPlaceholder::emptyAndInconsistentSnapshots() {
    BackboneView view;
    view.showSnapshot(ctr::Snapshot{});  // before any robot
    view.setRobot(m_robot);
    view.showSnapshot(ctr::Snapshot{});
    ctr::Snapshot s = fullSnapshot();
    s.q.tubeCount = 1;  // fewer tubes than the robot: the others count as extended
    s.status = ctr::EstimateStatus::InvalidConfiguration;
    view.showSnapshot(s);
    s.estimate.count = 1;    // a single joint: nothing to draw
    s.markers.count = 1000;  // clamped to kMaxMarkers
    view.showSnapshot(s);
    s.q.beta[0] = -1.0;  // retracted far behind the base: the tube is absent
    view.showSnapshot(s);

    // Non-finite points (an absurd load) must neither hang the dash loop nor reach VTK.
    s = fullSnapshot();
    const double inf = std::numeric_limits<double>::infinity();
    const double nan = std::numeric_limits<double>::quiet_NaN();
    s.estimate.p_B[3] = ctr::Vec3(nan, 0, 0);
    s.cosserat.p_B[7] = ctr::Vec3(0, inf, 0);
    s.truth.p_B[5] = ctr::Vec3(inf, 0, 0);
    s.truth.p_B[9] = ctr::Vec3(0, 0, -inf);
    s.markers.p_W[0] = ctr::Vec3(inf, 0, 0);
    view.showSnapshot(s);
    const QPointF px = view.projectWorldPoint(m_robot.X_WB.p, QSize(800, 600));
    QVERIFY(std::isfinite(px.x()) && std::isfinite(px.y()));
    view.resetView();
    QVERIFY(view.isPlaceholder());
}

int main(int argc, char** argv) {
    BackboneView::setDefaultSurfaceFormat();
    QApplication app(argc, argv);
    TstBackboneViewPlaceholder test;
    return QTest::qExec(&test, argc, argv);
}

#include "tst_backbone_view_placeholder.moc"
