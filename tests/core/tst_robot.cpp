// Tests of the robot description: derived tube quantities, the JSON reader's rules (every one
// must name the field and the reason), the writer's exact round trip and the sensor calibration.

#include <QFile>
#include <QJsonArray>
#include <QJsonDocument>
#include <QJsonObject>
#include <QTemporaryDir>
#include <QtTest>

#include <random>

#include <cmath>
#include <cstdio>
#include <functional>
#include <future>
#include <limits>
#include <string>
#include <utility>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "ctr/robot.h"
#include "ctr/text.h"

using ctr::Mat3;
using ctr::Robot;
using ctr::RobotError;
using ctr::Vec3;
using ctr::Wrench;

using RobotEdit = std::function<void(Robot&)>;
Q_DECLARE_METATYPE(RobotEdit)
Q_DECLARE_METATYPE(ctr::Vec3)

namespace {

constexpr double kPi = 3.14159265358979323846;
const QString kPaperRobot =
    QStringLiteral(CTRSENSE_SOURCE_DIR "/resources/robots/robot-paper-two-tube.json");
const QString kNitinolRobot =
    QStringLiteral(CTRSENSE_SOURCE_DIR "/resources/robots/robot-nitinol-three-tube.json");

std::string str(const QString& s) {
    return s.toStdString();
}

bool closeRelative(double actual, double expected, double tolerance) {
    return std::abs(actual - expected) <= tolerance * std::abs(expected);
}

QString number(double v) {
    return QString::number(v, 'g', 17);
}

/// The paper robot as a JSON object, with sensor and base_pose blocks added so that every level
/// of the schema is present for the malformed variants to break.
QJsonObject validObject() {
    QFile file(kPaperRobot);
    if (!file.open(QIODevice::ReadOnly)) qFatal("cannot open %s", qPrintable(kPaperRobot));
    QJsonObject root = QJsonDocument::fromJson(file.readAll()).object();
    const QJsonArray identity{QJsonArray{1, 0, 0}, QJsonArray{0, 1, 0}, QJsonArray{0, 0, 1}};
    root[QStringLiteral("sensor")] =
        QJsonObject{{QStringLiteral("rotation_base_from_sensor"), identity},
                    {QStringLiteral("translation_base_from_sensor"), QJsonArray{0, 0, 0.05}},
                    {QStringLiteral("tare"), QJsonArray{0, 0, 0, 0, 0, 0}}};
    root[QStringLiteral("base_pose")] = QJsonObject{
        {QStringLiteral("position"), QJsonArray{0, 0, 0}}, {QStringLiteral("rotation"), identity}};
    return root;
}

QByteArray text(const QJsonObject& root) {
    return QJsonDocument(root).toJson();
}

/// Sets (or, with an undefined value, removes) a field of the top-level object.
QJsonObject withTop(QJsonObject root, const QString& key, const QJsonValue& value) {
    if (value.isUndefined()) {
        root.remove(key);
    } else {
        root[key] = value;
    }
    return root;
}

/// Sets (or removes) a field of one block: "sensor", "base_pose".
QJsonObject withBlock(QJsonObject root, const QString& block, const QString& key,
                      const QJsonValue& value) {
    return withTop(root, block, withTop(root[block].toObject(), key, value));
}

/// Sets (or removes) a field of tube `index` (0 = innermost).
QJsonObject withTube(QJsonObject root, int index, const QString& key, const QJsonValue& value) {
    QJsonArray tubes = root[QStringLiteral("tubes")].toArray();
    tubes[index] = withTop(tubes[index].toObject(), key, value);
    return withTop(root, QStringLiteral("tubes"), tubes);
}

QJsonArray matrix(const Mat3& m) {
    QJsonArray rows;
    for (int r = 0; r < 3; ++r) rows.append(QJsonArray{m(r, 0), m(r, 1), m(r, 2)});
    return rows;
}

/// Every field that differs between a and b, compared exactly (the round trip must be lossless).
QStringList differences(const Robot& a, const Robot& b) {
    QStringList out;
    const auto cmp = [&out](const QString& field, double x, double y) {
        if (!(x == y) && !(std::isnan(x) && std::isnan(y))) {
            out << QStringLiteral("%1: %2 != %3").arg(field, number(x), number(y));
        }
    };
    const auto cmpMat = [&](const QString& field, const auto& x, const auto& y) {
        for (Eigen::Index r = 0; r < x.rows(); ++r) {
            for (Eigen::Index c = 0; c < x.cols(); ++c) {
                cmp(QStringLiteral("%1(%2,%3)").arg(field).arg(r).arg(c), x(r, c), y(r, c));
            }
        }
    };
    if (a.name != b.name) out << QStringLiteral("name");
    if (a.tubes.size() != b.tubes.size()) return out << QStringLiteral("tube count");
    for (std::size_t i = 0; i < a.tubes.size(); ++i) {
        const ctr::Tube& x = a.tubes[i];
        const ctr::Tube& y = b.tubes[i];
        const QString t = QStringLiteral("tubes[%1].").arg(i);
        if (x.name != y.name) out << t + QStringLiteral("name");
        cmp(t + "outer_diameter", x.outerDiameter, y.outerDiameter);
        cmp(t + "inner_diameter", x.innerDiameter, y.innerDiameter);
        cmp(t + "straight_length", x.straightLength, y.straightLength);
        cmp(t + "curved_length", x.curvedLength, y.curvedLength);
        cmp(t + "curvature", x.curvature, y.curvature);
        cmp(t + "youngs_modulus", x.youngsModulus, y.youngsModulus);
        cmp(t + "poisson_ratio", x.poissonRatio, y.poissonRatio);
        cmp(t + "density", x.density, y.density);
        cmp(t + "max_strain", x.maxStrain, y.maxStrain);
    }
    cmpMat(QStringLiteral("R_BS"), a.sensor.R_BS, b.sensor.R_BS);
    cmpMat(QStringLiteral("p_BS"), a.sensor.p_BS, b.sensor.p_BS);
    cmpMat(QStringLiteral("tare_S"), a.sensor.tare_S.toVec6(), b.sensor.tare_S.toVec6());
    cmpMat(QStringLiteral("X_WB.p"), a.X_WB.p, b.X_WB.p);
    cmpMat(QStringLiteral("X_WB.R"), a.X_WB.R, b.X_WB.R);
    cmpMat(QStringLiteral("gravity_W"), a.gravity_W, b.gravity_W);
    return out;
}

/// A robot whose every field differs from the defaults, with values whose shortest decimal form
/// has 17 digits, so that a writer that loses a bit is caught.
Robot unusualRobot() {
    Robot r = ctr::loadRobotFile(str(kPaperRobot));
    // Brackets, a newline and escapes inside a string must survive the writer's array folding.
    r.name = "round trip \"quoted\" [1,\n 2] \\ \xC3\xBC\xC3\xB1\xC3\xAF";
    r.tubes[0].curvature = 0.1 + 0.2;
    r.tubes[0].innerDiameter = 1.0 / 3.0 * 1e-3;
    r.tubes[1].youngsModulus = 2.0 / 3.0 * 1e9;
    r.tubes[1].poissonRatio = 0.5;
    r.tubes[1].density = 0.0;
    r.tubes[1].maxStrain = 0.07 / 3.0;  // 0.023333333333333334: 17 digits
    r.sensor.R_BS = Eigen::AngleAxisd(0.3, Vec3(1, 2, 3).normalized()).toRotationMatrix();
    r.sensor.p_BS = Vec3(0.01, -0.02, 1e-300);
    r.sensor.tare_S = Wrench{Vec3(0.1, -0.2, 5e-7), Vec3(1e-3, 2e-3, -3e-3)};
    r.X_WB.p = Vec3(1.0 / 7.0, -2.5, 9.8765432109876e-10);  // within 10 m (issue 8)
    r.X_WB.R = Eigen::AngleAxisd(-2.0, Vec3(0, 1, 1).normalized()).toRotationMatrix();
    r.gravity_W = Vec3(0.0, -9.80665, -0.0);
    return r;
}

}  // namespace

class TestRobot : public QObject {
    Q_OBJECT

private slots:
    void tubeFormulas();
    void examplePaperRobot();
    void exampleNitinolRobot();
    void malformed_data();
    void malformed();
    void unknownField_data();
    void unknownField();
    void optionalBlocks();
    void validateInCode_data();
    void validateInCode();
    void errorMessage();
    void roundTrip();
    void saveLoadRoundTrip();
    void saveErrors();
    void loadErrors();
    void toBaseHandComputed();
    void tareOffsetRemovesABaseWrench();
    void toBaseIndependentRoute_data();
    void toBaseIndependentRoute();

    // Issue 8: trustworthy results under bad input.
    void maxStrainExamples_data();
    void maxStrainExamples();
    void maxStrainOptional();
    void plausibleRanges_data();
    void plausibleRanges();
    void plausibleBoundsAccepted_data();
    void plausibleBoundsAccepted();
    void trailingBytes_data();
    void trailingBytes();
    void messagesQuoteExcerpts_data();
    void messagesQuoteExcerpts();
    void manyKeys();
    void deepNesting();
    void deepDuplicatePath();
    void inputFiles_data();
    void inputFiles();
    void sizeCap();
};

void TestRobot::tubeFormulas() {
    ctr::Tube t;
    t.outerDiameter = 0.002;
    t.innerDiameter = 0.001;
    t.youngsModulus = 50e9;
    t.poissonRatio = 0.25;
    t.density = 6000;
    // I = pi (16 - 1) 1e-12 / 64, A = pi (4 - 1) 1e-6 / 4.
    QVERIFY(closeRelative(t.secondMoment(), kPi * 15e-12 / 64.0, 1e-14));
    QVERIFY(closeRelative(t.polarMoment(), kPi * 30e-12 / 64.0, 1e-14));
    QVERIFY(closeRelative(t.area(), kPi * 3e-6 / 4.0, 1e-14));
    QVERIFY(closeRelative(t.shearModulus(), 20e9, 1e-14));
    QVERIFY(closeRelative(t.massPerLength(), 6000 * kPi * 3e-6 / 4.0, 1e-14));
}

void TestRobot::examplePaperRobot() {
    const Robot r = ctr::loadRobotFile(str(kPaperRobot));
    QCOMPARE(r.tubeCount(), 2);
    QCOMPARE(r.tubes[0].name, std::string("inner rod"));
    QCOMPARE(r.tubes[1].name, std::string("outer tube"));

    const ctr::Tube& rod = r.tubes[0];
    const double I1 = kPi * std::pow(0.0028, 4) / 64.0;
    QVERIFY2(closeRelative(rod.secondMoment(), I1, 1e-12), qPrintable(number(rod.secondMoment())));
    QVERIFY(closeRelative(rod.polarMoment(), 2.0 * I1, 1e-12));
    QVERIFY(closeRelative(rod.bendingStiffness(), 1.7e9 * I1, 1e-12));
    const double G = 1.7e9 / (2.0 * (1.0 + 0.35));
    QVERIFY(closeRelative(rod.shearModulus(), G, 1e-12));
    QVERIFY(closeRelative(rod.torsionalStiffness(), G * 2.0 * I1, 1e-12));
    const double A1 = kPi * 0.0028 * 0.0028 / 4.0;
    QVERIFY(closeRelative(rod.area(), A1, 1e-12));
    QVERIFY(closeRelative(rod.massPerLength(), 1140.0 * A1, 1e-12));
    QVERIFY(closeRelative(rod.length(), 0.1788 + 0.150, 1e-15));
    QCOMPARE(rod.curvature, 10.47);

    const ctr::Tube& tube = r.tubes[1];
    const double I2 = kPi * (std::pow(0.0051, 4) - std::pow(0.0034, 4)) / 64.0;
    QVERIFY(closeRelative(tube.secondMoment(), I2, 1e-12));
    const double A2 = kPi * (0.0051 * 0.0051 - 0.0034 * 0.0034) / 4.0;
    QVERIFY(closeRelative(tube.massPerLength(), 1140.0 * A2, 1e-12));

    // Absent blocks: identity calibration, identity base pose; gravity as given.
    QVERIFY(r.sensor.R_BS == Mat3::Identity());
    QVERIFY(r.sensor.p_BS == Vec3::Zero());
    QVERIFY(r.sensor.tare_S.toVec6() == ctr::Vec6::Zero());
    QVERIFY(r.X_WB.R == Mat3::Identity());
    QVERIFY(r.X_WB.p == Vec3::Zero());
    QVERIFY(r.gravity_W == Vec3(0, 0, -9.81));
    QVERIFY(r.gravity_B() == Vec3(0, 0, -9.81));
}

void TestRobot::exampleNitinolRobot() {
    const Robot r = ctr::loadRobotFile(str(kNitinolRobot));
    QCOMPARE(r.tubeCount(), 3);
    QCOMPARE(r.tubes[2].name, std::string("outer"));
    for (const ctr::Tube& t : r.tubes) {
        QCOMPARE(t.youngsModulus, 58e9);
        QVERIFY(closeRelative(t.shearModulus(), 58e9 / 2.66, 1e-12));
    }
    const double I1 = kPi * (std::pow(0.00092, 4) - std::pow(0.00080, 4)) / 64.0;
    QVERIFY(closeRelative(r.tubes[0].secondMoment(), I1, 1e-12));
    const double A3 = kPi * (0.0024 * 0.0024 - 0.0020 * 0.0020) / 4.0;
    QVERIFY(closeRelative(r.tubes[2].massPerLength(), 6450.0 * A3, 1e-12));
    // Innermost first: each tube fits inside the next.
    QVERIFY(r.tubes[0].outerDiameter <= r.tubes[1].innerDiameter);
    QVERIFY(r.tubes[1].outerDiameter <= r.tubes[2].innerDiameter);
}

void TestRobot::malformed_data() {
    QTest::addColumn<QByteArray>("json");
    QTest::addColumn<QString>("field");
    QTest::addColumn<QString>("reason");

    const QJsonObject ok = validObject();
    const QJsonValue remove(QJsonValue::Undefined);
    const QString tubes = QStringLiteral("tubes");
    const QString sensor = QStringLiteral("sensor");
    const QString basePose = QStringLiteral("base_pose");
    const QString rotS = QStringLiteral("rotation_base_from_sensor");
    const QJsonArray identity = matrix(Mat3::Identity());

    // Syntax and top level.
    QTest::newRow("truncated") << text(ok).left(40) << ""
                               << "invalid JSON at byte";
    QTest::newRow("trailing comma") << QByteArray(R"({"name": "a", "tubes": [],})") << ""
                                    << "invalid JSON";
    QTest::newRow("number overflow") << text(ok).replace("1140", "1e400") << ""
                                     << "overflow";
    QTest::newRow("top level array") << QByteArray("[1, 2]") << ""
                                     << "must be an object";
    QTest::newRow("empty text") << QByteArray("") << ""
                                << "invalid JSON";
    QTest::newRow("duplicate key")
        << QJsonDocument(ok)
               .toJson(QJsonDocument::Compact)
               .replace(R"("curvature":)", R"("curvature":1,"curvature":)")
        << "tubes[0].curvature"
        << "duplicate";

    // Required fields and their types.
    QTest::newRow("no name") << text(withTop(ok, "name", remove)) << "name"
                             << "missing";
    QTest::newRow("name number") << text(withTop(ok, "name", 3)) << "name"
                                 << "string expected";
    QTest::newRow("no tubes") << text(withTop(ok, tubes, remove)) << "tubes"
                              << "missing";
    QTest::newRow("tubes object") << text(withTop(ok, tubes, QJsonObject{})) << "tubes"
                                  << "array";
    QTest::newRow("tubes empty") << text(withTop(ok, tubes, QJsonArray{})) << "tubes"
                                 << "at least one";
    QJsonArray nine;
    for (int i = 0; i < 9; ++i) nine.append(ok[tubes].toArray()[0]);
    QTest::newRow("nine tubes") << text(withTop(ok, tubes, nine)) << "tubes"
                                << "at most 8";
    QJsonArray notObject = ok[tubes].toArray();
    notObject[0] = 5;
    QTest::newRow("tube not object") << text(withTop(ok, tubes, notObject)) << "tubes[0]"
                                     << "object expected";
    for (const char* key :
         {"name", "outer_diameter", "inner_diameter", "straight_length", "curved_length",
          "curvature", "youngs_modulus", "poisson_ratio", "density"}) {
        const QString k = QString::fromLatin1(key);
        QTest::addRow("tube without %s", key)
            << text(withTube(ok, 1, k, remove)) << "tubes[1]." + k << "missing required";
    }
    QTest::newRow("diameter as text")
        << text(withTube(ok, 1, "outer_diameter", "5 mm")) << "tubes[1].outer_diameter"
        << "number expected";
    QTest::newRow("modulus bool") << text(withTube(ok, 0, "youngs_modulus", true))
                                  << "tubes[0].youngs_modulus"
                                  << "number expected";
    QTest::newRow("density null") << text(withTube(ok, 0, "density", QJsonValue::Null))
                                  << "tubes[0].density"
                                  << "got null";
    QTest::newRow("tube name number") << text(withTube(ok, 0, "name", 1)) << "tubes[0].name"
                                      << "string expected";

    // Numeric rules.
    QTest::newRow("outer zero") << text(withTube(ok, 0, "outer_diameter", 0))
                                << "tubes[0].outer_diameter"
                                << "must be > 0";
    QTest::newRow("outer negative")
        << text(withTube(ok, 1, "outer_diameter", -0.0051)) << "tubes[1].outer_diameter"
        << "-0.0051";
    QTest::newRow("inner negative")
        << text(withTube(ok, 0, "inner_diameter", -1e-4)) << "tubes[0].inner_diameter"
        << "must be >= 0";
    QTest::newRow("inner = outer")
        << text(withTube(ok, 1, "inner_diameter", 0.0051)) << "tubes[1].inner_diameter"
        << "smaller than outer";
    QTest::newRow("inner > outer")
        << text(withTube(ok, 1, "inner_diameter", 0.006)) << "tubes[1].inner_diameter"
        << "got 0.006";
    QTest::newRow("straight zero")
        << text(withTube(ok, 0, "straight_length", 0)) << "tubes[0].straight_length"
        << "must be > 0";
    QTest::newRow("curved negative")
        << text(withTube(ok, 1, "curved_length", -0.1)) << "tubes[1].curved_length"
        << "must be > 0";
    QTest::newRow("curvature negative")
        << text(withTube(ok, 0, "curvature", -10.47)) << "tubes[0].curvature"
        << "must be >= 0";
    QTest::newRow("modulus zero") << text(withTube(ok, 1, "youngs_modulus", 0))
                                  << "tubes[1].youngs_modulus"
                                  << "must be > 0";
    QTest::newRow("poisson above 0.5")
        << text(withTube(ok, 0, "poisson_ratio", 0.5000001)) << "tubes[0].poisson_ratio"
        << "(-1, 0.5]";
    QTest::newRow("poisson -1") << text(withTube(ok, 0, "poisson_ratio", -1))
                                << "tubes[0].poisson_ratio"
                                << "(-1, 0.5]";
    QTest::newRow("density negative") << text(withTube(ok, 1, "density", -1)) << "tubes[1].density"
                                      << "must be >= 0";
    QTest::newRow("tube does not fit")
        << text(withTube(ok, 0, "outer_diameter", 0.0035)) << "tubes[0].outer_diameter"
        << "does not fit";
    // max_strain (issue 8): optional, a number in (0, 0.2].
    QTest::newRow("max_strain zero")
        << text(withTube(ok, 0, "max_strain", 0)) << "tubes[0].max_strain"
        << "must be in (0, 0.2], got 0";
    QTest::newRow("max_strain negative")
        << text(withTube(ok, 1, "max_strain", -0.01)) << "tubes[1].max_strain"
        << "must be in (0, 0.2], got -0.01";
    QTest::newRow("max_strain above 0.2")
        << text(withTube(ok, 1, "max_strain", 0.2000001)) << "tubes[1].max_strain"
        << "must be in (0, 0.2], got 0.2000001";
    QTest::newRow("max_strain percent")
        << text(withTube(ok, 0, "max_strain", 3)) << "tubes[0].max_strain"
        << "must be in (0, 0.2], got 3";
    QTest::newRow("max_strain text")
        << text(withTube(ok, 0, "max_strain", "3 %")) << "tubes[0].max_strain"
        << "number expected, got string";
    QTest::newRow("max_strain null")
        << text(withTube(ok, 0, "max_strain", QJsonValue::Null)) << "tubes[0].max_strain"
        << "got null";
    // 10.47 1/m on the 2.8 mm rod is a strain of 0.0147: fine at max_strain 0.03 (the file),
    // far past a max_strain of 0.007 (2 * 0.007 = 0.014 < 0.0147).
    QTest::newRow("curvature past max_strain")
        << text(withTube(ok, 0, "max_strain", 0.007)) << "tubes[0].curvature"
        << "far past what the tube's max_strain 0.007 allows";

    // Optional blocks.
    QTest::newRow("sensor array") << text(withTop(ok, sensor, QJsonArray{1})) << "sensor"
                                  << "object expected";
    Mat3 scaled = Mat3::Identity();
    scaled(2, 2) = 1.01;
    QTest::newRow("sensor scaled")
        << text(withBlock(ok, sensor, rotS, matrix(scaled))) << "sensor.rotation_base_from_sensor"
        << "not orthonormal";
    const Mat3 mirror = Eigen::Vector3d(1, 1, -1).asDiagonal();
    QTest::newRow("sensor reflection")
        << text(withBlock(ok, sensor, rotS, matrix(mirror))) << "sensor.rotation_base_from_sensor"
        << "reflection";
    QTest::newRow("sensor 2 rows")
        << text(withBlock(ok, sensor, rotS, QJsonArray{identity[0], identity[1]}))
        << "sensor.rotation_base_from_sensor"
        << "3x3";
    QTest::newRow("sensor flat") << text(withBlock(ok, sensor, rotS,
                                                   QJsonArray{1, 0, 0, 0, 1, 0, 0, 0, 1}))
                                 << "sensor.rotation_base_from_sensor"
                                 << "3x3";
    QTest::newRow("sensor row short")
        << text(withBlock(ok, sensor, rotS, QJsonArray{identity[0], QJsonArray{0, 1}, identity[2]}))
        << "sensor.rotation_base_from_sensor[1]"
        << "array of 3";
    QTest::newRow("sensor element text")
        << text(withBlock(ok, sensor, rotS,
                          QJsonArray{identity[0], QJsonArray{0, 1, "0"}, identity[2]}))
        << "sensor.rotation_base_from_sensor[1][2]"
        << "number expected";
    QTest::newRow("translation 2")
        << text(withBlock(ok, sensor, "translation_base_from_sensor", QJsonArray{0, 0}))
        << "sensor.translation_base_from_sensor"
        << "array of 3";
    QTest::newRow("tare 3") << text(withBlock(ok, sensor, "tare", QJsonArray{1, 2, 3}))
                            << "sensor.tare"
                            << "array of 6";
    QTest::newRow("tare text") << text(withBlock(ok, sensor, "tare", "zero")) << "sensor.tare"
                               << "got string";
    Mat3 sheared = Mat3::Identity();
    sheared(0, 1) = 1e-5;
    QTest::newRow("base rotation sheared")
        << text(withBlock(ok, basePose, "rotation", matrix(sheared))) << "base_pose.rotation"
        << "not orthonormal";
    QTest::newRow("base position text")
        << text(withBlock(ok, basePose, "position", "origin")) << "base_pose.position"
        << "array of 3";
    QTest::newRow("base pose number") << text(withTop(ok, basePose, 0)) << "base_pose"
                                      << "object expected";
    QTest::newRow("gravity number") << text(withTop(ok, "gravity", -9.81)) << "gravity"
                                    << "array of 3";
    QTest::newRow("gravity null element")
        << text(withTop(ok, "gravity", QJsonArray{0, 0, QJsonValue::Null})) << "gravity[2]"
        << "number expected";
}

void TestRobot::malformed() {
    QFETCH(QByteArray, json);
    QFETCH(QString, field);
    QFETCH(QString, reason);

    try {
        ctr::parseRobotJson(json.toStdString(), "variant.json");
        QFAIL("no RobotError thrown");
    } catch (const RobotError& e) {
        QCOMPARE(QString::fromStdString(e.file()), QStringLiteral("variant.json"));
        QCOMPARE(QString::fromStdString(e.field()), field);
        QVERIFY2(QString::fromStdString(e.reason()).contains(reason), e.what());
        QVERIFY2(QString::fromUtf8(e.what()).startsWith("variant.json: "), e.what());
    }
}

void TestRobot::unknownField_data() {
    QTest::addColumn<QByteArray>("json");
    QTest::addColumn<QString>("field");

    const QJsonObject ok = validObject();
    QTest::newRow("top") << text(withTop(ok, "gravty", QJsonArray{0, 0, -9.81})) << "gravty";
    QTest::newRow("tube") << text(withTube(ok, 1, "outer_diamter", 0.0051))
                          << "tubes[1].outer_diamter";
    QTest::newRow("sensor") << text(withBlock(ok, "sensor", "tare_force", QJsonArray{0, 0, 0}))
                            << "sensor.tare_force";
    QTest::newRow("base_pose") << text(withBlock(ok, "base_pose", "orientation", 0))
                               << "base_pose.orientation";
}

void TestRobot::unknownField() {
    QFETCH(QByteArray, json);
    QFETCH(QString, field);

    try {
        ctr::parseRobotJson(json.toStdString(), "typo.json");
        QFAIL("an unknown field was accepted");
    } catch (const RobotError& e) {
        QCOMPARE(QString::fromStdString(e.field()), field);
        QVERIFY2(QString::fromStdString(e.reason()).contains("unknown field"), e.what());
    }
}

void TestRobot::optionalBlocks() {
    // A sensor block with only a tare keeps the identity rotation and zero translation.
    QJsonObject root = validObject();
    root[QStringLiteral("sensor")] =
        QJsonObject{{QStringLiteral("tare"), QJsonArray{1, 2, 3, 0.4, 0.5, 0.6}}};
    root[QStringLiteral("base_pose")] =
        QJsonObject{{QStringLiteral("position"), QJsonArray{0.1, 0.2, 0.3}}};
    root.remove(QStringLiteral("gravity"));
    const Robot r = ctr::parseRobotJson(text(root).toStdString());
    QVERIFY(r.sensor.R_BS == Mat3::Identity());
    QVERIFY(r.sensor.p_BS == Vec3::Zero());
    QVERIFY(r.sensor.tare_S.force == Vec3(1, 2, 3));
    QVERIFY(r.sensor.tare_S.moment == Vec3(0.4, 0.5, 0.6));
    QVERIFY(r.X_WB.p == Vec3(0.1, 0.2, 0.3));
    QVERIFY(r.X_WB.R == Mat3::Identity());
    QVERIFY(r.gravity_W == Vec3(0, 0, -9.81));

    // Empty blocks are allowed too, and a rotation about z is accepted.
    root[QStringLiteral("sensor")] = QJsonObject{};
    const Mat3 Rz = Eigen::AngleAxisd(kPi / 2, Vec3::UnitZ()).toRotationMatrix();
    root[QStringLiteral("base_pose")] = QJsonObject{{QStringLiteral("rotation"), matrix(Rz)}};
    root[QStringLiteral("gravity")] = QJsonArray{0, 0, 0};
    const Robot r2 = ctr::parseRobotJson(text(root).toStdString());
    QVERIFY(r2.sensor.tare_S.toVec6() == ctr::Vec6::Zero());
    QVERIFY(r2.X_WB.R.isApprox(Rz, 1e-15));
    QVERIFY(r2.gravity_B() == Vec3::Zero());
}

void TestRobot::validateInCode_data() {
    QTest::addColumn<RobotEdit>("edit");
    QTest::addColumn<QString>("field");
    QTest::addColumn<QString>("reason");

    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double inf = std::numeric_limits<double>::infinity();
    QTest::newRow("curvature NaN")
        << RobotEdit([=](Robot& r) { r.tubes[0].curvature = nan; }) << "tubes[0].curvature"
        << "finite";
    QTest::newRow("modulus inf") << RobotEdit([=](Robot& r) { r.tubes[1].youngsModulus = inf; })
                                 << "tubes[1].youngs_modulus"
                                 << "finite";
    QTest::newRow("poisson NaN") << RobotEdit([=](Robot& r) { r.tubes[1].poissonRatio = nan; })
                                 << "tubes[1].poisson_ratio"
                                 << "finite";
    QTest::newRow("inner NaN") << RobotEdit([=](Robot& r) { r.tubes[1].innerDiameter = nan; })
                               << "tubes[1].inner_diameter"
                               << "finite";
    QTest::newRow("gravity inf") << RobotEdit([=](Robot& r) { r.gravity_W.y() = -inf; })
                                 << "gravity"
                                 << "finite";
    QTest::newRow("sensor p NaN") << RobotEdit([=](Robot& r) { r.sensor.p_BS.x() = nan; })
                                  << "sensor.translation_base_from_sensor"
                                  << "finite";
    QTest::newRow("tare NaN") << RobotEdit([=](Robot& r) { r.sensor.tare_S.moment.z() = nan; })
                              << "sensor.tare"
                              << "finite";
    QTest::newRow("sensor R NaN") << RobotEdit([=](Robot& r) { r.sensor.R_BS(1, 1) = nan; })
                                  << "sensor.rotation_base_from_sensor"
                                  << "finite";
    QTest::newRow("base p inf") << RobotEdit([=](Robot& r) { r.X_WB.p.z() = inf; })
                                << "base_pose.position"
                                << "finite";
    QTest::newRow("base R NaN") << RobotEdit([=](Robot& r) { r.X_WB.R(0, 2) = nan; })
                                << "base_pose.rotation"
                                << "finite";
    QTest::newRow("base R scaled")
        << RobotEdit([](Robot& r) { r.X_WB.R *= 1.001; }) << "base_pose.rotation"
        << "orthonormal";
    QTest::newRow("base R -I") << RobotEdit([](Robot& r) { r.X_WB.R = -Mat3::Identity(); })
                               << "base_pose.rotation"
                               << "reflection";
    QTest::newRow("no tubes") << RobotEdit([](Robot& r) { r.tubes.clear(); }) << "tubes"
                              << "at least one";
    QTest::newRow("inner > outer")
        << RobotEdit([](Robot& r) { r.tubes[0].innerDiameter = r.tubes[0].outerDiameter; })
        << "tubes[0].inner_diameter"
        << "smaller";
    QTest::newRow("wrong order") << RobotEdit([](Robot& r) { std::swap(r.tubes[0], r.tubes[1]); })
                                 << "tubes[0].outer_diameter"
                                 << "does not fit";
}

void TestRobot::validateInCode() {
    QFETCH(RobotEdit, edit);
    QFETCH(QString, field);
    QFETCH(QString, reason);

    Robot r = ctr::loadRobotFile(str(kPaperRobot));
    ctr::validateRobot(r, "gui");  // the unedited robot passes
    edit(r);
    try {
        ctr::validateRobot(r, "gui");
        QFAIL("no RobotError thrown");
    } catch (const RobotError& e) {
        QCOMPARE(QString::fromStdString(e.file()), QStringLiteral("gui"));
        QCOMPARE(QString::fromStdString(e.field()), field);
        QVERIFY2(QString::fromStdString(e.reason()).contains(reason), e.what());
    }
}

void TestRobot::errorMessage() {
    Robot r = ctr::loadRobotFile(str(kPaperRobot));
    r.tubes[1].outerDiameter = -0.001;
    try {
        ctr::validateRobot(r, "my.json");
        QFAIL("no RobotError thrown");
    } catch (const RobotError& e) {
        QCOMPARE(std::string(e.what()),
                 std::string("my.json: tubes[1].outer_diameter: must be > 0, "
                             "got -0.001"));
    }
    // Syntax errors give nlohmann's byte position: the 'x' is the 10th byte.
    try {
        ctr::parseRobotJson(R"({"name": x})", "my.json");
        QFAIL("no RobotError thrown");
    } catch (const RobotError& e) {
        QCOMPARE(e.field(), std::string());
        QVERIFY2(QString::fromStdString(e.reason()).startsWith("invalid JSON at byte 10: "),
                 e.what());
        QVERIFY2(QString::fromUtf8(e.what()).startsWith("my.json: invalid JSON"), e.what());
    }
}

void TestRobot::roundTrip() {
    const Robot r = unusualRobot();
    const std::string json = ctr::robotToJson(r);
    const Robot back = ctr::parseRobotJson(json, "round trip");
    const QStringList diff = differences(r, back);
    QVERIFY2(diff.isEmpty(), qPrintable(diff.join(QStringLiteral("; "))));
    // Pretty, 2-space indent, in the schema's order.
    QVERIFY(json.find("\n  \"name\": ") != std::string::npos);
    QVERIFY(json.find("\"name\"") < json.find("\"tubes\""));
    QVERIFY(json.find("\"tubes\"") < json.find("\"sensor\""));
    // Number arrays on one line, a rotation one row per line.
    QVERIFY(json.find("\n  \"gravity\": [0.0, -9.80665, -0.0]\n") != std::string::npos);
    QVERIFY(json.find("\"rotation\": [\n      [") != std::string::npos);
    // Writing again gives the same text: nothing drifts over repeated load/save.
    QCOMPARE(ctr::robotToJson(back), json);
}

void TestRobot::saveLoadRoundTrip() {
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    const std::string path = str(dir.filePath(QStringLiteral("robot.json")));
    Robot r = unusualRobot();
    ctr::saveRobotFile(r, path);
    QVERIFY(!QFile::exists(QString::fromStdString(path + ".tmp")));
    Robot back = ctr::loadRobotFile(path);
    QStringList diff = differences(r, back);
    QVERIFY2(diff.isEmpty(), qPrintable(diff.join(QStringLiteral("; "))));

    // Saving over an existing file replaces it.
    r.name = "second";
    r.tubes[0].curvature = 3.5;
    ctr::saveRobotFile(r, path);
    back = ctr::loadRobotFile(path);
    diff = differences(r, back);
    QVERIFY2(diff.isEmpty(), qPrintable(diff.join(QStringLiteral("; "))));
}

void TestRobot::saveErrors() {
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    const Robot good = ctr::loadRobotFile(str(kPaperRobot));

    const std::string noDir = str(dir.filePath(QStringLiteral("missing/robot.json")));
    try {
        ctr::saveRobotFile(good, noDir);
        QFAIL("saving into a missing directory succeeded");
    } catch (const RobotError& e) {
        QCOMPARE(e.file(), noDir);
        QCOMPARE(e.field(), std::string());
        QVERIFY2(QString::fromStdString(e.reason()).startsWith("cannot write file: "), e.what());
    }

    // An invalid robot is refused before anything is written.
    Robot bad = good;
    bad.tubes[0].density = -1;
    const std::string path = str(dir.filePath(QStringLiteral("bad.json")));
    try {
        ctr::saveRobotFile(bad, path);
        QFAIL("an invalid robot was saved");
    } catch (const RobotError& e) {
        QCOMPARE(e.file(), path);
        QCOMPARE(e.field(), std::string("tubes[0].density"));
    }
    QVERIFY(!QFile::exists(QString::fromStdString(path)));
    QVERIFY(!QFile::exists(QString::fromStdString(path + ".tmp")));
}

void TestRobot::loadErrors() {
    QTemporaryDir dir;
    QVERIFY(dir.isValid());

    const std::string missing = str(dir.filePath(QStringLiteral("nope.json")));
    try {
        ctr::loadRobotFile(missing);
        QFAIL("a missing file loaded");
    } catch (const RobotError& e) {
        QCOMPARE(e.file(), missing);
        QCOMPARE(e.field(), std::string());
        QVERIFY2(QString::fromStdString(e.reason()).startsWith("cannot open file: "), e.what());
        QVERIFY2(QString::fromStdString(e.reason()).contains("No such file"), e.what());
    }

    // A directory is refused before it is opened (issue 8; it used to fail on the read).
    try {
        ctr::loadRobotFile(str(dir.path()));
        QFAIL("a directory loaded");
    } catch (const RobotError& e) {
        QCOMPARE(e.field(), std::string());
        QCOMPARE(e.reason(), std::string("is a directory, not a regular file"));
    }

    // A rule broken inside a file names that file.
    const QString badPath = dir.filePath(QStringLiteral("bad.json"));
    QFile bad(badPath);
    QVERIFY(bad.open(QIODevice::WriteOnly));
    bad.write(text(withTube(validObject(), 1, "curvature", -1)));
    bad.close();
    try {
        ctr::loadRobotFile(str(badPath));
        QFAIL("a bad file loaded");
    } catch (const RobotError& e) {
        QCOMPARE(QString::fromStdString(e.file()), badPath);
        QCOMPARE(e.field(), std::string("tubes[1].curvature"));
        QVERIFY2(QString::fromUtf8(e.what()).startsWith(badPath + ": tubes[1].curvature: "),
                 e.what());
    }
}

// A base-frame tare folded into the sensor's bias removes exactly that wrench from toBase():
// random mountings, biases, readings and offsets; and the hand-computed mounting's inverse.
void TestRobot::tareOffsetRemovesABaseWrench() {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const auto vec = [&] { return Vec3(u(rng), u(rng), u(rng)); };
    for (int i = 0; i < 200; ++i) {
        ctr::SensorCalibration cal;
        cal.R_BS = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized().toRotationMatrix();
        cal.p_BS = 0.2 * vec();
        cal.tare_S = Wrench{5.0 * vec(), 0.5 * vec()};
        const Wrench raw{20.0 * vec(), 2.0 * vec()};
        const Wrench offset_B{3.0 * vec(), 0.3 * vec()};
        const Wrench before = cal.toBase(raw);
        const Wrench o_S = cal.tareOffset_S(offset_B);
        cal.tare_S.force += o_S.force;
        cal.tare_S.moment += o_S.moment;
        const Wrench after = cal.toBase(raw);
        QVERIFY((after.force - (before.force - offset_B.force)).norm() < 1e-13);
        QVERIFY((after.moment - (before.moment - offset_B.moment)).norm() < 1e-13);
    }
    // By hand: S turned 90 deg about z at (0.1, 0.2, 0.3) m. A base force (0, 1, 0) N is (1, 0, 0)
    // in S; the base moment (0, 0, 0) - p x f_B = -(-0.3, 0, 0.1) = (0.3, 0, -0.1), in S
    // (x_S = y_B, y_S = -x_B): (0, -0.3, -0.1).
    ctr::SensorCalibration cal;
    cal.R_BS = Eigen::AngleAxisd(kPi / 2, Vec3::UnitZ()).toRotationMatrix();
    cal.p_BS = Vec3(0.1, 0.2, 0.3);
    const Wrench o_S = cal.tareOffset_S(Wrench{Vec3(0, 1, 0), Vec3::Zero()});
    QVERIFY((o_S.force - Vec3(1, 0, 0)).norm() < 1e-15);
    QVERIFY((o_S.moment - Vec3(0, -0.3, -0.1)).norm() < 1e-15);
}

void TestRobot::toBaseHandComputed() {
    // S is B turned 90 deg about z (x_S = y_B, y_S = -x_B), its origin at (0.1, 0.2, 0.3) m.
    ctr::SensorCalibration cal;
    cal.R_BS = Eigen::AngleAxisd(kPi / 2, Vec3::UnitZ()).toRotationMatrix();
    cal.p_BS = Vec3(0.1, 0.2, 0.3);
    cal.tare_S = Wrench{Vec3(1, 0, 0), Vec3(0, 0, 0.5)};
    const Wrench raw{Vec3(3, 2, 1), Vec3(0.1, 0.2, 0.3)};

    const Wrench w = cal.toBase(raw);
    // f_S - tare = (2, 2, 1) -> f_B = (-2, 2, 1).
    // m_S - tare = (0.1, 0.2, -0.2) -> (-0.2, 0.1, -0.2); p x f_B = (-0.4, -0.7, 0.6).
    const Vec3 f_B(-2, 2, 1);
    const Vec3 m_B(-0.6, -0.6, 0.4);
    QVERIFY2((w.force - f_B).cwiseAbs().maxCoeff() < 1e-14, qPrintable(number(w.force.norm())));
    QVERIFY2((w.moment - m_B).cwiseAbs().maxCoeff() < 1e-14,
             qPrintable(number((w.moment - m_B).norm())));

    // The default calibration passes readings through.
    const Wrench same = ctr::SensorCalibration{}.toBase(raw);
    QVERIFY(same.force == raw.force && same.moment == raw.moment);
}

void TestRobot::toBaseIndependentRoute_data() {
    QTest::addColumn<double>("angle");  // rad, of R_BS
    QTest::addColumn<Vec3>("axis");
    QTest::addColumn<Vec3>("p_BS");
    QTest::addColumn<Vec3>("force_S");  // applied at point c_S, plus a couple
    QTest::addColumn<Vec3>("c_S");
    QTest::addColumn<Vec3>("couple_S");
    QTest::addColumn<Vec3>("tareForce");
    QTest::addColumn<Vec3>("tareMoment");

    QTest::newRow("identity") << 0.0 << Vec3(0, 0, 1) << Vec3(0, 0, 0) << Vec3(1, 2, 3)
                              << Vec3(0, 0, 0.3) << Vec3(0, 0, 0) << Vec3(0, 0, 0) << Vec3(0, 0, 0);
    QTest::newRow("z 90, offset") << kPi / 2 << Vec3(0, 0, 1) << Vec3(0.1, 0.2, 0.3)
                                  << Vec3(0, -1, 0.5) << Vec3(0.05, 0, 0.2) << Vec3(0, 0, 0.01)
                                  << Vec3(0.3, 0, 0) << Vec3(0, 0.02, 0);
    QTest::newRow("oblique") << 2.1 << Vec3(1, -2, 0.5) << Vec3(-0.03, 0.07, -0.12)
                             << Vec3(4, -3, 2) << Vec3(0.1, 0.3, -0.2) << Vec3(0.5, -0.1, 0.2)
                             << Vec3(-1.5, 0.2, 9.0) << Vec3(0.05, -0.04, 0.03);
    QTest::newRow("flipped") << kPi << Vec3(1, 0, 0) << Vec3(0, 0, -0.05) << Vec3(0, 0, -2)
                             << Vec3(0.02, -0.01, 0.25) << Vec3(0, 0, 0) << Vec3(0, 0, 0.1)
                             << Vec3(0, 0, 0);
}

void TestRobot::toBaseIndependentRoute() {
    QFETCH(double, angle);
    QFETCH(Vec3, axis);
    QFETCH(Vec3, p_BS);
    QFETCH(Vec3, force_S);
    QFETCH(Vec3, c_S);
    QFETCH(Vec3, couple_S);
    QFETCH(Vec3, tareForce);
    QFETCH(Vec3, tareMoment);

    ctr::SensorCalibration cal;
    cal.R_BS = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
    cal.p_BS = p_BS;
    cal.tare_S = Wrench{tareForce, tareMoment};
    // The sensor reads the load about its own origin, plus its bias.
    const Wrench raw{force_S + tareForce, c_S.cross(force_S) + couple_S + tareMoment};
    const Wrench w = cal.toBase(raw);

    // Independent route: move the point of application into B and take the moment there.
    const Vec3 c_B = p_BS + cal.R_BS * c_S;
    const Vec3 f_B = cal.R_BS * force_S;
    const Vec3 m_B = c_B.cross(f_B) + cal.R_BS * couple_S;
    // Values are O(10) N and N·m: 1e-12 leaves room for a few roundings only.
    QVERIFY2((w.force - f_B).cwiseAbs().maxCoeff() < 1e-12,
             qPrintable(number((w.force - f_B).norm())));
    QVERIFY2((w.moment - m_B).cwiseAbs().maxCoeff() < 1e-12,
             qPrintable(number((w.moment - m_B).norm())));
}

// ---- Issue 8 ---------------------------------------------------------------------------------

namespace {

/// Runs `load` on its own thread and waits at most 5 s. If it has not returned by then (it
/// blocked on the FIFO at `fifo`), the FIFO's write end is opened and closed so that the
/// reader gets EOF and the test can end; the result is then false.
template <class F>
bool returnsPromptly(F load, const std::string& fifo) {
    auto done = std::async(std::launch::async, load);
    if (done.wait_for(std::chrono::seconds(5)) == std::future_status::ready) {
        done.get();
        return true;
    }
    const int fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
    if (fd >= 0) ::close(fd);
    done.wait();
    return false;
}

void writeFile(const QString& path, const QByteArray& bytes) {
    QFile f(path);
    if (!f.open(QIODevice::WriteOnly | QIODevice::Truncate))
        qFatal("cannot write %s", qPrintable(path));
    f.write(bytes);
}

/// The RobotError that loading `path` throws (field and reason), or "no error".
std::pair<std::string, std::string> loadError(const std::string& path) {
    try {
        ctr::loadRobotFile(path);
    } catch (const RobotError& e) {
        return {e.field(), e.reason()};
    }
    return {"", "no error"};
}

bool hasControlBytes(const std::string& text) {
    for (const char c : text) {
        if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) return true;
    }
    return false;
}

}  // namespace

void TestRobot::maxStrainExamples_data() {
    QTest::addColumn<QString>("file");
    QTest::addColumn<double>("maxStrain");  // every tube of the file
    // Nylon (PA12) yields at about 4-5 % strain: 3 % leaves a margin. Superelastic NiTi
    // recovers about 8 %; 6 % is the usual design limit for repeated bending.
    QTest::newRow("paper two-tube") << "robot-paper-two-tube.json" << 0.03;
    // Table 1's shorter outer tubes (issue 11, study table5).
    QTest::newRow("paper two-tube, 75 mm") << "robot-paper-two-tube-75.json" << 0.03;
    QTest::newRow("paper two-tube, 50 mm") << "robot-paper-two-tube-50.json" << 0.03;
    QTest::newRow("paper single tube") << "robot-paper-single-tube-140.json" << 0.03;
    QTest::newRow("NiTi three-tube") << "robot-nitinol-three-tube.json" << 0.06;
}

void TestRobot::maxStrainExamples() {
    QFETCH(QString, file);
    QFETCH(double, maxStrain);
    const QString path = QStringLiteral(CTRSENSE_SOURCE_DIR "/resources/robots/") + file;
    // Given explicitly in the file, not left to the 0.08 default.
    QFile f(path);
    QVERIFY(f.open(QIODevice::ReadOnly));
    const QJsonArray tubes = QJsonDocument::fromJson(f.readAll()).object()["tubes"].toArray();
    for (const QJsonValue& t : tubes) QVERIFY(t.toObject().contains("max_strain"));

    const Robot r = ctr::loadRobotFile(str(path));
    for (const ctr::Tube& t : r.tubes) {
        QCOMPARE(t.maxStrain, maxStrain);
        // The tube's own pre-curvature strain stays below its limit (at most 0.0178 here).
        const double strain = 0.5 * t.outerDiameter * t.curvature;
        QVERIFY2(strain < t.maxStrain,
                 qPrintable(QString::fromStdString(t.name) + ": " + number(strain)));
    }
}

void TestRobot::maxStrainOptional() {
    // Absent: 0.08 (robot.schema.md).
    QJsonObject root = withTube(validObject(), 0, "max_strain", QJsonValue::Undefined);
    root = withTube(root, 1, "max_strain", 0.05);
    const Robot r = ctr::parseRobotJson(text(root).toStdString());
    QCOMPARE(r.tubes[0].maxStrain, 0.08);
    QCOMPARE(r.tubes[1].maxStrain, 0.05);
    QCOMPARE(ctr::Tube{}.maxStrain, 0.08);
    // Always written, so that a saved file says which limit applies.
    const std::string json = ctr::robotToJson(r);
    QVERIFY(json.find("\"max_strain\": 0.08") != std::string::npos);
    QVERIFY(json.find("\"max_strain\": 0.05") != std::string::npos);
    QCOMPARE(ctr::parseRobotJson(json).tubes[0].maxStrain, 0.08);
    // NaN and infinity in code.
    Robot bad = r;
    bad.tubes[1].maxStrain = std::numeric_limits<double>::quiet_NaN();
    try {
        ctr::validateRobot(bad, "gui");
        QFAIL("a NaN max_strain passed");
    } catch (const RobotError& e) {
        QCOMPARE(e.field(), std::string("tubes[1].max_strain"));
        QCOMPARE(e.reason(), std::string("must be finite, got nan"));
    }
}

void TestRobot::plausibleRanges_data() {
    QTest::addColumn<RobotEdit>("edit");
    QTest::addColumn<QString>("field");
    QTest::addColumn<QString>("reason");  // exact

    const double huge = 1e308;
    QTest::newRow("density 1e308")
        << RobotEdit([=](Robot& r) { r.tubes[0].density = huge; }) << "tubes[0].density"
        << "1e+308 kg/m^3 is outside the plausible range 0..25000 kg/m^3";
    QTest::newRow("density just above osmium x 1.1")
        << RobotEdit([](Robot& r) { r.tubes[1].density = 25000.5; }) << "tubes[1].density"
        << "25000.5 kg/m^3 is outside the plausible range 0..25000 kg/m^3";
    QTest::newRow("modulus 1e308") << RobotEdit([=](Robot& r) { r.tubes[0].youngsModulus = huge; })
                                   << "tubes[0].youngs_modulus"
                                   << "1e+308 Pa is outside the plausible range 1e+05..1.5e+12 Pa";
    QTest::newRow("modulus typed in MPa")  // NiTi's 58 GPa as 58000
        << RobotEdit([](Robot& r) { r.tubes[1].youngsModulus = 58000; })
        << "tubes[1].youngs_modulus"
        << "58000 Pa is outside the plausible range 1e+05..1.5e+12 Pa";
    QTest::newRow("modulus above diamond")
        << RobotEdit([](Robot& r) { r.tubes[1].youngsModulus = 1.6e12; })
        << "tubes[1].youngs_modulus"
        << "1.6e+12 Pa is outside the plausible range 1e+05..1.5e+12 Pa";
    QTest::newRow("outer diameter in mm as m")
        << RobotEdit([](Robot& r) { r.tubes[1].outerDiameter = 5.1; }) << "tubes[1].outer_diameter"
        << "5.1 m is outside the plausible range 0..0.05 m";
    QTest::newRow("straight 1e308")
        << RobotEdit([=](Robot& r) { r.tubes[0].straightLength = huge; })
        << "tubes[0].straight_length"
        << "1e+308 m is outside the plausible range 0..5 m";
    QTest::newRow("curved 5.001 m")
        << RobotEdit([](Robot& r) { r.tubes[1].curvedLength = 5.001; }) << "tubes[1].curved_length"
        << "5.001 m is outside the plausible range 0..5 m";
    // Rod: OD/2 = 1.4 mm, max_strain 0.03 -> at most 2 * 0.03 / 0.0014 = 42.857 1/m.
    QTest::newRow("curvature 1e308")
        << RobotEdit([=](Robot& r) { r.tubes[0].curvature = huge; }) << "tubes[0].curvature"
        << "1e+308 1/m is outside the plausible range 0..42.86 1/m: its pre-curvature strain "
           "OD/2 * curvature = 1.4e+305 is far past what the tube's max_strain 0.03 allows "
           "(at most 2 * max_strain = 0.06)";
    QTest::newRow("curvature in 1/mm as 1/m")  // 10.47 1/m written as 1 / 0.0955 mm
        << RobotEdit([](Robot& r) { r.tubes[0].curvature = 104.7; }) << "tubes[0].curvature"
        << "104.7 1/m is outside the plausible range 0..42.86 1/m: its pre-curvature strain "
           "OD/2 * curvature = 0.147 is far past what the tube's max_strain 0.03 allows "
           "(at most 2 * max_strain = 0.06)";
    QTest::newRow("base 1e308 m away")
        << RobotEdit([=](Robot& r) { r.X_WB.p = Vec3(huge, huge, 0); }) << "base_pose.position"
        << "|p| = 1.4142135623730951e+308 m is outside the plausible range 0..10 m";
    QTest::newRow("base 10.01 m away")
        << RobotEdit([](Robot& r) { r.X_WB.p = Vec3(0, 0, -10.01); }) << "base_pose.position"
        << "|p| = 10.01 m is outside the plausible range 0..10 m";
    QTest::newRow("sensor 20 m away")
        << RobotEdit([](Robot& r) { r.sensor.p_BS = Vec3(0, 0, -20); })
        << "sensor.translation_base_from_sensor"
        << "|p| = 20 m is outside the plausible range 0..10 m";
    QTest::newRow("gravity 1e308")
        << RobotEdit([=](Robot& r) { r.gravity_W = Vec3(0, 0, -huge); }) << "gravity"
        << "|g| = 1e+308 m/s^2 is outside the plausible range 0..100 m/s^2";
    QTest::newRow("gravity 981 (cm/s^2)")
        << RobotEdit([](Robot& r) { r.gravity_W = Vec3(0, 0, -981); }) << "gravity"
        << "|g| = 981 m/s^2 is outside the plausible range 0..100 m/s^2";
    QTest::newRow("tare force") << RobotEdit([](Robot& r) {
        r.sensor.tare_S.force = Vec3(0, 0, -1.5e5);
    }) << "sensor.tare"
                                << "|f| = 150000 N is outside the plausible range 0..1e+05 N";
    QTest::newRow("tare moment") << RobotEdit([](Robot& r) {
        r.sensor.tare_S.moment = Vec3(0, 0, 1.5e4);
    }) << "sensor.tare"
                                 << "|m| = 15000 N m is outside the plausible range 0..10000 N m";
}

void TestRobot::plausibleRanges() {
    QFETCH(RobotEdit, edit);
    QFETCH(QString, field);
    QFETCH(QString, reason);
    Robot r = ctr::loadRobotFile(str(kPaperRobot));
    edit(r);
    try {
        ctr::validateRobot(r, "gui");
        QFAIL("an implausible value passed");
    } catch (const RobotError& e) {
        QCOMPARE(QString::fromStdString(e.field()), field);
        QCOMPARE(QString::fromStdString(e.reason()), reason);
    }
    // The same from a file.
    try {
        ctr::parseRobotJson(ctr::robotToJson(r), "r.json");
        QFAIL("an implausible value loaded");
    } catch (const RobotError& e) {
        QCOMPARE(QString::fromStdString(e.field()), field);
        QCOMPARE(QString::fromStdString(e.reason()), reason);
    }
}

void TestRobot::plausibleBoundsAccepted_data() {
    QTest::addColumn<RobotEdit>("edit");
    using R = ctr::PlausibleRange;
    QTest::newRow("density 0 and 25000") << RobotEdit([](Robot& r) {
        r.tubes[0].density = 0;
        r.tubes[1].density = R::kMaxDensity;
    });
    QTest::newRow("E at both bounds") << RobotEdit([](Robot& r) {
        r.tubes[0].youngsModulus = R::kMinYoungsModulus;
        r.tubes[1].youngsModulus = R::kMaxYoungsModulus;
    });
    QTest::newRow("50 mm tube, 5 m lengths") << RobotEdit([](Robot& r) {
        r.tubes[1].innerDiameter = 0.04;
        r.tubes[1].outerDiameter = R::kMaxDiameter;
        r.tubes[1].curvature = 0.0;
        r.tubes[0].straightLength = R::kMaxLength;
        r.tubes[0].curvedLength = R::kMaxLength;
    });
    QTest::newRow("curvature at 2 * max_strain") << RobotEdit([](Robot& r) {
        ctr::Tube& t = r.tubes[0];
        t.maxStrain = 0.2;
        t.curvature = 2.0 * t.maxStrain / (0.5 * t.outerDiameter);  // 285.7 1/m, strain 0.4
    });
    QTest::newRow("distances, gravity and tare at the bounds") << RobotEdit([](Robot& r) {
        r.X_WB.p = Vec3(0, 0, -R::kMaxDistance);
        r.sensor.p_BS = Vec3(R::kMaxDistance, 0, 0);
        r.gravity_W = Vec3(0, R::kMaxGravity, 0);
        r.sensor.tare_S = Wrench{Vec3(0, 0, R::kMaxTareForce), Vec3(-R::kMaxTareMoment, 0, 0)};
    });
}

void TestRobot::plausibleBoundsAccepted() {
    QFETCH(RobotEdit, edit);
    Robot r = ctr::loadRobotFile(str(kPaperRobot));
    edit(r);
    try {
        ctr::validateRobot(r, "gui");
        const Robot back = ctr::parseRobotJson(ctr::robotToJson(r), "bounds.json");
        QVERIFY(differences(r, back).isEmpty());
    } catch (const RobotError& e) {
        QFAIL(e.what());
    }
}

void TestRobot::trailingBytes_data() {
    QTest::addColumn<QByteArray>("json");
    QTest::addColumn<QString>("reason");  // exact; empty: the text loads

    const QByteArray ok = text(validObject());
    const QString after = QStringLiteral(
        "invalid JSON at byte %1: unexpected bytes after the end "
        "of the JSON document: %2");
    const auto n = static_cast<int>(ok.size());
    QTest::newRow("white space after") << ok + " \t\r\n\n" << QString();
    // nlohmann 3.11 stops at a NUL as at the end of the input: this loaded before issue 8.
    QTest::newRow("NUL then garbage")
        << ok + QByteArray("\0garbage", 8) << after.arg(n + 1).arg("'\\x00garbage'");
    QTest::newRow("lone NUL") << ok + QByteArray(1, '\0') << after.arg(n + 1).arg("'\\x00'");
    QTest::newRow("NUL after white space")
        << ok + QByteArray("\n\n\0{}", 5) << after.arg(n + 3).arg("'\\x00{}'");
    QTest::newRow("}}") << ok + "}}" << after.arg(n + 1).arg("'}}'");
    QTest::newRow("} after a space") << ok + " }\n" << after.arg(n + 2).arg("'}\\n'");
    QTest::newRow("word") << ok + "x" << after.arg(n + 1).arg("'x'");
    QTest::newRow("second document")
        << ok + ok
        << after.arg(n + 1).arg(QString::fromStdString(ctr::quoteExcerpt(ok.toStdString())));
    // A NUL inside the document: reported where it is, whatever nlohmann makes of the cut.
    QByteArray inObject = ok;
    inObject.insert(1, '\0');
    QTest::newRow("NUL after {")
        << inObject
        << QStringLiteral("invalid JSON at byte 2: a NUL byte (JSON text cannot hold one): ") +
               QString::fromStdString(ctr::quoteExcerpt(inObject.mid(1).toStdString()));
    QTest::newRow("NUL in a string")
        << QByteArray("{\"name\": \"a\0b\", \"tubes\": []}", 28)
        << "invalid JSON at byte 12: a NUL byte (JSON text cannot hold one): "
           "'\\x00b\", \"tubes\": []}'";
    // An error before the NUL is the file's first error and is reported as such.
    QTest::newRow("error before NUL")
        << QByteArray("{\"name\": x}\0", 12)
        << "invalid JSON at byte 10: parse error at line 1, column 10: syntax error while "
           "parsing value - invalid literal; last read: '\"name\": x'";
}

void TestRobot::trailingBytes() {
    QFETCH(QByteArray, json);
    QFETCH(QString, reason);
    const std::string bytes(json.constData(), static_cast<std::size_t>(json.size()));
    try {
        const Robot r = ctr::parseRobotJson(bytes, "t.json");
        QVERIFY2(reason.isEmpty(), "the text loaded");
        QCOMPARE(r.tubeCount(), 2);
    } catch (const RobotError& e) {
        QCOMPARE(e.field(), std::string());
        QCOMPARE(QString::fromStdString(e.reason()), reason);
    }
}

void TestRobot::messagesQuoteExcerpts_data() {
    QTest::addColumn<QByteArray>("json");
    QTest::addColumn<QString>("field");   // exact
    QTest::addColumn<QString>("reason");  // the reason starts with this

    const QByteArray ok = QJsonDocument(validObject()).toJson(QJsonDocument::Compact);
    const QByteArray a131k(131072, 'a');
    // A 131 KB string holding a raw ESC (a syntax error: control bytes must be escaped).
    QTest::newRow("131 KB string with ESC")
        << QByteArray("{\"name\": \"" + a131k + "\x1b[2J\"}") << ""
        << "invalid JSON at byte 131083: parse error at line 1, column 131083: syntax error "
           "while parsing value - invalid string: control character U+001B (ESC) must be "
           "escaped to \\u001B; last read: '\"aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa'"
           "... (131081 bytes)";
    QTest::newRow("131 KB number")
        << QByteArray(ok).replace("1140", "1" + QByteArray(131072, '1') + "e400") << ""
        << "invalid JSON: number overflow parsing '1111111111111111111111111111111111111111'"
           "... (131077 bytes)";
    // The token nlohmann quotes before its "; expected ..." suffix.
    QTest::newRow("131 KB bad key")
        << QByteArray("{\"" + a131k + "\x01\": 1}") << ""
        << "invalid JSON at byte 131075: parse error at line 1, column 131075: syntax error "
           "while parsing object key - invalid string: control character U+0001 (SOH) must be "
           "escaped to \\u0001; last read: '\"aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa'... "
           "(131081 bytes); expected string literal";
    QTest::newRow("ESC where ':' belongs")
        << QByteArray("{\"name\" \x1b[2J: 1}") << ""
        << "invalid JSON at byte 9: parse error at line 1, column 9: syntax error while "
           "parsing object separator - invalid literal; last read: '\"name\" <U+001B>'; "
           "expected ':'";
    // Keys escaped in the JSON, so valid JSON whose keys hold ESC and NUL.
    QTest::newRow("key with ESC") << QByteArray(ok).replace(
                                         "\"curvature\":",
                                         "\"\\u001b[2Jcurvature\":1,\"curvature\":")
                                  << "tubes[0].'\\x1b[2Jcurvature'"
                                  << "unknown field";
    QTest::newRow("key with NUL") << QByteArray(ok).replace("\"curvature\":",
                                                            "\"a\\u0000b\":1,\"curvature\":")
                                  << "tubes[0].'a\\x00b'"
                                  << "unknown field";
    QTest::newRow("duplicate 131 KB key")
        << QByteArray(ok).replace("\"curvature\":",
                                  "\"" + a131k + "\":1,\"" + a131k + "\":2,\"curvature\":")
        << "tubes[0].'aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa'... (131072 bytes)"
        << "duplicate field";
}

void TestRobot::messagesQuoteExcerpts() {
    QFETCH(QByteArray, json);
    QFETCH(QString, field);
    QFETCH(QString, reason);
    try {
        ctr::parseRobotJson(json.toStdString(), "x.json");
        QFAIL("no RobotError thrown");
    } catch (const RobotError& e) {
        QCOMPARE(QString::fromStdString(e.field()), field);
        QVERIFY2(QString::fromStdString(e.reason()).startsWith(reason), e.what());
        // Short, and no raw control byte that would reach a terminal.
        QVERIFY2(std::string(e.what()).size() < 400, e.what());
        QVERIFY2(!hasControlBytes(e.what()), e.what());
    }
}

void TestRobot::manyKeys() {
    // 200k distinct keys in one object: rejected as unknown (correctness only here; the time,
    // once 34 s for the duplicate check, is bench/bench_parsers).
    QJsonObject ok = validObject();
    QByteArray keys;
    for (int i = 0; i < 200000; ++i) keys += "\"k" + QByteArray::number(i) + "\":0,";
    QByteArray json = QJsonDocument(ok).toJson(QJsonDocument::Compact);
    json.replace("\"curvature\":", keys + "\"curvature\":");
    try {
        ctr::parseRobotJson(json.toStdString(), "keys.json");
        QFAIL("200k unknown keys loaded");
    } catch (const RobotError& e) {
        QCOMPARE(e.field(), std::string("tubes[0].k0"));  // the first in key order
        QVERIFY2(QString::fromStdString(e.reason()).startsWith("unknown field"), e.what());
    }
    // The same with the first key again at the end: the duplicate is found and named.
    json.replace("\"curvature\":", "\"k0\":1,\"curvature\":");
    try {
        ctr::parseRobotJson(json.toStdString(), "keys.json");
        QFAIL("a duplicate key loaded");
    } catch (const RobotError& e) {
        QCOMPARE(e.field(), std::string("tubes[0].k0"));
        QCOMPARE(e.reason(), std::string("duplicate field"));
    }
}

void TestRobot::deepDuplicatePath() {
    // A duplicate key under 60 nested objects whose keys are 40 bytes each: the full path would
    // be 2.4 KB; the message keeps the first step and the last steps, "..." between, < 400 B.
    std::string json = "{\"name\": 1, \"x\": ";
    std::string expectedTail;
    for (int i = 0; i < 60; ++i) {
        char key[41];
        std::snprintf(key, sizeof key, "k%02d%s", i, std::string(37, 'a').c_str());
        json += std::string("{\"") + key + "\": ";
        expectedTail = std::string(".") + key;  // the last key of the chain
    }
    json += "{\"d\": 1, \"d\": 2}";
    json += std::string(60, '}') + "}";
    try {
        ctr::parseRobotJson(json, "deep.json");
        QFAIL("loaded");
    } catch (const RobotError& e) {
        QCOMPARE(e.reason(), std::string("duplicate field"));
        const std::string field = e.field();
        QVERIFY2(field.size() <= 200, field.c_str());
        QVERIFY2(field.rfind("x...", 0) == 0, field.c_str());  // the first step, then "..."
        // The last steps whole: the last nested key, then the duplicate itself.
        const std::string end = expectedTail + ".d";
        QVERIFY2(field.size() > end.size() &&
                     field.compare(field.size() - end.size(), end.size(), end) == 0,
                 field.c_str());
        QVERIFY2(std::string(e.what()).size() < 400, e.what());
    }
    // A path that fits is given whole (the case of every real file).
    try {
        ctr::parseRobotJson("{\"a\": {\"b\": [0, {\"c\": 1, \"c\": 2}]}}", "x.json");
        QFAIL("loaded");
    } catch (const RobotError& e) {
        QCOMPARE(e.field(), std::string("a.b[1].c"));
    }
}

void TestRobot::deepNesting() {
    // 64 levels (the root object and 63 arrays) pass the parser; the schema then refuses them.
    const auto nested = [](int arrays) {
        return ("{\"name\": " + QByteArray(arrays, '[') + QByteArray(arrays, ']') + "}")
            .toStdString();
    };
    try {
        ctr::parseRobotJson(nested(63), "deep.json");
        QFAIL("loaded");
    } catch (const RobotError& e) {
        QCOMPARE(e.field(), std::string("name"));
        QCOMPARE(e.reason(), std::string("string expected, got array"));
    }
    try {
        ctr::parseRobotJson(nested(64), "deep.json");
        QFAIL("loaded");
    } catch (const RobotError& e) {
        QVERIFY2(QString::fromStdString(e.field()).startsWith("name[0][0]"), e.what());
        QCOMPARE(e.reason(), std::string("nested deeper than 64 levels"));
    }
    // 16 MiB of '[' would cost gigabytes of parser state: stopped at level 65.
    try {
        ctr::parseRobotJson(std::string(std::size_t{16} << 20, '['), "deep.json");
        QFAIL("loaded");
    } catch (const RobotError& e) {
        QCOMPARE(e.reason(), std::string("nested deeper than 64 levels"));
    }
}

void TestRobot::inputFiles_data() {
    QTest::addColumn<QString>("kind");
    QTest::addColumn<QString>("reason");  // exact
    QTest::newRow("FIFO") << "fifo"
                          << "is a FIFO (named pipe), not a regular file";
    QTest::newRow("symlink to a FIFO") << "link to fifo"
                                       << "is a FIFO (named pipe), not a regular file";
    QTest::newRow("/dev/zero") << "/dev/zero"
                               << "is a character device, not a regular file";
    QTest::newRow("directory") << "directory"
                               << "is a directory, not a regular file";
    QTest::newRow("valid robot, NUL, garbage")
        << "nul"
        << QString(
               "invalid JSON at byte %1: unexpected bytes after the end of the JSON "
               "document: '\\x00garbage'")
               .arg(text(validObject()).size() + 1);
}

void TestRobot::inputFiles() {
    QFETCH(QString, kind);
    QFETCH(QString, reason);
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    const std::string fifo = str(dir.filePath("robot.fifo"));
    QCOMPARE(::mkfifo(fifo.c_str(), 0600), 0);
    std::string path = str(kind);
    if (kind == "fifo") path = fifo;
    if (kind == "directory") path = str(dir.path());
    if (kind == "link to fifo") {
        path = str(dir.filePath("robot.json"));
        QCOMPARE(::symlink(fifo.c_str(), path.c_str()), 0);
    }
    if (kind == "nul") {
        path = str(dir.filePath("nul.json"));
        writeFile(QString::fromStdString(path), text(validObject()) + QByteArray("\0garbage", 8));
    }
    std::pair<std::string, std::string> error;
    // Refused without blocking: a read of a FIFO would wait for a writer for ever.
    QVERIFY2(returnsPromptly([&] { error = loadError(path); }, fifo), "the load blocked");
    QCOMPARE(error.first, std::string());
    QCOMPARE(QString::fromStdString(error.second), reason);
}

void TestRobot::sizeCap() {
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    const QString path = dir.filePath("big.json");
    // A valid robot padded with spaces to exactly 16 MiB loads: the cap is inclusive.
    QByteArray json = text(validObject());
    json += QByteArray(static_cast<qsizetype>((16 << 20) - json.size()), ' ');
    writeFile(path, json);
    QCOMPARE(QFileInfo(path).size(), qint64(16 << 20));
    QCOMPARE(ctr::loadRobotFile(str(path)).tubeCount(), 2);
    // One byte more is refused from its size alone: the file is not even opened, so a file
    // without read permission gives the same reason (root reads it anyway; same result).
    QFile f(path);
    QVERIFY(f.resize((16 << 20) + 1));
    QVERIFY(f.setPermissions(QFileDevice::WriteOwner));
    const auto [field, reason] = loadError(str(path));
    QCOMPARE(field, std::string());
    QCOMPARE(reason, std::string("16777217 bytes, more than the 16 MiB limit"));
}

QTEST_APPLESS_MAIN(TestRobot)
#include "tst_robot.moc"
