// THE EXPORT BUILD TEST: exports are configured and built with CMake exactly as a robot would,
// run on PNG files, and their masks (and raw float outputs) must equal applyFilter in-process
// bit for bit. Registered as ctest "cgp_export_build" (label slow, timeout 600 s).
#include "testgenomes.h"

#include <handeye/cgp/apply.h>
#include <handeye/cgp/ensemble.h>
#include <handeye/cgp/export.h>
#include <handeye/demo/demo.h>
#include <handeye/imaging/imaging.h>
#include <handeye/testsupport/exifjpeg.h>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

using namespace handeye::cgp;
using namespace testing_cgp;
namespace fs = std::filesystem;

namespace {

std::string quoted(const fs::path& p) {
  std::string s = "'";
  for (char c : p.string()) s += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return s + "'";
}

std::string readAll(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

std::string tail(const std::string& s, std::size_t n = 4000) {
  return s.size() <= n ? s : s.substr(s.size() - n);
}

// Runs a shell command with its output in `log`; returns its exit status.
int run(const std::string& command, const fs::path& log) {
  const int rc = std::system((command + " > " + quoted(log) + " 2>&1").c_str());
  return rc == -1 ? -1 : WEXITSTATUS(rc);
}

// The test images: synthetic BGR scenes at two sizes, a grey one, two demo iCub scenes, and the
// files cameras and other tools write: 16-bit, float, BGRA and a JPEG on its side by EXIF.
std::vector<fs::path> writeImages(const fs::path& dir) {
  fs::create_directories(dir);
  std::vector<fs::path> paths;
  const std::vector<std::pair<cv::Size, std::uint64_t>> scenes = {{{96, 72}, 21}, {{96, 72}, 22}, {{64, 48}, 23}};
  for (const auto& [size, seed] : scenes) {
    paths.push_back(dir / ("scene_" + std::to_string(seed) + ".png"));
    cv::imwrite(paths.back().string(), syntheticImage(size, seed));
  }
  cv::Mat grey;
  cv::cvtColor(syntheticImage({80, 60}, 24), grey, cv::COLOR_BGR2GRAY);
  paths.push_back(dir / "grey_24.png");
  cv::imwrite(paths.back().string(), grey);
  // Two scenes of the demo iCub fingertip task (320x240), the workload the engine evolves on.
  static const std::vector<handeye::demo::DemoImage> icub = handeye::demo::icubFingertipTask();
  for (std::size_t i : {std::size_t(0), icub.size() - 1}) {
    paths.push_back(dir / (icub[i].name + ".png"));
    cv::imwrite(paths.back().string(), icub[i].image);
  }
  const cv::Mat scene = syntheticImage({72, 56}, 25);
  cv::Mat deep, unit, bgra;
  scene.convertTo(deep, CV_16UC3, 250.0, 97.0);  // not multiples of 257: the 8-bit cut matters
  paths.push_back(dir / "deep_16bit.png");
  cv::imwrite(paths.back().string(), deep);
  scene.convertTo(unit, CV_32FC3, 1.0 / 255.0);
  paths.push_back(dir / "unit_float.tif");
  cv::imwrite(paths.back().string(), unit);
  cv::cvtColor(scene, bgra, cv::COLOR_BGR2BGRA);
  bgra.forEach<cv::Vec4b>([](cv::Vec4b& p, const int* at) { p[3] = static_cast<std::uint8_t>(at[1] * 3); });
  paths.push_back(dir / "alpha.png");
  cv::imwrite(paths.back().string(), bgra);
  // Orientation 6: turn 90 degrees clockwise.
  std::vector<std::uint8_t> jpeg;
  cv::imencode(".jpg", scene, jpeg);
  jpeg = handeye::testsupport::withExifOrientation(jpeg, 6);
  paths.push_back(dir / "on_its_side.jpg");
  std::ofstream(paths.back(), std::ios::binary).write(reinterpret_cast<const char*>(jpeg.data()),
                                                      static_cast<std::streamsize>(jpeg.size()));
  // An image stack: a multi-page TIFF, filtered page by page.
  paths.push_back(dir / "stack.tif");
  cv::imwritemulti(paths.back().string(), std::vector<cv::Mat>{syntheticImage({72, 56}, 26), syntheticImage({72, 56}, 27)});
  return paths;
}

// A threshold that splits the genome's output on `image` roughly in half (a mixed mask tests
// more than an all-background one).
double medianThreshold(const Genome& g, const cv::Mat& image, cv::Size working) {
  const auto r = applyFilter(g, image, working);
  if (!r) return 0.0;
  std::vector<float> v(r->output.begin<float>(), r->output.end<float>());
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return static_cast<double>(v[v.size() / 2]);
}

bool sameBytes(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  for (int y = 0; y < a.rows; ++y)
    if (std::memcmp(a.ptr(y), b.ptr(y), a.cols * a.elemSize()) != 0) return false;
  return true;
}

cv::Mat readRaw(const fs::path& p) {
  const std::string bytes = readAll(p);
  if (bytes.size() < 8) return {};
  std::int32_t size[2];
  std::memcpy(size, bytes.data(), 8);
  if (bytes.size() != 8 + static_cast<std::size_t>(size[0]) * size[1] * 4) return {};
  cv::Mat m(size[1], size[0], CV_32FC1);
  std::memcpy(m.data, bytes.data() + 8, bytes.size() - 8);
  return m;
}

// Exports, builds and runs one genome; compares every output with applyFilter.
void buildAndCompare(const Genome& g, const ExportOptions& options, const std::string& label) {
  const fs::path work = fs::path(HANDEYE_TEST_WORK_DIR) / ("build_" + label);
  fs::remove_all(work);
  const std::vector<fs::path> images = writeImages(work / "images");
  const fs::path dir = work / "export";
  const auto exported = exportFilter(g, dir, options);
  ASSERT_TRUE(exported) << exported.message();

  const std::string cmake = quoted(HANDEYE_CMAKE_COMMAND);
  ASSERT_EQ(run(cmake + " -S " + quoted(dir) + " -B " + quoted(dir / "build") +
                    " -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=" + quoted(HANDEYE_CXX_COMPILER),
                work / "configure.log"),
            0)
      << tail(readAll(work / "configure.log"));
  ASSERT_EQ(run(cmake + " --build " + quoted(dir / "build") + " -j2", work / "build.log"), 0)
      << tail(readAll(work / "build.log"));
  const fs::path binary = dir / "build" / options.name;
  ASSERT_TRUE(fs::exists(binary));

  const fs::path out = work / "masks";
  std::string command = quoted(binary) + " --raw " + quoted(out);
  for (const fs::path& p : images) command += " " + quoted(p);
  ASSERT_EQ(run(command, work / "run.log"), 0) << readAll(work / "run.log");

  // The CLI's error paths: usage, and an image that does not decode (the others still run).
  EXPECT_EQ(run(quoted(binary), work / "usage.log"), 2);
  EXPECT_NE(readAll(work / "usage.log").find("usage: " + options.name), std::string::npos);
  std::ofstream(work / "broken.png") << "not a png";
  EXPECT_EQ(run(quoted(binary) + " " + quoted(work / "masks_broken") + " " + quoted(work / "broken.png") + " " +
                    quoted(images[0]),
                work / "broken.log"),
            1);
  EXPECT_NE(readAll(work / "broken.log").find("broken.png' does not decode"), std::string::npos)
      << readAll(work / "broken.log");
  EXPECT_TRUE(fs::exists(work / "masks_broken" / (images[0].stem().string() + ".png")));

  int pages = 0;
  for (const fs::path& p : images) {
    // The pixels `handeye evolve apply` and the import read from this file, page by page.
    auto read = handeye::imaging::readImagePages(p.string());
    ASSERT_TRUE(read.ok()) << read.message();
    if (p.stem() == "stack") EXPECT_EQ(read.value().size(), 2u);
    for (std::size_t page = 0; page < read.value().size(); ++page, ++pages) {
      SCOPED_TRACE(p.filename().string() + " page " + std::to_string(page + 1));
      const cv::Mat image = read.value()[page];
      if (p.stem() == "deep_16bit" || p.stem() == "unit_float") {
        // IMREAD_COLOR (what exports read before) cuts these to 8 bits otherwise.
        const cv::Mat plain = cv::imread(p.string(), cv::IMREAD_COLOR);
        EXPECT_FALSE(plain.size() == image.size() && cv::norm(plain, image, cv::NORM_INF) == 0);
      }
      const auto expected = applyFilter(g, image, options.working);
      ASSERT_TRUE(expected) << expected.message();
      const std::string stem = cgprt::pageName(p.stem().string(), static_cast<int>(page),
                                               static_cast<int>(read.value().size()));
      const cv::Mat mask = cv::imread((out / (stem + ".png")).string(), cv::IMREAD_UNCHANGED);
      EXPECT_TRUE(sameBytes(mask, expected->mask));
      EXPECT_EQ(mask.size(), image.size());
      const bool resized = expected->mask.size() != expected->maskWorking.size();
      EXPECT_EQ(fs::exists(out / (stem + "_working.png")), resized);
      const cv::Mat maskWorking =
          resized ? cv::imread((out / (stem + "_working.png")).string(), cv::IMREAD_UNCHANGED) : mask;
      EXPECT_TRUE(sameBytes(maskWorking, expected->maskWorking));
      EXPECT_TRUE(sameBytes(readRaw(out / (stem + ".f32")), expected->output));
      // And the plain path on the same inputs.
      std::array<cv::Mat, 7> in;
      cgprt::splitInputs(image, options.working.empty() ? image.size() : options.working, in);
      EXPECT_TRUE(sameBytes(thresholdOutput(g, runFilter(g, in)), maskWorking));
    }
  }
  EXPECT_EQ(pages, static_cast<int>(images.size()) + 1);
  EXPECT_TRUE(fs::exists(out / "stack_002.png"));
  EXPECT_FALSE(fs::exists(out / "stack.png"));
}

}  // namespace

TEST(ExportBuild, ChainOfEveryFunctionBuildsAndMatchesInProcess) {
  Genome g = chainOfEveryFunction();
  ASSERT_TRUE(validate(g)) << validate(g).message();
  ASSERT_EQ(activeNodes(g).size(), g.nodes.size());
  ASSERT_GE(g.nodes.size(), 60u);
  const cv::Mat first = syntheticImage({96, 72}, 21);
  g.threshold = medianThreshold(g, first, {});
  ExportOptions o;
  o.name = "every_function";
  o.className = "EveryFunction";
  // Every non-selection function appears once in the code.
  const std::string code = exportedFilterSource(g, o);
  for (const Node& n : g.nodes) {
    const cgprt::FunctionInfo& f = cgprt::functions()[n.function];
    if (f.uses & cgprt::kInputSelect) continue;
    const std::string call = std::string("cgprt::fn::") + (std::string(f.name) == "const" ? "constant" : f.name) + "(";
    EXPECT_NE(code.find(call), std::string::npos) << call;
  }
  buildAndCompare(g, o, "chain");
}

TEST(ExportBuild, RandomGenomeAtAWorkingSizeBuildsAndMatchesInProcess) {
  Genome g;
  std::size_t active = 0;
  for (std::uint64_t seed = 100; seed < 400 && active < 15; ++seed) {
    g = randomGenome(seed, 50, 5);
    active = activeNodes(g).size();
  }
  ASSERT_GE(active, 15u);
  ASSERT_TRUE(validate(g));
  const cv::Size working(64, 48);
  g.threshold = medianThreshold(g, syntheticImage({96, 72}, 21), working);
  ExportOptions o;
  o.name = "random-50";
  o.working = working;
  o.source = "random genome of the export build test";
  o.scores = {{"active nodes", std::to_string(active)}};
  buildAndCompare(g, o, "random");
}

// An ensemble's vote (what runs of several groups store as their final filter) is one genome:
// it exports, builds and matches in process like any other, and its mask is the members' vote.
TEST(ExportBuild, EnsembleVoteBuildsAndMatchesTheMembersVote) {
  const cv::Mat first = syntheticImage({96, 72}, 21);
  std::vector<Genome> members;
  for (std::uint64_t seed = 500; seed < 900 && members.size() < 3; ++seed) {
    Genome g = randomGenome(seed, 30, 5);
    if (activeNodes(g).size() < 6) continue;
    g.threshold = medianThreshold(g, first, {});
    g.inverted = members.size() == 1;  // one member votes with its output inverted
    const auto m = applyFilter(g, first, {});
    ASSERT_TRUE(m) << m.message();
    const double share = cv::countNonZero(m->mask) / double(m->mask.total());
    if (share < 0.2 || share > 0.8) continue;  // members whose masks have both classes
    members.push_back(g);
  }
  ASSERT_EQ(members.size(), 3u);
  auto vote = voteGenome(members);
  ASSERT_TRUE(vote) << vote.message();
  // In process: the vote genome's mask is the majority of the members' masks.
  const auto m0 = applyFilter(members[0], first, {}), m1 = applyFilter(members[1], first, {}),
             m2 = applyFilter(members[2], first, {}), v = applyFilter(*vote, first, {});
  ASSERT_TRUE(m0 && m1 && m2 && v);
  cv::Mat a = m0->mask / 255, b = m1->mask / 255, c = m2->mask / 255;
  const cv::Mat majority = (a + b + c) >= 2;
  EXPECT_EQ(cv::countNonZero(majority != v->mask), 0);
  EXPECT_GT(cv::countNonZero(majority), 0);
  EXPECT_GT(cv::countNonZero(majority == 0), 0);
  // The final row of a default run: the vote with an object filter. Drop the largest component
  // of the vote's mask on the first image.
  cv::Mat labels;
  std::vector<cgprt::ObjectShape> shapes = cgprt::objectShapes(v->mask, labels);
  ASSERT_GE(shapes.size(), 2u);
  std::vector<double> areas;
  for (const auto& s : shapes) areas.push_back(s.area);
  std::sort(areas.begin(), areas.end());
  Genome shaped = *vote;
  shaped.objects.maxArea = areas.back() - 0.5;
  const auto f = applyFilter(shaped, first, {});
  ASSERT_TRUE(f) << f.message();
  cv::Mat expected = majority.clone();
  cgprt::keepObjects(expected, shaped.objects);
  EXPECT_EQ(cv::countNonZero(expected != f->mask), 0);
  EXPECT_LT(cv::countNonZero(f->mask), cv::countNonZero(majority));
  EXPECT_GT(cv::countNonZero(f->mask), 0);
  // ... and what it keeps grown by a pixel (city-block: a 3x3 cross dilation).
  shaped.objects.grow = 1;
  const auto grown = applyFilter(shaped, first, {});
  ASSERT_TRUE(grown) << grown.message();
  cv::Mat dilated;
  cv::dilate(f->mask, dilated, cv::getStructuringElement(cv::MORPH_CROSS, cv::Size(3, 3)));
  EXPECT_EQ(cv::countNonZero(dilated != grown->mask), 0);
  EXPECT_GT(cv::countNonZero(grown->mask), cv::countNonZero(f->mask));
  ExportOptions o;
  o.name = "ensemble-vote";
  o.source = "vote of three random genomes, with an object filter that grows what it keeps";
  // The code states the filter and calls the runtime's keepObjects.
  EXPECT_NE(exportedFilterSource(shaped, o).find("cgprt::keepObjects(mask, kObjects);"), std::string::npos);
  buildAndCompare(shaped, o, "vote");
}
