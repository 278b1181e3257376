#include <handeye/cgp/ensemble.h>

#include <cgpruntime.h>

#include <cmath>
#include <limits>
#include <string>

namespace handeye::cgp {
namespace {

unsigned usesOf(int function) { return cgprt::functions()[function].uses; }

// The largest float f <= t: for every float v, v > f exactly when double(v) > t (the next
// float above f is already above t).
double floatAtOrBelow(double t) {
  float f = static_cast<float>(t);
  if (static_cast<double>(f) > t) f = std::nextafter(f, -std::numeric_limits<float>::infinity());
  return static_cast<double>(f);
}

// The connection value by which node `node` reads node `from` (from < node).
int toNode(int node, int from) { return node - from; }
// The connection value by which node `node` reads program input `k` (the smallest one that
// reaches before the genome's start: resolve() gives (c - node - 1) mod kInputCount).
int toInput(int node, int k) { return node + 1 + k; }

// What an old node's image is in the ensemble genome: a node index, or a program input.
struct Where {
  bool isInput = false;
  int index = 0;
};
// The connection value by which node `node` reads `w`.
int connection(int node, Where w) { return w.isInput ? toInput(node, w.index) : toNode(node, w.index); }

}  // namespace

Result<Genome> voteGenome(const std::vector<Genome>& members) {
  if (members.empty()) return fail("an ensemble needs at least one member");
  for (std::size_t m = 0; m < members.size(); ++m)
    if (members[m].objects.active())
      return fail("member " + std::to_string(m) + " has an object filter, which a vote cannot hold");
  const int thresholdFn = cgprt::findFunction("threshold");
  const int thresholdInvFn = cgprt::findFunction("thresholdInv");
  const int addFn = cgprt::findFunction("add");
  if (thresholdFn < 0 || thresholdInvFn < 0 || addFn < 0)
    return fail("the function table has no threshold, thresholdInv or add");

  Genome out;
  // Where each member's vote (its 0 / 255 mask) is, as a node index of `out`.
  std::vector<int> votes;
  for (std::size_t m = 0; m < members.size(); ++m) {
    const Genome& g = members[m];
    if (auto v = validate(g); !v) return fail("ensemble member " + std::to_string(m + 1) + ": " + v.message());
    const std::vector<int> active = activeNodes(g);
    const std::vector<int> selected = selectedInputs(g);
    std::vector<Where> where(g.nodes.size());
    for (int i : active) {
      const Node& n = g.nodes[static_cast<std::size_t>(i)];
      const unsigned uses = usesOf(n.function);
      if (uses & cgprt::kInputSelect) {  // folded: readers take the input it selects
        where[static_cast<std::size_t>(i)] = Where{true, selected[static_cast<std::size_t>(i)]};
        continue;
      }
      const int at = static_cast<int>(out.nodes.size());
      Node copy = n;
      auto remap = [&](int con) {
        const Source s = resolve(i, con);
        return connection(at, s.isInput ? Where{true, s.index} : where[static_cast<std::size_t>(s.index)]);
      };
      // Connections the function does not read are set to 1 (any valid value would do).
      copy.con0 = (uses & cgprt::kUsesA) ? remap(n.con0) : 1;
      copy.con1 = (uses & cgprt::kUsesB) ? remap(n.con1) : 1;
      out.nodes.push_back(copy);
      where[static_cast<std::size_t>(i)] = Where{false, at};
    }
    const Where result = where.back();  // the output node is always active
    const int at = static_cast<int>(out.nodes.size());
    Node vote;
    vote.function = g.inverted ? thresholdInvFn : thresholdFn;
    vote.con0 = connection(at, result);
    vote.con1 = vote.con0;
    vote.p0 = floatAtOrBelow(g.threshold);
    out.nodes.push_back(vote);
    votes.push_back(at);
  }
  // The sum of the votes: exact (integers times 255, far below the runtime's limit).
  int sum = votes.front();
  for (std::size_t m = 1; m < votes.size(); ++m) {
    const int at = static_cast<int>(out.nodes.size());
    Node add;
    add.function = addFn;
    add.con0 = toNode(at, sum);
    add.con1 = toNode(at, votes[m]);
    out.nodes.push_back(add);
    sum = at;
  }
  out.threshold = 255.0 * static_cast<double>(members.size() / 2) + 127.5;
  out.inverted = false;
  if (auto v = validate(out); !v) return fail("the ensemble genome is invalid: " + v.message());
  return out;
}

}  // namespace handeye::cgp
