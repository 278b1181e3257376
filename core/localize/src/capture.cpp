#include <handeye/localize/capture.h>

#include <handeye/common/csv.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <fstream>

namespace handeye::localize {

SimulatorSource::SimulatorSource(const Simulator& sim, int posesPerPoint, std::uint64_t seed)
    : m_sim(sim), m_poses(posesPerPoint), m_rng(seed * 0x9E3779B97F4A7C15ull + 11) {
  const Scene& sc = sim.scene();
  const double z = sc.tableZ + sc.blockSize / 2;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) {
      if ((i == 0 || i == 5) && (j == 0 || j == 5)) continue;
      m_points.emplace_back(sc.gridCentreX + (i - 2.5) * sc.gridSpacing,
                            sc.gridCentreY + (j - 2.5) * sc.gridSpacing, z);
    }
}

Result<std::optional<Frame>> SimulatorSource::next() {
  if (m_point >= int(m_points.size())) return std::optional<Frame>();
  const Eigen::Vector3d pos = m_points[m_point];
  Frame f;
  f.point = m_point;
  f.pose = m_pose;
  f.id = "p" + std::to_string(m_point) + "_" + std::to_string(m_pose);
  std::optional<Joints> q;
  if (uniform01(m_rng) < 0.1) {
    // A free random pose within the limits: the block may be out of view.
    const FeatureLimits lim = FeatureLimits::table1(320, 240);
    Joints r;
    for (int j = 0; j < 9; ++j) r[j] = lim.min[4 + j] + (lim.max[4 + j] - lim.min[4 + j]) * uniform01(m_rng);
    q = r;
  } else {
    q = m_sim.poseFor(pos, m_rng);
  }
  if (!q) return fail("the simulator found no pose that sees reference point " + std::to_string(m_point));
  for (int j = 0; j < 9; ++j) f.encoders[j] = (*q)[j] + m_sim.params().encoderNoiseDeg * gaussian(m_rng);
  f.trueJoints.assign(q->begin(), q->end());
  f.truth = Target{pos.x(), pos.y(), pos.z()};
  const std::uint64_t noise = m_rng;
  f.left = m_sim.render(pos, *q, true, noise);
  f.right = m_sim.render(pos, *q, false, noise + 1);
  if (++m_pose >= m_poses) {
    m_pose = 0;
    ++m_point;
  }
  return std::optional<Frame>(std::move(f));
}

Result<std::unique_ptr<ReplaySource>> ReplaySource::open(const std::filesystem::path& dir) {
  const std::filesystem::path csv = dir / "frames.csv";
  std::error_code ec;
  if (!std::filesystem::is_regular_file(csv, ec)) {
    return fail("replay folder '" + dir.string() + "' has no frames.csv");
  }
  HANDEYE_TRY(opened, csv::Table::open(csv, "'" + csv.string() + "'"));
  csv::Table& table = opened.value();
  std::vector<std::string> needed{"frame"};
  for (int k = 4; k < kFeatures; ++k) needed.push_back(featureNames()[k]);
  HANDEYE_TRY(named, table.require(needed));
  const bool hasTruth = table.has("p0") && table.has("p1") && table.has("p2");
  auto src = std::unique_ptr<ReplaySource>(new ReplaySource());
  src->m_dir = dir;
  while (true) {
    HANDEYE_TRY(more, table.next());
    if (!more.value()) break;
    Frame fr;
    fr.id = table.text("frame");
    if (fr.id.empty()) return fail(table.where() + ": empty frame name");
    for (int k = 4; k < kFeatures; ++k) {
      HANDEYE_TRY(v, table.number(featureNames()[k]));
      fr.encoders[k - 4] = v.value();
    }
    // writeReplayFolder leaves p0..p2 empty for a frame without a known position.
    if (hasTruth && !(table.text("p0").empty() && table.text("p1").empty() && table.text("p2").empty())) {
      Target t;
      for (int k = 0; k < kTargets; ++k) {
        HANDEYE_TRY(v, table.number(targetNames()[k]));
        t[k] = v.value();
      }
      fr.truth = t;
    }
    if (table.has("point") && !table.text("point").empty()) {  // -1 (writeReplayFolder): none
      HANDEYE_TRY(point, table.integer("point", -1, 1000000000, "a reference-point number or -1"));
      fr.point = static_cast<int>(point.value());
    }
    src->m_frames.push_back(std::move(fr));
  }
  if (src->m_frames.empty()) return fail("'" + csv.string() + "' lists no frames");
  return src;
}

Result<std::optional<Frame>> ReplaySource::next() {
  if (m_at >= m_frames.size()) return std::optional<Frame>();
  Frame f = m_frames[m_at++];
  for (bool left : {true, false}) {
    const std::filesystem::path file = m_dir / (f.id + (left ? "_left.png" : "_right.png"));
    cv::Mat img = cv::imread(file.string(), cv::IMREAD_COLOR);
    if (img.empty()) return fail("cannot read image '" + file.string() + "' of frame '" + f.id + "'");
    (left ? f.left : f.right) = img;
  }
  return std::optional<Frame>(std::move(f));
}

Result<void> writeReplayFolder(const std::filesystem::path& dir, const std::vector<Frame>& frames) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return fail("cannot create '" + dir.string() + "': " + ec.message());
  std::ofstream csv(dir / "frames.csv", std::ios::trunc);
  if (!csv) return fail("cannot write '" + (dir / "frames.csv").string() + "'");
  csv << "frame";
  for (int k = 4; k < kFeatures; ++k) csv << ',' << featureNames()[k];
  csv << ",p0,p1,p2,point\n";
  csv.precision(17);
  for (const Frame& f : frames) {
    csv << f.id;
    for (double e : f.encoders) csv << ',' << e;
    if (f.truth) csv << ',' << (*f.truth)[0] << ',' << (*f.truth)[1] << ',' << (*f.truth)[2];
    else csv << ",,,";
    csv << ',' << f.point << '\n';
    if (!cv::imwrite((dir / (f.id + "_left.png")).string(), f.left) ||
        !cv::imwrite((dir / (f.id + "_right.png")).string(), f.right))
      return fail("cannot write the images of frame '" + f.id + "' into '" + dir.string() + "'");
  }
  csv.close();
  if (!csv) return fail("cannot write '" + (dir / "frames.csv").string() + "'");
  return success();
}

cv::Mat redThreshold(const cv::Mat& bgr) {
  cv::Mat mask(bgr.size(), CV_8UC1);
  for (int y = 0; y < bgr.rows; ++y) {
    const auto* p = bgr.ptr<cv::Vec3b>(y);
    auto* m = mask.ptr<uchar>(y);
    for (int x = 0; x < bgr.cols; ++x) {
      const int b = p[x][0], g = p[x][1], r = p[x][2];
      m[x] = (r > 100 && r * 10 > g * 18 && r * 10 > b * 18) ? 255 : 0;
    }
  }
  return mask;
}

BlobResult largestBlob(const cv::Mat& mask, const std::string& which, int minArea) {
  BlobResult out;
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  int best = -1, second = -1;
  for (int i = 1; i < n; ++i) {
    const int a = stats.at<int>(i, cv::CC_STAT_AREA);
    if (a < minArea) continue;
    if (best < 0 || a > stats.at<int>(best, cv::CC_STAT_AREA)) {
      second = best;
      best = i;
    } else if (second < 0 || a > stats.at<int>(second, cv::CC_STAT_AREA)) {
      second = i;
    }
  }
  if (best < 0) {
    out.rejection = "the object is not found in the " + which + " image";
    return out;
  }
  if (second >= 0 && stats.at<int>(second, cv::CC_STAT_AREA) * 2 > stats.at<int>(best, cv::CC_STAT_AREA)) {
    out.rejection = "ambiguous blobs in the " + which + " image: two of similar size (" +
                    std::to_string(stats.at<int>(best, cv::CC_STAT_AREA)) + " and " +
                    std::to_string(stats.at<int>(second, cv::CC_STAT_AREA)) + " px)";
    return out;
  }
  // Centroid in pixel-centre coordinates (pixel x covers [x, x + 1)), as the projection uses.
  out.centroid = cv::Point2d(centroids.at<double>(best, 0) + 0.5, centroids.at<double>(best, 1) + 0.5);
  return out;
}

Result<Sample> captureSample(const Frame& f, const SegmentFn& filter) {
  Sample s;
  for (int k = 0; k < 9; ++k) s.v[4 + k] = f.encoders[k];
  if (f.truth) s.p = *f.truth;
  s.point = f.point;
  s.pose = f.pose;
  s.trueJoints = f.trueJoints;
  for (bool left : {true, false}) {
    const cv::Mat& img = left ? f.left : f.right;
    HANDEYE_TRY(mask, filter(img));
    if (mask->size() != img.size() || mask->type() != CV_8UC1)
      return fail("the filter gave a mask that is not an 8-bit mask of the image's size");
    const BlobResult b = largestBlob(*mask, left ? "left" : "right");
    if (!b.centroid) {
      if (s.rejection.empty()) s.rejection = b.rejection;
      continue;
    }
    s.v[left ? 0 : 2] = b.centroid->x;
    s.v[left ? 1 : 3] = b.centroid->y;
  }
  if (!s.rejection.empty())
    for (int k = 0; k < 4; ++k) s.v[k] = 0;  // unknown; the row is kept only for its reason
  return s;
}

}  // namespace handeye::localize
