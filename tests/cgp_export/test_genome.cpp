// Genome: resolve, activeNodes, selectedInputs, validate, JSON, runFilter, thresholdOutput.
#include "testgenomes.h"

#include <handeye/cgp/genome.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <limits>

using namespace handeye::cgp;
using namespace testing_cgp;

namespace {

bool equalMats(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  return cv::countNonZero(a != b) == 0;
}

// A small genome with an inactive node: n3 = gauss reads only a (n1), so n2 is inactive.
Genome smallGenome() {
  Genome g;
  g.nodes = {node("add", toInput(0, 0), toInput(0, 1)),  // n0 = in0 + in1
             node("sqrt", 1, 1),                         // n1 = sqrt(n0)
             node("add", 1, 2),                          // n2 = n1 + n0 (inactive)
             node("gauss", 2, 1, 0.0, 2)};               // n3 = gauss(n1)
  return g;
}

// Input pointer: INP, INPP, SKIP -2, INP, INP, then adds of all of them.
Genome pointerGenome() {
  Genome g;
  g.nodes = {node("INP", 1, 1),                 // n0 -> in0, ptr 1
             node("INPP", 1, 1),                // n1 -> in1, ptr 0
             node("SKIP", 1, 1, 0.0, -2),       // n2: ptr 5 -> in5
             node("INP", 1, 1),                 // n3 -> in5, ptr 6
             node("INP", 1, 1),                 // n4 -> in6, ptr 0
             node("add", 1, 2),                 // n5 = n4 + n3
             node("add", 1, 4),                 // n6 = n5 + n2
             node("add", 1, 6),                 // n7 = n6 + n1
             node("add", 1, 8)};                // n8 = n7 + n0
  return g;
}

}  // namespace

TEST(Genome, FunctionSetHasWhatTheTestsUse) {
  for (const char* name : {"add", "sub", "sqrt", "gauss", "INP", "INPP", "SKIP", "const", "mul"})
    EXPECT_GE(fid(name), 0) << name;
  EXPECT_EQ(functionName(fid("gauss")), "gauss");
  EXPECT_EQ(functionName(-1), "?");
  EXPECT_EQ(functionName(cgprt::functionCount()), "?");
}

TEST(Genome, ResolveWrapsBeyondTheStartToInputs) {
  EXPECT_FALSE(resolve(5, 2).isInput);
  EXPECT_EQ(resolve(5, 2).index, 3);
  EXPECT_FALSE(resolve(5, 5).isInput);
  EXPECT_EQ(resolve(5, 5).index, 0);
  EXPECT_TRUE(resolve(5, 6).isInput);
  EXPECT_EQ(resolve(5, 6).index, 0);
  EXPECT_TRUE(resolve(0, 1).isInput);
  EXPECT_EQ(resolve(0, 1).index, 0);
  EXPECT_EQ(resolve(2, 5).index, 2);
  EXPECT_EQ(resolve(0, 8).index, 0);  // (8 - 0 - 1) mod 7
  EXPECT_EQ(resolve(0, 14).index, 6);
}

TEST(Genome, ActiveNodesFollowOnlyTheConnectionsAFunctionReads) {
  EXPECT_EQ(activeNodes(smallGenome()), (std::vector<int>{0, 1, 3}));
  Genome g = smallGenome();
  g.nodes[3] = node("add", 1, 3);  // n3 = n2 + n0: n2 reads n1 and n0
  EXPECT_EQ(activeNodes(g), (std::vector<int>{0, 1, 2, 3}));
  g.nodes[3] = node("INP", 1, 2);  // input selection reads no node
  EXPECT_EQ(activeNodes(g), (std::vector<int>{3}));
  EXPECT_TRUE(activeNodes(Genome{}).empty());
  // Connections beyond the start read inputs, not nodes.
  Genome h;
  h.nodes = {node("add", 1, 2), node("add", toInput(1, 3), toInput(1, 4))};
  EXPECT_EQ(activeNodes(h), (std::vector<int>{1}));
}

TEST(Genome, ActiveNodesOfEveryFunctionChainAreAll) {
  const Genome g = chainOfEveryFunction();
  ASSERT_TRUE(validate(g)) << validate(g).message();
  EXPECT_EQ(static_cast<int>(g.nodes.size()), cgprt::functionCount());
  EXPECT_EQ(activeNodes(g).size(), g.nodes.size());
}

TEST(Genome, InputPointerSemantics) {
  const Genome g = pointerGenome();
  ASSERT_TRUE(validate(g)) << validate(g).message();
  EXPECT_EQ(activeNodes(g).size(), g.nodes.size());
  EXPECT_EQ(selectedInputs(g), (std::vector<int>{0, 1, 5, 5, 6, -1, -1, -1, -1}));
  const auto in = constantInputs({5, 4}, {1, 11, 21, 31, 41, 51, 61});
  std::vector<cv::Mat> outs;
  const cv::Mat out = runFilter(g, in, &outs);
  ASSERT_EQ(out.type(), CV_32FC1);
  ASSERT_EQ(out.size(), cv::Size(5, 4));
  EXPECT_FLOAT_EQ(out.at<float>(2, 3), 1 + 11 + 51 + 51 + 61);
  EXPECT_TRUE(equalMats(outs[2], in[5]));
  EXPECT_TRUE(equalMats(outs[4], in[6]));
}

TEST(Genome, InactiveInputSelectionDoesNotMoveThePointer) {
  Genome g = pointerGenome();
  // Insert an inactive INP before n0 and shift every connection that would now skip it.
  Genome h;
  h.nodes.push_back(node("INP", 1, 1));
  for (std::size_t i = 0; i < g.nodes.size(); ++i) h.nodes.push_back(g.nodes[i]);
  ASSERT_TRUE(validate(h));
  const std::vector<int> active = activeNodes(h);
  EXPECT_EQ(active.front(), 1);
  EXPECT_EQ(selectedInputs(h)[0], -1);
  EXPECT_EQ(selectedInputs(h)[1], 0);
  const auto in = constantInputs({3, 3}, {1, 11, 21, 31, 41, 51, 61});
  EXPECT_FLOAT_EQ(runFilter(h, in).at<float>(1, 1), 1 + 11 + 51 + 51 + 61);
}

TEST(Genome, SkipWrapsNegativeAndLargeOffsets) {
  Genome g;
  g.nodes = {node("SKIP", 1, 1, 0.0, -16)};  // (0 - 16) mod 7 = 5
  EXPECT_EQ(selectedInputs(g), (std::vector<int>{5}));
  g.nodes = {node("SKIP", 1, 1, 0.0, 16)};  // 16 mod 7 = 2
  EXPECT_EQ(selectedInputs(g), (std::vector<int>{2}));
  g.nodes = {node("INPP", 1, 1), node("INPP", 1, 1), node("add", 1, 2)};  // in0, then in6
  EXPECT_EQ(selectedInputs(g), (std::vector<int>{0, 6, -1}));
  const auto in = constantInputs({2, 2}, {1, 2, 3, 4, 5, 6, 7});
  EXPECT_FLOAT_EQ(runFilter(g, in).at<float>(0, 0), 7 + 1);
}

TEST(Genome, RunFilterComputesBinaryFunctionsOnTheRightOperands) {
  const auto in = randomInputs({13, 7}, 42);
  Genome g;
  g.nodes = {node("sub", toInput(0, 0), toInput(0, 2))};  // in0 - in2
  const cv::Mat out = runFilter(g, in);
  cv::Mat expected = in[0] - in[2];
  EXPECT_TRUE(equalMats(out, expected));
  g.nodes = {node("add", toInput(0, 3), toInput(0, 5)), node("mul", 1, toInput(1, 1))};  // (in3+in5)*in1
  std::vector<cv::Mat> outs;
  const cv::Mat out2 = runFilter(g, in, &outs);
  cv::Mat sum = in[3] + in[5];
  EXPECT_TRUE(equalMats(outs[0], sum));
  EXPECT_TRUE(equalMats(out2, sum.mul(in[1])));
}

TEST(Genome, RunFilterLeavesInactiveNodesEmptyAndOutputsAreFresh) {
  const auto in = randomInputs({8, 6}, 3);
  std::vector<cv::Mat> outs;
  const Genome g = smallGenome();
  runFilter(g, in, &outs);
  ASSERT_EQ(outs.size(), 4u);
  EXPECT_FALSE(outs[0].empty());
  EXPECT_TRUE(outs[2].empty());
  Genome h;
  h.nodes = {node("INP", 1, 1)};
  cv::Mat out = runFilter(h, in);
  EXPECT_TRUE(equalMats(out, in[0]));
  EXPECT_NE(out.data, in[0].data);  // never shares the caller's input
}

TEST(Genome, ConstNodeFillsP0) {
  Genome g;
  g.nodes = {node("const", 1, 1, 3.25)};
  const cv::Mat out = runFilter(g, randomInputs({4, 3}, 1));
  ASSERT_EQ(out.size(), cv::Size(4, 3));
  EXPECT_FLOAT_EQ(out.at<float>(2, 1), 3.25f);
}

TEST(Genome, ThresholdOutputAndInversion) {
  cv::Mat out = (cv::Mat_<float>(1, 5) << -1.0f, 0.0f, 0.5f, 0.50001f, 300.0f);
  Genome g;
  g.threshold = 0.5;
  cv::Mat m = thresholdOutput(g, out);
  ASSERT_EQ(m.type(), CV_8UC1);
  EXPECT_EQ(m.at<uchar>(0, 0), 0);
  EXPECT_EQ(m.at<uchar>(0, 2), 0);  // equal to the threshold is background
  EXPECT_EQ(m.at<uchar>(0, 3), 255);
  EXPECT_EQ(m.at<uchar>(0, 4), 255);
  g.inverted = true;
  m = thresholdOutput(g, out);
  EXPECT_EQ(m.at<uchar>(0, 0), 255);
  EXPECT_EQ(m.at<uchar>(0, 2), 255);
  EXPECT_EQ(m.at<uchar>(0, 3), 0);
  EXPECT_TRUE(thresholdOutput(g, cv::Mat()).empty());
}

TEST(Genome, ValidateNamesNodeAndGene) {
  const Genome ok = smallGenome();
  EXPECT_TRUE(validate(ok));
  EXPECT_EQ(validate(Genome{}).message(), "the genome has no nodes");
  const int maxCon = 4 + kInputCount;
  struct Case {
    void (*edit)(Node&);
    std::string message;
  };
  const std::vector<Case> cases = {
      {[](Node& n) { n.function = 999; }, "node 1: function = 999 is outside [0, " + std::to_string(cgprt::functionCount() - 1) + "]"},
      {[](Node& n) { n.function = -1; }, "node 1: function = -1 is outside [0, " + std::to_string(cgprt::functionCount() - 1) + "]"},
      {[](Node& n) { n.con0 = 0; }, "node 1: con0 = 0 is outside [1, " + std::to_string(maxCon) + "]"},
      {[](Node& n) { n.con1 = 12; }, "node 1: con1 = 12 is outside [1, " + std::to_string(maxCon) + "]"},
      {[](Node& n) { n.p0 = std::numeric_limits<double>::quiet_NaN(); }, "node 1: p0 is not finite"},
      {[](Node& n) { n.p0 = std::numeric_limits<double>::infinity(); }, "node 1: p0 is not finite"},
      {[](Node& n) { n.p1 = 40; }, "node 1: p1 = 40 is outside [-16, 16]"},
      {[](Node& n) { n.p2 = -17; }, "node 1: p2 = -17 is outside [-16, 16]"},
      {[](Node& n) { n.gaborFreq = -1; }, "node 1: gaborFreq = -1 is outside [0, 16]"},
      {[](Node& n) { n.gaborOrient = 9; }, "node 1: gaborOrient = 9 is outside [-8, 8]"},
  };
  for (const Case& c : cases) {
    Genome g = ok;
    c.edit(g.nodes[1]);
    EXPECT_EQ(validate(g).message(), c.message);
  }
  Genome g = ok;
  g.threshold = std::numeric_limits<double>::infinity();
  EXPECT_EQ(validate(g).message(), "threshold is not finite");
}

TEST(GenomeJson, RoundTripKeepsEveryGene) {
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    Genome g = randomGenome(seed, 50, 57);
    g.nodes[3].p0 = 0.1 + 0.2;  // not representable in short decimal
    g.nodes[4].p0 = -1e-300;
    g.threshold = 12.345678901234567;
    ASSERT_TRUE(validate(g));
    const auto back = fromJson(toJson(g));
    ASSERT_TRUE(back) << back.message();
    EXPECT_EQ(*back, g);
  }
}

TEST(GenomeJson, UsesFunctionNamesAndTheFormatTag) {
  const Genome g = smallGenome();
  const nlohmann::json j = nlohmann::json::parse(toJson(g));
  EXPECT_EQ(j["format"], "handeye-cgp-genome");
  EXPECT_EQ(j["version"], 1);
  ASSERT_EQ(j["nodes"].size(), 4u);
  EXPECT_EQ(j["nodes"][0]["f"], "add");
  EXPECT_EQ(j["nodes"][3]["f"], "gauss");
  EXPECT_EQ(j["nodes"][3]["p1"], 2);
  EXPECT_EQ(j["nodes"][0]["c1"], 2);
}

namespace {
std::string edited(const Genome& g, void (*edit)(nlohmann::json&)) {
  nlohmann::json j = nlohmann::json::parse(toJson(g));
  edit(j);
  return j.dump();
}
}  // namespace

TEST(GenomeJson, BadInputsGiveSpecificMessages) {
  const Genome g = randomGenome(7, 10, 17);
  ASSERT_TRUE(validate(g));
  const std::string text = toJson(g);

  const auto truncated = fromJson(text.substr(0, text.size() / 2));
  ASSERT_FALSE(truncated);
  EXPECT_EQ(truncated.message().rfind("genome JSON is truncated or malformed: ", 0), 0u) << truncated.message();
  EXPECT_GT(truncated.message().size(), std::string("genome JSON is truncated or malformed: ").size());
  EXPECT_FALSE(fromJson(""));
  EXPECT_EQ(fromJson("[1, 2]").message(), "genome JSON is not an object");

  struct Case {
    void (*edit)(nlohmann::json&);
    std::string message;
  };
  const std::vector<Case> cases = {
      {[](nlohmann::json& j) { j["nodes"][7]["f"] = "foo"; }, "node 7 has unknown function 'foo'"},
      {[](nlohmann::json& j) { j["nodes"][3]["p1"] = 40; }, "node 3: p1 = 40 is outside [-16, 16]"},
      {[](nlohmann::json& j) { j["nodes"][3]["p2"] = 17; }, "node 3: p2 = 17 is outside [-16, 16]"},
      {[](nlohmann::json& j) { j["nodes"][2]["gf"] = 17; }, "node 2: gaborFreq = 17 is outside [0, 16]"},
      {[](nlohmann::json& j) { j["nodes"][2]["go"] = -9; }, "node 2: gaborOrient = -9 is outside [-8, 8]"},
      {[](nlohmann::json& j) { j["nodes"][5]["c0"] = 0; }, "node 5: con0 = 0 is outside [1, 17]"},
      {[](nlohmann::json& j) { j["nodes"][5]["c1"] = 18; }, "node 5: con1 = 18 is outside [1, 17]"},
      {[](nlohmann::json& j) { j["nodes"][5]["c1"] = 5000000000LL; }, "node 5: c1 = 5000000000 is out of range"},
      {[](nlohmann::json& j) { j["nodes"][1]["p0"] = nullptr; }, "node 1: p0 is not finite"},
      {[](nlohmann::json& j) { j["nodes"][1]["p0"] = "x"; }, "node 1: field 'p0' is not a number"},
      {[](nlohmann::json& j) { j["nodes"][2].erase("p1"); }, "node 2 has no field 'p1'"},
      {[](nlohmann::json& j) { j["nodes"][2].erase("f"); }, "node 2 has no field 'f'"},
      {[](nlohmann::json& j) { j["nodes"][2]["p1"] = 1.5; }, "node 2: field 'p1' is not an integer"},
      {[](nlohmann::json& j) { j["nodes"][2] = 3; }, "node 2 is not an object"},
      {[](nlohmann::json& j) { j["format"] = "handeye-cgp-params"; },
       "genome JSON has format 'handeye-cgp-params', expected 'handeye-cgp-genome'"},
      {[](nlohmann::json& j) { j.erase("format"); }, "genome JSON has no field 'format'"},
      {[](nlohmann::json& j) { j["version"] = 4; },
       "genome JSON version 4 is not supported (this handeye reads versions 1 to 3)"},
      {[](nlohmann::json& j) { j["version"] = 0; },
       "genome JSON version 0 is not supported (this handeye reads versions 1 to 3)"},
      {[](nlohmann::json& j) { j["version"] = 2; j["objects"] = {{"grow", 1}}; },
       "genome JSON version 2 has a growing object filter ('objects.grow' needs version 3)"},
      {[](nlohmann::json& j) { j["version"] = 3; j["objects"] = {{"grow", 1.5}}; },
       "genome JSON: objects.grow is not an integer"},
      {[](nlohmann::json& j) { j["version"] = 3; j["objects"] = {{"grow", -17}}; },
       "genome JSON: objects.grow -17 is outside [-16, 16]"},
      {[](nlohmann::json& j) { j["version"] = 3; j["objects"] = {{"grow", 18446744073709551615ULL}}; },
       "genome JSON: objects.grow 18446744073709551615 is outside [-16, 16]"},
      {[](nlohmann::json& j) { j["objects"] = {{"minArea", 4}}; },
       "genome JSON version 1 has an object filter ('objects' needs version 2)"},
      {[](nlohmann::json& j) { j["version"] = 2; j["objects"] = 4; }, "genome JSON: field 'objects' is not an object"},
      {[](nlohmann::json& j) { j["version"] = 2; j["objects"] = {{"minSize", 4}}; },
       "genome JSON: objects has unknown bound 'minSize'"},
      {[](nlohmann::json& j) { j["version"] = 2; j["objects"] = {{"maxArea", "big"}}; },
       "genome JSON: objects.maxArea is not a number"},
      {[](nlohmann::json& j) { j["version"] = 2; j["objects"] = {{"minArea", 40}, {"maxArea", 20}}; },
       "objects: minArea 40 is above maxArea 20"},
      {[](nlohmann::json& j) { j["version"] = 2; j["objects"] = {{"minWidth", -1}}; },
       "objects: minWidth is negative or not finite"},
      {[](nlohmann::json& j) { j.erase("nodes"); }, "genome JSON has no field 'nodes'"},
      {[](nlohmann::json& j) { j["nodes"] = nlohmann::json::array(); }, "the genome has no nodes"},
      {[](nlohmann::json& j) { j.erase("threshold"); }, "genome JSON has no field 'threshold'"},
      {[](nlohmann::json& j) { j["inverted"] = 1; }, "genome JSON: field 'inverted' is not true or false"},
  };
  for (const Case& c : cases) {
    const auto r = fromJson(edited(g, c.edit));
    ASSERT_FALSE(r) << c.message;
    EXPECT_EQ(r.message(), c.message);
  }
}

// An object filter makes the genome version 2 with only the bounds that drop anything; without
// one the JSON is version 1 exactly as before (older readers keep reading it).
TEST(GenomeJson, ObjectFilterRoundTripsAsVersionTwo) {
  Genome g = randomGenome(7, 10, 17);
  const nlohmann::json plain = nlohmann::json::parse(toJson(g));
  EXPECT_EQ(plain.at("version"), 1);
  EXPECT_FALSE(plain.contains("objects"));
  g.objects.minArea = 31.5;
  g.objects.maxElongation = 1.97;
  const std::string text = toJson(g);
  const nlohmann::json j = nlohmann::json::parse(text);
  EXPECT_EQ(j.at("version"), 2);
  EXPECT_EQ(j.at("objects"), (nlohmann::json{{"minArea", 31.5}, {"maxElongation", 1.97}}));
  const auto back = fromJson(text);
  ASSERT_TRUE(back) << back.message();
  EXPECT_EQ(*back, g);
  EXPECT_TRUE(std::isinf(back->objects.maxArea));
  EXPECT_EQ(back->objects.minWidth, 0.0);
  // A version-2 genome whose bounds keep everything reads as a genome without a filter.
  nlohmann::json empty = plain;
  empty["version"] = 2;
  empty["objects"] = nlohmann::json::object();
  const auto none = fromJson(empty.dump());
  ASSERT_TRUE(none) << none.message();
  EXPECT_FALSE(none->objects.active());
  // Growing or shrinking the kept components makes it version 3 (a reader of version 2 would
  // otherwise refuse "grow" as an unknown bound); version 3 reads without a grow as well.
  g.objects.grow = -2;
  const nlohmann::json grown = nlohmann::json::parse(toJson(g));
  EXPECT_EQ(grown.at("version"), 3);
  EXPECT_EQ(grown.at("objects").at("grow"), -2);
  const auto grownBack = fromJson(grown.dump());
  ASSERT_TRUE(grownBack) << grownBack.message();
  EXPECT_EQ(*grownBack, g);
  Genome onlyGrow = randomGenome(7, 10, 17);
  onlyGrow.objects.grow = 1;
  EXPECT_TRUE(onlyGrow.objects.active());
  EXPECT_FALSE(onlyGrow.objects.dropsComponents());
  EXPECT_EQ(nlohmann::json::parse(toJson(onlyGrow)).at("objects"), (nlohmann::json{{"grow", 1}}));
  nlohmann::json v3 = j;
  v3["version"] = 3;
  const auto v3back = fromJson(v3.dump());
  ASSERT_TRUE(v3back) << v3back.message();
  EXPECT_EQ(v3back->objects.grow, 0);
}
