// Loader test plugin: built for version 1 of the device interface (before the settings schema).
// DeviceRegistry must reject it from its metadata alone, without loading it.
#include <QObject>
#include <QtPlugin>

class WrongIidPlugin : public QObject {
    Q_OBJECT
    Q_PLUGIN_METADATA(IID "org.ctrsense.DeviceFactory/1" FILE "wrong_iid.json")
};

#include "wrong_iid.moc"
