// The CSV readers (csv::Table): a localization dataset (localize::readDatasetCsv, `locate
// import`), a replay folder's frames.csv (localize::ReplaySource, `locate capture`), and a mesh
// recording's views.csv, approach.csv and ground_truth.xyz (mesh::readRecording, `mesh import`).
// The first byte picks the file, the rest is its content. What reads must hold what the readers
// promise: finite numbers, whole numbers in range, unit quaternions.
#include "fuzzsupport.h"

#include <handeye/localize/capture.h>
#include <handeye/localize/features.h>
#include <handeye/mesh/recording.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <set>

using namespace handeye;
namespace fs = std::filesystem;

namespace {

void check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "a reader accepted %s\n", what);
    std::abort();
  }
}

// A recording folder with the images and masks of views 0-3 (8x8) and, unless the input
// replaces it, a views.csv of one view.
const fs::path& recordingDir() {
  static const fs::path dir = [] {
    const fs::path d = fuzz::scratch() / "rec-01";
    fs::create_directories(d / "images");
    fs::create_directories(d / "masks");
    const cv::Mat image(8, 8, CV_8UC3, cv::Scalar(40, 80, 120)), mask(8, 8, CV_8UC1, cv::Scalar(255));
    for (int k = 0; k < 4; ++k) {
      const std::string name = "view_" + std::to_string(k) + ".png";
      if (!cv::imwrite((d / "images" / name).string(), image) || !cv::imwrite((d / "masks" / name).string(), mask))
        std::abort();
    }
    return d;
  }();
  return dir;
}

std::string oneView() {
  std::string header, row = "0,1,0,0,0,10,10,4,4";
  for (const std::string& c : mesh::viewsCsvColumns()) header += (header.empty() ? "" : ",") + c;
  for (int z = 0; z < 64; ++z) row += ",100";
  return header + "\n" + row + "\n";
}

void checkRecording() {
  auto rec = mesh::readRecording(recordingDir());
  if (!rec) {
    check(!rec.message().empty(), "nothing without a message");
    return;
  }
  std::set<int> views;
  for (const mesh::RecordedView& v : rec->views) {
    check(v.index >= 0 && views.insert(v.index).second, "a view number twice or below 0");
    check(std::abs(v.orientation.norm() - 1.0) < 1e-9, "a quaternion that is not unit length");
    check(std::isfinite(v.intrinsics.fx) && v.intrinsics.fx > 0 && std::isfinite(v.intrinsics.cy),
          "intrinsics that are not finite");
  }
  for (const auto& a : rec->approach) {
    check(a.frame >= 0 && std::isfinite(a.distanceMm), "an approach frame below 0 or a distance not finite");
    check(std::abs(a.orientation.norm() - 1.0) < 1e-9, "an approach quaternion that is not unit length");
  }
  for (const auto& p : rec->groundTruth) check(p.allFinite(), "a ground-truth point that is not finite");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const int which = data[0] % 5;
  ++data;
  --size;
  const fs::path rec = recordingDir();
  switch (which) {
    case 0: {
      const fs::path file = fuzz::scratch() / "dataset.csv";
      fuzz::writeFile(file, data, size);
      auto d = localize::readDatasetCsv(file, "", 320, 240);
      if (!d) {
        check(!d.message().empty(), "nothing without a message");
        break;
      }
      check(!d->rows.empty() && (d->kind == "table" || d->kind == "3d"), "an empty dataset or an unknown kind");
      for (const localize::Sample& s : d->rows) {
        for (double v : s.v) check(std::isfinite(v), "a feature that is not finite");
        for (double v : s.p) check(std::isfinite(v), "a target that is not finite");
        check(s.point >= -1, "a reference point below -1");
      }
      break;
    }
    case 1: {
      const fs::path dir = fuzz::scratch() / "replay";
      fs::create_directories(dir);
      fuzz::writeFile(dir / "frames.csv", data, size);
      auto src = localize::ReplaySource::open(dir);
      if (!src) {
        check(!src.message().empty(), "nothing without a message");
        break;
      }
      auto frame = (*src)->next();  // its images do not exist
      check(!frame.ok() && !frame.message().empty(), "a frame without its images");
      break;
    }
    case 2:
      fuzz::writeFile(rec / "views.csv", data, size);
      checkRecording();
      break;
    default: {
      const std::string views = oneView();
      fuzz::writeFile(rec / "views.csv", reinterpret_cast<const std::uint8_t*>(views.data()), views.size());
      const fs::path file = rec / (which == 3 ? "approach.csv" : "ground_truth.xyz");
      fuzz::writeFile(file, data, size);
      checkRecording();
      fs::remove(file);
      break;
    }
  }
  return 0;
}
