#pragma once
/// The live 3D view of the robot: the estimated backbone drawn as the robot's tubes, with
/// overlays for the Cosserat estimate, the simulator's truth, tracked markers and frames.
/// VTK renders into our own QOpenGLWidget (shared/spec/VTK-IN-QT6.md); no VTK type appears here.
///
/// Units: the scene is in metres (world frame W, CONVENTIONS.md); only labels show millimetres.
/// GUI thread only, like every QWidget.

#include <QColor>
#include <QImage>
#include <QPointF>
#include <QSize>
#include <QWidget>
#include <memory>

#include "ctr/robot.h"
#include "ctr/snapshot.h"
#include "view3d/scene_renderer.h"

class QSurfaceFormat;

namespace ctr::ui {

class BackboneView : public QWidget {
    Q_OBJECT
public:
    /// The scene's overlays and camera presets (scene_renderer.h: the view draws through a
    /// SceneRenderer, the one scene of the live view and the exports).
    using Overlay = ::ctr::ui::SceneOverlay;
    using CameraPreset = ::ctr::ui::CameraPreset;

    /// How the live view reaches the screen. OpenGLWidget: VTK draws into a QOpenGLWidget (the
    /// way for hardware OpenGL). Image: VTK draws offscreen in its own context and a raster
    /// widget paints the frame (the way for software OpenGL: with a QOpenGLWidget in it, Qt
    /// composes the whole window through OpenGL whenever any widget repaints, which under
    /// llvmpipe costs more than the 3D frame). Either way the inner widget is named
    /// "backboneViewSurface".
    enum class Presentation { OpenGLWidget, Image };

    /// A view presented the defaultPresentation() way.
    explicit BackboneView(QWidget* parent = nullptr);
    BackboneView(Presentation presentation, QWidget* parent);
    ~BackboneView() override;

    /// CTRSENSE_3D_PRESENTATION=gl or =image if set; otherwise Image when the OpenGL renderer
    /// is a software one (llvmpipe, softpipe, swrast), OpenGLWidget when it is hardware.
    static Presentation defaultPresentation();
    /// The OpenGL renderer's name (GL_RENDERER), empty without OpenGL.
    static QString openGLRenderer();
    /// How this view is presented (meaningless for a placeholder).
    Presentation presentation() const;

    /// The surface format VTK needs: OpenGL 3.2 core, 24-bit depth, 8-bit stencil, no
    /// multisampling (VTK antialiases itself when asked).
    static QSurfaceFormat surfaceFormat();
    /// Sets surfaceFormat() as Qt's default. Call before the QApplication is constructed
    /// (VTK-IN-QT6.md step 1): the window that composes a QOpenGLWidget shares its context.
    static void setDefaultSurfaceFormat();
    /// False on Qt's offscreen platform or when an OpenGL 3.2 core context cannot be created.
    /// Needs a QGuiApplication; the answer is probed once and then cached.
    static bool openGLAvailable();
    /// True when the view shows the "3D view unavailable (no OpenGL)" placeholder.
    bool isPlaceholder() const;

    /// Tube diameters, lengths, base pose X_WB and gravity. Resets the camera to fit the robot.
    void setRobot(const ctr::Robot& robot);
    /// Copies what it draws from the snapshot (Algorithm 1 estimate s.estimate, s.cosserat,
    /// s.truth, s.markers, the configuration s.q); GUI thread only; cheap at 60 Hz: updates the
    /// existing VTK points in place, never rebuilds actors per frame; schedules a repaint.
    void showSnapshot(const ctr::Snapshot& s);

    /// A second estimate of the shown sample (base frame B, m), drawn as a line in
    /// overlayColor(Comparison) with `label` in the legend, until replaced or cleared. Kept
    /// across showSnapshot (the caller sets it per frame) and dropped by setRobot.
    void showComparison(const ctr::Backbone& b_B, const QString& label);
    void clearComparison();
    bool hasComparison() const;

    void setOverlayVisible(Overlay o, bool visible);
    bool overlayVisible(Overlay o) const;

    /// Looks at the robot from a fixed direction, "up" against gravity (world +z without it):
    /// Front looks along +y_W, Side along -x_W, Top down the gravity vector. Fits the robot.
    /// Keyboard on the view: 1 iso, 2 front, 3 side, 4 top, R reset.
    void setCameraPreset(CameraPreset p);
    CameraPreset cameraPreset() const;
    /// Fits the robot (the last estimate, or the fully extended robot before one) into the view
    /// from the current preset's direction.
    void resetView();

    /// FXAA anti-aliasing, off by default: software OpenGL loses frame rate to it.
    void setAntiAliasing(bool on);
    /// Marks the shown estimate stale (greyed, `text` instead of the status line; see
    /// ctr::isStale and ui::staleText) or live again.
    void setStale(bool stale, const QString& text = {});
    bool isStale() const;
    bool antiAliasing() const;

    /// Renders the current scene offscreen at `size` in device pixels (independent of the
    /// widget's size; for screenshots and tests); a null QImage when there is no OpenGL.
    QImage renderImage(const QSize& size);
    /// An export of the current scene (SceneRenderer::render: any size up to 3840 x 2160, tiled
    /// past the GL limit, transparency, anti-aliasing, scale bar, time stamp). The camera "as
    /// now" is this view's. A null image and `error` on failure (a placeholder: no OpenGL).
    QImage exportImage(const ExportOptions& options, QString* error = nullptr);
    /// The time of the snapshot shown (Snapshot::t, s), for an export's time stamp.
    double shownTime() const;
    /// Where the world point p_W (m) appears in an image of `imageSize` rendered now with the
    /// current camera: pixels, origin top-left, y down. NaN coordinates if it is behind the
    /// camera. Pure geometry; works without OpenGL.
    QPointF projectWorldPoint(const ctr::Vec3& p_W, const QSize& imageSize) const;

    /// One colour per tube, innermost (0) first (also used by the GUI's tube controls legend).
    /// Indices beyond the palette wrap around.
    static QColor tubeColor(int tube);
    /// Colours of the overlays, for legends outside the view.
    static QColor overlayColor(Overlay o);

signals:
    /// After each on-screen frame: the time VTK took to render it, ms.
    void frameRendered(double milliseconds);

protected:
    void keyPressEvent(QKeyEvent* event) override;

private:
    void switchToPlaceholder(const QString& reason);

    struct Impl;
    std::unique_ptr<Impl> m_impl;
};

}  // namespace ctr::ui
