#include "meshview.h"

#include "vtkbackend.h"

#include <QMouseEvent>
#include <QPainter>
#include <QWheelEvent>

#include <cstdio>

namespace handeye::meshplugin {

MeshView::MeshView(QWidget* parent) : QWidget(parent) {
  setMinimumSize(240, 180);
  setMouseTracking(false);
  setToolTip(tr("Drag to rotate, wheel to zoom, click to pick"));
}

QString MeshView::setScene(const meshvtk::MeshScene& scene) {
  m_hasScene = false;
  if (!m_renderer) {
    auto vtk = vtkApi();
    if (!vtk) {
      m_message = QString::fromStdString(vtk.message());
      update();
      return m_message;
    }
    m_renderer.reset((*vtk)->newRenderer());
  }
  if (auto r = m_renderer->setScene(scene); !r) {
    m_message = QString::fromStdString(r.message());
    update();
    return m_message;
  }
  m_hasScene = true;
  return rerender();
}

void MeshView::clear() {
  m_hasScene = false;
  m_picture = QImage();
  m_message.clear();
  update();
}

QString MeshView::rerender() {
  if (!m_hasScene) return {};
  auto img = m_renderer->render(m_state.params(width(), height()));
  if (!img) {
    m_message = QString::fromStdString(img.message());
    m_picture = QImage();
  } else {
    m_message.clear();
    m_picture = QImage(img->data, img->cols, img->rows, int(img->step), QImage::Format_BGR888).copy();
  }
  update();
  emit rendered();
  return m_message;
}

void MeshView::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.fillRect(rect(), QColor(245, 247, 250));
  if (!m_picture.isNull()) p.drawImage(QPoint(0, 0), m_picture);
  else p.drawText(rect(), Qt::AlignCenter | Qt::TextWordWrap, m_message.isEmpty() ? tr("No mesh selected") : m_message);
}

void MeshView::resizeEvent(QResizeEvent*) {
  if (m_hasScene) rerender();
}

void MeshView::mousePressEvent(QMouseEvent* e) {
  m_pressAt = m_lastAt = e->position().toPoint();
  m_dragged = false;
}

void MeshView::mouseMoveEvent(QMouseEvent* e) {
  if (!(e->buttons() & Qt::LeftButton)) return;
  const QPoint at = e->position().toPoint();
  if ((at - m_pressAt).manhattanLength() > 3) m_dragged = true;
  if (!m_dragged) return;
  m_state.drag(at.x() - m_lastAt.x(), at.y() - m_lastAt.y());
  m_lastAt = at;
  rerender();
}

void MeshView::mouseReleaseEvent(QMouseEvent* e) {
  if (m_dragged || !m_hasScene) return;
  const QPoint at = e->position().toPoint();
  auto r = m_renderer->pick(at.x(), at.y());
  if (!r || !r->hit) {
    emit picked(tr("nothing"));
    return;
  }
  char text[160];
  std::snprintf(text, sizeof text, "%s at (%.1f, %.1f, %.1f) mm", r->what.c_str(), r->position.x(), r->position.y(),
                r->position.z());
  QString d = QString::fromUtf8(text);
  if (r->sphereError >= 0) d += QStringLiteral(", e = %1 mm").arg(r->sphereError, 0, 'f', 1);
  emit picked(d);
}

void MeshView::wheelEvent(QWheelEvent* e) {
  m_state.wheel(e->angleDelta().y() / 120.0);
  rerender();
  e->accept();
}

}  // namespace handeye::meshplugin
