// Tests of the session format (issue 11): session.json, the indexed CSV streams, crash safety
// (kill -9 of a recording process), tolerant reading of damaged files and a full disk.

#include <QTemporaryDir>
#include <QtTest>

#include "qtest_ctr.h"  // QCOMPARE on ctrsense enums prints names (the toString trap)

#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <signal.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "ctr/markers.h"
#include "ctr/session.h"
#include "test_robots.h"

using namespace ctr;
using namespace ctr::session;
namespace fs = std::filesystem;

namespace {

SessionInfo makeInfo() {
    SessionInfo info;
    info.ctrsenseVersion = "0.1.0";
    info.startUtc = utcNow();
    info.startSteadyNs = 1'000'000'000;
    info.notes = "a note, with a comma and \"quotes\"";
    info.robot = test::paperTwoTubeRobot();
    info.rigName = "sim";
    info.devices.push_back({"sensor", "sim://?rate_hz=8000", "simulator", {"wrench", "drive"}});
    info.estimator.sampleRateHz = 8000;
    for (int k = 0; k < 15; ++k) info.correspondence.push_back({"m" + std::to_string(k + 1), 0.005 * k});
    return info;
}

WrenchSample wrenchAt(std::int64_t i, std::int64_t startNs) {
    WrenchSample s;
    s.sequence = i;
    s.t = static_cast<double>(i) / 8000.0;
    s.hostNs = startNs + i * 125'000;
    const double x = static_cast<double>(i);
    s.raw_S.force = Vec3(std::sin(x * 0.001), 0.1 * std::cos(x * 0.37), -0.2 + 1e-7 * x);
    s.raw_S.moment = Vec3(1e-3 * std::sin(x), -2e-4, 3.3e-5 * x);
    s.flags = i % 97 == 0 ? SampleFlag::Saturated : 0u;
    return s;
}

std::string slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

void spit(const std::string& path, const std::string& text, bool append = false) {
    std::ofstream out(path, std::ios::binary | (append ? std::ios::app : std::ios::trunc));
    out << text;
}

/// Every row of a stream through its blocks.
std::vector<double> allRows(const StreamReader& r) {
    std::vector<double> out;
    for (std::size_t b = 0; b < r.blockCount(); ++b) r.readBlock(b, out);
    return out;
}

}  // namespace

class TestSession : public QObject {
    Q_OBJECT

private slots:
    void sessionJsonRoundTrip();
    void sessionJsonRefusals();
    void writeThenReadIsExact();
    void indexRebuiltWhenMissingAndExtendedAfterACrash();
    void staleIndexIsRebuilt();
    void badRowsAreReportedAndSkipped();
    void tornLastLineIsDropped();
    void blockAtFindsTheBlock();
    void killedRecordingLosesAtMostOneSecond();
    void fullDiskStopsWithTheFileNamedAndKeepsWhatWasWritten();
    void removedFolderIsNoticed();
    void folderMustBeNewOrEmpty();
    void configOfAnotherRobotIsRefused();
    void cropKeepsTheRangeBitForBit();
    void recordedTaresAreTheTareEventsInTimeOrder();
};

void TestSession::sessionJsonRoundTrip() {
    SessionInfo info = makeInfo();
    RegistrationDescription reg;
    reg.method = "unloaded";
    reg.R_WT = Eigen::AngleAxisd(0.3, Vec3(1, 2, 3).normalized()).toRotationMatrix();
    reg.t_WT = Vec3(0.1, -0.2, 0.3);
    reg.rmsResidualM = 2.5e-4;
    reg.residualsM = {{"m1", 1e-4}, {"m2", 3e-4}};
    info.registration = reg;
    info.markerFrame = "tracker";
    info.fiducials = {{"f1", Vec3(0.1, 0.2, -0.3)}, {"base divot", Vec3(1.0 / 3.0, 0, 1e-3)}};
    const SessionInfo back = parseSessionJson(sessionToJson(info));
    QCOMPARE(back.formatVersion, kFormatVersion);
    QCOMPARE(back.startSteadyNs, info.startSteadyNs);
    QCOMPARE(QString::fromStdString(back.notes), QString::fromStdString(info.notes));
    QCOMPARE(QString::fromStdString(robotToJson(back.robot)), QString::fromStdString(robotToJson(info.robot)));
    QCOMPARE(back.devices.size(), std::size_t{1});
    QCOMPARE(QString::fromStdString(back.devices[0].roles[1]), QStringLiteral("drive"));
    QCOMPARE(back.estimator.sampleRateHz, 8000.0);
    QCOMPARE(back.correspondence.size(), std::size_t{15});
    QCOMPARE(back.correspondence[14].sFromTipM, 0.07);
    QVERIFY(back.registration.has_value());
    QVERIFY((back.registration->R_WT - reg.R_WT).norm() == 0.0);  // 17 significant digits
    QCOMPARE(back.registration->t_WT.y(), -0.2);
    QCOMPARE(back.registration->residualsM.size(), std::size_t{2});
    QCOMPARE(QString::fromStdString(back.markerFrame), QStringLiteral("tracker"));
    QCOMPARE(back.fiducials.size(), std::size_t{2});
    QCOMPARE(QString::fromStdString(back.fiducials[1].name), QStringLiteral("base divot"));
    QVERIFY(back.fiducials[1].p_W == info.fiducials[1].p_W);  // exact
}

void TestSession::sessionJsonRefusals() {
    const std::string good = sessionToJson(makeInfo());
    auto error = [](const std::string& text) -> QString {
        try {
            parseSessionJson(text, "s.json");
        } catch (const SessionError& e) {
            return QString::fromUtf8(e.what());
        }
        return {};
    };
    QVERIFY(error(good).isEmpty());
    std::string newer = good;
    newer.replace(newer.find("\"format_version\": 1"), 19, "\"format_version\": 7");
    QVERIFY2(error(newer).contains("format 7, this ctrsense reads up to 1"), qPrintable(error(newer)));
    std::string unknown = good;
    unknown.insert(1, "\"colour\": 1,");
    QVERIFY2(error(unknown).contains("colour"), qPrintable(error(unknown)));
    std::string badModel = good;
    badModel.replace(badModel.find("\"algorithm1\""), 12, "\"magic\"");
    QVERIFY2(error(badModel).contains("estimator.model"), qPrintable(error(badModel)));
    QVERIFY2(error("{").startsWith("s.json: invalid JSON"), qPrintable(error("{")));
    QVERIFY(error(std::string("{}\0x", 4)).contains("NUL"));
    // A fiducials file is read by the same entries' code as markers.fiducials.
    auto fiducialError = [](const std::string& text) -> QString {
        try {
            parseFiducialsJson(text, "f.json");
        } catch (const SessionError& e) {
            return QString::fromUtf8(e.what());
        }
        return {};
    };
    QVERIFY(fiducialError(R"({"fiducials": [{"name": "a", "p_W_m": [0, 0, 0]}]})").isEmpty());
    QCOMPARE(fiducialError(R"({"fiducials": [{"name": "a", "p_W_m": [0, 0, 0]}, {"name": "a", "p_W_m": [1, 0, 0]}]})"),
             QStringLiteral("f.json: fiducials[1].name: repeats 'a'"));
    QCOMPARE(fiducialError(R"({"fiducials": [{"name": "", "p_W_m": [0, 0, 0]}]})"),
             QStringLiteral("f.json: fiducials[0].name: must not be empty"));
    QVERIFY(fiducialError(R"({"fiducials": [{"name": "a", "p_W_m": [0, 0]}]})").startsWith("f.json: fiducials[0].p_W_m:"));
    QVERIFY(fiducialError(R"({"fiducial": []})").contains("fiducial"));
    QVERIFY(fiducialError(R"({})").contains("missing required field"));
    std::string badFid = good;
    badFid.replace(badFid.find("\"markers\": {"), 12, "\"markers\": {\"fiducials\": 3,");
    QVERIFY2(error(badFid).contains("markers.fiducials: an array expected"), qPrintable(error(badFid)));
}

void TestSession::writeThenReadIsExact() {
    QTemporaryDir tmp;
    const std::string dir = tmp.filePath("s1").toStdString();
    const SessionInfo info = makeInfo();
    const std::int64_t n = 3500;
    std::vector<WrenchSample> written;
    {
        SessionWriter w(dir, info, SessionWriter::Options{true, true});
        for (std::int64_t i = 0; i < n; ++i) {
            WrenchSample s = wrenchAt(i, info.startSteadyNs);
            if (i == 10) s.raw_S.force.y() = std::numeric_limits<double>::quiet_NaN();
            written.push_back(s);
            QVERIFY(w.appendWrench(s));
            if (i % 80 == 0) {
                Configuration q = Configuration::home(2);
                q.alpha[0] = 0.01 * static_cast<double>(i);
                q.beta[1] = -1e-5 * static_cast<double>(i);
                Configuration cmd = q;
                cmd.alpha[0] += 0.5;
                QVERIFY(w.appendConfiguration(s.hostNs, i / 80, q, i % 160 == 0 ? &cmd : nullptr));
            }
            Pose tip;
            tip.p = Vec3(0.001 * static_cast<double>(i), 0, 0.1);
            QVERIFY(w.appendEstimate(s.hostNs, tip, i % 5 == 0 ? EstimateStatus::Outlier : EstimateStatus::Ok));
            QVERIFY(w.pump(s.hostNs));
        }
        MarkerFrame f;
        f.hostNs = info.startSteadyNs + 5'000'000;
        f.count = 2;
        f.p_W[0] = Vec3(1, 2, 3);
        f.p_W[1] = Vec3(std::numeric_limits<double>::quiet_NaN(), 0, 0);
        QVERIFY(w.appendMarkers(f));
        const Wrench tare{Vec3(0.5, -0.25, 1), Vec3(0, 1e-3, 0)};
        QVERIFY(w.appendEvent(info.startSteadyNs + 2'000'000, "tare", "worker", "tare, applied \"now\"", &tare));
        QVERIFY(w.appendEvent(info.startSteadyNs + 3'000'000, "state", "sensor", "running"));
        QVERIFY(w.close());
        QCOMPARE(w.counts().wrench, std::uint64_t(n));
        QCOMPARE(w.counts().markers, std::uint64_t(2));
    }
    Session s(dir);
    QVERIFY(s.indexesComplete());
    QVERIFY2(s.warnings().empty(), s.warnings().empty() ? "" : s.warnings()[0].c_str());
    QCOMPARE(s.wrench().blockCount(), std::size_t{4});
    QCOMPARE(s.wrench().block(3).rows, 500u);
    QCOMPARE(s.wrench().rowCount(), std::uint64_t(n));
    const std::vector<double> rows = allRows(s.wrench());
    const std::size_t c = s.wrench().columns();
    QCOMPARE(c, std::size_t{10});
    QCOMPARE(rows.size(), c * std::size_t(n));
    // Bit-equal values (shortest round-trip text), NaN as an empty cell, t on the host clock.
    for (std::size_t i = 0; i < std::size_t(n); ++i) {
        const WrenchSample& w = written[i];
        const double* r = &rows[i * c];
        QCOMPARE(r[0], static_cast<double>(w.hostNs - info.startSteadyNs) * 1e-9);
        for (int k = 0; k < 3; ++k) {
            if (std::isnan(w.raw_S.force[k])) QVERIFY(std::isnan(r[1 + k]));
            else QCOMPARE(r[1 + k], w.raw_S.force[k]);
            QCOMPARE(r[4 + k], w.raw_S.moment[k]);
        }
        QCOMPARE(r[7], static_cast<double>(w.sequence));
        QCOMPARE(r[8], static_cast<double>(w.flags));
        QCOMPARE(r[9], w.t);
    }
    // The overview: per-block min/max equal to the rows'.
    double lo = 1e300, hi = -1e300;
    for (std::size_t i = 1000; i < 2000; ++i) {
        lo = std::min(lo, rows[i * c + 3]);
        hi = std::max(hi, rows[i * c + 3]);
    }
    QCOMPARE(s.wrench().blockMin(1, 3), lo);
    QCOMPARE(s.wrench().blockMax(1, 3), hi);
    QVERIFY(std::isfinite(s.wrench().blockMin(0, 2)));  // the NaN cell is ignored
    // Configurations with the commanded columns; estimates with their status words.
    QVERIFY(s.config());
    QCOMPARE(s.config()->column("cmd_alpha_1"), 5);
    const std::vector<double> cfg = allRows(*s.config());
    const std::size_t cc = s.config()->columns();
    QCOMPARE(cfg.size() / cc, std::size_t{44});
    QCOMPARE(cfg[1 * cc + 1], 0.8);
    QCOMPARE(cfg[0 * cc + 5], 0.5);
    QVERIFY(std::isnan(cfg[1 * cc + 5]));  // no set-point given
    QVERIFY(s.estimates());
    const std::vector<double> est = allRows(*s.estimates());
    const std::size_t ec = s.estimates()->columns();
    QCOMPARE(est[5 * ec + 13], double(int(EstimateStatus::Outlier)));
    QVERIFY(std::isnan(est[5 * ec + 1]));  // no pose unless ok
    QCOMPARE(est[6 * ec + 1], 0.006);
    QCOMPARE(est[6 * ec + 13], 0.0);
    // Text rows.
    const std::vector<SessionEvent> events = s.readEvents();
    QCOMPARE(events.size(), std::size_t{2});
    QCOMPARE(QString::fromStdString(events[0].message), QStringLiteral("tare, applied \"now\""));
    QVERIFY(events[0].values.has_value());
    QCOMPARE(events[0].values->force.y(), -0.25);
    QCOMPARE(events[0].t, 0.002);
    QVERIFY(!events[1].values.has_value());
    const std::string markers = slurp(dir + "/markers.csv");
    QCOMPARE(QString::fromStdString(markers), QStringLiteral("t,marker,x,y,z\n0.005,m1,1,2,3\n0.005,m2,,0,0\n"));
    QCOMPARE(readSessionJson(dir).notes, makeInfo().notes);
}

void TestSession::indexRebuiltWhenMissingAndExtendedAfterACrash() {
    QTemporaryDir tmp;
    const std::string dir = tmp.filePath("s").toStdString();
    const SessionInfo info = makeInfo();
    {
        SessionWriter w(dir, info, {});
        for (std::int64_t i = 0; i < 5500; ++i) w.appendWrench(wrenchAt(i, info.startSteadyNs));
        w.close();
    }
    const std::string index = slurp(dir + "/wrench.csv.index");
    fs::remove(dir + "/wrench.csv.index");
    {
        Session s(dir);
        QVERIFY(!s.indexesComplete());
        QCOMPARE(s.wrench().blockCount(), std::size_t{0});
        std::vector<double> fractions;
        QVERIFY(s.buildIndexes([&](double f) { fractions.push_back(f); return true; }));
        QVERIFY(s.indexesComplete());
        QCOMPARE(s.wrench().blockCount(), std::size_t{6});
        QCOMPARE(fractions.back(), 1.0);
    }
    // The rebuilt sidecar is the one the writer wrote, byte for byte.
    QCOMPARE(QString::fromStdString(slurp(dir + "/wrench.csv.index")), QString::fromStdString(index));
    // A crash: the index covers three blocks, the file goes on. Only the rest is scanned.
    std::string cut;
    {
        std::istringstream in(index);
        std::string line;
        for (int k = 0; k < 4 && std::getline(in, line); ++k) cut += line + "\n";
    }
    spit(dir + "/wrench.csv.index", cut);
    Session s(dir);
    QCOMPARE(s.wrench().blockCount(), std::size_t{3});
    QVERIFY(!s.indexesComplete());
    const std::uint64_t before = s.wrench().indexedBytes();
    QVERIFY(before > s.wrench().fileBytes() / 2);
    QVERIFY(s.buildIndexes());
    QCOMPARE(s.wrench().rowCount(), std::uint64_t{5500});
    QCOMPARE(s.wrench().blockCount(), std::size_t{6});
    QCOMPARE(QString::fromStdString(slurp(dir + "/wrench.csv.index")), QString::fromStdString(index));
    // Cancelled half-way: the blocks made so far are kept, the next call goes on.
    fs::remove(dir + "/wrench.csv.index");
    Session again(dir);
    int calls = 0;
    QVERIFY(!again.buildIndexes([&](double) { return ++calls < 1; }, false));
    QVERIFY(!again.indexesComplete());
    QVERIFY(again.buildIndexes({}, false));
    QCOMPARE(again.wrench().rowCount(), std::uint64_t{5500});
}

void TestSession::staleIndexIsRebuilt() {
    QTemporaryDir tmp;
    const std::string dir = tmp.filePath("s").toStdString();
    const SessionInfo info = makeInfo();
    {
        SessionWriter w(dir, info, {});
        for (std::int64_t i = 0; i < 2500; ++i) w.appendWrench(wrenchAt(i, info.startSteadyNs));
        w.close();
    }
    // The stream cut short behind the index's back (a copy that stopped).
    const std::string data = slurp(dir + "/wrench.csv");
    spit(dir + "/wrench.csv", data.substr(0, data.size() / 2));
    Session s(dir);
    QCOMPARE(s.wrench().blockCount(), std::size_t{0});
    QVERIFY2(QString::fromStdString(s.wrench().indexNote()).startsWith("stale index"),
             s.wrench().indexNote().c_str());
    QVERIFY(!s.warnings().empty());
    QVERIFY(s.buildIndexes());
    QVERIFY(s.wrench().rowCount() > 1200 && s.wrench().rowCount() < 1300);
    // Reopened, the rebuilt index is trusted: only the torn half line after it is read again.
    Session again(dir);
    QCOMPARE(again.wrench().indexedBytes(), s.wrench().indexedBytes());
    QVERIFY(again.wrench().fileBytes() - again.wrench().indexedBytes() < 100);
    QCOMPARE(again.wrench().rowCount(), s.wrench().rowCount());
}

void TestSession::badRowsAreReportedAndSkipped() {
    QTemporaryDir tmp;
    const std::string dir = tmp.filePath("s").toStdString();
    const SessionInfo info = makeInfo();
    { SessionWriter w(dir, info, {}); w.close(); }
    fs::remove(dir + "/wrench.csv.index");
    std::string text = "t,fx,fy,fz,mx,my,mz,seq,flags,t_device\n";
    text += "0.001,1,2,3,4,5,6,0,0,0\n";        // line 2
    text += "0.002,1,2,3,4,5,6,1,0\n";          // 3: a cell short
    text += "0.003,1,x,3,4,5,6,2,0,0\n";        // 4: not a number
    text += "0.003,1,2,3,4,5,6,3,0,0\n";        // 5: good
    text += "0.003,1,2,3,4,5,6,4,0,0\n";        // 6: repeats t
    text += "\n";                               // 7: blank
    text += "0.0025,1,2,3,4,5,6,5,0,0\n";       // 8: goes back
    text += ",1,2,3,4,5,6,6,0,0\n";             // 9: no t
    text += "0.004,1,2,3,4,5,6,7,0,0\r\n";      // 10: good, CRLF
    spit(dir + "/wrench.csv", text);
    Session s(dir);
    QVERIFY(s.buildIndexes());
    QCOMPARE(s.wrench().rowCount(), std::uint64_t{3});
    QCOMPARE(s.wrench().badRows(), std::uint64_t{5});
    const auto& w = s.wrench().warnings();
    QCOMPARE(w.size(), std::size_t{5});
    const std::string f = dir + "/wrench.csv:";
    QVERIFY2(QString::fromStdString(w[0]).startsWith(QString::fromStdString(f + "3: expected 10 cells")), w[0].c_str());
    QVERIFY2(QString::fromStdString(w[1]).startsWith(QString::fromStdString(f + "4: column 'fy'")), w[1].c_str());
    QVERIFY2(QString::fromStdString(w[2]).contains(QString::fromStdString(f + "6: t 0.003 repeats")), w[2].c_str());
    QVERIFY2(QString::fromStdString(w[3]).contains(QString::fromStdString(f + "8: t 0.0025 is before")), w[3].c_str());
    QVERIFY2(QString::fromStdString(w[4]).contains(QString::fromStdString(f + "9: t is empty")), w[4].c_str());
    const std::vector<double> rows = allRows(s.wrench());
    QCOMPARE(rows[0 * 10 + 7], 0.0);
    QCOMPARE(rows[1 * 10 + 7], 3.0);
    QCOMPARE(rows[2 * 10 + 7], 7.0);
    // The rebuilt index is trusted on the next open, bad lines inside its blocks included.
    Session again(dir);
    QVERIFY(again.indexesComplete());
    QCOMPARE(allRows(again.wrench()).size(), std::size_t{30});
}

void TestSession::tornLastLineIsDropped() {
    QTemporaryDir tmp;
    const std::string dir = tmp.filePath("s").toStdString();
    const SessionInfo info = makeInfo();
    {
        SessionWriter w(dir, info, {});
        for (std::int64_t i = 0; i < 1200; ++i) w.appendWrench(wrenchAt(i, info.startSteadyNs));
        w.close();
    }
    spit(dir + "/wrench.csv", "0.5,1,2,3", true);  // a killed write
    spit(dir + "/events.csv", "0.25,note,user,half a li", true);
    Session s(dir);
    QVERIFY(!s.indexesComplete());
    QVERIFY(s.buildIndexes());
    QCOMPARE(s.wrench().rowCount(), std::uint64_t{1200});
    const auto w = s.warnings();
    QCOMPARE(w.size(), std::size_t{1});
    QVERIFY2(QString::fromStdString(w[0]).contains("wrench.csv:1202: the last line has no line end"), w[0].c_str());
    QVERIFY(s.readEvents().empty());
    QCOMPARE(s.warnings().size(), std::size_t{2});
    QVERIFY2(QString::fromStdString(s.warnings()[0]).contains("events.csv:2: the last line has no line end"),
             s.warnings()[0].c_str());
}

void TestSession::blockAtFindsTheBlock() {
    QTemporaryDir tmp;
    const std::string dir = tmp.filePath("s").toStdString();
    const SessionInfo info = makeInfo();
    {
        SessionWriter w(dir, info, {});
        for (std::int64_t i = 0; i < 4000; ++i) w.appendWrench(wrenchAt(i, info.startSteadyNs));
        w.close();
    }
    Session s(dir);
    const StreamReader& r = s.wrench();
    QCOMPARE(r.blockAt(-1.0), std::size_t{0});
    QCOMPARE(r.blockAt(0.0), std::size_t{0});
    QCOMPARE(r.blockAt(999 / 8000.0), std::size_t{0});
    QCOMPARE(r.blockAt(1000 / 8000.0), std::size_t{1});
    QCOMPARE(r.blockAt(3999 / 8000.0), std::size_t{3});
    QCOMPARE(r.blockAt(100.0), std::size_t{3});
    QCOMPARE(r.firstT(), 0.0);
    QCOMPARE(r.lastT(), 3999 / 8000.0);
    // The overview from the index: 4 bins over 4 blocks, each bin its block's min/max of fz;
    // 8 bins: every other bin a gap (no block starts there).
    const auto fz = static_cast<std::size_t>(r.column("fz"));
    const std::vector<OverviewBin> four = overview(r, fz, 4);
    for (std::size_t b = 0; b < 4; ++b) {
        QCOMPARE(four[b].min, r.blockMin(b, fz));
        QCOMPARE(four[b].max, r.blockMax(b, fz));
        // fz rises by 1e-7 per sample (wrenchAt): block b spans samples 1000 b .. 1000 b + 999.
        QVERIFY(std::abs(four[b].min - (-0.2 + 1e-7 * 1000.0 * double(b))) < 1e-12);
    }
    const std::vector<OverviewBin> eight = overview(r, fz, 8);
    QCOMPARE(eight[2].min, four[1].min);
    QVERIFY(std::isnan(eight[1].min) && std::isnan(eight[3].max));
}

void TestSession::killedRecordingLosesAtMostOneSecond() {
    QTemporaryDir tmp;
    const std::string dir = tmp.filePath("killed").toStdString();
    int pipeFd[2];
    QVERIFY(::pipe(pipeFd) == 0);
    const pid_t child = ::fork();
    if (child == 0) {
        // A recording at 8 kHz in real time, paced by the steady clock; t of each row is when
        // it was appended. The parent kills it without warning.
        ::close(pipeFd[0]);
        SessionInfo info = makeInfo();
        info.startSteadyNs = steadyNowNs();
        SessionWriter w(dir, info, {});
        (void)!::write(pipeFd[1], "r", 1);
        for (std::int64_t i = 0;; ++i) {
            WrenchSample s = wrenchAt(i, 0);
            s.hostNs = steadyNowNs();
            w.appendWrench(s);
            w.pump(s.hostNs);
            if (i % 8 == 0) ::usleep(1000);
        }
    }
    ::close(pipeFd[1]);
    char c = 0;
    QVERIFY(::read(pipeFd[0], &c, 1) == 1);
    const std::int64_t started = steadyNowNs();
    ::usleep(2'600'000);
    const double killedAt = static_cast<double>(steadyNowNs() - started) * 1e-9;
    ::kill(child, SIGKILL);
    int status = 0;
    ::waitpid(child, &status, 0);
    QVERIFY(WIFSIGNALED(status));
    Session s(dir);
    QVERIFY(s.buildIndexes());
    const double last = s.wrench().lastT();
    // The child's t = 0 came before the parent's `started`: killedAt underestimates the time
    // the child ran, so last >= killedAt - 1 s is a fair bound (plus 0.1 s of scheduling).
    qInfo("killed after %.3f s; the session holds %.3f s (%llu rows), %zu warnings", killedAt, last,
          static_cast<unsigned long long>(s.wrench().rowCount()), s.warnings().size());
    QVERIFY2(last >= killedAt - 1.1, qPrintable(QString::number(last)));
    QVERIFY(last <= killedAt + 0.5);
    for (const std::string& w : s.warnings()) QVERIFY2(QString::fromStdString(w).contains("no line end"), w.c_str());
    // Every row that is there reads back.
    std::vector<double> rows;
    for (std::size_t b = 0; b < s.wrench().blockCount(); ++b) s.wrench().readBlock(b, rows);
    QCOMPARE(rows.size(), s.wrench().rowCount() * 10);
}

void TestSession::fullDiskStopsWithTheFileNamedAndKeepsWhatWasWritten() {
    QTemporaryDir tmp;
    const std::string dir = tmp.filePath("full").toStdString();
    int pipeFd[2];
    QVERIFY(::pipe(pipeFd) == 0);
    const pid_t child = ::fork();
    if (child == 0) {
        // A file-size limit stands in for a full disk: write() fails with EFBIG as it would
        // with ENOSPC (SIGXFSZ ignored).
        ::close(pipeFd[0]);
        ::signal(SIGXFSZ, SIG_IGN);
        rlimit lim{300'000, 300'000};
        ::setrlimit(RLIMIT_FSIZE, &lim);
        SessionInfo info = makeInfo();
        std::string message = "none";
        std::int64_t appended = 0;
        try {
            SessionWriter w(dir, info, {});
            for (std::int64_t i = 0; i < 100000; ++i) {
                if (!w.appendWrench(wrenchAt(i, info.startSteadyNs))) break;
                ++appended;
                if (!w.pump(wrenchAt(i, info.startSteadyNs).hostNs)) break;
            }
            w.close();
            message = w.error();
        } catch (const std::exception& e) {
            message = std::string("threw: ") + e.what();
        }
        message = std::to_string(appended) + "|" + message;
        (void)!::write(pipeFd[1], message.data(), message.size());
        ::_exit(0);
    }
    ::close(pipeFd[1]);
    std::string message;
    char buf[512];
    ssize_t n;
    while ((n = ::read(pipeFd[0], buf, sizeof buf)) > 0) message.append(buf, static_cast<std::size_t>(n));
    ::waitpid(child, nullptr, 0);
    qInfo("%s", message.c_str());
    QVERIFY2(QString::fromStdString(message).contains("wrench.csv: cannot write: File too large"),
             message.c_str());
    const long appended = std::stol(message.substr(0, message.find('|')));
    QVERIFY(appended > 1000 && appended < 100000);
    // What was written before the failure opens and reads.
    Session s(dir);
    QVERIFY(s.buildIndexes());
    QVERIFY(s.wrench().rowCount() > 1000);
    QVERIFY(s.wrench().rowCount() <= std::uint64_t(appended));
    std::vector<double> rows;
    for (std::size_t b = 0; b < s.wrench().blockCount(); ++b) s.wrench().readBlock(b, rows);
    QCOMPARE(rows[7], 0.0);
    QCOMPARE(rows[(s.wrench().rowCount() - 1) * 10 + 7], double(s.wrench().rowCount() - 1));
}

void TestSession::removedFolderIsNoticed() {
    QTemporaryDir tmp;
    const std::string dir = tmp.filePath("gone").toStdString();
    const SessionInfo info = makeInfo();
    SessionWriter w(dir, info, {});
    for (std::int64_t i = 0; i < 100; ++i) QVERIFY(w.appendWrench(wrenchAt(i, info.startSteadyNs)));
    fs::remove_all(dir);
    bool ok = true;
    for (std::int64_t i = 100; i < 200 && ok; ++i) {
        ok = w.appendWrench(wrenchAt(i, info.startSteadyNs));
        ok = ok && w.pump(info.startSteadyNs + 2'000'000'000 * (i - 99));
    }
    QVERIFY(!ok);
    QVERIFY2(QString::fromStdString(w.error()).contains("was removed while recording"), w.error().c_str());
}

void TestSession::folderMustBeNewOrEmpty() {
    QTemporaryDir tmp;
    const std::string dir = tmp.filePath("x").toStdString();
    fs::create_directories(dir);
    { SessionWriter w(dir, makeInfo(), {}); }  // an empty folder is fine
    try {
        SessionWriter w(dir, makeInfo(), {});
        QFAIL("a second recording into the same folder was accepted");
    } catch (const SessionError& e) {
        QVERIFY2(QString::fromUtf8(e.what()).endsWith("exists and is not empty"), e.what());
    }
    try {
        Session s(tmp.path().toStdString());
        QFAIL("a folder without session.json opened");
    } catch (const SessionError& e) {
        QVERIFY2(QString::fromUtf8(e.what()).contains("not a ctrsense session"), e.what());
    }
}

void TestSession::configOfAnotherRobotIsRefused() {
    QTemporaryDir tmp;
    const std::string dir = tmp.filePath("s").toStdString();
    { SessionWriter w(dir, makeInfo(), {}); w.close(); }
    spit(dir + "/config.csv", "t,alpha_1,beta_1,alpha_2,beta_2,alpha_3,beta_3,seq\n");
    try {
        Session s(dir);
        QFAIL("a three-tube config.csv opened with a two-tube robot");
    } catch (const SessionError& e) {
        QVERIFY2(QString::fromUtf8(e.what()).contains("config.csv: column alpha_3: the robot of session.json has only 2 tubes"), e.what());
    }
}

void TestSession::cropKeepsTheRangeBitForBit() {
    QTemporaryDir tmp;
    const std::string dir = tmp.filePath("full").toStdString();
    const SessionInfo info = makeInfo();
    {
        SessionWriter w(dir, info, SessionWriter::Options{true, false});
        for (std::int64_t i = 0; i < 8000; ++i) {  // 1 s at 8 kHz
            const WrenchSample s = wrenchAt(i, info.startSteadyNs);
            w.appendWrench(s);
            Pose tip;
            tip.p = Vec3(1e-4 * static_cast<double>(i), 0, 0);
            w.appendEstimate(s.hostNs, tip, EstimateStatus::Ok);
            if (i % 1000 == 0) {
                Configuration q = Configuration::home(2);
                q.alpha[0] = 0.001 * static_cast<double>(i);
                w.appendConfiguration(s.hostNs, i / 1000, q, nullptr);
            }
            if (i % 80 == 0) {
                MarkerFrame f;
                f.hostNs = s.hostNs;
                f.count = 2;
                f.p_W[0] = Vec3(0.001 * static_cast<double>(i), 0, 0);
                f.p_W[1] = Vec3(0, 0, 1);
                w.appendMarkers(f);
            }
        }
        // Tares before the range (the later is in force at 0.25 s) and one inside it.
        Wrench ta, tb, tc;
        ta.force = Vec3(0.1, 0, 0);
        tb.force = Vec3(0, 0.2, 0);
        tb.moment = Vec3(0, 0, 3e-3);
        tc.force = Vec3(0, 0, 0.3);
        w.appendEvent(info.startSteadyNs + 100'000'000, "tare", "estimator", "tare a", &ta);
        w.appendEvent(info.startSteadyNs + 200'000'000, "tare", "estimator", "tare b", &tb);
        w.appendEvent(info.startSteadyNs + 300'000'000, "note", "user", "inside, \"quoted\"");
        w.appendEvent(info.startSteadyNs + 400'000'000, "tare", "estimator", "tare c", &tc);
        w.appendEvent(info.startSteadyNs + 900'000'000, "note", "user", "outside");
        w.close();
    }
    const std::string out = tmp.filePath("part").toStdString();
    const CropCounts c = cropSession(dir, 0.25, 0.5, out);
    // [0.25, 0.5] s at 8 kHz: samples 2000..4000; the configuration of t = 0.125 s in force.
    QCOMPARE(c.wrench, std::uint64_t{2001});
    QCOMPARE(c.estimates, std::uint64_t{2001});
    QCOMPARE(c.config, std::uint64_t{4});  // t = 0.125 (in force at 0.25), 0.25, 0.375, 0.5
    QCOMPARE(c.events, std::uint64_t{3});  // tare b (in force at 0.25 s), the note, tare c
    QCOMPARE(c.markers, std::uint64_t{2 * 26});
    Session part(out);
    QVERIFY(part.indexesComplete());
    QCOMPARE(part.wrench().rowCount(), std::uint64_t{2001});
    QCOMPARE(part.wrench().firstT(), 0.25);
    QCOMPARE(part.wrench().lastT(), 0.5);
    std::vector<double> rows, original;
    for (std::size_t b = 0; b < part.wrench().blockCount(); ++b) part.wrench().readBlock(b, rows);
    Session full(dir);
    for (std::size_t b = 0; b < full.wrench().blockCount(); ++b) full.wrench().readBlock(b, original);
    for (std::size_t k = 0; k < rows.size(); ++k) QCOMPARE(rows[k], original[2000 * 10 + k]);
    std::vector<double> cfg;
    part.config()->readBlock(0, cfg);
    QCOMPARE(cfg[0], 0.125);
    QCOMPARE(cfg[1], 1.0);
    QVERIFY(QString::fromStdString(part.info().notes).contains("cropped from"));
    const MarkerSeries m = readMarkerCsv(out + "/markers.csv");
    QCOMPARE(m.frames(), std::size_t{26});
    QCOMPARE(m.t.front(), 0.25);
    const std::vector<SessionEvent> partEvents = part.readEvents();
    QCOMPARE(partEvents.size(), std::size_t{3});
    QCOMPARE(QString::fromStdString(partEvents.at(1).message), QStringLiteral("inside, \"quoted\""));
    // The crop replays with the original's tares: b from its start, then c.
    const std::vector<RecordedTare> tares = recordedTares(partEvents);
    QCOMPARE(tares.size(), std::size_t{2});
    QCOMPARE(tares[0].t, 0.2);
    QVERIFY(tares[0].tare_B.force == Vec3(0, 0.2, 0) && tares[0].tare_B.moment == Vec3(0, 0, 3e-3));
    QCOMPARE(tares[1].t, 0.4);
    QVERIFY(tares[1].tare_B.force == Vec3(0, 0, 0.3));
    try {
        cropSession(dir, 5, 6, tmp.filePath("none").toStdString());
        QFAIL("a range outside the session was cropped");
    } catch (const SessionError& e) {
        QVERIFY2(QString::fromUtf8(e.what()).contains("lies outside the session's wrench data"), e.what());
    }
}

void TestSession::recordedTaresAreTheTareEventsInTimeOrder() {
    QTemporaryDir tmp;
    const std::string dir = tmp.filePath("s").toStdString();
    const SessionInfo info = makeInfo();
    Wrench a, b, c;
    a.force = Vec3(0.5, -0.25, 1.0 / 3.0);
    a.moment = Vec3(1e-3, 2e-3, -3e-3);
    b.force = Vec3(-1, 2, 3);
    c.moment = Vec3(0, 0, 0.125);
    {
        SessionWriter w(dir, info, SessionWriter::Options{true, false});
        w.appendWrench(wrenchAt(0, info.startSteadyNs));
        // Out of time order on purpose (events come from several threads), one tare without values
        // (refused), other kinds between them.
        QVERIFY(w.appendEvent(info.startSteadyNs + 500'000'000, "tare", "estimator", "second", &b));
        QVERIFY(w.appendEvent(info.startSteadyNs + 100'000'000, "tare", "estimator", "first", &a));
        QVERIFY(w.appendEvent(info.startSteadyNs + 200'000'000, "tare", "estimator", "refused"));
        QVERIFY(w.appendEvent(info.startSteadyNs + 300'000'000, "note", "user", "between", &c));
        QVERIFY(w.appendEvent(info.startSteadyNs + 500'000'000, "tare", "estimator", "third", &c));
        w.close();
    }
    Session s(dir);
    const std::vector<RecordedTare> tares = recordedTares(s.readEvents());
    QCOMPARE(tares.size(), std::size_t(3));
    QCOMPARE(tares[0].t, 0.1);
    QCOMPARE(tares[1].t, 0.5);
    QCOMPARE(tares[2].t, 0.5);
    // Values read back exactly (shortest round-trip text); ties keep their order (the later wins).
    QVERIFY(tares[0].tare_B.force == a.force && tares[0].tare_B.moment == a.moment);
    QVERIFY(tares[1].tare_B.force == b.force && tares[1].tare_B.moment == b.moment);
    QVERIFY(tares[2].tare_B.force == c.force && tares[2].tare_B.moment == c.moment);
}

QTEST_GUILESS_MAIN(TestSession)
#include "tst_session.moc"
