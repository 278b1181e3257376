#pragma once
// The Mesh page: the project's meshes (newest first), import recording folders, fuse all
// recordings with a method, and the 3D view of the selected mesh with its numbers and what a
// click picked.

#include <handeye/api/hostcontext.h>

#include <QWidget>

class QComboBox;
class QLabel;
class QListWidget;
class QPushButton;
class QCheckBox;

namespace handeye::meshplugin {

class MeshView;

class MeshPage : public QWidget {
  Q_OBJECT
 public:
  MeshPage(api::HostContext* host, QWidget* parent = nullptr);
  /// Lists the meshes of the open project again.
  void reload();
  /// Fuses every recording with the method in the combo box (on this thread) and reloads.
  void fuseAll();
  /// Imports a recording folder or a folder of them (what "Import recordings..." does after its
  /// folder dialog): all or nothing; the outcome or the error is shown in info(). True on success.
  bool importFrom(const QString& dir);
  /// Shows mesh `id` in the view; false when it is not listed.
  bool selectMesh(qint64 id);

  QListWidget* meshList() const { return m_list; }
  MeshView* view() const { return m_view; }
  QLabel* info() const { return m_info; }
  QLabel* pickLabel() const { return m_pick; }
  QComboBox* methodBox() const { return m_method; }
  QPushButton* fuseButton() const { return m_fuse; }
  QPushButton* importButton() const { return m_import; }

 private:
  void showSelected();
  api::HostContext* m_host;
  QListWidget* m_list;
  QComboBox* m_method;
  QPushButton* m_fuse;
  QPushButton* m_import;
  QCheckBox* m_cameras;
  QLabel* m_info;
  QLabel* m_pick;
  MeshView* m_view;
};

}  // namespace handeye::meshplugin
