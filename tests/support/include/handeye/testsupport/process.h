#pragma once
// Runs a program (the real handeye binary, mpirun) to its end and keeps what it printed.

#include <QProcess>
#include <QProcessEnvironment>
#include <QString>
#include <QStringList>

#include <filesystem>
#include <string>

namespace handeye::testsupport {

struct Output {
  /// The exit code; -1 did not start, -2 crashed (killed by a signal), -3 hung (killed after
  /// the timeout).
  int exitCode = -1;
  std::string out, err;
};

/// Runs `program` with `args` and the system environment plus `extra`, for at most `timeoutMs`.
inline Output runProcess(const QString& program, const QStringList& args, int timeoutMs = 240000,
                         const QProcessEnvironment& extra = {}) {
  QProcess p;
  QProcessEnvironment e = QProcessEnvironment::systemEnvironment();
  for (const QString& k : extra.keys()) e.insert(k, extra.value(k));
  p.setProcessEnvironment(e);
  p.start(program, args);
  Output o;
  if (!p.waitForStarted(10000)) {
    o.err = "cannot start " + program.toStdString();
    return o;
  }
  if (!p.waitForFinished(timeoutMs)) {
    p.kill();
    p.waitForFinished(5000);
    o.exitCode = -3;
  } else {
    o.exitCode = p.exitStatus() == QProcess::NormalExit ? p.exitCode() : -2;
  }
  o.out = p.readAllStandardOutput().toStdString();
  o.err = p.readAllStandardError().toStdString();
  return o;
}

inline QString q(const std::filesystem::path& p) { return QString::fromStdString(p.string()); }

}  // namespace handeye::testsupport
