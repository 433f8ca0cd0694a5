// ctrsense-cli import and evaluate (issue 11, "Markers"), run as a process on sessions the test
// records with SessionWriter from the simulator.
#include <QJsonDocument>
#include <QJsonObject>
#include <QJsonArray>
#include <QTemporaryDir>
#include <QTest>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "cli_process.h"
#include "ctr/estimator.h"
#include "ctr/marker_metrics.h"
#include "ctr/markers.h"
#include "ctr/session.h"
#include "ctr/simulator.h"
#include "test_robots.h"

using namespace ctr;
using namespace ctr::session;
using ctr::test::runCli;

namespace {

constexpr double kRate = 1000;        // Hz, wrench
constexpr double kMarkerRate = 100;   // Hz
constexpr double kDuration = 1.5;     // s
constexpr double kSettle = 0.5;       // s: markers from here on (the 30 Hz filter has settled)

QJsonObject parseLine(const QByteArray& out) {
    const QJsonDocument d = QJsonDocument::fromJson(out.trimmed());
    return d.object();
}

Robot testRobot() {
    Robot robot = test::paperTwoTubeRobot();
    robot.X_WB.p = Vec3(0.1, -0.05, 0.2);
    robot.X_WB.R = Eigen::AngleAxisd(0.3, Vec3(1, 2, 0).normalized()).toRotationMatrix();
    return robot;
}

Configuration testConfiguration() {
    Configuration q = Configuration::home(2);
    q.alpha[0] = q.alpha[1] = 0.4;  // turned together: no torsion, which Algorithm 1 ignores
    return q;
}

/// What markers the session gets, per frame: the simulator's true centreline points, or given.
using MarkerSource = std::function<void(double t, MarkerFrame& frame)>;

/// A session of a constant hold with 25 g at the tip, no sensor noise, markers at 100 Hz from
/// kSettle on, from `markers`.
SessionInfo recordSession(const std::string& dir, RobotSimulator& sim, const MarkerSource& markers,
                          double duration = kDuration, std::uint32_t markerSampleFlags = 0) {
    SessionInfo info;
    info.ctrsenseVersion = "test";
    info.startUtc = utcNow();
    info.startSteadyNs = 1'000'000'000;
    info.robot = sim.robot();
    info.rigName = "sim";
    info.estimator.sampleRateHz = kRate;
    info.correspondence.clear();
    info.correspondence = defaultCorrespondence();
    SessionWriter w(dir, info, {});
    const auto ns = [&](double t) { return info.startSteadyNs + std::llround(t * 1e9); };
    Configuration q = sim.configurationAt(0);
    std::int64_t configs = 0;
    w.appendConfiguration(ns(0), configs++, q, nullptr);
    WrenchSample s;
    std::int64_t seq = 0, sample = 0;
    while (sim.nextWrench(s) && s.t <= duration) {
        s.hostNs = ns(s.t);
        const Configuration now = sim.configurationAt(s.t);
        if (now.alpha != q.alpha || now.beta != q.beta) {  // the drive reports each hold
            q = now;
            w.appendConfiguration(s.hostNs, configs++, q, nullptr);
        }
        // Every 10th sample (100 Hz at 1 kHz) from kSettle on, on the sample's own t.
        const bool markerHere = sample++ % 10 == 0 && s.t + 1e-9 >= kSettle;
        if (markerHere) s.flags = markerSampleFlags;
        w.appendWrench(s);
        if (markerHere) {
            MarkerFrame f;
            f.sequence = seq++;
            f.t = s.t;
            f.hostNs = s.hostNs;  // same t as the sample: "at or before" takes this one
            markers(s.t, f);
            w.appendMarkers(f);
        }
    }
    if (!w.close()) qWarning("%s", w.error().c_str());
    return info;
}

SimulatorOptions quietOptions() {
    SimulatorOptions o;
    o.sampleRateHz = kRate;
    o.markerNoiseStd = 0;
    o.dropProbability = 0;
    return o;
}

const Vec3 kTipForce_W(0, 0, -0.025 * 9.81);

/// Algorithm 1 (midpoint2, 50 links, the session's defaults) on the true base wrench: the
/// estimate the CLI should reach once the filter has settled.
Backbone referenceEstimate(const Robot& robot, RobotSimulator& sim) {
    SimulatedTruth truth;
    if (!sim.truthAt(kSettle, truth)) qFatal("truth");
    EstimatorWorkspace ws(robot, EstimatorOptions{});
    if (!estimate(robot, testConfiguration(), truth.base_B, ws).ok()) qFatal("estimate");
    return ws.backbone;
}

std::string write(const std::string& path, const std::string& text) {
    std::ofstream(path, std::ios::binary) << text;
    return path;
}

}  // namespace

class TestCliMarkers : public QObject {
    Q_OBJECT

private slots:
    void evaluateTrueMarkers();
    void evaluateDisplacedAndOccluded();
    void importMotive();
    void registerUnloaded();
    void registerFiducials();
    void importFindsOffset();
    void evaluateSampleAtOrBefore();
    void usageErrors();
    void badFiles();
};

void TestCliMarkers::evaluateTrueMarkers() {
    // The markers are the simulator's true centreline (no noise): the CLI's figures are
    // Algorithm 1's own error against the Cosserat truth, which the test computes in-process
    // from the true base wrench. The CLI gets there through the raw sensor reading, the
    // calibration and the 30 Hz filter (settled by kSettle to far below 1 um).
    QTemporaryDir tmp;
    const Robot robot = testRobot();
    RobotSimulator sim(robot, SimulationScript::constant(testConfiguration(), kTipForce_W), quietOptions());
    const std::string dir = tmp.filePath("s").toStdString();
    recordSession(dir, sim, [&](double t, MarkerFrame& f) { QVERIFY(sim.markersAt(t, f)); });

    RobotSimulator sim2(robot, SimulationScript::constant(testConfiguration(), kTipForce_W), quietOptions());
    const Backbone ref = referenceEstimate(robot, sim2);
    MarkerFrame truthFrame;
    QVERIFY(sim2.markersAt(kSettle, truthFrame));
    const Correspondence c = defaultCorrespondence();
    MarkerSeries one;
    for (const auto& m : c) one.names.push_back(m.name);
    one.t = {kSettle};
    for (int k = 0; k < 15; ++k) one.p.push_back(truthFrame.p_W[static_cast<std::size_t>(k)]);
    std::vector<double> e;
    markerErrors(robot.X_WB, ref, Pose{}, c, matchMarkers(one.names, c), one, 0, e);
    MarkerErrorAccumulator acc(c);
    acc.add(e);
    const MarkerErrorSummary expect = acc.summary();

    const test::CliResult r = runCli({"evaluate", "--session", QString::fromStdString(dir), "--json"});
    QVERIFY2(r.ranNormally() && r.exitCode == 0, r.err.constData());
    const QJsonObject j = parseLine(r.out);
    qInfo("%s expected mae %.5f max %.5f tip %.5f", r.out.trimmed().constData(), expect.mae_backbone_mm,
          expect.max_backbone_mm, expect.mae_tip_mm);
    const int frames = static_cast<int>(std::lround((kDuration - kSettle) * kMarkerRate)) + 1;
    QCOMPARE(j["samples"].toInt(), frames);
    QCOMPARE(j["backbone_count"].toInt(), 15 * frames);
    QCOMPARE(j["tip_count"].toInt(), frames);
    QCOMPARE(j["model"].toString(), QStringLiteral("algorithm1"));
    // Algorithm 1 is not exact under 25 g: a real error to match, not zero.
    QVERIFY(expect.mae_backbone_mm > 0.01);
    // The CLI's estimate equals the in-process one to the filter's residue: 1e-3 mm.
    QVERIFY(std::abs(j["mae_backbone_mm"].toDouble() - expect.mae_backbone_mm) < 1e-3);
    QVERIFY(std::abs(j["max_backbone_mm"].toDouble() - expect.max_backbone_mm) < 1e-3);
    QVERIFY(std::abs(j["mae_tip_mm"].toDouble() - expect.mae_tip_mm) < 1e-3);
    QVERIFY(std::abs(j["max_tip_mm"].toDouble() - expect.mae_tip_mm) < 1e-3);
    // One hold: every frame the same, so the spread over frames is that over markers.
    QVERIFY(std::abs(j["std_tip_mm"].toDouble()) < 1e-3);
    QVERIFY(j["std_backbone_mm"].toDouble() > 0);

    // A range: only its frames. [0.995, 1.205] holds the 21 marker frames 1.00 .. 1.20 (the
    // written times are hostNs * 1e-9: 1.2 may read as 1.2000000000000002).
    const test::CliResult part =
        runCli({"evaluate", "--session", QString::fromStdString(dir), "--from", "0.995", "--to", "1.205s", "--json"});
    QVERIFY2(part.exitCode == 0, part.err.constData());
    QCOMPARE(parseLine(part.out)["samples"].toInt(), 21);

    // The Cosserat inverse (per marker frame) on the same session: close to the truth.
    const test::CliResult cos = runCli({"evaluate", "--session", QString::fromStdString(dir), "--model",
                                        "cosserat", "--from", "1.395", "--json"});
    QVERIFY2(cos.exitCode == 0, cos.err.constData());
    const QJsonObject jc = parseLine(cos.out);
    qInfo("cosserat: %s", cos.out.trimmed().constData());
    QCOMPARE(jc["model"].toString(), QStringLiteral("cosserat"));
    QCOMPARE(jc["samples"].toInt(), 11);
    QVERIFY(jc["mae_backbone_mm"].toDouble() < 0.05);
}

void TestCliMarkers::evaluateDisplacedAndOccluded() {
    // Markers = the reference estimate's own points shifted 1 mm along x_W: every error is
    // 1 mm (to the filter's residue). Marker m5 occluded in every frame and the tip marker in
    // every other one: skipped, never zero (a zero would pull the mean below 1 mm).
    QTemporaryDir tmp;
    const Robot robot = testRobot();
    RobotSimulator ref(robot, SimulationScript::constant(testConfiguration(), kTipForce_W), quietOptions());
    const Backbone b = referenceEstimate(robot, ref);
    const Correspondence c = defaultCorrespondence();
    const double sTip = b.s[static_cast<std::size_t>(b.count - 1)];
    RobotSimulator sim(robot, SimulationScript::constant(testConfiguration(), kTipForce_W), quietOptions());
    const std::string dir = tmp.filePath("s").toStdString();
    int frame = 0;
    const double nan = std::nan("");
    recordSession(dir, sim, [&](double, MarkerFrame& f) {
        f.count = 15;
        for (int k = 0; k < 15; ++k) {
            const auto i = static_cast<std::size_t>(k);
            const auto p = pointAtArcLength(b, sTip - c[i].sFromTipM);
            f.p_W[i] = robot.X_WB.apply(*p) + Vec3(1e-3, 0, 0);
        }
        f.p_W[4] = Vec3(nan, nan, nan);
        if (frame % 2 == 1) f.p_W[0] = Vec3(nan, nan, nan);
        ++frame;
    });
    const test::CliResult r = runCli({"evaluate", "--session", QString::fromStdString(dir), "--json"});
    QVERIFY2(r.exitCode == 0, r.err.constData());
    const QJsonObject j = parseLine(r.out);
    qInfo("%s", r.out.trimmed().constData());
    QCOMPARE(j["samples"].toInt(), frame);
    QCOMPARE(j["tip_count"].toInt(), (frame + 1) / 2);
    QCOMPARE(j["backbone_count"].toInt(), 14 * frame - frame / 2);
    QVERIFY(std::abs(j["mae_backbone_mm"].toDouble() - 1.0) < 1e-3);
    QVERIFY(std::abs(j["max_backbone_mm"].toDouble() - 1.0) < 1e-3);
    QVERIFY(std::abs(j["mae_tip_mm"].toDouble() - 1.0) < 1e-3);
    QVERIFY(j["std_backbone_mm"].toDouble() < 1e-3);

    // The same markers in a tracker frame T with a registration X_WT: the same figures.
    SessionInfo info = readSessionJson(dir);
    RegistrationDescription reg;
    reg.method = "unloaded";
    reg.R_WT = Eigen::AngleAxisd(0.7, Vec3(0.2, -1, 0.4).normalized()).toRotationMatrix();
    reg.t_WT = Vec3(0.3, 0.1, -0.2);
    info.registration = reg;
    info.markerFrame = "tracker";
    writeSessionJson(dir, info);
    MarkerSeries s = readMarkerCsv(dir + "/markers.csv");
    for (Vec3& p : s.p) p = reg.R_WT.transpose() * (p - reg.t_WT);
    writeMarkerCsvFile(dir + "/markers.csv", s);
    const test::CliResult rt = runCli({"evaluate", "--session", QString::fromStdString(dir), "--json"});
    QVERIFY2(rt.exitCode == 0, rt.err.constData());
    const QJsonObject jt = parseLine(rt.out);
    QVERIFY(std::abs(jt["mae_backbone_mm"].toDouble() - 1.0) < 1e-3);
    QCOMPARE(jt["backbone_count"].toInt(), 14 * frame - frame / 2);

    // Tracker frame without a registration: refused, naming session.json.
    info.registration.reset();
    writeSessionJson(dir, info);
    const test::CliResult nr = runCli({"evaluate", "--session", QString::fromStdString(dir), "--json"});
    QCOMPARE(nr.exitCode, 1);
    QVERIFY2(nr.err.contains("session.json") && nr.err.contains("registration"), nr.err.constData());
}

void TestCliMarkers::importMotive() {
    // A Motive export in mm: markers m3, m1, m2 in that column order, m1's axes as Z, X, Y,
    // an extra rigid body column, m2 occluded in frame 1, one bad row (skipped, reported).
    QTemporaryDir tmp;
    const Robot robot = testRobot();
    RobotSimulator sim(robot, SimulationScript::constant(testConfiguration()), quietOptions());
    const std::string dir = tmp.filePath("s").toStdString();
    recordSession(dir, sim, [&](double t, MarkerFrame& f) { QVERIFY(sim.markersAt(t, f)); });

    std::string text =
        "Format Version,1.23,Take Name,take,Capture Frame Rate,120.000000,Export Frame Rate,120.000000,"
        "Total Frames in Take,4,Rotation Type,Quaternion,Length Units,Millimeters,Coordinate Space,Global\n\n"
        ",Type,Marker,Marker,Marker,Rigid Body,Marker,Marker,Marker,Marker,Marker,Marker\n"
        ",Name,m3,m3,m3,rb,m1,m1,m1,m2,m2,m2\n"
        ",ID,1,1,1,2,3,3,3,4,4,4\n"
        ",,Position,Position,Position,Rotation,Position,Position,Position,Position,Position,Position\n"
        "Frame,Time (Seconds),X,Y,Z,X,Z,X,Y,X,Y,Z\n";
    // Frame f: m1 = (10 f, 20, 30) mm, m2 = (40, 50 f, 60), m3 = (70, 80, 90 + f).
    const auto row = [](int f, bool m2Occluded) {
        char b[256];
        std::snprintf(b, sizeof b, "%d,%.6f,70,80,%d,0.5,30,%d,20,%s\n", f, f / 120.0, 90 + f, 10 * f,
                      m2Occluded ? ",," : (std::string("40,") + std::to_string(50 * f) + ",60").c_str());
        return std::string(b);
    };
    text += row(0, false) + row(1, true) + "2,0.016667,70,80,x,0,30,20,20,40,100,60\n" + row(3, false);
    const std::string file = write(tmp.filePath("take.csv").toStdString(), text);

    const test::CliResult r = runCli({"import", "--motive", QString::fromStdString(file), "--session",
                                      QString::fromStdString(dir), "--offset", "2.5"});
    QVERIFY2(r.ranNormally() && r.exitCode == 0, r.err.constData());
    QVERIFY2(r.err.contains("take.csv:10:"), r.err.constData());  // the bad row, by line
    const QJsonObject j = parseLine(r.out);
    QCOMPARE(j["markers"].toInt(), 3);
    QCOMPARE(j["frames"].toInt(), 3);
    QCOMPARE(j["offset_s"].toDouble(), 2.5);
    QCOMPARE(j["skipped_rows"].toInt(), 1);
    QCOMPARE(j["names"].toArray().at(0).toString(), QStringLiteral("m3"));
    QCOMPARE(j["matched_by"].toString(), QStringLiteral("name"));

    QCOMPARE(QString::fromStdString(readSessionJson(dir).markerFrame), QStringLiteral("tracker"));
    const MarkerSeries s = readMarkerCsv(dir + "/markers.csv");
    QCOMPARE(s.frames(), std::size_t{3});
    QCOMPARE(s.t[1], std::stod("0.008333") + 2.5);
    QCOMPARE(s.t[2], std::stod("0.025000") + 2.5);
    const int m1 = s.find("m1"), m2 = s.find("m2");
    QVERIFY(m1 >= 0 && m2 >= 0);
    QVERIFY((s.at(2, static_cast<std::size_t>(m1)) - Vec3(0.030, 0.020, 0.030)).norm() < 1e-15);
    QVERIFY(s.at(1, static_cast<std::size_t>(m2)).array().isNaN().all());  // occluded, not zero
    QVERIFY((s.at(2, static_cast<std::size_t>(m2)) - Vec3(0.040, 0.150, 0.060)).norm() < 1e-15);

    // A plain file with the tracker's own names: matched in order from the tip back.
    const std::string plain =
        write(tmp.filePath("plain.csv").toStdString(), "t,marker,x,y,z\n0,Unlabeled 1,1,2,3\n0,Unlabeled 2,4,5,6\n");
    const test::CliResult p = runCli({"import", "--markers", QString::fromStdString(plain), "--session",
                                      QString::fromStdString(dir), "--offset", "-1"});
    QVERIFY2(p.exitCode == 0, p.err.constData());
    QCOMPARE(parseLine(p.out)["matched_by"].toString(), QStringLiteral("order"));
    QCOMPARE(readMarkerCsv(dir + "/markers.csv").t[0], -1.0);
}

void TestCliMarkers::registerUnloaded() {
    // No gravity, no load, both tubes turned together (no torsion): the true markers are the
    // unloaded shape to within 0.01 mm (tst_marker_metrics). Put into a tracker frame by a
    // known X_WT, register must recover it.
    QTemporaryDir tmp;
    Robot robot = test::paperTwoTubeRobot(false);
    robot.X_WB = testRobot().X_WB;
    Configuration q = Configuration::home(2);
    q.alpha[0] = q.alpha[1] = 0.6;
    SimulatorOptions o = quietOptions();
    RobotSimulator sim(robot, SimulationScript::constant(q), o);
    const std::string dir = tmp.filePath("s").toStdString();
    const Mat3 R = Eigen::AngleAxisd(-1.1, Vec3(0.3, 0.5, 1).normalized()).toRotationMatrix();
    const Vec3 t(-0.4, 0.25, 1.3);
    recordSession(dir, sim, [&](double time, MarkerFrame& f) {
        QVERIFY(sim.markersAt(time, f));
        for (int k = 0; k < f.count; ++k) {
            Vec3& p = f.p_W[static_cast<std::size_t>(k)];
            p = R.transpose() * (p - t);  // x_T
        }
    });
    SessionInfo info = readSessionJson(dir);
    info.markerFrame = "tracker";
    writeSessionJson(dir, info);
    const test::CliResult r = runCli({"register", "--session", QString::fromStdString(dir), "--to", "1.0"});
    QVERIFY2(r.exitCode == 0, r.err.constData());
    qInfo("%s", r.out.trimmed().constData());
    const QJsonObject j = parseLine(r.out);
    const QJsonArray rot = j["rotation"].toArray(), tr = j["translation_m"].toArray();
    QCOMPARE(rot.size(), 9);
    for (int i = 0; i < 9; ++i) QVERIFY(std::abs(rot.at(i).toDouble() - R(i / 3, i % 3)) < 1e-3);
    for (int i = 0; i < 3; ++i) QVERIFY(std::abs(tr.at(i).toDouble() - t[i]) < 1e-4);  // 0.1 mm
    QVERIFY(j["rms_residual_mm"].toDouble() < 0.02);
    QCOMPARE(j["frames"].toInt(), 51);
    const SessionInfo back = readSessionJson(dir);
    QVERIFY(back.registration.has_value());
    QVERIFY((back.registration->R_WT - R).norm() < 1e-3);
    // evaluate now maps the markers back into W: the unloaded estimate's error, < 0.02 mm.
    const test::CliResult e = runCli({"evaluate", "--session", QString::fromStdString(dir), "--json"});
    QVERIFY2(e.exitCode == 0, e.err.constData());
    QVERIFY(parseLine(e.out)["mae_backbone_mm"].toDouble() < 0.02);
    QCOMPARE(runCli({"register", "--session", QString::fromStdString(dir), "--method", "sideways"}).exitCode, 2);
}

void TestCliMarkers::registerFiducials() {
    // Four fiducials at known places in W, seen by the tracker in T = X_WT^-1 W, with noise;
    // one more fiducial in the file that the tracker never sees (a warning, not an error).
    QTemporaryDir tmp;
    const std::string dir = tmp.filePath("s").toStdString();
    RobotSimulator sim(testRobot(), SimulationScript::constant(testConfiguration()), quietOptions());
    recordSession(dir, sim, [&](double time, MarkerFrame& f) { QVERIFY(sim.markersAt(time, f)); }, 0.6);
    const Mat3 R = Eigen::AngleAxisd(0.7, Vec3(-0.2, 1, 0.4).normalized()).toRotationMatrix();
    const Vec3 t(0.3, -0.2, 0.9);
    const std::vector<Vec3> p_W{Vec3(0, 0, 0), Vec3(0.1, 0, 0), Vec3(0, 0.08, 0), Vec3(0.02, 0.03, 0.05)};
    MarkerSeries series;
    series.names = {"f1", "f2", "f3", "f4"};
    std::mt19937 rng(7);
    std::normal_distribution<double> noise(0.0, 0.0001);  // 0.1 mm per axis
    const int frames = 50;
    for (int k = 0; k < frames; ++k) {
        series.t.push_back(0.1 + 0.01 * k);
        for (std::size_t m = 0; m < p_W.size(); ++m) {
            Vec3 x_T = R.transpose() * (p_W[m] - t);
            x_T += Vec3(noise(rng), noise(rng), noise(rng));
            if (m == 3 && k % 5 == 0) x_T = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
            series.p.push_back(x_T);
        }
    }
    writeMarkerCsvFile(dir + "/markers.csv", series);
    SessionInfo info = readSessionJson(dir);
    info.markerFrame = "tracker";
    writeSessionJson(dir, info);
    const std::string fid = write(tmp.filePath("fid.json").toStdString(),
                                  R"({"fiducials": [{"name": "f1", "p_W_m": [0, 0, 0]},
                                      {"name": "f2", "p_W_m": [0.1, 0, 0]},
                                      {"name": "f3", "p_W_m": [0, 0.08, 0]},
                                      {"name": "f4", "p_W_m": [0.02, 0.03, 0.05]},
                                      {"name": "f5", "p_W_m": [1, 1, 1]}]})");
    const QString d = QString::fromStdString(dir), f = QString::fromStdString(fid);
    const test::CliResult r = runCli({"register", "--session", d, "--method", "fiducials", "--fiducials", f});
    QVERIFY2(r.exitCode == 0, r.err.constData());
    QVERIFY2(r.err.contains("fiducial 'f5' has no marker"), r.err.constData());
    const QJsonObject j = parseLine(r.out);
    const QJsonArray rot = j["rotation"].toArray(), tr = j["translation_m"].toArray();
    // Averaging 50 frames brings the noise to 0.1 mm / sqrt(50) = 0.014 mm per axis. The found
    // transform maps the fiducials' true tracker positions onto their places in W within 0.05 mm
    // (about 3.5 sigma); t_WT itself is off by up to the rotation error times the ~1 m from T's
    // origin to the fiducials, so it is checked only to 1 mm.
    Mat3 Rf;
    Vec3 tf;
    for (int i = 0; i < 9; ++i) Rf(i / 3, i % 3) = rot.at(i).toDouble();
    for (int i = 0; i < 3; ++i) tf[i] = tr.at(i).toDouble();
    QVERIFY((Rf - R).norm() < 2e-3);
    QVERIFY((tf - t).norm() < 1e-3);
    for (const Vec3& p : p_W) {
        const double e = (Rf * (R.transpose() * (p - t)) + tf - p).norm();
        QVERIFY2(e < 5e-5, QByteArray::number(e * 1e3) + " mm");
    }
    QCOMPARE(j["pairs"].toInt(), 4);
    QVERIFY(j["rms_residual_mm"].toDouble() < 0.1);
    // Saved: the registration and the fiducials, so a second run needs no file.
    const SessionInfo back = readSessionJson(dir);
    QVERIFY(back.registration.has_value());
    QCOMPARE(QString::fromStdString(back.registration->method), QString("fiducials"));
    QCOMPARE(back.fiducials.size(), std::size_t(5));
    QVERIFY((back.fiducials[1].p_W - Vec3(0.1, 0, 0)).norm() == 0);
    const test::CliResult again = runCli({"register", "--session", d, "--method", "fiducials"});
    QVERIFY2(again.exitCode == 0, again.err.constData());
    QCOMPARE(parseLine(again.out)["translation_m"].toArray(), tr);
    // Collinear fiducials are refused with the reason; a bad file names the field.
    const std::string line = write(tmp.filePath("line.json").toStdString(),
                                   R"({"fiducials": [{"name": "f1", "p_W_m": [0, 0, 0]},
                                       {"name": "f2", "p_W_m": [0.1, 0, 0]}, {"name": "f3", "p_W_m": [0.2, 0, 0]}]})");
    const std::vector<Vec3> onLine{Vec3(0, 0, 0), Vec3(0.1, 0, 0), Vec3(0.2, 0, 0)};
    for (std::size_t k = 0; k < series.frames(); ++k)
        for (std::size_t m = 0; m < 3; ++m) series.p[k * 4 + m] = R.transpose() * (onLine[m] - t);
    writeMarkerCsvFile(dir + "/markers.csv", series);
    const test::CliResult c = runCli({"register", "--session", d, "--method", "fiducials", "--fiducials",
                                      QString::fromStdString(line)});
    QCOMPARE(c.exitCode, 1);
    QVERIFY2(c.err.contains("collinear"), c.err.constData());
    const std::string bad = write(tmp.filePath("bad.json").toStdString(),
                                  R"({"fiducials": [{"name": "f1", "p_W_m": [0, 0]}]})");
    const test::CliResult b = runCli({"register", "--session", d, "--method", "fiducials", "--fiducials",
                                      QString::fromStdString(bad)});
    QCOMPARE(b.exitCode, 1);
    QVERIFY2(b.err.contains("bad.json: fiducials[0].p_W_m: array of 3 numbers expected"), b.err.constData());
    QCOMPARE(runCli({"register", "--session", d, "--fiducials", f}).exitCode, 2);
}

void TestCliMarkers::importFindsOffset() {
    // The outer tube turned back and forth by ramps of different lengths (no period to
    // confuse the lag); the tracker's file (120 Hz, the paper's noise) starts 3.2 s before the
    // session's clock: import without --offset must find 3.2 s to within 1.5 steps (12.5 ms).
    QTemporaryDir tmp;
    const Robot robot = testRobot();
    SimulationScript script;
    script.loop = false;
    const auto step = [&](double duration, double alpha, bool ramp) {
        ScriptStep st;
        st.duration = duration;
        st.q = Configuration::home(2);
        st.q.alpha[1] = alpha;
        st.ramp = ramp;
        script.steps.push_back(st);
    };
    step(0.3, 0, false);
    step(0.6, 1.0, true);
    step(0.4, 1.0, false);
    step(0.3, -0.5, true);
    step(0.5, -0.5, false);
    step(0.8, 0.3, true);
    step(0.4, 0.3, false);
    RobotSimulator sim(robot, script, quietOptions());
    const std::string dir = tmp.filePath("s").toStdString();
    recordSession(dir, sim, [&](double, MarkerFrame& f) { f.count = 0; }, 3.2);

    SimulatorOptions noisy = quietOptions();
    noisy.markerNoiseStd = 0.235e-3;
    noisy.dropProbability = 0.02;
    RobotSimulator tracker(robot, script, noisy);
    const double offset = 3.2;
    std::string text = "t,marker,x,y,z\n";
    char line[160];
    for (int f = 0; f < 300; ++f) {
        const double t = 0.3 + f / 120.0;
        MarkerFrame m;
        QVERIFY(tracker.markersAt(t, m));
        for (int k = 0; k < m.count; ++k) {
            const Vec3& p = m.p_W[static_cast<std::size_t>(k)];
            if (p.allFinite())
                std::snprintf(line, sizeof line, "%.9f,m%d,%.9f,%.9f,%.9f\n", t - offset, k + 1, p.x(), p.y(), p.z());
            else
                std::snprintf(line, sizeof line, "%.9f,m%d,,,\n", t - offset, k + 1);
            text += line;
        }
    }
    const std::string file = write(tmp.filePath("take.csv").toStdString(), text);
    const test::CliResult r =
        runCli({"import", "--markers", QString::fromStdString(file), "--session", QString::fromStdString(dir)});
    QVERIFY2(r.exitCode == 0, r.err.constData());
    qInfo("%s", r.out.trimmed().constData());
    const QJsonObject j = parseLine(r.out);
    QVERIFY(j["offset_found"].toBool());
    // Measured: 3.1915 s (8.5 ms early, about one step); allow 1.5 steps.
    QVERIFY(std::abs(j["offset_s"].toDouble() - offset) < 1.5 / 120.0);
    QVERIFY(j["correlation"].toDouble() > 0.8);

    // A robot that never moves: nothing to correlate, refused with the reason.
    QTemporaryDir tmp2;
    RobotSimulator still(robot, SimulationScript::constant(testConfiguration()), quietOptions());
    const std::string dir2 = tmp2.filePath("s").toStdString();
    recordSession(dir2, still, [&](double, MarkerFrame& f) { f.count = 0; });
    std::string flat = "t,marker,x,y,z\n";
    for (int f = 0; f < 100; ++f) flat += std::to_string(f / 120.0) + ",m1,0.1,0.2,0.3\n";
    const test::CliResult n = runCli({"import", "--markers", QString::fromStdString(write(tmp2.filePath("flat.csv").toStdString(), flat)),
                                      "--session", QString::fromStdString(dir2)});
    QCOMPARE(n.exitCode, 1);
    QVERIFY2(n.err.contains("--offset"), n.err.constData());
}

void TestCliMarkers::evaluateSampleAtOrBefore() {
    // Each marker frame shares its t with a wrench sample that the device flagged: the newest
    // sample at or before the frame is that one, which has no estimate, so no frame has one
    // (taking the sample before it would give every frame an estimate).
    QTemporaryDir tmp;
    const Robot robot = testRobot();
    RobotSimulator sim(robot, SimulationScript::constant(testConfiguration(), kTipForce_W), quietOptions());
    const std::string dir = tmp.filePath("s").toStdString();
    recordSession(dir, sim, [&](double t, MarkerFrame& f) { QVERIFY(sim.markersAt(t, f)); }, kDuration,
                  SampleFlag::DeviceError);
    const test::CliResult r = runCli({"evaluate", "--session", QString::fromStdString(dir), "--json"});
    QVERIFY2(r.exitCode == 0, r.err.constData());
    const QJsonObject j = parseLine(r.out);
    qInfo("%s", r.out.trimmed().constData());
    QCOMPARE(j["samples"].toInt(), 0);
    QCOMPARE(j["frames_without_estimate"].toInt(), 101);
    QVERIFY(j["mae_backbone_mm"].isNull());  // no data: null, never 0
    const QJsonObject why = j["no_estimate"].toObject();
    QCOMPARE(why.size(), 1);
    QCOMPARE(why.begin().value().toInt(), 101);

    // A scheme and link count beyond its turn bound: every frame refused, with the status.
    const test::CliResult b = runCli({"evaluate", "--session", QString::fromStdString(dir), "--json", "--scheme",
                                      "paper", "--links", "2"});
    QVERIFY2(b.exitCode == 0, b.err.constData());
    QCOMPARE(parseLine(b.out)["frames_without_estimate"].toInt(), 101);
}

void TestCliMarkers::usageErrors() {
    const auto code = [](const QStringList& a) {
        const test::CliResult r = runCli(a);
        if (r.exitCode != 2 || !r.err.startsWith("ctrsense-cli: ")) qWarning("%s", r.err.constData());
        return r.exitCode;
    };
    QCOMPARE(code({"import", "--session", "x", "--offset", "0"}), 2);
    QCOMPARE(code({"import", "--motive", "a", "--markers", "b", "--session", "x", "--offset", "0"}), 2);
    QCOMPARE(code({"import", "--motive", "a", "--session", "x", "--offset", "soon"}), 2);
    QCOMPARE(code({"import", "--markers", "a", "--session", "x", "--offset", "0", "--rigid-body-markers"}), 2);
    QCOMPARE(code({"evaluate", "--session", "x"}), 2);
    QCOMPARE(code({"evaluate", "--json"}), 2);
    QCOMPARE(code({"evaluate", "--session", "x", "--json", "--model", "both"}), 2);
    QCOMPARE(code({"evaluate", "--session", "x", "--json", "--scheme", "euler"}), 2);
    QCOMPARE(code({"evaluate", "--session", "x", "--json", "--links", "0"}), 2);
    QCOMPARE(code({"evaluate", "--session", "x", "--json", "--from", "2", "--to", "1"}), 2);
    QCOMPARE(code({"evaluate", "--session", "x", "--json", "--bogus"}), 2);
    QCOMPARE(runCli({"import", "--help"}).exitCode, 0);
    QVERIFY(runCli({"evaluate", "--help"}).out.contains("mae_backbone_mm"));
    QVERIFY(runCli({"--help"}).out.contains("evaluate"));
}

void TestCliMarkers::badFiles() {
    QTemporaryDir tmp;
    const Robot robot = testRobot();
    RobotSimulator sim(robot, SimulationScript::constant(testConfiguration()), quietOptions());
    const std::string dir = tmp.filePath("s").toStdString();
    recordSession(dir, sim, [&](double t, MarkerFrame& f) { QVERIFY(sim.markersAt(t, f)); });
    // A bad header: refused with the file and line, the session untouched.
    const std::string bad = write(tmp.filePath("bad.csv").toStdString(), "t,marker,x,y\n0,a,1,2\n");
    const test::CliResult r = runCli({"import", "--markers", QString::fromStdString(bad), "--session",
                                      QString::fromStdString(dir), "--offset", "0"});
    QCOMPARE(r.exitCode, 1);
    QVERIFY2(r.err.contains("bad.csv") && r.err.count('\n') == 1, r.err.constData());
    QCOMPARE(QString::fromStdString(readSessionJson(dir).markerFrame), QStringLiteral("world"));
    // Not a session.
    const test::CliResult ns = runCli({"import", "--markers", QString::fromStdString(bad), "--session",
                                       tmp.filePath("none"), "--offset", "0"});
    QCOMPARE(ns.exitCode, 1);
    const test::CliResult ne = runCli({"evaluate", "--session", tmp.filePath("none"), "--json"});
    QCOMPARE(ne.exitCode, 1);
}

QTEST_GUILESS_MAIN(TestCliMarkers)
#include "tst_cli_markers.moc"
