// Tests of core/imaging: channels, metrics, overlays, COCO RLE, polygons, file I/O.

#include <handeye/imaging/imaging.h>
#include <handeye/testsupport/exifjpeg.h>

#include <cgpruntime.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>

namespace fs = std::filesystem;
using namespace handeye::imaging;

namespace {

cv::Mat randomBlobs(std::mt19937& rng, cv::Size size, int blobs, bool holes) {
  cv::Mat m(size, CV_8UC1, cv::Scalar(0));
  std::uniform_int_distribution<int> px(0, size.width - 1), py(0, size.height - 1), r(3, 20);
  for (int i = 0; i < blobs; ++i) {
    cv::circle(m, {px(rng), py(rng)}, r(rng), 255, cv::FILLED, cv::LINE_8);
    cv::ellipse(m, {px(rng), py(rng)}, {r(rng), r(rng)}, px(rng), 0, 360, 255, cv::FILLED);
  }
  if (holes) {
    for (int i = 0; i < blobs; ++i) cv::circle(m, {px(rng), py(rng)}, r(rng) / 3, 0, cv::FILLED);
  }
  return m;
}

cv::Mat randomNoise(std::mt19937& rng, cv::Size size, double density) {
  cv::Mat m(size, CV_8UC1);
  std::bernoulli_distribution b(density);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) m.at<std::uint8_t>(y, x) = b(rng) ? 255 : 0;
  return m;
}

bool samePixels(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  return cv::norm(a, b, cv::NORM_INF) == 0.0;
}

fs::path tempDir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("handeye_imaging_" + name + "_" +
                                            std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

}  // namespace

TEST(Channels, NamesAreStable) {
  EXPECT_STREQ(channelName(Channel::Grey), "grey");
  EXPECT_STREQ(channelName(Channel::Hue), "hue");
  EXPECT_STREQ(channelName(Channel::Value), "value");
}

TEST(Channels, ColourPixelGivesExpectedPlanes) {
  // Pure red in BGR: R = 255, G = B = 0, H = 0, S = V = 255; pure green has hue 60 -> 85.
  cv::Mat img(2, 2, CV_8UC3, cv::Scalar(0, 0, 255));
  img.at<cv::Vec3b>(1, 1) = cv::Vec3b(0, 255, 0);
  auto r = inputChannels(img);
  ASSERT_TRUE(r.ok()) << r.message();
  const auto& c = r.value();
  for (const auto& m : c) {
    EXPECT_EQ(m.type(), CV_32FC1);
    EXPECT_EQ(m.size(), img.size());
  }
  EXPECT_FLOAT_EQ(c[1].at<float>(0, 0), 255.f);
  EXPECT_FLOAT_EQ(c[2].at<float>(0, 0), 0.f);
  EXPECT_FLOAT_EQ(c[3].at<float>(0, 0), 0.f);
  EXPECT_FLOAT_EQ(c[4].at<float>(0, 0), 0.f);
  EXPECT_FLOAT_EQ(c[5].at<float>(0, 0), 255.f);
  EXPECT_FLOAT_EQ(c[6].at<float>(0, 0), 255.f);
  EXPECT_NEAR(c[4].at<float>(1, 1), 60.f * 255.f / 180.f, 1e-3);
  EXPECT_FLOAT_EQ(c[2].at<float>(1, 1), 255.f);
  // grey of pure red is 0.299 * 255 ~ 76
  EXPECT_NEAR(c[0].at<float>(0, 0), 76.f, 1.f);
}

TEST(Channels, GreyImageHasNoHueOrSaturation) {
  cv::Mat img(5, 7, CV_8UC1);
  cv::randu(img, 0, 256);
  auto r = inputChannels(img);
  ASSERT_TRUE(r.ok()) << r.message();
  const auto& c = r.value();
  cv::Mat g;
  img.convertTo(g, CV_32F);
  for (int k : {0, 1, 2, 3, 6}) EXPECT_EQ(cv::norm(c[k], g, cv::NORM_INF), 0.0) << k;
  EXPECT_EQ(cv::countNonZero(c[4]), 0);
  EXPECT_EQ(cv::countNonZero(c[5]), 0);
}

TEST(Channels, WorkingSizeResizesFirst) {
  cv::Mat img(40, 60, CV_8UC3);
  cv::randu(img, 0, 256);
  auto r = inputChannels(img, {30, 20});
  ASSERT_TRUE(r.ok());
  cv::Mat small;
  cv::resize(img, small, {30, 20}, 0, 0, cv::INTER_AREA);
  cv::Mat planes[3];
  cv::split(small, planes);
  cv::Mat red;
  planes[2].convertTo(red, CV_32F);
  EXPECT_EQ(r.value()[1].size(), cv::Size(30, 20));
  EXPECT_EQ(cv::norm(r.value()[1], red, cv::NORM_INF), 0.0);
}

TEST(Channels, IdenticalToTheCgpRuntimeSplit) {
  // Exported filters call cgprt::splitInputs: the inputs must match bit for bit.
  cv::Mat img(37, 53, CV_8UC3);
  cv::randu(img, 0, 256);
  for (cv::Size working : {cv::Size(), cv::Size(20, 14)}) {
    auto r = inputChannels(img, working);
    ASSERT_TRUE(r.ok());
    std::array<cv::Mat, 7> expected;
    cgprt::splitInputs(img, working, expected);
    for (int k = 0; k < kChannelCount; ++k) {
      ASSERT_EQ(r.value()[k].size(), expected[k].size());
      EXPECT_EQ(cv::norm(r.value()[k], expected[k], cv::NORM_INF), 0.0) << channelName(Channel(k));
    }
  }
}

TEST(Channels, RejectsBadInput) {
  EXPECT_EQ(inputChannels(cv::Mat()).message(), "image is empty");
  cv::Mat f(3, 3, CV_32FC1, cv::Scalar(0));
  EXPECT_NE(inputChannels(f).message().find("8-bit"), std::string::npos);
  cv::Mat two(3, 3, CV_8UC2, cv::Scalar(0));
  EXPECT_NE(inputChannels(two).message().find("channels"), std::string::npos);
  cv::Mat ok(3, 3, CV_8UC3, cv::Scalar(0));
  EXPECT_FALSE(inputChannels(ok, {5, 0}).ok());
}

TEST(Masks, ResizeMaskIsNearestAndBinary) {
  cv::Mat m(2, 2, CV_8UC1, cv::Scalar(0));
  m.at<std::uint8_t>(0, 0) = 7;
  cv::Mat r = resizeMask(m, {4, 4});
  ASSERT_EQ(r.size(), cv::Size(4, 4));
  EXPECT_EQ(cv::countNonZero(r), 4);
  EXPECT_EQ(r.at<std::uint8_t>(1, 1), 255);
  EXPECT_EQ(r.at<std::uint8_t>(2, 2), 0);
  EXPECT_TRUE(resizeMask(cv::Mat(), {4, 4}).empty());
}

TEST(Metrics, ConfusionCountsPixels) {
  cv::Mat p(1, 4, CV_8UC1), t(1, 4, CV_8UC1);
  p.at<std::uint8_t>(0, 0) = 255; t.at<std::uint8_t>(0, 0) = 1;   // tp
  p.at<std::uint8_t>(0, 1) = 255; t.at<std::uint8_t>(0, 1) = 0;   // fp
  p.at<std::uint8_t>(0, 2) = 0;   t.at<std::uint8_t>(0, 2) = 255; // fn
  p.at<std::uint8_t>(0, 3) = 0;   t.at<std::uint8_t>(0, 3) = 0;   // tn
  Confusion c = confusion(p, t);
  EXPECT_EQ(c.tp, 1);
  EXPECT_EQ(c.fp, 1);
  EXPECT_EQ(c.fn, 1);
  EXPECT_EQ(c.tn, 1);
  Confusion sum;
  sum += c;
  sum += c;
  EXPECT_EQ(sum.tp, 2);
  EXPECT_EQ(sum.tn, 2);
}

TEST(Metrics, MccMatchesFormula) {
  Confusion c{40, 10, 45, 5};
  const double expected = (40.0 * 45 - 10.0 * 5) / std::sqrt(50.0 * 45 * 55 * 50);
  EXPECT_NEAR(mcc(c), expected, 1e-12);
  EXPECT_DOUBLE_EQ(mcc(Confusion{10, 0, 90, 0}), 1.0);
  EXPECT_DOUBLE_EQ(mcc(Confusion{0, 10, 0, 90}), -1.0);
  EXPECT_DOUBLE_EQ(mcc(Confusion{0, 0, 100, 0}), 0.0);   // nothing predicted, nothing true
  EXPECT_DOUBLE_EQ(mcc(Confusion{100, 0, 0, 0}), 0.0);   // all foreground: denominator 0
  EXPECT_DOUBLE_EQ(mcc(Confusion{}), 0.0);
}

TEST(Metrics, MccDoesNotOverflowOnLargeCounts) {
  // 4e9-pixel-scale counts: products of four counts exceed 2^64.
  const std::int64_t n = 1'000'000'000;
  Confusion c{n, n / 10, 3 * n, n / 20};
  const long double tp = c.tp, fp = c.fp, tn = c.tn, fn = c.fn;
  const long double expected =
      (tp * tn - fp * fn) / std::sqrt((tp + fp) * (tp + fn) * (tn + fp) * (tn + fn));
  EXPECT_NEAR(mcc(c), static_cast<double>(expected), 1e-12);
  EXPECT_GT(mcc(c), 0.8);
  EXPECT_LE(mcc(c), 1.0);
}

TEST(Metrics, IouPrecisionRecall) {
  Confusion c{30, 10, 50, 20};
  EXPECT_DOUBLE_EQ(iou(c), 30.0 / 60.0);
  EXPECT_DOUBLE_EQ(precision(c), 30.0 / 40.0);
  EXPECT_DOUBLE_EQ(recall(c), 30.0 / 50.0);
  EXPECT_DOUBLE_EQ(iou(Confusion{0, 0, 10, 0}), 1.0);  // both empty
  EXPECT_DOUBLE_EQ(iou(Confusion{0, 5, 10, 0}), 0.0);
  EXPECT_DOUBLE_EQ(precision(Confusion{0, 0, 10, 5}), 0.0);
  EXPECT_DOUBLE_EQ(recall(Confusion{0, 5, 10, 0}), 0.0);
}

TEST(Metrics, ObjectErrorsHandWorkedExample) {
  cv::Mat t(12, 20, CV_8UC1, cv::Scalar(0)), p(12, 20, CV_8UC1, cv::Scalar(0));
  t(cv::Rect(1, 1, 4, 4)).setTo(255);  // A: found, overlapping by 3x3
  t(cv::Rect(8, 1, 3, 3)).setTo(1);    // B: missed (any non-zero value is foreground)
  t.at<std::uint8_t>(1, 15) = t.at<std::uint8_t>(2, 16) = 255;  // C: one object (diagonal)
  p(cv::Rect(2, 2, 4, 4)).setTo(255);  // on A: 9 true, 7 false positives
  p.at<std::uint8_t>(1, 15) = 7;       // on C: 1 of its 2 pixels
  p(cv::Rect(14, 8, 4, 2)).setTo(255); // F: false, 8 pixels ...
  p.at<std::uint8_t>(10, 18) = 255;    // ... and a ninth touching it diagonally
  const ObjectErrors e = objectErrors(p, t);
  EXPECT_EQ(e.truthObjects, 3);
  EXPECT_EQ(e.missedObjects, 1);
  EXPECT_EQ(e.predictedObjects, 3);
  EXPECT_EQ(e.falseObjects, 1);
  auto same = [](const Confusion& c, std::int64_t tp, std::int64_t fp, std::int64_t tn, std::int64_t fn) {
    return c.tp == tp && c.fp == fp && c.tn == tn && c.fn == fn;
  };
  EXPECT_TRUE(same(e.pixels, 10, 16, 197, 17));
  EXPECT_TRUE(same(e.withoutFalse, 10, 7, 206, 17));     // F's 9 pixels gone
  EXPECT_TRUE(same(e.boundariesOnly, 19, 7, 206, 8));    // B's 9 pixels found
  ObjectErrors sum;
  sum += e;
  sum += e;
  EXPECT_EQ(sum.missedObjects, 2);
  EXPECT_EQ(sum.falseObjects, 2);
  EXPECT_EQ(sum.boundariesOnly.tp, 38);
  // A perfect prediction has no error of any kind; an empty one misses every object.
  const ObjectErrors perfect = objectErrors(t, t);
  EXPECT_EQ(perfect.missedObjects + perfect.falseObjects, 0);
  EXPECT_EQ(perfect.predictedObjects, 3);
  EXPECT_DOUBLE_EQ(mcc(perfect.pixels), 1.0);
  const ObjectErrors none = objectErrors(cv::Mat::zeros(t.size(), CV_8UC1), t);
  EXPECT_EQ(none.missedObjects, 3);
  EXPECT_EQ(none.predictedObjects, 0);
  EXPECT_DOUBLE_EQ(mcc(none.boundariesOnly), 1.0);  // every object added: the truth itself
}

TEST(Metrics, ObjectErrorsOnRandomMasks) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 40; ++trial) {
    const cv::Mat t = randomBlobs(rng, {64, 48}, 1 + trial % 6, false);
    // Every other prediction is sparse noise: many one- and few-pixel objects.
    const cv::Mat p = trial % 2 ? randomNoise(rng, {64, 48}, 0.03)
                                : randomBlobs(rng, {64, 48}, 1 + trial % 5, trial % 3 == 0);
    const ObjectErrors e = objectErrors(p, t);
    // Recounted another way: a truth object is missed when masking the prediction with it
    // leaves nothing, a predicted object false when masking the truth with it does.
    auto count = [](const cv::Mat& of, const cv::Mat& other, int& objects) {
      cv::Mat labels;
      objects = cv::connectedComponents(of != 0, labels, 8, CV_32S) - 1;
      int without = 0;
      for (int l = 1; l <= objects; ++l) without += cv::countNonZero((labels == l) & (other != 0)) == 0;
      return without;
    };
    int truthObjects = 0, predictedObjects = 0;
    EXPECT_EQ(e.missedObjects, count(t, p, truthObjects));
    EXPECT_EQ(e.falseObjects, count(p, t, predictedObjects));
    EXPECT_EQ(e.truthObjects, truthObjects);
    EXPECT_EQ(e.predictedObjects, predictedObjects);
    const Confusion c = confusion(p, t);
    EXPECT_EQ(e.pixels.tp, c.tp);
    EXPECT_EQ(e.pixels.fp, c.fp);
    // Removing false objects only removes false positives; adding missed ones only true positives.
    EXPECT_EQ(e.withoutFalse.tp, c.tp);
    EXPECT_EQ(e.withoutFalse.fn, c.fn);
    EXPECT_LE(e.withoutFalse.fp, c.fp);
    EXPECT_EQ(e.boundariesOnly.fp, e.withoutFalse.fp);
    EXPECT_EQ(e.boundariesOnly.tp + e.boundariesOnly.fn, c.tp + c.fn);
    EXPECT_EQ(e.falseObjects == 0, e.withoutFalse.fp == c.fp);
    EXPECT_EQ(e.missedObjects == 0, e.boundariesOnly.tp == c.tp);
    EXPECT_LE(mcc(e.pixels), mcc(e.withoutFalse) + 1e-12);
    EXPECT_LE(mcc(e.withoutFalse), mcc(e.boundariesOnly) + 1e-12);
  }
}

TEST(Overlay, ConfusionColours) {
  cv::Mat img(1, 4, CV_8UC1, cv::Scalar(100));
  cv::Mat p = (cv::Mat_<std::uint8_t>(1, 4) << 255, 255, 0, 0);
  cv::Mat t = (cv::Mat_<std::uint8_t>(1, 4) << 255, 0, 255, 0);
  cv::Mat o = confusionOverlay(img, p, t);
  ASSERT_EQ(o.type(), CV_8UC3);
  auto px = [&](int x) { return o.at<cv::Vec3b>(0, x); };
  EXPECT_GT(px(0)[1], px(0)[0]);  // tp green
  EXPECT_GT(px(0)[1], px(0)[2]);
  EXPECT_GT(px(1)[0], px(1)[1]);  // fp blue
  EXPECT_GT(px(1)[0], px(1)[2]);
  EXPECT_GT(px(2)[2], px(2)[0]);  // fn red
  EXPECT_GT(px(2)[2], px(2)[1]);
  EXPECT_EQ(px(3), cv::Vec3b(100, 100, 100));  // tn: grey image untouched
  cv::Mat noTruth = confusionOverlay(img, p, cv::Mat());
  EXPECT_GT(noTruth.at<cv::Vec3b>(0, 1)[1], noTruth.at<cv::Vec3b>(0, 1)[0]);
}

TEST(Overlay, MaskOverlayBlends) {
  cv::Mat img(2, 2, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::Mat m = (cv::Mat_<std::uint8_t>(2, 2) << 255, 0, 0, 0);
  cv::Mat o = maskOverlay(img, m, cv::Scalar(0, 200, 0), 0.5);
  EXPECT_EQ(o.at<cv::Vec3b>(0, 0), cv::Vec3b(0, 100, 0));
  EXPECT_EQ(o.at<cv::Vec3b>(1, 1), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(img.at<cv::Vec3b>(0, 0), cv::Vec3b(0, 0, 0));  // input not modified
}

TEST(Rle, HandWorkedExample) {
  // 2x4 mask, rows: 0 1 0 1 / 1 0 0 0. Column-major: 0 1 | 1 0 | 0 0 | 1 0
  // -> runs 0:1, 1:2, 0:3, 1:1, 0:1 -> counts [1, 2, 3, 1, 1].
  cv::Mat m = (cv::Mat_<std::uint8_t>(2, 4) << 0, 1, 0, 1, 1, 0, 0, 0);
  Rle r = encodeRle(m);
  EXPECT_EQ(r.height, 2);
  EXPECT_EQ(r.width, 4);
  EXPECT_EQ(r.counts, (std::vector<std::uint32_t>{1, 2, 3, 1, 1}));
  // String: 1 -> '1', 2 -> '2', 3 -> '3', then deltas 1-2 = -1 -> 'O', 1-3 = -2 -> 'N'.
  EXPECT_EQ(rleToString(r), "123ON");
  auto back = rleFromString("123ON", 2, 4);
  ASSERT_TRUE(back.ok()) << back.message();
  EXPECT_EQ(back.value().counts, r.counts);
  auto decoded = decodeRle(back.value());
  ASSERT_TRUE(decoded.ok());
  EXPECT_TRUE(samePixels(decoded.value(), m * 255));
}

TEST(Rle, MultiCharacterNumbers) {
  // 40 = 0b01000: low 5 bits 8 with a continuation (0x20) -> 8 + 32 + 48 = 'X', then 1 -> '1'.
  Rle r{1, 41, {40, 1}};
  EXPECT_EQ(rleToString(r), "X11");
  auto back = rleFromString("X11", 1, 41);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back.value().counts, r.counts);
}

TEST(Rle, EdgeCases) {
  cv::Mat empty(3, 3, CV_8UC1, cv::Scalar(0));
  EXPECT_EQ(encodeRle(empty).counts, (std::vector<std::uint32_t>{9}));
  cv::Mat full(3, 3, CV_8UC1, cv::Scalar(255));
  EXPECT_EQ(encodeRle(full).counts, (std::vector<std::uint32_t>{0, 9}));
  auto d = decodeRle(encodeRle(full));
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(cv::countNonZero(d.value()), 9);
}

TEST(Rle, RandomRoundTrips) {
  std::mt19937 rng(7);
  for (int i = 0; i < 30; ++i) {
    std::uniform_int_distribution<int> side(1, 70);
    const cv::Size size(side(rng), side(rng));
    cv::Mat m = i % 2 ? randomNoise(rng, size, 0.3) : randomBlobs(rng, size, 4, true);
    Rle r = encodeRle(m);
    std::uint64_t sum = 0;
    for (auto c : r.counts) sum += c;
    EXPECT_EQ(sum, static_cast<std::uint64_t>(size.area()));
    auto s = rleFromString(rleToString(r), size.height, size.width);
    ASSERT_TRUE(s.ok()) << s.message();
    EXPECT_EQ(s.value().counts, r.counts);
    auto d = decodeRle(s.value());
    ASSERT_TRUE(d.ok());
    EXPECT_TRUE(samePixels(d.value(), m));
  }
}

TEST(Rle, Errors) {
  EXPECT_EQ(decodeRle(Rle{2, 2, {1, 2}}).message(),
            "rle counts add up to 3 pixels but the mask is 2x2 (4 pixels)");
  EXPECT_FALSE(rleFromString("123ON", 3, 3).ok());
  EXPECT_NE(rleFromString("1 2", 1, 3).message().find("invalid character ' '"),
            std::string::npos);
  EXPECT_NE(rleFromString("X", 1, 8).message().find("ends inside a number"), std::string::npos);
  EXPECT_FALSE(rleFromString("1", -1, 1).ok());
}

TEST(Polygons, SquareHasFourCorners) {
  cv::Mat m(10, 10, CV_8UC1, cv::Scalar(0));
  m(cv::Rect(2, 3, 4, 5)).setTo(255);
  auto polys = maskPolygons(m);
  ASSERT_EQ(polys.size(), 1u);
  ASSERT_EQ(polys[0].size(), 8u);
  double minX = 1e9, maxX = -1, minY = 1e9, maxY = -1;
  for (std::size_t k = 0; k < polys[0].size(); k += 2) {
    minX = std::min(minX, polys[0][k]);
    maxX = std::max(maxX, polys[0][k]);
    minY = std::min(minY, polys[0][k + 1]);
    maxY = std::max(maxY, polys[0][k + 1]);
  }
  EXPECT_EQ(minX, 2);
  EXPECT_EQ(maxX, 6);
  EXPECT_EQ(minY, 3);
  EXPECT_EQ(maxY, 8);
}

TEST(Polygons, RingHasOuterAndHole) {
  cv::Mat m(20, 20, CV_8UC1, cv::Scalar(0));
  m(cv::Rect(2, 2, 12, 12)).setTo(255);
  m(cv::Rect(6, 6, 3, 3)).setTo(0);
  auto polys = maskPolygons(m);
  EXPECT_EQ(polys.size(), 2u);
  auto back = rasterisePolygons(m.size(), polys);
  ASSERT_TRUE(back.ok());
  EXPECT_TRUE(samePixels(back.value(), m));
}

TEST(Polygons, RandomMasksWithHolesRoundTripExactly) {
  std::mt19937 rng(11);
  for (int i = 0; i < 40; ++i) {
    std::uniform_int_distribution<int> side(1, 80);
    const cv::Size size(side(rng), side(rng));
    // Noise masks have 1-px features, diagonal-only contacts and nested holes.
    cv::Mat m = i % 2 ? randomNoise(rng, size, 0.45) : randomBlobs(rng, size, 5, true);
    auto back = rasterisePolygons(size, maskPolygons(m));
    ASSERT_TRUE(back.ok()) << back.message();
    EXPECT_TRUE(samePixels(back.value(), m)) << "mask " << i;
  }
}

TEST(Polygons, RasteriseConventionAndErrors) {
  // Triangle covering the lower-left half of a 4x4 square. Pixel centres on the diagonal lie
  // on the polygon's right edge, which the half-open rule counts as inside: 1+2+3+4 pixels.
  auto tri = rasterisePolygons({4, 4}, {{0, 0, 4, 4, 0, 4}});
  ASSERT_TRUE(tri.ok());
  EXPECT_EQ(cv::countNonZero(tri.value()), 10);
  EXPECT_EQ(tri.value().at<std::uint8_t>(1, 1), 255);
  EXPECT_EQ(tri.value().at<std::uint8_t>(3, 0), 255);
  EXPECT_EQ(tri.value().at<std::uint8_t>(0, 3), 0);
  // Two overlapping squares cancel under even-odd.
  auto xorred = rasterisePolygons({4, 4}, {{0, 0, 4, 0, 4, 4, 0, 4}, {0, 0, 2, 0, 2, 2, 0, 2}});
  ASSERT_TRUE(xorred.ok());
  EXPECT_EQ(cv::countNonZero(xorred.value()), 12);
  // United, the square inside the other is no hole, and two crossing bars make a plus.
  auto united = rasterisePolygons({4, 4}, {{0, 0, 4, 0, 4, 4, 0, 4}, {0, 0, 2, 0, 2, 2, 0, 2}},
                                  PolygonFill::Union);
  ASSERT_TRUE(united.ok());
  EXPECT_EQ(cv::countNonZero(united.value()), 16);
  auto plus = rasterisePolygons({5, 5}, {{2, 0, 3, 0, 3, 5, 2, 5}, {0, 2, 5, 2, 5, 3, 0, 3}},
                                PolygonFill::Union);
  ASSERT_TRUE(plus.ok());
  EXPECT_EQ(cv::countNonZero(plus.value()), 9);
  EXPECT_EQ(plus.value().at<std::uint8_t>(2, 2), 255);
  EXPECT_EQ(rasterisePolygons({5, 5}, {{2, 0, 3, 0, 3, 5, 2, 5}, {0, 2, 5, 2, 5, 3, 0, 3}})
                .value().at<std::uint8_t>(2, 2), 0);  // even-odd: the crossing cancels
  EXPECT_EQ(rasterisePolygons({640, 480}, {{0, 0, 1, 1, 2, 0}, {10, 10, 700, 20, 30, 30}})
                .message(),
            "polygon 2 has point (700, 20) outside the 640x480 image");
  EXPECT_EQ(rasterisePolygons({10, 10}, {{0, 0, 1, 1}}).message(),
            "polygon 1 has 2 points, at least 3 are needed");
  EXPECT_FALSE(rasterisePolygons({10, 10}, {{0, 0, 1, 1, 2}}).ok());
  EXPECT_FALSE(rasterisePolygons({0, 10}, {}).ok());
}

TEST(Files, ReadWriteRoundTrip) {
  const fs::path dir = tempDir("files");
  cv::Mat img(12, 9, CV_8UC3);
  cv::randu(img, 0, 256);
  const std::string png = (dir / "a.png").string();
  ASSERT_TRUE(writePng(png, img).ok());
  auto back = readImage(png);
  ASSERT_TRUE(back.ok()) << back.message();
  EXPECT_TRUE(samePixels(back.value(), img));

  cv::Mat rgba(4, 4, CV_8UC4, cv::Scalar(0, 0, 0, 255));
  rgba.at<cv::Vec4b>(1, 2) = cv::Vec4b(0, 9, 0, 255);
  rgba.at<cv::Vec4b>(2, 2) = cv::Vec4b(0, 9, 0, 0);  // transparent: background
  ASSERT_TRUE(cv::imwrite((dir / "m.png").string(), rgba));
  auto mask = readMask((dir / "m.png").string());
  ASSERT_TRUE(mask.ok()) << mask.message();
  EXPECT_EQ(mask.value().type(), CV_8UC1);
  EXPECT_EQ(cv::countNonZero(mask.value()), 1);
  EXPECT_EQ(mask.value().at<std::uint8_t>(1, 2), 255);
  auto asImage = readImage((dir / "m.png").string());
  ASSERT_TRUE(asImage.ok());
  EXPECT_EQ(asImage.value().type(), CV_8UC3);

  cv::Mat deep(3, 3, CV_16UC1, cv::Scalar(65535));
  ASSERT_TRUE(cv::imwrite((dir / "d.png").string(), deep));
  auto d = readImage((dir / "d.png").string());
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d.value().type(), CV_8UC1);
  EXPECT_EQ(d.value().at<std::uint8_t>(0, 0), 255);
  fs::remove_all(dir);
}

// A camera's JPEG stores its pixels as the sensor saw them and says in EXIF how to turn them
// upright. readImage turns them, as labelme, CVAT and the exported filters' IMREAD_COLOR do:
// upside down (3), masks drawn in another tool would fit the image's size and lie on the wrong
// pixels.
TEST(Files, ReadImageTurnsByExifOrientation) {
  const fs::path dir = tempDir("exif");
  cv::Mat img(24, 40, CV_8UC3);
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) img.at<cv::Vec3b>(y, x) = cv::Vec3b(x * 6, y * 10, 128);
  std::vector<std::uint8_t> jpeg;
  ASSERT_TRUE(cv::imencode(".jpg", img, jpeg, {cv::IMWRITE_JPEG_QUALITY, 95}));
  ASSERT_GT(jpeg.size(), 2u);
  // The pixels as stored, whatever the tag says.
  const cv::Mat stored = cv::imdecode(jpeg, cv::IMREAD_COLOR | cv::IMREAD_IGNORE_ORIENTATION);
  ASSERT_EQ(stored.size(), img.size());

  auto read = [&](std::uint8_t value) {
    const std::string file = (dir / std::to_string(value)).string() + ".jpg";
    const std::vector<std::uint8_t> bytes = handeye::testsupport::withExifOrientation(jpeg, value);
    std::ofstream(file, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()),
                                                 static_cast<std::streamsize>(bytes.size()));
    return readImage(file);
  };
  auto upright = read(1);
  ASSERT_TRUE(upright.ok()) << upright.message();
  EXPECT_TRUE(samePixels(upright.value(), stored));

  cv::Mat expected;
  auto upsideDown = read(3);
  ASSERT_TRUE(upsideDown.ok()) << upsideDown.message();
  cv::rotate(stored, expected, cv::ROTATE_180);
  EXPECT_TRUE(samePixels(upsideDown.value(), expected));
  EXPECT_FALSE(samePixels(upsideDown.value(), stored));

  auto onItsSide = read(6);  // the 0th row is the right-hand side: turn 90 degrees clockwise
  ASSERT_TRUE(onItsSide.ok()) << onItsSide.message();
  ASSERT_EQ(onItsSide.value().size(), cv::Size(24, 40));
  cv::rotate(stored, expected, cv::ROTATE_90_CLOCKWISE);
  EXPECT_TRUE(samePixels(onItsSide.value(), expected));
  // The exported filters read their images with IMREAD_COLOR: the same pixels.
  EXPECT_TRUE(samePixels(onItsSide.value(),
                         cv::imread((dir / "6.jpg").string(), cv::IMREAD_COLOR)));
  fs::remove_all(dir);
}

// Hand masks of several public datasets come as JPEG. Its compression rings around every edge,
// and "any non-zero" grew each object by a halo; a JPEG mask is cut at half its brightest,
// while a PNG keeps every non-zero value (0/1 label images).
TEST(Files, JpegMasksAreCutAtHalfTheirBrightest) {
  const fs::path dir = tempDir("jpegmask");
  cv::Mat truth(120, 160, CV_8UC1, cv::Scalar(0));
  cv::ellipse(truth, {75, 60}, {35, 30}, 0, 0, 360, 255, cv::FILLED);
  cv::rectangle(truth, {120, 10}, {150, 30}, 255, cv::FILLED);
  const int area = cv::countNonZero(truth);
  ASSERT_TRUE(cv::imwrite((dir / "m.jpg").string(), truth, {cv::IMWRITE_JPEG_QUALITY, 90}));
  const cv::Mat decoded = cv::imread((dir / "m.jpg").string(), cv::IMREAD_UNCHANGED);
  ASSERT_GT(cv::countNonZero(decoded), area + area / 20);  // the halo "any non-zero" took in
  auto jpeg = readMask((dir / "m.jpg").string());
  ASSERT_TRUE(jpeg.ok()) << jpeg.message();
  cv::Mat wrong;
  cv::bitwise_xor(jpeg.value(), truth, wrong);
  EXPECT_LT(cv::countNonZero(wrong), area / 100) << cv::countNonZero(wrong) << " of " << area;

  // A 0/1 label image saved as JPEG is cut at half its brightest value, not emptied.
  ASSERT_TRUE(cv::imwrite((dir / "labels.jpg").string(), truth / 255, {cv::IMWRITE_JPEG_QUALITY, 100}));
  auto small = readMask((dir / "labels.jpg").string());
  ASSERT_TRUE(small.ok()) << small.message();
  cv::bitwise_xor(small.value(), truth, wrong);
  EXPECT_LT(cv::countNonZero(wrong), area / 10) << cv::countNonZero(wrong) << " of " << area;

  cv::Mat labels = truth / 255;  // 0/1
  ASSERT_TRUE(cv::imwrite((dir / "m.png").string(), labels));
  auto png = readMask((dir / "m.png").string());
  ASSERT_TRUE(png.ok()) << png.message();
  EXPECT_TRUE(samePixels(png.value(), truth));
  fs::remove_all(dir);
}

namespace {

// A palette PNG (colour type 3, 8 bits), as Pascal VOC, labelme2voc and imgviz write label
// images: zlib stored blocks (no compression) keep this free of a zlib dependency.
std::uint32_t crc32Of(const std::string& bytes) {
  std::uint32_t c = 0xffffffffu;
  for (unsigned char b : bytes) {
    c ^= b;
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
  }
  return c ^ 0xffffffffu;
}
std::string be32(std::uint32_t v) {
  return {char(v >> 24), char((v >> 16) & 0xff), char((v >> 8) & 0xff), char(v & 0xff)};
}
std::string pngChunk(const std::string& type, const std::string& data) {
  return be32(static_cast<std::uint32_t>(data.size())) + type + data + be32(crc32Of(type + data));
}
void writePalettePng(const fs::path& file, const cv::Mat& indices, const std::vector<cv::Vec3b>& rgb) {
  std::string raw;
  for (int y = 0; y < indices.rows; ++y) {
    raw += '\0';  // filter type none
    raw.append(reinterpret_cast<const char*>(indices.ptr<std::uint8_t>(y)), indices.cols);
  }
  std::string z = "\x78\x01";
  for (std::size_t at = 0; at < raw.size(); at += 65535) {
    const std::size_t n = std::min<std::size_t>(65535, raw.size() - at);
    z += char(at + n == raw.size() ? 1 : 0);
    z += char(n & 0xff);
    z += char(n >> 8);
    z += char(~n & 0xff);
    z += char((~n >> 8) & 0xff);
    z += raw.substr(at, n);
  }
  std::uint32_t a = 1, b = 0;
  for (unsigned char ch : raw) {
    a = (a + ch) % 65521;
    b = (b + a) % 65521;
  }
  z += be32((b << 16) | a);
  std::string ihdr = be32(static_cast<std::uint32_t>(indices.cols)) + be32(static_cast<std::uint32_t>(indices.rows));
  ihdr += std::string{8, 3, 0, 0, 0};
  std::string plte;
  for (const cv::Vec3b& c : rgb) plte += std::string{char(c[0]), char(c[1]), char(c[2])};
  std::ofstream(file, std::ios::binary) << "\x89PNG\r\n\x1a\n" + pngChunk("IHDR", ihdr) + pngChunk("PLTE", plte) +
                                               pngChunk("IDAT", z) + pngChunk("IEND", "");
}

MaskValues labelsFrom(const std::string& text) {
  auto v = parseMaskValues(text);
  EXPECT_TRUE(v.ok()) << v.message();
  return v.ok() ? v.value() : MaskValues{};
}

}  // namespace

// Label images (ilastik, CVAT, Pascal VOC, labelme2voc) hold several classes in one file.
// "Any non-zero" merged them (and, for ilastik's 1/2 export with no zeros, labelled every
// pixel); such a file is refused until its class's labels are chosen.
TEST(Files, LabelImagesAreReadByTheirChosenLabels) {
  const fs::path dir = tempDir("labels");
  cv::Mat grey(40, 60, CV_8UC1, cv::Scalar(0));
  grey(cv::Rect(0, 0, 20, 40)).setTo(1);
  grey(cv::Rect(20, 0, 10, 40)).setTo(2);
  const std::string greyFile = (dir / "grey.png").string();
  ASSERT_TRUE(cv::imwrite(greyFile, grey));
  auto refused = readMask(greyFile);
  EXPECT_EQ(refused.message(), "mask '" + greyFile + "' holds several labels: 1 (800 px), 2 (400 px): choose the "
                               "class's labels ('1', '1,2' or '#rrggbb'), or 'any' to take every non-zero pixel");
  cv::Mat expected;
  cv::compare(grey, 2, expected, cv::CMP_EQ);
  auto two = readMask(greyFile, labelsFrom("2"));
  ASSERT_TRUE(two.ok()) << two.message();
  EXPECT_TRUE(samePixels(two.value(), expected));
  cv::compare(grey, 0, expected, cv::CMP_NE);
  EXPECT_TRUE(samePixels(readMask(greyFile, labelsFrom("1, 2")).value(), expected));
  EXPECT_TRUE(samePixels(readMask(greyFile, labelsFrom("any")).value(), expected));
  EXPECT_TRUE(samePixels(readMask(greyFile, labelsFrom("#020202")).value(), two.value()));  // a grey colour
  EXPECT_EQ(cv::countNonZero(readMask(greyFile, labelsFrom("9")).value()), 0);
  EXPECT_EQ(readMask(greyFile, labelsFrom("#ff0000")).message(),
            "mask '" + greyFile + "' is a grey image: name its labels as values (its largest: 1 (800 px), 2 (400 px))");

  // A soft-edged 0/255 mask (a blurred brush) is one label with its edges, not a label image.
  cv::Mat soft(120, 160, CV_8UC1, cv::Scalar(0));
  cv::circle(soft, {80, 60}, 40, 255, cv::FILLED);
  cv::GaussianBlur(soft, soft, {0, 0}, 2.0);
  const std::string softFile = (dir / "soft.png").string();
  ASSERT_TRUE(cv::imwrite(softFile, soft));
  auto softMask = readMask(softFile);
  ASSERT_TRUE(softMask.ok()) << softMask.message();
  cv::compare(soft, 0, expected, cv::CMP_NE);
  EXPECT_TRUE(samePixels(softMask.value(), expected));
  // Nor is a 0/255 mask halved with area interpolation (edge values 64, 128, 191), nor an
  // image of many instance ids, whose union is the class.
  cv::Mat sharp(240, 320, CV_8UC1, cv::Scalar(0)), halved;
  cv::circle(sharp, {150, 110}, 70, 255, cv::FILLED);
  cv::rectangle(sharp, {10, 10}, {60, 200}, 255, cv::FILLED);
  cv::resize(sharp, halved, {}, 0.5, 0.5, cv::INTER_AREA);
  const std::string halvedFile = (dir / "halved.png").string();
  ASSERT_TRUE(cv::imwrite(halvedFile, halved));
  auto halvedMask = readMask(halvedFile);
  ASSERT_TRUE(halvedMask.ok()) << halvedMask.message();
  cv::compare(halved, 0, expected, cv::CMP_NE);
  EXPECT_TRUE(samePixels(halvedMask.value(), expected));
  cv::Mat ids(100, 100, CV_16UC1, cv::Scalar(0));
  for (int i = 0; i < 100; ++i) ids(cv::Rect(10 * (i % 10), 10 * (i / 10), 8, 8)).setTo(i + 1);
  const std::string idsFile = (dir / "ids.png").string();
  ASSERT_TRUE(cv::imwrite(idsFile, ids));
  auto idsMask = readMask(idsFile);
  ASSERT_TRUE(idsMask.ok()) << idsMask.message();
  EXPECT_EQ(cv::countNonZero(idsMask.value()), 100 * 64);

  // 16-bit values.
  cv::Mat deep(30, 30, CV_16UC1, cv::Scalar(0));
  deep(cv::Rect(0, 0, 10, 30)).setTo(1000);
  deep(cv::Rect(10, 0, 10, 30)).setTo(2000);
  const std::string deepFile = (dir / "deep.png").string();
  ASSERT_TRUE(cv::imwrite(deepFile, deep));
  EXPECT_FALSE(readMask(deepFile).ok());
  cv::compare(deep, 2000, expected, cv::CMP_EQ);
  EXPECT_TRUE(samePixels(readMask(deepFile, labelsFrom("2000")).value(), expected));

  // A colour label image (CVAT's segmentation masks): chosen by colour; a transparent pixel
  // of that colour stays background.
  cv::Mat colour(40, 60, CV_8UC4, cv::Scalar(0, 0, 0, 255));
  colour(cv::Rect(0, 0, 30, 40)).setTo(cv::Scalar(83, 50, 250, 255));   // #fa3253 (BGRA)
  colour(cv::Rect(30, 0, 30, 40)).setTo(cv::Scalar(255, 221, 51, 255)); // #33ddff
  colour(cv::Rect(0, 0, 5, 5)).setTo(cv::Scalar(83, 50, 250, 0));
  const std::string colourFile = (dir / "colour.png").string();
  ASSERT_TRUE(cv::imwrite(colourFile, colour));
  EXPECT_EQ(readMask(colourFile).message(),
            "mask '" + colourFile + "' holds several labels: #33ddff (1200 px), #fa3253 (1175 px): choose the "
                                    "class's labels ('1', '1,2' or '#rrggbb'), or 'any' to take every non-zero pixel");
  auto red = readMask(colourFile, labelsFrom("#FA3253"));
  ASSERT_TRUE(red.ok()) << red.message();
  expected = cv::Mat::zeros(40, 60, CV_8UC1);
  expected(cv::Rect(0, 0, 30, 40)).setTo(255);
  expected(cv::Rect(0, 0, 5, 5)).setTo(0);
  EXPECT_TRUE(samePixels(red.value(), expected));
  EXPECT_EQ(readMask(colourFile, labelsFrom("1")).message(),
            "mask '" + colourFile + "' is a colour image: name its labels as colours (its largest: #33ddff (1200 px), "
                                    "#fa3253 (1175 px))");

  // A Pascal VOC palette PNG: index 15 (person) and 255 (the void band around it).
  cv::Mat indices(40, 60, CV_8UC1, cv::Scalar(0));
  cv::rectangle(indices, {10, 10}, {40, 30}, 255, 3);
  indices(cv::Rect(12, 12, 27, 17)).setTo(15);
  std::vector<cv::Vec3b> palette(256, cv::Vec3b(0, 0, 0));
  for (int i = 1; i < 256; ++i) palette[i] = cv::Vec3b(std::uint8_t(i), std::uint8_t(3 * i), std::uint8_t(7 * i));
  palette[15] = cv::Vec3b(192, 128, 128);
  palette[255] = cv::Vec3b(224, 224, 192);
  const std::string vocFile = (dir / "voc.png").string();
  writePalettePng(vocFile, indices, palette);
  auto voc = readMask(vocFile);
  ASSERT_FALSE(voc.ok());
  EXPECT_NE(voc.message().find("15 (#c08080) (459 px)"), std::string::npos) << voc.message();
  EXPECT_NE(voc.message().find("255 (#e0e0c0)"), std::string::npos) << voc.message();
  auto person = readMask(vocFile, labelsFrom("15"));
  ASSERT_TRUE(person.ok()) << person.message();
  cv::compare(indices, 15, expected, cv::CMP_EQ);
  EXPECT_TRUE(samePixels(person.value(), expected));
  EXPECT_EQ(readMask(vocFile, labelsFrom("300")).message(),
            "mask '" + vocFile + "' has no palette index 300 (its palette has 256 entries)");
  palette[16] = palette[15];
  writePalettePng(vocFile, indices, palette);
  EXPECT_EQ(readMask(vocFile, labelsFrom("15")).message(),
            "mask '" + vocFile + "': palette indices 15 and 16 have one colour (#c08080), so their pixels cannot "
                                 "be told apart");

  // Values and colours need a lossless file.
  const std::string jpegFile = (dir / "grey.jpg").string();
  ASSERT_TRUE(cv::imwrite(jpegFile, grey * 100));
  EXPECT_NE(readMask(jpegFile, labelsFrom("100")).message().find("is a JPEG"), std::string::npos);
  EXPECT_TRUE(readMask(jpegFile).ok());
  fs::remove_all(dir);
}

TEST(Files, MaskValuesParse) {
  EXPECT_EQ(labelsFrom("").kind, MaskValues::Kind::Auto);
  EXPECT_EQ(labelsFrom(" Auto ").kind, MaskValues::Kind::Auto);
  EXPECT_EQ(labelsFrom("any").kind, MaskValues::Kind::AnyNonZero);
  EXPECT_EQ(maskValuesText(labelsFrom("1, 2,65535")), "1,2,65535");
  EXPECT_EQ(maskValuesText(labelsFrom("#FA3253,#00ff00")), "#fa3253,#00ff00");
  EXPECT_EQ(parseMaskValues("#12").message(), "label '#12' is not a colour #rrggbb");
  EXPECT_EQ(parseMaskValues("1,,2").message(), "labels '1,,2' have an empty item (write '1,2' or '#800000,#00ff00')");
  EXPECT_EQ(parseMaskValues("65536").message(), "label '65536' is neither a value in [0, 65535] nor a colour #rrggbb");
  EXPECT_EQ(parseMaskValues("-1").message(), "label '-1' is neither a value in [0, 65535] nor a colour #rrggbb");
  EXPECT_EQ(parseMaskValues("1,#ff0000").message(), "labels '1,#ff0000' mix values and colours: a file holds one or the other");
}

// The size importers check before decoding: read from the header of each format handeye
// writes or reads most (PNG, JPEG baseline and progressive, with EXIF before the frame, BMP
// bottom-up and top-down, TIFF), from a file and from bytes; nothing for what it cannot parse.
TEST(Files, DeclaredSizeIsReadWithoutDecoding) {
  const fs::path dir = tempDir("declared");
  cv::Mat colour(23, 37, CV_8UC3), grey(23, 37, CV_8UC1);
  cv::randu(colour, 0, 256);
  cv::randu(grey, 0, 256);
  auto bytesOf = [](const std::string& file) {
    std::ifstream in(file, std::ios::binary);
    return std::vector<std::uint8_t>((std::istreambuf_iterator<char>(in)), {});
  };
  auto write = [&](const std::string& name, const std::vector<std::uint8_t>& bytes) {
    const std::string file = (dir / name).string();
    std::ofstream(file, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()),
                                                 static_cast<std::streamsize>(bytes.size()));
    return file;
  };
  const cv::Size expected(37, 23);
  for (const char* ext : {".png", ".jpg", ".bmp", ".tif"}) {
    for (const cv::Mat& m : {colour, grey}) {
      const std::string file = (dir / (std::string("a") + ext)).string();
      ASSERT_TRUE(cv::imwrite(file, m));
      EXPECT_EQ(declaredSize(file), std::optional<cv::Size>(expected)) << ext << " " << m.channels();
      const std::vector<std::uint8_t> bytes = bytesOf(file);
      EXPECT_EQ(declaredSize(bytes.data(), bytes.size()), std::optional<cv::Size>(expected)) << ext;
      // Cut short inside the header: nothing (imread then says the file does not decode).
      EXPECT_FALSE(declaredSize(bytes.data(), std::min<std::size_t>(bytes.size(), 12)).has_value()) << ext;
    }
  }
  std::vector<std::uint8_t> jpeg;
  ASSERT_TRUE(cv::imencode(".jpg", colour, jpeg, {cv::IMWRITE_JPEG_PROGRESSIVE, 1}));
  EXPECT_EQ(declaredSize(write("p.jpg", jpeg)), std::optional<cv::Size>(expected));  // SOF2
  const std::vector<std::uint8_t> exif = handeye::testsupport::withExifOrientation(jpeg, 6);
  EXPECT_EQ(declaredSize(write("e.jpg", exif)), std::optional<cv::Size>(expected));  // as stored
  // A small file that declares 60000x50000 pixels: the header says so, imread cannot decode it.
  const std::string huge = write("huge.jpg", handeye::testsupport::withDeclaredSize(jpeg, 60000, 50000));
  EXPECT_EQ(declaredSize(huge), std::optional<cv::Size>(cv::Size(60000, 50000)));
  EXPECT_LT(fs::file_size(huge), 4000u);
  EXPECT_EQ(readImage(huge).message(), "image '" + huge + "' declares 60000x50000 pixels, more than the 2^30 OpenCV decodes");
  // Bytes that are no marker between two segments: libjpeg skips them ("extraneous bytes before
  // marker") and decodes the image, so the header reader skips them too (the fuzzer's 632-byte
  // mask that declared 12066x14895 pixels had them; before, its size went unread and decoding it
  // allocated 1.3 GB).
  std::vector<std::uint8_t> junk = jpeg;
  const std::size_t afterApp0 = 4 + ((std::size_t(junk[4]) << 8) | junk[5]);
  junk.insert(junk.begin() + static_cast<std::ptrdiff_t>(afterApp0), {0x12, 0x34, 0x00, 0x56});
  const std::string junkFile = write("junk.jpg", junk);
  EXPECT_EQ(cv::imread(junkFile, cv::IMREAD_UNCHANGED).size(), expected);  // the decoder reads it
  EXPECT_EQ(declaredSize(junkFile), std::optional<cv::Size>(expected));
  // A top-down BMP (negative height) is as large as a bottom-up one.
  std::vector<std::uint8_t> bmp;
  ASSERT_TRUE(cv::imencode(".bmp", colour, bmp));
  const std::int32_t down = -23;
  std::memcpy(bmp.data() + 22, &down, 4);
  EXPECT_EQ(declaredSize(bmp.data(), bmp.size()), std::optional<cv::Size>(expected));
  // What it does not parse.
  const std::string text = write("t.png", {'n', 'o', 't', ' ', 'a', 'n', ' ', 'i', 'm', 'a', 'g', 'e'});
  EXPECT_FALSE(declaredSize(text).has_value());
  EXPECT_FALSE(declaredSize((dir / "missing.png").string()).has_value());
  std::vector<std::uint8_t> pgm;
  ASSERT_TRUE(cv::imencode(".pgm", grey, pgm));
  EXPECT_FALSE(declaredSize(pgm.data(), pgm.size()).has_value());
  fs::remove_all(dir);
}

TEST(Files, Errors) {
  const fs::path dir = tempDir("errors");
  const std::string bad = (dir / "b.png").string();
  std::ofstream(bad) << "not a png";
  EXPECT_EQ(readImage(bad).message(), "image '" + bad + "' does not decode");
  EXPECT_EQ(readMask(bad).message(), "mask '" + bad + "' does not decode");
  const std::string missing = (dir / "none.png").string();
  EXPECT_EQ(readImage(missing).message(), "image '" + missing + "' does not exist");
  EXPECT_NE(readImage(dir.string()).message().find("is a folder"), std::string::npos);
  const std::string unwritable = (dir / "no" / "such" / "x.png").string();
  EXPECT_EQ(writePng(unwritable, cv::Mat(2, 2, CV_8UC1, cv::Scalar(0))).message().rfind(
                "cannot write '" + unwritable + "': ", 0),
            0u);
  EXPECT_FALSE(writePng((dir / "e.png").string(), cv::Mat()).ok());
  fs::remove_all(dir);
}
