#include "view3d/offscreen_renderer.h"

#include <vtkCommand.h>

#include <QOpenGLFramebufferObject>
#include <QtDebug>
#include <algorithm>
#include <cmath>

#include "view3d/backbone_scene.h"
#include "view3d/vtk_gl_widget.h"

namespace ctr::ui::detail {

OffscreenRenderer::OffscreenRenderer(SceneData& scene)
    : m_scene(scene), m_actors(std::make_unique<SceneActors>(scene, false)) {
    m_window->SetOwnContext(false);
    m_window->SetFrameBlitModeToBlitToCurrent();
    m_window->SetMultiSamples(0);
    m_window->SetForceMaximumHardwareLineWidth(1);
    m_window->SetReadyForRendering(false);
    m_window->SetIsDirect(true);
    m_window->SetSupportsOpenGL(1);
    m_window->AddObserver(vtkCommand::WindowMakeCurrentEvent, this,
                          &OffscreenRenderer::onWindowEvent);
    m_window->AddObserver(vtkCommand::WindowIsCurrentEvent, this,
                          &OffscreenRenderer::onWindowEvent);
    m_actors->addTo(m_window);
}

OffscreenRenderer::~OffscreenRenderer() {
    if (m_ready && m_context->makeCurrent(m_surface.get())) {
        m_window->Finalize();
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
        qWarning("BackboneView::renderImage: no OpenGL 3.2 context for offscreen rendering");
        m_failed = true;
        return false;
    }
    m_surface->setFormat(m_context->format());
    m_surface->create();
    if (!m_surface->isValid()) {
        qWarning("BackboneView::renderImage: no offscreen surface");
        m_failed = true;
    }
    return !m_failed;
}

QImage OffscreenRenderer::render(const QSize& size) {
    if (!ensureContext() || !m_context->makeCurrent(m_surface.get())) return {};
    if (!m_ready) {
        m_window->OpenGLInitContext();
        m_ready = true;
    }
    QImage image;
    {
        // Colour only: VTK renders into its own framebuffer (depth, stencil) and blits here.
        QOpenGLFramebufferObject fbo(size);
        if (fbo.isValid() && fbo.bind()) {
            m_window->SetSize(size.width(), size.height());
            // Text grows with the image: a 1920 x 1080 export reads like the view at 800 x 600,
            // magnified, instead of shrinking its labels to specks.
            const double scale =
                std::clamp(std::min(size.width() / 800.0, size.height() / 600.0), 1.0, 4.0);
            m_window->SetDPI(static_cast<int>(std::lround(72 * scale)));
            m_actors->sync(m_scene, size.width());
            m_actors->resetClippingRange();
            renderWindowNow(m_window, m_context.get(), size);
            image = fbo.toImage().convertToFormat(QImage::Format_RGB32);
            fbo.release();
        }
    }
    m_context->doneCurrent();
    return image;
}

void OffscreenRenderer::onWindowEvent(vtkObject*, unsigned long event, void* data) {
    switch (event) {
        case vtkCommand::WindowMakeCurrentEvent:
            if (m_context && QOpenGLContext::currentContext() != m_context.get())
                m_context->makeCurrent(m_surface.get());
            break;
        case vtkCommand::WindowIsCurrentEvent:
            *static_cast<bool*>(data) =
                m_context && QOpenGLContext::currentContext() == m_context.get();
            break;
        default:
            break;
    }
}

}  // namespace ctr::ui::detail
