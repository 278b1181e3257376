// Graph of the active nodes (Fig. 9): .dot text, thumbnails, .svg and .png via Graphviz.
#include "testgenomes.h"

#include <handeye/cgp/graph.h>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

using namespace handeye::cgp;
using namespace testing_cgp;
namespace fs = std::filesystem;

namespace {

fs::path workDir(const std::string& name) {
  const fs::path p = fs::path(HANDEYE_TEST_WORK_DIR) / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

std::string readAll(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

std::size_t countOf(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

// A genome with active, inactive and input-selection nodes.
Genome mixedGenome() {
  Genome g;
  g.nodes = {node("INP", 1, 1),                          // n0 -> in0
             node("gauss", 1, 1, 0.0, 3),                // n1 = gauss(n0)
             node("erode", 1, 1, 0.0, 2),                // n2 inactive
             node("add", 2, toInput(3, 4)),              // n3 = n1 + in4
             node("sqrt", 1, 1)};                        // n4 = sqrt(n3)
  g.threshold = 7.5;
  return g;
}

// RAII PATH override.
struct PathGuard {
  std::string saved;
  explicit PathGuard(const char* value) {
    const char* p = std::getenv("PATH");
    saved = p ? p : "";
    setenv("PATH", value, 1);
  }
  ~PathGuard() { setenv("PATH", saved.c_str(), 1); }
};

}  // namespace

TEST(Graph, DotHasOneBoxPerActiveNodeWithItsFunction) {
  const Genome g = mixedGenome();
  ASSERT_TRUE(validate(g));
  const std::string dot = graphDot(g);
  EXPECT_EQ(dot.rfind("digraph", 0), 0u);
  for (int i : activeNodes(g)) {
    const std::string label = "node " + std::to_string(i) + ": " + functionName(g.nodes[static_cast<std::size_t>(i)].function);
    EXPECT_EQ(countOf(dot, label), 1u) << label;
    EXPECT_EQ(countOf(dot, "  n" + std::to_string(i) + " [label="), 1u);
  }
  EXPECT_EQ(countOf(dot, "node 2: erode"), 0u);  // inactive
  EXPECT_EQ(countOf(dot, "n2 ["), 0u);
  EXPECT_NE(dot.find("p1=3"), std::string::npos);       // gauss parameter
  EXPECT_NE(dot.find("-&gt; in[0]"), std::string::npos);  // INP folded
  EXPECT_NE(dot.find("in4 -> n3"), std::string::npos);
  EXPECT_NE(dot.find("n4 -> output"), std::string::npos);
  EXPECT_NE(dot.find("output &gt; 7.5"), std::string::npos);
  EXPECT_EQ(dot.find("IMG"), std::string::npos);  // no thumbnails asked for
  EXPECT_NE(graphDot(g, "th").find("<IMG SRC=\"th/n3.png\"/>"), std::string::npos);
}

TEST(Graph, DotFileWritesThumbnailsBesideIt) {
  const fs::path dir = workDir("graph_dot");
  const Genome g = mixedGenome();
  const auto in = randomInputs({64, 48}, 4);
  const auto r = writeGraph(g, in, dir / "filter.dot");
  ASSERT_TRUE(r) << r.message();
  const std::string dot = readAll(dir / "filter.dot");
  EXPECT_NE(dot.find("filter_thumbs/n4.png"), std::string::npos);
  for (int i : activeNodes(g)) {
    const cv::Mat t = cv::imread((dir / "filter_thumbs" / ("n" + std::to_string(i) + ".png")).string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(t.empty()) << i;
    EXPECT_EQ(t.size(), cv::Size(64, 48));
  }
  EXPECT_FALSE(fs::exists(dir / "filter_thumbs" / "n2.png"));
  EXPECT_TRUE(fs::exists(dir / "filter_thumbs" / "output.png"));
}

TEST(Graph, SvgStandsAloneAndPngDecodes) {
  const fs::path dir = workDir("graph_render");
  const Genome g = mixedGenome();
  const auto in = randomInputs({80, 60}, 5);
  const auto svg = writeGraph(g, in, dir / "graph.svg");
  ASSERT_TRUE(svg) << svg.message();
  const std::string text = readAll(dir / "graph.svg");
  EXPECT_NE(text.find("<svg"), std::string::npos);
  // 4 active nodes + in0 + in4 + output = 7 images, all embedded.
  EXPECT_EQ(countOf(text, "data:image/png;base64,"), 7u);
  EXPECT_EQ(text.find("handeye-graph-"), std::string::npos);  // no path to the temp folder
  EXPECT_NE(text.find("gauss"), std::string::npos);

  const auto png = writeGraph(g, in, dir / "graph.png");
  ASSERT_TRUE(png) << png.message();
  const cv::Mat image = cv::imread((dir / "graph.png").string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty());
  EXPECT_GT(image.cols, 100);
  EXPECT_GT(image.rows, 200);  // five levels of boxes with thumbnails
  cv::Scalar mean, stddev;
  cv::meanStdDev(image, mean, stddev);
  EXPECT_GT(stddev[0], 10.0);
}

TEST(Graph, ErrorsNameTheProblem) {
  const fs::path dir = workDir("graph_errors");
  const Genome g = mixedGenome();
  const auto in = randomInputs({16, 12}, 6);
  EXPECT_EQ(writeGraph(g, in, dir / "g.txt").message(),
            "graph file '" + (dir / "g.txt").string() + "' must end in .dot, .svg or .png");
  auto bad = in;
  bad[3] = cv::Mat(5, 5, CV_32FC1, cv::Scalar(0));
  EXPECT_EQ(writeGraph(g, bad, dir / "g.dot").message(), "input 3 is 5x5 but input 0 is 16x12");
  bad[3] = cv::Mat();
  EXPECT_EQ(writeGraph(g, bad, dir / "g.dot").message(), "input 3 (blue) is empty");
  Genome invalid = g;
  invalid.nodes[1].gaborOrient = 12;
  EXPECT_EQ(writeGraph(invalid, in, dir / "g.png").message(),
            "cannot draw an invalid genome: node 1: gaborOrient = 12 is outside [-8, 8]");
  {
    PathGuard guard("/nonexistent-handeye");
    EXPECT_EQ(writeGraph(g, in, dir / "g.svg").message(), "graphviz 'dot' was not found; install the graphviz package");
    // .dot needs no Graphviz.
    EXPECT_TRUE(writeGraph(g, in, dir / "g.dot"));
  }
  EXPECT_FALSE(fs::exists(dir / "g.svg"));
}
