// "ctrsense-cli report" (issue 12): the PDF report of a session (ui/export/report.h).
//
// TODO(issue 12, lead): the two painters below are placeholders. Replace fakeScene with the
// offscreen SceneRenderer (helper S: the 3D scene at a session time from a camera preset) and
// fakeWrenchPlots with the wrench plot painter of ui/export/plot_export.* (helper P), then
// enable the "report" line in dispatch (cli.cpp), which stays commented while they are fake.
#include <QFile>
#include <QImage>
#include <QPainter>
#include <cmath>
#include <limits>
#include <map>

#include "cli.h"
#include "ctr/text.h"
#include "export/report.h"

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

// Placeholders (see the TODO above): a grey image naming the view, a framed box.
QImage fakeScene(double t, ui::ReportCamera camera, QSize size) {
    QImage img(size, QImage::Format_RGB32);
    img.fill(QColor(235, 235, 235));
    QPainter p(&img);
    p.drawText(img.rect(), Qt::AlignCenter,
               QString("3D view placeholder: t = %1 s, %2").arg(t, 0, 'f', 3).arg(ui::reportCameraName(camera)));
    return img;
}
void fakeWrenchPlots(QPainter& p, const QRectF& area, double t0, double t1) {
    p.drawRect(area);
    p.drawText(area, Qt::AlignCenter, QString("wrench plots placeholder: %1 s to %2 s").arg(t0, 0, 'f', 3).arg(t1, 0, 'f', 3));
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
    r.scene = fakeScene;
    r.wrenchPlots = fakeWrenchPlots;

    guiForPainting();  // QPdfWriter lays text out with the platform's fonts
    QString error;
    ui::ReportSummary summary;
    if (!ui::writeSessionReport(r, {}, &error, &summary)) throw std::runtime_error(error.toStdString());
    err << "ctrsense-cli: report: " << outPath << ": " << summary.pages << " pages, " << formatShort(summary.seconds)
        << " s (range " << formatShort(summary.fromT) << " s to " << formatShort(summary.toT) << " s"
        << (summary.evaluated ? "" : ", no marker table") << ")\n";
    return kExitOk;
}

}  // namespace ctr::cli
