#pragma once
// CGP-IP evolution (paper 000, III.C): 1+4 ES per island, islands on threads, synchronised
// every sync-interval generations (the paper: 8 islands adopting the shared best every 10; the
// defaults: 4 islands in a ring every 50), MCC fitness. No Qt.

#include <handeye/cgp/genome.h>
#include <handeye/common/result.h>
#include <handeye/imaging/imaging.h>

#include <opencv2/core.hpp>

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <utility>
#include <vector>

namespace handeye::cgp {

/// Version of the engine; stored with every run so a mismatching record can be refused.
/// Version 2: threshold chosen from the output, single active mutation, ring migration; runs of
/// version 1 stay readable, their checkpoints are refused by resume.
inline constexpr const char* kEngineVersion = "2";

/// Settings of a run; defaults from paper 000, III.C, except where a member says otherwise.
struct EvolveParams {
  /// Paper: 8 islands synchronised every 10 generations. Engine 2: 12 islands every 50, in 3
  /// groups of 4 (`ensemble`), chosen by bench/segmentation: 4 islands every 50 gave mean test
  /// MCC 0.538 against the paper's 0.485 (seeds 1-3, 20,000 evaluations); 3 groups of 4 give
  /// 0.570 against 0.551 for one group of 4 (120 s on 2 cores), better on every task.
  int islands = 12;
  int nodes = 50;                      ///< "Graph length ... set to 50"
  int offspring = 4;                   ///< 1+4 ES
  double mutationRate = 0.10;          ///< "10% of all genes in the graph are mutated"
  double thresholdMutationRate = 0.01; ///< "threshold parameter is mutated with a probability of 1%"
  int syncInterval = 50;
  std::uint64_t seed = 1;
  std::int64_t maxEvaluations = 100000;  ///< stop rule; <= 0 means none
  double maxSeconds = 0.0;               ///< stop rule; <= 0 means none (breaks reproducibility)
  double targetFitness = 0.0;            ///< stop when best fitness <= this (with groups: their vote's)
  int threads = 0;                       ///< worker threads, 0 = hardware concurrency
  std::vector<std::string> functions;    ///< function subset by name; empty = all
  cv::Size workingSize{};                ///< empty = images' own size
  /// Budget for the islands' cached node images together, in bytes (0 = unlimited); results do
  /// not depend on it, only speed does. Not from the paper. The input planes (7 float planes per
  /// image, shared by the islands) come on top: 768 MiB keeps a run on 100 images of 640x480
  /// (860 MB of planes) under 2 GB.
  std::size_t memoryLimit = std::size_t(768) << 20;
  // Search settings of engine 2; the paper's choice is named with each.
  /// "auto": after each evaluation the threshold that maximises the training MCC of the output
  /// (over its own range) is written into the threshold gene; "gene" (paper): an evolved gene
  /// in [0, 255] redrawn with thresholdMutationRate.
  std::string threshold = "auto";
  /// "single-active" (Goldman and Punch): genes are redrawn until one that an active node reads
  /// has changed; "point" (paper): round(mutationRate * genes) genes redrawn.
  std::string mutation = "single-active";
  /// Probability that a mutated p0 is redrawn in [-16, 16] instead of nudged by [-2, 2] (paper: 0).
  double p0RedrawRate = 0.5;
  /// "ring": island i adopts island i-1's parent; "best-to-worst": the shared best replaces the
  /// worst island only; "best-to-all" (paper): every worse island adopts the shared best.
  std::string migration = "ring";
  /// An island adopts a migrant only when its own fitness is worse by more than this (paper: 0).
  double migrationMargin = 0.0;
  /// "exact": an offspring's images are scored one by one and it is dropped once it can no
  /// longer reach its parent's fitness (fitnessBound: the same selections, so the same run, with
  /// less work; only the mean-fitness statistics differ); "off" (paper): every image is scored.
  std::string screening = "exact";
  /// The run's final filter. "validation": of the new bests (each better on the training images
  /// than the one before), the one with the highest validation MCC, ties to the later one; with
  /// no validation images that is the last new best. "train" (paper): the last new best.
  /// Runs stored before this setting existed read as "train".
  std::string selection = "validation";
  /// "pooled" (paper): fitness 1 - |MCC| of all training pixels together; "per-image": 1 - |the
  /// mean of each image's MCC| (scorePerImage), so that every image counts the same, for the
  /// training and the validation images alike. With the automatic threshold the cut still
  /// maximises the pooled MCC, and screening is off.
  std::string fitness = "pooled";
  /// Independent groups of islands whose final filters vote: the islands are split into
  /// groupCount() contiguous groups (islandsOf(g, groups, islands); at most one per island); each
  /// group has its own new bests and final filter (`selection`), migration stays within a group,
  /// and the run's final filter is the majority vote of the groups' filters, written as one
  /// genome (voteGenome). 1 (paper): one group, the final filter is a new best. Not from the
  /// paper; runs stored before this setting existed read as 1.
  int ensemble = 3;
  /// What each group of several trains and chooses its final filter on (groupDatasets()).
  /// "shared": every group trains on the training images and chooses on the validation
  /// images. "folds": the labelled images, training and validation together, are split into one
  /// fold per group; group g chooses on fold g and trains on the other folds (a cross-validation
  /// committee: every labelled image trains the vote, and each member is chosen on images it
  /// never saw). With one group both are the training / validation split. Not from the paper;
  /// runs stored before this setting existed read as "shared". bench/segmentation (120 s, seeds
  /// 1-3): folds put every task at or above the forest (colour-part 0.566 against 0.477 shared,
  /// the forest 0.522) but the mean test MCC falls (0.543 against 0.570), and the demo's
  /// out-of-fold MCC is 0.839; shared stays the default, which also keeps the user's validation
  /// images unseen by the final filter.
  std::string groupData = "shared";
  /// The object filter of the final filter (Genome::objects). "shape": once the final filter is
  /// chosen, the intervals of its components' area, width and elongation that maximise its
  /// training MCC (learnObjects(), on the images it trained on) drop the other components, and
  /// the final filter with them is stored as the run's last row (island kEnsembleIsland), its
  /// training and validation scores those of the filtered masks (objectMargin closes the sides
  /// the training images leave open; objectGrowth then grows or shrinks what is kept); a filter
  /// that can change no mask leaves the final filter as it was. Not with groupData "folds" (the vote's out-of-fold validation
  /// would then score images the filter was learnt on). "off" (the paper): every component is
  /// foreground. Runs stored before this setting existed read as "off".
  std::string objects = "shape";
  /// The object filter's margin (ObjectLearner::learn): a side of an interval the training
  /// images leave open is closed this factor beyond the range of the objects the filter keeps
  /// (the area: the factor squared), where that costs no training MCC; 0 leaves it open.
  /// 0 or at least 1. bench/segmentation (the same 12 runs' final filters, 120 s, seeds 1-3):
  /// 2 raises colour-part's mean test MCC from 0.518 to 0.702 (the backgrounds of the part's
  /// hue that the training images lack are thinner or larger than any pad) and leaves the other
  /// tasks as they were (thin-parts +0.0001). Runs stored before this setting existed read as 0.
  double objectMargin = 2.0;
  /// The object filter's growth (GrowthLearner, ObjectBounds::grow): what it keeps then grows
  /// or shrinks by the number of pixels in [-objectGrowth, objectGrowth] with the best training
  /// MCC (0 unless one raises it); 0 never grows. A majority vote is smaller than its members
  /// where they disagree on a boundary; a filter that stops short of its objects' edges is
  /// corrected here. Runs stored before this setting existed read as 0.
  int objectGrowth = 2;
  /// Dynamic subset selection: each island searches each epoch on this many of its group's
  /// training images, drawn afresh for every island and epoch from the seed alone (so runs stay
  /// reproducible and resume exactly); at the epoch's end its parent is scored again on all of
  /// them, and the shared bests, migration and the final filter use those full scores only.
  /// 0, or at least the number of training images: every epoch searches on all of them (the
  /// paper). An epoch then costs the same however many images are labelled. bench/segmentation
  /// with 24 training images per task (EXTRA_TRAIN=16, 120 s, seeds 1-3): mean test MCC 0.642
  /// against 0.625 on all images, with about 2.6x the evaluations (thin-parts 0.446 against 0.376);
  /// with its standard 8 images the run is the same. Not from the paper; runs stored before
  /// this setting existed read as 0.
  int subset = 8;
  /// How the subsets are drawn: "hard": in proportion to how badly the group's shared best does
  /// on each image (1.1 - its MCC there, at least 0.1; uniform before the first best);
  /// "uniform": every image alike.
  std::string subsetDraw = "hard";
};

/// The island number of the stored row that holds a run's final filter when it is no new best:
/// an ensemble's vote, or a final filter with an object filter (NewBest::island).
inline constexpr int kEnsembleIsland = -1;
/// The groups of islands a run has: EvolveParams::ensemble, at most one per island.
int groupCount(const EvolveParams& p);
/// Whether a run's groups train and choose on folds of the labelled images (groupData "folds"
/// with several groups); its vote's validation figure is then out of fold.
bool groupsOnFolds(const EvolveParams& p);

/// Index of the final filter among a run's new bests, in order, given their validation MCCs
/// (EvolveParams::selection; `byValidation` false = "train": the last one). The engine's
/// summary and every reader of stored bests use this one rule. Empty input gives 0.
std::size_t finalBestIndex(const std::vector<double>& validationMccs, bool byValidation);
/// The final filter among a run's stored rows, in order: the last row when it is a final row
/// (island == kEnsembleIsland: a vote, or a final filter with its object filter; a run that
/// ended or was paused), else finalBestIndex() of the new bests (the rows that are not final
/// rows). So a run killed before it ended, or resumed since its last final row and killed, has
/// the new best with the highest validation MCC over all groups (or the last new best).
std::size_t finalRowIndex(const std::vector<double>& validationMccs, const std::vector<int>& islands,
                          bool byValidation);
/// finalRowIndex() with the run's stored settings JSON: by validation when its `selection` is
/// "validation" (settings that do not parse, or lack it, select the last new best).
std::size_t finalRowIndexOfRun(const std::vector<double>& validationMccs, const std::vector<int>& islands,
                               const std::string& settingsJson);
/// The same over stored rows that have `validationMcc` and `island` (the project's BestRecord).
template <class Row>
std::size_t finalRowIndexOfRun(const std::vector<Row>& rows, const std::string& settingsJson) {
  std::vector<double> mccs;
  std::vector<int> islands;
  for (const Row& r : rows) {
    mccs.push_back(r.validationMcc);
    islands.push_back(r.island);
  }
  return finalRowIndexOfRun(mccs, islands, settingsJson);
}
/// JSON round trip of the settings (stored with the run).
std::string toJson(const EvolveParams& p);
Result<EvolveParams> paramsFromJson(const std::string& json);

/// One image of a dataset: the seven input planes at working size and its 0/255 mask. The
/// planes are CV_8UC1 as makeDataset builds them (cgprt::splitInputs8: a quarter of the memory
/// of float planes; the evaluator converts them per image as it needs them), or CV_32FC1
/// (cgprt::splitInputs); both give the same scores bit for bit.
struct Sample {
  std::string name;
  std::array<cv::Mat, kInputCount> inputs;
  cv::Mat mask;
};
struct Dataset {
  std::vector<Sample> train;
  std::vector<Sample> validation;  ///< scored for every new best, never used for selection
};
struct LabelledImage {
  std::string name;
  cv::Mat image;   ///< 8-bit grey or BGR
  cv::Mat mask;    ///< 8-bit, non-zero = foreground
  bool validation = false;
};
/// The datasets the groups of a run train and choose their final filters on
/// (EvolveParams::groupData), one per group (groupCount()). "shared", or one group: each is
/// `all`. "folds": the training images followed by the validation images are cut into one
/// contiguous fold per group (islandsOf(g, groups, images)); group g validates on fold g and
/// trains on the other folds. Fails, naming the group, when there are fewer labelled images
/// than groups or a group's training images have no foreground or no background pixel.
Result<std::vector<Dataset>> groupDatasets(const EvolveParams& params, const Dataset& all);
/// Builds a dataset, checking: at least one training image, masks not all background or all
/// foreground (over the training set), every mask the size of its image, all images one size,
/// a non-empty validation set when requireValidation. The samples hold compact planes.
Result<Dataset> makeDataset(const std::vector<LabelledImage>& images, cv::Size workingSize = {},
                            bool requireValidation = true);

/// Score of a genome on a set of samples. fitness = 1 - |MCC| (eq. 1); inverted when MCC < 0.
struct Score {
  double fitness = 1.0;
  double mcc = 0.0;  ///< |MCC| of the (possibly inverted) output
  double iou = 0.0;
  double precision = 0.0;
  double recall = 0.0;
  bool inverted = false;
  double threshold = 0.0;  ///< the output threshold that gave this score
  imaging::Confusion confusion;
};
/// Plain scoring with runFilter (reference for the fast evaluator).
Score scoreGenome(const Genome& g, const std::vector<Sample>& samples);

/// One island's numbers after one generation.
struct IslandStat {
  int island = 0;
  std::int64_t generation = 0;
  std::int64_t evaluations = 0;  ///< computed offspring of the whole run after this generation
  double bestFitness = 1.0;
  double meanFitness = 1.0;      ///< mean over parent and the offspring scored in full
  int skipped = 0;  ///< offspring of this generation that got the parent's fitness unevaluated
};
/// A new best of its group of islands (the run's, with one group), with validation scored at the
/// moment it appeared; or, at the end of a run, its final filter when that is no new best (a
/// vote of several groups, or a filter with an object filter: island kEnsembleIsland).
struct NewBest {
  std::int64_t generation = 0;
  std::int64_t evaluations = 0;
  int island = 0;
  double seconds = 0.0;
  Genome genome;  ///< with `inverted` set from its training score
  Score train;
  Score validation;
};
/// What happened since the previous synchronisation, plus a checkpoint to resume from it.
struct Epoch {
  std::int64_t generation = 0;   ///< generations completed per island
  std::int64_t evaluations = 0;  ///< computed offspring of the whole run (skipped ones excluded)
  double seconds = 0.0;
  std::vector<IslandStat> stats;
  std::vector<NewBest> bests;
  std::string checkpointJson;
  std::int64_t skipped = 0;  ///< offspring skipped unchanged, not counted in `evaluations`
  int distinctParents = 0;   ///< distinct island parents after the synchronisation
};
struct Summary {
  std::int64_t evaluations = 0;  ///< computed offspring (skipped ones excluded)
  std::int64_t generations = 0;
  double seconds = 0.0;
  std::string stopReason;  ///< "target fitness", "max evaluations", "max seconds", "cancelled"
  std::int64_t skipped = 0;  ///< offspring skipped unchanged, not counted in `evaluations`
  std::int64_t peakMemoryBytes = 0;  ///< peak resident set of the process (getrusage)
  int distinctParents = 0;  ///< distinct island parents at the end
  /// With several groups (EvolveParams::ensemble > 1) the vote, or with an object filter the
  /// final filter with it (EvolveParams::objects): one row to be stored after the last epoch's
  /// rows; `best`, `train` and `validation` are then its.
  std::vector<NewBest> finalRows;
  Genome best;
  Score train;
  Score validation;
};

/// The engine's own random number generator: mt19937_64 with portable uniform helpers (the
/// std distributions differ between standard libraries, this does not).
class Rng {
 public:
  /// Seeds from a run seed and a stream index (one stream per island).
  explicit Rng(std::uint64_t seed = 1, std::uint64_t stream = 0);
  /// Uniform integer in [lo, hi] (inclusive), unbiased (rejection sampling).
  int uniformInt(int lo, int hi);
  /// Uniform real in [0, 1) with 53 random bits.
  double uniform01();
  /// Uniform real in [lo, hi).
  double uniformReal(double lo, double hi) { return lo + (hi - lo) * uniform01(); }
  /// The generator's state as text (operator<<) and back; false when `state` is malformed.
  std::string state() const;
  bool setState(const std::string& state);

 private:
  std::uint64_t next();
  std::mt19937_64 m_engine;
};

/// Ranges the mutation operator draws from; documented choices where paper 000 is silent.
struct MutationSpec {
  std::vector<int> functions;  ///< allowed function indices (cgprt::functions()); never empty
  int nodes = 50;
  double rate = 0.10;           ///< fraction of node genes mutated per offspring
  double thresholdRate = 0.01;  ///< probability the threshold gene is redrawn
  bool singleActive = false;    ///< Goldman and Punch's single active mutation instead of `rate`
  double p0RedrawRate = 0.0;    ///< probability a mutated p0 is redrawn rather than nudged
};
/// Builds the mutation spec of a run; fails on an unknown function name ("unknown function 'x'").
Result<MutationSpec> mutationSpec(const EvolveParams& params);
/// A random genome: functions uniform from the subset, connections uniform in
/// [1, nodes + kInputCount], p0 uniform in [-16, 16], integers uniform in their Table II ranges,
/// threshold uniform in [0, 255]. Reals are rounded to float so both threshold paths agree.
Genome randomGenome(const MutationSpec& spec, Rng& rng);
/// Point mutation: round(rate * 8 * nodes) node genes chosen uniformly (with replacement) are
/// redrawn as in randomGenome, except p0, which moves by a uniform step in [-2, 2] (clamped to
/// [-255, 255]) or, with probability p0RedrawRate, is redrawn in [-16, 16]; the threshold is
/// redrawn in [0, 255] with probability thresholdRate. With singleActive, genes chosen
/// uniformly are redrawn the same way until one that the parent's active graph reads has
/// changed (the function, a connection the function reads, a parameter it reads).
Genome mutate(const Genome& parent, const MutationSpec& spec, Rng& rng);

/// Carries the islands' state between the processes of one run (core/cgpmpi implements it over
/// Open MPI). Process `rank()` of `size()` evolves the islands islandsOf(rank) of the run; after
/// every epoch each process hands its islands' state to exchange() and receives every
/// process's, so that every process performs the same sequential synchronisation over all
/// islands in island order: the result equals the single-process run's.
class IslandTransport {
 public:
  virtual ~IslandTransport() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  /// After an epoch: `mine` is this process's part; returns every process's part in rank order.
  /// `generation` (completed per island) names the epoch in messages. An error ends the run.
  virtual Result<std::vector<std::string>> exchange(const std::string& mine,
                                                    std::int64_t generation) = 0;
  /// After the synchronisation: returns rank 0's `decision` (its stop reason, "" = go on) on
  /// every process.
  virtual Result<std::string> decide(const std::string& decision, std::int64_t generation) = 0;
};
/// EvolveParams::subset: `k` of the images 0..weights.size()-1 without replacement, each draw
/// in proportion to the weights (all > 0) of the images not drawn yet, ascending. Empty
/// weights: `n` images alike.
std::vector<int> drawSubset(const std::vector<double>& weights, int n, int k, Rng& rng);
/// The islands [first, last) that process `rank` of `size` evolves: contiguous blocks, the
/// first (islands mod size) ranks one island more.
std::pair<int, int> islandsOf(int rank, int size, int islands);

/// The island model. Rules where paper 000 leaves a choice:
/// - initial parents are random (randomGenome); their scoring is not counted as evaluations;
/// - a generation: `offspring` mutants of the parent; the best of them (ties: the later one)
///   replaces the parent when its fitness <= the parent's (neutral drift);
/// - an evaluation is one offspring whose fitness was computed on images (screened offspring,
///   stopped early because they cannot reach the parent, included); offspring whose active genes
///   are all unchanged receive the parent's fitness unevaluated and are counted apart, as
///   `skipped`, never as evaluations; max evaluations counts computed ones;
/// - synchronisation every syncInterval generations, in island order: an island strictly better
///   than the shared best becomes it (a NewBest, validation scored then); then migration:
///   "best-to-all", every island worse than the shared best by more than migrationMargin adopts
///   it; "best-to-worst", only the worst such island (ties: the lowest index); "ring", from the
///   parents as they were before migrating, island i adopts island (i - 1) mod n's parent when
///   worse by more than the margin. Adopting / resuming rebuilds caches, never counted;
/// - with several groups (EvolveParams::ensemble) all of this happens within each group: a
///   group's islands compare with and migrate to the group's shared best only, each group has
///   its own new bests, and the target fitness is reached when the groups' vote (the run's
///   final filter) reaches it on the training images;
/// - stop rules are checked after each epoch: cancelled, target fitness, max evaluations, max
///   seconds (in that order of precedence).
class Evolution {
 public:
  /// Checks params (ranges, known function names) and dataset. With a transport (not owned,
  /// it must outlive the run) this process evolves only its islands (islandsOf()); every
  /// process of the run must be created with the same params and dataset. Only rank 0's Epochs
  /// carry a checkpoint and only rank 0 calls onEpoch; the stop rule is rank 0's.
  static Result<std::unique_ptr<Evolution>> create(const EvolveParams& params, Dataset dataset,
                                                   IslandTransport* transport = nullptr);
  /// Continues exactly from a checkpoint written by an earlier Epoch (same dataset), on any
  /// number of processes.
  static Result<std::unique_ptr<Evolution>> resume(const std::string& checkpointJson,
                                                   Dataset dataset,
                                                   IslandTransport* transport = nullptr);
  virtual ~Evolution() = default;
  /// Runs until a stop rule. After every synchronisation calls onEpoch on the calling thread;
  /// when it returns false, or *cancel becomes true, the run stops after that epoch
  /// (stopReason "cancelled"). Results are identical for any number of threads.
  virtual Result<Summary> run(const std::function<bool(const Epoch&)>& onEpoch,
                              const std::atomic<bool>* cancel = nullptr) = 0;
  virtual const EvolveParams& params() const = 0;
};

}  // namespace handeye::cgp
