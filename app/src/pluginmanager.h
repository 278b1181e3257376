#pragma once
// Finds, checks and loads handeye plugins. A plugin that fails any check is listed with the
// reason and the host carries on without it (DESIGN.md "The plugin contract").

#include <handeye/api/plugin.h>

#include <QJsonObject>
#include <QList>
#include <QString>
#include <QStringList>

#include <memory>
#include <vector>

class QPluginLoader;

namespace handeye::app {

/// A plugin that passed every check and initialised.
struct LoadedPlugin {
  QString id;
  QString name;
  QString version;
  QString description;
  QString file;                       ///< absolute path of the shared object
  api::IPlugin* plugin = nullptr;     ///< owned by its loader's root instance
  QList<api::Command> commands;
  QString pageTitle;                  ///< empty when the plugin has no page
};

/// A plugin that was refused, with a one-line reason.
struct FailedPlugin {
  QString file;
  QString reason;
};

/// Loads plugins from directories; keeps them loaded for the lifetime of the manager.
class PluginManager {
 public:
  PluginManager();
  ~PluginManager();
  PluginManager(const PluginManager&) = delete;
  PluginManager& operator=(const PluginManager&) = delete;

  /// The directories searched by default: <exe>/../lib/handeye/plugins, then every entry of
  /// HANDEYE_PLUGIN_PATH (colon separated), in that order.
  static QStringList defaultDirectories();

  /// Loads every plugin file of each directory (sorted by file name). A directory that does not
  /// exist is skipped. Returns the number of plugins loaded by this call.
  int loadFrom(const QStringList& dirs, api::HostContext* host);
  /// Checks and loads one file; on failure appends to failed() and returns false.
  bool loadFile(const QString& file, api::HostContext* host);

  /// Plugins loaded so far, in load order.
  const QList<LoadedPlugin>& loaded() const { return m_loaded; }
  /// Plugins refused so far, in discovery order.
  const QList<FailedPlugin>& failed() const { return m_failed; }
  /// The loaded plugin with this id, nullptr when none.
  const LoadedPlugin* find(const QString& id) const;
  /// Loaded plugins that have a page, in load order.
  QList<const LoadedPlugin*> withPages() const;

  /// Checks the metadata Qt read from a plugin file (IID, id, name, version, api); returns an
  /// empty string when it is acceptable, else the reason.
  static QString checkMetaData(const QJsonObject& metaData);
  /// Both lists as one JSON object {"loaded": [...], "failed": [...]}.
  QJsonObject toJson() const;

 private:
  bool refuse(const QString& file, const QString& reason);
  QList<LoadedPlugin> m_loaded;
  QList<FailedPlugin> m_failed;
  std::vector<std::unique_ptr<QPluginLoader>> m_loaders;
};

}  // namespace handeye::app
