// The simulated robot. Noise levels (SimulatorParams defaults) are physical figures, not tuned
// to a result: encoders 0.1 deg per reading, blob centroids 0.5 px, camera mounting errors of
// 1 deg / 2 mm (sigma) and a 2 % / 3 px drift of the true intrinsics from the calibrated ones.
// The true robot is drawn once from robotSeed, so every dataset sees the same robot.
#include <handeye/localize/simulator.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace handeye::localize {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr double kMargin = 0.3;  // degrees

std::uint64_t splitmix(std::uint64_t& s) {
  std::uint64_t z = (s += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

double uniformIn(std::uint64_t& s, double lo, double hi) { return lo + (hi - lo) * uniform01(s); }

// Calibrated 320x240 cameras of a real iCub (icub-kinematics.md); distortion from its range.
Camera calibratedLeft() {
  Camera c;
  c.fx = 219.057; c.fy = 219.028; c.cx = 174.742; c.cy = 102.874; c.k1 = -0.36; c.k2 = 0.13;
  return c;
}
Camera calibratedRight() {
  Camera c;
  c.fx = 225.904; c.fy = 227.041; c.cx = 157.858; c.cy = 113.51; c.k1 = -0.36; c.k2 = 0.13;
  return c;
}

Camera drifted(const Camera& c, const SimulatorParams& p, std::uint64_t& s) {
  Camera t = c;
  const double f = 1.0 + p.focalDrift * gaussian(s);
  t.fx *= f;
  t.fy *= f * (1.0 + 0.002 * gaussian(s));
  t.cx += p.centreDriftPx * gaussian(s);
  t.cy += p.centreDriftPx * gaussian(s);
  t.k1 += 0.01 * gaussian(s);
  t.k2 += 0.01 * gaussian(s);
  Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
  m.linear() = (Eigen::AngleAxisd(p.mountRotationDeg * kDeg * gaussian(s), Eigen::Vector3d::UnitX()) *
                Eigen::AngleAxisd(p.mountRotationDeg * kDeg * gaussian(s), Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(p.mountRotationDeg * kDeg * gaussian(s), Eigen::Vector3d::UnitZ()))
                   .toRotationMatrix();
  m.translation() = Eigen::Vector3d(gaussian(s), gaussian(s), gaussian(s)) * p.mountTranslationMm * 1e-3;
  t.mount = m;
  return t;
}

bool inside(const Camera& c, const Eigen::Vector2d& px, double margin) {
  return px.x() >= margin && px.y() >= margin && px.x() <= c.width - margin &&
         px.y() <= c.height - margin;
}

}  // namespace

double uniform01(std::uint64_t& state) { return double(splitmix(state) >> 11) * 0x1.0p-53; }

double gaussian(std::uint64_t& state) {
  // Box-Muller; u1 in (0, 1].
  const double u1 = 1.0 - uniform01(state), u2 = uniform01(state);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2 * kPi * u2);
}

Simulator::Simulator(SimulatorParams params, Scene scene) : m_params(params), m_scene(scene) {
  m_nominal = HeadModel::icub(Camera{});
  m_nominal.left = calibratedLeft();
  m_nominal.right = calibratedRight();
  std::uint64_t s = params.robotSeed * 0x2545F4914F6CDD1Dull + 17;
  m_truth = m_nominal;
  m_truth.left = drifted(m_nominal.left, params, s);
  m_truth.right = drifted(m_nominal.right, params, s);
}

std::optional<Joints> Simulator::poseFor(const Eigen::Vector3d& pos, std::uint64_t& rng) const {
  const FeatureLimits lim = FeatureLimits::table1(320, 240);
  auto lo = [&](int j) { return lim.min[4 + j]; };
  auto hi = [&](int j) { return lim.max[4 + j]; };
  for (int attempt = 0; attempt < 200; ++attempt) {
    Joints q;
    // True angles keep 0.3 deg (3 sigma of the encoder noise) inside the limits, so a row
    // outside the Table 1 limits is a rare, flagged event rather than every pose at a limit.
    for (int j = 0; j < 9; ++j) q[j] = uniformIn(rng, lo(j) + kMargin, hi(j) - kMargin);
    // Fixate: the tilt / version that bring the block nearest both image centres (coarse grid,
    // then a 1 degree refinement), then a random gaze offset, as the robot's stochastic
    // controller does not fixate exactly.
    auto cost = [&](double tilt, double version) {
      Joints t = q;
      t[3] = tilt;
      t[4] = version;
      double c = 0;
      for (bool left : {true, false}) {
        auto px = m_truth.project(pos, t, left);
        if (!px) return 1e18;
        const Camera& cam = left ? m_truth.left : m_truth.right;
        c += (*px - Eigen::Vector2d(cam.cx, cam.cy)).squaredNorm();
      }
      return c;
    };
    double best = 1e18, bt = 0, bv = 0;
    for (double tilt = lo(3); tilt <= hi(3) + 1e-9; tilt += 4)
      for (double version = lo(4); version <= hi(4) + 1e-9; version += 3) {
        const double c = cost(tilt, version);
        if (c < best) best = c, bt = tilt, bv = version;
      }
    const double ct = bt, cv = bv;
    for (double dt = -2; dt <= 2; dt += 1)
      for (double dv = -2; dv <= 2; dv += 1) {
        const double tilt = std::clamp(ct + dt, lo(3), hi(3));
        const double version = std::clamp(cv + dv, lo(4), hi(4));
        const double c = cost(tilt, version);
        if (c < best) best = c, bt = tilt, bv = version;
      }
    q[3] = std::clamp(bt + m_params.gazeJitterDeg * gaussian(rng), lo(3) + kMargin, hi(3) - kMargin);
    q[4] = std::clamp(bv + m_params.gazeJitterDeg * gaussian(rng), lo(4) + kMargin, hi(4) - kMargin);
    bool ok = true;
    for (bool left : {true, false}) {
      const Eigen::Vector3d pc = m_truth.cameraPose(q, left).inverse() * pos;
      auto px = m_truth.project(pos, q, left);
      // In view with a margin of the block's half size, at least 15 cm in front of the lens.
      if (!px || pc.z() < 0.15 || !inside(left ? m_truth.left : m_truth.right, *px, 12)) ok = false;
    }
    if (ok) return q;
  }
  return std::nullopt;
}

std::optional<Sample> Simulator::sampleAt(const Eigen::Vector3d& pos, std::uint64_t& rng) const {
  auto q = poseFor(pos, rng);
  if (!q) return std::nullopt;
  Sample s;
  const auto pl = m_truth.project(pos, *q, true), pr = m_truth.project(pos, *q, false);
  const double n = m_params.pixelNoisePx;
  s.v[0] = pl->x() + n * gaussian(rng);
  s.v[1] = pl->y() + n * gaussian(rng);
  s.v[2] = pr->x() + n * gaussian(rng);
  s.v[3] = pr->y() + n * gaussian(rng);
  for (int j = 0; j < 9; ++j) s.v[4 + j] = (*q)[j] + m_params.encoderNoiseDeg * gaussian(rng);
  s.p = {pos.x(), pos.y(), pos.z()};
  s.trueJoints.assign(q->begin(), q->end());
  return s;
}

Dataset Simulator::tableDataset() const {
  Dataset d;
  d.name = "table";
  d.kind = "table";
  std::uint64_t rng = m_params.seed * 0x9E3779B97F4A7C15ull + 1;
  const double z = m_scene.tableZ + m_scene.blockSize / 2;
  int point = 0;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) {
      if ((i == 0 || i == 5) && (j == 0 || j == 5)) continue;  // 36 - 4 corners = 32 RPs
      const Eigen::Vector3d pos(m_scene.gridCentreX + (i - 2.5) * m_scene.gridSpacing,
                                m_scene.gridCentreY + (j - 2.5) * m_scene.gridSpacing, z);
      for (int k = 0; k < m_params.posesPerPoint; ++k) {
        auto s = sampleAt(pos, rng);
        if (!s) continue;
        s->point = point;
        s->pose = k;
        d.rows.push_back(std::move(*s));
      }
      ++point;
    }
  // Table 3: the block moved by 0, +-1, +-2 cm along each axis around the grid centre, one
  // fixed pose (its true joints are read through noisy encoders on every row).
  const Eigen::Vector3d centre(m_scene.gridCentreX, m_scene.gridCentreY, z);
  std::uint64_t poseRng = rng;
  auto fixed = poseFor(centre, poseRng);
  rng = poseRng;
  if (fixed) {
    const int offsets[9][2] = {{0, 0}, {0, 2}, {0, 1}, {0, -1}, {0, -2}, {2, 0}, {1, 0}, {-1, 0}, {-2, 0}};
    for (int k = 0; k < 9; ++k) {
      const Eigen::Vector3d pos = centre + Eigen::Vector3d(offsets[k][0], offsets[k][1], 0) * 0.01;
      Sample s;
      const auto pl = m_truth.project(pos, *fixed, true), pr = m_truth.project(pos, *fixed, false);
      const double n = m_params.pixelNoisePx;
      s.v[0] = pl->x() + n * gaussian(rng);
      s.v[1] = pl->y() + n * gaussian(rng);
      s.v[2] = pr->x() + n * gaussian(rng);
      s.v[3] = pr->y() + n * gaussian(rng);
      for (int j = 0; j < 9; ++j) s.v[4 + j] = (*fixed)[j] + m_params.encoderNoiseDeg * gaussian(rng);
      s.p = {pos.x(), pos.y(), pos.z()};
      s.trueJoints.assign(fixed->begin(), fixed->end());
      s.point = 1000 + k;
      s.pose = 0;
      s.split = Split::Relative;
      d.rows.push_back(std::move(s));
    }
  }
  return d;
}

Dataset Simulator::dataset3d() const {
  Dataset d;
  d.name = "3d";
  d.kind = "3d";
  std::uint64_t rng = m_params.seed * 0x9E3779B97F4A7C15ull + 3;
  const Scene& sc = m_scene;
  int point = 0;
  while (int(d.rows.size()) < m_params.points3d) {
    const Eigen::Vector3d pos(uniformIn(rng, sc.boxMinX, sc.boxMaxX),
                              uniformIn(rng, sc.boxMinY, sc.boxMaxY),
                              uniformIn(rng, sc.boxMinZ, sc.boxMaxZ));
    auto s = sampleAt(pos, rng);
    ++point;
    if (!s) continue;
    s->point = point - 1;
    s->pose = 0;
    d.rows.push_back(std::move(*s));
  }
  return d;
}

cv::Mat Simulator::render(const Eigen::Vector3d& pos, const Joints& q, bool leftEye,
                          std::uint64_t noiseSeed) const {
  const Camera& cam = leftEye ? m_truth.left : m_truth.right;
  const Eigen::Isometry3d pose = m_truth.cameraPose(q, leftEye);
  const Eigen::Matrix3d rot = pose.linear();
  const Eigen::Vector3d o = pose.translation();
  const double h = m_scene.blockSize / 2;
  const Eigen::Vector3d bmin = pos - Eigen::Vector3d::Constant(h), bmax = pos + Eigen::Vector3d::Constant(h);
  const Eigen::Vector3d light = Eigen::Vector3d(0.3, -0.4, 1.0).normalized();
  cv::Mat img(cam.height, cam.width, CV_8UC3);
  std::uint64_t rng = noiseSeed * 0xD1B54A32D192ED03ull + 5;
  for (int y = 0; y < cam.height; ++y) {
    auto* row = img.ptr<cv::Vec3b>(y);
    for (int x = 0; x < cam.width; ++x) {
      const Eigen::Vector2d n = cam.undistort(Eigen::Vector2d(x + 0.5, y + 0.5));
      const Eigen::Vector3d d = rot * Eigen::Vector3d(n.x(), n.y(), 1.0);
      // Ray / box (slab method).
      double t0 = 0, t1 = 1e9;
      int axis = -1;
      bool hit = true;
      for (int a = 0; a < 3 && hit; ++a) {
        if (std::abs(d[a]) < 1e-12) {
          if (o[a] < bmin[a] || o[a] > bmax[a]) hit = false;
          continue;
        }
        double ta = (bmin[a] - o[a]) / d[a], tb = (bmax[a] - o[a]) / d[a];
        if (ta > tb) std::swap(ta, tb);
        if (ta > t0) t0 = ta, axis = a;
        t1 = std::min(t1, tb);
        if (t0 > t1) hit = false;
      }
      double b, g, r;
      if (hit && axis >= 0) {
        Eigen::Vector3d normal = Eigen::Vector3d::Zero();
        normal[axis] = d[axis] > 0 ? -1 : 1;
        const double shade = 0.55 + 0.45 * std::max(0.0, normal.dot(light));
        b = 30 * shade, g = 25 * shade, r = 210 * shade;
      } else if (d.z() < -1e-9 && (m_scene.tableZ - o.z()) / d.z() > 0) {
        const double t = (m_scene.tableZ - o.z()) / d.z();
        const Eigen::Vector3d p = o + t * d;
        // Light wood with faint 6 cm grid lines (where the reference points are marked).
        const double gx = std::fmod(std::abs(p.x() - m_scene.gridCentreX) + 0.03, m_scene.gridSpacing);
        const double gy = std::fmod(std::abs(p.y() - m_scene.gridCentreY) + 0.03, m_scene.gridSpacing);
        const bool line = gx < 0.002 || gy < 0.002;
        b = line ? 110 : 140, g = line ? 135 : 170, r = line ? 150 : 195;
      } else {
        b = 95, g = 90, r = 85;  // the lab wall
      }
      auto px = [&](double v) {
        return cv::saturate_cast<uchar>(v + 3.0 * gaussian(rng));
      };
      row[x] = cv::Vec3b(px(b), px(g), px(r));
    }
  }
  return img;
}

}  // namespace handeye::localize
