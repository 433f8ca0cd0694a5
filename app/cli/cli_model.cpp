// ctrsense-cli's Cosserat commands: simulate, accuracy-study, and the cosserat estimator.
#include <QDir>
#include <QGuiApplication>
#include <QImage>
#include <QPainter>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>

#include "chart/chart_painter.h"
#include "cli.h"
#include "ctr/csv.h"
#include "ctr/estimator.h"

namespace ctr::cli {

std::vector<std::pair<std::string, std::string>> parseOptions(
    const std::vector<std::string>& args, const std::vector<OptionDef>& defs,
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

}  // namespace

Backbone solveCosseratInverse(const Robot& robot, const Configuration& q, const Wrench& w_B,
                              bool gravity) {
    CosseratOptions o;
    o.gravity = gravity;
    CosseratWorkspace ws(robot, o);
    const CosseratSolution& sol = solveInverse(robot, q, w_B, ws);
    if (!sol.converged)
        throw std::runtime_error(std::string("cosserat inverse solve failed: ") +
                                 toString(sol.status) + " (residual " +
                                 formatShort(sol.residual) + ")");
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
           "\n"
           "Solves the Cosserat-rod model (Rucker et al. 2010) for known loads at the innermost\n"
           "tube's tip (base frame, N and N·m) plus the tubes' weight, and writes the innermost\n"
           "tube's centreline as shape CSV (s,x,y,z,r11..r33, every --spacing, default 1 mm).\n"
           "Then one JSON line: base_force, base_moment (the resultant of all external loads in B,\n"
           "about B's origin), converged, residual, iterations, time_ms, tip_position, status.\n"
           "With --out the CSV goes to the file and stdout has the JSON line alone. A solve that\n"
           "does not converge writes no CSV, prints the JSON line and exits with 1.\n"
           "  --steps N   RK4 steps per segment (default 50)\n";
}

}  // namespace

int runSimulate(const std::vector<std::string>& args, std::ostream& out) {
    const Options o = toMap(parseOptions(
        args,
        {{"--help", false}, {"-h", false}, {"--robot", true}, {"--config", true},
         {"--tip-force", true}, {"--tip-moment", true}, {"--no-gravity", false},
         {"--spacing", true}, {"--steps", true}, {"--frame", true}, {"--out", true}},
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
    const double spacing =
        o.count("--spacing") ? parseQuantity(o.at("--spacing"), Quantity::Length, "--spacing")
                             : 0.001;
    if (!(spacing > 0)) throw UsageError("--spacing must be > 0");
    OutputFrame frame = OutputFrame::Base;
    if (o.count("--frame")) {
        if (o.at("--frame") == "world")
            frame = OutputFrame::World;
        else if (o.at("--frame") != "base")
            throw UsageError("--frame: expected base or world, got '" + o.at("--frame") + "'");
    }
    CosseratOptions co;
    co.gravity = !o.count("--no-gravity");
    if (o.count("--steps"))
        co.stepsPerSegment = parseInt(o.at("--steps"), 1, kMaxCosseratSteps, "--steps");

    const Robot robot = loadRobotFile(o.at("--robot"));
    const Configuration q = parseConfiguration(o.at("--config"), robot.tubeCount());
    const ConfigCheck check = checkConfiguration(robot, q);
    if (!check.ok()) throw UsageError("--config: " + describe(check, robot, q));

    CosseratWorkspace ws(robot, co);
    const CosseratSolution& sol = solveForward(robot, q, load, ws);
    const std::string json =
        std::string("{\"base_force\":") + jsonVec(sol.base_B.force) +
        ",\"base_moment\":" + jsonVec(sol.base_B.moment) +
        ",\"converged\":" + (sol.converged ? "true" : "false") +
        ",\"residual\":" + jsonNumber(sol.residual) +
        ",\"iterations\":" + std::to_string(sol.iterations) +
        ",\"time_ms\":" + jsonNumber(sol.timeMs) +
        ",\"tip_position\":" + jsonVec(sol.count ? sol.tipPose_B.p : Vec3::Constant(NAN)) +
        ",\"status\":\"" + toString(sol.status) + "\"}\n";
    if (!sol.converged) {
        out << json;
        out.flush();
        return kExitRuntime;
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
           "alpha_1,beta_1,...,alpha_N,beta_N,fx,fy,fz (SI, tip force in the base frame).\n";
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
    const Vec3 g_B = gravity && robot.gravity_W.norm() > 0 ? robot.gravity_B()
                                                            : Vec3(-9.81, 0, 0);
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
    return cases;
}

struct StudyRow {
    int caseIndex;
    std::string model;  ///< "paper", "midpoint", "midpoint2", "cosserat"
    int links;          ///< 0 for cosserat
    double errorMm, errorPct, orientationDeg;
};

}  // namespace

int runAccuracyStudy(const std::vector<std::string>& args, std::ostream& out) {
    const Options o = toMap(parseOptions(args,
                                         {{"--help", false}, {"-h", false}, {"--robot", true},
                                          {"--out", true}, {"--cases", true}, {"--links", true},
                                          {"--no-gravity", false}},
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
    }
    const bool gravity = !o.count("--no-gravity");
    const Robot robot = loadRobotFile(o.at("--robot"));
    const std::vector<StudyCase> cases =
        o.count("--cases") ? casesFromFile(o.at("--cases"), robot) : defaultCases(robot, gravity);
    const QString dir = QString::fromStdString(o.at("--out"));
    if (!QDir().mkpath(dir)) throw std::runtime_error(o.at("--out") + ": cannot create folder");

    CosseratOptions truthOptions;
    truthOptions.gravity = gravity;
    truthOptions.stepsPerSegment = 200;  // the truth: 1e-8 m of the converged model at 50
    CosseratWorkspace truthWs(robot, truthOptions);
    CosseratOptions inverseOptions;
    inverseOptions.gravity = gravity;
    CosseratWorkspace inverseWs(robot, inverseOptions);
    const Scheme schemes[] = {Scheme::Paper, Scheme::Midpoint, Scheme::Midpoint2};

    std::vector<StudyRow> rows;
    const auto start = std::chrono::steady_clock::now();
    for (std::size_t ci = 0; ci < cases.size(); ++ci) {
        const StudyCase& c = cases[ci];
        TipLoad load;
        load.force_B = c.tipForce_B;
        const CosseratSolution& truth = solveForward(robot, c.q, load, truthWs);
        if (!truth.converged)
            throw std::runtime_error("case " + std::to_string(ci + 1) + ": the Cosserat model " +
                                     "did not converge (" + toString(truth.status) + ")");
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
                if (!r.ok()) throw std::runtime_error(std::string("estimate: ") + toString(r.status));
                const Pose tip = ws.backbone.tip_B();
                const double e = (tip.p - tipTrue.p).norm();
                rows.push_back({static_cast<int>(ci), toString(scheme), n, e * 1e3,
                                100 * e / length, rotationAngle(tip.R, tipTrue.R) * 180 / M_PI});
            }
        }
        const CosseratSolution& inv = solveInverse(robot, c.q, w, inverseWs);
        if (inv.converged) {
            const double e = (inv.tipPose_B.p - tipTrue.p).norm();
            rows.push_back({static_cast<int>(ci), "cosserat", 0, e * 1e3, 100 * e / length,
                            rotationAngle(inv.tipPose_B.R, tipTrue.R) * 180 / M_PI});
        }
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

    // accuracy.csv
    std::string csv =
        "case,relative_rotation_deg,tip_load_g,model,links,tip_error_mm,tip_error_pct,"
        "orientation_error_deg\n";
    for (const StudyRow& r : rows) {
        const StudyCase& c = cases[static_cast<std::size_t>(r.caseIndex)];
        csv += std::to_string(r.caseIndex + 1) + "," + formatShort(c.relativeDeg) + "," +
               formatShort(c.loadGrams) + "," + r.model + "," + std::to_string(r.links) + "," +
               formatShort(r.errorMm) + "," + formatShort(r.errorPct) + "," +
               formatShort(r.orientationDeg) + "\n";
    }
    writeText(csv, (dir + "/accuracy.csv").toStdString(), out);

    // summary.md: per model and link count, mean and max over the cases; then at 50 links per
    // relative rotation.
    const int nRef = std::find(links.begin(), links.end(), 50) != links.end() ? 50 : links.back();
    std::string md = "# Accuracy study: " + robot.name + "\n\n" + std::to_string(cases.size()) +
                     " cases; truth: Cosserat model (RK4, 200 steps per segment); " +
                     (gravity ? "gravity on" : "gravity off") + ". Tip position error (mm, % of "
                     "length) and orientation error (deg).\n\n"
                     "| model | links | mean mm | max mm | mean % | max % | mean deg | max deg |\n"
                     "|---|---|---|---|---|---|---|---|\n";
    std::vector<std::pair<std::string, int>> groups;
    for (const StudyRow& r : rows)
        if (std::find(groups.begin(), groups.end(), std::make_pair(r.model, r.links)) == groups.end())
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
    md += "\nAt " + std::to_string(nRef) + " links per segment, by the outermost tube's rotation "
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
        md += " | " + (inv >= 0 ? formatShort(inv) : std::string("not converged")) + " |\n";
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
