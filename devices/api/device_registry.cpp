#include "ctr/devices/device_registry.h"

#include <QCoreApplication>
#include <QDir>
#include <QFileInfo>
#include <QJsonValue>
#include <QLibrary>
#include <QPluginLoader>

// The installed plugin folder relative to the installed programs' folder, from the configured
// layout (cmake/CtrsenseInstallDirs.cmake, passed by devices/CMakeLists.txt).
#ifndef CTR_DEVICES_INSTALLED_PLUGIN_DIR_FROM_BINDIR
#error "CTR_DEVICES_INSTALLED_PLUGIN_DIR_FROM_BINDIR must be defined (devices/CMakeLists.txt)"
#endif

namespace ctr::devices {

DeviceFactory::SettingsError::SettingsError(const std::string& kind, std::string field,
                                            const std::string& reason)
    : std::runtime_error(kind + " settings: " + field + ": " + reason),
      m_field(std::move(field)),
      m_reason(reason) {}

// Out of line: the key functions that give both classes one type_info, in ctr_devices, so that a
// SettingsError thrown inside a plugin is caught by type in the application.
DeviceFactory::SettingsError::~SettingsError() = default;
DeviceFactory::~DeviceFactory() = default;

const char* toString(Presence presence) {
    switch (presence) {
        case Presence::Yes:
            return "yes";
        case Presence::No:
            return "no";
        case Presence::Unknown:
            break;
    }
    return "unknown";
}

SettingsSchema DeviceFactory::settingsSchema() const {
    return SettingsSchema(kind(), {});
}

QStringList DeviceFactory::uriSchemes() const {
    return {kind()};
}

QJsonObject DeviceFactory::defaultSettings() const {
    return settingsSchema().defaults();
}

QJsonObject DeviceFactory::validateSettings(const QJsonObject& settings) const {
    return settingsSchema().validate(settings);
}

Presence DeviceFactory::probe(const QJsonObject& settings) const {
    validateSettings(settings);
    return Presence::Unknown;
}

DeviceRegistry::DeviceRegistry() = default;
DeviceRegistry::~DeviceRegistry() = default;

QStringList DeviceRegistry::defaultSearchPaths() {
    QStringList dirs;
    const QString env = qEnvironmentVariable("CTRSENSE_PLUGIN_PATH");
    for (const QString& d : env.split(QDir::listSeparator(), Qt::SkipEmptyParts))
        dirs << QDir::cleanPath(d);
    if (QCoreApplication::instance()) {
        const QString app = QCoreApplication::applicationDirPath();
        for (const QString& d :
             {app + QStringLiteral("/plugins"), app + QStringLiteral("/../plugins"),
              app + QStringLiteral("/" CTR_DEVICES_INSTALLED_PLUGIN_DIR_FROM_BINDIR)}) {
            const QString clean = QDir::cleanPath(d);
            if (QFileInfo(clean).isDir() && !dirs.contains(clean)) dirs << clean;
        }
    }
    return dirs;
}

int DeviceRegistry::scanDefaultPaths() {
    return scan(defaultSearchPaths());
}

int DeviceRegistry::scan(const QStringList& directories) {
    int added = 0;
    for (const QString& d : directories) {
        const QDir dir(d);
        if (!dir.exists()) {
            addError(QDir::cleanPath(dir.absolutePath()), QStringLiteral("no such directory"));
            continue;
        }
        const QStringList names = dir.entryList(QDir::Files | QDir::Readable, QDir::Name);
        for (const QString& name : names) {
            if (!QLibrary::isLibrary(name)) continue;  // README, metadata JSON, ...
            if (loadPlugin(dir.absoluteFilePath(name))) ++added;
        }
    }
    return added;
}

bool DeviceRegistry::loadPlugin(const QString& filePath) {
    const QFileInfo info(filePath);
    const QString path = info.exists() ? info.canonicalFilePath() : info.absoluteFilePath();
    if (m_triedFiles.contains(path)) return false;
    m_triedFiles.insert(path);
    if (!info.exists()) {
        addError(path, QStringLiteral("no such file"));
        return false;
    }

    QPluginLoader loader(path);
    // Metadata first: reading it parses the file but runs none of its code, so a plugin built
    // for another API version is never loaded into the process.
    const QJsonObject meta = loader.metaData();
    if (meta.isEmpty()) {
        const QString why = loader.errorString();
        addError(path, QStringLiteral("not a Qt plugin (no plugin metadata%1)")
                           .arg(why.isEmpty() ? QString() : QStringLiteral(": ") + why));
        return false;
    }
    const QString expectedIid = QString::fromLatin1(kDeviceFactoryIid);
    const QString iid = meta.value(QStringLiteral("IID")).toString();
    if (iid != expectedIid) {
        const QString family = expectedIid.left(expectedIid.lastIndexOf(QLatin1Char('/')) + 1);
        if (iid.startsWith(family))
            addError(path, QStringLiteral("wrong IID \"%1\": built for another version of the "
                                          "device interface (this build loads \"%2\")")
                               .arg(iid, expectedIid));
        else
            addError(path, QStringLiteral("wrong IID \"%1\": not a ctrsense device plugin "
                                          "(expected \"%2\")")
                               .arg(iid, expectedIid));
        return false;
    }
    const QJsonObject md = meta.value(QStringLiteral("MetaData")).toObject();
    const QJsonValue api = md.value(QStringLiteral("apiVersion"));
    if (!api.isDouble()) {
        addError(path, QStringLiteral("metadata has no numeric \"apiVersion\" (this build "
                                      "supports apiVersion %1)")
                           .arg(kDeviceApiVersion));
        return false;
    }
    if (api.toDouble() != static_cast<double>(kDeviceApiVersion)) {
        addError(path, QStringLiteral("wrong apiVersion %1 (this build supports apiVersion %2)")
                           .arg(api.toDouble())
                           .arg(kDeviceApiVersion));
        return false;
    }
    const QString kind = md.value(QStringLiteral("kind")).toString();
    if (kind.isEmpty()) {
        addError(path, QStringLiteral("metadata has no \"kind\""));
        return false;
    }
    if (const FactoryInfo* other = find(kind)) {
        addError(path, QStringLiteral("kind \"%1\" is already provided by %2; not loaded")
                           .arg(kind, other->fileName));
        return false;
    }

    QObject* root = loader.instance();
    if (!root) {
        addError(path, QStringLiteral("load error: %1").arg(loader.errorString()));
        return false;
    }
    auto* factory = qobject_cast<DeviceFactory*>(root);
    if (!factory) {
        addError(path, QStringLiteral("its root object (%1) does not implement %2")
                           .arg(QString::fromLatin1(root->metaObject()->className()), expectedIid));
        loader.unload();
        return false;
    }
    if (factory->kind() != kind) {
        addError(path, QStringLiteral("metadata kind \"%1\" differs from the factory's kind \"%2\"")
                           .arg(kind, factory->kind()));
        loader.unload();
        return false;
    }
    FactoryInfo entry;
    entry.kind = kind;
    entry.displayName = md.value(QStringLiteral("displayName")).toString(factory->displayName());
    entry.description = md.value(QStringLiteral("description")).toString();
    entry.fileName = path;
    entry.factory = factory;
    m_factories.push_back(entry);
    return true;
}

bool DeviceRegistry::registerFactory(DeviceFactory* factory, const QString& description) {
    if (!factory) {
        addError(QStringLiteral("built-in"), QStringLiteral("null factory"));
        return false;
    }
    const QString kind = factory->kind();
    if (kind.isEmpty()) {
        addError(QStringLiteral("built-in"), QStringLiteral("factory has an empty kind"));
        return false;
    }
    if (const FactoryInfo* other = find(kind)) {
        addError(
            QStringLiteral("built-in"),
            QStringLiteral("kind \"%1\" is already provided by %2").arg(kind, other->fileName));
        return false;
    }
    FactoryInfo entry;
    entry.kind = kind;
    entry.displayName = factory->displayName();
    entry.description = description;
    entry.fileName = QStringLiteral("built-in");
    entry.factory = factory;
    m_factories.push_back(entry);
    return true;
}

DeviceFactory* DeviceRegistry::factory(const QString& kind) const {
    const FactoryInfo* f = find(kind);
    return f ? f->factory : nullptr;
}

void DeviceRegistry::addError(const QString& path, const QString& reason) {
    m_errors << path + QStringLiteral(": ") + reason;
}

const FactoryInfo* DeviceRegistry::find(const QString& kind) const {
    for (const FactoryInfo& f : m_factories)
        if (f.kind == kind) return &f;
    return nullptr;
}

}  // namespace ctr::devices
