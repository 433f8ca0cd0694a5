// ctrsense-cli reestimate and export-backbone (issue 11), run as a process on a session the
// test records with SessionWriter; each run is compared with the engine called in process
// (ctr/reestimate.h), byte for byte.
#include <QJsonDocument>
#include <QJsonObject>
#include <QTemporaryDir>
#include <QTest>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "cli_process.h"
#include "ctr/reestimate.h"
#include "ctr/session.h"
#include "test_robots.h"

using namespace ctr;
using namespace ctr::session;
using ctr::test::runCli;
namespace fs = std::filesystem;

namespace {

constexpr double kRate = 1000;
constexpr std::int64_t kStartNs = 1'000'000'000;

std::string slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

QJsonObject parseLine(const QByteArray& out) { return QJsonDocument::fromJson(out.trimmed()).object(); }

/// 3 s at 1 kHz of a tip load that moves, one change of configuration at 1 s, a tare at 1.5 s.
void record(const std::string& dir, bool withConfig = true) {
    SessionInfo info;
    info.ctrsenseVersion = "test";
    info.startSteadyNs = kStartNs;
    info.robot = test::paperTwoTubeRobot();
    info.estimator.sampleRateHz = kRate;
    SessionWriter w(dir, info, {});
    Configuration q = Configuration::home(2);
    q.alpha[0] = q.alpha[1] = 0.3;
    if (withConfig) w.appendConfiguration(kStartNs, 0, q, nullptr);
    const Wrench tare{Vec3(0.002, 0, 0.001), Vec3::Zero()};
    for (std::int64_t i = 0; i < 3000; ++i) {
        WrenchSample s;
        s.sequence = i;
        s.hostNs = kStartNs + i * 1'000'000;
        s.t = w.sessionTime(s.hostNs);
        if (i == 1000 && withConfig) {
            q.alpha[0] = q.alpha[1] = 1.0;
            w.appendConfiguration(s.hostNs, 1, q, nullptr);
        }
        if (i == 1500) w.appendEvent(s.hostNs, "tare", "estimator", "tare applied", &tare);
        const Vec3 F(0.03 * std::sin(2 * std::numbers::pi * 2 * s.t), 0.01, -0.12);
        s.raw_S.force = F + Vec3(0, 0, -0.06);
        s.raw_S.moment = Vec3(0.02, 0.0, 0.28).cross(F);
        w.appendWrench(s);
    }
    QVERIFY(w.close());
}

}  // namespace

class TestCliReestimate : public QObject {
    Q_OBJECT

private slots:
    void initTestCase();
    void reestimateEqualsTheEngine();
    void optionsReachTheEngine();
    void exportBackbone();
    void calibrationFile();
    void errors();

private:
    QTemporaryDir m_tmp;
    std::string m_dir;
    std::string path(const char* name) const { return m_tmp.filePath(name).toStdString(); }
};

void TestCliReestimate::initTestCase() {
    QVERIFY(m_tmp.isValid());
    m_dir = path("s");
    record(m_dir);
}

void TestCliReestimate::reestimateEqualsTheEngine() {
    const std::string out = path("cli.csv");
    const test::CliResult r = runCli({"reestimate", "--session", QString::fromStdString(m_dir), "--threads", "2",
                                      "--out", QString::fromStdString(out)});
    QVERIFY2(r.exitCode == 0, r.err.constData());
    const QJsonObject j = parseLine(r.out);
    QCOMPARE(j["samples"].toInt(), 3000);
    QCOMPARE(j["threads"].toInt(), 2);
    QVERIFY(j["seconds"].toDouble() > 0);
    QVERIFY(j["samples_per_s"].toDouble() > 0);
    const QJsonObject counts = j["counts"].toObject();
    int total = 0;
    for (const QString& k : counts.keys()) total += counts[k].toInt();
    QCOMPARE(total, 3000);
    QVERIFY(counts["ok"].toInt() > 2990);

    Session s(m_dir);
    ReestimateSettings st = settingsOf(s);
    st.threads = 1;
    const std::string lib = path("lib.csv");
    writeEstimates(s, st, lib);
    QVERIFY(slurp(out) == slurp(lib));
    QVERIFY(slurp(out + ".index") == slurp(lib + ".index"));
    QVERIFY(!fs::exists(out + ".partial"));
}

void TestCliReestimate::optionsReachTheEngine() {
    const std::string out = path("opts.csv");
    const test::CliResult r =
        runCli({"reestimate", "--session", QString::fromStdString(m_dir), "--scheme", "paper", "--links", "20",
                "--filter", "3,10", "--zero-phase", "--no-tares", "--from", "0.8", "--to", "2.25s", "--out",
                QString::fromStdString(out)});
    QVERIFY2(r.exitCode == 0, r.err.constData());
    QCOMPARE(parseLine(r.out)["samples"].toInt(), 2250 - 800 + 1);

    Session s(m_dir);
    ReestimateSettings st = settingsOf(s);
    st.pipeline.estimator.scheme = Scheme::Paper;
    st.pipeline.estimator.linksPerSegment = 20;
    st.pipeline.filter.order = 3;
    st.pipeline.filter.cutoffHz = 10;
    st.filterMode = FilterMode::ZeroPhase;
    st.recordedTares = false;
    st.fromT = 0.8;
    st.toT = 2.25;
    const std::string lib = path("opts-lib.csv");
    writeEstimates(s, st, lib);
    QVERIFY(slurp(out) == slurp(lib));
    // And it is not the default run's (the options did something).
    st = settingsOf(s);
    st.fromT = 0.8;
    st.toT = 2.25;
    writeEstimates(s, st, lib);
    QVERIFY(slurp(out) != slurp(lib));

    // --filter off: the filtered columns are the calibrated wrench itself.
    const test::CliResult off = runCli({"reestimate", "--session", QString::fromStdString(m_dir), "--filter", "off",
                                        "--from", "0.5", "--to", "0.5", "--out", QString::fromStdString(out)});
    QVERIFY2(off.exitCode == 0, off.err.constData());
    std::ifstream in(out);
    std::string header, row;
    std::getline(in, header);
    std::getline(in, row);
    QCOMPARE(header, std::string("t,x,y,z,r11,r12,r13,r21,r22,r23,r31,r32,r33,status,ffx,ffy,ffz,fmx,fmy,fmz"));
    const auto cells = [](const std::string& line) {
        std::vector<std::string> v;
        std::stringstream ls(line);
        std::string cell;
        while (std::getline(ls, cell, ',')) v.push_back(cell);
        return v;
    };
    std::ifstream wr(m_dir + "/wrench.csv");
    std::string wline;
    for (int i = 0; i <= 501; ++i) std::getline(wr, wline);  // the header, then samples 0 .. 500
    const std::vector<std::string> e = cells(row), w = cells(wline);
    QCOMPARE(e.at(0), w.at(0));   // the sample at 0.5 s
    QCOMPARE(e.at(14), w.at(1));  // ffx = fx (identity calibration, no filter), as text
    QCOMPARE(e.at(19), w.at(6));  // fmz = mz
}

void TestCliReestimate::exportBackbone() {
    const std::string out = path("bb.csv");
    const test::CliResult r = runCli({"export-backbone", "--session", QString::fromStdString(m_dir), "--from", "2",
                                      "--to", "2.099", "--out", QString::fromStdString(out)});
    QVERIFY2(r.exitCode == 0, r.err.constData());
    const QJsonObject j = parseLine(r.out);
    QCOMPARE(j["samples"].toInt(), 100);
    QCOMPARE(j["counts"].toObject()["ok"].toInt(), 100);
    const std::string text = slurp(out);
    QVERIFY(text.rfind("t,joint,s,x,y,z\n", 0) == 0);
    const Robot robot = test::paperTwoTubeRobot();
    EstimatorWorkspace ws(robot, EstimatorOptions{});
    Configuration q = Configuration::home(2);
    q.alpha[0] = q.alpha[1] = 1.0;
    QVERIFY(estimate(robot, q, Wrench{}, ws).ok());
    const auto lines = static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
    QCOMPARE(lines, 1 + 100 * static_cast<std::size_t>(ws.backbone.count));

    Session s(m_dir);
    ReestimateSettings st = settingsOf(s);
    st.fromT = 2;
    st.toT = 2.099;
    writeBackbones(s, st, path("bb-lib.csv"));
    QVERIFY(text == slurp(path("bb-lib.csv")));
}

void TestCliReestimate::calibrationFile() {
    Robot other = test::paperTwoTubeRobot();
    other.sensor.R_BS = Eigen::AngleAxisd(0.2, Vec3::UnitZ()).toRotationMatrix();
    other.sensor.tare_S.force = Vec3(0.001, 0, 0);
    const std::string robotFile = path("other.json");
    saveRobotFile(other, robotFile);
    const std::string out = path("cal.csv");
    const test::CliResult r = runCli({"reestimate", "--session", QString::fromStdString(m_dir), "--calibration",
                                      QString::fromStdString(robotFile), "--out", QString::fromStdString(out)});
    QVERIFY2(r.exitCode == 0, r.err.constData());
    Session s(m_dir);
    ReestimateSettings st = settingsOf(s);
    st.sensor = other.sensor;
    writeEstimates(s, st, path("cal-lib.csv"));
    QVERIFY(slurp(out) == slurp(path("cal-lib.csv")));
    writeEstimates(s, settingsOf(s), path("cal-default.csv"));
    QVERIFY(slurp(out) != slurp(path("cal-default.csv")));

    const std::string junk = path("junk.json");
    std::ofstream(junk) << "{\"neither\": 1}";
    const test::CliResult bad = runCli({"reestimate", "--session", QString::fromStdString(m_dir), "--calibration",
                                        QString::fromStdString(junk), "--out", QString::fromStdString(out)});
    QCOMPARE(bad.exitCode, 1);
    QVERIFY2(bad.err.contains("neither a robot file") && bad.err.contains("junk.json"), bad.err.constData());
}

void TestCliReestimate::errors() {
    const QString dir = QString::fromStdString(m_dir);
    const QString out = QString::fromStdString(path("err.csv"));
    QCOMPARE(runCli({"reestimate", "--session", dir}).exitCode, 2);  // no --out
    QCOMPARE(runCli({"reestimate", "--out", out}).exitCode, 2);      // no --session
    const test::CliResult zp = runCli({"reestimate", "--session", dir, "--filter", "off", "--zero-phase", "--out", out});
    QCOMPARE(zp.exitCode, 2);
    QVERIFY2(zp.err.contains("--zero-phase"), zp.err.constData());
    const test::CliResult nyq = runCli({"reestimate", "--session", dir, "--filter", "5,600", "--out", out});
    QCOMPARE(nyq.exitCode, 2);
    QVERIFY2(nyq.err.contains("cutoffHz"), nyq.err.constData());
    const test::CliResult range = runCli({"export-backbone", "--session", dir, "--from", "7", "--to", "8", "--out", out});
    QCOMPARE(range.exitCode, 1);
    QVERIFY2(range.err.contains("wrench.csv: no wrench sample in [7, 8] s"), range.err.constData());
    QCOMPARE(runCli({"reestimate", "--session", dir, "--from", "2", "--to", "1", "--out", out}).exitCode, 2);
    QCOMPARE(runCli({"reestimate", "--session", dir, "--threads", "-1", "--out", out}).exitCode, 2);
    QVERIFY(!fs::exists(out.toStdString()));

    const std::string noConfig = path("noconfig");
    record(noConfig, false);
    fs::remove(noConfig + "/config.csv");
    fs::remove(noConfig + "/config.csv.index");
    const test::CliResult nc = runCli({"reestimate", "--session", QString::fromStdString(noConfig), "--out", out});
    QCOMPARE(nc.exitCode, 1);
    QVERIFY2(nc.err.contains("config.csv: missing"), nc.err.constData());

    QVERIFY(runCli({"reestimate", "--help"}).out.contains("samples_per_s"));
    QVERIFY(runCli({"export-backbone", "--help"}).out.contains("t,joint,s,x,y,z"));
    const QByteArray usage = runCli({"--help"}).out;
    QVERIFY(usage.contains("reestimate") && usage.contains("export-backbone"));
}

QTEST_GUILESS_MAIN(TestCliReestimate)
#include "tst_cli_reestimate.moc"
