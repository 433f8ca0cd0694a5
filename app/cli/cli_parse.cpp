// ctrsense-cli's command-line parsing: numbers with units, lists, configurations, wrenches,
// the estimate command's options. Kept apart from the commands so that it depends on ctr_core
// alone: the fuzz target (tests/fuzz) and the tests link it without the rest of the tool.
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>

#include "cli.h"
#include "ctr/text.h"

namespace ctr::cli {

namespace {

constexpr double kPi = 3.141592653589793238462643383279502884;

std::string_view trim(std::string_view text) {
    const auto isSpace = [](char c) { return c == ' ' || c == '\t'; };
    while (!text.empty() && isSpace(text.front())) text.remove_prefix(1);
    while (!text.empty() && isSpace(text.back())) text.remove_suffix(1);
    return text;
}

/// A value quoted in a message: a short, escaped excerpt (never 131 KB, never raw control bytes).
std::string quoted(std::string_view text) { return quoteExcerpt(text); }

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

struct OptionSpec {
    std::string_view name;
    bool takesValue;
};

constexpr std::array<OptionSpec, 18> kEstimateOptions{{
    {"--full-scale", true},
    {"--threads", true},
    {"--sample-rate", true},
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


}  // namespace

std::string formatShort(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    return buf;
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
        if (u.name == unit) {
            // 1e308deg or 1e306kHz are finite as written but not in SI (found by fuzz_cli).
            const double si = value * u.mul / u.div;
            if (!std::isfinite(si))
                throw UsageError(what + ": number out of range in " + qi.si + ": " + quoted(cell));
            return si;
        }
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

ImageSize parseImageSize(std::string_view text, int minW, int minH, int maxW, int maxH, const std::string& what) {
    const std::string_view cell = trim(text);
    const std::size_t x = cell.find('x');
    if (x == std::string_view::npos)
        throw UsageError(what + ": expected WxH in pixels (e.g. 1920x1080), got " + quoted(cell));
    return {parseInt(cell.substr(0, x), minW, maxW, what + " width"),
            parseInt(cell.substr(x + 1), minH, maxH, what + " height")};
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

FullScale parseFullScale(std::string_view text) {
    const std::vector<std::string_view> items = splitList(text);
    if (items.size() != 2) {
        throw UsageError("--full-scale: expected force,moment (e.g. 40,2 for 40 N and 2 N·m), got " +
                         std::to_string(items.size()) + " values");
    }
    FullScale fs;
    fs.force = parseQuantity(items[0], Quantity::Force, "--full-scale: force");
    fs.moment = parseQuantity(items[1], Quantity::Moment, "--full-scale: moment");
    if (!(fs.force > 0)) throw UsageError("--full-scale: force must be > 0 N, got " + formatShort(fs.force));
    if (!(fs.moment > 0))
        throw UsageError("--full-scale: moment must be > 0 N·m, got " + formatShort(fs.moment));
    return fs;
}

EstimatorModel parseModel(std::string_view text) {
    if (text == "algorithm1") return EstimatorModel::Algorithm1;
    if (text == "cosserat") return EstimatorModel::Cosserat;
    throw UsageError("--model: expected algorithm1 or cosserat, got " + quoted(text));
}

Scheme parseScheme(std::string_view text) {
    Scheme scheme = Scheme::Midpoint2;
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
        } else if (name == "--full-scale") {
            out.fullScale = parseFullScale(value);
        } else if (name == "--threads") {
            out.threads = parseInt(value, 0, kMaxThreads, "--threads");
        } else if (name == "--sample-rate") {
            out.sampleRateHz = parseQuantity(value, Quantity::Frequency, "--sample-rate");
            if (!(*out.sampleRateHz > 0))
                throw UsageError("--sample-rate: must be > 0 Hz, got " +
                                 formatShort(*out.sampleRateHz));
        } else if (name == "--links") {
            out.estimator.linksPerSegment = parseInt(value, 1, kMaxLinksPerSegment, "--links");
        } else if (name == "--scheme") {
            out.estimator.scheme = parseScheme(value);
        } else if (name == "--model") {
            out.model = parseModel(value);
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
        if (out.fullScale.known())
            throw UsageError("--full-scale applies to a stream (--wrench-csv) only");
        if (out.threads) throw UsageError("--threads applies to a stream (--wrench-csv) only");
        if (out.sampleRateHz)
            throw UsageError("--sample-rate applies to a stream (--wrench-csv) only");
    }
    return out;
}


}  // namespace ctr::cli
