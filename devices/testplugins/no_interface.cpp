// Loader test plugin: metadata that passes every check, but the root object does not implement
// ctr::devices::DeviceFactory. The registry loads it, finds no factory, unloads it.
#include <QObject>
#include <QtPlugin>

class NoInterfacePlugin : public QObject {
    Q_OBJECT
    Q_PLUGIN_METADATA(IID "org.ctrsense.DeviceFactory/2" FILE "no_interface.json")
};

#include "no_interface.moc"
