#include "ctr/chunk_pipeline.h"

#include <condition_variable>
#include <deque>
#include <exception>
#include <limits>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

namespace ctr {

namespace {

constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();

struct Flight {
    std::size_t chunk = 0;
    std::size_t next = 0;  // the next stage to run
    bool running = false;
};

/// The scheduler's state, under one mutex: tasks are whole stages of whole chunks (milliseconds
/// each), so one lock per task costs nothing measurable.
struct Scheduler {
    const ChunkPipeline::Source& source;
    const std::vector<ChunkPipeline::Stage>& stages;
    const std::size_t slots;

    std::mutex mutex;
    std::condition_variable changed;
    std::deque<Flight> flights;          // chunks read and not finished, oldest first
    std::vector<std::size_t> serialNext; // per stage: the chunk a Serial stage takes next
    std::size_t nextChunk = 0;           // the chunk the source reads next
    bool reading = false, eof = false;
    int running = 0;
    std::size_t failedAt = kNone;        // the earliest chunk that failed
    std::map<std::size_t, std::exception_ptr> errors;

    Scheduler(const ChunkPipeline::Source& s, const std::vector<ChunkPipeline::Stage>& st,
              std::size_t n)
        : source(s), stages(st), slots(n), serialNext(st.size(), 0) {}

    /// A task: a flight's next stage, or (flight null) reading the next chunk.
    struct Task {
        bool valid = false;
        Flight* flight = nullptr;
    };

    Task pick() {
        for (Flight& f : flights) {
            // Finished flights wait for the older ones before them to free their slots.
            if (f.running || f.chunk >= failedAt || f.next == stages.size()) continue;
            const ChunkPipeline::Stage& stage = stages[f.next];
            if (stage.order == ChunkPipeline::Order::Serial && serialNext[f.next] != f.chunk)
                continue;
            return {true, &f};
        }
        if (!reading && !eof && nextChunk < failedAt && flights.size() < slots)
            return {true, nullptr};
        return {};
    }

    bool finished() {
        return running == 0 && !pick().valid && (eof || failedAt != kNone);
    }

    void fail(std::size_t chunk, std::exception_ptr error) {
        errors.emplace(chunk, error);
        if (chunk < failedAt) failedAt = chunk;
    }

    void work(int thread) {
        std::unique_lock<std::mutex> lock(mutex);
        while (true) {
            const Task task = pick();
            if (!task.valid) {
                if (finished()) {
                    changed.notify_all();
                    return;
                }
                changed.wait(lock);
                continue;
            }
            ++running;
            if (!task.flight) {
                const std::size_t chunk = nextChunk;
                reading = true;
                lock.unlock();
                bool more = false;
                std::exception_ptr error;
                try {
                    more = source(chunk, chunk % slots, thread);
                } catch (...) {
                    error = std::current_exception();
                }
                lock.lock();
                reading = false;
                if (error) {
                    fail(chunk, error);
                } else if (more) {
                    flights.push_back(Flight{chunk, 0, false});
                    ++nextChunk;
                    if (stages.empty()) flights.pop_back();
                } else {
                    eof = true;
                }
            } else {
                // A deque keeps references to the other elements valid across push_back and
                // pop_front, and a running flight is never popped.
                Flight& f = *task.flight;
                f.running = true;
                const std::size_t chunk = f.chunk, stage = f.next;
                lock.unlock();
                std::exception_ptr error;
                try {
                    stages[stage].run(chunk, chunk % slots, thread);
                } catch (...) {
                    error = std::current_exception();
                }
                lock.lock();
                f.running = false;
                if (error) {
                    fail(chunk, error);
                } else {
                    if (stages[stage].order == ChunkPipeline::Order::Serial) ++serialNext[stage];
                    ++f.next;
                }
                // Finished (or failed, or beyond a failure) flights at the front free their slot.
                while (!flights.empty() && !flights.front().running &&
                       (flights.front().next == stages.size() ||
                        flights.front().chunk >= failedAt))
                    flights.pop_front();
            }
            --running;
            changed.notify_all();
        }
    }
};

}  // namespace

ChunkPipeline::ChunkPipeline(int threads, int slotCount) : m_threads(threads), m_slots(slotCount) {
    if (threads < 1)
        throw std::invalid_argument("ChunkPipeline: threads must be >= 1, got " +
                                    std::to_string(threads));
    if (slotCount < 1)
        throw std::invalid_argument("ChunkPipeline: slots must be >= 1, got " +
                                    std::to_string(slotCount));
}

std::size_t ChunkPipeline::run(const Source& source, const std::vector<Stage>& stages) const {
    Scheduler s(source, stages, static_cast<std::size_t>(m_slots));
    std::vector<std::thread> helpers;
    helpers.reserve(static_cast<std::size_t>(m_threads - 1));
    try {
        for (int i = 1; i < m_threads; ++i) helpers.emplace_back([&s, i] { s.work(i); });
    } catch (...) {
        // No more threads: the ones started and this one do the work.
    }
    s.work(0);
    for (std::thread& t : helpers) t.join();
    if (s.failedAt != kNone) std::rethrow_exception(s.errors.at(s.failedAt));
    return s.nextChunk;
}

int hardwareThreads() noexcept {
    const unsigned n = std::thread::hardware_concurrency();
    return n == 0 ? 1 : static_cast<int>(n);
}

}  // namespace ctr
