// Calls a function no library defines: loading with all symbols resolved must fail.
#include <handeye/api/plugin.h>

#include <QObject>

extern "C" int handeyeTestFunctionThatDoesNotExist(int);

class MissingSymbolPlugin : public QObject, public handeye::api::IPlugin {
  Q_OBJECT
  Q_PLUGIN_METADATA(IID HANDEYE_PLUGIN_IID FILE "missingsymbol.json")
  Q_INTERFACES(handeye::api::IPlugin)
 public:
  QString initialize(handeye::api::HostContext*) override {
    return handeyeTestFunctionThatDoesNotExist(1) ? QString() : QStringLiteral("unreachable");
  }
};

#include "missingsymbol.moc"
