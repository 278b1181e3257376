// applyFilter: the same path as the exported main.cpp, plus truth and errors.
#include "testgenomes.h"

#include <handeye/cgp/apply.h>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

using namespace handeye::cgp;
using namespace testing_cgp;

namespace {

bool equalMats(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  if (a.empty()) return true;
  cv::Mat diff;
  cv::compare(a.reshape(1), b.reshape(1), diff, cv::CMP_NE);
  return cv::countNonZero(diff) == 0;
}

// Foreground where red > green: an easy genome with a mixed mask on the synthetic scenes.
Genome redOverGreen() {
  Genome g;
  g.nodes = {node("sub", toInput(0, 1), toInput(0, 2))};
  g.threshold = 0.0;
  return g;
}

}  // namespace

TEST(Apply, AtTheImageSizeEqualsRunFilterOnSplitInputs) {
  const cv::Mat image = syntheticImage({48, 36}, 5);
  const Genome g = redOverGreen();
  const auto r = applyFilter(g, image, {});
  ASSERT_TRUE(r) << r.message();
  std::array<cv::Mat, 7> in;
  cgprt::splitInputs(image, image.size(), in);
  const cv::Mat out = runFilter(g, in);
  EXPECT_TRUE(equalMats(r->output, out));
  EXPECT_TRUE(equalMats(r->maskWorking, thresholdOutput(g, out)));
  EXPECT_TRUE(equalMats(r->mask, r->maskWorking));
  // red - green > 0 computed by hand on the BGR pixels.
  int agree = 0;
  for (int y = 0; y < image.rows; ++y)
    for (int x = 0; x < image.cols; ++x) {
      const cv::Vec3b p = image.at<cv::Vec3b>(y, x);
      agree += ((p[2] > p[1]) == (r->mask.at<uchar>(y, x) == 255));
    }
  EXPECT_EQ(agree, image.rows * image.cols);
  EXPECT_GT(cv::countNonZero(r->mask), 0);
  EXPECT_FALSE(r->hasTruth);
  EXPECT_EQ(r->overlay.type(), CV_8UC3);
  EXPECT_EQ(r->overlay.size(), image.size());
}

TEST(Apply, AtAWorkingSizeUpsamplesTheMaskWithNearestNeighbour) {
  const cv::Mat image = syntheticImage({96, 72}, 6);
  const Genome g = redOverGreen();
  const auto r = applyFilter(g, image, {32, 24});
  ASSERT_TRUE(r) << r.message();
  EXPECT_EQ(r->output.size(), cv::Size(32, 24));
  EXPECT_EQ(r->maskWorking.size(), cv::Size(32, 24));
  ASSERT_EQ(r->mask.size(), image.size());
  // A 3x factor: every output pixel is a 3x3 block of one value.
  for (int y = 0; y < 72; ++y)
    for (int x = 0; x < 96; ++x) ASSERT_EQ(r->mask.at<uchar>(y, x), r->maskWorking.at<uchar>(y / 3, x / 3));
  std::array<cv::Mat, 7> in;
  cgprt::splitInputs(image, {32, 24}, in);
  EXPECT_TRUE(equalMats(r->output, runFilter(g, in)));
}

TEST(Apply, GreyImageEqualsItsBgrCopy) {
  cv::Mat grey;
  cv::cvtColor(syntheticImage({40, 30}, 9), grey, cv::COLOR_BGR2GRAY);
  cv::Mat bgr;
  cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
  Genome g = randomGenome(11, 20, 6);
  g.threshold = 100.5;
  const auto a = applyFilter(g, grey, {20, 15});
  const auto b = applyFilter(g, bgr, {20, 15});
  ASSERT_TRUE(a) << a.message();
  ASSERT_TRUE(b) << b.message();
  EXPECT_TRUE(equalMats(a->output, b->output));
  EXPECT_TRUE(equalMats(a->mask, b->mask));
}

TEST(Apply, TruthGivesConfusionCounts) {
  const cv::Mat image = syntheticImage({40, 30}, 7);
  const Genome g = redOverGreen();
  const auto first = applyFilter(g, image, {});
  ASSERT_TRUE(first);
  const auto same = applyFilter(g, image, {}, first->mask);
  ASSERT_TRUE(same) << same.message();
  EXPECT_TRUE(same->hasTruth);
  EXPECT_EQ(same->confusion.fp + same->confusion.fn, 0);
  EXPECT_EQ(same->confusion.tp, cv::countNonZero(first->mask));
  cv::Mat flipped = 255 - first->mask;
  const auto opposite = applyFilter(g, image, {}, flipped);
  ASSERT_TRUE(opposite);
  EXPECT_EQ(opposite->confusion.tp + opposite->confusion.tn, 0);
  EXPECT_EQ(opposite->confusion.fp, cv::countNonZero(first->mask));
}

TEST(Apply, ErrorsNameTheProblem) {
  const cv::Mat image = syntheticImage({40, 30}, 8);
  const Genome g = redOverGreen();
  EXPECT_EQ(applyFilter(g, cv::Mat(), {}).message(), "image is empty");
  EXPECT_EQ(applyFilter(g, cv::Mat(30, 40, CV_16UC3, cv::Scalar(0)), {}).message(),
            "image is 16-bit with 3 channels; expected 8-bit grey, BGR or BGRA");
  EXPECT_EQ(applyFilter(g, cv::Mat(30, 40, CV_8UC2, cv::Scalar(0)), {}).message(),
            "image is 8-bit with 2 channels; expected 8-bit grey, BGR or BGRA");
  EXPECT_EQ(applyFilter(g, image, {}, cv::Mat(20, 20, CV_8UC1, cv::Scalar(0))).message(),
            "truth mask is 20x20 but its image is 40x30");
  EXPECT_EQ(applyFilter(g, image, {-4, 3}).message(), "working size -4x3 must be positive in both dimensions or 0x0");
  Genome bad = g;
  bad.nodes[0].p1 = 99;
  EXPECT_EQ(applyFilter(bad, image, {}).message(), "cannot apply an invalid genome: node 0: p1 = 99 is outside [-16, 16]");
}
