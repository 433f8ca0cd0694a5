// ctr::devices' ATI Net F/T protocol library (ctr/devices/netft_protocol.h, issue 10): the RDT
// request bytes exactly (a 32-bit sample count: 70000 survives), the 36-byte response with real
// numbers and negative counts scaled to SI (1e6 counts per unit, 1e-12), wrong lengths refused
// with the length named, the status word, the sequence tracker on scripted and generated
// streams (losses, reorders, duplicates, the wrap at 0xFFFFFFFF, restarts: counts compared with
// what the test injected), and the READCALINFO request and answer.
#include <QtTest>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "ctr/devices/netft_protocol.h"

using namespace ctr::devices;

Q_DECLARE_METATYPE(ctr::devices::RdtCommand)

namespace {

std::vector<std::uint8_t> be32(std::uint32_t v) {
    return {std::uint8_t(v >> 24), std::uint8_t(v >> 16), std::uint8_t(v >> 8), std::uint8_t(v)};
}

/// An RDT response written independently of the library: fields appended big-endian.
std::vector<std::uint8_t> rdtBytes(std::uint32_t rdt, std::uint32_t ft, std::uint32_t status,
                                   const std::array<std::int32_t, 6>& counts) {
    std::vector<std::uint8_t> out;
    for (std::uint32_t v : {rdt, ft, status}) {
        const auto b = be32(v);
        out.insert(out.end(), b.begin(), b.end());
    }
    for (std::int32_t c : counts) {
        const auto b = be32(static_cast<std::uint32_t>(c));
        out.insert(out.end(), b.begin(), b.end());
    }
    return out;
}

RdtRecord expectRecord(const std::vector<std::uint8_t>& bytes) {
    const RdtDecodeResult r = decodeRdtResponse(bytes.data(), bytes.size());
    if (const auto* e = std::get_if<NetFtDecodeError>(&r)) qFatal("decode: %s", e->what.c_str());
    return std::get<RdtRecord>(r);
}

}  // namespace

class TestNetFtProtocol : public QObject {
    Q_OBJECT
private slots:
    void requestBytes_data();
    void requestBytes();
    void requestSampleCountIs32Bits();
    void responseDecode();
    void responseWrongLength_data();
    void responseWrongLength();
    void scaleChecked();
    void statusWord();
    void trackerScripted();
    void trackerGeneratedStream_data();
    void trackerGeneratedStream();
    void trackerRestartAndJump();
    void calibrationRequest();
    void calibrationAnswer();
    void calibrationAnswerRefused();
    void sensorSideRoundTrips();
    void streamScripted();
};

void TestNetFtProtocol::requestBytes_data() {
    QTest::addColumn<RdtCommand>("command");
    QTest::addColumn<quint32>("count");
    QTest::addColumn<QByteArray>("want");
    QTest::newRow("stop") << RdtCommand::Stop << quint32(0)
                          << QByteArray::fromHex("1234000000000000");
    QTest::newRow("start endless")
        << RdtCommand::StartRealTime << quint32(0) << QByteArray::fromHex("1234000200000000");
    QTest::newRow("start 1") << RdtCommand::StartRealTime << quint32(1)
                             << QByteArray::fromHex("1234000200000001");
    QTest::newRow("buffered 70000")
        << RdtCommand::StartBuffered << quint32(70000) << QByteArray::fromHex("1234000300011170");
    QTest::newRow("bias") << RdtCommand::SetSoftwareBias << quint32(0)
                          << QByteArray::fromHex("1234004200000000");
    QTest::newRow("start max") << RdtCommand::StartRealTime << quint32(0xFFFFFFFFu)
                               << QByteArray::fromHex("12340002ffffffff");
}

void TestNetFtProtocol::requestBytes() {
    QFETCH(RdtCommand, command);
    QFETCH(quint32, count);
    QFETCH(QByteArray, want);
    const auto bytes = encodeRdtRequest(command, count);
    QCOMPARE(QByteArray(reinterpret_cast<const char*>(bytes.data()), int(bytes.size())), want);
}

void TestNetFtProtocol::requestSampleCountIs32Bits() {
    // The third-party bug packs the count as 16 bits: 70000 would arrive as 70000 - 65536.
    const auto b = encodeRdtRequest(RdtCommand::StartRealTime, 70000);
    const std::uint32_t read = (std::uint32_t{b[4]} << 24) | (std::uint32_t{b[5]} << 16) |
                               (std::uint32_t{b[6]} << 8) | std::uint32_t{b[7]};
    QCOMPARE(read, 70000u);
    QVERIFY(read != 4464u);
}

void TestNetFtProtocol::responseDecode() {
    const std::array<std::int32_t, 6> counts{1234567,
                                             -9876543,
                                             -1,
                                             std::numeric_limits<std::int32_t>::min(),
                                             std::numeric_limits<std::int32_t>::max(),
                                             42};
    const auto bytes = rdtBytes(0x01020304u, 0xA0B0C0D0u, 0, counts);
    QCOMPARE(bytes.size(), kRdtResponseBytes);
    // The first bytes as they are on the wire.
    QCOMPARE(int(bytes[0]), 0x01);
    QCOMPARE(int(bytes[12]), 0x00);
    QCOMPARE(int(bytes[16]), 0xFF);  // -9876543 = 0xFF694BC1
    const RdtRecord r = expectRecord(bytes);
    QCOMPARE(r.rdtSequence, 0x01020304u);
    QCOMPARE(r.ftSequence, 0xA0B0C0D0u);
    QCOMPARE(r.status, 0u);
    for (std::size_t i = 0; i < 6; ++i) QCOMPARE(r.counts[i], counts[i]);

    const NetFtScale scale(1e6, 1e6);
    const auto w = rdtWrench(r, scale);
    const double want[6] = {1.234567, -9.876543, -1e-6, -2147.483648, 2147.483647, 4.2e-5};
    for (int i = 0; i < 6; ++i)
        if (std::fabs(w[i] - want[i]) > 1e-12)
            QFAIL(qPrintable(QString("component %1: %2, want %3")
                                 .arg(i)
                                 .arg(w[i], 0, 'g', 17)
                                 .arg(want[i], 0, 'g', 17)));

    // Different force and torque scales apply to their own halves.
    const auto w2 = rdtWrench(r, NetFtScale(1e6, 1e3));
    QVERIFY(std::fabs(w2[0] - 1.234567) <= 1e-12);
    QVERIFY(std::fabs(w2[5] - 0.042) <= 1e-12);
}

void TestNetFtProtocol::responseWrongLength_data() {
    QTest::addColumn<int>("size");
    for (int n : {0, 1, 8, 24, 35, 37, 72, 1500})
        QTest::newRow(qPrintable(QString::number(n))) << n;
}

void TestNetFtProtocol::responseWrongLength() {
    QFETCH(int, size);
    const std::vector<std::uint8_t> bytes(std::size_t(size), 0x12);
    const RdtDecodeResult r = decodeRdtResponse(bytes.data(), bytes.size());
    const auto* e = std::get_if<NetFtDecodeError>(&r);
    QVERIFY(e != nullptr);
    QCOMPARE(QString::fromStdString(e->what), QString("RDT response: %1 bytes, want 36").arg(size));
    // A null pointer is zero bytes, whatever the size says.
    const RdtDecodeResult n = decodeRdtResponse(nullptr, 36);
    QCOMPARE(QString::fromStdString(std::get<NetFtDecodeError>(n).what),
             QString("RDT response: 0 bytes, want 36"));
}

void TestNetFtProtocol::scaleChecked() {
    const double inf = std::numeric_limits<double>::infinity();
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (double bad : {0.0, -0.0, -1e6, inf, -inf, nan}) {
        QVERIFY_THROWS_EXCEPTION(NetFtScale::Error, NetFtScale(bad, 1e6));
        QVERIFY_THROWS_EXCEPTION(NetFtScale::Error, NetFtScale(1e6, bad));
    }
    try {
        NetFtScale(1e6, -2);
        QFAIL("no throw");
    } catch (const NetFtScale::Error& e) {
        QVERIFY(std::string(e.what()).find("torque") != std::string::npos);
    }
    const NetFtScale ok(1e-3, 5e8);
    QCOMPARE(ok.countsPerForce(), 1e-3);
    QCOMPARE(ok.countsPerTorque(), 5e8);
}

void TestNetFtProtocol::statusWord() {
    QVERIFY(!rdtStatusIsError(0));
    QVERIFY(rdtStatusIsError(1));
    QVERIFY(rdtStatusIsError(0x80000000u));
    QCOMPARE(rdtStatusText(0), std::string("ok"));
    QCOMPARE(rdtStatusText(0x80010000u), std::string("sensor status 0x80010000"));
    QCOMPARE(rdtStatusText(0x2Au), std::string("sensor status 0x0000002A"));
    const auto bytes = rdtBytes(7, 7, 0x80000400u, {});
    QCOMPARE(expectRecord(bytes).status, 0x80000400u);
}

void TestNetFtProtocol::trackerScripted() {
    using E = RdtSequenceEvent;
    RdtSequenceTracker t;
    QVERIFY(!t.last());
    struct Step {
        std::uint32_t seq;
        E event;
    };
    const Step steps[] = {
        {0xFFFFFFFDu, E::First}, {0xFFFFFFFEu, E::Next},
        {0xFFFFFFFFu, E::Next},  {0u, E::Next},  // the wrap is not a loss
        {1u, E::Next},           {3u, E::Gap},
        {2u, E::Reordered},      {2u, E::Duplicate},
        {3u, E::Duplicate},      {7u, E::Gap},                 // 4, 5, 6 lost
        {5u, E::Reordered},      {0xFFFFFFFFu, E::Duplicate},  // seen before the wrap
        {8u, E::Next},
    };
    for (const Step& s : steps) {
        const E got = t.feed(s.seq);
        if (got != s.event)
            QFAIL(qPrintable(QString("sequence %1: event %2, want %3")
                                 .arg(s.seq)
                                 .arg(int(got))
                                 .arg(int(s.event))));
    }
    QCOMPARE(*t.last(), 8u);
    const RdtSequenceCounts c = t.counts();
    QCOMPARE(c.received, std::uint64_t(std::size(steps)));
    QCOMPARE(c.lost, 2u);  // 4 and 6
    QCOMPARE(c.reordered, 2u);
    QCOMPARE(c.duplicates, 3u);
    QCOMPARE(c.restarts, 0u);

    // A gap across the wrap.
    RdtSequenceTracker w;
    w.feed(0xFFFFFFF0u);
    QCOMPARE(w.feed(0x0000000Fu), E::Gap);
    QCOMPARE(w.counts().lost, 0x1Fu - 1);
    QCOMPARE(w.feed(0u), E::Reordered);
    QCOMPARE(w.feed(0xFFFFFFFFu), E::Reordered);
    QCOMPARE(w.counts().lost, 0x1Fu - 3);

    t.reset();
    QVERIFY(!t.last());
    QCOMPARE(t.counts(), RdtSequenceCounts{});
    QCOMPARE(t.feed(100), E::First);
}

void TestNetFtProtocol::trackerGeneratedStream_data() {
    QTest::addColumn<quint32>("start");
    QTest::addColumn<quint32>("seed");
    QTest::newRow("wraps") << quint32(0xFFFFFFFFu - 50000) << quint32(1);
    QTest::newRow("wraps at once") << quint32(0xFFFFFFFFu) << quint32(2);
    QTest::newRow("from 1") << quint32(1) << quint32(3);
    QTest::newRow("wraps, seed 4") << quint32(0xFFFF0000u) << quint32(4);
}

void TestNetFtProtocol::trackerGeneratedStream() {
    QFETCH(quint32, start);
    QFETCH(quint32, seed);
    // 100,000 sequence numbers from `start` (crossing 0xFFFFFFFF -> 0 for most rows); each one
    // dropped with p = 0.02, kept otherwise. Then disjoint adjacent pairs of kept ones swapped
    // (p = 0.01) and, after that, a copy of an element inserted right after it (p = 0.01). The
    // first element is never dropped, swapped or duplicated (the tracker anchors on it).
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    std::vector<std::uint32_t> kept;
    std::uint64_t drops = 0, swaps = 0, dups = 0;
    for (std::uint32_t k = 0; k < 100000; ++k) {
        const std::uint32_t s = start + k;  // mod 2^32
        if (k > 0 && u(rng) < 0.02) {
            ++drops;
            continue;
        }
        kept.push_back(s);
    }
    // A drop right before the end would never be seen as lost: keep the last number.
    if (kept.back() != std::uint32_t(start + 99999)) {
        kept.push_back(start + 99999);
        --drops;
    }
    for (std::size_t i = 1; i + 2 < kept.size(); ++i) {
        if (u(rng) < 0.01) {
            std::swap(kept[i], kept[i + 1]);
            ++swaps;
            ++i;  // disjoint pairs
        }
    }
    std::vector<std::uint32_t> stream;
    for (std::size_t i = 0; i < kept.size(); ++i) {
        stream.push_back(kept[i]);
        if (i > 0 && u(rng) < 0.01) {
            stream.push_back(kept[i]);
            ++dups;
        }
    }
    QVERIFY(drops > 1000 && swaps > 300 && dups > 300);

    RdtSequenceTracker t;
    for (std::uint32_t s : stream) t.feed(s);
    const RdtSequenceCounts c = t.counts();
    QCOMPARE(c.received, std::uint64_t(stream.size()));
    QCOMPARE(c.lost, drops);
    QCOMPARE(c.reordered, swaps);
    QCOMPARE(c.duplicates, dups);
    QCOMPARE(c.restarts, 0u);
    QCOMPARE(*t.last(), std::uint32_t(start + 99999));

    // The sensor reboots: the stream starts again at 1 and continues.
    QCOMPARE(t.feed(1), RdtSequenceEvent::Restart);
    for (std::uint32_t s = 2; s <= 5000; ++s) QCOMPARE(t.feed(s), RdtSequenceEvent::Next);
    QCOMPARE(t.counts().restarts, 1u);
    QCOMPARE(t.counts().lost, drops);
}

void TestNetFtProtocol::trackerRestartAndJump() {
    using E = RdtSequenceEvent;
    RdtSequenceTracker t;
    t.feed(10);
    // 2^31 ahead is not "ahead" in serial-number arithmetic: a restart, not 2^31 - 1 lost.
    QCOMPARE(t.feed(10u + 0x80000000u), E::Restart);
    QCOMPARE(t.counts().lost, 0u);
    // 2^31 - 1 ahead is the largest gap.
    QCOMPARE(t.feed(10u + 0x80000000u + kRdtMaxForwardGap), E::Gap);
    QCOMPARE(t.counts().lost, std::uint64_t(kRdtMaxForwardGap) - 1);

    RdtSequenceTracker r;
    r.feed(5000);
    QCOMPARE(r.feed(5000 - (kRdtReorderWindow - 1)), E::Duplicate);  // within: older than the first
    QCOMPARE(r.feed(5000 - kRdtReorderWindow), E::Restart);          // beyond the window
    QCOMPARE(r.counts().restarts, 1u);
    QCOMPARE(*r.last(), 5000 - kRdtReorderWindow);

    // A late packet that fell out of the window is not "reordered": the stream moved on.
    RdtSequenceTracker o;
    o.feed(100);
    o.feed(102);  // 101 lost
    for (std::uint32_t s = 103; s < 101 + kRdtReorderWindow; ++s) o.feed(s);
    QCOMPARE(o.feed(101), E::Reordered);  // still within: 101 + 1023 = 1124, the newest
    RdtSequenceTracker o2;
    o2.feed(100);
    o2.feed(102);
    for (std::uint32_t s = 103; s <= 101 + kRdtReorderWindow; ++s) o2.feed(s);
    // 1024 behind the newest (1125): beyond the window, taken as a restart (the documented
    // limitation: a single packet delayed that far is not told apart from a reboot).
    QCOMPARE(o2.feed(101), E::Restart);
}

void TestNetFtProtocol::calibrationRequest() {
    const auto b = encodeCalInfoRequest();
    QCOMPARE(QByteArray(reinterpret_cast<const char*>(b.data()), int(b.size())),
             QByteArray::fromHex("01000000000000000000000000000000000000000000").left(20));
    QCOMPARE(b.size(), std::size_t(20));
}

void TestNetFtProtocol::calibrationAnswer() {
    // Newtons and newton-metres, 1,000,000 counts each, scale factors 1..6.
    const QByteArray si = QByteArray::fromHex(
        "1234"
        "02"
        "03"
        "000f4240"
        "000f4240"
        "0001000200030004"
        "00050006");
    QCOMPARE(si.size(), 24);
    const auto r = decodeCalInfoResponse(reinterpret_cast<const std::uint8_t*>(si.constData()),
                                         std::size_t(si.size()));
    const auto& c = std::get<NetFtCalibration>(r);
    QCOMPARE(int(c.forceUnits), 2);
    QCOMPARE(int(c.torqueUnits), 3);
    QCOMPARE(c.countsPerForce, 1000000u);
    QCOMPARE(c.countsPerTorque, 1000000u);
    for (int i = 0; i < 6; ++i) QCOMPARE(int(c.scaleFactors[std::size_t(i)]), i + 1);
    const auto scale = netFtScaleSI(c);
    QVERIFY(scale);
    QCOMPARE(scale->countsPerForce(), 1e6);
    QCOMPARE(scale->countsPerTorque(), 1e6);

    // Pounds and pound-inches, 3,000,000 and 0x80000000 counts (the top bit is data, not sign).
    const QByteArray lb = QByteArray::fromHex(
        "1234"
        "01"
        "01"
        "002dc6c0"
        "80000000"
        "ffff000000000000"
        "0000ffff");
    const auto r2 = decodeCalInfoResponse(reinterpret_cast<const std::uint8_t*>(lb.constData()),
                                          std::size_t(lb.size()));
    const auto& c2 = std::get<NetFtCalibration>(r2);
    QCOMPARE(c2.countsPerForce, 3000000u);
    QCOMPARE(c2.countsPerTorque, 0x80000000u);
    QCOMPARE(int(c2.scaleFactors[0]), 0xFFFF);
    QCOMPARE(int(c2.scaleFactors[5]), 0xFFFF);
    const auto s2 = netFtScaleSI(c2);
    QVERIFY(s2);
    // 1 lbf = 4.4482216152605 N, 1 lbf·in = 0.112984829027617 N·m (exact definitions).
    QVERIFY(std::fabs(s2->countsPerForce() - 3e6 / 4.4482216152605) <= 1e-6);
    QVERIFY(std::fabs(s2->countsPerTorque() - 2147483648.0 / 0.112984829027617) <= 1e-3);
    // Through to SI: 3e6 counts of force are 1 lbf.
    RdtRecord rec;
    rec.counts = {3000000, 0, 0, 0, 0, 0};
    QVERIFY(std::fabs(rdtWrench(rec, *s2)[0] - 4.4482216152605) <= 1e-12);

    for (std::uint8_t code = 1; code <= 6; ++code) {
        QVERIFY(netFtForceUnitNewtons(code) && *netFtForceUnitNewtons(code) > 0);
        QVERIFY(netFtTorqueUnitNewtonMetres(code) && *netFtTorqueUnitNewtonMetres(code) > 0);
    }
    QCOMPARE(*netFtForceUnitNewtons(6), 0.00980665);
    QCOMPARE(*netFtTorqueUnitNewtonMetres(4), 1e-3);
    QVERIFY(std::fabs(*netFtTorqueUnitNewtonMetres(2) - 1.3558179483314004) <= 1e-15);
}

void TestNetFtProtocol::calibrationAnswerRefused() {
    auto decode = [](const QByteArray& b) {
        return decodeCalInfoResponse(reinterpret_cast<const std::uint8_t*>(b.constData()),
                                     std::size_t(b.size()));
    };
    auto message = [&](const QByteArray& b) {
        const auto r = decode(b);
        const auto* e = std::get_if<NetFtDecodeError>(&r);
        return e ? QString::fromStdString(e->what) : QString("(decoded)");
    };
    const QByteArray good = QByteArray::fromHex("123402030000000100000001000000000000000000000000");
    QVERIFY(std::holds_alternative<NetFtCalibration>(decode(good)));
    QCOMPARE(message(good.left(23)), QString("READCALINFO answer: 23 bytes, want 24"));
    QCOMPARE(message(good + QByteArray(1, '\0')), QString("READCALINFO answer: 25 bytes, want 24"));
    QCOMPARE(message(QByteArray()), QString("READCALINFO answer: 0 bytes, want 24"));
    QByteArray badHeader = good;
    badHeader[1] = char(0x35);
    QCOMPARE(message(badHeader), QString("READCALINFO answer: header 0x1235, want 0x1234"));

    // Decoded, but no SI scale: unknown units or zero counts.
    NetFtCalibration c = std::get<NetFtCalibration>(decode(good));
    QVERIFY(netFtScaleSI(c));
    c.forceUnits = 7;
    QVERIFY(!netFtScaleSI(c));
    c.forceUnits = 2;
    c.torqueUnits = 0;
    QVERIFY(!netFtScaleSI(c));
    c.torqueUnits = 3;
    c.countsPerTorque = 0;
    QVERIFY(!netFtScaleSI(c));
}

// The fake sensor's side (devices/fakes/netft): the request read back, a record and a
// calibration written and decoded to the same values, the bytes equal to the test's own
// big-endian writer (rdtBytes above), wrong sizes and headers refused with their value named.
void TestNetFtProtocol::sensorSideRoundTrips() {
    const auto req = encodeRdtRequest(RdtCommand::StartRealTime, 70000);
    const auto r = decodeRdtRequest(req.data(), req.size());
    QVERIFY(std::holds_alternative<RdtRequest>(r));
    QCOMPARE(std::get<RdtRequest>(r).command, std::uint16_t(0x0002));
    QCOMPARE(std::get<RdtRequest>(r).sampleCount, 70000u);
    auto requestMessage = [](const std::uint8_t* d, std::size_t n) {
        const auto x = decodeRdtRequest(d, n);
        const auto* e = std::get_if<NetFtDecodeError>(&x);
        return e ? QString::fromStdString(e->what) : QString("(decoded)");
    };
    QCOMPARE(requestMessage(req.data(), 7), QString("RDT request: 7 bytes, want 8"));
    QCOMPARE(requestMessage(nullptr, 8), QString("RDT request: 0 bytes, want 8"));
    auto bad = req;
    bad[0] = 0x21;
    QCOMPARE(requestMessage(bad.data(), bad.size()),
             QString("RDT request: header 0x2134, want 0x1234"));

    RdtRecord rec;
    rec.rdtSequence = 0xFFFFFFFEu;
    rec.ftSequence = 0x89ABCDEFu;
    rec.status = 0x80010000u;
    rec.counts = {1,
                  -1,
                  std::numeric_limits<std::int32_t>::min(),
                  std::numeric_limits<std::int32_t>::max(),
                  1234567,
                  -7654321};
    const auto bytes = encodeRdtResponse(rec);
    const auto want = rdtBytes(rec.rdtSequence, rec.ftSequence, rec.status, rec.counts);
    QCOMPARE(std::vector<std::uint8_t>(bytes.begin(), bytes.end()), want);
    QCOMPARE(expectRecord(want), rec);

    NetFtCalibration cal;
    cal.forceUnits = 2;
    cal.torqueUnits = 3;
    cal.countsPerForce = 1000000;
    cal.countsPerTorque = 0x80000001u;
    cal.scaleFactors = {1, 2, 3, 0xFFFF, 5, 6};
    const auto cb = encodeCalInfoResponse(cal);
    QCOMPARE(QByteArray(reinterpret_cast<const char*>(cb.data()), int(cb.size())).toHex(),
             QByteArray("12340203000f424080000001000100020003ffff00050006"));
    const auto back = decodeCalInfoResponse(cb.data(), cb.size());
    QVERIFY(std::holds_alternative<NetFtCalibration>(back));
    QCOMPARE(std::get<NetFtCalibration>(back), cal);
}

// RdtStream, the plugin's per-datagram logic: a scripted stream of records and garbage, each
// step's outcome, position, loss and unwrapped ft_sequence written out by hand.
void TestNetFtProtocol::streamScripted() {
    using O = RdtStreamOutcome;
    using E = RdtSequenceEvent;
    struct Row {
        int size;  // 36: a record; other: garbage; 0: newStream() first, then a record
        std::uint32_t rdt, ft;
        O outcome;
        E event;
        std::int64_t position;
        std::uint32_t lost;
        std::int64_t ft64;
    };
    constexpr std::int64_t w = 4294967296;  // 2^32
    const Row rows[] = {
        {36, 100, 0xFFFFFFF0u, O::Push, E::First, 0, 0, w - 16},
        {36, 101, 0xFFFFFFF7u, O::Push, E::Next, 1, 0, w - 9},
        {35, 0, 0, O::Garbage, E::First, -1, 0, 0},
        {36, 104, 0x00000005u, O::Push, E::Gap, 4, 2, w + 5},  // ft wraps
        {36, 103, 0x00000004u, O::Late, E::Reordered, -1, 0, 0},
        {36, 104, 0x00000005u, O::Duplicate, E::Duplicate, -1, 0, 0},
        {36, 105, 0x0000000Cu, O::Push, E::Next, 5, 0, w + 12},
        {0, 1, 0x00000020u, O::Push, E::First, 6, 0, w + 32},  // start sent again
        {36, 2, 0x00000027u, O::Push, E::Next, 7, 0, w + 39},
        {36, 300, 0x00000100u, O::Push, E::Gap, 305, 297, w + 256},
        // The stream restarts 300 numbers in, the sensor's clock going on: 1 is behind by
        // rdt_sequence (within the window) but ahead by ft_sequence, a restart at once.
        {36, 1, 0x00000107u, O::Push, E::Restart, 306, 0, w + 263},
        {36, 2, 0x0000010Eu, O::Push, E::Next, 307, 0, w + 270},
        {36, 3, 0x00000115u, O::Push, E::Next, 308, 0, w + 277},
        {36, 4, 0x0000011Cu, O::Push, E::Next, 309, 0, w + 284},
        // Genuine duplicates, each after its record: never a restart.
        {36, 4, 0x0000011Cu, O::Duplicate, E::Duplicate, -1, 0, 0},
        {36, 5, 0x00000123u, O::Push, E::Next, 310, 0, w + 291},
        {36, 5, 0x00000123u, O::Duplicate, E::Duplicate, -1, 0, 0},
        {36, 6, 0x0000012Au, O::Push, E::Next, 311, 0, w + 298},
        {36, 6, 0x0000012Au, O::Duplicate, E::Duplicate, -1, 0, 0},
        {36, 7, 0x00000131u, O::Push, E::Next, 312, 0, w + 305},
        {36, 7, 0x00000131u, O::Duplicate, E::Duplicate, -1, 0, 0},
        // A reboot: both counters back near 0. 1 and 2 look like duplicates; 3 makes a run.
        {36, 1, 0x00000000u, O::Duplicate, E::Duplicate, -1, 0, 0},
        {36, 2, 0x00000007u, O::Duplicate, E::Duplicate, -1, 0, 0},
        {36, 3, 0x0000000Eu, O::Push, E::Restart, 313, 0, w + 14},
        {36, 4, 0x00000015u, O::Push, E::Next, 314, 0, w + 21},
        // Too far either way: a restart, no loss.
        {36, 0x80001000u, 0x0000001Cu, O::Push, E::Restart, 315, 0, w + 28},
        {100, 0, 0, O::Garbage, E::First, -1, 0, 0},
        {0 + 8, 0, 0, O::Garbage, E::First, -1, 0, 0},
    };
    RdtStream stream;
    QVERIFY(!stream.pushedAny());
    int i = 0;
    for (const Row& row : rows) {
        const std::array<std::int32_t, 6> counts{i, -i, 7, 0, 1, 2};
        std::vector<std::uint8_t> bytes = rdtBytes(row.rdt, row.ft, 0, counts);
        if (row.size == 0) stream.newStream();
        if (row.size != 0 && row.size != 36) bytes.resize(std::size_t(row.size));
        const RdtStreamStep st = stream.feed(bytes.data(), bytes.size());
        const QByteArray where = "row " + QByteArray::number(i);
        QVERIFY2(st.outcome == row.outcome, where);
        if (row.outcome != O::Garbage) {
            QVERIFY2(st.event == row.event, where);
            QCOMPARE(st.record.rdtSequence, row.rdt);
            QCOMPARE(st.record.counts, counts);
        }
        if (row.outcome == O::Push) {
            QVERIFY2(st.sequence == row.position,
                     where + ": position " + QByteArray::number(qlonglong(st.sequence)));
            QVERIFY2(st.lost == row.lost, where);
            QVERIFY2(st.ftSequence == row.ft64,
                     where + ": ft " + QByteArray::number(qlonglong(st.ftSequence)));
        } else {
            QCOMPARE(st.sequence, std::int64_t{-1});
        }
        ++i;
    }
    QVERIFY(stream.pushedAny());
    QCOMPARE(stream.feed(nullptr, 36).outcome, O::Garbage);
    stream.reset();
    QVERIFY(!stream.pushedAny());
    const auto again = rdtBytes(9, 9, 0, {});
    QCOMPARE(stream.feed(again.data(), again.size()).sequence, std::int64_t{0});
}

QTEST_GUILESS_MAIN(TestNetFtProtocol)
#include "tst_netft_protocol.moc"
