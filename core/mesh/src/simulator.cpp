// The six-object simulator (simulator.h). Objects are signed distance functions in millimetres,
// rendered by sphere tracing inside their bounding box; the table is the plane under them.
// Dimensions: the YCB object set (Calli et al., 2015) for banana (011), potted meat can (010),
// pitcher base (019), bowl (024) and hammer (048); a typical 250 ml shower gel bottle for the
// KIT shower gel. Values are rounded to the millimetre and approximate the scanned models.

#include <handeye/mesh/simulator.h>

#include <handeye/common/numbers.h>
#include <handeye/mesh/view.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <random>

namespace handeye::mesh {

namespace {

constexpr double kPi = 3.14159265358979323846;
double deg(double d) { return d * kPi / 180.0; }

double sdRoundBox(const Vec3& p, const Vec3& half, double r) {
  const Vec3 q = p.cwiseAbs() - (half - Vec3::Constant(r));
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0) - r;
}
double sdCapsule(const Vec3& p, const Vec3& a, const Vec3& b, double r) {
  const Vec3 pa = p - a, ba = b - a;
  const double h = std::clamp(pa.dot(ba) / ba.dot(ba), 0.0, 1.0);
  return (pa - ba * h).norm() - r;
}
double sdCylinderZ(const Vec3& p, double r, double halfH) {
  const Eigen::Vector2d d(std::hypot(p.x(), p.y()) - r, std::abs(p.z()) - halfH);
  return std::min(std::max(d.x(), d.y()), 0.0) + d.cwiseMax(0.0).norm();
}

// Natural-frame shapes; recentred on their bounding box below.
SimObject natural(const std::string& name) {
  SimObject o;
  o.name = name;
  if (name == "banana") {
    // A bent tube: arc radius 120 mm over 1.5 rad (arc length 180 mm), 34 mm thick, tapering.
    o.dimensions = "arc 180 mm, 34 mm thick (YCB 011 banana, lying)";
    o.colourBgr = {40, 200, 230};
    o.sdf = [](const Vec3& p) {
      const double R = 120, span = 1.5;
      double d = 1e9;
      const int n = 8;
      for (int i = 0; i < n; ++i) {
        const double t0 = kPi / 2 - span / 2 + span * i / n, t1 = kPi / 2 - span / 2 + span * (i + 1) / n;
        const double u = (i + 0.5 - n / 2.0) / (n / 2.0);
        const double r = 17.0 * (1.0 - 0.45 * u * u);
        d = std::min(d, sdCapsule(p, {R * std::cos(t0), R * std::sin(t0), 0},
                                  {R * std::cos(t1), R * std::sin(t1), 0}, r));
      }
      return d;
    };
  } else if (name == "spam") {
    o.dimensions = "97 x 50 x 82 mm (YCB 010 potted meat can, standing)";
    o.colourBgr = {160, 60, 30};
    o.sdf = [](const Vec3& p) { return sdRoundBox(p, {48.5, 25, 41}, 5); };
  } else if (name == "showergel") {
    o.dimensions = "70 x 40 x 190 mm (250 ml shower gel bottle, KIT, standing)";
    o.colourBgr = {200, 120, 40};
    o.sdf = [](const Vec3& p) { return sdRoundBox(p, {35, 20, 95}, 14); };
  } else if (name == "pitcher") {
    o.dimensions = "body 120 mm diameter x 240 mm, handle 45 mm (YCB 019 pitcher base, standing)";
    o.colourBgr = {60, 120, 210};
    o.sdf = [](const Vec3& p) {
      const double body = sdCylinderZ(p, 60, 120) - 0.0;
      const double handle = std::min({sdCapsule(p, {55, 0, 80}, {105, 0, 50}, 10),
                                      sdCapsule(p, {105, 0, 50}, {105, 0, -40}, 10),
                                      sdCapsule(p, {105, 0, -40}, {55, 0, -70}, 10)});
      return std::min(body, handle);
    };
  } else if (name == "bowl") {
    // A spherical shell cap: rim 159 mm across, 53 mm high, 3 mm wall.
    o.dimensions = "159 mm diameter x 53 mm (YCB 024 bowl, opening up)";
    o.colourBgr = {40, 40, 190};
    o.sdf = [](const Vec3& p) {
      const double a = 79.5, h = 53, R = (a * a + h * h) / (2 * h);
      const double shell = std::abs((p - Vec3(0, 0, R)).norm() - R) - 1.5;
      return std::max(shell, p.z() - h);
    };
  } else if (name == "hammer") {
    o.dimensions = "handle 308 x 28 mm, head 130 x 28 x 28 mm (YCB 048 hammer, lying)";
    o.colourBgr = {50, 70, 110};
    o.sdf = [](const Vec3& p) {
      return std::min(sdCapsule(p, {0, -150, 0}, {0, 126, 0}, 14),
                      sdRoundBox(p - Vec3(0, 140, 0), {65, 14, 14}, 3));
    };
  }
  return o;
}

// Bounding box of a natural shape by sampling its zero set on a coarse grid then refining.
void recentre(SimObject& o) {
  Vec3 lo = Vec3::Constant(1e9), hi = -lo;
  const double step = 2.0;
  for (double x = -260; x <= 260; x += step)
    for (double y = -260; y <= 260; y += step)
      for (double z = -150; z <= 260; z += step * 4) {
        // Sample in z at a coarser pitch but accept the exact boundary via the distance.
        const Vec3 p(x, y, z);
        if (o.sdf(p) <= 0) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
      }
  // Refine z with a fine scan over the occupied x-y footprint's centre lines.
  double zlo = 1e9, zhi = -1e9;
  for (double x = lo.x(); x <= hi.x(); x += step)
    for (double y = lo.y(); y <= hi.y(); y += step)
      for (double z = lo.z() - 8; z <= hi.z() + 8; z += 0.5)
        if (o.sdf({x, y, z}) <= 0) zlo = std::min(zlo, z), zhi = std::max(zhi, z);
  lo.z() = zlo, hi.z() = zhi;
  const Vec3 centre = (lo + hi) / 2;
  o.halfExtent = (hi - lo) / 2 + Vec3::Constant(step / 2);
  o.halfExtent.z() = (hi.z() - lo.z()) / 2;
  auto sdf = o.sdf;
  o.sdf = [sdf, centre](const Vec3& p) { return sdf(p + centre); };
}

struct Scene {
  const SimObject& object;
  Eigen::Matrix3d worldToLocal;  // yaw about z
  double tableZ;

  // Nearest hit along a world ray: t, and whether it is the object.
  bool trace(const Vec3& origin, const Vec3& dir, double& t, bool& isObject) const {
    t = 1e18;
    isObject = false;
    if (dir.z() < -1e-9) {
      const double tt = (tableZ - origin.z()) / dir.z();
      if (tt > 0) t = tt;
    }
    const Vec3 o = worldToLocal * origin, d = worldToLocal * dir;
    const Vec3 b = object.halfExtent + Vec3::Constant(2.0);
    double t0 = 0, t1 = 1e18;
    for (int k = 0; k < 3; ++k) {
      if (std::abs(d[k]) < 1e-12) {
        if (std::abs(o[k]) > b[k]) return t < 1e17;
        continue;
      }
      double a = (-b[k] - o[k]) / d[k], c = (b[k] - o[k]) / d[k];
      if (a > c) std::swap(a, c);
      t0 = std::max(t0, a), t1 = std::min(t1, c);
    }
    if (t0 <= t1) {
      double s = t0;
      for (int i = 0; i < 160 && s <= t1 && s < t; ++i) {
        const double dist = object.sdf(o + s * d);
        if (dist < 0.05) {
          t = s, isObject = true;
          break;
        }
        s += std::max(dist, 0.05);
      }
    }
    return t < 1e17;
  }

  Vec3 normalAt(const Vec3& world) const {
    const Vec3 p = worldToLocal * world;
    const double e = 0.5;
    const Vec3 n(object.sdf(p + Vec3(e, 0, 0)) - object.sdf(p - Vec3(e, 0, 0)),
                 object.sdf(p + Vec3(0, e, 0)) - object.sdf(p - Vec3(0, e, 0)),
                 object.sdf(p + Vec3(0, 0, e)) - object.sdf(p - Vec3(0, 0, e)));
    return worldToLocal.transpose() * n.normalized();
  }
};

Eigen::Matrix3d yawMatrix(double yaw) { return Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix(); }

// Distance per ToF zone: the nearest surface over a 6 x 6 sub-grid of rays (4 m when nothing).
DepthGrid tofGrid(const Scene& scene, const Eigen::Matrix3d& R, const Vec3& c) {
  DepthGrid g{};
  const double half = kTofFieldRad / 2, zone = kTofFieldRad / kTofZones;
  for (int j = 0; j < kTofZones; ++j)
    for (int i = 0; i < kTofZones; ++i) {
      double best = 4000;
      for (int sj = 0; sj < 6; ++sj)
        for (int si = 0; si < 6; ++si) {
          const double ay = -half + (j + (sj + 0.5) / 6) * zone, ax = -half + (i + (si + 0.5) / 6) * zone;
          const Vec3 dirCam = Vec3(std::tan(ax), std::tan(ay), 1.0).normalized();
          double t;
          bool obj;
          if (scene.trace(c, R * dirCam, t, obj)) best = std::min(best, t);
        }
      g[j * kTofZones + i] = best;
    }
  return g;
}

}  // namespace

const std::vector<std::string>& objectNames() {
  static const std::vector<std::string> names{"banana", "spam", "showergel", "pitcher", "bowl", "hammer"};
  return names;
}

Result<SimObject> simObject(const std::string& name) {
  static std::map<std::string, SimObject> cache;
  if (std::find(objectNames().begin(), objectNames().end(), name) == objectNames().end()) {
    std::string list;
    for (const auto& n : objectNames()) list += (list.empty() ? "" : ", ") + n;
    return fail("unknown object '" + name + "' (known: " + list + ")");
  }
  static std::mutex lock;
  std::lock_guard<std::mutex> guard(lock);
  auto it = cache.find(name);
  if (it == cache.end()) {
    SimObject o = natural(name);
    recentre(o);
    it = cache.emplace(name, std::move(o)).first;
  }
  return it->second;
}

SimFrame renderFrame(const SimObject& object, double yaw, const Eigen::Matrix3d& R, const Vec3& c,
                     const Intrinsics& k, int width, int height) {
  const Scene scene{object, yawMatrix(yaw).transpose(), -object.halfExtent.z()};
  SimFrame f;
  f.image = cv::Mat(height, width, CV_8UC3);
  f.mask = cv::Mat::zeros(height, width, CV_8UC1);
  const Vec3 light = Vec3(0.3, -0.4, 1.0).normalized();
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      const Vec3 dir = (R * Vec3((u + 0.5 - k.cx) / k.fx, (v + 0.5 - k.cy) / k.fy, 1.0)).normalized();
      double t;
      bool obj;
      Vec3 bgr(150, 150, 150);
      if (scene.trace(c, dir, t, obj)) {
        const Vec3 hit = c + t * dir;
        if (obj) {
          f.mask.at<std::uint8_t>(v, u) = 255;
          const double lambert = 0.35 + 0.65 * std::max(0.0, scene.normalAt(hit).dot(light));
          bgr = object.colourBgr * lambert;
        } else {
          // A wooden table with a faint checker so the image has texture.
          const bool check = (int(std::floor(hit.x() / 40)) + int(std::floor(hit.y() / 40))) & 1;
          bgr = check ? Vec3(90, 120, 150) : Vec3(80, 110, 140);
        }
      }
      f.image.at<cv::Vec3b>(v, u) = cv::Vec3b(cv::saturate_cast<uchar>(bgr[0]), cv::saturate_cast<uchar>(bgr[1]),
                                              cv::saturate_cast<uchar>(bgr[2]));
    }
  f.depth = tofGrid(scene, R, c);
  return f;
}

Result<Recording> simulate(const SimParams& sp, const std::string& name) {
  HANDEYE_TRY(object, simObject(sp.object));
  if (sp.views < 1 || sp.views > 5)
    return fail("--views must be between 1 and 5 (got " + std::to_string(sp.views) + ")");
  if (sp.width < 32 || sp.height < 24 || sp.width > 4096 || sp.height > 4096)
    return fail("image size " + std::to_string(sp.width) + "x" + std::to_string(sp.height) +
                " is outside 32x24 .. 4096x4096");
  std::mt19937_64 rng(sp.seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);

  Recording rec;
  rec.name = name;
  rec.object = sp.object;
  const double yaw = uni(rng) * 2 * kPi;
  const Scene scene{*object, yawMatrix(yaw).transpose(), -object->halfExtent.z()};
  Intrinsics k;
  k.fx = k.fy = sp.width / 2.0 / std::tan(deg(sp.hfovDeg) / 2);
  k.cx = sp.width / 2.0, k.cy = sp.height / 2.0;
  const double vHalf = std::atan(k.cy / k.fy);
  const double radius = object->halfExtent.norm();
  const double fit = radius / (0.8 * std::tan(vHalf));  // the object stays inside the image

  auto lookAt = [&](const Vec3& from, const Vec3& to, double roll) {
    const Vec3 z = (to - from).normalized();
    Vec3 x = z.cross(Vec3::UnitZ());
    if (x.norm() < 1e-6) x = Vec3::UnitX();
    x.normalize();
    const Vec3 y = z.cross(x);
    Eigen::Matrix3d R;
    R.col(0) = x, R.col(1) = y, R.col(2) = z;
    return Eigen::Matrix3d(R * Eigen::AngleAxisd(roll, Vec3::UnitZ()).toRotationMatrix());
  };
  auto imuNoise = [&](const Eigen::Matrix3d& R) {
    const Vec3 w(gauss(rng), gauss(rng), gauss(rng));
    const Vec3 rv = w * deg(sp.imuSigmaDeg);
    const Eigen::Matrix3d noise =
        rv.norm() > 0 ? Eigen::AngleAxisd(rv.norm(), rv.normalized()).toRotationMatrix() : Eigen::Matrix3d::Identity();
    return Eigen::Quaterniond(R * noise).normalized();
  };
  auto tofNoise = [&](DepthGrid& g) {
    for (double& d : g) d = std::max(1.0, d + gauss(rng) * std::max(sp.tofSigmaMm, sp.tofSigmaRel * d));
  };

  double azimuth = uni(rng) * 2 * kPi;
  const double turn = uni(rng) < 0.5 ? 1.0 : -1.0;
  Eigen::Matrix3d lastR = Eigen::Matrix3d::Identity();
  Vec3 lastC = Vec3::Zero(), lastTarget = Vec3::Zero();
  Eigen::Quaterniond lastMeasured = Eigen::Quaterniond::Identity();
  for (int view = 1; view <= sp.views; ++view) {
    Eigen::Matrix3d R;
    Vec3 c, target;
    Eigen::Quaterniond measured;
    // A view is recorded when the IMU says the hand turned by more than pi/8 since the last one
    // (Sec. V.B's rule, applied on the measured orientation like the hand's recorder does).
    for (int attempt = 0; attempt < 50; ++attempt) {
      const double elevation = deg(35 + 35 * uni(rng));
      const double a = view == 1 ? azimuth : azimuth + turn * deg(30 + 25 * uni(rng));
      const double along = sp.views == 1 ? 0.0 : double(view - 1) / (sp.views - 1);
      const double dist = std::max(420.0 - 160.0 * along, fit) * (0.95 + 0.1 * uni(rng));
      target = Vec3(gauss(rng), gauss(rng), gauss(rng)) * 8.0;
      c = target + dist * Vec3(std::cos(elevation) * std::cos(a), std::cos(elevation) * std::sin(a),
                               std::sin(elevation));
      R = lookAt(c, target, deg(15) * gauss(rng));
      measured = imuNoise(R);
      if (view == 1 || rotationAngle(measured, lastMeasured) > kPi / 8) {
        azimuth = a;
        break;
      }
    }
    SimFrame f = renderFrame(*object, yaw, R, c, k, sp.width, sp.height);
    RecordedView v;
    v.index = view;
    v.intrinsics = k;
    v.gtMask = f.mask.clone();
    // Segmentation errors: move the boundary by a smooth random field.
    {
      cv::Mat inside, outside;
      cv::distanceTransform(f.mask, inside, cv::DIST_L2, 3);
      cv::distanceTransform(255 - f.mask, outside, cv::DIST_L2, 3);
      cv::Mat coarse(std::max(2, sp.height / 12), std::max(2, sp.width / 12), CV_32F);
      for (int y = 0; y < coarse.rows; ++y)
        for (int x = 0; x < coarse.cols; ++x) coarse.at<float>(y, x) = float(gauss(rng));
      cv::Mat field;
      cv::resize(coarse, field, f.mask.size(), 0, 0, cv::INTER_CUBIC);
      const double sigma = sp.maskJitterPx * sp.width / 320.0;
      v.mask = cv::Mat::zeros(f.mask.size(), CV_8UC1);
      for (int y = 0; y < f.mask.rows; ++y)
        for (int x = 0; x < f.mask.cols; ++x) {
          const double signedDist = f.mask.at<std::uint8_t>(y, x) ? inside.at<float>(y, x) : -outside.at<float>(y, x);
          if (signedDist + sigma * field.at<float>(y, x) > 0.5) v.mask.at<std::uint8_t>(y, x) = 255;
        }
    }
    v.image = f.image;
    cv::Mat noise(v.image.size(), CV_16SC3);
    cv::randn(noise, 0, 3);
    cv::Mat img16;
    v.image.convertTo(img16, CV_16SC3);
    img16 += noise;
    img16.convertTo(v.image, CV_8UC3);
    v.depth = f.depth;
    tofNoise(v.depth);
    v.orientation = measured;
    rec.views.push_back(std::move(v));
    lastR = R, lastC = c, lastTarget = target, lastMeasured = measured;
  }

  // The rest of the approach: straight at the object from the last view to 20 mm.
  {
    const double start = (lastTarget - lastC).norm();
    const Vec3 dir = (lastTarget - lastC).normalized();
    for (int i = 0; i < sp.approachFrames; ++i) {
      const double frac = sp.approachFrames == 1 ? 1.0 : double(i) / (sp.approachFrames - 1);
      double front = 0;
      bool obj;
      const Vec3 c0 = lastC;
      scene.trace(c0, dir, front, obj);  // distance from the last view to the surface ahead
      const double travel = std::max(0.0, front - 20.0) * frac;
      const Vec3 c = lastC + travel * dir;
      double t = 0;
      scene.trace(c, dir, t, obj);
      const double reading = std::max(1.0, t + gauss(rng) * std::max(sp.tofSigmaMm, sp.tofSigmaRel * t));
      rec.approach.push_back({i + 1, imuNoise(lastR), reading});
      (void)start;
    }
  }

  // Ground truth: surface points by projecting random points onto the zero set.
  {
    const SimObject& o = *object;
    const Eigen::Matrix3d localToWorld = yawMatrix(yaw);
    const Vec3 b = o.halfExtent;
    int guard = 0;
    while (int(rec.groundTruth.size()) < sp.groundTruthPoints && guard++ < sp.groundTruthPoints * 50) {
      Vec3 p(b.x() * (2 * uni(rng) - 1), b.y() * (2 * uni(rng) - 1), b.z() * (2 * uni(rng) - 1));
      for (int it = 0; it < 6; ++it) {
        const double d = o.sdf(p);
        const double e = 0.25;
        const Vec3 g(o.sdf(p + Vec3(e, 0, 0)) - o.sdf(p - Vec3(e, 0, 0)), o.sdf(p + Vec3(0, e, 0)) - o.sdf(p - Vec3(0, e, 0)),
                     o.sdf(p + Vec3(0, 0, e)) - o.sdf(p - Vec3(0, 0, e)));
        if (g.norm() < 1e-9) break;
        p -= d * g.normalized();
      }
      if (std::abs(o.sdf(p)) < 0.2) rec.groundTruth.push_back(localToWorld * p);
    }
  }
  using numbers::fixed;
  rec.metaJson = "{\"source\":\"simulated\",\"object\":\"" + sp.object + "\",\"dimensions\":\"" +
                 object->dimensions + "\",\"seed\":" + std::to_string(sp.seed) +
                 ",\"views\":" + std::to_string(sp.views) + ",\"size\":\"" + std::to_string(sp.width) + "x" +
                 std::to_string(sp.height) + "\",\"hfov_deg\":" + fixed(sp.hfovDeg, 1) +
                 ",\"yaw_rad\":" + fixed(yaw, 4) + ",\"noise\":{\"tof_sigma_mm\":" + fixed(sp.tofSigmaMm, 2) +
                 ",\"tof_sigma_rel\":" + fixed(sp.tofSigmaRel, 3) + ",\"imu_sigma_deg\":" +
                 fixed(sp.imuSigmaDeg, 2) + ",\"mask_jitter_px\":" + fixed(sp.maskJitterPx, 2) + "}}";
  return rec;
}

}  // namespace handeye::mesh
