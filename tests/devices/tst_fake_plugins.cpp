// The fake drive and tracker as plugins: DeviceRegistry loads them from the build's plugin
// directory next to the simulator; every URI of resources/rigs/sim-fake-drive-tracker.json
// resolves with them; the devices they make run (the drive is a DriveDevice through the plugin
// boundary, the tracker takes the rig's robot by name) and probe() says their hardware is there.
#include <QtTest>

#include "qtest_ctr.h"  // QCOMPARE on ctrsense enums prints names (the toString trap)

#include <memory>

#include "ctr/devices/device_registry.h"
#include "ctr/devices/device_uri.h"
#include "ctr/devices/drive.h"
#include "ctr/devices/rig.h"

using namespace ctr;
using namespace ctr::devices;

namespace {

const QString kPluginDir = QStringLiteral(CTRSENSE_BINARY_DIR "/plugins");
const QString kRig = QStringLiteral(CTRSENSE_RESOURCES_DIR "/rigs/sim-fake-drive-tracker.json");
constexpr int kTimeoutMs = 20000;

}  // namespace

class TestFakePlugins : public QObject {
    Q_OBJECT
private slots:
    void initTestCase();
    void loadFromThePluginDirectory();
    void exampleRigResolves();
    void exampleRigRuns();

private:
    DeviceRegistry m_registry;
};

void TestFakePlugins::initTestCase() {
    m_registry.scan({kPluginDir});
    QVERIFY2(m_registry.errors().isEmpty(), qPrintable(m_registry.errors().join('\n')));
}

void TestFakePlugins::loadFromThePluginDirectory() {
    for (const char* kind : {"simulator", "fakedrive", "faketracker"})
        QVERIFY2(m_registry.factory(QLatin1String(kind)), kind);
    DeviceFactory* drive = m_registry.factory(QStringLiteral("fakedrive"));
    DeviceFactory* tracker = m_registry.factory(QStringLiteral("faketracker"));
    QCOMPARE(drive->uriSchemes(), QStringList{"fakedrive"});
    QCOMPARE(tracker->uriSchemes(), QStringList{"faketracker"});
    QCOMPARE(drive->probe(drive->defaultSettings()), Presence::Yes);
    QCOMPARE(tracker->probe(tracker->defaultSettings()), Presence::Yes);
    for (const FactoryInfo& info : m_registry.factories()) {
        if (info.kind == QLatin1String("fakedrive") || info.kind == QLatin1String("faketracker")) {
            QVERIFY(info.fileName.startsWith(kPluginDir));
            QVERIFY(!info.description.isEmpty());
        }
    }
    // The schemas parse URIs.
    const ResolvedDeviceUri r = parseDeviceUri(
        QStringLiteral("fakedrive://?rate_hz=50&dofs=alpha_1,alpha_2&fault=flood"), m_registry);
    QCOMPARE(r.factory, drive);
    QCOMPARE(r.settings.value("rate_hz").toDouble(), 50.0);
    QCOMPARE(r.settings.value("dofs").toString(), QStringLiteral("alpha_1,alpha_2"));
    QCOMPARE(deviceUri(*drive, r.settings),
             QStringLiteral("fakedrive://?rate_hz=50&dofs=alpha_1,alpha_2&fault=flood"));
    try {
        parseDeviceUri(QStringLiteral("faketracker://?markers=99"), m_registry);
        QFAIL("accepted");
    } catch (const DeviceUriError& e) {
        QCOMPARE(QString::fromStdString(e.part()), QStringLiteral("query.markers"));
    }
}

void TestFakePlugins::exampleRigResolves() {
    const Rig rig = loadRigFile(kRig);
    QCOMPARE(rig.devices.size(), 3);
    QStringList kinds;
    for (const RigDevice& d : rig.devices) {
        const ResolvedDeviceUri r = parseDeviceUri(d.uri, m_registry);
        kinds << r.factory->kind();
        QCOMPARE(r.factory->probe(r.settings), Presence::Yes);
    }
    QCOMPARE(kinds, (QStringList{"simulator", "fakedrive", "faketracker"}));
}

void TestFakePlugins::exampleRigRuns() {
    const Rig rig = loadRigFile(kRig);
    const Robot robot = loadRobotFile(rig.robotPath(kRig).toStdString());
    std::unique_ptr<Device> drive, tracker;
    for (const RigDevice& d : rig.devices) {
        const ResolvedDeviceUri r = parseDeviceUri(d.uri, m_registry);
        if (d.hasRole(RigRole::Drive)) drive.reset(r.factory->create(r.settings));
        if (d.hasRole(RigRole::Tracker)) tracker.reset(r.factory->create(r.settings));
    }
    QVERIFY(drive && tracker);
    auto* dd = qobject_cast<DriveDevice*>(drive.get());
    QVERIFY2(dd, "the plugin's drive is not a DriveDevice");
    dd->setRobot(robot);
    dd->setDriveLimits(rig.driveLimits);
    QVERIFY(QMetaObject::invokeMethod(tracker.get(), "setRobotJson", Qt::DirectConnection,
                                      Q_ARG(QString, QString::fromStdString(robotToJson(robot)))));
    QVERIFY(dd->start());
    QVERIFY(tracker->start());
    bool reached = false;
    connect(dd, &DriveDevice::setpointReached, this, [&](SetpointId) { reached = true; });
    Configuration q = Configuration::home(2);
    q.alpha[0] = 0.1;
    dd->moveTo(q);
    QTRY_VERIFY_WITH_TIMEOUT(reached, kTimeoutMs);
    QCOMPARE(dd->actualConfiguration()->q.alpha[0], 0.1);
    QTRY_VERIFY_WITH_TIMEOUT(tracker->markers().size() > 0, kTimeoutMs);
    MarkerFrame f;
    QVERIFY(tracker->markers().tryPop(f));
    QCOMPARE(f.count, 4);
    QVERIFY(f.hostNs > 0);
    // On the robot's home line: the last marker at the inner tube's length along z.
    QVERIFY(std::abs(f.p_W[3].z() - robot.X_WB.apply(Vec3(0, 0, robot.tubes[0].length())).z()) <
            1e-12);
    // A limit of the rig refuses a set-point (alpha_1 within +-2 pi).
    QSignalSpy rejected(dd, &DriveDevice::setpointRejected);
    q.alpha[0] = 7.0;
    dd->moveTo(q);
    QCOMPARE(rejected.count(), 1);
    dd->stop();
    tracker->stop();
}

QTEST_GUILESS_MAIN(TestFakePlugins)
#include "tst_fake_plugins.moc"
