#pragma once
// A JR3 PCI board behind the Jr3Io seam, for the device tests (tst_jr3_device, tst_jr3_soak):
// thread-safe (the device thread calls it while the test changes it), allocation-free on the
// read path. It answers only the request numbers of its own numbering (jr3Ioctl with `version`)
// and channels, like the driver (EPERM for anything else); it can be unplugged (open: ENOENT;
// reads on an open file: ENODEV) and plugged back; its counts are set per filter or follow a
// generated pattern of the read index, so a test can compute every expected value.
#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <chrono>
#include <mutex>
#include <thread>

#include "ctr/devices/jr3_protocol.h"

namespace ctr::test {

class FakeJr3Board final : public devices::Jr3Io {
public:
    static constexpr int kFd = 11;

    explicit FakeJr3Board(devices::Jr3IoctlVersion v = devices::Jr3IoctlVersion::New,
                          int channels = 2)
        : version(v), m_channels(channels) {
        for (int c = 0; c < devices::kJr3Channels; ++c)
            m_fullScales[c] = devices::Jr3ForceArray{{100 + c, 200, 400}, {50, 60, 70 + c}, {1, 2}};
    }

    const devices::Jr3IoctlVersion version;

    // --- what the test sets (any thread)
    void setCounts(int channel, int filter, const devices::Jr3SixAxisArray& counts) {
        std::lock_guard<std::mutex> lock(m_mutex);
        m_counts[channel][filter] = counts;
    }
    /// Counts of read n (0, 1, ...) follow pattern(n, axis) instead of setCounts().
    void setGenerated(bool on) { m_generated.store(on); }
    static int pattern(std::int64_t n, int axis) {
        return static_cast<int>((n * 37 + axis * 1013) % 20001) - 10000;  // within +-full scale
    }
    void setFullScales(int channel, const devices::Jr3ForceArray& fs) {
        std::lock_guard<std::mutex> lock(m_mutex);
        m_fullScales[channel] = fs;
    }
    void unplug() { m_present.store(false); }
    void plugIn() { m_present.store(true); }
    /// The next filter read blocks this long (a stalled bus, a preempted thread).
    void stallNextRead(int microseconds) { m_stallUs.store(microseconds); }
    /// The DSP error word the board reports; -1: none (the stock driver's ENOTSUP).
    void setErrorWord(int word) { m_errorWord.store(word); }

    // --- what the test reads
    std::int64_t reads() const { return m_reads.load(); }
    int zeroOffsets(int channel) const { return m_zero[channel].load(); }
    int opens() const { return m_opens.load(); }
    int closes() const { return m_closes.load(); }
    /// The filter of the last FILTERn request, -1 before the first.
    int lastFilter() const { return m_lastFilter.load(); }

    // --- Jr3Io
    int open(const char*) override {
        if (!m_present.load()) {
            errno = ENOENT;
            return -1;
        }
        m_opens.fetch_add(1);
        m_open.store(true);
        return kFd;
    }
    int ioctl(int fd, unsigned long request, void* arg) override {
        if (fd != kFd || !m_open.load()) {
            errno = EBADF;
            return -1;
        }
        if (!m_present.load()) {
            errno = ENODEV;  // the board went away under an open file
            return -1;
        }
        using devices::Jr3Request;
        for (int c = 0; c < m_channels; ++c) {
            if (request == devices::jr3Ioctl(version, c, Jr3Request::GetFullScales)) {
                std::lock_guard<std::mutex> lock(m_mutex);
                std::memcpy(arg, &m_fullScales[c], sizeof(devices::Jr3ForceArray));
                return 0;
            }
            if (request == devices::jr3Ioctl(version, c, Jr3Request::ZeroOffsets)) {
                m_zero[c].fetch_add(1);
                return 0;
            }
            for (int f = 0; f < devices::kJr3Filters; ++f) {
                if (request != devices::jr3Ioctl(version, c, Jr3Request::Filter, f)) continue;
                if (const int us = m_stallUs.exchange(0); us > 0)
                    std::this_thread::sleep_for(std::chrono::microseconds(us));
                const std::int64_t n = m_reads.fetch_add(1);
                m_lastFilter.store(f);
                devices::Jr3SixAxisArray out{};
                if (m_generated.load()) {
                    for (int a = 0; a < 3; ++a) {
                        out.f[a] = pattern(n, a);
                        out.m[a] = pattern(n, a + 3);
                    }
                } else {
                    std::lock_guard<std::mutex> lock(m_mutex);
                    out = m_counts[c][f];
                }
                std::memcpy(arg, &out, sizeof out);
                return 0;
            }
        }
        errno = EPERM;  // the driver's answer for a request it does not know
        return -1;
    }
    int close(int) override {
        m_closes.fetch_add(1);
        m_open.store(false);
        return 0;
    }
    int errorWord(int fd, int, std::uint16_t* word) override {
        const int w = m_errorWord.load();
        if (w < 0 || fd != kFd) {
            errno = ENOTSUP;
            return -1;
        }
        *word = static_cast<std::uint16_t>(w);
        return 0;
    }

private:
    const int m_channels;
    std::mutex m_mutex;
    devices::Jr3ForceArray m_fullScales[devices::kJr3Channels]{};
    devices::Jr3SixAxisArray m_counts[devices::kJr3Channels][devices::kJr3Filters]{};
    std::atomic<bool> m_generated{false}, m_present{true}, m_open{false};
    std::atomic<int> m_stallUs{0}, m_errorWord{-1}, m_lastFilter{-1}, m_opens{0}, m_closes{0};
    std::atomic<int> m_zero[devices::kJr3Channels]{};
    std::atomic<std::int64_t> m_reads{0};
};

}  // namespace ctr::test
