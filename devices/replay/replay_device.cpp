#include "ctr/devices/replay_device.h"

#include <sys/prctl.h>

#include <chrono>
#include <cmath>
#include <exception>
#include <filesystem>
#include <limits>

namespace ctr::devices {

namespace {

constexpr char kKind[] = "replay";
/// A wait for room in the wrench queue longer than this resumes the clock from the sample
/// (no burst of what the wait held back).
constexpr std::int64_t kResyncAfterNs = 50'000'000;
/// Items pushed in one round before the thread looks at its mailbox again.
constexpr int kMaxItemsPerRound = 4096;

QueueCapacities queuesFor(const ReplaySettings& s) {
    QueueCapacities q;
    q.wrenches = s.queueCapacity;
    return q;
}

QString qs(const std::string& s) {
    return QString::fromStdString(s);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Settings

const SettingsSchema& replaySettingsSchema() {
    using S = SettingSpec;
    const ReplaySettings d;
    static const SettingsSchema schema(
        QString::fromLatin1(kKind),
        {S::text(QStringLiteral("session"), {}, QStringLiteral("the session folder to replay"))
             .mandatory(),
         S::real(QStringLiteral("speed"), QStringLiteral("x"), kMinReplaySpeed, kMaxReplaySpeed,
                 d.speed, QStringLiteral("playback speed (1: the original timing)")),
         S::boolean(QStringLiteral("autoplay"), d.autoplay,
                    QStringLiteral("play once started (else paused on the first sample)")),
         S::real(QStringLiteral("start_s"), QStringLiteral("s"), -1e9, 1e9, d.startS,
                 QStringLiteral("first position: the first sample at or after this session "
                                "time")),
         S::boolean(QStringLiteral("loop"), d.loop,
                    QStringLiteral("loop the range loop_from_s..loop_to_s")),
         S::real(QStringLiteral("loop_from_s"), QStringLiteral("s"), -1e9, 1e9, d.loopFromS,
                 QStringLiteral("loop start, session time")),
         S::real(QStringLiteral("loop_to_s"), QStringLiteral("s"), -1e9, 1e9, d.loopToS,
                 QStringLiteral("loop end, session time; 0: the session's end")),
         S::integer(QStringLiteral("queue_capacity"), QStringLiteral("samples"), 256, 1048576,
                    static_cast<double>(d.queueCapacity), QStringLiteral("wrench queue size"))});
    return schema;
}

ReplaySettings ReplaySettings::fromJson(const QJsonObject& json) {
    const QJsonObject j = replaySettingsSchema().validate(json);
    ReplaySettings s;
    s.session = j.value(QStringLiteral("session")).toString();
    if (s.session.isEmpty())
        throw DeviceFactory::SettingsError(kKind, "session", "must name the session folder");
    s.speed = j.value(QStringLiteral("speed")).toDouble();
    s.autoplay = j.value(QStringLiteral("autoplay")).toBool();
    s.startS = j.value(QStringLiteral("start_s")).toDouble();
    s.loop = j.value(QStringLiteral("loop")).toBool();
    s.loopFromS = j.value(QStringLiteral("loop_from_s")).toDouble();
    s.loopToS = j.value(QStringLiteral("loop_to_s")).toDouble();
    s.queueCapacity =
        static_cast<std::size_t>(j.value(QStringLiteral("queue_capacity")).toInteger());
    if (s.loop && s.loopToS != 0 && !(s.loopToS > s.loopFromS))
        throw DeviceFactory::SettingsError(kKind, "loop_to_s",
                                           "must be after loop_from_s (or 0: the session's end)");
    return s;
}

QJsonObject ReplaySettings::toJson() const {
    QJsonObject j;
    j.insert(QStringLiteral("session"), session);
    j.insert(QStringLiteral("speed"), speed);
    j.insert(QStringLiteral("autoplay"), autoplay);
    j.insert(QStringLiteral("start_s"), startS);
    j.insert(QStringLiteral("loop"), loop);
    j.insert(QStringLiteral("loop_from_s"), loopFromS);
    j.insert(QStringLiteral("loop_to_s"), loopToS);
    j.insert(QStringLiteral("queue_capacity"), static_cast<qint64>(queueCapacity));
    return j;
}

// ---------------------------------------------------------------------------------------------
// The device

ReplayDevice::ReplayDevice(const ReplaySettings& settings, QObject* parent)
    : Device(Capability::Wrenches | Capability::Configurations | Capability::Markers,
             queuesFor(settings), parent),
      m_settings(ReplaySettings::fromJson(settings.toJson())) {  // held to the schema
    m_speed.store(m_settings.speed);
    try {
        const double rate =
            session::readSessionJson(m_settings.session.toStdString()).estimator.sampleRateHz;
        if (rate > 0) m_rateHz.store(rate);
    } catch (const std::exception&) {
        // Not readable yet: start() says why.
    }
}

ReplayDevice::~ReplayDevice() {
    stop();
}

void ReplayDevice::post(Op op, double a, double b) {
    {
        std::lock_guard<std::mutex> lock(m_mailMutex);
        if (m_mailCount == kMailbox) {
            // Full (a thread that does not run): the oldest command goes, the newest counts.
            m_mailHead = (m_mailHead + 1) % kMailbox;
            --m_mailCount;
        }
        m_mail[(m_mailHead + m_mailCount) % kMailbox] = Command{op, a, b};
        ++m_mailCount;
    }
    m_mailWake.notify_one();
}

void ReplayDevice::play() {
    post(Op::Play);
}
void ReplayDevice::pause() {
    post(Op::Pause);
}

bool ReplayDevice::setSpeed(double speed, QString* reason) {
    const std::string why = checkReplaySpeed(speed);
    if (!why.empty()) {
        if (reason) *reason = QStringLiteral("replay: ") + qs(why);
        return false;
    }
    post(Op::Speed, speed);
    return true;
}

void ReplayDevice::seek(double t) {
    if (std::isfinite(t)) post(Op::Seek, t);
}
void ReplayDevice::stepForward() {
    post(Op::StepForward);
}
void ReplayDevice::stepBack() {
    post(Op::StepBack);
}
void ReplayDevice::jump(double seconds) {
    if (std::isfinite(seconds)) post(Op::Jump, seconds);
}
void ReplayDevice::toStart() {
    post(Op::ToStart);
}
void ReplayDevice::toEnd() {
    post(Op::ToEnd);
}

bool ReplayDevice::setLoop(double t0, double t1, QString* reason) {
    if (!(std::isfinite(t0) && std::isfinite(t1) && t1 > t0)) {
        if (reason)
            *reason = QStringLiteral(
                          "replay: loop: the range must be finite with its end after "
                          "its start, got %1..%2 s")
                          .arg(t0)
                          .arg(t1);
        return false;
    }
    post(Op::Loop, t0, t1);
    return true;
}

void ReplayDevice::clearLoop() {
    post(Op::ClearLoop);
}

bool ReplayDevice::open(QString& error) {
    const std::string dir = m_settings.session.toStdString();
    try {
        auto s = std::make_unique<session::Session>(dir);
        if (!s->indexesComplete()) s->buildIndexes();
        auto p = std::make_unique<ReplayPlayer>(*s);
        if (const std::string why = p->setSpeed(m_settings.speed, 0); !why.empty())
            throw std::invalid_argument(why);
        if (m_settings.loop) {
            const double to = m_settings.loopToS != 0 ? m_settings.loopToS : p->lastT();
            if (const std::string why = p->setLoop(m_settings.loopFromS, to); !why.empty())
                throw std::invalid_argument(why);
        }
        if (m_settings.startS != 0) p->seek(m_settings.startS, 0);
        m_markerNames = p->markerNames();
        m_notes = s->warnings();
        for (const std::string& n : p->notes()) m_notes.push_back(n);
        m_rateHz.store(p->nominalRateHz(), std::memory_order_release);
        m_firstT.store(p->firstT(), std::memory_order_release);
        m_lastT.store(p->lastT(), std::memory_order_release);
        m_count.store(p->sampleCount(), std::memory_order_release);
        m_session = std::move(s);
        m_player = std::move(p);
    } catch (const std::exception& e) {
        // The session's own messages name the file; say which folder was asked for
        // (Device::start() puts "replay: " in front).
        error = QString::fromUtf8(e.what());
        if (!error.startsWith(m_settings.session))
            error = m_settings.session + QStringLiteral(": ") + error;
        return false;
    }
    m_signalledNavigations = m_player->navigations();
    m_signalledPlaying = false;
    publishState();
    return true;
}

void ReplayDevice::close() {
    m_player.reset();
    m_session.reset();
    m_playing.store(false, std::memory_order_release);
}

void ReplayDevice::interrupt() {
    {
        std::lock_guard<std::mutex> lock(m_mailMutex);
        m_wakeForStop = true;
    }
    m_mailWake.notify_all();
}

void ReplayDevice::publishState() {
    ReplayPlayer& p = *m_player;
    m_position.store(p.time(), std::memory_order_release);
    m_index.store(p.index(), std::memory_order_release);
    m_playing.store(p.playing(), std::memory_order_release);
    m_atEnd.store(p.atEnd(), std::memory_order_release);
    m_speed.store(p.speed(), std::memory_order_release);
    m_navigations.store(p.navigations(), std::memory_order_release);
}

void ReplayDevice::applyCommands() {
    std::array<Command, kMailbox> batch;
    std::size_t n = 0;
    {
        std::lock_guard<std::mutex> lock(m_mailMutex);
        for (; n < m_mailCount; ++n) batch[n] = m_mail[(m_mailHead + n) % kMailbox];
        m_mailHead = 0;
        m_mailCount = 0;
    }
    ReplayPlayer& p = *m_player;
    for (std::size_t i = 0; i < n; ++i) {
        const Command& c = batch[i];
        const std::int64_t now = steadyNowNs();
        switch (c.op) {
            case Op::Play:
                p.play(now);
                break;
            case Op::Pause:
                p.pause();
                break;
            case Op::Speed:
                p.setSpeed(c.a, now);
                break;  // checked by setSpeed()
            case Op::Seek:
                p.seek(c.a, now);
                break;
            case Op::StepForward:
                p.stepForward(now);
                break;
            case Op::StepBack:
                p.stepBack(now);
                break;
            case Op::Jump:
                p.jump(c.a, now);
                break;
            case Op::ToStart:
                p.toStart(now);
                break;
            case Op::ToEnd:
                p.toEnd(now);
                break;
            case Op::Loop:
                if (const std::string why = p.setLoop(c.a, c.b); !why.empty())
                    reportError(QStringLiteral("replay: ") + qs(why), DeviceState::Running);
                break;
            case Op::ClearLoop:
                p.clearLoop();
                break;
        }
    }
}

void ReplayDevice::push(const ReplayItem& item) {
    switch (item.kind) {
        case ReplayItem::Kind::Wrench: {
            // A file can wait: never drop a sample (the worker may skip estimates, not the
            // samples it is given). The queue has one producer, this thread: once it has room,
            // the push succeeds. After a long wait the clock resumes from this sample.
            SpscQueue<WrenchSample>& q = wrenches();
            if (q.size() >= q.capacity()) {
                m_queueWaits.fetch_add(1, std::memory_order_relaxed);
                const std::int64_t began = steadyNowNs();
                do {
                    if (!sleepUnlessStopped(std::chrono::microseconds(200))) return;
                } while (q.size() >= q.capacity());
                const std::int64_t now = steadyNowNs();
                if (now - began > kResyncAfterNs && m_player->playing())
                    m_player->play(now);  // re-anchored at this sample
            }
            WrenchSample s = item.wrench;
            s.hostNs = steadyNowNs();
            pushWrench(s);  // counted in pushedSamples()
            break;
        }
        case ReplayItem::Kind::Configuration: {
            ConfigurationSample c = item.configuration;
            c.hostNs = steadyNowNs();
            pushConfiguration(c);
            break;
        }
        case ReplayItem::Kind::Markers:
            m_player->markerFrame(item.markerFrame, m_frame);
            m_frame.hostNs = steadyNowNs();
            pushMarkers(m_frame);
            break;
    }
}

void ReplayDevice::run() {
    // Deadlines at 8 kHz are 125 us apart: the default 50 us timer slack would eat much of one.
    prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
    ReplayPlayer& p = *m_player;
    if (m_settings.autoplay) p.play(steadyNowNs());
    setState(DeviceState::Running);
    ReplayItem item;
    while (!stopRequested()) {
        applyCommands();
        std::int64_t now = steadyNowNs();
        int pushed = 0;
        while (pushed < kMaxItemsPerRound && p.takeDue(now, item)) {
            push(item);
            if (stopRequested()) return;
            ++pushed;
            if ((pushed & 63) == 0) now = steadyNowNs();
        }
        publishState();
        if (p.navigations() != m_signalledNavigations) {
            m_signalledNavigations = p.navigations();
            emit seeked(p.time());
        }
        if (p.playing() != m_signalledPlaying) {
            m_signalledPlaying = p.playing();
            emit playingChanged(m_signalledPlaying);
        }
        if (pushed == kMaxItemsPerRound) continue;  // more due: look at the mailbox, go on
        // Sleep until the next item is due, a command arrives or stop() is called.
        const std::int64_t due = p.nextDueNs();
        if (due == std::numeric_limits<std::int64_t>::min()) continue;
        std::unique_lock<std::mutex> lock(m_mailMutex);
        const auto ready = [this] { return m_mailCount > 0 || m_wakeForStop; };
        if (due == std::numeric_limits<std::int64_t>::max()) {
            m_mailWake.wait(lock, ready);
        } else {
            const std::chrono::steady_clock::time_point at{std::chrono::nanoseconds(due)};
            m_mailWake.wait_until(lock, at, ready);
        }
        m_wakeForStop = false;
    }
}

// ---------------------------------------------------------------------------------------------
// The factory

SettingsSchema ReplayFactory::settingsSchema() const {
    return replaySettingsSchema();
}

QStringList ReplayFactory::uriSchemes() const {
    return {QString::fromLatin1(kKind)};
}

Presence ReplayFactory::probe(const QJsonObject& settings) const {
    const ReplaySettings s = ReplaySettings::fromJson(settings);
    try {
        session::readSessionJson(s.session.toStdString());
    } catch (const std::exception&) {
        return Presence::No;
    }
    return Presence::Yes;
}

Device* ReplayFactory::create(const QJsonObject& settings, QObject* parent) const {
    return new ReplayDevice(ReplaySettings::fromJson(settings), parent);
}

}  // namespace ctr::devices
