// Writes a contact sheet of both demo tasks: each image above its ground-truth overlay.
// Usage: demo_contact_sheet OUT.png [SEED]

#include <handeye/demo/demo.h>
#include <handeye/imaging/imaging.h>

#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <cstdlib>
#include <string>

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: demo_contact_sheet OUT.png [SEED]\n");
    return 2;
  }
  const std::uint64_t seed = argc > 2 ? std::strtoull(argv[2], nullptr, 10) : 1;
  const auto nao = handeye::demo::naoHandTask(seed);
  const auto icub = handeye::demo::icubFingertipTask(seed + 1);
  const int columns = 5;
  const cv::Size cell(320, 240);
  cv::Mat sheet(cell.height * 4, cell.width * columns, CV_8UC3, cv::Scalar(40, 40, 40));
  auto place = [&](const std::vector<handeye::demo::DemoImage>& task, int row, const cv::Scalar& c) {
    for (int i = 0; i < columns && i < static_cast<int>(task.size()); ++i) {
      // Spread the picks over the task so that validation images appear too.
      const auto& d = task[(i * (task.size() - 1)) / (columns - 1)];
      d.image.copyTo(sheet(cv::Rect(i * cell.width, row * cell.height, cell.width, cell.height)));
      cv::Mat over = handeye::imaging::maskOverlay(d.image, d.mask, c, 0.55);
      cv::putText(over, d.name, {6, 18}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {255, 255, 255}, 1,
                  cv::LINE_AA);
      over.copyTo(sheet(cv::Rect(i * cell.width, (row + 1) * cell.height, cell.width, cell.height)));
    }
  };
  place(nao, 0, cv::Scalar(255, 200, 0));
  place(icub, 2, cv::Scalar(0, 80, 255));
  auto written = handeye::imaging::writePng(argv[1], sheet);
  if (!written) {
    std::fprintf(stderr, "%s\n", written.message().c_str());
    return 1;
  }
  return 0;
}
