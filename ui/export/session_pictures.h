#pragma once
/// The pictures of a recorded session that the video and the report are made of (issue 12):
/// the 3D view of the estimate at a time (estimateAtSessionTime, drawn by the one SceneRenderer
/// the live view uses) and the wrench plots over a range (figureFromSession, the live plot's
/// painter). One object per export: it holds the session, its settings and one scene. Needs a
/// QGuiApplication; the 3D view needs OpenGL (xvfb-run without a display), the plots do not.
/// GUI thread only (the scene's OpenGL context).

#include <QImage>
#include <QPainter>
#include <QRectF>
#include <QSize>
#include <QString>
#include <memory>

#include "ctr/reestimate.h"
#include "export/plot_export.h"
#include "export/report.h"
#include "export/video_export.h"
#include "view3d/scene_renderer.h"

namespace ctr::ui {

class SessionPictures {
public:
    /// `s` must outlive this; the session's own settings (settingsOf).
    explicit SessionPictures(session::Session& s);
    ~SessionPictures();

    /// The 3D view of the estimate at t from `camera`, fitted to the robot, with the time
    /// burnt in. A null image and `error` without OpenGL; a sample without an estimate shows
    /// the scene's "no estimate" state, never an old shape.
    QImage scene(double t, CameraPreset camera, const QSize& size, QString* error = nullptr);
    /// The wrench plots over [t0, t1] at `size` (both plots, raw and filtered); fixed value
    /// ranges when setPlotRanges() gave them, else autoscaled to the data.
    WrenchFigure plots(double t0, double t1, const QSize& size);
    /// Fixes the plots' value ranges to those autoscaled over [t0, t1] (a video's axes stay put
    /// from frame to frame).
    void setPlotRanges(double t0, double t1);

    /// For VideoRequest: the 3D view at t (iso) and the last `windowS` seconds of the plots.
    VideoProducers videoProducers(double windowS = 5.0);
    /// For ReportRequest: the 3D views and the plots painted into their area.
    ScenePainter reportScene();
    WrenchPlotPainter reportPlots();

private:
    session::Session& m_session;
    session::ReestimateSettings m_settings;
    std::unique_ptr<SceneRenderer> m_scene;
    bool m_fixedRanges = false;
    ValueRange m_ranges[2];
    QString m_name;
};

}  // namespace ctr::ui
