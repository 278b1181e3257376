#pragma once
// One run of a plugin command: its QCommandLineParser with --help and --json, the positional
// argument checks, and the one-line error path every command shares. QtCore only.

#include <handeye/api/command.h>

#include <QCommandLineParser>
#include <QString>
#include <QStringList>

#include <optional>
#include <string>

namespace handeye::api {

class Invocation {
 public:
  /// `usage` is the command as typed ("handeye evolve run"); `usageErrorCode` the exit code of a
  /// usage error (unknown option, wrong number of arguments): 2 by convention, 1 where a
  /// command group has always used 1.
  Invocation(CommandIO& io, QString usage, const QString& description, int usageErrorCode = 2);

  /// Adds a positional argument; `syntax` (e.g. "<project>") goes into the usage line.
  void positional(const QString& name, const QString& help, const QString& syntax);
  /// Parses `args` (after the command's name). Returns an exit code when the command must end
  /// now: 0 after --help, the usage-error code after an unknown option or a wrong number of
  /// positional arguments (`maxPositional` < 0: no limit). Sets io.json when --json is given.
  std::optional<int> parse(const QStringList& args, int minPositional, int maxPositional);

  QStringList pos() const { return parser.positionalArguments(); }
  QString value(const QString& name) const { return parser.value(name); }
  bool isSet(const QString& name) const { return parser.isSet(name); }

  /// Prints "error: <message>" on one line (and {"error": ..., "ok": false} on out with --json);
  /// returns `code`.
  int error(const QString& message, int code = 1);
  int error(const std::string& message, int code = 1) { return error(QString::fromStdString(message), code); }
  int error(const char* message, int code = 1) { return error(QString::fromUtf8(message), code); }
  /// error() with the usage-error code.
  int usageError(const QString& message) { return error(message, m_usageErrorCode); }
  /// Prints "warning: <message>" on one line.
  void warn(const QString& message);

  CommandIO& io;
  QCommandLineParser parser;
  const QString usage;

 private:
  QString m_positionalSyntax;
  int m_usageErrorCode;
};

}  // namespace handeye::api
