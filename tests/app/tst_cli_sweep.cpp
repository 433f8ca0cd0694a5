// Issue 11 (part 2): `ctrsense-cli sweep` run as a process on the shipped rig of the simulator,
// the fake drive and the fake tracker: a small grid recorded as one session plus holds.csv, the
// shipped paper plan checked against the shipped rig, plans refused with file and field or
// entry, usage errors.
#include <QtTest>

#include <QDir>
#include <QFile>
#include <QJsonDocument>
#include <QJsonObject>
#include <QTemporaryDir>

#include "cli_process.h"
#include "ctr/csv.h"
#include "ctr/session.h"

using ctr::test::runCli;

namespace {

const QString kRig = QStringLiteral(CTRSENSE_SOURCE_DIR "/resources/rigs/sim-fake-drive-tracker.json");
const QString kPaperPlan = QStringLiteral(CTRSENSE_SOURCE_DIR "/resources/plans/paper-sweep.json");

QString writeFile(const QTemporaryDir& dir, const char* name, const QByteArray& text) {
    const QString path = dir.filePath(QLatin1String(name));
    QFile f(path);
    if (!f.open(QIODevice::WriteOnly) || f.write(text) != text.size()) return {};
    return path;
}

const QByteArray kSmallPlan = R"({"tubes": 2, "settle_s": 0.05, "average_s": 0.1, "grid": [
  {"dof": "alpha_1", "from": -0.3, "to": 0.3, "step": 0.3},
  {"dof": "alpha_2", "from": -0.3, "to": 0.3, "step": 0.3}]})";

QJsonObject lastJsonLine(const QByteArray& out) {
    const QList<QByteArray> lines = out.trimmed().split('\n');
    return QJsonDocument::fromJson(lines.value(lines.size() - 1)).object();
}

}  // namespace

class TestCliSweep : public QObject {
    Q_OBJECT
private slots:
    void sweepsASmallGrid();
    void paperPlanFitsTheShippedRig();
    void badPlanNamesFileAndField_data();
    void badPlanNamesFileAndField();
    void planOutsideTheLimitsIsRefusedBeforeAnyMove();
    void usageErrors();
};

void TestCliSweep::sweepsASmallGrid() {
    QTemporaryDir tmp;
    const QString plan = writeFile(tmp, "plan.json", kSmallPlan);
    const QString out = tmp.filePath("run");
    const auto r = runCli({"sweep", "--rig", kRig, "--plan", plan, "--out", out, "--notes", "cli test"});
    QVERIFY(r.ranNormally());
    QVERIFY2(r.exitCode == 0, r.err.constData());
    const QJsonObject j = lastJsonLine(r.out);
    QCOMPARE(j.value("holds").toInt(), 9);
    QCOMPARE(j.value("of").toInt(), 9);
    QCOMPARE(j.value("aborted").toBool(true), false);
    QVERIFY(j.value("reason").isNull());
    QVERIFY(j.value("seconds").toDouble() > 9 * 0.15);
    QVERIFY(j.value("rows").toObject().value("wrench").toInt() > 1000);  // 1 kHz
    // Progress on stderr: the estimate first, then one line per hold.
    QVERIFY2(r.err.contains("sweep: 9 holds, about"), r.err.constData());
    QVERIFY2(r.err.contains("sweep: 1/9 holds"), r.err.constData());
    QVERIFY2(r.err.contains("sweep: 9/9 holds"), r.err.constData());
    const ctr::CsvTable h = ctr::readCsvFile(QDir(out).filePath("holds.csv").toStdString());
    QCOMPARE(h.rows.size(), std::size_t{9});
    // The fake drive reached each target exactly (the actual columns equal the cmd_ ones).
    for (const auto& row : h.rows) {
        QCOMPARE(row[static_cast<std::size_t>(h.column("alpha_1"))],
                 row[static_cast<std::size_t>(h.column("cmd_alpha_1"))]);
        QCOMPARE(row[static_cast<std::size_t>(h.column("alpha_2"))],
                 row[static_cast<std::size_t>(h.column("cmd_alpha_2"))]);
        QVERIFY(row[static_cast<std::size_t>(h.column("samples"))] >= 90);
    }
    ctr::session::Session s(out.toStdString());
    QCOMPARE(s.info().notes, std::string("cli test"));
}

void TestCliSweep::paperPlanFitsTheShippedRig() {
    // --dry-run: the plan checked against the rig's drive and robot, nothing moves.
    QTemporaryDir tmp;
    const auto r = runCli({"sweep", "--rig", kRig, "--plan", kPaperPlan, "--out", tmp.filePath("x"), "--dry-run"});
    QVERIFY(r.ranNormally());
    QVERIFY2(r.exitCode == 0, r.err.constData());
    const QJsonObject j = lastJsonLine(r.out);
    QCOMPARE(j.value("valid").toBool(), true);
    QCOMPARE(j.value("holds").toInt(), 21 * 21);  // the paper's 9-degree steps over [-pi/2, pi/2]
    // 441 holds of 5 s + 1 s, and 440 moves of 9 degrees at pi rad/s plus the first.
    QVERIFY2(j.value("estimated_s").toDouble() > 441 * 6.0 && j.value("estimated_s").toDouble() < 441 * 6.0 + 30,
             qPrintable(QString::number(j.value("estimated_s").toDouble())));
    QVERIFY(!QFileInfo::exists(tmp.filePath("x")));
}

void TestCliSweep::badPlanNamesFileAndField_data() {
    QTest::addColumn<QByteArray>("plan");
    QTest::addColumn<QString>("expected");
    QTest::newRow("step") << QByteArray(R"({"tubes": 2, "settle_s": 1, "average_s": 1, "grid": [
        {"dof": "alpha_1", "from": 0, "to": 1, "step": 0.3}]})")
                          << "plan.json: grid[0].step: the range 0..1 is not a whole number of steps of 0.3";
    QTest::newRow("unknown field") << QByteArray(R"({"tubes": 2, "settle": 1, "average_s": 1,
        "configurations": [[0,0,0,0]]})")
                                   << "plan.json: settle: unknown field";
    QTest::newRow("beta > 0") << QByteArray(R"({"tubes": 2, "settle_s": 1, "average_s": 1,
        "configurations": [[0,0,0,0.01]]})")
                              << "plan.json: configurations[0][3]: must be >= -5 and <= 0 m";
}

void TestCliSweep::badPlanNamesFileAndField() {
    QFETCH(QByteArray, plan);
    QFETCH(QString, expected);
    QTemporaryDir tmp;
    const QString file = writeFile(tmp, "plan.json", plan);
    const auto r = runCli({"sweep", "--rig", kRig, "--plan", file, "--out", tmp.filePath("run")});
    QVERIFY(r.ranNormally());
    QCOMPARE(r.exitCode, 1);
    const QString err = QString::fromUtf8(r.err).trimmed();
    QVERIFY2(err.contains(expected), qPrintable(err));
    QVERIFY2(!err.contains('\n'), qPrintable(err));  // one line
    QVERIFY(!QFileInfo::exists(tmp.filePath("run")));
}

void TestCliSweep::planOutsideTheLimitsIsRefusedBeforeAnyMove() {
    // The shipped rig limits beta_2 to [-0.1, 0] m: entry 1 asks for -0.12 m.
    QTemporaryDir tmp;
    const QString file = writeFile(tmp, "plan.json", R"({"tubes": 2, "settle_s": 0, "average_s": 0.1,
        "configurations": [[0, -0.05, 0, -0.05], [0, -0.12, 0, -0.12]]})");
    const auto r = runCli({"sweep", "--rig", kRig, "--plan", file, "--out", tmp.filePath("run")});
    QVERIFY(r.ranNormally());
    QCOMPARE(r.exitCode, 1);
    QVERIFY2(r.err.contains("plan refused before any move: entry 1 (alpha_1 = 0 rad, beta_1 = -0.12 m"),
             r.err.constData());
    QVERIFY2(r.err.contains("beta_2: -0.12 m is outside the rig's drive limits -0.1..0 m"), r.err.constData());
    QVERIFY(!QFileInfo::exists(tmp.filePath("run")));
}

void TestCliSweep::usageErrors() {
    const auto r = runCli({"sweep", "--rig", kRig, "--out", "/tmp/never"});
    QCOMPARE(r.exitCode, 2);
    QVERIFY2(r.err.contains("--plan FILE is required"), r.err.constData());
    const auto h = runCli({"sweep", "--help"});
    QCOMPARE(h.exitCode, 0);
    QVERIFY(h.out.contains("holds.csv"));
}

QTEST_GUILESS_MAIN(TestCliSweep)
#include "tst_cli_sweep.moc"
