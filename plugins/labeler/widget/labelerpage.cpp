#include "labelerpage.h"

#include "maskcommand.h"
#include "shortcuts.h"

#include <QAction>
#include <QActionGroup>
#include <QCheckBox>
#include <QColorDialog>
#include <QComboBox>
#include <QFile>
#include <QFileDialog>
#include <QFileInfo>
#include <QHBoxLayout>
#include <QHideEvent>
#include <QInputDialog>
#include <QLabel>
#include <QLineEdit>
#include <QListWidget>
#include <QMenu>
#include <QMessageBox>
#include <QPushButton>
#include <QShortcut>
#include <QSlider>
#include <QSpinBox>
#include <QSplitter>
#include <QToolBar>
#include <QToolButton>
#include <QUndoGroup>
#include <QUndoStack>
#include <QVBoxLayout>

#include <opencv2/imgproc.hpp>

namespace handeye::labeler {

using project::Id;
using project::Role;

namespace {

QString q(const std::string& s) { return QString::fromStdString(s); }

QIcon colorIcon(const std::string& color) {
  QPixmap pm(14, 14);
  pm.fill(QColor(q(color)));
  return QIcon(pm);
}

// Colours for new classes, in order (the user recolours freely).
const char* const kPalette[] = {"#ff3030", "#30c030", "#3070ff", "#ffb000", "#c040ff", "#00c0c0"};

}  // namespace

LabelerPage::LabelerPage(api::HostContext* host, QWidget* parent)
    : QWidget(parent), m_host(host), m_session(new LabelSession(this)) {
  m_confirm = [this](const QString& question) {
    return QMessageBox::question(this, tr("Labeler"), question) == QMessageBox::Yes;
  };
  buildUi();
  bindShortcuts();
  connect(m_session, &LabelSession::listsChanged, this, &LabelerPage::refreshLists);
  connect(m_session, &LabelSession::currentChanged, this, &LabelerPage::onCurrentChanged);
  connect(m_session, &LabelSession::unsavedChanged, this, &LabelerPage::refreshSaveState);
  connect(m_session, &LabelSession::saved, this, [this](int revision) {
    refreshSaveState();
    refreshRevisions();
    if (m_host) m_host->showStatus(tr("saved revision %1").arg(revision));
  });
  connect(m_session, &LabelSession::error, this, &LabelerPage::showError);
  connect(m_session, &LabelSession::predictionChanged, this, [this] {
    m_predictionLabel->setText(m_session->hasGenome()
                                   ? tr("prediction: %1").arg(m_session->genomeLabel())
                                   : tr("no prediction"));
  });
  connect(m_canvas, &LabelCanvas::editFinished, this, &LabelerPage::onEditFinished);
  connect(m_canvas, &LabelCanvas::toolError, this, &LabelerPage::showError);
  if (m_host) {
    connect(m_host, &api::HostContext::projectChanged, this, [this](const QString& path) {
      if (path.isEmpty()) {
        m_session->close();
        clearStacks();
      } else {
        (void)openProject(path);
      }
    });
    if (!m_host->projectPath().isEmpty()) (void)openProject(m_host->projectPath());
  }
}

LabelerPage::~LabelerPage() {
  const auto r = m_session->flush();
  if (!r && m_host) m_host->log(QStringLiteral("labeler: ") + q(r.message()));
  // The session outlives this object's body; nothing of the page may be called back.
  disconnect(m_session, nullptr, this, nullptr);
  disconnect(m_session, nullptr, m_canvas, nullptr);
}

void LabelerPage::buildUi() {
  auto* root = new QVBoxLayout(this);
  root->setContentsMargins(0, 0, 0, 0);

  // ---- tool bar ----
  auto* bar = new QToolBar(this);
  root->addWidget(bar);
  auto* tools = new QActionGroup(this);
  const std::pair<Tool, QString> toolNames[] = {
      {Tool::Brush, tr("Brush")},           {Tool::Eraser, tr("Eraser")},
      {Tool::PolygonFill, tr("Polygon")},   {Tool::PolygonErase, tr("Polygon erase")},
      {Tool::FloodFill, tr("Flood fill")},  {Tool::GrabCut, tr("GrabCut")}};
  for (const auto& [tool, name] : toolNames) {
    QAction* a = bar->addAction(name);
    a->setCheckable(true);
    a->setChecked(tool == Tool::Brush);
    tools->addAction(a);
    m_toolActions[static_cast<int>(tool)] = a;
    connect(a, &QAction::triggered, this, [this, tool = tool] { m_canvas->setTool(tool); });
  }
  bar->addSeparator();
  bar->addWidget(new QLabel(tr(" size "), bar));
  m_radius = new QSpinBox(bar);
  m_radius->setRange(1, 200);
  m_radius->setValue(10);
  bar->addWidget(m_radius);
  bar->addWidget(new QLabel(tr(" tolerance "), bar));
  m_tolerance = new QSpinBox(bar);
  m_tolerance->setRange(0, 255);
  m_tolerance->setValue(20);
  bar->addWidget(m_tolerance);
  bar->addWidget(new QLabel(tr(" opacity "), bar));
  m_opacity = new QSlider(Qt::Horizontal, bar);
  m_opacity->setRange(0, 100);
  m_opacity->setValue(50);
  m_opacity->setMaximumWidth(100);
  bar->addWidget(m_opacity);
  m_maskAction = bar->addAction(tr("Mask"));
  m_maskAction->setCheckable(true);
  m_maskAction->setChecked(true);
  bar->addSeparator();

  m_undo = new QUndoGroup(this);
  QAction* undo = m_undo->createUndoAction(this, tr("Undo"));
  QAction* redo = m_undo->createRedoAction(this, tr("Redo"));
  bar->addAction(undo);
  bar->addAction(redo);
  bar->addSeparator();

  auto* predictionMenu = new QMenu(tr("Prediction"), this);
  predictionMenu->addAction(tr("Load genome from project..."), this, &LabelerPage::loadGenomeArtefact);
  predictionMenu->addAction(tr("Load genome file..."), this, &LabelerPage::loadGenomeFile);
  m_predictionAction = predictionMenu->addAction(tr("Show prediction"));
  m_predictionAction->setCheckable(true);
  m_predictionAction->setChecked(true);
  predictionMenu->addAction(tr("Accept prediction as mask"), this, [this] { (void)acceptPrediction(); });
  predictionMenu->addAction(tr("Clear prediction"), this, [this] { m_session->clearGenome(); });
  auto* predictionButton = new QToolButton(bar);
  predictionButton->setText(tr("Prediction"));
  predictionButton->setMenu(predictionMenu);
  predictionButton->setPopupMode(QToolButton::InstantPopup);
  bar->addWidget(predictionButton);

  auto* ioMenu = new QMenu(tr("Import / export"), this);
  ioMenu->addAction(tr("Import PNG mask folder..."), this, [this] { importMasks(0); });
  ioMenu->addAction(tr("Import COCO JSON..."), this, [this] { importMasks(1); });
  ioMenu->addAction(tr("Import labelme JSON..."), this, [this] { importMasks(2); });
  ioMenu->addSeparator();
  ioMenu->addAction(tr("Export PNG mask folder..."), this, [this] { exportMasks(0); });
  ioMenu->addAction(tr("Export COCO JSON..."), this, [this] { exportMasks(1); });
  auto* ioButton = new QToolButton(bar);
  ioButton->setText(tr("Import / export"));
  ioButton->setMenu(ioMenu);
  ioButton->setPopupMode(QToolButton::InstantPopup);
  bar->addWidget(ioButton);
  QAction* help = bar->addAction(tr("Help"));
  connect(help, &QAction::triggered, this, [this] { m_canvas->setHelpVisible(!m_canvas->helpVisible()); });

  // ---- body: strip | canvas | side panel ----
  auto* split = new QSplitter(Qt::Horizontal, this);
  root->addWidget(split, 1);

  auto* left = new QWidget(split);
  auto* leftLayout = new QVBoxLayout(left);
  leftLayout->setContentsMargins(2, 2, 2, 2);
  m_strip = new QListWidget(left);
  m_strip->setIconSize(QSize(96, 72));
  m_strip->setContextMenuPolicy(Qt::CustomContextMenu);
  m_strip->setFocusPolicy(Qt::NoFocus);
  m_strip->setMinimumWidth(220);
  m_strip->setWordWrap(true);
  leftLayout->addWidget(m_strip, 1);
  m_role = new QComboBox(left);
  m_role->addItems({QStringLiteral("train"), QStringLiteral("validation"), QStringLiteral("unused")});
  m_role->setFocusPolicy(Qt::NoFocus);
  leftLayout->addWidget(m_role);
  split->addWidget(left);

  m_canvas = new LabelCanvas(m_session, split);
  split->addWidget(m_canvas);

  auto* right = new QWidget(split);
  auto* rightLayout = new QVBoxLayout(right);
  rightLayout->setContentsMargins(2, 2, 2, 2);
  rightLayout->addWidget(new QLabel(tr("Classes"), right));
  m_classes = new QListWidget(right);
  m_classes->setFocusPolicy(Qt::NoFocus);
  rightLayout->addWidget(m_classes, 1);
  auto* newName = new QLineEdit(right);
  newName->setPlaceholderText(tr("new class name"));
  rightLayout->addWidget(newName);
  auto* classButtons = new QHBoxLayout;
  auto* add = new QPushButton(tr("Add"), right);
  auto* rename = new QPushButton(tr("Rename"), right);
  auto* recolor = new QPushButton(tr("Colour"), right);
  auto* remove = new QPushButton(tr("Delete"), right);
  for (auto* b : {add, rename, recolor, remove}) classButtons->addWidget(b);
  rightLayout->addLayout(classButtons);
  rightLayout->addWidget(new QLabel(tr("Revisions"), right));
  m_revisions = new QListWidget(right);
  m_revisions->setFocusPolicy(Qt::NoFocus);
  rightLayout->addWidget(m_revisions, 1);
  auto* restore = new QPushButton(tr("Restore selected revision"), right);
  rightLayout->addWidget(restore);
  m_predictionLabel = new QLabel(tr("no prediction"), right);
  rightLayout->addWidget(m_predictionLabel);
  m_saveState = new QLabel(tr("saved"), right);
  rightLayout->addWidget(m_saveState);
  split->addWidget(right);
  split->setStretchFactor(1, 1);
  split->setSizes({240, 700, 260});

  m_errorBox = new QMessageBox(QMessageBox::Warning, tr("Labeler"), QString(), QMessageBox::Ok, this);
  m_errorBox->setWindowModality(Qt::WindowModal);

  // ---- wiring ----
  connect(m_radius, qOverload<int>(&QSpinBox::valueChanged), m_canvas, &LabelCanvas::setBrushRadius);
  connect(m_canvas, &LabelCanvas::brushRadiusChanged, m_radius, &QSpinBox::setValue);
  connect(m_tolerance, qOverload<int>(&QSpinBox::valueChanged), m_canvas, &LabelCanvas::setTolerance);
  connect(m_opacity, &QSlider::valueChanged, this, [this](int v) { m_canvas->setOpacity(v / 100.0); });
  connect(m_maskAction, &QAction::toggled, m_canvas, &LabelCanvas::setMaskVisible);
  connect(m_predictionAction, &QAction::toggled, m_canvas, &LabelCanvas::setPredictionVisible);
  connect(m_strip, &QListWidget::currentRowChanged, this, [this](int row) {
    if (m_refreshing || row < 0 || row == m_session->currentIndex()) return;
    auto r = m_session->selectImage(row);
    if (!r) showError(q(r.message()));
  });
  connect(m_strip, &QListWidget::customContextMenuRequested, this, &LabelerPage::showStripMenu);
  connect(m_role, &QComboBox::activated, this, [this](int role) {
    setRoleOf(m_session->currentIndex(), static_cast<Role>(role));
  });
  connect(m_classes, &QListWidget::currentRowChanged, this, [this](int row) {
    if (m_refreshing || row < 0 || row >= static_cast<int>(m_session->classes().size())) return;
    const Id cls = m_session->classes()[row].id;
    if (cls == m_session->currentClassId()) return;
    auto r = m_session->selectClass(cls);
    if (!r) showError(q(r.message()));
  });
  connect(add, &QPushButton::clicked, this, [this, newName] {
    if (addClassFromUi(newName->text())) newName->clear();
  });
  connect(newName, &QLineEdit::returnPressed, add, &QPushButton::click);
  connect(rename, &QPushButton::clicked, this, &LabelerPage::renameSelectedClass);
  connect(recolor, &QPushButton::clicked, this, &LabelerPage::recolorSelectedClass);
  connect(remove, &QPushButton::clicked, this, [this] {
    if (m_session->currentClassId() != 0) (void)deleteClassFromUi(m_session->currentClassId());
  });
  connect(restore, &QPushButton::clicked, this, [this] {
    QListWidgetItem* item = m_revisions->currentItem();
    if (!item) return;
    auto r = m_session->restoreRevision(item->data(Qt::UserRole).toInt());
    if (!r) showError(q(r.message()));
  });
}

void LabelerPage::bindShortcuts() {
  for (const Binding& b : kBindings) {
    if (!b.isKey) continue;
    for (const QString& key : QString::fromUtf8(b.keys).split(QStringLiteral(", "))) {
      auto* sc = new QShortcut(QKeySequence(key), this);
      sc->setContext(Qt::WidgetWithChildrenShortcut);
      const int action = static_cast<int>(b.action);
      connect(sc, &QShortcut::activated, this, [this, action] { triggerAction(action); });
    }
  }
}

void LabelerPage::triggerAction(int action) {
  const auto tool = [this](Tool t) { m_toolActions[static_cast<int>(t)]->trigger(); };
  switch (static_cast<Action>(action)) {
    case Action::PreviousImage: stepImage(-1); break;
    case Action::NextImage: stepImage(1); break;
    case Action::Brush: tool(Tool::Brush); break;
    case Action::Eraser: tool(Tool::Eraser); break;
    case Action::PolygonFill: tool(Tool::PolygonFill); break;
    case Action::PolygonErase: tool(Tool::PolygonErase); break;
    case Action::FloodFill: tool(Tool::FloodFill); break;
    case Action::GrabCut: tool(Tool::GrabCut); break;
    case Action::SmallerBrush: m_canvas->setBrushRadius(m_canvas->brushRadius() - std::max(1, m_canvas->brushRadius() / 5)); break;
    case Action::LargerBrush: m_canvas->setBrushRadius(m_canvas->brushRadius() + std::max(1, m_canvas->brushRadius() / 5)); break;
    case Action::ToggleMask: m_maskAction->toggle(); break;
    case Action::TogglePrediction: m_predictionAction->toggle(); break;
    case Action::Fit: m_canvas->fitToWindow(); break;
    case Action::Help: m_canvas->setHelpVisible(!m_canvas->helpVisible()); break;
    case Action::Undo: m_undo->undo(); break;
    case Action::Redo: m_undo->redo(); break;
    case Action::ClosePolygon: m_canvas->closePolygon(); break;
    case Action::CancelPolygon:
      if (m_canvas->helpVisible()) m_canvas->setHelpVisible(false);
      else m_canvas->cancelPolygon();
      break;
    default: break;
  }
}

Result<void> LabelerPage::openProject(const QString& path) {
  auto saved = m_session->flush();
  if (!saved) {
    // Refuse to switch away from a project whose last edit cannot be saved.
    showError(q(saved.message()));
    return saved.error();
  }
  clearStacks();
  m_thumbs.clear();
  auto r = m_session->open(path);
  if (!r) {
    showError(q(r.message()));
    return r;
  }
  m_canvas->fitToWindow();
  return success();
}

Result<int> LabelerPage::saveNow() {
  auto r = m_session->flush();
  if (!r) showError(q(r.message()));
  return r;
}

void LabelerPage::hideEvent(QHideEvent* event) {
  (void)saveNow();
  QWidget::hideEvent(event);
}

void LabelerPage::showError(const QString& message) {
  m_errorBox->setText(message);
  m_errorBox->open();
  if (m_host) m_host->log(QStringLiteral("labeler: ") + message);
}

QString LabelerPage::saveStateText() const { return m_saveState->text(); }

void LabelerPage::refreshSaveState() {
  const bool unsaved = m_session->hasUnsavedChanges();
  m_saveState->setText(unsaved ? tr("unsaved changes") : tr("saved"));
  if (QWidget* w = window(); w && w != this) w->setWindowModified(unsaved);
  else setWindowModified(unsaved);
}

void LabelerPage::refreshLists() {
  m_refreshing = true;
  const auto& images = m_session->images();
  if (m_strip->count() != static_cast<int>(images.size())) {
    m_strip->clear();
    for (std::size_t i = 0; i < images.size(); ++i) m_strip->addItem(QString());
  }
  for (std::size_t i = 0; i < images.size(); ++i) {
    const ImageState& s = images[i];
    QListWidgetItem* item = m_strip->item(static_cast<int>(i));
    item->setText(QStringLiteral("%1\n%2 · %3")
                      .arg(q(s.info.name), QString::fromUtf8(project::roleName(s.info.role)),
                           s.revisions > 0 ? tr("rev %1").arg(s.revisions) : tr("no mask")));
    if (!m_thumbs.count(s.info.id) && m_session->project()) {
      auto img = m_session->project()->loadImage(s.info.id);
      if (img) {
        cv::Mat small, rgb;
        const double f = 96.0 / std::max(img->cols, 1);
        cv::resize(img.value(), small, cv::Size(), f, f, cv::INTER_AREA);
        cv::cvtColor(small, rgb, small.channels() == 1 ? cv::COLOR_GRAY2RGB : cv::COLOR_BGR2RGB);
        m_thumbs[s.info.id] = QIcon(QPixmap::fromImage(
            QImage(rgb.data, rgb.cols, rgb.rows, static_cast<int>(rgb.step), QImage::Format_RGB888).copy()));
      }
    }
    if (m_thumbs.count(s.info.id)) item->setIcon(m_thumbs[s.info.id]);
  }
  m_strip->setCurrentRow(m_session->currentIndex());
  if (m_session->currentIndex() >= 0)
    m_role->setCurrentIndex(static_cast<int>(images[m_session->currentIndex()].info.role));

  const auto& classes = m_session->classes();
  m_classes->clear();
  for (const auto& c : classes) {
    auto* item = new QListWidgetItem(colorIcon(c.color), q(c.name), m_classes);
    item->setData(Qt::UserRole, static_cast<qlonglong>(c.id));
    if (c.id == m_session->currentClassId()) m_classes->setCurrentItem(item);
  }
  m_refreshing = false;
}

void LabelerPage::refreshRevisions() {
  m_revisions->clear();
  auto revs = m_session->revisions();
  if (!revs) return;
  for (auto it = revs->rbegin(); it != revs->rend(); ++it) {
    auto* item = new QListWidgetItem(QStringLiteral("rev %1 · %2 · %3 px · %4")
                                         .arg(it->revision)
                                         .arg(q(it->note))
                                         .arg(it->foreground)
                                         .arg(q(it->created)),
                                     m_revisions);
    item->setData(Qt::UserRole, it->revision);
  }
}

void LabelerPage::onCurrentChanged() {
  const Id image = m_session->currentImageId();
  const Id cls = m_session->currentClassId();
  m_undo->setActiveStack(image && cls ? stackFor(image, cls) : nullptr);
  refreshRevisions();
  refreshSaveState();
}

QUndoStack* LabelerPage::stackFor(Id image, Id cls) {
  auto& stack = m_stacks[{image, cls}];
  if (!stack) {
    stack = new QUndoStack(m_undo);
    m_undo->addStack(stack);
  }
  return stack;
}

void LabelerPage::clearStacks() {
  m_undo->setActiveStack(nullptr);
  for (auto& [key, stack] : m_stacks) delete stack;
  m_stacks.clear();
}

void LabelerPage::onEditFinished(const MaskPatch& patch, const QString& note) {
  const Id image = m_session->currentImageId();
  const Id cls = m_session->currentClassId();
  if (!image || !cls) return;
  stackFor(image, cls)->push(new MaskCommand(m_session, image, cls, patch, note));
}

void LabelerPage::stepImage(int delta) {
  const int n = static_cast<int>(m_session->images().size());
  if (n == 0) return;
  const int next = std::clamp(m_session->currentIndex() + delta, 0, n - 1);
  if (next == m_session->currentIndex()) return;
  auto r = m_session->selectImage(next);
  if (!r) showError(q(r.message()));
}

void LabelerPage::showStripMenu(const QPoint& pos) {
  QListWidgetItem* item = m_strip->itemAt(pos);
  if (!item) return;
  const int row = m_strip->row(item);
  QMenu menu(this);
  for (Role role : {Role::Train, Role::Validation, Role::Unused}) {
    QAction* a = menu.addAction(tr("Set role: %1").arg(QString::fromUtf8(project::roleName(role))));
    connect(a, &QAction::triggered, this, [this, row, role] { setRoleOf(row, role); });
  }
  menu.exec(m_strip->viewport()->mapToGlobal(pos));
}

void LabelerPage::setRoleOf(int index, Role role) {
  auto r = m_session->setRole(index, role);
  if (!r) showError(q(r.message()));
}

Result<Id> LabelerPage::addClassFromUi(const QString& name, const QString& color) {
  const QString c = color.isEmpty()
                        ? QString::fromUtf8(kPalette[m_session->classes().size() % std::size(kPalette)])
                        : color;
  auto r = m_session->addClass(name.trimmed().toStdString(), c.toStdString());
  if (!r) showError(q(r.message()));
  return r;
}

void LabelerPage::renameSelectedClass() {
  const auto cls = m_session->currentClass();
  if (!cls) return;
  bool ok = false;
  const QString name = QInputDialog::getText(this, tr("Rename class"), tr("New name of '%1'").arg(q(cls->name)),
                                             QLineEdit::Normal, q(cls->name), &ok);
  if (!ok) return;
  auto r = m_session->renameClass(cls->id, name.trimmed().toStdString());
  if (!r) showError(q(r.message()));
}

void LabelerPage::recolorSelectedClass() {
  const auto cls = m_session->currentClass();
  if (!cls) return;
  const QColor c = QColorDialog::getColor(QColor(q(cls->color)), this, tr("Class colour"));
  if (!c.isValid()) return;
  auto r = m_session->recolorClass(cls->id, c.name().toStdString());
  if (!r) showError(q(r.message()));
}

Result<void> LabelerPage::deleteClassFromUi(Id cls) {
  std::string name;
  for (const auto& c : m_session->classes())
    if (c.id == cls) name = c.name;
  auto count = m_session->maskCountOfClass(cls);
  if (!count) {
    showError(q(count.message()));
    return count.error();
  }
  if (!m_confirm(tr("Delete class '%1' and its %2 mask revisions?").arg(q(name)).arg(count.value())))
    return success();
  // The undo stacks of the class refer to masks that no longer exist.
  for (auto it = m_stacks.begin(); it != m_stacks.end();) {
    if (it->first.second == cls) {
      if (m_undo->activeStack() == it->second) m_undo->setActiveStack(nullptr);
      delete it->second;
      it = m_stacks.erase(it);
    } else {
      ++it;
    }
  }
  auto r = m_session->deleteClass(cls);
  if (!r) showError(q(r.message()));
  return r;
}

Result<void> LabelerPage::acceptPrediction() {
  const cv::Mat& pred = m_session->prediction();
  cv::Mat& mask = m_session->mask();
  if (pred.empty() || mask.empty() || pred.size() != mask.size()) {
    const Error e = fail("there is no prediction to accept on this image");
    showError(q(e.message));
    return e;
  }
  const MaskPatch patch = diffPatch(mask, pred);
  if (patch.empty()) return success();
  applyPatch(mask, patch, false);
  onEditFinished(patch, tr("accept prediction"));
  m_session->maskEdited(patch.rect, "accept prediction");
  return success();
}

void LabelerPage::loadGenomeArtefact() {
  if (!m_session->project()) return;
  auto list = m_session->project()->artefacts("genome");
  if (!list) return showError(q(list.message()));
  if (list->empty()) return showError(tr("the project has no genome artefacts"));
  QStringList names;
  for (const auto& a : list.value()) names << QStringLiteral("%1 (#%2)").arg(q(a.name)).arg(a.id);
  bool ok = false;
  const QString pick = QInputDialog::getItem(this, tr("Load genome"), tr("Genome"), names, 0, false, &ok);
  if (!ok) return;
  const auto& chosen = list.value()[static_cast<std::size_t>(names.indexOf(pick))];
  auto r = m_session->loadGenomeArtefact(chosen.id);
  if (!r) showError(q(r.message()));
}

void LabelerPage::loadGenomeFile() {
  const QString path = QFileDialog::getOpenFileName(this, tr("Load genome"), QString(), tr("Genome JSON (*.json)"));
  if (path.isEmpty()) return;
  QFile f(path);
  if (!f.open(QIODevice::ReadOnly)) return showError(tr("cannot read '%1': %2").arg(path, f.errorString()));
  auto r = m_session->loadGenome(f.readAll().toStdString(), QFileInfo(path).fileName());
  if (!r) showError(tr("genome '%1': %2").arg(QFileInfo(path).fileName(), q(r.message())));
}

void LabelerPage::importMasks(int kind) {
  QString path;
  if (kind == 0)
    path = QFileDialog::getExistingDirectory(this, tr("Import PNG mask folder"));
  else
    path = QFileDialog::getOpenFileName(this, kind == 1 ? tr("Import COCO JSON") : tr("Import labelme JSON"),
                                        QString(), tr("JSON (*.json)"));
  if (path.isEmpty()) return;
  (void)importFrom(kind, path);
}

Result<ImportSummary> LabelerPage::importFrom(int kind, const QString& path) {
  auto saved = saveNow();
  if (!saved) return saved.error();
  Result<ImportSummary> r = kind == 0   ? m_session->importMaskFolder(path)
                            : kind == 1 ? m_session->importCoco(path)
                                        : m_session->importLabelme(path);
  if (!r) {
    showError(q(r.message()));
    return r;
  }
  QString text = tr("imported %1 masks").arg(r->imported);
  if (!r->skipped.empty()) text += tr(", %1 skipped (no such image)").arg(r->skipped.size());
  if (!r->warnings.empty()) text += tr(", %1 warnings").arg(r->warnings.size());
  if (m_host) {
    m_host->showStatus(text);
    for (const auto& w : r->warnings) m_host->log(QStringLiteral("labeler: ") + q(w));
  }
  return r;
}

void LabelerPage::exportMasks(int kind) {
  const QString path = kind == 0 ? QFileDialog::getExistingDirectory(this, tr("Export PNG masks into"))
                                 : QFileDialog::getSaveFileName(this, tr("Export COCO JSON"), QString(),
                                                                tr("JSON (*.json)"));
  if (path.isEmpty()) return;
  (void)saveNow();
  Result<int> r = kind == 0 ? m_session->exportMaskFolder(path) : m_session->exportCoco(path);
  if (!r) return showError(q(r.message()));
  if (m_host) m_host->showStatus(tr("exported %1 masks").arg(r.value()));
}

}  // namespace handeye::labeler
