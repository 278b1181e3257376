// Sec. V.B fusion: the paper's heuristic and the exact convex-hull formulation (see fusion.h).

#include <handeye/mesh/fusion.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>

namespace handeye::mesh {

const char* methodName(Method m) { return m == Method::Paper ? "paper" : "hull"; }

Result<Method> parseMethod(const std::string& name) {
  if (name == "paper") return Method::Paper;
  if (name == "hull") return Method::Hull;
  return fail("unknown fusion method '" + name + "' (expected paper or hull)");
}

namespace {

using Face = std::array<int, 3>;

double sceneScale(const std::vector<MeshPoint>& pts) {
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const auto& p : pts) lo = lo.cwiseMin(p.p), hi = hi.cwiseMax(p.p);
  return std::max(1e-9, (hi - lo).norm());
}

Result<void> checkFinite(const std::vector<MeshPoint>& points) {
  for (std::size_t i = 0; i < points.size(); ++i)
    if (!points[i].p.allFinite())
      return fail("point " + std::to_string(i) + " (view " + std::to_string(points[i].view) +
                  ") is not finite");
  return success();
}

std::string remainMessage(std::size_t dropped, const std::string& why) {
  return "after dropping " + std::to_string(dropped) + " excluded point" +
         (dropped == 1 ? "" : "s") + ", " + why;
}

FusionResult finish(const std::vector<MeshPoint>& points, const std::vector<int>& index,
                    const std::vector<Face>& localFaces, const std::vector<bool>& active) {
  FusionResult r;
  std::vector<int> remap(index.size(), -1);
  for (const auto& f : localFaces)
    for (int v : f)
      if (remap[v] < 0) {
        remap[v] = int(r.mesh.vertices.size());
        r.mesh.vertices.push_back(points[index[v]].p);
        r.vertexPoint.push_back(index[v]);
      }
  for (const auto& f : localFaces) r.mesh.faces.push_back({remap[f[0]], remap[f[1]], remap[f[2]]});
  for (std::size_t i = 0; i < points.size(); ++i)
    if (!active[i]) r.dropped.push_back(int(i));
  return r;
}

// ---------------------------------------------------------------- exact convex hull (qhull)

// Point location on a convex hull with an interior centre c: the face a ray c + t dir leaves
// through maximises dir . n_f / h_f (h_f = the plane's distance from c), a linear function over
// the vertices n_f / h_f of the polar dual polytope, so walking to better adjacent faces finds it
// (like the simplex method); successive queries start where the last ended.
struct HullLocator {
  const Hull& hull;
  Vec3 centre;
  std::vector<Vec3> dual;                 // n_f / h_f
  std::vector<std::array<int, 3>> next;   // the face across each edge
  int last = 0;

  HullLocator(const Hull& h, const Vec3& c) : hull(h), centre(c) {
    dual.resize(h.faces.size());
    for (std::size_t f = 0; f < h.faces.size(); ++f) {
      const Vec3 n = h.planes[f].head<3>();
      const double dist = -(n.dot(c) + h.planes[f][3]);
      dual[f] = n / std::max(dist, 1e-300);
    }
    std::map<std::pair<int, int>, int> edge;
    for (std::size_t f = 0; f < h.faces.size(); ++f)
      for (int k = 0; k < 3; ++k) edge[{h.faces[f][k], h.faces[f][(k + 1) % 3]}] = int(f);
    next.resize(h.faces.size());
    for (std::size_t f = 0; f < h.faces.size(); ++f)
      for (int k = 0; k < 3; ++k) {
        auto it = edge.find({h.faces[f][(k + 1) % 3], h.faces[f][k]});
        next[f][k] = it == edge.end() ? -1 : it->second;
      }
  }
  int exitFace(const Vec3& dir) {
    int f = last;
    double best = dir.dot(dual[f]);
    for (std::size_t steps = 0; steps <= dual.size(); ++steps) {
      int moveTo = -1;
      for (int g : next[f])
        if (g >= 0 && dir.dot(dual[g]) > best + 1e-15) best = dir.dot(dual[g]), moveTo = g;
      if (moveTo < 0) break;
      f = moveTo;
    }
    return last = f;
  }
  // Signed distance to the plane of the face over x (< 0 inside, valid for x != centre).
  double distance(const Vec3& x, int* face) {
    const int f = exitFace(x - centre);
    if (face) *face = f;
    return hull.planes[f].head<3>().dot(x) + hull.planes[f][3];
  }
};

Vec3 meanOf(const std::vector<Vec3>& pts) {
  Vec3 c = Vec3::Zero();
  for (const auto& p : pts) c += p;
  return pts.empty() ? c : Vec3(c / double(pts.size()));
}

Result<FusionResult> fuseHull(const std::vector<MeshPoint>& points) {
  const double eps = 1e-9 * sceneScale(points);
  std::vector<bool> active(points.size(), true);
  std::vector<int> surfaceIndex;
  std::vector<Vec3> surfacePts;
  for (std::size_t i = 0; i < points.size(); ++i)
    if (points[i].kind == PointKind::Surface) surfaceIndex.push_back(int(i)), surfacePts.push_back(points[i].p);
  const Vec3 surfaceCentre = meanOf(surfacePts);
  // A • point inside the hull of the other • points can lie on no convex surface through them:
  // drop those first, with one hull of the • points (O(n log n)), so that the loop below only
  // has to resolve the conflicts the ○ points make.
  if (surfacePts.size() >= 4)
    if (auto hu = convexHull(surfacePts); hu.ok()) {
      HullLocator locate(*hu, surfaceCentre);
      for (std::size_t k = 0; k < surfacePts.size(); ++k)
        if (!hu->isVertex[k] && (surfacePts[k] - surfaceCentre).norm() > eps &&
            locate.distance(surfacePts[k], nullptr) < -eps)
          active[surfaceIndex[k]] = false;
    }

  for (int iteration = 1;; ++iteration) {
    std::vector<int> index;
    std::vector<Vec3> pts;
    for (std::size_t i = 0; i < points.size(); ++i)
      if (active[i]) index.push_back(int(i)), pts.push_back(points[i].p);
    const std::size_t droppedSoFar = points.size() - index.size();
    auto hull = convexHull(pts);
    if (!hull.ok())
      return droppedSoFar ? fail(remainMessage(droppedSoFar, hull.message())) : Error{hull.error()};
    const Vec3 centre = meanOf(pts);
    HullLocator locate(*hull, centre);

    std::set<int> drop;  // local indices
    for (std::size_t li = 0; li < pts.size(); ++li) {
      if (points[index[li]].kind != PointKind::Surface || hull->isVertex[li]) continue;
      if ((pts[li] - centre).norm() <= eps) {
        drop.insert(int(li));
        continue;
      }
      int over = -1;
      if (locate.distance(pts[li], &over) >= -eps) continue;  // on the surface: allowed
      // The face over the point: its ○ vertex farthest out pushed the hull over it.
      int culprit = -1;
      double far = -1;
      for (int v : hull->faces[over])
        if (points[index[v]].kind == PointKind::Uncertain) {
          const double d = (pts[v] - surfaceCentre).norm();
          if (d > far) far = d, culprit = v;
        }
      drop.insert(culprit >= 0 ? culprit : int(li));
    }
    if (drop.empty()) {
      FusionResult r = finish(points, index, hull->faces, active);
      r.iterations = iteration;
      return r;
    }
    for (int li : drop) active[index[li]] = false;
  }
}

// ---------------------------------------------------------------- the paper's heuristic

struct PaperMesh {
  const std::vector<Vec3>& pts;
  const std::vector<bool>& active;
  Vec3 centre;
  double eps;
  std::vector<Face> faces;
  std::vector<int> excl;  // exclusions per face

  int excludedBy(const Face& f) const {
    const Vec3 a = pts[f[0]], b = pts[f[1]], c = pts[f[2]];
    Vec3 n = (b - a).cross(c - a);
    const double len = n.norm();
    if (len <= 0) return 0;
    n /= len;
    int count = 0;
    for (std::size_t q = 0; q < pts.size(); ++q) {
      if (!active[q] || int(q) == f[0] || int(q) == f[1] || int(q) == f[2]) continue;
      if (n.dot(pts[q] - a) > eps) ++count;
    }
    return count;
  }
  bool starOriented(const Face& f) const {
    const Vec3 a = pts[f[0]], b = pts[f[1]], c = pts[f[2]];
    const Vec3 n = (b - a).cross(c - a);
    return n.norm() > eps * eps && n.dot((a + b + c) / 3.0 - centre) > 0;
  }
  void recount() {
    excl.resize(faces.size());
    for (std::size_t f = 0; f < faces.size(); ++f) excl[f] = excludedBy(faces[f]);
  }
  long total() const {
    long t = 0;
    for (int e : excl) t += e;
    return t;
  }
  // One sweep over all edges; `better` decides whether a flip is taken. Returns flips made.
  template <class Better>
  int sweep(Better better) {
    // Directed edge (a, b) -> face, in a dense n x n table (the heuristic is for small n).
    const std::size_t n = pts.size();
    edgeFace.assign(n * n, -1);
    for (std::size_t f = 0; f < faces.size(); ++f)
      for (int k = 0; k < 3; ++k) edgeFace[std::size_t(faces[f][k]) * n + faces[f][(k + 1) % 3]] = int(f);
    auto faceOf = [&](int a, int b) { return edgeFace[std::size_t(a) * n + b]; };
    std::vector<bool> touched(faces.size(), false);
    int flips = 0;
    const std::size_t faceCount = faces.size();
    for (std::size_t f0 = 0; f0 < faceCount; ++f0)
      for (int k = 0; k < 3; ++k) {
        const int a = faces[f0][k], b = faces[f0][(k + 1) % 3];
        if (a > b) continue;  // each undirected edge once
        const int f1 = faceOf(a, b), f2 = faceOf(b, a);
        if (f1 < 0 || f2 < 0 || touched[f1] || touched[f2]) continue;  // rebuilt next sweep
        auto third = [&](const Face& f) {
          for (int v : f)
            if (v != a && v != b) return v;
          return -1;
        };
        const int c = third(faces[f1]), d = third(faces[f2]);
        if (c < 0 || d < 0 || c == d) continue;
        if (faceOf(c, d) >= 0 || faceOf(d, c) >= 0) continue;
        // faces[f1] runs a -> b, faces[f2] runs b -> a; the flipped pair keeps the orientation.
        const Face n1{a, d, c}, n2{b, c, d};
        if (!starOriented(n1) || !starOriented(n2)) continue;
        if (!better(a, b, c, d, f1, f2, n1, n2)) continue;
        faces[f1] = n1, faces[f2] = n2;
        excl[f1] = excludedBy(n1), excl[f2] = excludedBy(n2);
        touched[f1] = touched[f2] = true;
        ++flips;
        if (std::size_t(f1) == f0 || std::size_t(f2) == f0) break;  // this face changed
      }
    return flips;
  }
  std::vector<int> edgeFace;
};

Result<FusionResult> fusePaper(const std::vector<MeshPoint>& input) {
  std::vector<Vec3> pts;
  for (const auto& p : input) pts.push_back(p.p);
  const double eps = 1e-9 * sceneScale(input);
  std::vector<bool> active(input.size(), true);
  int totalFlips = 0;
  for (int iteration = 1; iteration <= int(input.size()) + 1; ++iteration) {
    std::vector<int> index;
    for (std::size_t i = 0; i < input.size(); ++i)
      if (active[i]) index.push_back(int(i));
    const std::size_t droppedSoFar = input.size() - index.size();
    auto failRemain = [&](const Error& e) -> Error {
      return droppedSoFar ? fail(remainMessage(droppedSoFar, e.message)) : e;
    };
    std::vector<Vec3> act;
    for (int i : index) act.push_back(pts[i]);
    if (auto spans = requireNonCoplanar(act); !spans) return failRemain(spans.error());
    Vec3 centre = Vec3::Zero();
    for (const auto& p : act) centre += p;
    centre /= double(act.size());

    // Initial triangulation of all points: the spherical Delaunay triangulation of their
    // directions from the centroid (the hull of the unit directions), which connects each point
    // to its angular neighbours with short edges; a point whose direction repeats another's is
    // not a vertex of it and is dropped.
    std::vector<Vec3> dirs;
    std::vector<int> dirIndex;
    for (int i : index) {
      const Vec3 d = pts[i] - centre;
      if (d.norm() <= eps) { active[i] = false; continue; }
      dirs.push_back(d.normalized());
      dirIndex.push_back(i);
    }
    auto sphere = convexHull(dirs);
    if (!sphere.ok()) return failRemain(sphere.error());
    bool droppedDuplicate = false;
    for (std::size_t k = 0; k < dirs.size(); ++k)
      if (!sphere->isVertex[k]) active[dirIndex[k]] = false, droppedDuplicate = true;
    if (droppedDuplicate) continue;

    PaperMesh mesh{pts, active, centre, eps, {}, {}};
    for (const auto& f : sphere->faces)
      mesh.faces.push_back({dirIndex[f[0]], dirIndex[f[1]], dirIndex[f[2]]});
    mesh.recount();
    // Minimal edge length: flip an edge when the other diagonal is shorter.
    for (int s = 0; s < 50; ++s) {
      const int n = mesh.sweep([&](int a, int b, int c, int d, int, int, const Face&, const Face&) {
        return (pts[c] - pts[d]).norm() < (pts[a] - pts[b]).norm() - eps;
      });
      totalFlips += n;
      if (!n) break;
    }
    // "Flip edges if this reduces the total excluded point score."
    for (int s = 0; s < 100; ++s) {
      const int n = mesh.sweep([&](int, int, int, int, int f1, int f2, const Face& n1, const Face& n2) {
        return mesh.excludedBy(n1) + mesh.excludedBy(n2) < mesh.excl[f1] + mesh.excl[f2];
      });
      totalFlips += n;
      if (!n) break;
    }
    const ExclusionScores s = exclusionScores(pts, mesh.faces, active);
    if (s.total == 0) {
      std::vector<int> local(pts.size());
      for (std::size_t i = 0; i < pts.size(); ++i) local[i] = int(i);
      FusionResult r = finish(input, local, mesh.faces, active);
      r.iterations = iteration;
      r.flips = totalFlips;
      return r;
    }
    // "If any ○ point does exclude other points (2), these points are excluded from the mesh."
    bool removed = false;
    for (int i : index)
      if (active[i] && input[i].kind == PointKind::Uncertain && s.score2[i] > 0)
        active[i] = false, removed = true;
    if (removed) continue;
    // Then the • point whose faces exclude the most. The paper names score (1) here; on a dent
    // the points with the highest (1) are the dent's rim, and removing them loses volume without
    // curing the dent, so (2) decides and (1) breaks ties.
    int worst = -1;
    for (int i : index)
      if (active[i] && (worst < 0 || s.score2[i] > s.score2[worst] ||
                        (s.score2[i] == s.score2[worst] && s.score1[i] > s.score1[worst])))
        worst = i;
    active[worst] = false;
  }
  return fail("the paper's heuristic did not converge");
}

}  // namespace

ExclusionScores exclusionScores(const std::vector<Vec3>& points, const std::vector<Face>& faces,
                                const std::vector<bool>& active) {
  ExclusionScores s;
  s.score1.assign(points.size(), 0);
  s.score2.assign(points.size(), 0);
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (std::size_t i = 0; i < points.size(); ++i)
    if (active[i]) lo = lo.cwiseMin(points[i]), hi = hi.cwiseMax(points[i]);
  const double eps = 1e-9 * std::max(1e-9, (hi - lo).norm());
  for (const auto& f : faces) {
    const Vec3 a = points[f[0]];
    Vec3 n = (points[f[1]] - a).cross(points[f[2]] - a);
    if (n.norm() <= 0) continue;
    n.normalize();
    int count = 0;
    for (std::size_t q = 0; q < points.size(); ++q) {
      if (!active[q] || int(q) == f[0] || int(q) == f[1] || int(q) == f[2]) continue;
      if (n.dot(points[q] - a) > eps) ++s.score1[q], ++count;
    }
    for (int v : f) s.score2[v] += count;
    s.total += count;
  }
  return s;
}

Result<FusionResult> fuse(const std::vector<MeshPoint>& points, Method method) {
  HANDEYE_TRY(finite, checkFinite(points));
  return method == Method::Hull ? fuseHull(points) : fusePaper(points);
}

}  // namespace handeye::mesh
