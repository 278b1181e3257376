// End-to-end tests of the handeye command line: the real binary on temporary projects, every bad
// input of the foundation issue with its exit code, its one-line message and an untouched file.
#include "testutil.h"

#include <handeye/project/project.h>

#include <QDir>
#include <QFileInfo>
#include <QJsonArray>
#include <QRegularExpression>
#include <QSet>
#include <QTest>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <sqlite3.h>
#include <unistd.h>

using handeye::test::fileBytes;
using handeye::test::Run;
using handeye::test::runHandeye;
using handeye::test::writeBytes;

namespace {

/// A textured test image, different for every index.
cv::Mat makeImage(int index, int w = 64, int h = 48) {
  cv::Mat image(h, w, CV_8UC3);
  cv::RNG rng(1000 + index);
  rng.fill(image, cv::RNG::UNIFORM, 0, 256);
  return image;
}

/// A mask with a filled rectangle depending on the index.
cv::Mat makeMask(int index, int w = 64, int h = 48) {
  cv::Mat mask(h, w, CV_8UC1, cv::Scalar(0));
  mask(cv::Rect(4 + index, 6, 20, 15 + index)).setTo(255);
  return mask;
}

void writeImages(const QString& dir, int count) {
  QDir().mkpath(dir);
  for (int i = 0; i < count; ++i)
    QVERIFY(cv::imwrite(QStringLiteral("%1/img_%2.png").arg(dir).arg(i, 3, 10, QChar('0')).toStdString(),
                        makeImage(i)));
}

/// Asserts a failed run: non-zero exit, exactly one stderr line, naming `needle` and `problem`.
#define EXPECT_ONE_LINE_ERROR(run, needle, problem)                                        \
  do {                                                                                     \
    QVERIFY2(!(run).crashed, qPrintable((run).err));                                       \
    QVERIFY2((run).exitCode != 0, qPrintable((run).out));                                  \
    QCOMPARE((run).errLines().size(), 1);                                                  \
    QVERIFY2((run).err.contains(needle), qPrintable((run).err));                           \
    QVERIFY2((run).err.contains(problem, Qt::CaseInsensitive), qPrintable((run).err));     \
  } while (0)

/// Every command the host lists in `handeye --help` (built-ins and, with `pluginDirs`, the
/// plugins'), as argument lists: {"project", "create"}, {"plugins"}, {"evolve", "run"} ...
QList<QStringList> listedCommands(const QStringList& pluginDirs) {
  QStringList args;
  for (const QString& d : pluginDirs) args << "--plugin-dir" << d;
  const Run h = runHandeye(args << "--help");
  QList<QStringList> commands;
  bool inList = false;
  for (const QString& line : h.out.split('\n')) {
    if (line == QLatin1String("Commands:")) {
      inList = true;
      continue;
    }
    if (!inList) continue;
    if (line.trimmed().isEmpty()) break;
    // "  project import-images      summary": the name is the first 26 columns.
    commands << line.mid(2, 26).trimmed().split(' ', Qt::SkipEmptyParts);
  }
  return commands;
}

}  // namespace

class CliTest : public QObject {
  Q_OBJECT
 private:
  QTemporaryDir m_tmp;
  QString path(const QString& name) const { return m_tmp.filePath(name); }
  /// Creates a project with `images` imported images; returns its path.
  QString makeProject(const QString& name, int images) {
    const QString file = path(name);
    Run c = runHandeye({"project", "create", file});
    if (c.exitCode != 0) qWarning("%s", qPrintable(c.err));
    if (images > 0) {
      const QString dir = path(name + "-images");
      writeImages(dir, images);
      Run r = runHandeye({"project", "import-images", file, dir});
      if (r.exitCode != 0) qWarning("%s", qPrintable(r.err));
    }
    return file;
  }

 private slots:
  void initTestCase() { QVERIFY(m_tmp.isValid()); }

  void versionAndHelp() {
    Run v = runHandeye({"--version"});
    QCOMPARE(v.exitCode, 0);
    QVERIFY(v.out.startsWith("handeye "));
    Run vj = runHandeye({"--version", "--json"});
    QCOMPARE(vj.json().value("pluginApi").toInt(), 1);
    Run h = runHandeye({"--help"});
    QCOMPARE(h.exitCode, 0);
    for (const char* cmd : {"project create", "project import-images", "demo create", "screenshot", "plugins"})
      QVERIFY2(h.out.contains(cmd), cmd);
    Run ch = runHandeye({"project", "import-images", "--help"});
    QCOMPARE(ch.exitCode, 0);
    QVERIFY(ch.out.contains("Usage: handeye project import-images"));
    QVERIFY(ch.out.contains("--role"));
  }

  void everyCommandAndGroupAnswersHelp() {
    // All plugins loaded: the build's own (labeler, evolution) and the test plugin with commands.
    const QStringList dirs{HANDEYE_PLUGIN_OUTPUT_DIR, HANDEYE_TEST_PLUGIN_DIR};
    const QList<QStringList> commands = listedCommands(dirs);
    QSet<QString> groups;
    for (const QStringList& c : commands) groups.insert(c.first());
    // The listing itself must be complete, or the loop below proves nothing.
    QStringList expected{"project", "demo", "plugins", "screenshot", "testpage"};
    // Builds with HANDEYE_BUILD_PLUGINS=OFF have only the host and the test plugin.
    const bool realPlugins = QFileInfo::exists(QStringLiteral(HANDEYE_PLUGIN_OUTPUT_DIR "/libevolution.so"));
    if (realPlugins) expected << "label" << "evolve";
    for (const QString& g : expected) QVERIFY2(groups.contains(g), qPrintable(g));
    QVERIFY2(commands.size() >= (realPlugins ? 20 : 11), qPrintable(QString::number(commands.size())));
    QList<QStringList> all = commands;
    for (const QString& g : groups)
      if (!commands.contains(QStringList{g})) all << QStringList{g};  // the groups themselves
    int checked = 0;
    for (const QStringList& c : all) {
      for (const char* flag : {"--help", "-h"}) {
        QStringList args;
        for (const QString& d : dirs) args << "--plugin-dir" << d;
        const Run r = runHandeye(args << c << flag);
        const QString what = c.join(' ') + ' ' + flag;
        QVERIFY2(!r.crashed && r.exitCode == 0, qPrintable(what + ": " + r.err));
        QVERIFY2(r.err.isEmpty(), qPrintable(what + ": " + r.err));
        QVERIFY2(r.out.contains("handeye " + c.join(' '), Qt::CaseSensitive),
                 qPrintable(what + ":\n" + r.out));
        QVERIFY2(r.out.contains("sage: handeye"), qPrintable(what + ":\n" + r.out));
        ++checked;
      }
    }
    QCOMPARE(checked, 2 * int(all.size()));
    // A group's help lists its commands.
    if (realPlugins) {
      const Run label = runHandeye({"label", "--help"});
      QCOMPARE(label.exitCode, 0);
      for (const char* sub : {"label classes", "label set-role", "label revisions", "label restore"})
        QVERIFY2(label.out.contains(sub), qPrintable(label.out));
    }
    const Run project = runHandeye({"project", "-h"});
    QVERIFY(project.out.contains("project export-masks"));
    QVERIFY(!project.out.contains("demo create"));
  }

  void everyCommandErrorStartsWithError() {
    // A usage error and a missing project, for every leaf command: one line, "error: ".
    const QStringList dirs{HANDEYE_PLUGIN_OUTPUT_DIR};
    const QString missing = path("no-such-project.handeye");
    int checked = 0;
    for (const QStringList& c : listedCommands(dirs)) {
      if (c.size() < 2 && c.first() != QLatin1String("plugins") && c.first() != QLatin1String("screenshot"))
        continue;
      QStringList args;
      for (const QString& d : dirs) args << "--plugin-dir" << d;
      const Run bogus = runHandeye(QStringList(args) << c << "--no-such-option");
      const QString what = c.join(' ');
      QVERIFY2(bogus.exitCode != 0, qPrintable(what));
      QVERIFY2(bogus.errLines().size() == 1 && bogus.err.startsWith("error: "),
               qPrintable(what + ": " + bogus.err));
      if (c.size() >= 2 && c.first() != QLatin1String("demo") && c.join(' ') != QLatin1String("project create")) {
        // 1 and 3 positional arguments: a usage error for some commands, for the others (info,
        // status, set-role, apply ...) opening the project that does not exist. Neither creates
        // a file.
        const QStringList positional{missing, "1", "img_000"};
        for (int n : {1, 3}) {
          const Run r = runHandeye(QStringList(args) << c << positional.mid(0, n) << "--out" << path("o")
                                                     << "--class" << "hand");
          QVERIFY2(r.exitCode != 0, qPrintable(what));
          QVERIFY2(r.errLines().size() == 1 && r.err.startsWith("error: "), qPrintable(what + ": " + r.err));
          QVERIFY2(!QFileInfo::exists(missing), qPrintable(what));
          QVERIFY2(!QFileInfo::exists(path("o")), qPrintable(what));
        }
      }
      ++checked;
    }
    // project x8, demo create, plugins, screenshot; evolve x6 and label x5 with the real plugins;
    // mesh x8 with the mesh plugin, locate x7 with the localization plugin.
    const bool evolution = QFileInfo::exists(QStringLiteral(HANDEYE_PLUGIN_OUTPUT_DIR "/libevolution.so"));
    const bool meshPlugin = QFileInfo::exists(QStringLiteral(HANDEYE_PLUGIN_OUTPUT_DIR "/libmesh.so"));
    const bool locPlugin = QFileInfo::exists(QStringLiteral(HANDEYE_PLUGIN_OUTPUT_DIR "/liblocalization.so"));
    QCOMPARE(checked, (evolution ? 22 : 11) + (meshPlugin ? 8 : 0) + (locPlugin ? 7 : 0));
  }

  void unknownCommandAndUsage() {
    Run r = runHandeye({"frobnicate"});
    EXPECT_ONE_LINE_ERROR(r, "frobnicate", "unknown command");
    Run s = runHandeye({"project", "explode"});
    EXPECT_ONE_LINE_ERROR(s, "explode", "no subcommand");
    Run a = runHandeye({"project", "info"});
    EXPECT_ONE_LINE_ERROR(a, "project info", "expected 1");
    QCOMPARE(a.exitCode, 2);
    Run o = runHandeye({"project", "info", "--bogus", "x.handeye"});
    EXPECT_ONE_LINE_ERROR(o, "bogus", "unknown option");
  }

  void createInfoImportExportRoundTrip() {
    const QString file = path("round.handeye");
    Run c = runHandeye({"project", "create", file, "--json"});
    QVERIFY2(c.exitCode == 0, qPrintable(c.err));
    QCOMPARE(c.json().value("schema").toInt(), handeye::project::Project::kSchemaVersion);
    QVERIFY(QFileInfo::exists(file));

    const QString images = path("round-images");
    writeImages(images, 4);
    Run imp = runHandeye({"project", "import-images", file, images, "--role", "validation"});
    QVERIFY2(imp.exitCode == 0, qPrintable(imp.err));
    QCOMPARE(imp.out.split('\n').filter(QRegularExpression("^imported img_\\d{3}$")).size(), 4);
    QVERIFY(imp.out.contains("imported img_002"));

    const QString masks = path("round-masks");
    QDir().mkpath(masks);
    for (int i = 0; i < 4; ++i)
      QVERIFY(cv::imwrite(QStringLiteral("%1/img_%2.png").arg(masks).arg(i, 3, 10, QChar('0')).toStdString(),
                          makeMask(i)));
    Run im = runHandeye({"project", "import-masks", file, masks, "--class", "hand", "--json"});
    QVERIFY2(im.exitCode == 0, qPrintable(im.err + im.out));
    QVERIFY2(im.json().value("ok").toBool(), qPrintable(im.out));

    Run info = runHandeye({"project", "info", file, "--json"});
    QVERIFY2(info.exitCode == 0, qPrintable(info.err));
    const QJsonObject j = info.json();
    QCOMPARE(j.value("images").toInt(), 4);
    QCOMPARE(j.value("roles").toObject().value("validation").toInt(), 4);
    const QJsonArray classes = j.value("classes").toArray();
    QCOMPARE(classes.size(), 1);
    QCOMPARE(classes[0].toObject().value("name").toString(), QString("hand"));
    QCOMPARE(classes[0].toObject().value("masks").toInt(), 4);
    Run infoText = runHandeye({"project", "info", file});
    QVERIFY(infoText.out.contains("hand (4"));

    const QString out = path("round-export");
    const QString coco = path("round-coco.json");
    Run ex = runHandeye({"project", "export-masks", file, out, "--class", "hand", "--coco", coco, "--json"});
    QVERIFY2(ex.exitCode == 0, qPrintable(ex.err));
    for (int i = 0; i < 4; ++i) {
      const QString name = QStringLiteral("img_%1").arg(i, 3, 10, QChar('0'));
      QStringList found = QDir(out).entryList({name + "*.png"}, QDir::Files, QDir::Name);
      if (found.isEmpty()) found = QDir(out + "/hand").entryList({name + "*.png"}, QDir::Files, QDir::Name);
      QVERIFY2(!found.isEmpty(), qPrintable(name));
      const QString exported = QFileInfo::exists(out + "/" + found[0]) ? out + "/" + found[0] : out + "/hand/" + found[0];
      const cv::Mat back = cv::imread(exported.toStdString(), cv::IMREAD_GRAYSCALE);
      QVERIFY(!back.empty());
      QCOMPARE(cv::countNonZero(back != makeMask(i)), 0);
    }
    const QJsonObject cocoJson = QJsonDocument::fromJson(fileBytes(coco)).object();
    QCOMPARE(cocoJson.value("images").toArray().size(), 4);
    QCOMPARE(cocoJson.value("annotations").toArray().size(), 4);
    QCOMPARE(ex.json().value("coco_objects").toInt(), 4);
    for (const QJsonValue& a : cocoJson.value("annotations").toArray())
      QCOMPARE(a.toObject().value("iscrowd").toInt(-1), 0);  // objects readers train on
  }

  void demoCreate() {
    const QString file = path("demo.handeye");
    Run d = runHandeye({"demo", "create", file, "--seed", "3", "--json"});
    QVERIFY2(d.exitCode == 0, qPrintable(d.err));
    const QJsonObject j = d.json();
    QVERIFY(j.value("images").toInt() > 0);
    QVERIFY(j.value("classes").toArray().contains(QJsonValue("icub-fingertips")));
    // project info counts what every plugin's tables hold: the demo's localization dataset
    // (no model yet) and its mesh recordings (no mesh yet).
    Run info = runHandeye({"project", "info", file, "--json"});
    QVERIFY2(info.exitCode == 0, qPrintable(info.err));
    const QJsonArray datasets = info.json().value("localization").toArray();
    QCOMPARE(datasets.size(), 1);
    QCOMPARE(datasets[0].toObject().value("models").toInt(-1), 0);
    const QJsonArray recordings = info.json().value("recordings").toArray();
    QVERIFY(!recordings.isEmpty());
    QVERIFY(recordings[0].toObject().value("views").toInt() > 0);
    QCOMPARE(info.json().value("meshes").toInt(-1), 0);
    Run infoText = runHandeye({"project", "info", file});
    QVERIFY2(infoText.out.contains(QStringLiteral("mesh       %1 recordings").arg(recordings.size())), qPrintable(infoText.out));
    const QByteArray before = fileBytes(file);
    Run again = runHandeye({"demo", "create", file});
    EXPECT_ONE_LINE_ERROR(again, "demo.handeye", "exist");
    QCOMPARE(fileBytes(file), before);
    Run badSeed = runHandeye({"demo", "create", path("demo2.handeye"), "--seed", "minus"});
    EXPECT_ONE_LINE_ERROR(badSeed, "minus", "seed");
    QVERIFY(!QFileInfo::exists(path("demo2.handeye")));
  }

  void missingProjectFile() {
    const QString file = path("nope.handeye");
    Run r = runHandeye({"project", "info", file});
    EXPECT_ONE_LINE_ERROR(r, "nope.handeye", "not");
    QVERIFY(!QFileInfo::exists(file));
    Run j = runHandeye({"project", "info", file, "--json"});
    QCOMPARE(j.json().value("ok").toBool(true), false);
    QVERIFY(j.json().value("error").toString().contains("nope.handeye"));
  }

  void fileThatIsNotSqlite() {
    const QString file = path("text.handeye");
    QVERIFY(writeBytes(file, "this is a text file, not a database\n"));
    const QByteArray before = fileBytes(file);
    Run r = runHandeye({"project", "info", file});
    EXPECT_ONE_LINE_ERROR(r, "text.handeye", "not a handeye project");
    Run i = runHandeye({"project", "import-images", file, path("round-images")});
    EXPECT_ONE_LINE_ERROR(i, "text.handeye", "not a handeye project");
    QCOMPARE(fileBytes(file), before);
  }

  void truncatedProject() {
    const QString file = makeProject("trunc.handeye", 6);
    QByteArray bytes = fileBytes(file);
    QVERIFY(bytes.size() > 8192);
    bytes.truncate(bytes.size() / 2 + 100);
    QVERIFY(writeBytes(file, bytes));
    Run r = runHandeye({"project", "info", file});
    EXPECT_ONE_LINE_ERROR(r, "trunc.handeye", "is corrupt: database disk image is malformed");
    QCOMPARE(fileBytes(file), bytes);
    const QString images = path("trunc-new-images");
    writeImages(images, 2);
    Run i = runHandeye({"project", "import-images", file, images});
    EXPECT_ONE_LINE_ERROR(i, "trunc.handeye", "is corrupt: database disk image is malformed");
    QCOMPARE(fileBytes(file), bytes);
    QVERIFY(!QFileInfo::exists(file + "-wal"));
  }

  void corruptProject() {
    const QString file = makeProject("corrupt.handeye", 6);
    QByteArray bytes = fileBytes(file);
    // Scribble over the second half (page contents) but keep the header intact.
    for (qsizetype k = bytes.size() / 2; k < bytes.size(); k += 7) bytes[k] = char(0xA5);
    QVERIFY(writeBytes(file, bytes));
    Run r = runHandeye({"project", "info", file});
    EXPECT_ONE_LINE_ERROR(r, "corrupt.handeye", "is corrupt");
    QCOMPARE(fileBytes(file), bytes);
    // A writing command is refused too and writes nothing.
    const QString images = path("corrupt-new-images");
    writeImages(images, 2);
    Run i = runHandeye({"project", "import-images", file, images});
    EXPECT_ONE_LINE_ERROR(i, "corrupt.handeye", "is corrupt");
    QCOMPARE(fileBytes(file), bytes);
    QVERIFY(!QFileInfo::exists(file + "-wal"));
  }

  void projectFromNewerSchema() {
    const QString file = makeProject("future.handeye", 1);
    sqlite3* db = nullptr;
    QCOMPARE(sqlite3_open(file.toUtf8().constData(), &db), SQLITE_OK);
    QCOMPARE(sqlite3_exec(db, "PRAGMA user_version=99", nullptr, nullptr, nullptr), SQLITE_OK);
    sqlite3_close(db);
    const QByteArray before = fileBytes(file);
    Run r = runHandeye({"project", "info", file});
    EXPECT_ONE_LINE_ERROR(r, "future.handeye", "99");
    Run i = runHandeye({"project", "import-images", file, path("round-images")});
    EXPECT_ONE_LINE_ERROR(i, "future.handeye", "99");
    QCOMPARE(fileBytes(file), before);
  }

  void readOnlyLocation() {
    // Under a regular file: no process, root or not, can create this.
    const QString blocker = path("iamafile");
    QVERIFY(writeBytes(blocker, "x"));
    Run r = runHandeye({"project", "create", blocker + "/sub/p.handeye"});
    EXPECT_ONE_LINE_ERROR(r, "p.handeye", "cannot create project");
    QVERIFY2(r.err.contains("/sub' does not exist"), qPrintable(r.err));
    QCOMPARE(fileBytes(blocker), QByteArray("x"));
    if (::geteuid() != 0) {
      const QString locked = path("locked");
      QVERIFY(QDir().mkpath(locked));
      QVERIFY(QFile::setPermissions(locked, QFileDevice::ReadOwner | QFileDevice::ExeOwner));
      Run p = runHandeye({"project", "create", locked + "/p.handeye"});
      EXPECT_ONE_LINE_ERROR(p, "p.handeye", "is not writable");
      QVERIFY(!QFileInfo::exists(locked + "/p.handeye"));
      QFile::setPermissions(locked, QFileDevice::ReadOwner | QFileDevice::WriteOwner | QFileDevice::ExeOwner);
    }
  }

  void createRefusesExistingFile() {
    const QString file = makeProject("exists.handeye", 1);
    const QByteArray before = fileBytes(file);
    Run r = runHandeye({"project", "create", file});
    EXPECT_ONE_LINE_ERROR(r, "exists.handeye", "exist");
    QCOMPARE(fileBytes(file), before);
  }

  void imageThatDoesNotDecode() {
    const QString file = makeProject("undecodable.handeye", 2);
    const QString dir = path("bad-images");
    writeImages(dir, 2);
    QVERIFY(writeBytes(dir + "/broken.png", "\x89PNG\r\n\x1a\n this is not really a png"));
    const QByteArray before = fileBytes(file);
    Run r = runHandeye({"project", "import-images", file, dir});
    EXPECT_ONE_LINE_ERROR(r, "broken.png", "does not decode");
    QVERIFY2(!r.err.contains("libpng"), qPrintable(r.err));
    QCOMPARE(fileBytes(file), before);
  }

  void maskOfDifferentSize() {
    const QString file = makeProject("masksize.handeye", 2);
    const QString dir = path("masksize-masks");
    QDir().mkpath(dir);
    QVERIFY(cv::imwrite((dir + "/img_000.png").toStdString(), makeMask(0)));
    QVERIFY(cv::imwrite((dir + "/img_001.png").toStdString(), cv::Mat(10, 20, CV_8UC1, cv::Scalar(255))));
    const QByteArray before = fileBytes(file);
    Run r = runHandeye({"project", "import-masks", file, dir, "--class", "hand"});
    EXPECT_ONE_LINE_ERROR(r, "img_001", "20x10");
    QCOMPARE(fileBytes(file), before);
  }

  // An ilastik-style label image (1 and 2, no zeros): refused, nothing written, until
  // --values names the class's label; a --values that does not parse is a usage error.
  void labelImageMasks() {
    const QString file = makeProject("labelimage.handeye", 1);
    const QString dir = path("labelimage-masks");
    QDir().mkpath(dir);
    cv::Mat labels(48, 64, CV_8UC1, cv::Scalar(1));
    labels(cv::Rect(0, 0, 24, 48)).setTo(2);
    QVERIFY(cv::imwrite((dir + "/img_000.png").toStdString(), labels));
    const QByteArray before = fileBytes(file);
    Run r = runHandeye({"project", "import-masks", file, dir, "--class", "hand"});
    EXPECT_ONE_LINE_ERROR(r, "img_000.png' holds several labels: 1 (1920 px), 2 (1152 px)", "'any'");
    QCOMPARE(fileBytes(file), before);
    Run bad = runHandeye({"project", "import-masks", file, dir, "--values", "#12"});
    QCOMPARE(bad.exitCode, 2);
    QVERIFY2(bad.err.contains("--values: label '#12' is not a colour #rrggbb"), qPrintable(bad.err));
    Run ok = runHandeye({"project", "import-masks", file, dir, "--class", "hand", "--values", "2"});
    QVERIFY2(ok.exitCode == 0, qPrintable(ok.err));
    auto p = handeye::project::Project::open(file.toStdString(), true);
    QVERIFY(p);
    auto image = (*p)->imageByName("img_000");
    auto hand = (*p)->classByName("hand");
    QVERIFY(image && image->has_value() && hand && hand->has_value());
    auto stored = (*p)->loadMask((*image)->id, (*hand)->id);
    QVERIFY(stored && stored->has_value());
    QCOMPARE(cv::countNonZero(**stored), 24 * 48);
    QCOMPARE(cv::countNonZero((**stored)(cv::Rect(0, 0, 24, 48))), 24 * 48);
  }

  void emptyFolder() {
    const QString file = makeProject("emptyfolder.handeye", 1);
    const QString dir = path("nothing-here");
    QVERIFY(QDir().mkpath(dir));
    const QByteArray before = fileBytes(file);
    Run r = runHandeye({"project", "import-images", file, dir});
    EXPECT_ONE_LINE_ERROR(r, "nothing-here", "has no images (png, jpg, jpeg, bmp, tif, tiff, webp, pgm, ppm, pnm)");
    QCOMPARE(fileBytes(file), before);
    Run missing = runHandeye({"project", "import-images", file, path("no-such-folder")});
    EXPECT_ONE_LINE_ERROR(missing, "no-such-folder", "folder '" + path("no-such-folder") + "' does not exist");
    QCOMPARE(fileBytes(file), before);
  }

  void badRole() {
    const QString file = makeProject("badrole.handeye", 0);
    const QByteArray before = fileBytes(file);
    Run r = runHandeye({"project", "import-images", file, path("round-images"), "--role", "testing"});
    EXPECT_ONE_LINE_ERROR(r, "testing", "role");
    QCOMPARE(fileBytes(file), before);
  }

  void labelmeHugeWidthAndEmptyLabel() {
    const QString file = makeProject("labelme.handeye", 1);  // img_000, 64x48
    const QString dir = path("labelme-json");
    QVERIFY(QDir().mkpath(dir));
    const QString json = dir + "/img_000.json";
    auto write = [&](const QByteArray& width, const QByteArray& label) {
      return writeBytes(json, "{\"imagePath\": \"img_000.png\", \"imageWidth\": " + width +
                                  ", \"imageHeight\": 48, \"shapes\": [{\"label\": \"" + label +
                                  "\", \"shape_type\": \"polygon\", \"points\": [[1, 1], [9, 1], [9, 9]]}]}");
    };
    const QByteArray before = fileBytes(file);
    QVERIFY(write("1e12", "hand"));
    Run huge = runHandeye({"project", "import-labelme", file, json});
    EXPECT_ONE_LINE_ERROR(huge, "img_000.json", "imageWidth 1000000000000.0 is not a pixel count (1 to 1048576)");
    QVERIFY2(!huge.err.contains("-2147483648"), qPrintable(huge.err));
    QCOMPARE(fileBytes(file), before);
    QVERIFY(write("64", ""));
    Run empty = runHandeye({"project", "import-labelme", file, json});
    EXPECT_ONE_LINE_ERROR(empty, "img_000.json", "polygon 1 has an empty label");
    QCOMPARE(fileBytes(file), before);
    Run emptyDir = runHandeye({"project", "import-labelme", file, dir});
    EXPECT_ONE_LINE_ERROR(emptyDir, "img_000.json", "polygon 1 has an empty label");
    QCOMPARE(fileBytes(file), before);
    // The same file with a label imports: the checks refused only what was wrong.
    QVERIFY(write("64", "hand"));
    Run good = runHandeye({"project", "import-labelme", file, json, "--json"});
    QVERIFY2(good.exitCode == 0, qPrintable(good.err));
    QCOMPARE(good.json().value("imported").toInt(), 1);
  }

  void exportMasksFailureLeavesNothing() {
    const QString file = makeProject("exportfail.handeye", 3);
    const QString masks = path("exportfail-masks");
    QDir().mkpath(masks);
    for (int i = 0; i < 3; ++i)
      QVERIFY(cv::imwrite(QStringLiteral("%1/img_%2.png").arg(masks).arg(i, 3, 10, QChar('0')).toStdString(),
                          makeMask(i)));
    Run im = runHandeye({"project", "import-masks", file, masks, "--class", "hand"});
    QVERIFY2(im.exitCode == 0, qPrintable(im.err));
    const QString parent = path("exportfail-out");
    QVERIFY(QDir().mkpath(parent));
    const QString out = parent + "/masks";
    const QByteArray before = fileBytes(file);
    Run r = runHandeye({"project", "export-masks", file, out, "--coco", "/no/such/dir/c.json", "--images"});
    EXPECT_ONE_LINE_ERROR(r, "/no/such/dir/c.json", "folder '/no/such/dir' does not exist");
    QVERIFY(!QFileInfo::exists(out));
    QCOMPARE(QDir(parent).entryList(QDir::AllEntries | QDir::Hidden | QDir::NoDotAndDotDot), QStringList());
    QCOMPARE(fileBytes(file), before);
    // A class that does not exist fails after the checks: nothing is left either, not even the
    // parent folders the export would have created.
    Run c = runHandeye({"project", "export-masks", file, parent + "/a/b/masks", "--class", "foot"});
    EXPECT_ONE_LINE_ERROR(c, "foot", "class 'foot' does not exist");
    QCOMPARE(QDir(parent).entryList(QDir::AllEntries | QDir::Hidden | QDir::NoDotAndDotDot), QStringList());
    // A file where DIR should be is refused before anything is written.
    QVERIFY(writeBytes(parent + "/afile", "x"));
    Run f = runHandeye({"project", "export-masks", file, parent + "/afile", "--coco", parent + "/c.json"});
    EXPECT_ONE_LINE_ERROR(f, "afile", "a file is in the way");
    QCOMPARE(QDir(parent).entryList(QDir::AllEntries | QDir::Hidden | QDir::NoDotAndDotDot), QStringList({"afile"}));
    // The COCO file may go into DIR itself; then everything appears together.
    Run ok = runHandeye({"project", "export-masks", file, out, "--coco", out + "/coco.json"});
    QVERIFY2(ok.exitCode == 0, qPrintable(ok.err));
    QCOMPARE(QDir(out + "/hand").entryList({"*.png"}, QDir::Files).size(), 3);
    QCOMPARE(QJsonDocument::fromJson(fileBytes(out + "/coco.json")).object().value("annotations").toArray().size(), 3);
    QCOMPARE(QDir(parent).entryList(QDir::AllEntries | QDir::Hidden | QDir::NoDotAndDotDot),
             QStringList({"afile", "masks"}));
    // Into an existing DIR: merged, files of the same name replaced.
    Run again = runHandeye({"project", "export-masks", file, out});
    QVERIFY2(again.exitCode == 0, qPrintable(again.err));
    QCOMPARE(QDir(out + "/hand").entryList({"*.png"}, QDir::Files).size(), 3);
    QVERIFY(QFileInfo::exists(out + "/coco.json"));
  }

  void imageWithSamePixelsIsReportedApart() {
    const QString file = makeProject("samepixels.handeye", 2);  // img_000, img_001
    const QString dir = path("samepixels-images");
    QDir().mkpath(dir);
    QVERIFY(cv::imwrite((dir + "/copy_of_0.png").toStdString(), makeImage(0)));
    QVERIFY(cv::imwrite((dir + "/fresh.png").toStdString(), makeImage(7)));
    Run r = runHandeye({"project", "import-images", file, dir});
    QVERIFY2(r.exitCode == 0, qPrintable(r.err));
    QVERIFY2(r.out.contains("copy_of_0: same pixels as img_000, not imported\n"), qPrintable(r.out));
    QVERIFY2(!r.out.contains("imported copy_of_0"), qPrintable(r.out));
    QVERIFY(r.out.contains("imported fresh\n"));
    QVERIFY2(r.out.contains("1 image(s) imported into " + file + " as train; 1 not imported (same pixels as an existing image)"),
             qPrintable(r.out));
    // Every name reported as imported exists; the copy's name does not.
    Run info = runHandeye({"project", "info", file, "--json"});
    QCOMPARE(info.json().value("images").toInt(), 3);
    auto opened = handeye::project::Project::open(file.toStdString(), true);
    QVERIFY(opened.ok());
    QVERIFY(opened.value()->imageByName("fresh").value().has_value());
    QVERIFY(!opened.value()->imageByName("copy_of_0").value().has_value());
    Run j = runHandeye({"project", "import-images", file, dir, "--json"});
    QVERIFY2(j.exitCode == 0, qPrintable(j.err));
    const QJsonArray same = j.json().value("samePixels").toArray();
    QCOMPARE(same.size(), 1);
    QCOMPARE(same[0].toObject().value("name").toString(), QString("copy_of_0"));
    QCOMPARE(same[0].toObject().value("samePixelsAs").toString(), QString("img_000"));
    QCOMPARE(j.json().value("imported").toInt(), 1);  // fresh again: same name, same pixels
  }

  void guiWithoutDisplay() {
    QProcess p;
    QProcessEnvironment env = handeye::test::childEnvironment();
    env.remove("QT_QPA_PLATFORM");
    env.remove("DISPLAY");
    env.remove("WAYLAND_DISPLAY");
    p.setProcessEnvironment(env);
    p.start(HANDEYE_BIN, {});
    QVERIFY(p.waitForFinished(30000));
    QCOMPARE(p.exitStatus(), QProcess::NormalExit);
    QCOMPARE(p.exitCode(), 1);
    const QString err = QString::fromUtf8(p.readAllStandardError());
    QCOMPARE(err.count('\n'), 1);
    QVERIFY2(err.startsWith("error: no display"), qPrintable(err));
  }

  void pluginDirectoryThatDoesNotExist() {
    const QString dir = path("no-plugins-here");
    Run r = runHandeye({"--plugin-dir", dir, "plugins"});
    EXPECT_ONE_LINE_ERROR(r, "no-plugins-here", "does not exist");
    QCOMPARE(r.exitCode, 2);
    Run c = runHandeye({"--plugin-dir", dir, "project", "info", path("x.handeye")});
    EXPECT_ONE_LINE_ERROR(c, "no-plugins-here", "does not exist");
  }
};

QTEST_GUILESS_MAIN(CliTest)
#include "test_cli.moc"
