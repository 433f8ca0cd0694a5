#include "view3d/vtk_image_widget.h"

#include <vtkCommand.h>
#include <vtkGenericOpenGLRenderWindow.h>

#include <QElapsedTimer>
#include <QPainter>
#include <algorithm>

#include "view3d/backbone_scene.h"
#include "view3d/vtk_events.h"

namespace ctr::ui::detail {

VtkImageWidget::VtkImageWidget(SceneData& scene, QWidget* parent)
    : QWidget(parent), m_scene(scene), m_renderer(scene, true) {
    setFocusPolicy(Qt::StrongFocus);
    // Every pixel is painted from the frame: no background fill first.
    setAttribute(Qt::WA_OpaquePaintEvent);
    m_interactor->SetRenderWindow(m_renderer.window());
    // VTK never renders on its own: a render it wants becomes a Qt repaint (paintEvent).
    m_interactor->EnableRenderOff();
    m_interactor->SetInteractorStyle(m_style);
    m_interactor->AddObserver(vtkCommand::RenderEvent, this, &VtkImageWidget::onInteractorRender);
    m_interactor->Initialize();
}

VtkImageWidget::~VtkImageWidget() {
    m_interactor->RemoveObservers(vtkCommand::RenderEvent);
}

void VtkImageWidget::requestFrame() {
    m_dirty = true;
    update();
}

QSize VtkImageWidget::deviceSize() const {
    const qreal dpr = devicePixelRatioF();
    return {std::max(1, qRound(width() * dpr)), std::max(1, qRound(height() * dpr))};
}

void VtkImageWidget::resizeEvent(QResizeEvent* e) {
    const QSize d = deviceSize();
    // The interactor style's trackball works in the window's pixels: keep them the widget's.
    m_interactor->UpdateSize(d.width(), d.height());
    m_renderer.window()->SetSize(d.width(), d.height());
    m_scene.lastAspect = static_cast<double>(d.width()) / d.height();
    m_dirty = true;
    QWidget::resizeEvent(e);
}

void VtkImageWidget::paintEvent(QPaintEvent*) {
    QPainter painter(this);
    if (m_failed) {
        painter.fillRect(rect(), Qt::black);
        return;
    }
    const qreal dpr = devicePixelRatioF();
    const QImage& last = m_renderer.lastFrame();
    if (!m_dirty && !last.isNull() && last.size() == deviceSize() &&
        qFuzzyCompare(last.devicePixelRatio(), dpr)) {
        painter.drawImage(QPoint(0, 0), last);  // nothing changed: no new frame
        return;
    }
    QElapsedTimer timer;
    timer.start();
    // Text keeps its size on high-DPI screens. The image is the renderer's, reused per frame.
    const QImage& frame = m_renderer.renderFrame(deviceSize(), dpr);
    m_dirty = false;
    if (frame.isNull()) {
        painter.fillRect(rect(), Qt::black);
        m_failed = true;
        emit contextFailed(tr("Offscreen OpenGL rendering failed: %1.").arg(m_renderer.error()));
        return;
    }
    // RGB32 at the widget's pixel ratio onto the raster backing store: a copy, not a blend.
    painter.drawImage(QPoint(0, 0), frame);
    emit frameRendered(static_cast<double>(timer.nsecsElapsed()) * 1e-6);
}

void VtkImageWidget::onInteractorRender(vtkObject*, unsigned long, void*) {
    requestFrame();
}

bool VtkImageWidget::event(QEvent* e) {
    if (forwardToVtk(m_interactor, this, e)) return true;
    return QWidget::event(e);
}

}  // namespace ctr::ui::detail
