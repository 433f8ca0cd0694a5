// ctrsense-cli plot (issue 12, "Headless"): a session's wrench plots over a range as PNG or SVG,
// painted by the code that paints the live plots (ui/export/plot_export.h).
#include <QImage>
#include <QString>

#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "cli.h"
#include "ctr/session.h"
#include "ctr/text.h"
#include "export/plot_export.h"

namespace ctr::cli {

namespace {

using Options = std::map<std::string, std::string>;

constexpr int kMinWidth = 200, kMinHeight = 150, kMaxSide = 16384;

std::string plotUsage() {
    return "Usage: ctrsense-cli plot --session DIR [--from T0 --to T1] [--plots forces,moments]\n"
           "                         [--size WxH] --out F.svg|F.png\n"
           "\n"
           "Draws a session's wrench plots over [T0, T1] (seconds from its start; default the\n"
           "whole wrench stream) as the live plots show them: forces (N) and moments (N·mm),\n"
           "fx fy fz and mx my mz, the raw trace (calibrated and tared, base frame) thin and\n"
           "the filtered trace (the session's own filter settings, warm at T0) bold, with the\n"
           "same axes, units and legends. Min/max per pixel column: any length draws in\n"
           "bounded time, and the SVG holds one polyline per trace.\n"
           "\n"
           "  --session DIR   the recorded session\n"
           "  --from T0       start of the range, s (default the first sample)\n"
           "  --to T1         end of the range, s (default the last sample)\n"
           "  --plots LIST    forces, moments or both in one image, top to bottom (default both)\n"
           "  --size WxH      image size in pixels, 200x150 to 16384x16384 (default 1600x900);\n"
           "                  the SVG's size and view box\n"
           "  --out FILE      F.png (raster) or F.svg (vector), by the extension. An existing\n"
           "                  file is overwritten (replaced only once the new one is complete;\n"
           "                  a failed write leaves the old file, or none)\n"
           "\n"
           "Prints one JSON line: {\"samples\", \"traces\", \"seconds\", \"width\", \"height\"}.\n"
           "Exit codes: 0 written, 1 a session or file problem, 2 usage.\n";
}

std::vector<ui::WrenchPlotKind> parsePlots(const std::string& text) {
    std::vector<ui::WrenchPlotKind> plots;
    for (std::string_view item : splitList(text)) {
        ui::WrenchPlotKind k = ui::WrenchPlotKind::Forces;
        if (item == "forces")
            k = ui::WrenchPlotKind::Forces;
        else if (item == "moments")
            k = ui::WrenchPlotKind::Moments;
        else
            throw UsageError("--plots: expected forces, moments or both, got " + quoteExcerpt(item));
        for (ui::WrenchPlotKind have : plots)
            if (have == k) throw UsageError("--plots: " + std::string(item) + " is named twice");
        plots.push_back(k);
    }
    if (plots.empty()) throw UsageError("--plots: expected forces, moments or both");
    return plots;
}

}  // namespace

int runPlot(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
    const auto parsed = parseOptions(args,
                                     {{"--help", false},
                                      {"-h", false},
                                      {"--session", true},
                                      {"--from", true},
                                      {"--to", true},
                                      {"--plots", true},
                                      {"--size", true},
                                      {"--out", true}},
                                     "plot");
    const Options o(parsed.begin(), parsed.end());
    if (o.count("--help") || o.count("-h")) {
        out << plotUsage();
        return kExitOk;
    }
    if (!o.count("--session")) throw UsageError("plot: --session is required");
    if (!o.count("--out")) throw UsageError("plot: --out is required");
    const QString path = QString::fromStdString(o.at("--out"));
    if (ui::wrenchFigureFormat(path).isEmpty())
        throw UsageError("plot: --out " + quoteExcerpt(o.at("--out")) + ": the file name must end in .png or .svg");
    ui::SessionPlotRequest request;
    if (o.count("--from")) request.fromT = parseSessionTime(o.at("--from"), "--from");
    if (o.count("--to")) request.toT = parseSessionTime(o.at("--to"), "--to");
    if (request.fromT >= request.toT) throw UsageError("plot: --from must be before --to");
    if (o.count("--plots")) request.plots = parsePlots(o.at("--plots"));
    if (o.count("--size")) {
        const ImageSize z = parseImageSize(o.at("--size"), kMinWidth, kMinHeight, kMaxSide, kMaxSide, "--size");
        request.size = QSize(z.width, z.height);
    }

    const auto start = std::chrono::steady_clock::now();
    session::Session s(o.at("--session"));
    if (!s.indexesComplete()) s.buildIndexes({}, false);  // review only: no sidecar written
    guiForPainting();  // fonts for the text, offscreen
    const ui::WrenchFigure figure = ui::figureFromSession(s, request);
    QString error;
    if (!ui::writeWrenchFigure(figure, path, &error)) throw std::runtime_error(error.toStdString());
    for (const std::string& w : s.warnings()) err << "ctrsense-cli: warning: " << w << '\n';
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::string text = "{\"samples\":" + std::to_string(figure.samples) + ",\"traces\":" +
                       std::to_string(figure.traces()) + ",\"seconds\":";
    appendNumber(text, seconds);
    text += ",\"width\":" + std::to_string(figure.size.width()) + ",\"height\":" +
            std::to_string(figure.size.height()) + "}\n";
    out << text;
    return kExitOk;
}

}  // namespace ctr::cli
