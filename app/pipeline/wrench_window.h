#pragma once
/// Averaging windows of the estimator worker (issue 11, the sweep): a controlling thread asks
/// for "the mean and spread of the conditioned base wrench of every sample acquired in [from,
/// to)"; the worker adds each sample it conditions (SamplePipeline::condition's input_B: the
/// calibrated, tared, unfiltered base wrench, the one conditioning every consumer shares) to the
/// window in force and hands the result back when a sample acquired at or after `to` arrives.
/// So a hold of the sweep averages exactly the samples the estimator saw, through no second
/// calibration, and the samples of a window are those of the session's wrench.csv between
/// its first and last time (same host clock, same acquisition stamp: RecordTap's acquiredNs).
///
/// Only samples the gate accepted (status Ok) are averaged; refused ones (non-finite,
/// saturated, outliers, device errors) and samples the worker skipped (a backlog past
/// maxBacklog: not conditioned) are counted, so that a hold can say it is incomplete.
///
/// Threads: one controlling thread (request, tryTake, cancelThrough), one worker (add, skip).
/// The worker side allocates nothing, never blocks, never throws; the queues are sized once.

#include <atomic>
#include <cstdint>

#include "ctr/lockfree.h"
#include "ctr/status.h"
#include "ctr/types.h"

namespace ctr::pipeline {

struct WrenchWindowRequest {
    std::uint64_t id = 0;     ///< > 0, increasing
    std::int64_t fromNs = 0;  ///< host steady clock, inclusive
    std::int64_t toNs = 0;    ///< exclusive; > fromNs
};

struct WrenchWindowResult {
    std::uint64_t id = 0;
    std::int64_t firstNs = 0, lastNs = 0;  ///< acquisition of the first and last averaged sample
    int samples = 0;  ///< averaged (gate Ok)
    int refused = 0;  ///< in the window, refused by the gate or flagged by the device
    /// In the window and never conditioned. The worker conditions every sample, also those
    /// whose estimate it skips (they are averaged like the rest), so this is 0 today.
    int skipped = 0;
    Vec6 mean_B = Vec6::Zero();  ///< fx, fy, fz (N), mx, my, mz (N·m), base frame
    Vec6 std_B = Vec6::Zero();   ///< sample standard deviation (n - 1); 0 for n < 2
};

class WrenchWindows {
public:
    static constexpr std::size_t kCapacity = 15;

    // --- controlling thread ---
    /// Queues a window (false if kCapacity are waiting). Windows are served in order; one whose
    /// `to` has passed when the worker reaches it yields a result with no samples.
    bool request(const WrenchWindowRequest& r) noexcept { return m_requests.tryPush(r); }
    /// A finished window's result, in request order.
    bool tryTake(WrenchWindowResult& out) noexcept { return m_results.tryPop(out); }
    /// Windows with id <= `id` are dropped by the worker without a result (an aborted hold).
    void cancelThrough(std::uint64_t id) noexcept { m_cancelled.store(id, std::memory_order_release); }

    // --- worker thread ---
    /// A conditioned sample (its gate status and input_B) acquired at acquiredNs.
    void add(std::int64_t acquiredNs, EstimateStatus status, const Wrench& input_B) noexcept;
    /// A sample that was never conditioned (no caller today: see Result::skipped).
    void skip(std::int64_t acquiredNs) noexcept;

private:
    /// The window in force for a sample at acquiredNs (closing those it passed), or null.
    bool reach(std::int64_t acquiredNs) noexcept;
    void finish() noexcept;

    SpscQueue<WrenchWindowRequest> m_requests{kCapacity};
    SpscQueue<WrenchWindowResult> m_results{kCapacity};
    std::atomic<std::uint64_t> m_cancelled{0};
    // Worker only.
    bool m_active = false;
    WrenchWindowRequest m_current;
    WrenchWindowResult m_acc;
    Vec6 m_m2 = Vec6::Zero();  // Welford's sum of squared deviations
};

}  // namespace ctr::pipeline
