#include "ctr/devices/jr3_device.h"

#include <pthread.h>
#include <sched.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <string>

namespace ctr::devices {

namespace {

constexpr char kKind[] = "jr3";
constexpr std::int64_t kReopenEveryNs = 500'000'000;  // 0.5 s between reopen attempts
constexpr std::int64_t kReportEveryNs = 1'000'000'000;  // a changed condition, at most 1/s

QueueCapacities queuesFor(const Jr3Settings& s) {
    QueueCapacities q;
    q.wrenches = s.queueCapacity;
    q.configurations = 2;  // streams it does not have stay tiny
    q.markers = 2;
    return q;
}

QString versionName(Jr3IoctlVersion v) {
    return QString::fromLatin1(jr3IoctlVersionName(v).data(),
                               static_cast<qsizetype>(jr3IoctlVersionName(v).size()));
}

void storeMax(std::atomic<std::int64_t>& a, std::int64_t v) noexcept {
    std::int64_t cur = a.load(std::memory_order_relaxed);
    while (v > cur && !a.compare_exchange_weak(cur, v, std::memory_order_relaxed)) {
    }
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Settings

const SettingsSchema& jr3SettingsSchema() {
    using S = SettingSpec;
    const Jr3Settings d;
    static const SettingsSchema schema(
        QString::fromLatin1(kKind),
        {S::text(QStringLiteral("device"), d.device,
                 QStringLiteral("the jr3pci driver's character device"))
             .inUri(UriPart::Path),
         S::integer(QStringLiteral("channel"), {}, 0, kJr3Channels - 1, d.channel,
                    QStringLiteral("sensor channel of the board")),
         S::integer(QStringLiteral("filter"), {}, 0, kJr3Filters - 1, d.filter,
                    QStringLiteral("0: unfiltered; 1..6: the DSP's low-passes (8 kHz: 500, "
                                   "125, 31.25, 7.81, 1.95, 0.49 Hz)")),
         S::real(QStringLiteral("rate_hz"), QStringLiteral("Hz"), 1, 8000, d.rateHz,
                 QStringLiteral("reads per second, paced by deadlines")),
         S::choice(QStringLiteral("ioctl_version"), {QStringLiteral("new"), QStringLiteral("old")},
                   versionName(d.ioctlVersion),
                   QStringLiteral("the driver header's ioctl numbering: new (jr3pci-linux since "
                                  "2017, with SET_FULL_SCALES) or old; must match the module")),
         S::boolean(QStringLiteral("left_handed"), d.leftHanded,
                    QStringLiteral("negate x and mx (a sensor reporting a left-handed frame)")),
         S::boolean(QStringLiteral("zero_offsets_at_start"), d.zeroOffsetsAtStart,
                    QStringLiteral("the DSP's zero offsets (its own tare) when started")),
         S::choice(QStringLiteral("pacing"), {QStringLiteral("sleep"), QStringLiteral("spin")},
                   QStringLiteral("sleep"),
                   QStringLiteral("wait for each deadline asleep with real-time priority "
                                  "(sleep) or busy (spin: one core busy; best on an idle "
                                  "machine)")),
         S::integer(QStringLiteral("realtime_priority"), {}, 0, 99, d.realtimePriority,
                    QStringLiteral("with sleep pacing, SCHED_FIFO priority of the polling "
                                   "thread when allowed; 0: normal scheduling")),
         S::integer(QStringLiteral("queue_capacity"), QStringLiteral("samples"), 256, 1048576,
                    static_cast<double>(d.queueCapacity),
                    QStringLiteral("wrench queue size"))});
    return schema;
}

Jr3Settings Jr3Settings::fromJson(const QJsonObject& json) {
    const QJsonObject j = jr3SettingsSchema().validate(json);
    Jr3Settings s;
    s.device = j.value(QStringLiteral("device")).toString();
    if (s.device.isEmpty())
        throw DeviceFactory::SettingsError(kKind, "device", "must name the device file");
    s.channel = j.value(QStringLiteral("channel")).toInt();
    s.filter = j.value(QStringLiteral("filter")).toInt();
    s.rateHz = j.value(QStringLiteral("rate_hz")).toDouble();
    s.ioctlVersion = j.value(QStringLiteral("ioctl_version")).toString() == QLatin1String("old")
                         ? Jr3IoctlVersion::Old
                         : Jr3IoctlVersion::New;
    s.leftHanded = j.value(QStringLiteral("left_handed")).toBool();
    s.zeroOffsetsAtStart = j.value(QStringLiteral("zero_offsets_at_start")).toBool();
    s.pacing = j.value(QStringLiteral("pacing")).toString() == QLatin1String("sleep")
                   ? Jr3Settings::Pacing::Sleep
                   : Jr3Settings::Pacing::Spin;
    s.realtimePriority = j.value(QStringLiteral("realtime_priority")).toInt();
    s.queueCapacity =
        static_cast<std::size_t>(j.value(QStringLiteral("queue_capacity")).toInteger());
    return s;
}

QJsonObject Jr3Settings::toJson() const {
    QJsonObject j;
    j.insert(QStringLiteral("device"), device);
    j.insert(QStringLiteral("channel"), channel);
    j.insert(QStringLiteral("filter"), filter);
    j.insert(QStringLiteral("rate_hz"), rateHz);
    j.insert(QStringLiteral("ioctl_version"), versionName(ioctlVersion));
    j.insert(QStringLiteral("left_handed"), leftHanded);
    j.insert(QStringLiteral("zero_offsets_at_start"), zeroOffsetsAtStart);
    j.insert(QStringLiteral("pacing"), pacing == Pacing::Sleep ? QStringLiteral("sleep")
                                                               : QStringLiteral("spin"));
    j.insert(QStringLiteral("realtime_priority"), realtimePriority);
    j.insert(QStringLiteral("queue_capacity"), static_cast<qint64>(queueCapacity));
    return j;
}

Jr3ReaderConfig Jr3Settings::readerConfig() const {
    Jr3ReaderConfig c;
    c.path = device.toStdString();
    c.channel = channel;
    c.filter = filter;
    c.version = ioctlVersion;
    c.leftHanded = leftHanded;
    return c;
}

// ---------------------------------------------------------------------------------------------
// The device

Jr3Device::Jr3Device(const Jr3Settings& settings, Jr3Io& io, QObject* parent)
    : Device(Capability::Wrenches, queuesFor(settings), parent),
      m_settings(Jr3Settings::fromJson(settings.toJson())),  // held to the schema
      m_reader(std::make_unique<Jr3Reader>(io, m_settings.readerConfig())) {}

Jr3Device::~Jr3Device() {
    stop();
}

FullScale Jr3Device::fullScale() const {
    FullScale f;
    f.force = m_fullForce.load(std::memory_order_acquire);
    f.moment = m_fullMoment.load(std::memory_order_acquire);
    return f;
}

Jr3ForceArray Jr3Device::hardwareFullScales() const {
    std::lock_guard<std::mutex> lock(m_fullScalesMutex);
    return m_fullScales;
}

void Jr3Device::takeFullScales() {
    const Jr3ForceArray fs = m_reader->fullScales();
    {
        std::lock_guard<std::mutex> lock(m_fullScalesMutex);
        m_fullScales = fs;
    }
    m_fullForce.store(std::max({fs.f[0], fs.f[1], fs.f[2]}) * 1.0, std::memory_order_release);
    m_fullMoment.store(std::max({fs.m[0], fs.m[1], fs.m[2]}) / 10.0, std::memory_order_release);
}

Jr3DeadlineStats Jr3Device::deadlineStats() const noexcept {
    Jr3DeadlineStats s;
    s.deadlines = m_deadlines.load(std::memory_order_relaxed);
    s.missed = m_missed.load(std::memory_order_relaxed);
    s.maxLateNs = m_maxLateNs.load(std::memory_order_relaxed);
    s.readErrors = m_readErrors.load(std::memory_order_relaxed);
    return s;
}

bool Jr3Device::open(QString& error) {
    try {
        m_reader->open();
    } catch (const Jr3Error& e) {
        error = QStringLiteral("jr3: ") + QString::fromStdString(e.what());
        return false;
    }
    takeFullScales();
    if (m_originNs == 0) m_originNs = steadyNowNs();
    m_reportedFlags = 0;
    m_reportedWord = 0;
    m_reportedNs = 0;
    if (m_settings.zeroOffsetsAtStart) requestZeroOffsets();
    return true;
}

void Jr3Device::close() {
    m_reader->close();
}

bool Jr3Device::waitUntil(std::int64_t deadlineNs) {
    // Long waits (low rates) in slices stop() can cut short; the last stretch on the clock.
    constexpr std::int64_t kSliceNs = 2'000'000;
    for (;;) {
        if (stopRequested()) return false;
        const std::int64_t remaining = deadlineNs - steadyNowNs();
        if (remaining <= 0) return true;
        if (remaining > kSliceNs) {
            if (!sleepUnlessStopped(std::chrono::nanoseconds(remaining - kSliceNs / 2)))
                return false;
            continue;
        }
        if (m_settings.pacing == Jr3Settings::Pacing::Spin) {
            // A virtual CPU that halts is woken late now and then; one that spins is not.
            while (steadyNowNs() < deadlineNs) {
                if (stopRequested()) return false;
#if defined(__x86_64__) || defined(__i386__)
                __builtin_ia32_pause();
#endif
            }
            return true;
        }
        timespec ts{};
        ts.tv_sec = static_cast<time_t>(deadlineNs / 1'000'000'000);
        ts.tv_nsec = static_cast<long>(deadlineNs % 1'000'000'000);
        // std::chrono::steady_clock is CLOCK_MONOTONIC on Linux (steadyNowNs()).
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
        }
        return !stopRequested();
    }
}

void Jr3Device::reportCondition(std::uint32_t flags, std::uint16_t errorWord, std::int64_t nowNs) {
    if (flags == m_reportedFlags && errorWord == m_reportedWord) return;
    if (m_reportedNs != 0 && nowNs - m_reportedNs < kReportEveryNs) return;
    m_reportedFlags = flags;
    m_reportedWord = errorWord;
    m_reportedNs = nowNs;
    // A change of condition (rare, at most once a second): the message may allocate.
    QString message;
    if (flags == 0) {
        message = QStringLiteral("jr3: readings valid again");
    } else {
        QStringList parts;
        if (flags & SampleFlag::Saturated) parts << QStringLiteral("an axis beyond full scale");
        if (errorWord != 0)
            parts << QStringLiteral("DSP error word 0x%1: %2")
                         .arg(errorWord, 4, 16, QLatin1Char('0'))
                         .arg(QString::fromStdString(describeJr3Errors(errorWord)));
        message = QStringLiteral("jr3: channel %1: %2 (samples flagged, not estimated)")
                      .arg(m_settings.channel)
                      .arg(parts.join(QStringLiteral("; ")));
    }
    reportError(message, DeviceState::Running);
}

bool Jr3Device::reconnect(const char* message) {
    m_readErrors.fetch_add(1, std::memory_order_relaxed);
    reportError(QStringLiteral("jr3: %1; reopening every 0.5 s").arg(QString::fromUtf8(message)),
                DeviceState::Reconnecting);
    m_reader->close();
    while (sleepUnlessStopped(std::chrono::nanoseconds(kReopenEveryNs))) {
        try {
            m_reader->open();
        } catch (const Jr3Error&) {
            continue;  // still gone; the first message stands
        }
        takeFullScales();  // a sensor swapped meanwhile has its own
        setState(DeviceState::Running);
        return true;
    }
    return false;
}

void Jr3Device::run() {
    // Deadlines at 8 kHz are 125 us apart: the default 50 us timer slack would eat half of one,
    // and a busy machine preempts a normal thread for milliseconds. Real-time scheduling when
    // the process may have it (root, CAP_SYS_NICE or an rtprio limit); the thread runs a few
    // microseconds a period, so it cannot starve the machine.
    prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
    if (m_settings.pacing == Jr3Settings::Pacing::Sleep && m_settings.realtimePriority > 0) {
        sched_param param{};
        param.sched_priority = m_settings.realtimePriority;
        const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
        m_realtime.store(rc == 0, std::memory_order_release);
        if (rc != 0 && !m_warnedRealtime) {
            m_warnedRealtime = true;
            qWarning("jr3: SCHED_FIFO priority %d refused (%s): polling at normal priority; "
                     "deadlines may be missed on a busy machine (grant rtprio, e.g. in "
                     "/etc/security/limits.conf)",
                     m_settings.realtimePriority, std::strerror(rc));
        }
    }
    const auto periodNs = static_cast<std::int64_t>(1e9 / m_settings.rateHz);
    std::int64_t startNs = steadyNowNs();
    std::int64_t slot = 0;
    setState(DeviceState::Running);
    while (!stopRequested()) {
        std::int64_t deadlineNs = startNs + slot * periodNs;
        if (!waitUntil(deadlineNs)) break;
        const std::int64_t nowNs = steadyNowNs();
        const std::int64_t lateNs = nowNs - deadlineNs;
        if (lateNs >= periodNs) {
            // Missed: skip to the slot now due (a burst of reads would return one DSP value).
            const std::int64_t skipped = lateNs / periodNs;
            m_missed.fetch_add(skipped, std::memory_order_relaxed);
            slot += skipped;
            deadlineNs += skipped * periodNs;
        }
        storeMax(m_maxLateNs, lateNs);
        m_deadlines.fetch_add(1, std::memory_order_relaxed);

        if (m_zeroRequested.exchange(false, std::memory_order_acq_rel)) {
            const Jr3ReadResult z = m_reader->zeroOffsets();
            if (z.ok) {
                m_zeroDone.fetch_add(1, std::memory_order_acq_rel);
            } else {
                if (!reconnect(z.message)) break;
                startNs = steadyNowNs();
                slot = 0;
                continue;
            }
        }
        const Jr3ReadResult r = m_reader->read();
        if (!r.ok) {
            if (!reconnect(r.message)) break;
            // Deadlines start over from the reopen; the sequence goes on.
            startNs = steadyNowNs();
            slot = 0;
            continue;
        }
        WrenchSample s;
        s.sequence = m_sequence++;
        s.t = double(deadlineNs - m_originNs) * 1e-9;
        s.hostNs = nowNs;
        s.raw_S.force = Vec3(r.sample.f_S[0], r.sample.f_S[1], r.sample.f_S[2]);
        s.raw_S.moment = Vec3(r.sample.m_S[0], r.sample.m_S[1], r.sample.m_S[2]);
        std::uint16_t word = 0;
        if (r.sample.beyondFullScale != 0) s.flags |= SampleFlag::Saturated;
        if (r.sample.haveErrorWord) {
            word = r.sample.errorWord;
            const Jr3ErrorFlags e = decodeJr3Errors(word);
            for (bool b : e.saturated)
                if (b) s.flags |= SampleFlag::Saturated;
            if (e.watchDog || e.watchDog2 || e.calibrationCrcBad || e.systemBusy ||
                e.memoryError)
                s.flags |= SampleFlag::DeviceError;
        }
        pushWrench(s);
        if (s.flags != m_reportedFlags || word != m_reportedWord)
            reportCondition(s.flags, word, nowNs);
        ++slot;
    }
}

// ---------------------------------------------------------------------------------------------
// The factory

SettingsSchema Jr3Factory::settingsSchema() const {
    return jr3SettingsSchema();
}

QStringList Jr3Factory::uriSchemes() const {
    return {QString::fromLatin1(kKind)};
}

Presence Jr3Factory::probe(const QJsonObject& settings) const {
    const Jr3Settings s = Jr3Settings::fromJson(settings);
    const std::string path = s.device.toStdString();
    if (::access(path.c_str(), F_OK) != 0) return Presence::No;
    Jr3Reader reader(posixJr3Io(), s.readerConfig());
    try {
        reader.open();
    } catch (const Jr3Error&) {
        return Presence::Unknown;
    }
    return Presence::Yes;
}

Device* Jr3Factory::create(const QJsonObject& settings, QObject* parent) const {
    return new Jr3Device(Jr3Settings::fromJson(settings), posixJr3Io(), parent);
}

}  // namespace ctr::devices
