#include "ctr/devices/fake_grbl.h"

#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace ctr::test {

namespace {

constexpr std::size_t kRxBytes = 128;
constexpr std::size_t kPlannerBlocks = 16;
constexpr char kAxes[] = "XYZABC";
const char* const kGreeting = "\r\nGrbl 1.1h ['$' for help]\r\n";

std::int64_t nowNs() {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

std::string fixed3(double v) {
    char buf[48];
    std::snprintf(buf, sizeof buf, "%.3f", v);
    return buf;
}

// Words of a g-code line: letter, number. False for a malformed line.
struct Word {
    char letter;
    double value;
};
bool words(const std::string& line, std::vector<Word>& out) {
    out.clear();
    std::size_t i = 0;
    while (i < line.size()) {
        const char c = static_cast<char>(std::toupper(static_cast<unsigned char>(line[i])));
        if (c == ' ') {
            ++i;
            continue;
        }
        if (c < 'A' || c > 'Z') return false;
        ++i;
        const char* begin = line.c_str() + i;
        char* end = nullptr;
        const double v = std::strtod(begin, &end);
        if (end == begin) return false;
        i += static_cast<std::size_t>(end - begin);
        out.push_back({c, v});
    }
    return true;
}

int axisOf(char letter, int axes) {
    for (int k = 0; k < axes; ++k)
        if (kAxes[k] == letter) return k;
    return -1;
}

}  // namespace

FakeGrbl::FakeGrbl(FakeGrblOptions options) : m_opt(std::move(options)) {
    m_opt.axes = std::clamp(m_opt.axes, 3, 6);
    m_pos = m_opt.startPosition;
    m_state = m_opt.homingLock ? State::Alarm : State::Idle;
}

FakeGrbl::~FakeGrbl() {
    stop();
}

bool FakeGrbl::openPty(std::string* error) {
    termios tio{};
    cfmakeraw(&tio);
    char name[256] = {};
    int master = -1, slave = -1;
    if (::openpty(&master, &slave, name, &tio, nullptr) != 0) {
        if (error) *error = std::string("openpty: ") + std::strerror(errno);
        return false;
    }
    ::fcntl(master, F_SETFL, ::fcntl(master, F_GETFL) | O_NONBLOCK);
    ::fcntl(master, F_SETFD, FD_CLOEXEC);
    ::fcntl(slave, F_SETFD, FD_CLOEXEC);
    m_master = master;
    m_slave = slave;  // kept open: the master never sees a hang-up while the plugin reconnects
    m_slavePath = name;
    if (!m_link.empty()) {
        ::unlink(m_link.c_str());
        if (::symlink(m_slavePath.c_str(), m_link.c_str()) != 0) {
            if (error) *error = "symlink " + m_link + ": " + std::strerror(errno);
            closePty();
            return false;
        }
    }
    return true;
}

void FakeGrbl::closePty() {
    if (m_master >= 0) ::close(m_master);
    if (m_slave >= 0) ::close(m_slave);
    m_master = m_slave = -1;
    if (!m_link.empty()) ::unlink(m_link.c_str());
}

bool FakeGrbl::start(const std::string& link, std::string* error) {
    std::lock_guard<std::mutex> lock(m_mutex);
    if (m_thread.joinable()) return true;
    m_link = link;
    if (::pipe2(m_wake, O_CLOEXEC | O_NONBLOCK) != 0) {
        if (error) *error = std::string("pipe: ") + std::strerror(errno);
        return false;
    }
    if (!openPty(error)) return false;
    if (m_opt.greetOnStart) {
        writeText(kGreeting);
        if (m_state == State::Alarm) writeText("[MSG:'$H'|'$X' to unlock]\r\n");
    }
    m_stop = false;
    m_thread = std::thread([this] { loop(); });
    return true;
}

void FakeGrbl::stop() {
    if (m_thread.joinable()) {
        m_stop = true;
        const char c = 1;
        [[maybe_unused]] const auto n = ::write(m_wake[1], &c, 1);
        m_thread.join();
    }
    std::lock_guard<std::mutex> lock(m_mutex);
    closePty();
    for (int& fd : m_wake) {
        if (fd >= 0) ::close(fd);
        fd = -1;
    }
}

std::string FakeGrbl::slavePath() const {
    std::lock_guard<std::mutex> lock(m_mutex);
    return m_slavePath;
}

std::string FakeGrbl::path() const {
    std::lock_guard<std::mutex> lock(m_mutex);
    return m_link.empty() ? m_slavePath : m_link;
}

void FakeGrbl::injectAlarm(int code) {
    m_alarmRequest = code;
}

void FakeGrbl::failNextLines(int code, int n) {
    std::lock_guard<std::mutex> lock(m_mutex);
    m_failCode = code;
    m_failCount = n;
}

void FakeGrbl::resetNow() {
    m_resetRequest = true;
}

void FakeGrbl::vanish() {
    std::lock_guard<std::mutex> lock(m_mutex);
    closePty();
}

bool FakeGrbl::comeBack() {
    std::lock_guard<std::mutex> lock(m_mutex);
    if (m_master >= 0) return true;
    if (!openPty(nullptr)) return false;
    // A board that was powered off: it boots.
    m_rx.clear();
    m_partial.clear();
    m_planner.clear();
    m_state = m_opt.homingLock ? State::Alarm : State::Idle;
    m_reports = 0;
    writeText(kGreeting);
    if (m_state == State::Alarm) writeText("[MSG:'$H'|'$X' to unlock]\r\n");
    const char c = 1;
    [[maybe_unused]] const auto n = ::write(m_wake[1], &c, 1);
    return true;
}

void FakeGrbl::setStatusFields(std::vector<std::string> fields) {
    std::lock_guard<std::mutex> lock(m_mutex);
    m_opt.statusFields = std::move(fields);
}

std::vector<std::string> FakeGrbl::lines() const {
    std::lock_guard<std::mutex> lock(m_mutex);
    return m_lines;
}

std::string FakeGrbl::realtimeBytes() const {
    std::lock_guard<std::mutex> lock(m_mutex);
    return m_realtime;
}

std::vector<FakeGrbl::StatusWrite> FakeGrbl::statusWrites() const {
    std::lock_guard<std::mutex> lock(m_mutex);
    return m_statusWrites;
}

std::array<double, 6> FakeGrbl::position() const {
    std::lock_guard<std::mutex> lock(m_mutex);
    return positionAt(nowNs());
}

std::string FakeGrbl::stateName() const {
    std::lock_guard<std::mutex> lock(m_mutex);
    return stateText(nowNs());
}

void FakeGrbl::writeText(const std::string& text) {
    if (m_master < 0) return;
    std::size_t done = 0;
    while (done < text.size()) {
        const ssize_t n = ::write(m_master, text.data() + done, text.size() - done);
        if (n <= 0) return;  // the buffer is full (nobody reads): dropped, as a UART would
        done += static_cast<std::size_t>(n);
    }
}

void FakeGrbl::loop() {
    std::array<char, 512> buf{};
    while (!m_stop) {
        int master;
        {
            std::lock_guard<std::mutex> lock(m_mutex);
            master = m_master;
        }
        pollfd fds[2] = {{m_wake[0], POLLIN, 0}, {master, POLLIN, 0}};
        ::poll(fds, master >= 0 ? 2 : 1, 1);
        if (fds[0].revents & POLLIN) {
            char sink[16];
            while (::read(m_wake[0], sink, sizeof sink) > 0) {
            }
        }
        std::lock_guard<std::mutex> lock(m_mutex);
        const std::int64_t now = nowNs();
        if (m_master >= 0 && m_master == master && (fds[1].revents & POLLIN)) {
            const ssize_t n = ::read(m_master, buf.data(), buf.size());
            for (ssize_t i = 0; i < n; ++i) onByte(buf[static_cast<std::size_t>(i)], now);
        }
        if (const int code = m_alarmRequest.exchange(0)) alarm(code, now);
        if (m_resetRequest.exchange(false)) reset(now);
        advance(now);
        processLines(now);
    }
}

void FakeGrbl::onByte(char c, std::int64_t now) {
    switch (c) {
        case '?':
            ++m_queries;
            status(now);
            return;
        case '!':
            m_realtime += c;
            if (m_state == State::Run) {
                m_pos = positionAt(now);
                if (!m_planner.empty()) {
                    m_planner.front().from = m_pos;
                    m_planner.front().startNs = -1;
                }
                m_state = State::Hold;
                m_holdSub = 1;
                m_holdEndNs = now + m_opt.holdNs;
            } else if (m_state == State::Jog) {
                // GRBL cancels a jog on a feed hold: it decelerates, then Idle.
                m_pos = positionAt(now);
                m_planner.clear();
                m_jogCancelAtHoldEnd = true;
                m_holdEndNs = now + m_opt.holdNs;
            } else if (m_state == State::Idle) {
                m_state = State::Hold;
                m_holdSub = 0;
            }
            return;
        case '~':
            m_realtime += c;
            if (m_state == State::Hold && m_holdSub == 0)
                m_state = m_planner.empty() ? State::Idle : State::Run;
            return;
        case '\x18':
            m_realtime += c;
            reset(now);
            return;
        default:
            break;
    }
    if (static_cast<unsigned char>(c) == 0x85) {
        m_realtime += c;
        if (m_state == State::Jog) {
            m_pos = positionAt(now);
            m_planner.clear();
            m_jogCancelAtHoldEnd = false;
            m_state = State::Idle;
        }
        return;
    }
    if (static_cast<unsigned char>(c) >= 0x80) {
        m_realtime += c;  // other real-time bytes (overrides): ignored
        return;
    }
    if (m_rx.size() >= kRxBytes) {
        ++m_overruns;
        return;
    }
    m_rx.push_back(c);
    m_maxRx = std::max(m_maxRx.load(), m_rx.size());
}

void FakeGrbl::processLines(std::int64_t now) {
    while (m_master >= 0 && now >= m_nextLineNs && m_state != State::Home) {
        const auto nl = std::find(m_rx.begin(), m_rx.end(), '\n');
        if (nl == m_rx.end()) return;
        std::string line(m_rx.begin(), nl);
        const bool motion = !line.empty() && (line[0] == 'G' || line.rfind("$J=", 0) == 0);
        if (motion && m_planner.size() >= kPlannerBlocks) return;  // GRBL waits for room
        m_rx.erase(m_rx.begin(), nl + 1);
        if (!line.empty() && line.back() == '\r') line.pop_back();
        m_lines.push_back(line);
        const std::string answer = execute(line, now);
        if (!answer.empty()) writeText(answer + "\r\n");
        m_nextLineNs = now + m_opt.lineDelayNs;
        if (m_opt.lineDelayNs > 0) return;
    }
}

std::string FakeGrbl::execute(const std::string& line, std::int64_t now) {
    if (m_failCount > 0) {
        --m_failCount;
        return "error:" + std::to_string(m_failCode);
    }
    if (line.empty()) return "ok";
    if (m_needsReset) return "error:9";
    if (line == "$X") {
        if (m_state == State::Alarm) {
            m_state = State::Idle;
            return "[MSG:Caution: Unlocked]\r\nok";
        }
        return "ok";
    }
    if (line == "$H") {
        if (!m_opt.homingEnabled) return "error:5";
        m_pos = positionAt(now);
        m_planner.clear();
        m_state = State::Home;
        m_homeEndNs = now + m_opt.homingNs;
        return {};  // ok when the cycle is done
    }
    if (line.rfind("$J=", 0) == 0) return jog(line.substr(3), now);
    if (line == "$$") return "$0=10\r\n$10=1\r\n$20=0\r\n$22=1\r\n$110=500.000\r\nok";
    if (line == "$I") return "[VER:1.1h.20190830:]\r\n[OPT:V,15,128]\r\nok";
    if (line[0] == '$') {
        if (line.size() > 1 && std::isdigit(static_cast<unsigned char>(line[1])) &&
            line.find('=') != std::string::npos)
            return "ok";
        return "error:2";  // as GRBL 1.1h: `$Q` is read as a setting number that is not one
    }
    return gcode(line, now);
}

std::string FakeGrbl::jog(const std::string& body, std::int64_t now) {
    if (m_state != State::Idle && m_state != State::Jog) return "error:8";
    std::vector<Word> ws;
    if (!words(body, ws)) return "error:1";
    bool absolute = m_absolute;
    double feed = -1;
    std::array<double, 6> to = m_planner.empty() ? positionAt(now) : m_planner.back().to;
    const std::array<double, 6> start = to;
    for (const Word& w : ws) {
        if (w.letter == 'G') {
            if (w.value == 90)
                absolute = true;
            else if (w.value == 91)
                absolute = false;
            else if (w.value == 21 || w.value == 53) {
            } else
                return "error:20";
        } else if (w.letter == 'F') {
            feed = w.value;
        } else {
            const int k = axisOf(w.letter, m_opt.axes);
            if (k < 0) return "error:20";
            const auto i = static_cast<std::size_t>(k);
            to[i] = absolute ? w.value : start[i] + w.value;
        }
    }
    if (feed <= 0) return "error:22";
    if (m_opt.softLimits)
        for (int k = 0; k < m_opt.axes; ++k) {
            const auto i = static_cast<std::size_t>(k);
            if (to[i] < m_opt.softMin[i] || to[i] > m_opt.softMax[i]) return "error:15";
        }
    Block b;
    b.from = start;
    b.to = to;
    b.perMin = feed;
    b.jog = true;
    m_planner.push_back(b);
    if (m_state == State::Idle) m_state = State::Jog;
    return "ok";
}

std::string FakeGrbl::gcode(const std::string& line, std::int64_t now) {
    std::vector<Word> ws;
    if (!words(line, ws)) return "error:2";  // a letter without its number (`FOO`), as GRBL
    if (m_state == State::Alarm) return "error:9";
    int motion = -1;
    bool absolute = m_absolute;
    std::array<double, 6> to = m_planner.empty() ? positionAt(now) : m_planner.back().to;
    const std::array<double, 6> start = to;
    bool axisWords = false;
    for (const Word& w : ws) {
        if (w.letter == 'G') {
            if (w.value == 0 || w.value == 1)
                motion = static_cast<int>(w.value);
            else if (w.value == 90)
                absolute = true;
            else if (w.value == 91)
                absolute = false;
            else if (w.value == 21) {
            } else
                return "error:20";
        } else if (w.letter == 'F') {
            m_feed = w.value;
        } else {
            const int k = axisOf(w.letter, m_opt.axes);
            if (k < 0) return "error:20";
            const auto i = static_cast<std::size_t>(k);
            to[i] = absolute ? w.value : start[i] + w.value;
            axisWords = true;
        }
    }
    m_absolute = absolute;
    if (!axisWords) return "ok";
    if (motion < 0) motion = 0;
    if (motion == 1 && m_feed <= 0) return "error:22";
    Block b;
    b.from = start;
    b.to = to;
    b.perMin = motion == 0 ? m_opt.rapidPerMin : m_feed;
    m_planner.push_back(b);
    if (m_state == State::Idle) m_state = State::Run;
    return "ok";
}

std::array<double, 6> FakeGrbl::positionAt(std::int64_t now) const {
    if ((m_state != State::Run && m_state != State::Jog) || m_planner.empty() ||
        m_planner.front().startNs < 0)
        return m_pos;
    const Block& b = m_planner.front();
    double d2 = 0;
    for (std::size_t i = 0; i < 6; ++i) d2 += (b.to[i] - b.from[i]) * (b.to[i] - b.from[i]);
    const double seconds = std::sqrt(d2) / (b.perMin / 60.0);
    const double elapsed = static_cast<double>(now - b.startNs) * 1e-9;
    const double f = seconds <= 0 ? 1.0 : std::min(1.0, elapsed / seconds);
    std::array<double, 6> p{};
    for (std::size_t i = 0; i < 6; ++i) p[i] = b.from[i] + (b.to[i] - b.from[i]) * f;
    return p;
}

void FakeGrbl::advance(std::int64_t now) {
    if (m_state == State::Home && now >= m_homeEndNs) {
        m_pos = m_opt.homePosition;
        m_state = State::Idle;
        writeText("ok\r\n");
    }
    if (m_state == State::Hold && m_holdSub == 1 && now >= m_holdEndNs) m_holdSub = 0;
    if (m_state == State::Jog && m_jogCancelAtHoldEnd) {
        if (now >= m_holdEndNs) {
            m_jogCancelAtHoldEnd = false;
            m_state = State::Idle;
        }
        return;
    }
    while ((m_state == State::Run || m_state == State::Jog) && !m_planner.empty()) {
        Block& b = m_planner.front();
        if (b.startNs < 0) {
            b.startNs = now;
            b.from = m_pos;
        }
        double d2 = 0;
        for (std::size_t i = 0; i < 6; ++i) d2 += (b.to[i] - b.from[i]) * (b.to[i] - b.from[i]);
        const auto durNs = static_cast<std::int64_t>(std::sqrt(d2) / (b.perMin / 60.0) * 1e9);
        if (now - b.startNs < durNs) return;
        m_pos = b.to;
        const std::int64_t next = b.startNs + durNs;
        m_planner.pop_front();
        if (!m_planner.empty()) {
            m_planner.front().startNs = next;
            m_planner.front().from = m_pos;
        }
    }
    if ((m_state == State::Run || m_state == State::Jog) && m_planner.empty())
        m_state = State::Idle;
}

void FakeGrbl::stopMotionAt(std::int64_t now) {
    m_pos = positionAt(now);
    m_planner.clear();
    m_jogCancelAtHoldEnd = false;
}

std::string FakeGrbl::stateText(std::int64_t now) const {
    static_cast<void>(now);
    switch (m_state) {
        case State::Idle:
            return "Idle";
        case State::Run:
            return "Run";
        case State::Jog:
            return "Jog";
        case State::Hold:
            return m_holdSub == 0 ? "Hold:0" : "Hold:1";
        case State::Alarm:
            return "Alarm";
        case State::Home:
            return "Home";
    }
    return "Idle";
}

void FakeGrbl::status(std::int64_t now) {
    const std::array<double, 6> mpos = positionAt(now);
    const auto axes = [&](const std::array<double, 6>& v, bool minusWco) {
        std::string s;
        for (int k = 0; k < m_opt.axes; ++k) {
            const auto i = static_cast<std::size_t>(k);
            if (k) s += ',';
            s += fixed3(minusWco ? v[i] - m_opt.wco[i] : v[i]);
        }
        return s;
    };
    const bool moving = (m_state == State::Run || m_state == State::Jog) && !m_planner.empty();
    const double feed = moving ? m_planner.front().perMin : 0.0;
    std::string s = "<" + stateText(now);
    for (const std::string& f : m_opt.statusFields) {
        if (f == "MPos")
            s += "|MPos:" + axes(mpos, false);
        else if (f == "WPos")
            s += "|WPos:" + axes(mpos, true);
        else if (f == "WCO") {
            if (m_opt.wcoEvery <= 1 || m_reports % m_opt.wcoEvery == 0)
                s += "|WCO:" + axes(m_opt.wco, false);
        } else if (f == "FS")
            s += "|FS:" + std::to_string(static_cast<long>(feed)) + ",0";
        else if (f == "F")
            s += "|F:" + std::to_string(static_cast<long>(feed));
        else if (f == "Bf")
            s += "|Bf:" +
                 std::to_string(kPlannerBlocks - 1 - std::min<std::size_t>(m_planner.size(), 15)) +
                 "," + std::to_string(kRxBytes - m_rx.size());
        else if (f == "Ln")
            s += "|Ln:0";
        else if (f == "Ov")
            s += "|Ov:100,100,100";
        else if (f == "Pn")
            s += "|Pn:P";
    }
    s += ">\r\n";
    ++m_reports;
    StatusWrite w;
    w.ns = nowNs();
    for (std::size_t i = 0; i < 6; ++i) w.mpos[i] = std::strtod(fixed3(mpos[i]).c_str(), nullptr);
    w.state = stateText(now);
    if (m_statusWrites.size() < 100000) m_statusWrites.push_back(w);
    writeText(s);
}

void FakeGrbl::reset(std::int64_t now) {
    const bool moving = m_state == State::Run || m_state == State::Jog || m_state == State::Home ||
                        (m_state == State::Hold && m_holdSub == 1);
    stopMotionAt(now);
    m_rx.clear();
    m_failCount = 0;
    m_needsReset = false;
    m_reports = 0;
    if (moving) {
        writeText("ALARM:3\r\n");
        m_state = State::Alarm;
    } else if (m_state != State::Alarm) {
        m_state = State::Idle;
    }
    writeText(kGreeting);
    if (m_state == State::Alarm) writeText("[MSG:'$H'|'$X' to unlock]\r\n");
}

void FakeGrbl::alarm(int code, std::int64_t now) {
    stopMotionAt(now);
    m_state = State::Alarm;
    writeText("ALARM:" + std::to_string(code) + "\r\n");
    if (code == 1 || code == 2 || code == 10) {
        m_needsReset = true;
        writeText("[MSG:Reset to continue]\r\n");
    }
}

}  // namespace ctr::test
