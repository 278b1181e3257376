// initialize() returns a reason: the host lists the plugin as failed with it.
#include <handeye/api/plugin.h>

#include <QObject>

class RefusesPlugin : public QObject, public handeye::api::IPlugin {
  Q_OBJECT
  Q_PLUGIN_METADATA(IID HANDEYE_PLUGIN_IID FILE "refuses.json")
  Q_INTERFACES(handeye::api::IPlugin)
 public:
  QString initialize(handeye::api::HostContext*) override {
    return QStringLiteral("no camera connected");
  }
};

#include "refuses.moc"
