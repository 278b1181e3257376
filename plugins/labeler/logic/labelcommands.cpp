#include "labelcommands.h"

#include "labelio.h"
#include "labelsession.h"

#include <handeye/project/project.h>

#include <QCommandLineParser>
#include <QJsonArray>
#include <QJsonDocument>
#include <QJsonObject>

#include <memory>

namespace handeye::labeler {

using project::Id;
using project::Project;

namespace {

QString q(const std::string& s) { return QString::fromStdString(s); }

// Parses args; prints help or a usage error. Returns false when the command must stop.
bool parse(QCommandLineParser& p, const QStringList& args, api::CommandIO& io,
           const QString& usage, int positional, int& exitCode) {
  p.setSingleDashWordOptionMode(QCommandLineParser::ParseAsLongOptions);
  p.addHelpOption();
  p.addOption({QStringLiteral("json"), QStringLiteral("print one JSON object")});
  if (!p.parse(QStringList{QStringLiteral("label")} + args)) {
    io.err << "error: " << p.errorText() << "\n";
    exitCode = 2;
    return false;
  }
  if (p.isSet(QStringLiteral("help"))) {
    QStringList lines = p.helpText().split('\n');
    if (!lines.isEmpty()) lines.removeFirst();  // Qt's own "Usage:" line names the binary path
    io.out << "Usage: handeye label " << usage << '\n' << lines.join('\n');
    io.out.flush();
    exitCode = 0;
    return false;
  }
  if (p.positionalArguments().size() != positional) {
    io.err << "error: expected " << positional << " arguments: " << usage << "\n";
    exitCode = 2;
    return false;
  }
  return true;
}

int failWith(api::CommandIO& io, const std::string& message) {
  io.err << "error: " << q(message) << "\n";
  io.err.flush();
  return 1;
}

Result<std::unique_ptr<Project>> openProject(const QString& path) {
  return Project::open(path.toStdString());
}

Result<project::LabelClass> findClass(Project& p, const QString& name) {
  HANDEYE_TRY(cls, p.classByName(name.toStdString()));
  if (!cls.value()) return fail("class '" + name.toStdString() + "' does not exist");
  return *cls.value();
}

Result<project::ImageInfo> findImage(Project& p, const QString& name) {
  HANDEYE_TRY(img, p.imageByName(name.toStdString()));
  if (!img.value()) return fail("image '" + name.toStdString() + "' does not exist");
  return *img.value();
}

QJsonObject revisionJson(const project::MaskInfo& m) {
  return QJsonObject{{"revision", m.revision}, {"created", q(m.created)}, {"note", q(m.note)},
                     {"foreground", m.foreground}};
}

void printJson(api::CommandIO& io, const QJsonObject& o) {
  io.out << QJsonDocument(o).toJson(QJsonDocument::Compact) << "\n";
}

const QString kClassOpt = QStringLiteral("class");

int importLabelmeCommand(const QStringList& args, api::CommandIO& io) {
  QCommandLineParser p;
  p.addOption({kClassOpt, QStringLiteral("label class to import into"), QStringLiteral("NAME")});
  p.addPositionalArgument(QStringLiteral("PROJECT"), QStringLiteral("project file"));
  p.addPositionalArgument(QStringLiteral("PATH"), QStringLiteral("labelme JSON file"));
  int code = 0;
  if (!parse(p, args, io, QStringLiteral("import-labelme PROJECT PATH --class NAME"), 2, code)) return code;
  if (!p.isSet(kClassOpt)) return failWith(io, "--class NAME is required");
  auto proj = openProject(p.positionalArguments()[0]);
  if (!proj) return failWith(io, proj.message());
  auto cls = findClass(**proj, p.value(kClassOpt));
  if (!cls) return failWith(io, cls.message());
  auto n = importLabelmeFile(**proj, cls->id, p.positionalArguments()[1].toStdString());
  if (!n) return failWith(io, n.message());
  QJsonArray skipped, warnings;
  for (const auto& s : n->skipped) skipped.append(q(s));
  for (const auto& w : n->warnings) warnings.append(q(w));
  if (io.json || p.isSet(QStringLiteral("json"))) {
    printJson(io, QJsonObject{{"imported", n->imported}, {"class", q(cls->name)},
                              {"skipped", skipped}, {"warnings", warnings}});
  } else {
    for (const auto& s : n->skipped) io.err << "skipped: " << q(s) << "\n";
    for (const auto& w : n->warnings) io.err << "warning: " << q(w) << "\n";
    io.out << "imported " << n->imported << " mask(s) into class '" << q(cls->name) << "'\n";
  }
  return 0;
}

int revisionsCommand(const QStringList& args, api::CommandIO& io) {
  QCommandLineParser p;
  p.addOption({kClassOpt, QStringLiteral("label class"), QStringLiteral("NAME")});
  p.addPositionalArgument(QStringLiteral("PROJECT"), QStringLiteral("project file"));
  p.addPositionalArgument(QStringLiteral("IMAGE"), QStringLiteral("image name"));
  int code = 0;
  if (!parse(p, args, io, QStringLiteral("revisions PROJECT IMAGE --class NAME [--json]"), 2, code)) return code;
  if (!p.isSet(kClassOpt)) return failWith(io, "--class NAME is required");
  auto proj = Project::open(p.positionalArguments()[0].toStdString(), true);
  if (!proj) return failWith(io, proj.message());
  auto cls = findClass(**proj, p.value(kClassOpt));
  if (!cls) return failWith(io, cls.message());
  auto img = findImage(**proj, p.positionalArguments()[1]);
  if (!img) return failWith(io, img.message());
  auto revs = (*proj)->maskRevisions(img->id, cls->id);
  if (!revs) return failWith(io, revs.message());
  if (io.json || p.isSet(QStringLiteral("json"))) {
    QJsonArray a;
    for (const auto& m : revs.value()) a.append(revisionJson(m));
    printJson(io, QJsonObject{{"image", q(img->name)}, {"class", q(cls->name)}, {"revisions", a}});
  } else {
    if (revs->empty()) io.out << "no revisions of '" << q(img->name) << "' in class '" << q(cls->name) << "'\n";
    for (const auto& m : revs.value())
      io.out << m.revision << "\t" << q(m.created) << "\t" << m.foreground << " px\t" << q(m.note) << "\n";
  }
  return 0;
}

int restoreCommand(const QStringList& args, api::CommandIO& io) {
  QCommandLineParser p;
  p.addOption({kClassOpt, QStringLiteral("label class"), QStringLiteral("NAME")});
  p.addOption({QStringLiteral("revision"), QStringLiteral("revision to restore"), QStringLiteral("N")});
  p.addPositionalArgument(QStringLiteral("PROJECT"), QStringLiteral("project file"));
  p.addPositionalArgument(QStringLiteral("IMAGE"), QStringLiteral("image name"));
  int code = 0;
  if (!parse(p, args, io, QStringLiteral("restore PROJECT IMAGE --class NAME --revision N"), 2, code)) return code;
  if (!p.isSet(kClassOpt)) return failWith(io, "--class NAME is required");
  bool numeric = false;
  const int revision = p.value(QStringLiteral("revision")).toInt(&numeric);
  if (!numeric || revision < 1)
    return failWith(io, "--revision N must be a revision number >= 1, got '" +
                            p.value(QStringLiteral("revision")).toStdString() + "'");
  auto proj = openProject(p.positionalArguments()[0]);
  if (!proj) return failWith(io, proj.message());
  auto cls = findClass(**proj, p.value(kClassOpt));
  if (!cls) return failWith(io, cls.message());
  auto img = findImage(**proj, p.positionalArguments()[1]);
  if (!img) return failWith(io, img.message());
  auto info = (*proj)->restoreMaskRevision(img->id, cls->id, revision);
  if (!info) return failWith(io, info.message());
  if (io.json || p.isSet(QStringLiteral("json")))
    printJson(io, revisionJson(info.value()));
  else
    io.out << "restored revision " << revision << " of '" << q(img->name) << "' as revision "
           << info->revision << "\n";
  return 0;
}

int classesCommand(const QStringList& args, api::CommandIO& io) {
  QCommandLineParser p;
  p.addOption({QStringLiteral("add"), QStringLiteral("add a class"), QStringLiteral("NAME")});
  p.addOption({QStringLiteral("color"), QStringLiteral("colour of an added class"), QStringLiteral("#rrggbb")});
  p.addOption({QStringLiteral("rename"), QStringLiteral("rename class OLD to NEW (second argument)"), QStringLiteral("OLD")});
  p.addOption({QStringLiteral("delete"), QStringLiteral("delete a class and all its masks"), QStringLiteral("NAME")});
  p.addPositionalArgument(QStringLiteral("PROJECT"), QStringLiteral("project file"));
  const QString usage = QStringLiteral(
      "classes PROJECT [--add NAME --color #rrggbb | --rename OLD NEW | --delete NAME] [--json]");
  const bool renaming = args.contains(QStringLiteral("--rename"));
  int code = 0;
  if (!parse(p, args, io, usage, renaming ? 2 : 1, code)) return code;
  const int actions = int(p.isSet(QStringLiteral("add"))) + int(p.isSet(QStringLiteral("rename"))) +
                      int(p.isSet(QStringLiteral("delete")));
  if (actions > 1) return failWith(io, "give at most one of --add, --rename, --delete");
  auto proj = Project::open(p.positionalArguments()[0].toStdString(), actions == 0);
  if (!proj) return failWith(io, proj.message());
  Project& pr = **proj;
  auto classes = pr.classes();
  if (!classes) return failWith(io, classes.message());
  if (p.isSet(QStringLiteral("add"))) {
    const std::string name = p.value(QStringLiteral("add")).toStdString();
    const std::string color = p.isSet(QStringLiteral("color")) ? p.value(QStringLiteral("color")).toStdString()
                                                               : std::string("#ff0000");
    if (auto v = checkClassName(name, classes.value()); !v) return failWith(io, v.message());
    if (!parseColor(color)) return failWith(io, "colour '" + color + "' is not #rrggbb");
    auto id = pr.addClass(name, color);
    if (!id) return failWith(io, id.message());
  } else if (p.isSet(QStringLiteral("rename"))) {
    auto cls = findClass(pr, p.value(QStringLiteral("rename")));
    if (!cls) return failWith(io, cls.message());
    const std::string name = p.positionalArguments()[1].toStdString();
    if (auto v = checkClassName(name, classes.value(), cls->id); !v) return failWith(io, v.message());
    if (auto r = pr.renameClass(cls->id, name); !r) return failWith(io, r.message());
  } else if (p.isSet(QStringLiteral("delete"))) {
    auto cls = findClass(pr, p.value(QStringLiteral("delete")));
    if (!cls) return failWith(io, cls.message());
    auto count = pr.maskCountOfClass(cls->id);
    if (!count) return failWith(io, count.message());
    if (auto r = pr.deleteClass(cls->id); !r) return failWith(io, r.message());
    io.err << "deleted class '" << q(cls->name) << "' and " << count.value() << " mask revision(s)\n";
  } else if (p.isSet(QStringLiteral("color"))) {
    return failWith(io, "--color goes with --add");
  }
  auto now = pr.classes();
  if (!now) return failWith(io, now.message());
  if (io.json || p.isSet(QStringLiteral("json"))) {
    QJsonArray a;
    for (const auto& c : now.value()) {
      auto count = pr.maskCountOfClass(c.id);
      a.append(QJsonObject{{"id", static_cast<qint64>(c.id)}, {"name", q(c.name)}, {"color", q(c.color)},
                           {"masks", count ? count.value() : 0}});
    }
    printJson(io, QJsonObject{{"classes", a}});
  } else {
    for (const auto& c : now.value()) io.out << q(c.name) << "\t" << q(c.color) << "\n";
  }
  return 0;
}

int setRoleCommand(const QStringList& args, api::CommandIO& io) {
  QCommandLineParser p;
  p.addPositionalArgument(QStringLiteral("PROJECT"), QStringLiteral("project file"));
  p.addPositionalArgument(QStringLiteral("IMAGE"), QStringLiteral("image name"));
  p.addPositionalArgument(QStringLiteral("ROLE"), QStringLiteral("train, validation or unused"));
  int code = 0;
  if (!parse(p, args, io, QStringLiteral("set-role PROJECT IMAGE train|validation|unused"), 3, code)) return code;
  const auto role = project::parseRole(p.positionalArguments()[2].toStdString());
  if (!role)
    return failWith(io, "role '" + p.positionalArguments()[2].toStdString() +
                            "' is not train, validation or unused");
  auto proj = openProject(p.positionalArguments()[0]);
  if (!proj) return failWith(io, proj.message());
  auto img = findImage(**proj, p.positionalArguments()[1]);
  if (!img) return failWith(io, img.message());
  if (auto r = (*proj)->setRole(img->id, *role); !r) return failWith(io, r.message());
  if (io.json || p.isSet(QStringLiteral("json")))
    printJson(io, QJsonObject{{"image", q(img->name)}, {"role", project::roleName(*role)}});
  else
    io.out << q(img->name) << " is now " << project::roleName(*role) << "\n";
  return 0;
}

}  // namespace

QList<api::Command> labelCommands() {
  const QString g = QStringLiteral("label");
  return {
      {g, QStringLiteral("import-labelme"), QStringLiteral("import a labelme JSON file as a mask"), importLabelmeCommand},
      {g, QStringLiteral("revisions"), QStringLiteral("list the mask revisions of an image"), revisionsCommand},
      {g, QStringLiteral("restore"), QStringLiteral("restore an older mask revision (appends)"), restoreCommand},
      {g, QStringLiteral("classes"), QStringLiteral("list, add, rename or delete label classes"), classesCommand},
      {g, QStringLiteral("set-role"), QStringLiteral("set an image's role: train, validation, unused"), setRoleCommand},
  };
}

}  // namespace handeye::labeler
