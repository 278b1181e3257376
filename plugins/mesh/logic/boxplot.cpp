#include "boxplot.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace handeye::meshplugin {

namespace {

double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const double pos = q * (v.size() - 1);
  const std::size_t i = std::size_t(std::floor(pos));
  const double f = pos - i;
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

void panel(cv::Mat& img, cv::Rect area, const std::vector<BoxSeries>& series, double lo, double hi,
           const std::string& title, const std::string& unit) {
  const cv::Scalar black(0, 0, 0), grey(200, 200, 200), box(230, 160, 60);
  const int left = area.x + 60, right = area.x + area.width - 10, top = area.y + 40, bottom = area.y + area.height - 60;
  auto y = [&](double v) { return int(std::lround(bottom - (v - lo) / (hi - lo) * (bottom - top))); };
  cv::putText(img, title, {area.x + 60, area.y + 25}, cv::FONT_HERSHEY_SIMPLEX, 0.6, black, 1, cv::LINE_AA);
  for (int k = 0; k <= 5; ++k) {
    const double v = lo + (hi - lo) * k / 5;
    cv::line(img, {left, y(v)}, {right, y(v)}, grey, 1);
    char label[32];
    std::snprintf(label, sizeof label, unit.empty() ? "%.1f" : "%.0f", v);
    cv::putText(img, label, {area.x + 8, y(v) + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.4, black, 1, cv::LINE_AA);
  }
  cv::rectangle(img, {left, top}, {right, bottom}, black, 1);
  const int n = int(series.size());
  for (int i = 0; i < n; ++i) {
    const int cx = left + int((i + 0.5) * (right - left) / std::max(1, n));
    const int half = std::max(6, (right - left) / std::max(1, n) / 4);
    cv::putText(img, series[i].name, {cx - half - 6, bottom + 20}, cv::FONT_HERSHEY_SIMPLEX, 0.42, black, 1, cv::LINE_AA);
    const auto& v = series[i].values;
    if (v.empty()) {
      cv::putText(img, "n/a", {cx - 12, (top + bottom) / 2}, cv::FONT_HERSHEY_SIMPLEX, 0.45, black, 1, cv::LINE_AA);
      continue;
    }
    const double mn = *std::min_element(v.begin(), v.end()), mx = *std::max_element(v.begin(), v.end());
    const double q1 = quantile(v, 0.25), med = quantile(v, 0.5), q3 = quantile(v, 0.75);
    cv::line(img, {cx, y(mn)}, {cx, y(q1)}, black, 1);
    cv::line(img, {cx, y(q3)}, {cx, y(mx)}, black, 1);
    cv::line(img, {cx - half / 2, y(mn)}, {cx + half / 2, y(mn)}, black, 1);
    cv::line(img, {cx - half / 2, y(mx)}, {cx + half / 2, y(mx)}, black, 1);
    cv::rectangle(img, {cx - half, y(q3)}, {cx + half, y(q1)}, box, cv::FILLED);
    cv::rectangle(img, {cx - half, y(q3)}, {cx + half, y(q1)}, black, 1);
    cv::line(img, {cx - half, y(med)}, {cx + half, y(med)}, cv::Scalar(0, 0, 200), 2);
  }
  if (!unit.empty())
    cv::putText(img, unit, {area.x + 8, top - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.4, black, 1, cv::LINE_AA);
}

}  // namespace

cv::Mat drawFigure8(const std::vector<BoxSeries>& iou, const std::vector<BoxSeries>& eMean, const std::string& method) {
  cv::Mat img(420, 1100, CV_8UC3, cv::Scalar(255, 255, 255));
  double hi = 10;
  for (const auto& s : eMean)
    for (double v : s.values) hi = std::max(hi, v);
  hi = std::ceil(hi / 20) * 20;
  panel(img, {0, 0, 550, 420}, iou, 0.0, 1.0, "segmentation IoU per object", "");
  panel(img, {550, 0, 550, 420}, eMean, 0.0, hi, "e_mean per object (" + method + " meshes)", "mm");
  return img;
}

}  // namespace handeye::meshplugin
