#pragma once
// bench_cgp's `v1` baseline: the evaluator of engine version 1, unchanged.
// The fast CGP-IP evaluator: scores offspring against their parent, reusing the parent's node
// outputs where nothing that matters changed. Bit-identical to runFilter + thresholdOutput.
// No Qt.

#include <handeye/cgp/evolution.h>
#include <handeye/cgp/genome.h>

#include <cgpruntime.h>

#include <opencv2/core.hpp>

#include <cstdint>
#include <vector>

namespace handeye::cgp::v1 {

/// Which optimisations an Evaluator uses (all on by default; switchable for the benchmark).
struct EvaluatorOptions {
  /// Give a child the parent's score without evaluating when no gene that matters changed.
  bool skipUnchanged = true;
  /// Reuse the parent's output of every active node whose function, sources and read
  /// parameters are unchanged.
  bool reuse = true;
};

/// The decoded structure of a genome that the evaluator diffs against its parent.
struct Plan {
  std::vector<int> active;           ///< active node indices, ascending
  std::vector<std::uint8_t> isActive;  ///< per node: 1 when active
  /// Effective source of connection a / b per node: >= 0 a node, < 0 input -(k + 1); input-select
  /// nodes are followed through to the input they return. kNone when the connection is unread.
  std::vector<int> srcA, srcB;
  /// For an active input-select node, the input it returns; -1 otherwise.
  std::vector<int> selected;
  /// Marks an unread connection in srcA / srcB.
  static constexpr int kNone = -1000000;
};
/// Decodes `g` into `plan` (reusing its storage).
void decode(const Genome& g, Plan& plan);

/// Scores genomes on a fixed set of samples (all one size); genomes must pass validate().
/// One Evaluator per island / thread; not thread-safe itself. Memory: a pool of node buffers per sample that grows to the number of
/// nodes the parent, the kept candidate and the current child hold; then nothing is allocated.
class Evaluator {
 public:
  /// `samples` must not be empty. v1 kept every input plane as CV_32FC1: the evaluator holds
  /// its own float copy of compact planes (cgp::floatInputs), as v1's datasets did.
  explicit Evaluator(const std::vector<Sample>& samples, EvaluatorOptions options = {});

  /// Evaluates `g` from scratch and makes it the parent (not an offspring evaluation).
  Score setParent(const Genome& g);
  /// Evaluates `g` relative to the current parent (reusing its node outputs when enabled) and
  /// makes it the parent; used when an island adopts the shared best. Without a parent, fresh.
  Score adopt(const Genome& g);
  /// Scores an offspring of the current parent. `skipped` (optional) tells whether the
  /// evaluation was skipped because nothing that matters changed (score = parent's then).
  Score evaluate(const Genome& child, bool* skipped = nullptr);
  /// Keeps the last evaluated child as the candidate to accept (its node outputs survive the
  /// evaluation of further children).
  void keepLast();
  /// Makes the kept candidate the parent.
  void acceptKept();

  /// The parent's score (valid after setParent / adopt / acceptKept).
  const Score& parentScore() const { return m_parent.score; }
  /// The output image (CV_32FC1) of the last evaluated child for sample `i` (the parent's when
  /// the child was skipped); valid until the next call.
  const cv::Mat& lastOutput(int i) const;
  /// Node kernels run since construction (for the benchmark's node_evals_per_s).
  std::int64_t nodeEvaluations() const { return m_nodeEvals; }
  const EvaluatorOptions& options() const { return m_options; }
  /// Node image buffers owned over all samples (grows only while new nodes become active).
  std::size_t bufferCount() const {
    std::size_t n = 0;
    for (const auto& p : m_pool) n += p.size();
    return n;
  }

 private:
  struct State {
    Genome genome;
    Plan plan;
    Score score;
    bool valid = false;
    std::vector<std::vector<cv::Mat>> out;  ///< [sample][node] header into the pool / an input
  };
  void run(const Genome& g, State& dst, const State* ref);
  cv::Mat& freeBuffer(int sample);
  Score scoreOutputs(const State& s, double threshold) const;

  std::vector<Sample> m_samples;  ///< with float input planes
  EvaluatorOptions m_options;
  State m_parent, m_kept, m_child;
  std::vector<std::vector<cv::Mat>> m_pool;  ///< [sample] owned node buffers
  std::vector<std::uint8_t> m_same;          ///< per node: equals the reference's output
  std::vector<std::int64_t> m_truthCount;    ///< foreground pixels per sample
  cgprt::Scratch m_scratch;
  std::int64_t m_nodeEvals = 0;
  bool m_lastSkipped = false;
};

/// Counts the confusion of `double(pixel) > threshold` (exactly as thresholdOutput decides) of a
/// CV_32FC1 output against a 0/255 mask of its size, without materialising the predicted mask.
imaging::Confusion confusionAbove(const cv::Mat& output, double threshold, const cv::Mat& mask);
/// Turns a summed confusion into a Score (fitness = 1 - |MCC|, inverted when MCC < 0).
Score scoreConfusion(const imaging::Confusion& c);

}  // namespace handeye::cgp
