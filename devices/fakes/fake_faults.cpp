#include "ctr/devices/fake_faults.h"

namespace ctr::devices {

namespace {

const char* const kFaultNames[] = {"none", "silent", "garbage", "flood"};

}  // namespace

const char* toString(FakeFault fault) {
    return kFaultNames[static_cast<int>(fault)];
}

QList<SettingSpec> fakeFaultSettingSpecs() {
    using S = SettingSpec;
    const FakeFaultSettings d;
    QStringList faults;
    for (const char* name : kFaultNames) faults << QString::fromLatin1(name);
    return {
        S::choice(QStringLiteral("fault"), faults, QString::fromLatin1(toString(d.fault)),
                  QStringLiteral("injected fault: silent (running, no samples), garbage (NaN "
                                 "values, sequence out of order), flood (4x the queue per "
                                 "period)")),
        S::real(QStringLiteral("fault_after_s"), QStringLiteral("s"), 0, 1e6, d.faultAfterS,
                QStringLiteral("the fault starts this long after start")),
        S::real(QStringLiteral("disconnect_after_s"), QStringLiteral("s"), 0, 1e6,
                d.disconnectAfterS,
                QStringLiteral("the link drops (reconnecting) this long after start; 0: never")),
        S::real(QStringLiteral("reconnect_after_s"), QStringLiteral("s"), 0, 3600,
                d.reconnectAfterS, QStringLiteral("how long the link stays down")),
    };
}

FakeFaultSettings FakeFaultSettings::fromJson(const QJsonObject& j) {
    FakeFaultSettings s;
    const QString fault = j.value(QStringLiteral("fault")).toString();
    for (int i = 0; i < 4; ++i)
        if (fault == QLatin1String(kFaultNames[i])) s.fault = static_cast<FakeFault>(i);
    s.faultAfterS = j.value(QStringLiteral("fault_after_s")).toDouble();
    s.disconnectAfterS = j.value(QStringLiteral("disconnect_after_s")).toDouble();
    s.reconnectAfterS = j.value(QStringLiteral("reconnect_after_s")).toDouble();
    return s;
}

void FakeFaultSettings::toJson(QJsonObject& j) const {
    j.insert(QStringLiteral("fault"), QString::fromLatin1(toString(fault)));
    j.insert(QStringLiteral("fault_after_s"), faultAfterS);
    j.insert(QStringLiteral("disconnect_after_s"), disconnectAfterS);
    j.insert(QStringLiteral("reconnect_after_s"), reconnectAfterS);
}

}  // namespace ctr::devices
