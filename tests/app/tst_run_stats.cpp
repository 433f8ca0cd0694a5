// The measurements of `ctrsense --benchmark` (label app): percentiles by linear interpolation,
// the JSON line carries every field the issue names, the RSS reader reads something.
#include <QJsonDocument>
#include <QJsonObject>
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
};

namespace {
/// Takes `ms` milliseconds over each posted event of type User.
class SlowReceiver : public QObject {
public:
    int ms = 0;
    bool event(QEvent* e) override {
        if (e->type() != QEvent::User) return QObject::event(e);
        QThread::msleep(static_cast<unsigned long>(ms));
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
    s.plotDropped = 7;
    s.longestEventMs = 31.5;
    s.longestEvent = "QWidgetWindow 'main' \"UpdateRequest\" \\";  // quotes, backslash escaped
    const QJsonObject j = QJsonDocument::fromJson(QByteArray::fromStdString(s.toJson())).object();
    for (const char* key : {"samples", "estimates", "skipped", "fps", "latency_p50_ms",
                            "latency_p99_ms", "max_gui_block_ms", "rss_mb_start", "rss_mb_end",
                            "gui_blocks_over_50ms", "plot_dropped", "longest_event_ms",
                            "longest_event"})
        QVERIFY2(j.contains(key), key);
    QCOMPARE(j["samples"].toInt(), 80000);
    QCOMPARE(j["skipped"].toInt(), 10);
    QCOMPARE(j["fps"].toDouble(), 60.0);
    QCOMPARE(j["latency_p50_ms"].toDouble(), 20.0);
    QCOMPARE(j["plot_dropped"].toInt(), 7);
    QCOMPARE(j["longest_event_ms"].toDouble(), 31.5);
    QCOMPARE(j["longest_event"].toString(), QString::fromStdString(s.longestEvent));
}

void TestRunStats::residentMemory() {
    const double mb = residentMegabytes();
    QVERIFY2(mb > 1 && mb < 100000, qPrintable(QString::number(mb)));  // this process is alive
}

void TestRunStats::profilerNamesTheLongestEvent() {
    auto* app = static_cast<ProfiledApplication*>(QCoreApplication::instance());
    SlowReceiver fast, slow;
    fast.setObjectName("fast");
    slow.setObjectName("slow");
    fast.ms = 1;
    slow.ms = 45;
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
    QVERIFY(QString::fromStdString(app->slowEvents()[0]).endsWith("QObject 'slow' User"));
    // Stopped: nothing more is recorded.
    QCoreApplication::postEvent(&slow, new QEvent(QEvent::User));
    QCoreApplication::processEvents();
    QCOMPARE(app->slowEvents().size(), std::size_t(1));
}

// The application is the profiled one (the benchmark's), so the profiler test can use it.
int main(int argc, char** argv) {
    ProfiledApplication app(argc, argv);
    TestRunStats t;
    return QTest::qExec(&t, argc, argv);
}
#include "tst_run_stats.moc"
