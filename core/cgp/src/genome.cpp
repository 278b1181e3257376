#include <handeye/cgp/genome.h>

#include <handeye/common/numbers.h>

#include <cgpruntime.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <utility>
#include <string_view>

namespace handeye::cgp {
namespace {

constexpr const char* kFormatTag = "handeye-cgp-genome";
constexpr int kFormatVersion = 1;
/// The version of a genome with an active object filter (the "objects" field).
constexpr int kObjectsVersion = 2;
/// The version of a genome whose object filter grows or shrinks the mask ("objects"."grow").
constexpr int kGrowVersion = 3;
/// The largest |ObjectBounds::grow| a genome may hold.
constexpr int kMaxGrow = 16;

// The object bounds as JSON keys, in the order written.
constexpr std::array<std::pair<const char*, double cgprt::ObjectBounds::*>, 6> kBounds{{
    {"minArea", &cgprt::ObjectBounds::minArea},
    {"maxArea", &cgprt::ObjectBounds::maxArea},
    {"minWidth", &cgprt::ObjectBounds::minWidth},
    {"maxWidth", &cgprt::ObjectBounds::maxWidth},
    {"minElongation", &cgprt::ObjectBounds::minElongation},
    {"maxElongation", &cgprt::ObjectBounds::maxElongation}}};

unsigned usesOf(int function) {
  if (function < 0 || function >= cgprt::functionCount()) return 0;
  return cgprt::functions()[function].uses;
}

// Which input-selection function a node runs; the table marks them with kInputSelect and the
// evaluator tells them apart by name (Table I: INP, INPP, SKIP).
enum class Select { None, Inp, Inpp, Skip };

Select selectKind(int function) {
  if (!(usesOf(function) & cgprt::kInputSelect)) return Select::None;
  const std::string_view name = cgprt::functions()[function].name;
  if (name == "INP") return Select::Inp;
  if (name == "INPP") return Select::Inpp;
  if (name == "SKIP") return Select::Skip;
  return Select::None;
}

int positiveMod(int v, int m) {
  const int r = v % m;
  return r < 0 ? r + m : r;
}

// Runs the input pointer over the active nodes in ascending order and records what each
// active input-selection node returns (-1 elsewhere).
std::vector<int> pointerWalk(const Genome& g, const std::vector<int>& active) {
  std::vector<int> selected(g.nodes.size(), -1);
  int ptr = 0;
  for (int i : active) {
    const Node& n = g.nodes[static_cast<std::size_t>(i)];
    switch (selectKind(n.function)) {
      case Select::Inp:
        selected[static_cast<std::size_t>(i)] = ptr;
        ptr = positiveMod(ptr + 1, kInputCount);
        break;
      case Select::Inpp:
        selected[static_cast<std::size_t>(i)] = ptr;
        ptr = positiveMod(ptr - 1, kInputCount);
        break;
      case Select::Skip:
        ptr = positiveMod(ptr + n.p1, kInputCount);
        selected[static_cast<std::size_t>(i)] = ptr;
        break;
      case Select::None:
        break;
    }
  }
  return selected;
}

// A bound as a user reads it: "31", "1.97", "inf".
std::string shortText(double v) { return numbers::general(v); }

std::string rangeMessage(int node, const char* gene, long long value, long long lo, long long hi) {
  return "node " + std::to_string(node) + ": " + gene + " = " + std::to_string(value) +
         " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
}

}  // namespace

Source resolve(int node, int con) {
  if (node - con >= 0) return Source{false, node - con};
  return Source{true, positiveMod(con - node - 1, kInputCount)};
}

std::string functionName(int index) {
  if (index < 0 || index >= cgprt::functionCount()) return "?";
  return cgprt::functions()[index].name;
}

std::vector<int> activeNodes(const Genome& g) {
  const int n = static_cast<int>(g.nodes.size());
  if (n == 0) return {};
  std::vector<char> mark(static_cast<std::size_t>(n), 0);
  std::vector<int> stack{n - 1};
  mark[static_cast<std::size_t>(n - 1)] = 1;
  while (!stack.empty()) {
    const int i = stack.back();
    stack.pop_back();
    const Node& node = g.nodes[static_cast<std::size_t>(i)];
    const unsigned uses = usesOf(node.function);
    if (uses & cgprt::kInputSelect) continue;  // reads the input pointer, not a node
    auto follow = [&](int con) {
      const Source s = resolve(i, con);
      if (!s.isInput && s.index >= 0 && s.index < n && !mark[static_cast<std::size_t>(s.index)]) {
        mark[static_cast<std::size_t>(s.index)] = 1;
        stack.push_back(s.index);
      }
    };
    if (uses & cgprt::kUsesA) follow(node.con0);
    if (uses & cgprt::kUsesB) follow(node.con1);
  }
  std::vector<int> active;
  for (int i = 0; i < n; ++i)
    if (mark[static_cast<std::size_t>(i)]) active.push_back(i);
  return active;
}

std::vector<int> selectedInputs(const Genome& g) { return pointerWalk(g, activeNodes(g)); }

Result<void> validate(const Genome& g) {
  if (g.nodes.empty()) return fail("the genome has no nodes");
  const int count = cgprt::functionCount();
  const long long maxCon = static_cast<long long>(g.nodes.size()) + kInputCount;
  for (std::size_t k = 0; k < g.nodes.size(); ++k) {
    const int i = static_cast<int>(k);
    const Node& n = g.nodes[k];
    if (n.function < 0 || n.function >= count)
      return fail(rangeMessage(i, "function", n.function, 0, count - 1));
    if (n.con0 < 1 || n.con0 > maxCon) return fail(rangeMessage(i, "con0", n.con0, 1, maxCon));
    if (n.con1 < 1 || n.con1 > maxCon) return fail(rangeMessage(i, "con1", n.con1, 1, maxCon));
    if (!std::isfinite(n.p0)) return fail("node " + std::to_string(i) + ": p0 is not finite");
    // Table II: integer parameters lie in [-16, 16], Gabor frequency [0, 16], orientation [-8, 8].
    if (n.p1 < kIntParamMin || n.p1 > kIntParamMax)
      return fail(rangeMessage(i, "p1", n.p1, kIntParamMin, kIntParamMax));
    if (n.p2 < kIntParamMin || n.p2 > kIntParamMax)
      return fail(rangeMessage(i, "p2", n.p2, kIntParamMin, kIntParamMax));
    if (n.gaborFreq < kGaborFreqMin || n.gaborFreq > kGaborFreqMax)
      return fail(rangeMessage(i, "gaborFreq", n.gaborFreq, kGaborFreqMin, kGaborFreqMax));
    if (n.gaborOrient < kGaborOrientMin || n.gaborOrient > kGaborOrientMax)
      return fail(rangeMessage(i, "gaborOrient", n.gaborOrient, kGaborOrientMin, kGaborOrientMax));
  }
  if (!std::isfinite(g.threshold)) return fail("threshold is not finite");
  for (std::size_t k = 0; k < kBounds.size(); k += 2) {
    const auto [loName, lo] = kBounds[k];
    const auto [hiName, hi] = kBounds[k + 1];
    const double a = g.objects.*lo, b = g.objects.*hi;
    if (!(a >= 0.0) || !std::isfinite(a)) return fail(std::string("objects: ") + loName + " is negative or not finite");
    if (!(b >= 0.0)) return fail(std::string("objects: ") + hiName + " is negative or not a number");
    if (a > b)
      return fail(std::string("objects: ") + loName + " " + shortText(a) + " is above " + hiName + " " + shortText(b));
  }
  if (g.objects.grow < -kMaxGrow || g.objects.grow > kMaxGrow)
    return fail("objects: grow " + std::to_string(g.objects.grow) + " is outside [" + std::to_string(-kMaxGrow) + ", " +
                std::to_string(kMaxGrow) + "]");
  return success();
}

std::string toJson(const Genome& g) {
  nlohmann::json nodes = nlohmann::json::array();
  for (const Node& n : g.nodes) {
    nodes.push_back({{"f", functionName(n.function)},
                     {"c0", n.con0},
                     {"c1", n.con1},
                     {"p0", n.p0},
                     {"p1", n.p1},
                     {"p2", n.p2},
                     {"gf", n.gaborFreq},
                     {"go", n.gaborOrient}});
  }
  const bool objects = g.objects.active();
  nlohmann::json j = {{"format", kFormatTag},
                      {"version", g.objects.grow != 0 ? kGrowVersion : objects ? kObjectsVersion : kFormatVersion},
                      {"threshold", g.threshold},
                      {"inverted", g.inverted},
                      {"nodes", std::move(nodes)}};
  if (objects) {
    nlohmann::json o = nlohmann::json::object();
    const cgprt::ObjectBounds none;
    for (const auto& [key, field] : kBounds)
      if (g.objects.*field != none.*field) o[key] = g.objects.*field;
    if (g.objects.grow != 0) o["grow"] = g.objects.grow;
    j["objects"] = std::move(o);
  }
  return j.dump();
}

Result<Genome> fromJson(const std::string& json) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(json);
  } catch (const nlohmann::json::exception& e) {
    return fail(std::string("genome JSON is truncated or malformed: ") + e.what());
  }
  if (!j.is_object()) return fail("genome JSON is not an object");
  auto format = j.find("format");
  if (format == j.end()) return fail("genome JSON has no field 'format'");
  if (!format->is_string() || format->get<std::string>() != kFormatTag)
    return fail("genome JSON has format '" +
                (format->is_string() ? format->get<std::string>() : format->dump()) +
                "', expected '" + kFormatTag + "'");
  auto version = j.find("version");
  if (version == j.end()) return fail("genome JSON has no field 'version'");
  if (!version->is_number_integer() || version->get<long long>() < kFormatVersion ||
      version->get<long long>() > kGrowVersion)
    return fail("genome JSON version " + version->dump() + " is not supported (this handeye reads versions " +
                std::to_string(kFormatVersion) + " to " + std::to_string(kGrowVersion) + ")");

  Genome g;
  auto threshold = j.find("threshold");
  if (threshold == j.end()) return fail("genome JSON has no field 'threshold'");
  if (!threshold->is_number()) return fail("genome JSON: field 'threshold' is not a number");
  g.threshold = threshold->get<double>();
  auto inverted = j.find("inverted");
  if (inverted == j.end()) return fail("genome JSON has no field 'inverted'");
  if (!inverted->is_boolean()) return fail("genome JSON: field 'inverted' is not true or false");
  g.inverted = inverted->get<bool>();
  if (auto objects = j.find("objects"); objects != j.end()) {
    if (version->get<long long>() < kObjectsVersion)
      return fail("genome JSON version " + version->dump() + " has an object filter ('objects' needs version " +
                  std::to_string(kObjectsVersion) + ")");
    if (!objects->is_object()) return fail("genome JSON: field 'objects' is not an object");
    for (const auto& [key, value] : objects->items()) {
      if (key == "grow") {
        if (version->get<long long>() < kGrowVersion)
          return fail("genome JSON version " + version->dump() + " has a growing object filter ('objects.grow' needs version " +
                      std::to_string(kGrowVersion) + ")");
        if (!value.is_number_integer()) return fail("genome JSON: objects.grow is not an integer");
        // As a double, so that no 64-bit value wraps into the range.
        const double v = value.get<double>();
        if (v < -kMaxGrow || v > kMaxGrow)
          return fail("genome JSON: objects.grow " + value.dump() + " is outside [" + std::to_string(-kMaxGrow) + ", " +
                      std::to_string(kMaxGrow) + "]");
        g.objects.grow = static_cast<int>(v);
        continue;
      }
      // (clang before 16 cannot capture a structured binding in a lambda)
      const std::string& name = key;
      const auto bound = std::find_if(kBounds.begin(), kBounds.end(), [&](const auto& b) { return name == b.first; });
      if (bound == kBounds.end()) return fail("genome JSON: objects has unknown bound '" + key + "'");
      if (!value.is_number()) return fail("genome JSON: objects." + key + " is not a number");
      g.objects.*(bound->second) = value.get<double>();
    }
  }
  auto nodes = j.find("nodes");
  if (nodes == j.end()) return fail("genome JSON has no field 'nodes'");
  if (!nodes->is_array()) return fail("genome JSON: field 'nodes' is not an array");

  for (std::size_t k = 0; k < nodes->size(); ++k) {
    const nlohmann::json& jn = (*nodes)[k];
    const std::string where = "node " + std::to_string(k);
    if (!jn.is_object()) return fail(where + " is not an object");
    Node n;
    auto f = jn.find("f");
    if (f == jn.end()) return fail(where + " has no field 'f'");
    if (!f->is_string()) return fail(where + ": field 'f' is not a function name");
    n.function = cgprt::findFunction(f->get<std::string>());
    if (n.function < 0) return fail(where + " has unknown function '" + f->get<std::string>() + "'");
    // Integer genes are read as 64-bit so that 1e12 reports "outside [..]", not a wrap-around.
    auto readInt = [&](const char* key, int& out) -> Result<void> {
      auto it = jn.find(key);
      if (it == jn.end()) return fail(where + " has no field '" + key + "'");
      if (!it->is_number_integer()) return fail(where + ": field '" + key + "' is not an integer");
      const long long v = it->get<long long>();
      if (v < -1000000000LL || v > 1000000000LL)
        return fail(where + ": " + key + " = " + std::to_string(v) + " is out of range");
      out = static_cast<int>(v);
      return success();
    };
    const std::array<std::pair<const char*, int*>, 6> genes{{{"c0", &n.con0},
                                                             {"c1", &n.con1},
                                                             {"p1", &n.p1},
                                                             {"p2", &n.p2},
                                                             {"gf", &n.gaborFreq},
                                                             {"go", &n.gaborOrient}}};
    for (const auto& [key, dst] : genes) {
      auto r = readInt(key, *dst);
      if (!r) return r.error();
    }
    auto p0 = jn.find("p0");
    if (p0 == jn.end()) return fail(where + " has no field 'p0'");
    // nlohmann writes a non-finite double as null; report it as the gene it is.
    if (p0->is_null()) return fail(where + ": p0 is not finite");
    if (!p0->is_number()) return fail(where + ": field 'p0' is not a number");
    n.p0 = p0->get<double>();
    g.nodes.push_back(n);
  }
  if (auto v = validate(g); !v) return v.error();
  return g;
}

std::array<cv::Mat, kInputCount> floatInputs(const std::array<cv::Mat, kInputCount>& planes) {
  std::array<cv::Mat, kInputCount> out;
  for (int k = 0; k < kInputCount; ++k)
    cgprt::inputToFloat(planes[static_cast<std::size_t>(k)], k, out[static_cast<std::size_t>(k)]);
  return out;
}

cv::Mat runFilter(const Genome& g, const std::array<cv::Mat, kInputCount>& planes,
                  std::vector<cv::Mat>* nodeOutputs) {
  const std::array<cv::Mat, kInputCount> inputs = floatInputs(planes);
  std::vector<cv::Mat> local;
  std::vector<cv::Mat>& out = nodeOutputs ? *nodeOutputs : local;
  out.assign(g.nodes.size(), cv::Mat());
  if (g.nodes.empty()) return cv::Mat();
  const std::vector<int> active = activeNodes(g);
  const std::vector<int> selected = pointerWalk(g, active);
  cgprt::Scratch scratch;
  for (int i : active) {
    const std::size_t k = static_cast<std::size_t>(i);
    const Node& n = g.nodes[k];
    const unsigned uses = usesOf(n.function);
    if (uses & cgprt::kInputSelect) {
      out[k] = inputs[static_cast<std::size_t>(selected[k] < 0 ? 0 : selected[k])];
      continue;
    }
    auto source = [&](int con) -> const cv::Mat& {
      const Source s = resolve(i, con);
      return s.isInput ? inputs[static_cast<std::size_t>(s.index)]
                       : out[static_cast<std::size_t>(s.index)];
    };
    const cv::Mat& a = (uses & cgprt::kUsesA) ? source(n.con0) : inputs[0];
    const cv::Mat& b = (uses & cgprt::kUsesB) ? source(n.con1) : a;
    const cgprt::Params p{n.p0, n.p1, n.p2, n.gaborFreq, n.gaborOrient};
    cv::Mat dst;
    cgprt::apply(n.function, a, b, p, dst, scratch);
    out[k] = dst;
  }
  const cv::Mat& result = out.back();
  // An input-selection output shares the input's pixels; hand the caller its own copy.
  if (usesOf(g.nodes.back().function) & cgprt::kInputSelect) return result.clone();
  return result;
}

cv::Mat thresholdOutput(const Genome& g, const cv::Mat& output) {
  if (output.empty()) return cv::Mat();
  CV_Assert(output.type() == CV_32FC1);
  cv::Mat mask(output.size(), CV_8UC1);
  const double t = g.threshold;
  for (int y = 0; y < output.rows; ++y) {
    const float* src = output.ptr<float>(y);
    unsigned char* dst = mask.ptr<unsigned char>(y);
    for (int x = 0; x < output.cols; ++x) {
      const bool above = static_cast<double>(src[x]) > t;
      dst[x] = (above != g.inverted) ? 255 : 0;
    }
  }
  cgprt::keepObjects(mask, g.objects);
  return mask;
}

}  // namespace handeye::cgp
