#pragma once
// The host's HostContext: the open project path, the shared job runner, the log. QtCore only, so
// the headless commands use the same object as the main window.

#include <handeye/api/hostcontext.h>

#include <QStringList>

namespace handeye::app {

/// HostContext implementation shared by the CLI and the GUI.
class HostContextImpl : public api::HostContext {
  Q_OBJECT
 public:
  /// Creates the context with its own job runner.
  explicit HostContextImpl(QObject* parent = nullptr);
  QString projectPath() const override { return m_projectPath; }
  api::JobRunner* jobs() override { return m_jobs; }
  /// Appends to the in-memory log, writes to stderr when echo is on, emits logged().
  void log(const QString& line) override;
  /// Emits statusRequested() (the main window shows it in its status bar).
  void showStatus(const QString& message) override;

  /// Sets the open project (empty: none) and emits projectChanged when it differs.
  void setProjectPath(const QString& path);
  /// Lines logged so far.
  QStringList logLines() const { return m_log; }
  /// Whether log() also writes to stderr (on by default).
  void setEchoToStderr(bool on) { m_echo = on; }

 signals:
  /// A line was logged.
  void logged(const QString& line);
  /// A plugin asked for a status message.
  void statusRequested(const QString& message);

 private:
  QString m_projectPath;
  api::JobRunner* m_jobs;
  QStringList m_log;
  bool m_echo = true;
};

}  // namespace handeye::app
