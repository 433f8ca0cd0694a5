// Tests of the session review's evaluation GUI (issue 11, "Markers"): the correspondence
// editor and the registration dialog on sessions the test records (SessionWriter) with markers
// put into a tracker frame by a known transform X_WT, which the dialog must recover.
#include <QDoubleSpinBox>
#include <QTableWidget>
#include <QTemporaryDir>
#include <QtTest>

#include <QSignalSpy>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "ctr/estimator.h"
#include "ctr/marker_metrics.h"
#include "ctr/session.h"
#include "ctr/session_registration.h"
#include "ctr/reestimate.h"
#include "ctr/robot.h"
#include "main_window.h"
#include "session_dialogs.h"
#include "session_evaluation.h"
#include "test_robots.h"
#include "view3d/backbone_view.h"
#include "widgets/error_time_plot.h"
#include "widgets/marker_error_table.h"
#include "widgets/session_timeline.h"
#include "common/marker_error_figures.h"

#include <QDockWidget>
#include <QMenuBar>
#include <QProgressBar>
#include <QCheckBox>
#include <QLineEdit>
#include <QPushButton>
#include <QSpinBox>

#include "ctr/devices/device.h"

using namespace ctr;
using namespace ctr::session;

namespace {

constexpr std::int64_t kStartNs = 5'000'000'000;

SessionInfo makeInfo() {
    SessionInfo info;
    info.ctrsenseVersion = "test";
    info.startUtc = utcNow();
    info.startSteadyNs = kStartNs;
    info.robot = test::paperTwoTubeRobot(false);
    info.robot.X_WB = Pose{Vec3(0.1, -0.05, 0.2), Eigen::AngleAxisd(0.3, Vec3::UnitZ()).toRotationMatrix()};
    info.markerFrame = "tracker";
    info.correspondence = defaultCorrespondence();
    return info;
}

/// The two configurations the session holds: q0 for t < 1 s, q1 from 1 s on.
Configuration configAt(double t) {
    Configuration q = Configuration::home(2);
    q.alpha[0] = t < 1.0 ? 0.6 : -0.4;
    q.alpha[1] = t < 1.0 ? 0.6 : 0.9;
    return q;
}

const Mat3& trueR() {
    static const Mat3 R = Eigen::AngleAxisd(-1.1, Vec3(0.3, 0.5, 1).normalized()).toRotationMatrix();
    return R;
}
const Vec3 kTrueT(-0.4, 0.25, 1.3);

/// A session of 20 marker frames (0.1 s apart) whose markers are the unloaded shape's (exact:
/// predictMarkers_W at the configuration in force), moved into T by X_WT^-1.
std::string recordUnloaded(const QTemporaryDir& tmp) {
    const std::string dir = tmp.filePath("s").toStdString();
    const SessionInfo info = makeInfo();
    SessionWriter w(dir, info, {});
    const Correspondence c = defaultCorrespondence();
    std::vector<std::string> names;
    for (const auto& m : c) names.push_back(m.name);
    const MarkerMatch match = matchMarkers(names, c);
    EstimatorOptions unloaded;
    unloaded.gravity = false;
    EstimatorWorkspace ws(info.robot, unloaded);
    for (int i = 0; i < 20; ++i) {
        const double t = 0.1 * i;
        const std::int64_t ns = kStartNs + static_cast<std::int64_t>(i) * 100'000'000;
        const Configuration q = configAt(t);
        w.appendConfiguration(ns, i, q, nullptr);
        [&] { QVERIFY(estimate(info.robot, q, Wrench{}, ws).ok()); }();
        const std::vector<Vec3> p_W = predictMarkers_W(info.robot.X_WB, ws.backbone, c, match);
        MarkerFrame f;
        f.sequence = i;
        f.hostNs = ns;
        f.count = static_cast<int>(p_W.size());
        for (std::size_t k = 0; k < p_W.size(); ++k) f.p_W[k] = trueR().transpose() * (p_W[k] - kTrueT);
        if (i == 3) f.p_W[4] = Vec3::Constant(std::nan(""));  // one occluded marker
        w.appendMarkers(f);
    }
    w.close();
    return dir;
}

/// Four fiducials (not coplanar) "f1".."f4" measured in T for 10 frames, plus "f5" never seen.
std::vector<Fiducial> fiducialsW() {
    return {{"f1", Vec3(0.01, 0.02, 0.0)}, {"f2", Vec3(0.11, 0.0, 0.01)}, {"f3", Vec3(0.0, 0.09, 0.02)},
            {"f4", Vec3(0.05, 0.05, 0.08)}, {"f5", Vec3(0.2, 0.2, 0.2)}};
}
std::string recordFiducials(const QTemporaryDir& tmp) {
    const std::string dir = tmp.filePath("f").toStdString();
    SessionInfo info = makeInfo();
    info.correspondence = {{"f1", 0.0}, {"f2", 0.005}, {"f3", 0.01}, {"f4", 0.015}};
    SessionWriter w(dir, info, {});
    const std::vector<Fiducial> f = fiducialsW();
    for (int i = 0; i < 10; ++i) {
        const std::int64_t ns = kStartNs + static_cast<std::int64_t>(i) * 100'000'000;
        w.appendConfiguration(ns, i, configAt(0), nullptr);
        MarkerFrame m;
        m.hostNs = ns;
        m.count = 4;
        for (std::size_t k = 0; k < 4; ++k) m.p_W[k] = trueR().transpose() * (f[k].p_W - kTrueT);
        w.appendMarkers(m);
    }
    w.close();
    return dir;
}

/// A session to evaluate: 2 s of wrench at 1 kHz (a slowly growing load), one configuration,
/// and the 15 markers in W at 20 Hz, 1 mm off the unloaded shape along z.
std::string recordEvaluated(const QTemporaryDir& tmp) {
    const std::string dir = tmp.filePath("e").toStdString();
    SessionInfo info;
    info.startUtc = utcNow();
    info.robot = loadRobotFile(CTRSENSE_SOURCE_DIR "/resources/robots/robot-paper-two-tube.json");
    info.estimator.sampleRateHz = 1000;
    info.correspondence = defaultCorrespondence();
    SessionWriter w(dir, info, {});
    const Configuration q = configAt(0);
    w.appendConfiguration(0, 0, q, nullptr);
    EstimatorOptions unloaded;
    unloaded.gravity = false;
    EstimatorWorkspace ws(info.robot, unloaded);
    [&] { QVERIFY(estimate(info.robot, q, Wrench{}, ws).ok()); }();
    std::vector<std::string> names;
    for (const auto& m : info.correspondence) names.push_back(m.name);
    const std::vector<Vec3> p_W =
        predictMarkers_W(info.robot.X_WB, ws.backbone, info.correspondence, matchMarkers(names, info.correspondence));
    for (int i = 0; i < 2000; ++i) {
        WrenchSample s;
        s.sequence = i;
        s.t = i * 1e-3;
        s.hostNs = std::int64_t{i} * 1'000'000;
        s.raw_S.force = Vec3(0, 0, -0.05 - 1e-5 * i);
        w.appendWrench(s);
        if (i % 50 == 25) {
            MarkerFrame f;
            f.hostNs = s.hostNs;
            f.count = 15;
            for (std::size_t k = 0; k < 15; ++k) f.p_W[k] = p_W[k] + Vec3(0, 0, 1e-3);
            w.appendMarkers(f);
        }
    }
    w.close();
    return dir;
}

}  // namespace

class TestSessionEvaluationGui : public QObject {
    Q_OBJECT

private slots:
    void correspondenceIsEditedCheckedAndSaved();
    void registrationUnloadedRecoversTheTransform();
    void registrationFromFiducialsAndRefusals();
    void panelEvaluatesInTheBackground();
    void windowFollowsTheSharedCursor();
    void reestimateComparesTwoEstimates();
};

void TestSessionEvaluationGui::correspondenceIsEditedCheckedAndSaved() {
    QTemporaryDir tmp;
    const std::string dir = recordFiducials(tmp);
    gui::CorrespondenceDialog d(dir);
    QTableWidget* t = d.table();
    QCOMPARE(t->rowCount(), 4);
    QCOMPARE(t->item(2, 0)->text(), QString("f3"));
    QCOMPARE(qobject_cast<QDoubleSpinBox*>(t->cellWidget(2, 1))->value(), 10.0);  // mm
    // A duplicate name is refused with the core's reason; session.json stays as it was.
    t->item(1, 0)->setText("f1");
    QVERIFY(!d.save());
    QVERIFY2(d.errorText().contains("f1"), qPrintable(d.errorText()));
    QCOMPARE(readSessionJson(dir).correspondence[1].name, std::string("f2"));
    t->item(1, 0)->setText("f2");
    // Add one (5 mm beyond the last), remove the first, move one.
    d.addRow();
    QCOMPARE(t->rowCount(), 5);
    QCOMPARE(t->item(4, 0)->text(), QString("m5"));
    QCOMPARE(qobject_cast<QDoubleSpinBox*>(t->cellWidget(4, 1))->value(), 20.0);
    d.removeRow(0);
    qobject_cast<QDoubleSpinBox*>(t->cellWidget(0, 1))->setValue(0.0);  // f2 at the tip now
    QVERIFY2(d.save(), qPrintable(d.errorText()));
    const SessionInfo back = readSessionJson(dir);
    QCOMPARE(back.correspondence.size(), std::size_t(4));
    QCOMPARE(back.correspondence[0].name, std::string("f2"));
    QCOMPARE(back.correspondence[0].sFromTipM, 0.0);
    QVERIFY(std::abs(back.correspondence[3].sFromTipM - 0.020) < 1e-15);  // mm -> m
    QCOMPARE(back.correspondence[3].name, std::string("m5"));
    QCOMPARE(back.robot.tubeCount(), 2);  // the rest of session.json kept
    QCOMPARE(back.markerFrame, std::string("tracker"));
    // Emptied: refused.
    while (t->rowCount()) d.removeRow(0);
    QVERIFY(!d.save());
    QVERIFY(d.errorText().contains("no marker"));
}

void TestSessionEvaluationGui::registrationUnloadedRecoversTheTransform() {
    QTemporaryDir tmp;
    const std::string dir = recordUnloaded(tmp);
    gui::RegistrationDialog d(dir, configAt);
    d.setMethod(RegistrationMethod::Unloaded);
    d.setWindow(0.0, 2.0);
    QVERIFY2(d.compute(), qPrintable(d.errorText()));
    const Registration& r = d.outcome()->registration;
    // Exact markers: recovered to rounding (tolerance 1e-9, the pairs being ~0.1 m).
    QVERIFY2((r.R_WT - trueR()).norm() < 1e-9, qPrintable(QString::number((r.R_WT - trueR()).norm())));
    QVERIFY((r.t_WT - kTrueT).norm() < 1e-9);
    QCOMPARE(d.outcome()->frames, std::size_t(20));
    QCOMPARE(r.pairsUsed, std::size_t(20 * 15 - 1));  // the occluded one skipped
    QCOMPARE(d.residualTable()->rowCount(), 15);
    for (int row = 0; row < 15; ++row) QVERIFY(d.residualTable()->item(row, 1)->text().toDouble() < 1e-6);
    QVERIFY(d.resultText().contains("t_WT: -400.000 250.000 1300.000 mm"));
    QVERIFY2(d.resultText().contains(QString::asprintf("%10.6f %10.6f %10.6f", trueR()(1, 0), trueR()(1, 1), trueR()(1, 2))),
             qPrintable(d.resultText()));
    // A window holding only the first configuration still fixes it (one bent shape).
    d.setWindow(0.0, 0.55);
    QVERIFY2(d.compute(), qPrintable(d.errorText()));
    QCOMPARE(d.outcome()->frames, std::size_t(6));
    QVERIFY((d.outcome()->registration.R_WT - trueR()).norm() < 1e-9);
    // Save: session.json holds it, with the window and the residuals per marker.
    QVERIFY(d.save());
    const SessionInfo back = readSessionJson(dir);
    QVERIFY(back.registration.has_value());
    QCOMPARE(back.registration->method, std::string("unloaded"));
    QVERIFY((back.registration->R_WT - trueR()).norm() < 1e-9);
    QVERIFY((back.registration->t_WT - kTrueT).norm() < 1e-9);
    QCOMPARE(back.registration->toT, 0.55);
    QCOMPARE(back.registration->residualsM.size(), std::size_t(15));
    QCOMPARE(back.markerFrame, std::string("tracker"));
    // An empty window: refused, nothing computed to save.
    d.setWindow(5.0, 6.0);
    QVERIFY(!d.compute());
    QVERIFY2(d.errorText().contains("no marker frame"), qPrintable(d.errorText()));
    QVERIFY(!d.save());
}

void TestSessionEvaluationGui::registrationFromFiducialsAndRefusals() {
    QTemporaryDir tmp;
    const std::string dir = recordFiducials(tmp);
    gui::RegistrationDialog d(dir, {});
    QCOMPARE(d.fiducialTable()->rowCount(), 4);  // the markers' names, positions unknown
    d.setMethod(RegistrationMethod::Fiducials);
    QVERIFY(!d.compute());  // nothing typed: fewer than 3 pairs
    QVERIFY2(d.errorText().contains("fewer than 3"), qPrintable(d.errorText()));
    d.setFiducials(fiducialsW());
    QVERIFY2(d.compute(), qPrintable(d.errorText()));
    // The spin boxes hold 4 decimals of a mm: positions rounded to 0.05 µm; 1e-6 m is ample.
    QVERIFY((d.outcome()->registration.R_WT - trueR()).norm() < 1e-5);
    QVERIFY((d.outcome()->registration.t_WT - kTrueT).norm() < 1e-6);
    QCOMPARE(d.outcome()->missing, std::vector<std::string>{"f5"});
    QVERIFY(d.resultText().contains("not seen in the window: f5"));
    QCOMPARE(d.residualTable()->rowCount(), 4);
    // Collinear fiducials: refused with the core's reason, figures included.
    std::vector<Fiducial> line = fiducialsW();
    line.resize(3);
    line[1].p_W = Vec3(0.02, 0.04, 0.0);  // f1, f2, f3 on one line in W
    line[2].p_W = Vec3(0.03, 0.06, 0.0);
    d.setFiducials(line);
    QVERIFY(!d.compute());
    QVERIFY2(d.errorText().contains("collinear"), qPrintable(d.errorText()));
    QVERIFY(!d.outcome().has_value());

    // session.json's markers.fiducials prefill the table and choose the method: Compute works
    // as it opens, as `register --method fiducials` does with no file given.
    SessionInfo withFiducials = readSessionJson(dir);
    withFiducials.fiducials = fiducialsW();
    writeSessionJson(dir, withFiducials);
    gui::RegistrationDialog pre(dir, {});
    QCOMPARE(pre.fiducialTable()->rowCount(), 4);
    const auto* x3 = qobject_cast<const QDoubleSpinBox*>(pre.fiducialTable()->cellWidget(2, 1));
    QVERIFY(x3);
    QVERIFY(std::abs(x3->value() - fiducialsW()[2].p_W.x() * 1e3) < 1e-4);  // mm, 4 decimals
    QVERIFY2(pre.compute(), qPrintable(pre.errorText()));
    QVERIFY((pre.outcome()->registration.t_WT - kTrueT).norm() < 1e-6);
    QVERIFY((pre.outcome()->registration.R_WT - trueR()).norm() < 1e-5);
}

void TestSessionEvaluationGui::panelEvaluatesInTheBackground() {
    QTemporaryDir tmp;
    const std::string dir = recordEvaluated(tmp);
    // The engine's own result, on this thread, to compare the panel's with.
    Session s(dir);
    const SessionEvaluation direct = evaluateSession(s, settingsOf(s), correspondenceOf(s.info()));
    QCOMPARE(direct.t.size(), std::size_t(40));

    gui::SessionEvaluationPanel p;
    QSignalSpy done(&p, &gui::SessionEvaluationPanel::evaluationFinished);
    p.setSession(QString::fromStdString(dir));
    QVERIFY(p.isRunning());  // on its own thread: setSession returned at once
    QVERIFY(p.progressBar()->isVisibleTo(&p) && p.cancelButton()->isVisibleTo(&p));
    QTRY_COMPARE_WITH_TIMEOUT(done.count(), 1, 15000);
    QVERIFY2(p.evaluation(), qPrintable(p.statusText()));
    QVERIFY(!p.progressBar()->isVisibleTo(&p));
    const SessionEvaluation& e = *p.evaluation();
    QCOMPARE(e.t, direct.t);
    QCOMPARE(e.errors_m.size(), direct.errors_m.size());
    for (std::size_t i = 0; i < e.errors_m.size(); ++i) QCOMPARE(e.errors_m[i], direct.errors_m[i]);
    QCOMPARE(e.summary.mae_backbone_mm, direct.summary.mae_backbone_mm);
    QVERIFY(std::isfinite(e.summary.mae_backbone_mm));
    QCOMPARE(e.summary.backbone_count, std::size_t(40 * 15));
    QVERIFY(p.statusText().contains("40 marker frames"));
    // The table: 15 markers and the tip row; the cursor picks the frame at or before it.
    QCOMPARE(p.table()->table()->rowCount(), 16);
    p.setCursorTime(1.0);  // frames at 0.025 + 0.05 k: 0.975 is frame 19
    QCOMPARE(p.table()->table()->item(0, ui::MarkerErrorTable::AtCursor)->text(),
             QString::number(direct.error(19, 0) * 1e3, 'f', 3));
    QCOMPARE(p.plot()->cursorTime(), 1.0);
    QCOMPARE(p.plot()->chart().series.size(), 2);
    // Cancel: a run stopped at once keeps nothing new and says so.
    p.evaluate();
    p.cancel();
    QTRY_COMPARE_WITH_TIMEOUT(done.count(), 2, 15000);
    QVERIFY2(p.statusText().contains("cancelled") || p.statusText().contains("marker frames"), qPrintable(p.statusText()));
    // A session without markers: nothing runs, the reason is shown.
    QTemporaryDir tmp2;
    const std::string bare = recordFiducials(tmp2);
    std::filesystem::remove(bare + "/markers.csv");
    p.setSession(QString::fromStdString(bare));
    QVERIFY(!p.isRunning());
    QVERIFY(p.statusText().contains("no tracked markers"));
    QCOMPARE(p.table()->table()->rowCount(), 0);
}

void TestSessionEvaluationGui::windowFollowsTheSharedCursor() {
    qputenv("CTRSENSE_PLUGIN_PATH", CTRSENSE_BINARY_DIR "/plugins");
    QTemporaryDir tmp;
    const std::string dir = recordEvaluated(tmp);
    gui::MainWindowOptions o;
    o.settingsPath = tmp.filePath("w.ini");
    o.realisticNoise = false;
    o.sessionPath = QString::fromStdString(dir);
    gui::MainWindow w(o);
    w.show();
    QCOMPARE(w.source()->kind(), QStringLiteral("replay"));
    gui::SessionEvaluationPanel* p = w.markersPanel();
    QVERIFY(w.findChild<QDockWidget*>("dock.markers")->isVisible());
    QTRY_VERIFY_WITH_TIMEOUT(p->evaluation() != nullptr, 15000);
    // Session > Markers / Registration / Correspondence / Re-evaluate, in the menu bar.
    QVERIFY(w.menuBar()->actions().contains(p->menu()->menuAction()));
    QVERIFY(p->menu()->isEnabled());
    for (const char* name : {"session.markers", "session.registration", "session.correspondence", "session.evaluate"})
        QVERIFY2(p->menu()->findChild<QAction*>(name), name);
    // A seek on the timeline moves the shared cursor: the table reads the frame at or before.
    emit w.timeline()->seekRequested(1.0);
    QTRY_VERIFY_WITH_TIMEOUT(std::abs(p->table()->cursorTime() - 1.0) < 1e-9, 5000);
    QVERIFY2(p->table()->cursorText().contains("frame at 0.975 s"), qPrintable(p->table()->cursorText()));
    // A click on the error plot seeks the replay there (to a pixel's worth).
    ui::ErrorTimePlot* plot = p->plot();
    plot->resize(600, 300);
    const double x = plot->xAtTime(0.5);
    QTest::mouseClick(plot, Qt::LeftButton, {}, QPoint(static_cast<int>(std::lround(x)), 100));
    const auto [t0, t1] = plot->timeRange();
    const double pixel = (t1 - t0) / plot->plotRect().width();
    QTRY_VERIFY_WITH_TIMEOUT(std::abs(w.latestSnapshot().t - 0.5) < pixel + 1e-3, 5000);
    QTRY_VERIFY_WITH_TIMEOUT(std::abs(p->table()->cursorTime() - 0.5) < pixel + 1e-3, 5000);

    // A second estimate (Re-estimate...): the 3D view draws its backbone at the shown sample
    // beside the first, under View > Comparison estimate; none before one exists.
    QVERIFY(!w.view()->hasComparison());
    QSignalSpy done(p, &gui::SessionEvaluationPanel::evaluationFinished);
    Session recorded(dir);
    ReestimateSettings other = settingsOf(recorded);
    other.pipeline.estimator.linksPerSegment = 30;
    p->startComparison(other, "thirty");
    QTRY_COMPARE_WITH_TIMEOUT(done.count(), 1, 30000);
    QVERIFY2(p->comparison(), qPrintable(p->statusText()));
    emit w.timeline()->seekRequested(1.0);
    QTRY_VERIFY_WITH_TIMEOUT(w.view()->hasComparison(), 5000);
    auto* action = w.findChild<QAction*>("overlay/comparison");
    QVERIFY(action && action->isChecked());
    action->setChecked(false);
    QVERIFY(!w.view()->overlayVisible(ui::BackboneView::Overlay::Comparison));
    action->setChecked(true);
}

void TestSessionEvaluationGui::reestimateComparesTwoEstimates() {
    QTemporaryDir tmp;
    const std::string dir = recordEvaluated(tmp);
    Session s(dir);
    const ReestimateSettings base = settingsOf(s);
    // The dialog: the session's settings first, then the operator's changes.
    gui::ReestimateDialog d(base, s.wrench().firstT(), s.wrench().lastT());
    QCOMPARE(d.links()->value(), base.pipeline.estimator.linksPerSegment);
    QCOMPARE(d.filterOn()->isChecked(), base.pipeline.filter.on);
    d.links()->setValue(30);
    d.filterOn()->setChecked(false);
    d.tares()->setChecked(false);
    const ReestimateSettings changed = d.settings();
    QCOMPARE(changed.pipeline.estimator.linksPerSegment, 30);
    QVERIFY(!changed.pipeline.filter.on);
    QVERIFY(!changed.recordedTares);
    QVERIFY(changed.filterMode == FilterMode::Causal);
    QCOMPARE(changed.toT, 1.999);
    QCOMPARE(d.label(), QString("algorithm1-midpoint2-30-unfiltered-no-tares"));
    d.filterOn()->setChecked(true);
    d.zeroPhase()->setChecked(true);
    QVERIFY(d.settings().filterMode == FilterMode::ZeroPhase);
    QVERIFY(d.label().endsWith("-zero-phase-no-tares"));
    d.labelEdit()->setText("my run/2");
    QCOMPARE(d.label(), QString("my_run_2"));  // a file name

    gui::SessionEvaluationPanel p;
    QSignalSpy done(&p, &gui::SessionEvaluationPanel::evaluationFinished);
    p.setSession(QString::fromStdString(dir));
    QTRY_COMPARE_WITH_TIMEOUT(done.count(), 1, 15000);
    QVERIFY(p.evaluation());
    p.startComparison(changed, "thirty-links");
    QVERIFY(p.isRunning());
    QTRY_COMPARE_WITH_TIMEOUT(done.count(), 2, 30000);
    QVERIFY2(p.comparison(), qPrintable(p.statusText()));
    const std::string path = dir + "/reestimates/thirty-links.csv";
    QCOMPARE(p.comparisonPath(), QString::fromStdString(path));
    QVERIFY(std::filesystem::exists(path));
    // The second estimate's figures are the engine's with the same settings, bit for bit.
    const SessionEvaluation direct = evaluateSession(s, changed, correspondenceOf(s.info()));
    QCOMPARE(p.comparison()->summary.mae_backbone_mm, direct.summary.mae_backbone_mm);
    QVERIFY(p.comparison()->summary.mae_backbone_mm != p.evaluation()->summary.mae_backbone_mm);
    // The table: a second set of error columns; the plot: two more series.
    QCOMPARE(p.table()->table()->columnCount(), ui::MarkerErrorTable::kColumns + ui::MarkerErrorTable::kComparisonColumns);
    QCOMPARE(p.table()->table()->item(0, ui::MarkerErrorTable::kColumns + 1)->text(),
             QString::fromStdString(ui::formatMm(direct.summary.mae_marker_mm[0])));
    QCOMPARE(p.plot()->chart().series.size(), 4);
    // The backbone of the second estimate at a time: the estimate set's, 30 links per segment.
    EstimateSet set(s, path, changed);
    Backbone ref;
    EstimateStatus st{};
    double sampleT = 0;
    const bool refOk = set.backboneAt(1.0, ref, st, sampleT);
    QVERIFY2(refOk, toString(st));
    Backbone b;
    QVERIFY2(p.comparisonBackboneAt(1.0, b), qPrintable(p.statusText()));
    QCOMPARE(sampleT, 1.0);
    QCOMPARE(b.count, ref.count);
    QVERIFY((b.p_B[static_cast<std::size_t>(b.count - 1)] - ref.p_B[static_cast<std::size_t>(ref.count - 1)]).norm() == 0);
    QVERIFY(!p.comparisonBackboneAt(-1.0, b));  // before the first sample
}

QTEST_MAIN(TestSessionEvaluationGui)
#include "tst_session_evaluation_gui.moc"
