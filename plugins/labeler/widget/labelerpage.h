#pragma once
// The labeler page: thumbnail strip, canvas, classes, revisions and the prediction layer over
// a LabelSession. Thin: every action calls the session or maskedit.h.

#include "labelcanvas.h"
#include "labelsession.h"

#include <handeye/api/hostcontext.h>

#include <QIcon>
#include <QPointer>
#include <QWidget>

#include <functional>
#include <map>
#include <utility>

class QComboBox;
class QLabel;
class QListWidget;
class QMessageBox;
class QSlider;
class QSpinBox;
class QLineEdit;
class QToolBar;
class QToolButton;
class QUndoGroup;
class QUndoStack;
class QAction;

namespace handeye::labeler {

class LabelerPage : public QWidget {
  Q_OBJECT
 public:
  /// A page following `host`'s open project (host may be nullptr: call openProject()).
  explicit LabelerPage(api::HostContext* host, QWidget* parent = nullptr);
  /// Saves pending changes first.
  ~LabelerPage() override;

  /// Saves pending changes and opens another project; errors are shown and returned.
  Result<void> openProject(const QString& path);
  /// Saves pending changes and re-reads the open project's images, classes and masks (after
  /// the host imported into it); errors are shown and returned.
  Result<void> reloadProject();
  /// Saves pending changes now; errors are shown and returned.
  Result<int> saveNow();

  /// Adds a class from the UI; empty or duplicate names show an error and change nothing.
  Result<project::Id> addClassFromUi(const QString& name, const QString& color = {});
  /// Deletes a class after a confirmation naming how many mask revisions go with it.
  Result<void> deleteClassFromUi(project::Id cls);
  /// Accepts the filter prediction as the mask (one undoable edit).
  Result<void> acceptPrediction();
  /// Imports masks into the current class: kind 0 = PNG folder, 1 = COCO JSON, 2 = labelme
  /// JSON. Errors are shown in the error box and nothing is saved.
  Result<ImportSummary> importFrom(int kind, const QString& path, const QString& labels = {});
  /// Moves to the previous / next image shown by the list filter (saving first).
  void stepImage(int delta);
  /// Moves to the next image without a mask of the current class (wrapping); false when none.
  bool nextUnlabelled();
  /// Restores `revision` of the current (image, class) as one undoable edit.
  Result<void> restoreFromUi(int revision);
  /// A colour for a new class: far in hue from the existing classes' colours and from the
  /// highlight colours (prediction cyan, polygon yellow, selection blue; the flood preview is white).
  static QString distinctColor(const std::vector<project::LabelClass>& classes);

  /// Replaces the confirmation question (default: a QMessageBox) - for scripted use.
  void setConfirm(std::function<bool(const QString& question)> confirm) { m_confirm = std::move(confirm); }

  LabelSession* session() { return m_session; }
  LabelCanvas* canvas() { return m_canvas; }
  QUndoGroup* undoGroup() { return m_undo; }
  QListWidget* strip() { return m_strip; }
  QListWidget* classList() { return m_classes; }
  QListWidget* revisionList() { return m_revisions; }
  QComboBox* roleBox() { return m_role; }
  QToolBar* toolBar() { return m_toolBar; }
  QAction* toolAction(Tool tool) { return m_toolActions[static_cast<int>(tool)]; }
  QAction* helpAction() { return m_helpAction; }
  QLineEdit* newClassEdit() { return m_newName; }
  QSpinBox* toleranceBox() { return m_tolerance; }
  QSlider* opacitySlider() { return m_opacity; }
  /// The list filter: role (0 all, 1 train, 2 validation, 3 unused), label state (0 all,
  /// 1 labelled, 2 unlabelled) and a name substring.
  QComboBox* filterRoleBox() { return m_filterRole; }
  QComboBox* filterStateBox() { return m_filterState; }
  QLineEdit* filterNameEdit() { return m_filterName; }
  /// The page's status line (zoom, pixel coordinates, value under the cursor).
  QLabel* statusLine() { return m_status; }
  /// Show / hide the image panel (left) and the classes panel (right).
  QToolButton* imagesPanelButton() { return m_leftToggle; }
  QToolButton* classesPanelButton() { return m_rightToggle; }
  /// The text of the saved / unsaved indicator.
  QString saveStateText() const;
  /// The error box (visible after an error), for the user and for tests.
  QMessageBox* errorBox() { return m_errorBox; }

 protected:
  void hideEvent(QHideEvent* event) override;
  bool eventFilter(QObject* watched, QEvent* event) override;

 private:
  void buildUi();
  void bindShortcuts();
  void triggerAction(int action);
  void showError(const QString& message);
  void refreshLists();
  void refreshRevisions();
  void refreshSaveState();
  void onCurrentChanged();
  void onEditFinished(const MaskPatch& patch, const QString& note);
  QUndoStack* stackFor(project::Id image, project::Id cls);
  void clearStacks();
  void showStripMenu(const QPoint& pos);
  void setRoleOf(int index, project::Role role);
  void renameSelectedClass();
  void recolorSelectedClass();
  void loadGenomeArtefact();
  void loadGenomeFile();
  void importMasks(int kind);
  void exportMasks(int kind);
  void applyFilter();
  void syncCurrent();
  bool rowShown(int row) const;

  api::HostContext* m_host;
  LabelSession* m_session;
  LabelCanvas* m_canvas = nullptr;
  QUndoGroup* m_undo = nullptr;
  std::map<std::pair<project::Id, project::Id>, QUndoStack*> m_stacks;
  QListWidget* m_strip = nullptr;
  QComboBox* m_role = nullptr;
  QListWidget* m_classes = nullptr;
  QListWidget* m_revisions = nullptr;
  QLabel* m_saveState = nullptr;
  QLabel* m_predictionLabel = nullptr;
  QSpinBox* m_radius = nullptr;
  QSpinBox* m_tolerance = nullptr;
  QSlider* m_opacity = nullptr;
  QToolBar* m_toolBar = nullptr;
  QAction* m_helpAction = nullptr;
  QLineEdit* m_newName = nullptr;
  QComboBox* m_filterRole = nullptr;
  QComboBox* m_filterState = nullptr;
  QLineEdit* m_filterName = nullptr;
  QLabel* m_status = nullptr;
  QWidget* m_left = nullptr;
  QWidget* m_right = nullptr;
  QToolButton* m_leftToggle = nullptr;
  QToolButton* m_rightToggle = nullptr;
  QAction* m_maskAction = nullptr;
  QAction* m_predictionAction = nullptr;
  std::map<int, QAction*> m_toolActions;
  QMessageBox* m_errorBox = nullptr;
  std::map<project::Id, QIcon> m_thumbs;
  std::function<bool(const QString&)> m_confirm;
  bool m_refreshing = false;
};

}  // namespace handeye::labeler
