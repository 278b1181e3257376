#include "hostcontextimpl.h"

#include <cstdio>

namespace handeye::app {

HostContextImpl::HostContextImpl(QObject* parent)
    : api::HostContext(parent), m_jobs(new api::JobRunner(this)) {}

void HostContextImpl::log(const QString& line) {
  m_log.append(line);
  if (m_echo) {
    std::fprintf(stderr, "%s\n", line.toLocal8Bit().constData());
    std::fflush(stderr);
  }
  emit logged(line);
}

void HostContextImpl::showStatus(const QString& message) { emit statusRequested(message); }

void HostContextImpl::setProjectPath(const QString& path) {
  if (path == m_projectPath) return;
  m_projectPath = path;
  emit projectChanged(path);
}

}  // namespace handeye::app
