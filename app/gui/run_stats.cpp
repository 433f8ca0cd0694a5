#include "run_stats.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include <sys/resource.h>
#include <time.h>

#include <QEvent>
#include <QMetaEnum>
#include <QThread>

namespace ctr::gui {

double residentMegabytes() {
    std::ifstream status("/proc/self/status");
    std::string key;
    while (status >> key) {
        if (key == "VmRSS:") {
            double kb = 0;
            status >> kb;
            return kb / 1024.0;
        }
        std::getline(status, key);
    }
    return 0;
}

std::int64_t steadyNowNs() {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

double percentile(std::vector<double> v, double p) {
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    const double pos = std::clamp(p, 0.0, 100.0) / 100.0 * static_cast<double>(v.size() - 1);
    const std::size_t i = static_cast<std::size_t>(std::floor(pos));
    const std::size_t j = std::min(i + 1, v.size() - 1);
    const double f = pos - static_cast<double>(i);
    return v[i] * (1 - f) + v[j] * f;
}

void FramePacer::addRepaint(double ms) {
    if (!std::isfinite(ms) || ms < 0) return;
    // An exponential mean over the last ~20 repaints: one slow frame barely moves it, a
    // lasting change (a bigger window, more overlays) does within a third of a second.
    m_meanMs = m_started ? 0.95 * m_meanMs + 0.05 * ms : ms;
    m_started = true;
}

int FramePacer::intervalMs() const {
    const double wanted = std::round(m_meanMs / kBudget);
    return static_cast<int>(std::clamp(wanted, double(kMinIntervalMs), double(kMaxIntervalMs)));
}

namespace {
/// This thread's CPU time (ns) and involuntary context switches so far.
void threadUsage(std::int64_t& cpuNs, long& involuntary) {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    cpuNs = static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
    rusage ru{};
    getrusage(RUSAGE_THREAD, &ru);
    involuntary = ru.ru_nivcsw;
}
}  // namespace

GuiBlockMonitor::GuiBlockMonitor(int periodMs, QObject* parent)
    : QObject(parent), m_periodMs(periodMs) {
    m_timer.setTimerType(Qt::PreciseTimer);
    m_timer.setInterval(periodMs);
    connect(&m_timer, &QTimer::timeout, this, &GuiBlockMonitor::tick);
}

void GuiBlockMonitor::start() {
    m_last = steadyNowNs();
    threadUsage(m_lastCpuNs, m_lastInvoluntary);
    m_maxBlockMs = 0;
    m_over50 = 0;
    m_timer.start();
}

void GuiBlockMonitor::stop() { m_timer.stop(); }

void GuiBlockMonitor::tick() {
    const std::int64_t now = steadyNowNs();
    const double lateMs = static_cast<double>(now - m_last) * 1e-6 - m_periodMs;
    std::int64_t cpuNs = 0;
    long involuntary = 0;
    threadUsage(cpuNs, involuntary);
    const double cpuMs = static_cast<double>(cpuNs - m_lastCpuNs) * 1e-6;
    const long preempted = involuntary - m_lastInvoluntary;
    m_lastCpuNs = cpuNs;
    m_lastInvoluntary = involuntary;
    m_maxBlockMs = std::max(m_maxBlockMs, lateMs);
    if (lateMs > 50) ++m_over50;
    if (lateMs > 25) emit blocked(m_last, now, lateMs, cpuMs, static_cast<int>(preempted));
    m_last = now;
}

ProfiledApplication::ProfiledApplication(int& argc, char** argv) : QApplication(argc, argv) {}

void ProfiledApplication::startProfiling() {
    m_startNs = steadyNowNs();
    m_longestMs = 0;
    m_longest.clear();
    m_slow.clear();
    m_kinds.clear();
    m_lastEndNs = 0;
    m_longestGapMs = 0;
    m_profiling = true;
}

bool ProfiledApplication::notify(QObject* receiver, QEvent* event) {
    // The GUI thread only. The longest and the slow events are outermost dispatches (nested
    // sends are part of their parent's time); the per-kind totals also count nested events a
    // few levels down, so that a slow repaint shows which widget's paint it was.
    if (!m_profiling || m_depth >= kSummaryDepth || QThread::currentThread() != thread())
        return QApplication::notify(receiver, event);
    // What the receiver is, read before dispatch: the event may delete it.
    const char* cls = receiver ? receiver->metaObject()->className() : "?";
    const QString name = receiver ? receiver->objectName() : QString();
    const QEvent::Type type = event->type();
    const int depth = m_depth++;
    const std::int64_t t0 = steadyNowNs();
    if (depth == 0) {
        m_inside.clear();
        // Time between two dispatches: the event loop itself (waiting, reading the X
        // connection) or the thread not running at all.
        if (m_lastEndNs != 0) m_longestGapMs = std::max(m_longestGapMs, static_cast<double>(t0 - m_lastEndNs) * 1e-6);
    }
    const bool result = QApplication::notify(receiver, event);
    const std::int64_t t1 = steadyNowNs();
    --m_depth;
    if (depth == 0) {
        m_lastEndNs = t1;
        m_recent[m_recentNext++ % m_recent.size()] = {t0, t1, cls, static_cast<int>(type)};
    }
    const double ms = static_cast<double>(t1 - t0) * 1e-6;
    Kind& k = m_kinds[{depth, cls, static_cast<int>(type)}];
    ++k.count;
    k.totalMs += ms;
    k.maxMs = std::max(k.maxMs, ms);
    // What a slow event spent its time in: the nested events over 2 ms.
    if (depth > 0 && ms > 2 && m_inside.size() < 400) {
        char part[160];
        std::snprintf(part, sizeof part, "%s%s %s %.1f ms", m_inside.empty() ? "" : ", ", cls,
                      QMetaEnum::fromType<QEvent::Type>().valueToKey(type), ms);
        m_inside += part;
    }
    if (depth == 0 && (ms > m_longestMs || ms > slowMs)) {
        const char* typeName = QMetaEnum::fromType<QEvent::Type>().valueToKey(type);
        std::string what = std::string(cls) + (name.isEmpty() ? "" : " '" + name.toStdString() + "'") +
                           " " + (typeName ? typeName : std::to_string(static_cast<int>(type)));
        if (ms > m_longestMs) {
            m_longestMs = ms;
            m_longest = what;
        }
        if (ms > slowMs && m_slow.size() < 100) {
            char head[64];
            std::snprintf(head, sizeof head, "t=%.0f ms: %.1f ms ",
                          static_cast<double>(t0 - m_startNs) * 1e-6, ms);
            m_slow.push_back(head + what + (m_inside.empty() ? "" : " [" + m_inside + "]"));
        }
    }
    return result;
}

std::string ProfiledApplication::eventsBetween(std::int64_t fromNs, std::int64_t toNs) const {
    std::vector<Recent> v;
    for (const Recent& r : m_recent)
        if (r.cls && r.t1 >= fromNs && r.t0 <= toNs) v.push_back(r);
    std::sort(v.begin(), v.end(), [](const Recent& a, const Recent& b) { return a.t0 < b.t0; });
    std::string out;
    for (const Recent& r : v) {
        const char* typeName = QMetaEnum::fromType<QEvent::Type>().valueToKey(r.type);
        char part[200];
        std::snprintf(part, sizeof part, "%s%+.1f ms %.1f ms %s %s", out.empty() ? "" : "; ",
                      static_cast<double>(r.t0 - fromNs) * 1e-6,
                      static_cast<double>(r.t1 - r.t0) * 1e-6, r.cls, typeName ? typeName : "?");
        out += part;
    }
    return out;
}

std::vector<std::string> ProfiledApplication::summary(std::size_t kinds) const {
    std::vector<std::pair<KindKey, Kind>> v(m_kinds.begin(), m_kinds.end());
    std::sort(v.begin(), v.end(),
              [](const auto& a, const auto& b) { return a.second.totalMs > b.second.totalMs; });
    std::vector<std::string> out;
    for (std::size_t i = 0; i < v.size() && i < kinds; ++i) {
        const auto& [depth, cls, type] = v[i].first;
        const char* typeName = QMetaEnum::fromType<QEvent::Type>().valueToKey(type);
        char line[256];
        std::snprintf(line, sizeof line,
                      "depth %d  %-36s %-16s %8lld events %9.1f ms total %6.1f ms max", depth, cls,
                      typeName ? typeName : "?", static_cast<long long>(v[i].second.count),
                      v[i].second.totalMs, v[i].second.maxMs);
        out.emplace_back(line);
    }
    return out;
}

namespace {
std::string jsonEscaped(const std::string& s) {
    std::string out;
    for (char c : s) {
        if (c == '"' || c == '\\') out += '\\';
        if (static_cast<unsigned char>(c) < 0x20) continue;
        out += c;
    }
    return out;
}
}  // namespace

std::string RunStats::toJson() const {
    char buf[2048];
    const double fps = seconds > 0 ? static_cast<double>(frames) / seconds : 0;
    std::snprintf(buf, sizeof buf,
                  "{\"samples\":%lld,\"estimates\":%lld,\"skipped\":%lld,\"failed\":%lld,"
                  "\"plot_dropped\":%lld,"
                  "\"fps\":%.1f,\"latency_p50_ms\":%.2f,\"latency_p99_ms\":%.2f,"
                  "\"max_gui_block_ms\":%.1f,\"gui_blocks_over_50ms\":%d,\"longest_event_ms\":%.1f,"
                  "\"longest_event\":\"%s\",\"rss_mb_start\":%.1f,\"rss_mb_half\":%.1f,"
                  "\"rss_mb_end\":%.1f,"
                  "\"seconds\":%.1f,\"sample_rate_hz\":%.0f}",
                  static_cast<long long>(samples), static_cast<long long>(estimates),
                  static_cast<long long>(skipped), static_cast<long long>(failed),
                  static_cast<long long>(plotDropped), fps,
                  percentile(latencyMs, 50), percentile(latencyMs, 99), maxGuiBlockMs, guiBlocksOver50Ms,
                  longestEventMs, jsonEscaped(longestEvent.substr(0, 300)).c_str(), rssStartMb, rssHalfMb,
                  rssEndMb, seconds, sampleRateHz);
    return buf;
}

}  // namespace ctr::gui
