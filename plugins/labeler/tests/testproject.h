#pragma once
// Small generated projects for the labeler tests (no files outside a temp dir).

#include <handeye/project/project.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <QTemporaryDir>

#include <memory>
#include <string>

namespace handeye::labeler::labtest {

/// A project with `images` generated images of `size` ("img_0", "img_1", ...) and one class
/// "hand" (#ff0000). Each image is a dark noisy background with a bright square.
inline std::string makeProject(const QTemporaryDir& dir, int images = 3, cv::Size size = {160, 120},
                               const std::string& file = "test.handeye") {
  const std::string path = dir.filePath(QString::fromStdString(file)).toStdString();
  auto p = project::Project::create(path);
  if (!p) return {};
  cv::RNG rng(7);
  for (int i = 0; i < images; ++i) {
    cv::Mat img(size, CV_8UC3);
    rng.fill(img, cv::RNG::UNIFORM, cv::Scalar::all(10), cv::Scalar::all(40));
    const cv::Rect square(size.width / 4 + i, size.height / 4, size.width / 3, size.height / 3);
    cv::rectangle(img, square, cv::Scalar(220, 230, 240), cv::FILLED);
    if (!(*p)->addImage("img_" + std::to_string(i), img)) return {};
  }
  if (!(*p)->addClass("hand", "#ff0000")) return {};
  return path;
}

}  // namespace handeye::labeler::labtest
