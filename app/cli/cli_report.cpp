// "ctrsense-cli report" (issue 12): the PDF report of a session (ui/export/report.h), its 3D
// views and wrench plots drawn by ui/export/session_pictures.h.
#include <QFile>
#include <cmath>
#include <limits>
#include <map>

#include "cli.h"
#include "ctr/text.h"
#include "ctr/session.h"
#include "export/report.h"
#include "export/session_pictures.h"
#include "view3d/scene_renderer.h"

#ifndef CTRSENSE_VERSION
#define CTRSENSE_VERSION "0.1.0"
#endif

namespace ctr::cli {

namespace {

using Options = std::map<std::string, std::string>;

std::string reportUsage() {
    return "Usage: ctrsense-cli report --session DIR [--from T0] [--to T1] [--views T,...] --out R.pdf\n"
           "\n"
           "Writes the session's PDF report (A4): its identity (folder, start time, notes, the\n"
           "ctrsense versions, the SHA-256 of session.json and of each stream file), the robot's\n"
           "tubes, the rig, the sensor calibration, the estimator settings, the configuration range\n"
           "over [T0, T1], 3D views from the iso and front cameras at each view time (default: the\n"
           "range's middle), the wrench plots over the range, the marker error table (Table 5's\n"
           "figures at the marker frames in the range, with the session's own settings) and the\n"
           "error-vs-time plot, and the events in the range. Times are seconds from the session's\n"
           "start (default: the whole session). --out is overwritten if it exists; a failed or\n"
           "interrupted write leaves no file. Prints the pages written and the time taken.\n";
}

}  // namespace

int runReport(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
    const auto parsed = parseOptions(args,
                                     {{"--help", false},
                                      {"-h", false},
                                      {"--session", true},
                                      {"--from", true},
                                      {"--to", true},
                                      {"--views", true},
                                      {"--out", true}},
                                     "report");
    const Options o(parsed.begin(), parsed.end());
    if (o.count("--help") || o.count("-h")) {
        out << reportUsage();
        return kExitOk;
    }
    if (!o.count("--session")) throw UsageError("report: --session is required");
    if (!o.count("--out")) throw UsageError("report: --out is required");
    const std::string& outPath = o.at("--out");
    if (outPath.size() < 4 || outPath.compare(outPath.size() - 4, 4, ".pdf") != 0)
        throw UsageError("report: --out must name a .pdf file, got " + quoteExcerpt(outPath));
    ui::ReportRequest r;
    r.sessionDir = QFile::decodeName(o.at("--session").c_str());
    r.outPath = QFile::decodeName(outPath.c_str());
    if (o.count("--from")) r.fromT = parseSessionTime(o.at("--from"), "--from");
    if (o.count("--to")) r.toT = parseSessionTime(o.at("--to"), "--to");
    if (!std::isnan(r.fromT) && !std::isnan(r.toT) && r.fromT > r.toT) throw UsageError("report: --from is after --to");
    if (o.count("--views")) {
        for (std::string_view v : splitList(o.at("--views"))) r.views.push_back(parseSessionTime(v, "--views"));
        if (r.views.empty()) throw UsageError("report: --views needs at least one time");
    }
    r.ctrsenseVersion = CTRSENSE_VERSION;

    guiForOpenGL();  // QPdfWriter lays text out with the platform's fonts; the views need OpenGL
    session::Session s(o.at("--session"));  // throws naming the folder: no such session
    if (!s.indexesComplete()) s.buildIndexes({}, false);
    ui::SessionPictures pictures(s);
    r.wrenchPlots = pictures.reportPlots();
    if (ui::SceneRenderer::openGLAvailable())
        r.scene = pictures.reportScene();
    else  // the report still holds everything else; its views section says why they are missing
        err << "ctrsense-cli: report: no OpenGL (" << ui::SceneRenderer::openGLProblem().toStdString()
            << "): written without the 3D views; run under xvfb-run on a machine without a display\n";
    QString error;
    ui::ReportSummary summary;
    if (!ui::writeSessionReport(r, {}, &error, &summary)) throw std::runtime_error(error.toStdString());
    err << "ctrsense-cli: report: " << outPath << ": " << summary.pages << " pages, " << formatShort(summary.seconds)
        << " s (range " << formatShort(summary.fromT) << " s to " << formatShort(summary.toT) << " s"
        << (summary.evaluated ? "" : ", no marker table") << ")\n";
    return kExitOk;
}

}  // namespace ctr::cli
