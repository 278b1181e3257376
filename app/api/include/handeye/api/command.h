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

/// Prints progress for long commands: a redrawn bar on a terminal (at most 20 redraws a
/// second); otherwise plain "label: done/total" lines, the first at once, then at most one every
/// kPlainIntervalMs, and always the last state on finish(), so a log holds a handful of lines.
class ProgressPrinter {
 public:
  /// Milliseconds on a monotonic clock; tests inject their own.
  using Clock = std::function<qint64()>;
  /// At most one plain (non-terminal) line per this interval.
  static constexpr qint64 kPlainIntervalMs = 5000;

  ProgressPrinter(CommandIO& io, QString label, Clock clock = {});
  ~ProgressPrinter();
  void update(qint64 done, qint64 total);
  /// Ends the bar's line on a terminal; elsewhere prints the last state if it was not printed.
  void finish();

 private:
  void printPlain(qint64 done, qint64 total);

  CommandIO& m_io;
  QString m_label;
  Clock m_clock;
  qint64 m_lastMs = -1;
  qint64 m_done = -1, m_total = -1;  ///< last update
  bool m_lastPrinted = true;         ///< the last update's state was printed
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
