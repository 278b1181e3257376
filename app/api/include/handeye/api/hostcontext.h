#pragma once
// What the host gives a plugin: the open project, a job runner, a logger. QtCore only.

#include <QObject>
#include <QString>

#include <atomic>
#include <functional>

namespace handeye::api {

/// A background job shown in the host's status bar with progress and a cancel button.
/// Thread-safe: the work function runs on a worker thread and calls setProgress / cancelled.
class Job : public QObject {
  Q_OBJECT
 public:
  explicit Job(QString title, QObject* parent = nullptr);
  QString title() const { return m_title; }
  /// Called from the worker; emits progressChanged (queued to the GUI thread).
  void setProgress(qint64 done, qint64 total);
  qint64 done() const { return m_done.load(); }
  qint64 total() const { return m_total.load(); }
  /// Asks the work to stop; the work polls isCancelRequested().
  void requestCancel() { m_cancel.store(true); }
  bool isCancelRequested() const { return m_cancel.load(); }
  bool isFinished() const { return m_finished.load(); }

 signals:
  void progressChanged(qint64 done, qint64 total);
  /// ok=false with a one-line message when the work failed or was cancelled.
  void finished(bool ok, const QString& message);

 private:
  friend class JobRunner;
  QString m_title;
  std::atomic<qint64> m_done{0};
  std::atomic<qint64> m_total{0};
  std::atomic<bool> m_cancel{false};
  std::atomic<bool> m_finished{false};
};

/// Runs jobs on worker threads. The work returns an empty string on success or an error message.
class JobRunner : public QObject {
  Q_OBJECT
 public:
  explicit JobRunner(QObject* parent = nullptr);
  ~JobRunner() override;  ///< requests cancel of all jobs and waits for them
  Job* start(const QString& title, std::function<QString(Job& job)> work);
  QList<Job*> running() const;
  /// Blocks until every job has finished (for tests and shutdown).
  void waitForAll();

 signals:
  void jobStarted(handeye::api::Job* job);
  void jobFinished(handeye::api::Job* job);

 private:
  struct Impl;
  Impl* d;
};

/// The host as a plugin sees it.
class HostContext : public QObject {
  Q_OBJECT
 public:
  using QObject::QObject;
  /// Path of the open project file, empty when none is open.
  virtual QString projectPath() const = 0;
  /// Shared job runner (status bar shows its jobs).
  virtual JobRunner* jobs() = 0;
  /// Logs a line to the host's log (and stderr).
  virtual void log(const QString& line) = 0;
  /// Asks the host to show a message in the status bar for a few seconds.
  virtual void showStatus(const QString& message) = 0;

 signals:
  /// Emitted after a project was opened, created or closed (empty path).
  void projectChanged(const QString& path);
  /// Emitted after the host changed the open project's content (File > Import, a drop of
  /// files): pages re-read images, classes and masks (additive to API version 1).
  void projectContentChanged();
};

}  // namespace handeye::api
