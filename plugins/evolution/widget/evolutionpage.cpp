#include "evolutionpage.h"

#include "fitnesschart.h"
#include "graphview.h"
#include "resultgrid.h"
#include "runartefacts.h"
#include "runcontroller.h"

#include <handeye/cgp/evolution.h>
#include <handeye/cgp/genome.h>
#include <handeye/cgp/objects.h>
#include <handeye/cgp/settings.h>
#include <handeye/imaging/imaging.h>

#include <cgpruntime.h>

#include <QApplication>
#include <QCheckBox>
#include <QCloseEvent>
#include <QComboBox>
#include <QCoreApplication>
#include <QDialog>
#include <QDoubleSpinBox>
#include <QFileDialog>
#include <QFontDatabase>
#include <QFormLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QLineEdit>
#include <QListWidget>
#include <QMessageBox>
#include <QPlainTextEdit>
#include <QProcess>
#include <QPushButton>
#include <QScrollArea>
#include <QSpinBox>
#include <QSplitter>
#include <QStyle>
#include <QTabWidget>
#include <QTableWidget>
#include <QThread>
#include <QTimer>
#include <QVBoxLayout>
#include <QtConcurrent/QtConcurrent>

#include <algorithm>
#include <chrono>
#include <thread>
#include <string_view>

namespace handeye::evolution {

using project::Id;

namespace {

QString qs(const std::string& s) { return QString::fromStdString(s); }

QSpinBox* spin(int lo, int hi, int value, const QString& tip, QWidget* parent) {
  auto* s = new QSpinBox(parent);
  s->setRange(lo, hi);
  s->setValue(value);
  s->setToolTip(tip);
  s->setGroupSeparatorShown(true);
  return s;
}

QDoubleSpinBox* dspin(double lo, double hi, double value, int decimals, const QString& tip,
                      QWidget* parent) {
  auto* s = new QDoubleSpinBox(parent);
  s->setRange(lo, hi);
  s->setDecimals(decimals);
  s->setValue(value);
  s->setToolTip(tip);
  return s;
}

}  // namespace

EvolutionPage::EvolutionPage(api::HostContext* host, QWidget* parent)
    : QWidget(parent), m_host(host) {
  buildUi();
  m_previewWatcher = new QFutureWatcher<Result<BestPreview>>(this);
  connect(m_previewWatcher, &QFutureWatcherBase::finished, this, &EvolutionPage::showPreview);
  m_timer = new QTimer(this);
  m_timer->setInterval(250);  // >= 4 refreshes a second
  connect(m_timer, &QTimer::timeout, this, &EvolutionPage::poll);
  m_timer->start();
  if (m_host) {
    connect(m_host, &api::HostContext::projectChanged, this, &EvolutionPage::onProjectChanged);
    onProjectChanged(m_host->projectPath());
  } else {
    onProjectChanged({});
  }
}

EvolutionPage::~EvolutionPage() {
  m_timer->stop();
  pauseAndWait();
  m_previewWatcher->waitForFinished();
}

void EvolutionPage::pauseAndWait() {
  // A run started here must not outlive the controller it runs on: pause it at its next
  // checkpoint (resumable) and wait for the worker to return.
  if (m_controller && m_controller->isRunning()) {
    m_controller->requestPause();
    while (m_controller->isRunning())
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

void EvolutionPage::buildUi() {
  auto* root = new QVBoxLayout(this);
  m_message = new QLabel(this);
  m_message->setObjectName("evolutionMessage");
  m_message->setWordWrap(true);
  m_message->hide();
  root->addWidget(m_message);

  auto* splitter = new QSplitter(Qt::Horizontal, this);
  root->addWidget(splitter, 1);

  // ---- settings (left) ----
  // The settings scroll when the window is low (1024x700): they never make the window taller.
  // The run buttons stay below the scrolling part, always in view.
  auto* leftPane = new QWidget(splitter);
  auto* paneLayout = new QVBoxLayout(leftPane);
  paneLayout->setContentsMargins(0, 0, 0, 0);
  auto* leftScroll = new QScrollArea(leftPane);
  paneLayout->addWidget(leftScroll, 1);
  leftScroll->setObjectName(QStringLiteral("settingsScroll"));
  leftScroll->setWidgetResizable(true);
  leftScroll->setFrameShape(QFrame::NoFrame);
  leftScroll->setHorizontalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
  auto* left = new QWidget(leftScroll);
  auto* ll = new QVBoxLayout(left);
  auto* settings = new QGroupBox(tr("Run settings"), left);
  auto* form = new QFormLayout(settings);
  m_class = new QComboBox(settings);
  m_class->setToolTip(tr("Label class to evolve a filter for: images with a mask of this class "
                         "are the dataset, split by their role (train / validation)"));
  form->addRow(tr("Class"), m_class);
  // One row per engine setting, derived from cgp::settings() (the CLI's options come from the
  // same table): range, default and tooltip (help and the paper's value).
  const cgp::EvolveParams defaults;
  for (const cgp::Setting& st : cgp::settings()) {
    QString tip = QString::fromUtf8(st.help);
    tip[0] = tip[0].toUpper();
    if (*st.paper) tip += tr(" (paper: %1)").arg(QString::fromUtf8(st.paper));
    const QString value = qs(cgp::settingText(defaults, st));
    QWidget* field = nullptr;
    if (st.isChoice()) {
      auto* box = new QComboBox(settings);
      for (const char* c : st.choices) box->addItem(QString::fromLatin1(c));
      box->setCurrentText(value);
      box->setToolTip(tip);
      field = box;
    } else if (st.isInteger()) {
      const double top = std::min(st.max, 2147483647.0);
      field = spin(int(st.min), int(top), value.toInt(), tip, settings);
    } else {
      field = dspin(st.min, st.max, value.toDouble(), st.max > 10 ? 1 : 4, tip, settings);
    }
    field->setObjectName(QString::fromLatin1(st.key));
    form->addRow(QString::fromUtf8(st.label), field);
    m_settingFields.emplace_back(&st, field);
    if (std::string_view(st.key) == "islands") m_islands = qobject_cast<QSpinBox*>(field);
    if (std::string_view(st.key) == "maxEvaluations") m_maxEvaluations = qobject_cast<QSpinBox*>(field);
  }
  m_workingSize = new QLineEdit(settings);
  m_workingSize->setPlaceholderText(tr("native"));
  m_workingSize->setToolTip(tr("Working resolution WxH the filter is evolved at (empty = the images' own size)"));
  form->addRow(tr("Working size"), m_workingSize);
  m_allowNoValidation = new QCheckBox(tr("allow no validation images"), settings);
  m_allowNoValidation->setToolTip(tr("Run even when no image is marked validation (results are then unchecked on unseen data)"));
  form->addRow(QString(), m_allowNoValidation);
  ll->addWidget(settings);

  auto* fnBox = new QGroupBox(tr("Function set (Table I)"), left);
  auto* fl = new QVBoxLayout(fnBox);
  m_functions = new QListWidget(fnBox);
  m_functions->setToolTip(tr("Functions evolution may use; all are on by default"));
  for (int i = 0; i < cgprt::functionCount(); ++i) {
    auto* item = new QListWidgetItem(QString::fromLatin1(cgprt::functions()[i].name), m_functions);
    item->setFlags(item->flags() | Qt::ItemIsUserCheckable);
    item->setCheckState(Qt::Checked);
  }
  fl->addWidget(m_functions);
  ll->addWidget(fnBox, 1);

  auto* buttons = new QGridLayout();
  m_start = new QPushButton(tr("Start"), left);
  m_start->setToolTip(tr("Start a new run with these settings"));
  m_pause = new QPushButton(tr("Pause"), left);
  m_pause->setToolTip(tr("Pause at the next checkpoint (resumable)"));
  m_resume = new QPushButton(tr("Resume"), left);
  m_resume->setToolTip(tr("Resume the selected paused run from its last checkpoint"));
  m_stop = new QPushButton(tr("Stop"), left);
  m_stop->setToolTip(tr("Stop the run at the next checkpoint and store its best filter (Resume can still continue it)"));
  m_export = new QPushButton(tr("Export…"), left);
  m_export->setToolTip(tr("Export the watched run's best filter as a C++ folder (as `evolve export`)"));
  m_apply = new QPushButton(tr("Apply"), left);
  m_apply->setToolTip(tr("Apply the watched run's best filter to the images chosen beside: project "
                         "images are shown in the 'Applied' tab, image files are saved as masks"));
  m_applyTarget = new QComboBox(left);
  m_applyTarget->addItems({tr("to unused project images"), tr("to validation images"),
                           tr("to all project images"), tr("to image files…")});
  m_applyTarget->setObjectName(QStringLiteral("applyTarget"));
  buttons->addWidget(m_start, 0, 0);
  buttons->addWidget(m_pause, 0, 1);
  buttons->addWidget(m_resume, 1, 0);
  buttons->addWidget(m_stop, 1, 1);
  buttons->addWidget(m_export, 2, 0);
  buttons->addWidget(m_apply, 3, 0);
  buttons->addWidget(m_applyTarget, 3, 1);
  paneLayout->addLayout(buttons);
  connect(m_start, &QPushButton::clicked, this, &EvolutionPage::startRun);
  connect(m_pause, &QPushButton::clicked, this, &EvolutionPage::pauseRun);
  connect(m_resume, &QPushButton::clicked, this, [this] { resumeRun(selectedRun() ? selectedRun() : m_watchRun); });
  connect(m_stop, &QPushButton::clicked, this, &EvolutionPage::stopRun);
  connect(m_export, &QPushButton::clicked, this, &EvolutionPage::exportRun);
  connect(m_apply, &QPushButton::clicked, this, &EvolutionPage::applyToImages);
  connect(m_class, &QComboBox::currentTextChanged, this, [this] { checkDataset(); });
  connect(m_allowNoValidation, &QCheckBox::toggled, this, [this] { checkDataset(); });
  left->setMinimumWidth(260);
  leftScroll->setWidget(left);
  // As wide as the settings need: the panel scrolls up and down, never sideways.
  leftScroll->setMinimumWidth(left->minimumSizeHint().width() +
                              leftScroll->style()->pixelMetric(QStyle::PM_ScrollBarExtent) + 4);

  // ---- results (right) ----
  auto* right = new QWidget(splitter);
  auto* rl = new QVBoxLayout(right);
  auto* bar = new QHBoxLayout();
  m_status = new QLabel(tr("no run"), right);
  m_status->setObjectName("evolutionStatus");
  // The status line grows with the run's figures; it must never widen the window.
  m_status->setWordWrap(true);
  m_status->setSizePolicy(QSizePolicy::Ignored, QSizePolicy::Preferred);
  bar->addWidget(m_status, 1);
  m_xAxis = new QComboBox(right);
  m_xAxis->addItems({tr("over generations"), tr("over evaluations")});
  m_xAxis->setToolTip(tr("X axis of the fitness chart"));
  bar->addWidget(m_xAxis);
  m_confusionMode = new QCheckBox(tr("Fig. 5 colours"), right);
  m_confusionMode->setToolTip(tr("Overlay column: green true positive, red false negative, blue false positive"));
  bar->addWidget(m_confusionMode);
  rl->addLayout(bar);

  auto* vsplit = new QSplitter(Qt::Vertical, right);
  m_chart = new FitnessChart(vsplit);
  m_tabs = new QTabWidget(vsplit);
  auto* gridScroll = new QScrollArea(m_tabs);
  m_grid = new ResultGrid(gridScroll);
  gridScroll->setWidget(m_grid);
  gridScroll->setWidgetResizable(true);
  m_tabs->addTab(gridScroll, tr("Best on images (Fig. 2)"));
  auto* appliedScroll = new QScrollArea(m_tabs);
  m_appliedGrid = new ResultGrid(appliedScroll);
  appliedScroll->setWidget(m_appliedGrid);
  appliedScroll->setWidgetResizable(true);
  m_appliedTab = appliedScroll;
  m_tabs->addTab(appliedScroll, tr("Applied"));

  auto* program = new QSplitter(Qt::Horizontal, m_tabs);
  m_code = new QPlainTextEdit(program);
  m_code->setReadOnly(true);
  m_code->setLineWrapMode(QPlainTextEdit::NoWrap);  // code keeps its lines; scroll sideways
  m_code->setFont(QFontDatabase::systemFont(QFontDatabase::FixedFont));
  m_code->setPlaceholderText(tr("the readable C++ of the current best appears here"));
  auto* graphBox = new QWidget(program);
  auto* gl = new QVBoxLayout(graphBox);
  m_graphNote = new QLabel(tr("graph of the active nodes (Fig. 9)"), graphBox);
  m_graph = new GraphView(graphBox);
  m_graph->setObjectName(QStringLiteral("graphView"));
  gl->addWidget(m_graphNote);
  gl->addWidget(m_graph, 1);
  m_tabs->addTab(program, tr("Program"));

  auto* runsBox = new QWidget(m_tabs);
  auto* runsLayout = new QVBoxLayout(runsBox);
  m_runs = new QTableWidget(0, 8, runsBox);
  m_runs->setHorizontalHeaderLabels({tr("run"), tr("status"), tr("class"), tr("seed"),
                                     tr("evaluations"), tr("train MCC"), tr("val MCC"), tr("created")});
  m_runs->setSelectionBehavior(QAbstractItemView::SelectRows);
  m_runs->setSelectionMode(QAbstractItemView::SingleSelection);
  m_runs->setEditTriggers(QAbstractItemView::NoEditTriggers);
  m_runs->horizontalHeader()->setStretchLastSection(true);
  m_runs->verticalHeader()->hide();
  runsLayout->addWidget(m_runs);
  auto* runButtons = new QHBoxLayout();
  auto* open = new QPushButton(tr("Open (replay curve)"), runsBox);
  auto* compare = new QPushButton(tr("Compare with watched run"), runsBox);
  runButtons->addWidget(open);
  runButtons->addWidget(compare);
  runButtons->addStretch();
  runsLayout->addLayout(runButtons);
  m_tabs->addTab(runsBox, tr("Runs"));
  open->setObjectName(QStringLiteral("openRun"));
  connect(open, &QPushButton::clicked, this, [this] {
    if (const Id r = selectedRun()) watchRun(r);
  });
  connect(m_runs, &QTableWidget::cellDoubleClicked, this, [this](int row, int) {
    if (auto* item = m_runs->item(row, 0)) watchRun(item->text().toLongLong());
  });
  connect(m_runs, &QTableWidget::itemSelectionChanged, this, [this] { updateButtons(); });
  connect(compare, &QPushButton::clicked, this, &EvolutionPage::compareSelected);
  rl->addWidget(vsplit, 1);
  splitter->setStretchFactor(1, 1);

  connect(m_xAxis, &QComboBox::currentIndexChanged, this,
          [this](int i) { m_chart->setOverEvaluations(i == 1); });
  connect(m_confusionMode, &QCheckBox::toggled, m_grid, &ResultGrid::setConfusionMode);
  connect(m_confusionMode, &QCheckBox::toggled, m_appliedGrid, &ResultGrid::setConfusionMode);
  connect(m_grid, &ResultGrid::rowActivated, this, &EvolutionPage::showRowLarge);
  updateButtons();
}

void EvolutionPage::setMessage(const QString& text, bool error) {
  m_message->setText(text);
  m_message->setStyleSheet(error ? "QLabel { background: #fde2e1; color: #8a1f11; padding: 6px; }"
                                 : "QLabel { background: #e6f0fb; color: #123; padding: 6px; }");
  m_message->setVisible(!text.isEmpty());
}

void EvolutionPage::showNote(const QString& text) {
  m_note = text;
  setMessage(text, true);
}

void EvolutionPage::clearNote() {
  if (m_note.isEmpty()) return;
  m_note.clear();
  if (m_problem.isEmpty()) setMessage(m_runNote, true);
}

void EvolutionPage::onProjectChanged(const QString& path) {
  pauseAndWait();  // the run of the previous project stays resumable
  m_note.clear();
  m_projectPath = path;
  m_project.reset();
  m_controller.reset();
  m_watchRun = 0;
  m_followNewest = true;
  forgetWatchedRows();
  m_chart->clear();
  m_grid->setRows({});
  m_code->clear();
  m_svg.clear();
  m_runs->setRowCount(0);
  m_live.clear();
  m_runNote.clear();
  if (path.isEmpty()) {
    m_problem = tr("Open or create a project first (File menu).");
    setMessage(m_problem, false);
    updateButtons();
    return;
  }
  auto opened = project::Project::open(path.toStdString(), true);
  if (!opened) {
    m_problem = qs(opened.error().message);
    setMessage(m_problem, true);
    updateButtons();
    return;
  }
  m_project = std::move(*opened);
  m_controller = std::make_unique<RunController>(path.toStdString());
  refreshClasses();
  refreshRuns();
  checkDataset();
  poll();
}

void EvolutionPage::refreshClasses() {
  if (!m_project) return;
  auto classes = m_project->classes();
  if (!classes) return;
  const QString current = m_class->currentText();
  QStringList names;
  QString firstWithMasks;
  for (const auto& c : *classes) {
    names << qs(c.name);
    auto masks = m_project->latestMasks(c.id);
    if (firstWithMasks.isEmpty() && masks && !masks->empty()) firstWithMasks = qs(c.name);
  }
  QStringList existing;
  for (int i = 0; i < m_class->count(); ++i) existing << m_class->itemText(i);
  if (existing == names) return;
  QSignalBlocker block(m_class);
  m_class->clear();
  m_class->addItems(names);
  const QString pick = names.contains(current) ? current : firstWithMasks;
  if (!pick.isEmpty()) m_class->setCurrentText(pick);
}

void EvolutionPage::checkDataset() {
  m_problem.clear();
  if (!m_project) return;
  const std::string cls = m_class->currentText().toStdString();
  int train = 0, validation = 0;
  if (!cls.empty()) {
    auto c = m_project->classByName(cls);
    if (c && c->has_value()) {
      auto masks = m_project->latestMasks((*c)->id);
      if (masks)
        for (const auto& m : *masks) {
          auto info = m_project->image(m.imageId);
          if (!info) continue;
          if (info->role == project::Role::Train) ++train;
          if (info->role == project::Role::Validation) ++validation;
        }
    }
  }
  m_datasetValidation = validation;
  if (m_class->count() == 0 || (train == 0 && validation == 0))
    m_problem = tr("No image has a mask%1 yet: label at least one training image in the "
                   "Labeler page, then come back to evolve a filter.")
                    .arg(cls.empty() ? QString() : tr(" of '%1'").arg(qs(cls)));
  else if (train == 0)
    m_problem = tr("All %1 labelled images of '%2' are validation images: mark at least one as "
                   "train in the Labeler (validation images are never used for selection).")
                    .arg(validation)
                    .arg(qs(cls));
  else if (validation == 0 && !m_allowNoValidation->isChecked())
    m_problem = tr("No validation image for '%1': mark one labelled image as validation in the "
                   "Labeler, or tick 'allow no validation images'.")
                    .arg(qs(cls));
  if (!m_problem.isEmpty()) {
    m_note.clear();
    setMessage(m_problem, true);
  } else if (!m_note.isEmpty()) {
    setMessage(m_note, true);
  } else if (!m_runNote.isEmpty()) {
    setMessage(m_runNote, true);
  } else if (m_message->isVisible()) {
    setMessage({}, false);
  }
  updateButtons();
}

QString EvolutionPage::problem() const { return m_problem; }

bool EvolutionPage::isRunning() const { return m_controller && m_controller->isRunning(); }

Id EvolutionPage::selectedRun() const {
  const auto rows = m_runs->selectionModel() ? m_runs->selectionModel()->selectedRows() : QModelIndexList();
  if (rows.isEmpty()) return 0;
  auto* item = m_runs->item(rows.first().row(), 0);
  return item ? item->text().toLongLong() : 0;
}

void EvolutionPage::refreshRuns() {
  if (!m_project) return;
  auto runs = m_project->runs();
  if (!runs) return;
  const Id keep = selectedRun();
  QSignalBlocker block(m_runs);
  const bool rowsChanged = m_runs->rowCount() != static_cast<int>(runs->size());
  m_runs->setRowCount(static_cast<int>(runs->size()));
  int row = 0;
  // Newest first.
  for (auto it = runs->rbegin(); it != runs->rend(); ++it, ++row) {
    const auto& r = *it;
    RunFigures fig = runFigures(r.resultJson);
    if (r.status == "running") {
      // A run that is going has no result yet (or the one of its last pause): show what it
      // has stored so far - the latest generation's evaluations and the newest best.
      if (r.id == m_watchRun && m_lastEvaluations > 0) {
        fig.evaluations = static_cast<double>(m_lastEvaluations);
        if (m_lastBestRow > 0) {
          fig.trainMcc = m_latestBest.trainMcc;
          fig.validationMcc = m_latestBest.validationMcc;
        }
      } else {
        // Another run (another process): read its new rows since the last refresh.
        LiveFigures& live = m_live[r.id];
        if (auto stats = m_project->generationStats(r.id, live.statRow); stats && !stats->empty()) {
          live.statRow = stats->back().rowId;
          live.evaluations = static_cast<double>(stats->back().evaluations);
        }
        if (auto best = m_project->bests(r.id, live.bestRow); best && !best->empty()) {
          live.bestRow = best->back().rowId;
          live.trainMcc = best->back().trainMcc;
          live.validationMcc = best->back().validationMcc;
        }
        if (live.statRow > 0) fig.evaluations = live.evaluations;
        if (live.bestRow > 0) {
          fig.trainMcc = live.trainMcc;
          fig.validationMcc = live.validationMcc;
        }
      }
    }
    const double trainMcc = fig.trainMcc, valMcc = fig.validationMcc, evals = fig.evaluations;
    if (r.id == m_watchRun) {
      m_watchSkipped = fig.skipped > 0 ? static_cast<std::int64_t>(fig.skipped) : 0;
    }
    const QStringList cells = {QString::number(r.id), qs(r.status), qs(r.className),
                               QString::number(r.seed),
                               evals >= 0 ? QString::number(static_cast<qint64>(evals)) : QString("…"),
                               trainMcc >= 0 ? QString::number(trainMcc, 'f', 3) : QString("…"),
                               !runHasValidation(r.datasetJson) ? tr("none")
                               : valMcc >= 0                      ? QString::number(valMcc, 'f', 3)
                                                                  : QString("…"),
                               qs(r.created)};
    for (int c = 0; c < cells.size(); ++c) {
      auto* item = m_runs->item(row, c);
      if (!item) {
        item = new QTableWidgetItem();
        m_runs->setItem(row, c, item);
      }
      item->setText(cells[c]);
      if (r.engineVersion != cgp::kEngineVersion)
        item->setToolTip(tr("written by engine version %1; this build is %2")
                             .arg(qs(r.engineVersion), QString::fromLatin1(cgp::kEngineVersion)));
    }
    if (r.id == keep) m_runs->selectRow(row);
  }
  // Columns fit their text (the creation time in full) when runs come or go, not every second:
  // the growing evaluation counts would make them jitter.
  if (rowsChanged) m_runs->resizeColumnsToContents();
  if (m_followNewest && !runs->empty()) {
    // Prefer a run that is going (this page's or another process's), else the newest.
    Id pick = 0;
    const Id active = m_controller ? m_controller->activeRun() : 0;
    if (active) pick = active;
    for (auto it = runs->rbegin(); !pick && it != runs->rend(); ++it)
      if (it->status == "running") pick = it->id;
    if (!pick) pick = runs->back().id;
    if (pick != m_watchRun) {
      m_watchRun = pick;
      forgetWatchedRows();
      m_chart->clear();
      // Show the watched run's class and settings (the next Start evolves the same task).
      (void)showRunSettings(pick);
    }
  }
  QString note;
  for (const auto& r : *runs)
    if (r.id == m_watchRun) {
      m_runStatus = qs(r.status);
      m_watchHasValidation = runHasValidation(r.datasetJson);
      m_watchOutOfFold = runValidatesOutOfFold(r.settingsJson);
      if (r.engineVersion != cgp::kEngineVersion)
        note = tr("Run %1 was written by engine version %2; this build is %3. Its curve is "
                  "shown, but it cannot be resumed: start a new run.")
                   .arg(r.id)
                   .arg(qs(r.engineVersion), QString::fromLatin1(cgp::kEngineVersion));
    }
  if (note != m_runNote) {
    m_runNote = note;
    // A dataset problem is the more urgent message; otherwise the note about the watched run.
    if (m_problem.isEmpty() && m_note.isEmpty()) setMessage(m_runNote, true);
  }
  updateButtons();
}

bool EvolutionPage::showRunSettings(Id run) {
  if (!m_project || isRunning()) return false;
  auto r = m_project->run(run);
  if (!r) return false;
  if (m_class->findText(qs(r->className)) >= 0) m_class->setCurrentText(qs(r->className));
  auto params = cgp::paramsFromJson(r->settingsJson);
  if (!params) return true;  // an older run's settings: the class is what matters
  for (const auto& [st, field] : m_settingFields) {
    const QString value = qs(cgp::settingText(*params, *st));
    if (auto* box = qobject_cast<QComboBox*>(field))
      box->setCurrentText(value);
    else if (auto* sp = qobject_cast<QSpinBox*>(field))
      sp->setValue(value.toInt());
    else if (auto* dsp = qobject_cast<QDoubleSpinBox*>(field))
      dsp->setValue(value.toDouble());
  }
  const cv::Size w = params->workingSize;
  m_workingSize->setText(w.width > 0 && w.height > 0 ? QStringLiteral("%1x%2").arg(w.width).arg(w.height)
                                                     : QString());
  const bool all = params->functions.empty();
  for (int i = 0; i < m_functions->count(); ++i) {
    const std::string name = m_functions->item(i)->text().toStdString();
    const bool on = all || std::find(params->functions.begin(), params->functions.end(), name) !=
                               params->functions.end();
    m_functions->item(i)->setCheckState(on ? Qt::Checked : Qt::Unchecked);
  }
  checkDataset();
  return true;
}

void EvolutionPage::watchRun(Id run) {
  (void)showRunSettings(run);
  m_followNewest = false;
  m_watchRun = run;
  // Its status now, not at the next run-list refresh: it decides which filter is shown.
  if (m_project)
    if (auto r = m_project->run(run)) m_runStatus = qs(r->status);
  forgetWatchedRows();
  m_lastEvaluations = 0;
  m_evalRate = 0.0;
  m_chart->clear();
  m_grid->setRows({});
  m_code->clear();
  poll();
}

void EvolutionPage::poll() {
  if (!m_project) return;
  // Every second: the run list, classes and the dataset check (cheap queries).
  if (m_tick++ % 4 == 0) {
    refreshClasses();
    refreshRuns();
    if (!isRunning()) checkDataset();
  }
  // The run thread starts and ends asynchronously: keep Start / Pause / Stop / Resume current.
  updateButtons();
  if (!m_watchRun) {
    updateStatusLine();
    return;
  }
  auto stats = m_project->generationStats(m_watchRun, m_lastStatRow);
  if (stats && !stats->empty()) {
    m_chart->addStats(*stats);
    m_lastStatRow = stats->back().rowId;
    const auto& last = stats->back();
    const double dt = last.seconds - m_lastSeconds;
    if (m_lastEvaluations > 0 && dt > 0.05 && last.evaluations > m_lastEvaluations)
      m_evalRate = static_cast<double>(last.evaluations - m_lastEvaluations) / dt;
    m_lastEvaluations = last.evaluations;
    m_lastSeconds = last.seconds;
  }
  auto bests = m_project->bests(m_watchRun, m_lastBestRow);
  if (bests && !bests->empty()) {
    // The watched run may have changed since the last run-list refresh.
    if (auto watched = m_project->run(m_watchRun)) {
      m_watchHasValidation = runHasValidation(watched->datasetJson);
      m_watchOutOfFold = runValidatesOutOfFold(watched->settingsJson);
    }
    m_chart->addBests(*bests, m_watchHasValidation);
    m_lastBestRow = bests->back().rowId;
    m_latestBest = bests->back();
  }
  updateShownBest();
  updateStatusLine();
}

void EvolutionPage::forgetWatchedRows() {
  m_lastStatRow = m_lastBestRow = 0;
  m_shownBest = project::BestRecord{};
  m_shownObjects.clear();
  m_shownForRow = -1;
}

void EvolutionPage::updateShownBest() {
  if (m_lastBestRow == 0) return;
  const bool final = m_runStatus != QLatin1String("running");
  if (final == m_shownIsFinal && m_shownForRow == m_lastBestRow && m_shownBest.rowId != 0) return;
  project::BestRecord shown = m_latestBest;
  if (final && m_project)
    if (auto f = finalBestOfRun(*m_project, m_watchRun)) shown = *f;
  m_shownIsFinal = final;
  m_shownForRow = m_lastBestRow;
  if (shown.rowId != m_shownBest.rowId) {
    m_shownBest = shown;
    // A final row's object filter (EvolveParams::objects): its figures are of the filtered masks.
    m_shownObjects.clear();
    if (m_shownBest.island == cgp::kEnsembleIsland)
      if (auto genome = cgp::fromJson(m_shownBest.genomeJson); genome && genome->objects.active())
        m_shownObjects = tr(" · objects: %1").arg(QString::fromStdString(cgp::describeObjects(genome->objects)));
    requestPreview(m_watchRun, m_shownBest);
  }
}

void EvolutionPage::requestPreview(Id run, const project::BestRecord& best) {
  if (m_previewWatcher->isRunning()) {
    m_previewPending = true;  // computed again when the running one finishes
    return;
  }
  m_previewPending = false;
  const std::filesystem::path file = m_projectPath.toStdString();
  const std::string genome = best.genomeJson;
  const std::int64_t rowId = best.rowId;
  m_previewWatcher->setFuture(QtConcurrent::run([file, run, genome, rowId]() -> Result<BestPreview> {
    auto p = makeBestPreview(file, run, genome, true);
    if (p) p->bestRowId = rowId;
    return p;
  }));
}

void EvolutionPage::showPreview() {
  Result<BestPreview> result = m_previewWatcher->result();
  if (m_previewPending) requestPreview(m_watchRun, m_shownBest);
  if (!result) {
    m_graphNote->setText(tr("cannot show the best: %1").arg(qs(result.error().message)));
    return;
  }
  if (result->runId != m_watchRun) return;  // the user moved on to another run
  m_rowsShown = result->rows;
  m_grid->setRows(m_rowsShown);
  m_code->setPlainText(qs(result->code));
  if (!result->svg.empty()) {
    m_svg = QByteArray::fromStdString(result->svg);
    if (m_graph->load(m_svg))
      m_graphNote->setText(tr("graph of the active nodes (Fig. 9), best of run %1 (wheel zooms)").arg(result->runId));
    else
      m_graphNote->setText(tr("graph not drawn: the SVG of run %1's best does not parse").arg(result->runId));
  } else {
    m_graphNote->setText(tr("graph not drawn: %1").arg(qs(result->graphError)));
  }
  ++m_previewCount;
  emit previewShown();
}

void EvolutionPage::showRowLarge(int row) {
  if (row < 0 || row >= static_cast<int>(m_rowsShown.size())) return;
  const PreviewRow& r = m_rowsShown[static_cast<std::size_t>(row)];
  auto* dlg = new QDialog(this);
  dlg->setAttribute(Qt::WA_DeleteOnClose);
  dlg->setWindowTitle(tr("%1 — MCC %2").arg(qs(r.name)).arg(r.mcc, 0, 'f', 3));
  auto* l = new QHBoxLayout(dlg);
  const cv::Mat* cells[] = {&r.input, &r.truth, &r.output, &r.thresholded,
                            m_grid->confusionMode() ? &r.confusion : &r.overlay};
  for (const cv::Mat* m : cells) {
    auto* label = new QLabel(dlg);
    label->setPixmap(QPixmap::fromImage(toQImage(*m)));
    l->addWidget(label);
  }
  dlg->show();
}

void EvolutionPage::updateStatusLine() {
  if (!m_watchRun) {
    m_status->setText(tr("no run yet — press Start"));
    return;
  }
  QString text = tr("run %1 · %2").arg(m_watchRun).arg(m_runStatus.isEmpty() ? tr("…") : m_runStatus);
  if (m_lastEvaluations > 0) {
    text += tr(" · %1 evaluations").arg(m_lastEvaluations);
    // Skipped offspring (no gene that matters changed) are never evaluations: shown apart.
    const std::int64_t skipped =
        m_controller && m_controller->activeRun() == m_watchRun ? m_controller->activeSkipped() : m_watchSkipped;
    if (skipped > 0) text += tr(" (+%1 unchanged, skipped)").arg(skipped);
  }
  if (m_evalRate > 0 && m_runStatus == "running") text += tr(" · %1 evaluations/s").arg(m_evalRate, 0, 'f', 0);
  if (m_shownBest.rowId != 0) {
    // A run that is not running reports its final filter (what Apply and Export use).
    text += (m_shownIsFinal ? tr(" · final filter: fitness %1 · train MCC %2")
                            : tr(" · best fitness %1 · train MCC %2"))
                .arg(m_shownBest.trainFitness, 0, 'f', 4)
                .arg(m_shownBest.trainMcc, 0, 'f', 3);
    // A run without validation images has no validation MCC (stored as 0): say so.
    // The vote of groups on folds: its validation figure is out of fold (bestpreview.h).
    const bool outOfFold = m_watchOutOfFold && m_shownBest.island == cgp::kEnsembleIsland;
    text += !m_watchHasValidation ? tr(" · validation: none")
            : outOfFold           ? tr(" · out-of-fold MCC %1").arg(m_shownBest.validationMcc, 0, 'f', 3)
                                  : tr(" · validation MCC %1").arg(m_shownBest.validationMcc, 0, 'f', 3);
    text += m_shownObjects;
  }
  m_status->setText(text);
}

void EvolutionPage::updateButtons() {
  const bool running = isRunning();
  const bool haveProject = m_project != nullptr;
  m_start->setEnabled(haveProject && !running && m_problem.isEmpty());
  m_pause->setEnabled(running);
  m_stop->setEnabled(running);
  const Id candidate = selectedRun() ? selectedRun() : m_watchRun;
  bool resumable = false;
  if (haveProject && !running && candidate) {
    auto r = m_project->run(candidate);
    // A stopped run keeps its last checkpoint too: it can be continued like a paused one.
    resumable = r && (r->status == "paused" || r->status == "stopped") &&
                r->engineVersion == cgp::kEngineVersion;
  }
  m_resume->setEnabled(resumable);
  m_export->setEnabled(haveProject && m_lastBestRow > 0);
  m_apply->setEnabled(haveProject && m_lastBestRow > 0);
}

void EvolutionPage::launchJob(const QString& title, std::function<QString(api::Job&)> work) {
  if (!m_host || !m_host->jobs()) return;
  if (!m_closeFilterInstalled && window()) {
    window()->installEventFilter(this);
    m_closeFilterInstalled = true;
  }
  m_job = m_host->jobs()->start(title, std::move(work));
  connect(m_job, &api::Job::finished, this, [this](bool ok, const QString& message) {
    if (!ok && !message.isEmpty()) showNote(message);
    refreshRuns();
    poll();
    updateButtons();
    // The host says "<job> finished" for every job that returns; a run that returns may as
    // well be paused or stopped: say which (this message follows the host's).
    if (ok && m_host && m_project && m_watchRun) {
      if (auto r = m_project->run(m_watchRun)) {
        const QString status = qs(r->status);
        m_host->showStatus(status == "paused"    ? tr("run %1 paused (Resume continues it)").arg(m_watchRun)
                           : status == "stopped" ? tr("run %1 stopped (Resume continues it)").arg(m_watchRun)
                                                 : tr("run %1 %2").arg(m_watchRun).arg(status));
      }
    }
  });
  m_followNewest = true;
  QTimer::singleShot(50, this, [this] { refreshRuns(); updateButtons(); });
}

void EvolutionPage::startRun() {
  if (!m_controller || isRunning()) return;
  clearNote();
  checkDataset();
  if (!m_problem.isEmpty()) return;
  RunRequest request;
  request.className = m_class->currentText().toStdString();
  request.allowNoValidation = m_allowNoValidation->isChecked();
  cgp::EvolveParams& p = request.params;
  for (const auto& [st, field] : m_settingFields) {
    std::string text;
    if (auto* box = qobject_cast<QComboBox*>(field))
      text = box->currentText().toStdString();
    else if (auto* sp = qobject_cast<QSpinBox*>(field))
      text = std::to_string(sp->value());
    else if (auto* dsp = qobject_cast<QDoubleSpinBox*>(field))
      text = QString::number(dsp->value(), 'g', 17).toStdString();
    if (auto r = cgp::setSetting(p, *st, text); !r.ok()) {
      showNote(qs(r.message()));
      return;
    }
  }
  if (!m_workingSize->text().trimmed().isEmpty()) {
    auto size = parseSize(m_workingSize->text().trimmed().toStdString());
    if (!size) {
      showNote(qs(size.error().message));
      return;
    }
    p.workingSize = *size;
  }
  bool all = true;
  std::vector<std::string> names;
  for (int i = 0; i < m_functions->count(); ++i) {
    if (m_functions->item(i)->checkState() == Qt::Checked)
      names.push_back(m_functions->item(i)->text().toStdString());
    else
      all = false;
  }
  if (names.empty()) {
    showNote(tr("Tick at least one function of the function set."));
    return;
  }
  if (!all) p.functions = names;
  setMessage({}, false);
  RunController* ctrl = m_controller.get();
  launchJob(tr("Evolution (%1)").arg(m_class->currentText()), [ctrl, request](api::Job& job) {
    auto r = ctrl->start(request, [&job, ctrl](const RunProgress& progress) {
      job.setProgress(progress.evaluations, progress.maxEvaluations);
      if (job.isCancelRequested()) ctrl->requestStop();
    });
    return r ? QString() : QString::fromStdString(r.error().message);
  });
}

void EvolutionPage::resumeRun(Id run) {
  if (!m_controller || isRunning() || !run) return;
  RunController* ctrl = m_controller.get();
  m_followNewest = false;
  m_watchRun = run;
  launchJob(tr("Evolution (resume run %1)").arg(run), [ctrl, run](api::Job& job) {
    auto r = ctrl->resume(run, [&job, ctrl](const RunProgress& progress) {
      job.setProgress(progress.evaluations, progress.maxEvaluations);
      if (job.isCancelRequested()) ctrl->requestStop();
    });
    return r ? QString() : QString::fromStdString(r.error().message);
  });
  m_followNewest = false;
}

void EvolutionPage::pauseRun() {
  if (isRunning()) m_controller->requestPause();
}

void EvolutionPage::stopRun() {
  if (isRunning()) m_controller->requestStop();
}

void EvolutionPage::exportRun() {
  if (!m_watchRun || m_projectPath.isEmpty()) return;
  const QString dir = QFileDialog::getExistingDirectory(this, tr("Export the best filter into"));
  if (dir.isEmpty()) return;
  auto project = project::Project::open(m_projectPath.toStdString());
  if (!project) {
    QMessageBox::warning(this, tr("Export"), qs(project.error().message));
    return;
  }
  const std::filesystem::path out = std::filesystem::path(dir.toStdString()) /
                                    ("run" + std::to_string(m_watchRun) + "_export");
  auto done = evolution::exportRun(**project, m_watchRun, out, {});
  if (!done)
    QMessageBox::warning(this, tr("Export"), qs(done.error().message));
  else if (m_host)
    m_host->showStatus(tr("exported run %1 to %2").arg(m_watchRun).arg(qs(out.string())));
}

Result<int> EvolutionPage::applyToProjectImages(const std::vector<Id>& images) {
  if (!m_watchRun || m_projectPath.isEmpty() || m_shownBest.rowId == 0)
    return fail("no run with a best filter is shown");
  if (images.empty()) return fail("there are no such images in the project");
  QApplication::setOverrideCursor(Qt::WaitCursor);
  auto rows = applyPreview(m_projectPath.toStdString(), m_watchRun, m_shownBest.genomeJson, images);
  QApplication::restoreOverrideCursor();
  if (!rows) return rows.error();
  m_appliedGrid->setRows(*rows);
  m_tabs->setCurrentWidget(m_appliedTab);
  int withTruth = 0;
  double sum = 0;
  imaging::ObjectErrors objects;
  for (const auto& r : *rows)
    if (r.hasTruth) {
      ++withTruth;
      sum += r.mcc;
      objects += r.objects;
    }
  if (m_host)
    m_host->showStatus(withTruth > 0 ? tr("applied run %1's best to %2 images (mean MCC %3 on the %4 with a mask; "
                                          "%5 of %6 objects found, %7 false)")
                                           .arg(m_watchRun)
                                           .arg(rows->size())
                                           .arg(sum / withTruth, 0, 'f', 3)
                                           .arg(withTruth)
                                           .arg(objects.foundObjects())
                                           .arg(objects.truthObjects)
                                           .arg(objects.falseObjects)
                                     : tr("applied run %1's best to %2 images").arg(m_watchRun).arg(rows->size()));
  return static_cast<int>(rows->size());
}

void EvolutionPage::applyToImages() {
  if (!m_watchRun || m_projectPath.isEmpty()) return;
  clearNote();
  if (m_applyTarget->currentIndex() < 3 && m_project) {
    auto all = m_project->images();
    if (!all) return showNote(qs(all.error().message));
    std::vector<Id> ids;
    for (const auto& info : *all) {
      const int target = m_applyTarget->currentIndex();
      if (target == 2 || (target == 0 && info.role == project::Role::Unused) ||
          (target == 1 && info.role == project::Role::Validation))
        ids.push_back(info.id);
    }
    if (ids.empty() && m_applyTarget->currentIndex() < 2)
      return showNote(tr("Apply: the project has no %1 images (mark some in the Labeler, or choose "
                         "another target beside Apply)")
                          .arg(m_applyTarget->currentIndex() == 0 ? tr("unused") : tr("validation")));
    auto r = applyToProjectImages(ids);
    if (!r) showNote(tr("Apply: %1").arg(qs(r.error().message)));
    return;
  }
  QStringList patterns;
  for (const std::string& e : imaging::imageExtensions()) patterns << QStringLiteral("*.") + qs(e);
  const QStringList files = QFileDialog::getOpenFileNames(this, tr("Images to apply the filter to"), {},
                                                          tr("Images (%1)").arg(patterns.join(' ')));
  if (files.isEmpty()) return;
  const QString dir = QFileDialog::getExistingDirectory(this, tr("Write masks into"));
  if (dir.isEmpty()) return;
  auto project = project::Project::open(m_projectPath.toStdString(), true);
  if (!project) {
    QMessageBox::warning(this, tr("Apply"), qs(project.error().message));
    return;
  }
  ApplySource source;
  source.runId = m_watchRun;
  std::vector<std::string> images;
  for (const QString& f : files) images.push_back(f.toStdString());
  auto applied = evolution::applyToImages(**project, source, images, dir.toStdString());
  if (!applied)
    QMessageBox::warning(this, tr("Apply"), qs(applied.error().message));
  else if (m_host)
    m_host->showStatus(tr("wrote %1 masks to %2").arg(applied->size()).arg(dir));
}

void EvolutionPage::compareSelected() {
  const Id other = selectedRun();
  if (!other || !m_project) return;
  clearNote();
  auto stats = m_project->generationStats(other, 0);
  if (!stats) {
    showNote(qs(stats.error().message));
    return;
  }
  m_chart->setComparison(tr("run %1: best").arg(other), *stats);
}

bool EvolutionPage::confirmClose() {
  if (!isRunning()) return true;
  QMessageBox box(QMessageBox::Question, tr("A run is going"),
                  tr("Run %1 is still evolving. Stop it, or leave it running headless in the "
                     "background (it continues from its last checkpoint in a separate process)?")
                      .arg(m_controller->activeRun()),
                  QMessageBox::NoButton, this);
  auto* stop = box.addButton(tr("Stop run"), QMessageBox::DestructiveRole);
  auto* leave = box.addButton(tr("Leave running headless"), QMessageBox::AcceptRole);
  box.addButton(QMessageBox::Cancel);
  box.exec();
  const Id run = m_controller->activeRun();
  if (box.clickedButton() == stop) {
    m_controller->requestStop();
  } else if (box.clickedButton() == leave) {
    m_controller->requestPause();
  } else {
    return false;
  }
  // Wait for the worker to store its last epoch; the GUI keeps painting meanwhile.
  while (m_controller->isRunning()) {
    QCoreApplication::processEvents(QEventLoop::AllEvents, 50);
    QThread::msleep(20);
  }
  if (box.clickedButton() == leave && run)
    QProcess::startDetached(QCoreApplication::applicationFilePath(),
                            {"evolve", "resume", m_projectPath, QString::number(run)});
  return true;
}

bool EvolutionPage::eventFilter(QObject* watched, QEvent* event) {
  if (watched == window() && event->type() == QEvent::Close) {
    if (!confirmClose()) {
      event->ignore();
      return true;
    }
  }
  return QWidget::eventFilter(watched, event);
}

}  // namespace handeye::evolution
