// Tests of the demo project recipe: determinism, roles, plausible masks, and that the iCub
// fingertip task needs size-aware morphology (a darkness threshold is not enough).

#include <handeye/demo/demo.h>
#include <handeye/imaging/imaging.h>
#include <handeye/project/project.h>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <filesystem>
#include <functional>
#include <unistd.h>

namespace fs = std::filesystem;
using handeye::demo::DemoImage;
using handeye::project::Role;
namespace imaging = handeye::imaging;

namespace {

bool same(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0.0;
}

cv::Mat greyOf(const cv::Mat& bgr) {
  cv::Mat g;
  cv::cvtColor(bgr, g, cv::COLOR_BGR2GRAY);
  return g;
}

// Best MCC over all 256 global thresholds of a per-image score (CV_8UC1), pooled over images;
// `darkIsForeground` predicts score <= t, otherwise score >= t.
double bestThresholdMcc(const std::vector<cv::Mat>& scores, const std::vector<cv::Mat>& truths,
                        bool darkIsForeground) {
  // Histograms of foreground / background scores make the search exact and fast.
  std::vector<std::int64_t> fg(256, 0), bg(256, 0);
  for (std::size_t i = 0; i < scores.size(); ++i) {
    for (int y = 0; y < scores[i].rows; ++y) {
      for (int x = 0; x < scores[i].cols; ++x) {
        const int v = scores[i].at<std::uint8_t>(y, x);
        (truths[i].at<std::uint8_t>(y, x) ? fg : bg)[v]++;
      }
    }
  }
  std::int64_t totalFg = 0, totalBg = 0;
  for (int v = 0; v < 256; ++v) {
    totalFg += fg[v];
    totalBg += bg[v];
  }
  double best = -1.0;
  for (int t = 0; t < 256; ++t) {
    imaging::Confusion c;
    for (int v = 0; v < 256; ++v) {
      const bool predicted = darkIsForeground ? v <= t : v >= t;
      if (predicted) {
        c.tp += fg[v];
        c.fp += bg[v];
      }
    }
    c.fn = totalFg - c.tp;
    c.tn = totalBg - c.fp;
    best = std::max(best, imaging::mcc(c));
  }
  return best;
}

std::vector<DemoImage> validationOf(const std::vector<DemoImage>& task) {
  std::vector<DemoImage> out;
  for (const auto& d : task)
    if (d.role == Role::Validation) out.push_back(d);
  return out;
}

// Size-aware filter: black-hat with a disc wider than a fingertip (7-9 px) but narrower than a
// chair leg (14-25 px), then a grey opening narrower than a fingertip that removes the thin
// cable and slivers between fingers (CGP-IP has both as functions). Over seeds 1-8 this
// reaches MCC 0.82-0.93 on the validation images, the darkness threshold 0.09-0.13.
cv::Mat blackHatScore(const cv::Mat& bgr) {
  cv::Mat g = greyOf(bgr), bh, out;
  cv::morphologyEx(g, bh, cv::MORPH_BLACKHAT,
                   cv::getStructuringElement(cv::MORPH_ELLIPSE, {13, 13}));
  cv::morphologyEx(bh, out, cv::MORPH_OPEN,
                   cv::getStructuringElement(cv::MORPH_ELLIPSE, {7, 7}));
  return out;
}

// The default tasks, generated once for the whole test program.
const std::vector<DemoImage>& defaultNao() {
  static const auto task = handeye::demo::naoHandTask(1);
  return task;
}
const std::vector<DemoImage>& defaultIcub() {
  static const auto task = handeye::demo::icubFingertipTask(2);
  return task;
}

}  // namespace

TEST(DemoTasks, CountsNamesAndRoles) {
  const auto& nao = defaultNao();
  const auto& icub = defaultIcub();
  ASSERT_EQ(nao.size(), 8u);
  ASSERT_EQ(icub.size(), 14u);
  EXPECT_EQ(nao.front().name, "nao_01");
  EXPECT_EQ(nao.back().name, "nao_08");
  EXPECT_EQ(icub.front().name, "icub_01");
  EXPECT_EQ(icub.back().name, "icub_14");
  EXPECT_EQ(validationOf(nao).size(), 1u);
  EXPECT_EQ(validationOf(icub).size(), 4u);
  for (const auto* task : {&nao, &icub}) {
    for (const DemoImage& d : *task) {
      EXPECT_EQ(d.image.size(), cv::Size(320, 240)) << d.name;
      EXPECT_EQ(d.image.type(), CV_8UC3) << d.name;
      EXPECT_EQ(d.mask.size(), d.image.size()) << d.name;
      EXPECT_EQ(d.mask.type(), CV_8UC1) << d.name;
      // Masks are strictly 0/255.
      EXPECT_EQ(cv::countNonZero(d.mask == 0) + cv::countNonZero(d.mask == 255),
                d.mask.rows * d.mask.cols);
    }
  }
}

TEST(DemoTasks, ForegroundFractionsArePlausible) {
  for (const auto* task : {&defaultNao(), &defaultIcub()}) {
    for (const DemoImage& d : *task) {
      const double f = cv::countNonZero(d.mask) / static_cast<double>(d.mask.total());
      EXPECT_GT(f, 0.002) << d.name;
      EXPECT_LT(f, 0.20) << d.name;
    }
  }
}

TEST(DemoTasks, DeterministicFromSeed) {
  // At 160x120 (the scenes scale with the size) to keep the test fast.
  const cv::Size small(160, 120);
  const auto a = handeye::demo::icubFingertipTask(5, small);
  const auto b = handeye::demo::icubFingertipTask(5, small);
  const auto c = handeye::demo::icubFingertipTask(6, small);
  ASSERT_EQ(a.size(), b.size());
  int differing = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].image.size(), small);
    EXPECT_TRUE(same(a[i].image, b[i].image)) << a[i].name;
    EXPECT_TRUE(same(a[i].mask, b[i].mask)) << a[i].name;
    EXPECT_GT(cv::countNonZero(a[i].mask), 0) << a[i].name;
    differing += same(a[i].image, c[i].image) ? 0 : 1;
  }
  EXPECT_EQ(differing, static_cast<int>(a.size()));
  const auto n1 = handeye::demo::naoHandTask(3, small), n2 = handeye::demo::naoHandTask(3, small),
             n3 = handeye::demo::naoHandTask(4, small);
  for (std::size_t i = 0; i < n1.size(); ++i) {
    EXPECT_TRUE(same(n1[i].image, n2[i].image));
    EXPECT_TRUE(same(n1[i].mask, n2[i].mask));
    EXPECT_FALSE(same(n1[i].image, n3[i].image));
  }
  // The full-size default task is reproduced as well (byte-identical to the cached one).
  const auto again = handeye::demo::naoHandTask(1);
  for (std::size_t i = 0; i < again.size(); ++i) {
    EXPECT_TRUE(same(again[i].image, defaultNao()[i].image));
  }
}

TEST(DemoTasks, NaoHandIsWhiteAmongClutter) {
  // The hand is uniformly white, but whitish distractors exist: hand pixels are bright, and
  // the brightest non-hand pixels are not absent (otherwise the task would be trivial).
  for (const DemoImage& d : defaultNao()) {
    const cv::Mat g = greyOf(d.image);
    const double handMean = cv::mean(g, d.mask)[0];
    const double sceneMean = cv::mean(g, d.mask == 0)[0];
    EXPECT_GT(handMean, sceneMean + 30) << d.name;
  }
}

TEST(DemoTasks, IcubDarknessThresholdIsNotEnough) {
  const auto val = validationOf(defaultIcub());
  std::vector<cv::Mat> greys, truths;
  for (const auto& d : val) {
    greys.push_back(greyOf(d.image));
    truths.push_back(d.mask);
  }
  const double m = bestThresholdMcc(greys, truths, true);
  std::printf("best darkness threshold MCC on validation: %.3f\n", m);
  EXPECT_LE(m, 0.6);
  EXPECT_GT(m, 0.0);  // caps are dark: darkness carries some signal
}

TEST(DemoTasks, IcubSizeAwareMorphologyLearnsIt) {
  const auto val = validationOf(defaultIcub());
  std::vector<cv::Mat> scores, truths;
  for (const auto& d : val) {
    scores.push_back(blackHatScore(d.image));
    truths.push_back(d.mask);
  }
  const double m = bestThresholdMcc(scores, truths, false);
  std::printf("black-hat + opening MCC on validation: %.3f\n", m);
  EXPECT_GE(m, 0.8);
}

TEST(DemoProject, CreatesProjectWithBothTasks) {
  const fs::path file = fs::temp_directory_path() /
                        ("handeye_demo_" + std::to_string(::getpid()) + ".handeye");
  fs::remove(file);
  auto made = handeye::demo::createDemoProject(file, 1);
  ASSERT_TRUE(made.ok()) << made.message();
  {
    auto opened = handeye::project::Project::open(file);
    ASSERT_TRUE(opened.ok()) << opened.message();
    auto& p = *opened.value();
    auto check = p.integrityCheck();
    ASSERT_TRUE(check.ok());
    EXPECT_EQ(check.value(), "ok");
    auto images = p.images();
    ASSERT_TRUE(images.ok());
    EXPECT_EQ(images.value().size(), 22u);
    auto nao = p.classByName("nao-hand");
    auto icub = p.classByName("icub-fingertips");
    ASSERT_TRUE(nao.ok() && nao.value().has_value());
    ASSERT_TRUE(icub.ok() && icub.value().has_value());
    EXPECT_EQ(nao.value()->color, "#00c8ff");
    EXPECT_EQ(icub.value()->color, "#ff5000");
    auto naoMasks = p.latestMasks(nao.value()->id);
    auto icubMasks = p.latestMasks(icub.value()->id);
    ASSERT_TRUE(naoMasks.ok() && icubMasks.ok());
    EXPECT_EQ(naoMasks.value().size(), 8u);
    EXPECT_EQ(icubMasks.value().size(), 14u);
    for (const auto& m : icubMasks.value()) {
      EXPECT_EQ(m.note, "demo ground truth");
      EXPECT_EQ(m.revision, 1);
    }
    // Stored pixels are the generated ones (lossless), and roles are kept.
    const auto& tasks = defaultIcub();
    auto info = p.imageByName("icub_12");
    ASSERT_TRUE(info.ok() && info.value().has_value());
    EXPECT_EQ(info.value()->role, Role::Validation);
    auto pixels = p.loadImage(info.value()->id);
    ASSERT_TRUE(pixels.ok());
    EXPECT_TRUE(same(pixels.value(), tasks[11].image));
    auto mask = p.loadMask(info.value()->id, icub.value()->id);
    ASSERT_TRUE(mask.ok() && mask.value().has_value());
    EXPECT_TRUE(same(*mask.value(), tasks[11].mask));
  }
  // An existing file is refused and left as it was.
  const auto before = fs::file_size(file);
  auto again = handeye::demo::createDemoProject(file, 1);
  EXPECT_FALSE(again.ok());
  EXPECT_NE(again.message().find("already exists"), std::string::npos);
  EXPECT_EQ(fs::file_size(file), before);
  fs::remove(file);
  fs::remove(file.string() + "-wal");
  fs::remove(file.string() + "-shm");
}
