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
  Result<ImportSummary> importFrom(int kind, const QString& path);
  /// Moves to the previous / next image (saving first).
  void stepImage(int delta);

  /// Replaces the confirmation question (default: a QMessageBox) - for scripted use.
  void setConfirm(std::function<bool(const QString& question)> confirm) { m_confirm = std::move(confirm); }

  LabelSession* session() { return m_session; }
  LabelCanvas* canvas() { return m_canvas; }
  QUndoGroup* undoGroup() { return m_undo; }
  QListWidget* strip() { return m_strip; }
  QListWidget* classList() { return m_classes; }
  QListWidget* revisionList() { return m_revisions; }
  /// The text of the saved / unsaved indicator.
  QString saveStateText() const;
  /// The error box (visible after an error), for the user and for tests.
  QMessageBox* errorBox() { return m_errorBox; }

 protected:
  void hideEvent(QHideEvent* event) override;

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
  QAction* m_maskAction = nullptr;
  QAction* m_predictionAction = nullptr;
  std::map<int, QAction*> m_toolActions;
  QMessageBox* m_errorBox = nullptr;
  std::map<project::Id, QIcon> m_thumbs;
  std::function<bool(const QString&)> m_confirm;
  bool m_refreshing = false;
};

}  // namespace handeye::labeler
