// The whole operator window under Xvfb (label render): it renders, the 3D view shows the
// backbone in the tube colours, and no Qt 5 library is mapped into the process.
#include <QDir>
#include <QFile>
#include <QImage>
#include <QtTest>

#include "image_hue.h"
#include "main_window.h"
#include "view3d/backbone_view.h"

using namespace ctr;
using namespace ctr::gui;

class TestAppRender : public QObject {
    Q_OBJECT
private slots:
    void initTestCase();
    void windowRendersTheBackbone();
    void noQt5Mapped();
};

void TestAppRender::initTestCase() {
    qputenv("CTRSENSE_PLUGIN_PATH", CTRSENSE_BINARY_DIR "/plugins");
}

using ctr::test::countHue;

void TestAppRender::windowRendersTheBackbone() {
    MainWindowOptions o;
    o.restoreSettings = false;
    o.settingsPath = QDir::tempPath() + "/tst_app_render.ini";
    o.realisticNoise = false;
    MainWindow w(o);
    w.resize(1400, 900);
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    QVERIFY2(!w.view()->isPlaceholder(), "no OpenGL under Xvfb: the 3D view is a placeholder");
    QTRY_VERIFY_WITH_TIMEOUT(w.frameCount() > 20, 30000);
    // The window as the operator sees it, and the 3D view rendered offscreen at a fixed size.
    const QImage window = w.grab().toImage();
    QVERIFY(!window.isNull());
    const QImage view = w.view()->renderImage(QSize(1200, 800));
    QCOMPARE(view.size(), QSize(1200, 800));
    window.save(QDir::tempPath() + "/tst_app_render_window.png");
    // The live view's part of the window, as it is on screen (either presentation).
    const qreal dpr = window.devicePixelRatio();
    const QRect viewRect(w.view()->mapTo(&w, QPoint(0, 0)) * dpr, w.view()->size() * dpr);
    const QImage onScreen = window.copy(viewRect);
    qInfo("3D view presented as %s, %dx%d px",
          w.view()->presentation() == ui::BackboneView::Presentation::Image ? "an image"
                                                                           : "an OpenGL widget",
          onScreen.width(), onScreen.height());
    for (int tube = 0; tube < w.robot().tubeCount(); ++tube) {
        const QColor c = ui::BackboneView::tubeColor(tube);
        const int inView = countHue(view, c);
        const int live = countHue(onScreen, c);
        qInfo("tube %d: %d pixels of its colour in the 3D view, %d on screen", tube + 1, inView,
              live);
        // A 2.8 / 5.1 mm tube 100-330 mm long fills hundreds of pixels at this size.
        QVERIFY2(inView > 200, qPrintable(QString("tube %1: %2 pixels").arg(tube + 1).arg(inView)));
        QVERIFY2(live > 100, qPrintable(QString("tube %1: %2 pixels on screen").arg(tube + 1).arg(live)));
    }
    QVERIFY(w.latestSnapshot().estimates > 0);
}

void TestAppRender::noQt5Mapped() {
    // Debian's VTK Qt module and OpenCV highgui are built for Qt 5: loading either into this Qt 6
    // process breaks it. After a full window with VTK has run, nothing of Qt 5 may be mapped.
    QFile maps("/proc/self/maps");
    QVERIFY(maps.open(QIODevice::ReadOnly));
    const QByteArray text = maps.readAll();
    QVERIFY(text.contains("libQt6Core"));
    QVERIFY2(!text.contains("libQt5"), "a libQt5 library is mapped into the process");
}

QTEST_MAIN(TestAppRender)
#include "tst_app_render.moc"
