// Issue 11: opening a session whose index is incomplete (a crash, a copy) indexes it on a
// background thread, with progress and Cancel in the status bar, and starts its replay when the
// index is complete; Cancel leaves the session closed and the live rig running. The GUI thread
// keeps running its event loop meanwhile (an hour-long session used to block the window while
// it was scanned).

#include <QDir>
#include <QDockWidget>
#include <QElapsedTimer>
#include <QProgressBar>
#include <QPushButton>
#include <QTemporaryDir>
#include <QTimer>
#include <QtTest>

#include "qtest_ctr.h"  // QCOMPARE on ctrsense enums prints names (the toString trap)

#include "ctr/devices/device.h"
#include "ctr/robot.h"
#include "ctr/session.h"
#include "main_window.h"
#include "widgets/session_timeline.h"

using namespace ctr;
using ctr::gui::MainWindow;
using ctr::gui::MainWindowOptions;

namespace {

constexpr int kRows = 400'000;  // 400 index blocks; 100 s at 4 kHz

/// Removes the session's index sidecars (as after a crash before the first was written).
bool dropIndexes(const QString& dir) {
    bool ok = true;
    for (const QString& f : QDir(dir).entryList({"*.index"}, QDir::Files))
        ok = QFile::remove(QDir(dir).filePath(f)) && ok;
    return ok && QDir(dir).entryList({"*.index"}, QDir::Files).isEmpty();
}

}  // namespace

class TestSessionOpen : public QObject {
    Q_OBJECT
private slots:
    void initTestCase();
    void cancelLeavesTheSessionClosed();
    void indexedInTheBackgroundThenReplayed();
    void sessionOptionIndexesFirst();

private:
    MainWindowOptions options(const QString& ini) const {
        MainWindowOptions o;
        o.settingsPath = m_tmp.filePath(ini);
        o.realisticNoise = false;
        return o;
    }
    QTemporaryDir m_tmp;
    QString m_dir;
};

void TestSessionOpen::initTestCase() {
    qputenv("CTRSENSE_PLUGIN_PATH", CTRSENSE_BINARY_DIR "/plugins");
    QVERIFY(m_tmp.isValid());
    m_dir = m_tmp.filePath("long");
    session::SessionInfo info;
    info.startUtc = session::utcNow();
    info.robot = loadRobotFile(CTRSENSE_SOURCE_DIR "/resources/robots/robot-paper-two-tube.json");
    info.estimator.sampleRateHz = 4000;
    session::SessionWriter w(m_dir.toStdString(), info, {});
    for (int i = 0; i < kRows; ++i) {
        WrenchSample s;
        s.sequence = i;
        s.t = i * 2.5e-4;
        s.hostNs = std::int64_t{i} * 250'000;
        s.raw_S.force = Vec3(1e-3 * std::sin(i * 1e-3), 0, -0.05 - 1e-8 * i);
        QVERIFY(w.appendWrench(s));
    }
    w.appendConfiguration(0, 0, Configuration::home(2), nullptr);
    QVERIFY(w.close());
}

void TestSessionOpen::cancelLeavesTheSessionClosed() {
    QVERIFY(dropIndexes(m_dir));
    MainWindow w(options("cancel.ini"));
    w.show();
    QTRY_VERIFY_WITH_TIMEOUT(w.source() && w.source()->kind() == QLatin1String("simulator"), 10000);
    QString error;
    QVERIFY2(w.openSession(m_dir, &error), qPrintable(error));
    QVERIFY(w.isIndexingSession());
    auto* cancel = w.findChild<QPushButton*>("session.indexCancel");
    QVERIFY(cancel && cancel->isVisibleTo(&w));
    // A second session meanwhile is refused with the reason.
    QVERIFY(!w.openSession(m_dir, &error));
    QVERIFY2(error.contains("is being indexed"), qPrintable(error));
    cancel->click();
    QTRY_VERIFY_WITH_TIMEOUT(!w.isIndexingSession(), 20000);
    QVERIFY(!cancel->isVisibleTo(&w));
    QVERIFY2(w.messages().join('\n').contains("cancelled: the session is not opened"),
             qPrintable(w.messages().join('\n')));
    // Closed cleanly: no session, no timeline, the live rig still running and estimating.
    QVERIFY(w.sessionPath().isEmpty());
    QCOMPARE(w.source()->kind(), QStringLiteral("simulator"));
    QVERIFY(!w.findChild<QDockWidget*>("dock.timeline")->isVisible());
    const std::int64_t before = w.latestSnapshot().samples;
    QTRY_VERIFY_WITH_TIMEOUT(w.latestSnapshot().samples > before + 100, 10000);
    // What was indexed before the cancel stays a valid prefix: the session opens later.
    session::Session reopened(m_dir.toStdString());
    QVERIFY(!reopened.indexesComplete());
}

void TestSessionOpen::indexedInTheBackgroundThenReplayed() {
    QVERIFY(dropIndexes(m_dir));
    MainWindow w(options("open.ini"));
    w.show();
    QTRY_VERIFY_WITH_TIMEOUT(w.source() && w.source()->kind() == QLatin1String("simulator"), 10000);
    // The event loop keeps running while the thread indexes: a 10 ms timer ticks meanwhile.
    int ticks = 0;
    QTimer tick;
    tick.setInterval(10);
    connect(&tick, &QTimer::timeout, [&] { ++ticks; });
    tick.start();
    QElapsedTimer clock;
    clock.start();
    QString error;
    QVERIFY2(w.openSession(m_dir, &error), qPrintable(error));
    const qint64 openMs = clock.elapsed();
    QVERIFY(w.isIndexingSession());
    QVERIFY(w.sessionPath().isEmpty());  // not open until indexed
    auto* bar = w.findChild<QProgressBar*>("session.indexProgress");
    QVERIFY(bar && bar->isVisibleTo(&w));
    QTRY_VERIFY_WITH_TIMEOUT(!w.isIndexingSession(), 60000);
    const qint64 indexMs = clock.elapsed();
    qInfo("%d rows: openSession returned in %lld ms, indexed and opened after %lld ms, the GUI "
          "thread's timer ticked %d times meanwhile",
          kRows, static_cast<long long>(openMs), static_cast<long long>(indexMs), ticks);
    QVERIFY(ticks >= 2);
    QVERIFY(!bar->isVisibleTo(&w));
    // Open, indexed, replaying.
    QCOMPARE(w.sessionPath(), m_dir);
    QCOMPARE(w.source()->kind(), QStringLiteral("replay"));
    QVERIFY(session::Session(m_dir.toStdString()).indexesComplete());
    QCOMPARE(w.timeline()->strip()->t1(), (kRows - 1) * 2.5e-4);
    QTRY_VERIFY_WITH_TIMEOUT(w.latestSnapshot().sequence >= 0, 10000);
}

void TestSessionOpen::sessionOptionIndexesFirst() {
    // ctrsense --session DIR on a session without its index: the window comes up at once, the
    // replay starts once the index is complete.
    QVERIFY(dropIndexes(m_dir));
    MainWindowOptions o = options("startup.ini");
    o.sessionPath = m_dir;
    MainWindow w(o);
    w.show();
    QVERIFY(w.isIndexingSession());
    QTRY_VERIFY_WITH_TIMEOUT(!w.isIndexingSession(), 60000);
    QCOMPARE(w.sessionPath(), m_dir);
    QTRY_VERIFY_WITH_TIMEOUT(w.source() && w.source()->kind() == QLatin1String("replay"), 10000);
    QVERIFY(session::Session(m_dir.toStdString()).indexesComplete());
}

QTEST_MAIN(TestSessionOpen)
#include "tst_session_open.moc"
