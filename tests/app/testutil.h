#pragma once
// Helpers for the host's tests: run the real handeye binary, read files, make temp folders.

#include <QByteArray>
#include <QFile>
#include <QJsonDocument>
#include <QJsonObject>
#include <QProcess>
#include <QProcessEnvironment>
#include <QString>
#include <QStringList>
#include <QTemporaryDir>
#include <QtGlobal>

#include <algorithm>

namespace handeye::test {

/// What one run of the binary gave.
struct Run {
  int exitCode = -1;
  bool crashed = false;
  QString out;
  QString err;
  /// stderr lines without empty ones.
  QStringList errLines() const { return err.split('\n', Qt::SkipEmptyParts); }
  /// The last line of stdout parsed as a JSON object (empty object when it is not one).
  QJsonObject json() const {
    const QStringList lines = out.split('\n', Qt::SkipEmptyParts);
    if (lines.isEmpty()) return {};
    return QJsonDocument::fromJson(lines.last().toUtf8()).object();
  }
};

/// Environment for child runs: no display, no stray plugin path, settings in configHome.
inline QProcessEnvironment childEnvironment(const QString& configHome = {}) {
  QProcessEnvironment env = QProcessEnvironment::systemEnvironment();
  env.insert("QT_QPA_PLATFORM", "offscreen");
  env.remove("HANDEYE_PLUGIN_PATH");
  if (!configHome.isEmpty()) env.insert("XDG_CONFIG_HOME", configHome);
  return env;
}

/// Runs `handeye args...` to completion (60 s at most; HANDEYE_TEST_TIME_SCALE, e.g. 5 in a
/// sanitizer build, multiplies that). A run that does not end in time is killed and reads as
/// crashed with exit code -1 and "timed out" on stderr, never as an exit code 0.
inline Run runHandeye(const QStringList& args, const QString& configHome = {}) {
  QProcess p;
  p.setProcessEnvironment(childEnvironment(configHome));
  p.start(QStringLiteral(HANDEYE_BIN), args);
  Run r;
  if (!p.waitForStarted(10000)) return r;
  const int scale = std::max(1, qEnvironmentVariableIntValue("HANDEYE_TEST_TIME_SCALE"));
  const bool finished = p.waitForFinished(60000 * scale);
  if (!finished) {
    p.kill();
    p.waitForFinished(5000);
  }
  r.crashed = !finished || p.exitStatus() != QProcess::NormalExit;
  r.exitCode = finished ? p.exitCode() : -1;
  r.out = QString::fromUtf8(p.readAllStandardOutput());
  r.err = QString::fromUtf8(p.readAllStandardError());
  if (!finished) r.err += QStringLiteral("\n(test: handeye %1 timed out after %2 s and was killed)\n")
                              .arg(args.join(' ')).arg(60 * scale);
  return r;
}

/// The bytes of a file (empty when it cannot be read).
inline QByteArray fileBytes(const QString& path) {
  QFile f(path);
  if (!f.open(QIODevice::ReadOnly)) return {};
  return f.readAll();
}

/// Writes bytes to a file; false on failure.
inline bool writeBytes(const QString& path, const QByteArray& bytes) {
  QFile f(path);
  if (!f.open(QIODevice::WriteOnly | QIODevice::Truncate)) return false;
  return f.write(bytes) == bytes.size();
}

}  // namespace handeye::test
