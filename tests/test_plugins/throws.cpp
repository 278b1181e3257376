// Throws from initialize(): the host must catch it and list the plugin as failed.
#include <handeye/api/plugin.h>

#include <QObject>

#include <stdexcept>

class ThrowsPlugin : public QObject, public handeye::api::IPlugin {
  Q_OBJECT
  Q_PLUGIN_METADATA(IID HANDEYE_PLUGIN_IID FILE "throws.json")
  Q_INTERFACES(handeye::api::IPlugin)
 public:
  QString initialize(handeye::api::HostContext*) override {
    throw std::runtime_error("test plugin exploded on purpose");
  }
};

#include "throws.moc"
