#pragma once
// Private to ctr_ui_view3d: an offscreen VTK window (VTK-IN-QT6.md step 9). Its own context,
// surface and VTK window with its own actors over the view's SceneData, so an image of any size
// needs neither the widget shown nor its size changed. Used by renderImage (exports) and by the
// image-presented live view (VtkImageWidget), which keeps one framebuffer across frames.

#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkNew.h>

#include <QImage>
#include <QOffscreenSurface>
#include <QOpenGLContext>
#include <QOpenGLFramebufferObject>
#include <QSize>
#include <QString>
#include <memory>
#include <vector>

namespace ctr::ui::detail {

class SceneActors;
class SceneData;

/// How much an export's text grows with its size: an export reads like the view at 800 x 600,
/// magnified (1 to 4), instead of shrinking its labels to specks.
double exportTextScale(const QSize& size);

class OffscreenRenderer {
public:
    /// onScreen: draw what only an interactive view shows (the mouse help).
    explicit OffscreenRenderer(SceneData& scene, bool onScreen = false);
    ~OffscreenRenderer();
    OffscreenRenderer(const OffscreenRenderer&) = delete;
    OffscreenRenderer& operator=(const OffscreenRenderer&) = delete;

    /// The scene as it is now at `size` device pixels; a null image if OpenGL fails. Text at
    /// `dpi`; 0 scales it with the image (an export reads like the view at 800 x 600,
    /// magnified). The framebuffer is kept for the next call of the same size. The image is
    /// opaque ARGB32_Premultiplied, rows top-down.
    QImage render(const QSize& size, int dpi = 0);
    /// The same for a live view, without allocating per frame: renders into an image kept here
    /// and reused while the size stays (Format_RGB32, opaque, rows top-down, the widget's
    /// devicePixelRatio; text at 72 * devicePixelRatio dpi). Null if OpenGL fails. Valid until
    /// the next call.
    const QImage& renderFrame(const QSize& size, qreal devicePixelRatio);
    /// renderFrame's last image (null before the first).
    const QImage& lastFrame() const { return m_frame; }
    /// min(GL_MAX_RENDERBUFFER_SIZE, GL_MAX_VIEWPORT_DIMS) of this renderer's context; 0 if
    /// OpenGL fails.
    int maxFramebufferSize();
    /// Why the last render() or renderFrame() failed (empty after a good one).
    const QString& error() const { return m_error; }
    /// The VTK window (for an interactor; its size follows the last render()).
    vtkGenericOpenGLRenderWindow* window() { return m_window; }

private:
    bool ensureContext();
    /// Makes the context current, sizes the framebuffer, renders; the framebuffer stays bound
    /// and the context current when it returns true.
    bool renderToFramebuffer(const QSize& size, int dpi);
    void onWindowEvent(vtkObject* caller, unsigned long event, void* data);

    SceneData& m_scene;
    std::unique_ptr<SceneActors> m_actors;
    vtkNew<vtkGenericOpenGLRenderWindow> m_window;
    std::unique_ptr<QOpenGLContext> m_context;
    std::unique_ptr<QOffscreenSurface> m_surface;
    std::unique_ptr<QOpenGLFramebufferObject> m_fbo;  // kept while the size stays
    QString m_error;
    QImage m_frame;                  // renderFrame's image
    std::vector<unsigned char> m_rows;  // renderFrame's read-back, bottom-up
    bool m_ready = false;
    bool m_failed = false;
};

}  // namespace ctr::ui::detail
