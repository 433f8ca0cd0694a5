#pragma once
// Private to ctr_ui_view3d: renderImage's offscreen window (VTK-IN-QT6.md step 9). Its own
// context, surface and VTK window with its own actors over the view's SceneData, so an image of
// any size needs neither the widget shown nor its size changed.

#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkNew.h>

#include <QImage>
#include <QOffscreenSurface>
#include <QOpenGLContext>
#include <QSize>
#include <memory>

namespace ctr::ui::detail {

class SceneActors;
class SceneData;

class OffscreenRenderer {
public:
    explicit OffscreenRenderer(SceneData& scene);
    ~OffscreenRenderer();
    OffscreenRenderer(const OffscreenRenderer&) = delete;
    OffscreenRenderer& operator=(const OffscreenRenderer&) = delete;

    /// The scene as it is now at `size` device pixels; a null image if OpenGL fails.
    QImage render(const QSize& size);

private:
    bool ensureContext();
    void onWindowEvent(vtkObject* caller, unsigned long event, void* data);

    SceneData& m_scene;
    std::unique_ptr<SceneActors> m_actors;
    vtkNew<vtkGenericOpenGLRenderWindow> m_window;
    std::unique_ptr<QOpenGLContext> m_context;
    std::unique_ptr<QOffscreenSurface> m_surface;
    bool m_ready = false;
    bool m_failed = false;
};

}  // namespace ctr::ui::detail
