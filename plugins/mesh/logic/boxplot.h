#pragma once
// Fig. 8 of the paper as a picture: box plots per object of the mask IoU and of e_mean.

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace handeye::meshplugin {

struct BoxSeries {
  std::string name;
  std::vector<double> values;
};

/// Two panels side by side (IoU 0..1, e_mean in mm from 0): median line, quartile box, whiskers
/// at the extremes, one column per object; an object without values shows "n/a".
cv::Mat drawFigure8(const std::vector<BoxSeries>& iou, const std::vector<BoxSeries>& eMean, const std::string& method);

}  // namespace handeye::meshplugin
