// Job and JobRunner: work on std::threads, every signal the GUI sees emitted on the runner's
// thread (queued), so receivers never race a worker.
#include <handeye/api/hostcontext.h>

#include <QCoreApplication>
#include <QMetaObject>
#include <QPointer>
#include <QThread>

#include <exception>
#include <map>
#include <mutex>
#include <thread>

namespace handeye::api {

Job::Job(QString title, QObject* parent) : QObject(parent), m_title(std::move(title)) {}

void Job::setProgress(qint64 done, qint64 total) {
  m_done.store(done);
  m_total.store(total);
  emit progressChanged(done, total);  // queued to receivers living on other threads
}

struct JobRunner::Impl {
  mutable std::mutex mutex;
  std::map<Job*, std::thread> threads;  // running or finished but not yet reaped
};

JobRunner::JobRunner(QObject* parent) : QObject(parent), d(new Impl) {}

JobRunner::~JobRunner() {
  std::map<Job*, std::thread> threads;
  {
    std::lock_guard lock(d->mutex);
    for (auto& [job, thread] : d->threads) job->requestCancel();
    threads.swap(d->threads);
  }
  // Queued completion calls posted to this object are discarded with it; just join.
  for (auto& [job, thread] : threads)
    if (thread.joinable()) thread.join();
  delete d;
}

Job* JobRunner::start(const QString& title, std::function<QString(Job& job)> work) {
  auto* job = new Job(title, this);
  emit jobStarted(job);
  std::lock_guard lock(d->mutex);
  d->threads.emplace(job, std::thread([this, job, work = std::move(work)]() {
    QString error;
    try {
      error = work(*job);
    } catch (const std::exception& e) {
      error = QStringLiteral("job '%1' failed: %2").arg(job->title(), QString::fromUtf8(e.what()));
    } catch (...) {
      error = QStringLiteral("job '%1' failed with an unknown exception").arg(job->title());
    }
    if (error.isEmpty() && job->isCancelRequested())
      error = QStringLiteral("job '%1' was cancelled").arg(job->title());
    job->m_finished.store(true);
    QMetaObject::invokeMethod(
        this,
        [this, job, error]() {
          {
            std::lock_guard lock(d->mutex);
            auto it = d->threads.find(job);
            if (it != d->threads.end()) {
              if (it->second.joinable()) it->second.join();
              d->threads.erase(it);
            }
          }
          emit job->finished(error.isEmpty(), error);
          emit jobFinished(job);
          job->deleteLater();
        },
        Qt::QueuedConnection);
  }));
  return job;
}

QList<Job*> JobRunner::running() const {
  QList<Job*> out;
  std::lock_guard lock(d->mutex);
  for (const auto& [job, thread] : d->threads)
    if (!job->isFinished()) out.append(job);
  return out;
}

void JobRunner::waitForAll() {
  // Completion is delivered through this thread's event queue, so keep it turning.
  for (;;) {
    {
      std::lock_guard lock(d->mutex);
      if (d->threads.empty()) break;
    }
    QCoreApplication::processEvents(QEventLoop::AllEvents, 20);
    QThread::msleep(2);
  }
  QCoreApplication::sendPostedEvents(nullptr, QEvent::DeferredDelete);
}

}  // namespace handeye::api
