// ctrsense-cli's 3D view export (issue 12): screenshot, the scene of one estimate as a PNG,
// rendered offscreen by the GUI's own scene (ui/view3d/scene_renderer.h) and written atomically
// (ui/export/export_file.h). Needs OpenGL: under xvfb-run on a machine without a display.
#include <QElapsedTimer>
#include <QGuiApplication>
#include <QImage>
#include <QString>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "cli.h"
#include "ctr/configuration.h"
#include "ctr/estimator.h"
#include "ctr/reestimate.h"
#include "ctr/robot.h"
#include "ctr/session.h"
#include "export/export_file.h"
#include "export/session_estimate.h"
#include "view3d/backbone_view.h"
#include "view3d/scene_renderer.h"

namespace ctr::cli {

namespace {

using Options = std::map<std::string, std::string>;

Options toMap(const std::vector<std::pair<std::string, std::string>>& v) { return {v.begin(), v.end()}; }

std::string screenshotUsage() {
    return "Usage:\n"
           "  ctrsense-cli screenshot --session DIR [--time T] [options] --out F.png\n"
           "  ctrsense-cli screenshot --robot R --config a1,b1,... --wrench fx,fy,fz,mx,my,mz\n"
           "                          [options] --out F.png\n"
           "\n"
           "The 3D view of one estimate as a PNG, drawn by the GUI's scene offscreen (the\n"
           "tubes in their colours, base frame, grid, gravity). Needs OpenGL 3.2: on a machine\n"
           "without a display run it under xvfb-run; without OpenGL it fails (exit 1).\n"
           "--session: the estimate at T seconds from the session's start (default: its\n"
           "first wrench sample), with the session's settings, re-estimated from the recorded\n"
           "wrench (estimates.csv holds only the tip), the filter warmed over the stretch\n"
           "before T. --robot: Algorithm 1 for one base wrench (the syntax of 'estimate').\n"
           "Prints one JSON line: {\"out\", \"width\", \"height\", \"t\", \"tiles\",\n"
           "\"estimate_s\", \"render_s\", \"write_s\", \"renderer\"}.\n"
           "\n"
           "Options:\n"
           "  --camera C        iso (default), front, side or top; fits the whole robot\n"
           "  --size WxH        pixels, 1x1 to 3840x2160 (default 1920x1080)\n"
           "  --transparent     real alpha: background transparent, the robot opaque\n"
           "  --scale-bar       the scale bar (an L of 10, 20, 50 ... mm) even without the grid\n"
           "  --timestamp       burn \"t = 12.345 s\" in (the sample's time; --session only)\n"
           "  --no-antialiasing no FXAA (on by default for exports)\n"
           "  --out F.png       the image; overwritten if it exists (written to a temporary\n"
           "                    name and renamed: a failed write leaves no file)\n"
           "\n"
           "Exit codes: 0 written, 1 runtime error (files, data, no OpenGL), 2 usage error.\n";
}

ui::CameraPreset parseCamera(const std::string& text) {
    if (text == "iso") return ui::CameraPreset::Iso;
    if (text == "front") return ui::CameraPreset::Front;
    if (text == "side") return ui::CameraPreset::Side;
    if (text == "top") return ui::CameraPreset::Top;
    throw UsageError("--camera: expected iso, front, side or top, got '" + text + "'");
}

std::string jsonNumber(double v) {
    if (!std::isfinite(v)) return "null";
    std::string s;
    appendNumber(s, v);
    return s;
}

}  // namespace

/// A Qt GUI application that can reach OpenGL: the platform the caller chose, else xcb when
/// there is a display, else offscreen (no OpenGL: the command then says so instead of Qt
/// aborting for want of a display). The surface format is VTK's (VTK-IN-QT6.md step 1).
QGuiApplication& guiForOpenGL() {
    if (!QCoreApplication::instance() && qEnvironmentVariableIsEmpty("QT_QPA_PLATFORM")) {
        if (!qEnvironmentVariableIsEmpty("DISPLAY")) qputenv("QT_QPA_PLATFORM", "xcb");
        else if (!qEnvironmentVariableIsEmpty("WAYLAND_DISPLAY")) qputenv("QT_QPA_PLATFORM", "wayland");
    }
    if (!QCoreApplication::instance()) ui::BackboneView::setDefaultSurfaceFormat();
    return guiForPainting();
}


int runScreenshot(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
    (void)err;
    const Options o = toMap(parseOptions(args,
                                         {{"--help", false},
                                          {"-h", false},
                                          {"--session", true},
                                          {"--time", true},
                                          {"--robot", true},
                                          {"--config", true},
                                          {"--wrench", true},
                                          {"--camera", true},
                                          {"--size", true},
                                          {"--transparent", false},
                                          {"--scale-bar", false},
                                          {"--timestamp", false},
                                          {"--no-antialiasing", false},
                                          {"--out", true}},
                                         "screenshot"));
    if (o.count("--help") || o.count("-h")) {
        out << screenshotUsage();
        return kExitOk;
    }
    // Every usage error before any file is read or any window system touched.
    const bool fromSession = o.count("--session") > 0;
    const bool fromRobot = o.count("--robot") > 0;
    if (fromSession == fromRobot)
        throw UsageError("screenshot: give either --session DIR or --robot R (see --help)");
    if (fromSession && (o.count("--config") || o.count("--wrench")))
        throw UsageError("screenshot: --config and --wrench go with --robot, not --session");
    if (fromRobot && (!o.count("--config") || !o.count("--wrench")))
        throw UsageError("screenshot: --robot needs --config and --wrench");
    if (fromRobot && o.count("--time")) throw UsageError("screenshot: --time goes with --session");
    if (fromRobot && o.count("--timestamp"))
        throw UsageError("screenshot: --timestamp needs --session (a single estimate has no time)");
    if (!o.count("--out")) throw UsageError("screenshot: --out F.png is required");
    const QString outPath = QString::fromStdString(o.at("--out"));
    if (!outPath.endsWith(QLatin1String(".png"), Qt::CaseInsensitive))
        throw UsageError("screenshot: --out must name a .png file");
    ui::ExportOptions options;
    if (o.count("--size")) {
        const ImageSize z = parseImageSize(o.at("--size"), 1, 1, ui::kMaxExportWidth, ui::kMaxExportHeight, "--size");
        options.size = QSize(z.width, z.height);
    }
    options.camera = o.count("--camera") ? parseCamera(o.at("--camera")) : ui::CameraPreset::Iso;
    options.transparent = o.count("--transparent") > 0;
    options.scaleBar = o.count("--scale-bar") > 0;
    options.antiAliasing = o.count("--no-antialiasing") == 0;
    std::optional<double> time;
    if (o.count("--time")) time = parseSessionTime(o.at("--time"), "--time");
    std::optional<Wrench> wrench;
    if (fromRobot) wrench = parseWrench(o.at("--wrench"));

    // The estimate.
    QElapsedTimer clock;
    clock.start();
    Robot robot;
    Snapshot snapshot;
    double shownT = std::numeric_limits<double>::quiet_NaN();
    if (fromSession) {
        session::Session s(o.at("--session"));
        const double t = time ? *time : s.wrench().firstT();
        const ui::SessionEstimate e = ui::estimateAtSessionTime(s, t, session::settingsOf(s));
        if (!e.ok) {
            char buf[64];
            std::snprintf(buf, sizeof buf, "%.6g", t);
            throw std::runtime_error(o.at("--session") + ": no estimate at t = " + buf + " s: " + e.why);
        }
        robot = s.info().robot;
        snapshot = e.snapshot();
        shownT = e.sampleT;
        if (o.count("--timestamp")) options.timestamp = e.sampleT;
    } else {
        robot = loadRobotFile(o.at("--robot"));
        const Configuration q = parseConfiguration(o.at("--config"), robot.tubeCount());
        const ConfigCheck check = checkConfiguration(robot, q);
        if (!check.ok()) throw UsageError("--config: " + describe(check, robot, q));
        EstimatorWorkspace ws(robot, EstimatorOptions{});
        const EstimateResult result = estimate(robot, q, *wrench, ws);
        if (!result.ok()) throw std::runtime_error("estimate not valid: " + describe(result, robot));
        snapshot.q = q;
        snapshot.status = EstimateStatus::Ok;
        snapshot.estimate = ws.backbone;
    }
    const double estimateSeconds = static_cast<double>(clock.nsecsElapsed()) * 1e-9;

    // The scene, offscreen. Start-up (the window system, the GL probe) is not render time.
    guiForOpenGL();
    if (!ui::SceneRenderer::openGLAvailable())
        throw std::runtime_error("screenshot: no OpenGL: " + ui::SceneRenderer::openGLProblem().toStdString() +
                                 " (run under xvfb-run on a machine without a display)");
    ui::SceneRenderer scene;
    scene.setRobot(robot);
    scene.showSnapshot(snapshot);
    clock.restart();
    QString error;
    const QImage image = scene.render(options, &error);
    const double renderSeconds = static_cast<double>(clock.nsecsElapsed()) * 1e-9;
    if (image.isNull()) throw std::runtime_error("screenshot: " + error.toStdString());
    clock.restart();
    if (!ui::saveImageAtomically(image, outPath, &error)) throw std::runtime_error(error.toStdString());
    const double writeSeconds = static_cast<double>(clock.nsecsElapsed()) * 1e-9;

    const int limit = ui::SceneRenderer::passSize();
    const int tiles = ((options.size.width() + limit - 1) / limit) * ((options.size.height() + limit - 1) / limit) *
                      (options.transparent ? 2 : 1);
    std::string line = "{\"out\":" + jsonString(o.at("--out"));
    line += ",\"width\":" + std::to_string(image.width());
    line += ",\"height\":" + std::to_string(image.height());
    line += ",\"t\":" + jsonNumber(shownT);
    line += ",\"tiles\":" + std::to_string(tiles);
    line += ",\"estimate_s\":" + jsonNumber(estimateSeconds);
    line += ",\"render_s\":" + jsonNumber(renderSeconds);
    line += ",\"write_s\":" + jsonNumber(writeSeconds);
    line += ",\"renderer\":" + jsonString(ui::SceneRenderer::openGLRenderer().toStdString());
    line += "}\n";
    out << line;
    return kExitOk;
}

}  // namespace ctr::cli
