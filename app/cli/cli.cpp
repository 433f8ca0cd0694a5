#include "cli.h"

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <system_error>

#include "ctr/butterworth.h"
#include "ctr/csv.h"
#include "ctr/robot.h"
#include "ctr/text.h"

// The project version lives in the top-level CMakeLists.txt; the tool's target does not pass it
// down, so this copy must follow it.
#ifndef CTRSENSE_VERSION
#define CTRSENSE_VERSION "0.1.0"
#endif

namespace ctr::cli {

namespace {

std::string quoted(std::string_view text) { return quoteExcerpt(text); }

std::string oneLine(std::string text) {
    std::replace(text.begin(), text.end(), '\n', ' ');
    std::replace(text.begin(), text.end(), '\r', ' ');
    return text;
}

/// The line number of data row `row` (0-based) of a CSV file, counted the way ctr::parseCsv
/// counts (blank lines skipped, the first non-blank line is the header), so that an error names
/// the line an editor shows. Returns 0 if the file cannot be read again.
std::size_t csvDataLine(const std::string& path, std::size_t row) {
    std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "rb"),
                                                         &std::fclose);
    if (!file) return 0;
    std::string text;
    char buffer[8192];
    std::size_t n = 0;
    while ((n = std::fread(buffer, 1, sizeof(buffer), file.get())) > 0) text.append(buffer, n);
    std::string_view rest = text;
    constexpr std::string_view kBom = "\xEF\xBB\xBF";
    if (rest.substr(0, kBom.size()) == kBom) rest.remove_prefix(kBom.size());
    std::size_t lineNumber = 0;
    std::size_t nonBlank = 0;
    while (!rest.empty()) {
        const std::size_t newline = rest.find('\n');
        std::string_view line = rest.substr(0, newline);
        rest = newline == std::string_view::npos ? std::string_view() : rest.substr(newline + 1);
        ++lineNumber;
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        if (trim(line).empty()) continue;
        if (nonBlank++ == row + 1) return lineNumber;  // row 0 is the line after the header
    }
    return 0;
}

/// A stream file: its time column (strictly increasing, checked) and the table.
struct TimedTable {
    CsvTable table;
    std::vector<double> t;
};

/// Reads a stream CSV, takes its `t` column and checks that it is finite and strictly
/// increasing. Throws ctr::CsvError naming the file (and the line) otherwise.
TimedTable readTimedCsv(const std::string& path, const char* what) {
    TimedTable out;
    out.table = readCsvFile(path);
    const int tCol = out.table.column("t", path);
    if (out.table.rows.empty()) throw CsvError(path + ": no data rows in the " + what + " file");
    out.t.reserve(out.table.rows.size());
    for (std::size_t i = 0; i < out.table.rows.size(); ++i) {
        const double t = out.table.rows[i][static_cast<std::size_t>(tCol)];
        const auto fail = [&](const std::string& reason) {
            const std::size_t line = csvDataLine(path, i);
            const std::string where =
                line ? std::to_string(line) : "data row " + std::to_string(i + 1);
            throw CsvError(path + ":" + where + ": " + reason);
        };
        if (!std::isfinite(t)) fail("t is missing (empty cell)");
        if (!out.t.empty() && !(t > out.t.back())) {
            fail("t must be strictly increasing, got " + formatShort(t) + " s after " +
                 formatShort(out.t.back()) + " s");
        }
        out.t.push_back(t);
    }
    return out;
}

/// The options of "estimate": name and whether it takes a value.
EstimatorWorkspace makeWorkspace(const Robot& robot, const EstimatorOptions& options) {
    try {
        return EstimatorWorkspace(robot, options);
    } catch (const std::invalid_argument& e) {
        throw UsageError(std::string("--links: ") + e.what());
    }
}

int runSingle(const EstimateArgs& args, std::ostream& out) {
    // The wrench does not depend on the robot: report a bad number before reading any file.
    const Wrench w = parseWrench(*args.wrenchText);
    const Robot robot = loadRobotFile(args.robotPath);
    const Configuration q = parseConfiguration(*args.configText, robot.tubeCount());
    const ConfigCheck check = checkConfiguration(robot, q);
    if (!check.ok()) throw UsageError("--config: " + describe(check, robot, q));

    if (args.model == EstimatorModel::Cosserat) {
        const Wrench w_B = args.wrenchFrame == WrenchFrame::Sensor ? robot.sensor.toBase(w) : w;
        const Backbone b = solveCosseratInverse(robot, q, w_B, args.estimator.gravity);
        writeText(shapeCsv(robot, b, args.frame), args.outPath, out);
        return kExitOk;
    }

    EstimatorWorkspace ws = makeWorkspace(robot, args.estimator);
    const EstimateResult result = args.wrenchFrame == WrenchFrame::Sensor
                                      ? estimateFromSensor(robot, q, w, ws)
                                      : estimate(robot, q, w, ws);
    if (!result.ok())
        throw std::runtime_error(std::string("estimate failed: ") + toString(result.status));

    const std::string text = shapeCsv(robot, ws.backbone, args.frame);
    writeText(text, args.outPath, out);
    return kExitOk;
}

/// One row of the tips file, filled inside the timed loop (no allocation there).
struct TipSample {
    Pose X;  ///< tip pose in the output frame
    EstimateStatus status = EstimateStatus::Ok;
    ConfigCheck config;         ///< the failed check when status is InvalidConfiguration
    bool notConverged = false;  ///< cosserat model: the inverse solve did not converge
    std::size_t configRow = 0;  ///< the configuration row held for this sample
};

int runStream(const EstimateArgs& args, std::ostream& out) {
    const Robot robot = loadRobotFile(args.robotPath);
    const int tubes = robot.tubeCount();

    const std::string& wrenchPath = *args.wrenchCsv;
    const TimedTable wrenchFile = readTimedCsv(wrenchPath, "wrench");
    std::array<std::size_t, 6> wCol{};
    {
        const std::array<const char*, 6> names{"fx", "fy", "fz", "mx", "my", "mz"};
        for (std::size_t k = 0; k < 6; ++k)
            wCol[k] = static_cast<std::size_t>(wrenchFile.table.column(names[k], wrenchPath));
    }
    const std::size_t n = wrenchFile.t.size();
    std::vector<Wrench> wrenches(n);
    for (std::size_t i = 0; i < n; ++i) {
        const std::vector<double>& row = wrenchFile.table.rows[i];
        wrenches[i].force = Vec3(row[wCol[0]], row[wCol[1]], row[wCol[2]]);
        wrenches[i].moment = Vec3(row[wCol[3]], row[wCol[4]], row[wCol[5]]);
    }

    const std::string& configPath = *args.configCsv;
    const TimedTable configFile = readTimedCsv(configPath, "configuration");
    const std::string extra = "alpha_" + std::to_string(tubes + 1);
    for (const std::string& name : configFile.table.header) {
        // A file written for a robot with more tubes must not be silently cut down.
        if (name == extra) {
            throw CsvError(configPath + ": has a column '" + extra + "' but the robot has " +
                           std::to_string(tubes) + " tubes");
        }
    }
    std::vector<std::size_t> aCol(static_cast<std::size_t>(tubes));
    std::vector<std::size_t> bCol(static_cast<std::size_t>(tubes));
    for (int i = 0; i < tubes; ++i) {
        const std::string k = std::to_string(i + 1);
        aCol[static_cast<std::size_t>(i)] =
            static_cast<std::size_t>(configFile.table.column("alpha_" + k, configPath));
        bCol[static_cast<std::size_t>(i)] =
            static_cast<std::size_t>(configFile.table.column("beta_" + k, configPath));
    }
    std::vector<Configuration> configs(configFile.t.size());
    for (std::size_t r = 0; r < configs.size(); ++r) {
        const std::vector<double>& row = configFile.table.rows[r];
        configs[r].tubeCount = tubes;
        for (std::size_t i = 0; i < static_cast<std::size_t>(tubes); ++i) {
            // Empty cells read as NaN: the estimator reports those samples, it does not stop.
            configs[r].alpha[i] = row[aCol[i]];
            configs[r].beta[i] = row[bCol[i]];
        }
    }

    std::optional<WrenchFilter> filter;
    if (args.filter) {
        if (n < 2) throw UsageError("--filter needs at least two wrench samples (sample rate)");
        const double fs = 1.0 / medianStep(wrenchFile.t);
        try {
            filter.emplace(ButterworthDesign(args.filter->order, args.filter->cutoffHz, fs));
        } catch (const std::invalid_argument& e) {
            throw UsageError(std::string("--filter: ") + e.what() + " (" + wrenchPath +
                             " is sampled at " + formatShort(fs) + " Hz, its median step)");
        }
    }

    EstimatorWorkspace ws = makeWorkspace(robot, args.estimator);
    std::optional<CosseratWorkspace> cosserat;
    if (args.model == EstimatorModel::Cosserat) {
        CosseratOptions co;
        co.gravity = args.estimator.gravity;
        cosserat.emplace(robot, co);
    }
    std::vector<TipSample> tips(n);
    const bool sensorFrame = args.wrenchFrame == WrenchFrame::Sensor;
    const bool worldFrame = args.frame == OutputFrame::World;
    const std::vector<double>& tConfig = configFile.t;

    // The timed loop: everything it touches is sized above, so it neither allocates nor throws.
#ifdef EIGEN_RUNTIME_NO_MALLOC
    // Asserts in debug builds if Eigen allocates (Algorithm 1 only: the Cosserat solver's
    // cold-start fallbacks may size scratch space).
    if (!cosserat) Eigen::internal::set_is_malloc_allowed(false);
#endif
    const auto start = std::chrono::steady_clock::now();
    std::size_t held = 0;
    for (std::size_t i = 0; i < n; ++i) {
        held = heldRow(tConfig, wrenchFile.t[i], held);
        Wrench w = wrenches[i];
        // A NaN sample would poison the IIR state for good: it is left out of the filter (the
        // filter holds its state), reported, and the samples after it are filtered normally.
        if (filter && w.allFinite()) w = Wrench::fromVec6(filter->process(w.toVec6()));
        TipSample& tip = tips[i];
        if (cosserat) {
            // Warm started from the previous sample: consecutive samples are close.
            const CosseratSolution& sol = solveInverse(
                robot, configs[held], sensorFrame ? robot.sensor.toBase(w) : w, *cosserat);
            tip.status = sol.converged ? EstimateStatus::Ok
                         : sol.status == CosseratStatus::InvalidConfiguration
                             ? EstimateStatus::InvalidConfiguration
                         : sol.status == CosseratStatus::NonFiniteInput
                             ? EstimateStatus::NonFiniteWrench
                             : EstimateStatus::NonFiniteResult;
            tip.notConverged = !sol.converged && tip.status == EstimateStatus::NonFiniteResult;
            tip.config = sol.config;
            tip.configRow = held;
            if (sol.converged)
                tip.X = worldFrame ? robot.X_WB.compose(sol.tipPose_B) : sol.tipPose_B;
            continue;
        }
        const EstimateResult r = sensorFrame ? estimateFromSensor(robot, configs[held], w, ws)
                                             : estimate(robot, configs[held], w, ws);
        tip.status = r.status;
        tip.config = r.config;
        tip.configRow = held;
        if (r.ok()) {
            const int last = ws.backbone.count - 1;
            tip.X = worldFrame ? worldPose(robot, ws.backbone, last) : ws.backbone.pose_B(last);
        }
    }
    const auto stop = std::chrono::steady_clock::now();
#ifdef EIGEN_RUNTIME_NO_MALLOC
    Eigen::internal::set_is_malloc_allowed(true);
#endif

    std::string text;
    text.reserve(n * 320 + 64);
    text += "t,";
    text += kPoseHeader;
    text += ",status\n";
    std::array<std::size_t, 4> failedBy{};
    std::size_t failed = 0;
    std::size_t firstFailed = n;
    for (std::size_t i = 0; i < n; ++i) {
        const TipSample& tip = tips[i];
        appendNumber(text, wrenchFile.t[i]);
        if (tip.status == EstimateStatus::Ok) {
            appendPose(text, tip.X.p, tip.X.R);
        } else {
            text += ",,,,,,,,,,,,";  // 12 empty cells: a failed sample has no pose, never zeros
            ++failed;
            ++failedBy[static_cast<std::size_t>(tip.status)];
            if (firstFailed == n) firstFailed = i;
        }
        text += ',';
        text += tip.notConverged ? "not_converged" : statusWord(tip.status);
        text += '\n';
    }
    writeText(text, args.outPath, out);

    std::string summary = std::to_string(failed) + " of " + std::to_string(n) + " samples failed";
    if (failed) {
        summary += " (";
        bool first = true;
        for (EstimateStatus s :
             {EstimateStatus::NonFiniteWrench, EstimateStatus::InvalidConfiguration,
              EstimateStatus::NonFiniteResult}) {
            const std::size_t count = failedBy[static_cast<std::size_t>(s)];
            if (!count) continue;
            if (!first) summary += ", ";
            summary += std::to_string(count) + " " + statusWord(s);
            first = false;
        }
        const TipSample& tip = tips[firstFailed];
        const std::string why = tip.status == EstimateStatus::InvalidConfiguration
                                    ? describe(tip.config, robot, configs[tip.configRow])
                                    : std::string(toString(tip.status));
        summary +=
            "); first at t = " + formatShort(wrenchFile.t[firstFailed]) + " s: " + oneLine(why);
    }
    const double seconds = std::chrono::duration<double>(stop - start).count();
    const double rate = seconds > 0 ? static_cast<double>(n) / seconds : 0.0;
    char rateLine[128];
    std::snprintf(rateLine, sizeof rateLine, "%zu samples in %.6g s: %.0f samples/s", n, seconds,
                  rate);
    out << summary << '\n' << rateLine << '\n';
    out.flush();
    return kExitOk;
}

int runEstimate(const std::vector<std::string>& rest, std::ostream& out) {
    const EstimateArgs args = parseEstimateArgs(rest);
    if (args.help) {
        out << estimateUsage();
        return kExitOk;
    }
    return args.isStream() ? runStream(args, out) : runSingle(args, out);
}

int dispatch(const std::vector<std::string>& args, std::ostream& out) {
    if (args.empty()) throw UsageError("no command given (see 'ctrsense-cli --help')");
    const std::string& command = args.front();
    if (command == "--help" || command == "-h" || command == "help") {
        out << mainUsage();
        return kExitOk;
    }
    if (command == "--version") {
        out << "ctrsense-cli " << CTRSENSE_VERSION << '\n';
        return kExitOk;
    }
    if (command == "estimate") return runEstimate({args.begin() + 1, args.end()}, out);
    if (command == "simulate") return runSimulate({args.begin() + 1, args.end()}, out);
    if (command == "accuracy-study") return runAccuracyStudy({args.begin() + 1, args.end()}, out);
    if (!command.empty() && command.front() == '-')
        throw UsageError("unknown option " + quoted(command) + " (see 'ctrsense-cli --help')");
    throw UsageError("unknown command " + quoted(command) + " (see 'ctrsense-cli --help')");
}

void report(std::ostream& err, const char* message) noexcept {
    try {
        err << "ctrsense-cli: " << oneLine(message) << '\n';
        err.flush();
    } catch (...) {
        // Nothing is left to report with; the exit code still says it failed.
    }
}

}  // namespace

/// Appends the 3 position and 9 rotation cells (row-major) of a pose, each preceded by a comma.
void appendPose(std::string& out, const Vec3& p, const Mat3& R) {
    for (int i = 0; i < 3; ++i) {
        out += ',';
        appendNumber(out, p[i]);
    }
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
            out += ',';
            appendNumber(out, R(r, c));
        }
    }
}

/// Writes the whole text to the file, or to `out` when there is no path. Throws
/// std::runtime_error naming the file and the system's reason.
void writeText(const std::string& text, const std::optional<std::string>& path, std::ostream& out) {
    if (!path) {
        out.write(text.data(), static_cast<std::streamsize>(text.size()));
        out.flush();
        if (!out) throw std::runtime_error("cannot write to standard output");
        return;
    }
    std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path->c_str(), "wb"),
                                                         &std::fclose);
    if (!file) {
        throw std::runtime_error(*path +
                                 ": cannot write file: " + std::generic_category().message(errno));
    }
    const std::size_t written = std::fwrite(text.data(), 1, text.size(), file.get());
    // fclose flushes: a full disk may only show up there.
    const int closeResult = std::fclose(file.release());
    if (written != text.size() || closeResult != 0) {
        throw std::runtime_error(*path +
                                 ": cannot write file: " + std::generic_category().message(errno));
    }
}

std::string shapeCsv(const Robot& robot, const Backbone& b, OutputFrame frame) {
    std::string text;
    text.reserve(static_cast<std::size_t>(b.count) * 300 + 64);
    text += "s,";
    text += kPoseHeader;
    text += '\n';
    for (int i = 0; i < b.count; ++i) {
        appendNumber(text, b.s[i]);
        if (frame == OutputFrame::World) {
            const Pose X_WJ = worldPose(robot, b, i);
            appendPose(text, X_WJ.p, X_WJ.R);
        } else {
            appendPose(text, b.p_B[i], b.R_B[i]);
        }
        text += '\n';
    }
    return text;
}

std::size_t heldRow(const std::vector<double>& tConfig, double t, std::size_t hint) noexcept {
    if (tConfig.empty()) return 0;
    std::size_t i = hint < tConfig.size() ? hint : 0;
    if (tConfig[i] > t) i = 0;  // time went back: search again from the start
    while (i + 1 < tConfig.size() && tConfig[i + 1] <= t) ++i;
    return i;
}

double medianStep(const std::vector<double>& t) {
    if (t.size() < 2) throw std::invalid_argument("medianStep: needs at least two times");
    std::vector<double> dt(t.size() - 1);
    for (std::size_t i = 0; i + 1 < t.size(); ++i) dt[i] = t[i + 1] - t[i];
    const std::size_t mid = dt.size() / 2;
    std::nth_element(dt.begin(), dt.begin() + static_cast<std::ptrdiff_t>(mid), dt.end());
    const double upper = dt[mid];
    if (dt.size() % 2) return upper;
    // nth_element leaves the smaller half in front: its largest is the other middle value.
    const double lower =
        *std::max_element(dt.begin(), dt.begin() + static_cast<std::ptrdiff_t>(mid));
    return 0.5 * (lower + upper);
}

void appendNumber(std::string& out, double v) {
    char buf[32];
    const auto result = std::to_chars(buf, buf + sizeof buf, v);
    out.append(buf, result.ptr);
}

std::string mainUsage() {
    return "Usage: ctrsense-cli <command> [options]\n"
           "\n"
           "Shape estimation for concentric tube continuum robots from the base wrench.\n"
           "\n"
           "Commands:\n"
           "  estimate        estimate the backbone from one wrench, or tip poses from a stream\n"
           "  simulate        the Cosserat model's shape and base wrench for known loads\n"
           "  accuracy-study  Algorithm 1 against the Cosserat model over n = 5..200 links\n"
           "\n"
           "Options:\n"
           "  -h, --help   show this help ('ctrsense-cli estimate --help' for the command)\n"
           "  --version    show the version\n"
           "\n"
           "Exit codes: 0 ok, 1 runtime error (files, data), 2 usage error.\n";
}

std::string estimateUsage() {
    return "Usage:\n"
           "  ctrsense-cli estimate --robot FILE --config a1,b1,...,aN,bN\n"
           "                        --wrench fx,fy,fz,mx,my,mz [options] [--out FILE]\n"
           "  ctrsense-cli estimate --robot FILE --wrench-csv W.csv --config-csv C.csv\n"
           "                        [--filter order,cutoff_hz] [options] --out tips.csv\n"
           "\n"
           "One estimate writes the shape CSV (s,x,y,z,r11..r33, one row per joint, SI) to\n"
           "stdout or --out. A stream writes tips.csv (t,x,y,z,r11..r33,status, one row per\n"
           "wrench sample) and prints the failed-sample count and the samples/s.\n"
           "\n"
           "Inputs:\n"
           "  --robot FILE          robot description (JSON)\n"
           "  --config LIST         alpha_i,beta_i per tube, innermost (tube 1) first;\n"
           "                        alpha in rad or with 'deg'/'rad', beta in m or 'mm'/'m'\n"
           "  --wrench LIST         fx,fy,fz in N, mx,my,mz in N·m ('N', 'Nm', 'Nmm' accepted)\n"
           "  --wrench-csv FILE     stream, header t,fx,fy,fz,mx,my,mz (t strictly increasing)\n"
           "  --config-csv FILE     stream, header t,alpha_1,beta_1,...,alpha_N,beta_N; each\n"
           "                        sample uses the last row with t_config <= t (the first row\n"
           "                        before that)\n"
           "  --filter ORDER,HZ     Butterworth low-pass (causal) on the wrench stream; the\n"
           "                        sample rate is 1 / median step of the wrench t\n"
           "\n"
           "Options:\n"
           "  --links N             links per segment, 1..100000 (default 50)\n"
           "  --model M             algorithm1 (the paper's, default) or cosserat (the\n"
           "                        Rucker model's inverse problem: slower, exact within the\n"
           "                        model; its shape CSV is the centreline every 1 mm)\n"
           "  --scheme S            paper, midpoint or midpoint2 (default midpoint)\n"
           "  --no-gravity          ignore the tubes' weight (default: the robot's gravity)\n"
           "  --frame F             output in base or world frame (default base)\n"
           "  --wrench-frame F      the wrench is in the base frame, or a raw sensor reading\n"
           "                        to calibrate with the robot's sensor block (default base)\n"
           "  --out FILE            write the CSV to FILE\n"
           "  -h, --help            show this help\n"
           "\n"
           "Values may start with '-': '--config -0.5,-0.01' and '--config=-0.5,-0.01' both\n"
           "work. Exit codes: 0 ok, 1 runtime error (files, data), 2 usage error.\n";
}

int run(int argc, const char* const* argv, std::ostream& out, std::ostream& err) noexcept {
    try {
        std::vector<std::string> args;
        for (int i = 1; i < argc; ++i) args.emplace_back(argv[i] ? argv[i] : "");
        return dispatch(args, out);
    } catch (const UsageError& e) {
        report(err, e.what());
        return kExitUsage;
    } catch (const std::exception& e) {
        report(err, e.what());
        return kExitRuntime;
    } catch (...) {
        report(err, "unknown error");
        return kExitRuntime;
    }
}

}  // namespace ctr::cli
