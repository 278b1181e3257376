// Metadata without an "id": refused before the library is loaded.
#include <handeye/api/plugin.h>

#include <QObject>

class BadMetaPlugin : public QObject, public handeye::api::IPlugin {
  Q_OBJECT
  Q_PLUGIN_METADATA(IID HANDEYE_PLUGIN_IID FILE "badmeta.json")
  Q_INTERFACES(handeye::api::IPlugin)
};

#include "badmeta.moc"
