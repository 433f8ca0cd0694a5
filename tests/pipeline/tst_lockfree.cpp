// ctr::SpscQueue and ctr::TripleBuffer (core/lockfree.h) between two real threads: order, no
// loss, full and empty behaviour; a latest-value slot that never shows a torn or an older value.
// Run under ThreadSanitizer too (the tsan preset): the assertions cover the values, TSan the
// memory ordering.
#include <QtTest>

#include <array>
#include <atomic>
#include <cstdint>
#include <thread>

#include "ctr/lockfree.h"

using namespace ctr;

namespace {

// Several fields derived from one number: a reader that sees a mix of two writes (a torn value)
// finds them inconsistent.
struct Multi {
    std::int64_t seq = -1;
    std::array<std::int64_t, 15> fields{};
    double half = -0.5;

    static Multi make(std::int64_t seq) {
        Multi m;
        m.seq = seq;
        for (std::size_t i = 0; i < m.fields.size(); ++i)
            m.fields[i] = seq * 31 + static_cast<std::int64_t>(i);
        m.half = static_cast<double>(seq) * 0.5;
        return m;
    }
    bool consistent() const {
        for (std::size_t i = 0; i < fields.size(); ++i)
            if (fields[i] != seq * 31 + static_cast<std::int64_t>(i)) return false;
        return half == static_cast<double>(seq) * 0.5;
    }
};

}  // namespace

class TestLockfree : public QObject {
    Q_OBJECT
private slots:
    void queueCapacityRoundsUp_data();
    void queueCapacityRoundsUp();
    void queueFullAndEmpty();
    void queueOrderAndNoLossAcrossThreads();
    void tripleBufferSingleThread();
    void tripleBufferNeverTornNorOlder();
};

void TestLockfree::queueCapacityRoundsUp_data() {
    QTest::addColumn<int>("requested");
    QTest::addColumn<int>("capacity");
    // One slot of the power-of-two ring stays empty to tell full from empty.
    QTest::newRow("1") << 1 << 1;
    QTest::newRow("3") << 3 << 3;
    QTest::newRow("5") << 5 << 7;
    QTest::newRow("1000") << 1000 << 1023;
    QTest::newRow("1024") << 1024 << 2047;
}

void TestLockfree::queueCapacityRoundsUp() {
    QFETCH(int, requested);
    QFETCH(int, capacity);
    SpscQueue<int> q(static_cast<std::size_t>(requested));
    QCOMPARE(q.capacity(), static_cast<std::size_t>(capacity));
    QVERIFY(q.capacity() >= static_cast<std::size_t>(requested));
}

void TestLockfree::queueFullAndEmpty() {
    SpscQueue<int> q(5);
    int out = -1;
    QVERIFY(!q.tryPop(out));
    QCOMPARE(out, -1);  // untouched when empty
    QCOMPARE(q.size(), std::size_t(0));
    const int n = static_cast<int>(q.capacity());
    for (int i = 0; i < n; ++i) QVERIFY(q.tryPush(i));
    QCOMPARE(q.size(), q.capacity());
    QVERIFY(!q.tryPush(99));  // full: refused, nothing stored
    for (int i = 0; i < n; ++i) {
        QVERIFY(q.tryPop(out));
        QCOMPARE(out, i);
    }
    QVERIFY(!q.tryPop(out));
    // Wrap around the ring several times, at every fill level.
    int next = 0, expected = 0;
    for (int round = 0; round < 50; ++round) {
        for (int i = 0; i < round % (n + 1); ++i) QVERIFY(q.tryPush(next++));
        while (q.tryPop(out)) QCOMPARE(out, expected++);
    }
    QCOMPARE(expected, next);
    QCOMPARE(q.size(), std::size_t(0));
}

void TestLockfree::queueOrderAndNoLossAcrossThreads() {
    constexpr std::int64_t kItems = 1'000'000;
    SpscQueue<std::int64_t> q(1000);  // small: the producer meets a full queue often
    std::atomic<std::int64_t> fullHits{0};
    std::thread producer([&] {
        for (std::int64_t i = 0; i < kItems; ++i) {
            while (!q.tryPush(i)) {
                fullHits.fetch_add(1, std::memory_order_relaxed);
                std::this_thread::yield();
            }
        }
    });
    std::int64_t expected = 0, wrong = 0, emptyHits = 0;
    while (expected < kItems) {
        std::int64_t v = -1;
        if (!q.tryPop(v)) {
            ++emptyHits;
            std::this_thread::yield();
            continue;
        }
        if (v != expected) ++wrong;
        ++expected;
    }
    producer.join();
    std::int64_t extra = 0;
    QVERIFY(!q.tryPop(extra));  // nothing duplicated
    QCOMPARE(wrong, std::int64_t(0));
    QCOMPARE(expected, kItems);
    qInfo("producer found the queue full %lld times, consumer found it empty %lld times",
          static_cast<long long>(fullHits.load()), static_cast<long long>(emptyHits));
}

void TestLockfree::tripleBufferSingleThread() {
    TripleBuffer<Multi> b(Multi::make(-1));
    QVERIFY(!b.update());  // nothing published yet
    QCOMPARE(b.front().seq, std::int64_t(-1));
    b.back() = Multi::make(1);
    b.publish();
    b.back() = Multi::make(2);
    b.publish();  // overwrites 1 before the reader looked: the reader gets the newest
    QVERIFY(b.update());
    QCOMPARE(b.front().seq, std::int64_t(2));
    QVERIFY(b.front().consistent());
    QVERIFY(!b.update());  // already taken: front() stays
    QCOMPARE(b.front().seq, std::int64_t(2));
}

void TestLockfree::tripleBufferNeverTornNorOlder() {
    constexpr std::int64_t kWrites = 1'000'000;
    TripleBuffer<Multi> b(Multi::make(-1));
    std::atomic<bool> done{false};
    std::thread writer([&] {
        for (std::int64_t i = 0; i < kWrites; ++i) {
            b.back() = Multi::make(i);
            b.publish();
            // Let the reader in now and then: unthrottled, the writer finishes its million
            // values before the reader has looked a handful of times.
            if (i % 64 == 0) std::this_thread::yield();
        }
        done.store(true, std::memory_order_release);
    });
    std::int64_t last = -1, torn = 0, older = 0, updates = 0;
    for (;;) {
        // Read `done` before update(): if the writer had finished and nothing is fresh, its
        // last publish has been taken.
        const bool finished = done.load(std::memory_order_acquire);
        if (b.update()) {
            ++updates;
            const Multi& m = b.front();
            if (!m.consistent()) ++torn;
            if (m.seq <= last) ++older;  // each update brings a value newer than the previous
            last = m.seq;
        } else if (finished) {
            break;
        }
    }
    writer.join();
    QCOMPARE(torn, std::int64_t(0));
    QCOMPARE(older, std::int64_t(0));
    QCOMPARE(last, kWrites - 1);  // the newest value arrives
    QVERIFY(updates > 0);
    qInfo("reader took %lld of %lld values", static_cast<long long>(updates),
          static_cast<long long>(kWrites));
}

QTEST_APPLESS_MAIN(TestLockfree)
#include "tst_lockfree.moc"
