// The fast evaluator. Correctness argument: a node's output is a pure function of its
// function, the genes that function reads (cgprt `uses` bits) and the images of its sources;
// input-selection nodes return one program input chosen by the input pointer, which depends on
// the genome only (it starts at 0 per image and moves in ascending order over the active
// input-select nodes), so they are resolved to that input at decode time. A node is "same" as in
// the reference (the parent) when all of this is equal and its node sources are "same" too.
#include <handeye/cgp/evaluator.h>
#include <handeye/cgp/threshold.h>

#include <opencv2/core/hal/intrin.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string_view>
#include <utility>

namespace handeye::cgp {
namespace {

enum Kind : std::uint8_t { kKernel = 0, kInp, kInpp, kSkip };

// Function kinds, looked up once: input selection is recognised by its `uses` bit and name.
const std::vector<std::uint8_t>& kinds() {
  static const std::vector<std::uint8_t> table = [] {
    std::vector<std::uint8_t> k(static_cast<size_t>(cgprt::functionCount()), kKernel);
    for (int i = 0; i < cgprt::functionCount(); ++i) {
      const cgprt::FunctionInfo& f = cgprt::functions()[i];
      if (!(f.uses & cgprt::kInputSelect)) continue;
      const std::string_view name = f.name;
      k[static_cast<size_t>(i)] = name == "INPP" ? kInpp : name == "SKIP" ? kSkip : kInp;
    }
    return k;
  }();
  return table;
}

int mod7(int v) { return ((v % kInputCount) + kInputCount) % kInputCount; }

// Encoded source of connection `con` of node `i`: >= 0 a node, < 0 input -(k + 1).
int rawSource(int i, int con) {
  const int j = i - con;
  if (j >= 0) return j;
  return -(mod7(con - i - 1) + 1);
}

// How a function derives its arguments from p0, p1, p2 (cgpruntime.cpp, one rule per gene):
// canonicalGenes() maps genes to those arguments, so gene values that give the same arguments
// are neutral. Unlisted functions compare the genes they read as they are.
enum Rule : std::uint8_t {
  kRaw = 0,       // as stored
  kRadius,        // |clamp(v, -16, 16)|
  kGene16,        // clamp(v, -16, 16)
  kAperture,      // min(radius, 3): Sobel / Laplacian aperture
  kSmallLarge,    // radius <= 8 or not: median / bilateral size
  kMod8,          // clamp(v, -16, 16) mod 8: convolution kernel bank
  kRealGene,      // p0 finite, clamped to +-1e30
  kPowExponent,   // clamp(realGene, -16, 16)
  kThresholdP0,   // clamp(realGene, -1e7, 1e7)
  kConstP0,       // clamp(realGene, -kLimit, kLimit)
};
struct GeneRules {
  std::uint8_t p0 = kRaw, p1 = kRaw, p2 = kRaw;
};
const std::vector<GeneRules>& geneRules() {
  static const std::vector<GeneRules> table = [] {
    std::vector<GeneRules> t(static_cast<size_t>(cgprt::functionCount()));
    auto set = [&](std::string_view name, GeneRules r) {
      const int i = cgprt::findFunction(name);
      if (i >= 0) t[static_cast<size_t>(i)] = r;
    };
    for (const char* n : {"gauss", "unsharpen", "localAvg", "localNormalize", "dilate", "erode",
                          "reScale", "nearestNeighbourImg", "sIFTa", "findShapes",
                          "MorphologyBlackHat", "MorphologyClose", "MorphologyGradient",
                          "MorphologyOpen", "MorphologyTopHat"})
      set(n, {kRaw, kRadius, kRaw});
    for (const char* n : {"smoothBlur", "localMax", "localMin", "canny"}) set(n, {kRaw, kRadius, kRadius});
    for (const char* n : {"findCircles", "goodFeaturesToTrack"}) set(n, {kRaw, kGene16, kRadius});
    set("shift", {kRaw, kGene16, kGene16});
    set("resize", {kRaw, kGene16, kRaw});
    for (const char* n : {"sobel", "sobelx", "sobely", "laplace"}) set(n, {kRaw, kAperture, kRaw});
    set("smoothMedian", {kRaw, kSmallLarge, kRaw});
    set("smoothBilataral", {kRaw, kSmallLarge, kRadius});
    set("runConvolutionKernel", {kRaw, kMod8, kRaw});
    for (const char* n : {"addc", "mulc", "subc"}) set(n, {kRealGene, kRaw, kRaw});
    set("pow", {kPowExponent, kRaw, kRaw});
    set("threshold", {kThresholdP0, kRaw, kRaw});
    set("thresholdInv", {kThresholdP0, kRaw, kRaw});
    set("const", {kConstP0, kRaw, kRaw});
    return t;
  }();
  return table;
}

double realGene(double v) {
  if (!std::isfinite(v)) return std::isnan(v) ? 0.0 : (v > 0 ? 1e30 : -1e30);
  return std::clamp(v, -1e30, 1e30);
}
int gene16(int v) { return std::clamp(v, -16, 16); }
int radiusOf(int v) { return std::abs(gene16(v)); }

double applyRule(std::uint8_t rule, double v) {
  switch (rule) {
    case kRadius: return radiusOf(static_cast<int>(v));
    case kGene16: return gene16(static_cast<int>(v));
    case kAperture: return std::min(radiusOf(static_cast<int>(v)), 3);
    case kSmallLarge: return radiusOf(static_cast<int>(v)) <= 8 ? 0 : 1;
    case kMod8: return ((gene16(static_cast<int>(v)) % 8) + 8) % 8;
    case kRealGene: return realGene(v);
    case kPowExponent: return std::clamp(realGene(v), -16.0, 16.0);
    case kThresholdP0: return std::clamp(realGene(v), -1e7, 1e7);
    case kConstP0: return std::clamp(realGene(v), -double(cgprt::kLimit), double(cgprt::kLimit));
    default: return v;
  }
}

bool readGenesEqual(const Node& a, const Node& b, unsigned uses) {
  const GeneRules& r = geneRules()[static_cast<size_t>(a.function)];
  if ((uses & cgprt::kUsesP0) && !(applyRule(r.p0, a.p0) == applyRule(r.p0, b.p0))) return false;
  if ((uses & cgprt::kUsesP1) && applyRule(r.p1, a.p1) != applyRule(r.p1, b.p1)) return false;
  if ((uses & cgprt::kUsesP2) && applyRule(r.p2, a.p2) != applyRule(r.p2, b.p2)) return false;
  if ((uses & cgprt::kUsesGaborFreq) && std::clamp(a.gaborFreq, 0, 16) != std::clamp(b.gaborFreq, 0, 16))
    return false;
  if ((uses & cgprt::kUsesGaborOrient) &&
      std::clamp(a.gaborOrient, -8, 8) != std::clamp(b.gaborOrient, -8, 8))
    return false;
  return true;
}

// Bit-for-bit equality of two node images of one size and type (stops at the first difference).
bool bitEqual(const cv::Mat& x, const cv::Mat& y) {
  if (x.size() != y.size() || x.type() != y.type()) return false;
  if (x.data == y.data) return true;
  const size_t rowBytes = static_cast<size_t>(x.cols) * x.elemSize();
  for (int r = 0; r < x.rows; ++r)
    if (std::memcmp(x.ptr(r), y.ptr(r), rowBytes) != 0) return false;
  return true;
}

}  // namespace

void decode(const Genome& g, Plan& plan) {
  const int n = static_cast<int>(g.nodes.size());
  const cgprt::FunctionInfo* fs = cgprt::functions();
  const std::vector<std::uint8_t>& kind = kinds();
  plan.isActive.assign(static_cast<size_t>(n), 0);
  plan.srcA.assign(static_cast<size_t>(n), Plan::kNone);
  plan.srcB.assign(static_cast<size_t>(n), Plan::kNone);
  plan.selected.assign(static_cast<size_t>(n), -1);
  plan.active.clear();
  if (n == 0) return;
  plan.isActive[static_cast<size_t>(n - 1)] = 1;
  for (int i = n - 1; i >= 0; --i) {
    if (!plan.isActive[static_cast<size_t>(i)]) continue;
    const Node& node = g.nodes[static_cast<size_t>(i)];
    const unsigned uses = fs[node.function].uses;
    if (uses & cgprt::kInputSelect) continue;
    if (uses & cgprt::kUsesA) {
      const int s = rawSource(i, node.con0);
      if (s >= 0) plan.isActive[static_cast<size_t>(s)] = 1;
    }
    if (uses & cgprt::kUsesB) {
      const int s = rawSource(i, node.con1);
      if (s >= 0) plan.isActive[static_cast<size_t>(s)] = 1;
    }
  }
  int ptr = 0;
  for (int i = 0; i < n; ++i) {
    if (!plan.isActive[static_cast<size_t>(i)]) continue;
    plan.active.push_back(i);
    const Node& node = g.nodes[static_cast<size_t>(i)];
    switch (kind[static_cast<size_t>(node.function)]) {
      case kInp:
        plan.selected[static_cast<size_t>(i)] = ptr;
        ptr = mod7(ptr + 1);
        break;
      case kInpp:
        plan.selected[static_cast<size_t>(i)] = ptr;
        ptr = mod7(ptr - 1);
        break;
      case kSkip:
        ptr = mod7(ptr + node.p1);
        plan.selected[static_cast<size_t>(i)] = ptr;
        break;
      default:
        break;
    }
  }
  auto effective = [&](int s) {
    if (s >= 0 && plan.selected[static_cast<size_t>(s)] >= 0)
      return -(plan.selected[static_cast<size_t>(s)] + 1);
    return s;
  };
  for (int i : plan.active) {
    const Node& node = g.nodes[static_cast<size_t>(i)];
    const unsigned uses = fs[node.function].uses;
    if (uses & cgprt::kInputSelect) continue;
    if (uses & cgprt::kUsesA) plan.srcA[static_cast<size_t>(i)] = effective(rawSource(i, node.con0));
    if (uses & cgprt::kUsesB) plan.srcB[static_cast<size_t>(i)] = effective(rawSource(i, node.con1));
  }
}

std::array<double, 5> canonicalGenes(const Node& node) {
  const unsigned uses = cgprt::functions()[node.function].uses;
  const GeneRules& r = geneRules()[static_cast<size_t>(node.function)];
  return {(uses & cgprt::kUsesP0) ? applyRule(r.p0, node.p0) : 0.0,
          (uses & cgprt::kUsesP1) ? applyRule(r.p1, node.p1) : 0.0,
          (uses & cgprt::kUsesP2) ? applyRule(r.p2, node.p2) : 0.0,
          (uses & cgprt::kUsesGaborFreq) ? double(std::clamp(node.gaborFreq, 0, 16)) : 0.0,
          (uses & cgprt::kUsesGaborOrient) ? double(std::clamp(node.gaborOrient, -8, 8)) : 0.0};
}

double fitnessBound(const imaging::Confusion& partial, std::int64_t positives,
                    std::int64_t negatives) {
  imaging::Confusion best = partial, worst = partial;
  best.tp += positives;
  best.tn += negatives;
  worst.fn += positives;
  worst.fp += negatives;
  // A degenerate corner (no predicted or no actual positives) has MCC 0 by convention while
  // points next to it need not: no bound then.
  auto degenerate = [](const imaging::Confusion& c) {
    return c.tp + c.fp == 0 || c.tn + c.fn == 0 || c.tp + c.fn == 0 || c.tn + c.fp == 0;
  };
  if (degenerate(best) || degenerate(worst)) return 0.0;
  const double m = std::max(imaging::mcc(best), -imaging::mcc(worst));
  return 1.0 - std::min(1.0, m);
}

imaging::Confusion confusionAbove(const cv::Mat& output, double thresholdValue, const cv::Mat& mask) {
  // The largest float <= the threshold: for every float x, x > it exactly when double(x) >
  // threshold, so the float loop decides as thresholdOutput's double comparison does.
  float threshold = static_cast<float>(thresholdValue);
  if (static_cast<double>(threshold) > thresholdValue)
    threshold = std::nextafter(threshold, -std::numeric_limits<float>::infinity());
  std::int64_t tp = 0, predicted = 0, truth = 0;
  const int rows = output.rows, cols = output.cols;
#if CV_SIMD128
  // 16 pixels at a time: the four float comparisons packed (signed saturation keeps 0 / -1)
  // into one byte mask, the counts kept per byte lane (subtracting -1) for up to 127 steps.
  const cv::v_float32x4 thr = cv::v_setall_f32(threshold);
  const cv::v_int8x16 zero8 = cv::v_setzero_s8();
  const auto laneSum = [](cv::v_int8x16 v) {
    cv::v_int16x8 a, b;
    cv::v_expand(v, a, b);
    cv::v_int32x4 c, d, e, f;
    cv::v_expand(a, c, d);
    cv::v_expand(b, e, f);
    return static_cast<std::int64_t>(cv::v_reduce_sum(c + d + e + f));
  };
#endif
  for (int y = 0; y < rows; ++y) {
    const float* o = output.ptr<float>(y);
    const std::uint8_t* m = mask.ptr<std::uint8_t>(y);
    int x = 0;
#if CV_SIMD128
    while (x + 16 <= cols) {
      cv::v_int8x16 accPred = zero8, accTruth = zero8, accTp = zero8;
      const int end = std::min(cols, x + 16 * 127);
      for (; x + 16 <= end; x += 16) {
        const cv::v_int32x4 c0 = cv::v_reinterpret_as_s32(cv::v_load(o + x) > thr);
        const cv::v_int32x4 c1 = cv::v_reinterpret_as_s32(cv::v_load(o + x + 4) > thr);
        const cv::v_int32x4 c2 = cv::v_reinterpret_as_s32(cv::v_load(o + x + 8) > thr);
        const cv::v_int32x4 c3 = cv::v_reinterpret_as_s32(cv::v_load(o + x + 12) > thr);
        const cv::v_int8x16 p = cv::v_pack(cv::v_pack(c0, c1), cv::v_pack(c2, c3));
        const cv::v_int8x16 t = ~(cv::v_reinterpret_as_s8(cv::v_load(m + x)) == zero8);
        accPred = cv::v_sub_wrap(accPred, p);
        accTruth = cv::v_sub_wrap(accTruth, t);
        accTp = cv::v_sub_wrap(accTp, p & t);
      }
      predicted += laneSum(accPred);
      truth += laneSum(accTruth);
      tp += laneSum(accTp);
    }
#endif
    for (; x < cols; ++x) {
      const int p = o[x] > threshold;
      const int t = m[x] != 0;
      tp += p & t;
      predicted += p;
      truth += t;
    }
  }
  imaging::Confusion c;
  c.tp = tp;
  c.fp = predicted - tp;
  c.fn = truth - tp;
  c.tn = static_cast<std::int64_t>(rows) * cols - predicted - c.fn;
  return c;
}

namespace {

// The Score of a signed MCC-like value `m` in [-1, 1] and the pooled confusion of the
// prediction: inverted when m < 0 (the confusion then counts the inverted prediction).
Score signedScore(double m, imaging::Confusion c) {
  Score s;
  if (m < 0) {
    s.inverted = true;
    std::swap(c.tp, c.fn);
    std::swap(c.fp, c.tn);
  }
  s.mcc = std::fabs(m);
  s.fitness = 1.0 - s.mcc;
  s.confusion = c;
  s.iou = imaging::iou(c);
  s.precision = imaging::precision(c);
  s.recall = imaging::recall(c);
  return s;
}

}  // namespace

Score scoreConfusion(const imaging::Confusion& confusion) { return signedScore(imaging::mcc(confusion), confusion); }

double imageScore(const imaging::Confusion& c) {
  const std::int64_t all = c.tp + c.tn + c.fp + c.fn;
  if (all == 0) return 0.0;
  if (c.tp + c.fn == 0 || c.tn + c.fp == 0) return 2.0 * double(c.tp + c.tn) / double(all) - 1.0;
  return imaging::mcc(c);
}

Score scorePerImage(const std::vector<imaging::Confusion>& perSample) {
  imaging::Confusion pooled;
  double sum = 0.0;
  for (const imaging::Confusion& c : perSample) {
    pooled += c;
    sum += imageScore(c);
  }
  const double m = perSample.empty() ? 0.0 : sum / double(perSample.size());
  return signedScore(std::clamp(m, -1.0, 1.0), pooled);
}

Score scoreGenome(const Genome& genome, const std::vector<Sample>& samples) {
  Genome g = genome;
  g.inverted = false;
  imaging::Confusion total;
  for (const Sample& s : samples) {
    const cv::Mat out = runFilter(g, s.inputs);
    total += imaging::confusion(thresholdOutput(g, out), s.mask);
  }
  return scoreConfusion(total);
}

Evaluator::Evaluator(const std::vector<Sample>& samples, EvaluatorOptions options)
    : m_samples(samples), m_options(options) {
  const size_t n = samples.size();
  m_pool.resize(n);
  m_parent.out.resize(n);
  m_kept.out.resize(n);
  m_child.out.resize(n);
  m_positives.resize(n);
  for (size_t k = 0; k < n; ++k) m_positives[k] = cv::countNonZero(samples[k].mask);
  m_order.resize(n);
  for (size_t k = 0; k < n; ++k) m_order[k] = k;
  reorder();
  if (n > 0) {
    const cv::Size size = samples.front().mask.size();
    m_imageBytes = static_cast<size_t>(size.area()) * sizeof(float);
  }
  m_maxPoolBuffers = options.memoryLimitBytes == 0 || m_imageBytes == 0
                         ? std::numeric_limits<size_t>::max()
                         : options.memoryLimitBytes / m_imageBytes;
}

std::vector<cv::Mat> Evaluator::releaseBuffers() {
  for (State* state : {&m_parent, &m_kept, &m_child}) {
    for (std::vector<cv::Mat>& images : state->out) images.clear();
    state->valid = false;
  }
  std::vector<cv::Mat> out;
  auto take = [&](std::vector<cv::Mat>& from) {
    for (cv::Mat& m : from)
      if (m.u != nullptr && m.u->refcount == 1) out.push_back(std::move(m));
    from.clear();
  };
  for (std::vector<cv::Mat>& pool : m_pool) take(pool);
  take(m_spare);
  take(m_transient);
  m_transientNodes.clear();
  m_poolBuffers = 0;
  return out;
}

void Evaluator::takeBuffers(std::vector<cv::Mat> buffers) {
  if (m_samples.empty()) return;
  const cv::Size size = m_samples.front().mask.size();
  for (cv::Mat& m : buffers) {
    if (m.size() != size || m.type() != CV_32FC1 || m.u == nullptr || m.u->refcount != 1) continue;
    if (m_poolBuffers < m_maxPoolBuffers) {
      m_spare.push_back(std::move(m));
      ++m_poolBuffers;
    } else {
      m_transient.push_back(std::move(m));
    }
  }
}

void Evaluator::reorder() {
  // Screening stops an offspring once its errors so far exceed what the parent's score allows
  // on every image: offspring mostly err where their parent errs, so the parent's worst images
  // come first. Before any parent (and for images whose errors are not known), the images with
  // the most foreground first: they move the MCC most. Confusions are integer sums: the order
  // changes no score, only how soon the bound tightens.
  const size_t n = m_samples.size();
  std::vector<std::int64_t>& errors = m_errors;
  errors.assign(n, -1);
  if (m_parent.valid && m_parent.confusions.size() == n) {
    for (size_t s = 0; s < n; ++s) {
      imaging::Confusion& c = m_parent.confusions[s];
      const std::vector<cv::Mat>& out = m_parent.out[s];
      if (c.tp < 0 && !out.empty() && !out.back().empty())
        c = confusionAbove(out.back(), m_parent.genome.threshold, m_samples[s].mask);
      if (c.tp < 0) continue;
      // An inverted parent predicts the complement: its errors are then tp + tn.
      errors[s] = m_parent.score.inverted ? c.tp + c.tn : c.fp + c.fn;
    }
  }
  std::stable_sort(m_order.begin(), m_order.end(), [&](size_t a, size_t b) {
    if (errors[a] != errors[b]) return errors[a] > errors[b];
    if (m_positives[a] != m_positives[b]) return m_positives[a] > m_positives[b];
    return a < b;
  });
  m_rank.resize(n);
  for (size_t k = 0; k < n; ++k) m_rank[m_order[k]] = k;
  m_restPositives.assign(n + 1, 0);
  m_restNegatives.assign(n + 1, 0);
  for (size_t k = n; k-- > 0;) {
    const size_t s = m_order[k];
    m_restPositives[k] = m_restPositives[k + 1] + m_positives[s];
    m_restNegatives[k] = m_restNegatives[k + 1] +
                         static_cast<std::int64_t>(m_samples[s].mask.total()) - m_positives[s];
  }
}

cv::Mat& Evaluator::freeBuffer(int sample, bool& transient) {
  std::vector<cv::Mat>& pool = m_pool[static_cast<size_t>(sample)];
  transient = false;
  for (cv::Mat& m : pool)
    if (m.u != nullptr && m.u->refcount == 1) return m;
  const cv::Size size = m_samples[static_cast<size_t>(sample)].mask.size();
  if (m_spare.empty() && m_poolBuffers >= m_maxPoolBuffers) evictAfter(m_rank[static_cast<size_t>(sample)]);
  if (!m_spare.empty()) {
    pool.push_back(std::move(m_spare.back()));
    m_spare.pop_back();
    return pool.back();
  }
  if (m_poolBuffers < m_maxPoolBuffers) {
    pool.emplace_back(size, CV_32FC1);
    ++m_poolBuffers;
    return pool.back();
  }
  // Over budget: a transient buffer, released again when this sample is done.
  transient = true;
  for (cv::Mat& m : m_transient)
    if (m.u != nullptr && m.u->refcount == 1 && m.size() == size) return m;
  m_transient.emplace_back(size, CV_32FC1);
  return m_transient.back();
}

void Evaluator::evictAfter(size_t rank) {
  // The cached images of the last sample in screening order that still has any: screening
  // reaches it least often. Its images are forgotten by every state (they are recomputed when
  // needed) and its buffers become spares for the samples screened earlier.
  for (size_t k = m_order.size(); k-- > rank + 1;) {
    const size_t s = m_order[k];
    std::vector<cv::Mat>& pool = m_pool[s];
    if (pool.empty()) continue;
    for (State* state : {&m_parent, &m_kept, &m_child})
      if (s < state->out.size())
        for (cv::Mat& m : state->out[s]) m.release();
    for (size_t i = pool.size(); i-- > 0;) {
      if (pool[i].u == nullptr || pool[i].u->refcount != 1) continue;  // held by a caller
      m_spare.push_back(std::move(pool[i]));
      pool.erase(pool.begin() + static_cast<std::ptrdiff_t>(i));
    }
    if (!m_spare.empty()) return;
  }
}

namespace {

// The float forms of compact input planes, one per input and thread: every evaluator on the
// thread shares them (the islands of one image set convert an image's plane once between them).
// `source` keeps the converted plane alive, so that no other plane can take its buffer while it
// is cached; a thread keeps its last conversions (seven planes) until it ends.
struct InputCache {
  std::array<cv::Mat, kInputCount> source, converted;
};
InputCache& inputCache() {
  thread_local InputCache cache;
  return cache;
}

}  // namespace

const cv::Mat& Evaluator::input(size_t sample, int k) {
  const cv::Mat& plane = m_samples[sample].inputs[static_cast<size_t>(k)];
  if (plane.depth() == CV_32F) return plane;
  InputCache& cache = inputCache();
  const size_t at = static_cast<size_t>(k);
  cv::Mat& held = cache.source[at];
  if (held.u != plane.u || held.data != plane.data || held.size() != plane.size()) {
    cgprt::inputToFloat(plane, k, cache.converted[at]);
    held = plane;
  }
  return cache.converted[at];
}

const cv::Mat& Evaluator::lastOutput(int i) const {
  const State& s = m_lastSkipped ? m_parent : m_child;
  return s.out[static_cast<size_t>(i)][s.genome.nodes.size() - 1];
}

void Evaluator::run(const Genome& g, State& dst, const State* ref) {
  const int n = static_cast<int>(g.nodes.size());
  const cgprt::FunctionInfo* fs = cgprt::functions();
  // Release what dst held so its buffers return to the pool.
  for (std::vector<cv::Mat>& row : dst.out) {
    for (cv::Mat& m : row) m.release();
    row.resize(static_cast<size_t>(n));
  }
  dst.genome = g;
  dst.genome.inverted = false;
  dst.screened = false;
  imaging::Confusion unknown;
  unknown.tp = -1;
  dst.confusions.assign(m_samples.size(), unknown);
  decode(g, dst.plan);
  const Plan& plan = dst.plan;

  const bool haveRef = ref != nullptr && ref->valid && ref->genome.nodes.size() == g.nodes.size() &&
                       (m_options.reuse || m_options.skipUnchanged);
  m_same.assign(static_cast<size_t>(n), 0);
  m_local.assign(static_cast<size_t>(n), 0);
  if (haveRef) {
    const Plan& rp = ref->plan;
    auto srcSame = [&](int a, int b) { return a == b && (a < 0 || m_same[static_cast<size_t>(a)]); };
    for (int i : plan.active) {
      const size_t k = static_cast<size_t>(i);
      if (!rp.isActive[k]) continue;
      if (plan.selected[k] >= 0) {
        m_same[k] = rp.selected[k] == plan.selected[k];
        continue;
      }
      const Node& a = g.nodes[k];
      const Node& b = ref->genome.nodes[k];
      if (a.function != b.function || rp.selected[k] >= 0) continue;
      if (!readGenesEqual(a, b, fs[a.function].uses)) continue;
      m_local[k] = 1;
      m_same[k] = srcSame(plan.srcA[k], rp.srcA[k]) && srcSame(plan.srcB[k], rp.srcB[k]);
    }
  }
  const size_t outNode = static_cast<size_t>(n - 1);
  m_lastSkipped = false;
  // With the automatic threshold the gene is derived from the output: an unchanged output
  // gets the parent's threshold and score.
  const bool sameThreshold =
      haveRef && (m_options.autoThreshold || g.threshold == ref->genome.threshold);
  if (haveRef && m_options.skipUnchanged && sameThreshold && m_same[outNode] && !ref->screened) {
    // Nothing that matters changed: the parent's score, and its images for a later keepLast().
    for (size_t s = 0; s < m_samples.size(); ++s)
      for (int i : plan.active) dst.out[s][static_cast<size_t>(i)] = ref->out[s][static_cast<size_t>(i)];
    dst.genome.threshold = ref->genome.threshold;
    dst.confusions = ref->confusions;
    dst.score = ref->score;
    dst.valid = true;
    m_lastSkipped = true;
    return;
  }
  const bool reuse = haveRef && m_options.reuse;
  // Per sample, a node equal to the reference's there makes the nodes it feeds reusable.
  const bool compare = reuse && m_options.compareOutputs && !ref->screened;
  const Plan* rp = haveRef ? &ref->plan : nullptr;
  auto srcHere = [&](int a, int b) { return a == b && (a < 0 || m_here[static_cast<size_t>(a)]); };
  // With the automatic threshold, the samples at the start of the order whose output equals
  // the reference's are added to the search only once a sample differs: when none differs the
  // offspring takes the reference's threshold and score (the same search over the same pixels).
  bool allEqual = compare;
  m_deferred.clear();
  m_heldOutputs.clear();
  // Screening compares with the parent (the reference of an offspring evaluation).
  // With the automatic threshold the bound is taken over every cut still possible.
  const bool autoThreshold = m_options.autoThreshold;
  const bool perImage = m_options.perImage;
  const bool screen = m_options.screen && ref == &m_parent && m_parent.valid && !(perImage && autoThreshold);
  double signedSum = 0.0;  // of imageScore() over the samples scored (per-image fitness)
  if (autoThreshold) m_thresholds.reset();
  const double parentFitness = screen ? m_parent.score.fitness : 0.0;
  imaging::Confusion total;
  for (size_t step = 0; step < m_samples.size(); ++step) {
    const size_t s = m_order[step];
    const Sample& sample = m_samples[s];
    std::vector<cv::Mat>& out = dst.out[s];
    m_transientNodes.clear();
    if (compare) m_here.assign(static_cast<size_t>(n), 0);
    auto image = [&](int src) -> const cv::Mat& {
      return src >= 0 ? out[static_cast<size_t>(src)] : input(s, -src - 1);
    };
    for (int i : plan.active) {
      const size_t k = static_cast<size_t>(i);
      if (plan.selected[k] >= 0) {
        // The nodes an input-selection node feeds read the input itself (Plan::srcA): only an
        // output needs its image, a copy of the float input (a compact plane's float form is
        // the thread's, overwritten when another image's plane is needed).
        if (k != outNode) {
          out[k].release();
          continue;
        }
        if (reuse && m_same[k] && !ref->out[s][k].empty()) {
          out[k] = ref->out[s][k];
          continue;
        }
        bool transient = false;
        out[k] = freeBuffer(static_cast<int>(s), transient);
        input(s, plan.selected[k]).copyTo(out[k]);
        if (transient) m_transientNodes.push_back(i);
        continue;
      }
      bool same = reuse && m_same[k];
      if (compare && !same && m_local[k])
        same = srcHere(plan.srcA[k], rp->srcA[k]) && srcHere(plan.srcB[k], rp->srcB[k]);
      if (compare) m_here[k] = same ? 1 : 0;
      if (same && !ref->out[s][k].empty()) {
        out[k] = ref->out[s][k];
        continue;
      }
      const Node& node = g.nodes[k];
      const cv::Mat& a = plan.srcA[k] == Plan::kNone ? input(s, 0) : image(plan.srcA[k]);
      const cv::Mat& b = plan.srcB[k] == Plan::kNone ? a : image(plan.srcB[k]);
      const cgprt::Params p{node.p0, node.p1, node.p2, node.gaborFreq, node.gaborOrient};
      bool transient = false;
      out[k] = freeBuffer(static_cast<int>(s), transient);
      // The inputs are splitInputs' planes or kernel outputs: within [-kLimit, kLimit].
      fs[node.function].kernelInRange(a, b, p, out[k], m_scratch);
      ++m_nodeEvals;
      if (compare && !same && rp->isActive[k] && !ref->out[s][k].empty() &&
          bitEqual(out[k], ref->out[s][k])) {
        out[k] = ref->out[s][k];  // the buffer just written is free again
        m_here[k] = 1;
        transient = false;
      }
      if (transient) m_transientNodes.push_back(i);
    }
    const bool outEqual = compare && m_here[outNode];
    if (autoThreshold) {
      // Deferred outputs are the reference's own images (kept by it, never transient).
      if (allEqual && outEqual && !ref->out[s][outNode].empty()) {
        m_deferred.push_back(s);
      } else {
        if (allEqual)
          for (size_t d : m_deferred) m_thresholds.add(dst.out[d][outNode], m_samples[d].mask);
        allEqual = false;
        m_thresholds.add(out[outNode], sample.mask);
      }
    } else {
      const imaging::Confusion c =
          outEqual && g.threshold == ref->genome.threshold && ref->confusions[s].tp >= 0
              ? ref->confusions[s]
              : confusionAbove(out[outNode], g.threshold, sample.mask);
      dst.confusions[s] = c;
      total += c;
      if (perImage) signedSum += imageScore(c);
    }
    // Transient buffers serve the next sample: this sample's images of those nodes are gone.
    // The per-image fitness with the automatic threshold counts every output again at the cut
    // chosen at the end: transient outputs stay until then (one extra buffer per sample).
    for (int i : m_transientNodes) {
      if (perImage && autoThreshold && static_cast<size_t>(i) == outNode) {
        m_heldOutputs.push_back(s);
        continue;
      }
      out[static_cast<size_t>(i)].release();
    }
    // While every output so far equals the reference's (the parent's), no bound can exceed
    // the parent's fitness: nothing to screen.
    if (screen && step + 1 < m_samples.size() && !(autoThreshold && allEqual)) {
      const std::int64_t restP = m_restPositives[step + 1], restN = m_restNegatives[step + 1];
      // The margin keeps rounding of the bound from ever rejecting an offspring that ties.
      const double enough = parentFitness + 1e-9;
      // Per image: each remaining image adds a score in [-1, 1].
      const double rest = double(m_samples.size() - step - 1);
      const double bound =
          autoThreshold ? m_thresholds.fitnessBound(restP, restN, enough)
          : perImage    ? 1.0 - std::min(1.0, (std::fabs(signedSum) + rest) / double(m_samples.size()))
                        : fitnessBound(total, restP, restN);
      if (bound > enough) {
        dst.score = Score{};
        dst.score.fitness = bound;
        dst.score.mcc = 1.0 - bound;
        dst.score.confusion = total;
        dst.score.threshold = dst.genome.threshold;
        dst.screened = true;
        dst.valid = true;
        return;
      }
    }
  }
  if (autoThreshold && allEqual) {
    dst.genome.threshold = ref->genome.threshold;
    dst.confusions = ref->confusions;
    dst.score = ref->score;
    dst.valid = true;
    return;
  }
  if (autoThreshold) {
    // The threshold that maximises the training MCC of this output, with the exact count of
    // `v > t` (what apply and export decide).
    const ThresholdSearch::Best cut = m_thresholds.best();
    dst.genome.threshold = cut.threshold;
    total = cut.confusion;
    if (perImage) {
      for (size_t s = 0; s < m_samples.size(); ++s)
        dst.confusions[s] = confusionAbove(dst.out[s][outNode], cut.threshold, m_samples[s].mask);
      for (size_t s : m_heldOutputs) dst.out[s][outNode].release();
    }
  }
  dst.score = perImage ? scorePerImage(dst.confusions) : scoreConfusion(total);
  dst.score.threshold = dst.genome.threshold;
  dst.valid = true;
}

Score Evaluator::setParent(const Genome& g) {
  run(g, m_child, nullptr);
  std::swap(m_parent, m_child);
  m_parent.genome.inverted = m_parent.score.inverted;
  m_lastSkipped = false;
  reorder();
  return m_parent.score;
}

Score Evaluator::adopt(const Genome& g) {
  // Reuse is harmless here and cheap when the adopted genome is close to the parent; screening
  // is off: the adopted genome is the new parent whatever its score, so it needs its full one.
  const EvaluatorOptions options = m_options;
  m_options.skipUnchanged = false;
  m_options.screen = false;
  run(g, m_child, &m_parent);
  m_options = options;
  std::swap(m_parent, m_child);
  m_parent.genome.inverted = m_parent.score.inverted;
  m_lastSkipped = false;
  reorder();
  return m_parent.score;
}

Score Evaluator::evaluate(const Genome& child, bool* skipped, bool* screened) {
  run(child, m_child, &m_parent);
  if (skipped != nullptr) *skipped = m_lastSkipped;
  if (screened != nullptr) *screened = m_child.screened;
  return m_child.score;
}

void Evaluator::keepLast() {
  std::swap(m_kept, m_child);
  m_child.valid = false;
}

void Evaluator::acceptKept() {
  // A screened candidate scored above the parent: 1+lambda selection never accepts it.
  if (!m_kept.valid || m_kept.screened) return;
  std::swap(m_parent, m_kept);
  m_parent.genome.inverted = m_parent.score.inverted;
  for (std::vector<cv::Mat>& row : m_kept.out)
    for (cv::Mat& m : row) m.release();
  m_kept.valid = false;
  m_lastSkipped = false;
  reorder();
}

}  // namespace handeye::cgp
