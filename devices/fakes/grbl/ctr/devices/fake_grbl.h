#pragma once
/// A GRBL 1.1h emulator on a pseudo-terminal (openpty, raw mode): the other end of the GRBL drive
/// plugin in the tests and in `ctrsense-fake-grbl` (devices/fakes/grbl/fake_grbl_main.cpp). Its
/// own thread serves the master side; the plugin opens slavePath() (or the symlink given to
/// start()). Plain C++ and POSIX, no Qt.
///
/// What it does, as GRBL 1.1h does (deviations are simplifications, listed):
/// - Greeting `Grbl 1.1h ['$' for help]` at start (greetOnStart), after a reset and when it
///   comes back; `[MSG:'$H'|'$X' to unlock]` when it boots locked (homingLock).
/// - A 128-byte receive buffer: bytes that are not real-time wait there until their line is
///   processed (one line per lineDelayNs; a jog waits while the 16-block planner is full). A
///   byte that does not fit is dropped and counted (overruns(); GRBL drops it silently);
///   maxRxBytes() is the most ever waiting.
/// - Lines: `ok` or `error:N`. `$X` (unlock), `$H` (homing: state Home for homingNs, then the
///   home position; the ok when done; error:5 when homing is disabled), `$J=` jogs (G90/G91,
///   G20/G21 refused: error:20, F required: error:22, only in Idle or Jog: error:8, soft limits:
///   error:15), G0/G1 with G90/G91 (error:9 in alarm), `$$` and `$I` and `$N=v`: ok; a letter
///   without a number (`FOO`) or another `$` command: error:2 (as GRBL 1.1h); other words:
///   error:20. failNextLines(code, n) answers the next n lines with error:code.
/// - Motion: blocks at constant speed (feed F units/min along the path; G0 at rapidPerMin), no
///   acceleration. Feed hold `!`: Run -> Hold:1 for holdNs, then Hold:0 (the position stops at
///   once); a jog is cancelled instead (Idle after holdNs), as GRBL does; at rest -> Hold:0.
///   `~` resumes from Hold:0 (Idle when nothing is left). 0x85 cancels a jog at once.
///   0x18: while moving (Run, Jog, Home, Hold:1) `ALARM:3` and the position kept as it is (GRBL:
///   lost); then the greeting; Alarm after ALARM:3, else Idle.
/// - Status `<State|fields>` on `?`: fields in `statusFields` order, any of MPos, WPos, WCO, FS,
///   F, Bf, Ln, Ov, Pn; WCO only in every wcoEvery-th report (and the first) like GRBL's refresh
///   counter; statusWrites() records when each report was written and its MPos.
/// - Faults: injectAlarm(code) (motion stops, `ALARM:N`, state Alarm; 1, 2 and 10 also
///   `[MSG:Reset to continue]` and refuse $X until a reset), resetNow() (its reset button: a
///   greeting mid-run), vanish() (closes the master: the slave's reader gets an error, the
///   symlink is removed) and comeBack() (a new pseudo-terminal, the symlink moved to it, the
///   greeting).

#include <array>
#include <atomic>
#include <cstdint>
#include <deque>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace ctr::test {

struct FakeGrblOptions {
    int axes = 3;  ///< 3..6 (X Y Z A B C)
    std::vector<std::string> statusFields = {"MPos", "FS"};
    std::array<double, 6> wco{};  ///< work offset: WPos = MPos - WCO
    int wcoEvery = 10;            ///< WCO in every n-th report (and the first)
    bool greetOnStart = true;
    bool homingEnabled = true;  ///< $22: $H works (else error:5)
    bool homingLock = false;    ///< boots in Alarm (homing required)
    std::int64_t homingNs = 200'000'000;
    std::array<double, 6> homePosition{};   ///< MPos after homing
    std::array<double, 6> startPosition{};  ///< MPos at start
    std::int64_t lineDelayNs = 0;           ///< time to process one line
    std::int64_t holdNs = 50'000'000;       ///< deceleration of a feed hold
    double rapidPerMin = 6000;              ///< G0 speed, units/min
    bool softLimits = false;                ///< $20: jogs beyond min..max: error:15
    std::array<double, 6> softMin{}, softMax{};
};

class FakeGrbl {
public:
    struct StatusWrite {
        std::int64_t ns = 0;           ///< steady clock just before the write
        std::array<double, 6> mpos{};  ///< as written (3 decimals)
        std::string state;
    };

    explicit FakeGrbl(FakeGrblOptions options = {});
    ~FakeGrbl();
    FakeGrbl(const FakeGrbl&) = delete;
    FakeGrbl& operator=(const FakeGrbl&) = delete;

    /// Opens the pseudo-terminal (and a symlink at `link` to its slave, replacing one that is
    /// there) and starts the thread. False with `error` set when it cannot.
    bool start(const std::string& link = {}, std::string* error = nullptr);
    void stop();
    /// The slave's path (/dev/pts/N) now; the symlink's path when one was given.
    std::string slavePath() const;
    std::string path() const;

    // Faults and buttons (any thread; acted on by the fake's thread within ~1 ms).
    void injectAlarm(int code);
    void failNextLines(int code, int n = 1);
    void resetNow();
    void vanish();
    bool comeBack();
    void setStatusFields(std::vector<std::string> fields);

    // What it saw (any thread).
    std::size_t maxRxBytes() const { return m_maxRx.load(); }
    std::int64_t overruns() const { return m_overruns.load(); }
    std::vector<std::string> lines() const;  ///< every line received, in order
    std::string realtimeBytes() const;       ///< every real-time byte but '?', in order
    std::int64_t statusQueries() const { return m_queries.load(); }
    std::vector<StatusWrite> statusWrites() const;
    std::array<double, 6> position() const;  ///< MPos now
    std::string stateName() const;           ///< "Idle", "Jog", "Hold:0", ...

private:
    struct Block {
        std::array<double, 6> from{}, to{};
        double perMin = 0;
        bool jog = false;
        std::int64_t startNs = -1;  // -1: not started
    };
    enum class State { Idle, Run, Jog, Hold, Alarm, Home };

    void loop();
    bool openPty(std::string* error);
    void closePty();
    void writeText(const std::string& text);
    void onByte(char c, std::int64_t now);
    void processLines(std::int64_t now);
    std::string execute(const std::string& line, std::int64_t now);
    std::string jog(const std::string& body, std::int64_t now);
    std::string gcode(const std::string& line, std::int64_t now);
    void advance(std::int64_t now);
    std::array<double, 6> positionAt(std::int64_t now) const;
    void stopMotionAt(std::int64_t now);
    void status(std::int64_t now);
    void reset(std::int64_t now);
    void alarm(int code, std::int64_t now);
    std::string stateText(std::int64_t now) const;

    FakeGrblOptions m_opt;
    std::string m_link;
    mutable std::mutex m_mutex;  // everything below, between the thread and the callers
    int m_master = -1, m_slave = -1;
    std::string m_slavePath;
    std::thread m_thread;
    std::atomic<bool> m_stop{false};
    int m_wake[2] = {-1, -1};

    std::deque<char> m_rx;
    std::array<double, 6> m_pos{};  // where the axes are when no block runs
    std::deque<Block> m_planner;
    State m_state = State::Idle;
    int m_holdSub = 0;
    std::int64_t m_holdEndNs = 0;
    bool m_jogCancelAtHoldEnd = false;
    std::int64_t m_homeEndNs = 0;
    bool m_needsReset = false;
    std::int64_t m_nextLineNs = 0;
    int m_reports = 0;
    bool m_absolute = true;
    double m_feed = 0;
    int m_failCode = 0, m_failCount = 0;
    std::vector<std::string> m_lines;
    std::string m_realtime;
    std::vector<StatusWrite> m_statusWrites;
    std::string m_partial;  // the line being received (for m_lines)

    std::atomic<std::size_t> m_maxRx{0};
    std::atomic<std::int64_t> m_overruns{0};
    std::atomic<std::int64_t> m_queries{0};
    // Requests from other threads.
    std::atomic<int> m_alarmRequest{0};
    std::atomic<bool> m_resetRequest{false};
};

}  // namespace ctr::test
