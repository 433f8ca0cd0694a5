// Tests of the session review's evaluation GUI (issue 11, "Markers"): the correspondence
// editor and the registration dialog on sessions the test records (SessionWriter) with markers
// put into a tracker frame by a known transform X_WT, which the dialog must recover.
#include <QDoubleSpinBox>
#include <QTableWidget>
#include <QTemporaryDir>
#include <QtTest>

#include <cmath>
#include <string>
#include <vector>

#include "ctr/estimator.h"
#include "ctr/marker_metrics.h"
#include "ctr/session.h"
#include "ctr/session_registration.h"
#include "session_dialogs.h"
#include "test_robots.h"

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

}  // namespace

class TestSessionEvaluationGui : public QObject {
    Q_OBJECT

private slots:
    void correspondenceIsEditedCheckedAndSaved();
    void registrationUnloadedRecoversTheTransform();
    void registrationFromFiducialsAndRefusals();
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
}

QTEST_MAIN(TestSessionEvaluationGui)
#include "tst_session_evaluation_gui.moc"
