// End-to-end tests of `handeye project backup` and of the WAL checkpoint when a command closes a
// project: the real binary on temporary projects, while this process writes to the same file.
#include "testutil.h"

#include <handeye/project/project.h>

#include <QDir>
#include <QFileInfo>
#include <QTest>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <thread>

using handeye::project::Project;
using handeye::test::fileBytes;
using handeye::test::Run;
using handeye::test::runHandeye;
using handeye::test::writeBytes;

namespace {

cv::Mat makeImage(int index, int w = 96, int h = 72) {
  cv::Mat image(h, w, CV_8UC3);
  cv::RNG rng(5000 + index);
  rng.fill(image, cv::RNG::UNIFORM, 0, 256);
  return image;
}

QString imageName(int i) { return QStringLiteral("img_%1").arg(i); }

/// Asserts a failed run: exit 1, exactly one stderr line starting "error:", naming `needle` and
/// the words of its problem.
#define EXPECT_ONE_LINE_ERROR(run, needle, problem)                                  \
  do {                                                                               \
    QVERIFY2(!(run).crashed, qPrintable((run).err));                                 \
    QCOMPARE((run).exitCode, 1);                                                     \
    QCOMPARE((run).errLines().size(), 1);                                            \
    QVERIFY2((run).err.startsWith("error: "), qPrintable((run).err));                \
    QVERIFY2((run).err.contains(needle), qPrintable((run).err));                     \
    QVERIFY2((run).err.contains(problem), qPrintable((run).err));                    \
  } while (0)

QStringList entries(const QString& dir) {
  return QDir(dir).entryList(QDir::AllEntries | QDir::Hidden | QDir::NoDotAndDotDot, QDir::Name);
}

}  // namespace

class BackupTest : public QObject {
  Q_OBJECT
  QTemporaryDir m_tmp;
  QString path(const QString& name) const { return m_tmp.filePath(name); }

  /// A new project with `count` images img_0 .. img_{count-1}.
  QString makeProject(const QString& name, int count) {
    const QString file = path(name);
    auto p = Project::create(file.toStdString());
    if (!p) {
      qWarning("%s", p.message().c_str());
      return {};
    }
    for (int i = 0; i < count; ++i)
      if (!(*p)->addImage(imageName(i).toStdString(), makeImage(i))) return {};
    return file;
  }

  /// Checks that `copy` is a complete single file holding img_0 .. img_{n-1}, n >= atLeast,
  /// with their pixels; returns n (-1 on a failed check).
  int checkCopy(const QString& copy, int atLeast) {
    if (QFileInfo::exists(copy + "-wal")) return -1;
    auto p = Project::open(copy.toStdString(), true);
    if (!p) {
      qWarning("%s", p.message().c_str());
      return -1;
    }
    auto check = (*p)->integrityCheck();
    if (!check || *check != "ok") return -1;
    auto images = (*p)->images();
    if (!images || int(images->size()) < atLeast) return -1;
    for (std::size_t i = 0; i < images->size(); ++i) {
      if ((*images)[i].name != imageName(int(i)).toStdString()) return -1;
      auto pixels = (*p)->loadImage((*images)[i].id);
      if (!pixels || cv::norm(*pixels, makeImage(int(i)), cv::NORM_INF) != 0.0) return -1;
    }
    return int(images->size());
  }

 private slots:
  void initTestCase() { QVERIFY(m_tmp.isValid()); }

  void backupWhileAnotherWriterCommits() {
    const QString file = makeProject("busy.handeye", 2);
    QVERIFY(!file.isEmpty());
    std::atomic<int> committed{2};
    std::atomic<bool> stop{false};
    std::thread writer([&] {
      auto w = Project::open(file.toStdString());
      if (!w) return;
      for (int i = 2; !stop && i < 20000; ++i) {
        if (!(*w)->addImage(imageName(i).toStdString(), makeImage(i))) return;
        ++committed;
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    });
    while (committed < 5) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    const int atStart = committed;
    int previous = 0;
    for (int k = 0; k < 3; ++k) {
      const int before = committed;
      const QString out = path(QStringLiteral("busy-copy%1.handeye").arg(k));
      Run r = runHandeye({"project", "backup", file, out, "--json"});
      QVERIFY2(r.exitCode == 0 && !r.crashed, qPrintable(r.err));
      QCOMPARE(r.json().value("ok").toBool(), true);
      QCOMPARE(r.json().value("backup").toString(), QFileInfo(out).absoluteFilePath());
      QCOMPARE(qint64(r.json().value("bytes").toDouble()), QFileInfo(out).size());
      const int n = checkCopy(out, before);
      QVERIFY2(n >= before, qPrintable(QStringLiteral("copy %1 holds %2 of %3 committed images")
                                           .arg(k).arg(n).arg(before)));
      QVERIFY(n >= previous);
      previous = n;
    }
    const int atEnd = committed;
    stop = true;
    writer.join();
    // The writer committed while the backups ran (else this would not test concurrency).
    QVERIFY2(atEnd > atStart, qPrintable(QStringLiteral("%1 -> %2").arg(atStart).arg(atEnd)));
  }

  void refusesExistingOutputUnlessForced() {
    const QString file = makeProject("small.handeye", 3);
    QVERIFY(!file.isEmpty());
    const QString out = path("small-copy.handeye");
    QVERIFY(writeBytes(out, "not a project"));
    Run r = runHandeye({"project", "backup", file, out});
    EXPECT_ONE_LINE_ERROR(r, "small-copy.handeye", "already exists (--force replaces it)");
    QCOMPARE(fileBytes(out), QByteArray("not a project"));
    Run f = runHandeye({"project", "backup", file, out, "--force"});
    QVERIFY2(f.exitCode == 0, qPrintable(f.err));
    QVERIFY2(f.out.startsWith("backed up "), qPrintable(f.out));
    QCOMPARE(checkCopy(out, 3), 3);
  }

  void badOutputLeavesNothing() {
    const QString file = makeProject("src.handeye", 2);
    QVERIFY(!file.isEmpty());
    QVERIFY(QDir().mkpath(path("outdir")));
    QVERIFY(writeBytes(path("outdir/plain"), "x"));
    const QStringList before = entries(path("outdir"));

    Run missing = runHandeye({"project", "backup", file, path("outdir/none/c.handeye")});
    EXPECT_ONE_LINE_ERROR(missing, "outdir/none", "does not exist");
    Run underFile = runHandeye({"project", "backup", file, path("outdir/plain/c.handeye")});
    EXPECT_ONE_LINE_ERROR(underFile, "outdir/plain", "is not a folder");
    Run folder = runHandeye({"project", "backup", file, path("outdir")});
    EXPECT_ONE_LINE_ERROR(folder, "outdir", "it is a folder");
    Run itself = runHandeye({"project", "backup", file, file, "--force"});
    EXPECT_ONE_LINE_ERROR(itself, "src.handeye", "it is the project itself");
    Run noProject = runHandeye({"project", "backup", path("nope.handeye"), path("outdir/c.handeye")});
    EXPECT_ONE_LINE_ERROR(noProject, "nope.handeye", "does not exist");
    QCOMPARE(entries(path("outdir")), before);

    if (::geteuid() != 0) {  // root writes into read-only folders
      QVERIFY(QDir().mkpath(path("ro")));
      QFile::setPermissions(path("ro"), QFileDevice::ReadOwner | QFileDevice::ExeOwner);
      Run ro = runHandeye({"project", "backup", file, path("ro/c.handeye")});
      QFile::setPermissions(path("ro"), QFileDevice::ReadOwner | QFileDevice::WriteOwner | QFileDevice::ExeOwner);
      EXPECT_ONE_LINE_ERROR(ro, "ro", "is not writable");
      QVERIFY(entries(path("ro")).isEmpty());
    }
  }

  void commandCheckpointsTheWalWhenItCloses() {
    const QString file = makeProject("wal.handeye", 0);
    QVERIFY(!file.isEmpty());
    // This process keeps the project open for reading, as the GUI would; without the checkpoint
    // on close the command's commits would stay in the -wal.
    auto reader = Project::open(file.toStdString(), true);
    QVERIFY(reader.ok());
    const QString dir = path("wal-images");
    QVERIFY(QDir().mkpath(dir));
    for (int i = 0; i < 10; ++i)
      QVERIFY(cv::imwrite(QStringLiteral("%1/%2.png").arg(dir, imageName(i)).toStdString(), makeImage(i)));
    Run r = runHandeye({"project", "import-images", file, dir});
    QVERIFY2(r.exitCode == 0, qPrintable(r.err));
    QCOMPARE(QFileInfo(file + "-wal").exists() ? QFileInfo(file + "-wal").size() : 0, qint64(0));
    // Copying only the .handeye gives the latest commits.
    QVERIFY(QDir().mkpath(path("wal-elsewhere")));
    QVERIFY(QFile::copy(file, path("wal-elsewhere/wal.handeye")));
    QCOMPARE(checkCopy(path("wal-elsewhere/wal.handeye"), 10), 10);
  }

  void helpNamesTheCommand() {
    Run r = runHandeye({"project", "backup", "--help"});
    QCOMPARE(r.exitCode, 0);
    QVERIFY2(r.out.contains("project backup PROJECT OUT [--force]"), qPrintable(r.out));
    Run top = runHandeye({"--help"});
    QVERIFY2(top.out.contains("backup"), qPrintable(top.out));
  }
};

QTEST_GUILESS_MAIN(BackupTest)
#include "test_backup.moc"
