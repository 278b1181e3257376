#include "resultgrid.h"

#include <QEvent>

#include <algorithm>
#include <cstdlib>
#include <QFrame>
#include <QGridLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QMouseEvent>
#include <QPixmap>
#include <QResizeEvent>
#include <QStyle>
#include <QVBoxLayout>

namespace handeye::evolution {

QImage toQImage(const cv::Mat& bgr) {
  if (bgr.empty()) return {};
  return QImage(bgr.data, bgr.cols, bgr.rows, static_cast<qsizetype>(bgr.step),
                QImage::Format_BGR888)
      .copy();
}

ResultGrid::ResultGrid(QWidget* parent) : QWidget(parent) {
  m_layout = new QGridLayout(this);
  m_layout->setSpacing(4);
  m_layout->setContentsMargins(4, 4, 4, 4);
}

QWidget* ResultGrid::rowWidget(int i) const {
  return i >= 0 && i < m_rowWidgets.size() ? m_rowWidgets[i] : nullptr;
}

void ResultGrid::setRows(const std::vector<PreviewRow>& rows) {
  m_rows = rows;
  rebuild();
}

void ResultGrid::setConfusionMode(bool on) {
  if (on == m_confusion) return;
  m_confusion = on;
  rebuild();
}

int ResultGrid::cellWidthFor(int width) const {
  // Five cells share the width with the name column (84 px), the frames, margins and layout
  // spacing (~70 px) and a vertical scroll bar (counted always, so that its coming and going
  // never changes the cells).
  const int w = (width - 84 - 70 - style()->pixelMetric(QStyle::PM_ScrollBarExtent)) / 5 -
                std::max(6, style()->layoutSpacing(QSizePolicy::Label, QSizePolicy::Label, Qt::Horizontal));
  return std::clamp(w, kCellWidth, kMaxCellWidth);
}

void ResultGrid::resizeEvent(QResizeEvent* event) {
  QWidget::resizeEvent(event);
  // In a scroll area the grid is never narrower than its cells: the viewport's width rules.
  fitWidth(parentWidget() ? parentWidget()->width() : event->size().width());
}

void ResultGrid::fitWidth(int width) {
  const int w = cellWidthFor(width);
  // Rebuild only for a real change (a few pixels of jitter would flicker).
  if (std::abs(w - m_cellWidth) >= 8 || (w != m_cellWidth && (w == kCellWidth || w == kMaxCellWidth))) {
    m_cellWidth = w;
    rebuild();
  }
}

bool ResultGrid::event(QEvent* event) {
  if (event->type() == QEvent::ParentChange && parentWidget()) parentWidget()->installEventFilter(this);
  return QWidget::event(event);
}

void ResultGrid::rebuild() {
  for (QWidget* w : m_rowWidgets) w->deleteLater();
  m_rowWidgets.clear();
  while (QLayoutItem* item = m_layout->takeAt(0)) {
    if (item->widget()) item->widget()->deleteLater();
    delete item;
  }
  const QStringList headers = {tr("input"), tr("ground truth"), tr("filter output"),
                               tr("thresholded"), m_confusion ? tr("TP / FN / FP") : tr("overlay")};
  auto* header = new QWidget(this);
  auto* hl = new QHBoxLayout(header);
  hl->setContentsMargins(6, 0, 6, 0);
  hl->addSpacing(90);
  for (const QString& h : headers) {
    auto* l = new QLabel(h, header);
    l->setFixedWidth(m_cellWidth);
    l->setAlignment(Qt::AlignCenter);
    hl->addWidget(l);
  }
  hl->addStretch();
  m_layout->addWidget(header, 0, 0);
  for (int i = 0; i < static_cast<int>(m_rows.size()); ++i) {
    const PreviewRow& r = m_rows[static_cast<std::size_t>(i)];
    auto* frame = new QFrame(this);
    frame->setObjectName(QStringLiteral("gridRow%1").arg(i));
    frame->setFrameShape(QFrame::Box);
    frame->setLineWidth(3);
    // Validation images are framed in gold as in the paper's figures.
    frame->setStyleSheet(r.validation ? QStringLiteral("QFrame#gridRow%1 { border: 3px solid #d4a017; }").arg(i)
                                      : QStringLiteral("QFrame#gridRow%1 { border: 3px solid transparent; }").arg(i));
    frame->setCursor(Qt::PointingHandCursor);
    const QString score = r.hasTruth ? tr("MCC %1").arg(r.mcc, 0, 'f', 3) : tr("no mask");
    const QString objects = r.hasTruth ? tr(", %1 of %2 objects found, %3 false")
                                             .arg(r.objects.foundObjects())
                                             .arg(r.objects.truthObjects)
                                             .arg(r.objects.falseObjects)
                                       : QString();
    frame->setToolTip(tr("%1 (%2) — %3%4. Click to enlarge.")
                          .arg(QString::fromStdString(r.name),
                               r.validation ? tr("validation") : tr("training"), score, objects));
    auto* rl = new QHBoxLayout(frame);
    rl->setContentsMargins(3, 3, 3, 3);
    auto* name = new QLabel(QStringLiteral("%1\n%2\n%3")
                                .arg(QString::fromStdString(r.name),
                                     r.validation ? tr("validation") : tr("training"), score),
                            frame);
    name->setFixedWidth(84);
    rl->addWidget(name);
    const cv::Mat* cells[] = {&r.input, &r.truth, &r.output, &r.thresholded,
                              m_confusion ? &r.confusion : &r.overlay};
    for (const cv::Mat* m : cells) {
      auto* l = new QLabel(frame);
      QImage img = toQImage(*m);
      if (!img.isNull())
        l->setPixmap(QPixmap::fromImage(img.scaledToWidth(m_cellWidth, Qt::SmoothTransformation)));
      l->setFixedWidth(m_cellWidth);
      rl->addWidget(l);
    }
    rl->addStretch();
    frame->installEventFilter(this);
    m_layout->addWidget(frame, i + 1, 0);
    m_rowWidgets.append(frame);
  }
  m_layout->setRowStretch(static_cast<int>(m_rows.size()) + 1, 1);
}

bool ResultGrid::eventFilter(QObject* watched, QEvent* event) {
  if (watched == parentWidget() && event->type() == QEvent::Resize) {
    fitWidth(parentWidget()->width());
    return false;
  }
  if (event->type() == QEvent::MouseButtonRelease) {
    const int i = m_rowWidgets.indexOf(qobject_cast<QWidget*>(watched));
    if (i >= 0) {
      emit rowActivated(i);
      return true;
    }
  }
  return QWidget::eventFilter(watched, event);
}

}  // namespace handeye::evolution
