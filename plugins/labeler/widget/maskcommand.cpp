#include "maskcommand.h"

namespace handeye::labeler {

MaskCommand::MaskCommand(LabelSession* session, project::Id image, project::Id cls,
                         MaskPatch patch, const QString& text)
    : QUndoCommand(text), m_session(session), m_image(image), m_class(cls),
      m_patch(std::move(patch)) {}

void MaskCommand::undo() {
  m_session->applyPatch(m_image, m_class, m_patch, true);
}

void MaskCommand::redo() {
  if (m_applied) {
    m_applied = false;
    return;
  }
  m_session->applyPatch(m_image, m_class, m_patch, false);
}

}  // namespace handeye::labeler
