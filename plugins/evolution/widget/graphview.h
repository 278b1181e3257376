#pragma once
// The Program tab's graph of the active nodes (Fig. 9): an SVG drawn to fit, that the wheel
// zooms around the cursor, a drag pans and a double-click fits again (as image viewers do), so
// a large program's node labels can be read.

#include <QByteArray>
#include <QGraphicsView>

class QGraphicsSvgItem;
class QSvgRenderer;

namespace handeye::evolution {

class GraphView : public QGraphicsView {
  Q_OBJECT
 public:
  explicit GraphView(QWidget* parent = nullptr);
  ~GraphView() override;

  /// Shows an SVG (replacing the previous one): fitted to the view, or at the user's zoom and
  /// centre when they zoomed the previous one; false when it does not parse.
  bool load(const QByteArray& svg);
  /// How many screen pixels an SVG unit takes now.
  double zoom() const;
  /// The zoom that fits the whole graph in the view.
  double fitZoom() const;
  /// Fits the whole graph in the view (and follows the view's size again).
  void fit();

 protected:
  void wheelEvent(QWheelEvent* event) override;
  void mouseDoubleClickEvent(QMouseEvent* event) override;
  void resizeEvent(QResizeEvent* event) override;

 private:
  QSvgRenderer* m_renderer = nullptr;
  QGraphicsSvgItem* m_item = nullptr;
  bool m_fitted = true;  // the user has not zoomed: resizing refits
};

}  // namespace handeye::evolution
