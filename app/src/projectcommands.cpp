// `handeye project ...` and `handeye demo ...`: thin argument parsing over core/project,
// core/interchange and projects/demo. Every failure is one line naming the file; the project is
// left as it was (the libraries commit whole transactions only).
#include "cli.h"

#include <handeye/demo/demo.h>
#include <handeye/project/project.h>
#ifdef HANDEYE_HAVE_INTERCHANGE
#include <handeye/interchange/interchange.h>
#endif

#include <QDir>
#include <QFileInfo>
#include <QJsonArray>

#include <filesystem>
#include <map>

namespace handeye::app {

namespace {

namespace fs = std::filesystem;
using project::Project;

fs::path toPath(const QString& s) { return fs::path(s.toStdString()); }
QString fromStd(const std::string& s) { return QString::fromStdString(s); }

/// Opens a project or reports why not.
Result<std::unique_ptr<Project>> openProject(const QString& file, bool readOnly) {
  return Project::open(toPath(file), readOnly);
}

int projectCreate(const QStringList& args, api::CommandIO& io) {
  QCommandLineParser p;
  p.setApplicationDescription("Create an empty project file (refuses to overwrite an existing one).");
  p.addPositionalArgument("PROJECT", "the new .handeye file");
  if (int rc = parseCommandLine(p, "project create PROJECT", args, io, 1, 1); rc >= 0) return rc;
  const QString file = p.positionalArguments().at(0);
  auto created = Project::create(toPath(file));
  if (!created) return reportError(io, fromStd(created.message()));
  const int schema = created.value()->schemaVersion();
  if (io.json)
    printJson(io, QJsonObject{{"ok", true}, {"project", QFileInfo(file).absoluteFilePath()}, {"schema", schema}});
  else
    io.out << "created " << file << " (schema " << schema << ")\n";
  return kExitOk;
}

int projectInfo(const QStringList& args, api::CommandIO& io) {
  QCommandLineParser p;
  p.setApplicationDescription("Summarise a project: schema, images per role, classes with their "
                              "masks, evolution runs, artefacts. Opens the file read-only.");
  p.addPositionalArgument("PROJECT", "the .handeye file");
  if (int rc = parseCommandLine(p, "project info PROJECT", args, io, 1, 1); rc >= 0) return rc;
  const QString file = p.positionalArguments().at(0);
  auto opened = openProject(file, true);
  if (!opened) return reportError(io, fromStd(opened.message()));
  Project& pr = *opened.value();

  auto images = pr.images();
  if (!images) return reportError(io, fromStd(images.message()));
  std::map<std::string, int> perRole{{"train", 0}, {"validation", 0}, {"unused", 0}};
  for (const auto& im : images.value()) ++perRole[project::roleName(im.role)];
  auto classes = pr.classes();
  if (!classes) return reportError(io, fromStd(classes.message()));
  QJsonArray classArray;
  QStringList classText;
  for (const auto& c : classes.value()) {
    auto masks = pr.latestMasks(c.id);
    if (!masks) return reportError(io, fromStd(masks.message()));
    const int n = int(masks.value().size());
    classArray.append(QJsonObject{{"name", fromStd(c.name)}, {"color", fromStd(c.color)}, {"masks", n}});
    classText << QStringLiteral("%1 (%2 masked images)").arg(fromStd(c.name)).arg(n);
  }
  auto runs = pr.runs();
  if (!runs) return reportError(io, fromStd(runs.message()));
  auto artefacts = pr.artefacts();
  if (!artefacts) return reportError(io, fromStd(artefacts.message()));
  auto journal = pr.journalMode();
  const QString journalText = journal ? fromStd(journal.value()) : QStringLiteral("unknown");

  if (io.json) {
    QJsonArray runArray;
    for (const auto& r : runs.value())
      runArray.append(QJsonObject{{"id", qint64(r.id)}, {"status", fromStd(r.status)},
                                  {"class", fromStd(r.className)}, {"seed", qint64(r.seed)}});
    printJson(io, QJsonObject{{"ok", true},
                              {"project", QFileInfo(file).absoluteFilePath()},
                              {"schema", pr.schemaVersion()},
                              {"journal", journalText},
                              {"images", int(images.value().size())},
                              {"roles", QJsonObject{{"train", perRole["train"]},
                                                    {"validation", perRole["validation"]},
                                                    {"unused", perRole["unused"]}}},
                              {"classes", classArray},
                              {"runs", runArray},
                              {"artefacts", int(artefacts.value().size())}});
    return kExitOk;
  }
  io.out << "project    " << QFileInfo(file).absoluteFilePath() << '\n'
         << "schema     " << pr.schemaVersion() << " (journal " << journalText << ")\n"
         << "images     " << images.value().size() << " (train " << perRole["train"] << ", validation "
         << perRole["validation"] << ", unused " << perRole["unused"] << ")\n"
         << "classes    " << (classText.isEmpty() ? QStringLiteral("none") : classText.join(", ")) << '\n'
         << "runs       " << runs.value().size() << '\n';
  for (const auto& r : runs.value())
    io.out << "  run " << r.id << "  " << fromStd(r.status) << "  class " << fromStd(r.className)
           << "  seed " << r.seed << '\n';
  io.out << "artefacts  " << artefacts.value().size() << '\n';
  io.out.flush();
  return kExitOk;
}

#ifdef HANDEYE_HAVE_INTERCHANGE
#include "projectimport.inc"
#else
int notBuilt(api::CommandIO& io, const QString& what) {
  return reportError(io, QStringLiteral("'project %1' is not available: this build has no core/interchange").arg(what));
}
int projectImportImages(const QStringList&, api::CommandIO& io) { return notBuilt(io, "import-images"); }
int projectImportMasks(const QStringList&, api::CommandIO& io) { return notBuilt(io, "import-masks"); }
int projectExportMasks(const QStringList&, api::CommandIO& io) { return notBuilt(io, "export-masks"); }
#endif

}  // namespace

int runProjectCommand(const QString& sub, const QStringList& args, api::CommandIO& io) {
  if (sub == QLatin1String("create")) return projectCreate(args, io);
  if (sub == QLatin1String("info")) return projectInfo(args, io);
  if (sub == QLatin1String("import-images")) return projectImportImages(args, io);
  if (sub == QLatin1String("import-masks")) return projectImportMasks(args, io);
  if (sub == QLatin1String("export-masks")) return projectExportMasks(args, io);
  return reportError(io, QStringLiteral("'project' has no subcommand '%1'; it has: create, info, "
                                        "import-images, import-masks, export-masks").arg(sub),
                     kExitUsage);
}

int runDemoCommand(const QString& sub, const QStringList& args, api::CommandIO& io) {
  if (sub != QLatin1String("create"))
    return reportError(io, QStringLiteral("'demo' has no subcommand '%1'; it has: create").arg(sub), kExitUsage);
  QCommandLineParser p;
  p.setApplicationDescription("Create the demo project: synthetic Nao-like hand scenes (class "
                              "nao-hand) and iCub-like fingertip scenes (class icub-fingertips) "
                              "with exact masks, from a fixed seed. Refuses an existing file.");
  p.addPositionalArgument("OUT", "the new .handeye file");
  const QCommandLineOption seedOpt("seed", "random seed (default 1)", "N", "1");
  p.addOption(seedOpt);
  if (int rc = parseCommandLine(p, "demo create OUT.handeye [--seed N]", args, io, 1, 1); rc >= 0) return rc;
  bool ok = false;
  const qulonglong seed = p.value(seedOpt).toULongLong(&ok);
  if (!ok) return reportError(io, QStringLiteral("--seed '%1' is not a non-negative integer").arg(p.value(seedOpt)), kExitUsage);
  const QString file = p.positionalArguments().at(0);
  if (auto made = demo::createDemoProject(toPath(file), seed); !made)
    return reportError(io, fromStd(made.message()));
  auto opened = openProject(file, true);
  if (!opened) return reportError(io, fromStd(opened.message()));
  auto images = opened.value()->images();
  auto classes = opened.value()->classes();
  const int imageCount = images ? int(images.value().size()) : 0;
  QJsonArray classNames;
  QStringList classList;
  if (classes)
    for (const auto& c : classes.value()) {
      classNames.append(fromStd(c.name));
      classList << fromStd(c.name);
    }
  if (io.json)
    printJson(io, QJsonObject{{"ok", true}, {"project", QFileInfo(file).absoluteFilePath()},
                              {"seed", qint64(seed)}, {"images", imageCount}, {"classes", classNames}});
  else
    io.out << "created demo project " << file << ": " << imageCount << " images, classes "
           << classList.join(", ") << " (seed " << seed << ")\n";
  return kExitOk;
}

}  // namespace handeye::app
