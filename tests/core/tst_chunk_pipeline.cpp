// Issue 9: ctr::ChunkPipeline, the scheduler of offline streams. Serial stages see chunks in
// order, one at a time; Parallel ones overlap; at most `slotCount` chunks are in flight; the
// earliest failing chunk's exception is rethrown and no later chunk is written.
#include <QtTest>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include "ctr/chunk_pipeline.h"

using ctr::ChunkPipeline;
using Order = ChunkPipeline::Order;

class TestChunkPipeline : public QObject {
    Q_OBJECT
private slots:
    void serialStagesSeeChunksInOrder_data();
    void serialStagesSeeChunksInOrder();
    void parallelStagesOverlap();
    void earliestErrorWins();
    void sourceErrorAndEmptyInput();
    void badArguments();
};

void TestChunkPipeline::serialStagesSeeChunksInOrder_data() {
    QTest::addColumn<int>("threads");
    QTest::addColumn<int>("slotCount");
    QTest::newRow("1 thread, 1 slot") << 1 << 1;
    QTest::newRow("2 threads, 4 slotCount") << 2 << 4;
    QTest::newRow("8 threads, 3 slotCount") << 8 << 3;
    QTest::newRow("8 threads, 16 slotCount") << 8 << 16;
}

void TestChunkPipeline::serialStagesSeeChunksInOrder() {
    QFETCH(int, threads);
    QFETCH(int, slotCount);
    constexpr std::size_t kChunks = 200;
    std::mutex m;
    std::vector<std::size_t> serial1, serial2;
    std::atomic<int> inFlight{0}, maxInFlight{0}, inSerial1{0};
    bool overlapSerial = false;
    std::vector<int> slotOwner(static_cast<std::size_t>(slotCount), -1);
    bool slotClash = false;
    const ChunkPipeline p(threads, slotCount);
    const auto jitter = [](std::size_t chunk) {
        std::this_thread::sleep_for(std::chrono::microseconds((chunk * 7919) % 300));
    };
    const std::size_t n = p.run(
        [&](std::size_t chunk, std::size_t slot, int) {
            if (chunk == kChunks) return false;
            std::lock_guard<std::mutex> lock(m);
            if (slotOwner[slot] != -1) slotClash = true;  // the slot's last chunk not finished
            slotOwner[slot] = static_cast<int>(chunk);
            if (slot != chunk % static_cast<std::size_t>(slotCount)) slotClash = true;
            const int f = ++inFlight;
            maxInFlight = std::max(maxInFlight.load(), f);
            return true;
        },
        {{Order::Parallel, [&](std::size_t c, std::size_t, int) { jitter(c); }},
         {Order::Serial,
          [&](std::size_t c, std::size_t, int) {
              if (++inSerial1 > 1) overlapSerial = true;
              jitter(c + 1);
              {
                  std::lock_guard<std::mutex> lock(m);
                  serial1.push_back(c);
              }
              --inSerial1;
          }},
         {Order::Parallel, [&](std::size_t c, std::size_t, int) { jitter(c + 2); }},
         {Order::Serial, [&](std::size_t c, std::size_t slot, int) {
              std::lock_guard<std::mutex> lock(m);
              serial2.push_back(c);
              slotOwner[slot] = -1;
              --inFlight;
          }}});
    QCOMPARE(n, kChunks);
    QCOMPARE(serial1.size(), kChunks);
    QCOMPARE(serial2.size(), kChunks);
    for (std::size_t i = 0; i < kChunks; ++i) {
        QCOMPARE(serial1[i], i);
        QCOMPARE(serial2[i], i);
    }
    QVERIFY(!overlapSerial);
    QVERIFY(!slotClash);
    QVERIFY(maxInFlight.load() <= slotCount);
}

void TestChunkPipeline::parallelStagesOverlap() {
    // Two threads and a Parallel stage that waits until two chunks are inside it at once:
    // finishes only if they do run concurrently (else it would give up after 2 s and fail).
    std::atomic<int> inside{0};
    std::atomic<bool> sawTwo{false};
    const ChunkPipeline p(2, 4);
    p.run([](std::size_t chunk, std::size_t, int) { return chunk < 8; },
          {{Order::Parallel, [&](std::size_t, std::size_t, int) {
                ++inside;
                const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(2);
                while (inside.load() < 2 && !sawTwo && std::chrono::steady_clock::now() < until)
                    std::this_thread::yield();
                if (inside.load() >= 2) sawTwo = true;
                --inside;
            }}});
    QVERIFY(sawTwo);
}

void TestChunkPipeline::earliestErrorWins() {
    // Chunk 5 fails in the Parallel stage, chunk 9 earlier in time (it fails at once, chunk 5
    // after a delay): run() rethrows chunk 5's, the writer saw exactly chunks 0..4.
    for (int threads : {1, 2, 4}) {
        std::vector<std::size_t> written;
        const ChunkPipeline p(threads, 8);
        try {
            p.run([](std::size_t chunk, std::size_t, int) { return chunk < 20; },
                  {{Order::Parallel,
                    [](std::size_t c, std::size_t, int) {
                        if (c == 5) {
                            std::this_thread::sleep_for(std::chrono::milliseconds(20));
                            throw std::runtime_error("chunk 5");
                        }
                        if (c == 9) throw std::runtime_error("chunk 9");
                    }},
                   {Order::Serial,
                    [&](std::size_t c, std::size_t, int) { written.push_back(c); }}});
            QFAIL("no exception");
        } catch (const std::runtime_error& e) {
            QCOMPARE(QString(e.what()), QString("chunk 5"));
        }
        QCOMPARE(written, (std::vector<std::size_t>{0, 1, 2, 3, 4}));
    }
}

void TestChunkPipeline::sourceErrorAndEmptyInput() {
    const ChunkPipeline p(3, 3);
    std::vector<std::size_t> written;
    QVERIFY_THROWS_EXCEPTION(
        std::logic_error,
        p.run(
            [](std::size_t chunk, std::size_t, int) {
                if (chunk == 4) throw std::logic_error("read");
                return true;
            },
            {{Order::Serial, [&](std::size_t c, std::size_t, int) { written.push_back(c); }}}));
    QCOMPARE(written, (std::vector<std::size_t>{0, 1, 2, 3}));
    int calls = 0;
    QCOMPARE(p.run([](std::size_t, std::size_t, int) { return false; },
                   {{Order::Serial, [&](std::size_t, std::size_t, int) { ++calls; }}}),
             std::size_t{0});
    QCOMPARE(calls, 0);
}

void TestChunkPipeline::badArguments() {
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument, ChunkPipeline(0, 1));
    QVERIFY_THROWS_EXCEPTION(std::invalid_argument, ChunkPipeline(1, 0));
    QVERIFY(ctr::hardwareThreads() >= 1);
}

QTEST_APPLESS_MAIN(TestChunkPipeline)
#include "tst_chunk_pipeline.moc"
