// `handeye project ...` and `handeye demo ...`: thin argument parsing over core/project,
// core/interchange and projects/demo. Every failure is one line naming the file; the project is
// left as it was (the libraries commit whole transactions only).
#include "cli.h"

#include <handeye/demo/demo.h>
#include <handeye/imaging/imaging.h>
#include <handeye/project/project.h>
#include <handeye/project/summary.h>
#ifdef HANDEYE_HAVE_INTERCHANGE
#include <handeye/interchange/interchange.h>
#endif

#include <QDir>
#include <QFileInfo>
#include <QJsonArray>
#include <QJsonDocument>

#include <filesystem>
#include <optional>

#include <unistd.h>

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
                              "masks, evolution runs, artefacts, localization datasets with their "
                              "models, mesh recordings and meshes. Opens the file read-only.");
  p.addPositionalArgument("PROJECT", "the .handeye file");
  if (int rc = parseCommandLine(p, "project info PROJECT", args, io, 1, 1); rc >= 0) return rc;
  const QString file = p.positionalArguments().at(0);
  auto opened = openProject(file, true);
  if (!opened) return reportError(io, fromStd(opened.message()));
  auto summary = project::summarize(*opened.value());
  if (!summary) return reportError(io, fromStd(summary.message()));
  const project::ProjectSummary& s = summary.value();

  QJsonArray classArray, locArray, recordingArray, runArray;
  QStringList classText, locText;
  for (const auto& c : s.classes) {
    classArray.append(QJsonObject{{"name", fromStd(c.name)}, {"color", fromStd(c.color)}, {"masks", c.maskedImages}});
    classText << QStringLiteral("%1 (%2 masked images)").arg(fromStd(c.name)).arg(c.maskedImages);
  }
  for (const auto& d : s.datasets) {
    locArray.append(QJsonObject{{"name", fromStd(d.name)}, {"kind", fromStd(d.kind)}, {"rows", d.rows},
                                {"rejected", d.rejected}, {"models", d.models}});
    locText << QStringLiteral("%1 (%2, %3 rows, %4 models)").arg(fromStd(d.name), fromStd(d.kind)).arg(d.rows).arg(d.models);
  }
  int views = 0;
  for (const auto& r : s.recordings) {
    recordingArray.append(QJsonObject{{"name", fromStd(r.name)}, {"object", fromStd(r.object)},
                                      {"source", fromStd(r.source)}, {"views", r.views}, {"meshes", r.meshes}});
    views += r.views;
  }
  for (const auto& r : s.runs)
    runArray.append(QJsonObject{{"id", qint64(r.id)}, {"status", fromStd(r.status)},
                                {"class", fromStd(r.className)}, {"seed", qint64(r.seed)}});

  if (io.json) {
    printJson(io, QJsonObject{{"ok", true},
                              {"project", QFileInfo(file).absoluteFilePath()},
                              {"schema", s.schema},
                              {"journal", fromStd(s.journal)},
                              {"images", s.images},
                              {"roles", QJsonObject{{"train", s.train}, {"validation", s.validation}, {"unused", s.unused}}},
                              {"classes", classArray},
                              {"runs", runArray},
                              {"artefacts", s.artefacts},
                              {"localization", locArray},
                              {"recordings", recordingArray},
                              {"meshes", s.meshes}});
    return kExitOk;
  }
  io.out << "project    " << QFileInfo(file).absoluteFilePath() << '\n'
         << "schema     " << s.schema << " (journal " << fromStd(s.journal) << ")\n"
         << "images     " << s.images << " (train " << s.train << ", validation " << s.validation << ", unused "
         << s.unused << ")\n"
         << "classes    " << (classText.isEmpty() ? QStringLiteral("none") : classText.join(", ")) << '\n'
         << "runs       " << s.runs.size() << '\n';
  for (const auto& r : s.runs)
    io.out << "  run " << r.id << "  " << fromStd(r.status) << "  class " << fromStd(r.className)
           << "  seed " << r.seed << '\n';
  io.out << "artefacts  " << s.artefacts << '\n';
  io.out << "localization " << (locText.isEmpty() ? QStringLiteral("none") : locText.join(", ")) << '\n';
  io.out << "mesh       " << s.recordings.size() << " recordings (" << views << " views), " << s.meshes
         << " meshes\n";
  io.out.flush();
  return kExitOk;
}

int projectBackup(const QStringList& args, api::CommandIO& io) {
  QCommandLineParser p;
  p.setApplicationDescription("Write a consistent single-file copy of a project, also while other "
                              "processes write to it (SQLite's online backup). The copy is written "
                              "beside OUT and renamed into place: a failure leaves nothing.");
  p.addPositionalArgument("PROJECT", "the .handeye file");
  p.addPositionalArgument("OUT", "the copy (a new file)");
  const QCommandLineOption forceOpt("force", "replace OUT when it exists");
  p.addOption(forceOpt);
  if (int rc = parseCommandLine(p, "project backup PROJECT OUT [--force]", args, io, 2, 2); rc >= 0) return rc;
  const QString file = p.positionalArguments().at(0);
  const QString out = p.positionalArguments().at(1);
  auto opened = openProject(file, true);
  if (!opened) return reportError(io, fromStd(opened.message()));
  auto copied = opened.value()->backup(toPath(out), p.isSet(forceOpt));
  if (!copied) {
    QString message = fromStd(copied.message());
    if (!p.isSet(forceOpt) && message.endsWith(QLatin1String("the file already exists")))
      message += QLatin1String(" (--force replaces it)");
    return reportError(io, message);
  }
  if (io.json)
    printJson(io, QJsonObject{{"ok", true}, {"project", QFileInfo(file).absoluteFilePath()},
                              {"backup", QFileInfo(out).absoluteFilePath()},
                              {"bytes", qint64(copied.value().bytes)}, {"pages", copied.value().pages}});
  else
    io.out << "backed up " << file << " to " << out << " (" << copied.value().bytes << " bytes)\n";
  return kExitOk;
}

#ifdef HANDEYE_HAVE_INTERCHANGE
/// Prints a mask import's outcome.
int reportMaskImport(api::CommandIO& io, const QString& file, const QString& className,
                     const interchange::MaskImport& done) {
  QJsonArray skipped, warnings;
  for (const auto& s : done.skipped) skipped.append(fromStd(s));
  for (const auto& w : done.warnings) warnings.append(fromStd(w));
  if (io.json) {
    printJson(io, QJsonObject{{"ok", true}, {"project", QFileInfo(file).absoluteFilePath()},
                              {"class", className}, {"imported", done.imported},
                              {"skipped", skipped}, {"warnings", warnings}});
    return kExitOk;
  }
  io.out << "imported " << done.imported << " mask(s)"
         << (className.isEmpty() ? QString() : QStringLiteral(" of class '%1'").arg(className)) << '\n';
  for (const auto& s : done.skipped) io.out << "skipped " << fromStd(s) << " (no image of that name)\n";
  for (const auto& w : done.warnings) io.out << "warning: " << fromStd(w) << '\n';
  io.out.flush();
  return kExitOk;
}

/// A progress callback that draws the bar (or plain lines) on stderr.
interchange::Progress progressTo(api::ProgressPrinter& printer) {
  return [&printer](const std::string&, int done, int total) { printer.update(done, total); };
}

int projectImportImages(const QStringList& args, api::CommandIO& io) {
  QCommandLineParser p;
  p.setApplicationDescription(
      QStringLiteral("Import every image (%1) of a folder under its file stem, turned upright by its "
                     "EXIF orientation. All files are decoded and checked first; on any error nothing "
                     "is written. Each image is then committed on its own and reported as "
                     "'imported <name>' (a JSON line each with --json).")
          .arg(QString::fromStdString(imaging::imageExtensionsText())));
  p.addPositionalArgument("PROJECT", "the .handeye file");
  p.addPositionalArgument("DIR", "folder of images");
  const QCommandLineOption roleOpt("role", "train (default), validation or unused", "ROLE", "train");
  p.addOption(roleOpt);
  if (int rc = parseCommandLine(p, "project import-images PROJECT DIR [--role ROLE]", args, io, 2, 2); rc >= 0)
    return rc;
  const auto role = project::parseRole(p.value(roleOpt).toStdString());
  if (!role)
    return reportError(io, QStringLiteral("--role '%1' is not a role (train, validation, unused)").arg(p.value(roleOpt)),
                       kExitUsage);
  const QString file = p.positionalArguments().at(0);
  const QString dir = p.positionalArguments().at(1);
  auto opened = openProject(file, false);
  if (!opened) return reportError(io, fromStd(opened.message()));
  std::optional<ThirdPartyStderrFilter> quiet(std::in_place);
  api::ProgressPrinter printer(io, QStringLiteral("importing"));
  QJsonArray names;
  std::vector<interchange::SamePixels> same;
  auto imported = interchange::importImages(
      *opened.value(), toPath(dir), *role, [&](const std::string& name, int done, int total) {
        // One line per committed image, flushed at once: a reader (or a kill) sees exactly
        // what is stored.
        if (io.json)
          io.out << QJsonDocument(QJsonObject{{"imported", fromStd(name)}, {"done", done}, {"total", total}})
                        .toJson(QJsonDocument::Compact)
                 << '\n';
        else
          io.out << "imported " << fromStd(name) << '\n';
        io.out.flush();
        names.append(fromStd(name));
        if (io.errIsTerminal) printer.update(done, total);
      },
      &same);
  printer.finish();
  quiet.reset();
  if (!imported) return reportError(io, fromStd(imported.message()));
  // The project stores each content once: a copy under another name is reported apart.
  QJsonArray notImported;
  for (const auto& d : same) {
    notImported.append(QJsonObject{{"name", fromStd(d.name)}, {"samePixelsAs", fromStd(d.existing)}});
    if (!io.json) io.out << fromStd(d.name) << ": same pixels as " << fromStd(d.existing) << ", not imported\n";
  }
  if (io.json)
    printJson(io, QJsonObject{{"ok", true}, {"project", QFileInfo(file).absoluteFilePath()},
                              {"role", QString::fromLatin1(project::roleName(*role))},
                              {"imported", imported.value()}, {"images", names},
                              {"samePixels", notImported}});
  else {
    io.out << imported.value() << " image(s) imported into " << file << " as " << project::roleName(*role);
    if (!same.empty()) io.out << "; " << same.size() << " not imported (same pixels as an existing image)";
    io.out << '\n';
  }
  return kExitOk;
}

int projectImportMasks(const QStringList& args, api::CommandIO& io) {
  QCommandLineParser p;
  p.setApplicationDescription("Import mask files named like their images, or like them plus _mask, _label, _gt, _seg "
                              "or _segmentation, as one class (created if missing). By default any non-zero pixel "
                              "is foreground (in JPEG files, whose compression rings around edges, above half the "
                              "brightest value), and a label image that holds several labels (ilastik, CVAT, "
                              "Pascal VOC, labelme2voc) is refused until --values names the class's own. All "
                              "masks are checked first; on any error, or when no file names an image, nothing is "
                              "written.");
  p.addPositionalArgument("PROJECT", "the .handeye file");
  p.addPositionalArgument("DIR", "folder of mask images");
  const QCommandLineOption classOpt("class", "label class (default: hand)", "NAME", "hand");
  const QCommandLineOption valuesOpt("values",
                                     QStringLiteral("which pixels of a label image are the class: ") +
                                         QString::fromLatin1(imaging::maskValuesHelp()),
                                     "LABELS");
  p.addOptions({classOpt, valuesOpt});
  if (int rc = parseCommandLine(p, "project import-masks PROJECT DIR [--class NAME] [--values LABELS]", args, io, 2, 2);
      rc >= 0)
    return rc;
  auto values = imaging::parseMaskValues(p.value(valuesOpt).toStdString());
  if (!values) return reportError(io, "--values: " + fromStd(values.message()), kExitUsage);
  const QString file = p.positionalArguments().at(0);
  auto opened = openProject(file, false);
  if (!opened) return reportError(io, fromStd(opened.message()));
  std::optional<ThirdPartyStderrFilter> quiet(std::in_place);
  api::ProgressPrinter printer(io, QStringLiteral("importing masks"));
  auto done = interchange::importMasks(*opened.value(), toPath(p.positionalArguments().at(1)),
                                       p.value(classOpt).toStdString(), progressTo(printer), values.value());
  printer.finish();
  quiet.reset();
  if (!done) return reportError(io, fromStd(done.message()));
  return reportMaskImport(io, file, p.value(classOpt), done.value());
}

int projectImportCoco(const QStringList& args, api::CommandIO& io) {
  QCommandLineParser p;
  p.setApplicationDescription("Import the masks of a COCO instances JSON (RLE or polygons); images are "
                              "matched by file stem, categories become classes.");
  p.addPositionalArgument("PROJECT", "the .handeye file");
  p.addPositionalArgument("FILE", "COCO JSON file");
  const QCommandLineOption classOpt("class", "only this category", "NAME");
  p.addOption(classOpt);
  if (int rc = parseCommandLine(p, "project import-coco PROJECT FILE [--class NAME]", args, io, 2, 2); rc >= 0)
    return rc;
  const QString file = p.positionalArguments().at(0);
  auto opened = openProject(file, false);
  if (!opened) return reportError(io, fromStd(opened.message()));
  std::optional<ThirdPartyStderrFilter> quiet(std::in_place);
  api::ProgressPrinter printer(io, QStringLiteral("importing coco"));
  auto done = interchange::importCoco(*opened.value(), toPath(p.positionalArguments().at(1)),
                                      p.value(classOpt).toStdString(), progressTo(printer));
  printer.finish();
  quiet.reset();
  if (!done) return reportError(io, fromStd(done.message()));
  return reportMaskImport(io, file, p.value(classOpt), done.value());
}

int projectImportLabelme(const QStringList& args, api::CommandIO& io) {
  QCommandLineParser p;
  p.setApplicationDescription("Import labelme JSON (one file or a folder of them): polygon, rectangle, "
                              "circle and mask shapes are filled into the mask of their label.");
  p.addPositionalArgument("PROJECT", "the .handeye file");
  p.addPositionalArgument("PATH", "labelme JSON file or folder");
  const QCommandLineOption classOpt("class", "only this label", "NAME");
  p.addOption(classOpt);
  if (int rc = parseCommandLine(p, "project import-labelme PROJECT PATH [--class NAME]", args, io, 2, 2); rc >= 0)
    return rc;
  const QString file = p.positionalArguments().at(0);
  auto opened = openProject(file, false);
  if (!opened) return reportError(io, fromStd(opened.message()));
  std::optional<ThirdPartyStderrFilter> quiet(std::in_place);
  api::ProgressPrinter printer(io, QStringLiteral("importing labelme"));
  auto done = interchange::importLabelme(*opened.value(), toPath(p.positionalArguments().at(1)),
                                         p.value(classOpt).toStdString(), progressTo(printer));
  printer.finish();
  quiet.reset();
  if (!done) return reportError(io, fromStd(done.message()));
  return reportMaskImport(io, file, p.value(classOpt), done.value());
}

/// The staging folder of `project export-masks`: `.DIR.export-PID` beside DIR, moved into DIR
/// by commit(); removed (with the COCO file and any parent folders it created) on failure.
class ExportStage {
 public:
  ~ExportStage() { rollback(); }

  /// Checks DIR and the COCO path (when not empty) and creates the staging folder; returns the
  /// problem as one line when an output cannot be written.
  std::optional<QString> prepare(fs::path target, fs::path coco) {
    std::error_code ec;
    if (target.filename().empty()) target = target.parent_path();  // "out/" -> "out"
    m_target = fs::absolute(target, ec);
    if (ec || m_target.filename().empty())
      return QStringLiteral("cannot export to '%1': not a folder name").arg(fromStd(target.string()));
    if (fs::exists(m_target, ec) && !fs::is_directory(m_target, ec))
      return QStringLiteral("cannot export to '%1': a file is in the way").arg(fromStd(target.string()));
    fs::path cocoInside;  // the COCO file's path relative to DIR when it goes into DIR
    if (!coco.empty()) {
      const fs::path cocoDir = fs::absolute(coco, ec).parent_path().lexically_normal();
      const fs::path rel = fs::absolute(coco, ec).lexically_normal().lexically_relative(m_target);
      if (!rel.empty() && *rel.begin() != "..") cocoInside = rel;
      if (fs::is_directory(coco, ec))
        return QStringLiteral("cannot write '%1': it is a folder").arg(fromStd(coco.string()));
      if (cocoInside.empty() && !fs::is_directory(cocoDir, ec))
        return QStringLiteral("cannot write '%1': folder '%2' does not exist")
            .arg(fromStd(coco.string()), fromStd(cocoDir.string()));
      if (cocoInside.empty() && ::access(cocoDir.c_str(), W_OK) != 0)
        return QStringLiteral("cannot write '%1': folder '%2' is not writable")
            .arg(fromStd(coco.string()), fromStd(cocoDir.string()));
      m_coco = fs::absolute(coco, ec);
      m_cocoExisted = fs::exists(m_coco, ec);
    }
    m_cocoWrite = m_coco;
    // Missing parents of DIR are created (and removed again on failure).
    for (fs::path up = m_target.parent_path(); !up.empty() && !fs::exists(up, ec); up = up.parent_path()) {
      m_createdParent = up;
      if (up == up.parent_path()) break;
    }
    fs::create_directories(m_target.parent_path(), ec);
    if (ec || !fs::is_directory(m_target.parent_path()))
      return QStringLiteral("cannot create folder '%1'%2")
          .arg(fromStd(m_target.parent_path().string()), ec ? ": " + fromStd(ec.message()) : QString());
    std::string stageName(1, '.');  // appending avoids a GCC 12 -Wrestrict false positive
    stageName += m_target.filename().string();
    stageName += ".export-" + std::to_string(::getpid());
    m_stage = m_target.parent_path() / stageName;
    fs::remove_all(m_stage, ec);
    if (!fs::create_directory(m_stage, ec) || ec)
      return QStringLiteral("cannot write into folder '%1'%2")
          .arg(fromStd(m_target.parent_path().string()), ec ? ": " + fromStd(ec.message()) : QString());
    if (!cocoInside.empty()) {
      // DIR/.../c.json is staged with the masks and moves with them.
      m_cocoWrite = m_stage / cocoInside;
      m_coco.clear();
      fs::create_directories(m_cocoWrite.parent_path(), ec);
    }
    return std::nullopt;
  }

  /// Where the COCO file is written (inside the staging folder when it goes into DIR).
  const fs::path& cocoFile() const { return m_cocoWrite; }

  /// Where the exporters write.
  const fs::path& folder() const { return m_stage; }

  /// Rolls back and returns `message` with the staging folder's name replaced by DIR's.
  QString fail(const std::string& message) {
    QString text = fromStd(message);
    text.replace(fromStd(m_stage.string()), fromStd(m_target.string()));
    rollback();
    return text;
  }

  /// Moves the staged files into DIR (merging into an existing DIR, replacing files of the same
  /// name); returns the problem when a move fails (then nothing staged is left behind).
  std::optional<QString> commit() {
    std::error_code ec;
    if (!fs::exists(m_target, ec)) {
      fs::rename(m_stage, m_target, ec);
    } else {
      for (const fs::directory_entry& e : fs::directory_iterator(m_stage, ec)) {
        const fs::path to = m_target / e.path().filename();
        if (e.is_directory() && fs::is_directory(to)) {
          for (const fs::directory_entry& f : fs::directory_iterator(e.path(), ec)) {
            fs::rename(f.path(), to / f.path().filename(), ec);
            if (ec) break;
          }
        } else {
          fs::rename(e.path(), to, ec);
        }
        if (ec) break;
      }
    }
    if (ec) {
      const QString problem = QStringLiteral("cannot move the export into '%1': %2")
                                  .arg(fromStd(m_target.string()), fromStd(ec.message()));
      rollback();
      return problem;
    }
    fs::remove_all(m_stage, ec);
    m_stage.clear();
    m_createdParent.clear();
    m_coco.clear();
    return std::nullopt;
  }

 private:
  void rollback() {
    std::error_code ec;
    if (!m_stage.empty()) fs::remove_all(m_stage, ec);
    if (!m_coco.empty() && !m_cocoExisted) fs::remove(m_coco, ec);
    if (!m_createdParent.empty()) fs::remove_all(m_createdParent, ec);
    m_stage.clear();
    m_coco.clear();
    m_createdParent.clear();
  }

  fs::path m_target, m_stage, m_coco, m_cocoWrite, m_createdParent;
  bool m_cocoExisted = false;
};

int projectExportMasks(const QStringList& args, api::CommandIO& io) {
  QCommandLineParser p;
  p.setApplicationDescription("Write the latest mask of every image as DIR/<class>/<image>.png (0/255), "
                              "optionally also a COCO instances JSON: one object (iscrowd 0) per connected part of a "
                              "mask, as RLE, or as polygons with --polygons (which cannot hold holes).");
  p.addPositionalArgument("PROJECT", "the .handeye file");
  p.addPositionalArgument("DIR", "output folder (created)");
  const QCommandLineOption classOpt("class", "only this class (default: all)", "NAME");
  const QCommandLineOption cocoOpt("coco", "also write a COCO instances JSON", "FILE");
  const QCommandLineOption polyOpt("polygons", "COCO segmentations as polygons instead of RLE (holes are filled)");
  const QCommandLineOption imagesOpt("images", "also write the images as DIR/images/<image>.png");
  p.addOptions({classOpt, cocoOpt, polyOpt, imagesOpt});
  if (int rc = parseCommandLine(p, "project export-masks PROJECT DIR [--class NAME] [--coco FILE] [--polygons]",
                                args, io, 2, 2);
      rc >= 0)
    return rc;
  if (p.isSet(polyOpt) && !p.isSet(cocoOpt))
    return reportError(io, "--polygons needs --coco FILE", kExitUsage);
  const QString file = p.positionalArguments().at(0);
  const QString dir = p.positionalArguments().at(1);
  auto opened = openProject(file, true);
  if (!opened) return reportError(io, fromStd(opened.message()));
  const std::string className = p.value(classOpt).toStdString();
  // Every output path is checked first; the PNGs are written into a staging folder beside DIR
  // and moved into place only when everything (the COCO file too) is written, so a failed
  // export leaves nothing behind.
  ExportStage stage;
  if (auto problem = stage.prepare(toPath(dir), p.isSet(cocoOpt) ? toPath(p.value(cocoOpt)) : fs::path()))
    return reportError(io, *problem);
  auto written = interchange::exportMasks(*opened.value(), stage.folder(), className);
  if (!written) return reportError(io, stage.fail(written.message()));
  int images = 0;
  if (p.isSet(imagesOpt)) {
    auto w = interchange::exportImages(*opened.value(), stage.folder() / "images");
    if (!w) return reportError(io, stage.fail(w.message()));
    images = w.value();
  }
  interchange::CocoExport coco;
  if (p.isSet(cocoOpt)) {
    auto c = interchange::exportCoco(*opened.value(), stage.cocoFile(), className, p.isSet(polyOpt));
    if (!c) return reportError(io, stage.fail(c.message()));
    coco = c.value();
  }
  if (auto problem = stage.commit()) return reportError(io, *problem);
  if (io.json) {
    QJsonObject o{{"ok", true}, {"project", QFileInfo(file).absoluteFilePath()},
                  {"dir", QFileInfo(dir).absoluteFilePath()}, {"masks", written.value()}};
    if (p.isSet(imagesOpt)) o.insert("images", images);
    if (p.isSet(cocoOpt)) {
      o.insert("coco", QFileInfo(p.value(cocoOpt)).absoluteFilePath());
      o.insert("coco_objects", coco.objects);
      if (p.isSet(polyOpt)) o.insert("coco_filled_holes", coco.filledHoles);
    }
    printJson(io, o);
  } else {
    io.out << "wrote " << written.value() << " mask(s) to " << dir << '\n';
    if (p.isSet(imagesOpt)) io.out << "wrote " << images << " image(s) to " << dir << "/images\n";
    if (p.isSet(cocoOpt)) {
      io.out << "wrote COCO " << p.value(cocoOpt) << ": " << coco.objects << " object(s) in "
             << coco.images << " image(s), " << (p.isSet(polyOpt) ? "polygons\n" : "RLE\n");
      if (coco.filledHoles > 0)
        io.out << "note: " << coco.filledHoles << " object(s) in " << coco.holeImages
               << " image(s) have holes, which COCO polygons cannot hold: they are written filled "
                  "(leave out --polygons to keep them)\n";
    }
  }
  return kExitOk;
}
#else
int notBuilt(api::CommandIO& io, const QString& what) {
  return reportError(io, QStringLiteral("'project %1' is not available: this build has no core/interchange").arg(what));
}
int projectImportImages(const QStringList&, api::CommandIO& io) { return notBuilt(io, "import-images"); }
int projectImportMasks(const QStringList&, api::CommandIO& io) { return notBuilt(io, "import-masks"); }
int projectImportCoco(const QStringList&, api::CommandIO& io) { return notBuilt(io, "import-coco"); }
int projectImportLabelme(const QStringList&, api::CommandIO& io) { return notBuilt(io, "import-labelme"); }
int projectExportMasks(const QStringList&, api::CommandIO& io) { return notBuilt(io, "export-masks"); }
#endif

}  // namespace

int runProjectCommand(const QString& sub, const QStringList& args, api::CommandIO& io) {
  if (sub == QLatin1String("create")) return projectCreate(args, io);
  if (sub == QLatin1String("info")) return projectInfo(args, io);
  if (sub == QLatin1String("import-images")) return projectImportImages(args, io);
  if (sub == QLatin1String("import-masks")) return projectImportMasks(args, io);
  if (sub == QLatin1String("import-coco")) return projectImportCoco(args, io);
  if (sub == QLatin1String("import-labelme")) return projectImportLabelme(args, io);
  if (sub == QLatin1String("export-masks")) return projectExportMasks(args, io);
  if (sub == QLatin1String("backup")) return projectBackup(args, io);
  return reportError(io, QStringLiteral("'project' has no subcommand '%1'; it has: create, info, "
                                        "import-images, import-masks, import-coco, import-labelme, "
                                        "export-masks, backup").arg(sub),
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
  QJsonArray locNames;
  QStringList locList;
  if (auto sets = opened.value()->locStore().datasets())
    for (const auto& d : sets.value()) {
      locNames.append(fromStd(d.name));
      locList << QStringLiteral("%1 (%2 rows)").arg(fromStd(d.name)).arg(d.rowCount);
    }
  if (io.json)
    printJson(io, QJsonObject{{"ok", true}, {"project", QFileInfo(file).absoluteFilePath()},
                              {"seed", qint64(seed)}, {"images", imageCount}, {"classes", classNames},
                              {"localization_datasets", locNames}});
  else
    io.out << "created demo project " << file << ": " << imageCount << " images, classes "
           << classList.join(", ") << ", localization dataset " << locList.join(", ") << " (seed "
           << seed << ")\n";
  return kExitOk;
}

}  // namespace handeye::app
