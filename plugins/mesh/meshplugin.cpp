// The mesh plugin: the `mesh` commands (logic/) and the Mesh page (widget/).
#include "meshcommands.h"

#include <handeye/api/plugin.h>

#include <QObject>

#if defined(HANDEYE_MESH_HAVE_PAGE) && __has_include("widget/meshpage.h")
#include "widget/meshpage.h"
#define HANDEYE_MESH_PAGE 1
#endif

namespace handeye::meshplugin {

/// Registers the `mesh` commands and creates the Mesh page on demand.
class MeshPlugin : public QObject, public api::IPlugin {
  Q_OBJECT
  Q_PLUGIN_METADATA(IID HANDEYE_PLUGIN_IID FILE "mesh.json")
  Q_INTERFACES(handeye::api::IPlugin)

 public:
  /// The headless commands of group "mesh".
  QList<api::Command> commands() override { return meshCommands(); }

  /// "Mesh" when the page is built in, else no page.
  QString pageTitle() const override {
#ifdef HANDEYE_MESH_PAGE
    return QStringLiteral("Mesh");
#else
    return {};
#endif
  }

  /// A new MeshPage owned by `parent`.
  QWidget* createPage(api::HostContext* host, QWidget* parent) override {
#ifdef HANDEYE_MESH_PAGE
    return new MeshPage(host, parent);
#else
    (void)host;
    (void)parent;
    return nullptr;
#endif
  }
};

}  // namespace handeye::meshplugin

#include "meshplugin.moc"
