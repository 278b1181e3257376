// A plugin built against a future plugin API 2: the host must refuse it from its metadata alone.
#include <QObject>
#include <QtPlugin>

class WrongApiPlugin : public QObject {
  Q_OBJECT
  Q_PLUGIN_METADATA(IID "org.handeye.Plugin/2" FILE "wrongapi.json")
};

#include "wrongapi.moc"
