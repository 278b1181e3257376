#pragma once
// The Localization page: the dataset as a table with filters and rejection reasons, the
// left/right images of a simulated row with the centroids, training with a live error curve
// (Qt Charts), the Table 2 and Table 3 evaluation with the Fig. 8 scatter, and export. A thin view: the
// work is loclogic's (the same code as the `locate` commands), run as host jobs.

#include <handeye/api/hostcontext.h>
#include <handeye/project/project.h>

#include <QChartView>
#include <QImage>
#include <QLineSeries>
#include <QValueAxis>
#include <QWidget>

class QTabWidget;

class QComboBox;
class QLabel;
class QLineEdit;
class QPushButton;
class QSpinBox;
class QTableView;
class QTableWidget;

namespace handeye::localization {

class RowsModel;

class LocalizationPage : public QWidget {
  Q_OBJECT
 public:
  LocalizationPage(api::HostContext* host, QWidget* parent = nullptr);

  /// Reloads the dataset list and the selected dataset from the project.
  void reload();

  // For tests.
  QComboBox* datasetBox() const { return m_datasetBox; }
  QComboBox* filterBox() const { return m_filterBox; }
  QTableView* table() const { return m_table; }
  RowsModel* rows() const { return m_rows; }
  QLabel* leftImage() const { return m_leftImage; }
  QLabel* rightImage() const { return m_rightImage; }
  QComboBox* modelBox() const { return m_modelBox; }
  QSpinBox* runsBox() const { return m_runsBox; }
  QSpinBox* hiddenBox() const { return m_hiddenBox; }
  QPushButton* trainButton() const { return m_trainButton; }
  QPushButton* evaluateButton() const { return m_evaluateButton; }
  QPushButton* exportButton() const { return m_exportButton; }
  QLineEdit* exportDir() const { return m_exportDir; }
  QTableWidget* evaluationTable() const { return m_evalTable; }
  QTableWidget* relativeTable() const { return m_relativeTable; }
  QLabel* scatter() const { return m_scatter; }
  /// The stored Fig. 8 scatter at its own size (the label shows it scaled to fit); null when none.
  const QImage& scatterImage() const { return m_scatterImage; }
  QLabel* status() const { return m_status; }
  /// Training, Evaluation, Export.
  QTabWidget* tabs() const { return m_tabs; }
  QLineSeries* validationSeries() const { return m_validation; }
  QChartView* chart() const { return m_chart; }

 protected:
  bool eventFilter(QObject* watched, QEvent* event) override;

 signals:
  /// A training job finished (ok = stored).
  void trainingFinished(bool ok);

 private:
  void loadDataset();
  void showRow(int modelRow);
  void showStoredCurve(project::Project& p, project::Id dataset);
  void startTraining();
  void runEvaluation();
  void showStoredEvaluation(project::Project& p, project::Id dataset);
  void showScatter();
  void runExport();
  void addCurvePoint(int run, int axis, int epoch, double train, double validation);
  QString datasetName() const;

  api::HostContext* m_host;
  QComboBox* m_datasetBox;
  QComboBox* m_filterBox;
  QTableView* m_table;
  RowsModel* m_rows;
  QLabel* m_leftImage;
  QLabel* m_rightImage;
  QComboBox* m_modelBox;
  QSpinBox* m_hiddenBox;
  QSpinBox* m_runsBox;
  QPushButton* m_trainButton;
  QChartView* m_chart;
  QLineSeries* m_train;
  QLineSeries* m_validation;
  QValueAxis* m_axisX;
  QValueAxis* m_axisY;
  QPushButton* m_evaluateButton;
  QTableWidget* m_evalTable;
  QTableWidget* m_relativeTable;
  QLabel* m_scatter;
  QTabWidget* m_tabs;
  QImage m_scatterImage;  // the label shows it scaled to its size, never larger
  QLineEdit* m_exportDir;
  QPushButton* m_exportButton;
  QLabel* m_status;
  int m_curveRun = -1, m_curveAxis = -2;
  double m_maxY = 1;
};

}  // namespace handeye::localization
