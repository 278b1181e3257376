#pragma once
// Sec. VII.B: the orientation-specific diameter d(phi, theta), the error e(phi, theta) =
// |d - d_GT| (eq. 2) and its mean over the unit sphere e_mean (eq. 3).
//
// Quadrature: the midpoint rule on an equal-area grid of the sphere (nPhi cells in phi times nZ
// cells in z = cos(theta), every cell of area 4 pi / (nPhi nZ), direction at the cell centre).
// e is Lipschitz but has kinks (where the extreme vertex changes), so no smooth-function error
// order is claimed; the stated error is the difference to the same rule on the half grid
// (nPhi/2 x nZ/2), which bounds the error of the coarser one and is a conservative estimate of
// the finer one's (it converges at least linearly in the cell size).

#include <handeye/common/result.h>
#include <handeye/mesh/geometry.h>

#include <opencv2/core.hpp>

#include <vector>

namespace handeye::mesh {

/// Width of the points along unit direction u: max u.p - min u.p (0 for no points).
double diameter(const std::vector<Vec3>& points, const Vec3& u);

/// The unit direction of (phi, theta): (sin theta cos phi, sin theta sin phi, cos theta).
Vec3 direction(double phi, double theta);

/// The equal-area grid's cell-centre directions, row-major over (z, phi).
std::vector<Vec3> sphereGrid(int nPhi, int nZ);

/// e_mean of a mesh against a ground-truth point cloud, with the per-direction errors.
struct SphereError {
  double eMean = 0;          ///< mm, eq. 3 on the nPhi x nZ grid
  double eMin = 0, eMax = 0; ///< over the grid's directions
  double quadratureError = 0;  ///< |eMean - eMean on the half grid|, mm
  int nPhi = 0, nZ = 0;
  std::vector<double> e;     ///< e per grid direction (sphereGrid order), for the heat map
};

/// Computes SphereError; both sets need at least 4 non-coplanar points (the ground truth's hull
/// is used, which has the same widths as the cloud). nPhi, nZ even and >= 4.
Result<SphereError> sphereError(const std::vector<Vec3>& mesh, const std::vector<Vec3>& groundTruth,
                                int nPhi = 64, int nZ = 32);

/// Intersection over union of two masks (non-zero = object); 1 when both are empty.
double maskIou(const cv::Mat& a, const cv::Mat& b);

}  // namespace handeye::mesh
