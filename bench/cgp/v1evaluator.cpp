// The evaluator of engine version 1, kept verbatim for bench_cgp as the `v1` baseline.
// The fast evaluator. Correctness argument: a node's output is a pure function of its
// function, the genes that function reads (cgprt `uses` bits) and the images of its sources;
// input-selection nodes return one program input chosen by the input pointer, which depends on
// the genome only (it starts at 0 per image and moves in ascending order over the active
// input-select nodes), so they are resolved to that input at decode time. A node is "same" as in
// the reference (the parent) when all of this is equal and its node sources are "same" too.
#include "v1evaluator.h"

#include "v1kernels.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <string_view>
#include <utility>

namespace handeye::cgp::v1 {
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

bool readGenesEqual(const Node& a, const Node& b, unsigned uses) {
  if ((uses & cgprt::kUsesP0) && !(a.p0 == b.p0)) return false;
  if ((uses & cgprt::kUsesP1) && a.p1 != b.p1) return false;
  if ((uses & cgprt::kUsesP2) && a.p2 != b.p2) return false;
  if ((uses & cgprt::kUsesGaborFreq) && a.gaborFreq != b.gaborFreq) return false;
  if ((uses & cgprt::kUsesGaborOrient) && a.gaborOrient != b.gaborOrient) return false;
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

imaging::Confusion confusionAbove(const cv::Mat& output, double thresholdValue, const cv::Mat& mask) {
  // The largest float <= the threshold: for every float x, x > it exactly when double(x) >
  // threshold, so the float loop decides as thresholdOutput's double comparison does.
  float threshold = static_cast<float>(thresholdValue);
  if (static_cast<double>(threshold) > thresholdValue)
    threshold = std::nextafter(threshold, -std::numeric_limits<float>::infinity());
  std::int64_t tp = 0, predicted = 0, truth = 0;
  const int rows = output.rows, cols = output.cols;
  for (int y = 0; y < rows; ++y) {
    const float* o = output.ptr<float>(y);
    const std::uint8_t* m = mask.ptr<std::uint8_t>(y);
    // Branch-free counts; the compiler vectorises this loop.
    int rowTp = 0, rowPred = 0, rowTruth = 0;
    for (int x = 0; x < cols; ++x) {
      const int p = o[x] > threshold;
      const int t = m[x] != 0;
      rowTp += p & t;
      rowPred += p;
      rowTruth += t;
    }
    tp += rowTp;
    predicted += rowPred;
    truth += rowTruth;
  }
  imaging::Confusion c;
  c.tp = tp;
  c.fp = predicted - tp;
  c.fn = truth - tp;
  c.tn = static_cast<std::int64_t>(rows) * cols - predicted - c.fn;
  return c;
}

Score scoreConfusion(const imaging::Confusion& confusion) {
  Score s;
  imaging::Confusion c = confusion;
  const double m = imaging::mcc(c);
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

Evaluator::Evaluator(const std::vector<Sample>& samples, EvaluatorOptions options)
    : m_samples(samples), m_options(options) {
  for (Sample& s : m_samples) s.inputs = floatInputs(s.inputs);
  const size_t n = samples.size();
  m_pool.resize(n);
  m_parent.out.resize(n);
  m_kept.out.resize(n);
  m_child.out.resize(n);
}

cv::Mat& Evaluator::freeBuffer(int sample) {
  std::vector<cv::Mat>& pool = m_pool[static_cast<size_t>(sample)];
  for (cv::Mat& m : pool)
    if (m.u != nullptr && m.u->refcount == 1) return m;
  const cv::Mat& first = m_samples[static_cast<size_t>(sample)].inputs[0];
  pool.emplace_back(first.size(), CV_32FC1);
  return pool.back();
}

const cv::Mat& Evaluator::lastOutput(int i) const {
  const State& s = m_lastSkipped ? m_parent : m_child;
  return s.out[static_cast<size_t>(i)][s.genome.nodes.size() - 1];
}

Score Evaluator::scoreOutputs(const State& s, double threshold) const {
  imaging::Confusion total;
  const size_t outNode = s.genome.nodes.size() - 1;
  for (size_t k = 0; k < m_samples.size(); ++k)
    total += confusionAbove(s.out[k][outNode], threshold, m_samples[k].mask);
  return scoreConfusion(total);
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
  decode(g, dst.plan);
  const Plan& plan = dst.plan;

  const bool haveRef = ref != nullptr && ref->valid && ref->genome.nodes.size() == g.nodes.size() &&
                       (m_options.reuse || m_options.skipUnchanged);
  m_same.assign(static_cast<size_t>(n), 0);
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
      m_same[k] = srcSame(plan.srcA[k], rp.srcA[k]) && srcSame(plan.srcB[k], rp.srcB[k]);
    }
  }
  const size_t outNode = static_cast<size_t>(n - 1);
  m_lastSkipped = false;
  if (haveRef && m_options.skipUnchanged && m_same[outNode] && g.threshold == ref->genome.threshold) {
    // Nothing that matters changed: the parent's score, and its images for a later keepLast().
    for (size_t s = 0; s < m_samples.size(); ++s)
      for (int i : plan.active) dst.out[s][static_cast<size_t>(i)] = ref->out[s][static_cast<size_t>(i)];
    dst.score = ref->score;
    dst.valid = true;
    m_lastSkipped = true;
    return;
  }
  const bool reuse = haveRef && m_options.reuse;
  for (size_t s = 0; s < m_samples.size(); ++s) {
    const Sample& sample = m_samples[s];
    std::vector<cv::Mat>& out = dst.out[s];
    auto image = [&](int src) -> const cv::Mat& {
      return src >= 0 ? out[static_cast<size_t>(src)] : sample.inputs[static_cast<size_t>(-src - 1)];
    };
    for (int i : plan.active) {
      const size_t k = static_cast<size_t>(i);
      if (plan.selected[k] >= 0) {
        out[k] = sample.inputs[static_cast<size_t>(plan.selected[k])];
        continue;
      }
      if (reuse && m_same[k]) {
        out[k] = ref->out[s][k];
        continue;
      }
      const Node& node = g.nodes[k];
      const cv::Mat& a = plan.srcA[k] == Plan::kNone ? sample.inputs[0] : image(plan.srcA[k]);
      const cv::Mat& b = plan.srcB[k] == Plan::kNone ? a : image(plan.srcB[k]);
      const cgprt::Params p{node.p0, node.p1, node.p2, node.gaborFreq, node.gaborOrient};
      out[k] = freeBuffer(static_cast<int>(s));
      kernel(node.function)(a, b, p, out[k], m_scratch);  // engine 1's kernels
      ++m_nodeEvals;
    }
  }
  dst.score = scoreOutputs(dst, g.threshold);
  dst.valid = true;
}

Score Evaluator::setParent(const Genome& g) {
  run(g, m_child, nullptr);
  std::swap(m_parent, m_child);
  m_parent.genome.inverted = m_parent.score.inverted;
  m_lastSkipped = false;
  return m_parent.score;
}

Score Evaluator::adopt(const Genome& g) {
  // Reuse is harmless here and cheap when the adopted genome is close to the parent.
  const bool skip = m_options.skipUnchanged;
  m_options.skipUnchanged = false;
  run(g, m_child, &m_parent);
  m_options.skipUnchanged = skip;
  std::swap(m_parent, m_child);
  m_parent.genome.inverted = m_parent.score.inverted;
  m_lastSkipped = false;
  return m_parent.score;
}

Score Evaluator::evaluate(const Genome& child, bool* skipped) {
  run(child, m_child, &m_parent);
  if (skipped != nullptr) *skipped = m_lastSkipped;
  return m_child.score;
}

void Evaluator::keepLast() {
  std::swap(m_kept, m_child);
  m_child.valid = false;
}

void Evaluator::acceptKept() {
  if (!m_kept.valid) return;
  std::swap(m_parent, m_kept);
  m_parent.genome.inverted = m_parent.score.inverted;
  for (std::vector<cv::Mat>& row : m_kept.out)
    for (cv::Mat& m : row) m.release();
  m_kept.valid = false;
  m_lastSkipped = false;
}

}  // namespace handeye::cgp
