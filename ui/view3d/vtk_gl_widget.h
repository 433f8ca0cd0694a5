#pragma once
// Private to ctr_ui_view3d: VTK rendering into a QOpenGLWidget, following
// shared/spec/VTK-IN-QT6.md (Debian's QVTKOpenGLNativeWidget is built for Qt 5).
// The widget owns the on-screen vtkGenericOpenGLRenderWindow, its interactor and its actors;
// the scene's data and camera belong to BackboneView (SceneData).

#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkGenericRenderWindowInteractor.h>
#include <vtkInteractorStyleTrackballCamera.h>
#include <vtkNew.h>

#include <QMetaObject>
#include <QOpenGLWidget>
#include <memory>

class QOpenGLContext;
class QSurface;
class vtkObject;

namespace ctr::ui::detail {

class SceneActors;
class SceneData;

/// Renders `window` into the framebuffer bound now in `context` (current): VTK-IN-QT6.md
/// steps 5 and 6. Then sets alpha to 1 over `deviceSize`, so that the result is opaque.
void renderWindowNow(vtkGenericOpenGLRenderWindow* window, QOpenGLContext* context,
                     const QSize& deviceSize);

/// Settings every VTK window of ours needs (VTK-IN-QT6.md steps 2-3): Qt owns the context, VTK
/// blits into the framebuffer bound when it renders, no MSAA, wide lines drawn by VTK, and no
/// rendering until renderWindowNow() says so.
void configureVtkWindow(vtkGenericOpenGLRenderWindow* window);

/// Answers VTK's WindowMakeCurrentEvent / WindowIsCurrentEvent for a window rendering in
/// `context` on `surface`. Never QOpenGLWidget::makeCurrent(): that rebinds the widget's
/// framebuffer in the middle of VTK's passes (black image, GL 0x506).
void answerContextEvent(unsigned long event, void* callData, QOpenGLContext* context,
                        QSurface* surface);

class VtkGlWidget : public QOpenGLWidget {
    Q_OBJECT
public:
    VtkGlWidget(SceneData& scene, QWidget* parent);
    ~VtkGlWidget() override;

signals:
    void frameRendered(double milliseconds);
    /// The context Qt gave us cannot run VTK (not created, or older than OpenGL 3.2).
    void contextFailed(const QString& reason);

protected:
    void initializeGL() override;
    void resizeGL(int w, int h) override;
    void paintGL() override;

    bool event(QEvent* e) override;  // input goes to the VTK interactor (vtk_events.h)

private:
    void onWindowEvent(vtkObject* caller, unsigned long event, void* callData);
    void onInteractorRender(vtkObject* caller, unsigned long event, void* callData);
    void releaseGraphics();

    SceneData& m_scene;
    std::unique_ptr<SceneActors> m_actors;
    vtkNew<vtkGenericOpenGLRenderWindow> m_window;
    vtkNew<vtkGenericRenderWindowInteractor> m_interactor;
    vtkNew<vtkInteractorStyleTrackballCamera> m_style;
    QMetaObject::Connection m_contextGone;
    bool m_ready = false;  ///< initializeGL succeeded for the current context
};

}  // namespace ctr::ui::detail
