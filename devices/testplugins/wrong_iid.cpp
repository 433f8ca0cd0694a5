// Loader test plugin: built for version 0 of the device interface. DeviceRegistry must reject it
// from its metadata alone, without loading it.
#include <QObject>
#include <QtPlugin>

class WrongIidPlugin : public QObject {
    Q_OBJECT
    Q_PLUGIN_METADATA(IID "org.ctrsense.DeviceFactory/0" FILE "wrong_iid.json")
};

#include "wrong_iid.moc"
