#pragma once
// Sec. V.B, fusion of the views' points: "a convex polygon mesh with maximum volume where mesh
// vertices can be •-points and ○-points. •-points are not allowed to lie inside the mesh volume
// ... while ○-points are allowed to lie inside". Two methods:
//  - Method::Paper: the paper's heuristic: an initial short-edge triangulation of all points,
//    edge flips that reduce the exclusion score, dropping excluding ○ points, then the most
//    excluding • points, until the mesh is convex.
//  - Method::Hull: the exact convex-hull formulation on qhull: the hull of all points; while a
//    kept • point lies strictly inside, drop the ○ vertices of the face it lies under (they pushed
//    the hull over it) or, when that face has none, the • point itself (a • point inside the hull
//    of other • points cannot be on any convex surface through them).

#include <handeye/common/result.h>
#include <handeye/mesh/geometry.h>

#include <string>
#include <vector>

namespace handeye::mesh {

enum class Method { Paper, Hull };
/// "paper" / "hull".
const char* methodName(Method m);
/// Parses "paper" / "hull"; anything else is an error listing both.
Result<Method> parseMethod(const std::string& name);

/// The fused mesh and what was dropped.
struct FusionResult {
  TriMesh mesh;                  ///< convex, outward faces, vertices are input points
  std::vector<int> vertexPoint;  ///< input point index of each mesh vertex
  std::vector<int> dropped;      ///< input points removed from the mesh and the constraints
  int iterations = 0;            ///< optimisation rounds
  int flips = 0;                 ///< edge flips (paper method)
};

/// Fuses points (object frame, mm). Fewer than 4 non-coplanar points (a single view whose points
/// lie in a plane, two points ...) is an error with a clear message; never NaN vertices.
Result<FusionResult> fuse(const std::vector<MeshPoint>& points, Method method);

/// Exclusion scores of a closed mesh over `points` (Sec. V.B): face f excludes point q (not a
/// vertex of f) when q lies strictly in front of f's plane. score1[i]: how many faces exclude
/// point i; score2[i]: how many exclusions the faces adjacent to point i make. Their common total
/// is zero exactly when the mesh is convex over its points.
struct ExclusionScores {
  std::vector<int> score1, score2;
  long total = 0;
};
ExclusionScores exclusionScores(const std::vector<Vec3>& points,
                                const std::vector<std::array<int, 3>>& faces,
                                const std::vector<bool>& active);

}  // namespace handeye::mesh
