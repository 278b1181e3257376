#include "meshpage.h"

#include "meshlogic.h"
#include "meshview.h"

#include <handeye/project/project.h>

#include <QCheckBox>
#include <QComboBox>
#include <QDir>
#include <QFileDialog>
#include <QHBoxLayout>
#include <QLabel>
#include <QListWidget>
#include <QPushButton>
#include <QSplitter>
#include <QVBoxLayout>

namespace handeye::meshplugin {

MeshPage::MeshPage(api::HostContext* host, QWidget* parent) : QWidget(parent), m_host(host) {
  auto* left = new QWidget;
  auto* l = new QVBoxLayout(left);
  l->addWidget(new QLabel(tr("Meshes")));
  m_list = new QListWidget;
  l->addWidget(m_list, 1);
  auto* row = new QHBoxLayout;
  m_method = new QComboBox;
  m_method->addItem(tr("paper heuristic"), QStringLiteral("paper"));
  m_method->addItem(tr("convex hull (qhull)"), QStringLiteral("hull"));
  m_fuse = new QPushButton(tr("Fuse all recordings"));
  row->addWidget(m_method);
  row->addWidget(m_fuse);
  l->addLayout(row);
  m_import = new QPushButton(tr("Import recordings..."));
  m_import->setToolTip(tr("A recording folder (images/, masks/, views.csv; optionally ground_truth.xyz, "
                          "gt_masks/, approach.csv) or a folder of them"));
  l->addWidget(m_import);
  m_cameras = new QCheckBox(tr("Show camera poses"));
  l->addWidget(m_cameras);
  m_info = new QLabel;
  m_info->setWordWrap(true);
  m_info->setTextInteractionFlags(Qt::TextSelectableByMouse);
  l->addWidget(m_info);
  m_pick = new QLabel(tr("Click the view to pick"));
  m_pick->setWordWrap(true);
  l->addWidget(m_pick);

  m_view = new MeshView;
  auto* split = new QSplitter;
  split->addWidget(left);
  split->addWidget(m_view);
  split->setStretchFactor(1, 3);
  auto* outer = new QHBoxLayout(this);
  outer->setContentsMargins(4, 4, 4, 4);
  outer->addWidget(split);

  connect(m_list, &QListWidget::currentRowChanged, this, [this] { showSelected(); });
  connect(m_fuse, &QPushButton::clicked, this, [this] { fuseAll(); });
  connect(m_import, &QPushButton::clicked, this, [this] {
    const QString dir = QFileDialog::getExistingDirectory(this, tr("Import recordings"), QDir::homePath());
    if (!dir.isEmpty()) importFrom(dir);
  });
  connect(m_cameras, &QCheckBox::toggled, this, [this](bool on) {
    m_view->state().showCameras = on;
    m_view->rerender();
  });
  connect(m_view, &MeshView::picked, this, [this](const QString& d) { m_pick->setText(tr("Picked: %1").arg(d)); });
  if (m_host) connect(m_host, &api::HostContext::projectChanged, this, [this] { reload(); });
  reload();
}

void MeshPage::reload() {
  const qint64 keep = m_list->currentItem() ? m_list->currentItem()->data(Qt::UserRole).toLongLong() : 0;
  m_list->blockSignals(true);
  m_list->clear();
  m_list->blockSignals(false);
  const QString path = m_host ? m_host->projectPath() : QString();
  m_fuse->setEnabled(!path.isEmpty());
  m_import->setEnabled(!path.isEmpty());
  if (path.isEmpty()) {
    m_info->setText(tr("No project open"));
    m_view->clear();
    return;
  }
  auto p = project::Project::open(path.toStdString(), true);
  if (!p) {
    m_info->setText(QString::fromStdString(p.message()));
    return;
  }
  auto meshes = (*p)->meshStore().meshes();
  if (!meshes) {
    m_info->setText(QString::fromStdString(meshes.message()));
    return;
  }
  m_list->blockSignals(true);
  project::MeshStore store = (*p)->meshStore();
  for (auto it = meshes->rbegin(); it != meshes->rend(); ++it) {
    // The stored evaluation's e_mean (`mesh evaluate`), so methods compare at a glance.
    // It comes before the triangle count, which a narrow list may cut off (the tooltip has all).
    QString error;
    if (auto ev = store.latestEvaluation(it->id); ev.ok() && ev->has_value())
      error = tr("e_mean %1 mm  ").arg((*ev)->eMean, 0, 'f', 1);
    auto* item = new QListWidgetItem(QStringLiteral("%1  %2  %3  %4(%5 triangles)")
                                         .arg(it->id)
                                         .arg(QString::fromStdString(it->recordingName), QString::fromStdString(it->method))
                                         .arg(error)
                                         .arg(it->triangles));
    item->setToolTip(item->text());
    item->setData(Qt::UserRole, qint64(it->id));
    m_list->addItem(item);
  }
  m_list->blockSignals(false);
  if (meshes->empty()) {
    m_info->setText(tr("No meshes yet: import recordings (or simulate them: handeye mesh simulate), then fuse"));
    m_view->clear();
    return;
  }
  if (!keep || !selectMesh(keep)) m_list->setCurrentRow(0);
}

bool MeshPage::selectMesh(qint64 id) {
  for (int i = 0; i < m_list->count(); ++i)
    if (m_list->item(i)->data(Qt::UserRole).toLongLong() == id) {
      if (m_list->currentRow() == i) showSelected();
      else m_list->setCurrentRow(i);
      return true;
    }
  return false;
}

void MeshPage::showSelected() {
  auto* item = m_list->currentItem();
  if (!item || !m_host) return;
  const qint64 id = item->data(Qt::UserRole).toLongLong();
  auto p = project::Project::open(m_host->projectPath().toStdString(), true);
  if (!p) {
    m_info->setText(QString::fromStdString(p.message()));
    return;
  }
  auto scene = meshScene(**p, id);
  if (!scene) {
    m_info->setText(QString::fromStdString(scene.message()));
    m_view->clear();
    return;
  }
  m_info->setText(QString::fromStdString(scene->caption));
  const QString err = m_view->setScene(*scene);
  if (!err.isEmpty()) m_info->setText(err);
}

bool MeshPage::importFrom(const QString& dir) {
  if (!m_host || m_host->projectPath().isEmpty()) return false;
  auto p = project::Project::open(m_host->projectPath().toStdString(), false);
  if (!p) {
    m_info->setText(QString::fromStdString(p.message()));
    return false;
  }
  auto recs = importRecordings(**p, dir.toStdString());
  if (!recs) {
    const QString error = tr("Nothing imported: %1").arg(QString::fromStdString(recs.message()));
    m_info->setText(error);
    m_host->showStatus(error);
    return false;
  }
  QStringList names;
  for (const auto& r : *recs) names << QString::fromStdString(r.name);
  const QString done = (recs->size() == 1 ? tr("imported 1 recording: %1; fuse it to make a mesh")
                                           : tr("imported %1 recordings: %2; fuse them to make meshes")
                                                 .arg(recs->size()))
                           .arg(names.join(QStringLiteral(", ")));
  p->reset();  // close before reload() opens the project again
  reload();
  m_info->setText(done);
  m_host->showStatus(done);
  return true;
}

void MeshPage::fuseAll() {
  if (!m_host || m_host->projectPath().isEmpty()) return;
  auto method = mesh::parseMethod(m_method->currentData().toString().toStdString());
  auto p = project::Project::open(m_host->projectPath().toStdString(), false);
  if (!p) {
    m_info->setText(QString::fromStdString(p.message()));
    return;
  }
  auto recs = (*p)->meshStore().recordings();
  if (!recs) {
    m_info->setText(QString::fromStdString(recs.message()));
    return;
  }
  int made = 0;
  QString last;
  for (const auto& r : *recs) {
    auto f = fuseRecording(**p, r.id, *method);
    if (f) ++made;
    else last = QString::fromStdString(f.message());
  }
  p->reset();
  reload();
  const QString status = tr("fused %1 of %2 recordings").arg(made).arg(recs->size()) +
                         (last.isEmpty() ? QString() : QStringLiteral("; ") + last);
  m_host->showStatus(status);
  if (!last.isEmpty()) m_pick->setText(status);
}

}  // namespace handeye::meshplugin
