// The JR3 device (ctr/devices/jr3_device.h, issue 10) against a fake board behind the Jr3Io seam
// (fake_jr3_board.h): scaling of every filter in both ioctl numberings (exact in binary: compared
// to 1e-12), the left-handed frame, the wrong numbering and an absent device refused at start
// with the reason, saturation and the DSP error word flagged and reported, an unplugged board
// (Reconnecting, reopened, the sequence going on), the DSP's zero offsets, deadline pacing (t on
// the slot grid, the rate), stop() at a low rate, and the plugin from the build tree.
#include <QSignalSpy>
#include <QtTest>

#include "qtest_ctr.h"  // QCOMPARE on ctrsense enums prints names (the toString trap)

#include <cmath>
#include <vector>

#include "ctr/devices/device_registry.h"
#include "ctr/devices/device_uri.h"
#include "ctr/devices/jr3_device.h"
#include "fake_device_helpers.h"
#include "fake_jr3_board.h"

using namespace ctr;
using namespace ctr::devices;
using test::FakeJr3Board;

namespace {

const QString kPluginDir = QStringLiteral(CTRSENSE_BINARY_DIR "/plugins");

Jr3Settings settings(int channel, int filter, Jr3IoctlVersion v, double rateHz = 2000) {
    Jr3Settings s;
    s.channel = channel;
    s.filter = filter;
    s.ioctlVersion = v;
    s.rateHz = rateHz;
    return s;
}

/// Pops everything queued into `out`.
void drain(Jr3Device& d, std::vector<WrenchSample>& out) {
    WrenchSample s;
    while (d.wrenches().tryPop(s)) out.push_back(s);
}

/// Waits (processing events) until `n` samples were collected; false on timeout.
bool collect(Jr3Device& d, std::vector<WrenchSample>& out, std::size_t n, int timeoutMs = 10000) {
    QElapsedTimer timer;
    timer.start();
    while (out.size() < n) {
        drain(d, out);
        QCoreApplication::processEvents();
        if (timer.elapsed() > timeoutMs) return false;
        QThread::usleep(500);
    }
    return true;
}

}  // namespace

class TestJr3Device : public QObject {
    Q_OBJECT
private slots:
    void scalesEveryFilter_data();
    void scalesEveryFilter();
    void leftHandedNegatesXAndMx();
    void wrongNumberingIsRefusedWithTheReason();
    void absentDeviceIsRefusedWithItsPath();
    void saturationIsFlaggedAndReported();
    void dspErrorWordIsFlagged();
    void unplugAndReplugReconnects();
    void zeroOffsetsAtStartAndOnRequest();
    void pacedByDeadlines_data();
    void pacedByDeadlines();
    void aStalledReadSkipsTheSlotsItMissed();
    void stopIsPromptAtALowRate();
    void settingsAndSchema();
    void pluginLoadsFromTheBuildTree();
};

void TestJr3Device::scalesEveryFilter_data() {
    QTest::addColumn<int>("version");
    QTest::addColumn<int>("filter");
    for (int v = 0; v < 2; ++v)
        for (int f = 0; f < kJr3Filters; ++f)
            QTest::addRow("%s filter %d", v ? "old" : "new", f) << v << f;
}

void TestJr3Device::scalesEveryFilter() {
    QFETCH(int, version);
    QFETCH(int, filter);
    const auto v = version ? Jr3IoctlVersion::Old : Jr3IoctlVersion::New;
    FakeJr3Board board(v, 2);
    // Channel 1 (its numbers differ between the numberings); every filter distinct counts, so
    // the reading proves which filter was asked.
    for (int f = 0; f < kJr3Filters; ++f)
        board.setCounts(1, f, {{1000 * (f + 1), -2048, 16384}, {-8192, 4096 + f, 0xFFFF}});
    board.setFullScales(1, {{100, 200, 400}, {50, 60, 70}, {0, 0}});
    Jr3Device d(settings(1, filter, v), board);
    QVERIFY2(d.start(), qPrintable(d.lastError()));
    std::vector<WrenchSample> got;
    QVERIFY(collect(d, got, 5));
    d.stop();
    QCOMPARE(board.lastFilter(), filter);
    const double tol = 1e-12;
    for (const WrenchSample& s : got) {
        QVERIFY(std::fabs(s.raw_S.force.x() - 1000.0 * (filter + 1) * 100 / 16384) < tol);
        QVERIFY(std::fabs(s.raw_S.force.y() - (-2048.0 * 200 / 16384)) < tol);  // -25 N
        QVERIFY(std::fabs(s.raw_S.force.z() - 400.0) < tol);                   // full scale
        QVERIFY(std::fabs(s.raw_S.moment.x() - (-8192.0 * 50 / 16384 / 10)) < tol);  // -2.5
        QVERIFY(std::fabs(s.raw_S.moment.y() - (4096.0 + filter) * 60 / 16384 / 10) < tol);
        QVERIFY(std::fabs(s.raw_S.moment.z() - (-1.0 * 70 / 16384 / 10)) < tol);  // 0xFFFF = -1
        QCOMPARE(s.flags, 0u);
    }
    // The gate's full scale: the largest of each vector (N, N·m).
    QCOMPARE(d.fullScale().force, 400.0);
    QCOMPARE(d.fullScale().moment, 7.0);
    QCOMPARE(d.hardwareFullScales().m[2], 70);
}

void TestJr3Device::leftHandedNegatesXAndMx() {
    FakeJr3Board board;
    board.setCounts(0, 0, {{1638, 3276, 4915}, {1638, 3276, 4915}});
    Jr3Settings s = settings(0, 0, Jr3IoctlVersion::New);
    std::vector<WrenchSample> right, left;
    {
        Jr3Device d(s, board);
        QVERIFY(d.start());
        QVERIFY(collect(d, right, 3));
    }
    s.leftHanded = true;
    {
        Jr3Device d(s, board);
        QVERIFY(d.start());
        QVERIFY(collect(d, left, 3));
    }
    QCOMPARE(left[0].raw_S.force.x(), -right[0].raw_S.force.x());
    QCOMPARE(left[0].raw_S.moment.x(), -right[0].raw_S.moment.x());
    QCOMPARE(left[0].raw_S.force.y(), right[0].raw_S.force.y());
    QCOMPARE(left[0].raw_S.force.z(), right[0].raw_S.force.z());
    QCOMPARE(left[0].raw_S.moment.y(), right[0].raw_S.moment.y());
    QCOMPARE(left[0].raw_S.moment.z(), right[0].raw_S.moment.z());
    QVERIFY(right[0].raw_S.force.x() > 9.99 && right[0].raw_S.force.x() < 10.0);
}

void TestJr3Device::wrongNumberingIsRefusedWithTheReason() {
    FakeJr3Board board(Jr3IoctlVersion::New, 2);
    Jr3Device d(settings(1, 0, Jr3IoctlVersion::Old), board);
    QSignalSpy errors(&d, &Device::errorOccurred);
    QVERIFY(!d.start());
    QCOMPARE(d.state(), DeviceState::Error);
    QVERIFY2(d.lastError().contains("GET_FULL_SCALES") && d.lastError().contains("old") &&
                 d.lastError().contains("the other ioctl numbering"),
             qPrintable(d.lastError()));
    QCOMPARE(errors.size(), 1);
    QCOMPARE(board.reads(), std::int64_t{0});
}

void TestJr3Device::absentDeviceIsRefusedWithItsPath() {
    FakeJr3Board board;
    board.unplug();
    Jr3Settings s = settings(0, 0, Jr3IoctlVersion::New);
    s.device = QStringLiteral("/dev/jr3-absent");
    Jr3Device d(s, board);
    QVERIFY(!d.start());
    QVERIFY2(d.lastError().contains("/dev/jr3-absent") && d.lastError().contains("mknod"),
             qPrintable(d.lastError()));
    // The real driver too, on this machine (no JR3 board): refused, never crashes.
    Jr3Settings real = settings(0, 0, Jr3IoctlVersion::New);
    real.device = QStringLiteral("/nonexistent/jr3");
    Jr3Device r(real);
    QVERIFY(!r.start());
    QVERIFY(r.lastError().contains("/nonexistent/jr3"));
}

void TestJr3Device::saturationIsFlaggedAndReported() {
    FakeJr3Board board;
    board.setCounts(0, 0, {{100, 100, 100}, {100, 100, 100}});
    Jr3Device d(settings(0, 0, Jr3IoctlVersion::New), board);
    QSignalSpy errors(&d, &Device::errorOccurred);
    QVERIFY(d.start());
    std::vector<WrenchSample> got;
    QVERIFY(collect(d, got, 20));
    for (const WrenchSample& s : got) QCOMPARE(s.flags, 0u);
    QCOMPARE(errors.size(), 0);
    board.setCounts(0, 0, {{100, 100, 16385}, {100, 100, 100}});  // fz one count past
    got.clear();
    QVERIFY(collect(d, got, 2000));  // 1 s at 2 kHz
    const std::size_t flagged = static_cast<std::size_t>(
        std::count_if(got.begin(), got.end(),
                      [](const WrenchSample& s) { return s.flags == SampleFlag::Saturated; }));
    QVERIFY(flagged >= got.size() - 2);  // the samples read before the change are clean
    QTRY_COMPARE(errors.size(), 1);
    QVERIFY2(errors.at(0).at(0).toString().contains("beyond full scale"),
             qPrintable(errors.at(0).at(0).toString()));
    QCOMPARE(d.state(), DeviceState::Running);
    // Back in range: clean samples at once; "valid again" reported no sooner than 1 s after.
    board.setCounts(0, 0, {{100, 100, 16384}, {100, 100, 100}});
    got.clear();
    QVERIFY(collect(d, got, 3000));
    QVERIFY(got.back().flags == 0u);
    QTRY_COMPARE_WITH_TIMEOUT(errors.size(), 2, 3000);
    QVERIFY(errors.at(1).at(0).toString().contains("valid again"));
    d.stop();
}

void TestJr3Device::dspErrorWordIsFlagged() {
    FakeJr3Board board;
    board.setCounts(0, 0, {{100, 100, 100}, {100, 100, 100}});
    board.setErrorWord(0);
    Jr3Device d(settings(0, 0, Jr3IoctlVersion::New), board);
    QSignalSpy errors(&d, &Device::errorOccurred);
    QVERIFY(d.start());
    std::vector<WrenchSample> got;
    QVERIFY(collect(d, got, 10));
    for (const WrenchSample& s : got) QCOMPARE(s.flags, 0u);
    board.setErrorWord(kJr3WatchDog | kJr3MySaturated);
    got.clear();
    QVERIFY(collect(d, got, 200));
    QCOMPARE(got.back().flags, SampleFlag::DeviceError | SampleFlag::Saturated);
    QTRY_COMPARE(errors.size(), 1);
    const QString m = errors.at(0).at(0).toString();
    QVERIFY2(m.contains("0x8010") && m.contains("watchdog") && m.contains("my saturated"),
             qPrintable(m));
    board.setErrorWord(kJr3SystemBusy);
    got.clear();
    QVERIFY(collect(d, got, 200));
    QCOMPARE(got.back().flags, SampleFlag::DeviceError);
    d.stop();
}

void TestJr3Device::unplugAndReplugReconnects() {
    FakeJr3Board board;
    board.setGenerated(true);
    Jr3Device d(settings(0, 0, Jr3IoctlVersion::New), board);
    QSignalSpy states(&d, &Device::stateChanged);
    QVERIFY(d.start());
    std::vector<WrenchSample> got;
    QVERIFY(collect(d, got, 200));
    board.unplug();
    QTRY_COMPARE(d.state(), DeviceState::Reconnecting);
    QVERIFY2(d.lastError().contains("FILTER0") && d.lastError().contains("No such device"),
             qPrintable(d.lastError()));
    drain(d, got);
    const std::size_t before = got.size();
    QTest::qWait(700);  // at least one failed reopen
    drain(d, got);
    QCOMPARE(got.size(), before);  // nothing pushed while gone
    QElapsedTimer back;
    back.start();
    board.plugIn();
    QTRY_COMPARE_WITH_TIMEOUT(d.state(), DeviceState::Running, 2000);
    const qint64 reconnectMs = back.elapsed();
    qInfo("jr3: reconnected %lld ms after the board came back (reopen every 500 ms)",
          static_cast<long long>(reconnectMs));
    QVERIFY(reconnectMs < 2000);
    QVERIFY(collect(d, got, before + 100));
    d.stop();
    // The sequence goes on without a gap; every sample carries the values of its read.
    for (std::size_t i = 0; i < got.size(); ++i) {
        QCOMPARE(got[i].sequence, static_cast<std::int64_t>(i));
        if (i > 0) QVERIFY(got[i].t > got[i - 1].t);
    }
    QCOMPARE(d.deadlineStats().readErrors, std::int64_t{1});
    QVERIFY(board.opens() >= 2);
}

void TestJr3Device::zeroOffsetsAtStartAndOnRequest() {
    FakeJr3Board board;
    Jr3Settings s = settings(1, 0, Jr3IoctlVersion::Old);
    s.zeroOffsetsAtStart = true;
    FakeJr3Board oldBoard(Jr3IoctlVersion::Old, 2);
    Jr3Device d(s, oldBoard);
    QVERIFY(d.start());
    QTRY_COMPARE(d.zeroOffsetsDone(), std::int64_t{1});
    QCOMPARE(oldBoard.zeroOffsets(1), 1);
    QCOMPARE(oldBoard.zeroOffsets(0), 0);  // only its own channel
    d.requestZeroOffsets();
    QTRY_COMPARE(d.zeroOffsetsDone(), std::int64_t{2});
    QCOMPARE(oldBoard.zeroOffsets(1), 2);
    d.stop();
    // Off by default.
    Jr3Device plain(settings(0, 0, Jr3IoctlVersion::New), board);
    QVERIFY(plain.start());
    std::vector<WrenchSample> got;
    QVERIFY(collect(plain, got, 20));
    QCOMPARE(board.zeroOffsets(0), 0);
}

void TestJr3Device::pacedByDeadlines_data() {
    QTest::addColumn<bool>("sleep");
    QTest::newRow("spin") << false;
    QTest::newRow("sleep") << true;
}

void TestJr3Device::pacedByDeadlines() {
    QFETCH(bool, sleep);
    FakeJr3Board board;
    board.setGenerated(true);
    const double rate = 2000;
    Jr3Settings s = settings(0, 0, Jr3IoctlVersion::New, rate);
    s.pacing = sleep ? Jr3Settings::Pacing::Sleep : Jr3Settings::Pacing::Spin;
    Jr3Device d(s, board);
    QVERIFY(d.start());
    QElapsedTimer timer;
    timer.start();
    QTest::qWait(1000);
    std::vector<WrenchSample> got;
    drain(d, got);
    const double elapsed = double(timer.elapsed()) * 1e-3;
    d.stop();
    drain(d, got);
    const double expected = rate * elapsed;
    const Jr3DeadlineStats st = d.deadlineStats();
    qInfo("jr3 at 2 kHz (%s): %zu samples in %.3f s (expected %.0f), %lld missed, max late %.1f us",
          sleep ? "sleep" : "spin", got.size(), elapsed, expected,
          static_cast<long long>(st.missed),
          double(st.maxLateNs) * 1e-3);
    // Slots taken and missed make the rate, whatever the machine's load; every slot taken is a
    // sample.
    QVERIFY(std::fabs(double(st.deadlines + st.missed) - expected) < 0.05 * expected);
    QCOMPARE(st.deadlines, static_cast<std::int64_t>(got.size()));
    // t lies on the slot grid k / rate (s since start), increasing; values follow the reads.
    const double period = 1.0 / rate;
    for (std::size_t i = 1; i < got.size(); ++i) {
        const double k = (got[i].t - got[0].t) / period;
        QVERIFY(std::fabs(k - std::round(k)) < 1e-6);
        QVERIFY(got[i].t > got[i - 1].t);
        QVERIFY(got[i].hostNs >= got[i - 1].hostNs);
    }
    for (std::size_t i = 0; i < got.size(); ++i) {
        const auto n = static_cast<std::int64_t>(i);
        QVERIFY(std::fabs(got[i].raw_S.force.x() -
                          jr3Force(FakeJr3Board::pattern(n, 0), 100)) < 1e-12);
        QVERIFY(std::fabs(got[i].raw_S.moment.z() -
                          jr3Moment(FakeJr3Board::pattern(n, 5), 70)) < 1e-12);
    }
}

void TestJr3Device::aStalledReadSkipsTheSlotsItMissed() {
    FakeJr3Board board;
    board.setGenerated(true);
    const double rate = 1000;
    Jr3Device d(settings(0, 0, Jr3IoctlVersion::New, rate), board);
    QVERIFY(d.start());
    std::vector<WrenchSample> got;
    QVERIFY(collect(d, got, 100));
    const Jr3DeadlineStats before = d.deadlineStats();
    board.stallNextRead(50'000);  // 50 ms: 50 slots at 1 kHz
    QVERIFY(collect(d, got, got.size() + 200));
    d.stop();
    const Jr3DeadlineStats after = d.deadlineStats();
    const std::int64_t missed = after.missed - before.missed;
    qInfo("jr3: a 50 ms stall at 1 kHz: %lld slots missed", static_cast<long long>(missed));
    QVERIFY2(missed >= 48, qPrintable(QString::number(missed)));
    QVERIFY(after.maxLateNs >= 48'000'000);
    // No burst to catch up: after the stall the samples keep one period apart in t, and one
    // step of t spans the stall.
    int jumps = 0;
    std::size_t afterStall = 0;
    for (std::size_t i = 1; i < got.size(); ++i) {
        QCOMPARE(got[i].sequence, got[i - 1].sequence + 1);  // no gap in the sequence
        const double dt = got[i].t - got[i - 1].t;
        if (dt > 0.040) {
            ++jumps;
            // The stall's slots, skipped: the next sample sits on the slot then due.
            const double skipped = std::round(dt * rate) - 1;
            QVERIFY2(skipped >= 48 && skipped <= 55, qPrintable(QString::number(skipped)));
            afterStall = i;
        } else {
            QVERIFY(dt > 0.5e-3);
        }
    }
    QCOMPARE(jumps, 1);
    // No burst after the stall: in the 5 ms after the first read past it, the reads of about
    // five slots (a burst catching up would read the ~50 skipped ones there).
    int within = 0;
    for (std::size_t i = afterStall; i < got.size(); ++i)
        if (got[i].hostNs - got[afterStall].hostNs < 5'000'000) ++within;
    QVERIFY2(within <= 8, qPrintable(QString::number(within)));
}

void TestJr3Device::stopIsPromptAtALowRate() {
    FakeJr3Board board;
    Jr3Device d(settings(0, 0, Jr3IoctlVersion::New, 1), board);  // one read a second
    QVERIFY(d.start());
    QTest::qWait(100);
    QElapsedTimer timer;
    timer.start();
    d.stop();
    const qint64 ns = timer.nsecsElapsed();
    qInfo("jr3: stop() at 1 Hz took %.2f ms", double(ns) * 1e-6);
    QVERIFY(ns < 50'000'000);
    QCOMPARE(d.state(), DeviceState::Stopped);
}

void TestJr3Device::settingsAndSchema() {
    const QJsonObject defaults = jr3SettingsSchema().defaults();
    const Jr3Settings s = Jr3Settings::fromJson(defaults);
    QCOMPARE(s.device, QStringLiteral("/dev/jr3"));
    QCOMPARE(s.rateHz, 8000.0);
    QVERIFY(s.ioctlVersion == Jr3IoctlVersion::New);
    QCOMPARE(Jr3Settings::fromJson(s.toJson()).toJson(), s.toJson());
    for (const auto& [key, value] : {std::pair{"channel", QJsonValue(4)},
                                     std::pair{"filter", QJsonValue(7)},
                                     std::pair{"rate_hz", QJsonValue(8001)},
                                     std::pair{"ioctl_version", QJsonValue("2")}}) {
        QJsonObject j = defaults;
        j.insert(QLatin1String(key), value);
        try {
            Jr3Settings::fromJson(j);
            QFAIL(key);
        } catch (const DeviceFactory::SettingsError& e) {
            QCOMPARE(QString::fromStdString(e.field()), QLatin1String(key));
        }
    }
}

void TestJr3Device::pluginLoadsFromTheBuildTree() {
    DeviceRegistry registry;
    registry.scan({kPluginDir});
    DeviceFactory* f = registry.factory(QStringLiteral("jr3"));
    QVERIFY2(f, qPrintable(registry.errors().join('\n')));
    const ResolvedDeviceUri r = parseDeviceUri(
        QStringLiteral("jr3:///nonexistent/jr3?channel=2&filter=3&ioctl_version=old"), registry);
    QCOMPARE(r.factory, f);
    QCOMPARE(r.settings.value("device").toString(), QStringLiteral("/nonexistent/jr3"));
    QCOMPARE(r.settings.value("channel").toInt(), 2);
    QCOMPARE(f->probe(r.settings), Presence::No);
    std::unique_ptr<Device> d(f->create(r.settings));
    QVERIFY(d);
    QCOMPARE(d->kind(), QStringLiteral("jr3"));
    QCOMPARE(d->nominalSampleRateHz(), 8000.0);
    QVERIFY(!d->start());
    QVERIFY(d->lastError().contains("/nonexistent/jr3"));
}

QTEST_GUILESS_MAIN(TestJr3Device)
#include "tst_jr3_device.moc"
