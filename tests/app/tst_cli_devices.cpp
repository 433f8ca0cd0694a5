// ctrsense-cli's device commands run as processes (label app): `devices` lists the plugins of
// the build (the simulator, the fake drive and the fake tracker), `stream` runs a source or the
// example rig for a second and reports what the JSON keys say, `drive` moves the fake
// drive and exits 0 with the positions reached, 1 with the rule a refused move breaks, on an
// alarm or a timeout.
#include <QJsonArray>
#include <QJsonDocument>
#include <QJsonObject>
#include <QtTest>

#include <cmath>
#include <numbers>
#include <set>

#include "cli_process.h"

using ctr::test::CliResult;
using ctr::test::resourceRobot;
using ctr::test::runCli;

namespace {

const QString kRig =
    QStringLiteral(CTRSENSE_SOURCE_DIR "/resources/rigs/sim-fake-drive-tracker.json");

/// The last line of stdout as a JSON object (empty if it is not one).
QJsonObject lastJsonLine(const QByteArray& out) {
    const QList<QByteArray> lines = out.trimmed().split('\n');
    return QJsonDocument::fromJson(lines.isEmpty() ? QByteArray() : lines.back()).object();
}

QStringList keysOf(const QJsonObject& o) {
    QStringList k = o.keys();
    k.sort();
    return k;
}

/// The two lines `drive` prints: the configuration CSV header and its row.
QMap<QString, double> configurationPrinted(const QByteArray& out) {
    const QList<QByteArray> lines = out.trimmed().split('\n');
    QMap<QString, double> m;
    if (lines.size() != 2) return m;
    const QList<QByteArray> names = lines[0].split(','), values = lines[1].split(',');
    if (names.size() != values.size()) return m;
    for (qsizetype i = 0; i < names.size(); ++i)
        m.insert(QString::fromLatin1(names[i]), values[i].toDouble());
    return m;
}

QString show(const CliResult& r) {
    return QStringLiteral("exit %1\nstdout: %2\nstderr: %3")
        .arg(r.exitCode)
        .arg(QString::fromUtf8(r.out), QString::fromUtf8(r.err));
}

}  // namespace

class TestCliDevices : public QObject {
    Q_OBJECT
private slots:
    void initTestCase();
    void devicesJsonListsThePlugins();
    void devicesText();
    void streamSimulator();
    void streamExampleRig();
    void streamFloodedDriveCountsDrops();
    void streamDeviceThatCannotBeMadeExits1();
    void streamUsageErrors_data();
    void streamUsageErrors();
    void driveMoveReachesAndPrintsThePositions();
    void driveRefusedMoveNamesTheRule_data();
    void driveRefusedMoveNamesTheRule();
    void driveIgnoresUnmappedDofsWithAWarning();
    void driveJogAndHome();
    void driveAlarmAndTimeoutExit1();
    void driveUsageErrors_data();
    void driveUsageErrors();
    void loopbackRigStreamsAndDrives();
    void hardwareAbsentExits1WithTheReason();
    void recordSimulatorSession();
    void recordRefusesAFolderInUse();
};

void TestCliDevices::initTestCase() {
    QVERIFY(QFile::exists(QStringLiteral(CTRSENSE_CLI)));
    // The build's plugins, whatever the environment says (the child inherits it).
    qputenv("CTRSENSE_PLUGIN_PATH", CTRSENSE_BINARY_DIR "/plugins");
}

void TestCliDevices::devicesJsonListsThePlugins() {
    const CliResult r = runCli({"devices", "--json"});
    QVERIFY2(r.ranNormally() && r.exitCode == 0, qPrintable(show(r)));
    QJsonParseError error;
    const QJsonDocument doc = QJsonDocument::fromJson(r.out, &error);
    QVERIFY2(error.error == QJsonParseError::NoError, qPrintable(error.errorString()));
    QVERIFY(doc.isArray());
    QCOMPARE(r.out.count('\n'), 1);  // one line
    QMap<QString, QJsonObject> byId;
    for (const QJsonValue& v : doc.array()) byId.insert(v["id"].toString(), v.toObject());
    // Each plugin: what its devices are and whether its hardware is here (this machine has no
    // JR3 board: /dev/jr3 is absent).
    struct Expected {
        QStringList kinds;
        QString hardware;
    };
    const QMap<QString, Expected> kinds{{"simulator", {{"sensor", "drive", "tracker"}, "yes"}},
                                        {"fakedrive", {{"drive"}, "yes"}},
                                        {"faketracker", {{"tracker"}, "yes"}},
                                        {"jr3", {{"sensor"}, "no"}},
                                        // A network sensor cannot be asked without stealing its
                                        // stream; the kinds come from the plugin's metadata.
                                        {"netft", {{"sensor"}, "unknown"}},
                                        {"grbl", {{"drive"}, "no"}}};  // no /dev/ttyUSB0
    for (auto it = kinds.begin(); it != kinds.end(); ++it) {
        QVERIFY2(byId.contains(it.key()), qPrintable(it.key()));
        const QJsonObject o = byId.value(it.key());
        QStringList k;
        for (const QJsonValue& v : o["kind"].toArray()) k << v.toString();
        QCOMPARE(k, it.value().kinds);
        QCOMPARE(o["api_version"].toInt(), 2);
        QCOMPARE(o["hardware"].toString(), it.value().hardware);
        QVERIFY(o["file"].toString().contains("/plugins/"));
        QVERIFY(!o["name"].toString().isEmpty());
    }
    QVERIFY2(r.err.isEmpty(), r.err.constData());  // every plugin listed without a warning
    QCOMPARE(byId.value("simulator")["schemes"].toArray().first().toString(),
             QStringLiteral("sim"));
}

void TestCliDevices::devicesText() {
    const CliResult r = runCli({"devices"});
    QVERIFY2(r.ranNormally() && r.exitCode == 0, qPrintable(show(r)));
    for (const char* line : {"simulator", "fakedrive", "faketracker", "jr3", "netft", "grbl"})
        QVERIFY(r.out.contains(line));
    QVERIFY(r.out.contains("api 2"));
    QVERIFY(r.out.contains("hardware yes"));
}

void TestCliDevices::streamSimulator() {
    const CliResult r =
        runCli({"stream", "--source", "sim://?rate_hz=1000", "--duration", "1", "--json"});
    QVERIFY2(r.ranNormally() && r.exitCode == 0, qPrintable(show(r)));
    const QJsonObject o = lastJsonLine(r.out);
    QCOMPARE(keysOf(o), (QStringList{"drive_positions", "dropped", "errors", "last_wrench", "lost",
                                     "rate_hz", "samples", "state"}));
    const double samples = o["samples"].toDouble();
    qInfo("sim 1 kHz for 1 s: %g samples, %.2f Hz, lost %g, dropped %g", samples,
          o["rate_hz"].toDouble(), o["lost"].toDouble(), o["dropped"].toDouble());
    QVERIFY2(std::abs(samples - 1000) <= 100, qPrintable(show(r)));
    QVERIFY(std::abs(o["rate_hz"].toDouble() - 1000) <= 100);
    QCOMPARE(o["lost"].toInt(), 0);
    QCOMPARE(o["dropped"].toInt(), 0);
    const QJsonArray w = o["last_wrench"].toArray();
    QCOMPARE(w.size(), 6);
    for (const QJsonValue& v : w) QVERIFY(v.isDouble());
    // The simulator alone plays every role it has streams for.
    QCOMPARE(o["state"].toObject()["wrench"].toString(), QStringLiteral("running"));
    QCOMPARE(o["state"].toObject()["drive"].toString(), QStringLiteral("running"));
    QCOMPARE(o["drive_positions"].toObject().keys().size(), 4);
    QVERIFY(o["errors"].toArray().isEmpty());
    // Without --json: a summary naming the rate and the loss.
    const CliResult text =
        runCli({"stream", "--source", "sim://?rate_hz=500", "--duration", "0.3"});
    QVERIFY2(text.ranNormally() && text.exitCode == 0, qPrintable(show(text)));
    QVERIFY(text.out.contains("Hz, 0 lost"));
    QVERIFY(text.out.contains("last wrench (raw, sensor frame)"));
}

void TestCliDevices::streamExampleRig() {
    const CliResult r = runCli({"stream", "--rig", kRig, "--duration", "1", "--json"});
    QVERIFY2(r.ranNormally() && r.exitCode == 0, qPrintable(show(r)));
    const QJsonObject o = lastJsonLine(r.out);
    QCOMPARE(keysOf(o), (QStringList{"drive_positions", "dropped", "errors", "last_wrench", "lost",
                                     "rate_hz", "samples", "state"}));
    const QJsonObject positions = o["drive_positions"].toObject();
    QCOMPARE(keysOf(positions), (QStringList{"alpha_1", "alpha_2", "beta_1", "beta_2"}));
    for (const QString& k : positions.keys()) QCOMPARE(positions[k].toDouble(), 0.0);  // home
    const QJsonObject state = o["state"].toObject();
    QCOMPARE(keysOf(state), (QStringList{"drive", "tracker", "wrench"}));
    for (const QString& k : state.keys())
        QVERIFY2(state[k].toString() == QLatin1String("running"), qPrintable(show(r)));
    QVERIFY(std::abs(o["samples"].toDouble() - 1000) <= 100);  // sim://?rate_hz=1000
    QCOMPARE(o["lost"].toInt(), 0);
    QVERIFY(o["errors"].toArray().isEmpty());
}

void TestCliDevices::streamFloodedDriveCountsDrops() {
    const CliResult r =
        runCli({"stream", "--source", "sim://?rate_hz=200", "--drive",
                "fakedrive://?fault=flood&queue_capacity=16", "--duration", "0.5", "--json"});
    QVERIFY2(r.ranNormally() && r.exitCode == 0, qPrintable(show(r)));
    const QJsonObject o = lastJsonLine(r.out);
    QVERIFY2(o["dropped"].toDouble() > 100, qPrintable(show(r)));
    QCOMPARE(o["state"].toObject()["drive"].toString(), QStringLiteral("running"));
    QCOMPARE(keysOf(o["drive_positions"].toObject()),
             (QStringList{"alpha_1", "alpha_2", "beta_1", "beta_2"}));
}

void TestCliDevices::streamDeviceThatCannotBeMadeExits1() {
    // The rest still runs and is reported; the missing device is named with its reason.
    const CliResult r = runCli({"stream", "--source", "sim://?rate_hz=200", "--drive", "nosuch://",
                                "--duration", "0.3", "--json"});
    QVERIFY(r.ranNormally());
    QCOMPARE(r.exitCode, 1);
    const QJsonObject o = lastJsonLine(r.out);
    QVERIFY2(o["samples"].toDouble() > 20, qPrintable(show(r)));
    QCOMPARE(o["state"].toObject()["drive"].toString(), QStringLiteral("error"));
    const QJsonArray errors = o["errors"].toArray();
    QCOMPARE(errors.size(), 1);
    QVERIFY2(errors[0].toString().startsWith("drive: ") &&
                 errors[0].toString().contains("unknown 'nosuch'"),
             qPrintable(errors[0].toString()));
    QVERIFY(r.err.contains("nosuch"));
}

void TestCliDevices::streamUsageErrors_data() {
    QTest::addColumn<QStringList>("args");
    QTest::addColumn<QString>("message");
    QTest::newRow("both") << QStringList{"stream", "--source",   "sim://", "--rig",
                                         kRig,     "--duration", "1"}
                          << "either --source URI or --rig FILE";
    QTest::newRow("neither") << QStringList{"stream", "--duration", "1"} << "either --source";
    QTest::newRow("no duration") << QStringList{"stream", "--source", "sim://"}
                                 << "--duration is required";
    QTest::newRow("bad duration") << QStringList{"stream", "--source", "sim://", "--duration", "-1"}
                                  << "--duration: must be > 0";
}

void TestCliDevices::streamUsageErrors() {
    QFETCH(QStringList, args);
    QFETCH(QString, message);
    const CliResult r = runCli(args);
    QVERIFY(r.ranNormally());
    QCOMPARE(r.exitCode, 2);
    QVERIFY2(r.err.contains(message.toUtf8()), r.err.constData());
}

void TestCliDevices::driveMoveReachesAndPrintsThePositions() {
    const CliResult r =
        runCli({"drive", "--drive", "fakedrive://?rate_hz=200&max_speed_rad_s=4", "--robot",
                resourceRobot("robot-paper-two-tube.json"), "--move", "0.4,-5mm,-0.2,-2mm"});
    QVERIFY2(r.ranNormally() && r.exitCode == 0, qPrintable(show(r)));
    const QMap<QString, double> q = configurationPrinted(r.out);
    QCOMPARE(q.keys(), (QStringList{"alpha_1", "alpha_2", "beta_1", "beta_2"}));
    QCOMPARE(q["alpha_1"], 0.4);
    QCOMPARE(q["beta_1"], -0.005);
    QCOMPARE(q["alpha_2"], -0.2);
    QCOMPARE(q["beta_2"], -0.002);
    QVERIFY2(r.err.isEmpty(), r.err.constData());
}

void TestCliDevices::driveRefusedMoveNamesTheRule_data() {
    QTest::addColumn<QString>("move");
    QTest::addColumn<QString>("rule");
    QTest::newRow("beta positive") << "0,10mm,0,0"
                                   << "beta must be <= 0";
    QTest::newRow("beta order") << "0,-10mm,0,-20mm"
                                << "beta_1 <= beta_2";
    QTest::newRow("inner too short") << "0,-130mm,0,0"
                                     << "must reach at least as far";
}

void TestCliDevices::driveRefusedMoveNamesTheRule() {
    QFETCH(QString, move);
    QFETCH(QString, rule);
    const CliResult r = runCli({"drive", "--drive", "fakedrive://", "--robot",
                                resourceRobot("robot-paper-two-tube.json"), "--move", move});
    QVERIFY(r.ranNormally());
    QCOMPARE(r.exitCode, 1);
    QVERIFY2(r.err.contains("the drive refused the set-point: ") && r.err.contains(rule.toUtf8()),
             r.err.constData());
    QVERIFY(r.out.isEmpty());
}

void TestCliDevices::driveIgnoresUnmappedDofsWithAWarning() {
    const CliResult r =
        runCli({"drive", "--drive", "fakedrive://?dofs=alpha_1,alpha_2&rate_hz=200", "--robot",
                resourceRobot("robot-paper-two-tube.json"), "--move", "0.2,-10mm,0.1,0"});
    QVERIFY2(r.ranNormally() && r.exitCode == 0, qPrintable(show(r)));
    QVERIFY2(r.err.contains("warning: beta_1 is not mapped by the drive (fakedrive): the value is "
                            "ignored"),
             r.err.constData());
    const QMap<QString, double> q = configurationPrinted(r.out);
    QCOMPARE(q["alpha_1"], 0.2);
    QCOMPARE(q["beta_1"], 0.0);
    QCOMPARE(q["alpha_2"], 0.1);
}

void TestCliDevices::driveJogAndHome() {
    const CliResult jog =
        runCli({"drive", "--drive", "fakedrive://?rate_hz=200&max_speed_rad_s=4", "--robot",
                resourceRobot("robot-paper-two-tube.json"), "--jog", "alpha_2,-15deg"});
    QVERIFY2(jog.ranNormally() && jog.exitCode == 0, qPrintable(show(jog)));
    QVERIFY(std::abs(configurationPrinted(jog.out)["alpha_2"] - (-15 * std::numbers::pi / 180)) <
            1e-15);
    const CliResult home = runCli({"drive", "--drive", "fakedrive://", "--home"});
    QVERIFY2(home.ranNormally() && home.exitCode == 0, qPrintable(show(home)));
    QVERIFY(home.err.contains("no --robot"));  // said, not refused
    QCOMPARE(configurationPrinted(home.out).size(), 4);
    // A jog the drive does not map is refused, naming the DOF.
    const CliResult unmapped =
        runCli({"drive", "--drive", "fakedrive://?dofs=alpha_1", "--jog", "beta_1,-1mm"});
    QCOMPARE(unmapped.exitCode, 1);
    QVERIFY(unmapped.err.contains("beta_1 is not mapped by this drive"));
}

void TestCliDevices::driveAlarmAndTimeoutExit1() {
    const CliResult alarm =
        runCli({"drive", "--drive", "fakedrive://?alarm_after_s=0.1&max_speed_rad_s=0.1", "--move",
                "1,0,0,0"});
    QVERIFY(alarm.ranNormally());
    QCOMPARE(alarm.exitCode, 1);
    QVERIFY2(alarm.err.contains("the drive is in alarm: fakedrive: ALARM:1"),
             alarm.err.constData());
    const CliResult timeout = runCli({"drive", "--drive", "fakedrive://?max_speed_rad_s=0.1",
                                      "--move", "1,0,0,0", "--timeout", "0.3"});
    QVERIFY(timeout.ranNormally());
    QCOMPARE(timeout.exitCode, 1);
    QVERIFY2(timeout.err.contains("timeout: the drive did not report the move reached within "
                                  "0.3 s"),
             timeout.err.constData());
}

void TestCliDevices::driveUsageErrors_data() {
    QTest::addColumn<QStringList>("args");
    QTest::addColumn<QString>("message");
    QTest::newRow("no drive") << QStringList{"drive", "--home"} << "--drive is required";
    QTest::newRow("two commands") << QStringList{"drive",  "--drive", "fakedrive://",
                                                 "--home", "--jog",   "alpha_1,1"}
                                  << "give one of --home";
    QTest::newRow("not a drive") << QStringList{"drive", "--drive", "sim://", "--home"}
                                 << "is a simulator device, not a drive";
    QTest::newRow("bad uri") << QStringList{"drive", "--drive", "fakedrive://?speed=1", "--home"}
                             << "--drive: device URI";
    QTest::newRow("bad dof") << QStringList{"drive", "--drive", "fakedrive://", "--jog", "gamma,1"}
                             << "is not a DOF";
    QTest::newRow("bad unit") << QStringList{"drive", "--drive", "fakedrive://", "--jog",
                                             "alpha_1,3mm"}
                              << "does not fit";
    QTest::newRow("values") << QStringList{"drive", "--drive", "fakedrive://", "--move", "0,0"}
                            << "--move: expected 4 values";
}

void TestCliDevices::driveUsageErrors() {
    QFETCH(QStringList, args);
    QFETCH(QString, message);
    const CliResult r = runCli(args);
    QVERIFY(r.ranNormally());
    QCOMPARE(r.exitCode, 2);
    QVERIFY2(r.err.contains(message.toUtf8()), r.err.constData());
}

namespace {

/// One of the fakes of devices/fakes/ run as a program, as a user runs it beside ctrsense; its
/// first line of stdout read; killed when the test ends.
struct FakeProgram {
    QProcess process;
    QByteArray firstLine;
    bool start(const QString& program, const QStringList& args) {
        process.start(program, args);
        if (!process.waitForStarted(5000)) return false;
        QElapsedTimer t;
        t.start();
        while (!process.canReadLine() && t.elapsed() < 10000) process.waitForReadyRead(100);
        firstLine = process.readLine().trimmed();
        return !firstLine.isEmpty();
    }
    ~FakeProgram() {
        process.terminate();
        if (!process.waitForFinished(3000)) process.kill();
        process.waitForFinished(3000);
    }
};

}  // namespace

// Issue 10's loopback: resources/rigs/loopback.json with the fake Net F/T and the fake GRBL run
// as programs (scripts/loopback.sh), on a port and a link of the test's own so that a user's
// loopback beside it does not clash: 7 kHz of wrenches with nothing lost, the drive running and
// reporting, then a jog on the same fake GRBL reaching its target exactly (the fake moves without
// steps).
void TestCliDevices::loopbackRigStreamsAndDrives() {
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    FakeProgram netft;
    QVERIFY2(netft.start(QStringLiteral(CTRSENSE_FAKE_NETFT), {"--port", "0", "--rate", "7000"}),
             qPrintable(netft.process.readAllStandardError()));
    const QByteArray prefix = "fake Net F/T on udp 127.0.0.1:";
    QVERIFY2(netft.firstLine.startsWith(prefix), netft.firstLine.constData());
    const int port = netft.firstLine.mid(prefix.size()).toInt();
    QVERIFY(port > 0);
    const QString link = dir.filePath(QStringLiteral("grbl"));
    FakeProgram grbl;
    QVERIFY2(grbl.start(QStringLiteral(CTRSENSE_FAKE_GRBL), {"--link", link}),
             qPrintable(grbl.process.readAllStandardError()));

    // The example rig, with the test's port and link, and its robot by absolute path.
    QFile in(QStringLiteral(CTRSENSE_SOURCE_DIR "/resources/rigs/loopback.json"));
    QVERIFY(in.open(QIODevice::ReadOnly));
    QByteArray text = in.readAll();
    QVERIFY(text.contains("127.0.0.1:49152") && text.contains("/tmp/ctrsense-grbl?"));
    text.replace("127.0.0.1:49152", "127.0.0.1:" + QByteArray::number(port));
    text.replace("/tmp/ctrsense-grbl?", link.toUtf8() + "?");
    text.replace("../robots/", CTRSENSE_SOURCE_DIR "/resources/robots/");
    const QString rig = dir.filePath(QStringLiteral("loopback.json"));
    QFile out(rig);
    QVERIFY(out.open(QIODevice::WriteOnly) && out.write(text) == text.size());
    out.close();

    const CliResult r = runCli({"stream", "--rig", rig, "--duration", "3", "--json"});
    QVERIFY2(r.ranNormally() && r.exitCode == 0, qPrintable(show(r)));
    const QJsonObject o = lastJsonLine(r.out);
    qInfo("loopback: %s", r.out.trimmed().split(char(10)).back().constData());
    QVERIFY(std::fabs(o["rate_hz"].toDouble() - 7000) < 350);  // 5 %
    QCOMPARE(o["lost"].toInteger(), qint64(0));
    QCOMPARE(o["dropped"].toInteger(), qint64(0));
    QCOMPARE(o["state"].toObject()["wrench"].toString(), QStringLiteral("running"));
    QCOMPARE(o["state"].toObject()["drive"].toString(), QStringLiteral("running"));
    QVERIFY(o["drive_positions"].toObject().contains("alpha_1"));
    QVERIFY(o["errors"].toArray().isEmpty());
    // The fake's wrench is small and finite (a CTR's loads).
    for (const QJsonValue& v : o["last_wrench"].toArray())
        QVERIFY(std::isfinite(v.toDouble()) && std::fabs(v.toDouble()) < 1.0);

    // The same fake GRBL, as a bench-top check of the drive: 5 deg on alpha_1 from where it is.
    const CliResult jog = runCli({"drive", "--drive", "grbl://" + link + "?map=X:alpha_1,Y:alpha_2",
                                  "--robot", resourceRobot("robot-paper-two-tube.json"), "--jog",
                                  "alpha_1,5deg"});
    QVERIFY2(jog.ranNormally() && jog.exitCode == 0, qPrintable(show(jog)));
    const QMap<QString, double> q = configurationPrinted(jog.out);
    const double start = o["drive_positions"].toObject()["alpha_1"].toDouble();
    QVERIFY2(std::fabs(q.value("alpha_1") - (start + 5 * std::numbers::pi / 180)) < 1e-9,
             qPrintable(show(jog)));
    QCOMPARE(q.value("alpha_2"), o["drive_positions"].toObject()["alpha_2"].toDouble());
}

// Hardware that is not there: the JR3 device file and the GRBL port; each exits 1 naming it.
void TestCliDevices::hardwareAbsentExits1WithTheReason() {
    const CliResult jr3 = runCli(
        {"stream", "--source", "jr3:///nonexistent/jr3?channel=1", "--duration", "0.5", "--json"});
    QVERIFY2(jr3.ranNormally() && jr3.exitCode == 1, qPrintable(show(jr3)));
    QVERIFY2(jr3.err.contains("/nonexistent/jr3"), qPrintable(show(jr3)));
    const CliResult grbl =
        runCli({"drive", "--drive", "grbl:///nonexistent/ttyUSB9", "--home", "--timeout", "5"});
    QVERIFY2(grbl.ranNormally() && grbl.exitCode == 1, qPrintable(show(grbl)));
    QVERIFY2(grbl.err.contains("/nonexistent/ttyUSB9"), qPrintable(show(grbl)));
}

void TestCliDevices::recordSimulatorSession() {
    // Issue 11: record a session from the simulator for 1.5 s at 2 kHz while estimating.
    QTemporaryDir tmp;
    const QString dir = tmp.filePath("s1");
    const CliResult r = runCli({"record", "--source", "sim://?rate_hz=2000", "--duration", "1.5",
                                            "--out", dir, "--estimates", "--notes", "cli test"});
    QVERIFY2(r.ranNormally() && r.exitCode == 0, r.err.constData());
    const QJsonObject j = lastJsonLine(r.out);
    QCOMPARE(j.value("dir").toString(), dir);
    const QJsonObject rows = j.value("rows").toObject();
    const int wrench = rows.value("wrench").toInt();
    // 1.5 s at 2 kHz; the simulator starts up within the first 0.5 s.
    QVERIFY2(wrench > 1800 && wrench < 3300, r.out.constData());
    QCOMPARE(j.value("lost").toInt(), 0);
    QCOMPARE(rows.value("estimates").toInt() + j.value("skipped").toInt(), wrench);
    QVERIFY(rows.value("markers").toInt() > 0);
    QCOMPARE(rows.value("config").toInt(), 1);  // the simulator at rest: the initial row
    QVERIFY(j.value("seconds").toDouble() >= 1.5);
    // The files: as many rows as printed, sequence numbers without a gap.
    QFile f(dir + "/wrench.csv");
    QVERIFY(f.open(QIODevice::ReadOnly));
    const QList<QByteArray> lines = f.readAll().split('\n');
    QCOMPARE(lines.front(), QByteArray("t,fx,fy,fz,mx,my,mz,seq,flags,t_device"));
    QCOMPARE(lines.size() - 2, wrench);  // header and the final empty split
    const qint64 first = lines[1].split(',')[7].toLongLong();
    for (int k = 1; k <= wrench; ++k) QCOMPARE(lines[k].split(',')[7].toLongLong(), first + k - 1);
    QFile js(dir + "/session.json");
    QVERIFY(js.open(QIODevice::ReadOnly));
    const QJsonObject info = QJsonDocument::fromJson(js.readAll()).object();
    QCOMPARE(info.value("notes").toString(), QStringLiteral("cli test"));
    QCOMPARE(info.value("estimator").toObject().value("sample_rate_hz").toDouble(), 2000.0);
    QCOMPARE(info.value("rig").toObject().value("devices").toArray().size(), 1);
}

void TestCliDevices::recordRefusesAFolderInUse() {
    QTemporaryDir tmp;
    QFile f(tmp.filePath("keep.txt"));
    QVERIFY(f.open(QIODevice::WriteOnly));
    f.write("x");
    f.close();
    CliResult r = runCli({"record", "--source", "sim://", "--duration", "1", "--out", tmp.path()});
    QVERIFY(r.ranNormally());
    QCOMPARE(r.exitCode, 1);
    QVERIFY2(r.err.contains("exists and is not an empty folder"), r.err.constData());
    QVERIFY(QFile::exists(tmp.filePath("keep.txt")));
    r = runCli({"record", "--source", "sim://", "--duration", "1"});
    QCOMPARE(r.exitCode, 2);
    QVERIFY2(r.err.contains("--out DIR is required"), r.err.constData());
}

QTEST_GUILESS_MAIN(TestCliDevices)
#include "tst_cli_devices.moc"
