#pragma once
/// What `ctrsense --benchmark SECONDS` measures (issue 4 targets): frame rate, latency from a
/// sample reaching the estimator to the frame that shows it, how long the GUI thread was ever
/// blocked, and memory. Plain C++ apart from the block monitor's timer.

#include <QObject>
#include <QTimer>
#include <cstdint>
#include <string>
#include <vector>

namespace ctr::gui {

/// Resident set size of this process, MiB (from /proc/self/status; 0 if unreadable).
double residentMegabytes();

/// Monotonic clock in nanoseconds (the same clock as Snapshot::receivedNs).
std::int64_t steadyNowNs();

/// p-th percentile (0..100) of the values, by linear interpolation; 0 for none. Sorts a copy.
double percentile(std::vector<double> values, double p);

/// Detects GUI-thread stalls: a timer that should fire every `periodMs`; the largest lateness
/// of any firing is the longest time the event loop was blocked (within one period).
class GuiBlockMonitor : public QObject {
    Q_OBJECT
public:
    explicit GuiBlockMonitor(int periodMs = 5, QObject* parent = nullptr);
    void start();
    void stop();
    double maxBlockMs() const { return m_maxBlockMs; }
    /// Firings more than 50 ms late (the limit for a GUI block).
    int blocksOver50Ms() const { return m_over50; }

private:
    void tick();
    QTimer m_timer;
    int m_periodMs;
    std::int64_t m_last = 0;
    double m_maxBlockMs = 0;
    int m_over50 = 0;
};

struct RunStats {
    std::int64_t samples = 0, estimates = 0, skipped = 0, failed = 0;
    double seconds = 0;
    std::int64_t frames = 0;
    std::vector<double> latencyMs;  ///< one per frame that showed a new snapshot
    double maxGuiBlockMs = 0;
    int guiBlocksOver50Ms = 0;
    double rssStartMb = 0, rssEndMb = 0;
    double sampleRateHz = 0;

    /// One JSON line: samples, estimates, skipped, failed, fps, latency_p50_ms, latency_p99_ms,
    /// max_gui_block_ms, gui_blocks_over_50ms, rss_mb_start, rss_mb_end, seconds,
    /// sample_rate_hz.
    std::string toJson() const;
};

}  // namespace ctr::gui
