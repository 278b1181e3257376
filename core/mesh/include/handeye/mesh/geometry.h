#pragma once
// Shared geometry of core/mesh: points with the paper's two kinds (surface "•" and uncertain "○"),
// triangle meshes, and the convex hull (qhull) they are built on.

#include <handeye/common/result.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <string>
#include <vector>

namespace handeye::mesh {

using Vec3 = Eigen::Vector3d;

/// Sec. V.B: "•" points are measured object surface points and may not lie inside the mesh;
/// "○" points (along the viewing direction, or at an axis end cut by the image border) may.
enum class PointKind { Surface, Uncertain };

/// "surface" / "uncertain".
const char* kindName(PointKind kind);

/// One object coordinate point in the object frame (millimetres).
struct MeshPoint {
  Vec3 p = Vec3::Zero();
  PointKind kind = PointKind::Surface;
  int view = 0;  ///< index of the view that produced it
};

/// A closed triangle mesh; faces are counter-clockwise seen from outside.
struct TriMesh {
  std::vector<Vec3> vertices;
  std::vector<std::array<int, 3>> faces;
  /// Enclosed volume (divergence theorem); positive for outward faces.
  double volume() const;
};

/// A convex hull: outward faces into `points`, one plane (unit normal n, offset d, n.x + d = 0)
/// per face, and which input points are hull vertices.
struct Hull {
  std::vector<std::array<int, 3>> faces;
  std::vector<Eigen::Vector4d> planes;
  std::vector<bool> isVertex;
  /// Largest signed distance of x to the face planes: < 0 strictly inside, 0 on, > 0 outside.
  double signedDistance(const Vec3& x) const;
};

/// Convex hull of `points` with qhull ("Qt": triangulated). Fewer than 4 points, or points that
/// are coplanar / collinear, give "fewer than 4 non-coplanar points (...)"; never throws.
Result<Hull> convexHull(const std::vector<Vec3>& points);

/// Checks that points span 3D: the smallest extent relative to the largest (by SVD) must exceed
/// 1e-9; the error names how many points there are and that they are degenerate.
Result<void> requireNonCoplanar(const std::vector<Vec3>& points);

/// The hull as a mesh over only its vertices (unused points dropped, indices remapped).
TriMesh hullMesh(const std::vector<Vec3>& points, const Hull& hull);

}  // namespace handeye::mesh
