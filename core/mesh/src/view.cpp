// Sec. V.B of the paper, one view at a time: "two erosion and two dilation operations", reject
// views whose object touches the image border, centroid, principal axes from the eigenvectors of
// the mask's second moments, axis lengths by pixel-wise sampling along both axes, the four axis end
// points (•), two points along the viewing direction (○) whose half-length is the mean of the other
// two half-lengths, and an ○ point instead of a • where the border cuts an axis end.

#include <handeye/mesh/view.h>

#include <handeye/common/numbers.h>

#include <opencv2/imgproc.hpp>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace handeye::mesh {

namespace {

std::string fmt(double v, int digits = 2) { return numbers::fixed(v, digits); }

bool validDepth(double d) { return std::isfinite(d) && d > 0.0; }

}  // namespace

const char* depthModelName(DepthModel m) { return m == DepthModel::Tof ? "tof" : "centre"; }

Result<DepthModel> parseDepthModel(const std::string& name) {
  if (name == "tof") return DepthModel::Tof;
  if (name == "centre") return DepthModel::Centre;
  return fail("unknown depth model '" + name + "' (expected centre or tof)");
}

cv::Mat openMask(const cv::Mat& mask, int erosions, int dilations) {
  cv::Mat bin = mask > 0;
  const cv::Mat cross = cv::getStructuringElement(cv::MORPH_CROSS, {3, 3});
  // BORDER_REPLICATE: an object cut by the image border stays cut there, it does not shrink away
  // from the border and hide that it was partly visible.
  if (erosions > 0)
    cv::erode(bin, bin, cross, {-1, -1}, erosions, cv::BORDER_REPLICATE);
  if (dilations > 0)
    cv::dilate(bin, bin, cross, {-1, -1}, dilations, cv::BORDER_REPLICATE);
  return bin;
}

std::array<int, 2> tofZone(const Intrinsics& k, double u, double v) {
  const double x = (u - k.cx) / k.fx, y = (v - k.cy) / k.fy;
  const double half = kTofFieldRad / 2.0, zone = kTofFieldRad / kTofZones;
  auto index = [&](double angle) {
    const int i = int(std::floor((angle + half) / zone));
    return std::clamp(i, 0, kTofZones - 1);
  };
  return {index(std::atan2(y, 1.0)), index(std::atan2(x, 1.0))};
}

double rotationAngle(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  const double c = std::min(1.0, std::abs(a.normalized().dot(b.normalized())));
  return 2.0 * std::acos(c);
}

std::vector<int> selectViews(const std::vector<Eigen::Quaterniond>& orientations, double minAngle) {
  std::vector<int> kept;
  for (int i = 0; i < int(orientations.size()); ++i)
    if (kept.empty() || rotationAngle(orientations[kept.back()], orientations[i]) > minAngle)
      kept.push_back(i);
  return kept;
}

Result<ViewAnalysis> analyseView(const ViewInput& view, const ViewParams& params) {
  const std::string name = "view " + std::to_string(view.index);
  const cv::Mat& raw = view.mask;
  if (raw.empty()) return fail(name + ": mask is empty (no pixels)");
  if (raw.type() != CV_8UC1) return fail(name + ": mask must be 8-bit single channel");
  const Intrinsics& k = view.intrinsics;
  if (!(std::isfinite(k.fx) && std::isfinite(k.fy) && k.fx > 0 && k.fy > 0 &&
        std::isfinite(k.cx) && std::isfinite(k.cy)))
    return fail(name + ": intrinsics fx, fy must be positive and finite (fx " + fmt(k.fx) +
                ", fy " + fmt(k.fy) + ")");
  const Eigen::Quaterniond& q = view.orientation;
  const double qn = q.coeffs().norm();
  if (!std::isfinite(qn) || std::abs(qn - 1.0) > 1e-3)
    return fail(name + ": quaternion has length " + fmt(qn, 4) + ", expected 1");

  ViewAnalysis a;
  a.index = view.index;
  const cv::Mat m = openMask(raw, params.erosions, params.dilations);
  const int w = m.cols, h = m.rows;

  // Centroid and second moments of the object pixels.
  double n = 0, sx = 0, sy = 0;
  bool top = false, bottom = false, left = false, right = false;
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* row = m.ptr<std::uint8_t>(y);
    for (int x = 0; x < w; ++x)
      if (row[x]) {
        n += 1, sx += x, sy += y;
        top |= y == 0, bottom |= y == h - 1, left |= x == 0, right |= x == w - 1;
      }
  }
  a.pixels = int(n);
  if (a.pixels == 0)
    return fail(name + ": mask is empty after the opening (" + std::to_string(params.erosions) +
                " erosions, " + std::to_string(params.dilations) + " dilations)");
  if (a.pixels < params.minPixels)
    return fail(name + ": only " + std::to_string(a.pixels) +
                " object pixels after the opening (at least " + std::to_string(params.minPixels) +
                " needed)");
  if (top && bottom && left && right) return fail(name + ": object touches all four image borders");
  a.touchesBorder = top || bottom || left || right;
  a.centroid = {sx / n, sy / n};
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* row = m.ptr<std::uint8_t>(y);
    for (int x = 0; x < w; ++x)
      if (row[x]) {
        const Eigen::Vector2d d(x - a.centroid.x(), y - a.centroid.y());
        cov += d * d.transpose();
      }
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov / n);
  a.axes[0] = eig.eigenvectors().col(1).normalized();  // largest eigenvalue: the major axis
  a.axes[1] = Eigen::Vector2d(-a.axes[0].y(), a.axes[0].x());

  // Pixel-wise sampling along each axis line: the farthest object pixel on each side. Sampling
  // the whole line (not stopping at the first background pixel) keeps holes and bent objects
  // (a banana's centroid lies outside it) from cutting the axis short.
  auto inside = [&](double x, double y) { return x >= 0 && y >= 0 && x <= w - 1 && y <= h - 1; };
  const double diagonal = std::hypot(w, h);
  for (int ax = 0; ax < 2; ++ax)
    for (int side = 0; side < 2; ++side) {
      const Eigen::Vector2d dir = side == 0 ? a.axes[ax] : Eigen::Vector2d(-a.axes[ax]);
      double best = -1;
      bool atBorder = false;
      for (double t = 0; t <= diagonal; t += params.sampleStep) {
        const double x = a.centroid.x() + t * dir.x(), y = a.centroid.y() + t * dir.y();
        if (!inside(x, y)) break;
        const int px = int(std::lround(x)), py = int(std::lround(y));
        if (m.at<std::uint8_t>(py, px)) {
          best = t;
          atBorder = px == 0 || py == 0 || px == w - 1 || py == h - 1;
        }
      }
      if (best < 0) {
        // The line misses the object on this side: the extreme projection of all object pixels.
        best = 0;
        for (int y = 0; y < h; ++y)
          for (int x = 0; x < w; ++x)
            if (m.at<std::uint8_t>(y, x))
              best = std::max(best, (Eigen::Vector2d(x, y) - a.centroid).dot(dir));
      }
      a.reach[ax][side] = best;
      a.cut[ax][side] = atBorder;
    }
  int cutEnds = 0;
  for (const auto& ax : a.cut) cutEnds += int(ax[0]) + int(ax[1]);
  if (cutEnds > params.maxCutEnds)
    return fail(name + ": object is cut by the image border at " + std::to_string(cutEnds) +
                " of its 4 axis ends");

  // Depth at the centroid: the matching ToF zone, or the nearest valid one around it.
  const auto zone = tofZone(k, a.centroid.x(), a.centroid.y());
  a.tofRow = zone[0], a.tofCol = zone[1];
  a.tofMm = view.depth[zone[0] * kTofZones + zone[1]];
  if (!validDepth(a.tofMm)) {
    double bestDist = 1e9;
    bool found = false;
    for (int dr = -1; dr <= 1; ++dr)
      for (int dc = -1; dc <= 1; ++dc) {
        const int r = zone[0] + dr, c = zone[1] + dc;
        if (r < 0 || c < 0 || r >= kTofZones || c >= kTofZones) continue;
        const double d = view.depth[r * kTofZones + c];
        if (validDepth(d) && dr * dr + dc * dc < bestDist) {
          bestDist = dr * dr + dc * dc, a.tofRow = r, a.tofCol = c, a.tofMm = d, found = true;
        }
      }
    if (!found)
      return fail(name + ": no valid ToF zone at the object centre (zone " +
                  std::to_string(zone[0]) + "," + std::to_string(zone[1]) + " reads " +
                  fmt(view.depth[zone[0] * kTofZones + zone[1]]) + " mm, its neighbours too)");
  }

  // Pixels to millimetres. The ToF reads the distance to the front surface. Sec. V.B uses that
  // distance for the lengths (DepthModel::Tof) and puts the centre half the mean axis length
  // (the ○ half-length h3 = k z / f) behind the front. DepthModel::Centre instead measures the
  // lengths at the centre itself (the silhouette of a convex object is widest near its centre):
  // Z_c = Z_front + k Z_c / f, so Z_c = Z_front / (1 - k / f).
  const Eigen::Vector3d ray((a.centroid.x() - k.cx) / k.fx, (a.centroid.y() - k.cy) / k.fy, 1.0);
  const double zFront = a.tofMm / ray.norm();
  const double halfPx = (a.reach[0][0] + a.reach[0][1] + a.reach[1][0] + a.reach[1][1]) / 4.0;
  const double f = (k.fx + k.fy) / 2.0;
  const double ratio = halfPx / f;
  if (ratio >= 0.8)
    return fail(name + ": object fills the view (mean half axis " + fmt(halfPx, 1) +
                " px at focal length " + fmt(f, 1) + " px)");
  const double lengthDepth = params.depthModel == DepthModel::Tof ? zFront : zFront / (1.0 - ratio);
  a.centreDepthMm = zFront + halfPx * lengthDepth / f;
  // The centre lies on the centroid's ray at depth centreDepthMm; the axis end points lie in
  // the plane through it parallel to the image, their offsets measured at lengthDepth.
  const double z = lengthDepth;
  a.centreCamera = ray * a.centreDepthMm;
  a.rotation = q.normalized().toRotationMatrix();
  a.cameraPosition = -a.rotation * a.centreCamera;
  for (int ax = 0; ax < 2; ++ax)
    for (int side = 0; side < 2; ++side) {
      const Eigen::Vector2d dir = side == 0 ? a.axes[ax] : Eigen::Vector2d(-a.axes[ax]);
      const Eigen::Vector2d offset = a.reach[ax][side] * dir;
      const Vec3 pc(offset.x() / k.fx * z, offset.y() / k.fy * z, 0.0);
      a.points.push_back({Vec3(a.rotation * pc), a.cut[ax][side] ? PointKind::Uncertain : PointKind::Surface,
                          view.index});
    }
  const double halfDepth = halfPx * z / f;
  const Vec3 viewDir = a.rotation * a.centreCamera.normalized();
  a.points.push_back({halfDepth * viewDir, PointKind::Uncertain, view.index});
  a.points.push_back({-halfDepth * viewDir, PointKind::Uncertain, view.index});
  for (const auto& p : a.points)
    if (!p.p.allFinite()) return fail(name + ": the view gives a non-finite point");
  return a;
}

}  // namespace handeye::mesh
