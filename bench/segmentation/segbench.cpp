// The segmentation benchmark's tool (run by bench/segmentation/run.sh):
//   handeye_segbench generate PHOTO_DIR OUT_DIR   writes the tasks (images and exact masks)
//   handeye_segbench baseline TASK_DIR [GAIN...]  random forest on a filter bank: train/test MCC,
//                                                 then both with handeye's object filter; with
//                                                 gains, trained on brightness-augmented copies too
//   handeye_segbench score TRUTH_DIR PRED_DIR     pooled MCC of predicted masks against the truth
//   handeye_segbench errors TRUTH_DIR PRED_DIR    the same, object by object: missed and false
//                                                 objects and the MCC without them
// Tasks are photographs (scikit-image's data images, shipped by Debian's python3-skimage) with
// robot-hand-like parts composited into them; masks are exact (alpha >= 0.5 of the part layer,
// rendered at 4x and box-filtered, the same alpha that blends the part into the photo). Every
// draw comes from a seeded mt19937 through the helpers below, so the tasks are the same on
// every run and machine. OpenCV core / imgproc / imgcodecs / ml, and handeye's object filter.
#include <handeye/cgp/objects.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/ml.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <optional>
#include <random>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

// A whole command-line argument as an integer in [lo, hi], or nothing.
std::optional<long> integerIn(const char* text, long lo, long hi) {
  char* end = nullptr;
  const long v = std::strtol(text, &end, 10);
  if (end == text || *end != '\0' || v < lo || v > hi) return std::nullopt;
  return v;
}

// A whole command-line argument as a finite number, or nothing.
std::optional<double> numberOf(const char* text) {
  char* end = nullptr;
  const double v = std::strtod(text, &end);
  if (end == text || *end != '\0' || !std::isfinite(v)) return std::nullopt;
  return v;
}

constexpr int kWidth = 320, kHeight = 240;
constexpr int kSuper = 4;  // parts are drawn at 4x and box-filtered: anti-aliased, exact alpha
constexpr int kTrain = 8, kValidation = 4, kTest = 12;

// Photographs of python3-skimage 0.19 (skimage/data); grey ones are used as grey BGR.
const std::vector<std::string> kPhotos = {
    "astronaut.png", "brick.png",  "camera.png",          "chelsea.png",         "coffee.png",
    "coins.png",     "grass.png",  "gravel.png",          "rocket.jpg",          "motorcycle_left.png",
    "ihc.png",       "retina.jpg", "motorcycle_right.png", "hubble_deep_field.jpg", "moon.png"};

// Portable draws (std distributions differ between standard libraries).
struct Rand {
  std::mt19937 engine;
  explicit Rand(std::uint32_t seed) : engine(seed) {}
  double u01() { return static_cast<double>(engine()) / 4294967296.0; }
  double uni(double lo, double hi) { return lo + (hi - lo) * u01(); }
  int inti(int lo, int hi) { return lo + static_cast<int>(u01() * (hi - lo + 1)); }
  double normal() {  // Box-Muller
    const double a = std::max(u01(), 1e-12), b = u01();
    return std::sqrt(-2.0 * std::log(a)) * std::cos(6.283185307179586 * b);
  }
};

cv::Point sp(double x, double y) {
  return {static_cast<int>(std::lround(x * kSuper)), static_cast<int>(std::lround(y * kSuper))};
}

// A part: its coverage drawn at 4x (255 inside) and its colour.
struct Part {
  cv::Mat canvas;  // CV_8UC1, kSuper * size
  cv::Vec3d colour;  // BGR
  double shade = 0.15;  // relative brightness change across the part
  bool target = false;
};

Part newPart(const cv::Vec3d& colour, bool target) {
  Part p;
  p.canvas = cv::Mat::zeros(kHeight * kSuper, kWidth * kSuper, CV_8UC1);
  p.colour = colour;
  p.target = target;
  return p;
}

void capsule(Part& p, double x0, double y0, double x1, double y1, double width) {
  cv::line(p.canvas, sp(x0, y0), sp(x1, y1), 255, std::max(1, static_cast<int>(width * kSuper)),
           cv::LINE_8);
}
void ellipse(Part& p, double x, double y, double ax, double ay, double angleDeg) {
  cv::ellipse(p.canvas, sp(x, y), cv::Size(static_cast<int>(ax * kSuper), static_cast<int>(ay * kSuper)),
              angleDeg, 0, 360, 255, cv::FILLED, cv::LINE_8);
}
void box(Part& p, double x, double y, double w, double h, double angleDeg) {
  cv::Point2f pts[4];
  cv::RotatedRect(cv::Point2f(static_cast<float>(x), static_cast<float>(y)),
                  cv::Size2f(static_cast<float>(w), static_cast<float>(h)), static_cast<float>(angleDeg))
      .points(pts);
  std::vector<cv::Point> poly;
  for (const cv::Point2f& q : pts) poly.push_back(sp(q.x, q.y));
  cv::fillConvexPoly(p.canvas, poly, 255, cv::LINE_8);
}
void curve(Part& p, Rand& r, double width) {
  // A quadratic Bezier cable across a good part of the image.
  const double x0 = r.uni(10, kWidth - 10), y0 = r.uni(10, kHeight - 10);
  const double len = r.uni(80, 200), a = r.uni(0, 6.283);
  const double x2 = std::clamp(x0 + len * std::cos(a), 5.0, kWidth - 5.0);
  const double y2 = std::clamp(y0 + len * std::sin(a), 5.0, kHeight - 5.0);
  const double x1 = (x0 + x2) / 2 + r.uni(-50, 50), y1 = (y0 + y2) / 2 + r.uni(-50, 50);
  std::vector<cv::Point> pts;
  for (int i = 0; i <= 40; ++i) {
    const double t = i / 40.0;
    pts.push_back(sp((1 - t) * (1 - t) * x0 + 2 * t * (1 - t) * x1 + t * t * x2,
                     (1 - t) * (1 - t) * y0 + 2 * t * (1 - t) * y1 + t * t * y2));
  }
  cv::polylines(p.canvas, pts, false, 255, std::max(1, static_cast<int>(width * kSuper)), cv::LINE_8);
}

cv::Vec3d grey(double v, Rand& r, double tint = 4.0) {
  return {v + r.uni(-tint, tint), v + r.uni(-tint, tint), v + r.uni(-tint, tint)};
}
cv::Vec3d hsv(double h, double s, double v) {
  cv::Mat m(1, 1, CV_8UC3, cv::Scalar(h, s, v)), bgr;
  cv::cvtColor(m, bgr, cv::COLOR_HSV2BGR);
  const cv::Vec3b c = bgr.at<cv::Vec3b>(0, 0);
  return {double(c[0]), double(c[1]), double(c[2])};
}

// ---- the four tasks ----------------------------------------------------------------------------

// Small dark fingertip caps among dark bars and blobs.
void darkCaps(Rand& r, std::vector<Part>& parts) {
  const int distractors = r.inti(4, 7);
  for (int i = 0; i < distractors; ++i) {
    Part p = newPart(grey(r.uni(15, 55), r), false);
    const double x = r.uni(20, kWidth - 20), y = r.uni(20, kHeight - 20);
    switch (r.inti(0, 2)) {
      case 0: {
        const double a = r.uni(0, 6.283), l = r.uni(30, 80);
        capsule(p, x, y, x + l * std::cos(a), y + l * std::sin(a), r.uni(5, 9));
        break;
      }
      case 1: ellipse(p, x, y, r.uni(14, 30), r.uni(12, 24), r.uni(0, 180)); break;
      default: box(p, x, y, r.uni(20, 50), r.uni(16, 40), r.uni(0, 180)); break;
    }
    parts.push_back(std::move(p));
  }
  const int caps = r.inti(3, 6);
  for (int i = 0; i < caps; ++i) {
    Part p = newPart(grey(r.uni(20, 50), r), true);
    p.shade = 0.3;
    ellipse(p, r.uni(15, kWidth - 15), r.uni(15, kHeight - 15), r.uni(4, 7), r.uni(3, 5.5), r.uni(0, 180));
    parts.push_back(std::move(p));
  }
}

// A whole bright hand (palm, four two-segment fingers, a thumb) among bright clutter.
void brightHand(Rand& r, std::vector<Part>& parts) {
  const int clutter = r.inti(4, 7);
  for (int i = 0; i < clutter; ++i) {
    Part p = newPart(grey(r.uni(190, 245), r, 8), false);
    const double x = r.uni(0, kWidth), y = r.uni(0, kHeight);
    switch (r.inti(0, 2)) {
      case 0: box(p, x, y, r.uni(30, 90), r.uni(20, 70), r.uni(0, 180)); break;
      case 1: ellipse(p, x, y, r.uni(15, 40), r.uni(10, 30), r.uni(0, 180)); break;
      default: {
        const double a = r.uni(0, 6.283), l = r.uni(40, 120);
        capsule(p, x, y, x + l * std::cos(a), y + l * std::sin(a), r.uni(3, 6));
        break;
      }
    }
    parts.push_back(std::move(p));
  }
  const double v = r.uni(200, 235);
  Part hand = newPart({v - 12, v - 4, v}, true);
  hand.shade = 0.2;
  const double s = r.uni(0.7, 1.05), a = r.uni(-0.6, 0.6) + (r.u01() < 0.5 ? 0 : 3.14159);
  const double cx = r.uni(70, kWidth - 70), cy = r.uni(70, kHeight - 70);
  const double ux = std::cos(a), uy = std::sin(a), vx = -uy, vy = ux;  // u: along the fingers
  box(hand, cx, cy, 62 * s, 56 * s, a * 180 / 3.14159);
  for (int f = 0; f < 4; ++f) {
    const double off = (-21 + 14 * f) * s;
    double x = cx + ux * 26 * s + vx * off, y = cy + uy * 26 * s + vy * off;
    double b = a + r.uni(-0.25, 0.25);
    for (int seg = 0; seg < 2; ++seg) {
      const double l = r.uni(18, 26) * s;
      const double nx = x + l * std::cos(b), ny = y + l * std::sin(b);
      capsule(hand, x, y, nx, ny, 11 * s);
      x = nx;
      y = ny;
      b += r.uni(-0.4, 0.4);
    }
  }
  const double tb = a + 1.2 * (r.u01() < 0.5 ? 1 : -1);
  const double sgn = std::sin(tb - a) > 0 ? 1 : -1;
  const double tx = cx + vx * 28 * s * sgn, ty = cy + vy * 28 * s * sgn;
  capsule(hand, tx, ty, tx + 30 * s * std::cos(tb), ty + 30 * s * std::sin(tb), 13 * s);
  parts.push_back(std::move(hand));
}

// Thin cables (2-3 px) among strokes and blobs of the same colour.
void thinParts(Rand& r, std::vector<Part>& parts) {
  const cv::Vec3d colour = grey(r.uni(30, 90), r, 10);
  const int distractors = r.inti(3, 5);
  for (int i = 0; i < distractors; ++i) {
    Part p = newPart(colour + grey(0, r, 10), false);
    if (r.u01() < 0.6)
      curve(p, r, r.uni(8, 14));
    else
      ellipse(p, r.uni(0, kWidth), r.uni(0, kHeight), r.uni(12, 30), r.uni(10, 25), r.uni(0, 180));
    parts.push_back(std::move(p));
  }
  const int cables = r.inti(2, 4);
  for (int i = 0; i < cables; ++i) {
    Part p = newPart(colour + grey(0, r, 10), true);
    curve(p, r, r.uni(2.0, 3.2));
    parts.push_back(std::move(p));
  }
}

// Orange gripper pads among parts of other hues with the same saturation and brightness.
void colourPart(Rand& r, std::vector<Part>& parts) {
  const double hues[] = {110, 60, 150, 90, 170};
  const int distractors = r.inti(4, 7);
  for (int i = 0; i < distractors; ++i) {
    const double sat = r.uni(160, 240), val = r.uni(140, 230);
    cv::Vec3d c = r.u01() < 0.2 ? grey(val * 0.7, r) : hsv(hues[r.inti(0, 4)] + r.uni(-8, 8), sat, val);
    Part p = newPart(c, false);
    const double x = r.uni(20, kWidth - 20), y = r.uni(20, kHeight - 20);
    if (r.u01() < 0.5)
      box(p, x, y, r.uni(18, 44), r.uni(14, 34), r.uni(0, 180));
    else
      ellipse(p, x, y, r.uni(8, 20), r.uni(8, 16), r.uni(0, 180));
    parts.push_back(std::move(p));
  }
  const int pads = r.inti(1, 3);
  for (int i = 0; i < pads; ++i) {
    Part p = newPart(hsv(r.uni(9, 17), r.uni(170, 240), r.uni(150, 230)), true);
    const double x = r.uni(25, kWidth - 25), y = r.uni(25, kHeight - 25), a = r.uni(0, 180);
    box(p, x, y, r.uni(22, 40), r.uni(14, 22), a);
    ellipse(p, x + r.uni(-8, 8), y + r.uni(-8, 8), r.uni(6, 10), r.uni(6, 10), 0);
    parts.push_back(std::move(p));
  }
}

struct Task {
  const char* name;
  std::uint32_t seed;
  std::function<void(Rand&, std::vector<Part>&)> parts;
};
const std::vector<Task>& tasks() {
  static const std::vector<Task> t = {{"dark-caps", 101, darkCaps},
                                      {"bright-hand", 202, brightHand},
                                      {"thin-parts", 303, thinParts},
                                      {"colour-part", 404, colourPart}};
  return t;
}

// A random crop of a random photograph, scaled to the image size, possibly mirrored.
cv::Mat background(const std::vector<cv::Mat>& photos, Rand& r) {
  const cv::Mat& ph = photos[static_cast<size_t>(r.inti(0, static_cast<int>(photos.size()) - 1))];
  const double maxScale = std::min(double(ph.cols) / kWidth, double(ph.rows) / kHeight);
  const double s = r.uni(std::min(0.6, maxScale), maxScale);
  const int w = std::max(8, static_cast<int>(kWidth * s)), h = std::max(6, static_cast<int>(kHeight * s));
  const int x = r.inti(0, ph.cols - w), y = r.inti(0, ph.rows - h);
  cv::Mat crop, out;
  cv::resize(ph(cv::Rect(x, y, w, h)), crop, cv::Size(kWidth, kHeight), 0, 0, cv::INTER_AREA);
  if (r.u01() < 0.5) cv::flip(crop, crop, 1);
  crop.convertTo(out, CV_32FC3);
  return out;
}

// Composites the parts in order (targets are drawn last by every task) and returns the mask.
cv::Mat composite(cv::Mat& img, const std::vector<Part>& parts, Rand& r) {
  cv::Mat mask = cv::Mat::zeros(kHeight, kWidth, CV_8UC1);
  for (const Part& p : parts) {
    cv::Mat alpha;
    cv::resize(p.canvas, alpha, cv::Size(kWidth, kHeight), 0, 0, cv::INTER_AREA);
    alpha.convertTo(alpha, CV_32F, 1.0 / 255);
    const double a = r.uni(0, 6.283), dx = std::cos(a) / 60, dy = std::sin(a) / 60;
    for (int y = 0; y < kHeight; ++y) {
      const float* al = alpha.ptr<float>(y);
      cv::Vec3f* im = img.ptr<cv::Vec3f>(y);
      std::uint8_t* m = mask.ptr<std::uint8_t>(y);
      for (int x = 0; x < kWidth; ++x) {
        if (al[x] <= 0) continue;
        const double g = 1.0 + p.shade * std::clamp((x - kWidth / 2) * dx + (y - kHeight / 2) * dy, -1.0, 1.0);
        for (int c = 0; c < 3; ++c) {
          const double v = std::clamp(p.colour[c] * g + 3.0 * r.normal(), 0.0, 255.0);
          im[x][c] = static_cast<float>(im[x][c] * (1 - al[x]) + v * al[x]);
        }
        if (p.target && al[x] >= 0.5f) m[x] = 255;
        if (!p.target && al[x] >= 0.5f) m[x] = 0;
      }
    }
  }
  return mask;
}

// Writes every task's images. `extraTrain` more training images (train_08, ...) come from a
// separate random stream after the standard ones, so the standard training, validation and test
// images are the same whatever it is: a learning curve over the number of labelled images.
int generate(const fs::path& photoDir, const fs::path& outDir, int extraTrain) {
  std::vector<cv::Mat> photos;
  for (const std::string& name : kPhotos) {
    cv::Mat m = cv::imread((photoDir / name).string(), cv::IMREAD_COLOR);
    if (m.empty()) {
      std::fprintf(stderr, "error: %s: cannot read the photograph\n", (photoDir / name).c_str());
      return 1;
    }
    photos.push_back(m);
  }
  // One image of `task` drawn from r: background, gain, parts, blur, noise; written with its mask.
  auto make = [&](const Task& task, Rand& r, const std::string& role, int index) {
    const fs::path dir = outDir / task.name;
    char name[64];
    std::snprintf(name, sizeof name, "%s_%02d.png", role == "validation" ? "val" : role.c_str(), index);
    cv::Mat img = background(photos, r);
    img *= r.uni(0.8, 1.15);
    std::vector<Part> parts;
    task.parts(r, parts);
    cv::Mat mask = composite(img, parts, r);
    const double blur = r.uni(0, 0.8);
    if (blur > 0.2) cv::GaussianBlur(img, img, cv::Size(), blur);
    cv::Mat noise(img.size(), CV_32FC3);
    cv::randn(noise, 0, 2.0);  // cv::RNG is seeded per thread: deterministic here
    img += noise;
    cv::Mat out;
    img.convertTo(out, CV_8UC3);
    const bool test = role == "test";
    if (!cv::imwrite((dir / role / name).string(), out) ||
        !cv::imwrite((dir / (test ? "test-masks" : "masks") / name).string(), mask)) {
      std::fprintf(stderr, "error: %s: cannot write\n", (dir / role / name).c_str());
      return false;
    }
    return true;
  };
  for (const Task& task : tasks()) {
    const fs::path dir = outDir / task.name;
    for (const char* sub : {"train", "validation", "test", "masks", "test-masks"}) {
      fs::remove_all(dir / sub);  // no training image of an earlier, larger set stays behind
      fs::create_directories(dir / sub);
    }
    Rand r(task.seed);
    for (int i = 0; i < kTrain + kValidation + kTest; ++i) {
      const bool ok = i < kTrain                ? make(task, r, "train", i)
                      : i < kTrain + kValidation ? make(task, r, "validation", i - kTrain)
                                                 : make(task, r, "test", i - kTrain - kValidation);
      if (!ok) return 1;
    }
  }
  // The extra training images come after every task's standard ones: the noise's generator
  // (cv::theRNG) runs on from task to task, so drawing them in between would change the next
  // task's images.
  for (const Task& task : tasks()) {
    Rand extra(task.seed ^ 0x5eedf00du);
    for (int i = 0; i < extraTrain; ++i)
      if (!make(task, extra, "train", kTrain + i)) return 1;
    std::printf("%s: %d train, %d validation, %d test images in %s\n", task.name, kTrain + extraTrain,
                kValidation, kTest, (outDir / task.name).c_str());
  }
  return 0;
}

// ---- scoring -----------------------------------------------------------------------------------

struct Confusion {
  double tp = 0, fp = 0, fn = 0, tn = 0;
  void add(const cv::Mat& pred, const cv::Mat& truth) {
    for (int y = 0; y < truth.rows; ++y)
      for (int x = 0; x < truth.cols; ++x) {
        const bool p = pred.at<std::uint8_t>(y, x) != 0, t = truth.at<std::uint8_t>(y, x) != 0;
        (p ? (t ? tp : fp) : (t ? fn : tn)) += 1;
      }
  }
  double mcc() const {
    const double d = std::sqrt((tp + fp) * (tp + fn) * (tn + fp) * (tn + fn));
    return d > 0 ? (tp * tn - fp * fn) / d : 0.0;
  }
};

std::vector<fs::path> pngs(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".png") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

// Calls `use(prediction, truth)` for every truth mask of truthDir and the mask of the same name in
// predDir (both CV_8UC1 as read); false, with the error printed, when one is missing or unreadable.
bool forEachMask(const fs::path& truthDir, const fs::path& predDir,
                 const std::function<void(const cv::Mat&, const cv::Mat&)>& use) {
  for (const fs::path& t : pngs(truthDir)) {
    const cv::Mat truth = cv::imread(t.string(), cv::IMREAD_GRAYSCALE);
    const cv::Mat pred = cv::imread((predDir / t.filename()).string(), cv::IMREAD_GRAYSCALE);
    if (truth.empty() || pred.empty() || pred.size() != truth.size()) {
      std::fprintf(stderr, "error: %s: missing or not the size of its truth\n",
                   (predDir / t.filename()).c_str());
      return false;
    }
    use(pred, truth);
  }
  return true;
}

int score(const fs::path& truthDir, const fs::path& predDir) {
  Confusion c;
  if (!forEachMask(truthDir, predDir, [&](const cv::Mat& pred, const cv::Mat& truth) { c.add(pred, truth); }))
    return 1;
  std::printf("%.4f\n", c.mcc());
  return 0;
}

// What the errors of PRED_DIR's masks are made of (handeye::imaging::objectErrors, pooled over
// the images): the pooled MCC, the MCC with the false objects removed, the MCC with the missed
// objects added as well (what is left is boundary error), then the objects of the truth, those
// missed, the predicted objects and the false ones.
int errors(const fs::path& truthDir, const fs::path& predDir) {
  handeye::imaging::ObjectErrors all;
  if (!forEachMask(truthDir, predDir, [&](const cv::Mat& pred, const cv::Mat& truth) {
        all += handeye::imaging::objectErrors(pred, truth);
      }))
    return 1;
  using handeye::imaging::mcc;
  std::printf("%.4f %.4f %.4f %d %d %d %d\n", mcc(all.pixels), mcc(all.withoutFalse), mcc(all.boundariesOnly),
              all.truthObjects, all.missedObjects, all.predictedObjects, all.falseObjects);
  return 0;
}

// The object filter handeye's final filters get (handeye::cgp::ObjectLearner, GrowthLearner),
// learnt on the masks of PRED_DIR that have a truth of the same name in TRUTH_DIR (the training
// images) with the given margin and growth (by default the engine's: 2 and 2), then applied to
// TEST_PRED_DIR's masks (against TEST_TRUTH_DIR): prints the training MCC before and after, the
// test MCC before and after, and the filter. Any tool's masks can be measured with it.
int objects(const fs::path& truthDir, const fs::path& predDir, const fs::path& testTruthDir,
            const fs::path& testPredDir, const std::string& marginText, const std::string& growthText) {
  const std::optional<double> marginValue = numberOf(marginText.c_str());
  if (!marginValue || !(*marginValue == 0.0 || *marginValue >= 1.0)) {
    std::fprintf(stderr, "error: margin '%s' is not 0 or a number of at least 1\n", marginText.c_str());
    return 2;
  }
  const double margin = *marginValue;
  const std::optional<long> growthValue = integerIn(growthText.c_str(), 0, 16);
  if (!growthValue) {
    std::fprintf(stderr, "error: growth '%s' is not an integer in [0, 16]\n", growthText.c_str());
    return 2;
  }
  const long growth = *growthValue;
  // The masks of predDir with a truth in truthDir, as (prediction, truth); false when one
  // cannot be read or there is none.
  using Pairs = std::vector<std::pair<cv::Mat, cv::Mat>>;
  auto read = [](const fs::path& truthDir, const fs::path& predDir, Pairs& out) {
    for (const fs::path& p : pngs(predDir)) {
      const fs::path t = truthDir / p.filename();
      if (!fs::exists(t)) continue;
      const cv::Mat truth = cv::imread(t.string(), cv::IMREAD_GRAYSCALE);
      const cv::Mat pred = cv::imread(p.string(), cv::IMREAD_GRAYSCALE);
      if (pred.empty() || truth.empty() || pred.size() != truth.size()) {
        std::fprintf(stderr, "error: %s: unreadable or not the size of %s\n", p.c_str(), t.c_str());
        return false;
      }
      out.emplace_back(pred > 127, truth > 0);
    }
    if (out.empty()) std::fprintf(stderr, "error: %s: no mask with a truth in %s\n", predDir.c_str(), truthDir.c_str());
    return !out.empty();
  };
  Pairs train, test;
  if (!read(truthDir, predDir, train) || !read(testTruthDir, testPredDir, test)) return 1;
  const handeye::cgp::ObjectFit fit = handeye::cgp::learnObjectFilter(
      train.size(),
      [&](std::size_t i, cv::Mat& predicted, cv::Mat& truth) {
        predicted = train[i].first;
        truth = train[i].second;
      },
      margin, static_cast<int>(growth));
  Confusion before, after;
  for (auto& [p, t] : test) {
    before.add(p, t);
    cgprt::keepObjects(p, fit.bounds);
    after.add(p, t);
  }
  std::printf("%.4f %.4f %.4f %.4f %s\n", handeye::imaging::mcc(fit.before), handeye::imaging::mcc(fit.after),
              before.mcc(), after.mcc(), handeye::cgp::describeObjects(fit.bounds).c_str());
  return 0;
}

// ---- the baseline: an ilastik-style filter bank and a random forest ----------------------------

// Per channel (grey, B, G, R) and sigma: Gaussian, LoG, gradient magnitude, difference of
// Gaussians, structure-tensor and Hessian eigenvalues (ilastik's default feature set).
std::vector<cv::Mat> filterBank(const cv::Mat& bgr) {
  static const double sigmas[] = {0.7, 1.0, 1.6, 3.5, 5.0, 10.0};
  std::vector<cv::Mat> channels(4);
  cv::Mat g;
  cv::cvtColor(bgr, g, cv::COLOR_BGR2GRAY);
  g.convertTo(channels[0], CV_32F);
  std::vector<cv::Mat> bgrCh;
  cv::split(bgr, bgrCh);
  for (int c = 0; c < 3; ++c) bgrCh[static_cast<size_t>(c)].convertTo(channels[static_cast<size_t>(c + 1)], CV_32F);
  std::vector<cv::Mat> f;
  auto eig = [&](const cv::Mat& a, const cv::Mat& b, const cv::Mat& c) {
    cv::Mat half = (a - c) * 0.5, root, mean = (a + c) * 0.5;
    cv::sqrt(half.mul(half) + b.mul(b), root);
    f.push_back(mean + root);
    f.push_back(mean - root);
  };
  for (const cv::Mat& ch : channels)
    for (double s : sigmas) {
      cv::Mat gs, gs2, lx, ly, lxx, lyy, lxy, mag;
      cv::GaussianBlur(ch, gs, cv::Size(), s);
      cv::GaussianBlur(ch, gs2, cv::Size(), 0.66 * s);
      cv::Sobel(gs, lx, CV_32F, 1, 0, 3, 0.125);
      cv::Sobel(gs, ly, CV_32F, 0, 1, 3, 0.125);
      cv::Sobel(gs, lxx, CV_32F, 2, 0, 3, 0.25);
      cv::Sobel(gs, lyy, CV_32F, 0, 2, 3, 0.25);
      cv::Sobel(gs, lxy, CV_32F, 1, 1, 3, 0.25);
      cv::magnitude(lx, ly, mag);
      f.push_back(gs);
      f.push_back(lxx + lyy);
      f.push_back(mag);
      f.push_back(gs - gs2);
      cv::Mat jxx, jyy, jxy;
      const double outer = std::max(0.3, 0.5 * s);
      cv::GaussianBlur(lx.mul(lx), jxx, cv::Size(), outer);
      cv::GaussianBlur(ly.mul(ly), jyy, cv::Size(), outer);
      cv::GaussianBlur(lx.mul(ly), jxy, cv::Size(), outer);
      eig(jxx, jxy, jyy);
      eig(lxx, lxy, lyy);
    }
  return f;
}

cv::Mat featureRows(const std::vector<cv::Mat>& bank) {
  cv::Mat rows(static_cast<int>(bank[0].total()), static_cast<int>(bank.size()), CV_32F);
  for (size_t k = 0; k < bank.size(); ++k) {
    const cv::Mat flat = bank[k].reshape(1, static_cast<int>(bank[k].total()));
    flat.copyTo(rows.col(static_cast<int>(k)));
  }
  return rows;
}

// Per pixel, how many trees vote foreground (CV_32SC1 of the image's size).
cv::Mat foregroundVotes(const cv::Ptr<cv::ml::RTrees>& forest, const cv::Mat& bgr) {
  const cv::Mat rows = featureRows(filterBank(bgr));
  cv::Mat votes;
  forest->getVotes(rows, votes, 0);  // row 0: the class labels, then one row per sample
  int column = 0;
  for (int c = 0; c < votes.cols; ++c)
    if (votes.at<int>(0, c) == 1) column = c;
  cv::Mat fg = votes.rowRange(1, votes.rows).col(column).clone();
  return fg.reshape(1, bgr.rows);
}
int baseline(const fs::path& dir, const std::vector<double>& gains) {
  // Trained on every labelled image the evolution sees (train and validation): kPerClass pixels
  // of each class drawn uniformly over all those images, then the features of only those. With
  // `gains` (brightness augmentation), every labelled image also enters at each gain (8-bit,
  // saturated) with its own mask and role; without, the forest is the same as before gains.
  Rand r(7);
  constexpr int kPerClass = 8000;
  struct Labelled {
    cv::Mat img, mask;
    bool train;
  };
  std::vector<Labelled> images;
  std::vector<std::pair<int, int>> fgPix, bgPix;  // (image, pixel index)
  for (const char* role : {"train", "validation"})
    for (const fs::path& p : pngs(dir / role)) {
      Labelled l{cv::imread(p.string(), cv::IMREAD_COLOR),
                 cv::imread((dir / "masks" / p.filename()).string(), cv::IMREAD_GRAYSCALE),
                 std::string(role) == "train"};
      if (l.img.empty() || l.mask.empty()) {
        std::fprintf(stderr, "error: %s: cannot read the image or its mask\n", p.c_str());
        return 1;
      }
      std::vector<Labelled> copies{l};
      for (const double gain : gains) {
        Labelled g{cv::Mat(), l.mask, l.train};
        l.img.convertTo(g.img, CV_8UC3, gain);
        copies.push_back(std::move(g));
      }
      for (Labelled& c : copies) {
        const int k = static_cast<int>(images.size());
        for (int i = 0; i < static_cast<int>(c.mask.total()); ++i)
          (c.mask.data[i] ? fgPix : bgPix).emplace_back(k, i);
        images.push_back(std::move(c));
      }
    }
  if (fgPix.empty() || bgPix.empty()) {
    std::fprintf(stderr, "error: %s: the masks need both classes\n", dir.c_str());
    return 1;
  }
  std::vector<std::vector<std::pair<int, int>>> picks(images.size());  // (pixel, label) per image
  for (int i = 0; i < kPerClass; ++i) {
    const auto& f = fgPix[static_cast<size_t>(r.inti(0, static_cast<int>(fgPix.size()) - 1))];
    picks[static_cast<size_t>(f.first)].emplace_back(f.second, 1);
    const auto& b = bgPix[static_cast<size_t>(r.inti(0, static_cast<int>(bgPix.size()) - 1))];
    picks[static_cast<size_t>(b.first)].emplace_back(b.second, 0);
  }
  cv::Mat x, y;
  for (size_t k = 0; k < images.size(); ++k) {
    if (picks[k].empty()) continue;
    const cv::Mat rows = featureRows(filterBank(images[k].img));
    for (const auto& [pixel, label] : picks[k]) {
      x.push_back(rows.row(pixel));
      y.push_back(label);
    }
  }
  cv::theRNG().state = 12345;  // the forest's bootstrap and feature draws
  auto forest = cv::ml::RTrees::create();
  forest->setMaxDepth(20);
  forest->setMinSampleCount(2);
  forest->setActiveVarCount(0);  // sqrt(features)
  forest->setTermCriteria(cv::TermCriteria(cv::TermCriteria::MAX_ITER, 100, 0));
  forest->train(cv::ml::TrainData::create(x, cv::ml::ROW_SAMPLE, y));
  // Balanced samples make the forest's majority vote over-segment rare classes, so the vote
  // count that maximises the training MCC is chosen (as the evolution chooses its threshold).
  std::vector<std::pair<cv::Mat, cv::Mat>> trainVotes;
  for (const Labelled& l : images)
    if (l.train) trainVotes.emplace_back(foregroundVotes(forest, l.img), l.mask);
  int cut = 50;
  double best = -2;
  for (int k = 0; k < 100; ++k) {
    Confusion c;
    for (const auto& [v, m] : trainVotes) c.add(v > k, m);
    if (c.mcc() > best) {
      best = c.mcc();
      cut = k;
    }
  }
  // The same object filter handeye's final filters get (EvolveParams::objects "shape"), learnt
  // on the forest's training masks, so that the peer has every step handeye has.
  const handeye::cgp::EvolveParams defaults;
  const cgprt::ObjectBounds objects =
      handeye::cgp::learnObjectFilter(
          trainVotes.size(),
          [&](std::size_t i, cv::Mat& predicted, cv::Mat& truth) {
            predicted = trainVotes[i].first > cut;
            truth = trainVotes[i].second;
          },
          defaults.objectMargin, defaults.objectGrowth)
          .bounds;
  auto filtered = [&](const cv::Mat& mask) {
    cv::Mat out = mask.clone();
    cgprt::keepObjects(out, objects);
    return out;
  };
  Confusion trainC, testC, trainO, testO;
  for (const auto& [v, m] : trainVotes) {
    trainC.add(v > cut, m);
    trainO.add(filtered(v > cut), m);
  }
  for (const fs::path& p : pngs(dir / "test")) {
    const cv::Mat img = cv::imread(p.string(), cv::IMREAD_COLOR);
    const cv::Mat mask = cv::imread((dir / "test-masks" / p.filename()).string(), cv::IMREAD_GRAYSCALE);
    if (img.empty() || mask.empty()) {
      std::fprintf(stderr, "error: %s: cannot read the image or its mask\n", p.c_str());
      return 1;
    }
    const cv::Mat predicted = foregroundVotes(forest, img) > cut;
    testC.add(predicted, mask);
    testO.add(filtered(predicted), mask);
  }
  // The forest's training and test MCC, then with the object filter.
  std::printf("%.4f %.4f %.4f %.4f\n", trainC.mcc(), testC.mcc(), trainO.mcc(), testO.mcc());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string cmd = argc > 1 ? argv[1] : "";
  try {
    if (cmd == "generate" && (argc == 4 || argc == 5)) {
      int extra = 0;
      if (argc == 5) {
        const std::optional<long> n = integerIn(argv[4], 0, 92);
        if (!n) {
          std::fprintf(stderr, "error: extra training images '%s' is not an integer in [0, 92]\n", argv[4]);
          return 2;
        }
        extra = static_cast<int>(*n);
      }
      return generate(argv[2], argv[3], extra);
    }
    if (cmd == "score" && argc == 4) return score(argv[2], argv[3]);
    if (cmd == "errors" && argc == 4) return errors(argv[2], argv[3]);
    if (cmd == "baseline" && argc >= 3) {
      std::vector<double> gains;
      for (int i = 3; i < argc; ++i) {
        const std::optional<double> g = numberOf(argv[i]);
        if (!g || !(*g > 0.0 && *g <= 10.0)) {
          std::fprintf(stderr, "error: gain '%s' is not a number in (0, 10]\n", argv[i]);
          return 2;
        }
        gains.push_back(*g);
      }
      return baseline(argv[2], gains);
    }
    if (cmd == "objects" && argc >= 6 && argc <= 8) {
      const handeye::cgp::EvolveParams defaults;
      char margin[32];
      std::snprintf(margin, sizeof margin, "%g", defaults.objectMargin);
      return objects(argv[2], argv[3], argv[4], argv[5], argc >= 7 ? argv[6] : margin,
                     argc == 8 ? argv[7] : std::to_string(defaults.objectGrowth));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s: %s\n", argc > 2 ? argv[2] : "handeye_segbench", e.what());
    return 1;
  }
  std::fprintf(stderr,
               "usage: handeye_segbench generate PHOTO_DIR OUT_DIR [EXTRA_TRAIN] | baseline TASK_DIR [GAIN...] | "
               "score TRUTH_DIR PRED_DIR | errors TRUTH_DIR PRED_DIR |\n"
               "       objects TRAIN_TRUTH_DIR TRAIN_PRED_DIR TEST_TRUTH_DIR TEST_PRED_DIR [MARGIN [GROWTH]]\n");
  return 2;
}
