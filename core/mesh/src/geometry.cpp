// Convex hulls through qhull (libqhull_r, the reentrant C API): one qhT per call, so hulls may
// be computed on several threads at once. qhull reports errors through longjmp inside
// qh_new_qhull, which returns the exit code; its messages go to /dev/null, ours are one line.

#include <handeye/mesh/geometry.h>

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

#include <Eigen/SVD>

#include <cmath>
#include <cstdio>
#include <limits>
#include <mutex>

namespace handeye::mesh {

const char* kindName(PointKind kind) { return kind == PointKind::Surface ? "surface" : "uncertain"; }

double TriMesh::volume() const {
  double v = 0.0;
  for (const auto& f : faces) v += vertices[f[0]].dot(vertices[f[1]].cross(vertices[f[2]]));
  return v / 6.0;
}

double Hull::signedDistance(const Vec3& x) const {
  double best = -std::numeric_limits<double>::infinity();
  for (const auto& pl : planes) best = std::max(best, pl.head<3>().dot(x) + pl[3]);
  return best;
}

Result<void> requireNonCoplanar(const std::vector<Vec3>& points) {
  const std::size_t n = points.size();
  if (n < 4)
    return fail("fewer than 4 non-coplanar points (" + std::to_string(n) + " point" +
                (n == 1 ? "" : "s") + ")");
  Vec3 mean = Vec3::Zero();
  for (const auto& p : points) {
    if (!p.allFinite()) return fail("a point is not finite (nan or inf)");
    mean += p;
  }
  mean /= double(n);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : points) cov += (p - mean) * (p - mean).transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov);
  const Vec3 s = svd.singularValues();
  if (s[0] <= 0.0 || std::sqrt(s[2] / s[0]) < 1e-9)
    return fail("fewer than 4 non-coplanar points (the " + std::to_string(n) +
                " points lie in a plane or on a line)");
  return success();
}

namespace {

FILE* devNull() {
  static FILE* f = std::fopen("/dev/null", "w");
  return f;
}

}  // namespace

Result<Hull> convexHull(const std::vector<Vec3>& points) {
  HANDEYE_TRY(spans, requireNonCoplanar(points));
  std::vector<coordT> coords(points.size() * 3);
  for (std::size_t i = 0; i < points.size(); ++i)
    for (int k = 0; k < 3; ++k) coords[3 * i + k] = points[i][k];

  qhT qh_storage;
  qhT* qh = &qh_storage;
  qh_zero(qh, devNull());
  char options[] = "qhull Qt";
  const int exitcode = qh_new_qhull(qh, 3, int(points.size()), coords.data(), False, options,
                                    nullptr, devNull());
  Hull hull;
  if (exitcode == 0) {
    hull.isVertex.assign(points.size(), false);
    facetT* facet;
    FORALLfacets {
      std::array<int, 3> f{};
      int k = 0;
      vertexT *vertex, **vertexp;
      FOREACHvertex_(facet->vertices) {
        if (k < 3) f[k] = qh_pointid(qh, vertex->point);
        ++k;
      }
      if (k != 3) continue;  // "Qt" triangulates, so every facet is a simplex
      const Vec3 n(facet->normal[0], facet->normal[1], facet->normal[2]);
      const Vec3 a = points[f[0]], b = points[f[1]], c = points[f[2]];
      if ((b - a).cross(c - a).dot(n) < 0.0) std::swap(f[1], f[2]);
      hull.faces.push_back(f);
      hull.planes.emplace_back(n[0], n[1], n[2], facet->offset);
      for (int i : f) hull.isVertex[i] = true;
    }
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong = 0, totlong = 0;
  qh_memfreeshort(qh, &curlong, &totlong);
  if (exitcode != 0)
    return fail("qhull could not build the convex hull of " + std::to_string(points.size()) +
                " points (qhull error " + std::to_string(exitcode) + ")");
  if (hull.faces.size() < 4) return fail("the convex hull of the points is degenerate");
  return hull;
}

TriMesh hullMesh(const std::vector<Vec3>& points, const Hull& hull) {
  TriMesh m;
  std::vector<int> remap(points.size(), -1);
  for (std::size_t i = 0; i < points.size(); ++i)
    if (hull.isVertex[i]) {
      remap[i] = int(m.vertices.size());
      m.vertices.push_back(points[i]);
    }
  for (const auto& f : hull.faces) m.faces.push_back({remap[f[0]], remap[f[1]], remap[f[2]]});
  return m;
}

}  // namespace handeye::mesh
