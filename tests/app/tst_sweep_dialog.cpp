// Issue 11 (part 2): the Sweep dialog (app/gui/sweep_dialog.h) offscreen, on the simulated
// sensor and the fake drive: a plan's size and duration, a refused plan, start to finish with
// the progress bar, pause / resume / abort through the buttons, close refused while running.
#include <QtTest>

#include <QDir>
#include <QLabel>
#include <QLineEdit>
#include <QProgressBar>
#include <QPushButton>
#include <QTemporaryDir>

#include <memory>

#include "ctr/devices/fake_drive_device.h"
#include "ctr/devices/simulator_device.h"
#include "estimator_worker.h"
#include "session_recorder.h"
#include "sweep_dialog.h"
#include "sweep_bench.h"
#include "test_robots.h"

using namespace ctr;
using gui::SweepDialog;
using pipeline::SweepRunner;

namespace {

/// The sweep tests' rig (sweep_bench.h): alphas within +-1 rad, the drive at 2 rad/s.
struct Bench : test::SweepBench {
    Bench() : SweepBench({{}, 1.0, 2.0, false, 2.0, false}) {}
    SweepDialog::Context context(const QString& folder) const {
        return {worker.get(), drive.get(), sim.get(), robot, limits,
                pipeline::describeRun(*worker, nullptr, "dialog test", "test"), folder};
    }
};

QString writePlan(const QTemporaryDir& dir, const char* name, const QByteArray& text) {
    const QString path = dir.filePath(QLatin1String(name));
    QFile f(path);
    if (!f.open(QIODevice::WriteOnly)) return {};
    f.write(text);
    return path;
}

// 3 x 3, 0.4 rad steps at 2 rad/s: 0.2 s per move, 0.05 + 0.1 s per hold.
const QByteArray kPlan = R"({"tubes": 2, "settle_s": 0.05, "average_s": 0.1, "grid": [
  {"dof": "alpha_1", "from": -0.4, "to": 0.4, "step": 0.4},
  {"dof": "alpha_2", "from": -0.4, "to": 0.4, "step": 0.4}]})";

QPushButton* button(const SweepDialog& d, const char* name) {
    return d.findChild<QPushButton*>(QLatin1String(name));
}

}  // namespace

class TestSweepDialog : public QObject {
    Q_OBJECT
private slots:
    void showsSizeAndDuration();
    void refusedPlanDisablesStart();
    void runsToTheEndWithProgress();
    void pauseResumeAbortButtons();
};

void TestSweepDialog::showsSizeAndDuration() {
    Bench b;
    QTemporaryDir tmp;
    SweepDialog d(b.context(tmp.path()));
    QVERIFY(!button(d, "sweep.start")->isEnabled());  // no plan yet
    QVERIFY(d.loadPlan(writePlan(tmp, "p.json", kPlan)));
    // 9 holds of 0.15 s, moves: 0.2 s to (-0.4, -0.4), 8 steps of 0.2 s: 3.15 s.
    QVERIFY2(d.summaryText().startsWith("9 holds (3 x 3 grid of alpha_1, alpha_2, serpentine); settle "
                                        "0.05 s, average 0.1 s; about 3 s\n"),
             qPrintable(d.summaryText()));
    // Checked against the drive at once: this one is not started.
    QVERIFY2(d.summaryText().endsWith("not valid on this rig: entry 0 (alpha_1 = -0.4 rad, beta_1 = 0 m, "
                                      "alpha_2 = -0.4 rad, beta_2 = 0 m): drive is stopped, not running"),
             qPrintable(d.summaryText()));
    QVERIFY(button(d, "sweep.start")->isEnabled());
    QVERIFY(!button(d, "sweep.pause")->isEnabled());
    QVERIFY(!button(d, "sweep.abort")->isEnabled());
    // The shipped paper plan: 441 holds, 44 minutes; outside this bench's +-1 rad limits.
    QVERIFY(d.loadPlan(CTRSENSE_SOURCE_DIR "/resources/plans/paper-sweep.json"));
    QVERIFY2(d.summaryText().startsWith("441 holds (21 x 21 grid of alpha_1, alpha_2, serpentine); "
                                        "settle 5 s, average 1 s; about 44."),
             qPrintable(d.summaryText()));
}

void TestSweepDialog::refusedPlanDisablesStart() {
    Bench b;
    QTemporaryDir tmp;
    SweepDialog d(b.context(tmp.path()));
    QVERIFY(!d.loadPlan(writePlan(tmp, "bad.json", R"({"tubes": 2, "settle_s": -1, "average_s": 1,
        "configurations": [[0,0,0,0]]})")));
    QVERIFY2(d.summaryText().startsWith("refused: ") && d.summaryText().contains("bad.json: settle_s: must be >= 0"),
             qPrintable(d.summaryText()));
    QVERIFY(!button(d, "sweep.start")->isEnabled());
}

void TestSweepDialog::runsToTheEndWithProgress() {
    Bench b;
    QVERIFY(b.start());
    QTRY_VERIFY(b.drive->state() == devices::DeviceState::Running);
    QTemporaryDir tmp;
    SweepDialog d(b.context(tmp.path()));
    d.findChild<QLineEdit*>("sweep.folder")->setText(tmp.filePath("run"));
    QVERIFY(d.loadPlan(writePlan(tmp, "p.json", kPlan)));
    d.show();
    QTest::mouseClick(button(d, "sweep.start"), Qt::LeftButton);
    QVERIFY(d.runner());
    QVERIFY(d.runner()->isRunning());
    QVERIFY(!button(d, "sweep.start")->isEnabled());
    QVERIFY(button(d, "sweep.abort")->isEnabled());
    // Close is refused while it runs.
    d.reject();
    QVERIFY(d.isVisible());
    QCOMPARE(d.statusText(), QString("a sweep is running: abort it first"));
    auto* bar = d.findChild<QProgressBar*>("sweep.progress");
    QCOMPARE(bar->maximum(), 9);
    QTRY_VERIFY_WITH_TIMEOUT(d.runner()->state() == SweepRunner::State::Finished, 15000);
    QCOMPARE(bar->value(), 9);
    QVERIFY2(d.statusText().startsWith("finished: 9 holds in"), qPrintable(d.statusText()));
    QVERIFY(QFileInfo::exists(tmp.filePath("run/holds.csv")));
    QVERIFY(button(d, "sweep.start")->isEnabled() && !button(d, "sweep.abort")->isEnabled());
}

void TestSweepDialog::pauseResumeAbortButtons() {
    Bench b;
    QVERIFY(b.start());
    QTRY_VERIFY(b.drive->state() == devices::DeviceState::Running);
    QTemporaryDir tmp;
    SweepDialog d(b.context(tmp.path()));
    d.findChild<QLineEdit*>("sweep.folder")->setText(tmp.filePath("run"));
    QVERIFY(d.loadPlan(writePlan(tmp, "p.json", kPlan)));
    d.show();
    button(d, "sweep.start")->click();
    QTRY_VERIFY_WITH_TIMEOUT(d.runner()->state() == SweepRunner::State::Settling, 5000);
    button(d, "sweep.pause")->click();
    QVERIFY(!button(d, "sweep.pause")->isEnabled());
    QTRY_VERIFY_WITH_TIMEOUT(d.runner()->state() == SweepRunner::State::Paused, 5000);
    const int done = d.runner()->holdsDone();
    QVERIFY(done >= 1);
    QVERIFY2(d.statusText().startsWith("paused"), qPrintable(d.statusText()));
    QVERIFY(button(d, "sweep.resume")->isEnabled());
    QTest::qWait(300);
    QCOMPARE(d.runner()->holdsDone(), done);
    button(d, "sweep.resume")->click();
    QTRY_VERIFY_WITH_TIMEOUT(d.runner()->holdsDone() > done, 5000);
    button(d, "sweep.abort")->click();
    QCOMPARE(int(d.runner()->state()), int(SweepRunner::State::Aborted));
    QVERIFY2(d.statusText().contains("aborted after") && d.statusText().contains("aborted by the user"),
             qPrintable(d.statusText()));
    QVERIFY(!button(d, "sweep.abort")->isEnabled());
    d.reject();  // closes now
    QVERIFY(!d.isVisible());
}

QTEST_MAIN(TestSweepDialog)
#include "tst_sweep_dialog.moc"
