#pragma once
/// The 3D scene without a widget (issue 12, "3D view" export): the robot's estimated backbone
/// drawn as its tubes with the overlays, rendered offscreen into a QImage. BackboneView draws
/// its live view through one of these, so the live view and every export (GUI, ctrsense-cli
/// screenshot, later video and report) share one scene. No VTK type appears here.
///
/// Needs a QGuiApplication on a platform with OpenGL 3.2 core (xcb, under xvfb-run on a machine
/// without a display). Without OpenGL (Qt's offscreen platform) nothing is drawn: render()
/// returns a null image and says why, it never crashes. GUI thread only.
///
/// Units: the scene is in metres (world frame W, CONVENTIONS.md); only labels show millimetres.

#include <QImage>
#include <QPointF>
#include <QSize>
#include <QString>
#include <memory>
#include <optional>

#include "ctr/robot.h"
#include "ctr/snapshot.h"

namespace ctr::ui {

/// What the scene can show besides the estimate. Comparison: a second estimate of the same
/// sample (a re-estimated set, showComparison).
enum class SceneOverlay { Cosserat, Truth, Markers, TipFrame, BaseFrame, Grid, Gravity, Comparison };
/// Fixed camera directions, "up" against gravity (world +z without it): Front looks along +y_W,
/// Side along -x_W, Top down the gravity vector. Each fits the robot.
enum class CameraPreset { Iso, Front, Side, Top };

namespace detail {
class SceneData;
}

/// How an export is drawn, independent of any window.
struct ExportOptions {
    /// Device pixels, 1x1 up to kMaxExportSize.
    QSize size{1920, 1080};
    /// Empty: the camera as it is now (the live view's); else the preset fitted to this size.
    std::optional<CameraPreset> camera;
    /// Real alpha: ARGB32 with the background at alpha 0 and opaque things (the tubes) at 255;
    /// antialiased edges and thin lines in between. Else an opaque image on the view's gradient.
    bool transparent = false;
    /// FXAA over the whole frame, whatever the live view's setting.
    bool antiAliasing = true;
    /// The grid's scale bar (an L of 10, 20, 50 ... mm in the floor plane, labelled) even when
    /// the grid overlay is off.
    bool scaleBar = false;
    /// Burns "t = 12.345 s" into the bottom-right corner.
    std::optional<double> timestamp;
};

/// The largest export: 3840 x 2160 (issue 12).
inline constexpr int kMaxExportWidth = 3840;
inline constexpr int kMaxExportHeight = 2160;

class SceneRenderer {
public:
    SceneRenderer();
    ~SceneRenderer();
    SceneRenderer(const SceneRenderer&) = delete;
    SceneRenderer& operator=(const SceneRenderer&) = delete;

    /// False on Qt's offscreen platform, without a QGuiApplication, or when an OpenGL 3.2 core
    /// context cannot be made: then openGLProblem() says why. Probed once, then cached.
    static bool openGLAvailable();
    static QString openGLProblem();
    /// GL_RENDERER, empty without OpenGL.
    static QString openGLRenderer();
    /// The largest image edge rendered in one pass: min(GL_MAX_RENDERBUFFER_SIZE,
    /// GL_MAX_VIEWPORT_DIMS), or CTRSENSE_TEST_MAX_RENDER_SIZE (>= 64) when set, which forces
    /// the tiled path in tests. 0 without OpenGL.
    static int maxRenderSize();
    /// The largest pass render() uses: maxRenderSize(), at most 1024 (faster under software
    /// OpenGL).
    static int passSize();

    /// Tube diameters, lengths, base pose X_WB and gravity. The camera fits the robot at the
    /// next estimate.
    void setRobot(const ctr::Robot& robot);
    /// What the snapshot shows (estimate, Cosserat, truth, markers, q, t); updates the VTK
    /// points in place, cheap at 60 Hz.
    void showSnapshot(const ctr::Snapshot& s);
    /// A second estimate (base frame B, m) drawn as a line labelled `label`, until replaced,
    /// cleared or setRobot.
    void showComparison(const ctr::Backbone& b_B, const QString& label);
    void clearComparison();
    bool hasComparison() const;

    void setOverlayVisible(SceneOverlay o, bool visible);
    bool overlayVisible(SceneOverlay o) const;
    /// Points the camera from the preset's direction and fits the robot into a viewport of
    /// this aspect ratio (width / height).
    void setCameraPreset(CameraPreset p, double aspect);
    CameraPreset cameraPreset() const;
    /// Live-view FXAA (off by default); exports use ExportOptions::antiAliasing instead.
    void setAntiAliasing(bool on);
    bool antiAliasing() const;
    /// Greys the shape and shows `text` instead of the status line.
    void setStale(bool stale, const QString& text);
    bool isStale() const;

    /// The export: the scene at options.size, tiled where the size exceeds passSize()
    /// (tiles overlap by 16 px that are cut off, so FXAA sees across the seams). Text
    /// (read-out, warnings, legend, labels, time stamp) is painted by Qt after the 3D scene,
    /// at a size that grows with the image (an export reads like an 800 x 600 view,
    /// magnified). Leaves the live view's camera and settings as they were. A null image and
    /// `error` (one line) without OpenGL or for a size out of range.
    QImage render(const ExportOptions& options, QString* error = nullptr);
    /// The scene as the live view draws it (VTK's text, the live anti-aliasing) at `size`,
    /// opaque Format_RGB32; null without OpenGL or beyond 16384 pixels.
    QImage renderView(const QSize& size);
    /// Where the world point p_W (m) appears in an image of imageSize rendered now with the
    /// current camera: pixels, origin top-left, y down; NaN behind the camera. No OpenGL needed.
    QPointF projectWorldPoint(const ctr::Vec3& p_W, const QSize& imageSize) const;

    /// For BackboneView's widgets (ctr_ui_view3d only).
    detail::SceneData& scene();
    /// Drops the offscreen GL objects (before the GL context they belong to goes away).
    void releaseGraphics();

private:
    struct Impl;
    std::unique_ptr<Impl> m;
};

}  // namespace ctr::ui
