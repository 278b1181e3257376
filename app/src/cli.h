#pragma once
// The headless side of the host: argument dispatch, built-in commands, helpers for commands.

#include <handeye/api/command.h>

#include <QCommandLineParser>
#include <QJsonObject>
#include <QString>
#include <QStringList>

#include <cstdio>

namespace handeye::app {

class PluginManager;
class HostContextImpl;

/// Exit codes of the handeye executable.
enum ExitCode { kExitOk = 0, kExitFailure = 1, kExitUsage = 2 };

/// The process entry point: GUI without a command, else the headless command.
int runMain(int argc, char** argv);

/// Parses `args` (without the program name) with `parser` after adding --help and --json.
/// Returns -1 when the command should run, else the exit code to return (help printed, or a
/// usage error written to io.err). Checks the positional count lies in [minPositional, maxPositional].
int parseCommandLine(QCommandLineParser& parser, const QString& usage, const QStringList& args,
                     api::CommandIO& io, int minPositional, int maxPositional);

/// Writes "error: <message>" as one line to io.err (and {"ok":false,"error":...} to io.out when
/// io.json) and returns kExitFailure.
int reportError(api::CommandIO& io, const QString& message, int code = kExitFailure);

/// Prints one compact JSON object line to io.out.
void printJson(api::CommandIO& io, const QJsonObject& object);

/// While alive, output that libraries write straight to file descriptor 2 (libpng's "libpng
/// error: ..." lines for a broken PNG, which OpenCV cannot silence) is captured; on destruction it
/// is replayed to stderr without those decoder lines, so an error stays one line. The host's own
/// messages go through CommandIO::err, which writes to a duplicate of the original descriptor.
class ThirdPartyStderrFilter {
 public:
  ThirdPartyStderrFilter();
  ~ThirdPartyStderrFilter();
  ThirdPartyStderrFilter(const ThirdPartyStderrFilter&) = delete;
  ThirdPartyStderrFilter& operator=(const ThirdPartyStderrFilter&) = delete;

 private:
  int m_saved = -1;
  std::FILE* m_capture = nullptr;
};

/// `handeye project <sub> ...`; returns the exit code.
int runProjectCommand(const QString& sub, const QStringList& args, api::CommandIO& io);
/// `handeye demo <sub> ...`; returns the exit code.
int runDemoCommand(const QString& sub, const QStringList& args, api::CommandIO& io);
/// `handeye plugins [--json]`.
int runPluginsCommand(const QStringList& args, api::CommandIO& io, const PluginManager& plugins);
/// `handeye screenshot --page NAME --out FILE.png [--project P] [--size WxH]` (needs a
/// QApplication).
int runScreenshotCommand(const QStringList& args, api::CommandIO& io, PluginManager& plugins,
                         HostContextImpl& host);
/// Opens the main window (needs a QApplication) and runs the event loop.
int runGui(PluginManager& plugins, HostContextImpl& host, const QString& projectToOpen);

}  // namespace handeye::app
