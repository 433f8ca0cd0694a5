// ctr::devices::DriveDevice, the base of every drive: a set-point that breaks the robot's
// validity rules (ctr::checkConfiguration), the rig's travel limits, finiteness or the tube
// count is rejected with a reason and never reaches the device (a fake that records every hook
// call proves it); none is accepted in alarm, while homing or holding, or when the device does
// not run; DOFs the drive does not map are ignored; jog, home, feed hold, stop, unlock and the
// emergency stop reach the hooks in order; set-points are reached, replaced and cancelled.
#include <QSignalSpy>
#include <QtTest>

#include "qtest_ctr.h"  // QCOMPARE on ctrsense enums prints names (the toString trap)

#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <vector>

#include "ctr/devices/drive.h"
#include "fake_device_helpers.h"
#include "test_robots.h"

using namespace ctr;
using namespace ctr::devices;
using namespace ctr::test;

Q_DECLARE_METATYPE(ctr::Configuration)
Q_DECLARE_METATYPE(ctr::devices::Dof)

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

/// A drive whose hooks only record what reached them; the test plays the hardware.
class RecordingDrive : public DriveDevice {
public:
    explicit RecordingDrive(QList<Dof> mapped, int tubes = 2)
        : DriveDevice(tubes), m_mapped(std::move(mapped)) {}
    ~RecordingDrive() override { stop(); }

    struct Call {
        QString hook;
        SetpointId id = 0;
        Configuration target;
    };
    std::vector<Call> calls() const {
        std::lock_guard<std::mutex> lock(m_mutex);
        return m_calls;
    }
    QStringList hooks() const {
        QStringList out;
        for (const Call& c : calls()) out << c.hook;
        return out;
    }
    /// The next doMoveTo / doHome answers with this reason (the hardware refuses).
    QString refuseWith;

    QString kind() const override { return QStringLiteral("recording"); }
    QList<Dof> mappedDofs() const override {
        QList<Dof> out;
        for (const Dof& d : m_mapped)
            if (d.tube <= tubeCount()) out << d;
        return out;
    }

    // The hardware's side, played by the test.
    void hardwareState(MotionState s) { setMotionState(s); }
    void hardwareReached(SetpointId id) { reportReached(id); }
    void hardwareReports(const Configuration& q) {
        ConfigurationSample s;
        s.q = q;
        reportActual(s);
    }

protected:
    void run() override {
        while (!stopRequested()) sleepUnlessStopped(std::chrono::milliseconds(5));
    }
    QString doMoveTo(SetpointId id, const Configuration& target) override {
        record({QStringLiteral("move"), id, target});
        return takeRefusal();
    }
    QString doJog(SetpointId id, const Dof& dof, double delta,
                  const Configuration& target) override {
        record({QStringLiteral("jog %1 %2").arg(QString::fromStdString(dof.name())).arg(delta), id,
                target});
        return takeRefusal();
    }
    QString doHome(SetpointId id) override {
        record({QStringLiteral("home"), id, {}});
        return takeRefusal();
    }
    void doFeedHold() override { record({QStringLiteral("hold"), 0, {}}); }
    void doResume() override { record({QStringLiteral("resume"), 0, {}}); }
    void doStopMotion() override { record({QStringLiteral("stop"), 0, {}}); }
    void doUnlock() override { record({QStringLiteral("unlock"), 0, {}}); }
    void doReset() override { record({QStringLiteral("reset"), 0, {}}); }

private:
    void record(const Call& c) {
        std::lock_guard<std::mutex> lock(m_mutex);
        m_calls.push_back(c);
    }
    QString takeRefusal() {
        QString r = refuseWith;
        refuseWith.clear();
        return r;
    }
    QList<Dof> m_mapped;
    mutable std::mutex m_mutex;
    std::vector<Call> m_calls;
};

QList<Dof> allDofs(int tubes) {
    QList<Dof> out;
    for (int i = 1; i <= tubes; ++i) out << alpha(i) << beta(i);
    return out;
}

/// Limits of the tests: alpha_1 within +-1 rad, beta_2 within -0.35..0 m.
QList<DofLimits> testLimits() {
    return {DofLimits{alpha(1), -1.0, 1.0, 2.0}, DofLimits{beta(2), -0.35, 0.0, 0.01}};
}

/// A running drive for the paper's two-tube robot with testLimits(), every DOF mapped.
std::unique_ptr<RecordingDrive> runningDrive(QList<Dof> mapped = allDofs(2)) {
    auto d = std::make_unique<RecordingDrive>(std::move(mapped));
    d->setRobot(test::paperTwoTubeRobot());
    d->setDriveLimits(testLimits());
    if (!d->start()) return nullptr;
    return d;
}

/// A mailbox drive whose device thread never takes: the test takes, as the thread would.
class MailDrive : public MailboxDriveDevice {
public:
    MailDrive() : MailboxDriveDevice(QStringLiteral("maildrive"), 2) {}
    ~MailDrive() override { stop(); }
    QString kind() const override { return QStringLiteral("maildrive"); }
    QList<Dof> mappedDofs() const override { return allDofs(2); }
    using MailboxDriveDevice::clearMailbox;
    using MailboxDriveDevice::takeCommand;

protected:
    void run() override {
        while (!stopRequested()) sleepUnlessStopped(std::chrono::milliseconds(5));
    }
};

}  // namespace

class TestDriveDevice : public QObject {
    Q_OBJECT
private slots:
    void motionStateNames();
    void validSetpointReachesTheDevice();
    void rejectedSetpointsNeverReachTheDevice_data();
    void rejectedSetpointsNeverReachTheDevice();
    void noSetpointInAlarm();
    void noSetpointWhileHomingOrHolding();
    void noSetpointWhenNotRunning();
    void unmappedDofsAreIgnored();
    void jogMovesOneDofFromTheCommandedValue();
    void jogRefusals_data();
    void jogRefusals();
    void homeFromIdleOrAlarm();
    void newerSetpointReplacesTheActiveOne();
    void hardwareRefusalIsARejection();
    void stopAndEmergencyStopCancel();
    void alarmAndDeviceStopCancel();
    void withoutRobotTheLengthFreeRulesHold();
    void robotGivesTheTubeCount();
    void setConfigurationSetpointIsMoveTo();
    void actualConfigurationIsTheLastReport();
    void mailboxKeepsRoomForHoldAndStop();
};

void TestDriveDevice::motionStateNames() {
    QCOMPARE(toString(MotionState::Idle), "idle");
    QCOMPARE(toString(MotionState::Moving), "moving");
    QCOMPARE(toString(MotionState::Homing), "homing");
    QCOMPARE(toString(MotionState::Holding), "holding");
    QCOMPARE(toString(MotionState::Alarm), "alarm");
}

void TestDriveDevice::validSetpointReachesTheDevice() {
    auto d = runningDrive();
    QVERIFY(d);
    QCOMPARE(d->capabilities(),
             Capabilities(Capability::Configurations | Capability::ConfigurationSetpoint));
    QSignalSpy accepted(d.get(), &DriveDevice::setpointAccepted);
    QSignalSpy reached(d.get(), &DriveDevice::setpointReached);
    QSignalSpy rejected(d.get(), &DriveDevice::setpointRejected);
    const Configuration q = config(0.5, -0.02, -2.0, -0.01);
    QVERIFY2(d->checkSetpoint(q).isEmpty(), qPrintable(d->checkSetpoint(q)));
    const SetpointId id = d->moveTo(q);
    QVERIFY(id > 0);
    QCOMPARE(rejected.count(), 0);
    QCOMPARE(accepted.count(), 1);
    QCOMPARE(accepted.at(0).at(0).value<SetpointId>(), id);
    const auto calls = d->calls();
    QCOMPARE(calls.size(), std::size_t{1});
    QCOMPARE(calls[0].hook, QStringLiteral("move"));
    QCOMPARE(calls[0].id, id);
    QVERIFY(same(calls[0].target, q));
    QVERIFY(same(d->commandedConfiguration(), q));
    QCOMPARE(d->activeSetpoint(), id);

    d->hardwareReached(id);
    QCOMPARE(reached.count(), 1);
    QCOMPARE(reached.at(0).at(0).value<SetpointId>(), id);
    QCOMPARE(d->activeSetpoint(), SetpointId{0});
    d->hardwareReached(id);  // once only
    QCOMPARE(reached.count(), 1);
    // Ids increase.
    QVERIFY(d->moveTo(q) > id);
}

void TestDriveDevice::rejectedSetpointsNeverReachTheDevice_data() {
    QTest::addColumn<Configuration>("q");
    QTest::addColumn<QString>("reason");
    // checkConfiguration's rules (the paper's robot: L_1 = 328.8 mm, L_2 = 209.3 mm).
    QTest::newRow("beta positive") << config(0, 0.001, 0, 0) << "beta must be <= 0";
    QTest::newRow("beta order") << config(0, -0.01, 0, -0.02) << "beta_1 <= beta_2";
    QTest::newRow("inner too short") << config(0, -0.13, 0, 0) << "must reach at least as far";
    QTest::newRow("nothing extended") << config(0, -0.4, 0, -0.3) << "fully retracted";
    // Finiteness, named by DOF.
    QTest::newRow("alpha NaN") << config(kNaN, 0, 0, 0) << "alpha_1: nan is not finite";
    QTest::newRow("beta infinite") << config(0, -kInf, 0, 0) << "beta_1: -inf is not finite";
    // The rig's limits.
    QTest::newRow("alpha_1 past max") << config(1.25, 0, 0, 0)
                                      << "alpha_1: 1.25 rad is outside the rig's drive limits "
                                         "-1..1 rad";
    QTest::newRow("beta_2 past min") << config(0, -0.36, 0, -0.36)
                                     << "beta_2: -0.36 m is outside the rig's drive limits "
                                        "-0.35..0 m";
    // The tube count.
    Configuration three = Configuration::home(3);
    QTest::newRow("three tubes") << three << "the set-point has 3 tubes, the drive 2";
    QTest::newRow("no tubes") << Configuration{} << "the set-point has 0 tubes";
}

void TestDriveDevice::rejectedSetpointsNeverReachTheDevice() {
    QFETCH(Configuration, q);
    QFETCH(QString, reason);
    auto d = runningDrive();
    QVERIFY(d);
    const Configuration before = d->commandedConfiguration();
    QSignalSpy accepted(d.get(), &DriveDevice::setpointAccepted);
    QSignalSpy rejected(d.get(), &DriveDevice::setpointRejected);
    QVERIFY(d->checkSetpoint(q).contains(reason));
    const SetpointId id = d->moveTo(q);
    QCOMPARE(rejected.count(), 1);
    QCOMPARE(rejected.at(0).at(0).value<SetpointId>(), id);
    const QString why = rejected.at(0).at(1).toString();
    QVERIFY2(why.contains(reason), qPrintable(why));
    QCOMPARE(accepted.count(), 0);
    QVERIFY2(d->calls().empty(), "a rejected set-point reached the device");
    QVERIFY(same(d->commandedConfiguration(), before));
    QCOMPARE(d->activeSetpoint(), SetpointId{0});
}

void TestDriveDevice::noSetpointInAlarm() {
    auto d = runningDrive();
    QVERIFY(d);
    QSignalSpy rejected(d.get(), &DriveDevice::setpointRejected);
    QSignalSpy states(d.get(), &DriveDevice::motionStateChanged);
    d->hardwareState(MotionState::Alarm);
    QCOMPARE(states.count(), 1);
    QCOMPARE(states.at(0).at(0).value<MotionState>(), MotionState::Alarm);
    d->moveTo(config(0.1, 0, 0, 0));
    d->jog(alpha(1), 0.1);
    QCOMPARE(rejected.count(), 2);
    for (const auto& args : rejected)
        QVERIFY2(args.at(1).toString().contains("alarm"), qPrintable(args.at(1).toString()));
    QVERIFY(d->calls().empty());
    // unlock reaches the hardware; the state is the hardware's to change.
    d->unlock();
    QCOMPARE(d->hooks(), QStringList{"unlock"});
    QCOMPARE(d->motionState(), MotionState::Alarm);
    d->moveTo(config(0.1, 0, 0, 0));
    QCOMPARE(rejected.count(), 3);
    QCOMPARE(d->hooks(), QStringList{"unlock"});
    d->hardwareState(MotionState::Idle);
    d->moveTo(config(0.1, 0, 0, 0));
    QCOMPARE(rejected.count(), 3);
    QCOMPARE(d->hooks(), (QStringList{"unlock", "move"}));
}

void TestDriveDevice::noSetpointWhileHomingOrHolding() {
    auto d = runningDrive();
    QVERIFY(d);
    QSignalSpy rejected(d.get(), &DriveDevice::setpointRejected);
    d->hardwareState(MotionState::Homing);
    d->moveTo(config(0.1, 0, 0, 0));
    d->jog(alpha(1), 0.1);
    d->home();
    d->hardwareState(MotionState::Holding);
    d->moveTo(config(0.1, 0, 0, 0));
    d->home();
    QCOMPARE(rejected.count(), 5);
    QVERIFY(rejected.at(0).at(1).toString().contains("homing"));
    QVERIFY(rejected.at(3).at(1).toString().contains("holding"));
    QVERIFY(d->calls().empty());
    // Moving: a new set-point replaces the motion; homing needs a stop first.
    d->hardwareState(MotionState::Moving);
    d->home();
    QCOMPARE(rejected.count(), 6);
    QVERIFY(rejected.at(5).at(1).toString().contains("stopMotion"));
    d->moveTo(config(0.1, 0, 0, 0));
    QCOMPARE(rejected.count(), 6);
    QCOMPARE(d->hooks(), QStringList{"move"});
}

void TestDriveDevice::noSetpointWhenNotRunning() {
    RecordingDrive d(allDofs(2));
    d.setRobot(test::paperTwoTubeRobot());
    QSignalSpy rejected(&d, &DriveDevice::setpointRejected);
    d.moveTo(config(0.1, 0, 0, 0));
    d.home();
    d.feedHold();
    d.stopMotion();
    d.emergencyStop();
    QCOMPARE(rejected.count(), 2);
    QVERIFY(rejected.at(0).at(1).toString().contains("drive is stopped, not running"));
    QVERIFY(d.calls().empty());
}

void TestDriveDevice::unmappedDofsAreIgnored() {
    // The paper's drive: two rotation steppers, no translation stage.
    auto d = runningDrive({alpha(1), alpha(2)});
    QVERIFY(d);
    QCOMPARE(d->mappedDofs(), (QList<Dof>{alpha(1), alpha(2)}));
    QVERIFY(d->maps(alpha(2)));
    QVERIFY(!d->maps(beta(1)));
    QSignalSpy rejected(d.get(), &DriveDevice::setpointRejected);
    // The betas would break every rule; they are not the drive's.
    const SetpointId id = d->moveTo(config(0.5, 0.3, -0.25, kNaN));
    QCOMPARE(rejected.count(), 0);
    const auto calls = d->calls();
    QCOMPARE(calls.size(), std::size_t{1});
    QCOMPARE(calls[0].id, id);
    QVERIFY(same(calls[0].target, config(0.5, 0, -0.25, 0)));
    QVERIFY(same(d->effectiveTarget(config(1, 2, 3, 4)), config(1, 0, 3, 0)));
    // A mapped DOF past its limit is still refused.
    d->moveTo(config(1.5, 0, 0, 0));
    QCOMPARE(rejected.count(), 1);
    QCOMPARE(d->calls().size(), std::size_t{1});
}

void TestDriveDevice::jogMovesOneDofFromTheCommandedValue() {
    auto d = runningDrive();
    QVERIFY(d);
    QSignalSpy rejected(d.get(), &DriveDevice::setpointRejected);
    d->moveTo(config(0.25, -0.02, 0, -0.01));
    d->jog(alpha(1), 0.5);
    d->jog(beta(1), -0.005);
    QCOMPARE(rejected.count(), 0);
    const auto calls = d->calls();
    QCOMPARE(calls.size(), std::size_t{3});
    QCOMPARE(calls[1].hook, QStringLiteral("jog alpha_1 0.5"));
    QVERIFY(same(calls[1].target, config(0.75, -0.02, 0, -0.01)));
    QCOMPARE(calls[2].hook, QStringLiteral("jog beta_1 -0.005"));
    QVERIFY(same(calls[2].target, config(0.75, -0.025, 0, -0.01)));
    QVERIFY(same(d->commandedConfiguration(), config(0.75, -0.025, 0, -0.01)));
}

void TestDriveDevice::jogRefusals_data() {
    QTest::addColumn<Dof>("dof");
    QTest::addColumn<double>("delta");
    QTest::addColumn<QString>("reason");
    QTest::newRow("unmapped") << beta(2) << -0.001 << "beta_2 is not mapped by this drive";
    QTest::newRow("no such tube") << alpha(3) << 0.1 << "alpha_3: the drive has 2 tubes";
    QTest::newRow("NaN") << alpha(1) << kNaN << "alpha_1: jog by nan is not finite";
    QTest::newRow("past the limit") << alpha(1) << 1.5 << "outside the rig's drive limits";
    QTest::newRow("past a rule") << beta(1) << 0.01 << "beta must be <= 0";
}

void TestDriveDevice::jogRefusals() {
    QFETCH(Dof, dof);
    QFETCH(double, delta);
    QFETCH(QString, reason);
    auto d = runningDrive({alpha(1), beta(1), alpha(2)});
    QVERIFY(d);
    QSignalSpy rejected(d.get(), &DriveDevice::setpointRejected);
    d->jog(dof, delta);
    QCOMPARE(rejected.count(), 1);
    QVERIFY2(rejected.at(0).at(1).toString().contains(reason),
             qPrintable(rejected.at(0).at(1).toString()));
    QVERIFY(d->calls().empty());
}

void TestDriveDevice::homeFromIdleOrAlarm() {
    auto d = runningDrive();
    QVERIFY(d);
    QSignalSpy accepted(d.get(), &DriveDevice::setpointAccepted);
    d->moveTo(config(0.5, -0.02, 0, -0.01));
    d->hardwareState(MotionState::Alarm);
    const SetpointId id = d->home();
    QCOMPARE(accepted.count(), 2);
    QCOMPARE(d->hooks(), (QStringList{"move", "home"}));
    QCOMPARE(d->calls().back().id, id);
    QVERIFY(same(d->commandedConfiguration(), Configuration::home(2)));
}

void TestDriveDevice::newerSetpointReplacesTheActiveOne() {
    auto d = runningDrive();
    QVERIFY(d);
    QSignalSpy cancelled(d.get(), &DriveDevice::setpointCancelled);
    QSignalSpy reached(d.get(), &DriveDevice::setpointReached);
    const SetpointId first = d->moveTo(config(0.5, 0, 0, 0));
    const SetpointId second = d->moveTo(config(0.25, 0, 0, 0));
    QCOMPARE(cancelled.count(), 1);
    QCOMPARE(cancelled.at(0).at(0).value<SetpointId>(), first);
    QCOMPARE(cancelled.at(0).at(1).toString(),
             QStringLiteral("replaced by set-point %1").arg(second));
    d->hardwareReached(first);  // too late: replaced
    QCOMPARE(reached.count(), 0);
    d->hardwareReached(second);
    QCOMPARE(reached.count(), 1);
}

void TestDriveDevice::hardwareRefusalIsARejection() {
    auto d = runningDrive();
    QVERIFY(d);
    QSignalSpy rejected(d.get(), &DriveDevice::setpointRejected);
    QSignalSpy cancelled(d.get(), &DriveDevice::setpointCancelled);
    const Configuration q = config(0.5, 0, 0, 0);
    const SetpointId first = d->moveTo(q);
    d->refuseWith = QStringLiteral("error:15 travel exceeded");
    d->moveTo(config(0.25, 0, 0, 0));
    QCOMPARE(rejected.count(), 1);
    QCOMPARE(rejected.at(0).at(1).toString(), QStringLiteral("error:15 travel exceeded"));
    // The first goes on as if the second had never been given.
    QCOMPARE(cancelled.count(), 0);
    QCOMPARE(d->activeSetpoint(), first);
    QVERIFY(same(d->commandedConfiguration(), q));
}

void TestDriveDevice::stopAndEmergencyStopCancel() {
    auto d = runningDrive();
    QVERIFY(d);
    QSignalSpy cancelled(d.get(), &DriveDevice::setpointCancelled);
    const Configuration where = config(0.125, 0, 0, 0);
    d->moveTo(config(0.5, 0, 0, 0));
    d->hardwareReports(where);
    d->feedHold();
    d->resume();
    d->stopMotion();
    QCOMPARE(cancelled.count(), 1);
    QCOMPARE(cancelled.at(0).at(1).toString(), QStringLiteral("motion stopped"));
    QVERIFY(same(d->commandedConfiguration(), where));
    d->moveTo(config(0.5, 0, 0, 0));
    d->emergencyStop();
    QCOMPARE(cancelled.count(), 2);
    QCOMPARE(cancelled.at(1).at(1).toString(), QStringLiteral("emergency stop"));
    QVERIFY(same(d->commandedConfiguration(), where));
    // Feed hold first, then the reset.
    QCOMPARE(d->hooks(), (QStringList{"move", "hold", "resume", "stop", "move", "hold", "reset"}));
    // Never refused: also in alarm.
    d->hardwareState(MotionState::Alarm);
    d->emergencyStop();
    QCOMPARE(d->hooks().mid(7), (QStringList{"hold", "reset"}));
}

void TestDriveDevice::alarmAndDeviceStopCancel() {
    auto d = runningDrive();
    QVERIFY(d);
    QSignalSpy cancelled(d.get(), &DriveDevice::setpointCancelled);
    const SetpointId a = d->moveTo(config(0.5, 0, 0, 0));
    d->hardwareState(MotionState::Alarm);
    QCOMPARE(cancelled.count(), 1);
    QCOMPARE(cancelled.at(0).at(0).value<SetpointId>(), a);
    QCOMPARE(cancelled.at(0).at(1).toString(), QStringLiteral("drive in alarm"));
    d->hardwareState(MotionState::Idle);
    const SetpointId b = d->moveTo(config(0.25, 0, 0, 0));
    d->stop();
    QCOMPARE(cancelled.count(), 2);
    QCOMPARE(cancelled.at(1).at(0).value<SetpointId>(), b);
    QCOMPARE(cancelled.at(1).at(1).toString(), QStringLiteral("device stopped"));
}

void TestDriveDevice::withoutRobotTheLengthFreeRulesHold() {
    RecordingDrive d(allDofs(2));
    QVERIFY(!d.hasRobot());
    QVERIFY(d.start());
    QSignalSpy rejected(&d, &DriveDevice::setpointRejected);
    d.moveTo(config(0, 0.001, 0, 0));
    d.moveTo(config(0, -0.01, 0, -0.02));
    QCOMPARE(rejected.count(), 2);
    QVERIFY(rejected.at(0).at(1).toString().contains("beta = 0.001 m > 0"));
    QVERIFY(rejected.at(1).at(1).toString().contains("beta_2"));
    QVERIFY(d.calls().empty());
    // What needs the tube lengths is not checked without a robot.
    d.moveTo(config(0, -0.4, 0, -0.3));
    QCOMPARE(rejected.count(), 2);
    QCOMPARE(d.calls().size(), std::size_t{1});
}

void TestDriveDevice::robotGivesTheTubeCount() {
    RecordingDrive d(allDofs(kMaxTubes), 2);
    QCOMPARE(d.tubeCount(), 2);
    QCOMPARE(d.mappedDofs().size(), 4);
    d.setRobot(test::nitinolThreeTubeRobot());
    QCOMPARE(d.tubeCount(), 3);
    QCOMPARE(d.mappedDofs().size(), 6);
    QCOMPARE(d.commandedConfiguration().tubeCount, 3);
    QVERIFY(d.start());
    QSignalSpy rejected(&d, &DriveDevice::setpointRejected);
    d.moveTo(config(0, 0, 0, 0));
    QCOMPARE(rejected.count(), 1);
    QVERIFY(rejected.at(0).at(1).toString().contains("2 tubes, the drive 3"));
    d.moveTo(Configuration::home(3));
    QCOMPARE(rejected.count(), 1);
}

void TestDriveDevice::setConfigurationSetpointIsMoveTo() {
    auto d = runningDrive();
    QVERIFY(d);
    QVERIFY(d->setConfigurationSetpoint(config(0.5, 0, 0, 0)));
    QVERIFY(!d->setConfigurationSetpoint(config(0.5, 0.5, 0, 0)));
    QCOMPARE(d->hooks(), QStringList{"move"});
}

void TestDriveDevice::actualConfigurationIsTheLastReport() {
    auto d = runningDrive();
    QVERIFY(d);
    QVERIFY(!d->actualConfiguration());
    const std::int64_t before = steadyNowNs();
    d->hardwareReports(config(0.5, 0, 0, 0));
    const auto actual = d->actualConfiguration();
    QVERIFY(actual);
    QVERIFY(same(actual->q, config(0.5, 0, 0, 0)));
    QVERIFY(actual->hostNs >= before);  // stamped when it was reported
    ConfigurationSample popped;
    QVERIFY(d->configurations().tryPop(popped));
    QCOMPARE(popped.hostNs, actual->hostNs);
}

QTEST_GUILESS_MAIN(TestDriveDevice)
#include "tst_drive_device.moc"

void TestDriveDevice::mailboxKeepsRoomForHoldAndStop() {
    // The fake drive's and the GRBL drive's mailbox: moves fill kMailboxForMoves entries and
    // are then refused with the drive's name; a hold, a stop, a reset still fit up to kMailbox;
    // the device thread takes them in order; clearMailbox forgets what waits.
    MailDrive d;
    d.setRobot(test::paperTwoTubeRobot());
    QVERIFY(d.start());
    QSignalSpy rejected(&d, &DriveDevice::setpointRejected);
    std::vector<SetpointId> ids;
    for (int k = 0; k < MailboxDriveDevice::kMailboxForMoves; ++k) {
        ids.push_back(d.moveTo(config(0.001 * k, -0.02, 0.0, -0.01)));
        QVERIFY(ids.back() > 0);
    }
    QCOMPARE(rejected.count(), 0);
    d.moveTo(config(0.5, -0.02, 0.0, -0.01));
    QCOMPARE(rejected.count(), 1);
    QCOMPARE(rejected.at(0).at(1).toString(), QStringLiteral("maildrive: busy (48 commands waiting)"));
    const int others = MailboxDriveDevice::kMailbox - MailboxDriveDevice::kMailboxForMoves;
    for (int k = 0; k < others + 3; ++k) d.feedHold();  // the last 3 find no room
    MailboxDriveDevice::Command c;
    for (int k = 0; k < MailboxDriveDevice::kMailboxForMoves; ++k) {
        QVERIFY(d.takeCommand(c));
        QVERIFY(c.kind == MailboxDriveDevice::CommandKind::Move);
        QCOMPARE(c.id, ids[static_cast<std::size_t>(k)]);
        QCOMPARE(c.target.alpha[0], 0.001 * k);
    }
    int holds = 0;
    while (d.takeCommand(c)) {
        QVERIFY(c.kind == MailboxDriveDevice::CommandKind::Hold);
        ++holds;
    }
    QCOMPARE(holds, others);
    // Room again; a home carries the home configuration; cleared, nothing waits.
    d.stopMotion();
    QVERIFY(d.takeCommand(c));
    QVERIFY(c.kind == MailboxDriveDevice::CommandKind::Stop);
    d.home();
    QVERIFY(d.takeCommand(c));
    QVERIFY(c.kind == MailboxDriveDevice::CommandKind::Home);
    QVERIFY(same(c.target, Configuration::home(2)));
    d.unlock();
    d.clearMailbox();
    QVERIFY(!d.takeCommand(c));
}
