#pragma once
// Sessions the replay tests write with ctr::session::SessionWriter (docs/session-format.md):
// wrench samples at host times the test chooses (gaps, bursts, several index blocks),
// configurations and marker frames at their own times. `expected*` hold what a replay must give
// back, bit for bit: t as the writer turns a host time into session seconds.

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "ctr/session.h"
#include "test_robots.h"

namespace ctr::test {

struct ReplaySessionSpec {
    std::vector<std::int64_t> wrenchNs;  ///< host offsets (ns from the session start)
    std::vector<std::int64_t> configNs;  ///< host offsets of configuration rows
    std::vector<std::int64_t> markerNs;  ///< host offsets of marker frames
    int markers = 3;                     ///< markers per frame
    double sampleRateHz = 0;             ///< session.json's estimator.sample_rate_hz
};

struct ReplaySessionData {
    std::vector<WrenchSample> wrench;  ///< as written; t = the session t a replay gives
    std::vector<ConfigurationSample> config;
    std::vector<MarkerFrame> markers;
};

inline constexpr std::int64_t kReplayStartNs = 5'000'000'000;

inline session::SessionInfo replayInfo(double sampleRateHz) {
    session::SessionInfo info;
    info.ctrsenseVersion = "0.1.0";
    info.startUtc = session::utcNow();
    info.startSteadyNs = kReplayStartNs;
    info.robot = paperTwoTubeRobot();
    info.rigName = "test";
    info.devices.push_back({"sensor", "sim://", "simulator", {"wrench", "drive", "tracker"}});
    info.estimator.sampleRateHz = sampleRateHz;
    for (int k = 0; k < 3; ++k)
        info.correspondence.push_back({"m" + std::to_string(k + 1), 0.005 * k});
    return info;
}

/// The wrench sample i: values that differ in every bit pattern, a NaN now and then, flags.
inline WrenchSample replayWrench(std::size_t i, std::int64_t hostNs) {
    WrenchSample s;
    s.sequence = static_cast<std::int64_t>(i) + 1000;  // the recorded seq, not the row
    s.hostNs = hostNs;
    const double x = static_cast<double>(i);
    s.raw_S.force = Vec3(0.1 * std::sin(x * 0.01), 0.05 * std::cos(x * 0.37), -0.2 + 1e-7 * x);
    s.raw_S.moment = Vec3(1e-3 * std::sin(x), -2e-4 + 1e-9 * x, 3.3e-5 * std::cos(x * 0.1));
    if (i % 401 == 7) s.raw_S.force.y() = std::numeric_limits<double>::quiet_NaN();
    s.flags = i % 97 == 3 ? SampleFlag::Saturated : (i % 211 == 5 ? SampleFlag::DeviceError : 0u);
    s.t = x * 1e-4;  // the device's own clock (t_device)
    return s;
}

inline ReplaySessionData writeReplaySession(const std::string& dir, const ReplaySessionSpec& spec) {
    const session::SessionInfo info = replayInfo(spec.sampleRateHz);
    ReplaySessionData d;
    session::SessionWriter w(dir, info, {});
    std::size_t c = 0, m = 0;
    auto writeSides = [&](std::int64_t upToNs) {
        while (c < spec.configNs.size() && spec.configNs[c] <= upToNs) {
            ConfigurationSample s;
            s.hostNs = kReplayStartNs + spec.configNs[c];
            s.sequence = static_cast<std::int64_t>(c) + 70;
            s.q = Configuration::home(2);
            s.q.alpha[0] = 0.01 * static_cast<double>(c + 1);
            s.q.alpha[1] = -0.02 * static_cast<double>(c);
            s.q.beta[0] = -0.001 * static_cast<double>(c % 5);
            s.q.beta[1] = -0.0005 * static_cast<double>(c % 5);
            w.appendConfiguration(s.hostNs, s.sequence, s.q, nullptr);
            s.t = w.sessionTime(s.hostNs);
            d.config.push_back(s);
            ++c;
        }
        while (m < spec.markerNs.size() && spec.markerNs[m] <= upToNs) {
            MarkerFrame f;
            f.hostNs = kReplayStartNs + spec.markerNs[m];
            f.count = spec.markers;
            for (int k = 0; k < f.count; ++k)
                f.p_W[static_cast<std::size_t>(k)] = Vec3(0.001 * static_cast<double>(m), 0.01 * k,
                                                          0.1 + 1e-4 * static_cast<double>(k));
            w.appendMarkers(f);
            f.t = w.sessionTime(f.hostNs);
            d.markers.push_back(f);
            ++m;
        }
    };
    for (std::size_t i = 0; i < spec.wrenchNs.size(); ++i) {
        writeSides(spec.wrenchNs[i]);
        WrenchSample s = replayWrench(i, kReplayStartNs + spec.wrenchNs[i]);
        w.appendWrench(s);
        s.t = w.sessionTime(s.hostNs);  // what the replay gives as t
        d.wrench.push_back(s);
    }
    writeSides(std::numeric_limits<std::int64_t>::max());  // side rows after the last sample
    if (!w.close()) throw std::runtime_error(w.error());
    return d;
}

/// `n` samples `periodNs` apart from `fromNs` on.
inline void appendRun(std::vector<std::int64_t>& ns, std::int64_t fromNs, std::int64_t periodNs,
                      std::size_t n) {
    for (std::size_t i = 0; i < n; ++i)
        ns.push_back(fromNs + static_cast<std::int64_t>(i) * periodNs);
}

/// Varying density over several blocks: 1 kHz, a 0.5 s gap, a 20 kHz burst, 100 Hz, a lone
/// sample after a 2 s gap, then 8 kHz: 4,321 samples (5 index blocks).
inline std::vector<std::int64_t> varyingDensity() {
    std::vector<std::int64_t> ns;
    appendRun(ns, 0, 1'000'000, 1200);              // 0 .. 1.199 s at 1 kHz
    appendRun(ns, 1'700'000'000, 50'000, 1500);     // 1.7 s .. a burst at 20 kHz
    appendRun(ns, 1'800'000'000, 10'000'000, 120);  // 1.8 .. 2.99 s at 100 Hz
    ns.push_back(5'000'000'000);                    // alone after a 2 s gap
    appendRun(ns, 5'100'000'000, 125'000, 1500);    // 8 kHz
    return ns;
}

}  // namespace ctr::test
