// Tests of the session recorder (issue 11): a live run recorded through the worker's tap reads
// back sample for sample, bit-equal; a disk that fills up stops the writing with the file named,
// keeps what was written, and the estimator keeps estimating.

#include <QSignalSpy>
#include <QTemporaryDir>
#include <QtTest>

#include <sys/resource.h>
#include <signal.h>

#include <bit>
#include <cmath>
#include <random>
#include <vector>

#include "ctr/session.h"
#include "estimator_worker.h"
#include "fake_device.h"
#include "record_tap.h"
#include "session_recorder.h"
#include "test_robots.h"

using namespace ctr;
using ctr::pipeline::EstimatorWorker;
using ctr::pipeline::SessionRecorder;
using ctr::pipeline::WorkerSettings;
using ctr::test::FakeDevice;

namespace {

constexpr int kTimeoutMs = 60000;

const Snapshot& latest(EstimatorWorker& w) {
    w.output().update();
    return w.output().front();
}

bool same(double a, double b) {
    return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b) ||
           (std::isnan(a) && std::isnan(b));
}

/// n samples at 8 kHz on the host clock from t0Ns, values from a seeded generator, a NaN and
/// flags here and there.
std::vector<WrenchSample> script(int n, std::int64_t t0Ns) {
    std::mt19937_64 rng(11);
    std::normal_distribution<double> f(0.0, 0.05), m(0.0, 2e-3);
    std::vector<WrenchSample> s(static_cast<std::size_t>(n));
    for (int k = 0; k < n; ++k) {
        WrenchSample& w = s[static_cast<std::size_t>(k)];
        w.sequence = k;
        w.t = k / 8000.0;
        w.hostNs = t0Ns + std::int64_t{k} * 125'000;
        w.raw_S.force = Vec3(f(rng), f(rng), -0.1 + f(rng));
        w.raw_S.moment = Vec3(m(rng), m(rng), m(rng));
        if (k % 1009 == 5) w.raw_S.moment.y() = std::numeric_limits<double>::quiet_NaN();
        if (k % 333 == 0) w.flags = SampleFlag::Saturated;
    }
    return s;
}

session::SessionInfo info() {
    session::SessionInfo i;
    i.robot = test::paperTwoTubeRobot();
    i.notes = "tst_session_recorder";
    return i;
}

}  // namespace

class TestSessionRecorder : public QObject {
    Q_OBJECT

private slots:
    void recordedSessionReadsBackBitEqual();
    void fullDiskStopsTheWritingNotTheEstimator();
    void refusesAFolderInUse();
    void tareInForceAtTheStartIsTheFirstTareEvent();
};

void TestSessionRecorder::recordedSessionReadsBackBitEqual() {
    QTemporaryDir tmp;
    const QString dir = tmp.filePath("s");
    const int n = 40000;
    FakeDevice dev;
    dev.script = script(n, steadyNowNs() + 50'000'000);
    WorkerSettings settings;
    EstimatorWorker worker(test::paperTwoTubeRobot(), settings);
    QVERIFY(worker.attach(&dev));
    QVERIFY(worker.start());
    SessionRecorder recorder(worker);
    SessionRecorder::Options o;
    o.estimates = true;
    o.initialConfiguration = Configuration::home(2);
    QString error;
    QVERIFY2(recorder.start(dir, info(), o, &error), qPrintable(error));
    recorder.addEvent("note", "user", "a note, quoted \"here\"");
    QVERIFY(dev.start());
    QTRY_VERIFY_WITH_TIMEOUT(latest(worker).samples == n, kTimeoutMs);
    const SessionRecorder::Status st = recorder.stop();
    worker.stop();
    dev.stop();
    QVERIFY2(!st.failed, qPrintable(st.error));
    QCOMPARE(st.wrenchRows, std::uint64_t(n));
    QCOMPARE(st.estimateRows + std::uint64_t(latest(worker).skipped), std::uint64_t(n));
    QCOMPARE(st.lost, std::int64_t{0});
    QCOMPARE(st.eventRows, std::uint64_t{3});  // start, the note, stop

    session::Session s(dir.toStdString());
    QVERIFY(s.indexesComplete());
    QVERIFY(s.warnings().empty());
    const session::SessionInfo back = s.info();
    QCOMPARE(QString::fromStdString(back.notes), QStringLiteral("tst_session_recorder"));
    const std::int64_t start = back.startSteadyNs;
    QCOMPARE(s.wrench().rowCount(), std::uint64_t(n));
    std::vector<double> rows;
    for (std::size_t b = 0; b < s.wrench().blockCount(); ++b) s.wrench().readBlock(b, rows);
    const std::size_t c = s.wrench().columns();
    for (int k = 0; k < n; ++k) {
        const WrenchSample& w = dev.script[static_cast<std::size_t>(k)];
        const double* r = &rows[static_cast<std::size_t>(k) * c];
        QVERIFY(same(r[0], static_cast<double>(w.hostNs - start) * 1e-9));
        for (int a = 0; a < 3; ++a) {
            QVERIFY(same(r[1 + a], w.raw_S.force[a]));
            QVERIFY(same(r[4 + a], w.raw_S.moment[a]));
        }
        QCOMPARE(r[7], double(k));
        QCOMPARE(r[8], double(w.flags));
        QVERIFY(same(r[9], w.t));
    }
    // The configuration in force at the start, and the note.
    QVERIFY(s.config());
    QCOMPARE(s.config()->rowCount(), std::uint64_t{1});
    const auto events = s.readEvents();
    QCOMPARE(events.size(), std::size_t{3});
    QCOMPARE(QString::fromStdString(events[1].message), QStringLiteral("a note, quoted \"here\""));
    QCOMPARE(QString::fromStdString(events[2].kind), QStringLiteral("stop"));
    // Estimates: one row per sample not skipped; ok rows have a tip, others none.
    QVERIFY(s.estimates());
    QCOMPARE(s.estimates()->rowCount(), st.estimateRows);
}

void TestSessionRecorder::fullDiskStopsTheWritingNotTheEstimator() {
    QTemporaryDir tmp;
    const QString dir = tmp.filePath("full");
    FakeDevice dev;
    dev.endless = true;
    dev.stampEndless = true;
    EstimatorWorker worker(test::paperTwoTubeRobot(), WorkerSettings{});
    QVERIFY(worker.attach(&dev));
    QVERIFY(worker.start());
    SessionRecorder recorder(worker);
    QSignalSpy failed(&recorder, &SessionRecorder::failed);
    QString error;
    QVERIFY(recorder.start(dir, info(), {}, &error));
    QVERIFY(dev.start());
    QTRY_VERIFY_WITH_TIMEOUT(recorder.status().wrenchRows > 2000, kTimeoutMs);
    // A file-size limit 100 kB past what is written stands in for a full disk (write() fails
    // with EFBIG as with ENOSPC). Nothing else of this process writes to a file meanwhile.
    ::signal(SIGXFSZ, SIG_IGN);
    rlimit old{};
    ::getrlimit(RLIMIT_FSIZE, &old);
    const rlim_t size = static_cast<rlim_t>(QFileInfo(dir + "/wrench.csv").size());
    rlimit lim{size + 100'000, old.rlim_max};
    ::setrlimit(RLIMIT_FSIZE, &lim);
    QTRY_VERIFY_WITH_TIMEOUT(failed.count() == 1, kTimeoutMs);
    const std::int64_t samplesAtFailure = latest(worker).samples;
    QTest::qWait(300);
    ::setrlimit(RLIMIT_FSIZE, &old);
    const QString message = failed.at(0).at(0).toString();
    QVERIFY2(message.contains("wrench.csv: cannot write: File too large") &&
                 message.contains("what was written is kept"),
             qPrintable(message));
    // The live view goes on: the worker keeps taking and estimating samples.
    QVERIFY(latest(worker).samples > samplesAtFailure + 500);
    QVERIFY(latest(worker).estimates > 0);
    const SessionRecorder::Status st = recorder.stop();
    worker.stop();
    dev.stop();
    QVERIFY(st.failed);
    QVERIFY(st.error.contains("wrench.csv"));
    // What was written before opens; its rows are the device's first samples, in order.
    session::Session s(dir.toStdString());
    QVERIFY(s.buildIndexes());
    const std::uint64_t rows = s.wrench().rowCount();
    qInfo("rows kept after the disk filled: %llu", static_cast<unsigned long long>(rows));
    QVERIFY(rows > 2000);
    std::vector<double> cells;
    for (std::size_t b = 0; b < s.wrench().blockCount(); ++b) s.wrench().readBlock(b, cells);
    const std::size_t c = s.wrench().columns();
    const double first = cells[7];
    for (std::uint64_t k = 0; k < rows; ++k) QCOMPARE(cells[k * c + 7], first + double(k));
}

void TestSessionRecorder::refusesAFolderInUse() {
    QTemporaryDir tmp;
    QFile f(tmp.filePath("x.txt"));
    QVERIFY(f.open(QIODevice::WriteOnly));
    f.close();
    FakeDevice dev;
    EstimatorWorker worker(test::paperTwoTubeRobot(), WorkerSettings{});
    QVERIFY(worker.attach(&dev));
    SessionRecorder recorder(worker);
    QString error;
    QVERIFY(!recorder.start(tmp.path(), info(), {}, &error));
    QVERIFY2(error.endsWith("exists and is not empty"), qPrintable(error));
    QVERIFY(!recorder.isRecording());
}

QTEST_GUILESS_MAIN(TestSessionRecorder)
#include "tst_session_recorder.moc"

void TestSessionRecorder::tareInForceAtTheStartIsTheFirstTareEvent() {
    // Tared before recording: events.csv starts with that tare, stamped with the sample it was
    // applied after (before the start, t < 0), so every recorded sample replays tared.
    FakeDevice dev;
    dev.endless = true;
    dev.stampEndless = true;
    dev.endlessRaw_S.force = Vec3(0.2, -0.1, 0.3);  // a bias the model does not explain
    dev.endlessRaw_S.moment = Vec3(1e-3, 2e-3, -1e-3);
    WorkerSettings settings;
    settings.tareSamples = 100;
    EstimatorWorker worker(test::paperTwoTubeRobot(), settings);
    QVERIFY(worker.attach(&dev));
    QVERIFY(!worker.tareInForce().set);
    QSignalSpy applied(&worker, &EstimatorWorker::tareApplied);
    QVERIFY(worker.start());
    QVERIFY(dev.start());
    worker.requestTare();
    QTRY_COMPARE_WITH_TIMEOUT(applied.count(), 1, kTimeoutMs);
    const Wrench tare_B = applied.at(0).at(0).value<Wrench>();
    const qint64 appliedNs = applied.at(0).at(1).value<qint64>();
    const EstimatorWorker::TareInForce inForce = worker.tareInForce();
    QVERIFY(inForce.set);
    QCOMPARE(inForce.sinceHostNs, appliedNs);
    QVERIFY((inForce.tare_B.force - tare_B.force).norm() == 0 && (inForce.tare_B.moment - tare_B.moment).norm() == 0);
    QVERIFY(tare_B.force.norm() > 0.1);

    QTemporaryDir tmp;
    SessionRecorder recorder(worker);
    QString error;
    QVERIFY2(recorder.start(tmp.filePath("tared"), info(), {}, &error), qPrintable(error));
    const std::int64_t samplesAtStart = latest(worker).samples;
    QTRY_VERIFY_WITH_TIMEOUT(latest(worker).samples > samplesAtStart + 500, kTimeoutMs);
    const SessionRecorder::Status st = recorder.stop();
    QVERIFY2(!st.failed, qPrintable(st.error));

    session::Session s(tmp.filePath("tared").toStdString());
    const auto events = s.readEvents();
    QVERIFY(events.size() >= 3);
    QCOMPARE(QString::fromStdString(events[0].kind), QStringLiteral("tare"));
    QVERIFY(events[0].values.has_value());
    const double tareT = static_cast<double>(appliedNs - s.info().startSteadyNs) * 1e-9;
    QCOMPARE(events[0].t, tareT);
    QVERIFY(events[0].t < 0);
    QVERIFY((events[0].values->force - tare_B.force).norm() < 1e-12);
    QVERIFY((events[0].values->moment - tare_B.moment).norm() < 1e-12);
    QCOMPARE(QString::fromStdString(events[1].kind), QStringLiteral("start"));
    const auto tares = session::recordedTares(events);
    QCOMPARE(tares.size(), std::size_t{1});
    // Every recorded sample comes after it: in force for all of them.
    QVERIFY(s.wrench().rowCount() > 0);
    QVERIFY(s.wrench().firstT() > tares[0].t);

    // Cleared: the next recording has no tare event.
    worker.clearTare();
    QTRY_VERIFY_WITH_TIMEOUT(!worker.tareInForce().set, kTimeoutMs);
    QVERIFY2(recorder.start(tmp.filePath("untared"), info(), {}, &error), qPrintable(error));
    recorder.stop();
    worker.stop();
    dev.stop();
    session::Session u(tmp.filePath("untared").toStdString());
    QVERIFY(session::recordedTares(u.readEvents()).empty());
}
