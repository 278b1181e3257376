// Random genomes and point mutation (paper 000, III.C), with the engine's portable RNG.
#include <handeye/cgp/evolution.h>

#include <cgpruntime.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

namespace handeye::cgp {
namespace {

// SplitMix64 finaliser: spreads (seed, stream) over the whole seed space so that islands of
// neighbouring seeds do not start from correlated states.
std::uint64_t mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// Reals in the genome are kept representable as float: the threshold is compared with a float
// image, and every threshold path (cv::threshold, cv::compare, a loop) then agrees.
double toFloat(double v) { return static_cast<double>(static_cast<float>(v)); }

constexpr int kGenesPerNode = 8;  // function, con0, con1, p0, p1, p2, gabor frequency, orientation
constexpr double kP0Init = 16.0;  // p0 initial range [-16, 16]: the integer parameters' range
constexpr double kP0Step = 2.0;   // p0 perturbation: uniform step in [-2, 2]
constexpr double kP0Limit = 255.0;
constexpr double kThresholdMax = 255.0;  // threshold gene in [0, 255], the inputs' range

// Whether gene `gene` of node `n` is read when the node is active.
bool geneRead(const Node& n, int gene) {
  const unsigned uses = cgprt::functions()[n.function].uses;
  switch (gene) {
    case 0: return true;
    case 1: return (uses & cgprt::kUsesA) && !(uses & cgprt::kInputSelect);
    case 2: return (uses & cgprt::kUsesB) && !(uses & cgprt::kInputSelect);
    case 3: return (uses & cgprt::kUsesP0) != 0;
    case 4: return (uses & cgprt::kUsesP1) != 0;
    case 5: return (uses & cgprt::kUsesP2) != 0;
    case 6: return (uses & cgprt::kUsesGaborFreq) != 0;
    default: return (uses & cgprt::kUsesGaborOrient) != 0;
  }
}

void redraw(Node& n, int gene, const MutationSpec& spec, Rng& rng) {
  switch (gene) {
    case 0:
      n.function = spec.functions[static_cast<size_t>(
          rng.uniformInt(0, static_cast<int>(spec.functions.size()) - 1))];
      break;
    case 1: n.con0 = rng.uniformInt(1, spec.nodes + kInputCount); break;
    case 2: n.con1 = rng.uniformInt(1, spec.nodes + kInputCount); break;
    case 3:
      // Nudged (paper's real parameter walk) or, engine 2, sometimes redrawn: a nudge of +-2
      // alone takes hundreds of generations to move p0 across its useful range.
      if (spec.p0RedrawRate > 0 && rng.uniform01() < spec.p0RedrawRate)
        n.p0 = toFloat(rng.uniformReal(-kP0Init, kP0Init));
      else
        n.p0 = toFloat(std::clamp(n.p0 + rng.uniformReal(-kP0Step, kP0Step), -kP0Limit, kP0Limit));
      break;
    case 4: n.p1 = rng.uniformInt(kIntParamMin, kIntParamMax); break;
    case 5: n.p2 = rng.uniformInt(kIntParamMin, kIntParamMax); break;
    case 6: n.gaborFreq = rng.uniformInt(kGaborFreqMin, kGaborFreqMax); break;
    default: n.gaborOrient = rng.uniformInt(kGaborOrientMin, kGaborOrientMax); break;
  }
}

}  // namespace

Rng::Rng(std::uint64_t seed, std::uint64_t stream)
    : m_engine(mix(mix(seed) ^ (stream * 0xD1B54A32D192ED03ull + 1))) {}

std::uint64_t Rng::next() { return m_engine(); }

int Rng::uniformInt(int lo, int hi) {
  if (hi <= lo) return lo;
  const std::uint64_t range = static_cast<std::uint64_t>(static_cast<std::int64_t>(hi) - lo) + 1;
  const std::uint64_t limit = std::numeric_limits<std::uint64_t>::max() -
                              std::numeric_limits<std::uint64_t>::max() % range;
  std::uint64_t x;
  do {
    x = next();
  } while (x >= limit);
  return static_cast<int>(static_cast<std::int64_t>(lo) + static_cast<std::int64_t>(x % range));
}

double Rng::uniform01() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

std::string Rng::state() const {
  std::ostringstream os;
  os << m_engine;
  return os.str();
}

bool Rng::setState(const std::string& state) {
  std::istringstream is(state);
  std::mt19937_64 e;
  is >> e;
  if (is.fail()) return false;
  m_engine = e;
  return true;
}

Result<MutationSpec> mutationSpec(const EvolveParams& params) {
  MutationSpec spec;
  spec.nodes = params.nodes;
  spec.rate = params.mutationRate;
  spec.thresholdRate = params.thresholdMutationRate;
  spec.singleActive = params.mutation == "single-active";
  spec.p0RedrawRate = params.p0RedrawRate;
  if (params.functions.empty()) {
    for (int i = 0; i < cgprt::functionCount(); ++i) spec.functions.push_back(i);
  } else {
    for (const std::string& name : params.functions) {
      const int index = cgprt::findFunction(name);
      if (index < 0) return fail("unknown function '" + name + "'");
      if (std::find(spec.functions.begin(), spec.functions.end(), index) == spec.functions.end())
        spec.functions.push_back(index);
    }
  }
  if (spec.functions.empty()) return fail("the function set is empty");
  return spec;
}

Genome randomGenome(const MutationSpec& spec, Rng& rng) {
  Genome g;
  g.nodes.resize(static_cast<size_t>(std::max(spec.nodes, 1)));
  for (Node& n : g.nodes) {
    redraw(n, 0, spec, rng);
    redraw(n, 1, spec, rng);
    redraw(n, 2, spec, rng);
    n.p0 = toFloat(rng.uniformReal(-kP0Init, kP0Init));
    for (int gene = 4; gene < kGenesPerNode; ++gene) redraw(n, gene, spec, rng);
  }
  g.threshold = toFloat(rng.uniformReal(0.0, kThresholdMax));
  return g;
}

Genome mutate(const Genome& parent, const MutationSpec& spec, Rng& rng) {
  Genome g = parent;
  g.inverted = false;
  const int genes = static_cast<int>(g.nodes.size()) * kGenesPerNode;
  if (spec.singleActive) {
    // Goldman and Punch: mutate uniformly chosen genes until one that the active graph reads
    // has changed value (inactive genes changed on the way drift neutrally). The bound only
    // matters for a graph that cannot change (one function, nothing read).
    std::vector<std::uint8_t> active(g.nodes.size(), 0);
    for (int i : activeNodes(parent)) active[static_cast<size_t>(i)] = 1;
    for (int tries = 0; tries < 100 * genes; ++tries) {
      const int gene = rng.uniformInt(0, genes - 1);
      Node& n = g.nodes[static_cast<size_t>(gene / kGenesPerNode)];
      const Node before = n;
      redraw(n, gene % kGenesPerNode, spec, rng);
      if (active[static_cast<size_t>(gene / kGenesPerNode)] && geneRead(before, gene % kGenesPerNode) &&
          !(n == before))
        break;
    }
  } else {
    const int count = std::max(1, static_cast<int>(std::lround(spec.rate * genes)));
    for (int m = 0; m < count; ++m) {
      const int gene = rng.uniformInt(0, genes - 1);
      redraw(g.nodes[static_cast<size_t>(gene / kGenesPerNode)], gene % kGenesPerNode, spec, rng);
    }
  }
  if (rng.uniform01() < spec.thresholdRate) g.threshold = toFloat(rng.uniformReal(0.0, kThresholdMax));
  return g;
}

}  // namespace handeye::cgp
