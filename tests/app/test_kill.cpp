// Crash safety of import-images: SIGKILL the importer after ~30 reported images; the reopened
// project passes integrity_check and holds every image that was reported as imported.
#include "testutil.h"

#include <handeye/project/project.h>

#include <QDir>
#include <QElapsedTimer>
#include <QTest>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <csignal>
#include <sys/types.h>

class KillTest : public QObject {
  Q_OBJECT
 private slots:
  void sigkillDuringImportKeepsReportedImages() {
    QTemporaryDir tmp;
    QVERIFY(tmp.isValid());
    const QString dir = tmp.filePath("images");
    QVERIFY(QDir().mkpath(dir));
    constexpr int kImages = 150;
    for (int i = 0; i < kImages; ++i) {
      cv::Mat image(120, 160, CV_8UC3);
      cv::RNG rng(7 + i);
      rng.fill(image, cv::RNG::UNIFORM, 0, 256);
      QVERIFY(cv::imwrite(QStringLiteral("%1/k_%2.png").arg(dir).arg(i, 3, 10, QChar('0')).toStdString(), image));
    }
    const QString file = tmp.filePath("kill.handeye");
    {
      auto created = handeye::project::Project::create(file.toStdString());
      QVERIFY2(created.ok(), created.message().c_str());
    }

    QProcess p;
    p.setProcessEnvironment(handeye::test::childEnvironment());
    p.setProcessChannelMode(QProcess::SeparateChannels);
    p.start(QStringLiteral(HANDEYE_BIN), {"project", "import-images", file, dir});
    QVERIFY(p.waitForStarted(10000));
    QStringList reported;
    QByteArray pending;
    QElapsedTimer timer;
    timer.start();
    bool killed = false;
    while (timer.elapsed() < 60000) {
      if (!p.waitForReadyRead(200) && p.state() == QProcess::NotRunning) break;
      pending += p.readAllStandardOutput();
      qsizetype nl;
      while ((nl = pending.indexOf('\n')) >= 0) {
        const QString line = QString::fromUtf8(pending.left(nl));
        pending.remove(0, nl + 1);
        if (line.startsWith("imported ")) reported << line.mid(9).section(' ', 0, 0);
      }
      if (reported.size() >= 30) {
        ::kill(pid_t(p.processId()), SIGKILL);
        killed = true;
        break;
      }
    }
    p.waitForFinished(10000);
    QVERIFY2(killed, qPrintable(QStringLiteral("only %1 images reported before the importer ended: %2")
                                    .arg(reported.size())
                                    .arg(QString::fromUtf8(p.readAllStandardError()))));
    QCOMPARE(p.exitStatus(), QProcess::CrashExit);

    auto opened = handeye::project::Project::open(file.toStdString());
    QVERIFY2(opened.ok(), opened.message().c_str());
    auto check = opened.value()->integrityCheck();
    QVERIFY2(check.ok(), check.message().c_str());
    QCOMPARE(QString::fromStdString(check.value()), QString("ok"));
    for (const QString& name : reported) {
      auto found = opened.value()->imageByName(name.toStdString());
      QVERIFY2(found.ok(), found.message().c_str());
      QVERIFY2(found.value().has_value(), qPrintable(name + " was reported imported but is missing"));
    }
    auto all = opened.value()->images();
    QVERIFY(all.ok());
    QVERIFY(all.value().size() >= size_t(reported.size()));
    QVERIFY(all.value().size() < size_t(kImages));  // it really was interrupted
  }
};

QTEST_GUILESS_MAIN(KillTest)
#include "test_kill.moc"
