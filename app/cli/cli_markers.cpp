// ctrsense-cli's marker commands (issue 11, "Markers"): import (a Motive or plain marker file as
// a session's markers.csv) and evaluate (the paper's Table 5 figures of a session's re-estimate
// against its markers).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "cli.h"
#include "ctr/marker_metrics.h"
#include "ctr/markers.h"
#include "ctr/reestimate.h"
#include "ctr/registration.h"
#include "ctr/sample_pipeline.h"
#include "ctr/session.h"
#include "ctr/session_registration.h"
#include "ctr/text.h"

namespace ctr::cli {

std::string jsonString(const std::string& s) {
    std::string out = "\"";
    for (char ch : s) {
        if (ch == '"' || ch == '\\') out += '\\';
        if (static_cast<unsigned char>(ch) < 0x20) {
            out += ' ';
            continue;
        }
        out += ch;
    }
    return out + '"';
}

namespace {

using Options = std::map<std::string, std::string>;

Options toMap(const std::vector<std::pair<std::string, std::string>>& v) { return {v.begin(), v.end()}; }


/// A number for a JSON line: null for NaN (no data), never "nan".
std::string jsonNumber(double v) {
    if (!std::isfinite(v)) return "null";
    std::string out;
    appendNumber(out, v);
    return out;
}

using session::correspondenceOf;  // session.json's, or the paper's default (one rule, in core)

std::string importUsage() {
    return "Usage: ctrsense-cli import (--motive FILE | --markers FILE) --session DIR [--offset S]\n"
           "                           [--rigid-body-markers]\n"
           "\n"
           "Writes tracked markers as the session's markers.csv (t,marker,x,y,z, metres) in the\n"
           "tracker frame T, and sets session.json's markers frame to \"tracker\" (a registration,\n"
           "'ctrsense-cli register', maps T into W). --motive reads an OptiTrack Motive CSV export\n"
           "(format 1.2x; Marker columns, and Rigid Body Marker columns with --rigid-body-markers;\n"
           "mm, cm or m); --markers the plain marker CSV (t,marker,x,y,z, m). Occluded markers stay\n"
           "missing. Bad data rows are skipped and reported on stderr (file:line: reason).\n"
           "\n"
           "Times: t_session = t_file + S (--offset, seconds). Without --offset it is found: the\n"
           "lag that best correlates the tip marker's speed with the estimated tip's (Algorithm 1\n"
           "re-estimated from the wrench stream on the markers' step), refined by a parabola;\n"
           "on the simulator it lands within about one marker step (8 ms at 120 Hz, early). It\n"
           "needs the tip marker moving while the robot moves, and is refused (exit 1) when the\n"
           "best correlation is below 0.5. Give --offset when it is known.\n"
           "\n"
           "Names: markers are matched to the session's correspondence (session.json; the paper's\n"
           "15 markers m1 (tip) .. m15, 5 mm apart, when it has none) by name if any marker's name\n"
           "equals an entry's name (then markers with other names stay unmatched); otherwise in\n"
           "the file's column order from the tip back (ctr/marker_metrics.h, matchMarkers).\n"
           "\n"
           "Prints one JSON line: {\"markers\", \"frames\", \"offset_s\", \"offset_found\",\n"
           "\"correlation\" (null when given), \"skipped_rows\", \"names\",\n"
           "\"matched_by\": \"name\"|\"order\", \"unmatched\"}.\n"
           "Exit codes: 0 written, 1 a file or session problem, 2 usage.\n";
}

std::string evaluateUsage() {
    return "Usage: ctrsense-cli evaluate --session DIR [--model algorithm1|cosserat] [--scheme S]\n"
           "                             [--links N] [--from T0] [--to T1] --json\n"
           "\n"
           "Re-estimates the session's wrench stream (raw sensor frame, calibrated with the\n"
           "session's robot file; then the gate and the Butterworth filter of session.json, every\n"
           "sample in order; the configuration in force: the last config.csv row with t <= the\n"
           "sample's t) and compares the estimate with the tracked markers (markers.csv): at each\n"
           "marker frame in [T0, T1] (seconds from the session's start; default all), the estimate\n"
           "of the newest wrench sample at or before the frame's t. Every matched marker (see\n"
           "'import --help'), registered into W with session.json's registration when the markers\n"
           "are in the tracker frame, is compared with the estimated backbone's point at its arc\n"
           "length from the tip, in W (the robot's base pose). The model runs only at marker\n"
           "frames (Cosserat: one inverse solve per marker frame). Occluded markers, a frame\n"
           "whose sample has no estimate, and points beyond the backbone are skipped, never zero.\n"
           "Defaults: session.json's estimator (model \"both\": algorithm1).\n"
           "\n"
           "Prints one JSON line: {\"samples\" (marker frames with at least one matched marker),\n"
           "\"mae_backbone_mm\" (mean over every matched marker of every frame), \"std_backbone_mm\"\n"
           "(sample std), \"max_backbone_mm\", \"mae_tip_mm\", \"std_tip_mm\", \"max_tip_mm\" (the\n"
           "marker at the tip), \"backbone_count\", \"tip_count\", \"frames\" (in range),\n"
           "\"frames_without_estimate\", \"no_estimate\" ({status: frames}), \"wrench_samples\",\n"
           "\"model\", \"scheme\", \"links\"}; null where there is no data.\n"
           "Exit codes: 0 done, 1 a file or session problem, 2 usage.\n";
}

std::string registerUsage() {
    return "Usage: ctrsense-cli register --session DIR [--method unloaded|fiducials]\n"
           "                            [--fiducials FILE.json] [--from T0] [--to T1]\n"
           "\n"
           "Computes the registration X_WT of the tracker frame T into W (x_W = R_WT x_T + t_WT;\n"
           "Eigen::umeyama, no scaling) from the session's markers (markers.csv, in T) and saves\n"
           "it in session.json.\n"
           "  --method unloaded (the default): each marker frame in [T0, T1] (default all) pairs\n"
           "    every matched marker (see 'import --help') with where the robot file's unloaded\n"
           "    shape (Algorithm 1, no load, no gravity) at the configuration in force puts it in\n"
           "    W. Use frames where the robot carries no load.\n"
           "  --method fiducials: each fiducial (a named point of known position in W) is paired\n"
           "    with the marker of the same name, averaged over the frames of [T0, T1] where it is\n"
           "    seen. The fiducials are --fiducials FILE.json ({\"fiducials\": [{\"name\": \"f1\",\n"
           "    \"p_W_m\": [x, y, z]}, ...]}, metres in W; saved into session.json) or, without it,\n"
           "    session.json's markers.fiducials. At least three, not collinear.\n"
           "Refused (exit 1, with the figures) when the markers are degenerate: a straight robot\n"
           "needs two or more configurations in the window (unloaded).\n"
           "\n"
           "Prints one JSON line: {\"rotation\" (R_WT, row-major 3x3), \"translation_m\" (t_WT),\n"
           "\"rms_residual_mm\", \"pairs\", \"frames\", \"residual_mm\": {marker: rms}}.\n"
           "Exit codes: 0 saved, 1 a file, session or degenerate-data problem, 2 usage.\n";
}

void printWarnings(const std::vector<std::string>& warnings, std::size_t total, std::ostream& err) {
    for (const std::string& w : warnings) err << "ctrsense-cli: warning: " << w << '\n';
    if (total > warnings.size())
        err << "ctrsense-cli: warning: " << (total - warnings.size()) << " more rows skipped\n";
}

/// The settings of a re-estimation: the session's (session::settingsOf), then the command
/// line's.
session::ReestimateSettings commandSettings(const session::Session& s, std::optional<EstimatorModel> model,
                                            std::optional<Scheme> scheme, std::optional<int> links) {
    session::ReestimateSettings r = session::settingsOf(s);
    if (model) r.pipeline.model = *model;
    if (scheme) r.pipeline.estimator.scheme = *scheme;
    if (links) r.pipeline.estimator.linksPerSegment = *links;
    return r;
}

/// The least correlation findOffset accepts.
constexpr double kMinOffsetCorrelation = 0.5;

/// t_session - t_file for a marker series: the lag that best aligns the tip marker's speed
/// with the estimated tip's (Algorithm 1 re-estimated from the wrench stream on a grid of the
/// markers' median step over the whole session; a speed does not depend on the frame, so no
/// registration is needed), by the Pearson correlation of the two speed series over their
/// overlap (at least half the shorter one), refined to a fraction of a step by a parabola
/// through the peak. The markers' frames are taken as evenly spaced. Throws
/// std::runtime_error (give --offset) when there is no tip marker, too few frames, no motion,
/// or the best correlation is below kMinOffsetCorrelation. *correlation gets the peak.
double findOffset(session::Session& s, const MarkerSeries& series, const MarkerMatch& match,
                  const Correspondence& correspondence, const std::string& file, double* correlation) {
    const std::string give = "; give --offset";
    const int tip = tipEntry(correspondence);
    int tipMarker = -1;
    for (std::size_t k = 0; k < match.entryOf.size(); ++k)
        if (tip >= 0 && match.entryOf[k] == tip) tipMarker = static_cast<int>(k);
    if (tipMarker < 0) throw std::runtime_error(file + ": no marker is matched to the tip, cannot find the offset" + give);
    if (series.frames() < 20) throw std::runtime_error(file + ": too few frames to find the offset" + give);
    const double dt = medianStep(series.t);
    const auto speeds = [dt](const std::vector<Vec3>& p) {
        std::vector<double> v(p.size() - 1);
        for (std::size_t i = 0; i + 1 < p.size(); ++i) v[i] = (p[i + 1] - p[i]).norm() / dt;  // NaN if occluded
        return v;
    };
    std::vector<Vec3> pm(series.frames());
    for (std::size_t f = 0; f < series.frames(); ++f) pm[f] = series.at(f, static_cast<std::size_t>(tipMarker));
    const std::vector<double> vm = speeds(pm);

    const double t0 = s.wrench().firstT(), t1 = s.wrench().lastT();
    if (!(t1 - t0 > 20 * dt)) throw std::runtime_error(s.wrench().path() + ": too short to find the offset" + give);
    std::vector<double> grid;
    for (double t = t0; t <= t1; t = t0 + dt * static_cast<double>(grid.size())) grid.push_back(t);
    const session::ReestimateSettings settings = commandSettings(s, EstimatorModel::Algorithm1, std::nullopt, std::nullopt);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    std::vector<Vec3> pe(grid.size(), Vec3(nan, nan, nan));
    session::reestimateAt(s, settings, grid, [&](std::size_t i, const Backbone* b, const char*) {
        if (b) pe[i] = b->tip_B().p;
    });
    const std::vector<double> ve = speeds(pe);

    // Marker speed f lands on estimate speed f + j.
    const auto F = static_cast<long>(vm.size()), K = static_cast<long>(ve.size());
    const long minOverlap = std::max(10L, std::min(F, K) / 2);
    std::vector<double> r(static_cast<std::size_t>(F + K), nan);
    long best = -1;
    for (long j = -(F - 1); j < K; ++j) {
        double n = 0, sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
        for (long f = std::max(0L, -j); f < F && f + j < K; ++f) {
            const double x = vm[static_cast<std::size_t>(f)], y = ve[static_cast<std::size_t>(f + j)];
            if (!std::isfinite(x) || !std::isfinite(y)) continue;
            n += 1;
            sx += x;
            sy += y;
            sxx += x * x;
            syy += y * y;
            sxy += x * y;
        }
        if (n < static_cast<double>(minOverlap)) continue;
        const double cxx = sxx - sx * sx / n, cyy = syy - sy * sy / n, cxy = sxy - sx * sy / n;
        if (!(cxx > 0) || !(cyy > 0)) continue;  // no motion in the overlap
        const auto idx = static_cast<std::size_t>(j + F - 1);
        r[idx] = cxy / std::sqrt(cxx * cyy);
        if (best < 0 || r[idx] > r[static_cast<std::size_t>(best)]) best = static_cast<long>(idx);
    }
    if (best < 0) throw std::runtime_error(file + ": no motion to find the offset by" + give);
    const auto bi = static_cast<std::size_t>(best);
    *correlation = r[bi];
    if (r[bi] < kMinOffsetCorrelation)
        throw std::runtime_error(file + ": the markers' motion does not match the estimate's (best correlation " +
                                 formatShort(r[bi]) + " < " + formatShort(kMinOffsetCorrelation) + ")" + give);
    double frac = 0;
    if (bi > 0 && bi + 1 < r.size() && std::isfinite(r[bi - 1]) && std::isfinite(r[bi + 1])) {
        const double den = r[bi - 1] - 2 * r[bi] + r[bi + 1];
        if (den < 0) frac = std::clamp(0.5 * (r[bi - 1] - r[bi + 1]) / den, -0.5, 0.5);
    }
    const double j = static_cast<double>(best - (F - 1)) + frac;
    // Marker frame f (file time t_f) is grid time t0 + (f + j) dt.
    return t0 + j * dt - series.t.front();
}

}  // namespace

EvaluateResult evaluateSessionMarkers(session::Session& s, const EvaluateRequest& request, std::ostream& err) {
    if (!s.indexesComplete()) s.buildIndexes({}, false);  // review only: no sidecar written
    session::ReestimateSettings settings = commandSettings(s, request.model, request.scheme, request.links);
    settings.fromT = request.fromT;
    settings.toT = request.toT;
    session::SessionEvaluation ev;
    try {
        ev = session::evaluateSession(s, settings, correspondenceOf(s.info()));
    } catch (const std::invalid_argument& e) {
        throw UsageError(e.what());  // an option the session's rate does not allow
    }
    for (const std::string& w : ev.run.warnings) err << "ctrsense-cli: warning: " << w << '\n';
    EvaluateResult result;
    result.summary = ev.summary;
    result.frames = ev.t.size();
    result.framesWithoutEstimate = ev.framesWithoutEstimate;
    result.noEstimate = ev.noEstimate;
    result.wrenchSamples = ev.run.samples;
    result.t = ev.t;
    result.perFrame = ev.frames;
    result.model = settings.pipeline.model;
    result.scheme = settings.pipeline.estimator.scheme;
    result.links = settings.pipeline.estimator.linksPerSegment;
    return result;
}

int runImport(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
    const Options o = toMap(parseOptions(args,
                                         {{"--help", false},
                                          {"-h", false},
                                          {"--motive", true},
                                          {"--markers", true},
                                          {"--session", true},
                                          {"--offset", true},
                                          {"--rigid-body-markers", false}},
                                         "import"));
    if (o.count("--help") || o.count("-h")) {
        out << importUsage();
        return kExitOk;
    }
    const bool motive = o.count("--motive") > 0;
    if (motive == (o.count("--markers") > 0))
        throw UsageError("import: give exactly one of --motive FILE and --markers FILE");
    if (!o.count("--session")) throw UsageError("import: --session is required");
    if (!motive && o.count("--rigid-body-markers"))
        throw UsageError("import: --rigid-body-markers is for --motive files");
    std::optional<double> givenOffset;
    if (o.count("--offset")) givenOffset = parseSessionTime(o.at("--offset"), "--offset");
    const std::string dir = o.at("--session");
    session::SessionInfo info = session::readSessionJson(dir);  // a session, before any write

    MarkerReadReport report;
    MarkerSeries series;
    if (motive) {
        MotiveOptions mo;
        mo.tolerant = true;
        mo.rigidBodyMarkers = o.count("--rigid-body-markers") > 0;
        series = readMotiveCsv(o.at("--motive"), mo, &report);
    } else {
        MarkerReadOptions mo;
        mo.tolerant = true;
        series = readMarkerCsv(o.at("--markers"), mo, &report);
    }
    printWarnings(report.warnings, report.skippedRows, err);
    const std::string& file = motive ? o.at("--motive") : o.at("--markers");
    if (series.frames() == 0) throw std::runtime_error(file + ": no usable marker frames");
    if (series.markers() == 0) throw std::runtime_error(file + ": no markers");
    const Correspondence correspondence = correspondenceOf(info);
    const MarkerMatch match = matchMarkers(series.names, correspondence);
    double correlation = std::numeric_limits<double>::quiet_NaN();
    double offset = 0;
    if (givenOffset) {
        offset = *givenOffset;
    } else {
        session::Session s(dir);
        if (!s.indexesComplete()) s.buildIndexes({}, false);
        offset = findOffset(s, series, match, correspondence, file, &correlation);
    }
    for (double& t : series.t) t += offset;

    // markers.csv first (atomically: a temporary file renamed), then session.json says its frame.
    const std::filesystem::path target = std::filesystem::path(dir) / session::kMarkersCsv;
    const std::string tmp = target.string() + ".tmp";
    writeMarkerCsvFile(tmp, series);
    std::error_code ec;
    std::filesystem::remove(target.string() + ".index", ec);  // the old file's index (rebuilt on open)
    std::filesystem::rename(tmp, target, ec);
    if (ec) throw std::runtime_error(target.string() + ": cannot be written: " + ec.message());
    info.markerFrame = "tracker";
    session::writeSessionJson(dir, info);

    std::string text = "{\"markers\":" + std::to_string(series.markers()) +
                       ",\"frames\":" + std::to_string(series.frames()) + ",\"offset_s\":" + jsonNumber(offset) +
                       ",\"offset_found\":" + (givenOffset ? "false" : "true") + ",\"correlation\":" + jsonNumber(correlation) +
                       ",\"skipped_rows\":" + std::to_string(report.skippedRows) + ",\"names\":[";
    for (std::size_t k = 0; k < series.names.size(); ++k) text += (k ? "," : "") + jsonString(series.names[k]);
    text += std::string("],\"matched_by\":\"") + (match.byName ? "name" : "order") + "\",\"unmatched\":[";
    for (std::size_t k = 0; k < match.unmatched.size(); ++k) text += (k ? "," : "") + jsonString(match.unmatched[k]);
    text += "]}\n";
    out << text;
    return kExitOk;
}

int runEvaluate(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
    const Options o = toMap(parseOptions(args,
                                         {{"--help", false},
                                          {"-h", false},
                                          {"--session", true},
                                          {"--model", true},
                                          {"--scheme", true},
                                          {"--links", true},
                                          {"--from", true},
                                          {"--to", true},
                                          {"--json", false}},
                                         "evaluate"));
    if (o.count("--help") || o.count("-h")) {
        out << evaluateUsage();
        return kExitOk;
    }
    if (!o.count("--session")) throw UsageError("evaluate: --session is required");
    if (!o.count("--json")) throw UsageError("evaluate: --json is required (the only output so far)");
    std::optional<EstimatorModel> model;
    if (o.count("--model")) model = parseModel(o.at("--model"));
    std::optional<Scheme> scheme;
    if (o.count("--scheme")) scheme = parseScheme(o.at("--scheme"));
    std::optional<int> links;
    if (o.count("--links")) links = parseInt(o.at("--links"), 1, kMaxLinksPerSegment, "--links");
    const double from = o.count("--from") ? parseSessionTime(o.at("--from"), "--from") : -std::numeric_limits<double>::infinity();
    const double to = o.count("--to") ? parseSessionTime(o.at("--to"), "--to") : std::numeric_limits<double>::infinity();
    if (from > to) throw UsageError("evaluate: --from is after --to");

    session::Session s(o.at("--session"));
    const EvaluateResult e = evaluateSessionMarkers(s, {model, scheme, links, from, to}, err);
    const EstimatorModel use = e.model;
    const std::size_t framesInRange = e.frames, framesNoEstimate = e.framesWithoutEstimate, samples = e.wrenchSamples;
    const std::map<std::string, std::size_t>& why = e.noEstimate;
    const MarkerErrorSummary& r = e.summary;
    std::string text = "{\"samples\":" + std::to_string(r.samples) +
                       ",\"mae_backbone_mm\":" + jsonNumber(r.mae_backbone_mm) +
                       ",\"std_backbone_mm\":" + jsonNumber(r.std_backbone_mm) +
                       ",\"max_backbone_mm\":" + jsonNumber(r.max_backbone_mm) +
                       ",\"mae_tip_mm\":" + jsonNumber(r.mae_tip_mm) + ",\"std_tip_mm\":" + jsonNumber(r.std_tip_mm) +
                       ",\"max_tip_mm\":" + jsonNumber(r.max_tip_mm) +
                       ",\"backbone_count\":" + std::to_string(r.backbone_count) +
                       ",\"tip_count\":" + std::to_string(r.tip_count) + ",\"frames\":" + std::to_string(framesInRange) +
                       ",\"frames_without_estimate\":" + std::to_string(framesNoEstimate) + ",\"no_estimate\":{";
    for (auto it = why.begin(); it != why.end(); ++it)
        text += (it == why.begin() ? "" : ",") + jsonString(it->first) + ":" + std::to_string(it->second);
    text += std::string("}") + ",\"wrench_samples\":" + std::to_string(samples) + ",\"model\":\"" +
                       (use == EstimatorModel::Cosserat ? "cosserat" : "algorithm1") + "\",\"scheme\":\"" +
                       toString(e.scheme) +
                       "\",\"links\":" + std::to_string(e.links) + "}\n";
    out << text;
    return kExitOk;
}

int runRegister(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
    const Options o = toMap(parseOptions(args,
                                         {{"--help", false},
                                          {"-h", false},
                                          {"--session", true},
                                          {"--method", true},
                                          {"--fiducials", true},
                                          {"--from", true},
                                          {"--to", true}},
                                         "register"));
    if (o.count("--help") || o.count("-h")) {
        out << registerUsage();
        return kExitOk;
    }
    if (!o.count("--session")) throw UsageError("register: --session is required");
    const std::string method = o.count("--method") ? o.at("--method") : "unloaded";
    if (method != "unloaded" && method != "fiducials")
        throw UsageError("--method: expected unloaded or fiducials, got " + quoteExcerpt(method));
    if (o.count("--fiducials") && method != "fiducials")
        throw UsageError("register: --fiducials needs --method fiducials");
    const double from = o.count("--from") ? parseSessionTime(o.at("--from"), "--from") : -std::numeric_limits<double>::infinity();
    const double to = o.count("--to") ? parseSessionTime(o.at("--to"), "--to") : std::numeric_limits<double>::infinity();
    if (from > to) throw UsageError("register: --from is after --to");

    session::Session s(o.at("--session"));
    if (!s.indexesComplete()) s.buildIndexes({}, false);
    session::SessionInfo info = s.info();
    const Robot& robot = info.robot;
    // The window's frames only, from the markers' index (issue 11, "markers read whole").
    if (!s.markersError().empty()) throw session::SessionError(s.markersError());
    if (!s.markers()) throw session::SessionError(s.dir() + "/" + session::kMarkersCsv + ": missing");
    MarkerReadReport report;
    const MarkerSeries series = s.markers()->readRange(from, to, &report);
    printWarnings(report.warnings, report.skippedRows, err);
    session::RegistrationRequest request;
    request.fromT = from;
    request.toT = to;
    std::optional<session::ConfigurationTrack> configs;
    if (method == "fiducials") {
        request.method = session::RegistrationMethod::Fiducials;
        request.fiducials = o.count("--fiducials") ? session::readFiducialsFile(o.at("--fiducials")) : info.fiducials;
        if (request.fiducials.empty())
            throw std::runtime_error(s.dir() + "/" + session::kSessionJson +
                                     ": no fiducials (give --fiducials FILE.json)");
    } else {
        configs = session::ConfigurationTrack::read(s);
    }
    const session::RegistrationOutcome outcome = session::registerMarkers(
        robot, series, correspondenceOf(info), request,
        [&configs](double t) { return configs->at(t); });
    for (const std::string& name : outcome.missing)
        err << "warning: fiducial " << quoteExcerpt(name) << " has no marker seen in the window\n";
    const Registration& r = outcome.registration;
    const session::RegistrationDescription& d = outcome.description;
    const std::size_t frames = outcome.frames;
    session::saveRegistration(s.dir(), d);
    if (o.count("--fiducials")) {  // kept with the session: the next run needs no file
        session::SessionInfo saved = session::readSessionJson(s.dir());
        saved.fiducials = request.fiducials;
        session::writeSessionJson(s.dir(), saved);
    }

    std::string text = "{\"rotation\":[";
    for (int i = 0; i < 9; ++i) text += (i ? "," : "") + jsonNumber(r.R_WT(i / 3, i % 3));
    text += "],\"translation_m\":[";
    for (int i = 0; i < 3; ++i) text += (i ? "," : "") + jsonNumber(r.t_WT[i]);
    text += "],\"rms_residual_mm\":" + jsonNumber(r.rmsResidual * 1e3) + ",\"pairs\":" + std::to_string(r.pairsUsed) +
            ",\"frames\":" + std::to_string(frames) + ",\"residual_mm\":{";
    for (std::size_t k = 0; k < d.residualsM.size(); ++k)
        text += (k ? "," : "") + jsonString(d.residualsM[k].first) + ":" + jsonNumber(d.residualsM[k].second * 1e3);
    text += "}}\n";
    out << text;
    return kExitOk;
}

}  // namespace ctr::cli
