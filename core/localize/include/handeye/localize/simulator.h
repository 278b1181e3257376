#pragma once
// The robot simulator (issue 9, source a): an iCub-like head whose true cameras differ from the
// CAD model by small mounting errors and calibration drift, read through noisy encoders and a
// noisy blob detector. It reproduces the two datasets of paper 002 (section 5.1's table grid and
// section 5.2's 3D set) and renders left/right images of a red block on a table, so the capture
// path (filter -> largest blob -> centroid) can be exercised. No Qt.

#include <handeye/localize/features.h>
#include <handeye/localize/kinematics.h>

#include <opencv2/core.hpp>

#include <cstdint>
#include <optional>

namespace handeye::localize {

/// Physical noise and error levels; the defaults are the values the reports state.
struct SimulatorParams {
  std::uint64_t seed = 1;            ///< dataset seed (poses, noise)
  std::uint64_t robotSeed = 7;       ///< the robot's own mounting errors (same robot across sets)
  double encoderNoiseDeg = 0.1;      ///< per reading, Gaussian sigma
  double pixelNoisePx = 0.5;         ///< centroid noise per image axis, Gaussian sigma
  double mountRotationDeg = 1.0;     ///< camera mounting error, sigma per rotation axis
  double mountTranslationMm = 2.0;   ///< camera mounting error, sigma per axis
  double focalDrift = 0.02;          ///< true focal lengths differ by this relative sigma
  double centreDriftPx = 3.0;        ///< true principal points differ by this sigma
  int posesPerPoint = 32;            ///< table set: poses per reference point ("more than 30")
  int points3d = 1036;               ///< 3D set: points placed at random
  double gazeJitterDeg = 6.0;        ///< sigma of the eyes' offset from fixating the object
};

/// Geometry of the scene (CSWorld = the root frame: x backward, y right, z up; metres).
struct Scene {
  double tableZ = -0.12;         ///< table surface height
  double blockSize = 0.04;       ///< edge of the red cube
  double gridSpacing = 0.06;     ///< section 5.1: 6 cm grid
  double gridCentreX = -0.35, gridCentreY = 0.0;
  /// The 3D set's box.
  double boxMinX = -0.50, boxMaxX = -0.20, boxMinY = -0.25, boxMaxY = 0.25, boxMinZ = -0.08,
         boxMaxZ = 0.25;
};

/// The simulated robot and its datasets.
class Simulator {
 public:
  explicit Simulator(SimulatorParams params = {}, Scene scene = {});

  /// The CAD model the baseline uses: iCub v1 chain, the calibrated cameras of a real iCub at
  /// 320x240 (icub-kinematics.md: fx 225.9, k1 -0.36 ...), no mounting error.
  const HeadModel& nominal() const { return m_nominal; }
  /// The true robot: the CAD model plus this robot's mounting errors and calibration drift.
  const HeadModel& truth() const { return m_truth; }
  const SimulatorParams& params() const { return m_params; }
  const Scene& scene() const { return m_scene; }

  /// Section 5.1: 32 reference points on a 6 cm grid on the table (a 6x6 grid without its four
  /// corners), posesPerPoint random poses each within the Table 1 joint limits, the eyes roughly
  /// fixating the block; plus the Table 3 set (split Relative): the block moved by +-1 and
  /// +-2 cm around the grid centre at one fixed pose. Targets are the block centre's x, y, z.
  Dataset tableDataset() const;
  /// Section 5.2: points3d points at random in the box, joints random, one row each.
  Dataset dataset3d() const;

  /// One sample of a block at `position` seen from a random pose (features from the projected
  /// centre plus pixel noise). nullopt when no pose within 200 tries sees it in both images.
  std::optional<Sample> sampleAt(const Eigen::Vector3d& position, std::uint64_t& rng) const;
  /// A random pose (true joints, degrees) within the Table 1 limits with the eyes near
  /// fixating `position` and the block inside both images; nullopt after 200 tries.
  std::optional<Joints> poseFor(const Eigen::Vector3d& position, std::uint64_t& rng) const;
  /// Renders one camera's image (BGR, 320x240) of the red block at `position` on the table,
  /// seen at the true joints, with sensor noise (seeded by `noiseSeed`).
  cv::Mat render(const Eigen::Vector3d& position, const Joints& trueJoints, bool leftEye,
                 std::uint64_t noiseSeed) const;

 private:
  SimulatorParams m_params;
  Scene m_scene;
  HeadModel m_nominal, m_truth;
};

/// A small, fast, seedable generator (splitmix64) shared by the simulator's draws.
double uniform01(std::uint64_t& state);
double gaussian(std::uint64_t& state);

}  // namespace handeye::localize
