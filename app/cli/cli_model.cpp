// ctrsense-cli's Cosserat commands: simulate, accuracy-study, and the cosserat estimator.
#include <QDir>
#include <QGuiApplication>
#include <QImage>
#include <QPainter>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>

#include "chart/chart_painter.h"
#include "cli.h"
#include "ctr/csv.h"
#include "ctr/estimator.h"
#include "ctr/status.h"

namespace ctr::cli {

std::vector<std::pair<std::string, std::string>> parseOptions(const std::vector<std::string>& args,
                                                              const std::vector<OptionDef>& defs,
                                                              const std::string& command) {
    const std::string hint = " (see 'ctrsense-cli " + command + " --help')";
    std::vector<std::pair<std::string, std::string>> out;
    for (std::size_t i = 0; i < args.size(); ++i) {
        const std::string& arg = args[i];
        if (arg.size() < 2 || arg.front() != '-')
            throw UsageError("unexpected argument '" + arg + "'" + hint);
        const std::size_t eq = arg.find('=');
        const std::string name = arg.substr(0, eq);
        const auto def = std::find_if(defs.begin(), defs.end(),
                                      [&](const OptionDef& d) { return d.name == name; });
        if (def == defs.end()) throw UsageError("unknown option '" + name + "'" + hint);
        for (const auto& [seen, v] : out)
            if (seen == name) throw UsageError("option " + name + " is given twice");
        std::string value;
        if (def->takesValue) {
            if (eq != std::string::npos)
                value = arg.substr(eq + 1);
            else if (i + 1 < args.size())
                value = args[++i];  // always the next argument: values may start with '-'
            else
                throw UsageError("option " + name + " needs a value" + hint);
        } else if (eq != std::string::npos) {
            throw UsageError("option " + name + " takes no value");
        }
        out.emplace_back(name, value);
    }
    return out;
}

namespace {

using Options = std::map<std::string, std::string>;

Options toMap(const std::vector<std::pair<std::string, std::string>>& v) {
    return Options(v.begin(), v.end());
}

Vec3 parseVec3(std::string_view text, Quantity q, const std::string& what) {
    const auto items = splitList(text);
    if (items.size() != 3)
        throw UsageError(what + ": expected 3 comma-separated values, got " +
                         std::to_string(items.size()));
    Vec3 v;
    for (int i = 0; i < 3; ++i)
        v[i] = parseQuantity(items[static_cast<std::size_t>(i)], q,
                             what + "[" + std::to_string(i) + "]");
    return v;
}

std::string jsonNumber(double v) {
    if (!std::isfinite(v)) return "null";
    std::string s;
    appendNumber(s, v);
    return s;
}

std::string jsonVec(const Vec3& v) {
    return "[" + jsonNumber(v.x()) + "," + jsonNumber(v.y()) + "," + jsonNumber(v.z()) + "]";
}

/// Angle of R_a^T R_b, rad.
double rotationAngle(const Mat3& Ra, const Mat3& Rb) {
    const double c = std::clamp(((Ra.transpose() * Rb).trace() - 1.0) / 2.0, -1.0, 1.0);
    return std::acos(c);
}

// Bounds of the work one command line can ask for (issue 8). Each is far above what the
// model needs and far below what would exhaust memory or time.

/// simulate: RK4 steps per integration, --steps times the robot's most segments (2 per tube,
/// straight and curved part). The workspace keeps a node (284 bytes) per step, so this is
/// 57 MB; one Newton integration at it takes about 0.5 s. The model is resolved to 1e-8 m at
/// 50 steps per segment (cosserat.h), the largest useful count was 5000 (20000 here).
constexpr long long kMaxSimulateSteps = 200000;
/// simulate: rows of the shape CSV (tip length / --spacing): 10^6 rows are ~150 MB of text.
constexpr double kMaxShapeRows = 1e6;
/// --timeout: at most 10^6 s (11.6 days), so that the deadline stays far inside steady_clock.
constexpr double kMaxTimeoutSeconds = 1e6;
constexpr double kDefaultTimeoutSeconds = 60;
/// accuracy-study: at most this many cases (each one truth solve at 200 steps, one inverse and
/// 3 x links estimates: ~20 ms) and distinct --links values.
constexpr std::size_t kMaxStudyCases = 1000;
constexpr std::size_t kMaxStudyLinkCounts = 20;

/// "--timeout S": seconds, a plain number or with an "s" suffix, in (0, kMaxTimeoutSeconds].
/// Throws UsageError naming the option otherwise.
double parseSeconds(std::string_view text, const std::string& what) {
    std::string_view number = text;
    if (!number.empty() && number.back() == 's') number.remove_suffix(1);
    double v = 0;
    const auto [end, ec] = std::from_chars(number.data(), number.data() + number.size(), v);
    if (number.empty() || ec != std::errc() || end != number.data() + number.size())
        throw UsageError(what + ": expected a number of seconds, got '" + std::string(text) + "'");
    if (!(std::isfinite(v) && v > 0 && v <= kMaxTimeoutSeconds))
        throw UsageError(what + ": must be > 0 and at most " + formatShort(kMaxTimeoutSeconds) +
                         " s, got " + std::string(text));
    return v;
}

std::chrono::steady_clock::time_point deadlineAfter(std::chrono::steady_clock::time_point start,
                                                    double seconds) {
    return start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                       std::chrono::duration<double>(seconds));
}

/// The status word and what it means for a solution that is not a valid shape, for messages:
/// "unresolved: the tip moves 6.3 mm when the steps are halved (tolerance 0.01 mm)".
std::string describeSolution(const CosseratSolution& sol, const CosseratOptions& o) {
    std::string text = statusWord(toEstimateStatus(sol.status));
    switch (sol.status) {
        case CosseratStatus::Unresolved:
            return text + ": the Cosserat solution converged, but its tip moves " +
                   formatShort(sol.resolution * 1e3) + " mm when the steps are halved (tolerance " +
                   formatShort(o.resolutionTolerance * 1e3) + " mm)";
        case CosseratStatus::NearSingular:
            return text + ": the Cosserat solution converged, but its shooting Jacobian is " +
                   "near-singular (smallest singular value " + formatShort(sol.conditioning) +
                   ", threshold " + formatShort(o.singularTolerance) +
                   "): snapping or several equilibria, it may not be the robot's shape";
        case CosseratStatus::BeyondStrain:
            return text + ": the Cosserat solution converged and is resolved, but tube " +
                   std::to_string(sol.strainTube + 1) + "'s bending strain is " +
                   formatShort(sol.strainRatio) +
                   " times its max_strain at s = " + formatShort(sol.strainS * 1e3) + " mm";
        case CosseratStatus::NotConverged:
            return text + ": " + toString(sol.status) + " (residual " + formatShort(sol.residual) +
                   ")";
        default:
            return text + ": " + toString(sol.status);
    }
}

}  // namespace

/// A Qt GUI application for painting text into images without a display: the offscreen
/// platform unless the caller chose one.
QGuiApplication& guiForPainting() {
    if (auto* app = qobject_cast<QGuiApplication*>(QCoreApplication::instance())) return *app;
    if (qEnvironmentVariableIsEmpty("QT_QPA_PLATFORM")) qputenv("QT_QPA_PLATFORM", "offscreen");
    static int argc = 1;
    static char name[] = "ctrsense-cli";
    static char* argv[] = {name, nullptr};
    static QGuiApplication app(argc, argv);
    return app;
}

Backbone solveCosseratInverse(const Robot& robot, const Configuration& q, const Wrench& w_B,
                              bool gravity) {
    CosseratOptions o;
    o.gravity = gravity;
    CosseratWorkspace ws(robot, o);
    const CosseratSolution& sol = solveInverse(robot, q, w_B, ws);
    if (!sol.converged)
        throw std::runtime_error("cosserat inverse solve failed: " + describeSolution(sol, o));
    Backbone b;
    resampleCentreline(sol, 0.001, b);
    return b;
}

// ---------------------------------------------------------------------------------------------
// simulate

namespace {

std::string simulateUsage() {
    return "Usage:\n"
           "  ctrsense-cli simulate --robot FILE --config a1,b1,...,aN,bN\n"
           "                        [--tip-force fx,fy,fz] [--tip-moment mx,my,mz] [--no-gravity]\n"
           "                        [--spacing 1mm] [--steps N] [--frame base|world] [--out FILE]\n"
           "                        [--timeout S]\n"
           "\n"
           "Solves the Cosserat-rod model (Rucker et al. 2010) for known loads at the innermost\n"
           "tube's tip (base frame, N and N·m) plus the tubes' weight, and writes the innermost\n"
           "tube's centreline as shape CSV (s,x,y,z,r11..r33, every --spacing, default 1 mm).\n"
           "Then one JSON line: base_force, base_moment (the resultant of all external loads in "
           "B,\n"
           "about B's origin), converged, residual, resolution (m: how far the tip moves when the\n"
           "steps are halved), conditioning (smallest singular value of the shooting Jacobian),\n"
           "iterations, time_ms, tip_position, strain_ratio (the largest bending strain over\n"
           "its tube's max_strain), status (ok, not_converged, unresolved, near_singular,\n"
           "beyond_strain, non_finite_result). With --out the CSV goes to the file and stdout\n"
           "has the JSON line alone. A solution that is not ok (not converged, unresolved: its\n"
           "tip moves more than 0.01 mm when the steps are halved, near-singular: snapping or\n"
           "several equilibria, or beyond_strain: a tube bent past its max_strain) writes no\n"
           "CSV, prints the JSON line, says why on stderr and exits with 1.\n"
           "  --steps N     RK4 steps per segment (default 50); N times the robot's segments (2 "
           "per\n"
           "                tube) at most 200000\n"
           "  --spacing D   at most 10^6 rows: the tip length / D\n"
           "  --timeout S   time budget in seconds (default 60): past it the solve stops, exit 1\n";
}

}  // namespace

int runSimulate(const std::vector<std::string>& args, std::ostream& out) {
    const auto start = std::chrono::steady_clock::now();
    const Options o = toMap(parseOptions(args,
                                         {{"--help", false},
                                          {"-h", false},
                                          {"--robot", true},
                                          {"--config", true},
                                          {"--tip-force", true},
                                          {"--tip-moment", true},
                                          {"--no-gravity", false},
                                          {"--spacing", true},
                                          {"--steps", true},
                                          {"--frame", true},
                                          {"--out", true},
                                          {"--timeout", true}},
                                         "simulate"));
    if (o.count("--help") || o.count("-h")) {
        out << simulateUsage();
        return kExitOk;
    }
    if (!o.count("--robot")) throw UsageError("simulate: --robot is required");
    if (!o.count("--config")) throw UsageError("simulate: --config is required");
    TipLoad load;
    if (o.count("--tip-force"))
        load.force_B = parseVec3(o.at("--tip-force"), Quantity::Force, "--tip-force");
    if (o.count("--tip-moment"))
        load.moment_B = parseVec3(o.at("--tip-moment"), Quantity::Moment, "--tip-moment");
    const double spacing = o.count("--spacing")
                               ? parseQuantity(o.at("--spacing"), Quantity::Length, "--spacing")
                               : 0.001;
    if (!(spacing > 0)) throw UsageError("--spacing must be > 0");
    OutputFrame frame = OutputFrame::Base;
    if (o.count("--frame")) {
        if (o.at("--frame") == "world")
            frame = OutputFrame::World;
        else if (o.at("--frame") != "base")
            throw UsageError("--frame: expected base or world, got '" + o.at("--frame") + "'");
    }
    const double timeout = o.count("--timeout") ? parseSeconds(o.at("--timeout"), "--timeout")
                                                : kDefaultTimeoutSeconds;
    CosseratOptions co;
    co.gravity = !o.count("--no-gravity");
    co.maxPointForces = 0;  // simulate has none: the workspace keeps nodes for the segments only
    if (o.count("--steps"))
        co.stepsPerSegment = parseInt(o.at("--steps"), 1, kMaxCosseratSteps, "--steps");

    const Robot robot = loadRobotFile(o.at("--robot"));
    const Configuration q = parseConfiguration(o.at("--config"), robot.tubeCount());
    const ConfigCheck check = checkConfiguration(robot, q);
    if (!check.ok()) throw UsageError("--config: " + describe(check, robot, q));
    // The work the command line asks for, bounded before anything is allocated.
    const long long segments = 2LL * robot.tubeCount();
    const long long steps = co.stepsPerSegment * segments;
    if (steps > kMaxSimulateSteps)
        throw UsageError(
            "--steps " + std::to_string(co.stepsPerSegment) + " x " + std::to_string(segments) +
            " segments (2 per tube) = " + std::to_string(steps) +
            " steps per integration, more than " + std::to_string(kMaxSimulateSteps) +
            "; use --steps " + std::to_string(kMaxSimulateSteps / segments) + " or less");
    const double tipLength = q.beta[0] + robot.tubes[0].length();  // s of the innermost tip
    if (tipLength / spacing > kMaxShapeRows)
        throw UsageError("--spacing " + formatShort(spacing) + " m: the " + formatShort(tipLength) +
                         " m robot would give " + formatShort(std::floor(tipLength / spacing) + 2) +
                         " rows, more than " + formatShort(kMaxShapeRows) + "; use --spacing " +
                         formatShort(tipLength / kMaxShapeRows) + " m or more");
    co.deadline = deadlineAfter(start, timeout);

    CosseratWorkspace ws(robot, co);
    const CosseratSolution& sol = solveForward(robot, q, load, ws);
    const EstimateStatus status = toEstimateStatus(sol.status);
    const std::string json = std::string("{\"base_force\":") + jsonVec(sol.base_B.force) +
                             ",\"base_moment\":" + jsonVec(sol.base_B.moment) +
                             ",\"converged\":" + (sol.converged ? "true" : "false") +
                             ",\"residual\":" + jsonNumber(sol.residual) +
                             ",\"resolution\":" + jsonNumber(sol.resolution) +
                             ",\"conditioning\":" + jsonNumber(sol.conditioning) +
                             ",\"strain_ratio\":" + jsonNumber(sol.strainRatio) +
                             ",\"iterations\":" + std::to_string(sol.iterations) +
                             ",\"time_ms\":" + jsonNumber(sol.timeMs) + ",\"tip_position\":" +
                             jsonVec(sol.count ? sol.tipPose_B.p : Vec3::Constant(NAN)) +
                             ",\"status\":\"" + statusWord(status) + "\"}\n";
    if (!sol.converged) {
        // No shape: the JSON line says what was found, stderr why (run() prefixes it).
        out << json;
        out.flush();
        if (sol.status == CosseratStatus::TimedOut)
            throw std::runtime_error("simulate: stopped after the " + formatShort(timeout) +
                                     " s time budget (--timeout) before the solve finished; "
                                     "no shape written");
        throw std::runtime_error(
            "simulate: " + describeSolution(sol, co) + "; no shape written" +
            (sol.status == CosseratStatus::Unresolved ? " (more --steps?)" : ""));
    }
    Backbone b;
    resampleCentreline(sol, spacing, b);
    const std::string csv = shapeCsv(robot, b, frame);
    std::optional<std::string> path;
    if (o.count("--out")) path = o.at("--out");
    writeText(csv, path, out);
    out << json;
    out.flush();
    return kExitOk;
}

// ---------------------------------------------------------------------------------------------
// accuracy-study

namespace {

std::string studyUsage() {
    return "Usage:\n"
           "  ctrsense-cli accuracy-study --robot FILE --out DIR [--cases FILE]\n"
           "                              [--links 5,10,20,50,100,200] [--no-gravity]\n"
           "                              [--timeout S]\n"
           "\n"
           "For each case (a configuration and a tip load), solves the Cosserat model (the\n"
           "truth; RK4, 200 steps per segment), feeds its base wrench to Algorithm 1 with every\n"
           "scheme (paper, midpoint, midpoint2) at each link count, and to the Cosserat inverse\n"
           "estimator, and compares the tips: position error in mm and % of the robot's length,\n"
           "orientation error in degrees. Writes DIR/accuracy.csv, DIR/summary.md and\n"
           "DIR/accuracy.png (error against links, as the paper's Fig. 4, and against the\n"
           "outer tube's relative rotation).\n"
           "\n"
           "Default cases: the outermost tube turned 0, 30, ..., 180 deg against the others, each\n"
           "with no load and with 15 g and 25 g hanging at the tip. --cases FILE: CSV with header\n"
           "alpha_1,beta_1,...,alpha_N,beta_N,fx,fy,fz (SI, tip force in the base frame), at most\n"
           "1000 cases. --links: at most 20 distinct values, each 1..10000. A case whose truth is\n"
           "not a valid solution (not converged, unresolved, near-singular) stops the study with\n"
           "1; an inverse estimate that is not ok is left out and named in summary.md.\n"
           "--timeout S: time budget in seconds (default 60); past it the study stops, exit 1.\n";
}

struct StudyCase {
    Configuration q;
    Vec3 tipForce_B = Vec3::Zero();
    double relativeDeg = 0;  ///< outermost tube's alpha minus the innermost's
    double loadGrams = 0;
};

std::vector<StudyCase> defaultCases(const Robot& robot, bool gravity) {
    std::vector<StudyCase> cases;
    const int n = robot.tubeCount();
    const Vec3 g_B = gravity && robot.gravity_W.norm() > 0 ? robot.gravity_B() : Vec3(-9.81, 0, 0);
    for (int deg = 0; deg <= 180; deg += 30) {
        if (n == 1 && deg > 0) break;  // one tube: rotation changes nothing but the plane
        for (double grams : {0.0, 15.0, 25.0}) {
            StudyCase c;
            c.q = Configuration::home(n);
            c.q.alpha[n - 1] = deg * M_PI / 180;
            c.relativeDeg = n > 1 ? deg : 0;
            c.loadGrams = grams;
            c.tipForce_B = grams * 1e-3 * g_B;
            cases.push_back(c);
        }
    }
    return cases;
}

std::vector<StudyCase> casesFromFile(const std::string& path, const Robot& robot) {
    const CsvTable t = readCsvFile(path);
    const int n = robot.tubeCount();
    if (t.rows.size() > kMaxStudyCases)  // before any case is checked
        throw CsvError(path + ": " + std::to_string(t.rows.size()) + " cases, more than " +
                       std::to_string(kMaxStudyCases) + " (--cases)");
    std::vector<StudyCase> cases;
    for (std::size_t r = 0; r < t.rows.size(); ++r) {
        StudyCase c;
        c.q = Configuration::home(n);
        for (int i = 0; i < n; ++i) {
            c.q.alpha[i] = t.rows[r][t.column("alpha_" + std::to_string(i + 1), path)];
            c.q.beta[i] = t.rows[r][t.column("beta_" + std::to_string(i + 1), path)];
        }
        c.tipForce_B = Vec3(t.rows[r][t.column("fx", path)], t.rows[r][t.column("fy", path)],
                            t.rows[r][t.column("fz", path)]);
        if (!c.tipForce_B.allFinite())
            throw CsvError(path + ": row " + std::to_string(r + 1) + ": tip force is not finite");
        const ConfigCheck check = checkConfiguration(robot, c.q);
        if (!check.ok())
            throw CsvError(path + ": row " + std::to_string(r + 1) + ": " +
                           describe(check, robot, c.q));
        c.relativeDeg = (c.q.alpha[n - 1] - c.q.alpha[0]) * 180 / M_PI;
        c.loadGrams = c.tipForce_B.norm() / 9.81 * 1e3;
        cases.push_back(c);
    }
    if (cases.empty()) throw CsvError(path + ": no cases");
    if (cases.size() > kMaxStudyCases)
        throw CsvError(path + ": " + std::to_string(cases.size()) + " cases, more than " +
                       std::to_string(kMaxStudyCases) + " (--cases)");
    return cases;
}

struct StudyRow {
    int caseIndex;
    std::string model;  ///< "paper", "midpoint", "midpoint2", "cosserat"
    int links;          ///< 0 for cosserat
    double errorMm, errorPct, orientationDeg;
    /// Algorithm 1's status word: at few links an estimate crosses its scheme's turn-per-link
    /// bound (beyond_link_bound); its backbone is kept and measured all the same, since the
    /// study is about that discretisation error.
    std::string status = "ok";
};

/// An inverse estimate that is not ok (status word), per case.
struct StudyMiss {
    int caseIndex;
    std::string status;
};

}  // namespace

int runAccuracyStudy(const std::vector<std::string>& args, std::ostream& out) {
    const auto commandStart = std::chrono::steady_clock::now();
    const Options o = toMap(parseOptions(args,
                                         {{"--help", false},
                                          {"-h", false},
                                          {"--robot", true},
                                          {"--out", true},
                                          {"--cases", true},
                                          {"--links", true},
                                          {"--no-gravity", false},
                                          {"--timeout", true}},
                                         "accuracy-study"));
    if (o.count("--help") || o.count("-h")) {
        out << studyUsage();
        return kExitOk;
    }
    if (!o.count("--robot")) throw UsageError("accuracy-study: --robot is required");
    if (!o.count("--out")) throw UsageError("accuracy-study: --out DIR is required");
    std::vector<int> links = {5, 10, 20, 50, 100, 200};
    if (o.count("--links")) {
        links.clear();
        for (std::string_view item : splitList(o.at("--links")))
            links.push_back(parseInt(item, 1, 10000, "--links"));
        std::sort(links.begin(), links.end());
        links.erase(std::unique(links.begin(), links.end()), links.end());
        if (links.size() > kMaxStudyLinkCounts)
            throw UsageError("--links: " + std::to_string(links.size()) +
                             " distinct values, more than " + std::to_string(kMaxStudyLinkCounts));
    }
    const double timeout = o.count("--timeout") ? parseSeconds(o.at("--timeout"), "--timeout")
                                                : kDefaultTimeoutSeconds;
    const auto deadline = deadlineAfter(commandStart, timeout);
    auto stopped = [&](std::size_t done, std::size_t total) {
        return std::runtime_error("accuracy-study: stopped after the " + formatShort(timeout) +
                                  " s time budget (--timeout), " + std::to_string(done) + " of " +
                                  std::to_string(total) + " cases done; nothing written");
    };
    const bool gravity = !o.count("--no-gravity");
    const Robot robot = loadRobotFile(o.at("--robot"));
    const std::vector<StudyCase> cases =
        o.count("--cases") ? casesFromFile(o.at("--cases"), robot) : defaultCases(robot, gravity);
    const QString dir = QString::fromStdString(o.at("--out"));
    if (!QDir().mkpath(dir)) throw std::runtime_error(o.at("--out") + ": cannot create folder");

    CosseratOptions truthOptions;
    truthOptions.gravity = gravity;
    truthOptions.stepsPerSegment = 200;  // the truth: 1e-8 m of the converged model at 50
    truthOptions.maxPointForces = 0;
    truthOptions.deadline = deadline;
    CosseratWorkspace truthWs(robot, truthOptions);
    CosseratOptions inverseOptions;
    inverseOptions.gravity = gravity;
    inverseOptions.deadline = deadline;
    CosseratWorkspace inverseWs(robot, inverseOptions);
    std::vector<StudyMiss> misses;
    const Scheme schemes[] = {Scheme::Paper, Scheme::Midpoint, Scheme::Midpoint2};

    std::vector<StudyRow> rows;
    const auto start = std::chrono::steady_clock::now();
    for (std::size_t ci = 0; ci < cases.size(); ++ci) {
        if (std::chrono::steady_clock::now() >= deadline) throw stopped(ci, cases.size());
        const StudyCase& c = cases[ci];
        TipLoad load;
        load.force_B = c.tipForce_B;
        const CosseratSolution& truth = solveForward(robot, c.q, load, truthWs);
        if (truth.status == CosseratStatus::TimedOut) throw stopped(ci, cases.size());
        if (!truth.converged)
            throw std::runtime_error(
                "case " + std::to_string(ci + 1) + ": the Cosserat truth " +
                "is not a valid solution: " + describeSolution(truth, truthOptions));
        const Pose tipTrue = truth.tipPose_B;
        const double length = truth.s[truth.count - 1];
        const Wrench w = truth.base_B;
        for (Scheme scheme : schemes) {
            for (int n : links) {
                EstimatorOptions eo;
                eo.linksPerSegment = n;
                eo.scheme = scheme;
                eo.gravity = gravity;
                EstimatorWorkspace ws(robot, eo);
                const EstimateResult r = estimate(robot, c.q, w, ws);
                if (r.joints == 0)  // no backbone at all (not a bound crossed)
                    throw std::runtime_error("case " + std::to_string(ci + 1) +
                                             ": estimate: " + describe(r, robot));
                const Pose tip = ws.backbone.tip_B();
                const double e = (tip.p - tipTrue.p).norm();
                rows.push_back({static_cast<int>(ci), toString(scheme), n, e * 1e3,
                                100 * e / length, rotationAngle(tip.R, tipTrue.R) * 180 / M_PI,
                                statusWord(r.status)});
            }
        }
        const CosseratSolution& inv = solveInverse(robot, c.q, w, inverseWs);
        if (inv.status == CosseratStatus::TimedOut) throw stopped(ci, cases.size());
        if (inv.converged) {
            const double e = (inv.tipPose_B.p - tipTrue.p).norm();
            rows.push_back({static_cast<int>(ci), "cosserat", 0, e * 1e3, 100 * e / length,
                            rotationAngle(inv.tipPose_B.R, tipTrue.R) * 180 / M_PI});
        } else {
            misses.push_back({static_cast<int>(ci), statusWord(toEstimateStatus(inv.status))});
        }
    }
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

    // accuracy.csv
    std::string csv =
        "case,relative_rotation_deg,tip_load_g,model,links,tip_error_mm,tip_error_pct,"
        "orientation_error_deg,status\n";
    for (const StudyRow& r : rows) {
        const StudyCase& c = cases[static_cast<std::size_t>(r.caseIndex)];
        csv += std::to_string(r.caseIndex + 1) + "," + formatShort(c.relativeDeg) + "," +
               formatShort(c.loadGrams) + "," + r.model + "," + std::to_string(r.links) + "," +
               formatShort(r.errorMm) + "," + formatShort(r.errorPct) + "," +
               formatShort(r.orientationDeg) + "," + r.status + "\n";
    }
    writeText(csv, (dir + "/accuracy.csv").toStdString(), out);

    // summary.md: per model and link count, mean and max over the cases; then at 50 links per
    // relative rotation.
    const int nRef = std::find(links.begin(), links.end(), 50) != links.end() ? 50 : links.back();
    std::string md = "# Accuracy study: " + robot.name + "\n\n" + std::to_string(cases.size()) +
                     " cases; truth: Cosserat model (RK4, 200 steps per segment); " +
                     (gravity ? "gravity on" : "gravity off") +
                     ". Tip position error (mm, % of "
                     "length) and orientation error (deg).\n\n"
                     "| model | links | mean mm | max mm | mean % | max % | mean deg | max deg |\n"
                     "|---|---|---|---|---|---|---|---|\n";
    std::vector<std::pair<std::string, int>> groups;
    for (const StudyRow& r : rows)
        if (std::find(groups.begin(), groups.end(), std::make_pair(r.model, r.links)) ==
            groups.end())
            groups.emplace_back(r.model, r.links);
    for (const auto& [model, n] : groups) {
        double sum = 0, mx = 0, sumP = 0, mxP = 0, sumD = 0, mxD = 0;
        int count = 0;
        for (const StudyRow& r : rows) {
            if (r.model != model || r.links != n) continue;
            sum += r.errorMm, sumP += r.errorPct, sumD += r.orientationDeg;
            mx = std::max(mx, r.errorMm), mxP = std::max(mxP, r.errorPct);
            mxD = std::max(mxD, r.orientationDeg);
            ++count;
        }
        md += "| " + model + " | " + (n ? std::to_string(n) : std::string("-")) + " | " +
              formatShort(sum / count) + " | " + formatShort(mx) + " | " +
              formatShort(sumP / count) + " | " + formatShort(mxP) + " | " +
              formatShort(sumD / count) + " | " + formatShort(mxD) + " |\n";
    }
    {
        StatusCounts counts;
        long total = 0;
        for (const StudyRow& r : rows) {
            if (r.model == "cosserat") continue;
            EstimateStatus st = EstimateStatus::Ok;
            parseStatusWord(r.status, st);
            counts.add(st);
            ++total;
        }
        if (counts.notOk() > 0) {
            md += "\n" + std::to_string(counts.notOk()) + " of " + std::to_string(total) +
                  " Algorithm 1 estimates are not ok (column status of accuracy.csv):";
            for (int i = 1; i < kEstimateStatusCount; ++i)
                if (counts.counts[i] > 0)
                    md += std::string(" ") + statusWord(static_cast<EstimateStatus>(i)) + " " +
                          std::to_string(counts.counts[i]) + ";";
            md.back() = '.';
            md +=
                " Their errors are included above: the study measures the discretisation "
                "error that the bounds guard against.\n";
        }
    }
    md += "\nAt " + std::to_string(nRef) +
          " links per segment, by the outermost tube's rotation "
          "against the innermost (max over the loads, mm):\n\n"
          "| relative rotation (deg) | paper | midpoint | midpoint2 | cosserat inverse |\n"
          "|---|---|---|---|---|\n";
    std::vector<double> angles;
    for (const StudyCase& c : cases)
        if (std::find(angles.begin(), angles.end(), c.relativeDeg) == angles.end())
            angles.push_back(c.relativeDeg);
    std::sort(angles.begin(), angles.end());
    auto maxAt = [&](double angle, const std::string& model, int n) {
        double mx = -1;
        for (const StudyRow& r : rows)
            if (r.model == model && r.links == n &&
                cases[static_cast<std::size_t>(r.caseIndex)].relativeDeg == angle)
                mx = std::max(mx, r.errorMm);
        return mx;
    };
    for (double a : angles) {
        md += "| " + formatShort(a);
        for (const char* m : {"paper", "midpoint", "midpoint2"})
            md += " | " + formatShort(maxAt(a, m, nRef));
        const double inv = maxAt(a, "cosserat", 0);
        md += " | " + (inv >= 0 ? formatShort(inv) : std::string("no valid estimate")) + " |\n";
    }
    if (!misses.empty()) {
        md += "\nCosserat inverse estimates that are not ok (left out above):";
        for (const StudyMiss& m : misses)
            md += " case " + std::to_string(m.caseIndex + 1) + " " + m.status + ";";
        md.back() = '.';
        md += "\n";
    }
    md += "\n" + std::to_string(rows.size()) + " estimates in " + formatShort(seconds) + " s.\n";
    writeText(md, (dir + "/summary.md").toStdString(), out);

    // accuracy.png: left, error against links (mean over the cases with the smallest relative
    // rotation, like the paper's Fig. 4); right, error against relative rotation at nRef.
    guiForPainting();
    QImage image(1600, 700, QImage::Format_RGB32);
    image.fill(Qt::white);
    {
        QPainter p(&image);
        ui::Chart left;
        left.title = QString("Tip error against links (relative rotation %1 deg, mean over loads)")
                         .arg(angles.front());
        left.legend = ui::LegendCorner::BottomLeft;
        left.xAxis = {"links per segment", true};
        left.yAxis = {"tip position error (% of length)", true};
        ui::Chart right;
        right.title = QString("Tip error at %1 links against relative rotation").arg(nRef);
        right.xAxis = {"outermost tube's rotation against the innermost (deg)", false};
        right.yAxis = {"tip position error (mm, max over loads)", true};
        right.legend = ui::LegendCorner::BottomRight;
        int color = 0;
        for (const char* m : {"paper", "midpoint", "midpoint2"}) {
            ui::ChartSeries s;
            s.name = m;
            s.color = ui::seriesColor(color);
            for (int n : links) {
                double sum = 0;
                int count = 0;
                for (const StudyRow& r : rows)
                    if (r.model == m && r.links == n &&
                        cases[static_cast<std::size_t>(r.caseIndex)].relativeDeg == angles.front())
                        sum += r.errorPct, ++count;
                s.x.push_back(n);
                s.y.push_back(count ? sum / count : NAN);
            }
            left.series.push_back(s);
            ui::ChartSeries sr;
            sr.name = QString("%1, %2 links").arg(m).arg(nRef);
            sr.color = ui::seriesColor(color);
            for (double a : angles) {
                sr.x.push_back(a);
                sr.y.push_back(maxAt(a, m, nRef));
            }
            right.series.push_back(sr);
            ++color;
        }
        ui::ChartSeries inv;
        inv.name = "cosserat inverse";
        inv.color = ui::seriesColor(color);
        inv.dashed = true;
        for (double a : angles) {
            inv.x.push_back(a);
            const double e = maxAt(a, "cosserat", 0);
            inv.y.push_back(e >= 0 ? e : NAN);
        }
        right.series.push_back(inv);
        ui::paintChart(p, QRectF(0, 0, 800, 700), left);
        ui::paintChart(p, QRectF(800, 0, 800, 700), right);
    }
    if (!image.save(dir + "/accuracy.png", "PNG"))
        throw std::runtime_error(o.at("--out") + "/accuracy.png: cannot write file");

    out << md;
    out << "wrote " << o.at("--out") << "/accuracy.csv, summary.md, accuracy.png\n";
    return kExitOk;
}

}  // namespace ctr::cli
