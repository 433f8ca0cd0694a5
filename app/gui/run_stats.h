#pragma once
/// What `ctrsense --benchmark SECONDS` measures (issue 4 targets): frame rate, latency from a
/// sample reaching the estimator to the frame that shows it, how long the GUI thread was ever
/// blocked, and memory. Plain C++ apart from the block monitor's timer.

#include <QApplication>
#include <QObject>
#include <QTimer>
#include <array>
#include <cstdint>
#include <map>
#include <tuple>
#include <string>
#include <vector>

namespace ctr::gui {

/// Resident set size of this process, MiB (from /proc/self/status; 0 if unreadable).
double residentMegabytes();

/// Monotonic clock in nanoseconds (the same clock as Snapshot::receivedNs).
std::int64_t steadyNowNs();

/// p-th percentile (0..100) of the values, by linear interpolation; 0 for none. Sorts a copy.
double percentile(std::vector<double> values, double p);

/// The display rate, paced so that repainting takes at most `budget` of the GUI thread's time:
/// the frame interval is the recent mean repaint cost / budget, between minMs (60 Hz) and
/// maxMs (never under ~33 frames/s). The rest of the time stays free for input, the plots'
/// queue and everything else the event loop runs: where drawing is expensive (software OpenGL)
/// the rate drops a little instead of the window stalling. Plain C++; GUI thread.
class FramePacer {
public:
    static constexpr int kMinIntervalMs = 16;
    static constexpr int kMaxIntervalMs = 30;
    static constexpr double kBudget = 0.6;

    /// One top-level repaint took `ms` (wall time, everything it drew and flushed).
    void addRepaint(double ms);
    /// The frame timer's interval now, ms.
    int intervalMs() const;
    double meanRepaintMs() const { return m_meanMs; }

private:
    double m_meanMs = 0;
    bool m_started = false;
};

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

signals:
    /// The event loop did not run this timer from fromNs to toNs (steadyNowNs), `lateMs` more
    /// than its period: emitted for every block over 25 ms. cpuMs: the GUI thread's own CPU
    /// time in that span; preemptions: how often the kernel took the CPU from it meanwhile
    /// (involuntary context switches). cpuMs far below the span means the thread waited.
    void blocked(std::int64_t fromNs, std::int64_t toNs, double lateMs, double cpuMs,
                 int preemptions);

private:
    void tick();
    QTimer m_timer;
    int m_periodMs;
    std::int64_t m_last = 0;
    std::int64_t m_lastCpuNs = 0;
    long m_lastInvoluntary = 0;
    double m_maxBlockMs = 0;
    int m_over50 = 0;
};

/// Times every event the GUI thread dispatches (outermost QApplication::notify only), so a
/// benchmark can say *what* blocked the event loop, not only for how long. Off until start().
class ProfiledApplication : public QApplication {
public:
    ProfiledApplication(int& argc, char** argv);
    bool notify(QObject* receiver, QEvent* event) override;
    void startProfiling();
    void stopProfiling() { m_profiling = false; }
    double longestEventMs() const { return m_longestMs; }
    /// The outermost events that overlapped [fromNs, toNs] (of the last 64), one string:
    /// "+0.0 ms 12.3 ms Class Type; +12.5 ms ...", times from fromNs.
    std::string eventsBetween(std::int64_t fromNs, std::int64_t toNs) const;
    /// The longest time between the end of one dispatch and the start of the next, ms.
    double longestGapMs() const { return m_longestGapMs; }
    /// "ClassName 'objectName' EventType" of the longest event.
    const std::string& longestEvent() const { return m_longest; }
    /// Events that took longer than `slowMs` (the first 100), "t=… ms: 12.3 ms Class 'name' Type
    /// [nested events over 2 ms, innermost first]".
    const std::vector<std::string>& slowEvents() const { return m_slow; }
    /// Per kind of event (nesting depth, receiver class, event type; depth 0 is the event
    /// loop's own dispatch): count, total and longest ms, most total time first, one line each.
    std::vector<std::string> summary(std::size_t kinds = 8) const;
    double slowMs = 30;

private:
    struct Kind {
        std::int64_t count = 0;
        double totalMs = 0, maxMs = 0;
    };
    using KindKey = std::tuple<int, const char*, int>;  // depth, class (a static string), type
    static constexpr int kSummaryDepth = 4;
    std::map<KindKey, Kind> m_kinds;
    bool m_profiling = false;
    int m_depth = 0;
    std::int64_t m_startNs = 0;
    double m_longestMs = 0;
    std::string m_longest;
    std::vector<std::string> m_slow;
    std::string m_inside;
    std::int64_t m_lastEndNs = 0;
    double m_longestGapMs = 0;
    struct Recent {
        std::int64_t t0 = 0, t1 = 0;
        const char* cls = nullptr;
        int type = 0;
    };
    std::array<Recent, 64> m_recent{};  // a ring of the last outermost events
    std::size_t m_recentNext = 0;  // the current outermost event's nested events over 2 ms
};

struct RunStats {
    std::int64_t samples = 0, estimates = 0, skipped = 0, failed = 0;
    std::int64_t plotDropped = 0;  ///< samples the wrench plot never got (GUI behind)
    double seconds = 0;
    std::int64_t frames = 0;
    std::vector<double> latencyMs;  ///< one per frame that showed a new snapshot
    double maxGuiBlockMs = 0;
    int guiBlocksOver50Ms = 0;
    double longestEventMs = 0;
    std::string longestEvent;  ///< what that event was (class, object name, event type)
    double rssStartMb = 0, rssHalfMb = 0, rssEndMb = 0;  ///< at 1 s, half-time and the end
    double sampleRateHz = 0;

    /// One JSON line: samples, estimates, skipped, failed, plot_dropped, fps, latency_p50_ms, latency_p99_ms,
    /// max_gui_block_ms, gui_blocks_over_50ms, longest_event_ms, longest_event, rss_mb_start,
    /// rss_mb_half, rss_mb_end, seconds, sample_rate_hz. Flat memory: half -> end ~ 0.
    std::string toJson() const;
};

}  // namespace ctr::gui
