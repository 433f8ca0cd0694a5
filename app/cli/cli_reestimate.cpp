// ctrsense-cli's re-estimation commands (issue 11, "Re-estimate a session ... on all cores",
// "Export a range: the backbone of every sample"): reestimate (an estimate set) and
// export-backbone (t,joint,s,x,y,z), both through the engine of ctr/reestimate.h.
#include <QString>

#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "cli.h"
#include "ctr/devices/rig.h"
#include "ctr/reestimate.h"
#include "ctr/robot.h"
#include "ctr/session.h"
#include "ctr/status.h"
#include "ctr/text.h"

namespace ctr::cli {

namespace {

using Options = std::map<std::string, std::string>;

std::string reestimateUsage(const char* command) {
    const std::string c = command;
    const bool backbone = c == "export-backbone";
    return "Usage: ctrsense-cli " + c +
           " --session DIR [--model algorithm1|cosserat] [--scheme S] [--links N]\n"
           "           [--filter ORDER,CUTOFF|off] [--zero-phase] [--calibration FILE] [--no-tares]\n"
           "           [--from T0] [--to T1] [--threads N] --out F.csv\n"
           "\n" +
           (backbone ? std::string("Writes the backbone of every wrench sample in [T0, T1] as CSV t,joint,s,x,y,z\n"
                                   "(base frame B, m; s from the base, joint 0 at the base; one row per joint of\n"
                                   "every sample with an estimate, none for a sample without).\n")
                     : std::string("Writes an estimate set: every wrench sample in [T0, T1], estimated, as\n"
                                   "t,x,y,z,r11..r33,status (estimates.csv's columns: the tip in B) then\n"
                                   "ffx,ffy,ffz,fmx,fmy,fmz (the filtered base wrench the model was given, N, N*m),\n"
                                   "with a sidecar index (F.csv.index), so the GUI opens it as a second estimate.\n")) +
           "\n"
           "The session's wrench stream (raw sensor frame) goes through the live pipeline again:\n"
           "calibration, the recorded tares (events.csv) at their times, the gate, the filter and\n"
           "the model, with the configuration in force (config.csv). Every sample from the\n"
           "session's start is conditioned, so the filter is warm at T0. Defaults: session.json's\n"
           "estimator (model \"both\": algorithm1); with them the estimate set equals the\n"
           "recorded estimates.csv. --filter off turns the filter off; --zero-phase filters\n"
           "forward and backward (no lag; offline only). --calibration takes the sensor\n"
           "calibration of a robot file or a rig file instead of the session robot's.\n"
           "--no-tares ignores the recorded tares. --threads: 0 or absent, all cores; the\n"
           "output is the same bytes for any count. The file is written under F.csv.partial\n"
           "and renamed when complete.\n"
           "\n"
           "Prints one JSON line: {\"samples\", \"seconds\", \"samples_per_s\", \"threads\",\n"
           "\"counts\" ({status: samples}, non-zero ones)}.\n"
           "Exit codes: 0 written, 1 a file or session problem, 2 usage.\n";
}

/// The sensor calibration of a robot file, else of a rig file applied to the session robot.
SensorCalibration calibrationFrom(const std::string& path, const Robot& sessionRobot) {
    std::string robotError;
    try {
        return loadRobotFile(path).sensor;
    } catch (const std::exception& e) {
        robotError = e.what();
    }
    try {
        const devices::Rig rig = devices::loadRigFile(QString::fromStdString(path));
        return devices::applyRigCalibration(sessionRobot, rig).sensor;
    } catch (const std::exception& e) {
        throw std::runtime_error("--calibration: " + path + " is neither a robot file (" + robotError +
                                 ") nor a rig file (" + e.what() + ")");
    }
}

int runReestimateCommand(const std::vector<std::string>& args, std::ostream& out, std::ostream& err,
                         const char* command) {
    const std::vector<std::pair<std::string, std::string>> parsed =
        parseOptions(args,
                     {{"--help", false},
                      {"-h", false},
                      {"--session", true},
                      {"--model", true},
                      {"--scheme", true},
                      {"--links", true},
                      {"--filter", true},
                      {"--zero-phase", false},
                      {"--calibration", true},
                      {"--no-tares", false},
                      {"--from", true},
                      {"--to", true},
                      {"--threads", true},
                      {"--out", true}},
                     command);
    const Options o(parsed.begin(), parsed.end());
    const std::string c = command;
    if (o.count("--help") || o.count("-h")) {
        out << reestimateUsage(command);
        return kExitOk;
    }
    if (!o.count("--session")) throw UsageError(c + ": --session is required");
    if (!o.count("--out")) throw UsageError(c + ": --out is required");
    std::optional<EstimatorModel> model;
    if (o.count("--model")) model = parseModel(o.at("--model"));
    std::optional<Scheme> scheme;
    if (o.count("--scheme")) scheme = parseScheme(o.at("--scheme"));
    std::optional<int> links;
    if (o.count("--links")) links = parseInt(o.at("--links"), 1, kMaxLinksPerSegment, "--links");
    std::optional<FilterSpec> filter;
    const bool filterOff = o.count("--filter") && o.at("--filter") == "off";
    if (o.count("--filter") && !filterOff) filter = parseFilter(o.at("--filter"));
    if (filterOff && o.count("--zero-phase")) throw UsageError(c + ": --zero-phase needs a filter (--filter is off)");
    std::optional<int> threads;
    if (o.count("--threads")) threads = parseInt(o.at("--threads"), 0, kMaxThreads, "--threads");
    const double from = o.count("--from") ? parseSessionTime(o.at("--from"), "--from") : -std::numeric_limits<double>::infinity();
    const double to = o.count("--to") ? parseSessionTime(o.at("--to"), "--to") : std::numeric_limits<double>::infinity();
    if (from > to) throw UsageError(c + ": --from is after --to");

    session::Session s(o.at("--session"));
    if (!s.indexesComplete()) s.buildIndexes({}, false);  // review only: no sidecar written
    session::ReestimateSettings settings = session::settingsOf(s);
    if (model) settings.pipeline.model = *model;
    if (scheme) settings.pipeline.estimator.scheme = *scheme;
    if (links) settings.pipeline.estimator.linksPerSegment = *links;
    if (filterOff) settings.pipeline.filter.on = false;
    if (filter) {
        settings.pipeline.filter.on = true;
        settings.pipeline.filter.order = filter->order;
        settings.pipeline.filter.cutoffHz = filter->cutoffHz;
    }
    if (o.count("--zero-phase")) {
        if (!settings.pipeline.filter.on)
            throw UsageError(c + ": --zero-phase needs a filter (the session's is off: give --filter ORDER,CUTOFF)");
        settings.filterMode = session::FilterMode::ZeroPhase;
    }
    if (o.count("--calibration")) settings.sensor = calibrationFrom(o.at("--calibration"), s.info().robot);
    settings.recordedTares = o.count("--no-tares") == 0;
    settings.fromT = from;
    settings.toT = to;
    settings.threads = threads.value_or(0);

    session::ReestimateSummary r;
    try {
        r = c == "export-backbone" ? session::writeBackbones(s, settings, o.at("--out"))
                                   : session::writeEstimates(s, settings, o.at("--out"));
    } catch (const std::invalid_argument& e) {
        throw UsageError(e.what());  // an option the session's rate does not allow
    }
    for (const std::string& w : r.warnings) err << "ctrsense-cli: warning: " << w << '\n';
    std::string text = "{\"samples\":" + std::to_string(r.samples) + ",\"seconds\":";
    appendNumber(text, r.seconds);
    text += ",\"samples_per_s\":";
    appendNumber(text, r.seconds > 0 ? std::round(static_cast<double>(r.samples) / r.seconds) : 0.0);
    text += ",\"threads\":" + std::to_string(r.threads) + ",\"counts\":{";
    bool first = true;
    for (int i = 0; i < kEstimateStatusCount; ++i) {
        const auto st = static_cast<EstimateStatus>(i);
        if (r.counts[st] == 0) continue;
        text += (first ? "\"" : ",\"") + std::string(statusWord(st)) + "\":" + std::to_string(r.counts[st]);
        first = false;
    }
    text += "}}\n";
    out << text;
    return kExitOk;
}

}  // namespace

int runReestimate(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
    return runReestimateCommand(args, out, err, "reestimate");
}

int runExportBackbone(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
    return runReestimateCommand(args, out, err, "export-backbone");
}

}  // namespace ctr::cli
