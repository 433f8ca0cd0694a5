#include "ctr/sweep_plan.h"

#include <algorithm>
#include <charconv>
#include <cmath>

#include "ctr/detail/strict_json.h"
#include "ctr/file_input.h"
#include "ctr/session.h"
#include "ctr/text.h"

namespace ctr {

namespace {

using detail::Json;
using detail::JsonFieldError;
using detail::JsonReader;

constexpr int kMaxDepth = 16;  // a plan nests 3 levels (configurations[k][i])
constexpr std::size_t kMessageBytes = 200;

std::string shortest(double v) {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    return std::string(buf, r.ptr);
}

Json parseDocument(const std::string& text, const std::string& source) {
    if (const std::size_t nul = text.find('\0'); nul != std::string::npos)
        throw SweepPlanError(source, "", detail::nulByteReason(text, nul));
    try {
        return detail::parseStrict(text.data(), text.data() + text.size(), kMaxDepth);
    } catch (const Json::parse_error& e) {
        throw SweepPlanError(source, "",
                             "invalid JSON at byte " + std::to_string(e.byte) + ": " +
                                 detail::printableMessage(detail::withoutExceptionId(e), kMessageBytes,
                                                          detail::EscapeBytes::ControlAndNonAscii));
    } catch (const Json::exception& e) {
        throw SweepPlanError(source, "",
                             "invalid JSON: " +
                                 detail::printableMessage(detail::withoutExceptionId(e), kMessageBytes,
                                                          detail::EscapeBytes::ControlAndNonAscii));
    }
}

/// A number in [lo, hi] (the bounds named in the message).
double numberIn(const JsonReader& in, const Json& v, const std::string& field, double lo, double hi,
                bool loOpen, const char* unit) {
    const double x = in.number(v, field);
    const bool ok = std::isfinite(x) && (loOpen ? x > lo : x >= lo) && x <= hi;
    if (!ok)
        in.fail(field, "must be " + std::string(loOpen ? "> " : ">= ") + shortest(lo) + " and <= " +
                           shortest(hi) + " " + unit + ", got " + shortest(x));
    return x;
}

int integerIn(const JsonReader& in, const Json& v, const std::string& field, int lo, int hi) {
    if (!v.is_number_integer())
        in.fail(field, std::string("integer expected, got ") +
                           (v.is_number() ? "a number with a fraction" : v.type_name()));
    const auto x = v.get<std::int64_t>();
    if (x < lo || x > hi)
        in.fail(field, "must be " + std::to_string(lo) + ".." + std::to_string(hi) + ", got " +
                           std::to_string(x));
    return static_cast<int>(x);
}

/// Index into Configuration of a DOF name (the config CSV's columns, session::configHeader):
/// 2 (tube - 1) for alpha, + 1 for beta; -1 if it is not one of the robot's.
int dofIndex(const std::string& name, int tubes) {
    const std::vector<std::string> header = session::configHeader(tubes, false);
    for (std::size_t i = 1; i + 1 < header.size(); ++i)
        if (header[i] == name) return static_cast<int>(i - 1);
    return -1;
}

double& dofValue(Configuration& q, int index) {
    const auto tube = static_cast<std::size_t>(index / 2);
    return index % 2 == 0 ? q.alpha[tube] : q.beta[tube];
}

/// A DOF value in its plausible range (the rig's limits bound alpha by 1000 rad, beta by -5..0 m;
/// the drive and the robot check the real ones later).
double dofNumber(const JsonReader& in, const Json& v, const std::string& field, int index) {
    if (index % 2 == 0)
        return numberIn(in, v, field, -SweepPlanLimits::kMaxAngle, SweepPlanLimits::kMaxAngle, false,
                        "rad");
    return numberIn(in, v, field, -SweepPlanLimits::kMaxTranslation, 0.0, false,
                    "m (beta <= 0: 0 is fully extended)");
}

std::vector<Configuration> expandGrid(const std::vector<std::vector<double>>& axes,
                                      const std::vector<int>& indices, const Configuration& fixed,
                                      SweepOrder order) {
    std::vector<Configuration> out;
    const std::size_t n = axes.size();
    std::vector<std::size_t> k(n, 0);
    std::vector<bool> backward(n, false);
    std::size_t total = 1;
    for (const auto& a : axes) total *= a.size();
    out.reserve(total);
    for (std::size_t count = 0; count < total; ++count) {
        Configuration q = fixed;
        for (std::size_t d = 0; d < n; ++d) {
            const std::size_t m = axes[d].size();
            const std::size_t at = backward[d] ? m - 1 - k[d] : k[d];
            dofValue(q, indices[d]) = axes[d][at];
        }
        out.push_back(q);
        // Odometer, the last DOF fastest; serpentine reverses a DOF each time it wraps.
        for (std::size_t d = n; d-- > 0;) {
            if (++k[d] < axes[d].size()) break;
            k[d] = 0;
            if (order == SweepOrder::Serpentine) backward[d] = !backward[d];
        }
    }
    return out;
}

SweepPlan readPlan(const Json& doc) {
    JsonReader in;
    static constexpr const char* kTop[] = {"tubes",   "settle_s",       "average_s",
                                           "repeats", "order",          "move_timeout_s",
                                           "grid",    "configurations", "fixed"};
    in.checkObject(doc, "", kTop);
    SweepPlan plan;
    plan.tubes = integerIn(in, in.require(doc, "", "tubes"), "tubes", 1, kMaxTubes);
    plan.settleS = numberIn(in, in.require(doc, "", "settle_s"), "settle_s", 0,
                            SweepPlanLimits::kMaxSeconds, false, "s");
    plan.averageS = numberIn(in, in.require(doc, "", "average_s"), "average_s", 0,
                             SweepPlanLimits::kMaxSeconds, true, "s");
    if (doc.contains("repeats"))
        plan.repeats = integerIn(in, doc["repeats"], "repeats", 1, SweepPlanLimits::kMaxRepeats);
    if (doc.contains("move_timeout_s"))
        plan.moveTimeoutS = numberIn(in, doc["move_timeout_s"], "move_timeout_s", 0,
                                     SweepPlanLimits::kMaxTimeoutS, true, "s");
    if (doc.contains("order")) {
        const std::string o = in.string(doc["order"], "order");
        if (o == "serpentine")
            plan.order = SweepOrder::Serpentine;
        else if (o == "raster")
            plan.order = SweepOrder::Raster;
        else
            in.fail("order", "must be \"serpentine\" or \"raster\", got " + quoteExcerpt(o));
    }
    const bool grid = doc.contains("grid"), list = doc.contains("configurations");
    if (grid == list) in.fail("", "give either \"grid\" or \"configurations\" (exactly one)");
    const int tubes = plan.tubes;
    if (list) {
        if (doc.contains("order")) in.fail("order", "applies to a grid only");
        if (doc.contains("fixed")) in.fail("fixed", "applies to a grid only");
        const Json& arr = doc["configurations"];
        if (!arr.is_array()) in.fail("configurations", std::string("array expected, got ") + arr.type_name());
        if (arr.empty()) in.fail("configurations", "no configuration");
        if (arr.size() * static_cast<std::size_t>(plan.repeats) > SweepPlanLimits::kMaxEntries)
            in.fail("configurations", std::to_string(arr.size()) + " configurations x " +
                                          std::to_string(plan.repeats) + " repeats: more than " +
                                          std::to_string(SweepPlanLimits::kMaxEntries) + " holds");
        const auto width = static_cast<std::size_t>(2 * tubes);
        for (std::size_t k = 0; k < arr.size(); ++k) {
            const std::string field = detail::indexPath("configurations", k);
            const Json& row = arr[k];
            if (!row.is_array() || row.size() != width)
                in.fail(field, "array of " + std::to_string(width) +
                                   " numbers expected (alpha_1, beta_1, ..., alpha_" +
                                   std::to_string(tubes) + ", beta_" + std::to_string(tubes) +
                                   "), got " +
                                   (row.is_array() ? "array of " + std::to_string(row.size())
                                                   : std::string(row.type_name())));
            Configuration q = Configuration::home(tubes);
            for (std::size_t i = 0; i < width; ++i)
                dofValue(q, static_cast<int>(i)) =
                    dofNumber(in, row[i], detail::indexPath(field, i), static_cast<int>(i));
            plan.configurations.push_back(q);
        }
        return plan;
    }
    Configuration fixed = Configuration::home(tubes);
    std::vector<bool> used(static_cast<std::size_t>(2 * tubes), false);
    if (doc.contains("fixed")) {
        const Json& f = doc["fixed"];
        if (!f.is_object()) in.fail("fixed", std::string("object expected, got ") + f.type_name());
        for (auto it = f.begin(); it != f.end(); ++it) {
            const std::string field = detail::joinPath("fixed", it.key());
            const int index = dofIndex(it.key(), tubes);
            if (index < 0)
                in.fail(field, "not a DOF of a " + std::to_string(tubes) +
                                   "-tube robot (alpha_<i> or beta_<i>, i = 1.." +
                                   std::to_string(tubes) + ")");
            dofValue(fixed, index) = dofNumber(in, it.value(), field, index);
        }
    }
    const Json& arr = doc["grid"];
    if (!arr.is_array()) in.fail("grid", std::string("array expected, got ") + arr.type_name());
    if (arr.empty()) in.fail("grid", "no DOF");
    std::vector<std::vector<double>> axes;
    std::vector<int> indices;
    std::size_t total = 1;
    static constexpr const char* kAxis[] = {"dof", "from", "to", "step"};
    for (std::size_t d = 0; d < arr.size(); ++d) {
        const std::string path = detail::indexPath("grid", d);
        const Json& a = arr[d];
        in.checkObject(a, path, kAxis);
        SweepGridAxis axis;
        axis.dof = in.string(in.require(a, path, "dof"), path + ".dof");
        const int index = dofIndex(axis.dof, tubes);
        if (index < 0)
            in.fail(path + ".dof", quoteExcerpt(axis.dof) + " is not a DOF of a " +
                                       std::to_string(tubes) + "-tube robot (alpha_<i> or beta_<i>, i = 1.." +
                                       std::to_string(tubes) + ")");
        if (used[static_cast<std::size_t>(index)]) in.fail(path + ".dof", axis.dof + " is given twice");
        if (doc.contains("fixed") && doc["fixed"].contains(axis.dof))
            in.fail(path + ".dof", axis.dof + " is also in \"fixed\"");
        used[static_cast<std::size_t>(index)] = true;
        axis.from = dofNumber(in, in.require(a, path, "from"), path + ".from", index);
        axis.to = dofNumber(in, in.require(a, path, "to"), path + ".to", index);
        const double span = std::abs(axis.to - axis.from);
        axis.step = numberIn(in, in.require(a, path, "step"), path + ".step", 0,
                             index % 2 == 0 ? 2 * SweepPlanLimits::kMaxAngle
                                            : SweepPlanLimits::kMaxTranslation,
                             true, index % 2 == 0 ? "rad" : "m");
        const double steps = span / axis.step;
        const double whole = std::round(steps);
        if (std::abs(steps - whole) > SweepPlanLimits::kStepTolerance * std::max(1.0, whole))
            in.fail(path + ".step", "the range " + shortest(axis.from) + ".." + shortest(axis.to) +
                                        " is not a whole number of steps of " + shortest(axis.step) +
                                        " (" + shortest(steps) + ")");
        if (whole + 1 > static_cast<double>(SweepPlanLimits::kMaxEntries))
            in.fail(path + ".step", "more than " + std::to_string(SweepPlanLimits::kMaxEntries) + " values");
        std::vector<double> values = axis.values();
        total *= values.size();
        if (total * static_cast<std::size_t>(plan.repeats) > SweepPlanLimits::kMaxEntries)
            in.fail("grid", "more than " + std::to_string(SweepPlanLimits::kMaxEntries) +
                                " holds (the grid's size x repeats)");
        axes.push_back(std::move(values));
        indices.push_back(index);
        plan.grid.push_back(axis);
    }
    plan.configurations = expandGrid(axes, indices, fixed, plan.order);
    return plan;
}

}  // namespace

const char* toString(SweepOrder order) {
    return order == SweepOrder::Serpentine ? "serpentine" : "raster";
}

std::vector<double> SweepGridAxis::values() const {
    const double span = std::abs(to - from);
    const auto n = static_cast<std::size_t>(step > 0 ? std::round(span / step) : 0) + 1;
    std::vector<double> v(n);
    const double dir = to >= from ? 1.0 : -1.0;
    for (std::size_t k = 0; k + 1 < n; ++k) v[k] = from + dir * static_cast<double>(k) * step;
    v[n - 1] = to;  // exactly the end, not from + n step with its rounding
    return v;
}

std::size_t SweepPlan::entryOfHold(std::size_t k) const {
    const std::size_t n = configurations.size();
    const std::size_t pass = k / n, i = k % n;
    return pass % 2 == 0 ? i : n - 1 - i;
}

double SweepPlan::holdSeconds() const {
    return static_cast<double>(holdCount()) * (settleS + averageS);
}

SweepPlanError::SweepPlanError(std::string file, std::string field, std::string reason)
    : std::runtime_error(file + ": " + (field.empty() ? std::string() : field + ": ") + reason),
      m_file(std::move(file)),
      m_field(std::move(field)),
      m_reason(std::move(reason)) {}

SweepPlanError::~SweepPlanError() = default;

SweepPlan parseSweepPlan(const std::string& text, const std::string& source) {
    try {
        return readPlan(parseDocument(text, source));
    } catch (const JsonFieldError& e) {
        throw SweepPlanError(source, e.field(), e.reason());
    }
}

SweepPlan loadSweepPlanFile(const std::string& path) {
    std::string text;
    try {
        text = readInputFile(path, kMaxDescriptionBytes);
    } catch (const InputFileError& e) {
        throw SweepPlanError(path, "", e.reason());
    }
    return parseSweepPlan(text, path);
}

std::string describeConfiguration(const Configuration& q) {
    std::string out;
    for (int i = 0; i < q.tubeCount; ++i) {
        const auto k = static_cast<std::size_t>(i);
        if (i) out += ", ";
        out += "alpha_" + std::to_string(i + 1) + " = " + shortest(q.alpha[k]) + " rad, beta_" +
               std::to_string(i + 1) + " = " + shortest(q.beta[k]) + " m";
    }
    return out;
}

}  // namespace ctr
