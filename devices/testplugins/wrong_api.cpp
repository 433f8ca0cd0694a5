// Loader test plugin: the right IID but "apiVersion": 3 in its metadata. Rejected before loading.
#include <QObject>
#include <QtPlugin>

class WrongApiPlugin : public QObject {
    Q_OBJECT
    Q_PLUGIN_METADATA(IID "org.ctrsense.DeviceFactory/2" FILE "wrong_api.json")
};

#include "wrong_api.moc"
