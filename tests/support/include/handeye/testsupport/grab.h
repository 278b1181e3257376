#pragma once
// A widget's pixels at its logical size, whatever the device pixel ratio: under QT_SCALE_FACTOR=2
// or on a HiDPI screen a grab holds twice the pixels each way, and the tests read pixels at the
// points they click.

#include <QImage>
#include <QPixmap>
#include <QWidget>

namespace handeye::testsupport {

inline QImage grabLogical(QWidget* widget) {
  QImage image = widget->grab().toImage();
  if (image.size() != widget->size())
    image = image.scaled(widget->size(), Qt::IgnoreAspectRatio, Qt::FastTransformation);
  image.setDevicePixelRatio(1.0);
  return image;
}

}  // namespace handeye::testsupport
