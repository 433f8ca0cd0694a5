#pragma once
/// A fake ATI Net F/T sensor on the loopback interface (issue 10), so that the Net F/T plugin
/// (devices/netft) is tested, and tried, without hardware: the tests start one in-process, and
/// `ctrsense-fake-netft` (fake_netft_main.cpp) runs one beside ctrsense for
/// `netft://127.0.0.1:PORT?...`. Plain C++ and POSIX sockets (no Qt), one thread of its own.
///
/// RDT (UDP, 127.0.0.1:port; port 0 takes an ephemeral one, port() reports it): it answers the
/// 8-byte requests as the sensor does (ctr/devices/netft_protocol.h). StartRealTime streams
/// 36-byte records to the address the request came from (the last client to ask wins: a second
/// client steals the stream, as on the sensor) at rateHz, sample_count records (0 = endless);
/// Stop ends it. Each start begins a new stream at rdt_sequence firstSequence (1 on the
/// sensor). Packets go out on absolute deadlines (start + k / rateHz on CLOCK_MONOTONIC); a
/// late thread sends every packet that is due at once (a burst), nothing is skipped.
///
/// What a packet holds: k counts the packets the fake has made since construction (never
/// reset); ft_sequence = firstFtSequence + floor(k * ftRateHz / rateHz) (mod 2^32), the
/// sensor's internal sample counter; its time t = (unwrapped ft_sequence) / ftRateHz; the
/// counts are countsAt(t) = round(wrenchAt(t) * counts per unit): a function of time the test
/// evaluates too, so that it checks the plugin's scaling exactly.
///
/// Faults, set from any thread while it runs (each takes effect at the next packet): drop n
/// packets (their sequence numbers are skipped), swap the next two, send the next n twice, start
/// the sequence again at firstSequence (a restart), a status word, a flood of garbage datagrams
/// (wrong sizes), silence (power off: nothing sent, requests ignored, the client forgotten) and
/// back, another client taking the stream. READCALINFO (TCP, 127.0.0.1:calibrationPort, its
/// own port): 20-byte request, 24-byte answer (or a broken one, or none: CalibrationReply).

#include <array>
#include <atomic>
#include <cstdint>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

#include "ctr/devices/netft_protocol.h"

namespace ctr::devices {

struct FakeNetFtOptions {
    std::uint16_t port = 0;             ///< RDT UDP port on 127.0.0.1; 0: ephemeral
    double rateHz = 1000.0;             ///< RDT records per second, (0, 100000]
    double ftRateHz = 7000.0;           ///< ft_sequence counts per second (the internal rate)
    double countsPerForce = 1e6;        ///< counts per N in the records
    double countsPerTorque = 1e6;       ///< counts per N·m
    std::uint32_t firstSequence = 1;    ///< rdt_sequence of each stream's first record
    std::uint32_t firstFtSequence = 0;  ///< ft_sequence of packet k = 0
    /// READCALINFO server on 127.0.0.1:calibrationPort (0: ephemeral) when true.
    bool calibrationServer = false;
    std::uint16_t calibrationPort = 0;
    /// The READCALINFO answer (by default newtons and newton-metres at countsPer* above,
    /// rounded; the constructor fills it when countsPerForce is 0 here).
    NetFtCalibration calibration{2, 3, 0, 0, {1, 1, 1, 1, 1, 1}};
};

/// What the calibration server answers.
enum class CalibrationReply {
    Good,       ///< the 24-byte answer
    BadHeader,  ///< 24 bytes with header 0x4321
    Short,      ///< the first 10 bytes, then the connection closes
    None,       ///< reads the request, answers nothing, keeps the connection open
};

/// What the fake has done, since construction. Any thread.
struct FakeNetFtCounts {
    std::uint64_t sent = 0;         ///< records sent (duplicates included)
    std::uint64_t dropped = 0;      ///< records made and deliberately not sent
    std::uint64_t duplicated = 0;   ///< records sent a second time
    std::uint64_t swapped = 0;      ///< pairs sent in swapped order
    std::uint64_t garbage = 0;      ///< garbage datagrams sent
    std::uint64_t starts = 0;       ///< start requests answered
    std::uint64_t stops = 0;        ///< stop requests received
    std::uint64_t badRequests = 0;  ///< datagrams that were not a valid request
    std::uint64_t calibrationRequests = 0;
    std::uint64_t lateBursts = 0;  ///< times more than one record was due at once
};

class FakeNetFt {
public:
    /// Thrown by the constructor when a socket cannot be made or bound, or an option is out
    /// of range; the message names it.
    class Error : public std::runtime_error {
    public:
        using std::runtime_error::runtime_error;
    };

    /// Binds the sockets and starts the thread. Throws Error.
    explicit FakeNetFt(const FakeNetFtOptions& options = {});
    /// Stops the thread (no Stop is sent to anyone), closes the sockets.
    ~FakeNetFt();
    FakeNetFt(const FakeNetFt&) = delete;
    FakeNetFt& operator=(const FakeNetFt&) = delete;

    std::uint16_t port() const { return m_port; }
    std::uint16_t calibrationPort() const { return m_calibrationPort; }
    const FakeNetFtOptions& options() const { return m_options; }

    /// The wrench at time t (s), sensor frame, N and N·m: smooth sines of a few Hz the size of
    /// a CTR's loads (forces up to 0.15 N, moments up to 5 mN·m), none of them zero for long.
    static std::array<double, 6> wrenchAt(double t);
    /// round(wrenchAt(t) * counts per unit), as the record of time t carries them.
    std::array<std::int32_t, 6> countsAt(double t) const;

    // Faults (any thread).
    void dropNext(std::uint32_t n) { m_drop.fetch_add(n); }
    void swapNext() { m_swap.store(true); }
    void duplicateNext(std::uint32_t n) { m_duplicate.fetch_add(n); }
    /// The next record starts the sequence again at firstSequence, as a rebooted sensor would.
    void restartSequence() { m_restart.store(true); }
    /// As restartSequence(), and ft_sequence back to firstFtSequence too (k from 0 again: the
    /// records' times start over), as a power-cycled sensor's would.
    void rebootSensor() { m_reboot.store(true); }
    void setStatus(std::uint32_t status) { m_status.store(status); }
    /// `n` garbage datagrams (sizes 0..100 bytes, never 36) sent to the client at once, before
    /// the next record.
    void sendGarbage(std::uint32_t n) { m_garbage.fetch_add(n); }
    /// Power off (true): nothing is sent, requests are ignored and the client forgotten.
    /// Power on (false): requests are answered again; the client must send start.
    void setSilent(bool silent) { m_silent.store(silent); }
    /// Another client asks for the stream: records now go to a socket of the fake's own that
    /// reads nothing, until a client sends start again.
    void stealStream() { m_steal.store(true); }
    void setCalibrationReply(CalibrationReply reply) {
        m_calibrationReply.store(static_cast<int>(reply));
    }

    FakeNetFtCounts counts() const;
    /// True while a stream runs to a client.
    bool streaming() const { return m_streaming.load(); }

private:
    void run() noexcept;
    void handleRequests(std::int64_t nowNs);
    void handleCalibration();
    void sendDue(std::int64_t nowNs);
    void sendRecord(const RdtRecord& r);
    void makeRecord(RdtRecord& r);

    FakeNetFtOptions m_options;
    std::int64_t m_periodNs = 0;
    int m_udp = -1, m_sink = -1, m_tcpListen = -1, m_tcpClient = -1, m_wake = -1;
    std::uint16_t m_port = 0, m_calibrationPort = 0;

    std::atomic<std::uint32_t> m_drop{0}, m_duplicate{0}, m_garbage{0};
    std::atomic<bool> m_swap{false}, m_restart{false}, m_reboot{false}, m_silent{false},
        m_steal{false};
    std::atomic<std::uint32_t> m_status{0};
    std::atomic<int> m_calibrationReply{static_cast<int>(CalibrationReply::Good)};
    std::atomic<bool> m_stop{false}, m_streaming{false};

    mutable std::mutex m_countsMutex;
    FakeNetFtCounts m_counts;

    // Thread only.
    struct ClientAddress {
        std::array<std::uint8_t, 128> storage{};  // a sockaddr_storage
        unsigned length = 0;
    } m_client;
    bool m_haveClient = false;
    std::uint64_t m_k = 0;          // packets made since construction
    std::uint32_t m_sequence = 0;   // rdt_sequence of the next record
    std::uint64_t m_remaining = 0;  // records left in a counted stream (0: endless)
    bool m_counted = false;
    std::int64_t m_anchorNs = 0;  // the stream's start
    std::uint64_t m_streamK = 0;  // records due so far in this stream
    std::uint32_t m_garbageState = 12345;
    std::array<std::uint8_t, 24> m_tcpBuffer{};
    std::size_t m_tcpFill = 0;

    std::thread m_thread;
};

}  // namespace ctr::devices
