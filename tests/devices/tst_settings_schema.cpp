// ctr::devices::SettingsSchema: validate() fills defaults and names the key and the reason of
// every refusal (ranges inclusive, types, choices, required settings, a String's own rule,
// integers past 2^53, non-finite numbers); valueFromText() reads URI text strictly; a schema
// that is itself wrong is a logic_error; the simulator's schema holds its settings.
#include <QtTest>

#include "qtest_ctr.h"  // QCOMPARE on ctrsense enums prints names (the toString trap)

#include <cmath>
#include <cstring>
#include <limits>

#include "ctr/devices/device_factory.h"
#include "ctr/devices/settings_schema.h"
#include "ctr/devices/simulator_device.h"
#include "example_factories.h"

using namespace ctr;
using namespace ctr::devices;

Q_DECLARE_METATYPE(ctr::devices::SettingSpec)

namespace {

/// One spec of each type, plus a required one and a checked String.
SettingsSchema testSchema() {
    using S = SettingSpec;
    return SettingsSchema(
        QStringLiteral("test"),
        {S::boolean("enabled", true, "on or off"),
         S::integer("queue_capacity", "samples", 16, 4194304, 16384, "queue size"),
         S::integer("seed", {}, 0, kMaxExactInteger, 1, "seed"),
         S::real("rate_hz", "Hz", 1, 8000, 1000, "sample rate"),
         S::real("offset_m", "m", -0.5, 0.5, 0, "an offset"), S::text("label", "none", "a name"),
         S::choice("pacing", {"realtime", "as_fast_as_possible"}, "realtime", "pacing"),
         S::text("address", {}, "host").inUri(UriPart::Host).mandatory(),
         S::text("code", "ab", "two letters").checkedBy([](const QString& v) -> std::string {
             return v.size() == 2 ? std::string() : "must be two letters";
         })});
}

QJsonObject withAddress(QJsonObject o) {
    o.insert("address", "10.0.0.1");
    return o;
}

QJsonObject parse(const QString& json) {
    QJsonParseError error;
    const QJsonDocument doc = QJsonDocument::fromJson(json.toUtf8(), &error);
    if (error.error != QJsonParseError::NoError) qFatal("bad test JSON: %s", qPrintable(json));
    return doc.object();
}

}  // namespace

class TestSettingsSchema : public QObject {
    Q_OBJECT
private slots:
    void defaultsFilledIn();
    void rangesAreInclusive_data();
    void rangesAreInclusive();
    void errorsNameTheKey_data();
    void errorsNameTheKey();
    void codeBuiltValuesChecked();
    void integersExactAndNormalised();
    void unknownKeyQuotedWhenNotPlain();
    void valueFromText_data();
    void valueFromText();
    void valueFromTextErrors_data();
    void valueFromTextErrors();
    void valueTextRoundTrip();
    void schemaBugsAreLogicErrors_data();
    void schemaBugsAreLogicErrors();
    void factoryDefaultsDeriveFromSchema();
    void simulatorSchema();
};

void TestSettingsSchema::defaultsFilledIn() {
    const SettingsSchema s = testSchema();
    QCOMPARE(s.kind(), QStringLiteral("test"));
    QCOMPARE(s.specs().size(), 9);
    const QJsonObject d = s.defaults();
    QCOMPARE(d.size(), 8);  // the required address has no default
    QVERIFY(!d.contains("address"));

    const QJsonObject v = s.validate(withAddress({{"rate_hz", 2500}}));
    QCOMPARE(v.size(), 9);  // complete
    QCOMPARE(v.value("rate_hz").toDouble(), 2500.0);
    QCOMPARE(v.value("enabled").toBool(), true);
    QCOMPARE(v.value("queue_capacity").toInteger(), qint64(16384));
    QCOMPARE(v.value("seed").toInteger(), qint64(1));
    QCOMPARE(v.value("offset_m").toDouble(), 0.0);
    QCOMPARE(v.value("label").toString(), QStringLiteral("none"));
    QCOMPARE(v.value("pacing").toString(), QStringLiteral("realtime"));
    QCOMPARE(v.value("address").toString(), QStringLiteral("10.0.0.1"));
    QCOMPARE(v.value("code").toString(), QStringLiteral("ab"));
    // What validate() returns validates to itself.
    QCOMPARE(s.validate(v), v);

    const SettingSpec* rate = s.find("rate_hz");
    QVERIFY(rate);
    QCOMPARE(rate->unit, QStringLiteral("Hz"));
    QCOMPARE(rate->min, 1.0);
    QCOMPARE(rate->max, 8000.0);
    QCOMPARE(rate->type, SettingType::Double);
    QCOMPARE(QString(toString(rate->type)), QStringLiteral("double"));
    QCOMPARE(s.findUriPart(UriPart::Host), s.find("address"));
    QVERIFY(!s.findUriPart(UriPart::Port));
    QVERIFY(!s.find("rate"));
}

void TestSettingsSchema::rangesAreInclusive_data() {
    QTest::addColumn<QString>("key");
    QTest::addColumn<double>("value");
    QTest::addColumn<bool>("accepted");
    QTest::newRow("rate at min") << "rate_hz" << 1.0 << true;
    QTest::newRow("rate at max") << "rate_hz" << 8000.0 << true;
    QTest::newRow("rate below min") << "rate_hz" << std::nextafter(1.0, 0.0) << false;
    QTest::newRow("rate above max") << "rate_hz" << std::nextafter(8000.0, 1e9) << false;
    QTest::newRow("offset at -0.5") << "offset_m" << -0.5 << true;
    QTest::newRow("offset at 0.5") << "offset_m" << 0.5 << true;
    QTest::newRow("offset past 0.5") << "offset_m" << 0.5000001 << false;
    QTest::newRow("queue at 16") << "queue_capacity" << 16.0 << true;
    QTest::newRow("queue at 4194304") << "queue_capacity" << 4194304.0 << true;
    QTest::newRow("queue at 15") << "queue_capacity" << 15.0 << false;
    QTest::newRow("queue at 4194305") << "queue_capacity" << 4194305.0 << false;
    QTest::newRow("seed at 2^53") << "seed" << kMaxExactInteger << true;
    QTest::newRow("seed at 0") << "seed" << 0.0 << true;
    QTest::newRow("seed at -1") << "seed" << -1.0 << false;
}

void TestSettingsSchema::rangesAreInclusive() {
    QFETCH(QString, key);
    QFETCH(double, value);
    QFETCH(bool, accepted);
    const SettingsSchema s = testSchema();
    try {
        const QJsonObject v = s.validate(withAddress({{key, value}}));
        QVERIFY2(accepted, "accepted a value outside the range");
        QCOMPARE(v.value(key).toDouble(), value);
    } catch (const DeviceFactory::SettingsError& e) {
        QVERIFY2(!accepted, e.what());
        QCOMPARE(QString::fromStdString(e.field()), key);
        QVERIFY2(QString(e.what()).contains("must be in "), e.what());
    }
}

void TestSettingsSchema::errorsNameTheKey_data() {
    QTest::addColumn<QString>("json");
    QTest::addColumn<QString>("field");
    QTest::addColumn<QString>("reason");  // the whole reason
    QTest::newRow("unknown key")
        << R"({"address": "a", "rate": 1})"
        << "rate"
        << "unknown setting (known: enabled, queue_capacity, seed, rate_hz, offset_m, label, "
           "pacing, address, code)";
    QTest::newRow("bool as string") << R"({"address": "a", "enabled": "yes"})"
                                    << "enabled"
                                    << "must be true or false, got 'yes'";
    QTest::newRow("bool as number") << R"({"address": "a", "enabled": 1})"
                                    << "enabled"
                                    << "must be true or false, got 1";
    QTest::newRow("int fractional") << R"({"address": "a", "queue_capacity": 100.5})"
                                    << "queue_capacity"
                                    << "must be a whole number, got 100.5";
    QTest::newRow("int as string") << R"({"address": "a", "queue_capacity": "100"})"
                                   << "queue_capacity"
                                   << "must be a whole number, got '100'";
    QTest::newRow("int out of range") << R"({"address": "a", "queue_capacity": 2})"
                                      << "queue_capacity"
                                      << "must be in 16..4194304 samples, got 2";
    QTest::newRow("int past 2^53") << R"({"address": "a", "seed": 9007199254740993})"
                                   << "seed"
                                   << "must be in 0..9007199254740992, got 9007199254740993";
    QTest::newRow("double as string") << R"({"address": "a", "rate_hz": "fast"})"
                                      << "rate_hz"
                                      << "must be a number, got 'fast'";
    QTest::newRow("double null") << R"({"address": "a", "rate_hz": null})"
                                 << "rate_hz"
                                 << "must be a number, got null";
    QTest::newRow("double array") << R"({"address": "a", "rate_hz": [1]})"
                                  << "rate_hz"
                                  << "must be a number, got an array";
    QTest::newRow("double too high") << R"({"address": "a", "rate_hz": 9000})"
                                     << "rate_hz"
                                     << "must be in 1..8000 Hz, got 9000 Hz";
    QTest::newRow("double tiny") << R"({"address": "a", "rate_hz": 1e-300})"
                                 << "rate_hz"
                                 << "must be in 1..8000 Hz, got 1e-300 Hz";
    QTest::newRow("string as number") << R"({"address": "a", "label": 5})"
                                      << "label"
                                      << "must be a string, got 5";
    QTest::newRow("string's own rule") << R"({"address": "a", "code": "abc"})"
                                       << "code"
                                       << "must be two letters";
    QTest::newRow("unknown choice") << R"({"address": "a", "pacing": "fast"})"
                                    << "pacing"
                                    << "must be one of realtime, as_fast_as_possible; got 'fast'";
    QTest::newRow("choice as bool") << R"({"address": "a", "pacing": true})"
                                    << "pacing"
                                    << "must be one of realtime, as_fast_as_possible; got true";
    QTest::newRow("required missing") << R"({})"
                                      << "address"
                                      << "missing (a required setting: host)";
    QTest::newRow("required as object") << R"({"address": {}})"
                                        << "address"
                                        << "must be a string, got an object";
}

void TestSettingsSchema::errorsNameTheKey() {
    QFETCH(QString, json);
    QFETCH(QString, field);
    QFETCH(QString, reason);
    try {
        testSchema().validate(parse(json));
        QFAIL("validate() should have thrown");
    } catch (const DeviceFactory::SettingsError& e) {
        QCOMPARE(QString::fromStdString(e.field()), field);
        QCOMPARE(QString::fromStdString(e.reason()), reason);
        QCOMPARE(QString(e.what()), "test settings: " + field + ": " + reason);
    }
}

void TestSettingsSchema::codeBuiltValuesChecked() {
    // JSON text cannot hold NaN or infinity; a QJsonObject built in code can.
    const SettingsSchema s = testSchema();
    for (const double bad :
         {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
          -std::numeric_limits<double>::infinity()}) {
        for (const char* key : {"rate_hz", "queue_capacity"}) {
            try {
                s.validate(withAddress({{key, bad}}));
                QFAIL("a non-finite number was accepted");
            } catch (const DeviceFactory::SettingsError& e) {
                QCOMPARE(e.field(), std::string(key));
                QVERIFY2(e.reason().starts_with("must be finite, got "), e.what());
            }
        }
    }
}

void TestSettingsSchema::integersExactAndNormalised() {
    const SettingsSchema s = testSchema();
    // A whole double becomes an exact JSON integer; a Double given as integer becomes a double.
    const QJsonObject v = s.validate(withAddress({{"seed", 9007199254740992.0}, {"rate_hz", 50}}));
    QCOMPARE(v.value("seed").toInteger(), qint64(9007199254740992));
    QCOMPARE(QJsonDocument(v).toJson(QJsonDocument::Compact).contains("\"seed\":9007199254740992"),
             true);
    QCOMPARE(v.value("rate_hz").toDouble(), 50.0);
    // A double and an integer of one value are equal QJsonValues (canonical URIs rely on it).
    QCOMPARE(QJsonValue(1000.0), QJsonValue(qint64(1000)));
    QVERIFY(QJsonValue(1000.5) != QJsonValue(qint64(1000)));
}

void TestSettingsSchema::unknownKeyQuotedWhenNotPlain() {
    try {
        testSchema().validate(withAddress({{"\x1b[2Jrate", 1}}));
        QFAIL("accepted");
    } catch (const DeviceFactory::SettingsError& e) {
        QCOMPARE(e.field(), std::string("'\\x1b[2Jrate'"));
        QVERIFY(!QString(e.what()).contains(QChar(0x1b)));
    }
    const QString longKey(5000, QLatin1Char('k'));
    try {
        testSchema().validate(withAddress({{longKey, 1}}));
        QFAIL("accepted");
    } catch (const DeviceFactory::SettingsError& e) {
        QVERIFY2(e.field().size() < 80, e.what());
        QVERIFY2(e.field().ends_with("... (5000 bytes)"), e.what());
    }
}

void TestSettingsSchema::valueFromText_data() {
    QTest::addColumn<QString>("key");
    QTest::addColumn<QString>("text");
    QTest::addColumn<QJsonValue>("value");
    QTest::newRow("bool 1") << "enabled"
                            << "1" << QJsonValue(true);
    QTest::newRow("bool true") << "enabled"
                               << "true" << QJsonValue(true);
    QTest::newRow("bool 0") << "enabled"
                            << "0" << QJsonValue(false);
    QTest::newRow("bool false") << "enabled"
                                << "false" << QJsonValue(false);
    QTest::newRow("int") << "queue_capacity"
                         << "4096" << QJsonValue(qint64(4096));
    QTest::newRow("int negative") << "seed"
                                  << "-3" << QJsonValue(qint64(-3));
    QTest::newRow("double") << "rate_hz"
                            << "0.015" << QJsonValue(0.015);
    QTest::newRow("double exponent") << "rate_hz"
                                     << "8e3" << QJsonValue(8000.0);
    QTest::newRow("double integer text") << "rate_hz"
                                         << "8000" << QJsonValue(8000.0);
    QTest::newRow("double negative") << "offset_m"
                                     << "-0.25" << QJsonValue(-0.25);
    QTest::newRow("string as is") << "label"
                                  << " a b&c " << QJsonValue(" a b&c ");
    QTest::newRow("choice as is") << "pacing"
                                  << "fast" << QJsonValue("fast");  // validate() judges
}

void TestSettingsSchema::valueFromText() {
    QFETCH(QString, key);
    QFETCH(QString, text);
    QFETCH(QJsonValue, value);
    const SettingsSchema s = testSchema();
    const QJsonValue got = s.valueFromText(*s.find(key), text);
    QCOMPARE(got.type(), value.type());
    QCOMPARE(got, value);
}

void TestSettingsSchema::valueFromTextErrors_data() {
    QTest::addColumn<QString>("key");
    QTest::addColumn<QString>("text");
    QTest::addColumn<QString>("reason");
    QTest::newRow("bool yes") << "enabled"
                              << "yes"
                              << "must be 0, 1, true or false, got 'yes'";
    QTest::newRow("bool TRUE") << "enabled"
                               << "TRUE"
                               << "must be 0, 1, true or false, got 'TRUE'";
    QTest::newRow("int fraction") << "seed"
                                  << "1.5"
                                  << "'1.5' is not a whole number";
    QTest::newRow("int exponent") << "seed"
                                  << "1e3"
                                  << "'1e3' is not a whole number";
    QTest::newRow("int plus") << "seed"
                              << "+1"
                              << "'+1' is not a whole number";
    QTest::newRow("int space") << "seed"
                               << " 12"
                               << "' 12' is not a whole number";
    QTest::newRow("int trailing") << "seed"
                                  << "12 "
                                  << "'12 ' is not a whole number";
    QTest::newRow("int empty") << "seed"
                               << ""
                               << "is empty (a whole number expected)";
    QTest::newRow("int huge") << "seed"
                              << "99999999999999999999"
                              << "'99999999999999999999' is out of range";
    QTest::newRow("double garbage") << "rate_hz"
                                    << "8k"
                                    << "'8k' is not a number";
    QTest::newRow("double comma") << "rate_hz"
                                  << "1,5"
                                  << "'1,5' is not a number";
    QTest::newRow("double hex") << "rate_hz"
                                << "0x10"
                                << "'0x10' is not a number";
    QTest::newRow("double nan") << "rate_hz"
                                << "nan"
                                << "'nan' is not a finite number";
    QTest::newRow("double inf") << "rate_hz"
                                << "-inf"
                                << "'-inf' is not a finite number";
    QTest::newRow("double overflow") << "rate_hz"
                                     << "1e400"
                                     << "'1e400' is out of range";
    QTest::newRow("double control") << "rate_hz"
                                    << "1\x1b"
                                    << "'1\\x1b' is not a number";
}

void TestSettingsSchema::valueFromTextErrors() {
    QFETCH(QString, key);
    QFETCH(QString, text);
    QFETCH(QString, reason);
    const SettingsSchema s = testSchema();
    try {
        s.valueFromText(*s.find(key), text);
        QFAIL("valueFromText() should have thrown");
    } catch (const DeviceFactory::SettingsError& e) {
        QCOMPARE(QString::fromStdString(e.field()), key);
        QCOMPARE(QString::fromStdString(e.reason()), reason);
    }
}

void TestSettingsSchema::valueTextRoundTrip() {
    const SettingsSchema s = testSchema();
    const SettingSpec& rate = *s.find("rate_hz");
    // (No -0.0: Qt 6.4's QJsonValue(-0.0) holds the integer 0, so settings never hold it.)
    for (const double x : {0.1, 1.0 / 3.0, 1e-5, 8000.0, 5e-324, 1.7976931348623157e308}) {
        const QString text = SettingsSchema::valueToText(rate, x);
        const double back = s.valueFromText(rate, text).toDouble();
        QVERIFY2(std::memcmp(&back, &x, sizeof x) == 0, qPrintable(text));
    }
    QCOMPARE(SettingsSchema::valueToText(rate, 0.015), QStringLiteral("0.015"));
    QCOMPARE(SettingsSchema::valueToText(rate, 8000.0), QStringLiteral("8000"));
    QCOMPARE(SettingsSchema::valueToText(*s.find("enabled"), false), QStringLiteral("0"));
    QCOMPARE(SettingsSchema::valueToText(*s.find("seed"), qint64(9007199254740992)),
             QStringLiteral("9007199254740992"));
}

void TestSettingsSchema::schemaBugsAreLogicErrors_data() {
    using S = SettingSpec;
    QTest::addColumn<QList<SettingSpec>>("specs");
    QTest::addColumn<QString>("what");
    QTest::newRow("camelCase") << QList<S>{S::real("rateHz", "Hz", 1, 2, 1, "")}
                               << "rateHz: name is not snake_case";
    QTest::newRow("repeated") << QList<S>{S::boolean("a", true, ""), S::boolean("a", true, "")}
                              << "a: name repeated";
    QTest::newRow("default out of range")
        << QList<S>{S::real("x_m", "m", 0, 1, 2, "")} << "x_m: default refused";
    QTest::newRow("default not whole")
        << QList<S>{S::integer("n", "", 0, 10, 2.5, "")} << "n: default refused";
    QTest::newRow("choice default")
        << QList<S>{S::choice("c", {"a", "b"}, "z", "")} << "c: default refused";
    QTest::newRow("no choices") << QList<S>{S::choice("c", {}, "z", "")}
                                << "c: a Choice without choices";
    QTest::newRow("min > max") << QList<S>{S::real("x", "", 2, 1, 1.5, "")} << "x: min > max";
    QTest::newRow("int past 2^53") << QList<S>{S::integer("n", "", 0, 1e17, 0, "")}
                                   << "n: an Int range must be whole numbers within +-2^53";
    QTest::newRow("two hosts") << QList<S>{S::text("a", "", "").inUri(UriPart::Host),
                                           S::text("b", "", "").inUri(UriPart::Host)}
                               << "b: a second setting in the URI's host";
    QTest::newRow("port as double")
        << QList<S>{S::real("port", "", 1, 2, 1, "").inUri(UriPart::Port)}
        << "port: wrong type for its URI part";
}

void TestSettingsSchema::schemaBugsAreLogicErrors() {
    QFETCH(QList<SettingSpec>, specs);
    QFETCH(QString, what);
    try {
        SettingsSchema schema(QStringLiteral("bug"), specs);
        QFAIL("a wrong schema was accepted");
    } catch (const std::logic_error& e) {
        QVERIFY2(QString(e.what()).startsWith("bug settings schema: " + what), e.what());
    }
}

void TestSettingsSchema::factoryDefaultsDeriveFromSchema() {
    const test::ExampleFactory jr3 = test::jr3Factory();
    QCOMPARE(jr3.defaultSettings(), jr3.settingsSchema().defaults());
    QCOMPARE(jr3.defaultSettings().value("device").toString(), QStringLiteral("/dev/jr3"));
    QCOMPARE(jr3.uriSchemes(), QStringList{"jr3"});
    QCOMPARE(jr3.probe({}), Presence::Unknown);  // the default
    QVERIFY_THROWS_EXCEPTION(DeviceFactory::SettingsError, jr3.probe({{"channel", 9}}));
    QCOMPARE(jr3.validateSettings({{"filter", 1}}).value("filter").toInteger(), qint64(1));
    QCOMPARE(QString(toString(Presence::No)), QStringLiteral("no"));
    QCOMPARE(QString(toString(Presence::Unknown)), QStringLiteral("unknown"));
}

void TestSettingsSchema::simulatorSchema() {
    const SettingsSchema& s = simulatorSettingsSchema();
    QStringList names;
    for (const SettingSpec& spec : s.specs()) names << spec.name;
    QCOMPARE(names,
             QStringList({"robot", "robot_json", "rate_hz", "realistic_noise", "seed", "pacing",
                          "marker_rate_hz", "script", "tip_mass_kg", "full_scale_force_n",
                          "full_scale_moment_nm", "max_samples", "queue_capacity"}));
    QCOMPARE(s.find("rate_hz")->min, 1.0);
    QCOMPARE(s.find("rate_hz")->max, 8000.0);
    QCOMPARE(s.find("rate_hz")->defaultValue.toDouble(), 1000.0);
    QCOMPARE(s.find("full_scale_moment_nm")->unit, QStringLiteral("N·m"));
    QCOMPARE(s.find("pacing")->choices, QStringList({"realtime", "as_fast_as_possible"}));
    QCOMPARE(s.find("script")->choices, QStringList({"constant", "paper_sweep"}));
    QCOMPARE(s.find("queue_capacity")->type, SettingType::Int);
    // The schema's defaults are SimulatorSettings{}'s, and one range rules both paths: JSON
    // and settings built in code.
    QCOMPARE(s.defaults(), SimulatorSettings{}.toJson());
    QCOMPARE(SimulatorSettings::fromJson({{"rate_hz", 8000}}).sampleRateHz, 8000.0);
    SimulatorSettings code;
    code.tipMassKg = 1.5;
    try {
        SimulatorSettings::fromJson(code.toJson());
        QFAIL("accepted");
    } catch (const DeviceFactory::SettingsError& e) {
        QCOMPARE(e.reason(), std::string("must be in 0..1 kg, got 1.5 kg"));
    }
}

QTEST_GUILESS_MAIN(TestSettingsSchema)
#include "tst_settings_schema.moc"
