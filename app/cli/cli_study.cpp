// ctrsense-cli study table5 (issue 11, "The paper's Table 5, on the simulated rig"): the paper's
// multi-tube experiment (its section 3.3) on the simulator, written as sessions and evaluated
// through `evaluate`'s code (evaluateSessionMarkers), beside the paper's printed Table 5.
#include <QFile>
#include <QGuiApplication>
#include <QImage>
#include <QPainter>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "chart/bar_chart.h"
#include "chart/chart_painter.h"
#include "cli.h"
#include "ctr/chunk_pipeline.h"
#include "ctr/marker_metrics.h"
#include "ctr/robot.h"
#include "ctr/session.h"
#include "ctr/simulator.h"
#include "ctr/text.h"

namespace ctr::cli {

namespace {

using Options = std::map<std::string, std::string>;

// The paper's hold (section 3.3): "5 s to relax vibrations ... plus 1 s to measure and average
// the measured force and torque", with the JR3 read at 8 kHz (the rig's rate). The simulator is
// static, so the settling is implicit; the 1 s average is taken for real (see simulateLine).
constexpr double kSensorRateHz = 8000;
constexpr int kSamplesPerHold = 8000;  // 1 s at kSensorRateHz

/// The paper's Table 5 as printed (mm; "MAE" is the mean of Euclidean errors, "STD" their
/// standard deviation). It gives no maxima.
struct PaperRow {
    int outerMm, tipG;
    double maeBackbone, stdBackbone, maeTip, stdTip;
};
constexpr PaperRow kPaperTable5[] = {
    {50, 15, 5.22, 7.91, 16.11, 12.77}, {50, 25, 5.29, 8.34, 14.74, 11.95},
    {75, 15, 2.89, 3.76, 9.50, 6.52},   {75, 25, 3.69, 6.01, 14.52, 11.50},
    {100, 15, 1.39, 1.68, 4.47, 2.94},  {100, 25, 1.91, 2.43, 6.02, 3.98},
};

const PaperRow* paperRow(int outerMm, double tipG) {
    for (const PaperRow& r : kPaperTable5)
        if (r.outerMm == outerMm && r.tipG == tipG) return &r;
    return nullptr;
}

/// The bundled robot of Table 1's row with this outer tube (resources/robots, compiled in).
Robot tableOneRobot(int outerMm) {
    const std::string file = outerMm == 100 ? "robot-paper-two-tube.json"
                                            : "robot-paper-two-tube-" + std::to_string(outerMm) + ".json";
    QFile f(QString::fromStdString(":/robots/" + file));
    if (!f.open(QIODevice::ReadOnly)) throw std::runtime_error("bundled " + file + ": missing");
    return parseRobotJson(f.readAll().toStdString(), "bundled " + file);
}

std::string studyUsage() {
    return "Usage: ctrsense-cli study table5 --out DIR [--outer 100,75,50] [--masses 15,25]\n"
           "                                 [--step-deg 9] [--threads N] [--seed N]\n"
           "                                 [--marker-noise-mm 0.235] [--no-sensor-noise] [--links 50]\n"
           "\n"
           "The paper's multi-tube experiment (its section 3.3, Table 5) on the simulated rig:\n"
           "for each outer tube of Table 1 (--outer, mm: the bundled robot files\n"
           "robot-paper-two-tube[-75|-50].json) and tip mass (--masses, g), both tubes swept over\n"
           "[-90, 90] deg in --step-deg steps (9: 21 x 21 = 441 holds), in the paper's order (the\n"
           "inner tube sweeps, the outer one steps at each end). Each hold: the simulator's static\n"
           "Cosserat solve with the mass hanging at the tip, the sensor's 8 kHz samples with its\n"
           "noise (the realistic sensor's white noise; no bias or cross-coupling, which a tared,\n"
           "calibrated sensor removes) averaged over 1 s, and one frame of 15 markers 5 mm apart\n"
           "from the tip with --marker-noise-mm Gaussian noise per axis (no dropouts).\n"
           "\n"
           "The holds are written as sessions, DIR/sessions/outer<mm>-<g>g (one wrench, config and\n"
           "marker row per hold at t = hold index s; filter off in session.json: each row is already\n"
           "a 1 s mean), then each session is evaluated as 'ctrsense-cli evaluate' does it, with\n"
           "Algorithm 1 (schemes paper, midpoint, midpoint2; --links per segment, default the paper's\n"
           "50) and the Cosserat inverse. table5.md also splits the mean backbone error by the\n"
           "tubes' relative rotation |alpha_2 - alpha_1| (Algorithm 1 is torsionally rigid).\n"
           "\n"
           "Writes DIR/table5.csv (outer_mm,tip_g,model,scheme,holds,mae_backbone_mm,\n"
           "std_backbone_mm,max_backbone_mm,mae_tip_mm,std_tip_mm,max_tip_mm; model algorithm1 or\n"
           "cosserat, scheme empty for cosserat; holds: marker frames with an estimate),\n"
           "DIR/table5.md (beside the paper's Table 5), DIR/table5.png, and DIR/table5-rotation.csv\n"
           "(the mean backbone error per row by relative rotation: outer_mm,tip_g,model,scheme,\n"
           "relative_above_deg (empty: exactly 0),relative_to_deg,holds,mae_backbone_mm), then one\n"
           "JSON line:\n"
           "{\"rows\", \"holds\", \"holds_failed\", \"seconds\", \"simulate_seconds\",\n"
           "\"evaluate_seconds\", \"threads\", \"out\"}. DIR must not exist or be empty. Every figure is\n"
           "the same for any --threads (0 or absent: all cores) with the same --seed.\n"
           "Exit codes: 0 done, 1 a file or model problem, 2 usage.\n";
}

/// One hold's data, as the session gets it.
struct Hold {
    bool ok = false;
    std::string why;  ///< the simulator's status word when not ok
    Configuration q;
    Wrench mean_S;    ///< the 1 s mean of the raw samples, sensor frame
    MarkerFrame markers;
};

/// A seed per line of holds from the study's seed (SplitMix64's finaliser): lines get
/// independent streams whichever thread runs them.
std::uint64_t mixSeed(std::uint64_t seed, std::uint64_t a, std::uint64_t b) {
    std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * (a * 1000003ull + b + 1);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

struct StudyOptions {
    std::vector<int> outers{100, 75, 50};
    std::vector<double> massesG{15, 25};
    double stepDeg = 9;
    int threads = 0;
    std::uint64_t seed = 1;
    double markerNoiseM = 0.235e-3;
    bool sensorNoise = true;
    int links = 50;  ///< Algorithm 1's links per segment: the paper's n = 50
};

/// The holds of one line: the outer tube at alpha_2 = angles[line], the inner tube sweeping
/// all angles (upward on even lines, downward on odd ones: the paper's order). One simulator
/// runs the line, so each solve warm-starts from the previous hold, as on the rig. The wrench
/// is averaged for real, 8000 samples from RobotSimulator::nextWrench: the simulator's noise
/// model (and any bias or coupling it is given) stays in one place, and it costs about 1 ms
/// per hold. A hold the model cannot solve is marked failed and the line restarts cold after it.
void simulateLine(const Robot& robot, const StudyOptions& o, double massKg,
                  const std::vector<double>& angles, std::size_t line, std::uint64_t seed,
                  Hold* holds) {
    const std::size_t n = angles.size();
    const bool down = line % 2 == 1;
    const Vec3 tipForce_W = massKg * robot.gravity_W;
    std::size_t start = 0;
    while (start < n) {
        SimulationScript script;
        script.loop = false;
        for (std::size_t i = start; i < n; ++i) {
            ScriptStep step;
            step.duration = 1.0;
            step.q = Configuration::home(2);
            step.q.alpha[0] = angles[down ? n - 1 - i : i];
            step.q.alpha[1] = angles[line];
            step.tipForce_W = tipForce_W;
            script.steps.push_back(step);
        }
        SimulatorOptions so;
        so.sampleRateHz = kSensorRateHz;
        so.noiseStd_S = o.sensorNoise ? realisticSensorOptions().noiseStd_S : Vec6::Zero();
        so.markerNoiseStd = o.markerNoiseM;
        so.dropProbability = 0;
        so.seed = mixSeed(seed, start, 0);
        RobotSimulator sim(robot, script, so);
        std::size_t failedAt = n;
        for (std::size_t i = start; i < n && failedAt == n; ++i) {
            Hold& h = holds[i];
            h.q = script.steps[i - start].q;
            Vec6 sum = Vec6::Zero();
            WrenchSample s;
            for (int k = 0; k < kSamplesPerHold; ++k) {
                if (!sim.nextWrench(s)) {
                    failedAt = i;
                    break;
                }
                sum += s.raw_S.toVec6();
            }
            if (failedAt == i) {
                h.ok = false;
                h.why = statusWord(toEstimateStatus(sim.lastStatus()));
                break;
            }
            h.mean_S = Wrench::fromVec6(sum / static_cast<double>(kSamplesPerHold));
            const double local = static_cast<double>(i - start);
            if (!sim.markersAt(local + 0.5, h.markers)) {
                failedAt = i;
                h.ok = false;
                h.why = statusWord(toEstimateStatus(sim.lastStatus()));
                break;
            }
            h.ok = true;
        }
        start = failedAt == n ? n : failedAt + 1;
    }
}

/// Runs job(i) for i in [0, count) on `threads` threads (the calling one among them). Each job
/// writes only its own results, so the outcome does not depend on the thread count; the first
/// failing job's exception (lowest index) is rethrown.
template <class Job>
void runJobs(std::size_t count, int threads, const Job& job) {
    std::atomic<std::size_t> next{0};
    std::vector<std::exception_ptr> errors(count);
    const auto work = [&] {
        for (std::size_t i = next++; i < count; i = next++) {
            try {
                job(i);
            } catch (...) {
                errors[i] = std::current_exception();
            }
        }
    };
    std::vector<std::thread> pool;
    const auto extra = static_cast<std::size_t>(std::max(0, threads - 1));
    for (std::size_t t = 0; t < std::min(extra, count); ++t) pool.emplace_back(work);
    work();
    for (std::thread& t : pool) t.join();
    for (const std::exception_ptr& e : errors)
        if (e) std::rethrow_exception(e);
}

/// A session of one outer tube and mass: the study's holds in order, t = hold index.
void writeSession(const std::string& dir, const Robot& robot, int outerMm, double massG,
                  const StudyOptions& o, const std::vector<Hold>& holds) {
    session::SessionInfo info;
    info.ctrsenseVersion = CTRSENSE_VERSION;
    info.startUtc = session::utcNow();
    info.startSteadyNs = 0;
    info.notes = "ctrsense-cli study table5: outer tube " + std::to_string(outerMm) + " mm, " +
                 formatShort(massG) + " g at the tip, both tubes over [-90, 90] deg in " +
                 formatShort(o.stepDeg) + " deg steps; each row is one hold: the mean of " +
                 std::to_string(kSamplesPerHold) + " wrench samples at 8 kHz (1 s) and one marker frame";
    info.robot = robot;
    info.rigName = "simulated rig (study table5)";
    info.devices.push_back({"simulator", "sim://", "simulator", {"wrench", "drive", "tracker"}});
    info.estimator.model = "algorithm1";
    info.estimator.filterOn = false;  // each row is already a 1 s average
    info.estimator.sampleRateHz = 1;  // one row per hold, 1 s apart
    info.correspondence = defaultCorrespondence();
    info.markerFrame = "world";  // the simulator's markers are in W
    session::SessionWriter w(dir, info, {});
    for (std::size_t i = 0; i < holds.size(); ++i) {
        const Hold& h = holds[i];
        if (!h.ok) continue;
        const auto ns = static_cast<std::int64_t>(i) * 1'000'000'000;
        const auto seq = static_cast<std::int64_t>(i);
        w.appendConfiguration(ns, seq, h.q, nullptr);
        WrenchSample s;
        s.sequence = seq;
        s.t = static_cast<double>(i);
        s.hostNs = ns;
        s.raw_S = h.mean_S;
        w.appendWrench(s);
        MarkerFrame m = h.markers;
        m.sequence = seq;
        m.t = static_cast<double>(i);
        m.hostNs = ns;
        w.appendMarkers(m);
    }
    if (!w.close() || w.failed()) throw std::runtime_error(w.error());
}

struct ModelRun {
    const char* model;   ///< "algorithm1" or "cosserat"
    const char* scheme;  ///< "" for cosserat
    EstimatorModel estimator;
    Scheme algorithm1Scheme;
};
constexpr ModelRun kRuns[] = {
    {"algorithm1", "paper", EstimatorModel::Algorithm1, Scheme::Paper},
    {"algorithm1", "midpoint", EstimatorModel::Algorithm1, Scheme::Midpoint},
    {"algorithm1", "midpoint2", EstimatorModel::Algorithm1, Scheme::Midpoint2},
    {"cosserat", "", EstimatorModel::Cosserat, Scheme::Midpoint2},
};
constexpr std::size_t kRunCount = sizeof kRuns / sizeof kRuns[0];

struct Row {
    int outerMm;
    double massG;
    const ModelRun* run;
    EvaluateResult result;
};

std::string cell(double v) { return std::isfinite(v) ? formatShort(v) : std::string(); }
std::string mdCell(double v) {
    if (!std::isfinite(v)) return "-";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2f", v);
    return buf;
}

std::vector<std::string_view> items(const Options& o, const char* name, const char* fallback) {
    return splitList(o.count(name) ? std::string_view(o.at(name)) : std::string_view(fallback));
}

StudyOptions parseStudyOptions(const Options& o) {
    StudyOptions s;
    s.outers.clear();
    for (std::string_view v : items(o, "--outer", "100,75,50")) {
        const int mm = parseInt(v, 1, 1000, "--outer");
        if (mm != 100 && mm != 75 && mm != 50)
            throw UsageError("--outer: " + std::to_string(mm) +
                             " mm is not an outer tube of the paper's Table 1 (100, 75, 50)");
        if (std::find(s.outers.begin(), s.outers.end(), mm) != s.outers.end())
            throw UsageError("--outer: " + std::to_string(mm) + " is given twice");
        s.outers.push_back(mm);
    }
    s.massesG.clear();
    for (std::string_view v : items(o, "--masses", "15,25")) {
        const int g = parseInt(v, 0, 1000, "--masses (g)");
        if (std::find(s.massesG.begin(), s.massesG.end(), g) != s.massesG.end())
            throw UsageError("--masses: " + std::to_string(g) + " is given twice");
        s.massesG.push_back(g);
    }
    if (o.count("--step-deg")) {
        // Degrees, the option's unit: "9" or "9deg".
        std::string_view text = o.at("--step-deg");
        if (text.size() > 3 && text.substr(text.size() - 3) == "deg") text.remove_suffix(3);
        double deg = 0;
        const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), deg);
        if (text.empty() || ec != std::errc() || end != text.data() + text.size())
            throw UsageError("--step-deg: expected a number of degrees, got " + quoteExcerpt(o.at("--step-deg")));
        const double steps = 180 / deg;
        if (!(deg > 0 && deg <= 180) || std::abs(steps - std::round(steps)) > 1e-9)
            throw UsageError("--step-deg: " + o.at("--step-deg") +
                             " does not divide 180 deg into whole steps (9 gives 21 angles)");
        s.stepDeg = deg;
    }
    if (o.count("--threads")) s.threads = parseInt(o.at("--threads"), 0, kMaxThreads, "--threads");
    if (o.count("--seed")) s.seed = static_cast<std::uint64_t>(parseInt(o.at("--seed"), 0, 2147483647, "--seed"));
    if (o.count("--marker-noise-mm")) {
        const double mm = parseQuantity(o.at("--marker-noise-mm"), Quantity::Length, "--marker-noise-mm");
        if (!(mm >= 0 && mm <= 100)) throw UsageError("--marker-noise-mm: must be in [0, 100] mm");
        s.markerNoiseM = mm * 1e-3;  // the option's unit is mm
    }
    s.sensorNoise = !o.count("--no-sensor-noise");
    if (o.count("--links")) s.links = parseInt(o.at("--links"), 1, kMaxLinksPerSegment, "--links");
    return s;
}

QString groupLabel(int outerMm, double massG) {
    return QString("%1 mm / %2 g").arg(outerMm).arg(massG);
}

}  // namespace

int runStudy(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
    if (args.empty() || args.front() == "--help" || args.front() == "-h") {
        if (args.empty()) throw UsageError("study: give the study's name: table5 (see 'ctrsense-cli study --help')");
        out << studyUsage();
        return kExitOk;
    }
    if (args.front() != "table5")
        throw UsageError("study: unknown study " + quoteExcerpt(args.front()) + " (the one there is: table5)");
    const Options o = [&] {
        const auto v = parseOptions({args.begin() + 1, args.end()},
                                    {{"--help", false},
                                     {"-h", false},
                                     {"--out", true},
                                     {"--outer", true},
                                     {"--masses", true},
                                     {"--step-deg", true},
                                     {"--threads", true},
                                     {"--seed", true},
                                     {"--marker-noise-mm", true},
                                     {"--no-sensor-noise", false},
                                     {"--links", true}},
                                    "study table5");
        return Options(v.begin(), v.end());
    }();
    if (o.count("--help") || o.count("-h")) {
        out << studyUsage();
        return kExitOk;
    }
    if (!o.count("--out")) throw UsageError("study table5: --out DIR is required");
    const StudyOptions so = parseStudyOptions(o);
    const int threads = so.threads > 0 ? so.threads : hardwareThreads();
    const std::string dir = o.at("--out");
    {
        std::error_code ec;
        if (std::filesystem::exists(dir, ec) && !std::filesystem::is_empty(dir, ec))
            throw std::runtime_error(dir + ": exists and is not empty (the study writes new sessions)");
        std::filesystem::create_directories(std::filesystem::path(dir) / "sessions", ec);
        if (ec) throw std::runtime_error(dir + ": cannot create folder: " + ec.message());
    }
    const auto t0 = std::chrono::steady_clock::now();

    // The angles: -90 .. 90 deg, counted (never accumulated).
    const auto angleCount = static_cast<std::size_t>(std::lround(180 / so.stepDeg)) + 1;
    std::vector<double> angles(angleCount);
    for (std::size_t k = 0; k < angleCount; ++k)
        angles[k] = -M_PI / 2 + M_PI * static_cast<double>(k) / static_cast<double>(angleCount - 1);
    const std::size_t holdsPerSession = angleCount * angleCount;

    struct SessionPlan {
        int outerMm;
        double massG;
        Robot robot;
        std::string dir;
        std::vector<Hold> holds;
    };
    std::vector<SessionPlan> plans;
    for (int outer : so.outers) {
        const Robot robot = tableOneRobot(outer);
        for (double g : so.massesG) {
            SessionPlan p{outer, g, robot,
                          (std::filesystem::path(dir) / "sessions" /
                           ("outer" + std::to_string(outer) + "-" + formatShort(g) + "g"))
                              .string(),
                          std::vector<Hold>(holdsPerSession)};
            plans.push_back(std::move(p));
        }
    }

    // 1. Simulate: one job per line of holds (outer tube angle), any order, any thread.
    runJobs(plans.size() * angleCount, threads, [&](std::size_t job) {
        SessionPlan& p = plans[job / angleCount];
        const std::size_t line = job % angleCount;
        const std::uint64_t seed = mixSeed(so.seed, job / angleCount, line);
        simulateLine(p.robot, so, p.massG * 1e-3, angles, line, seed, p.holds.data() + line * angleCount);
    });
    std::size_t failed = 0;
    for (const SessionPlan& p : plans)
        for (const Hold& h : p.holds) failed += h.ok ? 0 : 1;
    runJobs(plans.size(), threads, [&](std::size_t i) {
        writeSession(plans[i].dir, plans[i].robot, plans[i].outerMm, plans[i].massG, so, plans[i].holds);
    });
    const auto t1 = std::chrono::steady_clock::now();

    // 2. Evaluate: one job per session and model, each with its own Session (readers are not
    // shared between threads) and its own warning text, printed in order afterwards.
    std::vector<Row> rows(plans.size() * kRunCount);
    std::vector<std::ostringstream> warnings(rows.size());
    runJobs(rows.size(), threads, [&](std::size_t i) {
        const SessionPlan& p = plans[i / kRunCount];
        const ModelRun& run = kRuns[i % kRunCount];
        session::Session s(p.dir);
        EvaluateRequest request;
        request.model = run.estimator;
        if (run.estimator == EstimatorModel::Algorithm1) {
            request.scheme = run.algorithm1Scheme;
            request.links = so.links;
        }
        rows[i] = {p.outerMm, p.massG, &run, evaluateSessionMarkers(s, request, warnings[i])};
    });
    for (const std::ostringstream& w : warnings) err << w.str();
    const auto t2 = std::chrono::steady_clock::now();
    const double simulateSeconds = std::chrono::duration<double>(t1 - t0).count();
    const double evaluateSeconds = std::chrono::duration<double>(t2 - t1).count();

    // table5.csv
    std::string csv =
        "outer_mm,tip_g,model,scheme,holds,mae_backbone_mm,std_backbone_mm,max_backbone_mm,"
        "mae_tip_mm,std_tip_mm,max_tip_mm\n";
    for (const Row& r : rows) {
        const MarkerErrorSummary& m = r.result.summary;
        csv += std::to_string(r.outerMm) + "," + formatShort(r.massG) + "," + r.run->model + "," +
               r.run->scheme + "," + std::to_string(m.samples) + "," + cell(m.mae_backbone_mm) + "," +
               cell(m.std_backbone_mm) + "," + cell(m.max_backbone_mm) + "," + cell(m.mae_tip_mm) +
               "," + cell(m.std_tip_mm) + "," + cell(m.max_tip_mm) + "\n";
    }
    writeText(csv, dir + "/table5.csv", out);

    // table5.md
    std::string md =
        "# The paper's Table 5 on the simulated rig\n\n"
        "`ctrsense-cli study table5`: the paper's robot (Table 1) with each outer tube, a mass at "
        "the inner tube's tip, both tubes over [-90, 90] deg in " + formatShort(so.stepDeg) +
        " deg steps (" + std::to_string(holdsPerSession) + " holds per row). Each hold: the "
        "simulator's static Cosserat solve, the base wrench averaged over 1 s at 8 kHz (" +
        (so.sensorNoise ? std::string("with the simulated sensor's white noise") : std::string("no sensor noise")) +
        "), 15 markers 5 mm apart from the tip with " + formatShort(so.markerNoiseM * 1e3) +
        " mm Gaussian noise per axis; seed " + std::to_string(so.seed) + ". Evaluated as "
        "`ctrsense-cli evaluate` does it (Algorithm 1: " + std::to_string(so.links) + " links per segment; gravity on). Errors are Euclidean "
        "distances in mm: mean, sample standard deviation and maximum over every marker of every "
        "hold (backbone) and over the tip marker (tip). The paper's \"MAE\" is such a mean; it "
        "prints no maxima. Holds: marker frames with an estimate.\n\n"
        "The paper's figures are measured on the real (nylon) robot: Table 5 of Real-Time Shape "
        "Estimation for Concentric Tube Continuum Robots with a Single Force/Torque Sensor "
        "(section 3.3). The simulated rig has the same model as the Cosserat inverse and "
        "none of the real robot's friction, plastic deformation, material uncertainty, sensor "
        "coupling or registration error.\n\n"
        "| outer / tip | source | holds | backbone mean | backbone std | backbone max | tip mean | "
        "tip std | tip max |\n|---|---|---|---|---|---|---|---|---|\n";
    for (std::size_t pi = 0; pi < plans.size(); ++pi) {
        const SessionPlan& p = plans[pi];
        const std::string label = groupLabel(p.outerMm, p.massG).toStdString();
        if (const PaperRow* paper = paperRow(p.outerMm, p.massG))
            md += "| " + label + " | **paper, Table 5** | | " + mdCell(paper->maeBackbone) + " | " +
                  mdCell(paper->stdBackbone) + " | - | " + mdCell(paper->maeTip) + " | " +
                  mdCell(paper->stdTip) + " | - |\n";
        for (std::size_t k = 0; k < kRunCount; ++k) {
            const Row& r = rows[pi * kRunCount + k];
            const MarkerErrorSummary& m = r.result.summary;
            const std::string source = r.run->estimator == EstimatorModel::Cosserat
                                           ? std::string("Cosserat inverse")
                                           : "Algorithm 1, " + std::string(r.run->scheme);
            md += "| " + label + " | " + source + " | " + std::to_string(m.samples) + " | " +
                  mdCell(m.mae_backbone_mm) + " | " + mdCell(m.std_backbone_mm) + " | " +
                  mdCell(m.max_backbone_mm) + " | " + mdCell(m.mae_tip_mm) + " | " +
                  mdCell(m.std_tip_mm) + " | " + mdCell(m.max_tip_mm) + " |\n";
        }
    }
    // By relative rotation: Algorithm 1 leaves out the tubes' torsion, which grows with the
    // angle between their curvatures.
    constexpr int kBins = 5;
    const char* const binLabels[kBins] = {"0", "(0, 45]", "(45, 90]", "(90, 135]", "(135, 180]"};
    md += "\nMean backbone error (mm) by the tubes' relative rotation |alpha_2 - alpha_1| (deg), "
          "holds with an estimate in brackets. Algorithm 1 is torsionally rigid; at 0 the tubes' "
          "curvatures are aligned and do not twist each other.\n\n| outer / tip | source |";
    for (const char* b : binLabels) md += std::string(" ") + b + " |";
    md += "\n|---|---|";
    for (int b = 0; b < kBins; ++b) md += "---|";
    md += "\n";
    const double binLo[kBins] = {0, 0, 45, 90, 135}, binHi[kBins] = {0, 45, 90, 135, 180};
    std::string byRotation =
        "outer_mm,tip_g,model,scheme,relative_above_deg,relative_to_deg,holds,mae_backbone_mm\n";
    for (std::size_t pi = 0; pi < plans.size(); ++pi) {
        const SessionPlan& p = plans[pi];
        for (std::size_t k = 0; k < kRunCount; ++k) {
            const Row& r = rows[pi * kRunCount + k];
            double sum[kBins] = {}, count[kBins] = {};
            for (std::size_t f = 0; f < r.result.perFrame.size(); ++f) {
                const FrameError& fe = r.result.perFrame[f];
                const auto h = static_cast<std::size_t>(std::lround(r.result.t[f]));
                if (fe.matched == 0 || h >= p.holds.size()) continue;
                const Configuration& q = p.holds[h].q;
                const double rel = std::abs(q.alpha[1] - q.alpha[0]) * 180 / M_PI;
                const int bin = rel < 1e-6 ? 0 : std::clamp(static_cast<int>(std::ceil(rel / 45 - 1e-9)), 1, kBins - 1);
                sum[bin] += fe.mean_m * 1e3;
                count[bin] += 1;
            }
            md += "| " + groupLabel(p.outerMm, p.massG).toStdString() + " | " +
                  (r.run->estimator == EstimatorModel::Cosserat ? std::string("Cosserat inverse")
                                                                : "Algorithm 1, " + std::string(r.run->scheme)) +
                  " |";
            for (int b = 0; b < kBins; ++b) {
                const double mean = count[b] > 0 ? sum[b] / count[b] : NAN;
                md += " " + mdCell(mean) + " (" + std::to_string(static_cast<long>(count[b])) + ") |";
                byRotation += std::to_string(p.outerMm) + "," + formatShort(p.massG) + "," +
                              r.run->model + "," + r.run->scheme + "," +
                              (b == 0 ? std::string() : formatShort(binLo[b])) + "," +
                              formatShort(binHi[b]) + "," + std::to_string(static_cast<long>(count[b])) +
                              "," + cell(mean) + "\n";
            }
            md += "\n";
        }
    }

    writeText(byRotation, dir + "/table5-rotation.csv", out);
    std::string missing;
    for (const Row& r : rows) {
        if (r.result.framesWithoutEstimate == 0) continue;
        missing += "- " + groupLabel(r.outerMm, r.massG).toStdString() + ", " + r.run->model +
                   (r.run->scheme[0] ? std::string(" ") + r.run->scheme : std::string()) + ": " +
                   std::to_string(r.result.framesWithoutEstimate) + " of " +
                   std::to_string(r.result.frames) + " holds without an estimate (";
        bool firstReason = true;
        for (const auto& [why, count] : r.result.noEstimate) {
            missing += (firstReason ? "" : ", ") + why + " " + std::to_string(count);
            firstReason = false;
        }
        missing += ")\n";
    }
    if (!missing.empty())
        md += "\nHolds left out because the estimator gave no valid estimate (outside its "
              "envelope or not converged), never counted as zero:\n\n" + missing;
    if (failed > 0)
        md += "\n" + std::to_string(failed) +
              " holds had no simulated truth (the forward model did not converge) and are not "
              "in the sessions.\n";
    char timing[160];
    std::snprintf(timing, sizeof timing,
                  "\nRun: %.1f s simulating and writing, %.1f s evaluating, %d threads.\n",
                  simulateSeconds, evaluateSeconds, threads);
    md += timing;
    writeText(md, dir + "/table5.md", out);

    // table5.png: mean backbone error (top) and mean tip error (bottom) per outer tube and mass,
    // the paper's bars beside ours.
    guiForPainting();
    QImage image(1600, 1000, QImage::Format_RGB32);
    image.fill(Qt::white);
    {
        QPainter painter(&image);
        for (int panel = 0; panel < 2; ++panel) {
            const bool tip = panel == 1;
            ui::BarChart c;
            c.title = tip ? "Mean tip error per outer tube and tip mass"
                          : "Mean error along the backbone (15 markers) per outer tube and tip mass";
            c.valueLabel = tip ? "mean tip error (mm)" : "mean backbone error (mm)";
            c.valueDecimals = 2;
            ui::BarSeries paper{"paper, Table 5 (real robot)", {}, QColor(90, 90, 90)};
            for (const SessionPlan& p : plans) {
                c.groups << groupLabel(p.outerMm, p.massG);
                const PaperRow* r = paperRow(p.outerMm, p.massG);
                paper.values << (r ? (tip ? r->maeTip : r->maeBackbone) : NAN);
            }
            c.series << paper;
            for (std::size_t k = 0; k < kRunCount; ++k) {
                ui::BarSeries s;
                s.name = kRuns[k].estimator == EstimatorModel::Cosserat
                             ? QString("Cosserat inverse (simulated)")
                             : QString("Algorithm 1, %1 (simulated)").arg(kRuns[k].scheme);
                s.color = ui::seriesColor(static_cast<int>(k));
                for (std::size_t pi = 0; pi < plans.size(); ++pi) {
                    const MarkerErrorSummary& m = rows[pi * kRunCount + k].result.summary;
                    s.values << (tip ? m.mae_tip_mm : m.mae_backbone_mm);
                }
                c.series << s;
            }
            ui::paintBarChart(painter, QRectF(0, panel * 500, 1600, 500), c);
        }
    }
    if (!image.save(QString::fromStdString(dir + "/table5.png"), "PNG"))
        throw std::runtime_error(dir + "/table5.png: cannot write file");

    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::size_t holds = 0;
    for (const SessionPlan& p : plans) holds += p.holds.size() - static_cast<std::size_t>(
                                                   std::count_if(p.holds.begin(), p.holds.end(),
                                                                 [](const Hold& h) { return !h.ok; }));
    char json[400];
    std::snprintf(json, sizeof json,
                  "{\"rows\":%zu,\"holds\":%zu,\"holds_failed\":%zu,\"seconds\":%.3f,"
                  "\"simulate_seconds\":%.3f,\"evaluate_seconds\":%.3f,\"threads\":%d,\"out\":",
                  rows.size(), holds, failed, seconds, simulateSeconds, evaluateSeconds, threads);
    out << json << jsonString(dir) << "}\n";
    return kExitOk;
}

}  // namespace ctr::cli
