#include <handeye/demo/demo.h>
#include <handeye/mesh/simulator.h>
#include <handeye/meshrecords/records.h>
#include <handeye/localize/datasetstore.h>

#include "render.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <system_error>

namespace handeye::demo {

using detail::Layer;
using detail::Material;
using detail::Rng;

namespace {

constexpr float kPi = 3.14159265f;
// Scenes are drawn at twice the output size and area-averaged down: anti-aliased edges.
constexpr int kSuper = 2;

std::string indexedName(const char* prefix, int i) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%s_%02d", prefix, i);
  return buf;
}

cv::Vec3f randomColour(Rng& rng, double minV, double maxV) {
  // A saturated colour from a random hue, as painted toys / boxes in a lab.
  const double h = rng.uniform(0, 6);
  const double v = rng.uniform(minV, maxV);
  const double s = rng.uniform(0.45, 0.9);
  const int i = static_cast<int>(h);
  const double f = h - i;
  const double p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  double r = v, g = t, b = p;
  switch (i % 6) {
    case 0: r = v; g = t; b = p; break;
    case 1: r = q; g = v; b = p; break;
    case 2: r = p; g = v; b = t; break;
    case 3: r = p; g = q; b = v; break;
    case 4: r = t; g = p; b = v; break;
    default: r = v; g = p; b = q; break;
  }
  return cv::Vec3f(static_cast<float>(b), static_cast<float>(g), static_cast<float>(r));
}

cv::Vec3f grey(double v) {
  const float f = static_cast<float>(v);
  return cv::Vec3f(f, f, f);
}

cv::Point2f polar(cv::Point2f from, float angle, float length) {
  return from + cv::Point2f(std::cos(angle), std::sin(angle)) * length;
}

// Floor / wall background of a room; `horizon` is the wall-floor line in canvas rows.
cv::Mat roomBackground(Rng& rng, cv::Size size, bool woodFloor, cv::Vec3f wall, cv::Vec3f floor) {
  cv::Mat canvas = detail::wallTexture(rng, size, wall);
  const cv::Mat ground = woodFloor ? detail::woodTexture(rng, size)
                                   : detail::carpetTexture(rng, size, floor);
  const int horizon = static_cast<int>(size.height * rng.uniform(0.25, 0.55));
  const float slope = static_cast<float>(rng.uniform(-0.12, 0.12));
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) {
      const float line = horizon + slope * (x - size.width / 2.f);
      const float t = std::clamp(y - line + 0.5f, 0.f, 1.f);
      cv::Vec3f& p = canvas.at<cv::Vec3f>(y, x);
      p = p * (1.f - t) + ground.at<cv::Vec3f>(y, x) * t;
    }
  }
  return canvas;
}

// ---- Nao -------------------------------------------------------------------------------------

void naoClutter(Rng& rng, cv::Mat& canvas, Layer& scratch) {
  const cv::Size size = canvas.size();
  const float s = kSuper;
  const int objects = rng.uniformInt(6, 11);
  for (int i = 0; i < objects; ++i) {
    Layer& layer = scratch;
    Material m;
    m.color = randomColour(rng, 0.3, 0.85);
    m.ambient = 0.4f;
    m.specular = static_cast<float>(rng.uniform(0.0, 0.3));
    const cv::Point2f c(static_cast<float>(rng.uniform(0, size.width)),
                        static_cast<float>(rng.uniform(0, size.height)));
    switch (rng.uniformInt(0, 3)) {
      case 0:  // ball
        detail::ellipse(layer, c, s * static_cast<float>(rng.uniform(8, 22)),
                        s * static_cast<float>(rng.uniform(8, 22)),
                        static_cast<float>(rng.uniform(0, kPi)), m);
        break;
      case 1: {  // box
        const float w = s * static_cast<float>(rng.uniform(18, 60));
        const float h = s * static_cast<float>(rng.uniform(14, 45));
        detail::box(layer, {c.x - w / 2, c.y - h / 2, w, h}, s * 2, m, 0.15f);
        break;
      }
      case 2:  // pen / stick
        detail::capsule(layer, c, polar(c, static_cast<float>(rng.uniform(0, 2 * kPi)),
                                        s * static_cast<float>(rng.uniform(25, 70))),
                        s * static_cast<float>(rng.uniform(2, 6)), m);
        break;
      default: {  // toy block with a stripe
        const float w = s * static_cast<float>(rng.uniform(16, 30));
        detail::box(layer, {c.x - w / 2, c.y - w / 2, w, w}, s * 3, m, 0.2f);
        Material stripe = m;
        stripe.color = randomColour(rng, 0.3, 0.9);
        detail::box(layer, {c.x - w / 2, c.y - w / 8, w, w / 4}, s, stripe);
        break;
      }
    }
    detail::composite(canvas, layer);
  }
  // White-ish distractors smaller than the hand: paper scraps, a cup, a ping-pong ball.
  const int whites = rng.uniformInt(2, 4);
  for (int i = 0; i < whites; ++i) {
    Layer& layer = scratch;
    Material m;
    m.color = grey(rng.uniform(0.78, 0.95));
    m.color[0] *= static_cast<float>(rng.uniform(0.95, 1.05));
    m.ambient = 0.6f;
    m.specular = 0.15f;
    const cv::Point2f c(static_cast<float>(rng.uniform(0, size.width)),
                        static_cast<float>(rng.uniform(0, size.height)));
    if (rng.chance(0.5)) {
      const float r = s * static_cast<float>(rng.uniform(5, 11));
      detail::ellipse(layer, c, r, r * static_cast<float>(rng.uniform(0.8, 1.0)), 0.f, m);
    } else {
      const float w = s * static_cast<float>(rng.uniform(10, 24));
      const float h = s * static_cast<float>(rng.uniform(6, 16));
      detail::box(layer, {c.x - w / 2, c.y - h / 2, w, h}, s, m, 0.1f);
    }
    detail::composite(canvas, layer);
  }
}

DemoImage naoImage(Rng& rng, cv::Size out, int index) {
  const cv::Size size(out.width * kSuper, out.height * kSuper);
  Layer scratch(size);  // one layer reused for every shape (composite clears it)
  const float s = kSuper;
  const float unit = out.width / 320.f;  // geometry is designed for 320x240
  const bool wood = rng.chance(0.5);
  cv::Mat canvas = roomBackground(rng, size, wood, grey(rng.uniform(0.55, 0.8)),
                                  randomColour(rng, 0.3, 0.55));
  naoClutter(rng, canvas, scratch);

  // The hand enters from one side: forearm (grey, not part of the class), white palm edge,
  // three white fingers fanning out with slightly different lengths and angles.
  const float heading = static_cast<float>(rng.uniform(-kPi, kPi));
  const cv::Point2f centre(static_cast<float>(size.width * rng.uniform(0.3, 0.7)),
                           static_cast<float>(size.height * rng.uniform(0.3, 0.7)));
  const float palmHalfWidth = s * unit * static_cast<float>(rng.uniform(14, 19));
  const float palmLength = s * unit * static_cast<float>(rng.uniform(14, 22));
  const cv::Point2f back = polar(centre, heading + kPi, palmLength);
  const cv::Point2f elbow = polar(back, heading + kPi + static_cast<float>(rng.uniform(-0.3, 0.3)),
                                  s * unit * 160.f);
  cv::Mat handCoverage(size, CV_32FC1, cv::Scalar(0));

  Layer& arm = scratch;
  Material armMat;
  armMat.color = grey(rng.uniform(0.5, 0.62));
  armMat.specular = 0.2f;
  detail::capsule(arm, elbow, back, palmHalfWidth * 0.85f, armMat);
  detail::composite(canvas, arm);

  Material white;
  const float w = static_cast<float>(rng.uniform(0.9, 0.97));
  white.color = cv::Vec3f(w, w, w * 0.99f);
  white.ambient = 0.72f;
  white.specular = 0.12f;
  white.shininess = 12.f;
  Layer& palm = scratch;
  // The palm: a rounded slab, drawn as a wide capsule across the heading.
  const cv::Point2f side(-std::sin(heading), std::cos(heading));
  const float edgeRadius = palmLength * 0.55f;
  const cv::Point2f mid = polar(back, heading, palmLength * 0.5f);
  detail::capsule(palm, mid - side * (palmHalfWidth - edgeRadius),
                  mid + side * (palmHalfWidth - edgeRadius), edgeRadius, white);
  detail::composite(canvas, palm, &handCoverage);

  Layer& fingers = scratch;
  const float spread = static_cast<float>(rng.uniform(0.12, 0.3));
  const float fingerRadius = s * unit * static_cast<float>(rng.uniform(4.5, 6.0));
  for (int f = 0; f < 3; ++f) {
    const float offset = (f - 1) * palmHalfWidth * 0.62f;
    const cv::Point2f root = polar(mid, heading, palmLength * 0.35f) + side * offset;
    const float angle = heading + (f - 1) * spread + static_cast<float>(rng.normal(0, 0.06));
    const float length = s * unit * static_cast<float>(rng.uniform(22, 34) + (f == 1 ? 4 : 0));
    // Two phalanges with a slight bend, joined smoothly.
    const float bend = static_cast<float>(rng.uniform(-0.25, 0.25));
    const cv::Point2f knuckle = polar(root, angle, length * 0.55f);
    const cv::Point2f tip = polar(knuckle, angle + bend, length * 0.45f);
    detail::capsule(fingers, root, knuckle, fingerRadius, white);
    detail::capsule(fingers, knuckle, tip, fingerRadius * 0.95f, white);
  }
  detail::composite(canvas, fingers, &handCoverage);

  DemoImage d;
  d.name = indexedName("nao", index);
  d.image = detail::develop(rng, canvas, out);
  d.mask = detail::maskFromCoverage(handCoverage, out);
  return d;
}

// ---- iCub ------------------------------------------------------------------------------------

void icubDistractors(Rng& rng, cv::Mat& canvas, float unit, Layer& scratch) {
  const cv::Size size = canvas.size();
  const float s = kSuper * unit;
  // Computer cases: large dark boxes with a few lighter details (drive bay, buttons, LEDs).
  const int cases = rng.uniformInt(1, 2);
  for (int i = 0; i < cases; ++i) {
    Layer& layer = scratch;
    Material m;
    m.color = grey(rng.uniform(0.06, 0.16));
    m.color[0] *= 1.08f;
    m.ambient = 0.8f;
    const float w = s * static_cast<float>(rng.uniform(55, 95));
    const float h = s * static_cast<float>(rng.uniform(90, 150));
    const float x = static_cast<float>(rng.uniform(-w * 0.3, size.width - w * 0.7));
    const float y = static_cast<float>(rng.uniform(size.height * 0.1, size.height - h * 0.6));
    detail::box(layer, {x, y, w, h}, s * 2.f, m, 0.12f);
    Material detailMat;
    detailMat.color = grey(rng.uniform(0.35, 0.55));
    detailMat.ambient = 0.9f;
    const float bayY = y + h * 0.12f;
    detail::box(layer, {x + w * 0.12f, bayY, w * 0.76f, s * 2.5f}, s * 0.5f, detailMat);
    detail::box(layer, {x + w * 0.12f, bayY + s * 7.f, w * 0.76f, s * 1.5f}, s * 0.5f, detailMat);
    Material led;
    led.color = rng.chance(0.5) ? cv::Vec3f(0.3f, 0.95f, 0.35f) : cv::Vec3f(0.95f, 0.6f, 0.2f);
    led.ambient = 1.f;
    detail::ellipse(layer, {x + w * 0.8f, y + h * 0.4f}, s * 1.6f, s * 1.6f, 0.f, led);
    detail::ellipse(layer, {x + w * 0.5f, y + h * 0.4f}, s * 4.f, s * 4.f, 0.f, detailMat);
    detail::composite(canvas, layer);
  }
  // Chair legs: long dark metal bars 14-25 px wide, vertical or slanted, with a dim sheen.
  const int legs = rng.uniformInt(2, 4);
  for (int i = 0; i < legs; ++i) {
    Layer& layer = scratch;
    Material m;
    m.color = grey(rng.uniform(0.05, 0.14));
    m.ambient = 0.75f;
    m.specular = 0.05f;
    m.shininess = 8.f;
    const float width = s * static_cast<float>(rng.uniform(14, 25));
    const float x = static_cast<float>(rng.uniform(0, size.width));
    const float tilt = rng.chance(0.5) ? 0.f : static_cast<float>(rng.uniform(-0.5, 0.5));
    const float top = static_cast<float>(rng.uniform(-size.height * 0.2, size.height * 0.4));
    const cv::Point2f a(x, top);
    const cv::Point2f b(x + std::tan(tilt) * size.height, size.height * 1.2f);
    detail::capsule(layer, a, b, width / 2, m);
    detail::composite(canvas, layer);
  }
  // A dark cable curling over the floor (a quadratic Bezier as a chain of thin capsules).
  if (rng.chance(0.8)) {
    Layer& layer = scratch;
    Material m;
    m.color = grey(rng.uniform(0.04, 0.1));
    m.ambient = 0.7f;
    m.specular = 0.1f;
    const cv::Point2f p0(0.f, static_cast<float>(rng.uniform(size.height * 0.5, size.height)));
    const cv::Point2f p1(static_cast<float>(rng.uniform(0, size.width)),
                         static_cast<float>(rng.uniform(0, size.height)));
    const cv::Point2f p2(static_cast<float>(size.width),
                         static_cast<float>(rng.uniform(size.height * 0.4, size.height)));
    const float r = s * static_cast<float>(rng.uniform(0.9, 1.4));
    cv::Point2f prev = p0;
    for (int k = 1; k <= 40; ++k) {
      const float t = k / 40.f;
      const cv::Point2f p = (1 - t) * (1 - t) * p0 + 2 * (1 - t) * t * p1 + t * t * p2;
      detail::capsule(layer, prev, p, r, m);
      prev = p;
    }
    detail::composite(canvas, layer);
  }
}

struct IcubFinger {
  cv::Point2f root, knuckle, tip, capCentre;
  float radius = 0, tipAngle = 0, capLength = 0;  ///< capLength: the cap's semi-major axis
};

struct IcubHand {
  cv::Point2f back, front;
  float heading = 0, palmHalf = 0;
  std::vector<IcubFinger> fingers;
};

IcubHand randomIcubHand(Rng& rng, cv::Size size, float s) {
  IcubHand h;
  h.heading = static_cast<float>(-kPi / 2 + rng.uniform(-1.1, 1.1));
  const cv::Point2f centre(static_cast<float>(size.width * rng.uniform(0.25, 0.75)),
                           static_cast<float>(size.height * rng.uniform(0.3, 0.7)));
  const cv::Point2f side(-std::sin(h.heading), std::cos(h.heading));
  h.palmHalf = s * static_cast<float>(rng.uniform(15, 19));
  const float palmLength = s * static_cast<float>(rng.uniform(22, 28));
  h.back = polar(centre, h.heading + kPi, palmLength * 0.5f);
  h.front = polar(h.back, h.heading, palmLength);
  struct Ray { cv::Point2f root; float angle; float length; };
  std::vector<Ray> rays;
  const int fingers = rng.uniformInt(3, 4);
  for (int f = 0; f < fingers; ++f) {
    const float t = f / (fingers - 1.f) - 0.5f;
    rays.push_back({h.front + side * (t * h.palmHalf * 1.5f),
                    h.heading + t * static_cast<float>(rng.uniform(0.2, 0.6)) +
                        static_cast<float>(rng.normal(0, 0.08)),
                    s * static_cast<float>(rng.uniform(14, 30))});  // some fingers curled
  }
  // The thumb leaves the palm's side at a wide angle.
  const float thumbSide = rng.chance(0.5) ? 1.f : -1.f;
  rays.push_back({polar(h.back, h.heading, palmLength * 0.45f) +
                      side * (thumbSide * h.palmHalf * 0.8f),
                  h.heading + thumbSide * static_cast<float>(rng.uniform(0.8, 1.3)),
                  s * static_cast<float>(rng.uniform(14, 24))});
  for (const Ray& r : rays) {
    IcubFinger f;
    f.radius = s * static_cast<float>(rng.uniform(3.6, 4.4));
    f.root = r.root;
    f.knuckle = polar(r.root, r.angle, r.length * 0.5f);
    f.tipAngle = r.angle + static_cast<float>(rng.uniform(-0.35, 0.35));
    f.tip = polar(f.knuckle, f.tipAngle, r.length * 0.5f);
    f.capLength = s * static_cast<float>(rng.uniform(5.0, 8.0));
    f.capCentre = polar(f.tip, f.tipAngle, f.radius * 0.95f + 0.5f * s - f.capLength);
    h.fingers.push_back(f);
  }
  return h;
}

// How many dark background pixels (distractors) lie near the fingers of a pose; a fingertip
// leaving the image counts as the worst pose.
int darkNearFingers(const IcubHand& h, const cv::Mat& grey, float s) {
  cv::Mat zone(grey.size(), CV_8UC1, cv::Scalar(0));
  const int reach = static_cast<int>(std::lround(2 * 9 * s));
  for (const IcubFinger& f : h.fingers) {
    if (!cv::Rect2f(0, 0, static_cast<float>(grey.cols), static_cast<float>(grey.rows))
             .contains(f.capCentre)) {
      return static_cast<int>(grey.total());
    }
    cv::line(zone, f.root, f.knuckle, 255, reach);
    cv::line(zone, f.knuckle, f.tip, 255, reach);
    cv::circle(zone, f.capCentre, reach / 2 + static_cast<int>(f.capLength), 255, cv::FILLED);
  }
  cv::Mat dark;
  cv::compare(grey, 0.3, dark, cv::CMP_LT);
  cv::bitwise_and(dark, zone, dark);
  return cv::countNonZero(dark);
}

IcubHand placeIcubHand(Rng& rng, const cv::Mat& grey, float s) {
  IcubHand best;
  int bestDark = -1;
  for (int attempt = 0; attempt < 60; ++attempt) {
    IcubHand h = randomIcubHand(rng, grey.size(), s);
    const int dark = darkNearFingers(h, grey, s);
    if (bestDark < 0 || dark < bestDark) {
      bestDark = dark;
      best = std::move(h);
    }
    if (bestDark == 0) break;  // no distractor near a finger
  }
  return best;
}

// The iCub camera sees the hand from about 1.5 times closer than the geometry above is drawn
// for: fingertip caps 15-24 px long and about 12 px wide at 320x240, as in close-up in-hand views.
constexpr float kIcubHandScale = 1.5f;

DemoImage icubImage(Rng& rng, cv::Size out, int index) {
  const cv::Size size(out.width * kSuper, out.height * kSuper);
  Layer scratch(size);  // one layer reused for every shape (composite clears it)
  const float unit = out.width / 320.f;
  const float s = kSuper * unit;
  cv::Mat canvas = roomBackground(rng, size, rng.chance(0.3), grey(rng.uniform(0.62, 0.85)),
                                  grey(rng.uniform(0.38, 0.55)));
  icubDistractors(rng, canvas, unit, scratch);

  // The hand reaches in from below or a side: light metallic forearm and palm, capsule
  // fingers, each ending in a dark rubber fingertip cap (the class). Poses are drawn until the
  // fingers are seen against the (light) room rather than against a dark distractor, as when
  // a researcher frames the hand: a cap touching a chair leg would be one dark blob.
  cv::Mat greyCanvas;
  cv::cvtColor(canvas, greyCanvas, cv::COLOR_BGR2GRAY);
  const IcubHand hand = placeIcubHand(rng, greyCanvas, s * kIcubHandScale);
  const cv::Point2f& back = hand.back;
  const float heading = hand.heading;

  Material metal;
  const float g = static_cast<float>(rng.uniform(0.62, 0.78));
  metal.color = cv::Vec3f(g * 1.03f, g, g * 0.97f);
  metal.ambient = 0.5f;
  metal.specular = 0.45f;
  metal.shininess = 30.f;

  Layer& arm = scratch;
  detail::capsule(arm, polar(back, heading + kPi, s * 200.f), back, hand.palmHalf * 0.8f, metal);
  detail::composite(canvas, arm);
  Layer& palm = scratch;
  detail::capsule(palm, back, hand.front, hand.palmHalf, metal);
  detail::composite(canvas, palm);

  cv::Mat capCoverage(size, CV_32FC1, cv::Scalar(0));
  for (const IcubFinger& fi : hand.fingers) {
    Layer& finger = scratch;
    detail::capsule(finger, fi.root, fi.knuckle, fi.radius, metal);
    detail::capsule(finger, fi.knuckle, fi.tip, fi.radius * 0.95f, metal);
    detail::composite(canvas, finger, nullptr, {&capCoverage});

    // Fingertip cap: near-black rubber ellipse 10-16 px long over the finger's end.
    Layer& cap = scratch;
    Material rubber;
    rubber.color = grey(rng.uniform(0.05, 0.11));
    rubber.ambient = 0.7f;
    rubber.specular = 0.22f;
    rubber.shininess = 25.f;
    detail::ellipse(cap, fi.capCentre, fi.capLength, fi.radius * 0.98f, fi.tipAngle, rubber);
    detail::composite(canvas, cap, &capCoverage);
  }

  DemoImage d;
  d.name = indexedName("icub", index);
  d.image = detail::develop(rng, canvas, out);
  d.mask = detail::maskFromCoverage(capCoverage, out);
  return d;
}

}  // namespace

std::vector<DemoImage> naoHandTask(std::uint64_t seed, cv::Size size) {
  Rng rng(seed * 0x9E3779B97F4A7C15ull + 0x6e616f);
  std::vector<DemoImage> out;
  for (int i = 1; i <= 8; ++i) {
    DemoImage d = naoImage(rng, size, i);
    d.role = i == 8 ? project::Role::Validation : project::Role::Train;
    out.push_back(std::move(d));
  }
  return out;
}

std::vector<DemoImage> icubFingertipTask(std::uint64_t seed, cv::Size size) {
  Rng rng(seed * 0x9E3779B97F4A7C15ull + 0x69637562);
  std::vector<DemoImage> out;
  for (int i = 1; i <= 14; ++i) {
    DemoImage d = icubImage(rng, size, i);
    d.role = i > 10 ? project::Role::Validation : project::Role::Train;
    out.push_back(std::move(d));
  }
  return out;
}

Result<void> createDemoProject(const std::filesystem::path& out, std::uint64_t seed) {
  std::error_code ec;
  if (std::filesystem::exists(out, ec)) {
    return fail("demo project '" + out.string() + "' already exists");
  }
  HANDEYE_TRY(created, project::Project::create(out));
  project::Project& p = *created.value();
  struct Task {
    const char* className;
    const char* color;
    std::vector<DemoImage> images;
  };
  // The two tasks get neighbouring seeds so that the defaults (1, 2) are what seed 1 makes.
  Task tasks[] = {{"nao-hand", "#00c8ff", naoHandTask(seed)},
                  {"icub-fingertips", "#ff5000", icubFingertipTask(seed + 1)}};
  for (Task& t : tasks) {
    HANDEYE_TRY(cls, p.addClass(t.className, t.color));
    for (const DemoImage& d : t.images) {
      auto saved = p.transaction([&]() -> Result<void> {
        HANDEYE_TRY(id, p.addImage(d.name, d.image, d.role));
        HANDEYE_TRY(mask, p.saveMask(id.value(), cls.value(), d.mask, "demo ground truth"));
        return success();
      });
      if (!saved) {
        return fail("demo project '" + out.string() + "': cannot save '" + d.name +
                    "': " + saved.message());
      }
    }
  }
  // The localization task: the simulator's table dataset (section 5.1 of paper 002), 0.5 s.
  auto loc = localize::simulateDataset(p, "table", seed, "table");
  if (!loc) return fail("demo project '" + out.string() + "': cannot store the localization dataset: " + loc.message());
  // The mesh plugin's part: one simulated two-view grasp approach of each of the paper's six
  // objects (the paper's usual two views), named <object>-demo.
  for (std::size_t i = 0; i < mesh::objectNames().size(); ++i) {
    mesh::SimParams sp;
    sp.object = mesh::objectNames()[i];
    sp.views = 2;
    sp.seed = seed * 1000 + i;
    HANDEYE_TRY(rec, mesh::simulate(sp, sp.object + "-demo"));
    if (auto stored = meshrecords::storeRecording(p, *rec, "simulated"); !stored)
      return fail("demo project '" + out.string() + "': cannot save recording '" + rec->name + "': " +
                  stored.message());
  }
  return success();
}

}  // namespace handeye::demo
