#include "view3d/offscreen_renderer.h"

#include <vtkCommand.h>

#include <QOpenGLFramebufferObject>
#include <QOpenGLFunctions>
#include <QtDebug>
#include <algorithm>
#include <cmath>
#include <cstring>

#include "view3d/backbone_scene.h"
#include "view3d/vtk_gl_widget.h"

namespace ctr::ui::detail {

double exportTextScale(const QSize& size) {
    return std::clamp(std::min(size.width() / 800.0, size.height() / 600.0), 1.0, 4.0);
}

OffscreenRenderer::OffscreenRenderer(SceneData& scene, bool onScreen)
    : m_scene(scene), m_actors(std::make_unique<SceneActors>(scene, onScreen)) {
    configureVtkWindow(m_window);
    m_window->AddObserver(vtkCommand::WindowMakeCurrentEvent, this,
                          &OffscreenRenderer::onWindowEvent);
    m_window->AddObserver(vtkCommand::WindowIsCurrentEvent, this,
                          &OffscreenRenderer::onWindowEvent);
    m_actors->addTo(m_window);
}

OffscreenRenderer::~OffscreenRenderer() {
    if (m_context && m_context->makeCurrent(m_surface.get())) {
        m_fbo.reset();
        if (m_ready) m_window->Finalize();
        m_context->doneCurrent();
    }
    m_window->RemoveObservers(vtkCommand::WindowMakeCurrentEvent);
    m_window->RemoveObservers(vtkCommand::WindowIsCurrentEvent);
}

bool OffscreenRenderer::ensureContext() {
    if (m_context) return !m_failed;
    m_context = std::make_unique<QOpenGLContext>();
    m_context->setFormat(BackboneView::surfaceFormat());
    m_surface = std::make_unique<QOffscreenSurface>();
    if (!m_context->create() || m_context->format().version() < qMakePair(3, 2)) {
        m_error = QStringLiteral("no OpenGL 3.2 context for offscreen rendering");
        qWarning("BackboneView: %s", qPrintable(m_error));
        m_failed = true;
        return false;
    }
    m_surface->setFormat(m_context->format());
    m_surface->create();
    if (!m_surface->isValid()) {
        m_error = QStringLiteral("no offscreen surface for OpenGL");
        qWarning("BackboneView: %s", qPrintable(m_error));
        m_failed = true;
    }
    return !m_failed;
}

bool OffscreenRenderer::renderToFramebuffer(const QSize& size, int dpi) {
    if (!ensureContext()) return false;
    if (!m_context->makeCurrent(m_surface.get())) {
        m_error = QStringLiteral("the offscreen OpenGL context cannot be made current");
        return false;
    }
    if (!m_ready) {
        m_window->OpenGLInitContext();
        m_ready = true;
    }
    // Colour only: VTK renders into its own framebuffer (depth, stencil) and blits here.
    if (!m_fbo || m_fbo->size() != size) {
        m_fbo.reset();
        m_fbo = std::make_unique<QOpenGLFramebufferObject>(size);
    }
    if (!m_fbo->isValid() || !m_fbo->bind()) {
        m_error = QStringLiteral("cannot create a %1 x %2 framebuffer")
                      .arg(size.width())
                      .arg(size.height());
        m_fbo.reset();
        m_context->doneCurrent();
        return false;
    }
    m_window->SetSize(size.width(), size.height());
    int textWidth = size.width();  // an export: as wide as it is, in "72 dpi" pixels
    if (dpi <= 0) {
        dpi = static_cast<int>(std::lround(72 * exportTextScale(size)));
    } else {
        textWidth = static_cast<int>(std::lround(size.width() * 72.0 / dpi));  // logical
    }
    m_window->SetDPI(dpi);
    m_actors->sync(m_scene, textWidth);
    m_actors->resetClippingRange();
    renderWindowNow(m_window, m_context.get(), size);
    m_fbo->bind();  // VTK gave the binding back; read from our framebuffer for certain
    m_error.clear();
    return true;
}

int OffscreenRenderer::maxFramebufferSize() {
    if (!ensureContext() || !m_context->makeCurrent(m_surface.get())) return 0;
    QOpenGLFunctions* f = m_context->functions();
    GLint renderbuffer = 0;
    GLint viewport[2] = {0, 0};
    f->glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &renderbuffer);
    f->glGetIntegerv(GL_MAX_VIEWPORT_DIMS, viewport);
    m_context->doneCurrent();
    return std::max(0, std::min({static_cast<int>(renderbuffer), static_cast<int>(viewport[0]),
                                 static_cast<int>(viewport[1])}));
}

QImage OffscreenRenderer::render(const QSize& size, int dpi) {
    if (!renderToFramebuffer(size, dpi)) return {};
    QImage image = m_fbo->toImage();
    m_fbo->release();
    m_context->doneCurrent();
    return image;
}

const QImage& OffscreenRenderer::renderFrame(const QSize& size, qreal devicePixelRatio) {
    static const QImage kNone;
    // Text keeps its size on high-DPI screens.
    if (!renderToFramebuffer(size, std::max(1, qRound(72 * devicePixelRatio)))) return kNone;
    const int w = size.width(), h = size.height();
    if (m_frame.size() != size) m_frame = QImage(size, QImage::Format_RGB32);
    // The exact ratio (not dpi / 72, rounded): the view reuses and blits it 1:1.
    m_frame.setDevicePixelRatio(devicePixelRatio);
    const std::size_t rowBytes = static_cast<std::size_t>(w) * 4;
    m_rows.resize(rowBytes * static_cast<std::size_t>(h));
    // BGRA bytes are QImage's 0xAARRGGBB on a little-endian machine (the only kind we build
    // for): no per-pixel swizzle; only the rows come bottom-up.
    static_assert(Q_BYTE_ORDER == Q_LITTLE_ENDIAN, "GL_BGRA read-back assumes little endian");
    QOpenGLFunctions* f = m_context->functions();
    f->glPixelStorei(GL_PACK_ALIGNMENT, 4);
    f->glReadPixels(0, 0, w, h, GL_BGRA, GL_UNSIGNED_BYTE, m_rows.data());
    for (int y = 0; y < h; ++y)
        std::memcpy(m_frame.scanLine(y), m_rows.data() + rowBytes * static_cast<std::size_t>(h - 1 - y),
                    rowBytes);
    m_fbo->release();
    m_context->doneCurrent();
    return m_frame;
}

void OffscreenRenderer::onWindowEvent(vtkObject*, unsigned long event, void* data) {
    answerContextEvent(event, data, m_context.get(), m_surface.get());
}

}  // namespace ctr::ui::detail
