#include "ctr/devices/grbl_drive_device.h"

#include <QEventLoop>
#include <QFileInfo>
#include <QSerialPort>
#include <QStringList>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string_view>
#include <vector>

#include "ctr/samples.h"

namespace ctr::devices {

namespace {

const char* kKind = "grbl";
constexpr std::string_view kAxisLetters = "XYZABC";
constexpr std::int64_t kWaitMs = 5;  // the longest the device thread blocks in one read
constexpr std::int64_t kReconnectPeriodNs = 100'000'000;
constexpr std::int64_t kResetAtLatestNs = 5'000'000'000;  // emergency stop: hold, then reset
constexpr std::int64_t kResetPollNs = 20'000'000;       // polls while the reset waits
constexpr int kShortReports = 3;

double valueOf(const Configuration& q, const Dof& dof) {
    const auto i = static_cast<std::size_t>(dof.tube - 1);
    return dof.isRotation() ? q.alpha[i] : q.beta[i];
}

double& valueOf(Configuration& q, const Dof& dof) {
    const auto i = static_cast<std::size_t>(dof.tube - 1);
    return dof.isRotation() ? q.alpha[i] : q.beta[i];
}

std::size_t axisIndex(char axis) {
    return kAxisLetters.find(axis);
}

QString q(std::string_view s) {
    return QString::fromUtf8(s.data(), static_cast<qsizetype>(s.size()));
}

std::string mapRule(const QString& text) {
    try {
        GrblAxisMap::parse(text.toStdString());
        return {};
    } catch (const GrblAxisMap::Error& e) {
        return e.reason();
    }
}

QueueCapacities queuesFor(const GrblDriveSettings& s) {
    QueueCapacities c;
    c.wrenches = 2;
    c.configurations = s.queueCapacity;
    c.markers = 2;
    return c;
}

MotionState motionOf(GrblState state) {
    switch (state) {
        case GrblState::Idle:
        case GrblState::Check:
            return MotionState::Idle;
        case GrblState::Run:
        case GrblState::Jog:
            return MotionState::Moving;
        case GrblState::Hold:
        case GrblState::Door:
            return MotionState::Holding;
        case GrblState::Home:
            return MotionState::Homing;
        case GrblState::Alarm:
        case GrblState::Sleep:
            return MotionState::Alarm;
    }
    return MotionState::Alarm;
}

}  // namespace

const SettingsSchema& grblSettingsSchema() {
    using S = SettingSpec;
    const GrblDriveSettings d;
    static const SettingsSchema schema(
        QString::fromLatin1(kKind),
        {S::text(QStringLiteral("serial_port"), d.serialPort,
                 QStringLiteral("the controller's serial port"))
             .inUri(UriPart::Path),
         S::integer(QStringLiteral("baud"), QStringLiteral("Bd"), 1200, 2000000, d.baud,
                    QStringLiteral("serial speed (8N1)")),
         S::text(QStringLiteral("map"), d.map,
                 QStringLiteral("axis map AXIS:DOF[:SCALE[:OFFSET]],... (SCALE: GRBL units per "
                                "degree or mm; OFFSET: MPos at 0)"))
             .checkedBy(mapRule),
         S::real(QStringLiteral("status_rate_hz"), QStringLiteral("Hz"), 1, 50, d.statusRateHz,
                 QStringLiteral("status polls per second (GRBL: 5-10)")),
         S::integer(QStringLiteral("tubes"), {}, 1, kGrblMaxTube, d.tubes,
                    QStringLiteral("tubes until the rig's robot gives their number")),
         S::real(QStringLiteral("max_speed_rad_s"), QStringLiteral("rad/s"), 1e-6, 100,
                 d.maxSpeedRadS,
                 QStringLiteral("rotation speed when the rig gives none (the rig may lower it)")),
         S::real(QStringLiteral("max_speed_m_s"), QStringLiteral("m/s"), 1e-7, 1, d.maxSpeedMS,
                 QStringLiteral("translation speed when the rig gives none (the rig may lower "
                                "it)")),
         S::real(QStringLiteral("reach_tolerance"), QStringLiteral("GRBL units"), 0.001, 100,
                 d.reachTolerance,
                 QStringLiteral("at the target within this (more than half a step)")),
         S::real(QStringLiteral("greeting_timeout_s"), QStringLiteral("s"), 0.05, 30,
                 d.greetingTimeoutS,
                 QStringLiteral("wait for GRBL's greeting, then reset it and wait again")),
         S::real(QStringLiteral("status_timeout_s"), QStringLiteral("s"), 0.1, 60, d.statusTimeoutS,
                 QStringLiteral("no status report this long: the link is lost, reconnect")),
         S::boolean(QStringLiteral("unlock_on_connect"), d.unlockOnConnect,
                    QStringLiteral("send $X after each greeting: unsafe without homing (GRBL "
                                   "does not know where the axes are)")),
         S::integer(QStringLiteral("queue_capacity"), QStringLiteral("samples"), 16, 65536,
                    static_cast<double>(d.queueCapacity),
                    QStringLiteral("configuration queue size"))});
    return schema;
}

GrblDriveSettings GrblDriveSettings::fromJson(const QJsonObject& json) {
    const QJsonObject j = grblSettingsSchema().validate(json);
    GrblDriveSettings s;
    s.serialPort = j.value(QStringLiteral("serial_port")).toString();
    s.baud = j.value(QStringLiteral("baud")).toInt();
    s.map = j.value(QStringLiteral("map")).toString();
    s.statusRateHz = j.value(QStringLiteral("status_rate_hz")).toDouble();
    s.tubes = j.value(QStringLiteral("tubes")).toInt();
    s.maxSpeedRadS = j.value(QStringLiteral("max_speed_rad_s")).toDouble();
    s.maxSpeedMS = j.value(QStringLiteral("max_speed_m_s")).toDouble();
    s.reachTolerance = j.value(QStringLiteral("reach_tolerance")).toDouble();
    s.greetingTimeoutS = j.value(QStringLiteral("greeting_timeout_s")).toDouble();
    s.statusTimeoutS = j.value(QStringLiteral("status_timeout_s")).toDouble();
    s.unlockOnConnect = j.value(QStringLiteral("unlock_on_connect")).toBool();
    s.queueCapacity =
        static_cast<std::size_t>(j.value(QStringLiteral("queue_capacity")).toInteger());
    if (s.serialPort.isEmpty())
        throw DeviceFactory::SettingsError(kKind, "serial_port", "empty: name the port");
    return s;
}

QJsonObject GrblDriveSettings::toJson() const {
    QJsonObject j;
    j.insert(QStringLiteral("serial_port"), serialPort);
    j.insert(QStringLiteral("baud"), baud);
    j.insert(QStringLiteral("map"), map);
    j.insert(QStringLiteral("status_rate_hz"), statusRateHz);
    j.insert(QStringLiteral("tubes"), tubes);
    j.insert(QStringLiteral("max_speed_rad_s"), maxSpeedRadS);
    j.insert(QStringLiteral("max_speed_m_s"), maxSpeedMS);
    j.insert(QStringLiteral("reach_tolerance"), reachTolerance);
    j.insert(QStringLiteral("greeting_timeout_s"), greetingTimeoutS);
    j.insert(QStringLiteral("status_timeout_s"), statusTimeoutS);
    j.insert(QStringLiteral("unlock_on_connect"), unlockOnConnect);
    j.insert(QStringLiteral("queue_capacity"), static_cast<qint64>(queueCapacity));
    return j;
}

GrblDriveDevice::GrblDriveDevice(const GrblDriveSettings& settings, QObject* parent)
    : MailboxDriveDevice(QStringLiteral("grbl"), settings.tubes, queuesFor(settings), parent),
      m_settings(GrblDriveSettings::fromJson(settings.toJson())),  // held to the schema
      m_map(GrblAxisMap::parse(m_settings.map.toStdString())) {}

GrblDriveDevice::~GrblDriveDevice() {
    stop();
}

QList<Dof> GrblDriveDevice::mappedDofs() const {
    const int tubes = tubeCount();
    QList<Dof> out;
    for (const GrblAxis& a : m_map.axes())
        if (a.dof.tube <= tubes) out.push_back(a.dof);
    std::sort(out.begin(), out.end(),
              [](const Dof& a, const Dof& b) { return a.order() < b.order(); });
    return out;
}

QString GrblDriveDevice::firmwareVersion() const {
    std::lock_guard<std::mutex> lock(m_versionMutex);
    return m_version;
}

bool GrblDriveDevice::open(QString& error) {
    const QFileInfo port(m_settings.serialPort);
    if (!port.exists()) {
        error = QStringLiteral(
                    "serial port %1 does not exist (is the controller plugged in, or "
                    "ctrsense-fake-grbl running?)")
                    .arg(m_settings.serialPort);
        return false;
    }
    if (!port.isReadable() || !port.isWritable()) {
        error = QStringLiteral(
                    "serial port %1 is not readable and writable by this user (the "
                    "dialout group?)")
                    .arg(m_settings.serialPort);
        return false;
    }
    for (const GrblAxis& a : m_map.axes()) {
        if (a.dof.tube > tubeCount()) {
            error = QStringLiteral("map: %1 names tube %2; the drive has %3 tubes")
                        .arg(QString::fromStdString(a.dof.name()))
                        .arg(a.dof.tube)
                        .arg(tubeCount());
            return false;
        }
    }
    if (m_firstStartNs == 0) m_firstStartNs = steadyNowNs();
    clearMailbox();
    return true;
}

// ---- the controlling thread ----------------------------------------------------------------

// ---- the device thread ---------------------------------------------------------------------

void GrblDriveDevice::run() {
    // QSerialPort's socket notifiers want an event dispatcher in their thread; a std::thread
    // has none until something asks (no event loop runs: the blocking API needs none).
    { QEventLoop dispatcher; }
    m_port = std::make_unique<QSerialPort>();
    // The state stays Running (start() set it) while the first link comes up: commands given
    // meanwhile wait in the mailbox until GRBL has greeted and sent its first status report.
    bool everUp = false;
    bool announced = false;  // the loss was reported
    while (!stopRequested()) {
        const LinkResult r = connectLink();
        if (r == LinkResult::Stopped) break;
        if (r == LinkResult::Down) {
            closeLink();
            if (!everUp) {  // never up in this start: the rig restarts it with back-off
                reportError(m_lostReason, DeviceState::Error);
                break;
            }
            if (!announced) {
                reportError(m_lostReason, DeviceState::Reconnecting);
                announced = true;
            }
            if (!sleepUnlessStopped(std::chrono::nanoseconds(kReconnectPeriodNs))) break;
            continue;
        }
        if (everUp) {
            ++m_reconnects;
            clearMailbox();  // nothing said while the link was down reaches the new one
        }
        everUp = true;
        announced = false;
        setState(DeviceState::Running);
        while (serve()) {
        }
        closeLink();
        if (stopRequested()) break;
        // The link is lost: no more actual configurations (the estimate goes stale); the base
        // class cancels the set-point on Reconnecting.
        m_motion = Motion{};
        if (motionState() != MotionState::Alarm) setMotionState(MotionState::Idle);
        reportError(m_lostReason, DeviceState::Reconnecting);
        announced = true;
    }
    closeLink();
    m_port.reset();
}

void GrblDriveDevice::closeLink() {
    if (m_port && m_port->isOpen()) m_port->close();
}

GrblDriveDevice::LinkResult GrblDriveDevice::connectLink() {
    const QString path = m_settings.serialPort;
    m_port->setPortName(path);
    if (!m_port->open(QIODevice::ReadWrite)) {
        m_lostReason =
            QStringLiteral("grbl: cannot open serial port %1: %2").arg(path, m_port->errorString());
        m_port->clearError();
        return LinkResult::Down;
    }
    if (!m_port->setBaudRate(m_settings.baud) || !m_port->setDataBits(QSerialPort::Data8) ||
        !m_port->setParity(QSerialPort::NoParity) || !m_port->setStopBits(QSerialPort::OneStop) ||
        !m_port->setFlowControl(QSerialPort::NoFlowControl)) {
        m_lostReason = QStringLiteral("grbl: cannot set %1 to %2 8N1: %3")
                           .arg(path)
                           .arg(m_settings.baud)
                           .arg(m_port->errorString());
        m_port->clearError();
        return LinkResult::Down;
    }
    // A fresh link: nothing in flight, the greeting first.
    m_window.reset();
    m_inFlight.clear();
    m_queue.clear();
    m_tracker.reset();
    m_lineLen = 0;
    m_lineOverlong = false;
    m_greeted = false;
    m_expectReset = false;
    m_needsReset = false;
    m_resetPending = false;
    m_unlockAfterGreeting = false;
    m_motion = Motion{};
    m_alarmReported = false;
    m_haveStatus = false;
    m_syncCommanded = true;
    if (!waitGreeting(m_settings.greetingTimeoutS)) {
        if (stopRequested()) return LinkResult::Stopped;
        if (!m_lostReason.isEmpty() && !m_port->isOpen()) return LinkResult::Down;
        m_expectReset = true;
        if (!writeRealtime(kGrblSoftReset) || !waitGreeting(m_settings.greetingTimeoutS)) {
            if (stopRequested()) return LinkResult::Stopped;
            m_lostReason = QStringLiteral(
                               "grbl: no GRBL greeting on %1 within %2 s, nor after a soft "
                               "reset (0x18): is a GRBL 1.1 controller there at %3 Bd?")
                               .arg(path)
                               .arg(m_settings.greetingTimeoutS)
                               .arg(m_settings.baud);
            return LinkResult::Down;
        }
    }
    const std::int64_t now = steadyNowNs();
    m_lastStatusNs = now;
    m_nextPollNs = now;
    return LinkResult::Up;
}

bool GrblDriveDevice::waitGreeting(double seconds) {
    const std::int64_t deadline = steadyNowNs() + static_cast<std::int64_t>(seconds * 1e9);
    m_greeted = false;
    while (!stopRequested() && steadyNowNs() < deadline) {
        if (!m_port->waitForReadyRead(static_cast<int>(kWaitMs))) {
            const QSerialPort::SerialPortError e = m_port->error();
            if (e != QSerialPort::NoError && e != QSerialPort::TimeoutError) {
                m_lostReason = QStringLiteral("grbl: %1: %2")
                                   .arg(m_settings.serialPort, m_port->errorString());
                m_port->close();
                return false;
            }
            m_port->clearError();
        }
        m_lostReason.clear();
        if (!readAvailable()) {
            m_port->close();
            return false;
        }
        if (m_greeted) return true;
    }
    return false;
}

bool GrblDriveDevice::serve() {
    if (stopRequested()) return false;
    std::int64_t now = steadyNowNs();
    if (m_haveStatus) takeMail(now);  // commands once GRBL's state is known
    if (m_resetPending && now >= m_resetDeadlineNs) {
        if (!writeRealtime(kGrblSoftReset)) return false;
        m_resetPending = false;
    }
    if (!pumpLines()) return false;
    if (now >= m_nextPollNs) {
        if (!writeRealtime(kGrblStatusQuery)) return false;
        const auto period = static_cast<std::int64_t>(
            m_resetPending ? kResetPollNs : std::llround(1e9 / m_settings.statusRateHz));
        m_nextPollNs += period;
        if (m_nextPollNs <= now) m_nextPollNs = now + period;
    }
    if (!m_port->waitForReadyRead(static_cast<int>(kWaitMs))) {
        const QSerialPort::SerialPortError e = m_port->error();
        if (e != QSerialPort::NoError && e != QSerialPort::TimeoutError) {
            m_lostReason = QStringLiteral("grbl: serial port %1 lost: %2")
                               .arg(m_settings.serialPort, m_port->errorString());
            return false;
        }
        m_port->clearError();
    }
    if (!readAvailable()) return false;
    now = steadyNowNs();
    if (m_greeted &&
        now - m_lastStatusNs > static_cast<std::int64_t>(m_settings.statusTimeoutS * 1e9)) {
        m_lostReason = QStringLiteral("grbl: no status report from %1 for %2 s: link lost")
                           .arg(m_settings.serialPort)
                           .arg(m_settings.statusTimeoutS);
        return false;
    }
    return true;
}

bool GrblDriveDevice::writeBytes(const char* data, std::int64_t n) {
    if (m_port->write(data, n) != n) {
        m_lostReason = QStringLiteral("grbl: cannot write to %1: %2")
                           .arg(m_settings.serialPort, m_port->errorString());
        return false;
    }
    m_port->flush();
    if (m_port->bytesToWrite() > 0) m_port->waitForBytesWritten(static_cast<int>(kWaitMs));
    const QSerialPort::SerialPortError e = m_port->error();
    if (e != QSerialPort::NoError && e != QSerialPort::TimeoutError) {
        m_lostReason = QStringLiteral("grbl: serial port %1 lost: %2")
                           .arg(m_settings.serialPort, m_port->errorString());
        return false;
    }
    return true;
}

bool GrblDriveDevice::readAvailable() {
    while (m_port->bytesAvailable() > 0) {
        const qint64 n = m_port->read(m_readBuf.data(), static_cast<qint64>(m_readBuf.size()));
        if (n < 0) {
            m_lostReason = QStringLiteral("grbl: cannot read %1: %2")
                               .arg(m_settings.serialPort, m_port->errorString());
            return false;
        }
        const std::int64_t hostNs = steadyNowNs();  // when these bytes arrived
        for (qint64 i = 0; i < n; ++i) {
            const char c = m_readBuf[static_cast<std::size_t>(i)];
            if (c == '\n') {
                if (!m_lineOverlong) handleLine({m_lineBuf.data(), m_lineLen}, hostNs);
                m_lineLen = 0;
                m_lineOverlong = false;
            } else if (m_lineLen < kGrblMaxLineBytes) {
                m_lineBuf[m_lineLen++] = c;
            } else {
                m_lineOverlong = true;
            }
        }
    }
    const QSerialPort::SerialPortError e = m_port->error();
    if (e != QSerialPort::NoError && e != QSerialPort::TimeoutError) {
        m_lostReason = QStringLiteral("grbl: serial port %1 lost: %2")
                           .arg(m_settings.serialPort, m_port->errorString());
        return false;
    }
    return true;
}

void GrblDriveDevice::takeMail(std::int64_t nowNs) {
    Command c;
    while (takeCommand(c)) apply(c, nowNs);
}

void GrblDriveDevice::queueLine(std::string text, LineKind kind, SetpointId id) {
    m_queue.push_back(Line{std::move(text), kind, id});
}

void GrblDriveDevice::dropQueuedMoves() {
    std::erase_if(m_queue, [](const Line& l) { return l.kind == LineKind::Move; });
}

bool GrblDriveDevice::pumpLines() {
    while (!m_queue.empty() && m_window.fits(m_queue.front().text.size())) {
        Line line = std::move(m_queue.front());
        m_queue.pop_front();
        std::array<char, kGrblMaxCommandBytes + 2> buf{};
        const std::size_t n = std::min(line.text.size(), kGrblMaxCommandBytes);
        std::copy_n(line.text.data(), n, buf.data());
        buf[n] = '\n';
        m_window.sent(n);
        m_maxInFlight.store(std::max(m_maxInFlight.load(), m_window.inFlight()));
        if (!writeBytes(buf.data(), static_cast<std::int64_t>(n + 1))) return false;
        m_inFlight.push_back(std::move(line));
    }
    return true;
}

std::string GrblDriveDevice::jogLine(const Configuration& target, GrblAxes& grblTarget) const {
    std::vector<GrblAxisTarget> targets;
    grblTarget = GrblAxes{};
    grblTarget.count = kGrblMaxAxes;
    // T = max_i |delta_i| / v_i: every axis arrives together, none faster than its limit.
    double seconds = 0, pathSq = 0, slowestFeed = 0;
    bool first = true;
    const std::optional<ConfigurationSample> actual = actualConfiguration();
    for (const GrblAxis& a : m_map.axes()) {
        if (a.dof.tube > target.tubeCount) continue;
        const double value = a.toGrbl(valueOf(target, a.dof));
        targets.push_back({a.axis, value});
        grblTarget.value[axisIndex(a.axis)] = value;
        double speed = a.dof.isRotation() ? m_settings.maxSpeedRadS : m_settings.maxSpeedMS;
        if (const std::optional<DofLimits> limits = limitsOf(a.dof))
            if (std::isfinite(limits->maxSpeed) && limits->maxSpeed > 0)
                speed = std::min(speed, limits->maxSpeed);
        const double feed = a.feedToGrbl(speed);  // units/min
        slowestFeed = first ? feed : std::min(slowestFeed, feed);
        first = false;
        if (actual && actual->q.tubeCount == target.tubeCount) {
            const double delta = value - a.toGrbl(valueOf(actual->q, a.dof));
            seconds = std::max(seconds, std::abs(delta) / (feed / 60.0));
            pathSq += delta * delta;
        }
    }
    double feed = slowestFeed;
    if (seconds > 0) feed = std::sqrt(pathSq) / seconds * 60.0;
    feed = std::max(feed, 0.001);  // the builders' resolution
    return grblJogCommand(targets, feed);
}

void GrblDriveDevice::apply(const Command& c, std::int64_t nowNs) {
    const auto unhold = [this] {
        // GRBL may sit in Hold:0 after a feed hold given at rest: a cycle start leaves it.
        if (m_motion.held || motionState() == MotionState::Holding) writeRealtime(kGrblCycleStart);
    };
    switch (c.kind) {
        case CommandKind::Move: {
            if (motionState() == MotionState::Alarm) {
                cancelSetpoint(c.id, QStringLiteral("drive in alarm"));
                return;
            }
            GrblAxes target;
            std::string line;
            try {
                line = jogLine(c.target, target);
            } catch (const GrblCommandError& e) {
                cancelSetpoint(c.id, QStringLiteral("grbl: cannot write the jog: %1")
                                         .arg(QString::fromUtf8(e.what())));
                return;
            }
            unhold();
            dropQueuedMoves();
            if (m_motion.kind == Motion::Kind::Move && !m_motion.held)
                writeRealtime(kGrblJogCancel);  // the jog in progress ends; the new one follows
            m_motion = Motion{};
            m_motion.id = c.id;
            m_motion.kind = Motion::Kind::Move;
            m_motion.target = target;
            m_motion.line = line;
            queueLine(std::move(line), LineKind::Move, c.id);
            setMotionState(MotionState::Moving);
            return;
        }
        case CommandKind::Home:
            unhold();
            dropQueuedMoves();
            if (m_motion.kind == Motion::Kind::Move && !m_motion.held)
                writeRealtime(kGrblJogCancel);
            m_motion = Motion{};
            m_motion.id = c.id;
            m_motion.kind = Motion::Kind::Home;
            queueLine(std::string(kGrblHomeCommand), LineKind::Home, c.id);
            setMotionState(MotionState::Homing);
            return;
        case CommandKind::Hold:
            writeRealtime(kGrblFeedHold);
            if (m_motion.kind == Motion::Kind::Move) {
                // GRBL ends the jog; resume() sends it again.
                m_motion.held = true;
                m_motion.acked = false;
                m_motion.shortReports = 0;
                dropQueuedMoves();
            }
            setMotionState(MotionState::Holding);
            return;
        case CommandKind::Resume:
            writeRealtime(kGrblCycleStart);
            if (m_motion.kind == Motion::Kind::Move && m_motion.held) {
                m_motion.held = false;
                queueLine(m_motion.line, LineKind::Move, m_motion.id);
                setMotionState(MotionState::Moving);
            }
            return;
        case CommandKind::Stop:
            unhold();
            dropQueuedMoves();
            writeRealtime(kGrblJogCancel);
            m_motion = Motion{};
            return;
        case CommandKind::Unlock:
            if (m_needsReset) {
                m_expectReset = true;
                m_unlockAfterGreeting = true;
                writeRealtime(kGrblSoftReset);
            } else {
                queueLine(std::string(kGrblUnlockCommand), LineKind::Unlock, 0);
            }
            return;
        case CommandKind::Reset:
            // After the feed hold: the reset once the axes are at rest (a report says so).
            m_expectReset = true;
            m_resetPending = true;
            m_resetDeadlineNs = nowNs + kResetAtLatestNs;
            m_nextPollNs = nowNs;
            m_motion = Motion{};
            return;
    }
}

void GrblDriveDevice::handleLine(std::string_view text, std::int64_t hostNs) {
    const GrblLine line = parseGrblLine(text);
    if (const auto* g = std::get_if<GrblGreeting>(&line)) {
        handleGreeting(g->version);
        return;
    }
    if (!m_greeted) return;  // what came before the greeting belongs to no command of ours
    if (std::holds_alternative<GrblOk>(line)) {
        handleAnswer(true, 0);
    } else if (const auto* e = std::get_if<GrblError>(&line)) {
        handleAnswer(false, e->code);
    } else if (const auto* a = std::get_if<GrblAlarm>(&line)) {
        m_alarmReported = true;
        m_motion = Motion{};
        // The message first, so that whoever learns of the alarm can read why (lastError()).
        reportError(QStringLiteral("grbl: ALARM:%1 (%2): home ($H) or unlock ($X)")
                        .arg(a->code)
                        .arg(q(grblAlarmMeaning(a->code))),
                    DeviceState::Running);
        setMotionState(MotionState::Alarm);
    } else if (const auto* s = std::get_if<GrblStatus>(&line)) {
        handleStatus(*s, hostNs);
    } else if (const auto* m = std::get_if<GrblMessage>(&line)) {
        if (m->text == "Reset to continue") m_needsReset = true;
    }
}

void GrblDriveDevice::handleAnswer(bool ok, int code) {
    if (m_inFlight.empty()) return;  // an answer to a line sent before a reset
    const Line line = std::move(m_inFlight.front());
    m_inFlight.pop_front();
    m_window.acknowledged();
    const bool current = line.id != 0 && line.id == m_motion.id;
    if (ok) {
        if (current) m_motion.acked = true;
        return;
    }
    const QString what = QStringLiteral("GRBL error:%1 (%2) for '%3'")
                             .arg(code)
                             .arg(q(grblErrorMeaning(code)), q(line.text));
    // A jog that a feed hold ended may be refused while GRBL holds: resume() sends it again.
    if (current && !(m_motion.held && line.kind == LineKind::Move)) {
        cancelSetpoint(line.id, what);
        m_motion = Motion{};
        if (motionState() != MotionState::Alarm) setMotionState(MotionState::Idle);
    }
    reportError(QStringLiteral("grbl: ") + what, DeviceState::Running);
}

void GrblDriveDevice::handleStatus(const GrblStatus& status, std::int64_t hostNs) {
    m_statusReports.fetch_add(1, std::memory_order_relaxed);
    m_lastStatusNs = hostNs;
    m_haveStatus = true;
    const GrblPositions pos = m_tracker.update(status);
    bool atTarget = true;
    if (pos.mpos) {
        ConfigurationSample s;
        s.sequence = m_sequence;
        s.t = static_cast<double>(hostNs - m_firstStartNs) * 1e-9;
        s.hostNs = hostNs;
        s.q = commandedConfiguration();  // DOFs it does not move keep their commanded value
        if (s.q.tubeCount != tubeCount()) s.q = Configuration::home(tubeCount());
        bool complete = true;
        for (const GrblAxis& a : m_map.axes()) {
            const std::size_t k = axisIndex(a.axis);
            if (static_cast<int>(k) >= pos.mpos->count) {
                complete = false;
                continue;
            }
            if (a.dof.tube > s.q.tubeCount) continue;
            const double grbl = pos.mpos->value[k];
            valueOf(s.q, a.dof) = a.toSi(grbl);
            if (std::abs(grbl - m_motion.target.value[k]) > m_settings.reachTolerance)
                atTarget = false;
        }
        if (!complete && !m_axesWarned) {
            m_axesWarned = true;
            reportError(QStringLiteral("grbl: the status report has %1 axes; the map (%2) names "
                                       "more: those DOFs are not reported")
                            .arg(pos.mpos->count)
                            .arg(m_settings.map),
                        DeviceState::Running);
        }
        ++m_sequence;
        reportActual(s);
        // GRBL knows where its axes are: a jog of a drive just connected (or reset) starts there,
        // not at the home configuration.
        if (m_syncCommanded && complete && m_motion.kind == Motion::Kind::None &&
            activeSetpoint() == 0) {
            setCommandedConfiguration(s.q);
            m_syncCommanded = false;
        }
    } else {
        atTarget = false;
    }

    if (status.state == GrblState::Alarm) {
        if (!m_alarmReported) {
            m_alarmReported = true;
            reportError(QStringLiteral("grbl: GRBL is in alarm (locked, e.g. after a reset with "
                                       "homing enabled): home ($H) or unlock ($X)"),
                        DeviceState::Running);
        }
        m_motion = Motion{};
    } else {
        m_alarmReported = false;
    }
    MotionState ms = motionOf(status.state);
    if (m_motion.held && ms != MotionState::Alarm) ms = MotionState::Holding;
    // A jog just queued: GRBL may report Idle once before the planner starts it.
    if (m_motion.kind == Motion::Kind::Move && !m_motion.acked && !m_motion.held &&
        ms == MotionState::Idle)
        ms = MotionState::Moving;
    if (m_motion.kind == Motion::Kind::Home && !m_motion.acked && ms == MotionState::Idle)
        ms = MotionState::Homing;
    setMotionState(ms);

    if (m_motion.kind == Motion::Kind::Move && m_motion.acked && !m_motion.held &&
        status.state == GrblState::Idle) {
        const SetpointId id = m_motion.id;
        if (atTarget) {
            m_motion = Motion{};
            reportReached(id);
        } else if (++m_motion.shortReports >= kShortReports) {
            m_motion = Motion{};
            cancelSetpoint(id, QStringLiteral("GRBL stopped short of the target (idle for %1 "
                                              "reports)")
                                   .arg(kShortReports));
        }
    } else if (m_motion.kind == Motion::Kind::Home && m_motion.acked &&
               status.state == GrblState::Idle) {
        const SetpointId id = m_motion.id;
        m_motion = Motion{};
        reportReached(id);
    }

    if (m_resetPending && (status.state == GrblState::Idle || status.state == GrblState::Alarm ||
                           (status.state == GrblState::Hold && status.subState == 0))) {
        m_resetPending = false;
        writeRealtime(kGrblSoftReset);
    }
}

void GrblDriveDevice::handleGreeting(const std::string& version) {
    {
        std::lock_guard<std::mutex> lock(m_versionMutex);
        m_version = QString::fromStdString(version);
    }
    if (m_greeted && !m_expectReset) {
        const SetpointId id = activeSetpoint();
        cancelSetpoint(id, QStringLiteral("GRBL reset"));
        reportError(QStringLiteral("grbl: GRBL reset (greeting 'Grbl %1' unasked on %2): the "
                                   "set-point is cancelled, the position comes again from the "
                                   "next status report")
                        .arg(QString::fromStdString(version), m_settings.serialPort),
                    DeviceState::Running);
    }
    resync();
    m_greeted = true;
    m_expectReset = false;
    m_resetPending = false;
    m_needsReset = false;
    if (m_unlockAfterGreeting || m_settings.unlockOnConnect)
        queueLine(std::string(kGrblUnlockCommand), LineKind::Unlock, 0);
    m_unlockAfterGreeting = false;
    m_nextPollNs = steadyNowNs();
}

void GrblDriveDevice::resync() {
    // GRBL emptied its buffers: nothing is in flight, queued lines belong to the old session.
    m_window.reset();
    m_inFlight.clear();
    m_queue.clear();
    m_tracker.reset();
    m_motion = Motion{};
    m_alarmReported = false;
    m_syncCommanded = true;
}

// ---- the factory ---------------------------------------------------------------------------

SettingsSchema GrblDriveFactory::settingsSchema() const {
    return grblSettingsSchema();
}

QStringList GrblDriveFactory::uriSchemes() const {
    return {QStringLiteral("grbl")};
}

Presence GrblDriveFactory::probe(const QJsonObject& settings) const {
    const GrblDriveSettings s = GrblDriveSettings::fromJson(settings);
    // Not opened: opening an Arduino's port resets the board (DTR), which would stop a drive
    // another program is using. Present when the device file is there for us to use.
    const QFileInfo port(s.serialPort);
    return port.exists() && port.isReadable() && port.isWritable() ? Presence::Yes : Presence::No;
}

Device* GrblDriveFactory::create(const QJsonObject& settings, QObject* parent) const {
    const GrblDriveSettings s = GrblDriveSettings::fromJson(settings);
    try {
        return new GrblDriveDevice(s, parent);
    } catch (const GrblAxisMap::Error& e) {
        throw SettingsError(kKind, "map", e.reason());
    }
}

}  // namespace ctr::devices
