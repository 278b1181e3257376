#pragma once
// The 3D view of the Mesh page: VTK renders offscreen (meshvtk::SceneRenderer; Debian's VTK Qt
// module is Qt5, so no QVTKOpenGLWidget) and this widget shows the picture. Drag to rotate, wheel
// to zoom, click to pick.

#include "meshviewstate.h"

#include <handeye/meshvtk/backend.h>

#include <memory>

#include <QImage>
#include <QWidget>

namespace handeye::meshplugin {

class MeshView : public QWidget {
  Q_OBJECT
 public:
  explicit MeshView(QWidget* parent = nullptr);
  /// Shows a scene (renders at once); an error is shown in the view and returned.
  QString setScene(const meshvtk::MeshScene& scene);
  /// Clears the view.
  void clear();
  const MeshViewState& state() const { return m_state; }
  MeshViewState& state() { return m_state; }
  /// The last rendered picture (empty before the first).
  const QImage& picture() const { return m_picture; }
  /// Renders again with the current state; returns an error message or an empty string.
  QString rerender();
  QSize sizeHint() const override { return {720, 540}; }

 signals:
  /// A click picked something: "surface point at (12.3, -4.0, 8.1) mm" or "nothing".
  void picked(const QString& description);
  void rendered();

 protected:
  void paintEvent(QPaintEvent*) override;
  void resizeEvent(QResizeEvent*) override;
  void mousePressEvent(QMouseEvent*) override;
  void mouseMoveEvent(QMouseEvent*) override;
  void mouseReleaseEvent(QMouseEvent*) override;
  void wheelEvent(QWheelEvent*) override;

 private:
  std::unique_ptr<meshvtk::RendererHandle> m_renderer;  ///< created on the first scene
  MeshViewState m_state;
  QImage m_picture;
  QString m_message;
  bool m_hasScene = false;
  QPoint m_pressAt, m_lastAt;
  bool m_dragged = false;
};

}  // namespace handeye::meshplugin
