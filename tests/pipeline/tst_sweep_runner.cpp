// Issue 11 (part 2): the sweep engine (app/pipeline/sweep_runner.h) on the simulated sensor and
// the fake drive: the order of the holds, each hold's average against the recorded session
// (an independent route: wrench.csv's raw rows calibrated here), the configuration reached,
// pause / resume / abort, a plan refused before any move, a drive error that aborts.
#include <QtTest>
#include "qtest_ctr.h"  // QCOMPARE on ctrsense enums prints names (the toString trap)

#include <QDir>
#include <QTemporaryDir>

#include <cmath>
#include <memory>

#include "ctr/csv.h"
#include "ctr/devices/fake_drive_device.h"
#include "ctr/devices/simulator_device.h"
#include "ctr/session.h"
#include "ctr/sweep_plan.h"
#include "estimator_worker.h"
#include "sweep_runner.h"
#include "sweep_bench.h"
#include "test_robots.h"

using namespace ctr;
using pipeline::SweepRunner;

namespace {

/// The sweep tests' rig (sweep_bench.h) and the runner's set-up over it.
struct Bench : test::SweepBench {
    explicit Bench(const QString& driveQuery = {}, double alphaLimit = 3.0, double speedRadS = 3.0)
        : SweepBench({driveQuery, alphaLimit, 3.0, true, speedRadS, true}) {}
    SweepRunner::Setup setup(const QString& dir) const {
        SweepRunner::Setup u;
        u.worker = worker.get();
        u.drive = drive.get();
        u.follower = sim.get();
        u.robot = robot;
        u.dir = dir;
        u.info.robot = robot;
        u.info.rigName = "test bench";
        u.windowGraceS = 1.0;
        return u;
    }
};

SweepPlan gridPlan(double range, double step, double settle, double average) {
    const std::string r = std::to_string(range), st = std::to_string(step);
    return parseSweepPlan(R"({"tubes": 2, "settle_s": )" + std::to_string(settle) +
                          R"(, "average_s": )" + std::to_string(average) +
                          R"(, "grid": [{"dof": "alpha_1", "from": -)" + r + R"(, "to": )" + r +
                          R"(, "step": )" + st + R"(}, {"dof": "alpha_2", "from": -)" + r +
                          R"(, "to": )" + r + R"(, "step": )" + st + R"(}]})",
                          "test plan");
}

std::string dirOf(const QTemporaryDir& tmp, const char* name) {
    return QDir(tmp.path()).filePath(name).toStdString();
}

}  // namespace

class TestSweepRunner : public QObject {
    Q_OBJECT
private slots:
    void gridVisitsEachEntryInOrderAndAveragesTheRecordedRows();
    void pauseFinishesTheHoldThenStopsAndResumeGoesOn();
    void pauseWhileMovingHoldsTheDrive();
    void abortStopsTheDriveAndKeepsAValidSession();
    void planOutsideTheLimitsIsRefusedBeforeAnyMove_data();
    void planOutsideTheLimitsIsRefusedBeforeAnyMove();
    void driveErrorAbortsWithTheReason_data();
    void driveErrorAbortsWithTheReason();
    void durationEstimate();
};

void TestSweepRunner::gridVisitsEachEntryInOrderAndAveragesTheRecordedRows() {
    Bench b;
    QVERIFY(b.start());
    QTRY_VERIFY(b.drive->state() == devices::DeviceState::Running);
    QTemporaryDir tmp;
    const std::string dir = dirOf(tmp, "sweep");
    const SweepPlan plan = gridPlan(0.2, 0.2, 0.05, 0.1);
    QCOMPARE(plan.holdCount(), std::size_t{9});
    SweepRunner runner(plan, b.setup(QString::fromStdString(dir)));
    QSignalSpy finished(&runner, &SweepRunner::finished);
    QSignalSpy progress(&runner, &SweepRunner::progress);
    QString why;
    QVERIFY2(runner.start(&why), qPrintable(why));
    QVERIFY(finished.wait(20000));
    QCOMPARE(finished.at(0).at(0).toBool(), false);
    QCOMPARE(static_cast<int>(runner.state()), static_cast<int>(SweepRunner::State::Finished));
    QCOMPARE(runner.holdsDone(), 9);
    QCOMPARE(progress.count(), 9);

    // Serpentine: alpha_1 slowest, alpha_2 forward, backward, forward.
    const double a1[9] = {-0.2, -0.2, -0.2, 0, 0, 0, 0.2, 0.2, 0.2};
    const double a2[9] = {-0.2, 0, 0.2, 0.2, 0, -0.2, -0.2, 0, 0.2};
    const auto& holds = runner.holds();
    for (int k = 0; k < 9; ++k) {
        QCOMPARE(holds[static_cast<std::size_t>(k)].entry, k);
        QCOMPARE(holds[static_cast<std::size_t>(k)].target.alpha[0], a1[k]);
        QCOMPARE(holds[static_cast<std::size_t>(k)].target.alpha[1], a2[k]);
    }

    // holds.csv: one row per hold, the numbers as held in memory (shortest exact text).
    const CsvTable h = readCsvFile(dir + "/holds.csv");
    QCOMPARE(h.header, pipeline::holdsHeader(2));
    QCOMPARE(h.rows.size(), std::size_t{9});
    const session::SessionInfo info = session::readSessionJson(dir);
    const CsvTable w = readCsvFile(dir + "/wrench.csv");
    const CsvTable c = readCsvFile(dir + "/config.csv");
    double maxDiff = 0, maxConfigErr = 0;
    std::size_t configRows = 0;
    for (std::size_t k = 0; k < 9; ++k) {
        const pipeline::SweepHold& hold = holds[k];
        const std::vector<double>& row = h.rows[k];
        QCOMPARE(row[0], hold.tStartS);
        QCOMPARE(row[1], hold.tEndS);
        QCOMPARE(row[static_cast<std::size_t>(h.column("cmd_alpha_2"))], a2[k]);
        QCOMPARE(row[static_cast<std::size_t>(h.column("alpha_1"))], a1[k]);  // the drive's report
        QCOMPARE(row[static_cast<std::size_t>(h.column("samples"))], double(hold.samples));
        QCOMPARE(row[static_cast<std::size_t>(h.column("refused"))], 0.0);
        QCOMPARE(row[static_cast<std::size_t>(h.column("skipped"))], 0.0);
        // 0.1 s at 1 kHz: about 100 samples.
        QVERIFY2(hold.samples >= 90 && hold.samples <= 110, qPrintable(QString::number(hold.samples)));
        // The independent route: the raw sensor rows of wrench.csv in [t_start, t_end], put
        // into the base frame by the robot's calibration (no tare was taken), averaged here.
        Vec6 sum = Vec6::Zero();
        int n = 0;
        for (const auto& r : w.rows) {
            if (r[0] < hold.tStartS || r[0] > hold.tEndS) continue;
            const Wrench raw{Vec3(r[1], r[2], r[3]), Vec3(r[4], r[5], r[6])};
            sum += info.robot.sensor.toBase(raw).toVec6();
            ++n;
        }
        QCOMPARE(n, hold.samples);
        const Vec6 mean = sum / n;
        maxDiff = std::max(maxDiff, (mean - hold.mean_B.toVec6()).cwiseAbs().maxCoeff());
        // The std is the spread of the same rows (sample std; the simulator's noise).
        Vec6 m2 = Vec6::Zero();
        for (const auto& r : w.rows) {
            if (r[0] < hold.tStartS || r[0] > hold.tEndS) continue;
            const Wrench raw{Vec3(r[1], r[2], r[3]), Vec3(r[4], r[5], r[6])};
            m2 += (info.robot.sensor.toBase(raw).toVec6() - mean).cwiseAbs2();
        }
        const Vec6 sd = (m2 / (n - 1)).cwiseSqrt();
        QVERIFY2((sd - hold.std_B.toVec6()).cwiseAbs().maxCoeff() < 1e-12, "std");
        QVERIFY(hold.std_B.force.x() > 0);
        // The recorded configuration in the window is the target.
        for (const auto& r : c.rows) {
            if (r[0] < hold.tStartS || r[0] > hold.tEndS) continue;
            ++configRows;
            maxConfigErr = std::max({maxConfigErr, std::abs(r[1] - a1[k]), std::abs(r[3] - a2[k]),
                                     std::abs(r[2]), std::abs(r[4])});
            QCOMPARE(r[static_cast<std::size_t>(c.column("cmd_alpha_2"))], a2[k]);
        }
    }
    qInfo("9 holds: largest |hold mean - mean of the recorded rows| %.3g (N or N·m); %zu config "
          "rows in the windows, largest |q - target| %.3g",
          maxDiff, configRows, maxConfigErr);
    QVERIFY(maxDiff <= 1e-12);
    QVERIFY(configRows >= 9 * 15);  // the drive reports at 200 Hz: ~20 per 0.1 s window
    QVERIFY(maxConfigErr <= 1e-12);
    // The simulator followed the drive: the wrench of the far corners differs far beyond noise.
    const double dm = (holds[0].mean_B.moment - holds[8].mean_B.moment).norm();
    QVERIFY2(dm > 20 * holds[0].std_B.moment.norm() / std::sqrt(holds[0].samples), qPrintable(QString::number(dm)));
    // The session is valid and says what happened.
    session::Session s(dir);
    bool finishedEvent = false;
    for (const session::SessionEvent& e : s.readEvents())
        finishedEvent |= e.source == "sweep" && e.message.find("sweep finished: 9 holds") == 0;
    QVERIFY(finishedEvent);
}

void TestSweepRunner::pauseFinishesTheHoldThenStopsAndResumeGoesOn() {
    Bench b;
    QVERIFY(b.start());
    QTRY_VERIFY(b.drive->state() == devices::DeviceState::Running);
    QTemporaryDir tmp;
    SweepRunner runner(gridPlan(0.2, 0.2, 0.05, 0.2), b.setup(QString::fromStdString(dirOf(tmp, "s"))));
    QVERIFY(runner.start());
    QTRY_VERIFY_WITH_TIMEOUT(runner.holdsDone() >= 1 && runner.state() == SweepRunner::State::Settling, 10000);
    const int during = runner.holdsDone();
    runner.pause();
    QVERIFY(runner.pauseRequested());
    // The hold in progress is finished, then nothing moves.
    QTRY_VERIFY_WITH_TIMEOUT(runner.state() == SweepRunner::State::Paused, 5000);
    QCOMPARE(runner.holdsDone(), during + 1);
    QTest::qWait(400);
    QCOMPARE(runner.holdsDone(), during + 1);
    QCOMPARE(static_cast<int>(b.drive->motionState()), static_cast<int>(devices::MotionState::Idle));
    QCOMPARE(b.drive->activeSetpoint(), devices::SetpointId{0});
    runner.resume();
    QSignalSpy finished(&runner, &SweepRunner::finished);
    QVERIFY(finished.wait(20000));
    QCOMPARE(finished.at(0).at(0).toBool(), false);
    QCOMPARE(runner.holdsDone(), 9);
    // Still in order after the pause.
    for (int k = 0; k < 9; ++k) QCOMPARE(runner.holds()[static_cast<std::size_t>(k)].entry, k);
}

void TestSweepRunner::pauseWhileMovingHoldsTheDrive() {
    Bench b({}, 3.0, 0.4);  // 0.2 rad at 0.4 rad/s: half a second per move
    QVERIFY(b.start());
    QTRY_VERIFY(b.drive->state() == devices::DeviceState::Running);
    QTemporaryDir tmp;
    SweepRunner runner(gridPlan(0.2, 0.2, 0.02, 0.05), b.setup(QString::fromStdString(dirOf(tmp, "s"))));
    QVERIFY(runner.start());
    // The first move (from home to -0.2, -0.2) takes 0.5 s.
    QTest::qWait(150);
    QCOMPARE(static_cast<int>(runner.state()), static_cast<int>(SweepRunner::State::Moving));
    runner.pause();
    QCOMPARE(static_cast<int>(runner.state()), static_cast<int>(SweepRunner::State::Paused));
    QTRY_VERIFY(b.drive->motionState() == devices::MotionState::Holding);
    const double heldAt = b.drive->actualConfiguration()->q.alpha[0];
    QTest::qWait(300);
    QCOMPARE(b.drive->actualConfiguration()->q.alpha[0], heldAt);
    QVERIFY(heldAt > -0.2 && heldAt < 0);
    QCOMPARE(runner.holdsDone(), 0);
    runner.resume();
    QTRY_VERIFY_WITH_TIMEOUT(runner.holdsDone() >= 1, 5000);
    QCOMPARE(runner.holds()[0].actual.alpha[0], -0.2);
    runner.abort();
}

void TestSweepRunner::abortStopsTheDriveAndKeepsAValidSession() {
    Bench b({}, 3.0, 0.4);
    QVERIFY(b.start());
    QTRY_VERIFY(b.drive->state() == devices::DeviceState::Running);
    QTemporaryDir tmp;
    const std::string dir = dirOf(tmp, "s");
    SweepRunner runner(gridPlan(0.2, 0.2, 0.02, 0.05), b.setup(QString::fromStdString(dir)));
    QSignalSpy finished(&runner, &SweepRunner::finished);
    QVERIFY(runner.start());
    QTRY_VERIFY_WITH_TIMEOUT(runner.holdsDone() >= 1 && runner.state() == SweepRunner::State::Moving, 10000);
    QTest::qWait(100);  // mid-move
    QCOMPARE(static_cast<int>(b.drive->motionState()), static_cast<int>(devices::MotionState::Moving));
    runner.abort();
    QCOMPARE(finished.count(), 1);
    QCOMPARE(finished.at(0).at(0).toBool(), true);
    QCOMPARE(finished.at(0).at(1).toString(), QString("aborted by the user"));
    QCOMPARE(static_cast<int>(runner.state()), static_cast<int>(SweepRunner::State::Aborted));
    // Stopped now: within one period of the drive (5 ms), not at the target.
    QTRY_VERIFY_WITH_TIMEOUT(b.drive->motionState() == devices::MotionState::Idle, 200);
    const double stoppedAt = b.drive->actualConfiguration()->q.alpha[1];
    QTest::qWait(200);
    QCOMPARE(b.drive->actualConfiguration()->q.alpha[1], stoppedAt);
    QVERIFY2(stoppedAt > -0.2 + 1e-6 && stoppedAt < -1e-6, qPrintable(QString::number(stoppedAt)));
    // Everything recorded stays: the holds done, a session that opens, the reason in events.csv.
    const int done = runner.holdsDone();
    QCOMPARE(readCsvFile(dir + "/holds.csv").rows.size(), static_cast<std::size_t>(done));
    session::Session s(dir);
    QVERIFY(s.wrench().fileBytes() > 0);
    bool reason = false;
    for (const session::SessionEvent& e : s.readEvents())
        reason |= e.kind == "error" && e.message.find("aborted by the user") != std::string::npos;
    QVERIFY(reason);
    QVERIFY(!runner.recordStatus().failed);
}

void TestSweepRunner::planOutsideTheLimitsIsRefusedBeforeAnyMove_data() {
    QTest::addColumn<QString>("driveQuery");
    QTest::addColumn<QString>("plan");
    QTest::addColumn<QString>("expected");
    const QString grid = R"({"tubes": 2, "settle_s": 0, "average_s": 0.1, "grid": [
        {"dof": "alpha_1", "from": -0.2, "to": 0.2, "step": 0.2},
        {"dof": "alpha_2", "from": -1, "to": 1, "step": 1}]})";
    // The rig allows alpha in [-0.5, 0.5] rad: entry 0 has alpha_2 = -1.
    QTest::newRow("drive limits") << QString() << grid
                                  << "entry 0 (alpha_1 = -0.2 rad, beta_1 = 0 m, alpha_2 = -1 rad, "
                                     "beta_2 = 0 m): alpha_2: -1 rad is outside the rig's drive "
                                     "limits -0.5..0.5 rad";
    // beta_1 > beta_2: the inner tube starts in front of its outer tube (entry 1).
    QTest::newRow("robot rules")
        << QString()
        << R"({"tubes": 2, "settle_s": 0, "average_s": 0.1,
               "configurations": [[0, -0.01, 0, -0.01], [0, 0, 0, -0.05]]})"
        << "entry 1 (alpha_1 = 0 rad, beta_1 = 0 m, alpha_2 = 0 rad, beta_2 = -0.05 m): ";
    QTest::newRow("unmapped DOF")
        << "dofs=alpha_1,alpha_2"
        << R"({"tubes": 2, "settle_s": 0, "average_s": 0.1,
               "configurations": [[0.1, 0, 0, 0], [0, -0.01, 0, -0.01]]})"
        << "entry 1 (alpha_1 = 0 rad, beta_1 = -0.01 m, alpha_2 = 0 rad, beta_2 = -0.01 m): "
           "beta_1 = -0.01, but the drive does not move beta_1 (it stays at 0)";
    QTest::newRow("tube count") << QString()
                                << R"({"tubes": 1, "settle_s": 0, "average_s": 0.1,
                                       "configurations": [[0, 0]]})"
                                << "the plan is for 1 tubes, the robot has 2";
}

void TestSweepRunner::planOutsideTheLimitsIsRefusedBeforeAnyMove() {
    QFETCH(QString, driveQuery);
    QFETCH(QString, plan);
    QFETCH(QString, expected);
    Bench b(driveQuery, 0.5);
    QVERIFY(b.start());
    QTRY_VERIFY(b.drive->state() == devices::DeviceState::Running);
    QTemporaryDir tmp;
    const std::string dir = dirOf(tmp, "refused");
    SweepRunner runner(parseSweepPlan(plan.toStdString(), "p.json"), b.setup(QString::fromStdString(dir)));
    QSignalSpy accepted(b.drive.get(), &devices::DriveDevice::setpointAccepted);
    QString why;
    QVERIFY(!runner.start(&why));
    QVERIFY2(why.startsWith("plan refused before any move: " + expected), qPrintable(why));
    QCOMPARE(accepted.count(), 0);
    QCOMPARE(b.drive->activeSetpoint(), devices::SetpointId{0});
    QCOMPARE(static_cast<int>(runner.state()), static_cast<int>(SweepRunner::State::Idle));
    QVERIFY(!QFileInfo::exists(QString::fromStdString(dir)));  // no session was begun
}

void TestSweepRunner::driveErrorAbortsWithTheReason_data() {
    QTest::addColumn<QString>("driveQuery");
    QTest::addColumn<QString>("expected");
    QTest::newRow("alarm") << "alarm_after_s=2" << "the drive is in alarm: fakedrive: ALARM:1";
    QTest::newRow("disconnect") << "disconnect_after_s=2&reconnect_after_s=6" << "the drive is reconnecting";
}

void TestSweepRunner::driveErrorAbortsWithTheReason() {
    QFETCH(QString, driveQuery);
    QFETCH(QString, expected);
    Bench b(driveQuery);
    QVERIFY(b.start());
    QTRY_VERIFY(b.drive->state() == devices::DeviceState::Running);
    QTemporaryDir tmp;
    const std::string dir = dirOf(tmp, "s");
    SweepRunner runner(gridPlan(0.2, 0.2, 0.05, 0.1), b.setup(QString::fromStdString(dir)));
    QSignalSpy finished(&runner, &SweepRunner::finished);
    QVERIFY(runner.start());
    QVERIFY(finished.wait(10000));
    QCOMPARE(finished.at(0).at(0).toBool(), true);
    const QString reason = finished.at(0).at(1).toString();
    QVERIFY2(reason.contains(expected), qPrintable(reason));
    const int done = runner.holdsDone();
    QVERIFY2(done >= 1 && done < 9, qPrintable(QString::number(done)));
    QCOMPARE(readCsvFile(dir + "/holds.csv").rows.size(), static_cast<std::size_t>(done));
    session::Session s(dir);  // opens: the session is valid
    QVERIFY(s.wrench().fileBytes() > 0);
    bool logged = false;
    for (const session::SessionEvent& e : s.readEvents())
        logged |= e.kind == "error" && e.source == "sweep" &&
                  e.message.find(expected.toStdString()) != std::string::npos;
    QVERIFY(logged);
}

void TestSweepRunner::durationEstimate() {
    const SweepPlan plan = gridPlan(0.2, 0.2, 0.5, 1.0);
    QList<devices::DofLimits> limits{{devices::Dof{devices::Dof::Kind::Alpha, 1}, -1, 1, 0.1},
                                     {devices::Dof{devices::Dof::Kind::Alpha, 2}, -1, 1, 0.2}};
    // From home: to (-0.2, -0.2) 2 s (alpha_1 at 0.1 rad/s); then six moves of alpha_2 (1 s
    // each) and two of alpha_1 (2 s each): 2 + 6 + 4 = 12 s of moves, 9 x 1.5 s of holds.
    QCOMPARE(pipeline::estimateSweepSeconds(plan, limits, Configuration::home(2)), 12.0 + 13.5);
}

QTEST_GUILESS_MAIN(TestSweepRunner)
#include "tst_sweep_runner.moc"
