#include "run_stats.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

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

GuiBlockMonitor::GuiBlockMonitor(int periodMs, QObject* parent)
    : QObject(parent), m_periodMs(periodMs) {
    m_timer.setTimerType(Qt::PreciseTimer);
    m_timer.setInterval(periodMs);
    connect(&m_timer, &QTimer::timeout, this, &GuiBlockMonitor::tick);
}

void GuiBlockMonitor::start() {
    m_last = steadyNowNs();
    m_maxBlockMs = 0;
    m_over50 = 0;
    m_timer.start();
}

void GuiBlockMonitor::stop() { m_timer.stop(); }

void GuiBlockMonitor::tick() {
    const std::int64_t now = steadyNowNs();
    const double lateMs = static_cast<double>(now - m_last) * 1e-6 - m_periodMs;
    m_maxBlockMs = std::max(m_maxBlockMs, lateMs);
    if (lateMs > 50) ++m_over50;
    m_last = now;
}

std::string RunStats::toJson() const {
    char buf[512];
    const double fps = seconds > 0 ? static_cast<double>(frames) / seconds : 0;
    std::snprintf(buf, sizeof buf,
                  "{\"samples\":%lld,\"estimates\":%lld,\"skipped\":%lld,\"failed\":%lld,"
                  "\"fps\":%.1f,\"latency_p50_ms\":%.2f,\"latency_p99_ms\":%.2f,"
                  "\"max_gui_block_ms\":%.1f,\"gui_blocks_over_50ms\":%d,\"rss_mb_start\":%.1f,"
                  "\"rss_mb_end\":%.1f,"
                  "\"seconds\":%.1f,\"sample_rate_hz\":%.0f}",
                  static_cast<long long>(samples), static_cast<long long>(estimates),
                  static_cast<long long>(skipped), static_cast<long long>(failed), fps,
                  percentile(latencyMs, 50), percentile(latencyMs, 99), maxGuiBlockMs, guiBlocksOver50Ms,
                  rssStartMb,
                  rssEndMb, seconds, sampleRateHz);
    return buf;
}

}  // namespace ctr::gui
