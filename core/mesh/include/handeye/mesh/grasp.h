#pragma once
// Sec. VI, the grasp controller: the finger aperture follows the mesh's diameter across the hand
// at the current hand orientation; 30 % wider for the pre-grasp, the diameter itself once the
// hand-object distance (ToF) drops under D_th = 60 mm.

#include <handeye/mesh/geometry.h>

#include <string>
#include <vector>

namespace handeye::mesh {

struct GraspParams {
  double preGraspFactor = 1.3;   ///< Sec. VI: "30% larger than the actual object diameter"
  double graspDistanceMm = 60;   ///< Sec. VI: D_th(grasp) = 60 mm
  /// The direction the fingers close along, in the camera (hand) frame: the image's x axis.
  Vec3 closingAxis = Vec3::UnitX();
};

/// One controller step.
struct GraspCommand {
  double diameterMm = 0;   ///< d at this orientation
  double apertureMm = 0;   ///< commanded finger aperture
  bool grasp = false;      ///< false: pre-grasp, true: close to the diameter
};

/// The command for a hand orientation (camera in world) and ToF distance to the object (mm).
/// A non-finite or non-positive distance keeps the pre-grasp (no contact can be decided).
GraspCommand graspCommand(const TriMesh& mesh, const Eigen::Quaterniond& hand, double distanceMm,
                          const GraspParams& params = {});

/// One frame of a recorded approach.
struct ApproachFrame {
  int frame = 0;
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  double distanceMm = 0;
};

/// A replayed approach: one command per frame.
struct GraspRow {
  ApproachFrame frame;
  GraspCommand command;
};
std::vector<GraspRow> replayApproach(const TriMesh& mesh, const std::vector<ApproachFrame>& frames,
                                     const GraspParams& params = {});

}  // namespace handeye::mesh
