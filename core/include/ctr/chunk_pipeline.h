#pragma once
/// Runs an offline stream (a recorded wrench file, a session to re-estimate) through a fixed list
/// of stages in chunks of rows, on every core, with the result in input order.
///
/// A chunk is read by the source (one at a time, in order), then passes each stage in turn.
/// A Serial stage sees the chunks one at a time in chunk order (a filter, the writer); a
/// Parallel stage may run on several chunks at once on different threads (parsing, estimating,
/// formatting). At most `slots` chunks are in flight: chunk c uses slot c % slots, so the
/// caller's per-slot buffers bound the memory whatever the stream's length. Threads prefer the
/// oldest chunk's next stage, so output flows while later chunks are read.
///
/// Determinism: each chunk's stages run in order and every Serial stage sees chunks in order,
/// so with stages that depend only on their chunk (Parallel) or on the chunks before it
/// (Serial) the result is the same for any thread count.
///
/// Errors: a stage (or the source) that throws stops the stream at that chunk: no stage starts
/// for it or any later chunk, the earlier chunks run to the end (so what is written before the
/// error is the same for any thread count), and run() rethrows the exception of the earliest
/// chunk that failed, on the calling thread.

#include <cstddef>
#include <functional>
#include <vector>

namespace ctr {

class ChunkPipeline {
public:
    enum class Order { Serial, Parallel };
    /// chunk: 0, 1, ... in input order; slot = chunk % slots; thread: 0 .. threads-1, the index
    /// of the thread running it (for per-thread workspaces).
    using StageFunction = std::function<void(std::size_t chunk, std::size_t slot, int thread)>;
    struct Stage {
        Order order = Order::Parallel;
        StageFunction run;
    };
    /// Fills the slot with the next chunk; false when the input has no more rows (the slot is
    /// then unused). Called for one chunk at a time, in order.
    using Source = std::function<bool(std::size_t chunk, std::size_t slot, int thread)>;

    /// threads >= 1 (the calling thread is one of them); slotCount >= 1. Throws std::invalid_argument.
    ChunkPipeline(int threads, int slotCount);

    int threads() const { return m_threads; }
    int slotCount() const { return m_slots; }

    /// Runs the stream to its end (or its first error, rethrown). Returns the number of chunks.
    std::size_t run(const Source& source, const std::vector<Stage>& stages) const;

private:
    int m_threads;
    int m_slots;
};

/// The number of threads "all cores" means: std::thread::hardware_concurrency(), at least 1.
int hardwareThreads() noexcept;

}  // namespace ctr
