// ctrsense-cli's Cosserat commands run as processes (label app): simulate, estimate --model
// cosserat, accuracy-study. Expected values from the tool's own JSON and from ctr_core.
#include <QDir>
#include <QElapsedTimer>
#include <QFile>
#include <QImage>
#include <QJsonArray>
#include <QJsonDocument>
#include <QJsonObject>
#include <QTemporaryDir>
#include <QtTest>

#include <cmath>

#include "cli_process.h"
#include "ctr/cosserat.h"
#include "ctr/robot.h"

using namespace ctr;
using namespace ctr::test;

namespace {

QJsonObject lastJsonLine(const QByteArray& out) {
    const QList<QByteArray> lines = out.trimmed().split('\n');
    return QJsonDocument::fromJson(lines.last()).object();
}

Vec3 vec(const QJsonValue& v) {
    const QJsonArray a = v.toArray();
    return a.size() == 3 ? Vec3(a[0].toDouble(), a[1].toDouble(), a[2].toDouble())
                         : Vec3::Constant(NAN);
}

QList<QList<double>> csvRows(const QByteArray& text) {
    QList<QList<double>> rows;
    const QList<QByteArray> lines = text.trimmed().split('\n');
    for (int i = 1; i < lines.size(); ++i) {
        if (lines[i].startsWith('{')) break;  // the JSON line after the CSV
        QList<double> row;
        for (const QByteArray& cell : lines[i].split(',')) row.push_back(cell.toDouble());
        rows.push_back(row);
    }
    return rows;
}

QString num(double v) {
    return QString::number(v, 'g', 17);
}

}  // namespace

class TestCliModel : public QObject {
    Q_OBJECT
private slots:
    void simulateReportsTheBaseWrench();
    void simulateThenCosseratEstimateRoundTrip();
    void accuracyStudyWritesItsFiles();
    void errors_data();
    void errors();
    // Issue 8: bounded work, and no shape written for a solution that is not valid.
    void simulateWritesNoShapeOfAnInvalidSolution_data();
    void simulateWritesNoShapeOfAnInvalidSolution();
    void simulateStopsAtItsTimeBudget();
    void accuracyStudyStopsAtItsTimeBudget();
    void accuracyStudyBoundsItsCases();
};

void TestCliModel::simulateReportsTheBaseWrench() {
    // No gravity, a tip force F: f0 = F and m0 = p_tip x F exactly (CONVENTIONS.md), the CSV is
    // the centreline every 1 mm, its last row the reported tip.
    const Vec3 F(0.02, -0.03, -0.1);
    const CliResult r = runCli({"simulate", "--robot", resourceRobot("robot-paper-two-tube.json"),
                                "--config", "0,-5mm,45deg,-5mm", "--no-gravity", "--tip-force",
                                num(F.x()) + "," + num(F.y()) + "," + num(F.z())});
    QVERIFY2(r.ranNormally() && r.exitCode == 0, r.err.constData());
    const QJsonObject j = lastJsonLine(r.out);
    QVERIFY(j["converged"].toBool());
    QCOMPARE(j["status"].toString(), QString("ok"));  // ctr/status.h's word
    QVERIFY(j["residual"].toDouble() < 1e-9);
    // Resolved (the tip moves < 1e-8 m when the steps are halved) and well conditioned.
    QVERIFY(j["resolution"].toDouble() < 1e-8);
    QVERIFY(j["conditioning"].toDouble() > 0.03);
    QVERIFY(j["iterations"].toInt() >= 1);
    QVERIFY(j["time_ms"].toDouble() > 0);
    const Vec3 tip = vec(j["tip_position"]);
    QVERIFY((vec(j["base_force"]) - F).norm() < 1e-12);
    QVERIFY((vec(j["base_moment"]) - tip.cross(F)).norm() < 1e-12);
    const QList<QList<double>> rows = csvRows(r.out);
    QVERIFY(rows.size() > 300);
    for (int i = 1; i + 1 < rows.size(); ++i)
        QVERIFY(std::abs(rows[i][0] - rows[i - 1][0] - 0.001) < 1e-12);
    const QList<double>& last = rows.last();
    QVERIFY((Vec3(last[1], last[2], last[3]) - tip).norm() < 1e-12);
}

void TestCliModel::simulateThenCosseratEstimateRoundTrip() {
    // simulate (known tip load, gravity) -> base wrench -> estimate --model cosserat (inverse
    // problem): the same tip within 1e-6 m (both solve the same model; text round trip only).
    QTemporaryDir dir;
    const QString robot = resourceRobot("robot-paper-two-tube.json");
    const QString config = "0.2,-0.02,100deg,-0.01";
    const CliResult sim = runCli({"simulate", "--robot", robot, "--config", config, "--tip-force",
                                  "0,0.05,-0.147", "--out", dir.filePath("truth.csv")});
    QVERIFY2(sim.ranNormally() && sim.exitCode == 0, sim.err.constData());
    const QJsonObject j = lastJsonLine(sim.out);
    const Vec3 f = vec(j["base_force"]), m = vec(j["base_moment"]);
    const QString wrench =
        QStringList{num(f.x()), num(f.y()), num(f.z()), num(m.x()), num(m.y()), num(m.z())}.join(
            ',');
    const CliResult est = runCli({"estimate", "--robot", robot, "--config", config, "--wrench",
                                  wrench, "--model", "cosserat"});
    QVERIFY2(est.ranNormally() && est.exitCode == 0, est.err.constData());
    const QList<QList<double>> rows = csvRows(est.out);
    QVERIFY(!rows.isEmpty());
    const Vec3 tip(rows.last()[1], rows.last()[2], rows.last()[3]);
    const double e = (tip - vec(j["tip_position"])).norm();
    QVERIFY2(e < 1e-6, qPrintable(QString::number(e)));
    // Algorithm 1 on the same wrench is centimetres away at 100 deg (no torsion in it).
    const CliResult alg1 =
        runCli({"estimate", "--robot", robot, "--config", config, "--wrench", wrench});
    const QList<QList<double>> a = csvRows(alg1.out);
    QVERIFY((Vec3(a.last()[1], a.last()[2], a.last()[3]) - tip).norm() > 0.01);
}

void TestCliModel::accuracyStudyWritesItsFiles() {
    // The paper's 1/140 mm^-1 tube: its Fig. 4 trend, and the target (paper scheme tip
    // error < 2.7 % of the length at n = 50).
    QTemporaryDir dir;
    const CliResult r =
        runCli({"accuracy-study", "--robot", resourceRobot("robot-paper-single-tube-140.json"),
                "--links", "10,50", "--out", dir.path()});
    QVERIFY2(r.ranNormally() && r.exitCode == 0, r.err.constData());
    QFile csv(dir.filePath("accuracy.csv"));
    QVERIFY(csv.open(QIODevice::ReadOnly));
    const QList<QByteArray> lines = csv.readAll().trimmed().split('\n');
    // 3 cases (no load, 15 g, 25 g) x (3 schemes x 2 link counts + the cosserat inverse).
    QCOMPARE(lines.size(), 1 + 3 * (3 * 2 + 1));
    // Issue 8: a status column last; at 10 links the paper scheme crosses its turn-per-link
    // bound (its error is still measured: that is the study), the Cosserat inverse is ok.
    QVERIFY(lines[0].endsWith(",orientation_error_deg,status"));
    int beyond = 0;
    for (int i = 1; i < lines.size(); ++i) {
        const QList<QByteArray> c = lines[i].split(',');
        QCOMPARE(c.size(), 9);
        QVERIFY2(c[8] == "ok" || c[8] == "beyond_link_bound", lines[i].constData());
        if (c[3] == "cosserat") QCOMPARE(c[8], QByteArray("ok"));
        beyond += c[8] == "beyond_link_bound";
    }
    qInfo("%d estimates beyond the turn-per-link bound", beyond);
    double worstPaper50 = 0, worstPaper10 = 0, worstInverse = 0;
    for (int i = 1; i < lines.size(); ++i) {
        const QList<QByteArray> c = lines[i].split(',');
        const double pct = c[6].toDouble();
        if (c[3] == "paper" && c[4] == "50") worstPaper50 = std::max(worstPaper50, pct);
        if (c[3] == "paper" && c[4] == "10") worstPaper10 = std::max(worstPaper10, pct);
        if (c[3] == "cosserat") worstInverse = std::max(worstInverse, c[5].toDouble());
    }
    QVERIFY2(worstPaper50 < 2.7, qPrintable(QString::number(worstPaper50)));
    QVERIFY(worstPaper10 > 3 * worstPaper50);  // first order: 5 x the links, ~5 x less error
    QVERIFY(worstInverse < 1e-3);              // mm: the inverse model recovers its own truth
    QVERIFY(QFile::exists(dir.filePath("summary.md")));
    const QImage png(dir.filePath("accuracy.png"));
    QCOMPARE(png.size(), QSize(1600, 700));
    // The charts are drawn: not a blank image.
    int nonWhite = 0;
    for (int y = 0; y < png.height(); y += 4)
        for (int x = 0; x < png.width(); x += 4) nonWhite += png.pixel(x, y) != qRgb(255, 255, 255);
    QVERIFY(nonWhite > 1000);
}

void TestCliModel::errors_data() {
    QTest::addColumn<QStringList>("args");
    QTest::addColumn<int>("code");
    QTest::addColumn<QString>("words");
    const QString robot = resourceRobot("robot-paper-two-tube.json");
    QTest::newRow("simulate without robot")
        << QStringList{"simulate", "--config", "0,0,0,0"} << 2 << "--robot is required";
    QTest::newRow("simulate tip force count")
        << QStringList{"simulate", "--robot", robot, "--config", "0,0,0,0", "--tip-force", "1,2"}
        << 2 << "expected 3";
    QTest::newRow("simulate invalid configuration")
        << QStringList{"simulate", "--robot", robot, "--config", "0,0.01,0,0"} << 2 << "tube 1";
    QTest::newRow("simulate unknown option")
        << QStringList{"simulate", "--robot", robot, "--config", "0,0,0,0", "--tip", "1"} << 2
        << "unknown option '--tip'";
    QTest::newRow("estimate unknown model")
        << QStringList{"estimate", "--robot",     robot,     "--config", "0,0,0,0",
                       "--wrench", "0,0,0,0,0,0", "--model", "fem"}
        << 2 << "expected algorithm1 or cosserat";
    QTest::newRow("study without out")
        << QStringList{"accuracy-study", "--robot", robot} << 2 << "--out DIR is required";
    // Issue 8: every option that sets the amount of work is bounded before any work is done.
    QTest::newRow("simulate steps x segments")
        << QStringList{"simulate", "--robot", robot, "--config", "0,0,0,0", "--steps", "100000"}
        << 2
        << "--steps 100000 x 4 segments (2 per tube) = 400000 steps per integration, more "
           "than 200000";
    QTest::newRow("simulate steps x segments, just over")
        << QStringList{"simulate", "--robot", robot, "--config", "0,0,0,0", "--steps", "50001"} << 2
        << "use --steps 50000 or less";
    QTest::newRow("simulate spacing rows (issue: vector::_M_default_append)")
        << QStringList{"simulate", "--robot", robot, "--config", "0,0,0,0", "--spacing", "1e-12"}
        << 2 << "--spacing 1e-12 m: the 0.3288 m robot would give 3.288e+11 rows, more than 1e+06";
    QTest::newRow("simulate timeout zero")
        << QStringList{"simulate", "--robot", robot, "--config", "0,0,0,0", "--timeout", "0"} << 2
        << "--timeout: must be > 0 and at most 1e+06 s";
    QTest::newRow("simulate timeout huge")
        << QStringList{"simulate", "--robot", robot, "--config", "0,0,0,0", "--timeout", "1e300"}
        << 2 << "--timeout: must be > 0";
    QTest::newRow("simulate timeout not a number")
        << QStringList{"simulate", "--robot", robot, "--config", "0,0,0,0", "--timeout", "10min"}
        << 2 << "--timeout: expected a number of seconds";
    QTest::newRow("estimate cosserat, 1000 N: unresolved")
        << QStringList{"estimate", "--robot",        robot,     "--config", "0,0,0,0",
                       "--wrench", "1000,0,0,0,0,0", "--model", "cosserat"}
        << 1 << "unresolved: the Cosserat solution converged, but its tip moves 6.3";
    QTest::newRow("study too many link counts")
        << QStringList{"accuracy-study",
                       "--robot",
                       robot,
                       "--out",
                       "/tmp/x",
                       "--links",
                       "1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16,17,18,19,20,21"}
        << 2 << "--links: 21 distinct values, more than 20";
    QTest::newRow("study timeout not a number")
        << QStringList{"accuracy-study", "--robot", robot, "--out", "/tmp/x", "--timeout", "-1"}
        << 2 << "--timeout: must be > 0";
    QTest::newRow("study missing cases file")
        << QStringList{"accuracy-study",        "--robot", robot, "--out", "/tmp/x", "--cases",
                       "/nonexistent/cases.csv"}
        << 1 << "/nonexistent/cases.csv";
}

void TestCliModel::errors() {
    QFETCH(QStringList, args);
    QFETCH(int, code);
    QFETCH(QString, words);
    const CliResult r = runCli(args);
    QVERIFY(r.ranNormally());
    QCOMPARE(r.exitCode, code);
    const QString err = QString::fromUtf8(r.err).trimmed();
    QVERIFY2(err.startsWith("ctrsense-cli: ") && !err.contains('\n'), qPrintable(err));
    QVERIFY2(err.contains(words), qPrintable(err));
}

void TestCliModel::simulateWritesNoShapeOfAnInvalidSolution_data() {
    QTest::addColumn<QStringList>("args");
    QTest::addColumn<QString>("status");
    QTest::addColumn<QString>("words");
    const QString robot = resourceRobot("robot-paper-two-tube.json");
    // 1000 N on the nylon robot at 200 steps: Newton converges (residual 6e-12) to a shape whose
    // tip moves 0.19 mm when the steps are halved (cosserat.h: resolutionTolerance 0.01 mm).
    QTest::newRow("unresolved") << QStringList{"simulate", "--robot", robot,
                                               "--config", "0,0,0,0", "--tip-force",
                                               "1000,0,0", "--steps", "200"}
                                << "unresolved"
                                << "tip moves 0.18";
    // The tubes at 180 deg, pushed along the axis by their weight and 9.5 g: the branch point
    // of a snap (tst_cosserat branchPointIsNearSingular), smallest singular value 3.7e-4.
    QTest::newRow("near-singular")
        << QStringList{"simulate",    "--robot",    robot, "--config", "0,-0.03,180deg,-0.02",
                       "--tip-force", "0,0,-0.0932"}
        << "near_singular"
        << "smallest singular value 0.00036";
    // The same at 500 steps and more: resolved (the tip moves 7e-7 m when the steps are
    // halved) and well conditioned, but the rod is bent far past its 3 % max_strain
    // (cosserat.h: the validity check, as Algorithm 1's).
    QTest::newRow("beyond strain")
        << QStringList{"simulate",    "--robot",  robot,     "--config", "0,0,0,0",
                       "--tip-force", "1000,0,0", "--steps", "500"}
        << "beyond_strain"
        << "bending strain is";
    QTest::newRow("not converged")
        << QStringList{"simulate",    "--robot",  robot,     "--config", "0,0,0,0",
                       "--tip-force", "1000,0,0", "--steps", "50"}
        << "not_converged"
        << "shooting did not converge";
}

void TestCliModel::simulateWritesNoShapeOfAnInvalidSolution() {
    // The JSON line alone on stdout (no CSV), the status word of ctr/status.h in it, the reason
    // on stderr, exit 1; with --out the file is not written.
    QFETCH(QStringList, args);
    QFETCH(QString, status);
    QFETCH(QString, words);
    QTemporaryDir dir;
    const QString path = dir.filePath("shape.csv");
    for (bool toFile : {false, true}) {
        QStringList a = args;
        if (toFile) a << "--out" << path;
        const CliResult r = runCli(a);
        QVERIFY(r.ranNormally());
        QCOMPARE(r.exitCode, 1);
        const QList<QByteArray> lines = r.out.trimmed().split('\n');
        QCOMPARE(lines.size(), 1);
        const QJsonObject j = lastJsonLine(r.out);
        QCOMPARE(j["status"].toString(), status);
        QVERIFY(!j["converged"].toBool());
        const QString err = QString::fromUtf8(r.err).trimmed();
        QVERIFY2(err.startsWith("ctrsense-cli: simulate: " + status + ": ") && !err.contains('\n'),
                 qPrintable(err));
        QVERIFY2(err.contains(words) && err.contains("no shape written"), qPrintable(err));
        QVERIFY(!QFile::exists(path));
    }
}

void TestCliModel::simulateStopsAtItsTimeBudget() {
    // A heavy case: 1000 N at 50000 steps per segment (200000 steps per integration, the
    // bound), which would take many minutes. With --timeout 0.001 the solver stops at its first
    // integration; the process ends within seconds (most of it is start-up and allocating the
    // 57 MB of nodes), says so on stderr and exits 1.
    QElapsedTimer timer;
    timer.start();
    const CliResult r =
        runCli({"simulate", "--robot", resourceRobot("robot-paper-two-tube.json"), "--config",
                "0,0,0,0", "--tip-force", "1000,0,0", "--steps", "50000", "--timeout", "0.001"});
    const qint64 ms = timer.elapsed();
    qInfo("stopped after %lld ms", ms);
    QVERIFY(r.ranNormally());
    QCOMPARE(r.exitCode, 1);
    QVERIFY(ms < 20000);
    const QString err = QString::fromUtf8(r.err).trimmed();
    QVERIFY2(err ==
                 "ctrsense-cli: simulate: stopped after the 0.001 s time budget (--timeout) "
                 "before the solve finished; no shape written",
             qPrintable(err));
    const QJsonObject j = lastJsonLine(r.out);
    QCOMPARE(j["status"].toString(), QString("not_converged"));
    QCOMPARE(r.out.trimmed().split('\n').size(), 1);  // no CSV
    // A budget that suffices changes nothing: "5s" is accepted as seconds too.
    const CliResult ok = runCli({"simulate", "--robot", resourceRobot("robot-paper-two-tube.json"),
                                 "--config", "0,0,0,0", "--timeout", "5s"});
    QVERIFY2(ok.ranNormally() && ok.exitCode == 0, ok.err.constData());
}

void TestCliModel::accuracyStudyStopsAtItsTimeBudget() {
    QTemporaryDir dir;
    const CliResult r =
        runCli({"accuracy-study", "--robot", resourceRobot("robot-paper-two-tube.json"), "--out",
                dir.path(), "--timeout", "0.001"});
    QVERIFY(r.ranNormally());
    QCOMPARE(r.exitCode, 1);
    const QString err = QString::fromUtf8(r.err).trimmed();
    QVERIFY2(err.startsWith("ctrsense-cli: accuracy-study: stopped after the 0.001 s time budget "
                            "(--timeout), ") &&
                 err.contains(" of 21 cases done; nothing written"),
             qPrintable(err));
    QVERIFY(!QFile::exists(dir.filePath("accuracy.csv")));
}

void TestCliModel::accuracyStudyBoundsItsCases() {
    // 1001 cases: refused before any is solved (each costs ~20 ms: 1000 is the bound).
    QTemporaryDir dir;
    QFile f(dir.filePath("cases.csv"));
    QVERIFY(f.open(QIODevice::WriteOnly));
    f.write("alpha_1,beta_1,alpha_2,beta_2,fx,fy,fz\n");
    for (int i = 0; i < 1001; ++i) f.write("0,0,0,0,0,0,-0.1\n");
    f.close();
    const CliResult r =
        runCli({"accuracy-study", "--robot", resourceRobot("robot-paper-two-tube.json"), "--out",
                dir.filePath("out"), "--cases", f.fileName()});
    QVERIFY(r.ranNormally());
    QCOMPARE(r.exitCode, 1);
    const QString err = QString::fromUtf8(r.err).trimmed();
    QVERIFY2(err.contains("1001 cases, more than 1000 (--cases)"), qPrintable(err));
}

QTEST_GUILESS_MAIN(TestCliModel)
#include "tst_cli_model.moc"
