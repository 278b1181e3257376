// The localization plugin: the `locate` commands (logic/) and the Localization page (widget/).
#include "locatecommands.h"

#include <handeye/api/plugin.h>

#include <QObject>

#if defined(HANDEYE_LOCALIZATION_HAVE_PAGE) && __has_include("widget/localizationpage.h")
#include "widget/localizationpage.h"
#define HANDEYE_LOCALIZATION_PAGE 1
#endif

namespace handeye::localization {

/// Registers the `locate` commands and creates the Localization page on demand.
class LocalizationPlugin : public QObject, public api::IPlugin {
  Q_OBJECT
  Q_PLUGIN_METADATA(IID HANDEYE_PLUGIN_IID FILE "localization.json")
  Q_INTERFACES(handeye::api::IPlugin)

 public:
  QList<api::Command> commands() override { return locateCommands(); }

  QString pageTitle() const override {
#ifdef HANDEYE_LOCALIZATION_PAGE
    return QStringLiteral("Localization");
#else
    return {};
#endif
  }

  QWidget* createPage(api::HostContext* host, QWidget* parent) override {
#ifdef HANDEYE_LOCALIZATION_PAGE
    return new LocalizationPage(host, parent);
#else
    (void)host;
    (void)parent;
    return nullptr;
#endif
  }
};

}  // namespace handeye::localization

#include "localizationplugin.moc"
