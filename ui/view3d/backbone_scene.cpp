#include "view3d/backbone_scene.h"

#include <vtkCullerCollection.h>
#include <vtkMath.h>
#include <vtkPointData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderWindow.h>
#include <vtkTextProperty.h>

#include <QColor>
#include <QFont>
#include <QFontMetricsF>
#include <QPainter>
#include <QString>
#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "common/status_text.h"

namespace ctr::ui::detail {

namespace {

using Overlay = BackboneView::Overlay;
using CameraPreset = BackboneView::CameraPreset;

constexpr double kMm = 1e-3;
constexpr double kGridCell = 10 * kMm;  // the "grid 10 mm" label says so
constexpr double kBaseAxisLength = 20 * kMm;
constexpr double kTipAxisLength = 15 * kMm;
constexpr double kMarkerRadius = 0.8 * kMm;  // a few times the tracker's 0.235 mm noise
constexpr double kDashOn = 3 * kMm;          // truth curve: 3 mm dashes, 2 mm gaps
constexpr double kDashOff = 2 * kMm;
// Joints closer than this (m of arc) to the previous point are dropped: a near-duplicate makes
// vtkTubeFilter's sliding normals degenerate.
constexpr double kArcEpsilon = 1e-6;
constexpr double kMinTubeLength = 1e-5;  // a tube less than 10 um in front of the base is absent

const unsigned char kAxisColors[3][3] = {{230, 70, 60}, {70, 200, 90}, {80, 130, 245}};

void setColor(vtkActor* actor, const QColor& c) {
    actor->GetProperty()->SetColor(c.redF(), c.greenF(), c.blueF());
}

void setTextColor(vtkTextProperty* p, const QColor& c) {
    p->SetColor(c.redF(), c.greenF(), c.blueF());
}

void setMatrix(vtkMatrix4x4* m, const Mat3& R, const Vec3& p) {
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) m->SetElement(r, c, R(r, c));
        m->SetElement(r, 3, p(r));
        m->SetElement(3, r, 0.0);
    }
    m->SetElement(3, 3, 1.0);
    m->Modified();
}

vtkIdType insertPoint(vtkPoints* points, const Vec3& p) {
    return points->InsertNextPoint(p.x(), p.y(), p.z());
}

void insertSegment(LineGeometry& g, const Vec3& a, const Vec3& b) {
    const vtkIdType ia = insertPoint(g.points, a);
    const vtkIdType ib = insertPoint(g.points, b);
    g.lines->InsertNextCell(2);
    g.lines->InsertCellPoint(ia);
    g.lines->InsertCellPoint(ib);
}

/// Position at arc length `sq` on the polyline (s[k], p[k]), linear between joints, clamped.
Vec3 pointAtArc(const double* s, const Vec3* p, int n, double sq) {
    const int k = static_cast<int>(std::lower_bound(s, s + n, sq) - s);
    if (k <= 0) return p[0];
    if (k >= n) return p[n - 1];
    const double ds = s[k] - s[k - 1];
    const double w = ds > 0 ? (sq - s[k - 1]) / ds : 1.0;
    return p[k - 1] + w * (p[k] - p[k - 1]);
}

/// The point of the polyline p[0..n) nearest to x.
Vec3 nearestOnPolyline(const Vec3* p, int n, const Vec3& x) {
    Vec3 best = p[0];
    double bestD2 = (x - p[0]).squaredNorm();
    for (int k = 1; k < n; ++k) {
        const Vec3 d = p[k] - p[k - 1];
        const double l2 = d.squaredNorm();
        const double t = l2 > 0 ? std::clamp((x - p[k - 1]).dot(d) / l2, 0.0, 1.0) : 0.0;
        const Vec3 c = p[k - 1] + t * d;
        const double d2 = (x - c).squaredNorm();
        if (d2 < bestD2) {
            bestD2 = d2;
            best = c;
        }
    }
    return best;
}

/// The largest of 5, 10, 20, 50, ... mm not above `limit` (m).
double niceLength(double limit) {
    static const double kSteps[] = {0.5, 0.2, 0.1, 0.05, 0.02, 0.01, 0.005};
    for (double l : kSteps)
        if (l <= limit) return l;
    return kSteps[6];
}

void styleLabel(vtkTextProperty* p, int size, const QColor& c) {
    p->SetFontSize(size);
    setTextColor(p, c);
    p->SetFontFamilyToArial();
    p->ShadowOff();
}

}  // namespace

// ------------------------------------------------------------------------------------------

LineGeometry::LineGeometry() {
    poly->SetPoints(points);
    poly->SetLines(lines);
}

void LineGeometry::clear() {
    points->Reset();
    lines->Reset();
    commit();
}

void LineGeometry::commit() {
    points->Modified();
    lines->Modified();
    poly->DeleteCells();
    poly->Modified();
}

// ------------------------------------------------------------------------------------------

SceneData::SceneData() {
    visible.fill(true);

    for (int i = 0; i < kMaxTubes; ++i) {
        vtkTubeFilter* f = tubeFilters[i];
        f->SetInputData(tubes[i].poly);
        f->SetNumberOfSides(24);
        f->CappingOn();
        f->SidesShareVerticesOn();
        f->SetRadius(0.5 * kMm);
    }

    markerPoly->SetPoints(markerPoints);
    markerSphere->SetRadius(kMarkerRadius);
    markerSphere->SetThetaResolution(12);
    markerSphere->SetPhiResolution(8);
    markerGlyphs->SetInputData(markerPoly);
    markerGlyphs->SetSourceConnection(markerSphere->GetOutputPort());
    markerGlyphs->ScalingOff();
    markerGlyphs->OrientOff();

    buildAxes(baseAxes, kBaseAxisLength);
    baseAxesTubes->SetInputData(baseAxes);
    baseAxesTubes->SetRadius(0.6 * kMm);
    baseAxesTubes->SetNumberOfSides(12);
    baseAxesTubes->CappingOn();
    buildAxes(tipAxes, kTipAxisLength);
    tipAxesTubes->SetInputData(tipAxes);
    tipAxesTubes->SetRadius(0.5 * kMm);
    tipAxesTubes->SetNumberOfSides(12);
    tipAxesTubes->CappingOn();

    arrow->SetTipResolution(24);
    arrow->SetShaftResolution(24);
    arrow->SetTipLength(0.3);
    arrow->SetTipRadius(0.08);
    arrow->SetShaftRadius(0.025);

    camera->SetViewAngle(30.0);
    setRobot(Robot{});
}

void SceneData::buildAxes(vtkPolyData* poly, double length) {
    vtkNew<vtkPoints> pts;
    vtkNew<vtkCellArray> cells;
    vtkNew<vtkUnsignedCharArray> colors;
    colors->SetNumberOfComponents(3);
    colors->SetName("colors");
    for (int a = 0; a < 3; ++a) {
        Vec3 tip = Vec3::Zero();
        tip(a) = length;
        const vtkIdType i0 = insertPoint(pts, Vec3::Zero());
        const vtkIdType i1 = insertPoint(pts, tip);
        cells->InsertNextCell(2);
        cells->InsertCellPoint(i0);
        cells->InsertCellPoint(i1);
        colors->InsertNextTypedTuple(kAxisColors[a]);
        colors->InsertNextTypedTuple(kAxisColors[a]);
    }
    poly->SetPoints(pts);
    poly->SetLines(cells);
    poly->GetPointData()->SetScalars(colors);
}

void SceneData::setRobot(const Robot& robot) {
    m_robot = robot;
    const Vec3& g = robot.gravity_W;
    hasGravity = g.norm() > 1e-9;
    m_up_W = hasGravity ? Vec3(-g.normalized()) : Vec3::UnitZ();
    // Front looks along world y made horizontal (x if y is vertical), so that with the default
    // pose and gravity x points right and z up, the plane the tubes bend in at alpha = 0.
    Vec3 front = Vec3::UnitY() - Vec3::UnitY().dot(m_up_W) * m_up_W;
    if (front.norm() < 1e-6) front = Vec3::UnitX() - Vec3::UnitX().dot(m_up_W) * m_up_W;
    m_front_W = front.normalized();
    m_right_W = m_front_W.cross(m_up_W);

    for (int i = 0; i < kMaxTubes && i < robot.tubeCount(); ++i)
        tubeFilters[i]->SetRadius(std::max(0.5 * robot.tubes[i].outerDiameter, 0.05 * kMm));

    setMatrix(baseMatrix, robot.X_WB.R, robot.X_WB.p);
    for (int a = 0; a < 3; ++a)
        axisLabelPos_W[a] = robot.X_WB.apply(Vec3::Unit(a) * (kBaseAxisLength + 4 * kMm));
    // z runs inside the tubes: its label goes beside them, where it is not blue on blue.
    axisLabelPos_W[2] = robot.X_WB.apply(Vec3(-6 * kMm, -6 * kMm, kBaseAxisLength));
    buildGrid();

    for (LineGeometry& t : tubes) t.clear();
    cosserat.clear();
    comparison.clear();
    truth.clear();
    markerErrors.clear();
    markerPoints->Reset();
    markerPoints->Modified();
    markerPoly->Modified();
    hasCosserat = hasComparison = hasTruth = hasMarkers = false;
    m_shapeCount = 0;
    hud = robot.tubeCount() > 0 ? "waiting for the first estimate" : "";
    status.clear();
    fitPending = true;
}

void SceneData::buildGrid() {
    double maxLength = 0, maxCurved = 0;
    for (const Tube& t : m_robot.tubes) {
        maxLength = std::max(maxLength, t.length());
        maxCurved = std::max(maxCurved, t.curvedLength);
    }
    if (maxLength <= 0) maxLength = 0.1;

    // The grid lies across gravity, below anything the robot can reach: the straight part only
    // goes down as far as the base axis points down, the curved part can bend down from it.
    const Vec3 base = m_robot.X_WB.p;
    const Vec3 zB = m_robot.X_WB.R.col(2);
    const Vec3 down = -m_up_W;
    const double c = down.dot(zB);
    const double drop =
        std::max(0.0, c) * maxLength + std::sqrt(std::max(0.0, 1 - c * c)) * maxCurved;
    const Vec3 horizontal = zB - zB.dot(m_up_W) * m_up_W;
    const Vec3 centre = base + down * (drop + kGridCell) + horizontal * (0.5 * maxLength);
    const double reach = 0.35 * maxLength + 0.5 * maxLength * horizontal.norm();
    const int half = std::clamp(static_cast<int>(std::ceil(reach / kGridCell)), 5, 100);
    const double H = half * kGridCell;

    vtkNew<vtkPoints> pts;
    vtkNew<vtkCellArray> cells;
    vtkNew<vtkUnsignedCharArray> colors;
    colors->SetNumberOfComponents(3);
    colors->SetName("colors");
    const unsigned char minor[3] = {66, 70, 78};
    const unsigned char major[3] = {110, 116, 128};  // every 50 mm
    for (int dir = 0; dir < 2; ++dir) {
        const Vec3& along = dir == 0 ? m_right_W : m_front_W;
        const Vec3& across = dir == 0 ? m_front_W : m_right_W;
        for (int j = -half; j <= half; ++j) {
            const Vec3 o = centre + across * (j * kGridCell);
            const vtkIdType a = insertPoint(pts, o - along * H);
            const vtkIdType b = insertPoint(pts, o + along * H);
            cells->InsertNextCell(2);
            cells->InsertCellPoint(a);
            cells->InsertCellPoint(b);
            const unsigned char* col = j % 5 == 0 ? major : minor;
            colors->InsertNextTypedTuple(col);
            colors->InsertNextTypedTuple(col);
        }
    }
    grid->SetPoints(pts);
    grid->SetLines(cells);
    grid->GetPointData()->SetScalars(colors);
    gridLabel = "grid 10 mm";

    // An L-shaped scale bar on the grid, left of and in front of the base, one arm along each
    // grid direction, so that it reads in the front, side and top views alike without crossing
    // the robot's foot in any of them.
    const double len = niceLength(std::min(0.25 * maxLength, H));
    const Vec3 lift = m_up_W * (0.3 * kMm);  // above the grid lines, not fighting them
    const Vec3 baseOnGrid = base + down * (down.dot(centre - base));
    const double inset = len + 2 * kGridCell;
    const Vec3 corner = baseOnGrid - m_right_W * inset - m_front_W * inset + lift;
    vtkNew<vtkPoints> sp;
    vtkNew<vtkCellArray> sc;
    auto seg = [&](const Vec3& a, const Vec3& b) {
        const vtkIdType ia = insertPoint(sp, a);
        const vtkIdType ib = insertPoint(sp, b);
        sc->InsertNextCell(2);
        sc->InsertCellPoint(ia);
        sc->InsertCellPoint(ib);
    };
    const double tick = 2.5 * kMm;
    seg(corner, corner + m_right_W * len);
    seg(corner, corner + m_front_W * len);
    seg(corner + m_right_W * len - m_front_W * tick, corner + m_right_W * len + m_front_W * tick);
    seg(corner + m_front_W * len - m_right_W * tick, corner + m_front_W * len + m_right_W * tick);
    seg(corner - m_front_W * tick, corner + m_front_W * tick);
    seg(corner - m_right_W * tick, corner + m_right_W * tick);
    m_scaleBarEnds_W = {corner, corner + m_right_W * len, corner + m_front_W * len};
    scaleBar->SetPoints(sp);
    scaleBar->SetLines(sc);
    scaleLabel = QString("%1 mm").arg(std::lround(len / kMm)).toStdString();
    scaleLabelPos_W =
        corner + m_right_W * (0.5 * len) - m_front_W * (12 * kMm) - m_up_W * (5 * kMm);

    // Gravity arrow left of and in front of the base (clear of the robot in the front and the
    // side view), pointing along g_W.
    const double arrowLength = std::clamp(0.12 * maxLength, 15 * kMm, 50 * kMm);
    const Vec3 start = base - (m_right_W + m_front_W) * (0.15 * maxLength) +
                       m_up_W * (arrowLength + 0.05 * maxLength);
    Mat3 A;
    A.col(0) = down;
    A.col(1) = m_right_W;
    A.col(2) = down.cross(m_right_W);
    setMatrix(gravityMatrix, A * arrowLength, start);
    m_gravityEnds_W = {start, start + down * arrowLength};
    gravityLabelPos_W = start + m_up_W * (5 * kMm);
}

void SceneData::update(const Snapshot& s) {
    shownT = s.t;
    // The tubes follow Algorithm 1's estimate; a Cosserat-only pipeline draws them along the
    // Cosserat estimate instead. Only an ok estimate is one (ctr/status.h): a non-ok sample's
    // backbone, should a snapshot carry one, is never drawn as the robot.
    const Backbone* shape = nullptr;
    DrawnShape drawn = DrawnShape::None;
    if (s.status == EstimateStatus::Ok && s.estimate.count >= 2) {
        shape = &s.estimate;
        drawn = DrawnShape::Algorithm1;
    } else if (s.model != EstimatorModel::Algorithm1 && s.cosserat.count >= 2) {
        shape = &s.cosserat;  // published only when its solve converged
        drawn = DrawnShape::Cosserat;
    }

    m_shapeCount = 0;
    if (shape) {
        const int n = std::min(
            {shape->count, static_cast<int>(shape->p_B.size()), static_cast<int>(shape->s.size())});
        // Grows once to the snapshot's capacity, then reused.
        if (static_cast<int>(m_shape_W.size()) < n) {
            m_shape_W.resize(static_cast<size_t>(n));
            m_shapeS.resize(static_cast<size_t>(n));
        }
        bool finite = true;
        for (int k = 0; k < n; ++k) {
            m_shape_W[k] = m_robot.X_WB.apply(shape->p_B[k]);
            m_shapeS[k] = shape->s[k];
            finite = finite && m_shape_W[k].allFinite() && std::isfinite(m_shapeS[k]);
        }
        // A non-finite estimate is reported by its status; drawing it would wreck the camera's
        // clipping range.
        m_shapeCount = finite ? n : 0;
        if (!finite) {
            shape = nullptr;
            drawn = DrawnShape::None;
        }
    }

    // Tube i occupies arc lengths [max(0, beta_i), min(beta_i + L_i, s_tip)] (CONVENTIONS.md).
    const int n = m_shapeCount;
    const double sTip = n > 0 ? m_shapeS[n - 1] : 0.0;
    for (int i = 0; i < kMaxTubes; ++i) {
        LineGeometry& g = tubes[i];
        g.points->Reset();
        g.lines->Reset();
        if (i < m_robot.tubeCount() && n >= 2) {
            const double beta = i < s.q.tubeCount ? s.q.beta[i] : 0.0;
            const double a = std::max(0.0, beta);
            const double b = std::min(beta + m_robot.tubes[i].length(), sTip);
            if (b - a > kMinTubeLength) {
                const double* sj = m_shapeS.data();
                const Vec3* pj = m_shape_W.data();
                const vtkIdType first = insertPoint(g.points, pointAtArc(sj, pj, n, a));
                double lastS = a;
                for (int k = 0; k < n; ++k) {
                    if (sj[k] > lastS + kArcEpsilon && sj[k] < b - kArcEpsilon) {
                        insertPoint(g.points, pj[k]);
                        lastS = sj[k];
                    }
                }
                const vtkIdType last = insertPoint(g.points, pointAtArc(sj, pj, n, b));
                g.lines->InsertNextCell(static_cast<int>(last - first + 1));
                for (vtkIdType j = first; j <= last; ++j) g.lines->InsertCellPoint(j);
            }
        }
        g.commit();
    }

    // Cosserat estimate, unless the tubes already follow it.
    cosserat.points->Reset();
    cosserat.lines->Reset();
    const int cosseratCount = std::min(s.cosserat.count, static_cast<int>(s.cosserat.p_B.size()));
    hasCosserat = shape != &s.cosserat && cosseratCount >= 2;
    if (hasCosserat) {
        vtkIdType m = 0;
        for (int k = 0; k < cosseratCount; ++k) {
            const Vec3 p = m_robot.X_WB.apply(s.cosserat.p_B[k]);
            if (p.allFinite()) m = insertPoint(cosserat.points, p) + 1;
        }
        hasCosserat = m >= 2;
        if (hasCosserat) {
            cosserat.lines->InsertNextCell(static_cast<int>(m));
            for (vtkIdType k = 0; k < m; ++k) cosserat.lines->InsertCellPoint(k);
        }
    }
    cosserat.commit();

    // Truth as dashes measured along the curve, so the pattern does not crawl with the joints.
    truth.points->Reset();
    truth.lines->Reset();
    const int truthCount = std::min(s.truth.count, static_cast<int>(s.truth.p_B.size()));
    if (truthCount >= 2) {
        bool on = true;
        double left = kDashOn;
        Vec3 prev = m_robot.X_WB.apply(s.truth.p_B[0]);
        for (int k = 1; k < truthCount; ++k) {
            const Vec3 next = m_robot.X_WB.apply(s.truth.p_B[k]);
            const double l = (next - prev).norm();
            if (!std::isfinite(l)) {  // skip a bad joint rather than loop on an infinite step
                if (next.allFinite()) prev = next;
                continue;
            }
            double t = 0;
            while (l - t > 1e-12) {
                const double step = std::min(left, l - t);
                if (on)
                    insertSegment(truth, prev + (next - prev) * (t / l),
                                  prev + (next - prev) * ((t + step) / l));
                t += step;
                left -= step;
                if (left <= 1e-12) {
                    on = !on;
                    left = on ? kDashOn : kDashOff;
                }
            }
            prev = next;
        }
    }
    hasTruth = !truth.empty();
    truth.commit();

    // Markers (world frame already), skipping dropped ones, each with a line to the nearest
    // point of the drawn estimate: the estimate's error as the tracker sees it.
    markerPoints->Reset();
    markerErrors.points->Reset();
    markerErrors.lines->Reset();
    const int markers = std::clamp(s.markers.count, 0, kMaxMarkers);
    int shown = 0;
    for (int k = 0; k < markers; ++k) {
        const Vec3& p = s.markers.p_W[k];
        if (!p.allFinite()) continue;
        insertPoint(markerPoints, p);
        ++shown;
        if (n >= 2) insertSegment(markerErrors, p, nearestOnPolyline(m_shape_W.data(), n, p));
    }
    hasMarkers = shown > 0;
    markerPoints->Modified();
    markerPoly->Modified();
    markerErrors.commit();

    Vec3 tip_mm = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
    if (shape && n >= 1) {
        const Pose tip = worldPose(m_robot, *shape, n - 1);
        setMatrix(tipMatrix, tip.R, tip.p);
        tip_mm = tip.p / kMm;
    }
    // The read-out and the warning (common/status_text.h): no tip beside an invalid estimate.
    SceneText text = sceneText(s.status, drawn, tip_mm, s.t);
    hud = std::move(text.readout);
    status = std::move(text.warning);

    if (fitPending && hasShape()) {
        applyPreset(preset, lastAspect);
        fitPending = false;
    }
}

std::array<SceneData::LegendLine, 4> SceneData::legend() const {
    auto vis = [this](Overlay o) { return visible[overlayIndex(o)]; };
    std::array<LegendLine, 4> out;
    out[0] = {vis(Overlay::Cosserat) && hasCosserat, Overlay::Cosserat, "--- Cosserat estimate"};
    // ASCII only (the embedded font): the label is the user's, so anything else becomes '?'.
    std::string comparisonLegend = "--- ";
    for (const char c : comparisonLabel.empty() ? std::string("comparison") : comparisonLabel) {
        const auto u = static_cast<unsigned char>(c);
        if ((u & 0xC0) == 0x80) continue;  // a UTF-8 continuation byte: one '?' per character
        comparisonLegend += u >= 32 && u < 127 ? c : '?';
    }
    out[1] = {vis(Overlay::Comparison) && hasComparison, Overlay::Comparison, comparisonLegend};
    out[2] = {vis(Overlay::Truth) && hasTruth, Overlay::Truth, "- - - simulated truth"};
    out[3] = {vis(Overlay::Markers) && hasMarkers, Overlay::Markers, "o  markers (tracked)"};
    return out;
}

void SceneData::fitBounds(double b[6]) const {
    b[0] = b[2] = b[4] = std::numeric_limits<double>::max();
    b[1] = b[3] = b[5] = -std::numeric_limits<double>::max();
    auto add = [b](const Vec3& p) {
        for (int a = 0; a < 3; ++a) {
            b[2 * a] = std::min(b[2 * a], p(a));
            b[2 * a + 1] = std::max(b[2 * a + 1], p(a));
        }
    };
    add(m_robot.X_WB.p);
    if (hasShape()) {
        for (int k = 0; k < m_shapeCount; ++k) add(m_shape_W[k]);
    } else {
        double maxLength = 0;
        for (const Tube& t : m_robot.tubes) maxLength = std::max(maxLength, t.length());
        if (maxLength <= 0) maxLength = 0.1;
        add(m_robot.X_WB.apply(Vec3(0, 0, maxLength)));
    }
    // The scale bar and the gravity arrow are there to be read: a fit keeps them in the picture.
    if (scaleBarShown())
        for (const Vec3& p : m_scaleBarEnds_W) add(p);
    if (visible[overlayIndex(Overlay::Gravity)] && hasGravity)
        for (const Vec3& p : m_gravityEnds_W) add(p);
    double pad = 3 * kMm;
    for (const Tube& t : m_robot.tubes) pad = std::max(pad, t.outerDiameter);
    for (int a = 0; a < 3; ++a) {
        b[2 * a] -= pad;
        b[2 * a + 1] += pad;
    }
}

void SceneData::setComparison(const Backbone* b_B, const std::string& label) {
    comparison.points->Reset();
    comparison.lines->Reset();
    vtkIdType m = 0;
    if (b_B) {
        const int count = std::min(b_B->count, static_cast<int>(b_B->p_B.size()));
        for (int k = 0; k < count; ++k) {
            const Vec3 p = m_robot.X_WB.apply(b_B->p_B[k]);
            if (p.allFinite()) m = insertPoint(comparison.points, p) + 1;
        }
    }
    hasComparison = m >= 2;
    if (hasComparison) {
        comparison.lines->InsertNextCell(static_cast<int>(m));
        for (vtkIdType k = 0; k < m; ++k) comparison.lines->InsertCellPoint(k);
    }
    comparison.commit();
    comparisonLabel = label;
}

void SceneData::applyPreset(CameraPreset p, double aspect) {
    preset = p;
    Vec3 dir = -m_front_W, up = m_up_W;  // dir: from the focal point towards the camera
    switch (p) {
        case CameraPreset::Iso:
            dir = (0.8 * m_right_W - 1.0 * m_front_W + 0.6 * m_up_W).normalized();
            break;
        case CameraPreset::Front:
            dir = -m_front_W;
            break;
        case CameraPreset::Side:
            dir = m_right_W;
            break;
        case CameraPreset::Top:
            dir = m_up_W;
            up = m_front_W;
            break;
    }
    double b[6];
    fitBounds(b);
    const Vec3 centre(0.5 * (b[0] + b[1]), 0.5 * (b[2] + b[3]), 0.5 * (b[4] + b[5]));
    const double radius =
        std::max(0.5 * Vec3(b[1] - b[0], b[3] - b[2], b[5] - b[4]).norm(), 5 * kMm);
    // The bounding sphere must fit the narrower of the two view angles.
    const double halfV = vtkMath::RadiansFromDegrees(0.5 * camera->GetViewAngle());
    const double halfH = std::atan(std::tan(halfV) * std::max(aspect, 0.1));
    const double distance = radius / std::sin(std::min(halfV, halfH));
    const Vec3 eye = centre + dir * distance;
    camera->SetFocalPoint(centre.x(), centre.y(), centre.z());
    camera->SetPosition(eye.x(), eye.y(), eye.z());
    camera->SetViewUp(up.x(), up.y(), up.z());
    camera->OrthogonalizeViewUp();
    camera->SetParallelScale(radius);
    camera->SetClippingRange(0.01 * distance, 3.0 * distance);
}

void SceneData::project(const Vec3& p_W, int width, int height, double& x, double& y) const {
    x = y = std::numeric_limits<double>::quiet_NaN();
    if (width <= 0 || height <= 0) return;
    const double aspect = static_cast<double>(width) / height;
    vtkMatrix4x4* m = camera->GetCompositeProjectionTransformMatrix(aspect, -1, 1);
    const double in[4] = {p_W.x(), p_W.y(), p_W.z(), 1.0};
    double out[4];
    m->MultiplyPoint(in, out);
    if (!(out[3] > 0)) return;
    const double nx = out[0] / out[3], ny = out[1] / out[3];
    x = 0.5 * (nx + 1.0) * width;
    y = 0.5 * (1.0 - ny) * height;
}

// ------------------------------------------------------------------------------------------

SceneActors::SceneActors(SceneData& scene, bool onScreen) : m_onScreen(onScreen) {
    main->SetLayer(0);
    overlay->SetLayer(1);
    overlay->InteractiveOff();
    // No frustum culling in the overlay layer: vtkOpenGLRenderer skips its whole geometry pass,
    // FXAA included, when every prop is culled, so a tile of an export (SceneRenderer) that
    // sees none of the overlay's props would go without the anti-aliasing its neighbours get.
    overlay->GetCullers()->RemoveAllItems();
    main->SetActiveCamera(scene.camera);
    overlay->SetActiveCamera(scene.camera);
    // The background (gradient, bottom and top colours) is the scene's: sync sets it.

    auto connect = [](vtkActor* actor, vtkAlgorithmOutput* port) {
        vtkNew<vtkPolyDataMapper> mapper;
        mapper->SetInputConnection(port);
        actor->SetMapper(mapper);
        return mapper.Get();
    };
    auto connectData = [](vtkActor* actor, vtkPolyData* poly) {
        vtkNew<vtkPolyDataMapper> mapper;
        mapper->SetInputData(poly);
        actor->SetMapper(mapper);
        return mapper.Get();
    };
    auto lineStyle = [](vtkActor* actor, const QColor& c, float width) {
        setColor(actor, c);
        actor->GetProperty()->SetLineWidth(width);
        actor->GetProperty()->LightingOff();  // a line has no surface normal to shade with
    };

    for (int i = 0; i < kMaxTubes; ++i) {
        vtkPolyDataMapper* m = connect(m_tubes[i], scene.tubeFilters[i]->GetOutputPort());
        m->ScalarVisibilityOff();
        vtkProperty* p = m_tubes[i]->GetProperty();
        setColor(m_tubes[i], BackboneView::tubeColor(i));
        p->SetAmbient(0.25);
        p->SetDiffuse(0.75);
        p->SetSpecular(0.25);
        p->SetSpecularPower(25);
        main->AddActor(m_tubes[i]);
    }

    connectData(m_cosserat, scene.cosserat.poly);
    lineStyle(m_cosserat, BackboneView::overlayColor(Overlay::Cosserat), 2.5f);
    overlay->AddActor(m_cosserat);
    connectData(m_comparison, scene.comparison.poly);
    lineStyle(m_comparison, BackboneView::overlayColor(Overlay::Comparison), 2.5f);
    overlay->AddActor(m_comparison);
    connectData(m_truth, scene.truth.poly);
    lineStyle(m_truth, BackboneView::overlayColor(Overlay::Truth), 2.0f);
    overlay->AddActor(m_truth);
    connect(m_markers, scene.markerGlyphs->GetOutputPort());
    setColor(m_markers, BackboneView::overlayColor(Overlay::Markers));
    m_markers->GetProperty()->SetAmbient(0.3);
    overlay->AddActor(m_markers);
    connectData(m_markerErrors, scene.markerErrors.poly);
    lineStyle(m_markerErrors, QColor(255, 220, 60), 1.5f);
    overlay->AddActor(m_markerErrors);

    connect(m_baseAxes, scene.baseAxesTubes->GetOutputPort());
    m_baseAxes->SetUserMatrix(scene.baseMatrix);
    m_baseAxes->GetProperty()->SetAmbient(0.3);
    main->AddActor(m_baseAxes);
    connect(m_tipAxes, scene.tipAxesTubes->GetOutputPort());
    m_tipAxes->SetUserMatrix(scene.tipMatrix);
    m_tipAxes->GetProperty()->SetAmbient(0.3);
    overlay->AddActor(m_tipAxes);

    connectData(m_grid, scene.grid);
    m_grid->GetProperty()->LightingOff();
    m_grid->PickableOff();
    main->AddActor(m_grid);
    connectData(m_scaleBar, scene.scaleBar);
    lineStyle(m_scaleBar, QColor(225, 228, 235), 2.0f);
    main->AddActor(m_scaleBar);
    connect(m_gravity, scene.arrow->GetOutputPort());
    m_gravity->SetUserMatrix(scene.gravityMatrix);
    setColor(m_gravity, BackboneView::overlayColor(Overlay::Gravity));
    main->AddActor(m_gravity);

    const QColor labelColor(225, 228, 235);
    auto anchor = [](vtkTextActor* t) {
        t->GetPositionCoordinate()->SetCoordinateSystemToWorld();
        t->GetTextProperty()->SetJustificationToCentered();
        t->GetTextProperty()->SetVerticalJustificationToCentered();
    };
    for (int a = 0; a < 3; ++a) {
        styleLabel(m_axisLabels[a]->GetTextProperty(), 14,
                   QColor(kAxisColors[a][0], kAxisColors[a][1], kAxisColors[a][2]));
        m_axisLabels[a]->GetTextProperty()->BoldOn();
        m_axisLabels[a]->SetInput(a == 0 ? "x" : a == 1 ? "y" : "z");
        anchor(m_axisLabels[a]);
        main->AddViewProp(m_axisLabels[a]);
    }
    styleLabel(m_scaleLabel->GetTextProperty(), 14, labelColor);
    anchor(m_scaleLabel);
    main->AddViewProp(m_scaleLabel);
    styleLabel(m_gravityLabel->GetTextProperty(), 15, BackboneView::overlayColor(Overlay::Gravity));
    m_gravityLabel->GetTextProperty()->BoldOn();
    m_gravityLabel->SetInput("g");
    anchor(m_gravityLabel);
    main->AddViewProp(m_gravityLabel);

    auto corner = [](vtkTextActor* t, double x, double y, bool top, bool right) {
        t->GetPositionCoordinate()->SetCoordinateSystemToNormalizedViewport();
        t->GetPositionCoordinate()->SetValue(x, y);
        t->GetTextProperty()->SetVerticalJustification(top ? VTK_TEXT_TOP : VTK_TEXT_BOTTOM);
        t->GetTextProperty()->SetJustification(right ? VTK_TEXT_RIGHT : VTK_TEXT_LEFT);
    };
    styleLabel(m_hud->GetTextProperty(), 15, labelColor);
    corner(m_hud, 0.012, 0.985, true, false);
    main->AddViewProp(m_hud);
    styleLabel(m_status->GetTextProperty(), 15, QColor(255, 110, 100));
    m_status->GetTextProperty()->BoldOn();
    corner(m_status, 0.012, 0.935, true, false);
    main->AddViewProp(m_status);
    styleLabel(m_gridLabel->GetTextProperty(), 14, QColor(170, 176, 188));
    corner(m_gridLabel, 0.012, 0.015, false, false);
    main->AddViewProp(m_gridLabel);
    styleLabel(m_help->GetTextProperty(), 12, QColor(150, 156, 168));
    corner(m_help, 0.988, 0.015, false, true);
    m_help->SetInput(
        "drag: rotate   shift/middle drag: pan   wheel/right drag: zoom   "
        "1 iso  2 front  3 side  4 top  R reset");
    main->AddViewProp(m_help);
    // ASCII only: the font VTK embeds has no dashes or bullets (SceneData::legend).
    // The comparison's line is set per frame from its label (sync).
    const std::array<SceneData::LegendLine, 4> lines = scene.legend();
    for (int k = 0; k < 4; ++k) {
        styleLabel(m_legend[k]->GetTextProperty(), 14, BackboneView::overlayColor(lines[k].overlay));
        m_legend[k]->SetInput(lines[k].text.c_str());
        corner(m_legend[k], 0.988, 0.985, true, true);
        main->AddViewProp(m_legend[k]);
    }
}

void SceneActors::addTo(vtkRenderWindow* window) {
    window->SetNumberOfLayers(2);
    window->AddRenderer(main);
    window->AddRenderer(overlay);
}

void SceneActors::sync(const SceneData& scene, int viewportWidth) {
    auto vis = [&scene](Overlay o) { return scene.visible[overlayIndex(o)]; };
    const bool shape = scene.hasShape();
    const int tubeCount = scene.robot().tubeCount();
    for (int i = 0; i < kMaxTubes; ++i) m_tubes[i]->SetVisibility(shape && i < tubeCount);

    const std::array<SceneData::LegendLine, 4> lines = scene.legend();
    const bool legend[4] = {lines[0].shown, lines[1].shown, lines[2].shown, lines[3].shown};
    m_cosserat->SetVisibility(legend[0]);
    m_comparison->SetVisibility(legend[1]);
    m_truth->SetVisibility(legend[2]);
    m_markers->SetVisibility(legend[3]);
    m_markerErrors->SetVisibility(legend[3] && shape);
    m_legend[1]->SetInput(lines[1].text.c_str());
    m_tipAxes->SetVisibility(vis(Overlay::TipFrame) && shape);
    const bool text = scene.vtkText;  // an export paints its text with Qt (paintSceneText)
    const bool base = vis(Overlay::BaseFrame);
    m_baseAxes->SetVisibility(base);
    for (auto& l : m_axisLabels) l->SetVisibility(base && text);
    const bool grid = vis(Overlay::Grid);
    m_grid->SetVisibility(grid);
    m_scaleBar->SetVisibility(scene.scaleBarShown());
    m_scaleLabel->SetVisibility(scene.scaleBarShown() && text);
    m_gridLabel->SetVisibility(grid && text);
    const bool gravity = vis(Overlay::Gravity) && scene.hasGravity;
    m_gravity->SetVisibility(gravity);
    m_gravityLabel->SetVisibility(gravity && text);

    auto place = [](vtkTextActor* t, const Vec3& p) {
        t->GetPositionCoordinate()->SetValue(p.x(), p.y(), p.z());
    };
    for (int a = 0; a < 3; ++a) place(m_axisLabels[a], scene.axisLabelPos_W[a]);
    m_scaleLabel->SetInput(scene.scaleLabel.c_str());
    place(m_scaleLabel, scene.scaleLabelPos_W);
    place(m_gravityLabel, scene.gravityLabelPos_W);
    m_gridLabel->SetInput(scene.gridLabel.c_str());
    m_hud->SetInput(scene.hud.c_str());
    m_hud->SetVisibility(!scene.hud.empty() && text);
    const std::string& statusLine = scene.stale ? scene.staleText : scene.status;
    m_status->SetInput(statusLine.c_str());
    m_status->SetVisibility(!statusLine.empty() && text);
    // A stale shape is never drawn as live: the tubes turn grey.
    for (int i = 0; i < kMaxTubes; ++i)
        setColor(m_tubes[i], scene.stale ? QColor(150, 150, 150) : BackboneView::tubeColor(i));
    // The help line needs about 560 px at 72 dpi; on a narrow view it would cover the labels.
    m_help->SetVisibility(m_onScreen && viewportWidth >= 700 && text);

    // Legend lines stack down from the top-right corner, only for what is drawn.
    double y = 0.985;
    for (int k = 0; k < 4; ++k) {
        m_legend[k]->SetVisibility(legend[k] && text);
        if (!legend[k]) continue;
        m_legend[k]->GetPositionCoordinate()->SetValue(0.988, y);
        y -= 0.045;
    }

    // FXAA on the last layer smooths the whole frame once (the overlay renderer works on the
    // colour buffer the robot layer left).
    main->SetUseFXAA(false);
    overlay->SetUseFXAA(scene.antiAliasing);
    main->SetGradientBackground(scene.gradient);
    const std::array<double, 3>& bottom = scene.backgroundBottom;
    const std::array<double, 3>& top = scene.backgroundTop;
    main->SetBackground(bottom[0], bottom[1], bottom[2]);
    main->SetBackground2(top[0], top[1], top[2]);
}

void SceneActors::resetClippingRange() {
    double b[6], o[6];
    main->ComputeVisiblePropBounds(b);
    overlay->ComputeVisiblePropBounds(o);
    if (vtkMath::AreBoundsInitialized(o)) {
        if (!vtkMath::AreBoundsInitialized(b)) {
            std::copy(o, o + 6, b);
        } else {
            for (int a = 0; a < 3; ++a) {
                b[2 * a] = std::min(b[2 * a], o[2 * a]);
                b[2 * a + 1] = std::max(b[2 * a + 1], o[2 * a + 1]);
            }
        }
    }
    if (vtkMath::AreBoundsInitialized(b)) main->ResetCameraClippingRange(b);
}

}  // namespace ctr::ui::detail

namespace ctr::ui::detail {

void paintSceneText(QPainter& p, const SceneData& scene, const QSize& size, double scale,
                    const std::string& timestamp) {
    const double w = size.width(), h = size.height();
    p.save();
    p.setRenderHint(QPainter::TextAntialiasing, true);
    auto font = [&p, scale](int points, bool bold) {
        QFont f(QStringLiteral("Arial"));  // VTK's text is Arial too (styleLabel)
        f.setStyleHint(QFont::SansSerif);
        f.setPixelSize(std::max(1, static_cast<int>(std::lround(points * scale))));
        f.setBold(bold);
        p.setFont(f);
    };
    // Anchored like VTK's corner texts: (x, y) normalised viewport, y up.
    auto corner = [&p, w, h](const std::string& text, double x, double y, bool top, bool right,
                             const QColor& c) {
        if (text.empty()) return;
        p.setPen(c);
        const QString t = QString::fromStdString(text);
        const QFontMetricsF fm(p.font());
        const double tw = fm.horizontalAdvance(t);
        const double px = right ? x * w - tw : x * w;
        const double py = (1.0 - y) * h;  // the anchor line, from the top
        const double baseline = top ? py + fm.ascent() : py - fm.descent();
        p.drawText(QPointF(px, baseline), t);
    };
    auto anchored = [&p, &scene, w, h, size](const std::string& text, const Vec3& at_W,
                                             const QColor& c) {
        double x = 0, y = 0;
        scene.project(at_W, size.width(), size.height(), x, y);
        if (!std::isfinite(x) || !std::isfinite(y) || x < -w || x > 2 * w || y < -h || y > 2 * h) return;
        p.setPen(c);
        const QString t = QString::fromStdString(text);
        const QFontMetricsF fm(p.font());
        p.drawText(QPointF(x - 0.5 * fm.horizontalAdvance(t), y + 0.5 * (fm.ascent() - fm.descent())), t);
    };
    auto vis = [&scene](Overlay o) { return scene.visible[overlayIndex(o)]; };
    const QColor labelColor(225, 228, 235);

    // The same texts, colours and places as SceneActors (VTK) draws on screen.
    if (vis(Overlay::BaseFrame)) {
        font(14, true);
        const char* names[3] = {"x", "y", "z"};
        for (int a = 0; a < 3; ++a)
            anchored(names[a], scene.axisLabelPos_W[a],
                     QColor(kAxisColors[a][0], kAxisColors[a][1], kAxisColors[a][2]));
    }
    if (scene.scaleBarShown()) {
        font(14, false);
        anchored(scene.scaleLabel, scene.scaleLabelPos_W, labelColor);
    }
    if (vis(Overlay::Gravity) && scene.hasGravity) {
        font(15, true);
        anchored("g", scene.gravityLabelPos_W, BackboneView::overlayColor(Overlay::Gravity));
    }
    font(15, false);
    corner(scene.hud, 0.012, 0.985, true, false, labelColor);
    font(15, true);
    corner(scene.stale ? scene.staleText : scene.status, 0.012, 0.935, true, false, QColor(255, 110, 100));
    if (vis(Overlay::Grid)) {
        font(14, false);
        corner(scene.gridLabel, 0.012, 0.015, false, false, QColor(170, 176, 188));
    }
    font(14, false);
    double y = 0.985;
    for (const SceneData::LegendLine& l : scene.legend()) {
        if (!l.shown) continue;
        corner(l.text, 0.988, y, true, true, BackboneView::overlayColor(l.overlay));
        y -= 0.045;
    }
    if (!timestamp.empty()) {
        font(15, true);
        corner(timestamp, 0.988, 0.015, false, true, labelColor);
    }
    p.restore();
}

}  // namespace ctr::ui::detail
