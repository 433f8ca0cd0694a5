// Rig files (ctr/devices/rig.h, docs/rig-format.md): the default rig, every example in
// resources/rigs loads (and is in the writer's layout), save/load round trips exactly, and each
// malformed rig is refused with its field path and reason.
#include <QtTest>

#include "qtest_ctr.h"  // QCOMPARE on ctrsense enums prints names (the toString trap)

#include <cstring>

#include "ctr/devices/device_uri.h"
#include "ctr/devices/rig.h"
#include "ctr/devices/simulator_device.h"

using namespace ctr;
using namespace ctr::devices;

namespace {

const QString kRigDir = QStringLiteral(CTRSENSE_SOURCE_DIR "/resources/rigs");

/// A rig with every field, and numbers that print long.
Rig fullRig() {
    Rig rig;
    rig.name = QString::fromUtf8("bench \xc2\xb7 \"two\" \\ tubes");
    rig.robot = QStringLiteral("../robots/robot-paper-two-tube.json");
    rig.devices = {
        RigDevice{"sensor", "jr3:///dev/jr3?rate_hz=8000&filter=1", {RigRole::Wrench}},
        RigDevice{"drive", "grbl:///dev/ttyUSB0?map=X:alpha_1,Y:alpha_2:2.5", {RigRole::Drive}},
        RigDevice{"camera 1", "faketracker://?rate_hz=120", {RigRole::Tracker}},
        RigDevice{
            QString::fromUtf8("cam\xc3\xa9ra 2"), "faketracker://?seed=2", {RigRole::Tracker}},
    };
    const double c = std::cos(0.3), s = std::sin(0.3);
    Mat3 R;
    R << c, -s, 0, s, c, 0, 0, 0, 1;
    rig.R_BS = R;
    rig.p_BS = Vec3(0.1 / 3.0, -0.0, 0.012);
    rig.tare = RigTare{Wrench{Vec3(0.1, -0.2, 1.0 / 3.0), Vec3(1e-5, 0, -2.5e-3)},
                       QStringLiteral("2025-03-14T09:26:53.589Z")};
    rig.setDriveLimits({Dof{Dof::Kind::Beta, 2}, -0.1, 0.0, 0.01});
    rig.setDriveLimits({Dof{Dof::Kind::Alpha, 1}, -2 * M_PI, 2 * M_PI, M_PI});
    rig.setDriveLimits({Dof{Dof::Kind::Alpha, 2}, -M_PI, M_PI, 1.0});
    rig.setDriveLimits({Dof{Dof::Kind::Beta, 1}, -0.15, -0.0, 0.005});
    return rig;
}

bool sameBits(double a, double b) {
    return std::memcmp(&a, &b, sizeof a) == 0;
}

template <typename M>
bool sameBits(const M& a, const M& b) {
    for (Eigen::Index i = 0; i < a.size(); ++i)
        if (!sameBits(a.data()[i], b.data()[i])) return false;
    return true;
}

QString readText(const QString& path) {
    QFile f(path);
    if (!f.open(QIODevice::ReadOnly)) return {};
    return QString::fromUtf8(f.readAll());
}

/// A minimal valid rig's JSON with `fields` spliced in after the name.
QString rigJson(const QString& fields) {
    return R"({"name": "r", )" + fields + "}";
}

}  // namespace

class TestRig : public QObject {
    Q_OBJECT
private slots:
    void defaultRig();
    void examplesLoad();
    void examplesAreInTheWritersLayout();
    void documentedExampleLoads();
    void roundTrip();
    void saveAndLoadFile();
    void driveLimitsInCsvOrder();
    void robotPathRelativeToTheRigFile();
    void calibrationOverridesTheRobots();
    void malformed_data();
    void malformed();
    void messagesAreShortLines();
    void unusableFiles();
    void codeBuiltRigsChecked();
};

void TestRig::defaultRig() {
    const Rig rig = Rig::defaultRig();
    QCOMPARE(rig.devices.size(), 1);
    const RigDevice& sim = rig.devices[0];
    QCOMPARE(sim.uri, QStringLiteral("sim://"));
    // (QVERIFY: QCOMPARE would print the roles with ctr::devices::toString, found by ADL.)
    QVERIFY(sim.roles == (QList<RigRole>{RigRole::Wrench, RigRole::Drive, RigRole::Tracker}));
    QCOMPARE(rig.deviceWithRole(RigRole::Wrench), &sim);
    QCOMPARE(rig.deviceWithRole(RigRole::Drive), &sim);
    QCOMPARE(rig.devicesWithRole(RigRole::Tracker).size(), 1);
    QVERIFY(rig.robot.isEmpty());
    QVERIFY(!rig.R_BS && !rig.p_BS && !rig.tare && rig.driveLimits.isEmpty());
    validateRig(rig);
    QCOMPARE(parseRig(rigToJson(rig)), rig);
    // Its device resolves with the simulator alone, to the simulator's defaults.
    SimulatorFactory factory;
    DeviceRegistry registry;
    registry.registerFactory(&factory);
    QCOMPARE(parseDeviceUri(rig.devices[0].uri, registry).settings, factory.defaultSettings());
}

void TestRig::examplesLoad() {
    const QStringList files = QDir(kRigDir).entryList({"*.json"}, QDir::Files, QDir::Name);
    QCOMPARE(files, QStringList({"loopback.json", "sim-fake-drive-tracker.json", "sim.json"}));
    for (const QString& name : files) {
        const QString path = kRigDir + "/" + name;
        const Rig rig = loadRigFile(path);
        // The robot it names loads.
        const QString robot = rig.robotPath(path);
        QCOMPARE(robot, QDir::cleanPath(CTRSENSE_SOURCE_DIR
                                        "/resources/robots/robot-paper-two-tube.json"));
        const Robot r = loadRobotFile(robot.toStdString());
        QCOMPARE(r.tubeCount(), 2);
        QVERIFY(applyRigCalibration(r, rig).sensor.R_BS.isIdentity());
    }
    const Rig sim = loadRigFile(kRigDir + "/sim.json");
    QVERIFY(sim.devices == Rig::defaultRig().devices);  // the default rig, with a robot file
    QCOMPARE(sim.name, Rig::defaultRig().name);

    const Rig fakes = loadRigFile(kRigDir + "/sim-fake-drive-tracker.json");
    QCOMPARE(fakes.devices.size(), 3);
    QCOMPARE(fakes.deviceWithRole(RigRole::Wrench)->uri,
             QStringLiteral("sim://?rate_hz=1000&marker_rate_hz=0"));
    QCOMPARE(fakes.deviceWithRole(RigRole::Drive)->name, QStringLiteral("drive"));
    QVERIFY(fakes.deviceWithRole(RigRole::Drive)->uri.startsWith("fakedrive://"));
    QVERIFY(fakes.deviceWithRole(RigRole::Tracker)->uri.startsWith("faketracker://"));
    QCOMPARE(fakes.driveLimits.size(), 4);
    QCOMPARE(fakes.limitsOf({Dof::Kind::Beta, 1})->min, -0.15);

    // The loopback rig: the fake Net F/T and the fake GRBL of scripts/loopback.sh.
    const Rig loopback = loadRigFile(kRigDir + "/loopback.json");
    QCOMPARE(loopback.devices.size(), 2);
    QVERIFY(loopback.deviceWithRole(RigRole::Wrench)->uri.startsWith("netft://127.0.0.1:49152?"));
    QCOMPARE(loopback.deviceWithRole(RigRole::Drive)->uri,
             QStringLiteral("grbl:///tmp/ctrsense-grbl?map=X:alpha_1,Y:alpha_2"));
    QCOMPARE(loopback.driveLimits.size(), 2);
    QCOMPARE(fakes.limitsOf({Dof::Kind::Alpha, 2})->maxSpeed, M_PI);
    QVERIFY(fakes.R_BS && fakes.R_BS->isIdentity(0));
}

void TestRig::examplesAreInTheWritersLayout() {
    // Saving an example rig unchanged gives the file back, byte for byte.
    for (const QString name : {"sim.json", "sim-fake-drive-tracker.json"}) {
        const QString path = kRigDir + "/" + name;
        QCOMPARE(QString::fromStdString(rigToJson(loadRigFile(path))), readText(path));
    }
}

void TestRig::documentedExampleLoads() {
    // The example of docs/rig-format.md, the first ```json block, is a valid rig.
    const QString doc = readText(CTRSENSE_SOURCE_DIR "/docs/rig-format.md");
    const qsizetype from = doc.indexOf("```json\n");
    QVERIFY(from >= 0);
    const qsizetype to = doc.indexOf("```", from + 8);
    const Rig rig = parseRig(doc.mid(from + 8, to - from - 8).toStdString(), "rig-format.md");
    QCOMPARE(rig.devices.size(), 3);
    QCOMPARE((*rig.p_BS)(2), 0.012);
    QCOMPARE(rig.tare->wrench_S.force(2), 1.37);
    QCOMPARE(rig.tare->takenAt, QStringLiteral("2025-03-14T09:26:53Z"));
    QCOMPARE(rig.limitsOf({Dof::Kind::Beta, 1})->maxSpeed, 0.01);
}

void TestRig::roundTrip() {
    const Rig rig = fullRig();
    const std::string text = rigToJson(rig);
    const Rig back = parseRig(text, "round-trip.json");
    QCOMPARE(back, rig);
    // Bit for bit: -0.0 and thirds survive.
    QVERIFY(sameBits(*back.R_BS, *rig.R_BS));
    QVERIFY(sameBits(*back.p_BS, *rig.p_BS));
    QVERIFY(std::signbit((*back.p_BS)(1)));
    QVERIFY(sameBits(back.tare->wrench_S.toVec6(), rig.tare->wrench_S.toVec6()));
    QVERIFY(std::signbit(back.limitsOf({Dof::Kind::Beta, 1})->max));
    QCOMPARE(rigToJson(back), text);  // a fixed point
    QVERIFY2(QString::fromStdString(text).contains(
                 R"("drive_limits": {)"
                 "\n"
                 R"(    "alpha_1": {"min_rad": -6.283185307179586, "max_rad": 6.283185307179586, )"
                 R"("max_speed_rad_s": 3.141592653589793},)"),
             text.c_str());
}

void TestRig::saveAndLoadFile() {
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    const QString path = dir.filePath("bench.json");
    const Rig rig = fullRig();
    saveRigFile(rig, path);
    QCOMPARE(loadRigFile(path), rig);
    // Overwritten atomically with another rig.
    saveRigFile(Rig::defaultRig(), path);
    QCOMPARE(loadRigFile(path), Rig::defaultRig());
    QVERIFY_THROWS_EXCEPTION(RigError, saveRigFile(rig, dir.filePath("no/such/dir/x.json")));
}

void TestRig::driveLimitsInCsvOrder() {
    Rig rig = fullRig();
    QStringList order;
    for (const DofLimits& l : rig.driveLimits) order << QString::fromStdString(l.dof.name());
    QCOMPARE(order, QStringList({"alpha_1", "beta_1", "alpha_2", "beta_2"}));
    rig.setDriveLimits({Dof{Dof::Kind::Alpha, 1}, -1, 1, 2});  // replaces
    QCOMPARE(rig.driveLimits.size(), 4);
    QCOMPARE(rig.limitsOf({Dof::Kind::Alpha, 1})->maxSpeed, 2.0);
    QVERIFY(!rig.limitsOf({Dof::Kind::Alpha, 3}));
    // A file's keys in any order, alpha_10-style sorting included, come out in CSV order.
    const Rig r = parseRig(rigJson(R"("devices": [{"name": "s", "uri": "sim://", "roles":
        ["wrench"]}], "drive_limits": {"beta_2": {"min_m": -0.1, "max_m": 0, "max_speed_m_s": 1},
        "alpha_8": {"min_rad": -1, "max_rad": 1, "max_speed_rad_s": 1},
        "alpha_2": {"min_rad": -1, "max_rad": 1, "max_speed_rad_s": 1}})")
                               .toStdString());
    QCOMPARE(r.driveLimits.size(), 3);
    QCOMPARE(r.driveLimits[0].dof, (Dof{Dof::Kind::Alpha, 2}));
    QCOMPARE(r.driveLimits[1].dof, (Dof{Dof::Kind::Beta, 2}));
    QCOMPARE(r.driveLimits[2].dof, (Dof{Dof::Kind::Alpha, 8}));
}

void TestRig::robotPathRelativeToTheRigFile() {
    Rig rig;
    rig.robot = QStringLiteral("../robots/r.json");
    QCOMPARE(rig.robotPath("/lab/rigs/bench.json"), QStringLiteral("/lab/robots/r.json"));
    rig.robot = QStringLiteral("r.json");
    QCOMPARE(rig.robotPath("/lab/rigs/bench.json"), QStringLiteral("/lab/rigs/r.json"));
    rig.robot = QStringLiteral("/abs//robots/./r.json");
    QCOMPARE(rig.robotPath("/lab/rigs/bench.json"), QStringLiteral("/abs/robots/r.json"));
    rig.robot.clear();
    QCOMPARE(rig.robotPath("/lab/rigs/bench.json"), QString());
}

void TestRig::calibrationOverridesTheRobots() {
    Robot robot = loadRobotFile(CTRSENSE_SOURCE_DIR "/resources/robots/robot-paper-two-tube.json");
    robot.sensor.p_BS = Vec3(0, 0, 0.5);
    robot.sensor.tare_S.force = Vec3(1, 2, 3);
    Rig rig = Rig::defaultRig();
    QVERIFY(sameBits(applyRigCalibration(robot, rig).sensor.p_BS, robot.sensor.p_BS));  // none
    const Rig full = fullRig();
    const Robot r = applyRigCalibration(robot, full);
    QVERIFY(sameBits(r.sensor.R_BS, *full.R_BS));
    QVERIFY(sameBits(r.sensor.p_BS, *full.p_BS));
    QVERIFY(sameBits(r.sensor.tare_S.toVec6(), full.tare->wrench_S.toVec6()));
    // Only what the rig has: a rig with a tare alone keeps the robot's p_BS.
    rig.tare = full.tare;
    const Robot t = applyRigCalibration(robot, rig);
    QCOMPARE(t.sensor.p_BS, Vec3(0, 0, 0.5));
    QCOMPARE(t.sensor.tare_S.force, full.tare->wrench_S.force);
}

void TestRig::malformed_data() {
    QTest::addColumn<QString>("json");
    QTest::addColumn<QString>("field");
    QTest::addColumn<QString>("reason");  // the start of the reason
    const QString sim = R"("devices": [{"name": "s", "uri": "sim://", "roles": ["wrench"]}])";
    QTest::newRow("not JSON") << R"({"name": )"
                              << ""
                              << "invalid JSON at byte 10: ";
    QTest::newRow("trailing bytes") << rigJson(sim) + " }"
                                    << ""
                                    << "invalid JSON at byte ";
    QTest::newRow("NUL after the document") << rigJson(sim) + QChar(0) + "x"
                                            << ""
                                            << "invalid JSON at byte 80: a NUL byte";
    QTest::newRow("top level array") << "[]"
                                     << ""
                                     << "top level must be an object, got array";
    QTest::newRow("unknown top field")
        << rigJson(sim + R"(, "colour": 1)") << "colour"
        << "unknown field (allowed: name, robot, devices, sensor, tare, drive_limits)";
    QTest::newRow("duplicate name") << R"({"name": "a", "name": "b", )" + sim + "}"
                                    << "name"
                                    << "duplicate field";
    QTest::newRow("missing name") << "{" + sim + "}"
                                  << "name"
                                  << "missing required field";
    QTest::newRow("name not a string") << R"({"name": 5, )" + sim + "}"
                                       << "name"
                                       << "string expected, got number";
    QTest::newRow("control character in name") << R"({"name": "a\u0007b", )" + sim + "}"
                                               << "name"
                                               << "holds a control character: 'a\\x07b'";
    QTest::newRow("empty robot") << rigJson(sim + R"(, "robot": "")") << "robot"
                                 << "must not be empty (leave the field out)";
    QTest::newRow("missing devices") << R"({"name": "r"})"
                                     << "devices"
                                     << "missing required field";
    QTest::newRow("no devices") << rigJson(R"("devices": [])") << "devices"
                                << "no device";
    QTest::newRow("devices object") << rigJson(R"("devices": {})") << "devices"
                                    << "array of devices expected, got object";
    QTest::newRow("device missing uri")
        << rigJson(R"("devices": [{"name": "s", "roles": ["wrench"]}])") << "devices[0].uri"
        << "missing required field";
    QTest::newRow("device unknown field")
        << rigJson(R"("devices": [{"name": "s", "uri": "sim://", "roles": ["wrench"], "url": 1}])")
        << "devices[0].url"
        << "unknown field (allowed: name, uri, roles)";
    QTest::newRow("bad URI") << rigJson(R"("devices": [{"name": "s", "uri": "sim:/x", "roles":
        ["wrench"]}])") << "devices[0].uri"
                             << "uri: '//' expected after 'sim:'";
    QTest::newRow("URI with a fragment")
        << rigJson(R"("devices": [{"name": "s", "uri": "sim://#x", "roles": ["wrench"]}])")
        << "devices[0].uri"
        << "fragment: not supported";
    QTest::newRow("unknown role")
        << rigJson(R"("devices": [{"name": "s", "uri": "sim://", "roles": ["wrench", "camera"]}])")
        << "devices[0].roles[1]"
        << "unknown role 'camera' (roles: wrench, drive, tracker)";
    QTest::newRow("role twice")
        << rigJson(R"("devices": [{"name": "s", "uri": "sim://", "roles": ["wrench", "wrench"]}])")
        << "devices[0].roles[1]"
        << "role wrench given twice";
    QTest::newRow("no roles") << rigJson(
                                     R"("devices": [{"name": "s", "uri": "sim://", "roles": []}])")
                              << "devices[0].roles"
                              << "no role";
    QTest::newRow("roles a string")
        << rigJson(R"("devices": [{"name": "s", "uri": "sim://", "roles": "wrench"}])")
        << "devices[0].roles"
        << "array of roles expected, got string";
    QTest::newRow("two wrench sources")
        << rigJson(R"("devices": [{"name": "a", "uri": "sim://", "roles": ["wrench"]},
                   {"name": "b", "uri": "jr3://", "roles": ["tracker", "wrench"]}])")
        << "devices[1].roles[1]"
        << "a second wrench source (devices[0] 'a' is one";
    QTest::newRow("two drives")
        << rigJson(R"("devices": [{"name": "a", "uri": "sim://", "roles": ["wrench", "drive"]},
                   {"name": "b", "uri": "grbl://", "roles": ["drive"]}])")
        << "devices[1].roles[0]"
        << "a second drive (devices[0] 'a' is one";
    QTest::newRow("no wrench source")
        << rigJson(R"("devices": [{"name": "a", "uri": "grbl://", "roles": ["drive"]}])")
        << "devices"
        << "no device has the role wrench";
    QTest::newRow("names repeated")
        << rigJson(R"("devices": [{"name": "a", "uri": "sim://", "roles": ["wrench"]},
                   {"name": "a", "uri": "faketracker://", "roles": ["tracker"]}])")
        << "devices[1].name"
        << "name 'a' is taken by devices[0]";
    QTest::newRow("empty device name")
        << rigJson(R"("devices": [{"name": "", "uri": "sim://", "roles": ["wrench"]}])")
        << "devices[0].name"
        << "must not be empty";
    QTest::newRow("rotation not orthonormal")
        << rigJson(sim + R"(, "sensor": {"rotation_base_from_sensor":
                             [[1, 0, 0], [0, 1, 0.01], [0, 0, 1]]})")
        << "sensor.rotation_base_from_sensor"
        << "not orthonormal: max |R^T R - I| = 0.01";
    QTest::newRow("reflection") << rigJson(sim + R"(, "sensor": {"rotation_base_from_sensor":
                             [[-1, 0, 0], [0, 1, 0], [0, 0, 1]]})")
                                << "sensor.rotation_base_from_sensor"
                                << "is a reflection (det = -1)";
    QTest::newRow("rotation 2x3")
        << rigJson(sim + R"(, "sensor": {"rotation_base_from_sensor": [[1, 0, 0], [0, 1, 0]]})")
        << "sensor.rotation_base_from_sensor"
        << "3x3 array of arrays (row-major) expected, got array of 2";
    QTest::newRow("rotation element") << rigJson(sim + R"(, "sensor": {"rotation_base_from_sensor":
                             [[1, 0, 0], [0, 1, "0"], [0, 0, 1]]})")
                                      << "sensor.rotation_base_from_sensor[1][2]"
                                      << "number expected, got string";
    QTest::newRow("sensor R_SB name")
        << rigJson(sim + R"(, "sensor": {"R_SB": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]})")
        << "sensor.R_SB"
        << "unknown field (allowed: rotation_base_from_sensor, translation_base_from_sensor)";
    QTest::newRow("translation far")
        << rigJson(sim + R"(, "sensor": {"translation_base_from_sensor": [0, 0, 12]})")
        << "sensor.translation_base_from_sensor"
        << "|p| = 12 m is more than 10 m";
    QTest::newRow("tare of five") << rigJson(sim +
                                             R"(, "tare": {"wrench_s": [0, 0, 0, 0, 0], "taken_at":
                             "2025-03-14T09:26:53Z"})")
                                  << "tare.wrench_s"
                                  << "array of 6 numbers expected, got array of 5";
    QTest::newRow("tare too large")
        << rigJson(sim + R"(, "tare": {"wrench_s": [0, 0, 2e5, 0, 0, 0], "taken_at":
                             "2025-03-14T09:26:53Z"})")
        << "tare.wrench_s"
        << "|f| = 200000 N is more than 100000 N";
    QTest::newRow("tare time with an offset")
        << rigJson(sim + R"(, "tare": {"wrench_s": [0, 0, 0, 0, 0, 0], "taken_at":
                             "2025-03-14T09:26:53+01:00"})")
        << "tare.taken_at"
        << "'2025-03-14T09:26:53+01:00' is not an ISO-8601 UTC time (YYYY-MM-DDThh:mm:ssZ)";
    QTest::newRow("tare on 30 February")
        << rigJson(sim + R"(, "tare": {"wrench_s": [0, 0, 0, 0, 0, 0], "taken_at":
                             "2025-02-30T00:00:00Z"})")
        << "tare.taken_at"
        << "'2025-02-30T00:00:00Z' is not an ISO-8601 UTC time";
    QTest::newRow("tare without its time")
        << rigJson(sim + R"(, "tare": {"wrench_s": [0, 0, 0, 0, 0, 0]})") << "tare.taken_at"
        << "missing required field";
    QTest::newRow("limits of an unknown DOF")
        << rigJson(sim + R"(, "drive_limits": {"gamma_1": {}})") << "drive_limits.gamma_1"
        << "unknown DOF (alpha_1..alpha_8, beta_1..beta_8)";
    QTest::newRow("alpha limits in metres")
        << rigJson(sim + R"(, "drive_limits": {"alpha_1": {"min_m": -1, "max_m": 0,
                             "max_speed_m_s": 1}})")
        << "drive_limits.alpha_1.max_m"  // the first unknown field by name
        << "unknown field (allowed: min_rad, max_rad, max_speed_rad_s)";
    QTest::newRow("limit missing")
        << rigJson(sim + R"(, "drive_limits": {"beta_1": {"min_m": -0.1, "max_m": 0}})")
        << "drive_limits.beta_1.max_speed_m_s"
        << "missing required field";
    QTest::newRow("min above max")
        << rigJson(sim + R"(, "drive_limits": {"alpha_1": {"min_rad": 1, "max_rad": -1,
                             "max_speed_rad_s": 1}})")
        << "drive_limits.alpha_1.max_rad"
        << "-1 rad is below min_rad (1 rad)";
    QTest::newRow("zero speed")
        << rigJson(sim + R"(, "drive_limits": {"beta_1": {"min_m": -0.1, "max_m": 0,
                             "max_speed_m_s": 0}})")
        << "drive_limits.beta_1.max_speed_m_s"
        << "must be > 0";
    QTest::newRow("beta past the base")
        << rigJson(sim + R"(, "drive_limits": {"beta_1": {"min_m": -0.1, "max_m": 0.01,
                             "max_speed_m_s": 0.01}})")
        << "drive_limits.beta_1.max_m"
        << "0.01 m is outside -5..0 m";
    QTest::newRow("limit a bool")
        << rigJson(sim + R"(, "drive_limits": {"alpha_1": {"min_rad": true, "max_rad": 1,
                             "max_speed_rad_s": 1}})")
        << "drive_limits.alpha_1.min_rad"
        << "number expected, got boolean";
    QTest::newRow("duplicate nested field")
        << rigJson(sim + R"(, "drive_limits": {"alpha_1": {"min_rad": -1, "min_rad": 1}})")
        << "drive_limits.alpha_1.min_rad"
        << "duplicate field";
    QTest::newRow("number overflow") << rigJson(sim + R"(, "tare": {"wrench_s": [1e400]})") << ""
                                     << "invalid JSON: ";
    // The path names the deepest array that was still allowed (its own index not yet counted).
    QTest::newRow("nested too deep")
        << rigJson(sim + ", \"sensor\": " + QString(70, '['))
        << "sensor" + QString("[0]").repeated(62) << "nested deeper than 64 levels";
}

void TestRig::malformed() {
    QFETCH(QString, json);
    QFETCH(QString, field);
    QFETCH(QString, reason);
    try {
        parseRig(json.toStdString(), "bad.json");
        QFAIL("parseRig() should have thrown");
    } catch (const RigError& e) {
        QCOMPARE(QString::fromStdString(e.field()), field);
        QVERIFY2(QString::fromStdString(e.reason()).startsWith(reason), e.what());
        QCOMPARE(e.file(), std::string("bad.json"));
        const QString expected = "bad.json: " + (field.isEmpty() ? QString() : field + ": ") +
                                 QString(e.reason().c_str());
        QCOMPARE(QString::fromStdString(e.what()), expected);
    }
}

void TestRig::messagesAreShortLines() {
    // User text (a 100 kB key, a URI with escapes, a long token) never reaches a message whole.
    const QString big(100000, 'k');
    const QStringList inputs = {
        rigJson(R"(")" + big + R"(": 1)"),
        rigJson(R"("devices": [{"name": "s", "uri": "sim://?x=\u001b[2J)" + big +
                R"(", "roles": ["wrench"]}])"),
        R"({"name": ")" + big,
        R"({"name": "r", "devices": [{"name": ")" + big +
            R"(", "uri": "sim://", "roles": ["wrench"]}]})",
        "{\"name\": tru\x7f" + big + "}",
    };
    for (const QString& input : inputs) {
        try {
            parseRig(input.toStdString(), "big.json");
            QFAIL("accepted");
        } catch (const RigError& e) {
            const std::string what = e.what();
            QVERIFY2(what.size() < 700, what.substr(0, 700).c_str());
            for (const char c : what)
                QVERIFY2(static_cast<unsigned char>(c) >= 0x20 && c != 0x7f, e.what());
        }
    }
}

void TestRig::unusableFiles() {
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    const auto reasonFor = [](const QString& path) -> QString {
        try {
            loadRigFile(path);
            return {};
        } catch (const RigError& e) {
            if (e.file() != path.toStdString()) return QStringLiteral("wrong file in the message");
            return QString::fromStdString(e.reason());
        }
    };
    QVERIFY(reasonFor(dir.filePath("missing.json")).contains("No such file"));
    QVERIFY(reasonFor(dir.path()).contains("directory"));
    QFile big(dir.filePath("big.json"));
    QVERIFY(big.open(QIODevice::WriteOnly));
    QVERIFY(big.resize(17 << 20));  // sparse: no disk used
    big.close();
    QCOMPARE(reasonFor(big.fileName()),
             QStringLiteral("17825792 bytes, more than the 16 MiB limit"));
    QVERIFY(reasonFor("/dev/zero").contains("device"));
}

void TestRig::codeBuiltRigsChecked() {
    const auto refused = [](const Rig& rig, const char* field) {
        try {
            validateRig(rig, "code");
            return false;
        } catch (const RigError& e) {
            if (e.field() != field) qWarning("%s", e.what());
            return e.field() == field;
        }
    };
    Rig unsorted = fullRig();
    std::swap(unsorted.driveLimits[0], unsorted.driveLimits[1]);
    QVERIFY(refused(unsorted, "drive_limits.alpha_1"));
    Rig nan = fullRig();
    nan.p_BS = Vec3(std::nan(""), 0, 0);
    QVERIFY(refused(nan, "sensor.translation_base_from_sensor"));
    Rig speed = fullRig();
    speed.driveLimits[0].maxSpeed = std::numeric_limits<double>::infinity();
    QVERIFY(refused(speed, "drive_limits.alpha_1.max_speed_rad_s"));
    Rig tube = Rig::defaultRig();
    tube.setDriveLimits({Dof{Dof::Kind::Alpha, 9}, -1, 1, 1});
    QVERIFY(refused(tube, "drive_limits"));
    Rig noName = Rig::defaultRig();
    noName.name.clear();
    QVERIFY(refused(noName, "name"));
    QVERIFY_THROWS_EXCEPTION(RigError, rigToJson(noName));
}

QTEST_GUILESS_MAIN(TestRig)
#include "tst_rig.moc"
