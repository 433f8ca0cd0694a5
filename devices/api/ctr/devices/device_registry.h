#pragma once
/// Finds device plugins and keeps their factories. For each candidate file it reads the plugin
/// metadata first (QPluginLoader::metaData(), which does not run the library's code) and loads
/// the library only if the IID and the apiVersion match this build; every file it rejects is
/// recorded as "<file>: <reason>" in errors(). GUI thread only.

#include <QList>
#include <QSet>
#include <QString>
#include <QStringList>

#include "ctr/devices/device_factory.h"
#include "ctr/devices/export.h"

namespace ctr::devices {

struct FactoryInfo {
    QString kind;
    QString displayName;
    QString description;
    QString fileName;  ///< the plugin's absolute path, or "built-in" for registerFactory()
    DeviceFactory* factory = nullptr;
};

class CTR_DEVICES_EXPORT DeviceRegistry {
public:
    DeviceRegistry();
    /// Loaded plugins stay loaded: devices they made may outlive the registry.
    ~DeviceRegistry();
    DeviceRegistry(const DeviceRegistry&) = delete;
    DeviceRegistry& operator=(const DeviceRegistry&) = delete;

    /// The directories scanDefaultPaths() searches, in order (the one description of where
    /// ctrsense looks for plugins; docs and help texts refer here):
    ///  1. each entry of the environment variable CTRSENSE_PLUGIN_PATH (colon separated);
    ///  2. the build tree's: <applicationDirPath>/plugins and <applicationDirPath>/../plugins
    ///     (the build puts ctrsense in bin/, ctrsense-cli in app/ and the plugins in plugins/);
    ///  3. the installed tree's: <applicationDirPath>/<the plugin folder relative to the
    ///     installed programs' folder>, i.e. <bindir>/../lib/ctrsense/plugins with the default
    ///     GNUInstallDirs layout (cmake/CtrsenseInstallDirs.cmake computes it at configure time,
    ///     so a copied or moved prefix still finds its own plugins).
    /// Folders of 2 and 3 are listed only where they exist, and only with a QCoreApplication
    /// (the program's folder is the executable's real path, symbolic links resolved).
    static QStringList defaultSearchPaths();

    /// scan(defaultSearchPaths()).
    int scanDefaultPaths();
    /// Tries every file in each directory (not recursive) whose name looks like a shared
    /// library; other files are ignored. A directory that does not exist is an error. A kind
    /// already registered keeps its first factory (so CTRSENSE_PLUGIN_PATH overrides the
    /// application's own plugins). Returns the number of factories added.
    int scan(const QStringList& directories);
    /// Tries one file. Returns true if its factory was added; otherwise records why not. A file
    /// already tried (same canonical path) is skipped and returns false without a new error.
    bool loadPlugin(const QString& filePath);
    /// Adds a factory that is not a plugin (built in, or a test's). Not owned: it must outlive
    /// the registry and the devices it makes. False (and an error) if its kind is taken or empty.
    bool registerFactory(DeviceFactory* factory, const QString& description = {});

    const QList<FactoryInfo>& factories() const { return m_factories; }
    /// The factory of `kind`, or nullptr.
    DeviceFactory* factory(const QString& kind) const;
    /// Every rejected file or directory, as "<path>: <reason>", in the order found.
    const QStringList& errors() const { return m_errors; }
    void clearErrors() { m_errors.clear(); }

private:
    void addError(const QString& path, const QString& reason);
    const FactoryInfo* find(const QString& kind) const;

    QList<FactoryInfo> m_factories;
    QStringList m_errors;
    QSet<QString> m_triedFiles;
};

}  // namespace ctr::devices
