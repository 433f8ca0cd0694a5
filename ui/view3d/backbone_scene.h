#pragma once
// Private to ctr_ui_view3d: BackboneView's VTK scene.
//
// SceneData is the CPU side: points, cells and filters that snapshots update in place, the
// overlay switches and the one camera. SceneActors draws a SceneData in one render window: the
// widget's, or the offscreen window of renderImage. Mappers and actors hold GL objects of one
// context (VAOs are never shared between contexts), so each window gets its own actors, all fed
// from the same filters: the two windows always show the same data and the same camera.

#include <vtkActor.h>
#include <vtkArrowSource.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkGlyph3D.h>
#include <vtkMatrix4x4.h>
#include <vtkNew.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkRenderer.h>
#include <vtkSphereSource.h>
#include <vtkTextActor.h>
#include <vtkTubeFilter.h>
#include <vtkUnsignedCharArray.h>

#include <array>
#include <string>
#include <vector>

#include "ctr/robot.h"
#include "ctr/snapshot.h"
#include "view3d/backbone_view.h"

class vtkRenderWindow;
class QPainter;

namespace ctr::ui::detail {

inline constexpr int kOverlayCount = 8;

inline int overlayIndex(BackboneView::Overlay o) {
    return static_cast<int>(o);
}

/// A polyline (or a set of lines) whose points and cells are rewritten in place.
struct LineGeometry {
    vtkNew<vtkPoints> points;
    vtkNew<vtkCellArray> lines;
    vtkNew<vtkPolyData> poly;

    LineGeometry();
    void clear();
    /// Marks rewritten points and cells modified and drops the cell map vtkPolyData builds for
    /// random access, which would still describe the old cells.
    void commit();
    bool empty() const { return lines->GetNumberOfCells() == 0; }
};

class SceneData {
public:
    SceneData();

    void setRobot(const Robot& robot);
    void update(const Snapshot& s);
    /// The second estimate's backbone (base frame B), drawn as a line in the Comparison colour
    /// until the next call; nullptr or fewer than two finite joints clears it. `label` names it
    /// in the legend.
    void setComparison(const Backbone* b_B, const std::string& label);

    /// Points the shared camera from the preset's direction at the robot and fits it, for a
    /// viewport of this aspect ratio (width / height).
    void applyPreset(BackboneView::CameraPreset preset, double aspect);
    /// World point -> pixel of an image of width x height (origin top-left); NaN if behind.
    void project(const Vec3& p_W, int width, int height, double& x, double& y) const;

    const Robot& robot() const { return m_robot; }
    bool hasShape() const { return m_shapeCount >= 2; }

    std::array<bool, kOverlayCount> visible{};
    bool antiAliasing = false;
    BackboneView::CameraPreset preset = BackboneView::CameraPreset::Iso;
    double lastAspect = 4.0 / 3.0;  ///< the on-screen viewport's, for resetView
    bool fitPending = true;         ///< fit the camera to the first shape after setRobot

    vtkNew<vtkCamera> camera;

    // Per-snapshot geometry (world frame, m).
    std::array<LineGeometry, kMaxTubes> tubes;
    std::array<vtkNew<vtkTubeFilter>, kMaxTubes> tubeFilters;
    LineGeometry cosserat;
    LineGeometry comparison;  ///< a second estimate of the same sample (a re-estimated set)
    LineGeometry truth;  ///< dashes: one 2-point cell per dash piece
    vtkNew<vtkPoints> markerPoints;
    vtkNew<vtkPolyData> markerPoly;
    vtkNew<vtkSphereSource> markerSphere;
    vtkNew<vtkGlyph3D> markerGlyphs;
    LineGeometry markerErrors;
    vtkNew<vtkMatrix4x4> tipMatrix;

    // Per-robot geometry.
    vtkNew<vtkPolyData> baseAxes;  ///< in B, 20 mm, coloured x y z
    vtkNew<vtkTubeFilter> baseAxesTubes;
    vtkNew<vtkMatrix4x4> baseMatrix;
    vtkNew<vtkPolyData> tipAxes;  ///< in the tip frame, 15 mm
    vtkNew<vtkTubeFilter> tipAxesTubes;
    vtkNew<vtkPolyData> grid;
    vtkNew<vtkPolyData> scaleBar;
    vtkNew<vtkArrowSource> arrow;
    vtkNew<vtkMatrix4x4> gravityMatrix;
    std::array<Vec3, 3> axisLabelPos_W{};
    Vec3 scaleLabelPos_W = Vec3::Zero();
    Vec3 gravityLabelPos_W = Vec3::Zero();
    std::string scaleLabel;
    std::string gridLabel;
    bool hasGravity = true;

    // Per-snapshot state and text.
    double shownT = 0;  ///< the shown snapshot's time, s (an export's time stamp)
    bool hasCosserat = false;
    bool hasComparison = false;
    std::string comparisonLabel;
    bool hasTruth = false;
    bool hasMarkers = false;
    std::string hud;
    std::string status;
    /// The source fell silent (ctr::isStale): the shape is greyed and staleText replaces the
    /// status line, until the next live snapshot.
    bool stale = false;
    std::string staleText;

    // How the next render draws (SceneRenderer::render sets them for an export and restores
    // them): the live view's defaults.
    /// VTK draws the text (read-out, warnings, legend, labels); an export paints it with Qt.
    bool vtkText = true;
    /// The grid's scale bar and its label even when the grid overlay is off.
    bool forceScaleBar = false;
    /// Background, RGB 0..1: a vertical gradient from bottom to top, or one colour (bottom)
    /// when gradient is false.
    bool gradient = true;
    std::array<double, 3> backgroundBottom{0.09, 0.10, 0.12};
    std::array<double, 3> backgroundTop{0.22, 0.24, 0.27};
    static constexpr std::array<double, 3> kBackgroundBottom{0.09, 0.10, 0.12};
    static constexpr std::array<double, 3> kBackgroundTop{0.22, 0.24, 0.27};

    /// The legend's lines, top-right, in order: Cosserat, comparison, truth, markers; `shown`
    /// for what is drawn now. The text is ASCII (VTK's embedded font): the comparison's label
    /// with '?' for anything else.
    struct LegendLine {
        bool shown = false;
        BackboneView::Overlay overlay = BackboneView::Overlay::Cosserat;
        std::string text;
    };
    std::array<LegendLine, 4> legend() const;
    /// Whether the scale bar (and its label) is drawn now.
    bool scaleBarShown() const { return visible[overlayIndex(BackboneView::Overlay::Grid)] || forceScaleBar; }

private:
    void buildAxes(vtkPolyData* poly, double length);
    void buildGrid();
    void fitBounds(double bounds[6]) const;

    Robot m_robot;
    Vec3 m_up_W{0, 0, 1};                    ///< against gravity
    Vec3 m_front_W{0, 1, 0};                 ///< horizontal, the Front preset looks along it
    Vec3 m_right_W{1, 0, 0};                 ///< horizontal, m_front_W x m_up_W
    std::array<Vec3, 3> m_scaleBarEnds_W{};  ///< corner and arm ends: kept in view by a fit
    std::array<Vec3, 2> m_gravityEnds_W{};
    std::vector<Vec3> m_shape_W;  ///< joints of the drawn shape, world frame
    std::vector<double> m_shapeS;
    int m_shapeCount = 0;
};

/// Paints the scene's text with Qt over an image of `size` rendered with scene.vtkText false
/// (an export; tiles cannot cut text that Qt draws once): the base axis, scale bar and gravity
/// labels at their world points, the read-out, the warning, the grid label, the legend and,
/// when not empty, `timestamp` bottom-right. Sizes are VTK's on screen times `scale`.
void paintSceneText(QPainter& p, const SceneData& scene, const QSize& size, double scale,
                    const std::string& timestamp);

/// One render window's props for a SceneData: layer 0 holds the robot and the scene, layer 1
/// (depth cleared, colour kept) the thin overlay curves and markers, so that they stay visible
/// inside the opaque tubes they follow.
class SceneActors {
public:
    SceneActors(SceneData& scene, bool onScreen);

    void addTo(vtkRenderWindow* window);
    /// Copies visibility, text and settings from the scene: call before each render.
    /// viewportWidth in pixels at 72 dpi (logical pixels), for what fits as text.
    void sync(const SceneData& scene, int viewportWidth);
    /// Near and far planes around everything visible in both layers (they share the camera).
    void resetClippingRange();

    vtkNew<vtkRenderer> main;
    vtkNew<vtkRenderer> overlay;

private:
    bool m_onScreen;
    std::array<vtkNew<vtkActor>, kMaxTubes> m_tubes;
    vtkNew<vtkActor> m_cosserat, m_comparison, m_truth, m_markers, m_markerErrors;
    vtkNew<vtkActor> m_baseAxes, m_tipAxes, m_grid, m_scaleBar, m_gravity;
    // Labels of 3D things are 2D text anchored at world points: vtkBillboardTextActor3D costs
    // about 2 ms per label per frame under llvmpipe (5 labels halved the frame rate).
    std::array<vtkNew<vtkTextActor>, 3> m_axisLabels;
    vtkNew<vtkTextActor> m_scaleLabel, m_gravityLabel;
    vtkNew<vtkTextActor> m_hud, m_status, m_gridLabel, m_help;
    std::array<vtkNew<vtkTextActor>, 4> m_legend;  ///< Cosserat, comparison, truth, markers
};

}  // namespace ctr::ui::detail
