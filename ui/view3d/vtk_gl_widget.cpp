#include "view3d/vtk_gl_widget.h"

#include <vtkCommand.h>
#include <vtkOpenGLState.h>

#include <QElapsedTimer>
#include <QOpenGLContext>
#include <QOpenGLFunctions>

#include "view3d/backbone_scene.h"
#include "view3d/vtk_events.h"

namespace ctr::ui::detail {

void renderWindowNow(vtkGenericOpenGLRenderWindow* window, QOpenGLContext* context,
                     const QSize& deviceSize) {
    vtkOpenGLState* state = window->GetState();
    // Qt changed GL state and bound its own framebuffer since VTK last looked: record what is
    // bound now (VTK blits into it at the end of the frame) and give it back afterwards.
    state->Reset();
    state->Push();
    state->vtkglDepthFunc(GL_LEQUAL);  // Qt leaves GL_LESS; VTK's passes assume GL_LEQUAL
    window->SetReadyForRendering(true);
    window->Render();
    window->SetReadyForRendering(false);
    state->Pop();

    // VTK's background alpha is 0: make the blitted frame opaque, or Qt composes the widget
    // translucently over whatever is behind it (and QImages come out transparent).
    QOpenGLFunctions* f = context->functions();
    GLboolean mask[4];
    GLfloat clear[4];
    GLint viewport[4];
    f->glGetBooleanv(GL_COLOR_WRITEMASK, mask);
    f->glGetFloatv(GL_COLOR_CLEAR_VALUE, clear);
    f->glGetIntegerv(GL_VIEWPORT, viewport);
    f->glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_TRUE);
    f->glClearColor(0, 0, 0, 1);
    f->glViewport(0, 0, deviceSize.width(), deviceSize.height());
    f->glClear(GL_COLOR_BUFFER_BIT);
    f->glColorMask(mask[0], mask[1], mask[2], mask[3]);
    f->glClearColor(clear[0], clear[1], clear[2], clear[3]);
    f->glViewport(viewport[0], viewport[1], viewport[2], viewport[3]);
}

void configureVtkWindow(vtkGenericOpenGLRenderWindow* window) {
    window->SetOwnContext(false);
    window->SetFrameBlitModeToBlitToCurrent();
    // VTK asks for 8x MSAA by default: two thirds of the frame rate under Mesa's llvmpipe.
    window->SetMultiSamples(0);
    // Qt's core profile contexts are forward compatible: glLineWidth > 1 is an error there, so
    // VTK must draw wide lines itself.
    window->SetForceMaximumHardwareLineWidth(1);
    window->SetReadyForRendering(false);
    window->SetIsDirect(true);
    window->SetSupportsOpenGL(1);
}

void answerContextEvent(unsigned long event, void* callData, QOpenGLContext* context,
                        QSurface* surface) {
    switch (event) {
        case vtkCommand::WindowMakeCurrentEvent:
            if (context && QOpenGLContext::currentContext() != context) context->makeCurrent(surface);
            break;
        case vtkCommand::WindowIsCurrentEvent:
            *static_cast<bool*>(callData) = context && QOpenGLContext::currentContext() == context;
            break;
        default:
            break;
    }
}

VtkGlWidget::VtkGlWidget(SceneData& scene, QWidget* parent)
    : QOpenGLWidget(parent), m_scene(scene), m_actors(std::make_unique<SceneActors>(scene, true)) {
    setFormat(BackboneView::surfaceFormat());
    setFocusPolicy(Qt::StrongFocus);

    configureVtkWindow(m_window);
    m_window->AddObserver(vtkCommand::WindowMakeCurrentEvent, this, &VtkGlWidget::onWindowEvent);
    m_window->AddObserver(vtkCommand::WindowIsCurrentEvent, this, &VtkGlWidget::onWindowEvent);
    m_actors->addTo(m_window);

    m_interactor->SetRenderWindow(m_window);
    // VTK never renders on its own: a render it wants becomes a Qt repaint (paintGL).
    m_interactor->EnableRenderOff();
    m_interactor->SetInteractorStyle(m_style);
    m_interactor->AddObserver(vtkCommand::RenderEvent, this, &VtkGlWidget::onInteractorRender);
    m_interactor->Initialize();
}

VtkGlWidget::~VtkGlWidget() {
    disconnect(m_contextGone);
    releaseGraphics();
    m_interactor->RemoveObservers(vtkCommand::RenderEvent);
    m_window->RemoveObservers(vtkCommand::WindowMakeCurrentEvent);
    m_window->RemoveObservers(vtkCommand::WindowIsCurrentEvent);
}

void VtkGlWidget::releaseGraphics() {
    if (!m_ready) return;
    m_ready = false;
    makeCurrent();
    m_window->Finalize();  // every mapper, texture and framebuffer of this context
    doneCurrent();
}

void VtkGlWidget::initializeGL() {
    m_ready = false;
    QOpenGLContext* ctx = context();
    if (!ctx || !ctx->isValid()) {
        emit contextFailed(tr("Qt could not create an OpenGL context for the view."));
        return;
    }
    const QSurfaceFormat f = ctx->format();
    if (f.version() < qMakePair(3, 2)) {
        emit contextFailed(tr("OpenGL %1.%2 is older than the 3.2 that VTK needs.")
                               .arg(f.majorVersion())
                               .arg(f.minorVersion()));
        return;
    }
    // A new context (first show, or the widget moved to another top-level window): the old
    // one's GL objects are gone with it, VTK sets up again on this one.
    disconnect(m_contextGone);
    m_contextGone = connect(
        ctx, &QOpenGLContext::aboutToBeDestroyed, this, [this] { releaseGraphics(); },
        Qt::DirectConnection);
    m_window->OpenGLInitContext();
    m_ready = true;
}

void VtkGlWidget::resizeGL(int w, int h) {
    const qreal dpr = devicePixelRatioF();
    const int dw = std::max(1, qRound(w * dpr));
    const int dh = std::max(1, qRound(h * dpr));
    m_interactor->UpdateSize(dw, dh);
    m_window->SetSize(dw, dh);
    m_window->SetDPI(qRound(72 * dpr));  // text keeps its size on high-DPI screens
    m_scene.lastAspect = static_cast<double>(dw) / dh;
}

void VtkGlWidget::paintGL() {
    if (!m_ready) return;
    QElapsedTimer timer;
    timer.start();
    const qreal dpr = devicePixelRatioF();
    const QSize deviceSize(qRound(width() * dpr), qRound(height() * dpr));
    m_actors->sync(m_scene, width());  // logical pixels: text scales with the DPI
    m_actors->resetClippingRange();
    renderWindowNow(m_window, context(), deviceSize);
    emit frameRendered(static_cast<double>(timer.nsecsElapsed()) * 1e-6);
}

void VtkGlWidget::onWindowEvent(vtkObject*, unsigned long event, void* callData) {
    QOpenGLContext* ctx = context();
    answerContextEvent(event, callData, ctx, ctx ? ctx->surface() : nullptr);
}

void VtkGlWidget::onInteractorRender(vtkObject*, unsigned long, void*) {
    update();
}

bool VtkGlWidget::event(QEvent* e) {
    if (forwardToVtk(m_interactor, this, e)) return true;
    return QOpenGLWidget::event(e);
}

}  // namespace ctr::ui::detail
