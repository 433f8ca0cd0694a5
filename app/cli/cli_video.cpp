// ctrsense-cli video (issue 12, "Headless"): a replay or a range of it as a video, through the
// engine of ui/export/video_export.h; the frames are the session's 3D view and wrench plots
// (ui/export/session_pictures.h).
#include <QFileInfo>
#include <QString>

#include <charconv>
#include <cmath>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "cli.h"
#include "ctr/session.h"
#include "ctr/session_stream.h"
#include "export/session_pictures.h"
#include "export/video_export.h"
#include "view3d/scene_renderer.h"

namespace ctr::cli {

namespace {

using Options = std::map<std::string, std::string>;

std::string videoUsage() {
    return "Usage: ctrsense-cli video --session DIR [--from T0] [--to T1] [--speed X] [--fps N]\n"
           "           [--size WxH] --out F.avi|F.mp4\n"
           "\n"
           "Writes the replay of [T0, T1] (seconds from the session's start; default the whole\n"
           "wrench stream) as a video: the 3D view and the wrench plots side by side, the\n"
           "session time burnt in below. X times real time (0.1 .. 10, default 1), N frames per\n"
           "second (1 .. 120, default 30): round((T1 - T0) / X * N) frames, frame k at\n"
           "T0 + k X / N. Size default 1280x720 (even numbers, 64x64 .. 3840x2160).\n"
           "F.avi: MJPG. F.mp4: H.264 where this machine's FFmpeg has an encoder, else MPEG-4\n"
           "Part 2 (mp4v), said in \"note\". The file is written as F.tmp.avi / F.tmp.mp4, read\n"
           "back, and renamed when complete: --out overwrites an existing file.\n"
           "\n"
           "Prints one JSON line: {\"frames\", \"codec\", \"note\", \"seconds\", \"frames_per_s\"}.\n"
           "Exit codes: 0 written, 1 a file, session or encoder problem, 2 usage.\n";
}

}  // namespace

int runVideo(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
    const auto parsed = parseOptions(args,
                                     {{"--help", false},
                                      {"-h", false},
                                      {"--session", true},
                                      {"--from", true},
                                      {"--to", true},
                                      {"--speed", true},
                                      {"--fps", true},
                                      {"--size", true},
                                      {"--out", true}},
                                     "video");
    const Options o(parsed.begin(), parsed.end());
    if (o.count("--help") || o.count("-h")) {
        out << videoUsage();
        return kExitOk;
    }
    if (!o.count("--session")) throw UsageError("video: --session is required");
    if (!o.count("--out")) throw UsageError("video: --out is required");
    ui::VideoRequest request;
    request.path = QString::fromStdString(o.at("--out"));
    if (o.count("--speed")) {
        const std::string& text = o.at("--speed");
        double v = 0;
        const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
        if (ec != std::errc() || end != text.data() + text.size() || !std::isfinite(v))
            throw UsageError("--speed: expected a number (times real time), got \"" + text + "\"");
        request.speed = v;
    }
    if (o.count("--fps")) request.fps = parseInt(o.at("--fps"), 1, 120, "--fps");
    if (o.count("--size")) {  // the limits and the even sizes: checkVideoRequest below
        const ImageSize z = parseImageSize(o.at("--size"), 1, 1, 1 << 14, 1 << 14, "--size");
        request.size = QSize(z.width, z.height);
    }
    const double from = o.count("--from") ? parseSessionTime(o.at("--from"), "--from") : std::nan("");
    const double to = o.count("--to") ? parseSessionTime(o.at("--to"), "--to") : std::nan("");

    session::Session s(o.at("--session"));  // throws naming the folder: no such session
    if (!s.indexesComplete()) s.buildIndexes({}, false);
    const double first = s.wrench().firstT(), last = s.wrench().lastT();
    request.fromT = std::isnan(from) ? first : from;
    request.toT = std::isnan(to) ? last : to;
    if (request.fromT < first || request.toT > last) {
        auto num = [](double v) { return QString::number(v, 'g', 10).toStdString(); };
        throw UsageError("video: the range " + num(request.fromT) + " .. " + num(request.toT) +
                         " s is not inside the session's wrench stream, " + num(first) + " .. " + num(last) + " s");
    }
    if (const QString bad = ui::checkVideoRequest(request); !bad.isEmpty())
        throw UsageError("video: " + bad.toStdString());

    guiForOpenGL();
    if (!ui::SceneRenderer::openGLAvailable())
        throw std::runtime_error("video: no OpenGL: " + ui::SceneRenderer::openGLProblem().toStdString() +
                                 " (run under xvfb-run on a machine without a display)");
    // The session's 3D view at each frame's time and the last 5 s of its plots, on fixed axes.
    ui::SessionPictures pictures(s);
    pictures.setPlotRanges(request.fromT, request.toT);
    const ui::VideoProducers producers = pictures.videoProducers();
    QString error;
    const auto summary = ui::writeVideo(request, producers, {}, &error);
    if (!summary) throw std::runtime_error(error.toStdString());
    for (const std::string& w : s.warnings()) err << "ctrsense-cli: warning: " << w << '\n';
    std::string text = "{\"frames\":" + std::to_string(summary->frames) + ",\"codec\":" +
                       jsonString(summary->fourcc.toStdString()) + ",\"note\":" + jsonString(summary->note.toStdString()) +
                       ",\"seconds\":";
    appendNumber(text, summary->seconds);
    text += ",\"frames_per_s\":";
    appendNumber(text, std::round(summary->framesPerSecond * 10) / 10);
    text += "}\n";
    out << text;
    return kExitOk;
}

}  // namespace ctr::cli
