#pragma once
// The fast CGP-IP evaluator: scores offspring against their parent, reusing the parent's node
// outputs where nothing that matters changed. Bit-identical to runFilter + thresholdOutput.
// No Qt.

#include <handeye/cgp/evolution.h>
#include <handeye/cgp/genome.h>
#include <handeye/cgp/threshold.h>

#include <cgpruntime.h>

#include <opencv2/core.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace handeye::cgp {

/// Which optimisations an Evaluator uses (all on by default; switchable for the benchmark).
struct EvaluatorOptions {
  /// Give a child the parent's score without evaluating when no gene that matters changed.
  bool skipUnchanged = true;
  /// Reuse the parent's output of every active node whose function, sources and read
  /// parameters are unchanged. Parameters compare by the arguments the kernel derives from them
  /// (gauss with p1 = 3 and p1 = -3 is the same node), see canonicalGenes().
  bool reuse = true;
  /// Screening: score an offspring image by image and stop as soon as it can no longer reach
  /// the parent's fitness, whatever its output on the remaining images (an exact bound, see
  /// fitnessBound()). A screened offspring gets that bound as its fitness, which is above the
  /// parent's, so the 1+lambda selection decides exactly as with full evaluation; an offspring
  /// that is kept or accepted always carries its full fitness. Off: every offspring is scored on
  /// all images (bit-identical to scoreGenome).
  bool screen = false;
  /// Budget for the cached node images of this evaluator in bytes; 0 = unlimited. Within the
  /// budget node images are kept for the images screening reaches first (the parent's worst);
  /// when an earlier image needs a buffer, the images of the last image that has any are
  /// forgotten; beyond the budget an image's node outputs live in a few transient buffers and
  /// are recomputed when needed (results are the same, reuse degrades for the later images).
  std::size_t memoryLimitBytes = 0;
  /// Choose each genome's threshold from its output (ThresholdSearch) and write it into the
  /// genome's threshold gene instead of using the gene (engine 2's "auto" threshold).
  bool autoThreshold = false;
  /// With reuse: compare each recomputed node's image with the parent's image of that node on
  /// the same sample (bit for bit, stopping at the first difference); where they are equal the
  /// node counts as unchanged on that sample, so the nodes it feeds are reused too, and an
  /// output equal to the parent's on every sample takes the parent's score (an offspring whose
  /// change is masked downstream, e.g. by a threshold, costs only the nodes up to the mask).
  bool compareOutputs = true;
  /// Fitness from the mean of each sample's MCC instead of the MCC of all pixels pooled (each
  /// image counts the same, however many pixels or how much foreground it has); see
  /// scorePerImage(). With the automatic threshold the cut still maximises the pooled MCC (the
  /// one-pass search is pooled by construction) and screening is off: no bound over every cut
  /// of each image's MCC is known without a histogram per image.
  bool perImage = false;
};

/// The genes of `node` as the kernel of its function reads them: two nodes of one function with
/// equal canonical genes compute identical images (a test checks it on every function).
std::array<double, 5> canonicalGenes(const Node& node);

/// Lowest fitness a genome can still reach when its outputs on some images gave `partial` and
/// the remaining images hold `positives` foreground and `negatives` background pixels (MCC is
/// monotone in TP and FP with P and N fixed, so the extremes are all right or all wrong there).
double fitnessBound(const imaging::Confusion& partial, std::int64_t positives,
                    std::int64_t negatives);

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
/// One Evaluator per island / thread; not thread-safe itself; the samples (input planes) are
/// shared, never copied. Memory: a pool of node buffers per sample that grows to the number of
/// nodes the parent, the kept candidate and the current child hold, bounded by
/// memoryLimitBytes; then nothing is allocated.
class Evaluator {
 public:
  /// `samples` must outlive the evaluator and must not be empty.
  explicit Evaluator(const std::vector<Sample>& samples, EvaluatorOptions options = {});

  /// Evaluates `g` from scratch and makes it the parent (not an offspring evaluation).
  Score setParent(const Genome& g);
  /// Evaluates `g` relative to the current parent (reusing its node outputs when enabled) and
  /// makes it the parent; used when an island adopts the shared best. Without a parent, fresh.
  Score adopt(const Genome& g);
  /// Scores an offspring of the current parent. `skipped` (optional) tells whether the
  /// evaluation was skipped because nothing that matters changed (score = parent's then).
  /// `screened` (optional) tells whether screening stopped it early (its fitness is then a
  /// lower bound above the parent's).
  Score evaluate(const Genome& child, bool* skipped = nullptr, bool* screened = nullptr);
  /// Keeps the last evaluated child as the candidate to accept (its node outputs survive the
  /// evaluation of further children).
  void keepLast();
  /// Makes the kept candidate the parent.
  void acceptKept();

  /// The genome of the parent with its threshold as scored (the chosen one with autoThreshold).
  const Genome& parentGenome() const { return m_parent.genome; }
  /// The parent's score (valid after setParent / adopt / acceptKept).
  const Score& parentScore() const { return m_parent.score; }
  /// The parent's confusion on each sample at its threshold (before any inversion); known
  /// (tp >= 0) for every sample with the gene threshold and no screening.
  const std::vector<imaging::Confusion>& parentConfusions() const { return m_parent.confusions; }
  /// The output image (CV_32FC1) of the last evaluated child for sample `i` (the parent's when
  /// the child was skipped); valid until the next call. Empty for a sample the child was not
  /// run on (screened) or whose images did not fit the memory budget.
  const cv::Mat& lastOutput(int i) const;
  /// The order in which screening visits the samples (indices into the samples): the parent's
  /// worst images first, then the images with the most foreground.
  const std::vector<size_t>& screeningOrder() const { return m_order; }
  /// Node kernels run since construction (for the benchmark's node_evals_per_s).
  std::int64_t nodeEvaluations() const { return m_nodeEvals; }
  const EvaluatorOptions& options() const { return m_options; }
  /// Node image buffers owned over all samples (grows only while new nodes become active).
  std::size_t bufferCount() const { return m_poolBuffers; }
  /// Bytes of node images this evaluator owns (pool and transient buffers; the float forms of
  /// compact input planes belong to the thread, seven images at most, see input()).
  std::size_t memoryBytes() const { return (m_poolBuffers + m_transient.size()) * m_imageBytes; }
  /// Hands over every node buffer this evaluator owns and forgets every state (it then has no
  /// parent), so that an evaluator on other samples of the same size can reuse them
  /// (takeBuffers) instead of allocating, and freeing, the same memory again.
  std::vector<cv::Mat> releaseBuffers();
  /// Owns `buffers` (images of its samples' size, from releaseBuffers): up to its budget as
  /// pool buffers, the rest as transient ones; others are dropped. Scores do not change.
  void takeBuffers(std::vector<cv::Mat> buffers);

 private:
  struct State {
    Genome genome;
    Plan plan;
    Score score;
    bool valid = false;
    bool screened = false;
    std::vector<std::vector<cv::Mat>> out;  ///< [sample][node] header into the pool / an input
    /// [sample] the output's confusion at the genome's threshold; tp = -1: not known
    std::vector<imaging::Confusion> confusions;
  };
  void run(const Genome& g, State& dst, const State* ref);
  /// Orders the samples for screening after the parent changed: the parent's worst images
  /// first (see the constructor).
  void reorder();
  cv::Mat& freeBuffer(int sample, bool& transient);
  /// Frees the cached images of the last sample after screening rank `rank` that has any into
  /// m_spare (nothing when there is none).
  void evictAfter(size_t rank);
  /// Input plane k of `sample` as CV_32FC1: the plane itself, or (a compact CV_8UC1 plane) its
  /// conversion, kept in one buffer per input and thread (shared by the thread's evaluators)
  /// until another plane needs it. Valid until the next input() call for input k.
  const cv::Mat& input(size_t sample, int k);

  const std::vector<Sample>& m_samples;
  EvaluatorOptions m_options;
  State m_parent, m_kept, m_child;
  std::vector<std::vector<cv::Mat>> m_pool;  ///< [sample] owned node buffers
  std::vector<cv::Mat> m_transient;          ///< buffers beyond the budget, reused per sample
  std::vector<cv::Mat> m_spare;              ///< owned buffers of no sample (taken by eviction)
  std::size_t m_poolBuffers = 0, m_maxPoolBuffers = 0, m_imageBytes = 0;
  std::vector<std::uint8_t> m_same;          ///< per node: equals the reference's output
  /// per node: same function and read genes as the reference's active node (sources aside)
  std::vector<std::uint8_t> m_local;
  std::vector<std::uint8_t> m_here;          ///< per node: equals the reference's on this sample
  std::vector<size_t> m_deferred;            ///< samples whose output equals the reference's
  std::vector<size_t> m_heldOutputs;         ///< samples whose transient output waits for the cut
  ThresholdSearch m_thresholds;              ///< the automatic threshold, fed image by image
  std::vector<int> m_transientNodes;         ///< nodes of the current sample in m_transient
  std::vector<size_t> m_order;               ///< evaluation order of the samples
  std::vector<size_t> m_rank;                ///< [sample] its position in m_order
  std::vector<std::int64_t> m_restPositives, m_restNegatives;  ///< over samples after step k
  std::vector<std::int64_t> m_positives;     ///< [sample] foreground pixels
  std::vector<std::int64_t> m_errors;        ///< [sample] the parent's errors (reorder's scratch)
  cgprt::Scratch m_scratch;
  std::int64_t m_nodeEvals = 0;
  bool m_lastSkipped = false;
};

/// Counts the confusion of `double(pixel) > threshold` (exactly as thresholdOutput decides) of a
/// CV_32FC1 output against a 0/255 mask of its size, without materialising the predicted mask.
imaging::Confusion confusionAbove(const cv::Mat& output, double threshold, const cv::Mat& mask);
/// Turns a summed confusion into a Score (fitness = 1 - |MCC|, inverted when MCC < 0).
Score scoreConfusion(const imaging::Confusion& c);
/// One image's signed score for the per-image fitness: its MCC, or 2 * accuracy - 1 when its
/// mask holds one class only (MCC is undefined there; this keeps such images counting, in
/// [-1, 1], with the sign flipping as MCC's does when the prediction is inverted).
double imageScore(const imaging::Confusion& c);
/// The per-image fitness: m = the mean of imageScore() over the samples, fitness = 1 - |m|,
/// inverted when m < 0 (then every image's prediction is inverted); mcc = |m|; the confusion,
/// IoU, precision and recall are the pooled ones of the (inverted) prediction.
Score scorePerImage(const std::vector<imaging::Confusion>& perSample);

}  // namespace handeye::cgp
