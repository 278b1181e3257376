#include <handeye/mesh/grasp.h>
#include <handeye/mesh/metrics.h>

#include <cmath>

namespace handeye::mesh {

GraspCommand graspCommand(const TriMesh& mesh, const Eigen::Quaterniond& hand, double distanceMm,
                          const GraspParams& params) {
  GraspCommand c;
  const Vec3 axis = (hand.normalized().toRotationMatrix() * params.closingAxis).normalized();
  c.diameterMm = diameter(mesh.vertices, axis);
  c.grasp = std::isfinite(distanceMm) && distanceMm > 0 && distanceMm < params.graspDistanceMm;
  c.apertureMm = c.grasp ? c.diameterMm : params.preGraspFactor * c.diameterMm;
  return c;
}

std::vector<GraspRow> replayApproach(const TriMesh& mesh, const std::vector<ApproachFrame>& frames,
                                     const GraspParams& params) {
  std::vector<GraspRow> rows;
  for (const auto& f : frames) rows.push_back({f, graspCommand(mesh, f.orientation, f.distanceMm, params)});
  return rows;
}

}  // namespace handeye::mesh
