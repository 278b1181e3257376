#pragma once
// The plugin interface, API v1 (DESIGN.md "The plugin contract"). A plugin is a Qt plugin:
//   class LabelerPlugin : public QObject, public handeye::api::IPlugin {
//     Q_OBJECT
//     Q_PLUGIN_METADATA(IID HANDEYE_PLUGIN_IID FILE "labeler.json")
//     Q_INTERFACES(handeye::api::IPlugin)
//   };
// with labeler.json = {"id": "labeler", "name": "Labeler", "version": "0.1.0", "api": 1,
//                      "description": "..."}.
// Constructors only initialise members; anything that can fail goes into initialize().

#include <handeye/api/command.h>
#include <handeye/api/hostcontext.h>

#include <QList>
#include <QString>
#include <QtPlugin>

class QWidget;

namespace handeye::api {

class IPlugin {
 public:
  virtual ~IPlugin() = default;
  /// Called once after loading. Return a one-line reason to refuse loading (the host lists the
  /// plugin as failed with it). Must not throw (the host catches and reports it anyway).
  virtual QString initialize(HostContext* host) { return {}; }
  /// The headless commands of the plugin.
  virtual QList<Command> commands() { return {}; }
  /// Title of the GUI page, empty when the plugin has none.
  virtual QString pageTitle() const { return {}; }
  /// Creates the page on demand (the host owns it through `parent`).
  virtual QWidget* createPage(HostContext* host, QWidget* parent) { return nullptr; }
};

/// The plugin IID this host accepts (the value of HANDEYE_PLUGIN_IID).
const char* pluginIid();

}  // namespace handeye::api

#define HANDEYE_PLUGIN_IID "org.handeye.Plugin/1"
Q_DECLARE_INTERFACE(handeye::api::IPlugin, HANDEYE_PLUGIN_IID)
