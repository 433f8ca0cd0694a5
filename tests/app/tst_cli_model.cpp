// ctrsense-cli's Cosserat commands run as processes (label app): simulate, estimate --model
// cosserat, accuracy-study. Expected values from the tool's own JSON and from ctr_core.
#include <QDir>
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

QString num(double v) { return QString::number(v, 'g', 17); }

}  // namespace

class TestCliModel : public QObject {
    Q_OBJECT
private slots:
    void simulateReportsTheBaseWrench();
    void simulateThenCosseratEstimateRoundTrip();
    void accuracyStudyWritesItsFiles();
    void errors_data();
    void errors();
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
    QVERIFY(j["residual"].toDouble() < 1e-9);
    QVERIFY(j["iterations"].toInt() >= 1);
    QVERIFY(j["time_ms"].toDouble() > 0);
    const Vec3 tip = vec(j["tip_position"]);
    QVERIFY((vec(j["base_force"]) - F).norm() < 1e-12);
    QVERIFY((vec(j["base_moment"]) - tip.cross(F)).norm() < 1e-12);
    const QList<QList<double>> rows = csvRows(r.out);
    QVERIFY(rows.size() > 300);
    for (int i = 1; i + 1 < rows.size(); ++i) QVERIFY(std::abs(rows[i][0] - rows[i - 1][0] - 0.001) < 1e-12);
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
    const QString wrench = QStringList{num(f.x()), num(f.y()), num(f.z()), num(m.x()), num(m.y()),
                                       num(m.z())}
                               .join(',');
    const CliResult est = runCli(
        {"estimate", "--robot", robot, "--config", config, "--wrench", wrench, "--model", "cosserat"});
    QVERIFY2(est.ranNormally() && est.exitCode == 0, est.err.constData());
    const QList<QList<double>> rows = csvRows(est.out);
    QVERIFY(!rows.isEmpty());
    const Vec3 tip(rows.last()[1], rows.last()[2], rows.last()[3]);
    const double e = (tip - vec(j["tip_position"])).norm();
    QVERIFY2(e < 1e-6, qPrintable(QString::number(e)));
    // Algorithm 1 on the same wrench is centimetres away at 100 deg (no torsion in it).
    const CliResult alg1 = runCli({"estimate", "--robot", robot, "--config", config, "--wrench", wrench});
    const QList<QList<double>> a = csvRows(alg1.out);
    QVERIFY((Vec3(a.last()[1], a.last()[2], a.last()[3]) - tip).norm() > 0.01);
}

void TestCliModel::accuracyStudyWritesItsFiles() {
    // The paper's 1/140 mm^-1 tube: its Fig. 4 trend, and the target (paper scheme tip
    // error < 2.7 % of the length at n = 50).
    QTemporaryDir dir;
    const CliResult r = runCli({"accuracy-study", "--robot",
                                resourceRobot("robot-paper-single-tube-140.json"), "--links",
                                "10,50", "--out", dir.path()});
    QVERIFY2(r.ranNormally() && r.exitCode == 0, r.err.constData());
    QFile csv(dir.filePath("accuracy.csv"));
    QVERIFY(csv.open(QIODevice::ReadOnly));
    const QList<QByteArray> lines = csv.readAll().trimmed().split('\n');
    // 3 cases (no load, 15 g, 25 g) x (3 schemes x 2 link counts + the cosserat inverse).
    QCOMPARE(lines.size(), 1 + 3 * (3 * 2 + 1));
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
    QTest::newRow("simulate without robot") << QStringList{"simulate", "--config", "0,0,0,0"} << 2
                                            << "--robot is required";
    QTest::newRow("simulate tip force count")
        << QStringList{"simulate", "--robot", robot, "--config", "0,0,0,0", "--tip-force", "1,2"}
        << 2 << "expected 3";
    QTest::newRow("simulate invalid configuration")
        << QStringList{"simulate", "--robot", robot, "--config", "0,0.01,0,0"} << 2 << "tube 1";
    QTest::newRow("simulate unknown option")
        << QStringList{"simulate", "--robot", robot, "--config", "0,0,0,0", "--tip", "1"} << 2
        << "unknown option '--tip'";
    QTest::newRow("estimate unknown model")
        << QStringList{"estimate", "--robot", robot, "--config", "0,0,0,0", "--wrench",
                       "0,0,0,0,0,0", "--model", "fem"}
        << 2 << "expected algorithm1 or cosserat";
    QTest::newRow("study without out") << QStringList{"accuracy-study", "--robot", robot} << 2
                                       << "--out DIR is required";
    QTest::newRow("study missing cases file")
        << QStringList{"accuracy-study", "--robot", robot, "--out", "/tmp/x", "--cases",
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

QTEST_GUILESS_MAIN(TestCliModel)
#include "tst_cli_model.moc"
