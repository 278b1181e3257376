#pragma once
// An iCub-like eye chain (torso 3 + neck 3 + eye tilt + eye pan, standard DH; figures from
// ../shared/reference/icub-kinematics.md, head version 1) and two pinhole cameras with radial
// distortion. The same HeadModel type describes the CAD ("nominal") robot and the simulator's
// true robot, whose cameras carry small mounting errors. No Qt.

#include <Eigen/Geometry>

#include <array>
#include <optional>

namespace handeye::localize {

/// One standard DH link: H = Rz(theta + offset) * Tz(d) * Tx(a) * Rx(alpha); metres, radians.
struct DhLink {
  double a = 0, d = 0, alpha = 0, offset = 0;
};

/// A pinhole camera with two radial distortion terms, 320x240 by default.
struct Camera {
  int width = 320, height = 240;
  double fx = 257.34, fy = 257.34, cx = 160, cy = 120;
  double k1 = 0, k2 = 0;
  /// The camera's pose in the chain's eye frame (identity in the CAD model; the true robot's
  /// cameras "were not mounted precisely as described in the CAD model").
  Eigen::Isometry3d mount = Eigen::Isometry3d::Identity();

  /// Pixel of a point given in the camera frame (z forward); nullopt when behind the camera.
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& pc) const;
  /// The normalised image coordinates (x/z, y/z) of a pixel, undoing the distortion.
  Eigen::Vector2d undistort(const Eigen::Vector2d& pixel) const;
};

/// The nine encoders in the paper's order (degrees): neck 0-2 (pitch, roll, yaw), eyes 3-5
/// (tilt, version, vergence), torso 0-2 (yaw, roll, pitch: the torso order is reversed with
/// respect to the chain on head versions below 3).
using Joints = std::array<double, 9>;

/// The robot head: the eye chain of both eyes and their cameras.
struct HeadModel {
  std::array<DhLink, 8> chain;  ///< link 6's d is the eye's lateral offset (sign per eye)
  double eyeOffset = 0.034;     ///< |d| of link 6: left eye -d, right eye +d
  Camera left, right;

  /// The CAD model: iCub v1 chain, both cameras with `camera`'s intrinsics, no mounting error.
  static HeadModel icub(const Camera& camera);
  /// Pose of a camera in the root frame (CSWorld) at the given joint angles.
  Eigen::Isometry3d cameraPose(const Joints& joints, bool leftEye) const;
  /// Pixel of a root-frame point in one camera; nullopt when behind it.
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& world, const Joints& joints,
                                         bool leftEye) const;
  /// Stereo triangulation: the midpoint of the shortest segment between the two viewing rays
  /// (in CSWorld). nullopt when the rays are parallel.
  std::optional<Eigen::Vector3d> triangulate(const Eigen::Vector2d& leftPixel,
                                             const Eigen::Vector2d& rightPixel,
                                             const Joints& joints) const;
};

/// Joints from feature values v4..v12 (the same order).
Joints jointsFromFeatures(const double* v4to12);

}  // namespace handeye::localize
