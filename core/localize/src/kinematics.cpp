// The eye chain of iKin's iCubEye (v1) with standard DH links, and stereo triangulation through
// it: what the iCub 'stereoVision' module computes from the CAD model and calibrated cameras.
#include <handeye/localize/kinematics.h>

#include <cmath>

namespace handeye::localize {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

Eigen::Isometry3d dh(const DhLink& l, double theta) {
  const double t = theta + l.offset;
  const double ct = std::cos(t), st = std::sin(t), ca = std::cos(l.alpha), sa = std::sin(l.alpha);
  Eigen::Matrix4d m;
  m << ct, -st * ca, st * sa, l.a * ct,  //
      st, ct * ca, -ct * sa, l.a * st,   //
      0, sa, ca, l.d,                    //
      0, 0, 0, 1;
  Eigen::Isometry3d h;
  h.matrix() = m;
  return h;
}

}  // namespace

std::optional<Eigen::Vector2d> Camera::project(const Eigen::Vector3d& pc) const {
  if (pc.z() <= 1e-6) return std::nullopt;
  const double x = pc.x() / pc.z(), y = pc.y() / pc.z();
  const double r2 = x * x + y * y;
  const double d = 1.0 + k1 * r2 + k2 * r2 * r2;
  return Eigen::Vector2d(fx * x * d + cx, fy * y * d + cy);
}

Eigen::Vector2d Camera::undistort(const Eigen::Vector2d& pixel) const {
  const double xd = (pixel.x() - cx) / fx, yd = (pixel.y() - cy) / fy;
  double x = xd, y = yd;
  // Fixed-point iteration x = xd / d(r(x)); converges within the image for |k1| < 0.5.
  for (int i = 0; i < 20; ++i) {
    const double r2 = x * x + y * y;
    const double d = 1.0 + k1 * r2 + k2 * r2 * r2;
    x = xd / d;
    y = yd / d;
  }
  return {x, y};
}

HeadModel HeadModel::icub(const Camera& camera) {
  HeadModel h;
  // icub-kinematics.md, head v1: (a, d, alpha, offset)
  h.chain = {{{0.032, 0, kPi / 2, 0},
              {0, -0.0055, kPi / 2, -kPi / 2},
              {0.00231, -0.1933, -kPi / 2, -kPi / 2},
              {0.033, 0, kPi / 2, kPi / 2},
              {0, 0.001, -kPi / 2, -kPi / 2},
              {-0.054, 0.0825, -kPi / 2, kPi / 2},
              {0, 0.034, -kPi / 2, 0},
              {0, 0, kPi / 2, -kPi / 2}}};
  h.left = camera;
  h.right = camera;
  return h;
}

Joints jointsFromFeatures(const double* v) {
  Joints j;
  for (int i = 0; i < 9; ++i) j[i] = v[i];
  return j;
}

Eigen::Isometry3d HeadModel::cameraPose(const Joints& q, bool leftEye) const {
  Eigen::Isometry3d h;
  h.matrix() << 0, -1, 0, 0, 0, 0, -1, 0, 1, 0, 0, 0, 0, 0, 0, 1;  // H0 of iCubEye
  // Chain order: torso pitch, roll, yaw (encoders 8, 7, 6), neck pitch, roll, yaw (0, 1, 2),
  // eye tilt (3), eye pan = version +- vergence / 2 (left +).
  const double pan = leftEye ? q[4] + q[5] / 2 : q[4] - q[5] / 2;
  const double theta[8] = {q[8], q[7], q[6], q[0], q[1], q[2], q[3], pan};
  for (int i = 0; i < 8; ++i) {
    DhLink l = chain[i];
    if (i == 6) l.d = leftEye ? -eyeOffset : eyeOffset;
    h = h * dh(l, theta[i] * kDeg);
  }
  return h * (leftEye ? left.mount : right.mount);
}

std::optional<Eigen::Vector2d> HeadModel::project(const Eigen::Vector3d& world, const Joints& q,
                                                  bool leftEye) const {
  const Eigen::Vector3d pc = cameraPose(q, leftEye).inverse() * world;
  return (leftEye ? left : right).project(pc);
}

std::optional<Eigen::Vector3d> HeadModel::triangulate(const Eigen::Vector2d& lp,
                                                      const Eigen::Vector2d& rp,
                                                      const Joints& q) const {
  const Eigen::Isometry3d tl = cameraPose(q, true), tr = cameraPose(q, false);
  const Eigen::Vector2d nl = left.undistort(lp), nr = right.undistort(rp);
  const Eigen::Vector3d o1 = tl.translation(), o2 = tr.translation();
  const Eigen::Vector3d d1 = (tl.linear() * Eigen::Vector3d(nl.x(), nl.y(), 1)).normalized();
  const Eigen::Vector3d d2 = (tr.linear() * Eigen::Vector3d(nr.x(), nr.y(), 1)).normalized();
  // Closest points o1 + s d1, o2 + t d2.
  const Eigen::Vector3d w = o1 - o2;
  const double b = d1.dot(d2), d = d1.dot(w), e = d2.dot(w);
  const double den = 1 - b * b;
  if (den < 1e-12) return std::nullopt;
  const double s = (b * e - d) / den, t = (e - b * d) / den;
  return Eigen::Vector3d(0.5 * ((o1 + s * d1) + (o2 + t * d2)));
}

}  // namespace handeye::localize
