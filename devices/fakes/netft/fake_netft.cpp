#include "ctr/devices/fake_netft.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <limits>
#include <numbers>

namespace ctr::devices {

namespace {

std::int64_t monotonicNs() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return std::int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
}

std::string errnoText(const char* what) {
    return std::string("fake Net F/T: ") + what + ": " + std::strerror(errno);
}

sockaddr_in loopback(std::uint16_t port) {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    return a;
}

/// A socket of `type` bound to 127.0.0.1:port (0: ephemeral), non-blocking; its port in `bound`.
int boundSocket(int type, std::uint16_t port, std::uint16_t& bound, const char* what) {
    const int fd = ::socket(AF_INET, type | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd < 0) throw FakeNetFt::Error(errnoText(what));
    const int one = 1;
    if (type == SOCK_STREAM) ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    sockaddr_in a = loopback(port);
    if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
        const std::string m = errnoText(what) + " (binding 127.0.0.1:" + std::to_string(port) + ")";
        ::close(fd);
        throw FakeNetFt::Error(m);
    }
    socklen_t len = sizeof a;
    ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
    bound = ntohs(a.sin_port);
    return fd;
}

void closeFd(int& fd) {
    if (fd >= 0) ::close(fd);
    fd = -1;
}

}  // namespace

FakeNetFt::FakeNetFt(const FakeNetFtOptions& options) : m_options(options) {
    if (!(options.rateHz > 0 && options.rateHz <= 100000))
        throw Error("fake Net F/T: rate " + std::to_string(options.rateHz) +
                    " Hz is not in (0, 100000]");
    if (!(options.ftRateHz > 0) || !std::isfinite(options.ftRateHz))
        throw Error("fake Net F/T: ft_sequence rate must be finite and > 0");
    if (!(options.countsPerForce >= 1 && options.countsPerForce <= 1e9) ||
        !(options.countsPerTorque >= 1 && options.countsPerTorque <= 1e9))
        throw Error("fake Net F/T: counts per unit must be in 1..1e9");
    if (m_options.calibration.countsPerForce == 0)
        m_options.calibration.countsPerForce =
            static_cast<std::uint32_t>(std::llround(options.countsPerForce));
    if (m_options.calibration.countsPerTorque == 0)
        m_options.calibration.countsPerTorque =
            static_cast<std::uint32_t>(std::llround(options.countsPerTorque));
    m_periodNs = static_cast<std::int64_t>(std::llround(1e9 / options.rateHz));
    try {
        m_udp = boundSocket(SOCK_DGRAM, options.port, m_port, "RDT socket");
        std::uint16_t sinkPort = 0;
        m_sink = boundSocket(SOCK_DGRAM, 0, sinkPort, "other client's socket");
        if (options.calibrationServer) {
            m_tcpListen =
                boundSocket(SOCK_STREAM, options.calibrationPort, m_calibrationPort, "TCP socket");
            if (::listen(m_tcpListen, 4) != 0) throw Error(errnoText("listen"));
        }
        m_wake = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
        if (m_wake < 0) throw Error(errnoText("eventfd"));
        // A large send buffer: a burst after a late wake-up must not fail with ENOBUFS.
        const int bytes = 1 << 20;
        ::setsockopt(m_udp, SOL_SOCKET, SO_SNDBUF, &bytes, sizeof bytes);
        m_thread = std::thread([this] { run(); });
    } catch (...) {
        closeFd(m_udp);
        closeFd(m_sink);
        closeFd(m_tcpListen);
        closeFd(m_wake);
        throw;
    }
}

FakeNetFt::~FakeNetFt() {
    m_stop.store(true);
    const std::uint64_t one = 1;
    if (::write(m_wake, &one, sizeof one) < 0) {
        // The thread still sees m_stop within its longest poll (50 ms).
    }
    if (m_thread.joinable()) m_thread.join();
    closeFd(m_udp);
    closeFd(m_sink);
    closeFd(m_tcpClient);
    closeFd(m_tcpListen);
    closeFd(m_wake);
}

std::array<double, 6> FakeNetFt::wrenchAt(double t) {
    constexpr double tau = 2.0 * std::numbers::pi;
    // The size of a CTR's own loads (a few grams at the tip, ~0.3 m of tubes): the estimator
    // stays inside its validity envelope on every sample of the soak.
    return {0.03 * std::sin(tau * 1.3 * t) + 0.01,      -0.04 * std::cos(tau * 0.7 * t),
            0.05 * std::sin(tau * 2.1 * t + 0.4) - 0.1, 0.004 * std::sin(tau * 1.1 * t) + 0.001,
            -0.003 * std::cos(tau * 0.9 * t + 1.0),     0.0005 * std::sin(tau * 0.3 * t + 0.2)};
}

std::array<std::int32_t, 6> FakeNetFt::countsAt(double t) const {
    const auto w = wrenchAt(t);
    std::array<std::int32_t, 6> c{};
    for (std::size_t i = 0; i < 6; ++i) {
        const double scale = i < 3 ? m_options.countsPerForce : m_options.countsPerTorque;
        const double v =
            std::clamp(std::round(w[i] * scale), double(std::numeric_limits<std::int32_t>::min()),
                       double(std::numeric_limits<std::int32_t>::max()));
        c[i] = static_cast<std::int32_t>(v);
    }
    return c;
}

FakeNetFtCounts FakeNetFt::counts() const {
    std::lock_guard<std::mutex> lock(m_countsMutex);
    return m_counts;
}

void FakeNetFt::run() noexcept {
    while (!m_stop.load()) {
        std::int64_t now = monotonicNs();
        std::int64_t waitNs = 50'000'000;
        const bool live = m_streaming.load() && !m_silent.load();
        if (live) {
            const std::int64_t due = m_anchorNs + static_cast<std::int64_t>(m_streamK) * m_periodNs;
            waitNs = std::clamp<std::int64_t>(due - now, 0, waitNs);
        }
        pollfd fds[4] = {{m_udp, POLLIN, 0}, {m_wake, POLLIN, 0}, {-1, POLLIN, 0}, {-1, POLLIN, 0}};
        nfds_t n = 2;
        if (m_tcpListen >= 0) fds[n++] = {m_tcpListen, POLLIN, 0};
        if (m_tcpClient >= 0) fds[n++] = {m_tcpClient, POLLIN, 0};
        const timespec ts{static_cast<time_t>(waitNs / 1'000'000'000),
                          static_cast<long>(waitNs % 1'000'000'000)};
        if (waitNs > 0) ::ppoll(fds, n, &ts, nullptr);
        if (m_stop.load()) break;
        now = monotonicNs();
        handleRequests(now);
        if (m_tcpListen >= 0) handleCalibration();
        if (m_steal.exchange(false)) {
            sockaddr_in sink{};
            socklen_t len = sizeof sink;
            ::getsockname(m_sink, reinterpret_cast<sockaddr*>(&sink), &len);
            std::memcpy(m_client.storage.data(), &sink, sizeof sink);
            m_client.length = sizeof sink;
            m_haveClient = true;
        }
        if (m_silent.load()) {
            m_streaming.store(false);
            m_haveClient = false;
            continue;
        }
        if (m_streaming.load()) sendDue(now);
    }
}

void FakeNetFt::handleRequests(std::int64_t nowNs) {
    for (;;) {
        std::array<std::uint8_t, 64> buf{};
        sockaddr_storage from{};
        socklen_t fromLen = sizeof from;
        const ssize_t got = ::recvfrom(m_udp, buf.data(), buf.size(), 0,
                                       reinterpret_cast<sockaddr*>(&from), &fromLen);
        if (got < 0) return;            // EAGAIN: nothing more
        if (m_silent.load()) continue;  // powered off: nobody reads
        const auto r = decodeRdtRequest(buf.data(), static_cast<std::size_t>(got));
        const auto* req = std::get_if<RdtRequest>(&r);
        std::lock_guard<std::mutex> lock(m_countsMutex);
        if (req == nullptr) {
            ++m_counts.badRequests;
            continue;
        }
        switch (static_cast<RdtCommand>(req->command)) {
            case RdtCommand::StartRealTime:
            case RdtCommand::StartBuffered:
                std::memcpy(m_client.storage.data(), &from, fromLen);
                m_client.length = fromLen;
                m_haveClient = true;
                m_sequence = m_options.firstSequence;
                m_remaining = req->sampleCount;
                m_counted = req->sampleCount != 0;
                m_anchorNs = nowNs;
                m_streamK = 0;
                m_streaming.store(true);
                ++m_counts.starts;
                break;
            case RdtCommand::Stop:
                m_streaming.store(false);
                ++m_counts.stops;
                break;
            case RdtCommand::SetSoftwareBias:
                break;
            default:
                ++m_counts.badRequests;
                break;
        }
    }
}

void FakeNetFt::handleCalibration() {
    if (m_tcpClient < 0) {
        const int fd = ::accept4(m_tcpListen, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
        if (fd < 0) return;
        m_tcpClient = fd;
        m_tcpFill = 0;
    }
    for (;;) {
        const ssize_t got = ::recv(m_tcpClient, m_tcpBuffer.data() + m_tcpFill,
                                   kCalInfoRequestBytes - m_tcpFill, 0);
        if (got == 0 || (got < 0 && errno != EAGAIN && errno != EWOULDBLOCK)) {
            closeFd(m_tcpClient);
            return;
        }
        if (got < 0) return;
        m_tcpFill += static_cast<std::size_t>(got);
        if (m_tcpFill < kCalInfoRequestBytes) continue;
        m_tcpFill = 0;
        if (m_tcpBuffer[0] != kNetFtReadCalInfo) {
            closeFd(m_tcpClient);
            return;
        }
        {
            std::lock_guard<std::mutex> lock(m_countsMutex);
            ++m_counts.calibrationRequests;
        }
        auto answer = encodeCalInfoResponse(m_options.calibration);
        std::size_t length = answer.size();
        bool closeAfter = true;
        switch (static_cast<CalibrationReply>(m_calibrationReply.load())) {
            case CalibrationReply::Good:
                break;
            case CalibrationReply::BadHeader:
                answer[0] = 0x43;
                answer[1] = 0x21;
                break;
            case CalibrationReply::Short:
                length = 10;
                break;
            case CalibrationReply::None:
                length = 0;
                closeAfter = false;
                break;
        }
        if (length > 0 && ::send(m_tcpClient, answer.data(), length, MSG_NOSIGNAL) < 0) {
            // The client went away; nothing to report to it.
        }
        if (closeAfter) {
            closeFd(m_tcpClient);
            return;
        }
    }
}

void FakeNetFt::makeRecord(RdtRecord& r) {
    if (m_restart.exchange(false)) m_sequence = m_options.firstSequence;
    if (m_reboot.exchange(false)) {
        m_sequence = m_options.firstSequence;
        m_k = 0;
    }
    const std::uint64_t ftStep = static_cast<std::uint64_t>(
        std::floor(static_cast<double>(m_k) * m_options.ftRateHz / m_options.rateHz));
    const std::uint64_t ft = std::uint64_t{m_options.firstFtSequence} + ftStep;
    const double t = static_cast<double>(ft) / m_options.ftRateHz;
    r.rdtSequence = m_sequence++;
    r.ftSequence = static_cast<std::uint32_t>(ft);  // mod 2^32, as the sensor's counter
    r.status = m_status.load();
    r.counts = countsAt(t);
    ++m_k;
}

void FakeNetFt::sendRecord(const RdtRecord& r) {
    if (!m_haveClient) return;
    const auto bytes = encodeRdtResponse(r);
    ::sendto(m_udp, bytes.data(), bytes.size(), 0,
             reinterpret_cast<const sockaddr*>(m_client.storage.data()), m_client.length);
    std::lock_guard<std::mutex> lock(m_countsMutex);
    ++m_counts.sent;
}

void FakeNetFt::sendDue(std::int64_t nowNs) {
    if (const std::uint32_t g = m_garbage.exchange(0); g > 0 && m_haveClient) {
        std::array<std::uint8_t, 101> junk{};
        for (std::uint32_t i = 0; i < g; ++i) {
            m_garbageState = m_garbageState * 1664525u + 1013904223u;  // a plain LCG
            std::size_t size = (m_garbageState >> 8) % junk.size();
            if (size == kRdtResponseBytes) ++size;
            for (std::size_t b = 0; b < size; ++b)
                junk[b] = static_cast<std::uint8_t>((m_garbageState >> (b % 24)) + b);
            ::sendto(m_udp, junk.data(), size, 0,
                     reinterpret_cast<const sockaddr*>(m_client.storage.data()), m_client.length);
        }
        std::lock_guard<std::mutex> lock(m_countsMutex);
        m_counts.garbage += g;
    }
    int due = 0;
    while (m_streaming.load() &&
           m_anchorNs + static_cast<std::int64_t>(m_streamK) * m_periodNs <= nowNs) {
        ++m_streamK;
        ++due;
        RdtRecord r;
        makeRecord(r);
        if (m_drop.load() > 0) {
            m_drop.fetch_sub(1);
            std::lock_guard<std::mutex> lock(m_countsMutex);
            ++m_counts.dropped;
        } else if (m_swap.exchange(false)) {
            // This one goes out after the next: make the next now, on its own deadline's
            // record numbers.
            RdtRecord next;
            makeRecord(next);
            ++m_streamK;
            if (m_counted && m_remaining > 1) --m_remaining;
            sendRecord(next);
            sendRecord(r);
            std::lock_guard<std::mutex> lock(m_countsMutex);
            ++m_counts.swapped;
        } else {
            sendRecord(r);
            if (m_duplicate.load() > 0) {
                m_duplicate.fetch_sub(1);
                sendRecord(r);
                std::lock_guard<std::mutex> lock(m_countsMutex);
                ++m_counts.duplicated;
            }
        }
        if (m_counted && --m_remaining == 0) m_streaming.store(false);
    }
    if (due > 1) {
        std::lock_guard<std::mutex> lock(m_countsMutex);
        ++m_counts.lateBursts;
    }
}

}  // namespace ctr::devices
