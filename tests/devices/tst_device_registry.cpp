// ctr::devices::DeviceRegistry: loads the simulator plugin from the build's plugin directory,
// rejects each deliberately broken plugin of test-plugins/ with a message naming the file and
// the reason, searches CTRSENSE_PLUGIN_PATH first, and takes factories registered in code.
#include <QtTest>

#include "qtest_ctr.h"  // QCOMPARE on ctrsense enums prints names (the toString trap)

#include <algorithm>
#include <memory>

#include "ctr/devices/device_registry.h"

using namespace ctr;
using namespace ctr::devices;

namespace {

const QString kPluginDir = QStringLiteral(CTRSENSE_BINARY_DIR "/plugins");
const QString kTestPluginDir = QStringLiteral(CTRSENSE_BINARY_DIR "/test-plugins");
/// The plugins the build puts there: the simulator, the fake drive and the fake tracker
/// (devices/fakes/), the JR3 sensor (devices/jr3/), the ATI Net F/T (devices/netft/), the
/// GRBL drive (devices/grbl/) and the session replay (devices/replay/).
constexpr int kBuildPlugins = 7;

class TestFactory : public DeviceFactory {
public:
    explicit TestFactory(QString kind) : m_kind(std::move(kind)) {}
    QString kind() const override { return m_kind; }
    QString displayName() const override { return QStringLiteral("Test ") + m_kind; }
    Device* create(const QJsonObject&, QObject*) const override { return nullptr; }

private:
    QString m_kind;
};

QString errorFor(const DeviceRegistry& r, const QString& fileName) {
    for (const QString& e : r.errors())
        if (e.contains(fileName)) return e;
    return {};
}

}  // namespace

class TestDeviceRegistry : public QObject {
    Q_OBJECT
private slots:
    void loadsSimulatorPlugin();
    void pluginMakesWorkingDevice();
    void pluginSettingsErrorsNameTheField_data();
    void pluginSettingsErrorsNameTheField();
    void reportsBrokenPlugins_data();
    void reportsBrokenPlugins();
    void brokenPluginsAddNoFactory();
    void sameFileTriedOnce();
    void missingDirectoryReported();
    void environmentPathComesFirst();
    void registeredFactoryAndDuplicateKinds();
};

void TestDeviceRegistry::loadsSimulatorPlugin() {
    DeviceRegistry r;
    QCOMPARE(r.scan({kPluginDir}), kBuildPlugins);
    QVERIFY2(r.errors().isEmpty(), qPrintable(r.errors().join('\n')));
    QCOMPARE(r.factories().size(), kBuildPlugins);
    const auto it = std::find_if(r.factories().begin(), r.factories().end(),
                                 [](const FactoryInfo& i) { return i.kind == "simulator"; });
    QVERIFY(it != r.factories().end());
    const FactoryInfo& info = *it;
    QCOMPARE(info.kind, QStringLiteral("simulator"));
    QCOMPARE(info.displayName, QStringLiteral("Simulated robot"));  // from the metadata
    QVERIFY(info.description.contains("Cosserat"));
    QVERIFY(info.fileName.endsWith("libctrsense_device_simulator.so"));
    QVERIFY(QFileInfo(info.fileName).isAbsolute());
    DeviceFactory* f = r.factory(QStringLiteral("simulator"));
    QVERIFY(f);
    QCOMPARE(f, info.factory);
    QCOMPARE(f->kind(), QStringLiteral("simulator"));
    QCOMPARE(f->defaultSettings().value("rate_hz").toDouble(), 1000.0);
    // API 2: the schema, the URI schemes and probe() cross the plugin boundary.
    QCOMPARE(f->uriSchemes(), QStringList({"sim", "simulator"}));
    QCOMPARE(f->settingsSchema().kind(), QStringLiteral("simulator"));
    QCOMPARE(f->settingsSchema().specs().size(), 13);
    QCOMPARE(f->probe({}), Presence::Yes);
    QCOMPARE(QString(toString(f->probe({}))), QStringLiteral("yes"));
    QVERIFY(r.factory(QStringLiteral("jr3")));  // issue 10: the JR3 plugin is built too
    QVERIFY(!r.factory(QStringLiteral("nosuchkind")));
}

void TestDeviceRegistry::pluginMakesWorkingDevice() {
    DeviceRegistry r;
    r.scan({kPluginDir});
    DeviceFactory* f = r.factory(QStringLiteral("simulator"));
    QVERIFY(f);
    QJsonObject settings;
    settings.insert("pacing", "as_fast_as_possible");
    settings.insert("max_samples", 100);
    settings.insert("rate_hz", 500);
    std::unique_ptr<Device> d(f->create(settings));
    QVERIFY(d);
    QCOMPARE(d->kind(), QStringLiteral("simulator"));
    QCOMPARE(d->nominalSampleRateHz(), 500.0);
    QVERIFY(d->capabilities().testFlag(Capability::Truth));
    QVERIFY(d->start());
    QTRY_COMPARE_WITH_TIMEOUT(d->wrenches().size(), std::size_t(100), 30000);
    WrenchSample s;
    for (int k = 0; k < 100; ++k) {
        QVERIFY(d->wrenches().tryPop(s));
        QCOMPARE(s.sequence, std::int64_t(k));
        QCOMPARE(s.t, k / 500.0);
    }
    d.reset();  // stops and joins
}

void TestDeviceRegistry::pluginSettingsErrorsNameTheField_data() {
    QTest::addColumn<QString>("json");
    QTest::addColumn<QString>("field");
    QTest::addColumn<QString>("reason");
    QTest::newRow("unknown key") << R"({"sampleRate": 1000})"
                                 << "sampleRate"
                                 << "unknown setting";
    QTest::newRow("old camelCase key") << R"({"sampleRateHz": 1000})"
                                       << "sampleRateHz"
                                       << "unknown setting (known: robot, robot_json, rate_hz,";
    QTest::newRow("rate too high") << R"({"rate_hz": 9000})"
                                   << "rate_hz"
                                   << "must be in 1..8000 Hz, got 9000 Hz";
    QTest::newRow("wrong type") << R"({"realistic_noise": "yes"})"
                                << "realistic_noise"
                                << "must be true or false, got 'yes'";
    QTest::newRow("pacing") << R"({"pacing": "fast"})"
                            << "pacing"
                            << "must be one of realtime, as_fast_as_possible; got 'fast'";
    QTest::newRow("robot file") << R"({"robot": "/nonexistent/robot.json"})"
                                << "robot"
                                << "/nonexistent/robot.json";
}

void TestDeviceRegistry::pluginSettingsErrorsNameTheField() {
    QFETCH(QString, json);
    QFETCH(QString, field);
    QFETCH(QString, reason);
    DeviceRegistry r;
    r.scan({kPluginDir});
    DeviceFactory* f = r.factory(QStringLiteral("simulator"));
    QVERIFY(f);
    const QJsonObject settings = QJsonDocument::fromJson(json.toUtf8()).object();
    // Thrown inside the plugin, caught here by type: one type_info, in ctr_devices.
    try {
        std::unique_ptr<Device> d(f->create(settings));
        QFAIL("create() should have thrown");
    } catch (const DeviceFactory::SettingsError& e) {
        QCOMPARE(QString::fromStdString(e.field()), field);
        const QString what = QString::fromUtf8(e.what());
        QVERIFY2(what.startsWith("simulator settings: " + field + ": "), qPrintable(what));
        QVERIFY2(what.contains(reason), qPrintable(what));
    }
}

void TestDeviceRegistry::reportsBrokenPlugins_data() {
    QTest::addColumn<QString>("file");
    QTest::addColumn<QString>("reason");
    QTest::newRow("wrong IID") << "libctrsense_test_wrong_iid.so"
                               << R"(wrong IID "org.ctrsense.DeviceFactory/1": built for another )"
                                  R"(version of the device interface)";
    QTest::newRow("wrong apiVersion") << "libctrsense_test_wrong_api.so"
                                      << "wrong apiVersion 3 (this build supports apiVersion 2)";
    QTest::newRow("no factory interface")
        << "libctrsense_test_no_interface.so"
        << "its root object (NoInterfacePlugin) does not implement org.ctrsense.DeviceFactory/2";
    QTest::newRow("not a plugin") << "libctrsense_test_not_a_plugin.so"
                                  << "not a Qt plugin";
}

void TestDeviceRegistry::reportsBrokenPlugins() {
    QFETCH(QString, file);
    QFETCH(QString, reason);
    DeviceRegistry r;
    r.scan({kTestPluginDir});
    const QString e = errorFor(r, file);
    QVERIFY2(!e.isEmpty(), qPrintable(r.errors().join('\n')));
    QVERIFY2(e.startsWith(QDir(kTestPluginDir).canonicalPath() + "/" + file + ": "), qPrintable(e));
    QVERIFY2(e.contains(reason), qPrintable(e));
}

void TestDeviceRegistry::brokenPluginsAddNoFactory() {
    DeviceRegistry r;
    QCOMPARE(r.scan({kTestPluginDir, kPluginDir}), kBuildPlugins);
    QCOMPARE(r.errors().size(), 4);  // each broken file once
    QCOMPARE(r.factories().size(), kBuildPlugins);
    QVERIFY(r.factory(QStringLiteral("simulator")));
    QVERIFY(!r.factory(QStringLiteral("wrong-api")));
    QVERIFY(!r.factory(QStringLiteral("no-interface")));
    for (const QString& e : r.errors()) qInfo("%s", qPrintable(e));
}

void TestDeviceRegistry::sameFileTriedOnce() {
    DeviceRegistry r;
    QCOMPARE(r.scan({kPluginDir, kTestPluginDir}), kBuildPlugins);
    const int errors = static_cast<int>(r.errors().size());
    // Again, and through a path that is spelled differently: nothing new, no new errors.
    QCOMPARE(r.scan({kPluginDir + "/../plugins", kTestPluginDir}), 0);
    QCOMPARE(r.errors().size(), errors);
    QCOMPARE(r.factories().size(), kBuildPlugins);
}

void TestDeviceRegistry::missingDirectoryReported() {
    DeviceRegistry r;
    QCOMPARE(r.scan({QStringLiteral("/nonexistent/ctrsense-plugins")}), 0);
    QCOMPARE(r.errors().size(), 1);
    QCOMPARE(r.errors().at(0), QStringLiteral("/nonexistent/ctrsense-plugins: no such directory"));
    QVERIFY(!r.loadPlugin(QStringLiteral("/nonexistent/libx.so")));
    QCOMPARE(r.errors().at(1), QStringLiteral("/nonexistent/libx.so: no such file"));
}

void TestDeviceRegistry::environmentPathComesFirst() {
    qputenv("CTRSENSE_PLUGIN_PATH", QByteArray("/opt/a/plugins:") + kPluginDir.toUtf8() + "::");
    const QStringList dirs = DeviceRegistry::defaultSearchPaths();
    qunsetenv("CTRSENSE_PLUGIN_PATH");
    QVERIFY(dirs.size() >= 2);
    QCOMPARE(dirs.at(0), QStringLiteral("/opt/a/plugins"));
    QCOMPARE(dirs.at(1), QDir::cleanPath(kPluginDir));
    // The application's own directories follow, where they exist (a test binary has none).
    for (int i = 2; i < dirs.size(); ++i) QVERIFY(QFileInfo(dirs.at(i)).isDir());

    qputenv("CTRSENSE_PLUGIN_PATH", kPluginDir.toUtf8());
    DeviceRegistry r;
    QCOMPARE(r.scanDefaultPaths(), kBuildPlugins);
    qunsetenv("CTRSENSE_PLUGIN_PATH");
    QVERIFY(r.factory(QStringLiteral("simulator")));
}

void TestDeviceRegistry::registeredFactoryAndDuplicateKinds() {
    DeviceRegistry r;
    TestFactory fake(QStringLiteral("fake"));
    QVERIFY(r.registerFactory(&fake, QStringLiteral("for tests")));
    QCOMPARE(r.factory(QStringLiteral("fake")), &fake);
    QCOMPARE(r.factories().at(0).fileName, QStringLiteral("built-in"));
    QCOMPARE(r.factories().at(0).description, QStringLiteral("for tests"));
    QVERIFY(!r.registerFactory(&fake));
    QVERIFY(r.errors().last().contains(R"(kind "fake" is already provided by built-in)"));

    // A built-in "simulator" wins over the plugin of the same kind, which is then not loaded.
    TestFactory builtIn(QStringLiteral("simulator"));
    QVERIFY(r.registerFactory(&builtIn));
    QCOMPARE(r.scan({kPluginDir}), kBuildPlugins - 1);  // the fakes
    QCOMPARE(r.factory(QStringLiteral("simulator")), &builtIn);
    const QString e = errorFor(r, "libctrsense_device_simulator.so");
    QVERIFY2(e.contains(R"(kind "simulator" is already provided by built-in; not loaded)"),
             qPrintable(e));
    TestFactory empty{QString()};
    QVERIFY(!r.registerFactory(&empty));
    QVERIFY(!r.registerFactory(nullptr));
}

QTEST_GUILESS_MAIN(TestDeviceRegistry)
#include "tst_device_registry.moc"
