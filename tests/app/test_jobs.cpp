// Job and JobRunner: progress reaches the owning thread, cancellation, failures, waitForAll.
#include <handeye/api/command.h>
#include <handeye/api/hostcontext.h>

#include <QSignalSpy>
#include <QTest>

#include <atomic>
#include <stdexcept>
#include <thread>

using handeye::api::Job;
using handeye::api::JobRunner;

class JobsTest : public QObject {
  Q_OBJECT
 private slots:
  void progressAndSuccess() {
    JobRunner runner;
    QSignalSpy started(&runner, &JobRunner::jobStarted);
    QSignalSpy finishedRunner(&runner, &JobRunner::jobFinished);
    std::atomic<bool> go{false};
    Job* job = runner.start("sum", [&go](Job& j) {
      while (!go.load()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
      for (int i = 1; i <= 10; ++i) j.setProgress(i, 10);
      return QString();
    });
    QSignalSpy progress(job, &Job::progressChanged);
    QSignalSpy finished(job, &Job::finished);
    qint64 doneAtEnd = -1;
    connect(job, &Job::finished, this, [&doneAtEnd, job] { doneAtEnd = job->done(); });
    go = true;
    QCOMPARE(job->title(), QString("sum"));
    QCOMPARE(started.size(), 1);
    runner.waitForAll();
    QCOMPARE(finishedRunner.size(), 1);
    QCOMPARE(finished.size(), 1);
    QCOMPARE(finished[0][0].toBool(), true);
    QVERIFY(!progress.isEmpty());
    QCOMPARE(progress.last()[0].toLongLong(), 10);
    QCOMPARE(doneAtEnd, 10);
    QVERIFY(runner.running().isEmpty());
  }

  void cancelStopsTheWork() {
    JobRunner runner;
    std::atomic<int> loops{0};
    Job* job = runner.start("forever", [&loops](Job& j) {
      while (!j.isCancelRequested()) {
        ++loops;
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
      return QString();
    });
    QSignalSpy finished(job, &Job::finished);
    QTRY_VERIFY(loops.load() > 0);
    QCOMPARE(runner.running().size(), 1);
    job->requestCancel();
    runner.waitForAll();
    QCOMPARE(finished.size(), 1);
    QCOMPARE(finished[0][0].toBool(), false);
    QCOMPARE(finished[0][1].toString(), QString("job 'forever' was cancelled"));
  }

  void errorsAndExceptionsBecomeMessages() {
    JobRunner runner;
    Job* failing = runner.start("failing", [](Job&) { return QString("image 'a.png' does not decode"); });
    Job* throwing = runner.start("throwing", [](Job&) -> QString { throw std::runtime_error("boom"); });
    QSignalSpy f1(failing, &Job::finished);
    QSignalSpy f2(throwing, &Job::finished);
    runner.waitForAll();
    QCOMPARE(f1.size(), 1);
    QCOMPARE(f1[0][1].toString(), QString("image 'a.png' does not decode"));
    QCOMPARE(f2.size(), 1);
    QCOMPARE(f2[0][0].toBool(), false);
    QCOMPARE(f2[0][1].toString(), QString("job 'throwing' failed: boom"));
  }

  void progressPrinterPlainLines() {
    // A fake clock: each update advances it by 10 ms, so 1000 updates span 10 s.
    QString outText, errText;
    QTextStream out(&outText), err(&errText);
    handeye::api::CommandIO io{out, err, false, false};
    qint64 nowMs = 0;
    {
      handeye::api::ProgressPrinter printer(io, "importing", [&nowMs] { return nowMs; });
      for (int i = 1; i <= 1000; ++i) {
        printer.update(i, 1000);
        nowMs += 10;
      }
    }
    QVERIFY(!errText.contains('\r'));
    // The first state at once (t = 0), one line at t = 5 s (update 501), the end (t = 9.99 s).
    QCOMPARE(errText.split('\n', Qt::SkipEmptyParts),
             QStringList({"importing: 1/1000", "importing: 501/1000", "importing: 1000/1000"}));
    QVERIFY(outText.isEmpty());
  }

  void progressPrinterPlainIntervalIsFiveSeconds() {
    QString outText, errText;
    QTextStream out(&outText), err(&errText);
    handeye::api::CommandIO io{out, err, false, false};
    qint64 nowMs = 0;
    handeye::api::ProgressPrinter printer(io, "run 1", [&nowMs] { return nowMs; });
    QCOMPARE(handeye::api::ProgressPrinter::kPlainIntervalMs, qint64(5000));
    printer.update(100, 80000);       // t = 0: printed
    nowMs = 4999;
    printer.update(200, 80000);       // 4.999 s later: not yet
    nowMs = 5000;
    printer.update(300, 80000);       // 5 s after the last line: printed
    nowMs = 9999;
    printer.update(400, 80000);       // not printed
    // The run stops early (target fitness reached): finish() still prints the last state once.
    printer.finish();
    printer.finish();
    printer.update(500, 80000);       // after finish: ignored
    QCOMPARE(errText.split('\n', Qt::SkipEmptyParts),
             QStringList({"run 1: 100/80000", "run 1: 300/80000", "run 1: 400/80000"}));
  }

  void progressPrinterFinishAfterFinalLinePrintsNothingMore() {
    QString outText, errText;
    QTextStream out(&outText), err(&errText);
    handeye::api::CommandIO io{out, err, false, false};
    qint64 nowMs = 0;
    {
      handeye::api::ProgressPrinter printer(io, "counting", [&nowMs] { return nowMs; });
      printer.update(1, 3);
      nowMs = 10;
      printer.update(3, 3);  // the end is always printed, even 10 ms after the first line
      printer.update(3, 3);
    }
    QCOMPARE(errText, QString("counting: 1/3\ncounting: 3/3\n"));
  }

  void progressPrinterTerminalBar() {
    QString outText, errText;
    QTextStream out(&outText), err(&errText);
    handeye::api::CommandIO io{out, err, false, true};
    handeye::api::ProgressPrinter printer(io, "importing");
    printer.update(5, 10);
    printer.update(10, 10);
    printer.finish();
    QVERIFY(errText.startsWith("\rimporting ["));
    QVERIFY(errText.contains("] 10/10"));
    QVERIFY(errText.contains(QString(30, '#')));
    QVERIFY(errText.endsWith('\n'));
    QCOMPARE(errText.count('\n'), 1);
  }

  void destructorCancelsRunningJobs() {
    std::atomic<bool> sawCancel{false};
    {
      JobRunner runner;
      runner.start("long", [&sawCancel](Job& j) {
        while (!j.isCancelRequested()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
        sawCancel = true;
        return QString();
      });
    }
    QVERIFY(sawCancel.load());
  }
};

QTEST_GUILESS_MAIN(JobsTest)
#include "test_jobs.moc"
