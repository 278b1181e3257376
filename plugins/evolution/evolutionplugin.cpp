// The evolution plugin: the `evolve` commands (logic/) and the Evolution page (widget/).
#include "evolvecommands.h"

#include <handeye/api/plugin.h>

#include <QObject>

#if defined(HANDEYE_EVOLUTION_HAVE_PAGE) && __has_include("widget/evolutionpage.h")
#include "widget/evolutionpage.h"
#define HANDEYE_EVOLUTION_PAGE 1
#endif

namespace handeye::evolution {

/// Registers the `evolve` commands and creates the Evolution page on demand.
class EvolutionPlugin : public QObject, public api::IPlugin {
  Q_OBJECT
  Q_PLUGIN_METADATA(IID HANDEYE_PLUGIN_IID FILE "evolution.json")
  Q_INTERFACES(handeye::api::IPlugin)

 public:
  /// The headless commands of group "evolve".
  QList<api::Command> commands() override { return evolveCommands(); }

  /// "Evolution" when the page is built in, else no page.
  QString pageTitle() const override {
#ifdef HANDEYE_EVOLUTION_PAGE
    return QStringLiteral("Evolution");
#else
    return {};
#endif
  }

  /// A new EvolutionPage owned by `parent`.
  QWidget* createPage(api::HostContext* host, QWidget* parent) override {
#ifdef HANDEYE_EVOLUTION_PAGE
    return new EvolutionPage(host, parent);
#else
    (void)host;
    (void)parent;
    return nullptr;
#endif
  }
};

}  // namespace handeye::evolution

#include "evolutionplugin.moc"
