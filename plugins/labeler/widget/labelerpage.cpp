#include "labelerpage.h"

#include "maskcommand.h"
#include "shortcuts.h"

#include <handeye/imaging/imaging.h>

#include <QAction>
#include <QActionGroup>
#include <QCheckBox>
#include <QColorDialog>
#include <QComboBox>
#include <QFile>
#include <QFileDialog>
#include <QFileInfo>
#include <QGridLayout>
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
#include <QPainter>
#include <QPainterPath>
#include <QUndoGroup>
#include <QUndoStack>
#include <QVBoxLayout>
#include <QAbstractSpinBox>
#include <QKeyEvent>
#include <QTextEdit>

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

// Hues the page already uses for something else: the prediction overlay (cyan), the open
// polygon (yellow), the selection and active-tool highlight (blue); new classes keep away.
constexpr int kHighlightHues[] = {190, 60, 215};

int hueDistance(int a, int b) {
  const int d = std::abs(a - b) % 360;
  return std::min(d, 360 - d);
}

// A toolbar icon drawn with QPainter (no icon theme is needed, offscreen included).
QIcon glyph(Tool tool) {
  QPixmap pm(20, 20);
  pm.fill(Qt::transparent);
  QPainter p(&pm);
  p.setRenderHint(QPainter::Antialiasing);
  p.setPen(QPen(QColor(40, 40, 40), 1.6));
  switch (tool) {
    case Tool::Brush:
      p.setBrush(QColor(220, 60, 60));
      p.drawEllipse(QPointF(10, 10), 6, 6);
      break;
    case Tool::Eraser:
      p.setBrush(Qt::white);
      p.drawRect(4, 4, 12, 12);
      p.drawLine(6, 14, 14, 6);
      break;
    case Tool::PolygonFill:
    case Tool::PolygonErase: {
      const QPolygonF poly{{3, 16}, {8, 3}, {17, 7}, {14, 17}};
      p.setBrush(tool == Tool::PolygonFill ? QColor(220, 60, 60) : QColor(Qt::white));
      p.drawPolygon(poly);
      break;
    }
    case Tool::FloodFill:
      p.setBrush(QColor(220, 60, 60));
      p.drawPolygon(QPolygonF{{4, 9}, {10, 3}, {16, 9}, {10, 15}});
      p.drawEllipse(QPointF(16, 16), 2, 2);
      break;
    case Tool::GrabCut:
      p.setPen(QPen(QColor(0, 170, 0), 2.5));
      p.drawLine(4, 6, 10, 12);
      p.setPen(QPen(QColor(210, 0, 0), 2.5));
      p.drawLine(10, 16, 17, 4);
      break;
  }
  return QIcon(pm);
}

// Undo / redo arrows.
QIcon arrow(bool redo) {
  QPixmap pm(20, 20);
  pm.fill(Qt::transparent);
  QPainter p(&pm);
  p.setRenderHint(QPainter::Antialiasing);
  p.setPen(QPen(QColor(40, 40, 40), 2));
  QPainterPath path;
  path.moveTo(redo ? 4 : 16, 15);
  path.cubicTo(redo ? 4 : 16, 5, redo ? 14 : 6, 5, redo ? 15 : 5, 9);
  p.drawPath(path);
  const QPointF tip(redo ? 15 : 5, 10);
  p.setBrush(QColor(40, 40, 40));
  p.drawPolygon(QPolygonF{tip, tip + QPointF(redo ? -5 : 5, -3), tip + QPointF(redo ? -1 : 1, -6)});
  return QIcon(pm);
}

QString withKeys(const QString& what, Action action) {
  return QStringLiteral("%1 (%2)").arg(what, QString::fromUtf8(keysOf(action)));
}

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
    connect(m_host, &api::HostContext::projectContentChanged, this, [this] { (void)reloadProject(); });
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
  root->setSpacing(0);

  // ---- tool bar: icon-only actions of fixed width, tooltips name the keys ----
  auto* bar = new QToolBar(this);
  m_toolBar = bar;
  bar->setObjectName(QStringLiteral("labelerToolBar"));
  bar->setIconSize(QSize(20, 20));
  bar->setToolButtonStyle(Qt::ToolButtonIconOnly);
  // The active tool is unmistakable: a filled blue button.
  bar->setStyleSheet(QStringLiteral(
      "QToolButton:checked { background: #4a6fa5; border: 1px solid #2c4a78; border-radius: 3px; }"));
  root->addWidget(bar);
  auto* tools = new QActionGroup(this);
  const std::tuple<Tool, QString, Action> toolNames[] = {
      {Tool::Brush, tr("Brush"), Action::Brush},
      {Tool::Eraser, tr("Eraser"), Action::Eraser},
      {Tool::PolygonFill, tr("Polygon"), Action::PolygonFill},
      {Tool::PolygonErase, tr("Polygon erase"), Action::PolygonErase},
      {Tool::FloodFill, tr("Flood fill"), Action::FloodFill},
      {Tool::GrabCut, tr("GrabCut"), Action::GrabCut}};
  for (const auto& [tool, name, action] : toolNames) {
    QAction* a = bar->addAction(glyph(tool), name);
    a->setToolTip(withKeys(name, action));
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
  m_radius->setToolTip(tr("brush radius in image pixels ([ and ], Ctrl+wheel)"));
  bar->addWidget(m_radius);
  bar->addWidget(new QLabel(tr(" tolerance "), bar));
  m_tolerance = new QSpinBox(bar);
  m_tolerance->setRange(0, 255);
  m_tolerance->setValue(kDefaultFloodTolerance);
  m_tolerance->setToolTip(tr("flood fill: largest difference per channel from the clicked pixel"));
  bar->addWidget(m_tolerance);
  bar->addWidget(new QLabel(tr(" opacity "), bar));
  m_opacity = new QSlider(Qt::Horizontal, bar);
  m_opacity->setRange(0, 100);
  m_opacity->setValue(50);
  m_opacity->setFixedWidth(90);
  m_opacity->setToolTip(tr("overlay opacity"));
  bar->addWidget(m_opacity);
  m_maskAction = bar->addAction(tr("Mask"));
  m_maskAction->setCheckable(true);
  m_maskAction->setChecked(true);
  m_maskAction->setToolTip(withKeys(tr("Show the masks"), Action::ToggleMask));
  bar->addSeparator();

  // Undo / redo with fixed text: QUndoGroup's own actions rename themselves after each edit
  // ("Undo brush"), which made the tool bar jump; the edit's name goes to the tooltip.
  m_undo = new QUndoGroup(this);
  auto* undo = new QAction(arrow(false), tr("Undo"), this);
  auto* redo = new QAction(arrow(true), tr("Redo"), this);
  undo->setEnabled(false);
  redo->setEnabled(false);
  undo->setToolTip(withKeys(tr("Undo"), Action::Undo));
  redo->setToolTip(withKeys(tr("Redo"), Action::Redo));
  connect(undo, &QAction::triggered, m_undo, &QUndoGroup::undo);
  connect(redo, &QAction::triggered, m_undo, &QUndoGroup::redo);
  connect(m_undo, &QUndoGroup::canUndoChanged, undo, &QAction::setEnabled);
  connect(m_undo, &QUndoGroup::canRedoChanged, redo, &QAction::setEnabled);
  connect(m_undo, &QUndoGroup::undoTextChanged, undo, [undo](const QString& text) {
    undo->setToolTip(withKeys(text.isEmpty() ? tr("Undo") : tr("Undo %1").arg(text), Action::Undo));
  });
  connect(m_undo, &QUndoGroup::redoTextChanged, redo, [redo](const QString& text) {
    redo->setToolTip(withKeys(text.isEmpty() ? tr("Redo") : tr("Redo %1").arg(text), Action::Redo));
  });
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
  ioButton->setText(tr("Masks"));
  ioButton->setToolTip(tr("import / export masks of the current class"));
  ioButton->setMenu(ioMenu);
  ioButton->setPopupMode(QToolButton::InstantPopup);
  bar->addWidget(ioButton);
  m_helpAction = bar->addAction(tr("Help"));
  m_helpAction->setToolTip(withKeys(tr("Keys and mouse"), Action::Help));
  bar->widgetForAction(m_helpAction)->setObjectName(QStringLiteral("helpButton"));
  connect(m_helpAction, &QAction::triggered, this, [this] { m_canvas->setHelpVisible(!m_canvas->helpVisible()); });

  // ---- body: images | canvas | classes and revisions (resizable, each side collapsible) ----
  auto* split = new QSplitter(Qt::Horizontal, this);
  split->setChildrenCollapsible(true);
  root->addWidget(split, 1);

  m_left = new QWidget(split);
  auto* leftLayout = new QVBoxLayout(m_left);
  leftLayout->setContentsMargins(2, 2, 2, 2);
  auto* filterRow = new QHBoxLayout;
  m_filterRole = new QComboBox(m_left);
  m_filterRole->addItems({tr("all roles"), QStringLiteral("train"), QStringLiteral("validation"),
                          QStringLiteral("unused")});
  m_filterState = new QComboBox(m_left);
  m_filterState->addItems({tr("all"), tr("labelled"), tr("unlabelled")});
  m_filterState->setToolTip(withKeys(tr("label state for the current class; next unlabelled"),
                                     Action::NextUnlabelled));
  filterRow->addWidget(m_filterRole);
  filterRow->addWidget(m_filterState);
  leftLayout->addLayout(filterRow);
  m_filterName = new QLineEdit(m_left);
  m_filterName->setPlaceholderText(tr("filter by name"));
  m_filterName->setClearButtonEnabled(true);
  leftLayout->addWidget(m_filterName);
  m_strip = new QListWidget(m_left);
  m_strip->setObjectName(QStringLiteral("imageStrip"));
  m_strip->setIconSize(QSize(80, 60));
  m_strip->setContextMenuPolicy(Qt::CustomContextMenu);
  m_strip->setFocusPolicy(Qt::NoFocus);
  m_strip->setMinimumWidth(120);
  m_strip->setWordWrap(true);
  leftLayout->addWidget(m_strip, 1);
  m_role = new QComboBox(m_left);
  m_role->addItems({QStringLiteral("train"), QStringLiteral("validation"), QStringLiteral("unused")});
  m_role->setFocusPolicy(Qt::NoFocus);
  m_role->setToolTip(tr("role of the image shown"));
  leftLayout->addWidget(m_role);
  split->addWidget(m_left);

  m_canvas = new LabelCanvas(m_session, split);
  split->addWidget(m_canvas);

  m_right = new QWidget(split);
  auto* rightLayout = new QVBoxLayout(m_right);
  rightLayout->setContentsMargins(2, 2, 2, 2);
  rightLayout->addWidget(new QLabel(tr("Classes"), m_right));
  m_classes = new QListWidget(m_right);
  m_classes->setFocusPolicy(Qt::NoFocus);
  rightLayout->addWidget(m_classes, 1);
  m_newName = new QLineEdit(m_right);
  m_newName->setPlaceholderText(tr("new class name"));
  rightLayout->addWidget(m_newName);
  auto* classButtons = new QGridLayout;
  auto* add = new QPushButton(tr("Add"), m_right);
  auto* rename = new QPushButton(tr("Rename"), m_right);
  auto* recolor = new QPushButton(tr("Colour"), m_right);
  auto* remove = new QPushButton(tr("Delete"), m_right);
  classButtons->addWidget(add, 0, 0);
  classButtons->addWidget(rename, 0, 1);
  classButtons->addWidget(recolor, 1, 0);
  classButtons->addWidget(remove, 1, 1);
  rightLayout->addLayout(classButtons);
  auto* others = new QCheckBox(tr("show the other classes"), m_right);
  others->setChecked(true);
  rightLayout->addWidget(others);
  rightLayout->addWidget(new QLabel(tr("Revisions"), m_right));
  m_revisions = new QListWidget(m_right);
  m_revisions->setFocusPolicy(Qt::NoFocus);
  rightLayout->addWidget(m_revisions, 1);
  auto* restore = new QPushButton(tr("Restore selected revision"), m_right);
  restore->setToolTip(tr("appends the selected revision as the newest (undoable)"));
  rightLayout->addWidget(restore);
  m_predictionLabel = new QLabel(tr("no prediction"), m_right);
  rightLayout->addWidget(m_predictionLabel);
  m_saveState = new QLabel(tr("saved"), m_right);
  rightLayout->addWidget(m_saveState);
  split->addWidget(m_right);
  split->setStretchFactor(0, 0);
  split->setStretchFactor(1, 1);
  split->setStretchFactor(2, 0);
  m_right->setMaximumWidth(320);
  split->setSizes({170, 700, 190});

  // ---- status line: panel toggles, zoom, coordinates and the value under the cursor ----
  auto* statusRow = new QHBoxLayout;
  statusRow->setContentsMargins(4, 1, 4, 1);
  m_leftToggle = new QToolButton(this);
  m_leftToggle->setText(tr("Images"));
  m_leftToggle->setCheckable(true);
  m_leftToggle->setChecked(true);
  m_leftToggle->setToolTip(tr("show / hide the image list"));
  m_rightToggle = new QToolButton(this);
  m_rightToggle->setText(tr("Classes"));
  m_rightToggle->setCheckable(true);
  m_rightToggle->setChecked(true);
  m_rightToggle->setToolTip(tr("show / hide the classes and revisions"));
  m_status = new QLabel(this);
  m_status->setObjectName(QStringLiteral("labelerStatus"));
  statusRow->addWidget(m_leftToggle);
  statusRow->addWidget(m_status, 1);
  statusRow->addWidget(m_rightToggle);
  root->addLayout(statusRow);
  connect(m_leftToggle, &QToolButton::toggled, m_left, &QWidget::setVisible);
  connect(m_rightToggle, &QToolButton::toggled, m_right, &QWidget::setVisible);
  connect(split, &QSplitter::splitterMoved, this, [this, split] {
    // A panel dragged shut is a collapsed panel: its toggle follows.
    const QList<int> sizes = split->sizes();
    m_leftToggle->setChecked(sizes.value(0) > 0);
    m_rightToggle->setChecked(sizes.value(2) > 0);
  });

  m_errorBox = new QMessageBox(QMessageBox::Warning, tr("Labeler"), QString(), QMessageBox::Ok, this);
  m_errorBox->setWindowModality(Qt::WindowModal);

  // ---- wiring ----
  connect(m_radius, qOverload<int>(&QSpinBox::valueChanged), m_canvas, &LabelCanvas::setBrushRadius);
  connect(m_canvas, &LabelCanvas::brushRadiusChanged, m_radius, &QSpinBox::setValue);
  connect(m_tolerance, qOverload<int>(&QSpinBox::valueChanged), m_canvas, &LabelCanvas::setTolerance);
  connect(m_opacity, &QSlider::valueChanged, this, [this](int v) { m_canvas->setOpacity(v / 100.0); });
  connect(m_maskAction, &QAction::toggled, m_canvas, &LabelCanvas::setMaskVisible);
  connect(m_predictionAction, &QAction::toggled, m_canvas, &LabelCanvas::setPredictionVisible);
  connect(others, &QCheckBox::toggled, m_canvas, &LabelCanvas::setOtherClassesVisible);
  connect(m_canvas, &LabelCanvas::statusChanged, this, [this] { m_status->setText(m_canvas->statusText()); });
  connect(m_filterRole, qOverload<int>(&QComboBox::currentIndexChanged), this, &LabelerPage::applyFilter);
  connect(m_filterState, qOverload<int>(&QComboBox::currentIndexChanged), this, &LabelerPage::applyFilter);
  connect(m_filterName, &QLineEdit::textChanged, this, &LabelerPage::applyFilter);
  connect(m_strip, &QListWidget::currentRowChanged, this, [this](int row) {
    if (m_refreshing || row < 0 || row == m_session->currentIndex()) return;
    auto r = m_session->selectImage(row);
    if (!r) showError(q(r.message()));
    syncCurrent();  // a refused switch puts the highlight back on the image shown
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
  connect(add, &QPushButton::clicked, this, [this] {
    if (addClassFromUi(m_newName->text())) m_newName->clear();
  });
  connect(m_newName, &QLineEdit::returnPressed, add, &QPushButton::click);
  connect(rename, &QPushButton::clicked, this, &LabelerPage::renameSelectedClass);
  connect(recolor, &QPushButton::clicked, this, &LabelerPage::recolorSelectedClass);
  connect(remove, &QPushButton::clicked, this, [this] {
    if (m_session->currentClassId() != 0) (void)deleteClassFromUi(m_session->currentClassId());
  });
  connect(restore, &QPushButton::clicked, this, [this] {
    QListWidgetItem* item = m_revisions->currentItem();
    if (!item) return;
    (void)restoreFromUi(item->data(Qt::UserRole).toInt());
  });

  // Text fields keep their keys (letters, Return, Ctrl+Z, ...) from the page's shortcuts.
  for (QWidget* w : findChildren<QLineEdit*>()) w->installEventFilter(this);
  for (QWidget* w : findChildren<QAbstractSpinBox*>()) w->installEventFilter(this);
  // Only a click puts the keyboard into a field: the page opens with the canvas taking keys.
  for (QWidget* w : findChildren<QLineEdit*>()) w->setFocusPolicy(Qt::ClickFocus);
  for (QWidget* w : findChildren<QAbstractSpinBox*>()) w->setFocusPolicy(Qt::ClickFocus);
  setFocusProxy(m_canvas);
}

bool LabelerPage::eventFilter(QObject* watched, QEvent* event) {
  if (event->type() == QEvent::ShortcutOverride) {
    auto* key = static_cast<QKeyEvent*>(event);
    // Function keys (F1 help) and Esc stay page shortcuts; everything else is typing.
    const bool functionKey = key->key() >= Qt::Key_F1 && key->key() <= Qt::Key_F35;
    if (!functionKey && key->key() != Qt::Key_Escape) {
      event->accept();
      return true;
    }
  }
  return QWidget::eventFilter(watched, event);
}

void LabelerPage::bindShortcuts() {
  for (const Binding& b : kBindings) {
    if (!b.isKey) continue;
    for (const QString& key : QString::fromUtf8(b.keys).split(QStringLiteral(", "))) {
      // Window context: the keys work whenever the page is shown (a QShortcut of a hidden
      // widget never fires), wherever the focus is - the mode bar, the image list, a button.
      auto* sc = new QShortcut(QKeySequence(key), this);
      sc->setContext(Qt::WindowShortcut);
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
    case Action::NextUnlabelled: (void)nextUnlabelled(); break;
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

Result<void> LabelerPage::reloadProject() {
  if (!m_session->isOpen()) return success();
  auto saved = saveNow();
  if (!saved) return saved.error();
  auto r = m_session->reload();
  if (r && !m_session->images().empty())
    r = m_session->selectImage(std::max(0, m_session->currentIndex()));  // re-reads its mask
  if (!r) {
    showError(q(r.message()));
    return r;
  }
  syncCurrent();
  applyFilter();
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
  m_refreshing = false;
  syncCurrent();
  applyFilter();
  m_refreshing = true;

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
  syncCurrent();
  refreshRevisions();
  refreshSaveState();
  m_status->setText(m_canvas->statusText());
}

void LabelerPage::syncCurrent() {
  // The list's highlight and the role box always name the image on the canvas.
  m_refreshing = true;
  const int index = m_session->currentIndex();
  if (index >= 0 && index < m_strip->count()) {
    if (m_strip->isRowHidden(index)) m_strip->setRowHidden(index, false);
    m_strip->setCurrentRow(index);
    m_strip->scrollToItem(m_strip->item(index));
    m_role->setCurrentIndex(static_cast<int>(m_session->images()[index].info.role));
  } else {
    m_strip->setCurrentRow(-1);
  }
  m_refreshing = false;
}

bool LabelerPage::rowShown(int row) const {
  const auto& images = m_session->images();
  if (row < 0 || row >= static_cast<int>(images.size())) return false;
  const ImageState& s = images[row];
  const int role = m_filterRole->currentIndex();
  if (role > 0 && static_cast<int>(s.info.role) != role - 1) return false;
  const int state = m_filterState->currentIndex();
  if (state == 1 && s.revisions == 0) return false;
  if (state == 2 && s.revisions > 0) return false;
  const QString name = m_filterName->text().trimmed();
  return name.isEmpty() || q(s.info.name).contains(name, Qt::CaseInsensitive);
}

void LabelerPage::applyFilter() {
  const int current = m_session->currentIndex();
  for (int row = 0; row < m_strip->count(); ++row)
    m_strip->setRowHidden(row, !rowShown(row) && row != current);  // the image shown stays listed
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
  if (n == 0 || delta == 0) return;
  // Step over the images the list filter hides.
  const int dir = delta > 0 ? 1 : -1;
  int next = m_session->currentIndex();
  for (int left = std::abs(delta); left > 0;) {
    int candidate = next + dir;
    while (candidate >= 0 && candidate < n && !rowShown(candidate)) candidate += dir;
    if (candidate < 0 || candidate >= n) break;
    next = candidate;
    --left;
  }
  if (next == m_session->currentIndex()) return;
  auto r = m_session->selectImage(next);
  if (!r) showError(q(r.message()));
  syncCurrent();
  applyFilter();
}

bool LabelerPage::nextUnlabelled() {
  const int next = m_session->nextUnlabelled();
  if (next < 0) {
    if (m_host) m_host->showStatus(tr("every image has a mask of this class"));
    return false;
  }
  auto r = m_session->selectImage(next);
  if (!r) showError(q(r.message()));
  syncCurrent();
  applyFilter();
  return r.ok();
}

Result<void> LabelerPage::restoreFromUi(int revision) {
  const Id image = m_session->currentImageId();
  const Id cls = m_session->currentClassId();
  if (!image || !cls) return fail("no image and class are selected");
  auto saved = saveNow();
  if (!saved) return saved.error();
  const cv::Mat before = m_session->mask().clone();
  auto r = m_session->restoreRevision(revision);
  if (!r) {
    showError(q(r.message()));
    return r.error();
  }
  // On the image's undo stack like any edit: Ctrl+Z brings back the mask shown before.
  MaskPatch patch = diffPatch(before, m_session->mask());
  if (!patch.empty())
    stackFor(image, cls)->push(new MaskCommand(m_session, image, cls, std::move(patch),
                                               tr("restore rev %1").arg(revision)));
  return success();
}

QString LabelerPage::distinctColor(const std::vector<project::LabelClass>& classes) {
  std::vector<int> used(std::begin(kHighlightHues), std::end(kHighlightHues));
  for (const auto& c : classes) {
    const QColor col(q(c.color));
    if (col.isValid() && col.hsvHue() >= 0) used.push_back(col.hsvHue());
  }
  // The hue farthest from every hue in use (first one wins on ties).
  int best = 0;
  int bestDistance = -1;
  for (int hue = 0; hue < 360; hue += 5) {
    int nearest = 360;
    for (int u : used) nearest = std::min(nearest, hueDistance(hue, u));
    if (nearest > bestDistance) {
      bestDistance = nearest;
      best = hue;
    }
  }
  return QColor::fromHsv(best, 230, 255).name();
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
  const QString c = color.isEmpty() ? distinctColor(m_session->classes()) : color;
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
  QString labels;
  if (kind == 0) {
    bool ok = false;
    labels = QInputDialog::getText(this, tr("Import PNG mask folder"),
                                   tr("Which pixels are the class?\nEmpty for 0/non-zero masks. For label images "
                                      "(ilastik, CVAT, Pascal VOC):\n%1")
                                       .arg(QString::fromLatin1(imaging::maskValuesHelp())),
                                   QLineEdit::Normal, {}, &ok);
    if (!ok) return;
  }
  (void)importFrom(kind, path, labels);
}

Result<ImportSummary> LabelerPage::importFrom(int kind, const QString& path, const QString& labels) {
  auto saved = saveNow();
  if (!saved) return saved.error();
  Result<ImportSummary> r = kind == 0   ? m_session->importMaskFolder(path, labels)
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
