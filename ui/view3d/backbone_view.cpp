#include "view3d/backbone_view.h"

#include <QGuiApplication>
#include <QKeyEvent>
#include <QLabel>
#include <QSurfaceFormat>
#include <QVBoxLayout>
#include <cmath>
#include <limits>

#include "view3d/backbone_scene.h"
#include "view3d/offscreen_renderer.h"
#include "view3d/vtk_gl_widget.h"
#include "view3d/vtk_image_widget.h"

namespace ctr::ui {

struct BackboneView::Impl {
    SceneRenderer renderer;  ///< the scene and the offscreen renderer of renderImage and exports
    detail::SceneData& scene = renderer.scene();
    Presentation presentation = Presentation::OpenGLWidget;
    QWidget* surface = nullptr;  ///< the VtkGlWidget or the VtkImageWidget
    QLabel* placeholder = nullptr;

    double aspect() const {
        if (surface && surface->width() > 0 && surface->height() > 0)
            return static_cast<double>(surface->width()) / surface->height();
        return scene.lastAspect;
    }
    void repaint() const {
        if (auto* image = qobject_cast<detail::VtkImageWidget*>(surface))
            image->requestFrame();  // the image view renders only when asked
        else if (surface)
            surface->update();
    }
};

BackboneView::BackboneView(QWidget* parent)
    : BackboneView(qGuiApp ? defaultPresentation() : Presentation::OpenGLWidget, parent) {}

BackboneView::BackboneView(Presentation presentation, QWidget* parent)
    : QWidget(parent), m_impl(std::make_unique<Impl>()) {
    m_impl->presentation = presentation;
    auto* layout = new QVBoxLayout(this);
    layout->setContentsMargins(0, 0, 0, 0);
    setFocusPolicy(Qt::StrongFocus);
    setMinimumSize(160, 120);
    if (!openGLAvailable()) {
        switchToPlaceholder(SceneRenderer::openGLProblem());
        return;
    }
    if (presentation == Presentation::Image) {
        auto* image = new detail::VtkImageWidget(m_impl->scene, this);
        connect(image, &detail::VtkImageWidget::frameRendered, this, &BackboneView::frameRendered);
        // Queued: reported from inside its paintEvent, it cannot be deleted there.
        connect(image, &detail::VtkImageWidget::contextFailed, this,
                &BackboneView::switchToPlaceholder, Qt::QueuedConnection);
        m_impl->surface = image;
    } else {
        auto* gl = new detail::VtkGlWidget(m_impl->scene, this);
        connect(gl, &detail::VtkGlWidget::frameRendered, this, &BackboneView::frameRendered);
        // Queued: the widget reports from inside its initializeGL, it cannot be deleted there.
        connect(gl, &detail::VtkGlWidget::contextFailed, this, &BackboneView::switchToPlaceholder,
                Qt::QueuedConnection);
        m_impl->surface = gl;
    }
    m_impl->surface->setObjectName(QStringLiteral("backboneViewSurface"));
    layout->addWidget(m_impl->surface);
    setFocusProxy(m_impl->surface);
}

BackboneView::~BackboneView() {
    // GL objects first, each with its own context current, while the scene they draw exists.
    delete m_impl->surface;
    m_impl->surface = nullptr;
    m_impl->renderer.releaseGraphics();
}

BackboneView::Presentation BackboneView::defaultPresentation() {
    const QByteArray forced = qgetenv("CTRSENSE_3D_PRESENTATION").trimmed().toLower();
    if (forced == "gl") return Presentation::OpenGLWidget;
    if (forced == "image") return Presentation::Image;
    const QString r = openGLRenderer().toLower();
    for (const char* software : {"llvmpipe", "softpipe", "swrast", "software rasterizer"})
        if (r.contains(QLatin1String(software))) return Presentation::Image;
    return Presentation::OpenGLWidget;
}

QString BackboneView::openGLRenderer() {
    return SceneRenderer::openGLRenderer();
}

BackboneView::Presentation BackboneView::presentation() const {
    return m_impl->presentation;
}

QSurfaceFormat BackboneView::surfaceFormat() {
    QSurfaceFormat f;
    f.setRenderableType(QSurfaceFormat::OpenGL);
    f.setVersion(3, 2);
    f.setProfile(QSurfaceFormat::CoreProfile);
    f.setDepthBufferSize(24);
    f.setStencilBufferSize(8);
    f.setRedBufferSize(8);
    f.setGreenBufferSize(8);
    f.setBlueBufferSize(8);
    f.setSamples(0);  // VTK renders into its own framebuffers; multisampling here is wasted
    f.setSwapBehavior(QSurfaceFormat::DoubleBuffer);
    return f;
}

void BackboneView::setDefaultSurfaceFormat() {
    QSurfaceFormat::setDefaultFormat(surfaceFormat());
}

bool BackboneView::openGLAvailable() {
    return SceneRenderer::openGLAvailable();
}

bool BackboneView::isPlaceholder() const {
    return m_impl->placeholder != nullptr;
}

void BackboneView::switchToPlaceholder(const QString& reason) {
    if (m_impl->placeholder) return;
    if (m_impl->surface) {
        setFocusProxy(nullptr);
        delete m_impl->surface;
        m_impl->surface = nullptr;
    }
    m_impl->renderer.releaseGraphics();
    auto* label = new QLabel(this);
    label->setObjectName(QStringLiteral("backboneViewPlaceholder"));
    label->setAlignment(Qt::AlignCenter);
    label->setWordWrap(true);
    label->setText(tr("3D view unavailable (no OpenGL)") + QLatin1Char('\n') + reason);
    label->setStyleSheet(
        QStringLiteral("QLabel { background: #1d2024; color: #b8bcc6; "
                       "font-size: 14px; padding: 12px; }"));
    layout()->addWidget(label);
    m_impl->placeholder = label;
}

void BackboneView::setRobot(const ctr::Robot& robot) {
    detail::SceneData& scene = m_impl->scene;
    scene.setRobot(robot);
    scene.applyPreset(scene.preset, m_impl->aspect());
    m_impl->repaint();
}

void BackboneView::showSnapshot(const ctr::Snapshot& s) {
    m_impl->scene.lastAspect = m_impl->aspect();
    m_impl->scene.update(s);
    m_impl->repaint();
}

void BackboneView::showComparison(const ctr::Backbone& b_B, const QString& label) {
    m_impl->scene.setComparison(&b_B, label.toStdString());
    m_impl->repaint();
}

void BackboneView::clearComparison() {
    if (!m_impl->scene.hasComparison) return;
    m_impl->scene.setComparison(nullptr, {});
    m_impl->repaint();
}

bool BackboneView::hasComparison() const {
    return m_impl->scene.hasComparison;
}

void BackboneView::setOverlayVisible(Overlay o, bool visible) {
    const int i = detail::overlayIndex(o);
    if (i < 0 || i >= detail::kOverlayCount) return;
    m_impl->scene.visible[i] = visible;
    m_impl->repaint();
}

bool BackboneView::overlayVisible(Overlay o) const {
    const int i = detail::overlayIndex(o);
    return i >= 0 && i < detail::kOverlayCount && m_impl->scene.visible[i];
}

void BackboneView::setCameraPreset(CameraPreset p) {
    m_impl->scene.applyPreset(p, m_impl->aspect());
    m_impl->repaint();
}

BackboneView::CameraPreset BackboneView::cameraPreset() const {
    return m_impl->scene.preset;
}

void BackboneView::resetView() {
    setCameraPreset(m_impl->scene.preset);
}

void BackboneView::setAntiAliasing(bool on) {
    m_impl->scene.antiAliasing = on;
    m_impl->repaint();
}

void BackboneView::setStale(bool stale, const QString& text) {
    const std::string t = stale ? text.toStdString() : std::string();
    if (m_impl->scene.stale == stale && m_impl->scene.staleText == t) return;
    m_impl->scene.stale = stale;
    m_impl->scene.staleText = t;
    m_impl->repaint();
}

bool BackboneView::isStale() const {
    return m_impl->scene.stale;
}

bool BackboneView::antiAliasing() const {
    return m_impl->scene.antiAliasing;
}

QImage BackboneView::renderImage(const QSize& size) {
    if (isPlaceholder()) return {};
    return m_impl->renderer.renderView(size);
}

QImage BackboneView::exportImage(const ExportOptions& options, QString* error) {
    if (isPlaceholder()) {
        if (error) *error = QStringLiteral("no OpenGL: ") + SceneRenderer::openGLProblem();
        return {};
    }
    return m_impl->renderer.render(options, error);
}

double BackboneView::shownTime() const {
    return m_impl->scene.shownT;
}

QPointF BackboneView::projectWorldPoint(const ctr::Vec3& p_W, const QSize& imageSize) const {
    double x = 0, y = 0;
    m_impl->scene.project(p_W, imageSize.width(), imageSize.height(), x, y);
    return {x, y};
}

QColor BackboneView::tubeColor(int tube) {
    // Hues at least 27 degrees apart and 27 from the Cosserat overlay's red; the overlays' grey
    // and white have no hue at all.
    static const QColor kPalette[] = {
        QColor(235, 135, 30),   // orange, 31 deg
        QColor(70, 160, 235),   // sky blue, 207
        QColor(70, 185, 95),    // green, 133
        QColor(160, 110, 225),  // purple, 266
        QColor(220, 220, 50),   // yellow, 60
        QColor(40, 190, 190),   // teal, 180
        QColor(225, 110, 175),  // pink, 326
        QColor(90, 100, 235),   // indigo, 236
    };
    constexpr int n = static_cast<int>(std::size(kPalette));
    return kPalette[((tube % n) + n) % n];
}

QColor BackboneView::overlayColor(Overlay o) {
    switch (o) {
        case Overlay::Cosserat:
            return {240, 55, 75};
        case Overlay::Truth:
            return {205, 205, 210};
        case Overlay::Markers:
            return {250, 250, 250};
        case Overlay::TipFrame:
        case Overlay::BaseFrame:
            return {230, 230, 230};
        case Overlay::Grid:
            return {110, 116, 128};
        case Overlay::Gravity:
            return {185, 160, 235};
        case Overlay::Comparison:
            return {215, 80, 235};  // magenta, 292 deg: 26 from tube 4's purple, 34 from pink
    }
    return {255, 255, 255};
}

void BackboneView::keyPressEvent(QKeyEvent* event) {
    const Qt::KeyboardModifiers mods = event->modifiers() & ~Qt::KeypadModifier;
    if (mods == Qt::NoModifier) {
        bool handled = true;
        switch (event->key()) {
            case Qt::Key_1:
                setCameraPreset(CameraPreset::Iso);
                break;
            case Qt::Key_2:
                setCameraPreset(CameraPreset::Front);
                break;
            case Qt::Key_3:
                setCameraPreset(CameraPreset::Side);
                break;
            case Qt::Key_4:
                setCameraPreset(CameraPreset::Top);
                break;
            case Qt::Key_R:
                resetView();
                break;
            default:
                handled = false;
                break;
        }
        if (handled) {
            event->accept();
            return;
        }
    }
    QWidget::keyPressEvent(event);
}

}  // namespace ctr::ui
