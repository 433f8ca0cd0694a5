// ctr::devices::GrblAxisMap (the GRBL plugin's `map` setting): parsing, every refusal with the
// item and reason, the canonical text (exact round trip), and GRBL units <-> SI with numbers
// worked by hand.
#include <QtTest>

#include <cstring>
#include <numbers>

#include "ctr/devices/dof.h"
#include "ctr/devices/grbl_axis_map.h"

using namespace ctr;
using namespace ctr::devices;

namespace {

constexpr double kPi = std::numbers::pi;

Dof alpha(int i) {
    return {Dof::Kind::Alpha, i};
}
Dof beta(int i) {
    return {Dof::Kind::Beta, i};
}

}  // namespace

class TestGrblAxisMap : public QObject {
    Q_OBJECT
private slots:
    void defaultMap();
    void parsesItems();
    void unitConversions();
    void errors_data();
    void errors();
    void canonicalText_data();
    void canonicalText();
    void builtInCodeIsChecked();
    void dofNames_data();
    void dofNames();
};

void TestGrblAxisMap::defaultMap() {
    const GrblAxisMap d;
    QCOMPARE(d.axes().size(), std::size_t(2));
    QCOMPARE(d.axes()[0], (GrblAxis{'X', alpha(1), 1.0, 0.0}));
    QCOMPARE(d.axes()[1], (GrblAxis{'Y', alpha(2), 1.0, 0.0}));
    QCOMPARE(d.toString(), std::string("X:alpha_1,Y:alpha_2"));
    QCOMPARE(GrblAxisMap::parse("X:alpha_1,Y:alpha_2"), d);
}

void TestGrblAxisMap::parsesItems() {
    const GrblAxisMap m = GrblAxisMap::parse("X:alpha_1:2.5,Y:alpha_2,Z:beta_2:80:-3,C:beta_6:-1");
    QCOMPARE(m.axes().size(), std::size_t(4));
    QCOMPARE(m.axes()[0], (GrblAxis{'X', alpha(1), 2.5, 0.0}));
    QCOMPARE(m.axes()[2], (GrblAxis{'Z', beta(2), 80.0, -3.0}));
    QCOMPARE(m.axes()[3], (GrblAxis{'C', beta(6), -1.0, 0.0}));
    QCOMPARE(m.find(beta(2))->axis, 'Z');
    QCOMPARE(m.findAxis('Y')->dof, alpha(2));
    QVERIFY(!m.find(alpha(3)));
    QVERIFY(!m.findAxis('A'));
    // All six axes.
    QCOMPARE(GrblAxisMap::parse("X:alpha_1,Y:beta_1,Z:alpha_2,A:beta_2,B:alpha_3,C:beta_3")
                 .axes()
                 .size(),
             std::size_t(6));
}

void TestGrblAxisMap::unitConversions() {
    // X:alpha_1:2.5: 2.5 GRBL units per degree, so 90 deg = pi/2 rad is 225 units.
    const GrblAxis x = GrblAxisMap::parse("X:alpha_1:2.5").axes()[0];
    QCOMPARE(x.toGrbl(kPi / 2), 225.0);
    QVERIFY(std::abs(x.toSi(225.0) - kPi / 2) <= 1e-15);
    QCOMPARE(x.toGrbl(0.0), 0.0);
    QVERIFY(std::abs(x.toGrbl(-kPi) + 450.0) <= 1e-12);
    // 1 rad/s = 57.29577951 deg/s = 143.2394488 units/s = 8594.366927 units/min (GRBL's F).
    QVERIFY(std::abs(x.feedToGrbl(1.0) - 8594.366926962348) <= 1e-9);

    // Z:beta_2:80:-3: 80 units per mm from -3 units at beta = 0: -10 mm is -803 units.
    const GrblAxis z = GrblAxisMap::parse("Z:beta_2:80:-3").axes()[0];
    QVERIFY(std::abs(z.toGrbl(-0.010) + 803.0) <= 1e-12);
    QCOMPARE(z.toGrbl(0.0), -3.0);
    QVERIFY(std::abs(z.toSi(-803.0) + 0.010) <= 1e-15);
    QCOMPARE(z.toSi(-3.0), 0.0);
    // 5 mm/s = 5 * 80 * 60 = 24000 units/min.
    QVERIFY(std::abs(z.feedToGrbl(0.005) - 24000.0) <= 1e-9);

    // A negative scale reverses the direction; the feed rate stays positive.
    const GrblAxis y = GrblAxisMap::parse("Y:alpha_2:-1:10").axes()[0];
    QVERIFY(std::abs(y.toGrbl(kPi) - (10.0 - 180.0)) <= 1e-12);
    QVERIFY(std::abs(y.toSi(10.0 - 180.0) - kPi) <= 1e-15);
    QVERIFY(y.feedToGrbl(kPi) > 0);

    // Round trips SI -> GRBL -> SI within a few ulps over a range of values.
    for (const double q : {-6.0, -1.0, -1e-3, 0.0, 0.5, 3.0, 12.5}) {
        QVERIFY(std::abs(x.toSi(x.toGrbl(q)) - q) <= 1e-14 * std::max(1.0, std::abs(q)));
        QVERIFY(std::abs(z.toSi(z.toGrbl(q * 0.01)) - q * 0.01) <= 1e-15);
    }
}

void TestGrblAxisMap::errors_data() {
    QTest::addColumn<QString>("text");
    QTest::addColumn<QString>("reason");
    QTest::newRow("empty") << ""
                           << "empty (give at least one AXIS:DOF, e.g. X:alpha_1)";
    QTest::newRow("axis only") << "X"
                               << "item 1 'X': no DOF (items are AXIS:DOF[:SCALE[:OFFSET]])";
    QTest::newRow("empty DOF") << "X:"
                               << "item 1 'X:': unknown DOF '' (alpha_1..alpha_6, beta_1..beta_6)";
    QTest::newRow("unknown DOF") << "X:gamma_1"
                                 << "item 1 'X:gamma_1': unknown DOF 'gamma_1' (alpha_1..alpha_6, "
                                    "beta_1..beta_6)";
    QTest::newRow("tube 0") << "X:alpha_0"
                            << "item 1 'X:alpha_0': unknown DOF 'alpha_0' (alpha_1..alpha_6, "
                               "beta_1..beta_6)";
    QTest::newRow("tube 7") << "X:beta_7"
                            << "item 1 'X:beta_7': unknown DOF 'beta_7' (alpha_1..alpha_6, "
                               "beta_1..beta_6)";
    QTest::newRow("leading zero") << "X:alpha_01"
                                  << "item 1 'X:alpha_01': unknown DOF 'alpha_01' "
                                     "(alpha_1..alpha_6, beta_1..beta_6)";
    QTest::newRow("unknown axis")
        << "W:alpha_1"
        << "item 1 'W:alpha_1': unknown axis 'W' (axes: X, Y, Z, A, B, C)";
    QTest::newRow("lower-case axis") << "Y:alpha_2,x:alpha_1"
                                     << "item 2 'x:alpha_1': unknown axis 'x' (axes: X, Y, Z, A, "
                                        "B, C)";
    QTest::newRow("two letters") << "XY:alpha_1"
                                 << "item 1 'XY:alpha_1': unknown axis 'XY' (axes: X, Y, Z, A, B, "
                                    "C)";
    QTest::newRow("duplicate axis") << "X:alpha_1,Y:alpha_2,X:beta_1"
                                    << "item 3 'X:beta_1': duplicate axis X (item 1 maps it)";
    QTest::newRow("duplicate DOF") << "X:alpha_1,Y:alpha_1"
                                   << "item 2 'Y:alpha_1': duplicate DOF alpha_1 (item 1 maps it)";
    QTest::newRow("zero scale") << "X:alpha_1:0"
                                << "item 1 'X:alpha_1:0': scale 0 must be finite and not 0";
    QTest::newRow("negative zero scale")
        << "X:alpha_1:-0"
        << "item 1 'X:alpha_1:-0': scale -0 must be finite and not 0";
    QTest::newRow("nan scale") << "X:alpha_1:nan"
                               << "item 1 'X:alpha_1:nan': scale 'nan' must be finite and not 0";
    QTest::newRow("inf scale") << "X:alpha_1:inf"
                               << "item 1 'X:alpha_1:inf': scale 'inf' must be finite and not 0";
    QTest::newRow("overflowing scale") << "X:alpha_1:1e400"
                                       << "item 1 'X:alpha_1:1e400': scale '1e400' is out of range";
    QTest::newRow("scale not a number")
        << "X:alpha_1:2.5x"
        << "item 1 'X:alpha_1:2.5x': scale '2.5x' is not a decimal number";
    QTest::newRow("empty scale") << "X:alpha_1:"
                                 << "item 1 'X:alpha_1:': scale '' is empty";
    QTest::newRow("plus sign") << "X:alpha_1:+2"
                               << "item 1 'X:alpha_1:+2': scale '+2' is not a decimal number";
    QTest::newRow("bad offset") << "X:alpha_1:1:ten"
                                << "item 1 'X:alpha_1:1:ten': offset 'ten' is not a decimal number";
    QTest::newRow("infinite offset") << "X:alpha_1:1:-inf"
                                     << "item 1 'X:alpha_1:1:-inf': offset '-inf' is not finite";
    QTest::newRow("five fields")
        << "X:alpha_1:1:2:3"
        << "item 1 'X:alpha_1:1:2:3': more than 4 fields (AXIS:DOF[:SCALE[:OFFSET]])";
    QTest::newRow("trailing comma")
        << "X:alpha_1,"
        << "item 2 '': empty item (items are AXIS:DOF[:SCALE[:OFFSET]])";
    QTest::newRow("leading comma") << ",X:alpha_1"
                                   << "item 1 '': empty item (items are AXIS:DOF[:SCALE[:OFFSET]])";
    QTest::newRow("space") << "X:alpha_1, Y:alpha_2"
                           << "item 2 ' Y:alpha_2': unknown axis ' Y' (axes: X, Y, Z, A, B, C)";
    QTest::newRow("control byte") << "X:alpha_1\x1b"
                                  << "item 1 'X:alpha_1\\x1b': unknown DOF 'alpha_1\\x1b' "
                                     "(alpha_1..alpha_6, beta_1..beta_6)";
}

void TestGrblAxisMap::errors() {
    QFETCH(QString, text);
    QFETCH(QString, reason);
    try {
        GrblAxisMap::parse(text.toStdString());
        QFAIL("parse() should have thrown");
    } catch (const GrblAxisMap::Error& e) {
        QCOMPARE(QString::fromStdString(e.reason()), reason);
        QCOMPARE(QString(e.what()), "map: " + reason);
    }
}

void TestGrblAxisMap::canonicalText_data() {
    QTest::addColumn<QString>("text");
    QTest::addColumn<QString>("canonical");
    QTest::newRow("defaults dropped") << "X:alpha_1:1:0,Y:alpha_2:1"
                                      << "X:alpha_1,Y:alpha_2";
    QTest::newRow("scale kept") << "X:alpha_1:2.5"
                                << "X:alpha_1:2.5";
    QTest::newRow("scale 1 before an offset") << "Z:beta_2:1:5"
                                              << "Z:beta_2:1:5";
    QTest::newRow("order kept") << "Z:beta_2:80:-3,X:alpha_1"
                                << "Z:beta_2:80:-3,X:alpha_1";
    QTest::newRow("exponents") << "A:alpha_3:1e3:-2.5e-4"
                               << "A:alpha_3:1000:-0.00025";
    QTest::newRow("negative zero offset") << "X:alpha_1:1:-0"
                                          << "X:alpha_1:1:-0";
    QTest::newRow("thirds") << "X:alpha_1:0.3333333333333333"
                            << "X:alpha_1:0.3333333333333333";
}

void TestGrblAxisMap::canonicalText() {
    QFETCH(QString, text);
    QFETCH(QString, canonical);
    const GrblAxisMap m = GrblAxisMap::parse(text.toStdString());
    QCOMPARE(QString::fromStdString(m.toString()), canonical);
    const GrblAxisMap again = GrblAxisMap::parse(m.toString());
    QCOMPARE(again.toString(), m.toString());
    for (std::size_t i = 0; i < m.axes().size(); ++i) {  // bit for bit, -0.0 included
        QVERIFY(std::memcmp(&m.axes()[i].scale, &again.axes()[i].scale, sizeof(double)) == 0);
        QVERIFY(std::memcmp(&m.axes()[i].offset, &again.axes()[i].offset, sizeof(double)) == 0);
    }
}

void TestGrblAxisMap::builtInCodeIsChecked() {
    const GrblAxisMap m({GrblAxis{'Z', beta(1), 80, 0}, GrblAxis{'X', alpha(1), 2.5, 1}});
    QCOMPARE(m.toString(), std::string("Z:beta_1:80,X:alpha_1:2.5:1"));
    const auto refused = [](std::vector<GrblAxis> axes, const char* reason) {
        try {
            const GrblAxisMap made(std::move(axes));
            (void)made;
            return false;
        } catch (const GrblAxisMap::Error& e) {
            if (e.reason() != reason) qWarning("reason: %s", e.what());
            return e.reason() == reason;
        }
    };
    QVERIFY(refused({}, "no axis"));
    QVERIFY(
        refused({GrblAxis{'Q', alpha(1)}}, "axis 1: unknown axis 'Q' (axes: X, Y, Z, A, B, C)"));
    QVERIFY(refused({GrblAxis{'X', alpha(7)}}, "axis 1: tube 7 is outside 1..6"));
    QVERIFY(refused({GrblAxis{'X', alpha(1), 0.0}}, "axis 1: scale 0 must be finite and not 0"));
    QVERIFY(refused({GrblAxis{'X', alpha(1)}, GrblAxis{'X', beta(1)}},
                    "axis 2: duplicate axis X (item 1 maps it)"));
}

void TestGrblAxisMap::dofNames_data() {
    QTest::addColumn<QString>("name");
    QTest::addColumn<int>("kind");  // 0 alpha, 1 beta, -1 refused
    QTest::addColumn<int>("tube");
    QTest::newRow("alpha_1") << "alpha_1" << 0 << 1;
    QTest::newRow("beta_8") << "beta_8" << 1 << 8;
    QTest::newRow("beta_9") << "beta_9" << -1 << 0;
    QTest::newRow("alpha_") << "alpha_" << -1 << 0;
    QTest::newRow("Alpha_1") << "Alpha_1" << -1 << 0;
    QTest::newRow("alpha_1x") << "alpha_1x" << -1 << 0;
    QTest::newRow("alpha_-1") << "alpha_-1" << -1 << 0;
    QTest::newRow("beta1") << "beta1" << -1 << 0;
}

void TestGrblAxisMap::dofNames() {
    QFETCH(QString, name);
    QFETCH(int, kind);
    QFETCH(int, tube);
    const std::optional<Dof> d = parseDof(name.toStdString());
    QCOMPARE(d.has_value(), kind >= 0);
    if (!d) return;
    QCOMPARE(d->kind == Dof::Kind::Beta, kind == 1);
    QCOMPARE(d->tube, tube);
    QCOMPARE(QString::fromStdString(d->name()), name);
    QCOMPARE(d->order(), 2 * (tube - 1) + kind);
}

QTEST_GUILESS_MAIN(TestGrblAxisMap)
#include "tst_grbl_axis_map.moc"
