// The labeler plugin: headless "label" commands and the labelling page.

#include "labelcommands.h"
#include "labelerpage.h"

#include <handeye/api/plugin.h>

#include <QObject>

namespace handeye::labeler {

class LabelerPlugin : public QObject, public api::IPlugin {
  Q_OBJECT
  Q_PLUGIN_METADATA(IID HANDEYE_PLUGIN_IID FILE "labeler.json")
  Q_INTERFACES(handeye::api::IPlugin)

 public:
  QList<api::Command> commands() override { return labelCommands(); }
  QString pageTitle() const override { return QStringLiteral("Labeler"); }
  QWidget* createPage(api::HostContext* host, QWidget* parent) override {
    return new LabelerPage(host, parent);
  }
};

}  // namespace handeye::labeler

#include "labelerplugin.moc"
