#include "pluginmanager.h"

#include <QCoreApplication>
#include <QDir>
#include <QFileInfo>
#include <QJsonArray>
#include <QLibrary>
#include <QPluginLoader>
#include <QRegularExpression>

#include <exception>

namespace handeye::app {

namespace {
const QString kIidPrefix = QStringLiteral("org.handeye.Plugin/");
}  // namespace

PluginManager::PluginManager() = default;

// Destroying a QPluginLoader does not unload its library: plugins stay mapped until the process
// ends, because pages and commands may still reference their code while Qt tears down.
PluginManager::~PluginManager() = default;

QStringList PluginManager::defaultDirectories() {
  QStringList dirs;
  dirs << QDir::cleanPath(QCoreApplication::applicationDirPath() +
                          QStringLiteral("/../lib/handeye/plugins"));
  const QString env = qEnvironmentVariable("HANDEYE_PLUGIN_PATH");
  for (const QString& entry : env.split(QLatin1Char(':'), Qt::SkipEmptyParts))
    dirs << QDir::cleanPath(entry);
  return dirs;
}

int PluginManager::loadFrom(const QStringList& dirs, api::HostContext* host) {
  int count = 0;
  QStringList seen;
  for (const QString& dirPath : dirs) {
    const QString canonical = QFileInfo(dirPath).canonicalFilePath();
    if (canonical.isEmpty() || seen.contains(canonical)) continue;
    seen << canonical;
    QDir dir(canonical);
    const QStringList files = dir.entryList(QDir::Files, QDir::Name);
    for (const QString& name : files) {
      const QString path = dir.absoluteFilePath(name);
      if (!QLibrary::isLibrary(path)) continue;
      if (loadFile(path, host)) ++count;
    }
  }
  return count;
}

bool PluginManager::refuse(const QString& file, const QString& reason) {
  m_failed.append({file, reason});
  return false;
}

QString PluginManager::checkMetaData(const QJsonObject& metaData) {
  const QString iid = metaData.value(QStringLiteral("IID")).toString();
  if (iid != QLatin1String(HANDEYE_PLUGIN_IID)) {
    if (iid.startsWith(kIidPrefix)) {
      const QString version = iid.mid(kIidPrefix.size());
      return QStringLiteral("built against plugin API %1, this host provides %2")
          .arg(version)
          .arg(api::kApiVersion);
    }
    if (iid.isEmpty()) return QStringLiteral("not a handeye plugin (no IID)");
    return QStringLiteral("not a handeye plugin (IID '%1')").arg(iid);
  }
  if (!metaData.value(QStringLiteral("MetaData")).isObject())
    return QStringLiteral("plugin has no metadata (no JSON file in Q_PLUGIN_METADATA)");
  const QJsonObject meta = metaData.value(QStringLiteral("MetaData")).toObject();
  for (const char* key : {"id", "name", "version"}) {
    const QJsonValue v = meta.value(QLatin1String(key));
    if (v.isUndefined()) return QStringLiteral("metadata has no '%1'").arg(QLatin1String(key));
    if (!v.isString() || v.toString().trimmed().isEmpty())
      return QStringLiteral("metadata '%1' must be a non-empty string").arg(QLatin1String(key));
  }
  static const QRegularExpression idPattern(QStringLiteral("^[a-z][a-z0-9_-]*$"));
  const QString id = meta.value(QStringLiteral("id")).toString();
  if (!idPattern.match(id).hasMatch())
    return QStringLiteral("metadata id '%1' must be lower-case letters, digits, '-' or '_'").arg(id);
  const QJsonValue apiValue = meta.value(QStringLiteral("api"));
  if (apiValue.isUndefined()) return QStringLiteral("metadata has no 'api'");
  if (!apiValue.isDouble()) return QStringLiteral("metadata 'api' must be a number");
  if (apiValue.toInt(-1) != api::kApiVersion)
    return QStringLiteral("built against plugin API %1, this host provides %2")
        .arg(apiValue.toInt(-1))
        .arg(api::kApiVersion);
  return {};
}

bool PluginManager::loadFile(const QString& file, api::HostContext* host) {
  auto loader = std::make_unique<QPluginLoader>(file);
  // Resolve every symbol now: a missing one must fail here, not crash on first call.
  loader->setLoadHints(QLibrary::ResolveAllSymbolsHint);
  const QJsonObject metaData = loader->metaData();
  if (metaData.isEmpty()) {
    const QString why = loader->errorString();
    return refuse(file, why.isEmpty() || why == QLatin1String("Unknown error")
                            ? QStringLiteral("not a Qt plugin (no plugin metadata)")
                            : QStringLiteral("not a Qt plugin: %1").arg(why));
  }
  if (QString reason = checkMetaData(metaData); !reason.isEmpty()) return refuse(file, reason);

  const QJsonObject meta = metaData.value(QStringLiteral("MetaData")).toObject();
  LoadedPlugin entry;
  entry.id = meta.value(QStringLiteral("id")).toString();
  entry.name = meta.value(QStringLiteral("name")).toString();
  entry.version = meta.value(QStringLiteral("version")).toString();
  entry.description = meta.value(QStringLiteral("description")).toString();
  entry.file = file;
  if (const LoadedPlugin* other = find(entry.id))
    return refuse(file, QStringLiteral("duplicate plugin id '%1' (already loaded from '%2')")
                            .arg(entry.id, other->file));

  if (!loader->load()) return refuse(file, loader->errorString());
  QObject* root = loader->instance();
  if (!root) return refuse(file, loader->errorString());
  auto* plugin = qobject_cast<api::IPlugin*>(root);
  if (!plugin) return refuse(file, QStringLiteral("plugin does not implement handeye::api::IPlugin"));

  try {
    const QString reason = plugin->initialize(host);
    if (!reason.isEmpty()) return refuse(file, QStringLiteral("initialize refused: %1").arg(reason));
    entry.commands = plugin->commands();
    entry.pageTitle = plugin->pageTitle();
  } catch (const std::exception& e) {
    return refuse(file, QStringLiteral("initialize threw: %1").arg(QString::fromUtf8(e.what())));
  } catch (...) {
    return refuse(file, QStringLiteral("initialize threw an unknown exception"));
  }
  for (const api::Command& c : entry.commands) {
    if (c.group.isEmpty() || c.name.isEmpty() || !c.run)
      return refuse(file, QStringLiteral("plugin '%1' has a command without group, name or run")
                              .arg(entry.id));
  }
  entry.plugin = plugin;
  m_loaded.append(entry);
  m_loaders.push_back(std::move(loader));
  return true;
}

const LoadedPlugin* PluginManager::find(const QString& id) const {
  for (const LoadedPlugin& p : m_loaded)
    if (p.id == id) return &p;
  return nullptr;
}

QList<const LoadedPlugin*> PluginManager::withPages() const {
  QList<const LoadedPlugin*> out;
  for (const LoadedPlugin& p : m_loaded)
    if (!p.pageTitle.isEmpty()) out.append(&p);
  return out;
}

QJsonObject PluginManager::toJson() const {
  QJsonArray loaded;
  for (const LoadedPlugin& p : m_loaded) {
    QJsonArray commands;
    for (const api::Command& c : p.commands) commands.append(c.group + QLatin1Char(' ') + c.name);
    loaded.append(QJsonObject{{"id", p.id},
                              {"name", p.name},
                              {"version", p.version},
                              {"file", p.file},
                              {"commands", commands},
                              {"page", p.pageTitle}});
  }
  QJsonArray failed;
  for (const FailedPlugin& f : m_failed) failed.append(QJsonObject{{"file", f.file}, {"reason", f.reason}});
  return QJsonObject{{"loaded", loaded}, {"failed", failed}};
}

}  // namespace handeye::app
