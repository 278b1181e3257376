#pragma once
// Headless commands a plugin contributes: `handeye <group> <name> [options]`. QtCore only.

#include <QString>
#include <QStringList>
#include <QTextStream>

#include <functional>

namespace handeye::api {

/// Version of the plugin interface; a plugin's JSON metadata must carry `"api": 1`.
inline constexpr int kApiVersion = 1;

/// Where a command writes. `out` gets results (one JSON object at the end when `json`), `err`
/// gets one-line errors ("project 'x.handeye' is not a handeye project: ...") and progress.
struct CommandIO {
  QTextStream& out;
  QTextStream& err;
  bool json = false;        ///< --json was given
  bool errIsTerminal = false;  ///< stderr is a TTY: draw a progress bar, else plain lines
};

/// Prints progress for long commands: a redrawn bar on a terminal, plain "label: done/total"
/// lines (at most a few per second) otherwise.
class ProgressPrinter {
 public:
  ProgressPrinter(CommandIO& io, QString label);
  ~ProgressPrinter();
  void update(qint64 done, qint64 total);
  void finish();

 private:
  CommandIO& m_io;
  QString m_label;
  qint64 m_lastMs = -1;
  bool m_finished = false;
};

/// One headless command. `run` receives the arguments after `<group> <name>` (it parses them
/// itself, normally with QCommandLineParser, and must answer --help) and returns the exit code.
struct Command {
  QString group;    ///< e.g. "evolve", "label"
  QString name;     ///< e.g. "run"
  QString summary;  ///< one line for `handeye --help`
  std::function<int(const QStringList& args, CommandIO& io)> run;
};

}  // namespace handeye::api
