#include "ctr/devices/netft_device.h"

#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <QStringList>

#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

namespace ctr::devices {

namespace {

const char* kKind = "netft";
constexpr std::int64_t kNsPerS = 1'000'000'000;

/// Resolves host:port for `type`; the first address, or an empty string and `error`.
bool resolve(const QString& host, int port, int type, sockaddr_storage& out, socklen_t& outLen,
             QString& error) {
    addrinfo hints{};
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = type;
    addrinfo* list = nullptr;
    const QByteArray h = host.toUtf8();
    const QByteArray p = QByteArray::number(port);
    const int rc = ::getaddrinfo(h.constData(), p.constData(), &hints, &list);
    if (rc != 0 || list == nullptr) {
        error = QStringLiteral("cannot resolve the sensor's address '%1': %2")
                    .arg(host, QString::fromLocal8Bit(::gai_strerror(rc)));
        return false;
    }
    std::memcpy(&out, list->ai_addr, list->ai_addrlen);
    outLen = list->ai_addrlen;
    ::freeaddrinfo(list);
    return true;
}

QString errnoText(int e) {
    return QString::fromLocal8Bit(std::strerror(e));
}

/// Waits for `events` on fd (and for the wake-up eventfd, if >= 0) for at most timeoutMs.
/// 1: ready, 0: timeout, -1: woken (stop).
int waitFor(int fd, short events, int wake, int timeoutMs) {
    pollfd fds[2] = {{fd, events, 0}, {wake, POLLIN, 0}};
    const int rc = ::poll(fds, wake >= 0 ? 2 : 1, timeoutMs);
    if (rc <= 0) return 0;
    if (wake >= 0 && (fds[1].revents & POLLIN)) return -1;
    return 1;
}

/// READCALINFO over TCP: connect, send the 20-byte request, read up to 24 bytes, decode.
/// Errors name the address and what went wrong. `wake` (or -1) cuts it short.
std::optional<NetFtCalibration> fetchCalibration(const QString& host, int port, int wake,
                                                 int timeoutMs, QString& error) {
    const QString where = QStringLiteral("READCALINFO from %1:%2").arg(host).arg(port);
    sockaddr_storage addr{};
    socklen_t len = 0;
    if (!resolve(host, port, SOCK_STREAM, addr, len, error)) return std::nullopt;
    const int fd = ::socket(addr.ss_family, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd < 0) {
        error = where + QStringLiteral(": socket: ") + errnoText(errno);
        return std::nullopt;
    }
    auto fail = [&](const QString& why) {
        ::close(fd);
        error = where + QStringLiteral(": ") + why;
        return std::nullopt;
    };
    if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), len) != 0 && errno != EINPROGRESS)
        return fail(errnoText(errno));
    int w = waitFor(fd, POLLOUT, wake, timeoutMs);
    if (w < 0) return fail(QStringLiteral("stopped"));
    if (w == 0) return fail(QStringLiteral("no connection within %1 s").arg(timeoutMs / 1000.0));
    int soError = 0;
    socklen_t soLen = sizeof soError;
    ::getsockopt(fd, SOL_SOCKET, SO_ERROR, &soError, &soLen);
    if (soError != 0) return fail(errnoText(soError));
    const auto request = encodeCalInfoRequest();
    if (::send(fd, request.data(), request.size(), MSG_NOSIGNAL) !=
        static_cast<ssize_t>(request.size()))
        return fail(QStringLiteral("sending the request: ") + errnoText(errno));
    std::array<std::uint8_t, kCalInfoResponseBytes> answer{};
    std::size_t fill = 0;
    while (fill < answer.size()) {
        w = waitFor(fd, POLLIN, wake, timeoutMs);
        if (w < 0) return fail(QStringLiteral("stopped"));
        if (w == 0)
            return fail(QStringLiteral("%1 of %2 bytes of the answer within %3 s")
                            .arg(fill)
                            .arg(answer.size())
                            .arg(timeoutMs / 1000.0));
        const ssize_t got = ::recv(fd, answer.data() + fill, answer.size() - fill, 0);
        if (got == 0) break;  // closed early: the decoder names the length
        if (got < 0) {
            if (errno == EAGAIN || errno == EINTR) continue;
            return fail(errnoText(errno));
        }
        fill += static_cast<std::size_t>(got);
    }
    ::close(fd);
    const CalInfoDecodeResult r = decodeCalInfoResponse(answer.data(), fill);
    if (const auto* e = std::get_if<NetFtDecodeError>(&r)) {
        error = where + QStringLiteral(": ") + QString::fromStdString(e->what);
        return std::nullopt;
    }
    return std::get<NetFtCalibration>(r);
}

int timeoutMs(double seconds) {
    return static_cast<int>(std::ceil(seconds * 1000.0));
}

}  // namespace

// ---------------------------------------------------------------- settings

const SettingsSchema& netftSettingsSchema() {
    using S = SettingSpec;
    const NetFtSettings d;
    static const SettingsSchema schema(
        QString::fromLatin1(kKind),
        {S::text(QStringLiteral("address"), {}, QStringLiteral("the sensor's IP address or name"))
             .inUri(UriPart::Host)
             .mandatory(),
         S::integer(QStringLiteral("port"), {}, 1, 65535, d.port, QStringLiteral("RDT UDP port"))
             .inUri(UriPart::Port),
         S::real(QStringLiteral("counts_per_force"), QStringLiteral("1/N"), 1, 1e9,
                 d.countsPerForce, QStringLiteral("counts per newton")),
         S::real(QStringLiteral("counts_per_torque"), QStringLiteral("1/(N·m)"), 1, 1e9,
                 d.countsPerTorque, QStringLiteral("counts per newton-metre")),
         S::real(QStringLiteral("rate_hz"), QStringLiteral("Hz"), 1, 7000, d.rateHz,
                 QStringLiteral("RDT output rate set on the sensor")),
         S::boolean(QStringLiteral("read_calibration"), d.readCalibration,
                    QStringLiteral("read the counts per unit from the sensor (TCP READCALINFO) "
                                   "instead of counts_per_force/torque")),
         S::integer(QStringLiteral("calibration_port"), {}, 1, 65535, d.calibrationPort,
                    QStringLiteral("TCP port of READCALINFO")),
         S::real(QStringLiteral("timeout_s"), QStringLiteral("s"), 0.01, 10, d.timeoutS,
                 QStringLiteral("silence after which the stream is requested again")),
         S::real(QStringLiteral("ft_rate_hz"), QStringLiteral("Hz"), 1, 1e6, d.ftRateHz,
                 QStringLiteral("ft_sequence counts per second (the sensor's internal rate): "
                                "the samples' time")),
         S::real(QStringLiteral("full_scale_force_n"), QStringLiteral("N"), 0, 1e6,
                 d.fullScaleForceN, QStringLiteral("force range per axis, 0: unknown")),
         S::real(QStringLiteral("full_scale_moment_nm"), QStringLiteral("N·m"), 0, 1e5,
                 d.fullScaleMomentNm, QStringLiteral("moment range per axis, 0: unknown"))});
    return schema;
}

NetFtSettings NetFtSettings::fromJson(const QJsonObject& json) {
    const QJsonObject j = netftSettingsSchema().validate(json);
    NetFtSettings s;
    s.address = j.value(QStringLiteral("address")).toString();
    s.port = j.value(QStringLiteral("port")).toInt();
    s.countsPerForce = j.value(QStringLiteral("counts_per_force")).toDouble();
    s.countsPerTorque = j.value(QStringLiteral("counts_per_torque")).toDouble();
    s.rateHz = j.value(QStringLiteral("rate_hz")).toDouble();
    s.readCalibration = j.value(QStringLiteral("read_calibration")).toBool();
    s.calibrationPort = j.value(QStringLiteral("calibration_port")).toInt();
    s.timeoutS = j.value(QStringLiteral("timeout_s")).toDouble();
    s.ftRateHz = j.value(QStringLiteral("ft_rate_hz")).toDouble();
    s.fullScaleForceN = j.value(QStringLiteral("full_scale_force_n")).toDouble();
    s.fullScaleMomentNm = j.value(QStringLiteral("full_scale_moment_nm")).toDouble();
    return s;
}

QJsonObject NetFtSettings::toJson() const {
    QJsonObject j;
    j.insert(QStringLiteral("address"), address);
    j.insert(QStringLiteral("port"), port);
    j.insert(QStringLiteral("counts_per_force"), countsPerForce);
    j.insert(QStringLiteral("counts_per_torque"), countsPerTorque);
    j.insert(QStringLiteral("rate_hz"), rateHz);
    j.insert(QStringLiteral("read_calibration"), readCalibration);
    j.insert(QStringLiteral("calibration_port"), calibrationPort);
    j.insert(QStringLiteral("timeout_s"), timeoutS);
    j.insert(QStringLiteral("ft_rate_hz"), ftRateHz);
    j.insert(QStringLiteral("full_scale_force_n"), fullScaleForceN);
    j.insert(QStringLiteral("full_scale_moment_nm"), fullScaleMomentNm);
    return j;
}

// ---------------------------------------------------------------- device

NetFtDevice::NetFtDevice(const NetFtSettings& settings, QObject* parent)
    : Device(Capability::Wrenches, QueueCapacities{}, parent),
      m_settings(NetFtSettings::fromJson(settings.toJson())),  // held to the schema
      m_scale(m_settings.countsPerForce, m_settings.countsPerTorque),
      m_threadScale(m_scale) {
    m_wake = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
}

NetFtDevice::~NetFtDevice() {
    stop();
    if (m_wake >= 0) ::close(m_wake);
}

FullScale NetFtDevice::fullScale() const {
    FullScale f;
    if (m_settings.fullScaleForceN > 0) f.force = m_settings.fullScaleForceN;
    if (m_settings.fullScaleMomentNm > 0) f.moment = m_settings.fullScaleMomentNm;
    return f;
}

NetFtStats NetFtDevice::stats() const {
    NetFtStats s;
    s.received = m_stats.received.load();
    s.pushed = m_stats.pushed.load();
    s.garbage = m_stats.garbage.load();
    s.lost = m_stats.lost.load();
    s.late = m_stats.late.load();
    s.duplicates = m_stats.duplicates.load();
    s.restarts = m_stats.restarts.load();
    s.flagged = m_stats.flagged.load();
    s.starts = m_stats.starts.load();
    s.reconnects = m_stats.reconnects.load();
    s.lastOutageS = m_stats.lastOutageS.load();
    s.lastReconnectS = m_stats.lastReconnectS.load();
    s.status = m_stats.status.load();
    return s;
}

NetFtScale NetFtDevice::scale() const {
    std::lock_guard<std::mutex> lock(m_scaleMutex);
    return m_scale;
}

std::optional<NetFtCalibration> NetFtDevice::calibration() const {
    std::lock_guard<std::mutex> lock(m_scaleMutex);
    return m_calibration;
}

QString NetFtDevice::peer() const {
    return QStringLiteral("%1:%2").arg(m_settings.address).arg(m_settings.port);
}

bool NetFtDevice::open(QString& error) {
    if (m_wake < 0) {
        error = QStringLiteral("eventfd: ") + errnoText(errno);
        return false;
    }
    std::uint64_t drained = 0;
    while (::read(m_wake, &drained, sizeof drained) > 0) {
    }
    sockaddr_storage addr{};
    socklen_t len = 0;
    if (!resolve(m_settings.address, m_settings.port, SOCK_DGRAM, addr, len, error)) return false;
    m_socket = ::socket(addr.ss_family, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (m_socket < 0) {
        error = QStringLiteral("socket: ") + errnoText(errno);
        return false;
    }
    // 4 MiB (the kernel caps it at net.core.rmem_max): ~0.5 s of records at 7 kHz if the thread
    // is held up, where the default (~200 kB of buffers of ~770 bytes each) holds ~40 ms.
    const int bytes = 4 << 20;
    ::setsockopt(m_socket, SOL_SOCKET, SO_RCVBUF, &bytes, sizeof bytes);
    if (::connect(m_socket, reinterpret_cast<sockaddr*>(&addr), len) != 0) {
        error = QStringLiteral("cannot reach %1: %2").arg(peer(), errnoText(errno));
        ::close(m_socket);
        m_socket = -1;
        return false;
    }
    // The thread's state, fresh for each start.
    m_stream.reset();
    m_lastStatus = 0;
    m_lastGarbageMessageNs = 0;
    m_stats.status.store(0);
    {
        std::lock_guard<std::mutex> lock(m_scaleMutex);
        m_threadScale = m_scale;
    }
    return true;
}

void NetFtDevice::close() {
    if (m_socket >= 0) ::close(m_socket);
    m_socket = -1;
}

void NetFtDevice::interrupt() {
    const std::uint64_t one = 1;
    if (::write(m_wake, &one, sizeof one) < 0) {
        // Only EAGAIN (the counter is full): the thread is woken already.
    }
}

void NetFtDevice::sendRequest(RdtCommand command) noexcept {
    const auto r = encodeRdtRequest(command, 0);
    // Errors (ECONNREFUSED from an earlier ICMP) show again at recv; nothing to do here.
    if (::send(m_socket, r.data(), r.size(), MSG_NOSIGNAL) < 0) {
    }
    if (command == RdtCommand::StartRealTime) m_stats.starts.fetch_add(1);
}

bool NetFtDevice::readCalibration() {
    QString error;
    const auto c = fetchCalibration(m_settings.address, m_settings.calibrationPort, m_wake,
                                    timeoutMs(4 * m_settings.timeoutS), error);
    if (stopRequested()) return false;
    if (!c) {
        reportError(kind() + QStringLiteral(": ") + error);
        return false;
    }
    const auto scale = netFtScaleSI(*c);
    if (!scale) {
        reportError(kind() + QStringLiteral(": READCALINFO from %1:%2: unknown units (force %3, "
                                            "torque %4) or zero counts (%5, %6)")
                                 .arg(m_settings.address)
                                 .arg(m_settings.calibrationPort)
                                 .arg(c->forceUnits)
                                 .arg(c->torqueUnits)
                                 .arg(c->countsPerForce)
                                 .arg(c->countsPerTorque));
        return false;
    }
    m_threadScale = *scale;
    std::lock_guard<std::mutex> lock(m_scaleMutex);
    m_scale = *scale;
    m_calibration = *c;
    return true;
}

void NetFtDevice::statusChanged(std::uint32_t status) {
    // Once per change of the word, not per sample (it allocates).
    if (status != 0)
        reportError(kind() + QStringLiteral(": %1 reports %2 (samples flagged as device errors)")
                                 .arg(peer(), QString::fromStdString(rdtStatusText(status))),
                    state());
    else  // lastError() then no longer shows the old word as current
        reportError(kind() + QStringLiteral(": %1: sensor status ok again").arg(peer()), state());
}

void NetFtDevice::handleDatagram(const std::uint8_t* data, std::size_t size,
                                 std::int64_t nowNs) noexcept {
    const RdtStreamStep step = m_stream.feed(data, size);
    switch (step.outcome) {
        case RdtStreamOutcome::Garbage:
            m_stats.garbage.fetch_add(1, std::memory_order_relaxed);
            return;
        case RdtStreamOutcome::Late:
            m_stats.received.fetch_add(1, std::memory_order_relaxed);
            m_stats.late.fetch_add(1, std::memory_order_relaxed);
            m_lastDataNs = nowNs;
            return;
        case RdtStreamOutcome::Duplicate:
            m_stats.received.fetch_add(1, std::memory_order_relaxed);
            m_stats.duplicates.fetch_add(1, std::memory_order_relaxed);
            m_lastDataNs = nowNs;
            return;
        case RdtStreamOutcome::Push:
            break;
    }
    m_stats.received.fetch_add(1, std::memory_order_relaxed);
    m_lastDataNs = nowNs;
    if (step.lost > 0) {
        m_stats.lost.fetch_add(step.lost, std::memory_order_relaxed);
        reportLost(static_cast<std::int64_t>(step.lost));
    }
    if (step.event == RdtSequenceEvent::Restart)
        m_stats.restarts.fetch_add(1, std::memory_order_relaxed);
    const RdtRecord& r = step.record;
    WrenchSample s;
    s.sequence = step.sequence;
    s.t = static_cast<double>(step.ftSequence) / m_settings.ftRateHz;
    s.hostNs = nowNs;
    const std::array<double, 6> w = rdtWrench(r, m_threadScale);
    s.raw_S.force = Vec3(w[0], w[1], w[2]);
    s.raw_S.moment = Vec3(w[3], w[4], w[5]);
    if (rdtStatusIsError(r.status)) {
        s.flags |= SampleFlag::DeviceError;
        m_stats.flagged.fetch_add(1, std::memory_order_relaxed);
    }
    if (step.sequence == 0) setState(DeviceState::Running);  // the first record since start()
    m_stats.pushed.fetch_add(1, std::memory_order_relaxed);
    pushWrench(s);
    if (r.status != m_lastStatus) {
        m_lastStatus = r.status;
        m_stats.status.store(r.status, std::memory_order_relaxed);
        try {
            statusChanged(r.status);
        } catch (...) {
            // Out of memory for the message: the flag on each sample still tells.
        }
    }
}

void NetFtDevice::run() {
    setState(DeviceState::Starting);  // until the first record
    if (m_settings.readCalibration && !readCalibration()) return;
    const std::int64_t timeoutNs = std::llround(m_settings.timeoutS * 1e9);
    const std::int64_t firstContactNs = 4 * timeoutNs;
    std::int64_t startedNs = steadyNowNs();
    std::int64_t lastStartNs = startedNs;
    m_lastDataNs = 0;
    bool silent = false;
    std::int64_t silentSinceNs = 0;
    sendRequest(RdtCommand::StartRealTime);

    std::array<std::uint8_t, 64> buf{};
    while (!stopRequested()) {
        const std::int64_t now = steadyNowNs();
        const std::int64_t quietSince = std::max(m_lastDataNs, lastStartNs);
        const std::int64_t waitNs = std::max<std::int64_t>(0, quietSince + timeoutNs - now);
        pollfd fds[2] = {{m_socket, POLLIN, 0}, {m_wake, POLLIN, 0}};
        ::poll(fds, 2, static_cast<int>((waitNs + 999'999) / 1'000'000));
        if (stopRequested()) break;

        bool refused = false;
        // At most a few thousand per round, so that a flood at line rate still lets the loop see
        // stop() and the silence timer.
        for (int n = 0; n < 4096; ++n) {
            // MSG_TRUNC: the datagram's real length, so that a long one is not read as 64 bytes.
            const ssize_t got = ::recv(m_socket, buf.data(), buf.size(), MSG_DONTWAIT | MSG_TRUNC);
            if (got < 0) {
                if (errno == ECONNREFUSED) refused = true;
                if (errno == EINTR || errno == ECONNREFUSED) continue;
                break;  // EAGAIN: drained
            }
            const std::int64_t at = steadyNowNs();
            const auto size = static_cast<std::size_t>(got);
            handleDatagram(buf.data(), size, at);
            if (size != kRdtResponseBytes && at - m_lastGarbageMessageNs >= kNsPerS) {
                m_lastGarbageMessageNs = at;
                reportError(kind() + QStringLiteral(": %1: a %2-byte datagram ignored (an RDT "
                                                    "record is 36 bytes); %3 so far")
                                         .arg(peer())
                                         .arg(size)
                                         .arg(m_stats.garbage.load()),
                            state());
            }
        }

        const std::int64_t t = steadyNowNs();
        if (!m_stream.pushedAny()) {
            // First contact: nothing yet from the sensor.
            if (refused) {
                reportError(kind() + QStringLiteral(": %1 refused the stream (ICMP port "
                                                    "unreachable: nothing listens on that UDP "
                                                    "port)")
                                         .arg(peer()));
                return;
            }
            if (t - startedNs >= firstContactNs) {
                const std::uint64_t junk = m_stats.garbage.load();
                reportError(kind() +
                            (junk == 0
                                 ? QStringLiteral(": no answer from %1 within %2 s (sensor "
                                                  "absent, off, or a wrong address or port?)")
                                       .arg(peer())
                                       .arg(static_cast<double>(firstContactNs) / 1e9)
                                 : QStringLiteral(": no RDT record from %1 within %2 s, only %3 "
                                                  "datagrams of another size (not a Net F/T?)")
                                       .arg(peer())
                                       .arg(static_cast<double>(firstContactNs) / 1e9)
                                       .arg(junk)));
                return;
            }
        }
        if (silent && m_lastDataNs > silentSinceNs) {
            // Data again.
            silent = false;
            const double outage = static_cast<double>(m_lastDataNs - silentSinceNs) / 1e9;
            const double sinceStart = static_cast<double>(m_lastDataNs - lastStartNs) / 1e9;
            m_stats.reconnects.fetch_add(1);
            m_stats.lastOutageS.store(outage);
            m_stats.lastReconnectS.store(sinceStart);
            // Through reportError so that lastError() (the Devices dock) no longer shows the
            // silence as current.
            reportError(kind() + QStringLiteral(": %1: data again after %2 s without (%3 s "
                                                "after the stream was requested)")
                                     .arg(peer())
                                     .arg(outage, 0, 'f', 3)
                                     .arg(sinceStart, 0, 'f', 3),
                        DeviceState::Running);
        }
        const std::int64_t quiet = std::max(m_lastDataNs, lastStartNs);
        if (t - quiet >= timeoutNs) {
            if (m_stream.pushedAny() && !silent) {
                silent = true;
                silentSinceNs = m_lastDataNs;
                reportError(kind() + QStringLiteral(": no data from %1 for %2 s (sensor off, "
                                                    "cable, or another client took the "
                                                    "stream): requesting it again")
                                         .arg(peer())
                                         .arg(m_settings.timeoutS),
                            DeviceState::Reconnecting);
            }
            // A new stream: the sensor numbers it from 1 again (RdtStream::newStream()).
            m_stream.newStream();
            lastStartNs = t;
            sendRequest(RdtCommand::StartRealTime);
        }
    }
    sendRequest(RdtCommand::Stop);
}

// ---------------------------------------------------------------- factory

SettingsSchema NetFtFactory::settingsSchema() const {
    return netftSettingsSchema();
}

QStringList NetFtFactory::uriSchemes() const {
    return {QString::fromLatin1(kKind)};
}

Presence NetFtFactory::probe(const QJsonObject& settings) const {
    const NetFtSettings s = NetFtSettings::fromJson(settings);
    QString error;
    if (s.readCalibration)
        return fetchCalibration(s.address, s.calibrationPort, -1, 300, error) ? Presence::Yes
                                                                              : Presence::No;
    sockaddr_storage addr{};
    socklen_t len = 0;
    if (!resolve(s.address, s.port, SOCK_DGRAM, addr, len, error)) return Presence::No;
    return Presence::Unknown;
}

Device* NetFtFactory::create(const QJsonObject& settings, QObject* parent) const {
    return new NetFtDevice(NetFtSettings::fromJson(settings), parent);
}

}  // namespace ctr::devices
