#include <handeye/mesh/metrics.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace handeye::mesh {

namespace {
constexpr double kPi = 3.14159265358979323846;

std::vector<Vec3> hullVertices(const std::vector<Vec3>& pts, const Hull& h) {
  std::vector<Vec3> out;
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (h.isVertex[i]) out.push_back(pts[i]);
  return out;
}

double meanError(const std::vector<Vec3>& a, const std::vector<Vec3>& b, int nPhi, int nZ,
                 std::vector<double>* perDirection, double* lo, double* hi) {
  const auto dirs = sphereGrid(nPhi, nZ);
  double sum = 0, mn = std::numeric_limits<double>::infinity(), mx = 0;
  if (perDirection) perDirection->resize(dirs.size());
  for (std::size_t i = 0; i < dirs.size(); ++i) {
    const double e = std::abs(diameter(a, dirs[i]) - diameter(b, dirs[i]));
    sum += e, mn = std::min(mn, e), mx = std::max(mx, e);
    if (perDirection) (*perDirection)[i] = e;
  }
  if (lo) *lo = mn;
  if (hi) *hi = mx;
  return sum / double(dirs.size());  // equal cell areas: the integral over S divided by S
}
}  // namespace

double diameter(const std::vector<Vec3>& points, const Vec3& u) {
  if (points.empty()) return 0;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& p : points) {
    const double t = u.dot(p);
    lo = std::min(lo, t), hi = std::max(hi, t);
  }
  return hi - lo;
}

Vec3 direction(double phi, double theta) {
  return {std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)};
}

std::vector<Vec3> sphereGrid(int nPhi, int nZ) {
  std::vector<Vec3> out;
  out.reserve(std::size_t(nPhi) * nZ);
  for (int j = 0; j < nZ; ++j) {
    const double z = -1.0 + (j + 0.5) * 2.0 / nZ;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    for (int i = 0; i < nPhi; ++i) {
      const double phi = (i + 0.5) * 2.0 * kPi / nPhi;
      out.emplace_back(r * std::cos(phi), r * std::sin(phi), z);
    }
  }
  return out;
}

Result<SphereError> sphereError(const std::vector<Vec3>& mesh, const std::vector<Vec3>& groundTruth,
                                int nPhi, int nZ) {
  if (nPhi < 4 || nZ < 4 || nPhi % 2 || nZ % 2)
    return fail("the sphere grid needs even nPhi, nZ >= 4 (got " + std::to_string(nPhi) + " x " +
                std::to_string(nZ) + ")");
  auto meshHull = convexHull(mesh);
  if (!meshHull) return fail("mesh: " + meshHull.message());
  auto gtHull = convexHull(groundTruth);
  if (!gtHull) return fail("ground truth: " + gtHull.message());
  const auto a = hullVertices(mesh, *meshHull), b = hullVertices(groundTruth, *gtHull);
  SphereError s;
  s.nPhi = nPhi, s.nZ = nZ;
  s.eMean = meanError(a, b, nPhi, nZ, &s.e, &s.eMin, &s.eMax);
  s.quadratureError = std::abs(s.eMean - meanError(a, b, nPhi / 2, nZ / 2, nullptr, nullptr, nullptr));
  return s;
}

double maskIou(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size()) return 0;
  const cv::Mat ab = a > 0, bb = b > 0;
  const double inter = cv::countNonZero(ab & bb), uni = cv::countNonZero(ab | bb);
  return uni == 0 ? 1.0 : inter / uni;
}

}  // namespace handeye::mesh
