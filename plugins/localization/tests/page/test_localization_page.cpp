// The real LocalizationPage on a temporary project with the simulated table dataset, offscreen:
// the dataset table and its filters, the re-rendered images of a row (red block, centroid
// marker), training from the page with the live error curve and the stored model, the Table 2
// evaluation with the Fig. 8 scatter (pixels), export, and a project without a dataset.
#include "localizationpage.h"
#include "rowsmodel.h"

#include <handeye/localize/datasetstore.h>
#include <handeye/project/project.h>

#include <QComboBox>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QSignalSpy>
#include <QSpinBox>
#include <QTableView>
#include <QTableWidget>
#include <QTemporaryDir>
#include <QtTest>

using namespace handeye;
using namespace handeye::localization;

namespace {

class TestHost : public api::HostContext {
 public:
  QString path;
  api::JobRunner runner;
  QString projectPath() const override { return path; }
  api::JobRunner* jobs() override { return &runner; }
  void log(const QString&) override {}
  void showStatus(const QString&) override {}
};

int countPixels(const QImage& img, const std::function<bool(QColor)>& pred) {
  int n = 0;
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x) n += pred(img.pixelColor(x, y));
  return n;
}

}  // namespace

class TestLocalizationPage : public QObject {
  Q_OBJECT
  QTemporaryDir m_dir;
  QString m_file;

 private slots:
  void initTestCase() {
    m_file = m_dir.filePath("p.handeye");
    auto p = project::Project::create(m_file.toStdString());
    QVERIFY(p.ok());
    auto st = localize::simulateDataset(**p, "table", 1, "table");
    QVERIFY2(st.ok(), st.message().c_str());
  }

  void showsTheDatasetWithFilters() {
    TestHost host;
    host.path = m_file;
    LocalizationPage page(&host);
    page.resize(1400, 800);
    page.show();
    QCOMPARE(page.datasetBox()->currentText(), QString("table"));
    QCOMPARE(page.table()->model()->rowCount(), 1033);
    page.filterBox()->setCurrentIndex(2);  // test
    QCOMPARE(page.table()->model()->rowCount(), 205);
    page.filterBox()->setCurrentIndex(3);  // relative
    QCOMPARE(page.table()->model()->rowCount(), 9);
    QCOMPARE(page.table()->model()->index(0, 1).data().toString(), QString("relative"));
    page.filterBox()->setCurrentIndex(0);
    // Selecting a row shows its two images: a red block with the centroid marker on it.
    page.table()->selectRow(5);
    QTest::qWait(10);
    const QImage left = page.leftImage()->pixmap().toImage();
    QCOMPARE(left.size(), QSize(320, 240));
    const int red = countPixels(left, [](QColor c) { return c.red() > 120 && c.green() < 60 && c.blue() < 60; });
    QVERIFY2(red > 50, qPrintable(QString("red pixels: %1").arg(red)));
    const auto& s = page.rows()->dataset().rows[page.rows()->sourceRow(5)];
    const QColor marker = left.pixelColor(int(std::lround(s.v[0] - 0.5)), int(std::lround(s.v[1] - 0.5)));
    QCOMPARE(marker, QColor(0, 255, 255));  // the cross at the row's left centroid
  }

  void trainsEvaluatesAndExports() {
    TestHost host;
    host.path = m_file;
    LocalizationPage page(&host);
    page.show();
    page.modelBox()->setCurrentText("ann");
    page.runsBox()->setValue(1);
    page.hiddenBox()->setValue(6);
    QSignalSpy done(&page, &LocalizationPage::trainingFinished);
    QTest::mouseClick(page.trainButton(), Qt::LeftButton);
    QVERIFY(!page.trainButton()->isEnabled());
    QVERIFY(done.wait(60000));
    QCOMPARE(done.first().first().toBool(), true);
    QTest::qWait(50);
    QVERIFY(page.validationSeries()->count() > 5);  // the live curve
    QVERIFY(page.trainButton()->isEnabled());
    {
      auto p = project::Project::open(m_file.toStdString(), true);
      auto ds = (*p)->locStore().dataset("table");
      auto m = (*p)->locStore().latestModel(ds->id, "ann");
      QVERIFY(m.ok() && *m);
      QVERIFY((*m)->settingsJson.find("\"hidden\":[6]") != std::string::npos);
    }
    QCOMPARE(page.evaluationTable()->columnCount(), 0);  // nothing evaluated yet
    QVERIFY(page.scatter()->pixmap().isNull());
    QTest::mouseClick(page.evaluateButton(), Qt::LeftButton);
    QTableWidget* t = page.evaluationTable();
    QCOMPARE(t->horizontalHeaderItem(0)->text(), QString("ann"));
    QCOMPARE(t->horizontalHeaderItem(t->columnCount() - 1)->text(), QString("floor"));
    const double ann = t->item(0, 0)->text().toDouble(), floor = t->item(0, t->columnCount() - 1)->text().toDouble();
    QVERIFY(ann > floor);
    QCOMPARE(page.relativeTable()->rowCount(), 9);  // Table 3
    QCOMPARE(page.relativeTable()->item(1, 1)->text(), QString("2"));  // dY = +2 cm
    const double movedY = page.relativeTable()->item(1, 3)->text().toDouble();  // ann's |dy|
    QVERIFY2(movedY > 1.0 && movedY < 3.0, qPrintable(QString::number(movedY)));
    const QImage scatter = page.scatterImage();
    QVERIFY(!scatter.isNull());
    QVERIFY(countPixels(scatter, [](QColor c) { return c.blue() > 150 && c.red() < 80; }) > 50);  // estimates
    QVERIFY(countPixels(scatter, [](QColor c) { return c.red() > 180 && c.blue() < 60 && c.green() < 60; }) > 50);  // truth
    const QString out = m_dir.filePath("export");
    page.exportDir()->setText(out);
    QTest::mouseClick(page.exportButton(), Qt::LeftButton);
    QVERIFY(QFile::exists(out + "/ann.onnx"));
    QVERIFY(QFile::exists(out + "/ann.h"));
    QVERIFY(page.status()->text().startsWith("exported 3 files"));

    // The evaluation is stored: a page opened later shows it without evaluating again.
    LocalizationPage later(&host);
    later.show();
    QTableWidget* stored = later.evaluationTable();
    QCOMPARE(stored->columnCount(), t->columnCount());
    QCOMPARE(stored->rowCount(), t->rowCount());
    for (int r = 0; r < t->rowCount(); ++r)
      for (int c = 0; c < t->columnCount(); ++c) QCOMPARE(stored->item(r, c)->text(), t->item(r, c)->text());
    QCOMPARE(later.relativeTable()->rowCount(), 9);
    QCOMPARE(later.relativeTable()->item(1, 3)->text(), page.relativeTable()->item(1, 3)->text());
    QCOMPARE(later.scatterImage(), scatter);
    // Shown on its tab, the scatter fits the label (scaled down, its aspect kept) and does not
    // widen the page: the page still fits a 1024-pixel-wide window beside the mode bar.
    later.resize(1160, 800);
    later.tabs()->setCurrentIndex(1);
    QTRY_VERIFY(later.scatter()->isVisible());
    QTRY_VERIFY(!later.scatter()->pixmap().isNull());
    const QSize shown = later.scatter()->pixmap().size(), room = later.scatter()->size();
    QVERIFY2(shown.width() <= room.width() && shown.height() <= room.height(),
             qPrintable(QString("%1x%2 in %3x%4").arg(shown.width()).arg(shown.height()).arg(room.width()).arg(room.height())));
    QVERIFY(std::abs(double(shown.width()) / shown.height() - double(scatter.width()) / scatter.height()) < 0.05);
    QVERIFY2(later.minimumSizeHint().width() <= 1024 - 120, qPrintable(QString::number(later.minimumSizeHint().width())));
  }

  void saysWhenThereIsNoDataset() {
    const QString empty = m_dir.filePath("empty.handeye");
    QVERIFY(project::Project::create(empty.toStdString()).ok());
    TestHost host;
    host.path = empty;
    LocalizationPage page(&host);
    QCOMPARE(page.datasetBox()->count(), 0);
    QVERIFY(page.status()->text().contains("no localization dataset"));
  }

  // A stored evaluation is read as it is: numbers that are not numbers show "-", a relative row
  // without a model's pair leaves its cells empty, and the page keeps working.
  void storedEvaluationOfAnotherShapeShowsDashes() {
    {
      auto p = project::Project::open(m_file.toStdString());
      QVERIFY(p.ok());
      auto ds = (*p)->locStore().dataset("table");
      QVERIFY(ds.ok());
      project::LocEvaluationRecord ev;
      ev.dataset = ds->id;
      ev.resultJson = R"({"models":{"ann":{"test":{"mean_2d_cm":"n/a","median_2d_cm":1.5}},"gp":7},)"
                      R"("relative":[{"dx_cm":2},{"dy_cm":"x","ann":[1]}]})";
      QVERIFY((*p)->locStore().addEvaluation(ev).ok());
    }
    TestHost host;
    host.path = m_file;
    LocalizationPage page(&host);
    page.show();
    QTableWidget* t = page.evaluationTable();
    QCOMPARE(t->columnCount(), 2);  // ann and gp are named; gp holds no figures
    QCOMPARE(t->item(0, 0)->text(), QString("-"));
    QCOMPARE(t->item(1, 0)->text(), QString("1.500"));
    QCOMPARE(t->item(0, 1)->text(), QString("-"));
    QCOMPARE(page.relativeTable()->rowCount(), 2);
    QCOMPARE(page.relativeTable()->item(0, 0)->text(), QString("2"));
    QCOMPARE(page.relativeTable()->item(1, 1)->text(), QString("-"));
    QVERIFY(page.relativeTable()->item(1, 2) == nullptr);
    QVERIFY(page.scatterImage().isNull());  // no picture stored
    QVERIFY(page.scatter()->pixmap().isNull());
    QCOMPARE(page.table()->model()->rowCount(), 1033);
  }
};

QTEST_MAIN(TestLocalizationPage)
#include "test_localization_page.moc"
