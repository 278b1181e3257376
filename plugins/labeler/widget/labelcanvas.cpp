#include "labelcanvas.h"

#include "shortcuts.h"

#include <QCursor>
#include <QKeyEvent>
#include <QMouseEvent>
#include <QPaintEvent>
#include <QPainter>
#include <QWheelEvent>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace handeye::labeler {

namespace {

QColor classColor(const LabelSession& session) {
  const auto cls = session.currentClass();
  const QColor c(cls ? QString::fromStdString(cls->color) : QStringLiteral("#ff0000"));
  return c.isValid() ? c : QColor(Qt::red);
}

// Colours the pixels of `mask` inside `rect` into the ARGB32 premultiplied `overlay`.
void paintOverlay(QImage& overlay, const cv::Mat& mask, const cv::Rect& rect, QRgb on) {
  const cv::Rect r = rect & cv::Rect(0, 0, mask.cols, mask.rows);
  for (int y = r.y; y < r.y + r.height; ++y) {
    const std::uint8_t* src = mask.ptr<std::uint8_t>(y);
    auto* dst = reinterpret_cast<QRgb*>(overlay.scanLine(y));
    for (int x = r.x; x < r.x + r.width; ++x) dst[x] = src[x] ? on : 0u;
  }
}

// A 21x21 cursor: a round dot with a dark rim (brush) or a hollow square (eraser), so the two
// are told apart before the first stroke.
QCursor toolCursor(bool eraser) {
  QPixmap pm(21, 21);
  pm.fill(Qt::transparent);
  QPainter p(&pm);
  p.setRenderHint(QPainter::Antialiasing, !eraser);
  if (eraser) {
    p.setPen(QPen(Qt::black, 3));
    p.drawRect(3, 3, 14, 14);
    p.setPen(QPen(Qt::white, 1));
    p.drawRect(3, 3, 14, 14);
    p.drawLine(6, 14, 14, 6);
  } else {
    p.setPen(QPen(Qt::black, 2));
    p.setBrush(Qt::white);
    p.drawEllipse(QPointF(10, 10), 5, 5);
  }
  p.end();
  return QCursor(pm, 10, 10);
}

}  // namespace

LabelCanvas::LabelCanvas(LabelSession* session, QWidget* parent)
    : QWidget(parent), m_session(session) {
  setFocusPolicy(Qt::StrongFocus);
  setMouseTracking(true);
  setAttribute(Qt::WA_OpaquePaintEvent);
  setMinimumSize(200, 150);
  connect(m_session, &LabelSession::currentChanged, this, [this] {
    const QSize before = m_image.size();
    rebuildImage();
    cancelPolygon();
    clearFloodPreview();
    if (m_image.size() != before) m_fitPending = true;
    if (m_fitPending) fitToWindow();
    update();
  });
  connect(m_session, &LabelSession::maskChanged, this, &LabelCanvas::onMaskChanged);
  connect(m_session, &LabelSession::predictionChanged, this, [this] {
    rebuildPrediction();
    update();
  });
  rebuildImage();
  updateCursorShape();
}

void LabelCanvas::setTool(Tool tool) {
  cancelPolygon();
  clearFloodPreview();
  m_tool = tool;
  updateCursorShape();
  update();
}

void LabelCanvas::updateCursorShape() {
  switch (m_tool) {
    case Tool::Brush: setCursor(toolCursor(false)); break;
    case Tool::Eraser: setCursor(toolCursor(true)); break;
    case Tool::FloodFill: setCursor(Qt::PointingHandCursor); break;
    default: setCursor(Qt::CrossCursor); break;
  }
}

void LabelCanvas::setOtherClassesVisible(bool visible) {
  m_othersVisible = visible;
  update();
}

QString LabelCanvas::imageName() const {
  const int i = m_session->currentIndex();
  return i >= 0 && i < static_cast<int>(m_session->images().size())
             ? QString::fromStdString(m_session->images()[i].info.name)
             : QString();
}

QString LabelCanvas::statusText() const {
  QString text = tr("zoom %1%").arg(std::lround(m_zoom * 100));
  if (m_image.isNull() || m_cursor.x() < 0) return text;
  const cv::Point p = imagePoint(m_cursor);
  const cv::Mat& img = m_session->image();
  if (!cv::Rect(0, 0, img.cols, img.rows).contains(p)) return text;
  text += tr(" \u00b7 x %1, y %2").arg(p.x).arg(p.y);
  if (img.channels() == 1) {
    text += tr(" \u00b7 grey %1").arg(img.at<std::uint8_t>(p));
  } else {
    const cv::Vec3b bgr = img.at<cv::Vec3b>(p);
    text += tr(" \u00b7 RGB %1 %2 %3").arg(bgr[2]).arg(bgr[1]).arg(bgr[0]);
  }
  const cv::Mat& mask = m_session->mask();
  if (!mask.empty()) text += tr(" \u00b7 mask %1").arg(mask.at<std::uint8_t>(p));
  return text;
}

void LabelCanvas::rebuildOthers() {
  m_others = QImage();
  if (m_image.isNull() || m_session->otherMasks().empty()) return;
  m_others = QImage(m_image.size(), QImage::Format_ARGB32_Premultiplied);
  m_others.fill(0);
  for (const auto& [cls, mask] : m_session->otherMasks()) {
    QColor c(QString::fromStdString(cls.color));
    if (!c.isValid()) c = Qt::gray;
    const QRgb on = c.rgba() | 0xff000000u;
    for (int y = 0; y < mask.rows; ++y) {
      const std::uint8_t* src = mask.ptr<std::uint8_t>(y);
      auto* dst = reinterpret_cast<QRgb*>(m_others.scanLine(y));
      for (int x = 0; x < mask.cols; ++x)
        if (src[x]) dst[x] = on;
    }
  }
}

void LabelCanvas::clearFloodPreview() {
  if (!m_floodPreview.isNull()) update();
  m_floodPreview = QImage();
  m_floodSeed = cv::Point(-1, -1);
  m_floodPreviewPixels = 0;
}

void LabelCanvas::updateFloodPreview(const cv::Point& p) {
  const cv::Mat& img = m_session->image();
  if (img.empty() || !cv::Rect(0, 0, img.cols, img.rows).contains(p)) {
    clearFloodPreview();
    return;
  }
  if (p == m_floodSeed) return;
  cv::Mat region;
  auto box = floodRegion(img, p, m_tolerance, region);
  if (!box) {
    clearFloodPreview();
    return;
  }
  m_floodSeed = p;
  m_floodPreviewPixels = cv::countNonZero(region);
  if (m_floodPreview.size() != m_image.size())
    m_floodPreview = QImage(m_image.size(), QImage::Format_ARGB32_Premultiplied);
  m_floodPreview.fill(0);
  paintOverlay(m_floodPreview, region, box.value(), qRgba(255, 255, 255, 255));
  update();
}

void LabelCanvas::setBrushRadius(int radius) {
  radius = std::clamp(radius, 1, 200);
  if (radius == m_radius) return;
  m_radius = radius;
  update();
  emit brushRadiusChanged(radius);
}

void LabelCanvas::setOpacity(double opacity) {
  m_opacity = std::clamp(opacity, 0.0, 1.0);
  update();
}

void LabelCanvas::setMaskVisible(bool visible) {
  m_maskVisible = visible;
  update();
}

void LabelCanvas::setPredictionVisible(bool visible) {
  m_predictionVisible = visible;
  update();
}

void LabelCanvas::setHelpVisible(bool visible) {
  m_helpVisible = visible;
  update();
}

void LabelCanvas::rebuildImage() {
  const cv::Mat& img = m_session->image();
  if (img.empty()) {
    m_image = QImage();
    m_overlay = QImage();
    m_prediction = QImage();
    m_strokes.release();
    m_strokesImg = QImage();
    return;
  }
  cv::Mat rgb;
  if (img.channels() == 1)
    cv::cvtColor(img, rgb, cv::COLOR_GRAY2RGB);
  else
    cv::cvtColor(img, rgb, cv::COLOR_BGR2RGB);
  m_image = QImage(rgb.data, rgb.cols, rgb.rows, static_cast<int>(rgb.step), QImage::Format_RGB888)
                .copy();
  m_overlay = QImage(img.cols, img.rows, QImage::Format_ARGB32_Premultiplied);
  m_overlay.fill(0);
  rebuildOverlay(cv::Rect(0, 0, img.cols, img.rows));
  rebuildOthers();
  rebuildPrediction();
  m_strokes.release();
  m_strokesImg = QImage();
}

void LabelCanvas::rebuildOverlay(const cv::Rect& rect) {
  const cv::Mat& mask = m_session->mask();
  if (m_overlay.isNull()) return;
  if (mask.empty() || mask.size() != cv::Size(m_overlay.width(), m_overlay.height())) {
    m_overlay.fill(0);
    return;
  }
  paintOverlay(m_overlay, mask, rect, classColor(*m_session).rgba() | 0xff000000u);
  // The mask changed (a stroke, a fill, undo): the mask value under the cursor may have too.
  emit statusChanged();
}

void LabelCanvas::rebuildPrediction() {
  const cv::Mat& pred = m_session->prediction();
  if (pred.empty() || m_image.isNull() || pred.size() != cv::Size(m_image.width(), m_image.height())) {
    m_prediction = QImage();
    return;
  }
  m_prediction = QImage(pred.cols, pred.rows, QImage::Format_ARGB32_Premultiplied);
  m_prediction.fill(0);
  paintOverlay(m_prediction, pred, cv::Rect(0, 0, pred.cols, pred.rows), qRgba(0, 200, 255, 255));
}

void LabelCanvas::onMaskChanged(const QRect& rect) {
  const cv::Rect r = toCvRect(rect);
  rebuildOverlay(r);
  repaintImageRect(r);
}

void LabelCanvas::repaintImageRect(const cv::Rect& rect) {
  if (rect.area() > 0) update(toWidget(toQRect(rect)));
}

void LabelCanvas::fitToWindow() {
  m_fitPending = true;  // stays fitted through resizes until the user zooms or pans
  if (m_image.isNull() || width() <= 0 || height() <= 0) return;
  m_zoom = std::min(static_cast<double>(width()) / m_image.width(),
                    static_cast<double>(height()) / m_image.height());
  m_offset = QPointF((width() - m_image.width() * m_zoom) / 2.0,
                     (height() - m_image.height() * m_zoom) / 2.0);
  update();
  emit statusChanged();
}

QPointF LabelCanvas::toImage(const QPointF& widgetPos) const {
  return (widgetPos - m_offset) / m_zoom;
}

QRect LabelCanvas::toWidget(const QRect& imageRect) const {
  const QRectF r(m_offset.x() + imageRect.x() * m_zoom, m_offset.y() + imageRect.y() * m_zoom,
                 imageRect.width() * m_zoom, imageRect.height() * m_zoom);
  return r.toAlignedRect().adjusted(-2, -2, 2, 2);
}

cv::Point LabelCanvas::imagePoint(const QPointF& widgetPos) const {
  const QPointF p = toImage(widgetPos);
  return cv::Point(static_cast<int>(std::floor(p.x())), static_cast<int>(std::floor(p.y())));
}

QRect LabelCanvas::cursorRect(const QPointF& widgetPos) const {
  const double r = (m_radius + 1) * m_zoom + 3;
  return QRectF(widgetPos.x() - r, widgetPos.y() - r, 2 * r, 2 * r).toAlignedRect();
}

void LabelCanvas::paintEvent(QPaintEvent* event) {
  QPainter p(this);
  const QRect exposed = event->rect();
  p.fillRect(exposed, QColor(48, 48, 48));
  if (!m_image.isNull()) {
    // Draw only the image pixels under the exposed rectangle (dirty-rect repaint).
    const QPointF tl = toImage(exposed.topLeft());
    const QPointF br = toImage(exposed.bottomRight() + QPoint(1, 1));
    QRect src(QPoint(static_cast<int>(std::floor(tl.x())) - 1, static_cast<int>(std::floor(tl.y())) - 1),
              QPoint(static_cast<int>(std::ceil(br.x())) + 1, static_cast<int>(std::ceil(br.y())) + 1));
    src &= m_image.rect();
    if (!src.isEmpty()) {
      const QRectF target(m_offset.x() + src.x() * m_zoom, m_offset.y() + src.y() * m_zoom,
                          src.width() * m_zoom, src.height() * m_zoom);
      p.setClipRect(exposed);
      p.drawImage(target, m_image, src);
      p.setOpacity(m_opacity);
      // The other classes first, the current class on top.
      if (m_maskVisible && m_othersVisible && !m_others.isNull()) p.drawImage(target, m_others, src);
      if (m_maskVisible && !m_overlay.isNull()) p.drawImage(target, m_overlay, src);
      if (m_predictionVisible && !m_prediction.isNull()) p.drawImage(target, m_prediction, src);
      p.setOpacity(0.8);
      if (!m_strokesImg.isNull()) p.drawImage(target, m_strokesImg, src);
      if (!m_floodPreview.isNull() && m_tool == Tool::FloodFill) {
        p.setOpacity(0.45);
        p.drawImage(target, m_floodPreview, src);
      }
      p.setOpacity(1.0);
    }
  }
  // Polygon in progress.
  if (!m_polygon.empty()) {
    p.setPen(QPen(m_tool == Tool::PolygonErase ? Qt::white : Qt::yellow, 1.5));
    QPolygonF poly;
    for (const auto& pt : m_polygon)
      poly << m_offset + QPointF(pt.x + 0.5, pt.y + 0.5) * m_zoom;
    p.drawPolyline(poly);
    if (m_cursor.x() >= 0) p.drawLine(poly.back(), m_cursor);
    for (const QPointF& q : poly) p.drawEllipse(q, 3, 3);
  }
  // Brush ring.
  if (m_cursor.x() >= 0 && (m_tool == Tool::Brush || m_tool == Tool::Eraser || m_tool == Tool::GrabCut)) {
    p.setPen(QPen(Qt::white, 1));
    p.setBrush(Qt::NoBrush);
    p.drawEllipse(m_cursor, m_radius * m_zoom, m_radius * m_zoom);
  }
  paintCaption(p);
  if (m_helpVisible) paintHelp(p);
}

void LabelCanvas::paintCaption(QPainter& p) {
  const QString name = imageName();
  if (name.isEmpty()) return;
  QFont f = font();
  f.setBold(true);
  p.setFont(f);
  const QFontMetrics fm(f);
  const QRect box(6, 6, fm.horizontalAdvance(name) + 12, fm.height() + 6);
  p.setClipping(false);
  p.setOpacity(1.0);
  p.setPen(Qt::NoPen);
  p.setBrush(QColor(0, 0, 0, 170));
  p.drawRoundedRect(box, 4, 4);
  p.setPen(Qt::white);
  p.drawText(box, Qt::AlignCenter, name);
  p.setFont(font());
}

void LabelCanvas::paintHelp(QPainter& p) {
  const QFontMetrics fm(font());
  const int line = fm.height() + 2;
  int keyWidth = 0;
  int descWidth = 0;
  for (const auto& b : kBindings) {
    keyWidth = std::max(keyWidth, fm.horizontalAdvance(QString::fromUtf8(b.keys)));
    descWidth = std::max(descWidth, fm.horizontalAdvance(QString::fromUtf8(b.description)));
  }
  const int w = keyWidth + descWidth + 48;
  const int h = line * (static_cast<int>(kBindings.size()) + 2) + 16;
  const QRect box((width() - w) / 2, std::max(8, (height() - h) / 2), w, h);
  p.setOpacity(1.0);
  p.setPen(Qt::NoPen);
  p.setBrush(QColor(0, 0, 0, 200));
  p.drawRoundedRect(box, 8, 8);
  p.setPen(Qt::white);
  int y = box.top() + 8 + fm.ascent();
  p.drawText(box.left() + 16, y, tr("Labeler shortcuts (F1 or ? closes)"));
  y += 2 * line;
  for (const auto& b : kBindings) {
    p.setPen(QColor(255, 220, 120));
    p.drawText(box.left() + 16, y, QString::fromUtf8(b.keys));
    p.setPen(Qt::white);
    p.drawText(box.left() + 32 + keyWidth, y, QString::fromUtf8(b.description));
    y += line;
  }
}

void LabelCanvas::resizeEvent(QResizeEvent*) {
  if (m_fitPending) fitToWindow();
}

void LabelCanvas::strokeTo(const cv::Point& p) {
  cv::Mat& mask = m_session->mask();
  const cv::Rect r = paintSegment(mask, m_last, p, m_radius, m_strokeErase);
  m_recorder.touch(r);
  m_last = p;
  rebuildOverlay(r);
  repaintImageRect(r);
}

void LabelCanvas::finishEdit(const QString& note) {
  const MaskPatch patch = m_recorder.finish(m_session->mask());
  if (patch.empty()) return;
  emit editFinished(patch, note);
  m_session->maskEdited(patch.rect, note.toStdString());
}

void LabelCanvas::mousePressEvent(QMouseEvent* event) {
  setFocus(Qt::MouseFocusReason);
  const QPointF pos = event->position();
  if (event->button() == Qt::MiddleButton || (event->button() == Qt::LeftButton && m_spaceHeld)) {
    m_panning = true;
    m_panStart = pos;
    return;
  }
  if (m_session->mask().empty()) return;
  const bool left = event->button() == Qt::LeftButton;
  const bool right = event->button() == Qt::RightButton;
  if (!left && !right) return;
  const cv::Point p = imagePoint(pos);
  switch (m_tool) {
    case Tool::Brush:
    case Tool::Eraser:
      m_session->setEditing(true);
      m_recorder.begin(m_session->mask());
      m_stroking = true;
      m_strokeErase = (m_tool == Tool::Eraser) == left;
      m_last = p;
      strokeTo(p);
      break;
    case Tool::PolygonFill:
    case Tool::PolygonErase:
      if (left) {
        m_polygon.push_back(p);
        update();
      } else {
        cancelPolygon();
      }
      break;
    case Tool::FloodFill: {
      m_recorder.begin(m_session->mask());
      auto r = floodFillSimilar(m_session->mask(), m_session->image(), p, m_tolerance, right);
      if (!r) {
        m_recorder.cancel();
        emit toolError(QString::fromStdString(r.message()));
        return;
      }
      m_recorder.touch(r.value());
      rebuildOverlay(r.value());
      repaintImageRect(r.value());
      finishEdit(right ? tr("flood erase") : tr("flood fill"));
      break;
    }
    case Tool::GrabCut:
      if (m_strokes.empty()) {
        m_strokes = cv::Mat::zeros(m_session->image().size(), CV_8UC1);
        m_strokesImg = QImage(m_image.size(), QImage::Format_ARGB32_Premultiplied);
        m_strokesImg.fill(0);
      }
      m_stroking = true;
      m_strokeValue = left ? 1 : 2;
      m_last = p;
      mouseMoveEvent(event);
      break;
  }
}

void LabelCanvas::mouseMoveEvent(QMouseEvent* event) {
  const QPointF pos = event->position();
  if (m_panning) {
    m_offset += pos - m_panStart;
    m_panStart = pos;
    m_fitPending = false;
    update();
    return;
  }
  const bool ring = m_tool == Tool::Brush || m_tool == Tool::Eraser || m_tool == Tool::GrabCut;
  if (ring && m_cursor.x() >= 0) update(cursorRect(m_cursor));
  if (!m_polygon.empty()) update();
  m_cursor = pos;
  emit statusChanged();
  if (m_tool == Tool::FloodFill) updateFloodPreview(imagePoint(pos));
  if (ring) update(cursorRect(m_cursor));
  if (!m_stroking) return;
  const cv::Point p = imagePoint(pos);
  if (m_tool == Tool::GrabCut) {
    const int r = std::max(2, m_radius / 3);
    cv::line(m_strokes, m_last, p, cv::Scalar(m_strokeValue), 2 * r + 1, cv::LINE_8);
    cv::circle(m_strokes, p, r, cv::Scalar(m_strokeValue), cv::FILLED);
    const cv::Rect box = (cv::Rect(std::min(m_last.x, p.x) - r - 1, std::min(m_last.y, p.y) - r - 1,
                                   std::abs(m_last.x - p.x) + 2 * r + 3,
                                   std::abs(m_last.y - p.y) + 2 * r + 3)) &
                         cv::Rect(0, 0, m_strokes.cols, m_strokes.rows);
    for (int y = box.y; y < box.y + box.height; ++y) {
      const std::uint8_t* s = m_strokes.ptr<std::uint8_t>(y);
      auto* d = reinterpret_cast<QRgb*>(m_strokesImg.scanLine(y));
      for (int x = box.x; x < box.x + box.width; ++x)
        d[x] = s[x] == 1 ? qRgba(0, 255, 0, 255) : s[x] == 2 ? qRgba(255, 0, 0, 255) : 0u;
    }
    m_last = p;
    repaintImageRect(box);
    return;
  }
  strokeTo(p);
}

void LabelCanvas::mouseReleaseEvent(QMouseEvent* event) {
  if (m_panning && (event->button() == Qt::MiddleButton || event->button() == Qt::LeftButton)) {
    m_panning = false;
    return;
  }
  if (!m_stroking) return;
  m_stroking = false;
  if (m_tool == Tool::GrabCut) {
    runGrabCut();
    return;
  }
  finishEdit(m_strokeErase ? tr("eraser") : tr("brush"));
  m_session->setEditing(false);
}

void LabelCanvas::runGrabCut() {
  if (m_strokes.empty()) return;
  const bool haveFg = cv::countNonZero(m_strokes == 1) > 0;
  const bool haveBg = cv::countNonZero(m_strokes == 2) > 0;
  if (!haveFg || !haveBg) return;  // wait for both kinds of stroke
  m_recorder.begin(m_session->mask());
  auto r = grabCutStrokes(m_session->mask(), m_session->image(), m_strokes);
  if (!r) {
    m_recorder.cancel();
    emit toolError(QString::fromStdString(r.message()));
    return;
  }
  m_recorder.touch(r.value());
  rebuildOverlay(r.value());
  repaintImageRect(r.value());
  finishEdit(tr("grabcut"));
}

void LabelCanvas::mouseDoubleClickEvent(QMouseEvent* event) {
  if ((m_tool == Tool::PolygonFill || m_tool == Tool::PolygonErase) &&
      event->button() == Qt::LeftButton) {
    closePolygon();
    return;
  }
  mousePressEvent(event);
}

void LabelCanvas::closePolygon() {
  if (m_tool != Tool::PolygonFill && m_tool != Tool::PolygonErase) return;
  std::vector<cv::Point> poly;
  // A double-click also delivered a press at the same spot: drop repeated points.
  for (const auto& p : m_polygon)
    if (poly.empty() || poly.back() != p) poly.push_back(p);
  m_polygon.clear();
  update();
  if (poly.size() < 3 || m_session->mask().empty()) return;
  const bool erase = m_tool == Tool::PolygonErase;
  m_recorder.begin(m_session->mask());
  const cv::Rect r = fillPolygon(m_session->mask(), poly, erase);
  m_recorder.touch(r);
  rebuildOverlay(r);
  repaintImageRect(r);
  finishEdit(erase ? tr("polygon erase") : tr("polygon fill"));
}

void LabelCanvas::cancelPolygon() {
  m_polygon.clear();
  if (m_stroking && (m_tool == Tool::Brush || m_tool == Tool::Eraser)) {
    // Abandoning a stroke keeps what was painted as an edit (it is already in the mask).
    m_stroking = false;
    finishEdit(tr("brush"));
    m_session->setEditing(false);
  }
  m_stroking = false;
  m_strokes.release();
  m_strokesImg = QImage();
  update();
}

void LabelCanvas::wheelEvent(QWheelEvent* event) {
  const double steps = event->angleDelta().y() / 120.0;
  if (steps == 0) return;
  if (event->modifiers() & Qt::ControlModifier) {
    setBrushRadius(m_radius + static_cast<int>(std::lround(steps * std::max(1, m_radius / 5))));
  } else {
    const QPointF pos = event->position();
    const QPointF anchor = toImage(pos);
    m_zoom = std::clamp(m_zoom * std::pow(1.25, steps), 0.02, 64.0);
    m_fitPending = false;
    m_offset = pos - anchor * m_zoom;
    update();
    emit statusChanged();
  }
  event->accept();
}

void LabelCanvas::keyPressEvent(QKeyEvent* event) {
  if (event->key() == Qt::Key_Space) {
    if (!event->isAutoRepeat()) m_spaceHeld = true;
    event->accept();
    return;
  }
  QWidget::keyPressEvent(event);
}

void LabelCanvas::keyReleaseEvent(QKeyEvent* event) {
  if (event->key() == Qt::Key_Space) {
    if (!event->isAutoRepeat()) m_spaceHeld = false;
    event->accept();
    return;
  }
  QWidget::keyReleaseEvent(event);
}

void LabelCanvas::leaveEvent(QEvent*) {
  if (m_cursor.x() >= 0) update(cursorRect(m_cursor));
  m_cursor = QPointF(-1, -1);
  clearFloodPreview();
  emit statusChanged();
}

}  // namespace handeye::labeler
