// RobotEditor: robot -> table -> robot in SI, display units, inline errors naming the field,
// save and load through robot JSON files.

#include <QDir>
#include <QFile>
#include <QLabel>
#include <QLineEdit>
#include <QLocale>
#include <QPushButton>
#include <QSignalSpy>
#include <QTableWidget>
#include <QTemporaryDir>
#include <QTest>
#include <cmath>

#include "test_robots.h"
#include "widgets/robot_editor.h"

using ctr::Robot;
using ctr::ui::RobotEditor;

namespace {

/// Relative 1e-12: the table keeps the exact SI value of an untouched cell (a round trip is
/// exact), and a JSON file holds 17 significant digits. Absolute 1e-12 would be meaningless for
/// E ~ 1e9 Pa and too loose for diameters ~ 1e-3 m.
bool near(double a, double b, double rel = 1e-12) {
    return std::abs(a - b) <= rel * std::max({std::abs(a), std::abs(b), 1e-300});
}

/// Compares every field of two robots within `rel`; returns the first difference.
QString difference(const Robot& a, const Robot& b, double rel = 1e-12) {
    if (a.name != b.name) return "name";
    if (a.tubeCount() != b.tubeCount()) return "tube count";
    for (std::size_t i = 0; i < a.tubes.size(); ++i) {
        const ctr::Tube& x = a.tubes[i];
        const ctr::Tube& y = b.tubes[i];
        const QString t = QStringLiteral("tubes[%1].").arg(i);
        if (x.name != y.name) return t + "name";
        const std::pair<const char*, std::pair<double, double>> fields[] = {
            {"outer_diameter", {x.outerDiameter, y.outerDiameter}},
            {"inner_diameter", {x.innerDiameter, y.innerDiameter}},
            {"straight_length", {x.straightLength, y.straightLength}},
            {"curved_length", {x.curvedLength, y.curvedLength}},
            {"curvature", {x.curvature, y.curvature}},
            {"youngs_modulus", {x.youngsModulus, y.youngsModulus}},
            {"poisson_ratio", {x.poissonRatio, y.poissonRatio}},
            {"density", {x.density, y.density}},
            {"max_strain", {x.maxStrain, y.maxStrain}},
        };
        for (const auto& [field, v] : fields) {
            if (!near(v.first, v.second, rel))
                return t + field +
                       QStringLiteral(": %1 vs %2")
                           .arg(v.first, 0, 'g', 17)
                           .arg(v.second, 0, 'g', 17);
        }
    }
    auto close = [&](const auto& m, const auto& n) {
        return ((m - n).cwiseAbs().maxCoeff() <= rel * std::max(1.0, m.cwiseAbs().maxCoeff()));
    };
    if (!close(a.sensor.R_BS, b.sensor.R_BS)) return "sensor rotation";
    if (!close(a.sensor.p_BS, b.sensor.p_BS)) return "sensor translation";
    if (!close(a.sensor.tare_S.toVec6(), b.sensor.tare_S.toVec6())) return "tare";
    if (!close(a.X_WB.p, b.X_WB.p)) return "base position";
    if (!close(a.X_WB.R, b.X_WB.R)) return "base rotation";
    if (!close(a.gravity_W, b.gravity_W)) return "gravity";
    return {};
}

Robot robotWithCalibration() {
    Robot r = ctr::test::nitinolThreeTubeRobot();
    r.name = "calibrated";
    r.sensor.R_BS = Eigen::AngleAxisd(0.3, ctr::Vec3(0, 0, 1)).toRotationMatrix();
    r.sensor.p_BS = ctr::Vec3(0.001, -0.002, 0.0305);
    r.sensor.tare_S = ctr::Wrench{ctr::Vec3(0.1, 0.2, -0.3), ctr::Vec3(0.001, 0.0, -0.002)};
    r.X_WB.p = ctr::Vec3(0.1, 0.2, 0.3);
    r.gravity_W = ctr::Vec3(0, -9.81, 0);
    return r;
}

QString cellText(RobotEditor& e, int row, int column) {
    return e.table()->item(row, column)->text();
}

void setCell(RobotEditor& e, int row, int column, const QString& text) {
    e.table()->item(row, column)->setText(text);
}

}  // namespace

Q_DECLARE_METATYPE(RobotEditor::Column)

class TestRobotEditor : public QObject {
    Q_OBJECT

private slots:
    void roundTrip_data();
    void roundTrip();
    void tableShowsDisplayUnits();
    void editedCellsParse();
    void invalidEntryNamesField_data();
    void invalidEntryNamesField();
    void applyEmitsOnlyWhenValid();
    void saveAndLoad();
    void loadErrorNamesFileAndField();
    void addAndRemoveTubes();
    void maxStrainColumn();
    void maxStrainInvalid_data();
    void maxStrainInvalid();
    void renders();
};

void TestRobotEditor::roundTrip_data() {
    QTest::addColumn<Robot>("robot");
    QTest::newRow("paper two-tube") << ctr::test::paperTwoTubeRobot();
    QTest::newRow("NiTi three-tube") << ctr::test::nitinolThreeTubeRobot();
    QTest::newRow("with sensor calibration and base pose") << robotWithCalibration();
}

void TestRobotEditor::roundTrip() {
    QFETCH(Robot, robot);
    RobotEditor e;
    e.setRobot(robot);
    QCOMPARE(e.table()->rowCount(), robot.tubeCount());
    const QString diff = difference(robot, e.robot());
    QVERIFY2(diff.isEmpty(), qPrintable(diff));
    QString error;
    QVERIFY2(e.validate(&error), qPrintable(error));
    QVERIFY(error.isEmpty());
    QVERIFY(e.errorText().isEmpty());
}

void TestRobotEditor::tableShowsDisplayUnits() {
    RobotEditor e;
    e.setRobot(ctr::test::paperTwoTubeRobot());
    QCOMPARE(e.table()->horizontalHeaderItem(RobotEditor::OuterDiameter)->text(),
             QStringLiteral("OD (mm)"));
    QCOMPARE(e.table()->horizontalHeaderItem(RobotEditor::Youngs)->text(),
             QStringLiteral("E (GPa)"));
    QCOMPARE(e.table()->horizontalHeaderItem(RobotEditor::Curvature)->text(),
             QStringLiteral("curvature (1/m)"));
    QCOMPARE(cellText(e, 0, RobotEditor::Name), QStringLiteral("inner rod"));
    QCOMPARE(cellText(e, 0, RobotEditor::OuterDiameter), QStringLiteral("2.8"));
    QCOMPARE(cellText(e, 0, RobotEditor::InnerDiameter), QStringLiteral("0"));
    QCOMPARE(cellText(e, 0, RobotEditor::Straight), QStringLiteral("178.8"));
    QCOMPARE(cellText(e, 1, RobotEditor::InnerDiameter), QStringLiteral("3.4"));
    QCOMPARE(cellText(e, 0, RobotEditor::Curvature), QStringLiteral("10.47"));
    QCOMPARE(cellText(e, 0, RobotEditor::Radius), QStringLiteral("95.5"));  // 1000 / 10.47
    QCOMPARE(cellText(e, 0, RobotEditor::Youngs), QStringLiteral("1.7"));
    QCOMPARE(cellText(e, 0, RobotEditor::Poisson), QStringLiteral("0.35"));
    QCOMPARE(cellText(e, 0, RobotEditor::Density), QStringLiteral("1140"));
    QVERIFY(!(e.table()->item(0, RobotEditor::Radius)->flags() & Qt::ItemIsEditable));
}

void TestRobotEditor::editedCellsParse() {
    RobotEditor e;
    e.setRobot(ctr::test::paperTwoTubeRobot());
    setCell(e, 0, RobotEditor::OuterDiameter, "3.1");
    setCell(e, 1, RobotEditor::Youngs, " 2.25 ");
    setCell(e, 0, RobotEditor::Curvature, "20");
    e.findChild<QLineEdit*>("robotName")->setText("edited");
    const Robot r = e.robot();
    // One division or multiplication by 1e3 / 1e9: relative 1e-15.
    QVERIFY(near(r.tubes[0].outerDiameter, 0.0031, 1e-15));
    QVERIFY(near(r.tubes[1].youngsModulus, 2.25e9, 1e-15));
    QCOMPARE(r.tubes[0].curvature, 20.0);
    QCOMPARE(r.name, std::string("edited"));
    QCOMPARE(cellText(e, 0, RobotEditor::Radius), QStringLiteral("50.0"));  // follows curvature
    setCell(e, 0, RobotEditor::Curvature, "0");
    QVERIFY(cellText(e, 0, RobotEditor::Radius).contains(QStringLiteral("∞")));
    // Untouched cells keep their exact values.
    QCOMPARE(r.tubes[1].innerDiameter, 0.0034);

    // A decimal comma in a German locale; "1.140" there is not 1140 (group separators refused).
    const QLocale before;
    QLocale::setDefault(QLocale(QLocale::German, QLocale::Germany));
    setCell(e, 0, RobotEditor::OuterDiameter, "3,2");
    QVERIFY(near(e.robot().tubes[0].outerDiameter, 0.0032, 1e-15));
    setCell(e, 0, RobotEditor::Density, "1.140");
    QVERIFY(near(e.robot().tubes[0].density, 1.14, 1e-15));
    QLocale::setDefault(before);
}

void TestRobotEditor::invalidEntryNamesField_data() {
    QTest::addColumn<int>("row");
    QTest::addColumn<RobotEditor::Column>("column");
    QTest::addColumn<QString>("text");
    QTest::addColumn<QStringList>("mustContain");
    QTest::newRow("ID >= OD") << 0 << RobotEditor::InnerDiameter << "3.0"
                              << QStringList{"tube 1 \"inner rod\"", "ID (mm)",
                                             "tubes[0].inner_diameter", "smaller than"};
    QTest::newRow("ID == OD") << 1 << RobotEditor::InnerDiameter << "5.1"
                              << QStringList{"tube 2", "ID (mm)", "inner_diameter"};
    QTest::newRow("negative OD") << 1 << RobotEditor::OuterDiameter << "-1"
                                 << QStringList{"OD (mm)", "outer_diameter", "> 0"};
    QTest::newRow("does not fit") << 0 << RobotEditor::OuterDiameter << "3.5"
                                  << QStringList{"tubes[0].outer_diameter", "does not fit"};
    QTest::newRow("Poisson") << 0 << RobotEditor::Poisson << "0.7"
                             << QStringList{"Poisson", "poisson_ratio", "(-1, 0.5]"};
    QTest::newRow("not a number") << 1 << RobotEditor::Straight << "abc"
                                  << QStringList{"straight (mm)", "straight_length",
                                                 "\"abc\" is not a number"};
    QTest::newRow("zero E") << 1 << RobotEditor::Youngs << "0"
                            << QStringList{"E (GPa)", "youngs_modulus"};
    QTest::newRow("max strain 25 %")
        << 0 << RobotEditor::MaxStrain << "25"
        << QStringList{"tube 1", "max strain (%)", "tubes[0].max_strain", "(0, 0.2]", "0.01 = 1 %"};
}

void TestRobotEditor::invalidEntryNamesField() {
    QFETCH(int, row);
    QFETCH(RobotEditor::Column, column);
    QFETCH(QString, text);
    QFETCH(QStringList, mustContain);
    RobotEditor e;
    e.setRobot(ctr::test::paperTwoTubeRobot());
    const QString original = cellText(e, row, column);
    setCell(e, row, column, text);
    QString error;
    QVERIFY(!e.validate(&error));
    for (const QString& s : mustContain) QVERIFY2(error.contains(s), qPrintable(error));
    QCOMPARE(e.errorText(), error);  // shown inline
    QVERIFY(!e.findChild<QLabel*>("errorLabel")->isHidden());
    QCOMPARE(e.table()->item(row, column)->background().color(), QColor(255, 205, 205));
    // Restoring the value clears the mark and the error.
    setCell(e, row, column, original);
    QCOMPARE(e.table()->item(row, column)->background().style(), Qt::NoBrush);
    QVERIFY(e.errorText().isEmpty());
    QVERIFY2(e.validate(&error), qPrintable(error));
}

void TestRobotEditor::applyEmitsOnlyWhenValid() {
    RobotEditor e;
    e.setRobot(ctr::test::paperTwoTubeRobot());
    QSignalSpy spy(&e, &RobotEditor::robotChanged);
    setCell(e, 0, RobotEditor::InnerDiameter, "2.8");
    e.findChild<QPushButton*>("applyButton")->click();
    QCOMPARE(spy.count(), 0);
    QVERIFY(!e.errorText().isEmpty());
    setCell(e, 0, RobotEditor::InnerDiameter, "1.0");
    QVERIFY(e.apply());
    QCOMPARE(spy.count(), 1);
    const Robot r = spy.at(0).at(0).value<Robot>();
    QVERIFY(near(r.tubes[0].innerDiameter, 1e-3, 1e-15));
}

void TestRobotEditor::saveAndLoad() {
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    const QString path = dir.filePath("robot.json");
    RobotEditor writer;
    writer.setRobot(robotWithCalibration());
    setCell(writer, 2, RobotEditor::Curved, "65.5");
    QString error;
    QVERIFY2(writer.saveFile(path, &error), qPrintable(error));
    QVERIFY(QFile::exists(path));

    RobotEditor reader;
    QVERIFY2(reader.loadFile(path, &error), qPrintable(error));
    const QString diff = difference(writer.robot(), reader.robot());
    QVERIFY2(diff.isEmpty(), qPrintable(diff));
    QVERIFY(near(reader.robot().tubes[2].curvedLength, 0.0655, 1e-15));

    // An invalid table is not saved.
    setCell(writer, 0, RobotEditor::InnerDiameter, "5");
    const QString other = dir.filePath("invalid.json");
    QVERIFY(!writer.saveFile(other, &error));
    QVERIFY(error.contains("inner_diameter"));
    QVERIFY(!QFile::exists(other));
    // An unwritable path says why.
    setCell(writer, 0, RobotEditor::InnerDiameter, "0.8");
    QVERIFY(!writer.saveFile(dir.filePath("no/such/dir/robot.json"), &error));
    QVERIFY(!error.isEmpty());
}

void TestRobotEditor::loadErrorNamesFileAndField() {
    QTemporaryDir dir;
    const QString path = dir.filePath("bad.json");
    QFile f(path);
    QVERIFY(f.open(QIODevice::WriteOnly));
    f.write(R"({"name": "bad", "tubes": [{"name": "a", "outer_diameter": 0.001,
        "inner_diameter": 0.002, "straight_length": 0.1, "curved_length": 0.05,
        "curvature": 10, "youngs_modulus": 5e10, "poisson_ratio": 0.3, "density": 6450}]})");
    f.close();
    RobotEditor e;
    e.setRobot(ctr::test::paperTwoTubeRobot());
    QString error;
    QVERIFY(!e.loadFile(path, &error));
    QVERIFY2(error.contains(path) && error.contains("inner_diameter"), qPrintable(error));
    QCOMPARE(e.errorText(), error);
    QCOMPARE(e.table()->rowCount(), 2);  // unchanged
    QVERIFY(!e.loadFile(dir.filePath("missing.json"), &error));
    QVERIFY(error.contains("missing.json"));
}

void TestRobotEditor::addAndRemoveTubes() {
    RobotEditor e;
    e.setRobot(ctr::test::paperTwoTubeRobot());
    e.addTube();
    QCOMPARE(e.table()->rowCount(), 3);
    QString error;
    QVERIFY2(e.validate(&error), qPrintable(error));  // the guess fits around tube 2
    QVERIFY(e.robot().tubes[2].innerDiameter > e.robot().tubes[1].outerDiameter);
    auto* add = e.findChild<QPushButton*>("addTubeButton");
    while (e.table()->rowCount() < ctr::kMaxTubes) add->click();
    QVERIFY(!add->isEnabled());
    QVERIFY2(e.validate(&error), qPrintable(error));
    e.removeTube(0);
    QCOMPARE(e.table()->rowCount(), ctr::kMaxTubes - 1);
    QVERIFY(add->isEnabled());
    QCOMPARE(e.robot().tubes[0].name, std::string("outer tube"));
    RobotEditor empty;
    empty.addTube();
    QVERIFY2(empty.validate(&error), qPrintable(error));
    empty.removeTube();
    QVERIFY(!empty.validate(&error));
    QVERIFY(error.contains("tubes"));
}

void TestRobotEditor::maxStrainColumn() {
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    RobotEditor e;
    QVERIFY(e.loadFile(
        QStringLiteral(CTRSENSE_SOURCE_DIR "/resources/robots/robot-paper-two-tube.json")));
    QCOMPARE(e.table()->horizontalHeaderItem(RobotEditor::MaxStrain)->text(),
             QStringLiteral("max strain (%)"));
    // The nylon example's 0.03 reads 3 %; a robot built in code has the 0.08 default.
    QCOMPARE(cellText(e, 0, RobotEditor::MaxStrain), QStringLiteral("3"));
    QCOMPARE(cellText(e, 1, RobotEditor::MaxStrain), QStringLiteral("3"));
    QCOMPARE(e.robot().tubes[1].maxStrain, 0.03);  // untouched: the exact value
    RobotEditor code;
    code.setRobot(ctr::test::nitinolThreeTubeRobot());
    QCOMPARE(cellText(code, 2, RobotEditor::MaxStrain), QStringLiteral("8"));

    // Edited in %, written back as the fraction the JSON file would hold (2.5 % -> 0.025).
    setCell(e, 0, RobotEditor::MaxStrain, "2.5");
    setCell(e, 1, RobotEditor::MaxStrain, " 4 ");
    QCOMPARE(e.robot().tubes[0].maxStrain, 0.025);
    QCOMPARE(e.robot().tubes[1].maxStrain, 0.04);
    QString error;
    QVERIFY2(e.validate(&error), qPrintable(error));
    QSignalSpy spy(&e, &RobotEditor::robotChanged);
    QVERIFY(e.apply());
    QCOMPARE(spy.count(), 1);
    QCOMPARE(spy.at(0).at(0).value<Robot>().tubes[0].maxStrain, 0.025);

    // Saved and loaded with the robot.
    const QString path = dir.filePath("strain.json");
    QVERIFY2(e.saveFile(path, &error), qPrintable(error));
    const Robot saved = ctr::loadRobotFile(path.toStdString());
    QCOMPARE(saved.tubes[0].maxStrain, 0.025);
    QCOMPARE(saved.tubes[1].maxStrain, 0.04);
    RobotEditor reader;
    QVERIFY(reader.loadFile(path, &error));
    QCOMPARE(cellText(reader, 0, RobotEditor::MaxStrain), QStringLiteral("2.5"));

    // An added tube keeps its neighbour's limit; the first tube of an empty table gets NiTi's.
    e.addTube();
    QCOMPARE(e.robot().tubes[2].maxStrain, 0.04);
    RobotEditor empty;
    empty.addTube();
    QCOMPARE(empty.robot().tubes[0].maxStrain, 0.06);
}

void TestRobotEditor::maxStrainInvalid_data() {
    QTest::addColumn<QString>("text");
    QTest::addColumn<int>("column");  // the cell marked
    QTest::addColumn<QStringList>("mustContain");
    QTest::newRow("0 %") << "0" << int(RobotEditor::MaxStrain)
                         << QStringList{"max strain (%)", "max_strain", "got 0"};
    QTest::newRow("not a number") << "3%" << int(RobotEditor::MaxStrain)
                                  << QStringList{"max strain (%)", "\"3%\" is not a number"};
    // 0.5 % on the 2.8 mm rod at 10.47 1/m: its strain 0.0147 is past 2 * 0.005 = 0.01. The
    // curvature is what is implausible for that limit, so its cell is marked.
    QTest::newRow("curvature past 0.5 %")
        << "0.5" << int(RobotEditor::Curvature)
        << QStringList{"curvature (1/m)", "tubes[0].curvature",
                       "far past what the tube's max_strain 0.005 allows"};
}

void TestRobotEditor::maxStrainInvalid() {
    QFETCH(QString, text);
    QFETCH(int, column);
    QFETCH(QStringList, mustContain);
    RobotEditor e;
    e.setRobot(ctr::test::paperTwoTubeRobot());
    setCell(e, 0, RobotEditor::MaxStrain, text);
    QString error;
    QVERIFY(!e.validate(&error));
    for (const QString& s : mustContain) QVERIFY2(error.contains(s), qPrintable(error));
    QCOMPARE(e.table()->item(0, column)->background().color(), QColor(255, 205, 205));
    QSignalSpy spy(&e, &RobotEditor::robotChanged);
    QVERIFY(!e.apply());
    QCOMPARE(spy.count(), 0);
}

void TestRobotEditor::renders() {
    RobotEditor e;
    e.setRobot(ctr::test::nitinolThreeTubeRobot());
    setCell(e, 1, RobotEditor::InnerDiameter, "1.7");
    e.validate();
    e.resize(1000, 360);
    const QImage image = e.grab().toImage();
    QVERIFY(!image.isNull());
    const QString dir = QStringLiteral(CTRSENSE_BINARY_DIR "/test-output");
    QDir().mkpath(dir);
    QVERIFY(image.save(dir + "/robot_editor.png"));
}

QTEST_MAIN(TestRobotEditor)
#include "tst_robot_editor.moc"
