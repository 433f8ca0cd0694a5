// Device URIs (ctr/devices/device_uri.h): the four examples parse into the settings
// their schemas describe (the simulator's real one; JR3, Net F/T and GRBL from
// example_factories.h); malformed URIs are refused with the exact part and reason; user text in
// messages is a short escaped excerpt; settings -> canonical URI -> settings is exact.
#include <QtTest>

#include <cmath>
#include <cstring>

#include "ctr/devices/device_uri.h"
#include "ctr/devices/simulator_device.h"
#include "example_factories.h"

using namespace ctr;
using namespace ctr::devices;

class TestDeviceUri : public QObject {
    Q_OBJECT

private:
    SimulatorFactory m_sim;
    test::ExampleRegistry m_examples;
    DeviceRegistry m_registry;

private slots:
    void initTestCase();
    void simulatorExample();
    void jr3Example();
    void netftExample();
    void grblExample();
    void defaultsAndEquivalentForms();
    void splitParts();
    void malformed_data();
    void malformed();
    void messageFormat();
    void userTextIsQuoted();
    void canonicalUris_data();
    void canonicalUris();
    void roundTrip_data();
    void roundTrip();
    void writerRefusesWhatAUriCannotHold();
    void schemeMustBelongToTheFactory();
};

void TestDeviceUri::initTestCase() {
    QVERIFY(m_registry.registerFactory(&m_sim));
    m_examples.registerAll(m_registry);
    QCOMPARE(m_registry.factories().size(), 4);
    QVERIFY(m_registry.errors().isEmpty());
}

void TestDeviceUri::simulatorExample() {
    const ResolvedDeviceUri r = parseDeviceUri("sim://?rate_hz=8000&tip_mass_kg=0.015", m_registry);
    QCOMPARE(r.factory, &m_sim);
    QCOMPARE(r.scheme, QStringLiteral("sim"));
    QCOMPARE(r.settings.size(), 13);  // complete: the rest at their defaults
    QCOMPARE(r.settings.value("rate_hz").toDouble(), 8000.0);
    QCOMPARE(r.settings.value("tip_mass_kg").toDouble(), 0.015);
    QCOMPARE(r.settings.value("pacing").toString(), QStringLiteral("realtime"));
    const SimulatorSettings s = SimulatorSettings::fromJson(r.settings);
    QCOMPARE(s.sampleRateHz, 8000.0);
    QCOMPARE(s.tipMassKg, 0.015);
    QCOMPARE(s.queues.wrenches, std::size_t(16384));
    // The factory makes a device from them.
    std::unique_ptr<Device> d(r.factory->create(r.settings));
    QCOMPARE(d->nominalSampleRateHz(), 8000.0);
}

void TestDeviceUri::jr3Example() {
    const ResolvedDeviceUri r = parseDeviceUri(
        "jr3:///dev/jr3?channel=0&filter=1&rate_hz=8000&ioctl_version=new&left_handed=0",
        m_registry);
    QCOMPARE(r.factory, &m_examples.jr3);
    const QJsonObject expected{{"device", "/dev/jr3"}, {"channel", 0},
                               {"filter", 1},          {"rate_hz", 8000.0},
                               {"ioctl_version", "new"}, {"left_handed", false}};
    QCOMPARE(r.settings, expected);
    QCOMPARE(r.settings.value("filter").toInteger(), qint64(1));
    QVERIFY(r.settings.value("left_handed").isBool());
    // Another device file, another channel, true for a bool.
    const QJsonObject other =
        parseDeviceUri("jr3:///dev/jr3-b?channel=3&left_handed=true", m_registry).settings;
    QCOMPARE(other.value("device").toString(), QStringLiteral("/dev/jr3-b"));
    QCOMPARE(other.value("channel").toInteger(), qint64(3));
    QCOMPARE(other.value("left_handed").toBool(), true);
}

void TestDeviceUri::netftExample() {
    const ResolvedDeviceUri r = parseDeviceUri(
        "netft://192.168.1.1:49152?counts_per_force=1000000&counts_per_torque=1000000", m_registry);
    QCOMPARE(r.factory, &m_examples.netft);
    const QJsonObject expected{{"address", "192.168.1.1"},
                               {"port", 49152},
                               {"counts_per_force", 1e6},
                               {"counts_per_torque", 1e6},
                               {"rate_hz", 1000.0}};
    QCOMPARE(r.settings, expected);
    // The default port; an IPv6 address; a host name.
    QCOMPARE(parseDeviceUri("netft://10.0.0.7", m_registry).settings.value("port").toInteger(),
             qint64(49152));
    const QJsonObject v6 = parseDeviceUri("netft://[fe80::1]:50000", m_registry).settings;
    QCOMPARE(v6.value("address").toString(), QStringLiteral("fe80::1"));
    QCOMPARE(v6.value("port").toInteger(), qint64(50000));
    QCOMPARE(parseDeviceUri("netft://ft-sensor.lab", m_registry).settings.value("address"),
             QJsonValue("ft-sensor.lab"));
}

void TestDeviceUri::grblExample() {
    const ResolvedDeviceUri r = parseDeviceUri(
        "grbl:///dev/ttyUSB0?baud=115200&map=X:alpha_1,Y:alpha_2,Z:beta_2", m_registry);
    QCOMPARE(r.factory, &m_examples.grbl);
    QCOMPARE(r.settings.value("serial_port").toString(), QStringLiteral("/dev/ttyUSB0"));
    QCOMPARE(r.settings.value("baud").toInteger(), qint64(115200));
    const QString map = r.settings.value("map").toString();
    QCOMPARE(map, QStringLiteral("X:alpha_1,Y:alpha_2,Z:beta_2"));
    const GrblAxisMap parsed = GrblAxisMap::parse(map.toStdString());
    QCOMPARE(parsed.axes().size(), std::size_t(3));
    QCOMPARE(parsed.findAxis('Z')->dof, (Dof{Dof::Kind::Beta, 2}));
    // The map's default, and a percent-encoded one.
    QCOMPARE(parseDeviceUri("grbl://", m_registry).settings.value("map").toString(),
             QStringLiteral("X:alpha_1,Y:alpha_2"));
    QCOMPARE(parseDeviceUri("grbl:///dev/ttyACM0?map=X%3Aalpha_1%3A2.5", m_registry)
                 .settings.value("map")
                 .toString(),
             QStringLiteral("X:alpha_1:2.5"));
}

void TestDeviceUri::defaultsAndEquivalentForms() {
    const QJsonObject defaults = m_sim.defaultSettings();
    for (const char* uri : {"sim://", "sim://?", "sim:///", "SIM://", "Simulator://", "sim:///?"})
        QCOMPARE(parseDeviceUri(uri, m_registry).settings, defaults);
    QCOMPARE(parseDeviceUri("simulator://?seed=5", m_registry).scheme, QStringLiteral("simulator"));
    // '+' is a plus sign; percent-encoding decodes to UTF-8; '=' after the first is the value's.
    const QJsonObject s =
        parseDeviceUri("sim://?robot=/data/a+b%20c%C3%A9%26%3D=x.json", m_registry).settings;
    QCOMPARE(s.value("robot").toString(), QString::fromUtf8("/data/a+b c\xc3\xa9&==x.json"));
    QCOMPARE(parseDeviceUri("sim://?robot=/r/x.json", m_registry).settings.value("robot"),
             QJsonValue("/r/x.json"));
    // A raw non-ASCII character (an IRI) is taken as its UTF-8.
    QCOMPARE(parseDeviceUri(QString::fromUtf8("sim://?robot=/r/\xc3\xa9.json"), m_registry)
                 .settings.value("robot"),
             QJsonValue(QString::fromUtf8("/r/\xc3\xa9.json")));
}

void TestDeviceUri::splitParts() {
    const DeviceUriParts p = splitDeviceUri("netft://192.168.1.1:49152/x?b=2&a=1&b=3");
    QCOMPARE(p.scheme, QStringLiteral("netft"));
    QCOMPARE(p.host, QStringLiteral("192.168.1.1"));
    QVERIFY(p.hasPort);
    QCOMPARE(p.port, QStringLiteral("49152"));
    QCOMPARE(p.path, QStringLiteral("/x"));
    QCOMPARE(p.query.size(), 3);  // repeats kept: settingsFromUri refuses them
    QCOMPARE(p.query[0].first, QStringLiteral("b"));
    QCOMPARE(p.query[2].second, QStringLiteral("3"));
    const DeviceUriParts j = splitDeviceUri("jr3:///dev/jr3");
    QCOMPARE(j.host, QString());
    QVERIFY(!j.hasPort);
    QCOMPARE(j.path, QStringLiteral("/dev/jr3"));
    QVERIFY(j.query.isEmpty());
}

void TestDeviceUri::malformed_data() {
    QTest::addColumn<QString>("uri");
    QTest::addColumn<QString>("part");
    QTest::addColumn<QString>("reason");  // the whole reason
    QTest::newRow("empty") << ""
                           << "scheme"
                           << "missing (the URI is empty; e.g. sim://)";
    QTest::newRow("no scheme") << "sim"
                               << "scheme"
                               << "missing (a device URI starts with scheme://, e.g. sim://)";
    QTest::newRow("no slashes") << "sim:"
                                << "uri"
                                << "'//' expected after 'sim:' (e.g. sim://)";
    QTest::newRow("one slash") << "sim:/x"
                               << "uri"
                               << "'//' expected after 'sim:' (e.g. sim://)";
    QTest::newRow("bad scheme")
        << "1sim://"
        << "scheme"
        << "'1sim' is not a scheme (a letter, then letters, digits, '+', '-', '.')";
    QTest::newRow("unknown scheme") << "foo://?a=1"
                                    << "scheme"
                                    << "unknown 'foo' (known: sim, simulator, jr3, netft, grbl)";
    QTest::newRow("raw space") << "sim://?robot=a b"
                               << "uri"
                               << "a raw space or control character ' ' at byte 15 (percent-encode "
                                  "it)";
    QTest::newRow("fragment") << "sim://?seed=1#top"
                              << "fragment"
                              << "not supported: '#top'";
    QTest::newRow("rate out of range") << "sim://?rate_hz=9000"
                                       << "query.rate_hz"
                                       << "must be in 1..8000 Hz, got 9000 Hz";
    QTest::newRow("rate not a number") << "sim://?rate_hz=8k"
                                       << "query.rate_hz"
                                       << "'8k' is not a number";
    QTest::newRow("rate NaN") << "sim://?rate_hz=nan"
                              << "query.rate_hz"
                              << "'nan' is not a finite number";
    QTest::newRow("rate trailing garbage") << "sim://?rate_hz=1000x"
                                           << "query.rate_hz"
                                           << "'1000x' is not a number";
    QTest::newRow("rate empty") << "sim://?rate_hz="
                                << "query.rate_hz"
                                << "is empty (a number expected)";
    QTest::newRow("repeated key") << "sim://?rate_hz=1000&seed=2&rate_hz=2000"
                                  << "query.rate_hz"
                                  << "given twice";
    QTest::newRow("unknown key")
        << "sim://?rate=1000"
        << "query.rate"
        << "unknown setting (known: robot, robot_json, rate_hz, realistic_noise, seed, pacing, "
           "marker_rate_hz, script, tip_mass_kg, full_scale_force_n, full_scale_moment_nm, "
           "max_samples, queue_capacity)";
    QTest::newRow("old camelCase key") << "sim://?sampleRateHz=1000"
                                       << "query.sampleRateHz"
                                       << "unknown setting (known: robot, robot_json, rate_hz, "
                                          "realistic_noise, seed, pacing, marker_rate_hz, script, "
                                          "tip_mass_kg, full_scale_force_n, full_scale_moment_nm, "
                                          "max_samples, queue_capacity)";
    QTest::newRow("key without value") << "sim://?rate_hz"
                                       << "query"
                                       << "item 1 'rate_hz' has no '=' (key=value)";
    QTest::newRow("stray ampersand") << "sim://?seed=1&&rate_hz=2"
                                     << "query"
                                     << "item 2 is empty (a stray '&')";
    QTest::newRow("trailing ampersand") << "sim://?seed=1&"
                                        << "query"
                                        << "item 2 is empty (a stray '&')";
    QTest::newRow("no key") << "sim://?=5"
                            << "query"
                            << "item 1 '=5' has no key";
    QTest::newRow("bool yes") << "sim://?realistic_noise=yes"
                              << "query.realistic_noise"
                              << "must be 0, 1, true or false, got 'yes'";
    QTest::newRow("choice") << "sim://?pacing=fast"
                            << "query.pacing"
                            << "must be one of realtime, as_fast_as_possible; got 'fast'";
    QTest::newRow("negative seed") << "sim://?seed=-1"
                                   << "query.seed"
                                   << "must be in 0..9007199254740992, got -1";
    QTest::newRow("bad percent") << "sim://?tip_mass_kg=0.01%"
                                 << "query.tip_mass_kg"
                                 << "bad percent-encoding '%' ('%' and two hex digits)";
    QTest::newRow("bad percent hex") << "sim://?robot=%zz"
                                     << "query.robot"
                                     << "bad percent-encoding '%zz' ('%' and two hex digits)";
    QTest::newRow("NUL") << "sim://?robot=a%00b"
                         << "query.robot"
                         << "a NUL byte (%00)";
    QTest::newRow("not UTF-8") << "sim://?robot=%ff"
                               << "query.robot"
                               << "percent-encoded bytes are not UTF-8: '%ff'";
    QTest::newRow("host for sim") << "sim://localhost"
                                  << "host"
                                  << "sim takes no host, got 'localhost'";
    QTest::newRow("two slashes before a device")
        << "jr3://dev/jr3"
        << "host"
        << "jr3 takes no host, got 'dev' (a path after an empty host takes three slashes: "
           "jr3:///dev/...)";
    QTest::newRow("path for sim") << "sim:///dev/x"
                                  << "path"
                                  << "sim takes no path, got '/dev/x'";
    QTest::newRow("port for jr3") << "jr3://:5"
                                  << "host"
                                  << "missing before the port";
    QTest::newRow("port out of range") << "netft://192.168.1.1:99999"
                                       << "port"
                                       << "must be in 1..65535, got 99999";
    QTest::newRow("port 0") << "netft://192.168.1.1:0"
                            << "port"
                            << "must be in 1..65535, got 0";
    QTest::newRow("empty port") << "netft://192.168.1.1:"
                                << "port"
                                << "empty (digits expected after ':')";
    QTest::newRow("port name") << "netft://192.168.1.1:http"
                               << "port"
                               << "'http' is not a number";
    QTest::newRow("missing host") << "netft://?rate_hz=10"
                                  << "host"
                                  << "missing (a required setting: the sensor's IP address)";
    QTest::newRow("user info") << "netft://admin:pw@192.168.1.1"
                               << "userinfo"
                               << "not supported (no user name or password in a device URI): "
                                  "'admin:pw@'";
    QTest::newRow("unclosed IPv6") << "netft://[fe80::1:80"
                                   << "host"
                                   << "IPv6 address without its closing ']': '[fe80::1:80'";
    QTest::newRow("not IPv6") << "netft://[host]"
                              << "host"
                              << "'[host]' is not an IPv6 address";
    QTest::newRow("bad host character") << "netft://a<b"
                                        << "host"
                                        << "character '<' is not allowed in a host name "
                                           "(percent-encode it)";
    QTest::newRow("part as query key") << "netft://10.0.0.1?port=1"
                                       << "query.port"
                                       << "is given by the URI's port, not as a query key";
    QTest::newRow("int fraction") << "jr3:///dev/jr3?channel=1.5"
                                  << "query.channel"
                                  << "'1.5' is not a whole number";
    QTest::newRow("int range") << "jr3:///dev/jr3?filter=7"
                               << "query.filter"
                               << "must be in 0..6, got 7";
    QTest::newRow("map duplicate axis") << "grbl:///dev/ttyUSB0?map=X:alpha_1,X:beta_1"
                                        << "query.map"
                                        << "item 2 'X:beta_1': duplicate axis X (item 1 maps it)";
    QTest::newRow("map empty") << "grbl:///dev/ttyUSB0?baud=115200&map="
                               << "query.map"
                               << "empty (give at least one AXIS:DOF, e.g. X:alpha_1)";
    QTest::newRow("baud") << "grbl:///dev/ttyUSB0?baud=fast"
                          << "query.baud"
                          << "'fast' is not a whole number";
}

void TestDeviceUri::malformed() {
    QFETCH(QString, uri);
    QFETCH(QString, part);
    QFETCH(QString, reason);
    try {
        parseDeviceUri(uri, m_registry);
        QFAIL("parseDeviceUri() should have thrown");
    } catch (const DeviceUriError& e) {
        QCOMPARE(QString::fromStdString(e.part()), part);
        QCOMPARE(QString::fromStdString(e.reason()), reason);
        const QString what = QString::fromUtf8(e.what());
        QVERIFY2(what.endsWith(": " + part + ": " + reason), e.what());
        QVERIFY2(!what.contains('\n'), e.what());
    }
}

void TestDeviceUri::messageFormat() {
    try {
        parseDeviceUri("sim://?rate_hz=9000", m_registry);
        QFAIL("accepted");
    } catch (const DeviceUriError& e) {
        QCOMPARE(std::string(e.what()),
                 std::string("device URI 'sim://?rate_hz=9000': query.rate_hz: must be in "
                             "1..8000 Hz, got 9000 Hz"));
    }
}

void TestDeviceUri::userTextIsQuoted() {
    // An escape sequence in a value, a 10 kB value and a 10 kB unknown key: one short line.
    const QStringList uris = {
        "sim://?rate_hz=%1B%5B2J",
        "sim://?pacing=" + QString(10000, 'x'),
        "sim://?" + QString(10000, 'k') + "=1",
        "sim://?seed=1&" + QString(10000, 'k'),
        QString(10000, 'a') + "://",
        "jr3://" + QString(10000, 'h'),
    };
    for (const QString& uri : uris) {
        try {
            parseDeviceUri(uri, m_registry);
            QFAIL("accepted");
        } catch (const DeviceUriError& e) {
            const std::string what = e.what();
            QVERIFY2(what.size() < 600, e.what());
            for (const char c : what) QVERIFY2(static_cast<unsigned char>(c) >= 0x20, e.what());
            QVERIFY2(e.part().size() < 80, e.what());
        }
    }
    try {
        parseDeviceUri("sim://?rate_hz=%1B%5B2J", m_registry);
    } catch (const DeviceUriError& e) {
        QCOMPARE(e.reason(), std::string("'\\x1b[2J' is not a number"));
    }
}

void TestDeviceUri::canonicalUris_data() {
    QTest::addColumn<QString>("uri");
    QTest::addColumn<QString>("canonical");
    QTest::newRow("sim") << "sim://?rate_hz=8000&tip_mass_kg=0.015"
                         << "sim://?rate_hz=8000&tip_mass_kg=0.015";
    QTest::newRow("sim defaults dropped") << "simulator://?tip_mass_kg=0.015&rate_hz=1000&seed=1"
                                          << "sim://?tip_mass_kg=0.015";
    QTest::newRow("sim defaults") << "sim://"
                                  << "sim://";
    QTest::newRow("sim every kind")
        << "sim://?pacing=as_fast_as_possible&realistic_noise=false&seed=42&max_samples=10&"
           "queue_capacity=128&script=paper_sweep&marker_rate_hz=0"
        << "sim://?realistic_noise=0&seed=42&pacing=as_fast_as_possible&marker_rate_hz=0&"
           "script=paper_sweep&max_samples=10&queue_capacity=128";
    QTest::newRow("sim robot path") << "sim://?robot=/data/my%20robot%23%26.json"
                                    << "sim://?robot=/data/my%20robot%23%26.json";
    QTest::newRow("jr3") << "jr3:///dev/jr3?channel=0&filter=1&rate_hz=8000&ioctl_version=new&"
                            "left_handed=0"
                         << "jr3:///dev/jr3?filter=1";
    QTest::newRow("jr3 default path") << "jr3://"
                                      << "jr3:///dev/jr3";
    QTest::newRow("netft")
        << "netft://192.168.1.1:49152?counts_per_force=1000000&counts_per_torque=1000000"
        << "netft://192.168.1.1:49152";
    QTest::newRow("netft ipv6") << "netft://[FE80::1]?rate_hz=7000"
                                << "netft://[FE80::1]:49152?rate_hz=7000";
    QTest::newRow("grbl") << "grbl:///dev/ttyUSB0?baud=115200&map=X:alpha_1,Y:alpha_2,Z:beta_2"
                          << "grbl:///dev/ttyUSB0?map=X:alpha_1,Y:alpha_2,Z:beta_2";
    QTest::newRow("grbl encoded map") << "grbl:///dev/ttyUSB0?map=X%3Aalpha_1%2CY:alpha_2:2.5"
                                      << "grbl:///dev/ttyUSB0?map=X:alpha_1,Y:alpha_2:2.5";
}

void TestDeviceUri::canonicalUris() {
    QFETCH(QString, uri);
    QFETCH(QString, canonical);
    const ResolvedDeviceUri r = parseDeviceUri(uri, m_registry);
    QCOMPARE(deviceUri(*r.factory, r.settings), canonical);
    QCOMPARE(parseDeviceUri(canonical, m_registry).settings, r.settings);
}

void TestDeviceUri::roundTrip_data() {
    QTest::addColumn<QString>("kind");
    QTest::addColumn<QJsonObject>("settings");
    QTest::newRow("sim numbers") << "simulator"
                                 << QJsonObject{{"rate_hz", 1.0 / 3.0 + 100},
                                                {"tip_mass_kg", 1e-5},
                                                {"full_scale_force_n", 0.1},
                                                {"full_scale_moment_nm", 1e4},
                                                {"seed", 9007199254740992.0}};
    QTest::newRow("sim text") << "simulator"
                              << QJsonObject{
                                     {"robot", QString::fromUtf8("/a b/c?d#e&f=g%h+i\\j\"k\xc3\xa9/"
                                                                 "\xe2\x82\xac\t\n.json")}};
    QTest::newRow("sim robot json") << "simulator"
                                    << QJsonObject{{"robot_json",
                                                    "{\"name\": \"x\", \"tubes\": "
                                                    "[]}\n"}};
    QTest::newRow("jr3") << "jr3"
                         << QJsonObject{{"device", "/dev/jr3 (2)"},
                                        {"channel", 2},
                                        {"left_handed", true},
                                        {"rate_hz", 7999.999999999999}};
    QTest::newRow("netft host name")
        << "netft" << QJsonObject{{"address", "sensor:one%two"}, {"port", 1}};
    QTest::newRow("netft ipv6") << "netft" << QJsonObject{{"address", "::1"}};
    QTest::newRow("grbl") << "grbl"
                          << QJsonObject{{"serial_port", "/dev/serial/by-id/usb-1a86_USB2.0-if00"},
                                         {"map", "A:beta_6:-0.5:1e-3,X:alpha_1"},
                                         {"status_rate_hz", 5}};
}

void TestDeviceUri::roundTrip() {
    QFETCH(QString, kind);
    QFETCH(QJsonObject, settings);
    const DeviceFactory* f = m_registry.factory(kind);
    QVERIFY(f);
    const QJsonObject complete = f->validateSettings(settings);
    const QString uri = deviceUri(*f, complete);
    const QJsonObject back = parseDeviceUri(uri, m_registry).settings;
    QCOMPARE(back, complete);
    for (auto it = complete.begin(); it != complete.end(); ++it) {
        if (!it.value().isDouble()) continue;
        const double a = it.value().toDouble(), b = back.value(it.key()).toDouble();
        QVERIFY2(std::memcmp(&a, &b, sizeof a) == 0, qPrintable(it.key()));  // bit for bit
    }
    QCOMPARE(deviceUri(*f, back), uri);  // a fixed point
    // A canonical URI holds no raw space, control character or non-ASCII byte.
    for (const QChar c : uri) QVERIFY2(c.unicode() > 0x20 && c.unicode() < 0x7f, qPrintable(uri));
}

void TestDeviceUri::writerRefusesWhatAUriCannotHold() {
    const auto refused = [](const DeviceFactory& f, const QJsonObject& s, const char* field) {
        try {
            deviceUri(f, s);
            return false;
        } catch (const DeviceFactory::SettingsError& e) {
            return e.field() == field;
        }
    };
    QVERIFY(refused(m_examples.jr3, {{"device", "relative/jr3"}}, "device"));
    QVERIFY(refused(m_examples.jr3, {{"device", ""}}, "device"));  // would read as /dev/jr3
    QVERIFY(refused(m_examples.netft, {{"address", ""}}, "address"));
    QVERIFY(refused(m_examples.netft, {}, "address"));     // required, absent
    QVERIFY(refused(m_sim, {{"rate_hz", 0}}, "rate_hz"));  // validate() first
    QVERIFY(refused(m_examples.grbl, {{"map", "Q:alpha_1"}}, "map"));
}

void TestDeviceUri::schemeMustBelongToTheFactory() {
    QCOMPARE(parseDeviceUri("sim://?seed=3", m_sim).value("seed").toInteger(), qint64(3));
    try {
        parseDeviceUri("jr3://", m_sim);
        QFAIL("accepted");
    } catch (const DeviceUriError& e) {
        QCOMPARE(e.part(), std::string("scheme"));
        QCOMPARE(e.reason(), std::string("'jr3' is not a scheme of simulator (sim, simulator)"));
    }
    QCOMPARE(factoryForScheme(m_registry, "simulator"), &m_sim);
    QCOMPARE(factoryForScheme(m_registry, "netft"), &m_examples.netft);
    QVERIFY(!factoryForScheme(m_registry, "SIM"));  // lower case only; the parser lowers it
    DeviceRegistry empty;
    try {
        parseDeviceUri("sim://", empty);
        QFAIL("accepted");
    } catch (const DeviceUriError& e) {
        QCOMPARE(e.reason(), std::string("unknown 'sim' (no device plugins found)"));
    }
}

QTEST_GUILESS_MAIN(TestDeviceUri)
#include "tst_device_uri.moc"
