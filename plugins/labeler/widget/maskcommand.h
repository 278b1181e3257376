#pragma once
// One undoable mask edit: only the changed rectangle's before / after pixels are kept.

#include "labelsession.h"
#include "maskedit.h"

#include <QUndoCommand>

namespace handeye::labeler {

/// Undo / redo of one MaskPatch of (image, class) through the session (which autosaves the
/// result as a new revision: revisions stay append-only, undo is a new save).
class MaskCommand : public QUndoCommand {
 public:
  /// A command for an edit that is already applied to the session's mask.
  MaskCommand(LabelSession* session, project::Id image, project::Id cls, MaskPatch patch,
              const QString& text);
  void undo() override;
  void redo() override;
  /// The patch kept by the command.
  const MaskPatch& patch() const { return m_patch; }

 private:
  LabelSession* m_session;
  project::Id m_image;
  project::Id m_class;
  MaskPatch m_patch;
  bool m_applied = true;  ///< the first redo() (from QUndoStack::push) has nothing to do
};

}  // namespace handeye::labeler
