#include "splitinputs.h"

#include <opencv2/imgproc.hpp>

namespace handeye::imaging::detail {

void splitInputs(const cv::Mat& bgr8u, cv::Size working, std::array<cv::Mat, 7>& out) {
  cv::Mat src = bgr8u;
  if (!working.empty() && working != bgr8u.size()) {
    cv::resize(bgr8u, src, working, 0, 0, cv::INTER_AREA);
  }
  cv::Mat grey, hsv;
  cv::cvtColor(src, grey, cv::COLOR_BGR2GRAY);
  cv::cvtColor(src, hsv, cv::COLOR_BGR2HSV);
  cv::Mat bgr[3], h[3];
  cv::split(src, bgr);
  cv::split(hsv, h);
  grey.convertTo(out[0], CV_32F);
  bgr[2].convertTo(out[1], CV_32F);
  bgr[1].convertTo(out[2], CV_32F);
  bgr[0].convertTo(out[3], CV_32F);
  h[0].convertTo(out[4], CV_32F, 255.0 / 180.0);
  h[1].convertTo(out[5], CV_32F);
  h[2].convertTo(out[6], CV_32F);
}

}  // namespace handeye::imaging::detail
