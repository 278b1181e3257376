#pragma once
// The labeler's drawing surface: the image with the mask (and optionally a filter prediction)
// as overlays, zoom and pan, and the editing tools. Every tool computes through maskedit.h;
// this class only turns mouse events into tool calls and repaints the changed rectangle.

#include "labelsession.h"
#include "maskedit.h"

#include <QImage>
#include <QPointF>
#include <QWidget>

#include <vector>

namespace handeye::labeler {

/// The editing tools of the canvas.
enum class Tool { Brush, Eraser, PolygonFill, PolygonErase, FloodFill, GrabCut };

class LabelCanvas : public QWidget {
  Q_OBJECT
 public:
  /// A canvas showing `session`'s current image and mask.
  explicit LabelCanvas(LabelSession* session, QWidget* parent = nullptr);

  /// Selects a tool (open polygons and GrabCut strokes are dropped).
  void setTool(Tool tool);
  Tool tool() const { return m_tool; }
  /// Brush radius in image pixels, clamped to [1, 200].
  void setBrushRadius(int radius);
  int brushRadius() const { return m_radius; }
  /// Flood fill tolerance per channel, [0, 255].
  void setTolerance(int tolerance) {
    m_tolerance = tolerance;
    m_floodSeed = cv::Point(-1, -1);  // the preview is recomputed at the next move
  }
  int tolerance() const { return m_tolerance; }
  /// Overlay opacity in [0, 1].
  void setOpacity(double opacity);
  double opacity() const { return m_opacity; }
  /// Shows or hides the mask overlay.
  void setMaskVisible(bool visible);
  bool maskVisible() const { return m_maskVisible; }
  /// Shows or hides the prediction overlay.
  void setPredictionVisible(bool visible);
  bool predictionVisible() const { return m_predictionVisible; }
  /// Shows or hides the help overlay.
  void setHelpVisible(bool visible);
  bool helpVisible() const { return m_helpVisible; }

  /// Zoom factor (widget pixels per image pixel).
  double zoom() const { return m_zoom; }
  /// Scales the image to fit the widget and centres it.
  void fitToWindow();
  /// Maps a widget position to image coordinates.
  QPointF toImage(const QPointF& widgetPos) const;
  /// Maps an image position (pixel centre at +0.5) to widget coordinates.
  QPointF toWidgetPoint(const QPointF& imagePos) const { return m_offset + imagePos * m_zoom; }
  /// Maps an image rectangle to the widget rectangle covering it.
  QRect toWidget(const QRect& imageRect) const;

  /// Closes the open polygon and fills / erases it.
  void closePolygon();
  /// Drops the open polygon and GrabCut strokes.
  void cancelPolygon();
  /// Number of points of the open polygon.
  int polygonPoints() const { return static_cast<int>(m_polygon.size()); }

  /// Name of the image shown (drawn in the canvas's top-left corner).
  QString imageName() const;
  /// Pixels the flood fill would select at the cursor (its preview), 0 when none is shown.
  int floodPreviewPixels() const { return m_floodPreviewPixels; }
  /// "zoom 250% · x 12, y 40 · RGB 200 180 170 · mask 255" for the pixel under the cursor
  /// ("zoom 250%" alone when the cursor is not on the image).
  QString statusText() const;
  /// Whether the other classes' masks are drawn under the current one.
  void setOtherClassesVisible(bool visible);
  bool otherClassesVisible() const { return m_othersVisible; }

 signals:
  /// A finished edit of (image, class): the page puts it on the undo stack.
  void editFinished(const handeye::labeler::MaskPatch& patch, const QString& note);
  /// A tool failed (e.g. GrabCut without a background stroke).
  void toolError(const QString& message);
  /// The brush radius changed (Ctrl+wheel, [ and ]).
  void brushRadiusChanged(int radius);
  /// The cursor moved, the zoom or the mask changed: statusText() has news.
  void statusChanged();

 protected:
  void paintEvent(QPaintEvent* event) override;
  void resizeEvent(QResizeEvent* event) override;
  void mousePressEvent(QMouseEvent* event) override;
  void mouseMoveEvent(QMouseEvent* event) override;
  void mouseReleaseEvent(QMouseEvent* event) override;
  void mouseDoubleClickEvent(QMouseEvent* event) override;
  void wheelEvent(QWheelEvent* event) override;
  void keyPressEvent(QKeyEvent* event) override;
  void keyReleaseEvent(QKeyEvent* event) override;
  void leaveEvent(QEvent* event) override;

 private:
  void rebuildImage();
  void rebuildOverlay(const cv::Rect& rect);
  void rebuildPrediction();
  void onMaskChanged(const QRect& rect);
  void repaintImageRect(const cv::Rect& rect);
  void finishEdit(const QString& note);
  void strokeTo(const cv::Point& p);
  void runGrabCut();
  QRect cursorRect(const QPointF& widgetPos) const;
  cv::Point imagePoint(const QPointF& widgetPos) const;
  void paintHelp(class QPainter& painter);
  void paintCaption(class QPainter& painter);
  void rebuildOthers();
  void updateFloodPreview(const cv::Point& p);
  void clearFloodPreview();
  void updateCursorShape();

  LabelSession* m_session;
  Tool m_tool = Tool::Brush;
  int m_radius = 10;
  int m_tolerance = kDefaultFloodTolerance;
  bool m_othersVisible = true;
  QImage m_others;        ///< the other classes' masks, each in its colour
  QImage m_floodPreview;  ///< the region a flood fill would take at the cursor
  cv::Point m_floodSeed{-1, -1};
  int m_floodPreviewPixels = 0;
  double m_opacity = 0.5;
  bool m_maskVisible = true;
  bool m_predictionVisible = true;
  bool m_helpVisible = false;

  QImage m_image;       ///< the current image, RGB888
  QImage m_overlay;     ///< class colour where the mask is set, transparent elsewhere
  QImage m_prediction;  ///< prediction colour where the filter says foreground
  QImage m_strokesImg;  ///< GrabCut strokes (green fg, red bg)
  double m_zoom = 1.0;
  QPointF m_offset;     ///< widget position of image pixel (0, 0)
  bool m_fitPending = true;  ///< refit on resize until the user zooms or pans

  EditRecorder m_recorder;
  bool m_stroking = false;
  bool m_strokeErase = false;
  cv::Point m_last;
  std::vector<cv::Point> m_polygon;
  cv::Mat m_strokes;    ///< GrabCut seeds: 1 fg, 2 bg
  int m_strokeValue = 0;
  bool m_spaceHeld = false;
  bool m_panning = false;
  QPointF m_panStart;
  QPointF m_cursor{-1, -1};
};

}  // namespace handeye::labeler
