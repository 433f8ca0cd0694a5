#pragma once
/// The PDF report of a recorded session (issue 12, "PDF report"): one A4 document at 300 dpi
/// (QPdfWriter, Qt Gui only) holding
///  - the session's identity: folder, start time (UTC), notes, the ctrsense version that wrote
///    it and the one that wrote the report, and the SHA-256 of session.json and of each stream
///    file (read in 1 MiB chunks: a 2 GB wrench.csv is never held whole);
///  - the robot (each tube's diameters, lengths, curvature, E, G, nu, density, in mm, 1/m, GPa),
///    the base pose, the rig and its devices, the sensor calibration, the estimator settings
///    (session.json), the marker frame and registration;
///  - the configuration range over the report's range (min and max of each alpha in degrees and
///    beta in mm, from config.csv, the row in force at the range's start included);
///  - 3D views from two camera presets at chosen times (an injected painter: the offscreen scene
///    renderer) and the wrench plots over the range (an injected painter);
///  - the marker error table (Table 5's figures at the marker frames: core's evaluateSession with
///    the session's own settings over the range; the rows and figures of the GUI's
///    MarkerErrorTable, from common/marker_error_figures.h) and the error-vs-time plot
///    (chart/chart_painter.h), or a line saying why there is none;
///  - the events (tares with their values, notes, states, errors) in the range;
///  - a footer with the session's name, the report's time and the page number on every page.
/// Tables longer than a page go on over the next one, their header repeated. The file is
/// written atomically (export_file.h): a failure or a cancel leaves no file.
///
/// Times are seconds from the session's start; SI inside, mm and degrees in the document.

#include <QImage>
#include <QRectF>
#include <QSize>
#include <QString>
#include <array>
#include <functional>
#include <limits>
#include <vector>

#include "chart/chart_painter.h"
#include "ctr/reestimate.h"

class QPainter;

namespace ctr::ui {

/// The camera presets a 3D view can be painted from; the same four, in the same order, as the
/// GUI's BackboneView::CameraPreset (the scene renderer's adaptor casts one to the other).
enum class ReportCamera { Iso, Front, Side, Top };
/// "iso", "front", "side", "top" (the CLI's --camera names).
QString reportCameraName(ReportCamera c);

/// The 3D scene at session time t from a camera preset, `size` pixels (an image of another
/// size is scaled to fit). A null image is shown as "no view" with the time.
using ScenePainter = std::function<QImage(double t, ReportCamera camera, QSize size)>;
/// The forces and moments plots over [t0, t1] painted into `area` (device coordinates).
using WrenchPlotPainter = std::function<void(QPainter& painter, const QRectF& area, double t0, double t1)>;

struct ReportRequest {
    QString sessionDir;
    QString outPath;  ///< replaced if it exists (atomically)
    /// The range, s from the session's start; NaN: the session's first / last wrench sample.
    double fromT = std::numeric_limits<double>::quiet_NaN();
    double toT = std::numeric_limits<double>::quiet_NaN();
    /// The times of the 3D views (each shown from both cameras); empty: the range's middle.
    std::vector<double> views;
    std::array<ReportCamera, 2> cameras{ReportCamera::Iso, ReportCamera::Front};
    QSize viewPixels{1200, 900};  ///< each 3D view's image
    ScenePainter scene;           ///< null: the views section says there is no renderer
    WrenchPlotPainter wrenchPlots;  ///< null: the plots section says there is no plotter
    QString ctrsenseVersion;      ///< the version writing the report
    int resolutionDpi = 300;
};

/// What a written report holds (for the caller's message and the tests).
struct ReportSummary {
    int pages = 0;
    double fromT = 0, toT = 0;  ///< the range used
    bool evaluated = false;     ///< the marker table is there
    MarkerErrorSummary markers;  ///< its figures when evaluated
    /// Wall times of the parts (hashing runs on a second thread beside the evaluation) and of
    /// the whole, and each part's CPU time on its thread.
    double hashSeconds = 0, evaluationSeconds = 0, paintSeconds = 0, seconds = 0;
    double hashCpuSeconds = 0, evaluationCpuSeconds = 0, paintCpuSeconds = 0;
};

/// Writes the report. `control.progress(done, total)` counts per mille of the work (hashing
/// and evaluation weighted by their bytes and frames), called from the calling thread and the
/// evaluation's; `control.cancel` stops it at the next chunk (then false, `error` "cancelled",
/// no file). False with a one-line `error` ("<path>: <reason>") on any failure: a session that
/// cannot be opened, a range outside it or reversed, an unwritable file; never a half file.
bool writeSessionReport(const ReportRequest& request, const session::RunControl& control, QString* error,
                        ReportSummary* summary = nullptr);

/// SHA-256 of a file as 64 lower-case hex digits, read in 1 MiB chunks; `onChunk(bytes)` after
/// each (false: stop, returns empty with `error` "cancelled"). Empty with `error` naming the
/// file when it cannot be read.
QString fileSha256(const QString& path, QString* error, const std::function<bool(qint64)>& onChunk = {});

/// The error-vs-time chart of an evaluation: each marker frame's backbone mean and tip error
/// (mm) against time (s), the error axis from 0 (what the report paints).
Chart errorTimeChart(const session::SessionEvaluation& e, const QString& label);

}  // namespace ctr::ui
