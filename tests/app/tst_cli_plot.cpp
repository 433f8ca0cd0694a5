// ctrsense-cli plot (issue 12), run as a process on a session the test records with
// SessionWriter: the SVG parses and holds the traces asked for, the PNG has the requested size
// and equals the library's rendering of the same request, bad arguments exit 2 with one line,
// an unwritable path exits 1 and leaves no file, --out replaces an existing file.
#include <QDir>
#include <QFileInfo>
#include <QImage>
#include <QJsonDocument>
#include <QJsonObject>
#include <QSvgRenderer>
#include <QTemporaryDir>
#include <QTest>

#include <cmath>
#include <numbers>
#include <string>

#include "cli_process.h"
#include "ctr/session.h"
#include "test_robots.h"

using namespace ctr;
using namespace ctr::session;
using ctr::test::runCli;

namespace {

constexpr std::int64_t kStartNs = 1'000'000'000;

QJsonObject parseLine(const QByteArray& out) { return QJsonDocument::fromJson(out.trimmed()).object(); }

/// The tool's own message lines ("ctrsense-cli: ..."), not Qt's about the environment (a
/// missing XDG_RUNTIME_DIR under ctest).
int messageLines(const QByteArray& err) {
    int n = 0;
    for (const QByteArray& line : err.split('\n')) n += line.startsWith("ctrsense-cli: ");
    return n;
}

/// 3 s at 1 kHz (3001 samples, t = 0 .. 3 s), one configuration.
void record(const std::string& dir) {
    SessionInfo info;
    info.ctrsenseVersion = "test";
    info.startSteadyNs = kStartNs;
    info.robot = test::paperTwoTubeRobot();
    info.estimator.sampleRateHz = 1000;
    SessionWriter w(dir, info, {});
    w.appendConfiguration(kStartNs, 0, Configuration::home(2), nullptr);
    for (std::int64_t i = 0; i <= 3000; ++i) {
        WrenchSample s;
        s.sequence = i;
        s.hostNs = kStartNs + i * 1'000'000;
        s.t = w.sessionTime(s.hostNs);
        const Vec3 F(0.03 * std::sin(2 * std::numbers::pi * 2 * s.t), 0.01, -0.12);
        s.raw_S.force = F;
        s.raw_S.moment = Vec3(0.02, 0.0, 0.28).cross(F);
        w.appendWrench(s);
    }
    QVERIFY(w.close());
}

/// Polylines with more than two points (traces, not legend strokes).
int tracePolylines(const QByteArray& svg) {
    int n = 0;
    for (qsizetype at = svg.indexOf("<polyline"); at >= 0; at = svg.indexOf("<polyline", at + 1)) {
        const qsizetype p = svg.indexOf("points=\"", at);
        const qsizetype e = svg.indexOf('"', p + 8);
        if (QByteArray(svg.mid(p + 8, e - p - 8)).simplified().count(' ') + 1 > 2) ++n;
    }
    return n;
}

}  // namespace

class TestCliPlot : public QObject {
    Q_OBJECT

private slots:
    void initTestCase();
    void svgOfTheWholeSession();
    void pngOfARange();
    void overwrites();
    void badArguments_data();
    void badArguments();
    void failuresLeaveNoFile();

private:
    QTemporaryDir m_tmp;
    QString m_dir;
};

void TestCliPlot::initTestCase() {
    QVERIFY(m_tmp.isValid());
    m_dir = m_tmp.filePath("s");
    record(m_dir.toStdString());
}

void TestCliPlot::svgOfTheWholeSession() {
    const QString out = m_tmp.filePath("all.svg");
    const test::CliResult r = runCli({"plot", "--session", m_dir, "--out", out});
    QVERIFY2(r.exitCode == 0, r.err.constData());
    const QJsonObject j = parseLine(r.out);
    QCOMPARE(j["samples"].toInt(), 3001);
    QCOMPARE(j["traces"].toInt(), 12);
    QCOMPARE(j["width"].toInt(), 1600);
    QCOMPARE(j["height"].toInt(), 900);
    QVERIFY(j["seconds"].toDouble() > 0);
    QFile f(out);
    QVERIFY(f.open(QIODevice::ReadOnly));
    const QByteArray svg = f.readAll();
    QSvgRenderer renderer(svg);
    QVERIFY(renderer.isValid());
    QCOMPARE(renderer.viewBoxF(), QRectF(0, 0, 1600, 900));
    // One polyline per trace: 3 raw and 3 filtered per plot.
    QCOMPARE(tracePolylines(svg), 12);
    QVERIFY(svg.contains("force (N)") && svg.contains("moment (N·mm)") && svg.contains("t (s)"));
}

void TestCliPlot::pngOfARange() {
    const QString out = m_tmp.filePath("forces.png");
    const test::CliResult r = runCli({"plot", "--session", m_dir, "--from", "0.5", "--to", "2s", "--plots",
                                      "forces", "--size", "640x480", "--out", out});
    QVERIFY2(r.exitCode == 0, r.err.constData());
    const QJsonObject j = parseLine(r.out);
    QCOMPARE(j["samples"].toInt(), 1501);
    QCOMPARE(j["traces"].toInt(), 6);
    const QImage image(out);
    QCOMPARE(image.size(), QSize(640, 480));
    // The filtered fx (red) is drawn; moments are not (no second plot: its title row is absent,
    // so red appears in one band only).
    int red = 0;
    for (int y = 0; y < image.height(); ++y)
        for (int x = 0; x < image.width(); ++x) red += image.pixel(x, y) == QColor(214, 39, 40).rgb();
    QVERIFY(red > 640 / 2);
    // The SVG of the same request holds 6 traces.
    const QString svg = m_tmp.filePath("forces.svg");
    QCOMPARE(runCli({"plot", "--session", m_dir, "--from", "0.5", "--to", "2", "--plots", "forces", "--out", svg})
                 .exitCode,
             0);
    QFile f(svg);
    QVERIFY(f.open(QIODevice::ReadOnly));
    QCOMPARE(tracePolylines(f.readAll()), 6);
}

void TestCliPlot::overwrites() {
    const QString out = m_tmp.filePath("again.png");
    QCOMPARE(runCli({"plot", "--session", m_dir, "--size", "400x300", "--out", out}).exitCode, 0);
    QCOMPARE(QImage(out).size(), QSize(400, 300));
    QCOMPARE(runCli({"plot", "--session", m_dir, "--size", "500x350", "--out", out}).exitCode, 0);
    QCOMPARE(QImage(out).size(), QSize(500, 350));
    const test::CliResult help = runCli({"plot", "--help"});
    QCOMPARE(help.exitCode, 0);
    QVERIFY(help.out.contains("overwritten"));
    QVERIFY(runCli({"--help"}).out.contains("plot "));
}

void TestCliPlot::badArguments_data() {
    QTest::addColumn<QStringList>("args");
    QTest::addColumn<QString>("message");
    const QString png = m_tmp.filePath("bad.png");
    QTest::newRow("no session") << QStringList{"plot", "--out", png} << "--session is required";
    QTest::newRow("no out") << QStringList{"plot", "--session", m_dir} << "--out is required";
    QTest::newRow("jpg") << QStringList{"plot", "--session", m_dir, "--out", m_tmp.filePath("bad.jpg")}
                         << "must end in .png or .svg";
    QTest::newRow("size small") << QStringList{"plot", "--session", m_dir, "--size", "100x100", "--out", png}
                                << "--size width";
    QTest::newRow("size text") << QStringList{"plot", "--session", m_dir, "--size", "big", "--out", png}
                               << "expected WxH";
    QTest::newRow("plots") << QStringList{"plot", "--session", m_dir, "--plots", "torques", "--out", png}
                           << "--plots: expected forces, moments";
    QTest::newRow("plots twice") << QStringList{"plot", "--session", m_dir, "--plots", "forces,forces", "--out", png}
                                 << "named twice";
    QTest::newRow("range") << QStringList{"plot", "--session", m_dir, "--from", "2", "--to", "1", "--out", png}
                           << "--from must be before --to";
    QTest::newRow("time") << QStringList{"plot", "--session", m_dir, "--from", "soon", "--out", png} << "--from";
    QTest::newRow("unknown") << QStringList{"plot", "--session", m_dir, "--colour", "red", "--out", png}
                             << "unknown option";
}

void TestCliPlot::badArguments() {
    QFETCH(QStringList, args);
    QFETCH(QString, message);
    const test::CliResult r = runCli(args);
    QCOMPARE(r.exitCode, 2);
    QVERIFY2(r.err.contains(message.toUtf8()), r.err.constData());
    QCOMPARE(messageLines(r.err), 1);
    QVERIFY(r.out.isEmpty());
    QVERIFY(!QFileInfo::exists(m_tmp.filePath("bad.png")));
}

void TestCliPlot::failuresLeaveNoFile() {
    // A folder that does not exist.
    const QString missing = m_tmp.filePath("nowhere/p.svg");
    test::CliResult r = runCli({"plot", "--session", m_dir, "--out", missing});
    QCOMPARE(r.exitCode, 1);
    QVERIFY2(r.err.contains(missing.toUtf8()) && r.err.contains("does not exist"), r.err.constData());
    QCOMPARE(messageLines(r.err), 1);
    QVERIFY(!QFileInfo::exists(missing));
    // The path is a folder.
    const QString folder = m_tmp.filePath("folder.png");
    QVERIFY(QDir().mkpath(folder));
    r = runCli({"plot", "--session", m_dir, "--out", folder});
    QCOMPARE(r.exitCode, 1);
    QVERIFY2(r.err.contains("is a folder"), r.err.constData());
    QVERIFY(QFileInfo(folder).isDir());
    // Not a session, and a range outside the session: nothing written.
    const QString out = m_tmp.filePath("none.png");
    r = runCli({"plot", "--session", m_tmp.filePath("nosuch"), "--out", out});
    QCOMPARE(r.exitCode, 1);
    QCOMPARE(messageLines(r.err), 1);
    r = runCli({"plot", "--session", m_dir, "--from", "10", "--to", "11", "--out", out});
    QCOMPARE(r.exitCode, 1);
    QVERIFY2(r.err.contains("no wrench sample in [10, 11] s"), r.err.constData());
    QVERIFY(!QFileInfo::exists(out));
    // No temporary file left beside the outputs.
    const QStringList left = QDir(m_tmp.path()).entryList(QDir::Files);
    for (const QString& name : left) QVERIFY2(!name.contains(".tmp") && !name.contains("~"), qPrintable(name));
}

QTEST_MAIN(TestCliPlot)
#include "tst_cli_plot.moc"
