// Dispatch of `handeye [global options] <command> ...` and the helpers every command uses.
#include "cli.h"

#include "hostcontextimpl.h"
#include "pluginmanager.h"

#include <QApplication>
#include <QCoreApplication>
#include <QFileInfo>
#include <QJsonArray>
#include <QJsonDocument>
#include <QTextStream>

#include <unistd.h>

#include <clocale>
#include <cstdio>
#include <exception>
#include <memory>
#include <optional>

#ifndef HANDEYE_VERSION
#define HANDEYE_VERSION "0.0.0"
#endif

namespace handeye::app {

namespace {

struct Builtin {
  QString group;
  QString name;
  QString summary;
};

const QList<Builtin>& builtins() {
  static const QList<Builtin> list = {
      {"project", "create", "create an empty project file"},
      {"project", "info", "summarise a project (images, classes, masks, runs)"},
      {"project", "import-images", "import every image of a folder [--role]"},
      {"project", "import-masks", "import mask files named like their images [--class]"},
      {"project", "import-coco", "import masks from a COCO instances JSON [--class]"},
      {"project", "import-labelme", "import masks from labelme JSON files [--class]"},
      {"project", "export-masks", "write the latest masks as PNGs [--class] [--coco] [--polygons]"},
      {"project", "backup", "write a consistent copy of a project, also while it is written [--force]"},
      {"demo", "create", "create the synthetic demo project [--seed N]"},
      {"plugins", "", "list loaded and failed plugins [--json]"},
      {"screenshot", "", "render a page of the main window to a PNG (no display needed)"},
  };
  return list;
}

void printTopHelp(api::CommandIO& io, const PluginManager* plugins) {
  QTextStream& o = io.out;
  o << "handeye " << HANDEYE_VERSION
    << " - label masks, evolve CGP-IP image filters, export them for robots\n\n"
    << "Usage: handeye [--plugin-dir DIR]...                   open the main window\n"
    << "       handeye [--plugin-dir DIR]... <command> [options] run a command headless\n\n"
    << "Global options:\n"
    << "  --plugin-dir DIR  also load plugins from DIR (repeatable; HANDEYE_PLUGIN_PATH too)\n"
    << "  --help            this help; `handeye <command> --help` for a command\n"
    << "  --version         print the version\n\n"
    << "Commands:\n";
  auto line = [&](const QString& cmd, const QString& summary) {
    o << "  " << cmd.leftJustified(26) << ' ' << summary << '\n';
  };
  for (const Builtin& b : builtins())
    line(b.name.isEmpty() ? b.group : b.group + ' ' + b.name, b.summary);
  if (plugins) {
    for (const LoadedPlugin& p : plugins->loaded())
      for (const api::Command& c : p.commands) line(c.group + ' ' + c.name, c.summary);
    if (!plugins->failed().isEmpty())
      o << "\n" << plugins->failed().size()
        << " plugin(s) failed to load; `handeye plugins` says why\n";
  }
  o << "\nEvery command takes --help and --json (one JSON object on stdout at the end).\n";
  o.flush();
}

/// `handeye <group> --help`: the group's commands with their summaries.
void printGroupHelp(api::CommandIO& io, const QString& group, const QList<QPair<QString, QString>>& commands) {
  io.out << "Usage: handeye " << group << " <command> [options]\n\nCommands:\n";
  for (const auto& [name, summary] : commands)
    io.out << "  " << (group + ' ' + name).leftJustified(26) << ' ' << summary << '\n';
  io.out << "\n`handeye " << group << " <command> --help` shows a command's usage and options.\n";
  io.out.flush();
}

bool isHelp(const QString& arg) { return arg == QLatin1String("--help") || arg == QLatin1String("-h"); }

/// Qt's chatter that says nothing about the user's input (headless runs as root, offscreen
/// platform limits) would break the one-line error rule; everything else is passed through.
void quietQtMessages(QtMsgType type, const QMessageLogContext& context, const QString& message) {
  if (type == QtDebugMsg || type == QtInfoMsg) return;
  if (message.startsWith(QLatin1String("QStandardPaths: XDG_RUNTIME_DIR not set")) ||
      message.startsWith(QLatin1String("QStandardPaths: runtime directory")) ||
      message.contains(QLatin1String("does not support propagateSizeHints")))
    return;
  const QByteArray text = message.toLocal8Bit();
  std::fprintf(stderr, "%s%s\n", context.category && qstrcmp(context.category, "default") != 0
                                     ? (QByteArray(context.category) + ": ").constData()
                                     : "",
               text.constData());
}

}  // namespace

ThirdPartyStderrFilter::ThirdPartyStderrFilter() {
  std::fflush(stderr);
  m_capture = std::tmpfile();
  if (!m_capture) return;
  m_saved = ::dup(2);
  if (m_saved < 0 || ::dup2(::fileno(m_capture), 2) < 0) {
    if (m_saved >= 0) ::close(m_saved);
    m_saved = -1;
    std::fclose(m_capture);
    m_capture = nullptr;
  }
}

ThirdPartyStderrFilter::~ThirdPartyStderrFilter() {
  if (!m_capture) return;
  std::fflush(stderr);
  ::dup2(m_saved, 2);
  ::close(m_saved);
  std::rewind(m_capture);
  char line[4096];
  while (std::fgets(line, sizeof line, m_capture)) {
    const QByteArray text(line);
    if (text.startsWith("libpng error") || text.startsWith("libpng warning")) continue;
    std::fputs(line, stderr);
  }
  std::fflush(stderr);
  std::fclose(m_capture);
}

int reportError(api::CommandIO& io, const QString& message, int code) {
  QString oneLine = message;
  oneLine.replace(QLatin1Char('\n'), QLatin1String("; "));
  io.err << "error: " << oneLine << '\n';
  io.err.flush();
  if (io.json) printJson(io, QJsonObject{{"ok", false}, {"error", oneLine}});
  return code;
}

void printJson(api::CommandIO& io, const QJsonObject& object) {
  io.out << QJsonDocument(object).toJson(QJsonDocument::Compact) << '\n';
  io.out.flush();
}

int parseCommandLine(QCommandLineParser& parser, const QString& usage, const QStringList& args,
                     api::CommandIO& io, int minPositional, int maxPositional) {
  const QCommandLineOption help(QStringList{"h", "help"}, "show this help");
  const QCommandLineOption json("json", "print one JSON object at the end");
  parser.addOption(help);
  parser.addOption(json);
  parser.setSingleDashWordOptionMode(QCommandLineParser::ParseAsLongOptions);
  if (!parser.parse(QStringList{"handeye"} + args))
    return reportError(io, parser.errorText() + QStringLiteral(" (try: handeye %1 --help)").arg(usage.section(' ', 0, 1)),
                       kExitUsage);
  io.json = parser.isSet(json);
  if (parser.isSet(help)) {
    QStringList lines = parser.helpText().split('\n');
    if (!lines.isEmpty()) lines.removeFirst();  // Qt's own "Usage:" line names the binary path
    io.out << "Usage: handeye " << usage << '\n' << lines.join('\n');
    io.out.flush();
    return kExitOk;
  }
  const int n = int(parser.positionalArguments().size());
  if (n < minPositional || n > maxPositional) {
    io.json = parser.isSet(json);
    return reportError(io,
                       QStringLiteral("expected %1 argument(s), got %2; usage: handeye %3")
                           .arg(minPositional == maxPositional
                                    ? QString::number(minPositional)
                                    : QStringLiteral("%1 to %2").arg(minPositional).arg(maxPositional))
                           .arg(n)
                           .arg(usage),
                       kExitUsage);
  }
  return -1;
}

int runPluginsCommand(const QStringList& args, api::CommandIO& io, const PluginManager& plugins) {
  QCommandLineParser parser;
  parser.setApplicationDescription("List the plugins found: loaded ones with their commands and "
                                   "page, failed ones with the reason.");
  if (int rc = parseCommandLine(parser, "plugins [--json]", args, io, 0, 0); rc >= 0) return rc;
  if (io.json) {
    printJson(io, plugins.toJson());
    return kExitOk;
  }
  io.out << "loaded (" << plugins.loaded().size() << "):\n";
  for (const LoadedPlugin& p : plugins.loaded()) {
    QStringList commands;
    for (const api::Command& c : p.commands) commands << c.group + ' ' + c.name;
    io.out << "  " << p.id << "  " << p.name << ' ' << p.version << "  " << p.file << '\n';
    if (!commands.isEmpty()) io.out << "      commands: " << commands.join(", ") << '\n';
    if (!p.pageTitle.isEmpty()) io.out << "      page: " << p.pageTitle << '\n';
  }
  io.out << "failed (" << plugins.failed().size() << "):\n";
  for (const FailedPlugin& f : plugins.failed()) io.out << "  " << f.file << ": " << f.reason << '\n';
  io.out.flush();
  return kExitOk;
}

int runMain(int argc, char** argv) {
  QStringList raw;
  for (int i = 1; i < argc; ++i) raw << QString::fromLocal8Bit(argv[i]);

  // Global options come out first so that every command sees only its own arguments.
  QStringList pluginDirs;
  QStringList rest;
  QString globalError;
  for (qsizetype i = 0; i < raw.size(); ++i) {
    const QString& a = raw[i];
    if (a == QLatin1String("--plugin-dir")) {
      if (i + 1 >= raw.size()) {
        globalError = QStringLiteral("--plugin-dir needs a directory");
        break;
      }
      pluginDirs << raw[++i];
    } else if (a.startsWith(QLatin1String("--plugin-dir="))) {
      pluginDirs << a.mid(int(qstrlen("--plugin-dir=")));
    } else {
      rest << a;
    }
  }

  QString command = rest.isEmpty() ? QString() : rest.first();
  const bool wantsGui = command.isEmpty() || command.endsWith(QLatin1String(".handeye"));
  const bool wantsScreenshot = command == QLatin1String("screenshot");
  if (wantsScreenshot && qEnvironmentVariableIsEmpty("QT_QPA_PLATFORM"))
    qputenv("QT_QPA_PLATFORM", "offscreen");

  if (wantsGui && qEnvironmentVariableIsEmpty("QT_QPA_PLATFORM") && qEnvironmentVariableIsEmpty("DISPLAY") &&
      qEnvironmentVariableIsEmpty("WAYLAND_DISPLAY")) {
    // QApplication would abort without a display; say what to do instead.
    std::fprintf(stderr, "error: no display to open the main window on (DISPLAY is not set); run a "
                         "command instead (handeye --help) or set QT_QPA_PLATFORM=offscreen\n");
    return kExitFailure;
  }
  qInstallMessageHandler(quietQtMessages);
  std::unique_ptr<QCoreApplication> app;
  if (wantsGui || wantsScreenshot)
    app = std::make_unique<QApplication>(argc, argv);
  else
    app = std::make_unique<QCoreApplication>(argc, argv);
  // QCoreApplication applies the user's locale to the C library (setlocale(LC_ALL, "")). Under
  // de_DE, fr_FR and most other locales strtod() would then stop at the '.' of "0.5" and
  // printf() write "0,5": every CSV, formula and number file read or written by the core would
  // break. Numbers in files are always C; the widgets format for the user through QLocale.
  std::setlocale(LC_NUMERIC, "C");
  QCoreApplication::setOrganizationName("handeye");
  QCoreApplication::setApplicationName("handeye");
  QCoreApplication::setApplicationVersion(HANDEYE_VERSION);

  QTextStream out(stdout);
  // The host's own stderr output goes through a duplicate of descriptor 2, so that
  // ThirdPartyStderrFilter can capture what libraries write to descriptor 2 meanwhile.
  const int errFd = ::dup(2);
  std::FILE* errFile = errFd >= 0 ? ::fdopen(errFd, "w") : nullptr;
  QTextStream err(errFile ? errFile : stderr);
  api::CommandIO io{out, err, rest.contains(QLatin1String("--json")), isatty(2) == 1};

  if (!globalError.isEmpty()) return reportError(io, globalError, kExitUsage);
  for (const QString& dir : pluginDirs) {
    const QFileInfo info(dir);
    if (!info.exists())
      return reportError(io, QStringLiteral("plugin directory '%1' does not exist").arg(dir), kExitUsage);
    if (!info.isDir())
      return reportError(io, QStringLiteral("plugin directory '%1' is not a directory").arg(dir), kExitUsage);
  }

  if (command == QLatin1String("--version") || command == QLatin1String("-v")) {
    if (io.json)
      printJson(io, QJsonObject{{"version", HANDEYE_VERSION}, {"pluginApi", api::kApiVersion}});
    else
      out << "handeye " << HANDEYE_VERSION << " (plugin API " << api::kApiVersion << ")\n";
    return kExitOk;
  }

  // What libraries write straight to descriptor 2 while a command runs (libpng's own "libpng
  // error: ..." next to our message) is filtered for every command, built-in or from a plugin,
  // so that an error stays one line. The GUI keeps its stderr as it is.
  std::optional<ThirdPartyStderrFilter> quiet;
  if (!wantsGui) quiet.emplace();

  // Built-in commands that need no plugins start fast and never load foreign code.
  const QStringList sub = rest.mid(2);
  try {
    if (command == QLatin1String("project") || command == QLatin1String("demo")) {
      if (rest.size() < 2 || rest[1].startsWith('-')) {
        if (rest.size() >= 2 && isHelp(rest[1])) {
          QList<QPair<QString, QString>> commands;
          for (const Builtin& b : builtins())
            if (b.group == command) commands.append({b.name, b.summary});
          printGroupHelp(io, command, commands);
          return kExitOk;
        }
        return reportError(io, QStringLiteral("'%1' needs a subcommand (try: handeye %1 --help)").arg(command),
                           kExitUsage);
      }
      return command == QLatin1String("project") ? runProjectCommand(rest[1], sub, io)
                                                 : runDemoCommand(rest[1], sub, io);
    }

    HostContextImpl host;
    PluginManager plugins;
    plugins.loadFrom(PluginManager::defaultDirectories() + pluginDirs, &host);

    if (command.isEmpty() || wantsGui) return runGui(plugins, host, command);
    if (command == QLatin1String("--help") || command == QLatin1String("-h") ||
        command == QLatin1String("help")) {
      printTopHelp(io, &plugins);
      return kExitOk;
    }
    if (command == QLatin1String("plugins")) return runPluginsCommand(rest.mid(1), io, plugins);
    if (command == QLatin1String("screenshot"))
      return runScreenshotCommand(rest.mid(1), io, plugins, host);

    // Plugin commands: handeye <group> <name> ...
    QStringList groupCommands;
    for (const LoadedPlugin& p : plugins.loaded()) {
      for (const api::Command& c : p.commands) {
        if (c.group != command) continue;
        groupCommands << c.name;
        if (rest.size() >= 2 && c.name == rest[1]) {
          try {
            const int rc = c.run(sub, io);
            host.jobs()->waitForAll();
            out.flush();
            err.flush();
            return rc;
          } catch (const std::exception& e) {
            return reportError(io, QStringLiteral("command '%1 %2' of plugin '%3' threw: %4")
                                       .arg(c.group, c.name, p.id, QString::fromUtf8(e.what())));
          } catch (...) {
            return reportError(io, QStringLiteral("command '%1 %2' of plugin '%3' threw an unknown exception")
                                       .arg(c.group, c.name, p.id));
          }
        }
      }
    }
    if (!groupCommands.isEmpty()) {
      if (rest.size() >= 2 && isHelp(rest[1])) {
        QList<QPair<QString, QString>> commands;
        for (const LoadedPlugin& p : plugins.loaded())
          for (const api::Command& c : p.commands)
            if (c.group == command) commands.append({c.name, c.summary});
        printGroupHelp(io, command, commands);
        return kExitOk;
      }
      if (rest.size() < 2)
        return reportError(io, QStringLiteral("'%1' needs a subcommand: %2").arg(command, groupCommands.join(", ")),
                           kExitUsage);
      return reportError(io, QStringLiteral("'%1' has no subcommand '%2'; it has: %3")
                                 .arg(command, rest[1], groupCommands.join(", ")),
                         kExitUsage);
    }
    QString hint;
    for (const FailedPlugin& f : plugins.failed())
      hint += QStringLiteral("; plugin '%1' failed to load: %2").arg(QFileInfo(f.file).fileName(), f.reason);
    return reportError(io, QStringLiteral("unknown command '%1' (try: handeye --help)%2").arg(command, hint),
                       kExitUsage);
  } catch (const std::exception& e) {
    return reportError(io, QStringLiteral("internal error: %1").arg(QString::fromUtf8(e.what())));
  }
}

}  // namespace handeye::app
