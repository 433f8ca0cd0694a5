#pragma once
// Private to ctr_ui_view3d: the live view presented as an image. VTK renders offscreen in its own
// context (OffscreenRenderer, VTK-IN-QT6.md step 9) and a plain raster QWidget paints the
// frame. Chosen for software OpenGL (Mesa's llvmpipe): a QOpenGLWidget makes Qt compose the
// whole top-level window through OpenGL on every repaint of any widget in it, which under
// llvmpipe costs more than the 3D frame itself; a raster window flushes only what changed.

#include <vtkGenericRenderWindowInteractor.h>
#include <vtkInteractorStyleTrackballCamera.h>
#include <vtkNew.h>

#include <QImage>
#include <QWidget>

#include "view3d/offscreen_renderer.h"

class vtkObject;

namespace ctr::ui::detail {

class SceneData;

class VtkImageWidget : public QWidget {
    Q_OBJECT
public:
    VtkImageWidget(SceneData& scene, QWidget* parent);
    ~VtkImageWidget() override;

    /// The scene changed: render a new frame at the next paint. Other paints (the widget
    /// exposed again after a menu closed over it, say) repaint the last frame without VTK.
    void requestFrame();

signals:
    void frameRendered(double milliseconds);
    /// OpenGL failed (no context or no framebuffer): the view should show its placeholder.
    void contextFailed(const QString& reason);

protected:
    bool event(QEvent* e) override;  // input goes to the VTK interactor (vtk_events.h)
    void paintEvent(QPaintEvent* e) override;
    void resizeEvent(QResizeEvent* e) override;

private:
    void onInteractorRender(vtkObject* caller, unsigned long event, void* callData);
    QSize deviceSize() const;

    SceneData& m_scene;
    OffscreenRenderer m_renderer;
    vtkNew<vtkGenericRenderWindowInteractor> m_interactor;
    vtkNew<vtkInteractorStyleTrackballCamera> m_style;
    bool m_failed = false;
    bool m_dirty = true;
};

}  // namespace ctr::ui::detail
