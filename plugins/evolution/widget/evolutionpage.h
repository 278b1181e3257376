#pragma once
// The Evolution page: start / pause / resume / stop CGP-IP runs and watch them live — the
// fitness chart, the Fig. 2 grid (Fig. 5 overlay mode), the best program as code and as the
// Fig. 9 graph, past runs with replay and comparison, export and apply. It never blocks: runs
// execute on a worker thread (RunController in a host job) or in another process, and the page
// reads their stored progress from the project file at 4 Hz.

#include "bestpreview.h"

#include <handeye/api/hostcontext.h>
#include <handeye/project/project.h>

#include <QFutureWatcher>
#include <QPointer>
#include <QWidget>

#include <map>
#include <memory>
#include <utility>
#include <vector>

class QCheckBox;
class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QLineEdit;
class QListWidget;
class QPlainTextEdit;
class QPushButton;
class QSpinBox;
class QTabWidget;
class QTableWidget;
class QTimer;

namespace handeye::cgp {
struct Setting;
}

namespace handeye::evolution {

class FitnessChart;
class GraphView;
class ResultGrid;
class RunController;

class EvolutionPage : public QWidget {
  Q_OBJECT
 public:
  explicit EvolutionPage(handeye::api::HostContext* host, QWidget* parent = nullptr);
  ~EvolutionPage() override;

  /// The run whose progress is shown (0 when none).
  project::Id watchedRun() const { return m_watchRun; }
  /// Watches (replays) a stored run.
  void watchRun(project::Id run);
  /// Puts the class and the settings of a stored run into the settings panel (not while a
  /// run of this page is going); false when the run is unknown.
  bool showRunSettings(project::Id run);
  /// The message telling the user what is missing ("label at least one training image ..."),
  /// empty when the project is ready to evolve.
  QString problem() const;
  /// True while a run started from this page executes.
  bool isRunning() const;
  /// Polls the project once (the timer does this at 4 Hz).
  void poll();

  /// The chart widget (tests drive the page through it).
  FitnessChart* chart() const { return m_chart; }
  /// The grid widget (tests drive the page through it).
  ResultGrid* grid() const { return m_grid; }
  /// The startButton widget (tests drive the page through it).
  QPushButton* startButton() const { return m_start; }
  /// The pauseButton widget (tests drive the page through it).
  QPushButton* pauseButton() const { return m_pause; }
  /// The resumeButton widget (tests drive the page through it).
  QPushButton* resumeButton() const { return m_resume; }
  /// The stopButton widget (tests drive the page through it).
  QPushButton* stopButton() const { return m_stop; }
  /// The maxEvaluationsBox widget (tests drive the page through it).
  QSpinBox* maxEvaluationsBox() const { return m_maxEvaluations; }
  /// The islandsBox widget (tests drive the page through it).
  QSpinBox* islandsBox() const { return m_islands; }
  /// The classBox widget (tests drive the page through it).
  QComboBox* classBox() const { return m_class; }
  /// The working-resolution field ("WxH", empty = native).
  QLineEdit* workingSizeEdit() const { return m_workingSize; }
  /// The codeView widget (tests drive the page through it).
  QPlainTextEdit* codeView() const { return m_code; }
  /// The runsTable widget (tests drive the page through it).
  QTableWidget* runsTable() const { return m_runs; }
  /// What "Apply" applies to: 0 unused project images, 1 validation images, 2 all project
  /// images, 3 image files (asks for files and a folder).
  QComboBox* applyTargetBox() const { return m_applyTarget; }
  /// The applyButton widget.
  QPushButton* applyButton() const { return m_apply; }
  /// The grid of the last "Apply" to project images (its own tab).
  ResultGrid* appliedGrid() const { return m_appliedGrid; }
  /// The result tabs (grid, applied, program, runs).
  QTabWidget* tabs() const { return m_tabs; }
  /// The Program tab's graph of the current best.
  GraphView* graphView() const { return m_graph; }
  /// Applies the watched run's best to project images and shows them in the applied grid.
  Result<int> applyToProjectImages(const std::vector<project::Id>& images);
  /// Number of previews (grid + code + graph) computed so far.
  int previewCount() const { return m_previewCount; }
  /// The SVG of the last graph shown (empty when none).
  QByteArray graphSvg() const { return m_svg; }

 signals:
  /// A new best preview was shown.
  void previewShown();

 protected:
  bool eventFilter(QObject* watched, QEvent* event) override;

 private:
  void buildUi();
  void onProjectChanged(const QString& path);
  void refreshClasses();
  void refreshRuns();
  void checkDataset();
  void startRun();
  void resumeRun(project::Id run);
  void pauseRun();
  void stopRun();
  void exportRun();
  void applyToImages();
  void compareSelected();
  void requestPreview(project::Id run, const project::BestRecord& best);
  void showPreview();
  void showRowLarge(int row);
  void updateStatusLine();
  /// Chooses m_shownBest (see there) and previews it when it changed.
  void updateShownBest();
  /// Forgets the watched run's loaded rows (another run or project is watched next).
  void forgetWatchedRows();
  void updateButtons();
  void setMessage(const QString& text, bool error);
  /// An answer to what the user just did (a setting that does not parse, a failed run, an Apply
  /// with no such images): shown until the user's next action, a dataset problem or another
  /// project replaces it; the dataset check of every second leaves it.
  void showNote(const QString& text);
  /// The user acts again: the previous note goes.
  void clearNote();
  project::Id selectedRun() const;
  void launchJob(const QString& title, std::function<QString(api::Job&)> work);
  bool confirmClose();
  /// Pauses a run of this page at its next checkpoint and waits for its worker to return.
  void pauseAndWait();

  QPointer<handeye::api::HostContext> m_host;
  std::unique_ptr<project::Project> m_project;  // read connection of the page
  QString m_projectPath;
  std::unique_ptr<RunController> m_controller;
  QPointer<api::Job> m_job;

  project::Id m_watchRun = 0;
  bool m_followNewest = true;  // watch whichever run is newest until the user picks one
  std::int64_t m_lastStatRow = 0;
  std::int64_t m_lastBestRow = 0;
  project::BestRecord m_latestBest;  // the newest new best loaded
  /// The filter the page previews, applies and reports: while the watched run runs, its newest
  /// new best; once it does not, its final filter (finalBestOfRun: what export and
  /// `evolve apply` use, the new best with the best validation MCC by default).
  project::BestRecord m_shownBest;
  /// m_shownBest's object filter as the status line shows it (" · objects: ..."), or empty.
  QString m_shownObjects;
  bool m_shownIsFinal = false;
  std::int64_t m_shownForRow = -1;  // m_lastBestRow when m_shownBest was chosen
  bool m_previewPending = false;
  int m_previewCount = 0;
  std::int64_t m_lastEvaluations = 0;
  std::int64_t m_watchSkipped = 0;      // skipped offspring of the watched (finished) run
  int m_datasetValidation = -1;         // validation images of the current class's dataset
  double m_lastSeconds = 0.0;
  double m_evalRate = 0.0;
  int m_tick = 0;
  QByteArray m_svg;
  std::vector<PreviewRow> m_rowsShown;
  QString m_problem;
  QString m_runNote;  // why the watched run cannot be resumed (engine version), else empty
  QString m_note;     // showNote's text until the user's next action, else empty
  QString m_runStatus;
  bool m_watchHasValidation = true;  // the watched run has validation images
  bool m_watchOutOfFold = false;     // its vote is validated out of fold (--group-data folds)
  QFutureWatcher<Result<BestPreview>>* m_previewWatcher = nullptr;

  QTimer* m_timer = nullptr;
  QLabel* m_message = nullptr;
  QLabel* m_status = nullptr;
  QComboBox* m_class = nullptr;
  /// The fields built from cgp::settings(), one per setting.
  std::vector<std::pair<const cgp::Setting*, QWidget*>> m_settingFields;
  QSpinBox* m_islands = nullptr;         ///< the "islands" field of m_settingFields
  QSpinBox* m_maxEvaluations = nullptr;  ///< the "maxEvaluations" field
  QLineEdit* m_workingSize = nullptr;
  QCheckBox* m_allowNoValidation = nullptr;
  QListWidget* m_functions = nullptr;
  QPushButton* m_start = nullptr;
  QPushButton* m_pause = nullptr;
  QPushButton* m_resume = nullptr;
  QPushButton* m_stop = nullptr;
  QPushButton* m_export = nullptr;
  QPushButton* m_apply = nullptr;
  QComboBox* m_xAxis = nullptr;
  QCheckBox* m_confusionMode = nullptr;
  QTabWidget* m_tabs = nullptr;
  FitnessChart* m_chart = nullptr;
  ResultGrid* m_grid = nullptr;
  QPlainTextEdit* m_code = nullptr;
  GraphView* m_graph = nullptr;
  QLabel* m_graphNote = nullptr;
  QTableWidget* m_runs = nullptr;
  QComboBox* m_applyTarget = nullptr;
  /// Figures of running runs not watched here, read incrementally for the runs table.
  struct LiveFigures {
    std::int64_t statRow = 0, bestRow = 0;
    double evaluations = -1, trainMcc = -1, validationMcc = -1;
  };
  std::map<project::Id, LiveFigures> m_live;
  ResultGrid* m_appliedGrid = nullptr;
  QWidget* m_appliedTab = nullptr;
  bool m_closeFilterInstalled = false;
};

}  // namespace handeye::evolution
