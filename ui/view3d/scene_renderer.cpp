#include "view3d/scene_renderer.h"

#include <vtkCamera.h>
#include <vtkMath.h>
#include <vtkNew.h>

#include <QGuiApplication>
#include <QOffscreenSurface>
#include <QOpenGLContext>
#include <QOpenGLFunctions>
#include <QPainter>
#include <QScopeGuard>
#include <QSurfaceFormat>
#include <algorithm>
#include <cmath>

#include "view3d/backbone_scene.h"
#include "view3d/backbone_view.h"
#include "view3d/offscreen_renderer.h"

namespace ctr::ui {

namespace {

struct GlProbe {
    bool ok = false;
    QString reason;
    QString renderer;  ///< GL_RENDERER
    int maxSize = 0;   ///< min(GL_MAX_RENDERBUFFER_SIZE, GL_MAX_VIEWPORT_DIMS)
};

GlProbe probeOpenGL() {
    if (!qGuiApp) return {false, QObject::tr("No QGuiApplication."), {}, 0};
    const QString platform = QGuiApplication::platformName();
    // Qt's offscreen platform has no OpenGL here, and VTK crashes rendering without a context:
    // decide by name before trying anything (VTK-IN-QT6.md step 8).
    if (platform == QLatin1String("offscreen") || platform == QLatin1String("minimal"))
        return {false, QObject::tr("Qt platform \"%1\" has no OpenGL.").arg(platform), {}, 0};
    QOpenGLContext context;
    context.setFormat(BackboneView::surfaceFormat());
    if (!context.create())
        return {false, QObject::tr("Could not create an OpenGL 3.2 core context."), {}, 0};
    const QSurfaceFormat f = context.format();
    if (f.version() < qMakePair(3, 2))
        return {false, QObject::tr("OpenGL %1.%2 is older than the 3.2 that VTK needs.")
                           .arg(f.majorVersion())
                           .arg(f.minorVersion()),
                {}, 0};
    QOffscreenSurface surface;
    surface.setFormat(f);
    surface.create();
    if (!surface.isValid() || !context.makeCurrent(&surface))
        return {false, QObject::tr("The OpenGL context cannot be made current."), {}, 0};
    QOpenGLFunctions* gl = context.functions();
    const auto* name = gl->glGetString(GL_RENDERER);
    const QString renderer = name ? QString::fromLatin1(reinterpret_cast<const char*>(name)) : QString();
    GLint renderbuffer = 0;
    GLint viewport[2] = {0, 0};
    gl->glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &renderbuffer);
    gl->glGetIntegerv(GL_MAX_VIEWPORT_DIMS, viewport);
    context.doneCurrent();
    const int maxSize = std::max(0, std::min({static_cast<int>(renderbuffer),
                                              static_cast<int>(viewport[0]),
                                              static_cast<int>(viewport[1])}));
    return {true, {}, renderer, maxSize};
}

const GlProbe& cachedProbe() {
    static const GlProbe probe = probeOpenGL();
    return probe;
}

std::array<double, 3> mixColour(const std::array<double, 3>& a, const std::array<double, 3>& b, double w) {
    return {a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1]), a[2] + w * (b[2] - a[2])};
}

/// Real alpha from the same scene on black and on white: where the background shows through
/// by a fraction f, the white image is brighter by 255 f. alpha = 1 - f (the largest channel
/// difference: the most transparent estimate), colour = black image / alpha. Opaque pixels
/// are the same on both (alpha 255), background pixels differ by 255 (alpha 0).
QImage matte(const QImage& onBlack, const QImage& onWhite) {
    QImage out(onBlack.size(), QImage::Format_ARGB32);
    for (int y = 0; y < out.height(); ++y) {
        const auto* b = reinterpret_cast<const QRgb*>(onBlack.constScanLine(y));
        const auto* w = reinterpret_cast<const QRgb*>(onWhite.constScanLine(y));
        auto* o = reinterpret_cast<QRgb*>(out.scanLine(y));
        for (int x = 0; x < out.width(); ++x) {
            const int d = std::max({qRed(w[x]) - qRed(b[x]), qGreen(w[x]) - qGreen(b[x]),
                                    qBlue(w[x]) - qBlue(b[x])});
            const int a = std::clamp(255 - d, 0, 255);
            if (a == 0) {
                o[x] = qRgba(0, 0, 0, 0);
                continue;
            }
            auto straight = [a](int c) { return std::min(255, (c * 255 + a / 2) / a); };
            o[x] = qRgba(straight(qRed(b[x])), straight(qGreen(b[x])), straight(qBlue(b[x])), a);
        }
    }
    return out;
}

}  // namespace

struct SceneRenderer::Impl {
    detail::SceneData scene;
    std::unique_ptr<detail::OffscreenRenderer> offscreen;

    detail::OffscreenRenderer& renderer() {
        if (!offscreen) offscreen = std::make_unique<detail::OffscreenRenderer>(scene);
        return *offscreen;
    }

    /// One opaque W x H image of the scene with the background from `bottom` to `top`, in
    /// tiles of at most `limit` pixels a side. Null if OpenGL fails.
    QImage pass(const QSize& size, int limit, bool gradient, const std::array<double, 3>& bottom,
                const std::array<double, 3>& top);
};

QImage SceneRenderer::Impl::pass(const QSize& size, int limit, bool gradient,
                                 const std::array<double, 3>& bottom,
                                 const std::array<double, 3>& top) {
    detail::OffscreenRenderer& r = renderer();
    scene.gradient = gradient;
    const int W = size.width(), H = size.height();
    const int nx = (W + limit - 1) / limit, ny = (H + limit - 1) / limit;
    if (nx == 1 && ny == 1) {
        scene.backgroundBottom = bottom;
        scene.backgroundTop = top;
        const QImage image = r.render(size);
        return image.isNull() ? image : image.convertToFormat(QImage::Format_RGB32);
    }
    // Tiles of one size (the last row and column reach past the image and are cropped), each
    // seeing its part of the one frustum: the view angle shrunk to the tile's height and the
    // window centre moved to the tile's centre (vtkCamera::ComputeProjectionTransform: the
    // frustum is centred at WindowCenter x its half extent). Pixels are the same size as in a
    // one-pass image of W x H, so the tiles join without seams. Each tile is rendered with a
    // margin that is cut off again: FXAA reads the neighbours of an edge pixel, which at a seam
    // lie in the next tile.
    constexpr int kMargin = 16;
    const int inner = std::max(1, limit - 2 * kMargin);
    const int nxm = (W + inner - 1) / inner, nym = (H + inner - 1) / inner;
    const int tw = (W + nxm - 1) / nxm, th = (H + nym - 1) / nym;
    const int rw = tw + 2 * kMargin, rh = th + 2 * kMargin;  // rendered, <= limit
    vtkCamera* camera = scene.camera;
    const double angle = camera->GetViewAngle();
    double centre[2];
    camera->GetWindowCenter(centre);
    const auto restore = qScopeGuard([&] {
        camera->SetViewAngle(angle);
        camera->SetWindowCenter(centre[0], centre[1]);
    });
    const double tanHalf = std::tan(vtkMath::RadiansFromDegrees(0.5 * angle));
    camera->SetViewAngle(2.0 * vtkMath::DegreesFromRadians(std::atan(tanHalf * rh / H)));
    QImage out(size, QImage::Format_RGB32);
    QPainter p(&out);
    p.setCompositionMode(QPainter::CompositionMode_Source);
    for (int j = 0; j < nym; ++j) {
        for (int i = 0; i < nxm; ++i) {
            const int x0 = i * tw, y0 = j * th;  // top-left pixel kept, y down
            // The tile's centre in the whole image's normalised coordinates (y up), in units
            // of the rendered tile's half extent.
            const double cx = 2.0 * (x0 + 0.5 * tw) / W - 1.0;
            const double cy = 1.0 - 2.0 * (y0 + 0.5 * th) / H;
            camera->SetWindowCenter(cx * W / rw, cy * H / rh);
            // The gradient runs over the whole image: each tile gets its stretch of it.
            scene.backgroundBottom = mixColour(bottom, top, static_cast<double>(H - (y0 + th + kMargin)) / H);
            scene.backgroundTop = mixColour(bottom, top, static_cast<double>(H - (y0 - kMargin)) / H);
            const QImage tile = r.render(QSize(rw, rh));
            if (tile.isNull()) return {};
            p.drawImage(QPoint(x0, y0), tile, QRect(kMargin, kMargin, tw, th));
        }
    }
    return out;
}

SceneRenderer::SceneRenderer() : m(std::make_unique<Impl>()) {}

SceneRenderer::~SceneRenderer() {
    m->offscreen.reset();  // its GL objects with its own context current, while the scene exists
}

bool SceneRenderer::openGLAvailable() {
    return qGuiApp && cachedProbe().ok;
}

QString SceneRenderer::openGLProblem() {
    if (!qGuiApp) return QObject::tr("No QGuiApplication.");
    return cachedProbe().reason;
}

QString SceneRenderer::openGLRenderer() {
    if (!qGuiApp) return {};
    return cachedProbe().renderer;
}

int SceneRenderer::maxRenderSize() {
    if (!openGLAvailable()) return 0;
    bool ok = false;
    const int forced = qEnvironmentVariableIntValue("CTRSENSE_TEST_MAX_RENDER_SIZE", &ok);
    if (ok && forced >= 64) return std::min(forced, cachedProbe().maxSize);
    return cachedProbe().maxSize;
}

int SceneRenderer::passSize() {
    // Under llvmpipe a 3840 x 2160 export took 5.0 s in one pass, 3.5 s in 2048 px tiles and
    // 2.5 s in 1024 px tiles (2 shared cores, load 13); tiles equal the one-pass image
    // (tst_scene_renderer).
    constexpr int kPreferredPass = 1024;
    return std::min(maxRenderSize(), kPreferredPass);
}

void SceneRenderer::setRobot(const ctr::Robot& robot) {
    m->scene.setRobot(robot);
    m->scene.applyPreset(m->scene.preset, m->scene.lastAspect);
}

void SceneRenderer::showSnapshot(const ctr::Snapshot& s) {
    m->scene.update(s);
}

void SceneRenderer::showComparison(const ctr::Backbone& b_B, const QString& label) {
    m->scene.setComparison(&b_B, label.toStdString());
}

void SceneRenderer::clearComparison() {
    m->scene.setComparison(nullptr, {});
}

bool SceneRenderer::hasComparison() const {
    return m->scene.hasComparison;
}

void SceneRenderer::setOverlayVisible(SceneOverlay o, bool visible) {
    const int i = detail::overlayIndex(o);
    if (i >= 0 && i < detail::kOverlayCount) m->scene.visible[i] = visible;
}

bool SceneRenderer::overlayVisible(SceneOverlay o) const {
    const int i = detail::overlayIndex(o);
    return i >= 0 && i < detail::kOverlayCount && m->scene.visible[i];
}

void SceneRenderer::setCameraPreset(CameraPreset p, double aspect) {
    m->scene.lastAspect = aspect;
    m->scene.applyPreset(p, aspect);
}

CameraPreset SceneRenderer::cameraPreset() const {
    return m->scene.preset;
}

void SceneRenderer::setAntiAliasing(bool on) {
    m->scene.antiAliasing = on;
}

bool SceneRenderer::antiAliasing() const {
    return m->scene.antiAliasing;
}

void SceneRenderer::setStale(bool stale, const QString& text) {
    m->scene.stale = stale;
    m->scene.staleText = stale ? text.toStdString() : std::string();
}

bool SceneRenderer::isStale() const {
    return m->scene.stale;
}

QImage SceneRenderer::render(const ExportOptions& o, QString* error) {
    const auto fail = [error](const QString& why) {
        if (error) *error = why;
        return QImage();
    };
    const QSize size = o.size;
    if (size.width() < 1 || size.height() < 1 || size.width() > kMaxExportWidth ||
        size.height() > kMaxExportHeight)
        return fail(QStringLiteral("image size %1 x %2 is outside 1 x 1 to %3 x %4")
                        .arg(size.width())
                        .arg(size.height())
                        .arg(kMaxExportWidth)
                        .arg(kMaxExportHeight));
    if (!openGLAvailable()) return fail(QStringLiteral("no OpenGL: ") + openGLProblem());
    const int limit = passSize();
    if (limit < 64) return fail(QStringLiteral("no OpenGL: the framebuffer limit is %1").arg(limit));

    // The export's settings over the live view's, put back on every return.
    detail::SceneData& sc = m->scene;
    vtkNew<vtkCamera> savedCamera;
    savedCamera->DeepCopy(sc.camera);
    const CameraPreset savedPreset = sc.preset;
    const bool savedAntiAliasing = sc.antiAliasing, savedScaleBar = sc.forceScaleBar;
    const auto restore = qScopeGuard([&] {
        sc.camera->DeepCopy(savedCamera);
        sc.preset = savedPreset;
        sc.antiAliasing = savedAntiAliasing;
        sc.forceScaleBar = savedScaleBar;
        sc.vtkText = true;
        sc.gradient = true;
        sc.backgroundBottom = detail::SceneData::kBackgroundBottom;
        sc.backgroundTop = detail::SceneData::kBackgroundTop;
    });
    sc.antiAliasing = o.antiAliasing;
    sc.forceScaleBar = o.scaleBar;
    sc.vtkText = false;  // Qt paints the text once over the whole image (paintSceneText)
    if (o.camera) sc.applyPreset(*o.camera, static_cast<double>(size.width()) / size.height());

    QImage image;
    if (o.transparent) {
        const QImage onBlack = m->pass(size, limit, false, {0, 0, 0}, {0, 0, 0});
        const QImage onWhite = onBlack.isNull() ? QImage() : m->pass(size, limit, false, {1, 1, 1}, {1, 1, 1});
        if (!onWhite.isNull()) image = matte(onBlack, onWhite);
    } else {
        image = m->pass(size, limit, true, detail::SceneData::kBackgroundBottom,
                        detail::SceneData::kBackgroundTop);
    }
    if (image.isNull())
        return fail(QStringLiteral("OpenGL rendering failed: ") + m->renderer().error());
    QPainter p(&image);
    const std::string stamp =
        o.timestamp ? QStringLiteral("t = %1 s").arg(*o.timestamp, 0, 'f', 3).toStdString() : std::string();
    detail::paintSceneText(p, sc, size, detail::exportTextScale(size), stamp);
    p.end();
    return image;
}

QImage SceneRenderer::renderView(const QSize& size) {
    // 16384 is the smallest maximum framebuffer size of the drivers we meet (llvmpipe's too).
    if (!openGLAvailable() || size.isEmpty() || size.width() > 16384 || size.height() > 16384)
        return {};
    const QImage image = m->renderer().render(size);
    return image.isNull() ? image : image.convertToFormat(QImage::Format_RGB32);
}

QPointF SceneRenderer::projectWorldPoint(const ctr::Vec3& p_W, const QSize& imageSize) const {
    double x = 0, y = 0;
    m->scene.project(p_W, imageSize.width(), imageSize.height(), x, y);
    return {x, y};
}

detail::SceneData& SceneRenderer::scene() {
    return m->scene;
}

void SceneRenderer::releaseGraphics() {
    m->offscreen.reset();
}

}  // namespace ctr::ui
