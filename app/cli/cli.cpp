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

// The project version lives in the top-level CMakeLists.txt; the tool's target does not pass it
// down, so this copy must follow it.
#ifndef CTRSENSE_VERSION
#define CTRSENSE_VERSION "0.1.0"
#endif

namespace ctr::cli {

namespace {

constexpr double kPi = 3.141592653589793238462643383279502884;

std::string_view trim(std::string_view text) {
    const auto isSpace = [](char c) { return c == ' ' || c == '\t'; };
    while (!text.empty() && isSpace(text.front())) text.remove_prefix(1);
    while (!text.empty() && isSpace(text.back())) text.remove_suffix(1);
    return text;
}

std::string quoted(std::string_view text) {
    return "'" + std::string(text) + "'";
}

/// A unit suffix: value_SI = value * mul / div. mm is a division by 1000 (not a product with
/// 1e-3, which is inexact) so that "-12mm" gives the same double as "-0.012".
struct Unit {
    std::string_view name;
    double mul;
    double div;
};

struct QuantityInfo {
    const char* noun;  ///< for "does not fit an angle"
    const char* si;    ///< unit of a plain number
    std::array<Unit, 2> units;
    int unitCount;
};

QuantityInfo info(Quantity q) {
    switch (q) {
        case Quantity::Angle:
            return {"an angle", "rad", {{{"rad", 1, 1}, {"deg", kPi, 180}}}, 2};
        case Quantity::Length:
            return {"a length", "m", {{{"m", 1, 1}, {"mm", 1, 1000}}}, 2};
        case Quantity::Force:
            return {"a force", "N", {{{"N", 1, 1}, {"", 1, 1}}}, 1};
        case Quantity::Moment:
            return {"a moment", "N·m", {{{"Nm", 1, 1}, {"Nmm", 1, 1000}}}, 2};
        case Quantity::Frequency:
            return {"a frequency", "Hz", {{{"Hz", 1, 1}, {"kHz", 1000, 1}}}, 2};
    }
    return {"a number", "", {{{"", 1, 1}, {"", 1, 1}}}, 0};
}

std::string unitList(const QuantityInfo& qi) {
    std::string list;
    for (int i = 0; i < qi.unitCount; ++i) {
        if (i) list += i + 1 == qi.unitCount ? " or " : ", ";
        list += qi.units[static_cast<std::size_t>(i)].name;
    }
    return list;
}

bool isKnownUnit(std::string_view unit) {
    for (Quantity q : {Quantity::Angle, Quantity::Length, Quantity::Force, Quantity::Moment,
                       Quantity::Frequency}) {
        const QuantityInfo qi = info(q);
        for (int i = 0; i < qi.unitCount; ++i) {
            if (qi.units[static_cast<std::size_t>(i)].name == unit) return true;
        }
    }
    return false;
}

/// Error messages must stay on one line even when they quote a library message.
std::string oneLine(std::string text) {
    std::replace(text.begin(), text.end(), '\n', ' ');
    std::replace(text.begin(), text.end(), '\r', ' ');
    return text;
}

const char* statusWord(EstimateStatus status) {
    switch (status) {
        case EstimateStatus::Ok:
            return "ok";
        case EstimateStatus::NonFiniteWrench:
            return "nonfinite_wrench";
        case EstimateStatus::InvalidConfiguration:
            return "invalid_configuration";
        case EstimateStatus::NonFiniteResult:
            return "nonfinite_result";
    }
    return "unknown";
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
struct OptionSpec {
    std::string_view name;
    bool takesValue;
};

constexpr std::array<OptionSpec, 15> kEstimateOptions{{
    {"--model", true},
    {"--help", false},
    {"--robot", true},
    {"--config", true},
    {"--wrench", true},
    {"--wrench-csv", true},
    {"--config-csv", true},
    {"--filter", true},
    {"--links", true},
    {"--scheme", true},
    {"--no-gravity", false},
    {"--frame", true},
    {"--wrench-frame", true},
    {"--out", true},
    {"-h", false},
}};

std::string estimateHint() {
    return " (see 'ctrsense-cli estimate --help')";
}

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

std::string formatShort(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    return buf;
}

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

double parseQuantity(std::string_view text, Quantity quantity, const std::string& what) {
    const std::string_view cell = trim(text);
    if (cell.empty()) throw UsageError(what + ": empty value");
    std::string_view digits = cell;
    // from_chars refuses a leading '+'; "+-1" must stay an error.
    if (digits.size() > 1 && digits.front() == '+' && digits[1] != '+' && digits[1] != '-')
        digits.remove_prefix(1);
    double value = 0;
    const char* end = digits.data() + digits.size();
    const auto [ptr, ec] = std::from_chars(digits.data(), end, value);
    if (ec == std::errc::result_out_of_range)
        throw UsageError(what + ": number out of range: " + quoted(cell));
    if (ec != std::errc()) throw UsageError(what + ": not a number: " + quoted(cell));
    // from_chars also reads "nan" and "inf": a value on the command line must be a real number.
    if (!std::isfinite(value)) throw UsageError(what + ": not a finite number: " + quoted(cell));

    const std::string_view unit = trim(std::string_view(ptr, static_cast<std::size_t>(end - ptr)));
    if (unit.empty()) return value;
    const bool letters = std::all_of(unit.begin(), unit.end(), [](char c) {
        return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z');
    });
    if (!letters) throw UsageError(what + ": not a number: " + quoted(cell));
    const QuantityInfo qi = info(quantity);
    for (int i = 0; i < qi.unitCount; ++i) {
        const Unit& u = qi.units[static_cast<std::size_t>(i)];
        if (u.name == unit) return value * u.mul / u.div;
    }
    throw UsageError(what + ": " + (isKnownUnit(unit) ? "unit " : "unknown unit ") + quoted(unit) +
                     " does not fit " + qi.noun + " (use " + unitList(qi) +
                     ", or a plain number in " + qi.si + ")");
}

std::vector<std::string_view> splitList(std::string_view text) {
    std::vector<std::string_view> items;
    std::size_t start = 0;
    while (true) {
        const std::size_t comma = text.find(',', start);
        if (comma == std::string_view::npos) {
            items.push_back(trim(text.substr(start)));
            return items;
        }
        items.push_back(trim(text.substr(start, comma - start)));
        start = comma + 1;
    }
}

Configuration parseConfiguration(std::string_view text, int tubeCount) {
    if (tubeCount < 1 || tubeCount > kMaxTubes)
        throw UsageError("--config: the robot has " + std::to_string(tubeCount) + " tubes");
    const std::vector<std::string_view> items = splitList(text);
    const std::size_t expected = 2 * static_cast<std::size_t>(tubeCount);
    if (items.size() != expected) {
        throw UsageError("--config: expected " + std::to_string(expected) +
                         " values (alpha_i,beta_i for each of the robot's " +
                         std::to_string(tubeCount) + " tubes, innermost first), got " +
                         std::to_string(items.size()));
    }
    Configuration q;
    q.tubeCount = tubeCount;
    for (std::size_t i = 0; i < static_cast<std::size_t>(tubeCount); ++i) {
        const std::string k = std::to_string(i + 1);
        q.alpha[i] = parseQuantity(items[2 * i], Quantity::Angle, "--config: alpha_" + k);
        q.beta[i] = parseQuantity(items[2 * i + 1], Quantity::Length, "--config: beta_" + k);
    }
    return q;
}

Wrench parseWrench(std::string_view text) {
    const std::vector<std::string_view> items = splitList(text);
    if (items.size() != 6) {
        throw UsageError("--wrench: expected 6 values (fx,fy,fz,mx,my,mz), got " +
                         std::to_string(items.size()));
    }
    constexpr std::array<const char*, 6> names{"fx", "fy", "fz", "mx", "my", "mz"};
    Wrench w;
    for (int i = 0; i < 3; ++i) {
        const auto k = static_cast<std::size_t>(i);
        w.force[i] = parseQuantity(items[k], Quantity::Force, std::string("--wrench: ") + names[k]);
        w.moment[i] =
            parseQuantity(items[k + 3], Quantity::Moment, std::string("--wrench: ") + names[k + 3]);
    }
    return w;
}

int parseInt(std::string_view text, int min, int max, const std::string& what) {
    const std::string_view cell = trim(text);
    int value = 0;
    const char* end = cell.data() + cell.size();
    const auto [ptr, ec] = std::from_chars(cell.data(), end, value);
    if (cell.empty() || ec != std::errc() || ptr != end)
        throw UsageError(what + ": not a whole number: " + quoted(cell));
    if (value < min || value > max) {
        throw UsageError(what + ": must be in " + std::to_string(min) + ".." + std::to_string(max) +
                         ", got " + std::to_string(value));
    }
    return value;
}

FilterSpec parseFilter(std::string_view text) {
    const std::vector<std::string_view> items = splitList(text);
    if (items.size() != 2) {
        throw UsageError("--filter: expected order,cutoff_hz (e.g. 5,30), got " +
                         std::to_string(items.size()) + " values");
    }
    FilterSpec f;
    f.order = parseInt(items[0], 1, 8, "--filter: order");
    f.cutoffHz = parseQuantity(items[1], Quantity::Frequency, "--filter: cutoff");
    if (!(f.cutoffHz > 0))
        throw UsageError("--filter: cutoff must be > 0 Hz, got " + formatShort(f.cutoffHz));
    return f;
}

Scheme parseScheme(std::string_view text) {
    Scheme scheme = Scheme::Midpoint;
    if (!ctr::parseScheme(std::string(text), scheme))
        throw UsageError("--scheme: expected paper, midpoint or midpoint2, got " + quoted(text));
    return scheme;
}

EstimateArgs parseEstimateArgs(const std::vector<std::string>& args) {
    EstimateArgs out;
    std::vector<std::string_view> seen;
    for (std::size_t i = 0; i < args.size(); ++i) {
        const std::string& arg = args[i];
        if (arg.size() < 2 || arg.front() != '-') {
            throw UsageError("unexpected argument " + quoted(arg) + estimateHint());
        }
        const std::size_t eq = arg.find('=');
        const std::string_view name = std::string_view(arg).substr(0, eq);
        const auto spec = std::find_if(kEstimateOptions.begin(), kEstimateOptions.end(),
                                       [&](const OptionSpec& s) { return s.name == name; });
        if (spec == kEstimateOptions.end())
            throw UsageError("unknown option " + quoted(name) + estimateHint());
        if (std::find(seen.begin(), seen.end(), spec->name) != seen.end())
            throw UsageError("option " + std::string(name) + " is given twice");
        seen.push_back(spec->name);

        std::string value;
        if (spec->takesValue) {
            if (eq != std::string::npos) {
                value = arg.substr(eq + 1);
            } else if (i + 1 < args.size()) {
                // Always the next argument, even "-0.5,..." or "--x": values may start with '-'.
                value = args[++i];
            } else {
                throw UsageError("option " + std::string(name) + " needs a value" + estimateHint());
            }
        } else if (eq != std::string::npos) {
            throw UsageError("option " + std::string(name) + " takes no value");
        }

        if (name == "--help" || name == "-h") {
            out.help = true;
        } else if (name == "--robot") {
            if (value.empty()) throw UsageError("--robot: empty file name");
            out.robotPath = value;
        } else if (name == "--config") {
            out.configText = value;
        } else if (name == "--wrench") {
            out.wrenchText = value;
        } else if (name == "--wrench-csv") {
            if (value.empty()) throw UsageError("--wrench-csv: empty file name");
            out.wrenchCsv = value;
        } else if (name == "--config-csv") {
            if (value.empty()) throw UsageError("--config-csv: empty file name");
            out.configCsv = value;
        } else if (name == "--filter") {
            out.filter = parseFilter(value);
        } else if (name == "--links") {
            out.estimator.linksPerSegment = parseInt(value, 1, kMaxLinksPerSegment, "--links");
        } else if (name == "--scheme") {
            out.estimator.scheme = parseScheme(value);
        } else if (name == "--model") {
            if (value == "algorithm1") {
                out.model = EstimatorModel::Algorithm1;
            } else if (value == "cosserat") {
                out.model = EstimatorModel::Cosserat;
            } else {
                throw UsageError("--model: expected algorithm1 or cosserat, got " + quoted(value));
            }
        } else if (name == "--no-gravity") {
            out.estimator.gravity = false;
        } else if (name == "--frame") {
            if (value == "base") {
                out.frame = OutputFrame::Base;
            } else if (value == "world") {
                out.frame = OutputFrame::World;
            } else {
                throw UsageError("--frame: expected base or world, got " + quoted(value));
            }
        } else if (name == "--wrench-frame") {
            if (value == "base") {
                out.wrenchFrame = WrenchFrame::Base;
            } else if (value == "sensor") {
                out.wrenchFrame = WrenchFrame::Sensor;
            } else {
                throw UsageError("--wrench-frame: expected base or sensor, got " + quoted(value));
            }
        } else if (name == "--out") {
            if (value.empty()) throw UsageError("--out: empty file name");
            out.outPath = value;
        }
    }
    if (out.help) return out;

    if (out.robotPath.empty()) throw UsageError("missing --robot FILE" + estimateHint());
    const bool single = out.configText || out.wrenchText;
    if (out.isStream()) {
        if (single) {
            throw UsageError(
                "--config/--wrench (one estimate) cannot be mixed with "
                "--wrench-csv/--config-csv (a stream)");
        }
        if (!out.wrenchCsv) throw UsageError("the stream needs --wrench-csv FILE too");
        if (!out.configCsv) throw UsageError("the stream needs --config-csv FILE too");
        if (!out.outPath) {
            throw UsageError(
                "the stream needs --out FILE for the tips (stdout carries the "
                "summary)");
        }
    } else {
        if (!single) {
            throw UsageError(
                "missing --config and --wrench (one estimate) or --wrench-csv and "
                "--config-csv (a stream)" +
                estimateHint());
        }
        if (!out.configText) throw UsageError("missing --config a1,b1,...,aN,bN");
        if (!out.wrenchText) throw UsageError("missing --wrench fx,fy,fz,mx,my,mz");
        if (out.filter) throw UsageError("--filter applies to a stream (--wrench-csv) only");
    }
    return out;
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
