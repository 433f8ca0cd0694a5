// The ATI Net F/T device (ctr/devices/netft_device.h, issue 10) against the loopback fake sensor
// (ctr/devices/fake_netft.h) in the same process: URI and settings, scaling checked sample by
// sample against the fake's own function of time (1e-9 N, N·m), loss and the 2^32 wrap counted,
// a late record and duplicates dropped and counted, a sensor restart, a garbage flood (nothing
// bad pushed, the device keeps running), the status word flagged and reported on change only,
// silence -> Reconnecting -> Running with the reconnect time measured, a second client taking
// the stream, the counts per unit read over TCP (READCALINFO) and its broken answers, absent
// hosts with their messages, stop() while blocked, and the plugin from the build's plugins dir.
#include <QtTest>

#include "qtest_ctr.h"  // QCOMPARE on ctrsense enums prints names (the toString trap)

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include "ctr/devices/device_registry.h"
#include "ctr/devices/device_uri.h"
#include "ctr/devices/fake_netft.h"
#include "ctr/devices/netft_device.h"
#include "example_factories.h"

using namespace ctr;
using namespace ctr::devices;

Q_DECLARE_METATYPE(ctr::devices::CalibrationReply)

namespace {

constexpr int kTimeoutMs = 10000;
const QString kPluginDir = QStringLiteral(CTRSENSE_BINARY_DIR "/plugins");

NetFtSettings settingsFor(const FakeNetFt& fake, double timeoutS = 0.25) {
    NetFtSettings s;
    s.address = QStringLiteral("127.0.0.1");
    s.port = fake.port();
    s.rateHz = fake.options().rateHz;
    s.countsPerForce = fake.options().countsPerForce;
    s.countsPerTorque = fake.options().countsPerTorque;
    s.ftRateHz = fake.options().ftRateHz;
    s.timeoutS = timeoutS;
    return s;
}

/// The state as text: QCOMPARE on DeviceState would find ctr::devices::toString (a static
/// string) by ADL, and QTest frees what toString returns.
QString stateOf(DeviceState s) {
    return QString::fromLatin1(toString(s));
}

/// The states a device went through, collected on the test's thread.
struct States {
    QStringList list;
    explicit States(Device& d) {
        QObject::connect(
            &d, &Device::stateChanged, &d, [this](DeviceState s) { list << stateOf(s); },
            Qt::QueuedConnection);
    }
};

/// Everything queued now.
void drain(Device& d, std::vector<WrenchSample>& out) {
    WrenchSample s;
    while (d.wrenches().tryPop(s)) out.push_back(s);
}

/// Pops until `n` samples are collected (or the time runs out).
bool collect(Device& d, std::vector<WrenchSample>& out, std::size_t n, int timeoutMs = kTimeoutMs) {
    QElapsedTimer t;
    t.start();
    while (out.size() < n && t.elapsed() < timeoutMs) {
        drain(d, out);
        QTest::qWait(5);
    }
    return out.size() >= n;
}

/// Every sample's raw wrench against the fake's counts at the sample's time, divided by the
/// counts per unit: returns the largest error (N or N·m), and in `offFunction` the largest
/// distance from the fake's continuous function (the rounding to counts: <= 0.5 / counts).
double scalingError(const std::vector<WrenchSample>& samples, const FakeNetFt& fake, double cpf,
                    double cpt, double* offFunction = nullptr) {
    double worst = 0, worstF = 0;
    for (const WrenchSample& s : samples) {
        const auto c = fake.countsAt(s.t);
        const auto w = FakeNetFt::wrenchAt(s.t);
        for (int i = 0; i < 3; ++i) {
            const auto k = static_cast<std::size_t>(i);
            worst = std::max(worst, std::fabs(s.raw_S.force[i] - c[k] / cpf));
            worst = std::max(worst, std::fabs(s.raw_S.moment[i] - c[k + 3] / cpt));
            worstF = std::max(worstF, std::fabs(s.raw_S.force[i] - w[k]) * cpf);
            worstF = std::max(worstF, std::fabs(s.raw_S.moment[i] - w[k + 3]) * cpt);
        }
    }
    if (offFunction) *offFunction = worstF;  // in counts
    return worst;
}

/// Sequence numbers strictly increasing; returns the numbers skipped between them.
std::int64_t sequenceGaps(const std::vector<WrenchSample>& samples, bool* increasing) {
    std::int64_t gaps = 0;
    *increasing = true;
    for (std::size_t i = 1; i < samples.size(); ++i) {
        const std::int64_t d = samples[i].sequence - samples[i - 1].sequence;
        if (d < 1) *increasing = false;
        if (d > 1) gaps += d - 1;
    }
    return gaps;
}

/// A UDP socket on 127.0.0.1 that reads nothing: a host that never answers.
struct MuteSocket {
    int fd = -1;
    std::uint16_t port = 0;
    MuteSocket() {
        fd = ::socket(AF_INET, SOCK_DGRAM, 0);
        sockaddr_in a{};
        a.sin_family = AF_INET;
        a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
        socklen_t len = sizeof a;
        ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
        port = ntohs(a.sin_port);
    }
    ~MuteSocket() { ::close(fd); }
};

/// A port on 127.0.0.1 that nothing listens on (bound, then closed).
std::uint16_t closedPort(int type) {
    const int fd = ::socket(AF_INET, type, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
    socklen_t len = sizeof a;
    ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
    ::close(fd);
    return ntohs(a.sin_port);
}

/// The device's messages, collected on the test's thread.
struct Messages {
    QStringList list;
    explicit Messages(Device& d) {
        QObject::connect(
            &d, &Device::errorOccurred, &d, [this](const QString& m) { list << m; },
            Qt::QueuedConnection);
    }
    int count(const QString& part) const {
        int n = 0;
        for (const QString& m : list) n += m.contains(part) ? 1 : 0;
        return n;
    }
};

}  // namespace

class TestNetFtDevice : public QObject {
    Q_OBJECT
private slots:
    void settingsAndUri();
    void scaling();
    void lossAndWrap();
    void reorderAndDuplicates();
    void restart_data();
    void restart();
    void garbageFlood();
    void statusWord();
    void silenceAndReconnect();
    void secondClient();
    void calibrationOverTcp();
    void calibrationBroken_data();
    void calibrationBroken();
    void absentHost_data();
    void absentHost();
    void stopWhileBlocked();
    void pluginFromBuildTree();
};

void TestNetFtDevice::settingsAndUri() {
    // The plugin's schema keeps every key of the planned one, same types and defaults.
    const SettingsSchema& schema = netftSettingsSchema();
    const test::ExampleFactory planned = test::netftFactory();
    const SettingsSchema plannedSchema = planned.settingsSchema();
    for (const SettingSpec& p : plannedSchema.specs()) {
        const SettingSpec* s = schema.find(p.name);
        QVERIFY2(s, qPrintable(p.name));
        QCOMPARE(s->type, p.type);
        QCOMPARE(s->uriPart, p.uriPart);
        QCOMPARE(s->defaultValue, p.defaultValue);
        QCOMPARE(s->required, p.required);
    }
    NetFtFactory factory;
    const QJsonObject j = parseDeviceUri(
        QStringLiteral("netft://192.168.1.20:50000?counts_per_force=1234.5&rate_hz=7000"
                       "&read_calibration=1&timeout_s=0.5"),
        factory);
    const NetFtSettings s = NetFtSettings::fromJson(j);
    QCOMPARE(s.address, QStringLiteral("192.168.1.20"));
    QCOMPARE(s.port, 50000);
    QCOMPARE(s.countsPerForce, 1234.5);
    QCOMPARE(s.countsPerTorque, 1e6);
    QCOMPARE(s.rateHz, 7000.0);
    QVERIFY(s.readCalibration);
    QCOMPARE(s.calibrationPort, 49151);
    QCOMPARE(s.timeoutS, 0.5);
    QCOMPARE(NetFtSettings::fromJson(s.toJson()).toJson(), s.toJson());
    // Missing address and out-of-range values are refused with their key.
    try {
        parseDeviceUri(QStringLiteral("netft://?rate_hz=100"), factory);
        QFAIL("no address accepted");
    } catch (const DeviceUriError& e) {
        QVERIFY2(QString::fromUtf8(e.what()).contains("address"), e.what());
    }
    try {
        parseDeviceUri(QStringLiteral("netft://10.0.0.1?rate_hz=8000"), factory);
        QFAIL("8 kHz accepted");
    } catch (const DeviceUriError& e) {
        QVERIFY2(QString::fromUtf8(e.what()).contains("rate_hz"), e.what());
    }
    NetFtDevice d(s);
    QCOMPARE(d.kind(), QStringLiteral("netft"));
    QCOMPARE(d.nominalSampleRateHz(), 7000.0);
    QVERIFY(!d.fullScale().known());
    QVERIFY(d.capabilities().testFlag(Capability::Wrenches));
    QCOMPARE(factory.probe(j), Presence::No);  // read_calibration, and nothing at that address
    QJsonObject plain = j;
    plain.insert("read_calibration", false);
    plain.insert("address", "127.0.0.1");
    QCOMPARE(factory.probe(plain), Presence::Unknown);
}

void TestNetFtDevice::scaling() {
    FakeNetFtOptions o;
    o.rateHz = 1000;
    o.countsPerForce = 1e6;
    o.countsPerTorque = 2.5e5;  // different, so that a swapped scale shows
    FakeNetFt fake(o);
    NetFtDevice d(settingsFor(fake));
    const std::int64_t before = steadyNowNs();
    QVERIFY(d.start());
    std::vector<WrenchSample> got;
    QVERIFY(collect(d, got, 300));
    const std::int64_t after = steadyNowNs();
    QCOMPARE(stateOf(d.state()), QStringLiteral("running"));
    double counts = 0;
    const double err = scalingError(got, fake, 1e6, 2.5e5, &counts);
    qInfo("scaling: %zu samples, largest error %.3g N or N·m, %.3f counts off the function",
          got.size(), err, counts);
    QVERIFY2(err <= 1e-9, qPrintable(QString::number(err)));
    QVERIFY(counts <= 0.5 + 1e-6);
    // Sequence from 0, consecutive; t from ft_sequence: 7 counts of 1/7000 s per record at 1 kHz.
    QCOMPARE(got.front().sequence, std::int64_t{0});
    for (std::size_t i = 1; i < got.size(); ++i) {
        QCOMPARE(got[i].sequence, got[i - 1].sequence + 1);
        QVERIFY(std::fabs(got[i].t - got[i - 1].t - 1e-3) <= 1e-12);
        QVERIFY(got[i].hostNs >= got[i - 1].hostNs);
        QCOMPARE(got[i].flags, 0u);
    }
    QVERIFY(got.front().hostNs >= before && got.back().hostNs <= after);
    const NetFtStats st = d.stats();
    QCOMPARE(st.lost + st.late + st.duplicates + st.garbage + st.restarts, std::uint64_t{0});
    QCOMPARE(st.starts, std::uint64_t{1});
    d.stop();
    QCOMPARE(stateOf(d.state()), QStringLiteral("stopped"));
    QTRY_COMPARE_WITH_TIMEOUT(fake.counts().stops, std::uint64_t{1}, kTimeoutMs);
    QVERIFY(!fake.streaming());
}

void TestNetFtDevice::lossAndWrap() {
    FakeNetFtOptions o;
    o.rateHz = 2000;
    o.ftRateHz = 2000;
    o.firstSequence = 0xFFFFFFFFu - 150;  // the wrap 150 records in
    o.firstFtSequence = 0xFFFFFFFFu - 300;
    FakeNetFt fake(o);
    NetFtDevice d(settingsFor(fake));
    QVERIFY(d.start());
    std::vector<WrenchSample> got;
    QVERIFY(collect(d, got, 50));
    fake.dropNext(7);  // before the wrap
    QVERIFY(collect(d, got, 200));
    fake.dropNext(3);  // after it
    QVERIFY(collect(d, got, 400));
    fake.dropNext(1);
    QVERIFY(collect(d, got, 800));  // ft_sequence wrapped too
    d.stop();
    drain(d, got);
    bool increasing = false;
    const std::int64_t gaps = sequenceGaps(got, &increasing);
    const NetFtStats st = d.stats();
    qInfo("loss: %zu samples, %lld skipped, lost %llu, fake dropped %llu, sent %llu", got.size(),
          static_cast<long long>(gaps), static_cast<unsigned long long>(st.lost),
          static_cast<unsigned long long>(fake.counts().dropped),
          static_cast<unsigned long long>(fake.counts().sent));
    QVERIFY(increasing);
    QCOMPARE(fake.counts().dropped, std::uint64_t{11});
    QCOMPARE(st.lost, std::uint64_t{11});
    QCOMPARE(d.lostSamples(), std::int64_t{11});
    QCOMPARE(gaps, std::int64_t{11});
    QCOMPARE(st.restarts, std::uint64_t{0});  // the wrap is not a restart
    QCOMPARE(st.late + st.duplicates, std::uint64_t{0});
    QVERIFY(fake.counts().sent > 400);
    // t runs on across the ft_sequence wrap: step 1/2000 s, (d) / 2000 s across a gap of d - 1.
    for (std::size_t i = 1; i < got.size(); ++i) {
        const double want = static_cast<double>(got[i].sequence - got[i - 1].sequence) / 2000.0;
        QVERIFY2(
            std::fabs(got[i].t - got[i - 1].t - want) <= 1e-9,
            qPrintable(QString("sample %1: t %2 -> %3").arg(i).arg(got[i - 1].t).arg(got[i].t)));
    }
    QVERIFY(got.back().t > 4294967295.0 / 2000.0);
    QVERIFY(scalingError(got, fake, o.countsPerForce, o.countsPerTorque) <= 1e-9);
}

void TestNetFtDevice::reorderAndDuplicates() {
    FakeNetFtOptions o;
    o.rateHz = 2000;
    FakeNetFt fake(o);
    NetFtDevice d(settingsFor(fake));
    QVERIFY(d.start());
    std::vector<WrenchSample> got;
    QVERIFY(collect(d, got, 50));
    for (int i = 0; i < 3; ++i) {
        fake.swapNext();
        QVERIFY(collect(d, got, got.size() + 40));
    }
    fake.duplicateNext(5);
    QVERIFY(collect(d, got, got.size() + 100));
    d.stop();
    drain(d, got);
    QCOMPARE(fake.counts().swapped, std::uint64_t{3});
    QCOMPARE(fake.counts().duplicated, std::uint64_t{5});
    const NetFtStats st = d.stats();
    // A swap: the later record first (a gap of one), then the earlier one, late: dropped.
    QCOMPARE(st.late, std::uint64_t{3});
    QCOMPARE(st.lost, std::uint64_t{3});
    QCOMPARE(st.lost - st.late, std::uint64_t{0});  // nothing lost on the wire
    QCOMPARE(st.duplicates, std::uint64_t{5});
    bool increasing = false;
    QCOMPARE(sequenceGaps(got, &increasing), std::int64_t{3});
    QVERIFY(increasing);  // the estimator gets time order
    QCOMPARE(st.pushed, static_cast<std::uint64_t>(got.size()));
    QCOMPARE(st.received, st.pushed + st.late + st.duplicates);
    QVERIFY(scalingError(got, fake, o.countsPerForce, o.countsPerTorque) <= 1e-9);
}

void TestNetFtDevice::restart_data() {
    QTest::addColumn<double>("rateHz");
    QTest::addColumn<int>("before");
    QTest::addColumn<bool>("reboot");
    QTest::addColumn<int>("notPushed");
    // Past the tracker's reorder window (1024): the jump back to 1 is a Restart at once.
    QTest::newRow("after the window") << 5000.0 << 3000 << false << 0;
    // Within it, 1 is behind by rdt_sequence but ahead by ft_sequence: a Restart at once.
    QTest::newRow("within the window") << 2000.0 << 200 << false << 0;
    // A reboot (ft_sequence back to 0 too): 1, 2 look like duplicates until 3 makes a run.
    QTest::newRow("reboot within the window") << 2000.0 << 200 << true << 2;
}

void TestNetFtDevice::restart() {
    QFETCH(double, rateHz);
    QFETCH(int, before);
    QFETCH(bool, reboot);
    QFETCH(int, notPushed);
    FakeNetFtOptions o;
    o.rateHz = rateHz;
    FakeNetFt fake(o);
    NetFtDevice d(settingsFor(fake));
    QVERIFY(d.start());
    std::vector<WrenchSample> got;
    QVERIFY(collect(d, got, static_cast<std::size_t>(before)));
    // Within the window: the restart must come before the old stream reaches 1024 records.
    if (before < 1024) QVERIFY(fake.counts().sent < 1000);
    if (reboot)
        fake.rebootSensor();
    else
        fake.restartSequence();  // back to 1 with no silence
    QVERIFY(collect(d, got, got.size() + 500));
    d.stop();
    drain(d, got);
    const NetFtStats st = d.stats();
    QCOMPARE(st.restarts, std::uint64_t{1});
    QCOMPARE(st.lost, std::uint64_t{0});
    QCOMPARE(st.duplicates, static_cast<std::uint64_t>(notPushed));
    QCOMPARE(st.late, std::uint64_t{0});
    QCOMPARE(st.received, st.pushed + static_cast<std::uint64_t>(notPushed));
    bool increasing = false;
    QCOMPARE(sequenceGaps(got, &increasing), std::int64_t{0});  // numbering goes on
    QVERIFY(increasing);
    QVERIFY(scalingError(got, fake, o.countsPerForce, o.countsPerTorque) <= 1e-9);
}

void TestNetFtDevice::garbageFlood() {
    FakeNetFtOptions o;
    o.rateHz = 2000;
    FakeNetFt fake(o);
    NetFtDevice d(settingsFor(fake));
    Messages messages(d);
    QVERIFY(d.start());
    std::vector<WrenchSample> got;
    QVERIFY(collect(d, got, 100));
    for (int i = 0; i < 4; ++i) {
        fake.sendGarbage(500);
        QVERIFY(collect(d, got, got.size() + 50));
    }
    QVERIFY(collect(d, got, got.size() + 200));
    QCOMPARE(stateOf(d.state()), QStringLiteral("running"));
    d.stop();
    drain(d, got);
    const NetFtStats st = d.stats();
    qInfo("garbage: %llu sent, %llu ignored, %zu samples",
          static_cast<unsigned long long>(fake.counts().garbage),
          static_cast<unsigned long long>(st.garbage), got.size());
    QCOMPARE(fake.counts().garbage, std::uint64_t{2000});
    QCOMPARE(st.garbage, std::uint64_t{2000});
    QCOMPARE(st.lost, std::uint64_t{0});
    // Nothing bad pushed: every sample is the fake's record of its time.
    QVERIFY(scalingError(got, fake, o.countsPerForce, o.countsPerTorque) <= 1e-9);
    bool increasing = false;
    QCOMPARE(sequenceGaps(got, &increasing), std::int64_t{0});
    QVERIFY(increasing);
    // Said, but not per datagram: at most one message a second.
    QTRY_VERIFY(messages.count("datagram ignored") >= 1);
    QVERIFY(messages.count("datagram ignored") <= 3);
    QVERIFY(d.lastError().contains("datagram ignored") || !d.lastError().isEmpty());
}

void TestNetFtDevice::statusWord() {
    FakeNetFtOptions o;
    o.rateHz = 2000;
    FakeNetFt fake(o);
    NetFtDevice d(settingsFor(fake));
    Messages messages(d);
    QVERIFY(d.start());
    std::vector<WrenchSample> got;
    QVERIFY(collect(d, got, 100));
    fake.setStatus(0x80010000u);
    QTRY_COMPARE_WITH_TIMEOUT(d.stats().status, 0x80010000u, kTimeoutMs);
    QVERIFY(collect(d, got, got.size() + 300));
    fake.setStatus(0);
    QTRY_COMPARE_WITH_TIMEOUT(d.stats().status, 0u, kTimeoutMs);
    QVERIFY(collect(d, got, got.size() + 100));
    d.stop();
    drain(d, got);
    std::uint64_t flagged = 0;
    bool contiguous = true;  // the flagged samples form one run
    int runs = 0;
    for (std::size_t i = 0; i < got.size(); ++i) {
        const bool f = (got[i].flags & SampleFlag::DeviceError) != 0;
        flagged += f ? 1 : 0;
        if (f && (i == 0 || !(got[i - 1].flags & SampleFlag::DeviceError))) ++runs;
    }
    contiguous = runs == 1;
    QVERIFY(contiguous);
    QVERIFY(flagged >= 300);
    QCOMPARE(d.stats().flagged, flagged);
    QVERIFY(!(got.front().flags & SampleFlag::DeviceError));
    QVERIFY(!(got.back().flags & SampleFlag::DeviceError));
    // Once on the change, once when it clears; never per sample.
    QTRY_COMPARE(messages.count("sensor status 0x80010000"), 1);
    QTRY_COMPARE(messages.count("sensor status ok again"), 1);
    QCOMPARE(d.lastError(),
             QStringLiteral("netft: 127.0.0.1:%1: sensor status ok again").arg(fake.port()));
    QVERIFY(messages.list.size() <= 2);
}

void TestNetFtDevice::silenceAndReconnect() {
    FakeNetFtOptions o;
    o.rateHz = 1000;
    FakeNetFt fake(o);
    NetFtDevice d(settingsFor(fake, 0.2));
    Messages messages(d);
    QVERIFY(d.start());
    std::vector<WrenchSample> got;
    QVERIFY(collect(d, got, 100));
    fake.setSilent(true);
    QTRY_COMPARE_WITH_TIMEOUT(stateOf(d.state()), QStringLiteral("reconnecting"), kTimeoutMs);
    QVERIFY(d.lastError().contains("no data from 127.0.0.1"));
    QTest::qWait(700);  // starts resent meanwhile, ignored by the powered-off sensor
    QCOMPARE(stateOf(d.state()), QStringLiteral("reconnecting"));
    const std::uint64_t startsWhileSilent = d.stats().starts;
    QElapsedTimer back;
    back.start();
    fake.setSilent(false);
    QTRY_COMPARE_WITH_TIMEOUT(stateOf(d.state()), QStringLiteral("running"), kTimeoutMs);
    const qint64 reconnectMs = back.elapsed();
    const NetFtStats st = d.stats();
    qInfo(
        "reconnect: running %lld ms after the sensor came back; outage %.3f s, %.3f s after "
        "the last start request; %llu start requests",
        static_cast<long long>(reconnectMs), st.lastOutageS, st.lastReconnectS,
        static_cast<unsigned long long>(st.starts));
    QVERIFY(reconnectMs < 2000);
    QVERIFY(reconnectMs < 600);  // one timeout (0.2 s) and the poll of the test
    QCOMPARE(st.reconnects, std::uint64_t{1});
    QVERIFY(st.lastOutageS >= 0.9 && st.lastOutageS < 3.0);
    QVERIFY(st.lastReconnectS >= 0 && st.lastReconnectS <= 0.25);
    QVERIFY(startsWhileSilent >= 4);  // 0.2 s apart through ~1 s of silence
    const std::size_t was = got.size();
    QVERIFY(collect(d, got, was + 200));
    d.stop();
    drain(d, got);
    bool increasing = false;
    sequenceGaps(got, &increasing);
    QVERIFY(increasing);
    QCOMPARE(d.stats().lost, std::uint64_t{0});  // a new stream is no loss
    QVERIFY(scalingError(got, fake, o.countsPerForce, o.countsPerTorque) <= 1e-9);
    QTRY_VERIFY(messages.count("data again after") == 1);
    QVERIFY2(d.lastError().contains("data again after"), qPrintable(d.lastError()));
}

void TestNetFtDevice::secondClient() {
    FakeNetFtOptions o;
    o.rateHz = 1000;
    FakeNetFt fake(o);
    NetFtDevice d(settingsFor(fake, 0.1));
    States states(d);
    QVERIFY(d.start());
    std::vector<WrenchSample> got;
    QVERIFY(collect(d, got, 50));
    QElapsedTimer stolen;
    stolen.start();
    fake.stealStream();
    QTRY_VERIFY_WITH_TIMEOUT(d.stats().reconnects == 1, kTimeoutMs);
    const qint64 backMs = stolen.elapsed();
    QCOMPARE(stateOf(d.state()), QStringLiteral("running"));
    // start() says running, the thread starting until the first record, then the stolen stream.
    QTRY_COMPARE(states.list, (QStringList{"starting", "running", "starting", "running",
                                           "reconnecting", "running"}));
    qInfo("second client: the stream back after %lld ms", static_cast<long long>(backMs));
    QVERIFY(backMs < 2000);
    QVERIFY(fake.counts().starts >= 2);
    QCOMPARE(d.stats().reconnects, std::uint64_t{1});
    QVERIFY(collect(d, got, got.size() + 100));
    d.stop();
}

void TestNetFtDevice::calibrationOverTcp() {
    // The sensor speaks pounds and pound-inches: 1,000,000 counts per lbf, 2,000,000 per lbf·in.
    const double lbf = 0.45359237 * 9.80665, lbfIn = lbf * 0.0254;
    FakeNetFtOptions o;
    o.rateHz = 1000;
    o.countsPerForce = 1e6 / lbf;  // the records' counts per N
    o.countsPerTorque = 2e6 / lbfIn;
    o.calibrationServer = true;
    o.calibration = {1, 1, 1000000, 2000000, {1, 2, 3, 4, 5, 6}};
    FakeNetFt fake(o);
    NetFtSettings s = settingsFor(fake);
    s.countsPerForce = 1;  // wrong on purpose: the calibration must win
    s.countsPerTorque = 1;
    s.readCalibration = true;
    s.calibrationPort = fake.calibrationPort();
    NetFtFactory factory;
    QCOMPARE(factory.probe(s.toJson()), Presence::Yes);
    NetFtDevice d(s);
    QVERIFY(d.start());
    std::vector<WrenchSample> got;
    QVERIFY(collect(d, got, 200));
    d.stop();
    QCOMPARE(fake.counts().calibrationRequests, std::uint64_t{2});  // probe + start
    QVERIFY(d.calibration().has_value());
    QCOMPARE(*d.calibration(), o.calibration);
    QVERIFY(std::fabs(d.scale().countsPerForce() - o.countsPerForce) <= 1e-9);
    QVERIFY(std::fabs(d.scale().countsPerTorque() - o.countsPerTorque) <= 1e-6);
    const double err = scalingError(got, fake, o.countsPerForce, o.countsPerTorque);
    QVERIFY2(err <= 1e-9, qPrintable(QString::number(err)));
    // And against the continuous function: 1 count of 1e-6 lbf is 4.4e-6 N.
    double counts = 0;
    scalingError(got, fake, o.countsPerForce, o.countsPerTorque, &counts);
    QVERIFY(counts <= 0.5 + 1e-6);
}

void TestNetFtDevice::calibrationBroken_data() {
    QTest::addColumn<CalibrationReply>("reply");
    QTest::addColumn<bool>("noServer");
    QTest::addColumn<QString>("message");
    QTest::newRow("bad header") << CalibrationReply::BadHeader << false
                                << "READCALINFO answer: header 0x4321, want 0x1234";
    QTest::newRow("short") << CalibrationReply::Short << false
                           << "READCALINFO answer: 10 bytes, want 24";
    QTest::newRow("no answer") << CalibrationReply::None << false
                               << "0 of 24 bytes of the answer within 0.4 s";
    QTest::newRow("refused") << CalibrationReply::Good << true << "Connection refused";
}

void TestNetFtDevice::calibrationBroken() {
    QFETCH(CalibrationReply, reply);
    QFETCH(bool, noServer);
    QFETCH(QString, message);
    FakeNetFtOptions o;
    o.calibrationServer = true;
    FakeNetFt fake(o);
    fake.setCalibrationReply(reply);
    NetFtSettings s = settingsFor(fake, 0.1);
    s.readCalibration = true;
    s.calibrationPort = noServer ? closedPort(SOCK_STREAM) : fake.calibrationPort();
    NetFtDevice d(s);
    QVERIFY(d.start());
    QTRY_COMPARE_WITH_TIMEOUT(stateOf(d.state()), QStringLiteral("error"), kTimeoutMs);
    const QString where =
        QStringLiteral("netft: READCALINFO from 127.0.0.1:%1: ").arg(s.calibrationPort);
    QVERIFY2(d.lastError().startsWith(where), qPrintable(d.lastError()));
    QVERIFY2(d.lastError().contains(message), qPrintable(d.lastError()));
    QCOMPARE(fake.counts().starts, std::uint64_t{0});  // no stream with a bad scale
    QCOMPARE(d.pushedSamples(), std::int64_t{0});
    d.stop();
}

void TestNetFtDevice::absentHost_data() {
    QTest::addColumn<QString>("address");
    QTest::addColumn<int>("kind");  // 0: unresolvable, 1: refused, 2: never answers, 3: garbage
    QTest::addColumn<QString>("message");
    QTest::newRow("unresolvable") << "no-such-sensor.invalid" << 0
                                  << "cannot resolve the sensor's address 'no-such-sensor.invalid'";
    QTest::newRow("refused") << "127.0.0.1" << 1 << "refused the stream";
    QTest::newRow("silent") << "127.0.0.1" << 2 << "no answer from 127.0.0.1:%1 within 0.4 s";
    QTest::newRow("not a Net F/T") << "127.0.0.1" << 3
                                   << "no RDT record from 127.0.0.1:%1 within 0.4 s, only 50 "
                                      "datagrams of another size";
}

void TestNetFtDevice::absentHost() {
    QFETCH(QString, address);
    QFETCH(int, kind);
    QFETCH(QString, message);
    MuteSocket mute;
    FakeNetFt junk;  // kind 3: answers the start request with garbage only
    junk.dropNext(1000000);
    junk.sendGarbage(50);
    NetFtSettings s;
    s.address = address;
    s.port = kind == 2 ? mute.port : kind == 3 ? junk.port() : closedPort(SOCK_DGRAM);
    s.timeoutS = 0.1;
    if (message.contains("%1")) message = message.arg(s.port);
    NetFtDevice d(s);
    QElapsedTimer t;
    t.start();
    const bool started = d.start();
    if (kind == 0) {
        QVERIFY(!started);
    } else {
        QVERIFY(started);
        QTRY_COMPARE_WITH_TIMEOUT(stateOf(d.state()), QStringLiteral("error"), kTimeoutMs);
    }
    qInfo("%s: error after %lld ms: %s", QTest::currentDataTag(),
          static_cast<long long>(t.elapsed()), qPrintable(d.lastError()));
    QCOMPARE(stateOf(d.state()), QStringLiteral("error"));
    QVERIFY2(d.lastError().startsWith("netft: "), qPrintable(d.lastError()));
    QVERIFY2(d.lastError().contains(message), qPrintable(d.lastError()));
    QVERIFY(t.elapsed() < 3000);
    d.stop();
    // Started again (the rig's back-off does this), it fails the same way.
    if (kind != 0) {
        QVERIFY(d.start());
        QTRY_COMPARE_WITH_TIMEOUT(stateOf(d.state()), QStringLiteral("error"), kTimeoutMs);
        d.stop();
    }
}

void TestNetFtDevice::stopWhileBlocked() {
    // Blocked in poll on a host that never answers (timeout 10 s: only interrupt() can end it).
    {
        MuteSocket mute;
        NetFtSettings s;
        s.address = QStringLiteral("127.0.0.1");
        s.port = mute.port;
        s.timeoutS = 10;
        NetFtDevice d(s);
        QVERIFY(d.start());
        QTest::qWait(100);
        QCOMPARE(stateOf(d.state()), QStringLiteral("starting"));
        const auto t0 = std::chrono::steady_clock::now();
        d.stop();
        const double ms =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                .count();
        qInfo("stop() while blocked: %.2f ms", ms);
        QVERIFY(ms < 50);
        QCOMPARE(stateOf(d.state()), QStringLiteral("stopped"));
        // Blocked in the READCALINFO read of a server that never answers.
        FakeNetFtOptions o;
        o.calibrationServer = true;
        FakeNetFt fake(o);
        fake.setCalibrationReply(CalibrationReply::None);
        NetFtSettings c = settingsFor(fake, 10);
        c.readCalibration = true;
        c.calibrationPort = fake.calibrationPort();
        NetFtDevice dc(c);
        QVERIFY(dc.start());
        QTRY_COMPARE_WITH_TIMEOUT(fake.counts().calibrationRequests, std::uint64_t{1}, kTimeoutMs);
        const auto t1 = std::chrono::steady_clock::now();
        dc.stop();
        const double ms2 =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1)
                .count();
        qInfo("stop() in the calibration read: %.2f ms", ms2);
        QVERIFY(ms2 < 50);
    }
    // Streaming at 7 kHz: stop() returns at once and the sensor gets the Stop request.
    FakeNetFtOptions o;
    o.rateHz = 7000;
    FakeNetFt fake(o);
    NetFtDevice d(settingsFor(fake));
    QVERIFY(d.start());
    std::vector<WrenchSample> got;
    QVERIFY(collect(d, got, 500));
    const auto t0 = std::chrono::steady_clock::now();
    d.stop();
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    QVERIFY(ms < 50);
    QTRY_COMPARE_WITH_TIMEOUT(fake.counts().stops, std::uint64_t{1}, kTimeoutMs);
    QTRY_VERIFY_WITH_TIMEOUT(!fake.streaming(), kTimeoutMs);
}

void TestNetFtDevice::pluginFromBuildTree() {
    DeviceRegistry registry;
    registry.scan({kPluginDir});
    DeviceFactory* f = registry.factory(QStringLiteral("netft"));
    QVERIFY2(f, qPrintable(registry.errors().join('\n')));
    QCOMPARE(f->uriSchemes(), QStringList{"netft"});
    QCOMPARE(f->displayName(), QStringLiteral("ATI Net F/T"));
    FakeNetFtOptions o;
    o.rateHz = 1000;
    FakeNetFt fake(o);
    const ResolvedDeviceUri r = parseDeviceUri(
        QStringLiteral("netft://127.0.0.1:%1?rate_hz=1000").arg(fake.port()), registry);
    QCOMPARE(r.factory, f);
    QCOMPARE(f->probe(r.settings), Presence::Unknown);
    std::unique_ptr<Device> d(f->create(r.settings));
    QVERIFY(d);
    QCOMPARE(d->kind(), QStringLiteral("netft"));
    QVERIFY(d->start());
    std::vector<WrenchSample> got;
    QVERIFY(collect(*d, got, 100));
    d->stop();
    QVERIFY(scalingError(got, fake, 1e6, 1e6) <= 1e-9);

}

QTEST_GUILESS_MAIN(TestNetFtDevice)
#include "tst_netft_device.moc"
