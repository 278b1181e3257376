// GraphView (graphview.h).

#include "graphview.h"

#include <QGraphicsScene>
#include <QGraphicsSvgItem>
#include <QMouseEvent>
#include <QSvgRenderer>
#include <QWheelEvent>

#include <algorithm>
#include <cmath>

namespace handeye::evolution {

GraphView::GraphView(QWidget* parent) : QGraphicsView(parent) {
  setScene(new QGraphicsScene(this));
  setDragMode(QGraphicsView::ScrollHandDrag);
  setTransformationAnchor(QGraphicsView::AnchorUnderMouse);
  setResizeAnchor(QGraphicsView::AnchorViewCenter);
  setRenderHints(QPainter::Antialiasing | QPainter::SmoothPixmapTransform);
  setBackgroundBrush(Qt::white);
  setToolTip(tr("wheel: zoom around the cursor · drag: pan · double-click: fit"));
}

GraphView::~GraphView() = default;

bool GraphView::load(const QByteArray& svg) {
  // A zoomed view keeps its zoom and centre through the new bests of a run that is going.
  const bool keep = !m_fitted && m_item;
  const QTransform kept = transform();
  const QPointF centre = mapToScene(viewport()->rect().center());
  scene()->clear();
  m_item = nullptr;
  delete m_renderer;
  m_renderer = new QSvgRenderer(svg, this);
  if (!m_renderer->isValid()) return false;
  m_item = new QGraphicsSvgItem;
  m_item->setSharedRenderer(m_renderer);
  scene()->addItem(m_item);
  scene()->setSceneRect(m_item->boundingRect());
  if (keep) {
    setTransform(kept);
    centerOn(centre);
  } else {
    fit();
  }
  return true;
}

double GraphView::zoom() const { return transform().m11(); }

double GraphView::fitZoom() const {
  if (!m_item) return 1.0;
  const QRectF r = m_item->boundingRect();
  const QSize v = viewport()->size();
  if (r.width() <= 0 || r.height() <= 0 || v.width() <= 2 || v.height() <= 2) return 1.0;
  return std::min((v.width() - 2) / r.width(), (v.height() - 2) / r.height());
}

void GraphView::fit() {
  m_fitted = true;
  if (!m_item) return;
  const double z = fitZoom();
  setTransform(QTransform::fromScale(z, z));
  centerOn(m_item);
}

void GraphView::wheelEvent(QWheelEvent* event) {
  if (!m_item) return;
  const double steps = event->angleDelta().y() / 120.0;
  if (steps == 0) return;
  // From half the fitting zoom (the whole graph small in the middle) to 8 pixels per unit.
  const double lo = fitZoom() * 0.5, hi = std::max(8.0, fitZoom());
  const double target = std::clamp(zoom() * std::pow(1.25, steps), lo, hi);
  const double factor = target / zoom();
  scale(factor, factor);
  m_fitted = false;
  event->accept();
}

void GraphView::mouseDoubleClickEvent(QMouseEvent* event) {
  fit();
  event->accept();
}

void GraphView::resizeEvent(QResizeEvent* event) {
  QGraphicsView::resizeEvent(event);
  if (m_fitted) fit();
}

}  // namespace handeye::evolution
