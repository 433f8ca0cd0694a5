// The replay's pure playback library (issue 11, "Replay review"; devices/replay/ctr/devices/
// replay_playback.h) on sessions the test writes: steps land exactly on every recorded sample
// whatever the density (gaps, bursts) and across index blocks, seeks at and around every block
// boundary (one block read each), the configuration in force re-emitted after a seek, the side
// streams merged in time order, the clock's speed mapping to the nanosecond, the loop's wrap
// with the original spacing, the end.

#include <QTemporaryDir>
#include <QtTest>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>

#include "ctr/devices/replay_playback.h"
#include "replay_sessions.h"

using namespace ctr;
using namespace ctr::devices;
using ctr::test::ReplaySessionData;
using ctr::test::ReplaySessionSpec;

namespace {

bool sameWrench(const WrenchSample& a, const WrenchSample& b) {
    auto same = [](double x, double y) {
        return std::memcmp(&x, &y, sizeof x) == 0 || (std::isnan(x) && std::isnan(y));
    };
    for (int k = 0; k < 3; ++k)
        if (!same(a.raw_S.force[k], b.raw_S.force[k]) ||
            !same(a.raw_S.moment[k], b.raw_S.moment[k]))
            return false;
    return a.sequence == b.sequence && std::memcmp(&a.t, &b.t, sizeof a.t) == 0 &&
           a.flags == b.flags;
}

QByteArray describe(const WrenchSample& s) {
    return QByteArray("seq ") + QByteArray::number(qlonglong(s.sequence)) + " t " +
           QByteArray::number(s.t, 'g', 17);
}

/// The first sample at or after t (the last if none), as a seek must land.
std::size_t firstAtOrAfter(const std::vector<WrenchSample>& w, double t) {
    const auto it = std::lower_bound(w.begin(), w.end(), t,
                                     [](const WrenchSample& s, double v) { return s.t < v; });
    return it == w.end() ? w.size() - 1 : std::size_t(it - w.begin());
}

/// Items taken until nothing is due at `nowNs`.
std::vector<ReplayItem> drain(ReplayPlayer& p, std::int64_t nowNs) {
    std::vector<ReplayItem> out;
    ReplayItem item;
    while (p.takeDue(nowNs, item)) out.push_back(item);
    return out;
}

/// The one wrench item of a navigation's emission (and the configuration before it).
const ReplayItem* wrenchOf(const std::vector<ReplayItem>& items) {
    for (const ReplayItem& i : items)
        if (i.kind == ReplayItem::Kind::Wrench) return &i;
    return nullptr;
}

}  // namespace

class TestReplayPlayback : public QObject {
    Q_OBJECT

private slots:
    void initTestCase();
    void cursorStepsAcrossBlocks();
    void cursorSeeksAtBlockBoundaries();
    void stepLandsOnEverySample();
    void seekReemitsTheConfigurationInForce();
    void sideStreamsInTimeOrder();
    void clockMapsSpeed_data();
    void clockMapsSpeed();
    void speedRefusedWithAReason();
    void speedChangeDoesNotJump();
    void loopWrapsWithTheOriginalSpacing();
    void loopRefusals();
    void endPausesOnTheLastSample();
    void jumpAndEnds();
    void markersInCorrespondenceOrderAndRegistered();
    void nominalRateFromTheFirstBlock();
    void incompleteIndexRefused();
    void seekAnywhereIsOneBlockRead();
    void markersStreamAcrossBlocks();

private:
    QTemporaryDir m_tmp;
    std::string m_dir;
    ReplaySessionData m_data;
};

void TestReplayPlayback::initTestCase() {
    QVERIFY(m_tmp.isValid());
    m_dir = m_tmp.filePath("varying").toStdString();
    ReplaySessionSpec spec;
    spec.wrenchNs = test::varyingDensity();
    // Configurations: before the first sample, inside the 1 kHz run, exactly at a sample's time,
    // in the gap, in the burst, and after the last sample (never emitted).
    spec.configNs = {-10'000'000,   200'000'000,   500'000'000,   1'400'000'000,
                     1'750'000'000, 2'000'000'000, 5'150'000'000, 9'000'000'000};
    test::appendRun(spec.markerNs, 100'000'000, 100'000'000, 30);  // 10 Hz, 0.1 .. 3.0 s
    spec.sampleRateHz = 8000;
    m_data = test::writeReplaySession(m_dir, spec);
    QCOMPARE(m_data.wrench.size(), std::size_t{4321});
}

void TestReplayPlayback::cursorStepsAcrossBlocks() {
    session::Session s(m_dir);
    QVERIFY(s.indexesComplete());
    QCOMPARE(s.wrench().blockCount(), std::size_t{5});
    ReplayCursor c(s.wrench());
    QCOMPARE(c.rows(), std::uint64_t{4321});
    QCOMPARE(c.blockReads(), std::uint64_t{1});
    for (std::size_t i = 0; i < m_data.wrench.size(); ++i) {
        QCOMPARE(c.row(), std::uint64_t(i));
        QCOMPARE(c.t(), m_data.wrench[i].t);
        QCOMPARE(c.cells()[7], double(m_data.wrench[i].sequence));
        QCOMPARE(c.next(), i + 1 < m_data.wrench.size());
    }
    QCOMPARE(c.blockReads(), std::uint64_t{5});  // one read per block, never the file whole
    for (std::size_t i = m_data.wrench.size(); i-- > 0;) {
        QCOMPARE(c.t(), m_data.wrench[i].t);
        QCOMPARE(c.prev(), i > 0);
    }
    QCOMPARE(c.blockReads(), std::uint64_t{9});
}

void TestReplayPlayback::cursorSeeksAtBlockBoundaries() {
    session::Session s(m_dir);
    const session::StreamReader& r = s.wrench();
    ReplayCursor c(r);
    const auto& w = m_data.wrench;
    // Every sample by its own time, and every midpoint between two samples: the next one.
    for (std::size_t i = 0; i < w.size(); ++i) {
        const std::uint64_t reads = c.blockReads();
        c.seekTime(w[i].t);
        QCOMPARE(c.row(), std::uint64_t(i));
        QVERIFY(c.blockReads() - reads <= 1);
        if (i + 1 < w.size()) {
            c.seekTime(0.5 * (w[i].t + w[i + 1].t));
            QCOMPARE(c.row(), std::uint64_t(i + 1));
            QVERIFY(c.seekAtOrBefore(0.5 * (w[i].t + w[i + 1].t)));
            QCOMPARE(c.row(), std::uint64_t(i));
        }
    }
    // At each block boundary: just after the previous block's last t lands on the block's first.
    for (std::size_t b = 1; b < r.blockCount(); ++b) {
        const session::IndexBlock& blk = r.block(b);
        const double prevT1 = r.block(b - 1).t1;
        c.seekRow(0);
        const std::uint64_t reads = c.blockReads();
        c.seekTime(std::nextafter(prevT1, 1e9));
        QCOMPARE(c.row(), blk.firstRow);
        QCOMPARE(c.blockReads() - reads, std::uint64_t{1});
        c.seekTime(prevT1);
        QCOMPARE(c.row(), blk.firstRow - 1);
        c.seekTime(blk.t0);
        QCOMPARE(c.row(), blk.firstRow);
        QVERIFY(c.seekAtOrBefore(std::nextafter(blk.t0, -1e9)));
        QCOMPARE(c.row(), blk.firstRow - 1);
    }
    c.seekTime(-5);
    QCOMPARE(c.row(), std::uint64_t{0});
    QVERIFY(!c.seekAtOrBefore(std::nextafter(w.front().t, -1e9)));
    c.seekTime(w.back().t + 1);
    QVERIFY(c.atEnd());
    QVERIFY(std::isnan(c.t()));
    QVERIFY(c.prev());
    QCOMPARE(c.row(), std::uint64_t(w.size() - 1));
}

void TestReplayPlayback::stepLandsOnEverySample() {
    session::Session s(m_dir);
    ReplayPlayer p(s);
    QCOMPARE(p.sampleCount(), std::uint64_t{4321});
    const auto& w = m_data.wrench;
    // The opening position is the first sample, due at once.
    std::vector<ReplayItem> items = drain(p, 0);
    QVERIFY(wrenchOf(items));
    QVERIFY(sameWrench(wrenchOf(items)->wrench, w[0]));
    for (std::size_t i = 1; i < w.size(); ++i) {
        QVERIFY(p.stepForward(0));
        items = drain(p, 0);
        const ReplayItem* it = wrenchOf(items);
        QVERIFY(it);
        QVERIFY2(sameWrench(it->wrench, w[i]), describe(it->wrench) + " != " + describe(w[i]));
        QCOMPARE(p.index(), std::uint64_t(i));
        QVERIFY(!p.playing());
    }
    QVERIFY(!p.stepForward(0));
    QVERIFY(drain(p, 0).empty());
    for (std::size_t i = w.size() - 1; i-- > 0;) {
        QVERIFY(p.stepBack(0));
        const ReplayItem* it = wrenchOf(items = drain(p, 0));
        QVERIFY(it);
        QVERIFY2(sameWrench(it->wrench, w[i]), describe(it->wrench) + " != " + describe(w[i]));
    }
    QVERIFY(!p.stepBack(0));
    QCOMPARE(p.navigations(), std::uint64_t(2 * (w.size() - 1)));
}

void TestReplayPlayback::seekReemitsTheConfigurationInForce() {
    session::Session s(m_dir);
    ReplayPlayer p(s);
    const auto& w = m_data.wrench;
    const auto& cfg = m_data.config;
    drain(p, 0);
    // Each sample as a seek target (every 7th, and every block's first): the configuration in
    // force is the last row at or before the sample's t.
    for (std::size_t i = 0; i < w.size(); i += (i % 1000 == 999 ? 1 : 7)) {
        p.seek(w[i].t, 0);
        const std::vector<ReplayItem> items = drain(p, 0);
        const ReplayItem* it = wrenchOf(items);
        QVERIFY(it);
        QVERIFY(sameWrench(it->wrench, w[i]));
        int inForce = -1;
        for (std::size_t c = 0; c < cfg.size(); ++c)
            if (cfg[c].t <= w[i].t) inForce = int(c);
        QVERIFY(!items.empty());
        if (inForce < 0) {
            QVERIFY(items.front().kind != ReplayItem::Kind::Configuration);
            continue;
        }
        QCOMPARE(int(items.front().kind), int(ReplayItem::Kind::Configuration));
        const ConfigurationSample& got = items.front().configuration;
        const ConfigurationSample& want = cfg[std::size_t(inForce)];
        QCOMPARE(got.t, want.t);
        QCOMPARE(got.sequence, want.sequence);
        QCOMPARE(got.q.tubeCount, 2);
        for (std::size_t k = 0; k < 2; ++k) {
            QCOMPARE(got.q.alpha[k], want.q.alpha[k]);
            QCOMPARE(got.q.beta[k], want.q.beta[k]);
        }
        QVERIFY(items.front().resent);
        QCOMPARE(int(items.back().kind), int(ReplayItem::Kind::Wrench));  // the sample comes last
    }
    // A target in a gap lands on the first sample after it: 1.5 s -> the burst's first (1.7 s).
    p.seek(1.5, 0);
    QVERIFY(sameWrench(wrenchOf(drain(p, 0))->wrench, w[1200]));
    p.seek(3.5, 0);
    QVERIFY(sameWrench(wrenchOf(drain(p, 0))->wrench, w[2820]));  // the lone one at 5 s
    p.seek(1e6, 0);
    QVERIFY(sameWrench(wrenchOf(drain(p, 0))->wrench, w.back()));
}

void TestReplayPlayback::sideStreamsInTimeOrder() {
    session::Session s(m_dir);
    ReplayPlayer p(s);
    QVERIFY(p.setSpeed(10, 0).empty());
    p.play(0);
    std::vector<ReplayItem> all;
    ReplayItem item;
    // Advance the wall clock to each due time in turn.
    for (int guard = 0; guard < 100000; ++guard) {
        const std::int64_t due = p.nextDueNs();
        if (due == std::numeric_limits<std::int64_t>::max()) break;
        const std::int64_t now = due == std::numeric_limits<std::int64_t>::min() ? 0 : due;
        while (p.takeDue(now, item)) all.push_back(item);
    }
    QVERIFY(!p.playing());
    QVERIFY(p.atEnd());
    std::size_t nw = 0, nc = 0, nm = 0;
    double last = -1e300;
    for (const ReplayItem& i : all) {
        QVERIFY2(i.t >= last, QByteArray::number(i.t, 'g', 17));
        last = i.t;
        if (i.kind == ReplayItem::Kind::Wrench) {
            QVERIFY(sameWrench(i.wrench, m_data.wrench[nw]));
            ++nw;
        } else if (i.kind == ReplayItem::Kind::Configuration) {
            // The first (before the first sample) is in force at the opening position: resent.
            QCOMPARE(i.configuration.sequence, m_data.config[nc].sequence);
            ++nc;
        } else {
            QCOMPARE(i.t, m_data.markers[nm].t);
            ++nm;
        }
    }
    QCOMPARE(nw, m_data.wrench.size());      // every sample once, in order
    QCOMPARE(nc, m_data.config.size() - 1);  // all but the one after the last sample
    QCOMPARE(nm, m_data.markers.size());
    // A configuration and a marker frame at exactly a sample's time (0.5 s: row 2, frame 4)
    // come before that sample, the configuration first.
    bool found = false;
    for (std::size_t k = 2; k < all.size(); ++k)
        if (all[k].kind == ReplayItem::Kind::Wrench && all[k].t == m_data.config[2].t) {
            found = true;
            QCOMPARE(int(all[k - 1].kind), int(ReplayItem::Kind::Markers));
            QCOMPARE(all[k - 1].t, all[k].t);
            QCOMPARE(int(all[k - 2].kind), int(ReplayItem::Kind::Configuration));
            QCOMPARE(all[k - 2].configuration.sequence, m_data.config[2].sequence);
        }
    QVERIFY(found);
}

void TestReplayPlayback::clockMapsSpeed_data() {
    QTest::addColumn<double>("speed");
    for (double v : {0.1, 0.5, 1.0, 4.0, 10.0}) QTest::newRow(QByteArray::number(v)) << v;
}

void TestReplayPlayback::clockMapsSpeed() {
    QFETCH(double, speed);
    session::Session s(m_dir);
    ReplayPlayer p(s);
    QVERIFY(p.setSpeed(speed, 0).empty());
    const std::int64_t t0Ns = 1'000'000'000'000;
    drain(p, t0Ns);
    p.play(t0Ns);
    const auto& w = m_data.wrench;
    ReplayItem item;
    std::size_t i = 1;
    // Samples only (a session without side rows would do; skip them here).
    while (i < 3000) {
        const std::int64_t due = p.nextDueNs();
        QVERIFY(!p.takeDue(due - 1, item));  // nothing a nanosecond early
        QVERIFY(p.takeDue(due, item));
        if (item.kind != ReplayItem::Kind::Wrench) continue;
        const std::int64_t want = t0Ns + std::llround((w[i].t - w[0].t) / speed * 1e9);
        QCOMPARE(due, want);  // the original spacing divided by the speed, to the nanosecond
        QVERIFY(sameWrench(item.wrench, w[i]));
        ++i;
    }
}

void TestReplayPlayback::speedRefusedWithAReason() {
    for (double v : {0.0, 0.05, 10.5, 20.0, -1.0, std::numeric_limits<double>::quiet_NaN(),
                     std::numeric_limits<double>::infinity()}) {
        const std::string why = checkReplaySpeed(v);
        QVERIFY2(!why.empty(), QByteArray::number(v));
        QVERIFY2(QString::fromStdString(why).startsWith("speed must be in 0.1..10, got"),
                 why.c_str());
    }
    QCOMPARE(QString::fromStdString(checkReplaySpeed(20)),
             QStringLiteral("speed must be in 0.1..10, got 20"));
    for (double v : {0.1, 1.0, 2.5, 10.0}) QVERIFY(checkReplaySpeed(v).empty());
    session::Session s(m_dir);
    ReplayPlayer p(s);
    QVERIFY(p.setSpeed(3, 0).empty());
    QVERIFY(!p.setSpeed(11, 0).empty());
    QCOMPARE(p.speed(), 3.0);  // the speed stays
    PlaybackClock c;
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument, c.setSpeed(0.01));
}

void TestReplayPlayback::speedChangeDoesNotJump() {
    session::Session s(m_dir);
    ReplayPlayer p(s);
    drain(p, 0);
    p.play(0);
    // Halfway to sample 1 (1 ms later at 1x) the speed goes to 4x: the remaining 0.5 ms of
    // session time takes 125 us.
    QVERIFY(p.setSpeed(4, 500'000).empty());
    QCOMPARE(p.clock().sessionTimeAt(500'000), m_data.wrench[0].t + 0.0005);
    const std::int64_t due = p.nextDueNs();
    QVERIFY(std::abs(due - (500'000 + 125'000)) <= 1);
}

void TestReplayPlayback::loopWrapsWithTheOriginalSpacing() {
    session::Session s(m_dir);
    ReplayPlayer p(s);
    const auto& w = m_data.wrench;
    // [0.1005, 0.2000001]: samples 101..200 of the 1 kHz run.
    QVERIFY(p.setLoop(0.1005, 0.2000001).empty());
    p.seekIndex(150, 0);
    drain(p, 0);
    p.play(0);
    std::vector<std::size_t> seen;
    std::int64_t wrapDue = 0;
    ReplayItem item;
    for (int guard = 0; seen.size() < 200 && guard < 100000; ++guard) {
        const std::int64_t due = p.nextDueNs();
        if (p.index() == 200 && wrapDue == 0) wrapDue = due;
        while (p.takeDue(due, item))
            if (item.kind == ReplayItem::Kind::Wrench)
                seen.push_back(std::size_t(item.wrench.sequence - 1000));
    }
    // 151..200, then 101..200, then 101..150.
    QCOMPARE(seen.size(), std::size_t{200});
    for (std::size_t k = 0; k < seen.size(); ++k) {
        const std::size_t want = k < 50 ? 151 + k : 101 + (k - 50) % 100;
        QCOMPARE(seen[k], want);
    }
    QCOMPARE(p.wraps(), std::uint64_t{2});
    QCOMPARE(p.navigations(), std::uint64_t{3});  // the seek, two wraps
    // The first wrap is due when sample 201 would have been: 51 ms after 150 at 1x.
    QVERIFY2(std::abs(wrapDue - std::llround((w[201].t - w[150].t) * 1e9)) <= 1,
             QByteArray::number(qlonglong(wrapDue)));
    p.clearLoop();
    QVERIFY(!p.looping());
}

void TestReplayPlayback::loopRefusals() {
    session::Session s(m_dir);
    ReplayPlayer p(s);
    QVERIFY(QString::fromStdString(p.setLoop(2, 1)).contains("end must be after the start"));
    QVERIFY(QString::fromStdString(p.setLoop(std::nan(""), 1)).contains("finite"));
    QVERIFY(QString::fromStdString(p.setLoop(3.1, 4.9))
                .contains("no sample in 3.1..4.9 s"));  // the gap
    QVERIFY(QString::fromStdString(p.setLoop(100, 200)).contains("the session spans"));
    QVERIFY(!p.looping());
    QVERIFY(p.setLoop(4.9, 5.05).empty());  // the lone sample at 5 s
    QVERIFY(p.looping());
}

void TestReplayPlayback::endPausesOnTheLastSample() {
    session::Session s(m_dir);
    ReplayPlayer p(s);
    p.seekIndex(4300, 0);
    drain(p, 0);
    p.play(0);
    ReplayItem item;
    std::size_t n = 0;
    for (int guard = 0; p.playing() && guard < 100000; ++guard) {
        const std::int64_t due = p.nextDueNs();
        const std::int64_t now = due == std::numeric_limits<std::int64_t>::min() ? 0 : due;
        while (p.takeDue(now, item))
            if (item.kind == ReplayItem::Kind::Wrench) ++n;
    }
    QCOMPARE(n, std::size_t{20});  // 4301 .. 4320; the configuration at 9 s never comes
    QVERIFY(p.atEnd());
    QCOMPARE(p.index(), std::uint64_t{4320});
    QCOMPARE(p.nextDueNs(), std::numeric_limits<std::int64_t>::max());
    QVERIFY(!p.stepForward(0));
}

void TestReplayPlayback::jumpAndEnds() {
    session::Session s(m_dir);
    ReplayPlayer p(s);
    const auto& w = m_data.wrench;
    p.seekIndex(100, 0);  // 0.1 s
    p.jump(1.0, 0);       // 1.1 s: sample 1100 (or 1101, as the sum rounds)
    QCOMPARE(p.index(), std::uint64_t(firstAtOrAfter(w, w[100].t + 1.0)));
    QVERIFY(p.index() == 1100 || p.index() == 1101);
    p.jump(0.5, 0);  // 1.6 s in the gap: the burst's first
    QCOMPARE(p.index(), std::uint64_t{1200});
    p.jump(-1.0, 0);  // 0.7 s
    QCOMPARE(p.index(), std::uint64_t(firstAtOrAfter(w, w[1200].t - 1.0)));
    QVERIFY(std::abs(p.time() - 0.7) < 1.001e-3);
    p.toEnd(0);
    QCOMPARE(p.index(), std::uint64_t{4320});
    p.jump(1.0, 0);
    QCOMPARE(p.index(), std::uint64_t{4320});
    p.toStart(0);
    QCOMPARE(p.index(), std::uint64_t{0});
    p.jump(-1.0, 0);
    QCOMPARE(p.index(), std::uint64_t{0});
    QVERIFY(sameWrench(p.currentSample(), w[0]));
}

void TestReplayPlayback::markersInCorrespondenceOrderAndRegistered() {
    const std::string dir = m_tmp.filePath("tracker").toStdString();
    ReplaySessionSpec spec;
    test::appendRun(spec.wrenchNs, 0, 1'000'000, 50);
    spec.markerNs = {10'000'000, 20'000'000};
    test::writeReplaySession(dir, spec);
    // markers.csv by hand, in the tracker frame, its names in another order than the
    // correspondence's (m1 at the tip, m2, m3) and a stray marker.
    {
        std::ofstream f(dir + "/markers.csv", std::ios::trunc);
        f << "t,marker,x,y,z\n"
          << "0.01,stray,9,9,9\n0.01,m3,0.3,0,0\n0.01,m1,0.1,0,0\n0.01,m2,,,\n"
          << "0.02,stray,9,9,9\n0.02,m3,0.3,0,1\n0.02,m1,0.1,0,1\n0.02,m2,0.2,0,1\n";
    }
    session::SessionInfo info = session::readSessionJson(dir);
    info.markerFrame = "tracker";
    session::writeSessionJson(dir, info);
    {
        session::Session s(dir);
        ReplayPlayer p(s);  // tracker frame, no registration: not replayed, said so
        QVERIFY(!p.hasMarkers());
        QVERIFY(!p.notes().empty());
        QVERIFY(QString::fromStdString(p.notes().back()).contains("no registration"));
    }
    session::RegistrationDescription reg;
    reg.method = "fiducials";
    reg.R_WT = Eigen::AngleAxisd(M_PI / 2, Vec3::UnitZ()).toRotationMatrix();
    reg.t_WT = Vec3(1, 2, 3);
    info.registration = reg;
    session::writeSessionJson(dir, info);
    session::Session s(dir);
    ReplayPlayer p(s);
    QVERIFY(p.hasMarkers());
    QCOMPARE(p.markerNames(), (std::vector<std::string>{"m1", "m2", "m3", "stray"}));
    MarkerFrame f;
    p.markerFrame(0, f);
    QCOMPARE(f.count, 4);
    QCOMPARE(f.t, 0.01);
    // x_W = R_WT x_T + t_WT: (0.1, 0, 0) -> (1, 2.1, 3).
    QVERIFY((f.p_W[0] - Vec3(1, 2.1, 3)).norm() < 1e-15);
    QVERIFY(!f.p_W[1].allFinite());  // occluded stays NaN, never zero
    QVERIFY((f.p_W[2] - Vec3(1, 2.3, 3)).norm() < 1e-15);
    QVERIFY((f.p_W[3] - Vec3(-8, 11, 12)).norm() < 1e-14);
    QVERIFY(std::isnan(f.s[0]));
    p.markerFrame(1, f);
    QVERIFY((f.p_W[1] - Vec3(1, 2.2, 4)).norm() < 1e-15);
    // A seek 5 ms after a frame re-emits it, before the sample.
    p.seek(0.025, 0);
    const std::vector<ReplayItem> items = drain(p, 0);
    QCOMPARE(items.size(), std::size_t{2});
    QCOMPARE(int(items[0].kind), int(ReplayItem::Kind::Markers));
    QCOMPARE(items[0].markerFrame, std::size_t{1});
}

void TestReplayPlayback::nominalRateFromTheFirstBlock() {
    const std::string dir = m_tmp.filePath("norate").toStdString();
    ReplaySessionSpec spec;
    test::appendRun(spec.wrenchNs, 0, 500'000, 600);            // 2 kHz
    test::appendRun(spec.wrenchNs, 400'000'000, 100'000, 100);  // a faster tail in block 0
    spec.sampleRateHz = 0;
    test::writeReplaySession(dir, spec);
    session::Session s(dir);
    ReplayPlayer p(s);
    QVERIFY(std::abs(p.nominalRateHz() - 2000) < 1e-6);
    session::Session s8(m_dir);
    QCOMPARE(ReplayPlayer(s8).nominalRateHz(), 8000.0);  // session.json's
}

void TestReplayPlayback::incompleteIndexRefused() {
    const std::string dir = m_tmp.filePath("noindex").toStdString();
    ReplaySessionSpec spec;
    test::appendRun(spec.wrenchNs, 0, 1'000'000, 2500);
    test::writeReplaySession(dir, spec);
    QVERIFY(std::filesystem::remove(dir + "/wrench.csv.index"));
    session::Session s(dir);
    try {
        ReplayPlayer p(s);
        QFAIL("a session whose index does not cover wrench.csv was played");
    } catch (const session::SessionError& e) {
        QVERIFY2(QString::fromUtf8(e.what()).contains("wrench.csv: its index does not cover"),
                 e.what());
    }
    QVERIFY(s.buildIndexes({}, false));
    ReplayPlayer p(s);
    QCOMPARE(p.sampleCount(), std::uint64_t{2500});
}

void TestReplayPlayback::seekAnywhereIsOneBlockRead() {
    // 200,000 samples at 8 kHz (25 s, 200 blocks): 2,000 seeks to random times each land on
    // the first sample at or after the target and read at most one block; the player never
    // holds more than one block of the wrench stream.
    const std::string dir = m_tmp.filePath("long").toStdString();
    ReplaySessionSpec spec;
    test::appendRun(spec.wrenchNs, 0, 125'000, 200'000);
    test::appendRun(spec.configNs, 0, 10'000'000, 2500);  // 100 Hz: 3 blocks
    const ReplaySessionData d = test::writeReplaySession(dir, spec);
    session::Session s(dir);
    QCOMPARE(s.wrench().blockCount(), std::size_t{200});
    ReplayCursor c(s.wrench());
    ReplayPlayer p(s);
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> when(-1.0, 26.0);
    const std::int64_t began = steadyNowNs();
    for (int k = 0; k < 2000; ++k) {
        const double t = when(rng);
        const std::uint64_t reads = c.blockReads();
        c.seekTime(t);
        QVERIFY(c.blockReads() - reads <= 1);
        const std::size_t want = firstAtOrAfter(d.wrench, t);
        if (t > d.wrench.back().t)
            QVERIFY(c.atEnd());
        else
            QCOMPARE(c.row(), std::uint64_t(want));
        p.seek(t, 0);
        QCOMPARE(p.index(), std::uint64_t(want));
        std::vector<ReplayItem> items = drain(p, 0);
        QCOMPARE(int(items.front().kind), int(ReplayItem::Kind::Configuration));
        QVERIFY(items.front().t <= d.wrench[want].t);
        QVERIFY(items.front().t > d.wrench[want].t - 0.01);  // the row in force, 100 Hz
    }
    const double perSeekUs = double(steadyNowNs() - began) * 1e-3 / 2000.0;
    qInfo("2000 random seeks over 200 blocks: %.1f us per cursor + player seek", perSeekUs);
}

void TestReplayPlayback::markersStreamAcrossBlocks() {
    // 2,400 marker frames of 3 markers at 500 Hz (7,200 rows: 8 index blocks of markers.csv)
    // under 5 s of samples at 1 kHz: played through, every frame comes once, in order, with its
    // recorded positions; a seek reads at most two marker blocks (one; two when it lands after
    // a block's last frame) and re-emits the newest frame at or before the target.
    const std::string dir = m_tmp.filePath("markerblocks").toStdString();
    ReplaySessionSpec spec;
    test::appendRun(spec.wrenchNs, 0, 1'000'000, 5000);
    test::appendRun(spec.markerNs, 5'000'000, 2'000'000, 2400);
    const ReplaySessionData d = test::writeReplaySession(dir, spec);
    session::Session s(dir);
    QVERIFY(s.markers());
    QCOMPARE(s.markers()->rows().blockCount(), std::size_t{8});
    ReplayPlayer p(s);
    QVERIFY(p.hasMarkers());
    QCOMPARE(p.markerBlockReads(), std::uint64_t{1});  // opening: the first block only
    QVERIFY(p.setSpeed(10, 0).empty());
    p.play(0);
    std::vector<ReplayItem> all;
    ReplayItem item;
    MarkerFrame f;
    std::size_t nm = 0;
    for (int guard = 0; guard < 100000; ++guard) {
        const std::int64_t due = p.nextDueNs();
        if (due == std::numeric_limits<std::int64_t>::max()) break;
        const std::int64_t now = due == std::numeric_limits<std::int64_t>::min() ? 0 : due;
        while (p.takeDue(now, item)) {
            if (item.kind != ReplayItem::Kind::Markers) continue;
            p.markerFrame(item.markerFrame, f);  // as the device does, right after taking it
            QVERIFY(nm < d.markers.size());
            QCOMPARE(f.t, d.markers[nm].t);
            QCOMPARE(item.t, d.markers[nm].t);
            QCOMPARE(f.count, 3);
            for (std::size_t k = 0; k < 3; ++k)
                for (int c = 0; c < 3; ++c)
                    QVERIFY((std::isnan(f.p_W[k][c]) && std::isnan(d.markers[nm].p_W[k][c])) ||
                            f.p_W[k][c] == d.markers[nm].p_W[k][c]);
            ++nm;
        }
    }
    QCOMPARE(nm, d.markers.size());
    QCOMPARE(p.markerBlockReads(), std::uint64_t{8});  // each block once
    std::mt19937_64 rng(12);
    std::uniform_real_distribution<double> when(0.1, 4.9);
    for (int k = 0; k < 200; ++k) {
        const double t = when(rng);
        const std::uint64_t reads = p.markerBlockReads();
        p.seek(t, 0);
        QVERIFY(p.markerBlockReads() - reads <= 2);
        const std::vector<ReplayItem> items = drain(p, 0);
        const double at = p.time();
        std::size_t newest = 0;
        for (std::size_t i = 0; i < d.markers.size() && d.markers[i].t <= at; ++i) newest = i;
        const auto it = std::find_if(items.begin(), items.end(),
                                     [](const ReplayItem& i) { return i.kind == ReplayItem::Kind::Markers; });
        QVERIFY(it != items.end());
        p.markerFrame(it->markerFrame, f);
        QCOMPARE(f.t, d.markers[newest].t);
        QCOMPARE(f.p_W[1].x(), d.markers[newest].p_W[1].x());
    }
}

QTEST_GUILESS_MAIN(TestReplayPlayback)
#include "tst_replay_playback.moc"
