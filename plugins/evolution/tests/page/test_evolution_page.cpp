// Page tests: the real EvolutionPage on temporary demo projects under QT_QPA_PLATFORM=offscreen.
// A short run is started, paused, resumed and stopped with QTest clicks; the chart, the Fig. 2
// grid (ground truth against the stored masks) and the code view are checked, the stored run
// status after each step, the progress of a run of `handeye evolve run` in another process, and
// the messages for projects that cannot be evolved.

#include "evolutionpage.h"
#include "bestpreview.h"
#include "fitnesschart.h"
#include "graphview.h"
#include "resultgrid.h"
#include "runcontroller.h"

#include <handeye/cgp/apply.h>
#include <handeye/cgp/evolution.h>
#include <handeye/cgp/genome.h>
#include <handeye/cgp/objects.h>
#include <handeye/demo/demo.h>
#include <handeye/project/project.h>

#include <QApplication>
#include <QComboBox>
#include <QLabel>
#include <QLineEdit>
#include <QPlainTextEdit>
#include <QProcess>
#include <QPushButton>
#include <QSpinBox>
#include <QTabWidget>
#include <QWheelEvent>
#include <QTableWidget>
#include <QTemporaryDir>
#include <QtTest>

#include <cmath>

#include <opencv2/core.hpp>

using namespace handeye;
using namespace handeye::evolution;

namespace {

/// A minimal real host: a project path, a job runner, a log.
class TestHost : public api::HostContext {
 public:
  TestHost() = default;
  explicit TestHost(const std::string& project) : path(QString::fromStdString(project)) {}
  QString path;
  QStringList lines;
  QStringList statuses;
  api::JobRunner runner;
  QString projectPath() const override { return path; }
  api::JobRunner* jobs() override { return &runner; }
  void log(const QString& line) override { lines << line; }
  void showStatus(const QString& message) override { statuses << message; }
};

std::string storedStatus(const std::string& path, project::Id run) {
  auto p = project::Project::open(path, true);
  if (!p) return "cannot open: " + p.error().message;
  auto r = (*p)->run(run);
  return r ? r->status : r.error().message;
}

constexpr const char* kClass = "icub-fingertips";

}  // namespace

class TestEvolutionPage : public QObject {
  Q_OBJECT

 private:
  QTemporaryDir m_dir;
  std::string m_demo;  // a pristine demo project, copied per test
  int m_copies = 0;

  std::string demoCopy() {
    const QString to = m_dir.filePath(QStringLiteral("copy_%1.handeye").arg(++m_copies));
    if (!QFile::copy(QString::fromStdString(m_demo), to)) return {};
    return to.toStdString();
  }

  /// A shown page watching run `run` of project `path`, and its status line.
  struct Watching {
    TestHost host;
    EvolutionPage page;
    QLabel* status = nullptr;
    Watching(const std::string& path, project::Id run) : host(path), page(&host) {
      page.resize(1280, 800);
      page.show();
      page.watchRun(run);
      status = page.findChild<QLabel*>(QStringLiteral("evolutionStatus"));
    }
  };

  /// What the status line says of a finished run's final filter.
  static QString finalFilterText(const project::BestRecord& b) {
    return QStringLiteral("final filter: fitness %1 · train MCC %2 · validation MCC %3")
        .arg(b.trainFitness, 0, 'f', 4)
        .arg(b.trainMcc, 0, 'f', 3)
        .arg(b.validationMcc, 0, 'f', 3);
  }

  /// A small run of the demo class started by a RunController (2 islands of 20 nodes, 80x60).
  static RunRequest smallRequest(std::int64_t maxEvaluations) {
    RunRequest req;
    req.className = kClass;
    req.params.islands = 2;
    req.params.nodes = 20;
    req.params.threads = 2;
    req.params.maxEvaluations = maxEvaluations;
    req.params.workingSize = {80, 60};
    return req;
  }

  /// Small settings so a run advances several epochs a second on a loaded machine.
  static void smallSettings(EvolutionPage& page, int maxEvaluations) {
    page.classBox()->setCurrentText(QString::fromLatin1(kClass));
    page.islandsBox()->setValue(2);
    page.maxEvaluationsBox()->setValue(maxEvaluations);
    page.workingSizeEdit()->setText(QStringLiteral("80x60"));
  }

 private slots:
  void initTestCase() {
    QVERIFY(m_dir.isValid());
    m_demo = m_dir.filePath(QStringLiteral("demo.handeye")).toStdString();
    auto made = demo::createDemoProject(m_demo);
    QVERIFY2(made, made ? "" : made.error().message.c_str());
  }

  void startPauseResumeStop() {
    TestHost host;
    host.path = QString::fromStdString(demoCopy());
    QVERIFY(!host.path.isEmpty());
    EvolutionPage page(&host);
    page.resize(1280, 800);
    page.show();
    smallSettings(page, 400000);
    QVERIFY2(page.problem().isEmpty(), qPrintable(page.problem()));
    QVERIFY(page.startButton()->isEnabled());
    QCOMPARE(page.chart()->overallPointCount(), 0);

    QTest::mouseClick(page.startButton(), Qt::LeftButton);
    QTRY_VERIFY_WITH_TIMEOUT(page.isRunning(), 5000);
    QTRY_VERIFY_WITH_TIMEOUT(!page.startButton()->isEnabled(), 2000);
    QVERIFY(page.pauseButton()->isEnabled());
    QTRY_VERIFY_WITH_TIMEOUT(page.chart()->overallPointCount() >= 2, 15000);
    QTRY_VERIFY_WITH_TIMEOUT(page.previewCount() >= 1, 20000);
    QCOMPARE(page.chart()->islandSeriesCount(), 2);
    QVERIFY(page.chart()->bestPointCount() >= 1);
    // The x axis labels round numbers from 0 (an interval of 1, 2 or 5 times a power of ten, two
    // to six labels), over generations and over evaluations (where the range is 1,000 times
    // larger and fifths of it, the default, are numbers such as 7,656).
    for (bool overEvaluations : {true, false}) {
      page.chart()->setOverEvaluations(overEvaluations);
      const double step = page.chart()->xTickInterval(), top = page.chart()->xAxisMax();
      const double mantissa = step / std::pow(10.0, std::floor(std::log10(step)));
      QVERIFY2(std::abs(mantissa - 1) < 1e-9 || std::abs(mantissa - 2) < 1e-9 || std::abs(mantissa - 5) < 1e-9,
               qPrintable(QString("tick interval %1").arg(step)));
      QVERIFY2(top / step <= 5.0 + 1e-9 && (top <= 5.0 || top / step > 2.0),
               qPrintable(QString("axis 0-%1 with ticks every %2").arg(top).arg(step)));
    }

    // The Fig. 2 grid: one row per dataset image, ground truth equal to the stored mask.
    const project::Id run = page.watchedRun();
    QVERIFY(run > 0);
    auto p = project::Project::open(host.path.toStdString(), true);
    QVERIFY(p);
    auto cls = (*p)->classByName(kClass);
    QVERIFY(cls && cls->has_value());
    auto masks = (*p)->latestMasks((*cls)->id);
    QVERIFY(masks);
    const auto& rows = page.grid()->rows();
    QCOMPARE(page.grid()->rowCount(), static_cast<int>(masks->size()));
    int validationRows = 0;
    for (const PreviewRow& row : rows) {
      auto info = (*p)->imageByName(row.name);
      QVERIFY2(info && info->has_value(), row.name.c_str());
      auto mask = (*p)->loadMask((*info)->id, (*cls)->id);
      QVERIFY(mask && mask->has_value());
      const cv::Mat& stored = **mask;
      QCOMPARE(row.truth.size().width, stored.cols);
      QCOMPARE(row.truth.size().height, stored.rows);
      QCOMPARE(row.truth.type(), CV_8UC3);
      std::vector<cv::Mat> channels;
      cv::split(row.truth, channels);
      for (const cv::Mat& c : channels)
        QVERIFY2(cv::countNonZero(c != stored) == 0, row.name.c_str());
      QCOMPARE(row.validation, (*info)->role == project::Role::Validation);
      validationRows += row.validation ? 1 : 0;
    }
    QCOMPARE(validationRows, 4);  // the demo's iCub task has 4 validation images
    QVERIFY(page.codeView()->toPlainText().contains(QStringLiteral("#include")));
    QVERIFY(page.graphSvg().contains("<svg"));

    // The Runs tab shows the live figures of the run, not "…" until it ends.
    QTableWidget* runs = page.runsTable();
    const auto column = [runs](const char* name) {
      for (int c = 0; c < runs->columnCount(); ++c)
        if (runs->horizontalHeaderItem(c)->text() == QLatin1String(name)) return c;
      return -1;
    };
    QTRY_VERIFY_WITH_TIMEOUT(runs->rowCount() == 1 && runs->item(0, column("evaluations"))->text() != "…", 5000);
    bool number = false;
    const qint64 liveEvaluations = runs->item(0, column("evaluations"))->text().toLongLong(&number);
    QVERIFY2(number && liveEvaluations > 0, qPrintable(runs->item(0, column("evaluations"))->text()));
    runs->item(0, column("train MCC"))->text().toDouble(&number);
    QVERIFY2(number, qPrintable(runs->item(0, column("train MCC"))->text()));
    QTRY_VERIFY_WITH_TIMEOUT(runs->item(0, column("evaluations"))->text().toLongLong() > liveEvaluations, 10000);

    // Pause -> stored "paused", Resume enabled, and the status says paused (not "finished").
    QTest::mouseClick(page.pauseButton(), Qt::LeftButton);
    QTRY_VERIFY_WITH_TIMEOUT(!page.isRunning(), 15000);
    QCOMPARE(storedStatus(host.path.toStdString(), run), std::string("paused"));
    QTRY_VERIFY_WITH_TIMEOUT(page.resumeButton()->isEnabled(), 3000);
    QTRY_VERIFY_WITH_TIMEOUT(!host.statuses.isEmpty(), 3000);
    QVERIFY2(host.statuses.last().contains(QStringLiteral("paused")), qPrintable(host.statuses.last()));
    const int pausedPoints = page.chart()->overallPointCount();

    // Resume -> running again and the curve continues.
    QTest::mouseClick(page.resumeButton(), Qt::LeftButton);
    QTRY_VERIFY_WITH_TIMEOUT(page.isRunning(), 5000);
    QTRY_VERIFY_WITH_TIMEOUT(page.pauseButton()->isEnabled(), 2000);
    QTRY_COMPARE_WITH_TIMEOUT(storedStatus(host.path.toStdString(), run), std::string("running"), 5000);
    QTRY_VERIFY_WITH_TIMEOUT(page.chart()->overallPointCount() > pausedPoints, 15000);
    QCOMPARE(page.watchedRun(), run);

    // Stop -> stored "stopped", and it can still be continued from the GUI.
    QTest::mouseClick(page.stopButton(), Qt::LeftButton);
    QTRY_VERIFY_WITH_TIMEOUT(!page.isRunning(), 15000);
    QCOMPARE(storedStatus(host.path.toStdString(), run), std::string("stopped"));
    QTRY_VERIFY2_WITH_TIMEOUT(host.statuses.last().contains(QStringLiteral("stopped")),
                              qPrintable(host.statuses.last()), 3000);
    // The buttons follow the job's end on the next poll (4 Hz), not synchronously.
    QTRY_VERIFY_WITH_TIMEOUT(page.startButton()->isEnabled(), 3000);
    QTRY_VERIFY_WITH_TIMEOUT(page.resumeButton()->isEnabled(), 3000);
    const int stoppedPoints = page.chart()->overallPointCount();
    QTest::mouseClick(page.resumeButton(), Qt::LeftButton);
    QTRY_COMPARE_WITH_TIMEOUT(storedStatus(host.path.toStdString(), run), std::string("running"), 5000);
    QTRY_VERIFY_WITH_TIMEOUT(page.chart()->overallPointCount() > stoppedPoints, 15000);
    QTest::mouseClick(page.stopButton(), Qt::LeftButton);
    QTRY_VERIFY_WITH_TIMEOUT(!page.isRunning(), 15000);
    QCOMPARE(storedStatus(host.path.toStdString(), run), std::string("stopped"));
    host.runner.waitForAll();

    // Opening the run from the Runs tab puts its class and settings back.
    page.classBox()->setCurrentText(QStringLiteral("nao-hand"));
    page.islandsBox()->setValue(5);
    page.workingSizeEdit()->clear();
    page.tabs()->setCurrentIndex(page.tabs()->count() - 1);
    runs->selectRow(0);
    auto* open = page.findChild<QPushButton*>(QStringLiteral("openRun"));
    QVERIFY(open);
    QTest::mouseClick(open, Qt::LeftButton);
    QCOMPARE(page.classBox()->currentText(), QString::fromLatin1(kClass));
    QCOMPARE(page.islandsBox()->value(), 2);
    QCOMPARE(page.maxEvaluationsBox()->value(), 400000);
    QCOMPARE(page.workingSizeEdit()->text(), QStringLiteral("80x60"));

    // The code view keeps its lines (no word wrap): long lines scroll sideways.
    QCOMPARE(page.codeView()->lineWrapMode(), QPlainTextEdit::NoWrap);

    // Apply to all project images: one row per image in the Applied tab, the ground truth
    // where the image has a mask of the class, the thresholded output equal to applying the
    // run's final filter (it is not running any more) directly.
    QTRY_VERIFY_WITH_TIMEOUT(page.applyButton()->isEnabled(), 5000);
    page.applyTargetBox()->setCurrentIndex(2);
    QTest::mouseClick(page.applyButton(), Qt::LeftButton);
    auto images = (*p)->images();
    QVERIFY(images);
    QCOMPARE(page.appliedGrid()->rowCount(), static_cast<int>(images->size()));
    QCOMPARE(page.tabs()->currentIndex(), 1);
    int withTruth = 0;
    for (const PreviewRow& row : page.appliedGrid()->rows()) withTruth += row.hasTruth ? 1 : 0;
    QCOMPARE(withTruth, static_cast<int>(masks->size()));
    auto finalBest = finalBestOfRun(**p, run);
    QVERIFY(finalBest);
    auto genome = cgp::fromJson(finalBest->genomeJson);
    QVERIFY(genome);
    const PreviewRow& first = page.appliedGrid()->rows().front();
    auto firstInfo = (*p)->imageByName(first.name);
    QVERIFY(firstInfo && firstInfo->has_value());
    auto firstImage = (*p)->loadImage((*firstInfo)->id);
    QVERIFY(firstImage);
    auto direct = cgp::applyFilter(*genome, *firstImage, cv::Size(80, 60));
    QVERIFY(direct);
    std::vector<cv::Mat> channels;
    cv::split(first.thresholded, channels);
    QCOMPARE(cv::countNonZero(channels[0] != direct->mask), 0);
    QVERIFY(!host.statuses.isEmpty() && host.statuses.last().contains(QStringLiteral("applied")));
    // Each row with a mask counts its objects against that mask; the status line pools them.
    imaging::ObjectErrors pooled;
    for (const PreviewRow& row : page.appliedGrid()->rows()) {
      if (!row.hasTruth) continue;
      auto info = (*p)->imageByName(row.name);
      QVERIFY(info && info->has_value());
      auto image = (*p)->loadImage((*info)->id);
      auto cls = (*p)->classByName(kClass);
      QVERIFY(image && cls && cls->has_value());
      auto truth = (*p)->loadMask((*info)->id, (*cls)->id);
      QVERIFY(truth && truth->has_value());
      auto applied = cgp::applyFilter(*genome, *image, cv::Size(80, 60));
      QVERIFY(applied);
      const imaging::ObjectErrors expected = imaging::objectErrors(applied->mask, **truth);
      QCOMPARE(row.objects.truthObjects, expected.truthObjects);
      QCOMPARE(row.objects.missedObjects, expected.missedObjects);
      QCOMPARE(row.objects.falseObjects, expected.falseObjects);
      pooled += row.objects;
    }
    QVERIFY(pooled.truthObjects > 0);
    const QString counts = QStringLiteral("%1 of %2 objects found, %3 false")
                               .arg(pooled.truthObjects - pooled.missedObjects)
                               .arg(pooled.truthObjects)
                               .arg(pooled.falseObjects);
    QVERIFY2(host.statuses.last().contains(counts), qPrintable(host.statuses.last() + " / " + counts));
  }

  void gridThumbnailsGrowWithTheWindow() {
    TestHost host;
    host.path = QString::fromStdString(demoCopy());
    RunRequest req;
    req.className = kClass;
    req.params.islands = 1;
    req.params.seed = 3;
    req.params.maxEvaluations = 60;
    req.params.workingSize = {80, 60};
    {
      RunController controller(host.path.toStdString());
      QVERIFY(controller.start(req));
    }
    EvolutionPage page(&host);
    page.resize(1024, 700);
    page.show();
    QVERIFY(QTest::qWaitForWindowExposed(&page));
    QTRY_VERIFY_WITH_TIMEOUT(page.grid()->rowCount() > 0, 10000);
    QApplication::processEvents();
    // The page fits 1024x700: the settings scroll, the run buttons stay in view, and the grid
    // needs no sideways scrolling.
    QVERIFY2(page.minimumSizeHint().height() <= 700, qPrintable(QString::number(page.minimumSizeHint().height())));
    QCOMPARE(page.height(), 700);
    QVERIFY(page.startButton()->isVisible());
    QVERIFY(page.startButton()->mapTo(&page, QPoint(0, page.startButton()->height())).y() <= 700);
    QVERIFY2(page.grid()->width() <= page.grid()->parentWidget()->width(),
             qPrintable(QStringLiteral("%1 > %2").arg(page.grid()->width()).arg(page.grid()->parentWidget()->width())));
    const int small = page.grid()->cellWidth();
    page.resize(1900, 1000);
    QTRY_VERIFY_WITH_TIMEOUT(page.grid()->cellWidth() > small + 40, 3000);
    // The thumbnails themselves are that wide.
    auto labels = page.grid()->rowWidget(0)->findChildren<QLabel*>();
    int widest = 0;
    for (QLabel* l : labels)
      if (!l->pixmap().isNull()) widest = std::max(widest, l->pixmap().width());
    QCOMPARE(widest, page.grid()->cellWidth());
    QTRY_VERIFY_WITH_TIMEOUT(page.grid()->width() <= page.grid()->parentWidget()->width(), 3000);  // once the layout settled
    page.resize(1024, 700);
    // Back to the small size, within the grid's 8 px step (a vertical scroll bar may come and go).
    QTRY_VERIFY_WITH_TIMEOUT(std::abs(page.grid()->cellWidth() - small) < 8, 3000);
  }

  void followsRunOfAnotherProcess() {
    const std::string path = demoCopy();
    QVERIFY(!path.empty());
    QProcess cli;
    cli.setProcessChannelMode(QProcess::MergedChannels);
    cli.start(QStringLiteral(HANDEYE_BIN),
              {"evolve", "run", QString::fromStdString(path), "--class", kClass, "--islands", "2",
               "--max-evaluations", "400000", "--working-size", "80x60", "--seed", "5"});
    QVERIFY2(cli.waitForStarted(10000), qPrintable(cli.errorString()));

    TestHost host;
    host.path = QString::fromStdString(path);
    EvolutionPage page(&host);
    page.show();
    // The page picks up the other process's run once its record exists, then its epochs.
    QTRY_VERIFY_WITH_TIMEOUT(page.watchedRun() > 0, 15000);
    QTRY_VERIFY_WITH_TIMEOUT(page.chart()->overallPointCount() >= 1, 15000);
    const int first = page.chart()->overallPointCount();
    QTRY_VERIFY_WITH_TIMEOUT(page.chart()->overallPointCount() > first, 10000);
    const int second = page.chart()->overallPointCount();
    QTRY_VERIFY_WITH_TIMEOUT(page.chart()->overallPointCount() > second, 10000);
    QVERIFY(!page.isRunning());  // not this page's run: it only watches
    // Watching something else, the Runs tab still shows the other process's run going on.
    const project::Id other = page.watchedRun();
    page.watchRun(other + 100);
    QTableWidget* runs = page.runsTable();
    int evalColumn = -1;
    for (int c = 0; c < runs->columnCount(); ++c)
      if (runs->horizontalHeaderItem(c)->text() == QLatin1String("evaluations")) evalColumn = c;
    QVERIFY(evalColumn >= 0);
    QTRY_VERIFY_WITH_TIMEOUT(runs->rowCount() == 1 && runs->item(0, evalColumn)->text().toLongLong() > 0, 5000);
    const qint64 seen = runs->item(0, evalColumn)->text().toLongLong();
    QTRY_VERIFY_WITH_TIMEOUT(runs->item(0, evalColumn)->text().toLongLong() > seen, 10000);
    cli.kill();
    cli.waitForFinished(10000);
  }

  void noMasksDisablesStart() {
    const std::string path = m_dir.filePath(QStringLiteral("nomasks.handeye")).toStdString();
    {
      auto p = project::Project::create(path);
      QVERIFY(p);
      QVERIFY((*p)->addClass("hand"));
      cv::Mat img(60, 80, CV_8UC3, cv::Scalar(40, 50, 60));
      QVERIFY((*p)->addImage("img_0", img));
    }
    TestHost host;
    host.path = QString::fromStdString(path);
    EvolutionPage page(&host);
    page.show();
    QVERIFY2(page.problem().contains(QStringLiteral("label at least one training image")),
             qPrintable(page.problem()));
    QVERIFY(!page.startButton()->isEnabled());
    // Clicking the disabled button starts nothing.
    QTest::mouseClick(page.startButton(), Qt::LeftButton);
    QVERIFY(!page.isRunning());
    auto p = project::Project::open(path, true);
    QVERIFY(p);
    auto runs = (*p)->runs();
    QVERIFY(runs && runs->empty());
  }

  void onlyValidationImages() {
    const std::string path = demoCopy();
    {
      auto p = project::Project::open(path);
      QVERIFY(p);
      auto cls = (*p)->classByName(kClass);
      QVERIFY(cls && cls->has_value());
      auto masks = (*p)->latestMasks((*cls)->id);
      QVERIFY(masks && !masks->empty());
      for (const auto& m : *masks) QVERIFY((*p)->setRole(m.imageId, project::Role::Validation));
    }
    TestHost host;
    host.path = QString::fromStdString(path);
    EvolutionPage page(&host);
    page.show();
    page.classBox()->setCurrentText(QString::fromLatin1(kClass));
    QVERIFY2(page.problem().contains(QStringLiteral("validation images")), qPrintable(page.problem()));
    QVERIFY2(page.problem().contains(QStringLiteral("train")), qPrintable(page.problem()));
    QVERIFY(!page.startButton()->isEnabled());
  }

  void runWithoutValidationShowsNone() {
    // Run 1 with the demo's validation images, run 2 (--allow-no-validation) after they became
    // training images: the page must say "none" for run 2, never "MCC 0.000".
    const std::string path = demoCopy();
    RunRequest req = smallRequest(80);
    req.params.seed = 7;
    {
      RunController controller(path);
      auto first = controller.start(req);
      QVERIFY2(first, first ? "" : first.error().message.c_str());
      QVERIFY(first->validationImages > 0);
    }
    {
      auto p = project::Project::open(path);
      QVERIFY(p);
      auto images = (*p)->images();
      QVERIFY(images);
      for (const auto& im : *images)
        if (im.role == project::Role::Validation) QVERIFY((*p)->setRole(im.id, project::Role::Train));
    }
    project::Id second = 0;
    {
      RunController controller(path);
      req.allowNoValidation = true;
      auto run = controller.start(req);
      QVERIFY2(run, run ? "" : run.error().message.c_str());
      QCOMPARE(run->validationImages, 0);
      second = run->runId;
    }
    TestHost host;
    host.path = QString::fromStdString(path);
    EvolutionPage page(&host);
    page.resize(1280, 800);
    page.show();
    QCOMPARE(page.watchedRun(), second);
    QTableWidget* runs = page.runsTable();
    QCOMPARE(runs->rowCount(), 2);
    int validationColumn = -1;
    for (int c = 0; c < runs->columnCount(); ++c)
      if (runs->horizontalHeaderItem(c) && runs->horizontalHeaderItem(c)->text() == QLatin1String("val MCC"))
        validationColumn = c;
    QVERIFY(validationColumn >= 0);
    QCOMPARE(runs->item(0, 0)->text(), QString::number(second));  // newest first
    QCOMPARE(runs->item(0, validationColumn)->text(), QString("none"));
    bool number = false;
    const double firstMcc = runs->item(1, validationColumn)->text().toDouble(&number);
    QVERIFY2(number, qPrintable(runs->item(1, validationColumn)->text()));
    QVERIFY(firstMcc != 0.0);
    // On the Runs tab, every column is as wide as its text, and the last one (the creation
    // time) ends inside the table: nothing is cut or needs sideways scrolling.
    for (int i = 0; i < page.tabs()->count(); ++i)
      if (page.tabs()->tabText(i) == QLatin1String("Runs")) page.tabs()->setCurrentIndex(i);
    QTRY_VERIFY(runs->isVisible());
    const QFontMetrics fm(runs->font());
    const int created = runs->columnCount() - 1;
    QTRY_VERIFY2(runs->columnViewportPosition(created) + fm.horizontalAdvance(runs->item(0, created)->text()) <=
                     runs->viewport()->width(),
                 qPrintable(QString("created at x %1 of %2").arg(runs->columnViewportPosition(created)).arg(runs->viewport()->width())));
    for (int c = 0; c + 1 < runs->columnCount(); ++c)
      for (int r = 0; r < runs->rowCount(); ++r)
        QVERIFY2(runs->columnWidth(c) >= fm.horizontalAdvance(runs->item(r, c)->text()),
                 qPrintable(QString("column %1: %2").arg(c).arg(runs->item(r, c)->text())));
    auto* status = page.findChild<QLabel*>(QStringLiteral("evolutionStatus"));
    QVERIFY(status);
    QTRY_VERIFY_WITH_TIMEOUT(status->text().contains(QStringLiteral("train MCC")), 10000);
    QVERIFY2(status->text().contains(QStringLiteral("validation: none")), qPrintable(status->text()));
    QVERIFY2(!status->text().contains(QStringLiteral("validation MCC")), qPrintable(status->text()));
    QVERIFY(page.chart()->bestPointCount() >= 1);
    QCOMPARE(page.chart()->validationPointCount(), 0);  // no validation MCC points at 0
    // Watching run 1 shows its validation MCC again.
    page.watchRun(second - 1);
    QTRY_VERIFY_WITH_TIMEOUT(status->text().contains(QStringLiteral("validation MCC")), 10000);
    QVERIFY(page.chart()->validationPointCount() >= 1);
    QCOMPARE(page.chart()->validationPointCount(), page.chart()->bestPointCount());
  }

  // A finished run of one group shows, previews and applies its final filter (the new best with
  // the best validation MCC, what export and `evolve apply` use), not its last new best.
  void finishedRunShowsAndAppliesItsFinalFilter() {
    const std::string path = demoCopy();
    RunRequest req = smallRequest(1200);
    req.params.ensemble = 1;
    req.params.objects = "off";  // a final filter with an object filter would be a row of its own
    project::Id run = 0;
    project::BestRecord final, last;
    // The first seed whose final filter is not its last new best (runs are reproducible).
    for (std::uint64_t seed = 1; seed <= 12 && run == 0; ++seed) {
      req.params.seed = seed;
      project::Id id = 0;
      {
        RunController controller(path);
        auto r = controller.start(req);
        QVERIFY2(r, r ? "" : r.error().message.c_str());
        id = r->runId;
      }
      auto p = project::Project::open(path);
      QVERIFY(p);
      auto f = finalBestOfRun(**p, id);
      auto all = (*p)->bests(id);
      QVERIFY(f && all && !all->empty());
      if (f->rowId != all->back().rowId) {
        run = id;
        final = *f;
        last = all->back();
      }
    }
    QVERIFY2(run != 0, "no seed of 1-12 gave a final filter other than the last new best");
    QVERIFY(final.validationMcc > last.validationMcc);

    Watching w(path, run);
    EvolutionPage& page = w.page;
    QLabel* status = w.status;
    QVERIFY(status);
    // At once, before any run-list refresh: the watched run's status decides what is shown.
    QVERIFY2(status->text().contains(QStringLiteral("final filter")), qPrintable(status->text()));
    const QString expected = finalFilterText(final);
    QTRY_VERIFY2_WITH_TIMEOUT(status->text().contains(expected), qPrintable(status->text()), 10000);

    // The Program tab's graph: the wheel zooms around the cursor, a double-click fits again.
    for (int i = 0; i < page.tabs()->count(); ++i)
      if (page.tabs()->tabText(i) == QLatin1String("Program")) page.tabs()->setCurrentIndex(i);
    GraphView* graph = page.graphView();
    QTRY_VERIFY_WITH_TIMEOUT(graph->isVisible() && page.graphSvg().contains("<svg"), 10000);
    QTRY_VERIFY(std::abs(graph->zoom() - graph->fitZoom()) < 1e-9 && graph->fitZoom() != 1.0);
    const QImage fitted = graph->viewport()->grab().toImage();
    const QPoint centre = graph->viewport()->rect().center();
    QWheelEvent wheel(centre, graph->viewport()->mapToGlobal(centre), QPoint(), QPoint(0, 240), Qt::NoButton,
                      Qt::NoModifier, Qt::NoScrollPhase, false);
    QApplication::sendEvent(graph->viewport(), &wheel);
    QVERIFY2(std::abs(graph->zoom() - graph->fitZoom() * 1.5625) < 1e-9,
             qPrintable(QString("zoom %1, fit %2").arg(graph->zoom()).arg(graph->fitZoom())));
    const QImage zoomed = graph->viewport()->grab().toImage();
    QCOMPARE(zoomed.size(), fitted.size());
    int changed = 0;
    for (int y = 0; y < fitted.height(); ++y)
      for (int x = 0; x < fitted.width(); ++x) changed += fitted.pixel(x, y) != zoomed.pixel(x, y);
    QVERIFY2(changed > fitted.width() * fitted.height() / 50, qPrintable(QString::number(changed)));
    // A new best's graph (here the same one again) keeps the user's zoom; a double-click fits.
    const double userZoom = graph->zoom();
    QVERIFY(graph->load(page.graphSvg()));
    QCOMPARE(graph->zoom(), userZoom);
    QTest::mouseDClick(graph->viewport(), Qt::LeftButton, {}, centre);
    QVERIFY(std::abs(graph->zoom() - graph->fitZoom()) < 1e-9);
    QVERIFY(!graph->load("<svg this is not"));
    QVERIFY(graph->load(page.graphSvg()));
    QVERIFY(std::abs(graph->zoom() - graph->fitZoom()) < 1e-9);

    // Apply to the validation images: the final filter's per-image MCCs, not the last best's.
    std::vector<project::Id> validation;
    {
      auto p = project::Project::open(path);
      QVERIFY(p);
      auto images = (*p)->images();
      QVERIFY(images);
      for (const auto& im : *images)
        if (im.role == project::Role::Validation) validation.push_back(im.id);
    }
    QVERIFY(!validation.empty());
    auto applied = page.applyToProjectImages(validation);
    QVERIFY2(applied, applied ? "" : applied.error().message.c_str());
    auto byFinal = applyPreview(path, run, final.genomeJson, validation);
    auto byLast = applyPreview(path, run, last.genomeJson, validation);
    QVERIFY(byFinal && byLast);
    const auto& rows = page.appliedGrid()->rows();
    QCOMPARE(rows.size(), byFinal->size());
    bool differsFromLast = false;
    for (std::size_t i = 0; i < rows.size(); ++i) {
      QCOMPARE(rows[i].mcc, (*byFinal)[i].mcc);
      differsFromLast = differsFromLast || rows[i].mcc != (*byLast)[i].mcc;
    }
    QVERIFY(differsFromLast);

    // What the page answers a click stays until the next click, through the dataset check of
    // every second: Apply to unused images (the demo has none), then Start with a working size
    // that does not parse.
    auto* message = page.findChild<QLabel*>(QStringLiteral("evolutionMessage"));
    QVERIFY(message);
    page.applyTargetBox()->setCurrentIndex(0);
    QTRY_VERIFY_WITH_TIMEOUT(page.applyButton()->isEnabled(), 5000);
    QTest::mouseClick(page.applyButton(), Qt::LeftButton);
    QVERIFY(message->isVisible());
    QCOMPARE(message->text(), QString("Apply: the project has no unused images (mark some in the Labeler, or choose another target beside Apply)"));
    QTest::qWait(1600);
    QVERIFY(message->isVisible());
    QCOMPARE(message->text(), QString("Apply: the project has no unused images (mark some in the Labeler, or choose another target beside Apply)"));
    page.workingSizeEdit()->setText(QStringLiteral("80 by 60"));
    QVERIFY(page.startButton()->isEnabled());
    QTest::mouseClick(page.startButton(), Qt::LeftButton);
    QTest::qWait(1600);
    QVERIFY(message->isVisible());
    QVERIFY2(message->text().contains("80 by 60"), qPrintable(message->text()));
    QVERIFY(!page.isRunning());
    // An Apply that works takes the note away.
    page.applyTargetBox()->setCurrentIndex(1);
    QTest::mouseClick(page.applyButton(), Qt::LeftButton);
    QVERIFY(!message->isVisible());
  }

  // A run of several groups (the default ensemble; 2 islands: 2 groups) shows and applies the
  // groups' vote, the run's last row.
  void ensembleRunShowsAndAppliesTheVote() {
    const std::string path = demoCopy();
    RunRequest req = smallRequest(800);
    project::Id run = 0;
    {
      RunController controller(path);
      auto r = controller.start(req);
      QVERIFY2(r, r ? "" : r.error().message.c_str());
      run = r->runId;
    }
    project::BestRecord vote;
    std::vector<project::Id> validation;
    {
      auto p = project::Project::open(path);
      QVERIFY(p);
      auto f = finalBestOfRun(**p, run);
      auto all = (*p)->bests(run);
      QVERIFY(f && all && all->size() >= 3);
      QCOMPARE(f->rowId, all->back().rowId);
      QCOMPARE(f->island, cgp::kEnsembleIsland);
      vote = *f;
      for (const auto& im : *(*p)->images())
        if (im.role == project::Role::Validation) validation.push_back(im.id);
    }
    Watching w(path, run);
    EvolutionPage& page = w.page;
    QLabel* status = w.status;
    QVERIFY(status);
    // The vote with its object filter (the default --objects shape): the figures are of the
    // filtered masks, and the status line names the bounds.
    auto genome = cgp::fromJson(vote.genomeJson);
    QVERIFY(genome);
    QVERIFY(genome->objects.active());
    const QString expected = finalFilterText(vote) +
                             QStringLiteral(" · objects: %1").arg(QString::fromStdString(cgp::describeObjects(genome->objects)));
    QTRY_VERIFY2_WITH_TIMEOUT(status->text().contains(expected), qPrintable(status->text()), 10000);
    auto applied = page.applyToProjectImages(validation);
    QVERIFY2(applied, applied ? "" : applied.error().message.c_str());
    auto byVote = applyPreview(path, run, vote.genomeJson, validation);
    QVERIFY(byVote);
    const auto& rows = page.appliedGrid()->rows();
    QCOMPARE(rows.size(), byVote->size());
    for (std::size_t i = 0; i < rows.size(); ++i) QCOMPARE(rows[i].mcc, (*byVote)[i].mcc);
  }

  // A vote of groups on folds (--group-data folds): the status line calls its validation figure
  // out of fold, since two of its members trained on each validation image.
  void foldsRunSaysOutOfFold() {
    const std::string path = demoCopy();
    RunRequest req = smallRequest(800);
    req.params.groupData = "folds";
    project::Id run = 0;
    {
      RunController controller(path);
      auto r = controller.start(req);
      QVERIFY2(r, r ? "" : r.error().message.c_str());
      QVERIFY(r->outOfFold);
      run = r->runId;
    }
    project::BestRecord vote;
    {
      auto p = project::Project::open(path);
      QVERIFY(p);
      auto f = finalBestOfRun(**p, run);
      QVERIFY(f);
      QCOMPARE(f->island, cgp::kEnsembleIsland);
      vote = *f;
    }
    Watching w(path, run);
    QVERIFY(w.status);
    const QString expected = QStringLiteral("final filter: fitness %1 · train MCC %2 · out-of-fold MCC %3")
                                 .arg(vote.trainFitness, 0, 'f', 4)
                                 .arg(vote.trainMcc, 0, 'f', 3)
                                 .arg(vote.validationMcc, 0, 'f', 3);
    QTRY_VERIFY2_WITH_TIMEOUT(w.status->text().contains(expected), qPrintable(w.status->text()), 10000);
    QVERIFY(!w.status->text().contains(QStringLiteral("validation MCC")));
  }

  void mismatchingEngineVersion() {
    const std::string path = demoCopy();
    project::Id run = 0;
    {
      auto p = project::Project::open(path);
      QVERIFY(p);
      project::RunRecord r;
      r.status = "paused";
      r.seed = 3;
      r.className = kClass;
      r.engineVersion = "0-old";
      r.settingsJson = "{}";
      r.datasetJson = "{}";
      auto id = (*p)->createRun(r);
      QVERIFY2(id, id ? "" : id.error().message.c_str());
      run = *id;
    }
    TestHost host;
    host.path = QString::fromStdString(path);
    EvolutionPage page(&host);
    page.show();
    QCOMPARE(page.watchedRun(), run);
    auto* message = page.findChild<QLabel*>(QStringLiteral("evolutionMessage"));
    QVERIFY(message);
    QVERIFY2(message->text().contains(QStringLiteral("0-old")), qPrintable(message->text()));
    QVERIFY2(message->text().contains(QString::fromLatin1(cgp::kEngineVersion)), qPrintable(message->text()));
    QVERIFY(!page.resumeButton()->isEnabled());
    page.runsTable()->selectRow(0);
    QVERIFY(!page.resumeButton()->isEnabled());
    QCOMPARE(storedStatus(path, run), std::string("paused"));  // nothing touched it
  }
};

QTEST_MAIN(TestEvolutionPage)
#include "test_evolution_page.moc"
