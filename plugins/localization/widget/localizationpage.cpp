#include "localizationpage.h"

#include "loclogic.h"
#include "rowsmodel.h"

#include <handeye/common/numbers.h>
#include <handeye/localize/simulator.h>

#include <QComboBox>
#include <QFileDialog>
#include <QFormLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QEvent>
#include <QImage>
#include <QItemSelectionModel>
#include <QLabel>
#include <QLineEdit>
#include <QPainter>
#include <QPixmap>
#include <QPointer>
#include <QPushButton>
#include <QSpinBox>
#include <QSplitter>
#include <QTabWidget>
#include <QTableView>
#include <QTableWidget>
#include <QVBoxLayout>

#include <opencv2/imgproc.hpp>

namespace handeye::localization {

using nlohmann::json;

namespace {

QImage toImage(const cv::Mat& bgr) {
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return QImage(rgb.data, rgb.cols, rgb.rows, int(rgb.step), QImage::Format_RGB888).copy();
}

Result<std::unique_ptr<project::Project>> openProject(const QString& path, bool readOnly) {
  if (path.isEmpty()) return fail("no project is open");
  auto p = project::Project::open(path.toStdString(), readOnly);
  if (!p.ok()) return fail(p.message());
  return std::move(*p);
}

}  // namespace

LocalizationPage::LocalizationPage(api::HostContext* host, QWidget* parent)
    : QWidget(parent), m_host(host) {
  auto* top = new QHBoxLayout;
  m_datasetBox = new QComboBox(this);
  m_datasetBox->setMinimumWidth(160);
  m_filterBox = new QComboBox(this);
  m_filterBox->addItems({"all rows", "train", "test", "relative (Table 3)", "outside limits", "rejected"});
  top->addWidget(new QLabel(tr("Dataset"), this));
  top->addWidget(m_datasetBox);
  top->addWidget(new QLabel(tr("Show"), this));
  top->addWidget(m_filterBox);
  top->addStretch(1);
  m_status = new QLabel(this);
  m_status->setSizePolicy(QSizePolicy::Ignored, QSizePolicy::Preferred);
  m_status->setAlignment(Qt::AlignRight | Qt::AlignVCenter);
  top->addWidget(m_status, 2);

  m_rows = new RowsModel(this);
  m_table = new QTableView(this);
  m_table->setModel(m_rows);
  m_table->setSelectionBehavior(QAbstractItemView::SelectRows);
  m_table->setSelectionMode(QAbstractItemView::SingleSelection);
  m_table->verticalHeader()->hide();
  m_table->horizontalHeader()->setDefaultSectionSize(56);
  m_table->setMinimumWidth(300);

  m_leftImage = new QLabel(this);
  m_rightImage = new QLabel(this);
  for (QLabel* l : {m_leftImage, m_rightImage}) {
    l->setFixedSize(256, 192);  // the 320x240 images, scaled to fit a 1280 wide window
    l->setScaledContents(true);
    l->setAlignment(Qt::AlignCenter);
    l->setStyleSheet("background: #202020; color: #c0c0c0");
    l->setText(tr("select a simulated row"));
  }
  auto* images = new QHBoxLayout;
  images->addWidget(m_leftImage);
  images->addWidget(m_rightImage);
  images->addStretch(1);

  auto* left = new QWidget(this);
  auto* leftLayout = new QVBoxLayout(left);
  leftLayout->setContentsMargins(0, 0, 0, 0);
  leftLayout->addWidget(m_table, 1);
  leftLayout->addLayout(images);

  // Training.
  auto* trainTab = new QWidget(this);
  auto* trainForm = new QFormLayout;
  m_modelBox = new QComboBox(this);
  m_modelBox->addItems({"ann", "ann3", "gp"});
  m_hiddenBox = new QSpinBox(this);
  m_hiddenBox->setRange(0, 256);
  m_hiddenBox->setSpecialValueText(tr("auto"));  // 0: chosen on the held-out training rows (ann)
  m_hiddenBox->setToolTip(tr("Hidden neurons. auto (ann): the size among 5, 10, ..., 30 with the lowest "
                             "error on the held-out part of the training rows."));
  m_hiddenBox->setValue(10);
  m_runsBox = new QSpinBox(this);
  m_runsBox->setRange(1, 100);
  m_runsBox->setValue(10);
  trainForm->addRow(tr("Model"), m_modelBox);
  trainForm->addRow(tr("Hidden neurons"), m_hiddenBox);
  trainForm->addRow(tr("Runs"), m_runsBox);
  m_trainButton = new QPushButton(tr("Train"), this);
  m_train = new QLineSeries(this);
  m_train->setName(tr("training rows"));
  m_validation = new QLineSeries(this);
  m_validation->setName(tr("held-out rows"));
  auto* chart = new QChart;
  chart->addSeries(m_train);
  chart->addSeries(m_validation);
  m_axisX = new QValueAxis(chart);
  m_axisX->setTitleText(tr("epoch"));
  m_axisX->setRange(0, 100);
  m_axisX->setLabelFormat(QStringLiteral("%.0f"));
  m_axisY = new QValueAxis(chart);
  m_axisY->setTitleText(tr("RMSE (cm)"));
  m_axisY->setRange(0, 1);
  // Ticks on round numbers from 0 (addCurvePoint sets their interval as the axes grow).
  for (QValueAxis* a : {m_axisX, m_axisY}) {
    a->setTickType(QValueAxis::TicksDynamic);
    a->setTickAnchor(0.0);
    a->setTickInterval(numbers::niceStep(a->max()));
  }
  m_axisY->setLabelFormat(QStringLiteral("%.1f"));
  chart->addAxis(m_axisX, Qt::AlignBottom);
  chart->addAxis(m_axisY, Qt::AlignLeft);
  for (QLineSeries* s : {m_train, m_validation}) {
    s->attachAxis(m_axisX);
    s->attachAxis(m_axisY);
  }
  chart->setTitle(tr("Error curve"));
  m_chart = new QChartView(chart, this);
  m_chart->setMinimumSize(320, 240);
  auto* trainLayout = new QVBoxLayout(trainTab);
  trainLayout->addLayout(trainForm);
  trainLayout->addWidget(m_trainButton);
  trainLayout->addWidget(m_chart, 1);

  // Evaluation.
  auto* evalTab = new QWidget(this);
  m_evaluateButton = new QPushButton(tr("Evaluate"), this);
  m_evalTable = new QTableWidget(this);
  m_evalTable->setEditTriggers(QAbstractItemView::NoEditTriggers);
  m_scatter = new QLabel(this);
  m_scatter->setAlignment(Qt::AlignCenter);
  // The picture follows the label's size: a label sized by its pixmap would widen the window.
  m_scatter->setSizePolicy(QSizePolicy::Ignored, QSizePolicy::Ignored);
  m_scatter->setMinimumSize(64, 48);
  m_scatter->installEventFilter(this);
  auto* evalLayout = new QVBoxLayout(evalTab);
  evalLayout->addWidget(m_evaluateButton);
  evalLayout->addWidget(m_evalTable, 1);
  m_relativeTable = new QTableWidget(this);
  m_relativeTable->setEditTriggers(QAbstractItemView::NoEditTriggers);
  m_relativeTable->setToolTip(tr("Table 3: estimated |dx|, |dy| (cm) when the block moves by 0, +-1, +-2 cm at a fixed pose"));
  evalLayout->addWidget(m_relativeTable, 1);
  evalLayout->addWidget(m_scatter, 1);

  // Export.
  auto* exportTab = new QWidget(this);
  m_exportDir = new QLineEdit(this);
  m_exportDir->setPlaceholderText(tr("output folder"));
  m_exportButton = new QPushButton(tr("Export the selected model"), this);
  auto* exportLayout = new QVBoxLayout(exportTab);
  auto* exportHelp = new QLabel(tr("JSON and a dependency-free C++ header; networks also as ONNX, "
                                   "GP formulas as text. Inputs: raw v0..v12; output: metres."), this);
  exportHelp->setWordWrap(true);
  exportLayout->addWidget(exportHelp);
  exportLayout->addWidget(m_exportDir);
  exportLayout->addWidget(m_exportButton);
  exportLayout->addStretch(1);

  m_tabs = new QTabWidget(this);
  m_tabs->addTab(trainTab, tr("Training"));
  m_tabs->addTab(evalTab, tr("Evaluation"));
  m_tabs->addTab(exportTab, tr("Export"));

  auto* split = new QSplitter(this);
  split->addWidget(left);
  split->addWidget(m_tabs);
  split->setStretchFactor(0, 3);
  split->setStretchFactor(1, 2);
  auto* layout = new QVBoxLayout(this);
  layout->addLayout(top);
  layout->addWidget(split, 1);

  connect(m_datasetBox, &QComboBox::currentTextChanged, this, [this] { loadDataset(); });
  connect(m_filterBox, &QComboBox::currentIndexChanged, this,
          [this](int i) { m_rows->setFilter(RowsModel::Filter(i)); });
  connect(m_table->selectionModel(), &QItemSelectionModel::currentRowChanged, this,
          [this](const QModelIndex& current) { showRow(current.row()); });
  connect(m_trainButton, &QPushButton::clicked, this, &LocalizationPage::startTraining);
  connect(m_evaluateButton, &QPushButton::clicked, this, &LocalizationPage::runEvaluation);
  connect(m_exportButton, &QPushButton::clicked, this, &LocalizationPage::runExport);
  connect(m_modelBox, &QComboBox::currentTextChanged, this, [this](const QString& m) {
    m_hiddenBox->setEnabled(m != "gp");
    m_runsBox->setEnabled(m != "gp");
    m_hiddenBox->setMinimum(m == "ann" ? 0 : 1);  // auto is for the paper network only
    m_hiddenBox->setValue(m == "ann3" ? 32 : 10);
    m_runsBox->setValue(m == "ann3" ? 3 : 10);
  });
  if (m_host) connect(m_host, &api::HostContext::projectChanged, this, [this] { reload(); });
  reload();
}

QString LocalizationPage::datasetName() const { return m_datasetBox->currentText(); }

void LocalizationPage::reload() {
  const QString keep = m_datasetBox->currentText();
  QSignalBlocker block(m_datasetBox);
  m_datasetBox->clear();
  auto p = openProject(m_host ? m_host->projectPath() : QString(), true);
  if (!p.ok()) {
    m_status->setText(QString::fromStdString(p.message()));
    m_rows->setDataset({});
    return;
  }
  auto sets = (*p)->locStore().datasets();
  if (!sets.ok()) {
    m_status->setText(QString::fromStdString(sets.message()));
    return;
  }
  for (const auto& d : *sets) m_datasetBox->addItem(QString::fromStdString(d.name));
  if (sets->empty()) m_status->setText(tr("no localization dataset: `handeye locate simulate` or `locate import`"));
  const int i = m_datasetBox->findText(keep);
  m_datasetBox->setCurrentIndex(i >= 0 ? i : m_datasetBox->count() - 1);
  loadDataset();
}

void LocalizationPage::loadDataset() {
  if (datasetName().isEmpty()) return;
  auto p = openProject(m_host->projectPath(), true);
  if (!p.ok()) return m_status->setText(QString::fromStdString(p.message()));
  auto d = localize::loadDataset(**p, datasetName().toStdString());
  if (!d.ok()) return m_status->setText(QString::fromStdString(d.message()));
  m_rows->setDataset(d->data, RowsModel::Filter(m_filterBox->currentIndex()));
  m_status->setText(tr("%1 rows, %2 rejected").arg(d->record.rowCount).arg(d->record.rejectedCount));
  if (m_rows->rowCount() > 0) m_table->selectRow(0);
  showStoredCurve(**p, d->record.id);
  showStoredEvaluation(**p, d->record.id);
}

void LocalizationPage::showStoredCurve(project::Project& p, project::Id dataset) {
  // The kept run's curve of the newest network of the selected kind (its last axis).
  auto m = p.locStore().latestModel(dataset, m_modelBox->currentText().toStdString());
  if (!m.ok() || !*m) return;
  const json summary = json::parse((*m)->summaryJson, nullptr, false);
  if (summary.is_discarded() || !summary.contains("curve")) return;
  m_curveRun = -1;
  const int run = summary.value("chosen_run", 1) - 1;
  for (const json& pt : summary["curve"])
    if (pt.size() == 4) addCurvePoint(run, pt[0].get<int>(), pt[1].get<int>(), pt[2].get<double>(), pt[3].get<double>());
}

void LocalizationPage::showRow(int modelRow) {
  if (modelRow < 0 || modelRow >= m_rows->rowCount()) return;
  const localize::Sample& s = m_rows->dataset().rows[m_rows->sourceRow(modelRow)];
  if (s.trueJoints.size() != 9) {
    m_leftImage->setText(tr("no images: not a simulated row"));
    m_rightImage->clear();
    return;
  }
  // A simulated row's images are re-rendered from its ground truth (the same robot and scene).
  const localize::Simulator sim;
  localize::Joints q;
  std::copy(s.trueJoints.begin(), s.trueJoints.end(), q.begin());
  const Eigen::Vector3d pos(s.p[0], s.p[1], s.p[2]);
  for (bool left : {true, false}) {
    cv::Mat img = sim.render(pos, q, left, std::uint64_t(m_rows->sourceRow(modelRow)));
    if (s.rejection.empty()) {
      const cv::Point c(int(std::lround(s.v[left ? 0 : 2] - 0.5)), int(std::lround(s.v[left ? 1 : 3] - 0.5)));
      cv::drawMarker(img, c, cv::Scalar(255, 255, 0), cv::MARKER_CROSS, 14, 1);
    }
    (left ? m_leftImage : m_rightImage)->setPixmap(QPixmap::fromImage(toImage(img)));
  }
}

void LocalizationPage::addCurvePoint(int run, int axis, int epoch, double train, double validation) {
  // Runs train on several threads at once: the chart follows the newest run started, and
  // points of older runs still finishing are not drawn.
  if (run < m_curveRun) return;
  if (run != m_curveRun || axis != m_curveAxis) {
    // A new network: its curve replaces the last one.
    m_curveRun = run;
    m_curveAxis = axis;
    m_train->clear();
    m_validation->clear();
    m_maxY = 0.1;
    m_chart->chart()->setTitle(axis < 0 ? tr("Error curve, run %1").arg(run + 1)
                                        : tr("Error curve, run %1, axis %2").arg(run + 1).arg(axis == 0 ? "x" : axis == 1 ? "y" : "z"));
  }
  m_train->append(epoch, train);
  m_validation->append(epoch, validation);
  m_maxY = std::max({m_maxY, train * 1.1, validation * 1.1});
  m_axisX->setRange(0, std::max(100, epoch));
  m_axisX->setTickInterval(numbers::niceStep(m_axisX->max()));
  m_axisY->setRange(0, std::min(m_maxY, 20.0));
  const double step = numbers::niceStep(m_axisY->max());
  m_axisY->setTickInterval(step);
  m_axisY->setLabelFormat(QStringLiteral("%.%1f").arg(numbers::stepDigits(step)));
}

void LocalizationPage::startTraining() {
  if (!m_host || datasetName().isEmpty()) return;
  TrainRequest req;
  req.dataset = datasetName().toStdString();
  req.model = m_modelBox->currentText().toStdString();
  req.hidden = m_hiddenBox->value() == 0 ? kHiddenAuto : m_hiddenBox->value();
  req.runs = m_runsBox->value();
  const QString path = m_host->projectPath();
  m_trainButton->setEnabled(false);
  m_curveRun = -1;
  m_status->setText(tr("training %1 ...").arg(m_modelBox->currentText()));
  QPointer<LocalizationPage> self(this);
  api::Job* job = m_host->jobs()->start(tr("train %1").arg(m_modelBox->currentText()), [self, path, req](api::Job& job) -> QString {
    auto p = openProject(path, false);
    if (!p.ok()) return QString::fromStdString(p.message());
    auto r = train(**p, req, [&](const std::string&, const localize::CurvePoint* cp) {
      if (cp && self) {
        const localize::CurvePoint c = *cp;
        QMetaObject::invokeMethod(self, [self, c] {
          if (self) self->addCurvePoint(c.run, c.axis, c.epoch, 100 * c.trainRmse, 100 * c.validationRmse);
        }, Qt::QueuedConnection);
      }
      return !job.isCancelRequested();
    });
    if (!r.ok()) return QString::fromStdString(r.message());
    return {};
  });
  connect(job, &api::Job::finished, this, [this](bool ok, const QString& message) {
    m_trainButton->setEnabled(true);
    m_status->setText(ok ? tr("%1 trained and stored").arg(m_modelBox->currentText()) : message);
    emit trainingFinished(ok);
  });
}

namespace {
/// j[path[0]][path[1]]... when every step is an object holding the key, else nullptr (a stored
/// result is read as it is, whatever version wrote it).
const json* member(const json& j, std::initializer_list<std::string> path) {
  const json* at = &j;
  for (const std::string& key : path) {
    if (!at->is_object() || !at->contains(key)) return nullptr;
    at = &(*at)[key];
  }
  return at;
}

QTableWidgetItem* numberItem(const json* v, int decimals) {
  return new QTableWidgetItem(v && v->is_number() ? QString::number(v->get<double>(), 'f', decimals)
                                                  : QStringLiteral("-"));
}
}  // namespace

void LocalizationPage::runEvaluation() {
  if (!m_host || datasetName().isEmpty()) return;
  auto p = openProject(m_host->projectPath(), false);
  if (!p.ok()) return m_status->setText(QString::fromStdString(p.message()));
  auto r = evaluate(**p, datasetName().toStdString());
  if (!r.ok()) return m_status->setText(QString::fromStdString(r.message()));
  auto ds = (*p)->locStore().dataset(datasetName().toStdString());
  if (ds.ok()) showStoredEvaluation(**p, ds->id);
  const json* rows = member(*r, {"test_rows"});
  m_status->setText(tr("evaluated on %1 test rows").arg(rows && rows->is_number() ? rows->get<int>() : 0));
}

void LocalizationPage::showStoredEvaluation(project::Project& p, project::Id dataset) {
  // The newest stored evaluation of the dataset (Table 2, Table 3 and the Fig. 8 scatter), as
  // `locate evaluate` or the Evaluate button left it; empty tables when there is none.
  m_evalTable->clear();
  m_evalTable->setRowCount(0);
  m_evalTable->setColumnCount(0);
  m_relativeTable->clear();
  m_relativeTable->setRowCount(0);
  m_relativeTable->setColumnCount(0);
  m_scatter->clear();
  m_scatterImage = QImage();
  auto ev = p.locStore().latestEvaluation(dataset);
  if (!ev.ok() || !*ev) return;
  const json j = json::parse((*ev)->resultJson, nullptr, false);
  if (j.is_discarded()) return;
  QStringList names;
  for (const char* n : {"ann", "ann3", "gp", "baseline", "floor"})
    if (member(j, {"models", n})) names << n;
  const std::pair<const char*, const char*> lines[] = {
      {"Average 2D Error (cm)", "mean_2d_cm"}, {"Median 2D Error (cm)", "median_2d_cm"},
      {"Standard Deviation (cm)", "std_2d_cm"}, {"Average Error X (cm)", "mean_x_cm"},
      {"Median Error X (cm)", "median_x_cm"}, {"Standard Deviation X (cm)", "std_x_cm"},
      {"Average Error Y (cm)", "mean_y_cm"}, {"Median Error Y (cm)", "median_y_cm"},
      {"Standard Deviation Y (cm)", "std_y_cm"}};
  m_evalTable->setColumnCount(int(names.size()));
  m_evalTable->setHorizontalHeaderLabels(names);
  m_evalTable->setRowCount(int(std::size(lines)) + 1);
  QStringList rowLabels;
  int row = 0;
  for (const auto& [label, key] : lines) {
    rowLabels << label;
    for (int c = 0; c < names.size(); ++c)
      m_evalTable->setItem(row, c, numberItem(member(j, {"models", names[c].toStdString(), "test", key}), 3));
    ++row;
  }
  rowLabels << "Mean 3D error (mm)";
  for (int c = 0; c < names.size(); ++c)
    m_evalTable->setItem(row, c, numberItem(member(j, {"models", names[c].toStdString(), "test", "mean_3d_mm"}), 1));
  m_evalTable->setVerticalHeaderLabels(rowLabels);
  // Table 3 (when the dataset has the relative rows): estimated |dx| |dy| per model.
  if (const json* relative = member(j, {"relative"}); relative && relative->is_array() && !relative->empty()) {
    QStringList heads{"dX (cm)", "dY (cm)"};
    for (const QString& n : names) heads << n + " X" << n + " Y";
    m_relativeTable->setColumnCount(int(heads.size()));
    m_relativeTable->setHorizontalHeaderLabels(heads);
    m_relativeTable->setRowCount(int(relative->size()));
    int r = 0;
    for (const json& rel : *relative) {
      m_relativeTable->setItem(r, 0, numberItem(member(rel, {"dx_cm"}), 0));
      m_relativeTable->setItem(r, 1, numberItem(member(rel, {"dy_cm"}), 0));
      for (int c = 0; c < names.size(); ++c) {
        const json* v = member(rel, {names[c].toStdString()});
        if (!v || !v->is_array() || v->size() < 2) continue;
        m_relativeTable->setItem(r, 2 + 2 * c, numberItem(&(*v)[0], 2));
        m_relativeTable->setItem(r, 3 + 2 * c, numberItem(&(*v)[1], 2));
      }
      ++r;
    }
  }
  if (m_scatterImage.loadFromData((*ev)->scatterPng.data(), int((*ev)->scatterPng.size()), "PNG")) showScatter();
}

void LocalizationPage::showScatter() {
  if (m_scatterImage.isNull()) return m_scatter->clear();
  const QSize room = m_scatter->size().boundedTo(m_scatterImage.size());
  m_scatter->setPixmap(QPixmap::fromImage(m_scatterImage.scaled(room, Qt::KeepAspectRatio, Qt::SmoothTransformation)));
}

bool LocalizationPage::eventFilter(QObject* watched, QEvent* event) {
  if (watched == m_scatter && event->type() == QEvent::Resize) showScatter();
  return QWidget::eventFilter(watched, event);
}

void LocalizationPage::runExport() {
  if (!m_host || datasetName().isEmpty()) return;
  QString dir = m_exportDir->text();
  if (dir.isEmpty()) return m_status->setText(tr("choose an output folder"));
  auto p = openProject(m_host->projectPath(), true);
  if (!p.ok()) return m_status->setText(QString::fromStdString(p.message()));
  auto r = exportModel(**p, datasetName().toStdString(), m_modelBox->currentText().toStdString(), dir.toStdString());
  m_status->setText(r.ok() ? tr("exported %1 files to %2").arg(r->size()).arg(dir) : QString::fromStdString(r.message()));
}

}  // namespace handeye::localization
