#pragma once
// The Fig. 2 grid of the Evolution page: one row per dataset image (grey input, ground truth,
// filter output, thresholded output, overlay), validation rows framed in gold. A click on a
// row enlarges it. The overlay column shows either the tinted prediction (Fig. 2) or the
// Fig. 5 confusion colours (green TP, red FN, blue FP).

#include "bestpreview.h"

#include <QWidget>

class QGridLayout;
class QLabel;

namespace handeye::evolution {

class ResultGrid : public QWidget {
  Q_OBJECT
 public:
  explicit ResultGrid(QWidget* parent = nullptr);
  /// Shows the rows of a preview (replaces what was shown).
  void setRows(const std::vector<PreviewRow>& rows);
  /// Overlay column in Fig. 5 colours (true) or as the Fig. 2 tinted prediction (false).
  void setConfusionMode(bool on);
  /// Whether the overlay column shows the Fig. 5 colours.
  bool confusionMode() const { return m_confusion; }
  /// Number of rows shown.
  int rowCount() const { return static_cast<int>(m_rows.size()); }
  /// The rows shown (tests compare their cells with the stored masks).
  const std::vector<PreviewRow>& rows() const { return m_rows; }
  /// The frame widget of row `i` (tests click it).
  QWidget* rowWidget(int i) const;
  /// Smallest thumbnail width in pixels; cells grow with the grid's width up to kMaxCellWidth.
  static constexpr int kCellWidth = 72;
  static constexpr int kMaxCellWidth = 480;
  /// The thumbnail width in use (follows the grid's width).
  int cellWidth() const { return m_cellWidth; }
  /// Sizes the cells for `width` pixels of room (the scroll area's viewport).
  void fitWidth(int width);

 signals:
  /// A row was clicked.
  void rowActivated(int row);

 protected:
  bool eventFilter(QObject* watched, QEvent* event) override;
  void resizeEvent(QResizeEvent* event) override;
  bool event(QEvent* event) override;

 private:
  void rebuild();
  std::vector<PreviewRow> m_rows;
  QList<QWidget*> m_rowWidgets;
  QGridLayout* m_layout = nullptr;
  bool m_confusion = false;
  int m_cellWidth = kCellWidth;
  int cellWidthFor(int width) const;
};

/// A QPixmap-ready QImage of an 8-bit BGR cv::Mat (deep copy).
QImage toQImage(const cv::Mat& bgr);

}  // namespace handeye::evolution
