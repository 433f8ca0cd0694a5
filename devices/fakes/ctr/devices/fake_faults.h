#pragma once
/// The faults the fake devices (fakedrive://, faketracker://) can be told to show, so that the
/// application's handling of each is testable without hardware (issue 9, section 4). Settings
/// shared by both fakes:
///
///     fault=none|silent|garbage|flood   what goes wrong (default none)
///     fault_after_s=S                   from S seconds after start() (default 0)
///     disconnect_after_s=S              S > 0: once per start(), S seconds after it, the link
///                                       "drops": state Reconnecting, nothing pushed
///     reconnect_after_s=S               ... for S seconds (default 1), then Running again
///
/// - silent: the device keeps its state Running and stops pushing samples (a consumer sees the
///   silence only by the missing samples, as with a sensor whose cable came loose);
/// - garbage: samples with NaN or infinite values and sequence numbers out of order (jumping
///   back and ahead by 1000), sample times going backwards; host times stay true (the host
///   stamps them). A consumer must count and skip them: never estimate with them, never crash;
/// - flood: each period pushes four times the stream's queue capacity of (valid) samples: the
///   queue takes what fits, the rest is counted as drops (Device::drops()).

#include <QJsonObject>
#include <QList>
#include <QString>

#include <cstdint>

#include "ctr/devices/settings_schema.h"

namespace ctr::devices {

enum class FakeFault { None, Silent, Garbage, Flood };

/// "none", "silent", "garbage", "flood".
const char* toString(FakeFault fault);

struct FakeFaultSettings {
    FakeFault fault = FakeFault::None;  ///< ["fault"]
    double faultAfterS = 0;             ///< ["fault_after_s"] 0..1e6 s
    double disconnectAfterS = 0;        ///< ["disconnect_after_s"] 0 (never)..1e6 s
    double reconnectAfterS = 1;         ///< ["reconnect_after_s"] 0..3600 s

    /// The settings from a validated JSON object (SettingsSchema::validate() output).
    static FakeFaultSettings fromJson(const QJsonObject& validated);
    /// The four keys above.
    void toJson(QJsonObject& json) const;
};

/// The specs of the four settings, appended to each fake's schema.
QList<SettingSpec> fakeFaultSettingSpecs();

/// When a fake's faults apply, in seconds since its start() (device thread only).
class FakeFaultClock {
public:
    explicit FakeFaultClock(const FakeFaultSettings& settings) : m_settings(settings) {}
    /// At start(): the clock restarts, a disconnect is due again.
    void restart(std::int64_t nowNs) {
        m_startNs = nowNs;
        m_disconnected = false;
    }
    /// Seconds since restart().
    double elapsedS(std::int64_t nowNs) const {
        return static_cast<double>(nowNs - m_startNs) * 1e-9;
    }
    /// The fault in force at nowNs (None before fault_after_s).
    FakeFault faultAt(std::int64_t nowNs) const {
        return elapsedS(nowNs) >= m_settings.faultAfterS ? m_settings.fault : FakeFault::None;
    }
    /// True once, when the link is due to drop.
    bool disconnectDue(std::int64_t nowNs) {
        if (m_disconnected || !(m_settings.disconnectAfterS > 0)) return false;
        if (elapsedS(nowNs) < m_settings.disconnectAfterS) return false;
        m_disconnected = true;
        return true;
    }
    const FakeFaultSettings& settings() const { return m_settings; }

private:
    FakeFaultSettings m_settings;
    std::int64_t m_startNs = 0;
    bool m_disconnected = false;
};

/// A sequence number for garbage sample k: out of order (back and ahead by 1000 in turn).
inline std::int64_t garbageSequence(std::int64_t k) {
    return (k % 2 == 0) ? k + 1000 : k - 1000;
}

}  // namespace ctr::devices
