// The measurements of `ctrsense --benchmark` (label app): percentiles by linear interpolation,
// the JSON line carries every field the issue names, the RSS reader reads something. And the
// ctrsense executable's command line (issue 8): usage errors exit 2 naming the option, files
// it cannot use (robot, settings, screenshot) exit 1 with the reason, like ctrsense-cli.
#include <QJsonDocument>
#include <QJsonObject>
#include <QFile>
#include <QProcess>
#include <QTemporaryDir>
#include <cmath>
#include <sys/stat.h>
#include <limits>
#include <QThread>
#include <QtTest>

#include "run_stats.h"

using namespace ctr::gui;

class TestRunStats : public QObject {
    Q_OBJECT
private slots:
    void percentiles();
    void jsonLine();
    void residentMemory();
    void profilerNamesTheLongestEvent();
    void framePacer();
    void commandLineErrors_data();
    void commandLineErrors();
    void fileErrors_data();
    void fileErrors();

private:
    QTemporaryDir m_dir;
};

namespace {
struct Run {
    int exitCode = -1;
    QString err;
};
/// Runs the ctrsense executable on the offscreen platform with `args`.
Run runGui(const QStringList& args) {
    QProcess p;
    QProcessEnvironment env = QProcessEnvironment::systemEnvironment();
    env.insert("QT_QPA_PLATFORM", "offscreen");
    p.setProcessEnvironment(env);
    p.start(CTRSENSE_GUI, args);
    Run r;
    if (!p.waitForFinished(60000)) {
        p.kill();
        p.waitForFinished();
        return r;
    }
    if (p.exitStatus() == QProcess::NormalExit) r.exitCode = p.exitCode();
    r.err = QString::fromUtf8(p.readAllStandardError());
    return r;
}
}  // namespace

namespace {
/// Takes `ms` milliseconds over each posted event of type User.
class SlowReceiver : public QObject {
public:
    int ms = 0;
    QObject* nested = nullptr;  ///< sent a User event from inside this one's
    bool event(QEvent* e) override {
        if (e->type() != QEvent::User) return QObject::event(e);
        QThread::msleep(static_cast<unsigned long>(ms));
        if (nested) {
            QEvent inner(QEvent::User);
            QCoreApplication::sendEvent(nested, &inner);
        }
        return true;
    }
};
}  // namespace

void TestRunStats::percentiles() {
    std::vector<double> v;
    for (int i = 100; i >= 1; --i) v.push_back(i);  // unsorted on purpose
    // Position p/100 * (n - 1) between sorted values: p50 -> 50.5, p99 -> 99.01 (exact in binary
    // to 1e-12), p0 / p100 the extremes; empty -> 0.
    QVERIFY(std::abs(percentile(v, 50) - 50.5) < 1e-12);
    QVERIFY(std::abs(percentile(v, 99) - 99.01) < 1e-12);
    QCOMPARE(percentile(v, 0), 1.0);
    QCOMPARE(percentile(v, 100), 100.0);
    QCOMPARE(percentile({}, 50), 0.0);
}

void TestRunStats::jsonLine() {
    RunStats s;
    s.samples = 80000;
    s.estimates = 79990;
    s.skipped = 10;
    s.frames = 600;
    s.seconds = 10;
    s.latencyMs = {10, 20, 30};
    s.maxGuiBlockMs = 12.5;
    s.guiBlocksOver50Ms = 0;
    s.rssStartMb = 200;
    s.rssEndMb = 201;
    s.rssHalfMb = 200.5;
    s.plotDropped = 7;
    s.longestEventMs = 31.5;
    s.longestEvent = "QWidgetWindow 'main' \"UpdateRequest\" \\";  // quotes, backslash escaped
    const QJsonObject j = QJsonDocument::fromJson(QByteArray::fromStdString(s.toJson())).object();
    for (const char* key : {"samples", "estimates", "skipped", "fps", "latency_p50_ms",
                            "latency_p99_ms", "max_gui_block_ms", "rss_mb_start", "rss_mb_end",
                            "gui_blocks_over_50ms", "plot_dropped", "longest_event_ms", "rss_mb_half",
                            "longest_event"})
        QVERIFY2(j.contains(key), key);
    QCOMPARE(j["samples"].toInt(), 80000);
    QCOMPARE(j["skipped"].toInt(), 10);
    QCOMPARE(j["fps"].toDouble(), 60.0);
    QCOMPARE(j["latency_p50_ms"].toDouble(), 20.0);
    QCOMPARE(j["plot_dropped"].toInt(), 7);
    QCOMPARE(j["rss_mb_half"].toDouble(), 200.5);
    QCOMPARE(j["longest_event_ms"].toDouble(), 31.5);
    QCOMPARE(j["longest_event"].toString(), QString::fromStdString(s.longestEvent));
}

void TestRunStats::residentMemory() {
    const double mb = residentMegabytes();
    QVERIFY2(mb > 1 && mb < 100000, qPrintable(QString::number(mb)));  // this process is alive
}

void TestRunStats::profilerNamesTheLongestEvent() {
    auto* app = static_cast<ProfiledApplication*>(QCoreApplication::instance());
    SlowReceiver fast, slow, inner;
    fast.setObjectName("fast");
    slow.setObjectName("slow");
    fast.ms = 1;
    slow.ms = 45;
    inner.ms = 5;  // over the 2 ms a nested event needs to be named in a slow event's line
    slow.nested = &inner;
    app->slowMs = 30;
    app->startProfiling();
    QCoreApplication::postEvent(&fast, new QEvent(QEvent::User));
    QCoreApplication::postEvent(&slow, new QEvent(QEvent::User));
    QCoreApplication::postEvent(&fast, new QEvent(QEvent::User));
    QCoreApplication::processEvents();
    app->stopProfiling();
    // A sleep lasts at least what it asked for: a lower bound, never a timing race.
    QVERIFY2(app->longestEventMs() >= 45, qPrintable(QString::number(app->longestEventMs())));
    QCOMPARE(QString::fromStdString(app->longestEvent()), QString("QObject 'slow' User"));
    QCOMPARE(app->slowEvents().size(), std::size_t(1));
    // "t=... ms: 50.1 ms QObject 'slow' User [QObject User 5.1 ms]": what it spent time in.
    const QString line = QString::fromStdString(app->slowEvents()[0]);
    QVERIFY2(line.contains("QObject 'slow' User [QObject User "), qPrintable(line));
    QVERIFY2(line.endsWith(" ms]"), qPrintable(line));
    QVERIFY(app->longestEventMs() >= 50);  // its own 45 ms and the nested 5 ms
    // The per-kind summary counts the nested event at depth 1.
    bool nestedCounted = false;
    for (const std::string& k : app->summary(20))
        nestedCounted = nestedCounted || QString::fromStdString(k).startsWith("depth 1  QObject");
    QVERIFY(nestedCounted);
    // Stopped: nothing more is recorded.
    QCoreApplication::postEvent(&slow, new QEvent(QEvent::User));
    QCoreApplication::processEvents();
    QCOMPARE(app->slowEvents().size(), std::size_t(1));
}

void TestRunStats::framePacer() {
    // Interval = mean repaint cost / 0.6, rounded, within [16, 30] ms.
    FramePacer p;
    QCOMPARE(p.intervalMs(), FramePacer::kMinIntervalMs);  // nothing measured: 60 Hz
    p.addRepaint(5);
    QCOMPARE(p.intervalMs(), 16);  // 8.3 ms wanted: the 60 Hz floor
    FramePacer q;
    q.addRepaint(12);
    QCOMPARE(q.intervalMs(), 20);  // 12 / 0.6
    // A single slow repaint moves the mean by 5 % of the difference: 12 + 0.05 * 88 = 16.4.
    q.addRepaint(100);
    QVERIFY(std::abs(q.meanRepaintMs() - 16.4) < 1e-12);
    QCOMPARE(q.intervalMs(), 27);  // 27.33
    // Lasting costs converge: 200 repaints of 15 ms leave the mean within 1e-3 ms of 15.
    for (int i = 0; i < 200; ++i) q.addRepaint(15);
    QVERIFY(std::abs(q.meanRepaintMs() - 15) < 1e-3);
    QCOMPARE(q.intervalMs(), 25);
    // Very slow drawing: never under ~33 frames/s' interval.
    for (int i = 0; i < 200; ++i) q.addRepaint(40);
    QCOMPARE(q.intervalMs(), FramePacer::kMaxIntervalMs);
    // Garbage is ignored.
    const double before = q.meanRepaintMs();
    q.addRepaint(std::numeric_limits<double>::quiet_NaN());
    q.addRepaint(-3);
    QCOMPARE(q.meanRepaintMs(), before);
}

void TestRunStats::commandLineErrors_data() {
    QTest::addColumn<QStringList>("args");
    QTest::addColumn<QString>("message");
    QTest::newRow("presentation") << QStringList{"--view-presentation", "vulkan"}
                                  << "--view-presentation must be gl, image or auto, got 'vulkan'";
    QTest::newRow("rate") << QStringList{"--rate", "9000"}
                          << "--rate must be a number in 1..8000 Hz, got '9000'";
    QTest::newRow("benchmark") << QStringList{"--benchmark", "-3"}
                               << "--benchmark needs a positive number of seconds";
    QTest::newRow("rate NaN") << QStringList{"--rate", "nan"}
                              << "--rate must be a number in 1..8000 Hz, got 'nan'";
    QTest::newRow("benchmark inf") << QStringList{"--benchmark", "inf"}
                                   << "--benchmark needs a positive number of seconds";
    // Issue 8: like ctrsense-cli, not Qt's message with exit code 1.
    QTest::newRow("unknown option") << QStringList{"--bogus"} << "unknown option '--bogus'";
    QTest::newRow("unknown short option") << QStringList{"-x"} << "unknown option '-x'";
    QTest::newRow("missing value") << QStringList{"--demo", "--rate"}
                                   << "option --rate needs a value";
    QTest::newRow("value of a switch") << QStringList{"--demo=yes"}
                                       << "option --demo takes no value";
    QTest::newRow("empty file name") << QStringList{"--robot="} << "--robot needs a file name";
    QTest::newRow("bad value") << QStringList{"--rate", "fast"}
                               << "--rate must be a number in 1..8000 Hz, got 'fast'";
    QTest::newRow("argument") << QStringList{"robot.json"} << "unexpected argument 'robot.json'";
    // One value must not silently win over the other.
    QTest::newRow("repeated option") << QStringList{"--rate", "100", "--rate", "200"}
                                     << "option --rate is given twice";
    QTest::newRow("repeated option, = form") << QStringList{"--rate=100", "--demo", "--rate", "100"}
                                             << "option --rate is given twice";
    QTest::newRow("repeated switch") << QStringList{"--no-noise", "--no-noise"}
                                     << "option --no-noise is given twice";
    // Usage comes before files: a bad option with a missing robot is a usage error.
    QTest::newRow("usage before files") << QStringList{"--robot", "/nonexistent.json", "--bogus"}
                                        << "unknown option '--bogus'";
}

void TestRunStats::commandLineErrors() {
    // Refused before any window exists: exit code 2 and one line naming the option.
    QFETCH(QStringList, args);
    QFETCH(QString, message);
    const Run r = runGui(args);
    QCOMPARE(r.exitCode, 2);
    QVERIFY2(r.err.contains("ctrsense: " + message), qPrintable(r.err));
}

void TestRunStats::fileErrors_data() {
    QVERIFY(m_dir.isValid());
    QTest::addColumn<QStringList>("args");
    QTest::addColumn<QString>("message");
    const QString settings = m_dir.filePath("run.ini");  // never the user's settings
    const QString missing = m_dir.filePath("missing.json");
    QTest::newRow("robot missing")
        << QStringList{"--robot", missing, "--settings", settings}
        << missing + ": cannot open file: No such file or directory";
    // Not the example robot with exit 0 (as before issue 8): the field and the reason.
    const QString bad = m_dir.filePath("bad.json");
    QFile f(bad);
    QVERIFY(f.open(QIODevice::WriteOnly));
    f.write(R"({"name": 3})");
    f.close();
    QTest::newRow("robot invalid") << QStringList{"--robot", bad, "--settings", settings}
                                   << bad + ": name: ";
    QTest::newRow("robot is a directory")
        << QStringList{"--robot", m_dir.path(), "--settings", settings}
        << m_dir.path() + ": is a directory, not a regular file";
    // Settings: a regular file of at most 16 MiB. A FIFO would block the GUI thread on its
    // first read; it is refused before.
    const QString fifo = m_dir.filePath("settings.fifo");
    QCOMPARE(::mkfifo(QFile::encodeName(fifo).constData(), 0600), 0);
    QTest::newRow("settings FIFO") << QStringList{"--settings", fifo}
                                   << "settings " + fifo + ": is a FIFO (named pipe), not a regular file";
    QTest::newRow("settings directory") << QStringList{"--settings", m_dir.path()}
                                        << "settings " + m_dir.path() + ": is a directory";
    const QString big = m_dir.filePath("big.ini");
    QFile b(big);
    QVERIFY(b.open(QIODevice::WriteOnly));
    QVERIFY(b.resize((16 << 20) + 1));
    b.close();
    QTest::newRow("settings over 16 MiB") << QStringList{"--settings", big}
                                          << "settings " + big + ": 16777217 bytes, more than the 16 MiB limit";
    // Screenshots: checked before the window starts, and written as PNG after 2 s.
    QTest::newRow("screenshot directory missing")
        << QStringList{"--screenshot", "/nonexistent-ctrsense-dir/shot.png", "--settings", settings}
        << "/nonexistent-ctrsense-dir/shot.png: directory /nonexistent-ctrsense-dir does not exist";
    QTest::newRow("screenshot not PNG")
        << QStringList{"--screenshot", m_dir.filePath("shot.jpg"), "--settings", settings}
        << m_dir.filePath("shot.jpg") + ": the screenshot is a PNG image; the name must end in .png";
    // /proc takes no new files, even from root: the write itself fails, after the window ran.
    QTest::newRow("screenshot unwritable")
        << QStringList{"--screenshot", "/proc/ctrsense-shot.png", "--settings", settings}
        << "/proc/ctrsense-shot.png: Cannot open device for writing";
}

void TestRunStats::fileErrors() {
    // Files the app cannot use: exit code 1 and the reason, naming the file.
    QFETCH(QStringList, args);
    QFETCH(QString, message);
    const Run r = runGui(args);
    QCOMPARE(r.exitCode, 1);
    QVERIFY2(r.err.contains("ctrsense: " + message), qPrintable(r.err));
}

// The application is the profiled one (the benchmark's), so the profiler test can use it.
int main(int argc, char** argv) {
    ProfiledApplication app(argc, argv);
    TestRunStats t;
    return QTest::qExec(&t, argc, argv);
}
#include "tst_run_stats.moc"
