// The session re-estimation engine (issue 11, "Re-estimate a session ... on all cores"): on
// sessions the test records with SessionWriter from a SamplePipeline run it controls (so the
// recorded estimates.csv is the live estimate, bit for bit), including a tare halfway.

#include <QTemporaryDir>
#include <QtTest>
#include "qtest_ctr.h"  // QCOMPARE on ctrsense enums prints names (the toString trap)

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "ctr/reestimate.h"
#include "ctr/session.h"
#include "test_robots.h"

using namespace ctr;
using namespace ctr::session;
namespace fs = std::filesystem;

namespace {

constexpr double kRate = 2000;     // Hz
constexpr double kDuration = 4.0;  // s: 8000 samples, 8 index blocks
constexpr double kTareT = 2.0;     // s, the tare applied live
constexpr std::int64_t kStartNs = 1'000'000'000;

std::string slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

Robot calibratedRobot() {
    Robot robot = test::paperTwoTubeRobot();
    robot.sensor.R_BS = Eigen::AngleAxisd(0.4, Vec3(0.2, 1, 0.3).normalized()).toRotationMatrix();
    robot.sensor.p_BS = Vec3(0.001, -0.002, -0.015);
    robot.sensor.tare_S.force = Vec3(0.01, -0.02, 0.03);
    return robot;
}

Configuration configurationAt(double t) {
    Configuration q = Configuration::home(2);
    q.alpha[0] = q.alpha[1] = t < 1.0 ? 0.3 : 0.9;  // one change of configuration, at 1 s
    q.beta[0] = -0.01;
    return q;
}

/// The session's base wrench at t (B): the weight of the robot plus a tip force that moves.
Wrench loadAt(double t, const Wrench& weight) {
    const Vec3 tip(0.02, 0.0, 0.28);
    const Vec3 F(0.04 * std::sin(2 * std::numbers::pi * 1.5 * t), 0.02 * std::cos(2 * std::numbers::pi * 0.7 * t),
                 -0.15);
    return Wrench{weight.force + F, weight.moment + tip.cross(F)};
}

struct Recorded {
    std::string dir;
    std::size_t samples = 0;
    std::size_t ok = 0;
};

/// Records `duration` s at kRate through a SamplePipeline with the session's settings (the
/// live estimate into estimates.csv), a tare at kTareT, a saturated sample every 997, and an
/// outlier spike at 3.1 s.
Recorded record(const std::string& dir, const Robot& robot, double duration = kDuration, bool withConfig = true) {
    SessionInfo info;
    info.ctrsenseVersion = "test";
    info.startUtc = utcNow();
    info.startSteadyNs = kStartNs;
    info.robot = robot;
    info.rigName = "test";
    info.estimator.sampleRateHz = kRate;
    SessionWriter::Options wo;
    wo.estimates = true;
    SessionWriter w(dir, info, wo);
    SamplePipelineOptions po = pipelineOptionsOf(info.estimator);
    po.calibrate = true;
    SamplePipeline live(robot, po);
    Wrench weight;
    if (!live.ownWeight(configurationAt(0), weight)) qFatal("weight");

    Recorded r;
    r.dir = dir;
    const auto n = static_cast<std::int64_t>(duration * kRate);
    const auto stepNs = static_cast<std::int64_t>(1e9 / kRate);
    Configuration last = configurationAt(0);
    if (withConfig) w.appendConfiguration(kStartNs, 0, last, nullptr);
    bool tared = false;
    const Wrench tare_B{Vec3(0.003, -0.001, 0.002), Vec3(1e-4, 2e-4, -1e-4)};
    for (std::int64_t i = 0; i < n; ++i) {
        const std::int64_t ns = kStartNs + i * stepNs;
        const double t = w.sessionTime(ns);
        const Configuration q = configurationAt(t);
        if (withConfig && (q.alpha != last.alpha || q.beta != last.beta)) {
            w.appendConfiguration(ns, 1, q, nullptr);
            last = q;
        }
        if (!tared && t >= kTareT) {
            // The operator's tare, as the live pipeline records it: computed on the previous
            // sample (stamped with its time, session.h RecordedTare), applied from this one on.
            live.setTare(tare_B);
            w.appendEvent(ns - stepNs, "tare", "estimator", "tare applied", &tare_B);
            tared = true;
        }
        WrenchSample s;
        s.sequence = i;
        s.t = t;
        s.hostNs = ns;
        Wrench w_B = loadAt(t, weight);
        if (i == static_cast<std::int64_t>(3.1 * kRate)) w_B.force.x() += 5.0;  // a spike: the gate's
        s.raw_S = robot.sensor.tareOffset_S(w_B);
        s.raw_S.force += robot.sensor.tare_S.force;
        s.raw_S.moment += robot.sensor.tare_S.moment;
        s.flags = i % 997 == 500 ? SampleFlag::Saturated : 0u;
        w.appendWrench(s);
        const PipelineSample& p = live.process(s.raw_S, q, s.flags);
        w.appendEstimate(ns, p.ok() ? live.workspace().backbone.tip_B() : Pose{}, p.status);
        ++r.samples;
        if (p.ok()) ++r.ok;
    }
    if (!w.close()) qFatal("%s", w.error().c_str());
    return r;
}

/// Every row of an indexed stream (cells, row-major).
std::vector<double> readAll(const std::string& path, std::size_t& columns) {
    StreamReader r(path);
    if (!r.indexComplete()) r.extendIndex({}, false);
    columns = r.columns();
    std::vector<double> cells;
    for (std::size_t b = 0; b < r.blockCount(); ++b) r.readBlock(b, cells);
    return cells;
}

bool sameCell(double a, double b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

}  // namespace

class TestReestimate : public QObject {
    Q_OBJECT

private slots:
    void initTestCase();
    void settingsAreTheSessions();
    void reproducesTheRecordedEstimates();
    void threadsGiveIdenticalBytes_data();
    void threadsGiveIdenticalBytes();
    void rangeIsWarmAndProgressReachesTotal();
    void cancelLeavesNoFile();
    void backbonesAreSingleEstimates();
    void zeroPhaseHasNoLag();
    void badInput();

private:
    QTemporaryDir m_tmp;
    Recorded m_session;
};

void TestReestimate::initTestCase() {
    QVERIFY(m_tmp.isValid());
    m_session = record(m_tmp.filePath("s").toStdString(), calibratedRobot());
    QCOMPARE(m_session.samples, std::size_t{8000});
    QVERIFY(m_session.ok > 7900);  // valid loads: the few refusals are the planted ones
}

void TestReestimate::settingsAreTheSessions() {
    Session s(m_session.dir);
    const ReestimateSettings r = settingsOf(s);
    QCOMPARE(static_cast<int>(r.pipeline.model), static_cast<int>(EstimatorModel::Algorithm1));
    QCOMPARE(static_cast<int>(r.pipeline.estimator.scheme), static_cast<int>(Scheme::Midpoint2));
    QCOMPARE(r.pipeline.estimator.linksPerSegment, 50);
    QVERIFY(r.pipeline.filter.on);
    QCOMPARE(r.pipeline.filter.order, 5);
    QCOMPARE(r.pipeline.filter.cutoffHz, 30.0);
    QVERIFY(r.pipeline.calibrate);
    QVERIFY(r.recordedTares);
    QCOMPARE(static_cast<int>(r.filterMode), static_cast<int>(FilterMode::Causal));

    EstimatorDescription d;
    d.model = "both";
    QCOMPARE(static_cast<int>(pipelineOptionsOf(d).model), static_cast<int>(EstimatorModel::Both));
    d.model = "kalman";
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument, pipelineOptionsOf(d));
    d.model = "cosserat";
    d.scheme = "euler";
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument, pipelineOptionsOf(d));
}

void TestReestimate::reproducesTheRecordedEstimates() {
    Session s(m_session.dir);
    const std::string out = m_tmp.filePath("own.csv").toStdString();
    const ReestimateSummary sum = writeEstimates(s, settingsOf(s), out);
    QCOMPARE(sum.samples, m_session.samples);
    QCOMPARE(static_cast<std::size_t>(sum.counts[EstimateStatus::Ok]), m_session.ok);
    QCOMPARE(sum.counts[EstimateStatus::Saturated], std::int64_t{8});  // i % 997 == 500
    QCOMPARE(sum.counts[EstimateStatus::Outlier], std::int64_t{1});
    QVERIFY(!sum.cancelled);

    std::size_t cr = 0, cl = 0;
    const std::vector<double> mine = readAll(out, cr);
    const std::vector<double> live = readAll(m_session.dir + "/estimates.csv", cl);
    QCOMPARE(cr, std::size_t{20});
    QCOMPARE(cl, std::size_t{14});
    QCOMPARE(mine.size() / cr, live.size() / cl);
    for (std::size_t i = 0; i < live.size() / cl; ++i)
        for (std::size_t c = 0; c < cl; ++c)
            if (!sameCell(mine[i * cr + c], live[i * cl + c]))
                QFAIL(qPrintable(QString("row %1 column %2: %3 re-estimated, %4 live")
                                     .arg(i)
                                     .arg(c)
                                     .arg(mine[i * cr + c], 0, 'g', 17)
                                     .arg(live[i * cl + c], 0, 'g', 17)));

    // Without the recorded tare the second half differs (the test can fail).
    ReestimateSettings noTare = settingsOf(s);
    noTare.recordedTares = false;
    const std::string out2 = m_tmp.filePath("notare.csv").toStdString();
    writeEstimates(s, noTare, out2);
    const std::vector<double> untared = readAll(out2, cr);
    const std::size_t late = static_cast<std::size_t>(3.0 * kRate);
    QVERIFY(std::abs(untared[late * cr + 1] - live[late * cl + 1]) > 1e-6);
    QCOMPARE(untared[100 * cr + 1], live[100 * cl + 1]);  // before the tare: the same
}

void TestReestimate::threadsGiveIdenticalBytes_data() {
    QTest::addColumn<int>("mode");  // 0 causal estimates, 1 zero-phase estimates, 2 backbones
    QTest::newRow("causal") << 0;
    QTest::newRow("zero-phase") << 1;
    QTest::newRow("backbones") << 2;
}

void TestReestimate::threadsGiveIdenticalBytes() {
    QFETCH(int, mode);
    Session s(m_session.dir);
    ReestimateSettings st = settingsOf(s);
    if (mode == 1) st.filterMode = FilterMode::ZeroPhase;
    if (mode == 2) {
        st.fromT = 1.9;  // a backbone file is large: 0.3 s of it, across the tare
        st.toT = 2.2;
    }
    std::string first, firstIndex;
    for (const int threads : {1, 2, 3, 7}) {
        st.threads = threads;
        const std::string out = m_tmp.filePath(QString("t%1-%2.csv").arg(mode).arg(threads)).toStdString();
        const ReestimateSummary sum = mode == 2 ? writeBackbones(s, st, out) : writeEstimates(s, st, out);
        QCOMPARE(sum.threads, threads);
        const std::string bytes = slurp(out);
        QVERIFY(bytes.size() > 10000);
        if (threads == 1) {
            first = bytes;
            if (mode != 2) firstIndex = slurp(out + ".index");
            continue;
        }
        QVERIFY2(bytes == first, qPrintable(QString("%1 threads differ from 1").arg(threads)));
        if (mode != 2) QVERIFY(slurp(out + ".index") == firstIndex);
    }
}

void TestReestimate::rangeIsWarmAndProgressReachesTotal() {
    Session s(m_session.dir);
    ReestimateSettings st = settingsOf(s);
    const std::string full = m_tmp.filePath("full.csv").toStdString();
    writeEstimates(s, st, full);
    st.fromT = 1.23456;  // inside a block
    st.toT = 2.5;
    st.threads = 2;
    std::size_t lastDone = 0, lastTotal = 0, calls = 0;
    bool ordered = true;
    RunControl control;
    control.progress = [&](std::size_t done, std::size_t total) {
        ordered = ordered && done > lastDone && (lastTotal == 0 || total == lastTotal);
        lastDone = done;
        lastTotal = total;
        ++calls;
    };
    const std::string part = m_tmp.filePath("part.csv").toStdString();
    const ReestimateSummary sum = writeEstimates(s, st, part, control);
    // Samples every 1/2000 s: the range holds samples 2470 (1.235 s) .. 5000 (2.5 s).
    QCOMPARE(sum.samples, std::size_t{5000 - 2470 + 1});
    QVERIFY(ordered);
    QVERIFY(calls >= 2);
    QCOMPARE(lastDone, sum.samples);
    QCOMPARE(lastTotal, sum.samples);

    // Warm at fromT: each row equals the full run's row of the same sample, bit for bit.
    std::size_t cf = 0, cp = 0;
    const std::vector<double> a = readAll(full, cf), b = readAll(part, cp);
    QCOMPARE(b.size() / cp, sum.samples);
    QVERIFY(b[0] >= st.fromT && b[(sum.samples - 1) * cp] <= st.toT);
    for (std::size_t i = 0; i < sum.samples; ++i)
        for (std::size_t c = 0; c < cf; ++c) QVERIFY(sameCell(b[i * cp + c], a[(2470 + i) * cf + c]));
}

void TestReestimate::cancelLeavesNoFile() {
    Session s(m_session.dir);
    ReestimateSettings st = settingsOf(s);
    st.threads = 2;
    std::atomic<bool> cancel{false};
    RunControl control;
    control.cancel = &cancel;
    control.progress = [&](std::size_t, std::size_t) { cancel = true; };
    const std::string out = m_tmp.filePath("cancelled.csv").toStdString();
    const ReestimateSummary sum = writeEstimates(s, st, out, control);
    QVERIFY(sum.cancelled);
    QVERIFY(sum.samples < m_session.samples);
    QVERIFY(!fs::exists(out));
    QVERIFY(!fs::exists(out + ".index"));
    QVERIFY(!fs::exists(out + ".partial"));
    QVERIFY(!fs::exists(out + ".partial.index"));
    // The cancelled run's file is an error to open, naming it.
    try {
        EstimateSet set(s, out, st);
        QFAIL("opened a cancelled run's file");
    } catch (const SessionError& e) {
        QVERIFY2(std::string(e.what()).find("cancelled.csv") != std::string::npos, e.what());
    }
    cancel = false;
    control.progress = {};
    const std::string back = m_tmp.filePath("back.csv").toStdString();
    QVERIFY(!writeBackbones(s, st, back, RunControl{{}, &cancel}).cancelled);
    cancel = true;
    QVERIFY(writeBackbones(s, st, back + "2", control).cancelled);
    QVERIFY(!fs::exists(back + "2"));
}

void TestReestimate::backbonesAreSingleEstimates() {
    Session s(m_session.dir);
    ReestimateSettings st = settingsOf(s);
    st.fromT = 0.5;
    st.toT = 0.55;  // 101 samples, all ok, one configuration
    const std::string est = m_tmp.filePath("bb-est.csv").toStdString();
    const std::string bb = m_tmp.filePath("bb.csv").toStdString();
    const ReestimateSummary se = writeEstimates(s, st, est);
    const ReestimateSummary sb = writeBackbones(s, st, bb);
    QCOMPARE(se.samples, std::size_t{101});
    QCOMPARE(sb.samples, std::size_t{101});
    QCOMPARE(se.counts[EstimateStatus::Ok], std::int64_t{101});

    const Robot robot = calibratedRobot();
    EstimatorWorkspace ws(robot, st.pipeline.estimator);
    QVERIFY(estimate(robot, configurationAt(0.5), Wrench{}, ws).ok());
    const int joints = ws.backbone.count;
    QVERIFY(joints > 100);

    std::ifstream in(bb);
    std::string line;
    std::getline(in, line);
    QCOMPARE(line, std::string("t,joint,s,x,y,z"));
    std::vector<std::vector<double>> rows;
    while (std::getline(in, line)) {
        std::vector<double> r;
        std::stringstream ls(line);
        std::string cell;
        while (std::getline(ls, cell, ',')) r.push_back(std::stod(cell));
        QCOMPARE(r.size(), std::size_t{6});
        rows.push_back(r);
    }
    QCOMPARE(rows.size(), std::size_t{101} * static_cast<std::size_t>(joints));

    // Sample 37: a single estimate at its (q, filtered wrench) from the estimate set.
    std::size_t cols = 0;
    const std::vector<double> e = readAll(est, cols);
    const std::size_t k = 37;
    const double* row = e.data() + k * cols;
    const Wrench w_B{Vec3(row[14], row[15], row[16]), Vec3(row[17], row[18], row[19])};
    QVERIFY(estimate(robot, configurationAt(row[0]), w_B, ws).ok());
    for (int j = 0; j < joints; ++j) {
        const std::vector<double>& r = rows[k * static_cast<std::size_t>(joints) + static_cast<std::size_t>(j)];
        QCOMPARE(r[0], row[0]);
        QCOMPARE(static_cast<int>(r[1]), j);
        QCOMPARE(r[2], ws.backbone.s[static_cast<std::size_t>(j)]);
        for (int c = 0; c < 3; ++c) QCOMPARE(r[3 + static_cast<std::size_t>(c)], ws.backbone.p_B[static_cast<std::size_t>(j)][c]);
    }
    QCOMPARE(row[1], ws.backbone.tip_B().p.x());

    // The estimate set opened for random access gives the same backbone, from the row at or
    // before the time asked.
    EstimateSet set(s, est, st);
    Backbone b;
    EstimateStatus status = EstimateStatus::Stale;
    double sampleT = 0;
    QVERIFY(set.backboneAt(row[0] + 0.4 / kRate, b, status, sampleT));
    QCOMPARE(sampleT, row[0]);
    QCOMPARE(static_cast<int>(status), static_cast<int>(EstimateStatus::Ok));
    QCOMPARE(b.count, joints);
    QCOMPARE(b.tip_B().p, ws.backbone.tip_B().p);
    QVERIFY(!set.backboneAt(0.1, b, status, sampleT));  // before the set's first row
}

void TestReestimate::zeroPhaseHasNoLag() {
    // A sinusoid inside the passband (12 Hz; 5th order, 30 Hz) on fx, nothing else moving,
    // identity calibration: the filtered column ffx is the filter's output.
    const QString dir = m_tmp.filePath("sine");
    Robot robot = test::paperTwoTubeRobot();
    SessionInfo info;
    info.ctrsenseVersion = "test";
    info.startSteadyNs = kStartNs;
    info.robot = robot;
    info.estimator.sampleRateHz = kRate;
    constexpr double f = 12.0, A = 0.05, offset = -0.1;
    const double omega = 2 * std::numbers::pi * f;
    {
        SessionWriter w(dir.toStdString(), info, {});
        w.appendConfiguration(kStartNs, 0, Configuration::home(2), nullptr);
        for (std::int64_t i = 0; i < static_cast<std::int64_t>(kDuration * kRate); ++i) {
            WrenchSample s;
            s.sequence = i;
            s.hostNs = kStartNs + i * static_cast<std::int64_t>(1e9 / kRate);
            s.t = w.sessionTime(s.hostNs);
            s.raw_S.force = Vec3(offset + A * std::sin(omega * s.t), 0, -0.2);
            w.appendWrench(s);
        }
        QVERIFY(w.close());
    }
    Session s(dir.toStdString());
    ReestimateSettings st = settingsOf(s);
    st.fromT = 1.0;
    st.toT = 3.0;
    const std::string causal = m_tmp.filePath("sine-causal.csv").toStdString();
    const std::string zero = m_tmp.filePath("sine-zero.csv").toStdString();
    writeEstimates(s, st, causal);
    st.filterMode = FilterMode::ZeroPhase;
    writeEstimates(s, st, zero);

    const ButterworthDesign design(5, 30.0, kRate);
    const std::complex<double> H = design.response(f);
    std::size_t cc = 0, cz = 0;
    const std::vector<double> c = readAll(causal, cc), z = readAll(zero, cz);
    QCOMPARE(c.size() / cc, std::size_t{4001});
    QCOMPARE(z.size() / cz, std::size_t{4001});
    double zeroErr = 0, causalErr = 0, zeroVsCausalLag = 0;
    for (std::size_t i = 0; i < z.size() / cz; ++i) {
        const double t = z[i * cz];
        // Zero phase: amplitude |H|^2, phase 0.
        zeroErr = std::max(zeroErr, std::abs(z[i * cz + 14] - (offset + A * std::norm(H) * std::sin(omega * t))));
        // Causal: amplitude |H|, phase arg H (a lag).
        causalErr = std::max(causalErr,
                             std::abs(c[i * cc + 14] - (offset + A * std::abs(H) * std::sin(omega * t + std::arg(H)))));
        zeroVsCausalLag = std::max(zeroVsCausalLag, std::abs(c[i * cc + 14] - z[i * cz + 14]));
    }
    qInfo("12 Hz: |H|^2 = %.9f, arg H = %.4f rad (%.2f ms); max error zero-phase %.2e N, causal %.2e N",
          std::norm(H), std::arg(H), -std::arg(H) / omega * 1e3, zeroErr, causalErr);
    // The steady state of each, to 1e-9 of the amplitude (the start transient, 1 s back, and
    // the backward pass's, 1 s ahead, have long decayed).
    QVERIFY2(zeroErr < 1e-9 * (std::abs(offset) + A), qPrintable(QString::number(zeroErr)));
    QVERIFY2(causalErr < 1e-9 * A, qPrintable(QString::number(causalErr)));
    QVERIFY(std::arg(H) < -0.1);         // the causal lag is real ...
    QVERIFY(zeroVsCausalLag > 0.1 * A);  // ... and visible in the same data
    // |H|^2 is told apart from |H| (a single pass) by far more than the tolerance.
    QVERIFY(A * (std::abs(H) - std::norm(H)) > 1e4 * 1e-9 * A);

    // Chunked backward passes with their overlap equal one pass over the whole record (core's
    // filtfilt, on the calibrated fx) to 1e-9 relative away from the record's ends.
    std::size_t cw = 0;
    const std::vector<double> raw = readAll(dir.toStdString() + "/wrench.csv", cw);
    std::vector<double> fx(raw.size() / cw);
    for (std::size_t i = 0; i < fx.size(); ++i) fx[i] = raw[i * cw + 1] - robot.sensor.tare_S.force.x();
    const std::vector<double> whole = filtfilt(design, fx);
    double chunkErr = 0;
    for (std::size_t i = 0; i < z.size() / cz; ++i)
        chunkErr = std::max(chunkErr, std::abs(z[i * cz + 14] - whole[2000 + i]));
    qInfo("overlap %zu samples; chunked vs whole-record filtfilt: %.2e N", design.settlingSamples(1e-9), chunkErr);
    QVERIFY2(chunkErr < 1e-9 * (std::abs(offset) + A), qPrintable(QString::number(chunkErr)));
}

void TestReestimate::badInput() {
    // No config.csv.
    const std::string dir = m_tmp.filePath("noconfig").toStdString();
    record(dir, calibratedRobot(), 0.2, false);
    fs::remove(dir + "/config.csv");
    fs::remove(dir + "/config.csv.index");
    {
        Session s(dir);
        try {
            writeEstimates(s, settingsOf(s), dir + "/x.csv");
            QFAIL("no error");
        } catch (const SessionError& e) {
            QVERIFY2(std::string(e.what()).find("config.csv: missing") != std::string::npos, e.what());
        }
        QVERIFY(!fs::exists(dir + "/x.csv"));
    }
    // A range with no sample, and an empty range.
    Session s(m_session.dir);
    ReestimateSettings st = settingsOf(s);
    st.fromT = 10;
    st.toT = 11;
    try {
        writeEstimates(s, st, m_tmp.filePath("none.csv").toStdString());
        QFAIL("no error");
    } catch (const SessionError& e) {
        const std::string what = e.what();
        QVERIFY2(what.find("wrench.csv: no wrench sample in [10, 11] s") != std::string::npos, e.what());
    }
    QVERIFY(!fs::exists(m_tmp.filePath("none.csv").toStdString()));
    st.fromT = 2;
    st.toT = 1;
    QVERIFY_THROWS_EXCEPTION(SessionError, writeBackbones(s, st, m_tmp.filePath("none.csv").toStdString()));
    // A filter the session's rate cannot have.
    st = settingsOf(s);
    st.pipeline.filter.cutoffHz = 1500;  // above kRate / 2
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument, writeEstimates(s, st, m_tmp.filePath("none.csv").toStdString()));
    // An estimate set that is not one.
    QVERIFY_THROWS_EXCEPTION(SessionError, EstimateSet(s, m_session.dir + "/estimates.csv", settingsOf(s)));
}

QTEST_GUILESS_MAIN(TestReestimate)
#include "tst_reestimate.moc"
