// Tests of the CGP-IP function set (core/cgp/runtime): the reference table agrees with the code,
// every function is total (finite, right size / type, no throw) over Table II's parameter
// ranges and extreme inputs, results are deterministic, and many functions mean what the
// table says.

#include "cgpruntime.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

using cgprt::Params;

// ---- helpers ------------------------------------------------------------------------------

cv::Mat randomImage(int rows, int cols, double lo, double hi, std::uint64_t seed) {
  cv::Mat m(rows, cols, CV_32FC1);
  cv::RNG rng(seed);
  rng.fill(m, cv::RNG::UNIFORM, lo, hi);
  return m;
}

// A scene with structure (blobs, a gradient, noise), so detectors find something.
cv::Mat sceneImage(int rows, int cols, int shift = 0) {
  cv::Mat img(rows, cols, CV_32FC1);
  for (int y = 0; y < rows; ++y)
    for (int x = 0; x < cols; ++x) img.at<float>(y, x) = float(x + y) * 0.3f;
  cv::circle(img, cv::Point(cols / 3 + shift, rows / 2), std::max(2, rows / 8),
             cv::Scalar::all(230), cv::FILLED);
  cv::circle(img, cv::Point(2 * cols / 3 + shift, rows / 3), std::max(2, rows / 10),
             cv::Scalar::all(20), cv::FILLED);
  cv::rectangle(img, cv::Rect(cols / 2 + shift, 2 * rows / 3, cols / 5, rows / 6),
                cv::Scalar::all(180), cv::FILLED);
  img += randomImage(rows, cols, -6.0, 6.0, 7);
  return img;
}

cv::Mat constantImage(int rows, int cols, float v) { return cv::Mat(rows, cols, CV_32FC1, v); }

bool allFiniteInLimit(const cv::Mat& m) {
  for (int y = 0; y < m.rows; ++y) {
    const float* p = m.ptr<float>(y);
    for (int x = 0; x < m.cols; ++x)
      if (!std::isfinite(p[x]) || std::abs(p[x]) > cgprt::kLimit) return false;
  }
  return true;
}

bool bitIdentical(const cv::Mat& x, const cv::Mat& y) {
  if (x.size() != y.size() || x.type() != y.type()) return false;
  for (int r = 0; r < x.rows; ++r)
    if (std::memcmp(x.ptr(r), y.ptr(r), x.cols * x.elemSize()) != 0) return false;
  return true;
}

double maxAbsDiff(const cv::Mat& x, const cv::Mat& y) { return cv::norm(x, y, cv::NORM_INF); }

cv::Mat run(const char* name, const cv::Mat& a, const cv::Mat& b, const Params& p) {
  const int i = cgprt::findFunction(name);
  EXPECT_GE(i, 0) << name;
  cv::Mat dst;
  cgprt::Scratch s;
  if (i >= 0) cgprt::apply(i, a, b, p, dst, s);
  return dst;
}
cv::Mat run(const char* name, const cv::Mat& a, const Params& p = {}) {
  return run(name, a, a, p);
}

std::vector<int> kernelIndices() {
  std::vector<int> v;
  for (int i = 0; i < cgprt::functionCount(); ++i)
    if (cgprt::functions()[i].kernel) v.push_back(i);
  return v;
}

// All extremes of Table II ranges (p1, p2 in {-16, 0, 16}, gf in {0, 16}, go in {-8, 0, 8})
// with the p0 values cycled through, p0 extremes with the other genes at neutral and
// extreme values, and seeded random genes.
std::vector<Params> parameterGrid() {
  const std::vector<double> p0s = {-1e6, -16, -1, 0, 0.5, 1, 16, 1e6};
  std::vector<Params> grid;
  std::size_t k = 0;
  for (int p1 : {-16, 0, 16})
    for (int p2 : {-16, 0, 16})
      for (int gf : {0, 16})
        for (int go : {-8, 0, 8})
          grid.push_back({p0s[k++ % p0s.size()], p1, p2, gf, go});
  for (double p0 : p0s) {
    grid.push_back({p0, 1, -1, 8, 1});
    grid.push_back({p0, -16, 16, 16, -8});
  }
  cv::RNG rng(12345);
  for (int i = 0; i < 12; ++i)
    grid.push_back({rng.uniform(-50.0, 50.0), rng.uniform(-16, 17), rng.uniform(-16, 17),
                    rng.uniform(0, 17), rng.uniform(-8, 9)});
  return grid;
}

struct NamedImage {
  std::string what;
  cv::Mat a, b;
};

std::vector<NamedImage> inputGrid() {
  std::vector<NamedImage> v;
  v.push_back({"random 48x64", randomImage(48, 64, 0, 255, 1), randomImage(48, 64, 0, 255, 2)});
  v.push_back({"scene 60x80", sceneImage(60, 80), sceneImage(60, 80, 2)});
  v.push_back({"zeros", constantImage(40, 50, 0), constantImage(40, 50, 0)});
  v.push_back({"constant 7", constantImage(40, 50, 7), constantImage(40, 50, 7)});
  v.push_back({"+1e6", constantImage(40, 50, 1e6f), constantImage(40, 50, 1e6f)});
  v.push_back({"-1e6", constantImage(40, 50, -1e6f), constantImage(40, 50, 1e6f)});
  v.push_back({"random +-1e6", randomImage(40, 50, -1e6, 1e6, 3),
               randomImage(40, 50, -1e6, 1e6, 4)});
  v.push_back({"negatives", randomImage(40, 50, -300, -1, 5), randomImage(40, 50, -1, 1, 6)});
  v.push_back({"tiny 8x8", randomImage(8, 8, 0, 255, 7), randomImage(8, 8, 0, 255, 8)});
  v.push_back({"odd 33x17", randomImage(17, 33, 0, 255, 9), randomImage(17, 33, 0, 255, 10)});
  v.push_back({"1x1", constantImage(1, 1, 3), constantImage(1, 1, 0)});
  v.push_back({"1x7 row", randomImage(1, 7, 0, 255, 11), randomImage(1, 7, 0, 255, 12)});
  v.push_back({"5x1 column", randomImage(5, 1, 0, 255, 13), randomImage(5, 1, 0, 255, 14)});
  return v;
}

// ---- the reference table ------------------------------------------------------------------

struct TableRow {
  std::string name, reads;
  int arity = -1;
};

std::vector<TableRow> readTable() {
  std::ifstream in(std::string(HANDEYE_SOURCE_DIR) + "/resources/cgp-functions.tsv");
  std::vector<TableRow> rows;
  std::string line;
  bool header = true;
  while (std::getline(in, line)) {
    if (header) {
      header = false;
      EXPECT_EQ(line, "name\tarity\treads\topencv\tmeaning\tcost_us");
      continue;
    }
    std::stringstream ss(line);
    TableRow r;
    std::string arity;
    std::getline(ss, r.name, '\t');
    std::getline(ss, arity, '\t');
    std::getline(ss, r.reads, '\t');
    r.arity = std::stoi(arity);
    rows.push_back(r);
  }
  return rows;
}

unsigned readsBits(const std::string& reads) {
  static const std::map<std::string, unsigned> bits = {
      {"a", cgprt::kUsesA},  {"b", cgprt::kUsesB},  {"p0", cgprt::kUsesP0},
      {"p1", cgprt::kUsesP1}, {"p2", cgprt::kUsesP2}, {"gf", cgprt::kUsesGaborFreq},
      {"go", cgprt::kUsesGaborOrient}, {"inp", cgprt::kInputSelect}};
  unsigned u = 0;
  std::stringstream ss(reads);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto it = bits.find(item);
    EXPECT_NE(it, bits.end()) << "unknown reads item '" << item << "'";
    if (it != bits.end()) u |= it->second;
  }
  return u;
}

TEST(CgpTable, AgreesWithFunctionsRowByRow) {
  const auto rows = readTable();
  ASSERT_EQ(int(rows.size()), cgprt::functionCount()) << "resources/cgp-functions.tsv rows";
  for (int i = 0; i < cgprt::functionCount(); ++i) {
    const auto& f = cgprt::functions()[i];
    SCOPED_TRACE(f.name);
    EXPECT_EQ(rows[i].name, f.name) << "row " << i;
    EXPECT_EQ(readsBits(rows[i].reads), f.uses) << "reads of row " << i;
    const int arity = (f.uses & cgprt::kUsesB) ? 2 : (f.uses & cgprt::kUsesA) ? 1 : 0;
    EXPECT_EQ(rows[i].arity, arity);
    EXPECT_EQ(f.kernel == nullptr, (f.uses & cgprt::kInputSelect) != 0);
  }
}

TEST(CgpTable, ContainsAllOfTableIAndTheInputSelectors) {
  const char* tableI[] = {
      "absdiff", "add", "addc", "avg", "canny", "dCTFwdReal", "dCTInvReal", "dilate", "div",
      "erode", "exp", "findCircles", "findShapes", "gabor", "gauss", "goodFeaturesToTrack",
      "grabCut", "laplace", "localAvg", "localMax", "localMin", "localNormalize", "log", "max",
      "min", "mul", "mulc", "nearestNeighbourImg", "normalize", "normalize2", "normalizeImage",
      "opticFlow", "pow", "pyrDown", "pyrUp", "reScale", "resize", "resizeThenGabor",
      "runConvolutionKernel", "sIFTa", "shift", "shiftDown", "shiftLeft", "shiftRight",
      "shiftUp", "smoothBilataral", "smoothBlur", "smoothMedian", "sobel", "sobelx", "sobely",
      "sqrt", "sub", "subc", "threshold", "thresholdInv", "unsharpen", "MorphologyBlackHat",
      "MorphologyClose", "MorphologyGradient", "MorphologyOpen", "MorphologyTopHat"};
  for (const char* name : tableI) {
    const int i = cgprt::findFunction(name);
    ASSERT_GE(i, 0) << name;
    EXPECT_NE(cgprt::functions()[i].kernel, nullptr) << name;
  }
  EXPECT_EQ(cgprt::functionCount(), int(std::size(tableI)) + 4);
  for (const char* name : {"INP", "INPP", "SKIP"}) {
    const int i = cgprt::findFunction(name);
    ASSERT_GE(i, 0) << name;
    EXPECT_EQ(cgprt::functions()[i].kernel, nullptr);
    EXPECT_TRUE(cgprt::functions()[i].uses & cgprt::kInputSelect);
  }
  EXPECT_TRUE(cgprt::functions()[cgprt::findFunction("SKIP")].uses & cgprt::kUsesP1);
  EXPECT_GE(cgprt::findFunction("const"), 0);
}

TEST(CgpTable, FindFunctionIsExactAndRejectsUnknownNames) {
  for (int i = 0; i < cgprt::functionCount(); ++i)
    EXPECT_EQ(cgprt::findFunction(cgprt::functions()[i].name), i);
  EXPECT_EQ(cgprt::findFunction("Gauss"), -1);
  EXPECT_EQ(cgprt::findFunction(""), -1);
  EXPECT_EQ(cgprt::findFunction("gauss "), -1);
  EXPECT_EQ(cgprt::findFunction("noSuchFunction"), -1);
}

TEST(CgpTable, MarkdownDocListsEveryFunction) {
  std::ifstream in(std::string(HANDEYE_SOURCE_DIR) + "/docs/cgp-functions.md");
  ASSERT_TRUE(in.good()) << "docs/cgp-functions.md is missing";
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string doc = ss.str();
  for (int i = 0; i < cgprt::functionCount(); ++i)
    EXPECT_NE(doc.find(std::string("| `") + cgprt::functions()[i].name + "` |"),
              std::string::npos)
        << cgprt::functions()[i].name;
}

// ---- totality and determinism, per function -----------------------------------------------

class EveryFunction : public ::testing::TestWithParam<int> {};

TEST_P(EveryFunction, FiniteRightSizeAndTypeForAllParametersAndInputs) {
  const int index = GetParam();
  const auto params = parameterGrid();
  const auto inputs = inputGrid();
  cgprt::Scratch s;
  cv::Mat dst;  // reused across calls, as the engine does
  for (const auto& in : inputs) {
    for (std::size_t k = 0; k < params.size(); ++k) {
      const Params& p = params[k];
      EXPECT_NO_THROW(cgprt::apply(index, in.a, in.b, p, dst, s));
      const bool ok = dst.size() == in.a.size() && dst.type() == CV_32FC1 &&
                      allFiniteInLimit(dst);
      EXPECT_TRUE(ok) << "input " << in.what << ", params #" << k << " (p0 " << p.p0 << ", p1 "
                      << p.p1 << ", p2 " << p.p2 << ", gf " << p.gaborFreq << ", go "
                      << p.gaborOrient << "): size " << dst.size() << " type " << dst.type();
      if (!ok) return;  // one detailed failure per function is enough
    }
  }
}

TEST_P(EveryFunction, OutOfRangeGenesAreClampedNotCrashed) {
  const int index = GetParam();
  const cv::Mat a = sceneImage(40, 56);
  cgprt::Scratch s;
  cv::Mat dst;
  for (const Params& p : {Params{1e300, 1000, -1000, 99, -99}, Params{-1e300, -99, 99, -5, 40},
                          Params{std::nan(""), 17, -17, 17, 9}}) {
    EXPECT_NO_THROW(cgprt::apply(index, a, a, p, dst, s));
    ASSERT_EQ(dst.size(), a.size());
    ASSERT_EQ(dst.type(), CV_32FC1);
    EXPECT_TRUE(allFiniteInLimit(dst));
  }
}

TEST_P(EveryFunction, DeterministicAcrossCallsScratchAndThreads) {
  const int index = GetParam();
  const cv::Mat a = sceneImage(120, 160), b = sceneImage(120, 160, 3);
  for (const Params& p : {Params{3.0, 5, -3, 8, 3}, Params{-0.5, -16, 16, 16, -8}}) {
    cgprt::Scratch s1, s2;
    cv::Mat first, second, fresh, threaded;
    cgprt::apply(index, a, b, p, first, s1);
    cgprt::apply(index, a, b, p, second, s1);  // reused dst and scratch
    cgprt::apply(index, a, b, p, fresh, s2);
    std::thread t([&] {
      cgprt::Scratch s3;
      cgprt::apply(index, a, b, p, threaded, s3);
    });
    t.join();
    EXPECT_TRUE(bitIdentical(first, second));
    EXPECT_TRUE(bitIdentical(first, fresh));
    EXPECT_TRUE(bitIdentical(first, threaded));
  }
}

// The engine may run OpenCV single-threaded per worker while an exported filter runs with
// OpenCV's default thread pool: both must compute the same pixels.
TEST_P(EveryFunction, SameResultWithOneOrManyOpenCvThreads) {
  const int index = GetParam();
  const cv::Mat a = sceneImage(240, 320), b = sceneImage(240, 320, 3);
  const Params p{1.5, 4, -2, 6, 3};
  const int saved = cv::getNumThreads();
  cgprt::Scratch s;
  cv::Mat single, multi;
  cv::setNumThreads(1);
  cgprt::apply(index, a, b, p, single, s);
  cv::setNumThreads(4);
  cgprt::apply(index, a, b, p, multi, s);
  cv::setNumThreads(saved);
  EXPECT_TRUE(bitIdentical(single, multi));
}

TEST_P(EveryFunction, InPlaceDestinationGivesTheSameResult) {
  const int index = GetParam();
  const cv::Mat a = sceneImage(48, 64), b = sceneImage(48, 64, 2);
  const Params p{2.0, 3, 2, 5, 2};
  cgprt::Scratch s;
  cv::Mat expected;
  cgprt::apply(index, a, b, p, expected, s);
  cv::Mat inPlace = a.clone();
  cgprt::apply(index, inPlace, b, p, inPlace, s);
  EXPECT_TRUE(bitIdentical(expected, inPlace));
  cv::Mat inPlaceB = b.clone();
  cgprt::apply(index, a, inPlaceB, p, inPlaceB, s);
  EXPECT_TRUE(bitIdentical(expected, inPlaceB));
}

TEST_P(EveryFunction, EmptyInputGivesEmptyOutput) {
  cgprt::Scratch s;
  cv::Mat dst = constantImage(4, 4, 1);
  cgprt::apply(GetParam(), cv::Mat(), cv::Mat(), Params{}, dst, s);
  EXPECT_TRUE(dst.empty());
}

TEST_P(EveryFunction, MismatchedBIsReplacedByA) {
  const int index = GetParam();
  const cv::Mat a = sceneImage(30, 40);
  cgprt::Scratch s;
  cv::Mat withA, withWrongB;
  cgprt::apply(index, a, a, Params{1, 2, 2, 3, 1}, withA, s);
  cgprt::apply(index, a, constantImage(7, 9, 100), Params{1, 2, 2, 3, 1}, withWrongB, s);
  EXPECT_TRUE(bitIdentical(withA, withWrongB));
}

TEST_P(EveryFunction, EightBitInputIsConvertedLikeFloat) {
  const int index = GetParam();
  cv::Mat a8;
  sceneImage(30, 40).convertTo(a8, CV_8U);
  cv::Mat a32;
  a8.convertTo(a32, CV_32F);
  cgprt::Scratch s;
  cv::Mat from8, from32;
  cgprt::apply(index, a8, a8, Params{1, 2, 2, 3, 1}, from8, s);
  cgprt::apply(index, a32, a32, Params{1, 2, 2, 3, 1}, from32, s);
  EXPECT_TRUE(bitIdentical(from8, from32));
}

INSTANTIATE_TEST_SUITE_P(CgpRuntime, EveryFunction, ::testing::ValuesIn(kernelIndices()),
                         [](const ::testing::TestParamInfo<int>& info) {
                           std::string n = cgprt::functions()[info.param].name;
                           return n == "const" ? std::string("constImage") : n;
                         });

// ---- the fn:: wrappers compute exactly the kernels ----------------------------------------

using Unary = cv::Mat (*)(const cv::Mat&, const Params&);
using Binary = cv::Mat (*)(const cv::Mat&, const cv::Mat&, const Params&);

TEST(CgpWrappers, EveryWrapperEqualsItsKernel) {
  const std::map<std::string, Unary> unary = {
      {"addc", cgprt::fn::addc}, {"canny", cgprt::fn::canny},
      {"dCTFwdReal", cgprt::fn::dCTFwdReal}, {"dCTInvReal", cgprt::fn::dCTInvReal},
      {"dilate", cgprt::fn::dilate}, {"erode", cgprt::fn::erode}, {"exp", cgprt::fn::exp},
      {"findCircles", cgprt::fn::findCircles}, {"findShapes", cgprt::fn::findShapes},
      {"gabor", cgprt::fn::gabor}, {"gauss", cgprt::fn::gauss},
      {"goodFeaturesToTrack", cgprt::fn::goodFeaturesToTrack}, {"grabCut", cgprt::fn::grabCut},
      {"laplace", cgprt::fn::laplace}, {"localAvg", cgprt::fn::localAvg},
      {"localMax", cgprt::fn::localMax}, {"localMin", cgprt::fn::localMin},
      {"localNormalize", cgprt::fn::localNormalize}, {"log", cgprt::fn::log},
      {"mulc", cgprt::fn::mulc}, {"nearestNeighbourImg", cgprt::fn::nearestNeighbourImg},
      {"normalize", cgprt::fn::normalize}, {"normalize2", cgprt::fn::normalize2},
      {"normalizeImage", cgprt::fn::normalizeImage}, {"pow", cgprt::fn::pow},
      {"pyrDown", cgprt::fn::pyrDown}, {"pyrUp", cgprt::fn::pyrUp},
      {"reScale", cgprt::fn::reScale}, {"resize", cgprt::fn::resize},
      {"resizeThenGabor", cgprt::fn::resizeThenGabor},
      {"runConvolutionKernel", cgprt::fn::runConvolutionKernel}, {"sIFTa", cgprt::fn::sIFTa},
      {"shift", cgprt::fn::shift}, {"shiftDown", cgprt::fn::shiftDown},
      {"shiftLeft", cgprt::fn::shiftLeft}, {"shiftRight", cgprt::fn::shiftRight},
      {"shiftUp", cgprt::fn::shiftUp}, {"smoothBilataral", cgprt::fn::smoothBilataral},
      {"smoothBlur", cgprt::fn::smoothBlur}, {"smoothMedian", cgprt::fn::smoothMedian},
      {"sobel", cgprt::fn::sobel}, {"sobelx", cgprt::fn::sobelx}, {"sobely", cgprt::fn::sobely},
      {"sqrt", cgprt::fn::sqrt}, {"subc", cgprt::fn::subc}, {"threshold", cgprt::fn::threshold},
      {"thresholdInv", cgprt::fn::thresholdInv}, {"unsharpen", cgprt::fn::unsharpen},
      {"MorphologyBlackHat", cgprt::fn::MorphologyBlackHat},
      {"MorphologyClose", cgprt::fn::MorphologyClose},
      {"MorphologyGradient", cgprt::fn::MorphologyGradient},
      {"MorphologyOpen", cgprt::fn::MorphologyOpen},
      {"MorphologyTopHat", cgprt::fn::MorphologyTopHat}};
  const std::map<std::string, Binary> binary = {
      {"absdiff", cgprt::fn::absdiff}, {"add", cgprt::fn::add}, {"avg", cgprt::fn::avg},
      {"div", cgprt::fn::div}, {"max", cgprt::fn::max}, {"min", cgprt::fn::min},
      {"mul", cgprt::fn::mul}, {"opticFlow", cgprt::fn::opticFlow}, {"sub", cgprt::fn::sub}};
  const cv::Mat a = sceneImage(60, 80), b = sceneImage(60, 80, 3);
  const Params p{.p0 = 40.0, .p1 = 7, .p2 = -7, .gaborFreq = 4, .gaborOrient = 2};
  int checked = 0;
  for (int i = 0; i < cgprt::functionCount(); ++i) {
    const auto& f = cgprt::functions()[i];
    if (!f.kernel) continue;
    SCOPED_TRACE(f.name);
    cv::Mat viaKernel, viaWrapper;
    cgprt::Scratch s;
    const bool readsB = f.uses & cgprt::kUsesB;
    cgprt::apply(i, a, readsB ? b : a, p, viaKernel, s);
    if (std::string(f.name) == "const") {
      viaWrapper = cgprt::fn::constant(a.size(), p);
    } else if (readsB) {
      ASSERT_TRUE(binary.count(f.name)) << "no binary wrapper";
      viaWrapper = binary.at(f.name)(a, b, p);
    } else {
      ASSERT_TRUE(unary.count(f.name)) << "no unary wrapper";
      viaWrapper = unary.at(f.name)(a, p);
    }
    EXPECT_TRUE(bitIdentical(viaKernel, viaWrapper));
    ++checked;
  }
  EXPECT_EQ(checked, int(unary.size() + binary.size()) + 1);
}

TEST(CgpWrappers, ConstantFillsClampsAndRejectsEmptySize) {
  const cv::Mat c = cgprt::fn::constant(cv::Size(9, 4), {.p0 = 3.5});
  ASSERT_EQ(c.size(), cv::Size(9, 4));
  EXPECT_EQ(c.type(), CV_32FC1);
  EXPECT_EQ(cv::countNonZero(c != 3.5f), 0);
  const cv::Mat big = cgprt::fn::constant(cv::Size(3, 3), {.p0 = 1e9});
  EXPECT_EQ(big.at<float>(1, 1), cgprt::kLimit);
  const cv::Mat small = cgprt::fn::constant(cv::Size(3, 3), {.p0 = -1e9});
  EXPECT_EQ(small.at<float>(2, 0), -cgprt::kLimit);
  EXPECT_TRUE(cgprt::fn::constant(cv::Size(0, 5), {.p0 = 1}).empty());
}

// ---- semantics ----------------------------------------------------------------------------

class Semantics : public ::testing::Test {
 protected:
  cv::Mat a = randomImage(30, 40, -100, 100, 21);
  cv::Mat b = randomImage(30, 40, -100, 100, 22);
};

TEST_F(Semantics, ElementWiseArithmeticIsExact) {
  const cv::Mat sum = run("add", a, b, {}), diff = run("sub", a, b, {}),
                prod = run("mul", a, b, {}), ad = run("absdiff", a, b, {}),
                mx = run("max", a, b, {}), mn = run("min", a, b, {}), av = run("avg", a, b, {});
  for (int y = 0; y < a.rows; ++y) {
    for (int x = 0; x < a.cols; ++x) {
      const float u = a.at<float>(y, x), v = b.at<float>(y, x);
      ASSERT_EQ(sum.at<float>(y, x), u + v);
      ASSERT_EQ(diff.at<float>(y, x), u - v);
      ASSERT_EQ(prod.at<float>(y, x), u * v);
      ASSERT_EQ(ad.at<float>(y, x), std::abs(u - v));
      ASSERT_EQ(mx.at<float>(y, x), std::max(u, v));
      ASSERT_EQ(mn.at<float>(y, x), std::min(u, v));
      ASSERT_NEAR(av.at<float>(y, x), 0.5f * (u + v), 1e-4f);
    }
  }
}

TEST_F(Semantics, ConstantOperandsUseP0) {
  EXPECT_LT(maxAbsDiff(run("addc", a, {.p0 = 2.5}), a + 2.5), 1e-4);
  EXPECT_LT(maxAbsDiff(run("subc", a, {.p0 = 2.5}), a - 2.5), 1e-4);
  EXPECT_LT(maxAbsDiff(run("mulc", a, {.p0 = -3.0}), a * -3.0), 1e-3);
  EXPECT_EQ(cv::countNonZero(run("mulc", a, {.p0 = 0.0})), 0);
}

TEST_F(Semantics, DivisionGuardsZero) {
  cv::Mat bz = b.clone();
  bz.at<float>(3, 4) = 0.0f;
  const cv::Mat q = run("div", a, bz, {});
  EXPECT_EQ(q.at<float>(3, 4), 0.0f);
  EXPECT_NEAR(q.at<float>(5, 6), a.at<float>(5, 6) / bz.at<float>(5, 6), 1e-3);
  // tiny divisor: clamped to the limit, not infinite
  cv::Mat tiny = constantImage(2, 2, 1e-30f);
  EXPECT_EQ(run("div", constantImage(2, 2, 5), tiny, {}).at<float>(0, 0), cgprt::kLimit);
}

TEST_F(Semantics, LogSqrtPowExpAreGuarded) {
  const cv::Mat z = constantImage(4, 4, 0), neg = constantImage(4, 4, -4);
  EXPECT_NEAR(run("sqrt", neg).at<float>(0, 0), 2.0f, 1e-5f);
  EXPECT_NEAR(run("log", neg).at<float>(0, 0), std::log(4.0f), 1e-5f);
  EXPECT_NEAR(run("log", z).at<float>(0, 0), std::log(1e-6f), 1e-3f);
  EXPECT_NEAR(run("pow", neg, {.p0 = 2.0}).at<float>(0, 0), 16.0f, 1e-3f);
  EXPECT_NEAR(run("pow", constantImage(2, 2, 9), {.p0 = 0.5}).at<float>(0, 0), 3.0f, 1e-4f);
  EXPECT_TRUE(allFiniteInLimit(run("pow", z, {.p0 = -2.0})));
  EXPECT_NEAR(run("exp", constantImage(2, 2, 1)).at<float>(0, 0), std::exp(1.0f), 1e-5f);
  EXPECT_EQ(run("exp", constantImage(2, 2, 1000)).at<float>(0, 0), cgprt::kLimit);
}

TEST_F(Semantics, ThresholdAtP0) {
  const cv::Mat t = run("threshold", a, {.p0 = 10.0});
  const cv::Mat ti = run("thresholdInv", a, {.p0 = 10.0});
  for (int y = 0; y < a.rows; ++y)
    for (int x = 0; x < a.cols; ++x) {
      const bool above = a.at<float>(y, x) > 10.0f;
      ASSERT_EQ(t.at<float>(y, x), above ? 255.0f : 0.0f);
      ASSERT_EQ(ti.at<float>(y, x), above ? 0.0f : 255.0f);
    }
}

TEST_F(Semantics, ShiftsMoveContentByOnePixel) {
  const cv::Mat down = run("shiftDown", a), up = run("shiftUp", a), left = run("shiftLeft", a),
                right = run("shiftRight", a);
  for (int y = 1; y < a.rows - 1; ++y)
    for (int x = 1; x < a.cols - 1; ++x) {
      ASSERT_EQ(down.at<float>(y, x), a.at<float>(y - 1, x));
      ASSERT_EQ(up.at<float>(y, x), a.at<float>(y + 1, x));
      ASSERT_EQ(left.at<float>(y, x), a.at<float>(y, x + 1));
      ASSERT_EQ(right.at<float>(y, x), a.at<float>(y, x - 1));
    }
  // vacated border replicates the edge
  EXPECT_EQ(down.at<float>(0, 5), a.at<float>(0, 5));
  EXPECT_EQ(right.at<float>(4, 0), a.at<float>(4, 0));
  const cv::Mat moved = run("shift", a, {.p1 = 3, .p2 = -2});
  EXPECT_EQ(moved.at<float>(10, 10), a.at<float>(12, 7));
  EXPECT_TRUE(bitIdentical(run("shift", a, {.p1 = 0, .p2 = 0}), a));
}

TEST_F(Semantics, ErodeBelowInputBelowDilate) {
  for (int p1 : {1, 3, 16}) {
    const cv::Mat e = run("erode", a, {.p1 = p1}), d = run("dilate", a, {.p1 = p1});
    EXPECT_EQ(cv::countNonZero(e > a), 0) << p1;
    EXPECT_EQ(cv::countNonZero(d < a), 0) << p1;
    EXPECT_GT(cv::countNonZero(d > a), 0) << p1;
  }
  // dilate with radius 1 is the 3x3 maximum
  const cv::Mat d1 = run("dilate", a, {.p1 = -1});
  float m = -1e9f;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) m = std::max(m, a.at<float>(10 + dy, 10 + dx));
  EXPECT_EQ(d1.at<float>(10, 10), m);
  // localMax / localMin window is (2|p1|+1) wide by (2|p2|+1) high
  const cv::Mat lm = run("localMax", a, {.p1 = 2, .p2 = 0});
  float rowMax = -1e9f;
  for (int dx = -2; dx <= 2; ++dx) rowMax = std::max(rowMax, a.at<float>(7, 9 + dx));
  EXPECT_EQ(lm.at<float>(7, 9), rowMax);
  EXPECT_EQ(cv::countNonZero(run("localMin", a, {.p1 = 1, .p2 = 3}) > a), 0);
}

TEST_F(Semantics, MorphologyIdentities) {
  const cv::Mat open = run("MorphologyOpen", a, {.p1 = 2});
  const cv::Mat close = run("MorphologyClose", a, {.p1 = 2});
  EXPECT_EQ(cv::countNonZero(open > a), 0);
  EXPECT_EQ(cv::countNonZero(close < a), 0);
  EXPECT_LT(maxAbsDiff(run("MorphologyTopHat", a, {.p1 = 2}), a - open), 1e-4);
  EXPECT_LT(maxAbsDiff(run("MorphologyBlackHat", a, {.p1 = 2}), close - a), 1e-4);
  const cv::Mat grad = run("MorphologyGradient", a, {.p1 = 2});
  EXPECT_LT(maxAbsDiff(grad, run("dilate", a, {.p1 = 2}) - run("erode", a, {.p1 = 2})), 1e-4);
  EXPECT_EQ(cv::countNonZero(run("MorphologyTopHat", a, {.p1 = 0})), 0);
  EXPECT_TRUE(bitIdentical(run("MorphologyOpen", a, {.p1 = 0}), a));
}

TEST_F(Semantics, SmoothingAConstantImageKeepsItConstant) {
  const cv::Mat c = constantImage(30, 40, 42);
  for (const char* name : {"gauss", "smoothBlur", "localAvg", "smoothMedian", "pyrDown",
                           "reScale", "nearestNeighbourImg", "unsharpen", "smoothBilataral"}) {
    EXPECT_LT(maxAbsDiff(run(name, c, {.p1 = 5, .p2 = 3}), c), 1e-3) << name;
  }
}

TEST_F(Semantics, DerivativesOfAConstantAreZero) {
  const cv::Mat c = constantImage(30, 40, 42);
  for (const char* name : {"sobel", "sobelx", "sobely", "laplace", "MorphologyGradient",
                           "localNormalize", "canny"}) {
    for (int p1 : {0, 1, 3, 16})
      EXPECT_LT(cv::norm(run(name, c, {.p1 = p1}), cv::NORM_INF), 1e-3) << name << " " << p1;
  }
  EXPECT_LT(cv::norm(run("runConvolutionKernel", c, {.p1 = 1}), cv::NORM_INF), 1e-3);
}

TEST_F(Semantics, SobelFindsAVerticalEdge) {
  cv::Mat step = constantImage(20, 20, 0);
  step(cv::Rect(10, 0, 10, 20)).setTo(100);
  const cv::Mat gx = run("sobelx", step, {.p1 = 1}), gy = run("sobely", step, {.p1 = 1});
  EXPECT_GT(gx.at<float>(10, 10), 100.0f);
  EXPECT_EQ(gx.at<float>(10, 3), 0.0f);
  EXPECT_EQ(cv::norm(gy, cv::NORM_INF), 0.0);
  EXPECT_LT(maxAbsDiff(run("sobel", step, {.p1 = 1}), cv::abs(gx)), 1e-4);
}

TEST_F(Semantics, NormalisationRanges) {
  double lo, hi;
  cv::minMaxLoc(run("normalize", a), &lo, &hi);
  EXPECT_NEAR(lo, 0.0, 1e-3);
  EXPECT_NEAR(hi, 255.0, 1e-3);
  cv::minMaxLoc(run("normalizeImage", a), &lo, &hi);
  EXPECT_NEAR(std::max(std::abs(lo), std::abs(hi)), 1.0, 1e-5);
  cv::Scalar mean, sd;
  cv::meanStdDev(run("normalize2", a), mean, sd);
  EXPECT_NEAR(mean[0], 0.0, 1e-4);
  EXPECT_NEAR(sd[0], 1.0, 1e-4);
  const cv::Mat c = constantImage(5, 5, 9);
  for (const char* name : {"normalize", "normalize2"})
    EXPECT_EQ(cv::countNonZero(run(name, c)), 0) << name;
  EXPECT_EQ(cv::countNonZero(run("normalizeImage", constantImage(5, 5, 0))), 0);
}

TEST_F(Semantics, ResamplingKeepsSizeAndMean) {
  const cv::Mat s = sceneImage(61, 83);
  for (const char* name : {"pyrDown", "pyrUp", "reScale", "nearestNeighbourImg", "resize"}) {
    for (int p1 : {-16, -3, 0, 5, 16}) {
      const cv::Mat r = run(name, s, {.p1 = p1});
      EXPECT_EQ(r.size(), s.size()) << name;
      EXPECT_NEAR(cv::mean(r)[0], cv::mean(s)[0], 40.0) << name << " " << p1;
    }
  }
  EXPECT_TRUE(bitIdentical(run("resize", s, {.p1 = 0}), s));
  // nearest-neighbour image is blocky: with factor 2 every 2x2 block is constant
  const cv::Mat nn = run("nearestNeighbourImg", a, {.p1 = 0});
  EXPECT_EQ(nn.at<float>(4, 6), nn.at<float>(5, 7));
  // zooming in by 2 (p1 = 8) maps the centre to the centre
  const cv::Mat zoomed = run("resize", s, {.p1 = 8});
  EXPECT_NEAR(zoomed.at<float>(30, 41), s.at<float>(30, 41), 25.0);
}

TEST_F(Semantics, GaussSmoothsAnImpulse) {
  cv::Mat impulse = constantImage(21, 21, 0);
  impulse.at<float>(10, 10) = 100.0f;
  const cv::Mat g = run("gauss", impulse, {.p1 = 3});
  EXPECT_NEAR(cv::sum(g)[0], 100.0, 1e-2);
  EXPECT_LT(g.at<float>(10, 10), 100.0f);
  EXPECT_GT(g.at<float>(10, 12), 0.0f);
  EXPECT_FLOAT_EQ(g.at<float>(10, 12), g.at<float>(12, 10));  // isotropic
  EXPECT_TRUE(bitIdentical(run("gauss", impulse, {.p1 = 0}), impulse));
}

TEST_F(Semantics, GaborRespondsToGratingsOfItsOrientation) {
  // Vertical stripes (vary along x) with wavelength 8 = 2 + 0.75 * 8.
  cv::Mat stripes(64, 64, CV_32FC1);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x)
      stripes.at<float>(y, x) = float(100.0 * std::cos(2.0 * CV_PI * x / 8.0));
  const cv::Rect inner(16, 16, 32, 32);
  const double along = cv::norm(run("gabor", stripes, {.gaborFreq = 8, .gaborOrient = 0})(inner));
  const double across = cv::norm(run("gabor", stripes, {.gaborFreq = 8, .gaborOrient = 4})(inner));
  EXPECT_GT(along, 5.0 * across);
}

TEST_F(Semantics, DctRoundTripsOnEvenSizes) {
  const cv::Mat even = randomImage(24, 32, 0, 255, 31);
  const cv::Mat back = run("dCTInvReal", run("dCTFwdReal", even));
  EXPECT_LT(maxAbsDiff(back, even), 1e-2);
  // DC coefficient of an orthonormal DCT is mean * sqrt(N)
  const cv::Mat c = constantImage(8, 8, 2);
  EXPECT_NEAR(run("dCTFwdReal", c).at<float>(0, 0), 2.0 * 8.0, 1e-3);
}

TEST_F(Semantics, DetectorsFindTheBlobs) {
  cv::Mat img = constantImage(120, 160, 20);
  cv::circle(img, cv::Point(50, 60), 20, cv::Scalar::all(220), cv::FILLED);
  cv::rectangle(img, cv::Rect(100, 30, 40, 50), cv::Scalar::all(200), cv::FILLED);
  const cv::Mat shapes = run("findShapes", img, {.p1 = 4});
  EXPECT_EQ(shapes.at<float>(60, 50), 255.0f);
  EXPECT_EQ(shapes.at<float>(55, 120), 255.0f);
  EXPECT_EQ(shapes.at<float>(5, 5), 0.0f);
  // minimum area 16^2 is below both shapes' areas: nothing removed
  EXPECT_TRUE(bitIdentical(run("findShapes", img, {.p1 = 16}), shapes));
  const cv::Mat edges = run("canny", img, {.p1 = 2, .p2 = 4});
  EXPECT_GT(cv::countNonZero(edges), 50);
  EXPECT_EQ(edges.at<float>(60, 50), 0.0f);  // inside the disc: no edge
  const cv::Mat circles = run("findCircles", img, {.p1 = 0, .p2 = 0});
  EXPECT_EQ(circles.at<float>(60, 50), 255.0f);
  const cv::Mat corners = run("goodFeaturesToTrack", img, {.p1 = 0, .p2 = 0});
  EXPECT_GT(cv::countNonZero(corners(cv::Rect(95, 25, 10, 10))), 0);  // corner of the box
  EXPECT_EQ(corners.at<float>(5, 5), 0.0f);
  const cv::Mat cut = run("grabCut", img);
  EXPECT_EQ(cut.at<float>(60, 50), 255.0f);
  EXPECT_EQ(cut.at<float>(110, 10), 0.0f);
  EXPECT_GT(cv::countNonZero(run("sIFTa", sceneImage(120, 160))), 0);
}

TEST_F(Semantics, FindShapesMinimumAreaRemovesSmallShapes) {
  cv::Mat img = constantImage(60, 60, 0);
  cv::rectangle(img, cv::Rect(5, 5, 4, 4), cv::Scalar::all(100), cv::FILLED);     // area ~9
  cv::rectangle(img, cv::Rect(30, 30, 20, 20), cv::Scalar::all(100), cv::FILLED);  // ~361
  const cv::Mat keepAll = run("findShapes", img, {.p1 = 0});
  const cv::Mat keepBig = run("findShapes", img, {.p1 = 10});
  EXPECT_EQ(keepAll.at<float>(6, 6), 255.0f);
  EXPECT_EQ(keepBig.at<float>(6, 6), 0.0f);
  EXPECT_EQ(keepBig.at<float>(40, 40), 255.0f);
}

TEST_F(Semantics, OpticFlowSeesMotionOnlyWhenThereIsSome) {
  const cv::Mat f0 = sceneImage(120, 160, 0), f1 = sceneImage(120, 160, 4);
  const double still = cv::mean(run("opticFlow", f0, f0, {}))[0];
  const double moving = cv::mean(run("opticFlow", f1, f0, {}))[0];
  EXPECT_LT(still, 1e-3);
  EXPECT_GT(moving, still + 0.05);
}

TEST_F(Semantics, ConvolutionBankIsPeriodicInP1) {
  EXPECT_TRUE(bitIdentical(run("runConvolutionKernel", a, {.p1 = 3}),
                           run("runConvolutionKernel", a, {.p1 = 11})));
  EXPECT_TRUE(bitIdentical(run("runConvolutionKernel", a, {.p1 = -5}),
                           run("runConvolutionKernel", a, {.p1 = 3})));
  EXPECT_FALSE(bitIdentical(run("runConvolutionKernel", a, {.p1 = 0}),
                            run("runConvolutionKernel", a, {.p1 = 1})));
}

TEST_F(Semantics, GenesAFunctionDoesNotReadDoNotChangeItsOutput) {
  const cv::Mat s = sceneImage(40, 56), t = sceneImage(40, 56, 2);
  const Params base{.p0 = 2.0, .p1 = 3, .p2 = -2, .gaborFreq = 5, .gaborOrient = 1};
  for (int i = 0; i < cgprt::functionCount(); ++i) {
    const auto& f = cgprt::functions()[i];
    if (!f.kernel) continue;
    SCOPED_TRACE(f.name);
    cgprt::Scratch sc;
    cv::Mat ref, other;
    cgprt::apply(i, s, t, base, ref, sc);
    Params q = base;
    if (!(f.uses & cgprt::kUsesP0)) q.p0 = -77.0;
    if (!(f.uses & cgprt::kUsesP1)) q.p1 = 11;
    if (!(f.uses & cgprt::kUsesP2)) q.p2 = 9;
    if (!(f.uses & cgprt::kUsesGaborFreq)) q.gaborFreq = 13;
    if (!(f.uses & cgprt::kUsesGaborOrient)) q.gaborOrient = -6;
    // a function that does not read b must ignore it too
    const cv::Mat otherB = (f.uses & cgprt::kUsesB) ? t : randomImage(40, 56, 0, 9, 1);
    cgprt::apply(i, s, otherB, q, other, sc);
    EXPECT_TRUE(bitIdentical(ref, other));
  }
}

// ---- the fast paths against the OpenCV calls they replace ----------------------------------

// OpenCV's own result followed by sanitising, written out plainly (NaN -> 0, clamp to the
// limit): what the kernels computed before their fast paths.
cv::Mat sanitised(cv::Mat m) {
  for (int y = 0; y < m.rows; ++y)
    for (int x = 0; x < m.cols; ++x) {
      float& v = m.at<float>(y, x);
      v = std::isnan(v) ? 0.0f : std::clamp(v, -cgprt::kLimit, cgprt::kLimit);
    }
  return m;
}

// Awkward sizes too: odd widths (vector tails), one row / column, more than one 1024-value
// block of cv::pow, and a view that is not continuous.
std::vector<cv::Mat> fastPathImages() {
  std::vector<cv::Mat> v;
  v.push_back(sceneImage(240, 320));
  v.push_back(randomImage(23, 37, -300, 300, 3));
  v.push_back(randomImage(1, 1, 0, 9, 4));
  v.push_back(randomImage(1, 41, -5, 5, 5));
  v.push_back(randomImage(41, 1, -5, 5, 6));
  v.push_back(randomImage(7, 1031, -1e6, 1e6, 8));
  v.push_back(randomImage(60, 90, -50, 50, 9)(cv::Rect(3, 5, 61, 40)));
  cv::Mat z = randomImage(30, 33, 0, 3, 10);  // exact zeros, huge and tiny values
  for (int i = 0; i < int(z.total()); i += 7) z.at<float>(i / z.cols, i % z.cols) = 0.0f;
  for (int i = 3; i < int(z.total()); i += 11) z.at<float>(i / z.cols, i % z.cols) = (i % 2) ? 1e6f : 1e-30f;
  v.push_back(z);
  return v;
}

TEST(CgpFastPaths, PowEqualsCvPowForEveryKindOfPower) {
  int checked = 0;
  for (const cv::Mat& a : fastPathImages()) {
    cv::Mat x;
    cv::absdiff(a, cv::Scalar::all(0), x);
    for (double power : {0.7, 2.5, -1.3, 7.9, -15.99, 16.0, 0.01, -0.01, 1.0000001, 3.0, -2.0,
                         0.5, -0.5, 0.0, 40.0}) {
      SCOPED_TRACE(::testing::Message() << a.size() << " power " << power);
      const cv::Mat got = run("pow", a, {.p0 = power});
      cv::Mat ref;
      cv::pow(x, std::clamp(power, -16.0, 16.0), ref);
      EXPECT_TRUE(bitIdentical(got, sanitised(ref)));
      ++checked;
    }
  }
  EXPECT_EQ(checked, 8 * 15);
}

TEST(CgpFastPaths, FusedArithmeticEqualsOpenCvThenSanitise) {
  for (const cv::Mat& a : fastPathImages()) {
    cv::Mat b = randomImage(a.rows, a.cols, -1e6, 1e6, 11);
    // values no kernel leaves behind: the public kernels must still sanitise them
    b.at<float>(0, 0) = std::nanf("");
    if (b.total() > 2) {
      b.at<float>(int(b.total() - 1) / b.cols, int(b.total() - 1) % b.cols) = INFINITY;
      b.at<float>(1 / b.cols, 1 % b.cols) = 3e38f;
    }
    SCOPED_TRACE(::testing::Message() << a.size());
    cv::Mat ref;
    cv::add(a, b, ref);
    EXPECT_TRUE(bitIdentical(run("add", a, b, {}), sanitised(ref)));
    cv::subtract(a, b, ref);
    EXPECT_TRUE(bitIdentical(run("sub", a, b, {}), sanitised(ref)));
    cv::multiply(a, b, ref);
    EXPECT_TRUE(bitIdentical(run("mul", a, b, {}), sanitised(ref)));
    cv::absdiff(a, b, ref);
    EXPECT_TRUE(bitIdentical(run("absdiff", a, b, {}), sanitised(ref)));
  }
}

TEST(CgpFastPaths, MorphologyDifferencesEqualMorphologyExThenSanitise) {
  // Gradient, top-hat and black-hat compose OpenCV's dilate / erode as cv::morphologyEx does
  // (its 3x3 square iterated r times, edges replicated) and fuse the subtraction with sanitize().
  const cv::Point anchor(-1, -1);
  int checked = 0;
  for (cv::Mat a : fastPathImages()) {
    if (a.total() > 4) a.at<float>(1 / a.cols, 1 % a.cols) = 2e6f;  // beyond kLimit: clamped
    for (int r = -16; r <= 16; r += (a.total() > 10000 ? 5 : 1)) {
      SCOPED_TRACE(::testing::Message() << a.size() << " p1 " << r);
      for (auto [name, op] : {std::pair{"MorphologyGradient", cv::MORPH_GRADIENT},
                              {"MorphologyTopHat", cv::MORPH_TOPHAT},
                              {"MorphologyBlackHat", cv::MORPH_BLACKHAT}}) {
        cv::Mat ref = cv::Mat::zeros(a.size(), CV_32FC1);
        if (r != 0) cv::morphologyEx(a, ref, op, cv::Mat(), anchor, std::abs(r), cv::BORDER_REPLICATE);
        EXPECT_TRUE(bitIdentical(run(name, a, {.p1 = r}), sanitised(ref))) << name;
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 400);
}

TEST(CgpFastPaths, GaussAndUnsharpenEqualGaussianBlurAtEverySize) {
  // The runtime's own blur must give cv::GaussianBlur's bits wherever it is used (widths that
  // are a multiple of 8, two rows or more) and leave every other shape to OpenCV.
#if defined(__x86_64__) && CV_VERSION_MAJOR == 4 && CV_VERSION_MINOR == 6
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) {
    EXPECT_TRUE(cgprt::fastGaussActive()) << "this OpenCV's float blur should be matched here";
  }
#endif
  std::vector<cv::Mat> images = fastPathImages();
  for (cv::Size s : {cv::Size(8, 2), cv::Size(16, 3), cv::Size(64, 5), cv::Size(40, 37), cv::Size(24, 1),
                     cv::Size(8, 40), cv::Size(640, 7)})
    images.push_back(randomImage(s.height, s.width, -1e6, 1e6, s.area()));
  cv::Mat odd = randomImage(33, 48, -2e6, 2e6, 12);  // beyond the limit, NaN, inf, -0
  odd.at<float>(3, 5) = std::nanf("");
  odd.at<float>(7, 47) = INFINITY;
  odd.at<float>(20, 0) = -INFINITY;
  odd.at<float>(30, 30) = -0.0f;
  images.push_back(odd);
  int checked = 0;
  for (const cv::Mat& a : images) {
    for (int r = -16; r <= 16; r += (a.total() > 10000 ? 3 : 1)) {
      SCOPED_TRACE(::testing::Message() << a.size() << " p1 " << r);
      const int k = 2 * std::abs(r) + 1;
      cv::Mat blurred = a.clone(), sharp = a.clone();
      if (k > 1) {
        cv::GaussianBlur(a, blurred, cv::Size(k, k), 0.0);
        cv::addWeighted(a, 2.0, blurred, -1.0, 0.0, sharp);
      }
      EXPECT_TRUE(bitIdentical(run("gauss", a, {.p1 = r}), sanitised(blurred)));
      EXPECT_TRUE(bitIdentical(run("unsharpen", a, {.p1 = r}), sanitised(sharp)));
      ++checked;
    }
  }
  EXPECT_GT(checked, 400);
}

TEST(CgpFastPaths, LogAndNormalizeImageEqualOpenCvEvenWithNaN) {
  for (cv::Mat a : fastPathImages()) {
    for (const bool withNaN : {false, true}) {
      SCOPED_TRACE(::testing::Message() << a.size() << (withNaN ? " with NaN" : ""));
      cv::Mat in = a.clone();
      if (withNaN) in.at<float>(in.rows / 2, in.cols / 2) = std::nanf("");
      cv::Mat t, ref;
      cv::absdiff(in, cv::Scalar::all(0), t);
      cv::max(t, 1e-6, t);
      cv::log(t, ref);
      EXPECT_TRUE(bitIdentical(run("log", in), sanitised(ref)));
      double lo = 0, hi = 0;
      cv::minMaxLoc(in, &lo, &hi);
      const double m = std::max(std::abs(lo), std::abs(hi));
      ref = cv::Mat::zeros(in.size(), CV_32FC1);
      if (m > 1e-30) in.convertTo(ref, CV_32F, 1.0 / m);
      EXPECT_TRUE(bitIdentical(run("normalizeImage", in), sanitised(ref)));
    }
  }
}

TEST(CgpFastPaths, SanitizeEqualsThePlainRuleWhereverTheBadValuesAre) {
  // sanitize() only reads rows until one holds a value to fix: each position of the first bad
  // value (first / middle / last row, vector body or tail, none) must give the plain rule's bits.
  const float bad[] = {std::nanf(""), INFINITY, -INFINITY, 1.0000001e6f, -3e38f};
  int checked = 0;
  for (const cv::Mat& a : fastPathImages()) {
    cv::Mat clean = a.clone();
    cv::Mat expected = sanitised(clean.clone());
    cv::Mat got = clean.clone();
    cgprt::sanitize(got);
    EXPECT_TRUE(bitIdentical(got, expected));
    for (const int row : {0, a.rows / 2, a.rows - 1})
      for (const int col : {0, a.cols - 1})
        for (const float v : bad) {
          SCOPED_TRACE(::testing::Message() << a.size() << " bad " << v << " at " << row << "," << col);
          cv::Mat in = clean.clone();
          in.at<float>(row, col) = v;
          if (row + 1 < in.rows) in.at<float>(in.rows - 1, in.cols / 2) = -v;  // a later row too
          expected = sanitised(in.clone());
          got = in.clone();
          cgprt::sanitize(got);
          EXPECT_TRUE(bitIdentical(got, expected));
          EXPECT_TRUE(allFiniteInLimit(got));
          ++checked;
        }
  }
  EXPECT_EQ(checked, 8 * 3 * 2 * 5);
}

TEST(CgpFastPaths, LocalNormalizeEqualsItsUnfusedPasses) {
  // One fused pass replaces the variance, square-root, division and sanitising passes.
  const auto boxMean = [](const cv::Mat& a, cv::Mat& d, int k) {
    if (k > 9) {
      cv::blur(a, d, cv::Size(k, k));
    } else {
      const cv::Mat taps(k, 1, CV_32F, cv::Scalar::all(1.0 / k));
      cv::sepFilter2D(a, d, CV_32F, taps, taps);
    }
  };
  int checked = 0;
  for (cv::Mat a : fastPathImages()) {
    for (const bool extreme : {false, true}) {
      cv::Mat in = a.clone();
      if (extreme && in.total() > 3) {  // the checked kernel meets any value
        in.at<float>(0, 0) = std::nanf("");
        in.at<float>(in.rows - 1, in.cols - 1) = 3e38f;
        in.at<float>(in.rows / 2, in.cols / 2) = -INFINITY;
      }
      for (const int p1 : {0, 1, -3, 4, 9, -16}) {
        SCOPED_TRACE(::testing::Message() << a.size() << " p1 " << p1 << (extreme ? " extreme" : ""));
        const int k = 2 * std::abs(p1) + 3;
        cv::Mat mean, sq, meanSq, sd;
        boxMean(in, mean, k);
        cv::multiply(in, in, sq);
        boxMean(sq, meanSq, k);
        cv::Mat var = meanSq.clone();
        for (int y = 0; y < var.rows; ++y)
          for (int x = 0; x < var.cols; ++x) {
            const float m = mean.at<float>(y, x);
            var.at<float>(y, x) = std::max(meanSq.at<float>(y, x) - m * m, 0.0f);
          }
        cv::sqrt(var, sd);
        cv::Mat ref(in.size(), CV_32FC1);
        for (int y = 0; y < ref.rows; ++y)
          for (int x = 0; x < ref.cols; ++x)
            ref.at<float>(y, x) = (in.at<float>(y, x) - mean.at<float>(y, x)) / (sd.at<float>(y, x) + 0.01f);
        EXPECT_TRUE(bitIdentical(run("localNormalize", in, {.p1 = p1}), sanitised(ref)));
        ++checked;
      }
    }
  }
  EXPECT_EQ(checked, 8 * 2 * 6);
}

TEST(CgpFastPaths, KernelInRangeEqualsKernelOnInRangeInputs) {
  // The engine's variant skips sanitising where a function cannot leave the range; on inputs
  // within the range (here: planes of a photograph-like scene, and kernel outputs) it must give
  // the kernel's bits exactly.
  std::vector<cv::Mat> inputs = {sceneImage(48, 64), randomImage(48, 64, -1e6, 1e6, 12),
                                 randomImage(48, 64, 0, 255, 13)};
  cgprt::Scratch s;
  cv::Mat derived;  // an output of pow: values up to kLimit
  cgprt::apply(cgprt::findFunction("pow"), inputs[0], inputs[0], {.p0 = 9.5}, derived, s);
  inputs.push_back(derived);
  const Params params[] = {{.p0 = 40.0, .p1 = 7, .p2 = -7, .gaborFreq = 4, .gaborOrient = 2},
                           {.p0 = -3.3, .p1 = -16, .p2 = 16},
                           {.p0 = 1e9, .p1 = 0, .p2 = 1}};
  int compared = 0;
  for (int i = 0; i < cgprt::functionCount(); ++i) {
    const auto& f = cgprt::functions()[i];
    if (!f.kernel) {
      EXPECT_EQ(f.kernelInRange, nullptr) << f.name;
      continue;
    }
    ASSERT_NE(f.kernelInRange, nullptr) << f.name;
    for (std::size_t x = 0; x < inputs.size(); ++x)
      for (const Params& p : params) {
        SCOPED_TRACE(::testing::Message() << f.name << " input " << x << " p0 " << p.p0);
        const cv::Mat& a = inputs[x];
        const cv::Mat& b = inputs[(x + 1) % inputs.size()];
        cv::Mat viaKernel, viaInRange;
        f.kernel(a, b, p, viaKernel, s);
        f.kernelInRange(a, b, p, viaInRange, s);
        EXPECT_TRUE(allFiniteInLimit(viaInRange));
        EXPECT_TRUE(bitIdentical(viaKernel, viaInRange));
        ++compared;
      }
  }
  EXPECT_EQ(compared, (cgprt::functionCount() - 3) * 4 * 3);
}

// ---- sanitize, input selection, input channels --------------------------------------------

TEST(CgpSanitize, ReplacesNaNAndClamps) {
  cv::Mat m = (cv::Mat_<float>(1, 5) << std::nanf(""), INFINITY, -INFINITY, 2e6f, -3.5f);
  cgprt::sanitize(m);
  EXPECT_EQ(m.at<float>(0), 0.0f);
  EXPECT_EQ(m.at<float>(1), cgprt::kLimit);
  EXPECT_EQ(m.at<float>(2), -cgprt::kLimit);
  EXPECT_EQ(m.at<float>(3), cgprt::kLimit);
  EXPECT_EQ(m.at<float>(4), -3.5f);
}

TEST(CgpInputSelect, InpInppAndSkipMoveThePointer) {
  const int inp = cgprt::findFunction("INP"), inpp = cgprt::findFunction("INPP"),
            skip = cgprt::findFunction("SKIP");
  int ptr = 0, sel = -1;
  for (int k = 0; k < 8; ++k) {
    ASSERT_TRUE(cgprt::selectInput(inp, {}, ptr, sel));
    EXPECT_EQ(sel, k % 7);
  }
  EXPECT_EQ(ptr, 1);
  ptr = 0;
  ASSERT_TRUE(cgprt::selectInput(inpp, {}, ptr, sel));
  EXPECT_EQ(sel, 0);
  EXPECT_EQ(ptr, 6);
  ASSERT_TRUE(cgprt::selectInput(inpp, {}, ptr, sel));
  EXPECT_EQ(sel, 6);
  EXPECT_EQ(ptr, 5);
  ptr = 0;
  ASSERT_TRUE(cgprt::selectInput(skip, {.p1 = -3}, ptr, sel));
  EXPECT_EQ(sel, 4);
  EXPECT_EQ(ptr, 4);
  ASSERT_TRUE(cgprt::selectInput(skip, {.p1 = 16}, ptr, sel));
  EXPECT_EQ(sel, (4 + 16) % 7);
  ASSERT_TRUE(cgprt::selectInput(skip, {.p1 = -16}, ptr, sel));
  EXPECT_EQ(sel, 4);
  EXPECT_FALSE(cgprt::selectInput(cgprt::findFunction("gauss"), {}, ptr, sel));
  EXPECT_FALSE(cgprt::selectInput(-1, {}, ptr, sel));
  EXPECT_FALSE(cgprt::selectInput(cgprt::functionCount(), {}, ptr, sel));
  EXPECT_EQ(ptr, 4);  // unchanged by rejected calls
}

TEST(CgpSplitInputs, ColourPixelsGiveGreyRgbAndHsv) {
  cv::Mat img(2, 2, CV_8UC3);
  img.at<cv::Vec3b>(0, 0) = {255, 0, 0};    // blue (BGR)
  img.at<cv::Vec3b>(0, 1) = {0, 255, 0};    // green
  img.at<cv::Vec3b>(1, 0) = {0, 0, 255};    // red
  img.at<cv::Vec3b>(1, 1) = {40, 80, 120};  // brownish
  std::array<cv::Mat, 7> in;
  cgprt::splitInputs(img, {}, in);
  for (const auto& m : in) {
    ASSERT_EQ(m.size(), img.size());
    ASSERT_EQ(m.type(), CV_32FC1);
  }
  EXPECT_EQ(in[1].at<float>(1, 0), 255.0f);  // R
  EXPECT_EQ(in[2].at<float>(0, 1), 255.0f);  // G
  EXPECT_EQ(in[3].at<float>(0, 0), 255.0f);  // B
  EXPECT_EQ(in[1].at<float>(1, 1), 120.0f);
  EXPECT_EQ(in[3].at<float>(1, 1), 40.0f);
  // hue: red 0, green 60 and blue 120 of OpenCV's 180 scale, stretched to 255
  EXPECT_NEAR(in[4].at<float>(1, 0), 0.0f, 1e-4f);
  EXPECT_NEAR(in[4].at<float>(0, 1), 60.0f * 255.0f / 180.0f, 1e-3f);
  EXPECT_NEAR(in[4].at<float>(0, 0), 120.0f * 255.0f / 180.0f, 1e-3f);
  EXPECT_EQ(in[5].at<float>(0, 0), 255.0f);  // saturation of a pure colour
  EXPECT_EQ(in[6].at<float>(1, 1), 120.0f);  // value = max channel
  // grey = 0.299 R + 0.587 G + 0.114 B
  EXPECT_NEAR(in[0].at<float>(1, 1), 0.299f * 120 + 0.587f * 80 + 0.114f * 40, 1.0f);
}

TEST(CgpSplitInputs, GreyImageAndWorkingSize) {
  cv::Mat grey(40, 60, CV_8UC1);
  cv::RNG(3).fill(grey, cv::RNG::UNIFORM, 0, 256);
  std::array<cv::Mat, 7> in;
  cgprt::splitInputs(grey, cv::Size(30, 20), in);
  for (const auto& m : in) ASSERT_EQ(m.size(), cv::Size(30, 20));
  EXPECT_TRUE(bitIdentical(in[0], in[1]));
  EXPECT_TRUE(bitIdentical(in[0], in[2]));
  EXPECT_TRUE(bitIdentical(in[0], in[3]));
  EXPECT_TRUE(bitIdentical(in[0], in[6]));
  EXPECT_EQ(cv::countNonZero(in[4]), 0);
  EXPECT_EQ(cv::countNonZero(in[5]), 0);
  cv::Mat expected;
  cv::resize(grey, expected, cv::Size(30, 20), 0, 0, cv::INTER_AREA);
  expected.convertTo(expected, CV_32F);
  EXPECT_TRUE(bitIdentical(in[0], expected));
}

TEST(CgpSplitInputs, BgraAndSixteenBitAreAccepted) {
  cv::Mat bgra(4, 4, CV_8UC4, cv::Scalar(10, 20, 30, 255));
  std::array<cv::Mat, 7> in;
  cgprt::splitInputs(bgra, {}, in);
  ASSERT_FALSE(in[1].empty());
  EXPECT_EQ(in[1].at<float>(0, 0), 30.0f);
  cv::Mat wide(4, 4, CV_16UC3, cv::Scalar(1000, 100, 50));
  cgprt::splitInputs(wide, {}, in);
  ASSERT_FALSE(in[3].empty());
  EXPECT_EQ(in[3].at<float>(0, 0), 255.0f);  // saturated to 8 bits
  EXPECT_EQ(in[1].at<float>(0, 0), 50.0f);
}

// The compact planes hold the same information: their float forms are splitInputs' planes bit
// for bit, and they never share the caller's pixels.
TEST(CgpSplitInputs, CompactPlanesConvertToTheFloatPlanes) {
  cv::Mat bgr(24, 32, CV_8UC3), grey(24, 32, CV_8UC1);
  cv::RNG(5).fill(bgr, cv::RNG::UNIFORM, 0, 256);
  cv::RNG(6).fill(grey, cv::RNG::UNIFORM, 0, 256);
  for (const cv::Mat& image : {bgr, grey}) {
    for (const cv::Size working : {cv::Size(), cv::Size(16, 12)}) {
      std::array<cv::Mat, 7> f, c;
      cgprt::splitInputs(image, working, f);
      cgprt::splitInputs8(image, working, c);
      for (int k = 0; k < 7; ++k) {
        const size_t at = static_cast<size_t>(k);
        ASSERT_EQ(c[at].type(), CV_8UC1) << "plane " << k;
        EXPECT_NE(c[at].data, image.data);
        cv::Mat converted;
        cgprt::inputToFloat(c[at], k, converted);
        EXPECT_TRUE(bitIdentical(converted, f[at])) << "plane " << k << " of " << image.channels();
      }
      if (image.channels() == 3) {
        double maxHue = 0;
        cv::minMaxLoc(c[4], nullptr, &maxHue);
        EXPECT_LT(maxHue, 180.0);  // OpenCV's hue, scaled only when converted
      }
    }
  }
  // A float plane is shared as it is.
  cv::Mat plane(4, 4, CV_32FC1, 3.5f), out;
  cgprt::inputToFloat(plane, 4, out);
  EXPECT_EQ(out.data, plane.data);
}

TEST(CgpSplitInputs, EmptyOrUnusableImagesLeaveOutputsEmpty) {
  std::array<cv::Mat, 7> in;
  in[0] = cv::Mat(3, 3, CV_32FC1, 1.0f);
  cgprt::splitInputs(cv::Mat(), {}, in);
  for (const auto& m : in) EXPECT_TRUE(m.empty());
  cgprt::splitInputs(cv::Mat(3, 3, CV_8UC2, cv::Scalar::all(1)), {}, in);
  for (const auto& m : in) EXPECT_TRUE(m.empty());
  in[0] = cv::Mat(3, 3, CV_8UC1, cv::Scalar(1));
  cgprt::splitInputs8(cv::Mat(3, 3, CV_8UC2, cv::Scalar::all(1)), {}, in);
  for (const auto& m : in) EXPECT_TRUE(m.empty());
}

}  // namespace

// ---- The object filter: components' shapes and which of them a mask keeps ----------------------

TEST(CgpObjects, ShapesOfKnownComponents) {
  cv::Mat m = cv::Mat::zeros(40, 60, CV_8UC1);
  m(cv::Rect(2, 2, 10, 1)).setTo(255);    // a 1 x 10 line
  m(cv::Rect(20, 5, 5, 5)).setTo(255);    // a 5 x 5 square
  m.at<unsigned char>(30, 40) = 255;      // two pixels touching at a corner: one component
  m.at<unsigned char>(31, 41) = 255;
  cv::circle(m, {45, 12}, 6, cv::Scalar(255), cv::FILLED);
  cv::Mat labels;
  const std::vector<cgprt::ObjectShape> s = cgprt::objectShapes(m, labels);
  ASSERT_EQ(s.size(), 4u);
  ASSERT_EQ(labels.type(), CV_32SC1);
  auto shapeAt = [&](int x, int y) { return s[static_cast<size_t>(labels.at<int>(y, x) - 1)]; };
  const cgprt::ObjectShape line = shapeAt(2, 2), square = shapeAt(22, 7), pair = shapeAt(40, 30), disc = shapeAt(45, 12);
  EXPECT_EQ(line.area, 10.0);
  EXPECT_NEAR(line.elongation, 10.0, 1e-9);  // variances (10^2 - 1) / 12 + 1/12 and 1/12
  EXPECT_EQ(line.width, 2.0);                // every pixel is 1 from the background
  EXPECT_EQ(square.area, 25.0);
  EXPECT_NEAR(square.elongation, 1.0, 1e-12);
  EXPECT_EQ(square.width, 6.0);              // the centre is 3 from the background
  EXPECT_EQ(pair.area, 2.0);                 // 8-connected
  EXPECT_GT(pair.elongation, 1.5);
  EXPECT_LT(disc.elongation, 1.1);
  EXPECT_GT(disc.area, 100.0);
  EXPECT_EQ(labels.at<int>(0, 0), 0);
  // An empty mask and an all-background mask have no components.
  EXPECT_TRUE(cgprt::objectShapes(cv::Mat(), labels).empty());
  EXPECT_TRUE(cgprt::objectShapes(cv::Mat::zeros(8, 8, CV_8UC1), labels).empty());
}

TEST(CgpObjects, KeepObjectsClearsWhatTheBoundsDrop) {
  cv::Mat m = cv::Mat::zeros(40, 60, CV_8UC1);
  m(cv::Rect(2, 2, 20, 2)).setTo(255);   // a bar: area 40, elongation 10
  m(cv::Rect(30, 5, 6, 6)).setTo(255);   // a square: area 36, elongation 1
  m(cv::Rect(5, 20, 30, 15)).setTo(255);  // a block: area 450
  const cv::Mat original = m.clone();
  cgprt::ObjectBounds none;
  EXPECT_FALSE(none.active());
  cgprt::keepObjects(m, none);
  EXPECT_EQ(cv::countNonZero(m != original), 0);
  cgprt::ObjectBounds b;
  b.maxArea = 100;
  b.maxElongation = 3;
  EXPECT_TRUE(b.active());
  cgprt::keepObjects(m, b);
  EXPECT_EQ(cv::countNonZero(m), 36);  // only the square stays
  EXPECT_EQ(m.at<unsigned char>(7, 32), 255);
  EXPECT_EQ(m.at<unsigned char>(2, 2), 0);
  EXPECT_EQ(m.at<unsigned char>(25, 20), 0);
  // Bounds are closed: a bound equal to a component's value keeps it.
  m = original.clone();
  cgprt::ObjectBounds exact;
  exact.minArea = 36;
  exact.maxArea = 36;
  cgprt::keepObjects(m, exact);
  EXPECT_EQ(cv::countNonZero(m), 36);
}
