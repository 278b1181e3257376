// The island model of paper 000, III.C: per island a 1+4 ES with neutral drift; islands evolve
// an epoch of `syncInterval` generations independently (on a thread pool), then synchronise
// with the shared best in island order. Every random draw of an island comes from its own Rng,
// and synchronisation is sequential, so the result does not depend on the number of threads.
#include <handeye/cgp/ensemble.h>
#include <handeye/cgp/evaluator.h>
#include <handeye/cgp/evolution.h>
#include <handeye/cgp/objects.h>
#include <handeye/cgp/settings.h>
#include <handeye/common/numbers.h>

#include "engineio.h"

#include <opencv2/core.hpp>

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <mutex>
#include <thread>

namespace handeye::cgp {
namespace {

// OpenCV's own threads would only oversubscribe the islands' workers (results are the same), so
// runs switch them off. cv::setNumThreads is process-wide, and with Debian's TBB backend it
// re-creates the task arena, which crashes a kernel running on another thread at that moment:
// runs in one process (MPI-style ranks as threads, a GUI and a CLI job) share one switch,
// counted, so it is only flipped while no run is going.
class SingleThreadedOpenCv {
 public:
  SingleThreadedOpenCv() {
    const std::lock_guard<std::mutex> lock(mutex());
    if (running()++ == 0) {
      saved() = cv::getNumThreads();
      cv::setNumThreads(1);
    }
  }
  ~SingleThreadedOpenCv() {
    const std::lock_guard<std::mutex> lock(mutex());
    if (--running() == 0) cv::setNumThreads(saved());
  }
  SingleThreadedOpenCv(const SingleThreadedOpenCv&) = delete;
  SingleThreadedOpenCv& operator=(const SingleThreadedOpenCv&) = delete;

 private:
  static std::mutex& mutex() {
    static std::mutex m;
    return m;
  }
  static int& running() {
    static int n = 0;
    return n;
  }
  static int& saved() {
    static int n = 0;
    return n;
  }
};

using Clock = std::chrono::steady_clock;

/// Peak resident set size of the process (getrusage: kilobytes on Linux).
std::int64_t peakMemoryBytes() {
  rusage u{};
  if (getrusage(RUSAGE_SELF, &u) != 0) return 0;
  return static_cast<std::int64_t>(u.ru_maxrss) * 1024;
}

struct Island {
  Rng rng;
  std::unique_ptr<Evaluator> evaluator;  ///< on the group's training images, or on `samples`
  /// With EvolveParams::subset (searchesSubsets()): this epoch's training images (the evaluator's).
  std::vector<Sample> samples;
  Genome parent;
  Score score;
  std::int64_t skipped = 0;  ///< skipped offspring of the current epoch
  std::vector<IslandStat> rows;
  std::string error;
  bool local = true;  ///< evolved by this process (false: another process's, see IslandTransport)
  bool adoptPending = false;  ///< adopted a migrant whose cache is rebuilt at the next epoch
};

struct SharedBest {
  bool valid = false;
  int island = 0;
  Genome genome;
  Score train;
  Score validation;
};

Result<void> checkParams(const EvolveParams& p) {
  // Ranges and choices come from the settings table (settings.cpp).
  HANDEYE_TRY(r, checkSettings(p));
  if (!std::isfinite(p.maxSeconds)) return fail("maxSeconds must be finite");
  if (!std::isfinite(p.targetFitness)) return fail("targetFitness must be finite");
  if (p.objectMargin > 0.0 && p.objectMargin < 1.0) {
    return fail("objectMargin " + numbers::general(p.objectMargin) + " is below 1 (0 = no margin)");
  }
  return success();
}

Result<void> checkDataset(const Dataset& d) {
  if (d.train.empty()) return fail("the dataset has no training image");
  const cv::Size size = d.train.front().mask.size();
  auto check = [&](const Sample& s) -> Result<void> {
    if (s.mask.empty() || s.mask.type() != CV_8UC1)
      return fail("sample '" + s.name + "' has no 8-bit mask");
    if (s.mask.size() != size)
      return fail("sample '" + s.name + "' is not the size of '" + d.train.front().name + "'");
    for (const cv::Mat& m : s.inputs)
      if (m.size() != size || (m.type() != CV_32FC1 && m.type() != CV_8UC1))
        return fail("sample '" + s.name +
                    "' has an input plane that is neither CV_32FC1 nor CV_8UC1 at mask size");
    return success();
  };
  for (const Sample& s : d.train) {
    HANDEYE_TRY(r, check(s));
  }
  for (const Sample& s : d.validation) {
    HANDEYE_TRY(r, check(s));
  }
  return success();
}

nlohmann::json scoreToObject(const Score& s) {
  return {{"fitness", s.fitness},   {"mcc", s.mcc},           {"iou", s.iou},
          {"precision", s.precision}, {"recall", s.recall},     {"inverted", s.inverted},
          {"threshold", s.threshold}, {"tp", s.confusion.tp},   {"fp", s.confusion.fp},
          {"tn", s.confusion.tn},     {"fn", s.confusion.fn}};
}

Score scoreFromObject(const nlohmann::json& j) {
  Score s;
  s.fitness = j.at("fitness").get<double>();
  s.mcc = j.at("mcc").get<double>();
  s.iou = j.at("iou").get<double>();
  s.precision = j.at("precision").get<double>();
  s.recall = j.at("recall").get<double>();
  s.inverted = j.at("inverted").get<bool>();
  s.threshold = j.at("threshold").get<double>();
  s.confusion.tp = j.at("tp").get<std::int64_t>();
  s.confusion.fp = j.at("fp").get<std::int64_t>();
  s.confusion.tn = j.at("tn").get<std::int64_t>();
  s.confusion.fn = j.at("fn").get<std::int64_t>();
  return s;
}

class EvolutionImpl final : public Evolution {
 public:
  /// `groups`: groupDatasets(params, dataset), one per group.
  EvolutionImpl(EvolveParams params, MutationSpec spec, Dataset dataset, std::vector<Dataset> groups,
                IslandTransport* transport = nullptr)
      : m_params(std::move(params)), m_spec(std::move(spec)), m_data(std::move(dataset)),
        m_groups(std::move(groups)), m_transport(transport) {
    m_islands.resize(static_cast<size_t>(m_params.islands));
    m_best.resize(m_groups.size());
    m_final.resize(m_best.size());
    // The vote trains on what its members trained on together: with folds, every labelled image.
    m_voteTrain = m_data.train;
    if (folds())
      m_voteTrain.insert(m_voteTrain.end(), m_data.validation.begin(), m_data.validation.end());
    const auto [first, last] = m_transport ? islandsOf(m_transport->rank(), m_transport->size(),
                                                       m_params.islands)
                                           : std::pair<int, int>(0, m_params.islands);
    for (size_t i = 0; i < m_islands.size(); ++i) {
      m_islands[i].rng = Rng(m_params.seed, i);
      m_islands[i].local = int(i) >= first && int(i) < last;
      if (!m_islands[i].local) continue;
      const std::vector<Sample>& train = m_groups[groupOf(i)].train;
      if (!searchesSubsets(groupOf(i)))  // otherwise built at each epoch's start
        m_islands[i].evaluator = std::make_unique<Evaluator>(train, islandOptions());
    }
    m_scorers.resize(m_groups.size());
    m_weightScorers.resize(m_groups.size());
    m_foreground.resize(m_groups.size());
    m_weights.resize(m_groups.size());
    for (size_t g = 0; g < m_groups.size(); ++g)
      for (const Sample& s : m_groups[g].train) m_foreground[g].push_back(cv::countNonZero(s.mask));
    // Validation only scores new bests: it keeps no node images (a budget of one byte). The
    // groups share one evaluator when they share the validation images.
    m_validation.resize(m_groups.size());
    for (size_t g = 0; g < m_groups.size(); ++g)
      if (!m_groups[g].validation.empty() && (g == 0 || folds()))
        m_validation[g] = std::make_unique<Evaluator>(m_groups[g].validation, scoringOptions());
  }

  /// Groups train and choose on folds of the labelled images (EvolveParams::groupData).
  bool folds() const { return groupsOnFolds(m_params); }

  /// Evaluator options for scoring single genomes (validation, restored bests): no screening
  /// and no node images kept (a budget of one byte).
  EvaluatorOptions scoringOptions() const {
    EvaluatorOptions o;
    o.screen = false;
    o.memoryLimitBytes = 1;
    o.perImage = m_params.fitness == "per-image";
    return o;
  }

  /// Whether group g's islands search on subsets of its training images (EvolveParams::subset).
  bool searchesSubsets(size_t g) const {
    return m_params.subset > 0 && static_cast<size_t>(m_params.subset) < m_groups[g].train.size();
  }

  /// Options of an island's scorer on all its training images between subset epochs: the
  /// island's threshold rule, no screening, no node images kept.
  EvaluatorOptions fullOptions() const {
    EvaluatorOptions o = scoringOptions();
    o.autoThreshold = m_params.threshold == "auto";
    return o;
  }

  /// `genome` scored on all of group g's training images (not an evaluation), by a scorer of
  /// the pool of those images: islands ending an epoch on several threads take one each, so
  /// there are as many as threads ever used them at once, not one per island.
  Score scoreOnAll(size_t g, const Genome& genome) {
    if (!folds()) g = 0;  // the groups share the training images, and so the scorers
    std::unique_ptr<Evaluator> e;
    {
      const std::lock_guard<std::mutex> lock(m_scorerMutex);
      if (!m_scorers[g].empty()) {
        e = std::move(m_scorers[g].back());
        m_scorers[g].pop_back();
      }
    }
    if (!e) e = std::make_unique<Evaluator>(m_groups[g].train, fullOptions());
    const Score s = e->setParent(genome);  // from scratch: the same whichever scorer
    const std::lock_guard<std::mutex> lock(m_scorerMutex);
    m_scorers[g].push_back(std::move(e));
    return s;
  }

  /// Island i's parent scored on all of its training images (its own evaluator's when it
  /// searches on all of them).
  Score scoreParent(Island& is, size_t i) {
    return searchesSubsets(groupOf(i)) ? scoreOnAll(groupOf(i), is.parent)
                                       : is.evaluator->setParent(is.parent);
  }

  /// Island i's training images for the epoch that starts at generation m_generation: `subset`
  /// of its group's, drawn without replacement from the seed, the epoch and the island alone
  /// (the same on resume, whatever the threads), redrawn (up to 64 times) while they lack
  /// foreground or background; its evaluator is rebuilt on them and the parent scored there
  /// (not an evaluation).
  void beginSubsetEpoch(Island& is, size_t i) {
    const size_t g = groupOf(i);
    const std::vector<Sample>& all = m_groups[g].train;
    const int n = static_cast<int>(all.size()), k = m_params.subset;
    const std::uint64_t epoch = static_cast<std::uint64_t>(m_generation / m_params.syncInterval);
    Rng rng(m_params.seed, (epoch + 1) * m_islands.size() + i);  // streams 0..islands-1 are the islands'
    std::vector<int> chosen;
    for (int attempt = 0; attempt < 64; ++attempt) {
      chosen = drawSubset(m_weights[g], n, k, rng);
      std::int64_t foreground = 0, pixels = 0;
      for (int j : chosen) {
        foreground += m_foreground[g][size_t(j)];
        pixels += static_cast<std::int64_t>(all[size_t(j)].mask.total());
      }
      if (foreground > 0 && foreground < pixels) break;
    }
    // The node buffers move on to the new evaluator: allocating and freeing the same memory
    // every epoch would fragment the heap (a run on 100 images of 640x480 grew by 230 MB).
    std::vector<cv::Mat> buffers;
    if (is.evaluator) buffers = is.evaluator->releaseBuffers();
    is.evaluator.reset();  // it refers to the samples it was built on
    is.samples.clear();
    for (int j : chosen) is.samples.push_back(all[size_t(j)]);
    is.evaluator = std::make_unique<Evaluator>(is.samples, islandOptions());
    is.evaluator->takeBuffers(std::move(buffers));
    is.adoptPending = false;
    setParentScore(is, is.evaluator->setParent(is.parent));
  }

  /// With subsets drawn by difficulty: group g's images weighted by how badly its shared best
  /// does on each (1.1 - its MCC there, at least 0.1), from a scoring of the best on all of
  /// them (not an evaluation); empty (uniform) before the group has a best.
  void updateWeights(size_t g) {
    m_weights[g].clear();
    if (!searchesSubsets(g) || m_params.subsetDraw != "hard" || !m_best[g].valid) return;
    // One persistent evaluator per training set (its buffers are not allocated again per best).
    const size_t pool = folds() ? g : 0;
    if (!m_weightScorers[pool]) {
      EvaluatorOptions o = scoringOptions();
      o.perImage = false;
      m_weightScorers[pool] = std::make_unique<Evaluator>(m_groups[g].train, o);
    }
    Evaluator& e = *m_weightScorers[pool];
    e.setParent(m_best[g].genome);
    for (const imaging::Confusion& c : e.parentConfusions()) {
      const double mcc = (m_best[g].genome.inverted ? -1.0 : 1.0) * imageScore(c);
      m_weights[g].push_back(1.1 - std::max(0.0, mcc));
    }
  }

  /// The island's parent takes the threshold and polarity `s` was scored with.
  static void setParentScore(Island& is, const Score& s) {
    is.score = s;
    is.parent.inverted = s.inverted;
    is.parent.threshold = s.threshold;
  }

  /// Evaluator options of an island: screening as set, memoryLimit shared by the islands.
  EvaluatorOptions islandOptions() const {
    EvaluatorOptions o;
    o.perImage = m_params.fitness == "per-image";
    o.screen = m_params.screening == "exact";  // with the gene or the automatic threshold
    o.autoThreshold = m_params.threshold == "auto";
    o.memoryLimitBytes = m_params.memoryLimit == 0
                             ? 0
                             : std::max<std::size_t>(1, m_params.memoryLimit / m_islands.size());
    return o;
  }

  /// Random initial parents (their scoring is not counted as evaluations).
  void initialise() {
    for (Island& is : m_islands) {
      if (!is.local) continue;  // its state arrives with the first exchange
      is.parent = randomGenome(m_spec, is.rng);
      setParentScore(is, scoreParent(is, static_cast<size_t>(&is - m_islands.data())));
    }
    m_distinctParents = distinctParents();
  }

  Result<void> restore(const nlohmann::json& j) {
    try {
      m_generation = j.at("generation").get<std::int64_t>();
      m_evaluations = j.at("evaluations").get<std::int64_t>();
      m_skipped = j.at("skipped").get<std::int64_t>();
      m_secondsBefore = j.at("seconds").get<double>();
      const auto& islands = j.at("islands");
      if (!islands.is_array() || islands.size() != m_islands.size())
        return fail("checkpoint has " + std::to_string(islands.size()) + " islands but its params say " +
                    std::to_string(m_islands.size()));
      for (size_t i = 0; i < m_islands.size(); ++i) {
        Island& is = m_islands[i];
        const std::string what = "checkpoint island " + std::to_string(i);
        HANDEYE_TRY(g, detail::genomeFromObject(islands[i].at("parent"), what));
        if (static_cast<int>(g->nodes.size()) != m_params.nodes)
          return fail(what + " has " + std::to_string(g->nodes.size()) + " nodes, not " +
                      std::to_string(m_params.nodes));
        if (!is.rng.setState(islands[i].at("rng").get<std::string>()))
          return fail(what + " has a malformed random state");
        is.parent = g.value();
        const double stored = islands[i].at("fitness").get<double>();
        if (!is.local) {  // another process's island: its owner checks it, its state follows
          is.score.fitness = stored;
          continue;
        }
        // Rebuilding the parent cache is not an evaluation.
        setParentScore(is, scoreParent(is, i));
        if (stored != is.score.fitness)
          return fail(what + "'s parent scores " + std::to_string(is.score.fitness) +
                      " on this dataset but " + std::to_string(stored) +
                      " in the checkpoint; resume needs the run's own dataset");
      }
      // One group: "best" and "final" (as before ensembles); several: "groups", one each.
      if (m_best.size() == 1) {
        HANDEYE_TRY(b, restoreShared(j.at("best"), "checkpoint best", 0));
        m_best[0] = *b;
        m_final[0] = m_best[0];
        if (j.contains("final") && !j.at("final").is_null()) {
          HANDEYE_TRY(f, restoreShared(j.at("final"), "checkpoint final", 0));
          m_final[0] = *f;
        }
      } else {
        const auto& groups = j.at("groups");
        if (!groups.is_array() || groups.size() != m_best.size())
          return fail("checkpoint has " + std::to_string(groups.size()) + " groups but its params say " +
                      std::to_string(m_best.size()));
        for (size_t g = 0; g < m_best.size(); ++g) {
          const std::string what = "checkpoint group " + std::to_string(g);
          HANDEYE_TRY(b, restoreShared(groups[g].at("best"), what + " best", g));
          HANDEYE_TRY(f, restoreShared(groups[g].at("final"), what + " final", g));
          m_best[g] = *b;
          m_final[g] = *f;
        }
      }
      for (size_t g = 0; g < m_best.size(); ++g) updateWeights(g);
      m_distinctParents = distinctParents();
    } catch (const nlohmann::json::exception& e) {
      return fail("checkpoint is malformed (" + std::string(e.what()) + ")");
    }
    return success();
  }

  /// Group g's best or final filter from a checkpoint ({"genome", "island"} or null), scored
  /// again on the group's dataset (rebuilding is not an evaluation).
  Result<SharedBest> restoreShared(const nlohmann::json& o, const std::string& what, size_t group) {
    SharedBest b;
    if (o.is_null()) return b;
    HANDEYE_TRY(g, detail::genomeFromObject(o.at("genome"), what));
    b.valid = true;
    b.island = o.at("island").get<int>();
    b.genome = g.value();
    Evaluator e(m_groups[group].train, scoringOptions());
    b.train = e.setParent(b.genome);
    b.genome.inverted = b.train.inverted;
    b.validation = scoreValidation(b.genome, group);
    return b;
  }

  const EvolveParams& params() const override { return m_params; }

  Result<Summary> run(const std::function<bool(const Epoch&)>& onEpoch,
                      const std::atomic<bool>* cancel) override {
    const SingleThreadedOpenCv cvThreadsOff;
    const Clock::time_point start = Clock::now();
    auto seconds = [&] {
      return m_secondsBefore + std::chrono::duration<double>(Clock::now() - start).count();
    };
    Summary summary;
    for (;;) {
      std::vector<NewBest> bests;
      Result<void> r = runEpoch();
      if (!r.ok()) {
        m_secondsBefore = seconds();
        return r.error();
      }
      const double now = seconds();
      synchronise(bests, now);
      Epoch epoch;
      epoch.generation = m_generation;
      epoch.evaluations = m_evaluations;
      epoch.skipped = m_skipped;
      epoch.distinctParents = m_distinctParents;
      epoch.seconds = now;
      for (Island& is : m_islands) {
        epoch.stats.insert(epoch.stats.end(), is.rows.begin(), is.rows.end());
        is.rows.clear();
      }
      epoch.bests = std::move(bests);
      // With a transport only rank 0 stores: the other processes skip the checkpoint.
      const bool root = !m_transport || m_transport->rank() == 0;
      if (root) epoch.checkpointJson = checkpoint(now);
      bool keepGoing = true;
      if (onEpoch && root) keepGoing = onEpoch(epoch);
      std::string reason;
      Result<bool> target = targetReached();
      if (!target.ok()) return target.error();
      if (!keepGoing || (cancel != nullptr && cancel->load()))
        reason = "cancelled";
      else if (*target)
        reason = "target fitness";
      else if (m_params.maxEvaluations > 0 && m_evaluations >= m_params.maxEvaluations)
        reason = "max evaluations";
      else if (m_params.maxSeconds > 0 && seconds() >= m_params.maxSeconds)
        reason = "max seconds";
      if (m_transport) {  // rank 0's rule for every process (time and cancel are its own)
        Result<std::string> d = m_transport->decide(reason, m_generation);
        if (!d.ok()) {
          m_secondsBefore = seconds();
          return d.error();
        }
        reason = d.value();
      }
      if (!reason.empty()) {
        summary.stopReason = reason;
        break;
      }
    }
    m_secondsBefore = seconds();
    summary.evaluations = m_evaluations;
    summary.skipped = m_skipped;
    summary.distinctParents = m_distinctParents;
    summary.generations = m_generation;
    summary.seconds = m_secondsBefore;
    // The final filter (EvolveParams::selection); the target-fitness rule above uses the best
    // (one group) or the vote. Several groups: their vote, stored as the run's last row.
    if (m_best.size() == 1) {
      const SharedBest& final = finalOf(0);
      summary.best = final.genome;
      summary.train = final.train;
      summary.validation = final.validation;
    } else if (!members().empty()) {
      HANDEYE_TRY(v, vote());
      NewBest nb = *v;
      nb.generation = m_generation;
      nb.evaluations = m_evaluations;
      nb.seconds = m_secondsBefore;
      try {
        nb.validation = folds() ? outOfFold() : scoreValidation(nb.genome, 0);
      } catch (const cv::Exception& e) {
        return fail(std::string("the ensemble's vote cannot be evaluated: ") + e.what());
      }
      summary.best = nb.genome;
      summary.train = nb.train;
      summary.validation = nb.validation;
      summary.finalRows.push_back(std::move(nb));
    }
    if (m_params.objects == "shape" && !folds() && !summary.best.nodes.empty())
      if (auto o = addObjects(summary); !o) return o.error();
    summary.peakMemoryBytes = peakMemoryBytes();
    return summary;
  }

 private:
  /// One generation of island `is` (1 + offspring ES); `generation` is the run's count after it.
  void generation(Island& is, std::int64_t gen) {
    const int lambda = m_params.offspring;
    double sum = is.score.fitness;
    int skipped = 0, screened = 0;
    int chosen = -1;
    double chosenFitness = std::numeric_limits<double>::infinity();
    Genome chosenGenome;
    for (int k = 0; k < lambda; ++k) {
      Genome child = mutate(is.parent, m_spec, is.rng);
      bool wasSkipped = false, wasScreened = false;
      const Score s = is.evaluator->evaluate(child, &wasSkipped, &wasScreened);
      child.threshold = s.threshold;
      skipped += wasSkipped ? 1 : 0;
      screened += wasScreened ? 1 : 0;
      // A screened offspring's fitness is only a bound: the mean is over full fitnesses.
      if (!wasScreened) sum += s.fitness;
      // Best offspring; ties go to the later one (neutral drift).
      if (s.fitness <= chosenFitness) {
        chosen = k;
        chosenFitness = s.fitness;
        chosenGenome = std::move(child);
        is.evaluator->keepLast();
      }
    }
    if (chosen >= 0 && chosenFitness <= is.score.fitness) {
      is.evaluator->acceptKept();
      is.score = is.evaluator->parentScore();
      is.parent = std::move(chosenGenome);
      is.parent.inverted = is.score.inverted;
      is.parent.threshold = is.score.threshold;
    }
    is.skipped += skipped;
    IslandStat row;
    row.island = static_cast<int>(&is - m_islands.data());
    row.generation = gen;
    // This generation's computed offspring for now; runEpoch() makes it the run's count.
    row.evaluations = lambda - skipped;
    row.bestFitness = is.score.fitness;
    row.meanFitness = sum / (lambda + 1 - screened);
    row.skipped = skipped;
    is.rows.push_back(row);
  }

  void runIslandEpoch(Island& is) {
    try {
      const size_t i = static_cast<size_t>(&is - m_islands.data());
      const bool subsets = searchesSubsets(groupOf(i));
      if (subsets) {  // this epoch's images (a migrant included), on this island's thread
        beginSubsetEpoch(is, i);
      } else if (is.adoptPending) {  // the migrant's cache, on this island's thread (see adoptInto)
        is.adoptPending = false;
        adoptNow(is, Genome(is.parent));
      }
      for (int g = 1; g <= m_params.syncInterval; ++g) generation(is, m_generation + g);
      // Synchronisation compares islands on all their training images (not an evaluation).
      if (subsets) setParentScore(is, scoreOnAll(groupOf(i), is.parent));
    } catch (const cv::Exception& e) {
      is.error = std::string("an OpenCV function failed: ") + e.what();
    } catch (const std::exception& e) {
      is.error = e.what();
    }
  }

  Result<void> runEpoch() {
    std::vector<Island*> local;
    for (Island& is : m_islands)
      if (is.local) local.push_back(&is);
    const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
    const int threads = std::min<int>(m_params.threads > 0 ? m_params.threads : static_cast<int>(hw),
                                      static_cast<int>(local.size()));
    if (threads <= 1) {
      for (Island* is : local) runIslandEpoch(*is);
    } else {
      std::atomic<size_t> next{0};
      std::vector<std::thread> pool;
      for (int t = 0; t < threads; ++t)
        // No cv::setNumThreads here: with Debian's TBB backend it re-creates the process-wide
        // task arena, and doing so while another worker runs an OpenCV kernel crashes. run()
        // sets it once, before the workers start.
        pool.emplace_back([&] {
          for (size_t i = next++; i < local.size(); i = next++) runIslandEpoch(*local[i]);
        });
      for (std::thread& t : pool) t.join();
    }
    if (m_transport) {
      HANDEYE_TRY(r, exchangeIslands());
    }
    for (size_t i = 0; i < m_islands.size(); ++i)
      if (!m_islands[i].error.empty()) return fail("island " + std::to_string(i) + ": " + m_islands[i].error);
    m_generation += m_params.syncInterval;
    // Evaluations are computed offspring only: the run's count after each generation, summed
    // over the islands in island order (independent of the threads).
    for (size_t g = 0; g < static_cast<size_t>(m_params.syncInterval); ++g)
      for (Island& is : m_islands) {
        m_evaluations += is.rows[g].evaluations;
        is.rows[g].evaluations = m_evaluations;
      }
    for (Island& is : m_islands) {
      m_skipped += is.skipped;
      is.skipped = 0;
    }
    return success();
  }

  /// This process's islands after an epoch: what another process needs to synchronise (and
  /// rank 0 to checkpoint) exactly as if it had evolved them; the checkpoint's JSON forms.
  std::string localState() const {
    nlohmann::json all = nlohmann::json::array();
    for (size_t i = 0; i < m_islands.size(); ++i) {
      const Island& is = m_islands[i];
      if (!is.local) continue;
      nlohmann::json rows = nlohmann::json::array();
      for (const IslandStat& r : is.rows)
        rows.push_back({r.generation, r.evaluations, r.bestFitness, r.meanFitness, r.skipped});
      all.push_back({{"island", i},
                     {"parent", detail::genomeToObject(is.parent)},
                     {"score", scoreToObject(is.score)},
                     {"rng", is.rng.state()},
                     {"skipped", is.skipped},
                     {"rows", rows},
                     {"error", is.error}});
    }
    return all.dump();
  }

  /// Hands this process's islands to the others and takes theirs (IslandTransport).
  Result<void> exchangeIslands() {
    HANDEYE_TRY(parts, m_transport->exchange(localState(), m_generation + m_params.syncInterval));
    std::vector<bool> seen(m_islands.size(), false);
    for (size_t rank = 0; rank < parts->size(); ++rank) {
      if (static_cast<int>(rank) == m_transport->rank()) {
        for (size_t i = 0; i < m_islands.size(); ++i) seen[i] = seen[i] || m_islands[i].local;
        continue;
      }
      const std::string what = "the islands of rank " + std::to_string(rank);
      const nlohmann::json j = nlohmann::json::parse((*parts)[rank], nullptr, false);
      if (j.is_discarded() || !j.is_array()) return fail(what + " do not parse");
      try {
        for (const auto& o : j) {
          const size_t i = o.at("island").get<size_t>();
          if (i >= m_islands.size() || m_islands[i].local || seen[i])
            return fail(what + " include island " + std::to_string(i) + ", not theirs");
          seen[i] = true;
          Island& is = m_islands[i];
          HANDEYE_TRY(g, detail::genomeFromObject(o.at("parent"), what));
          is.parent = g.value();
          is.score = scoreFromObject(o.at("score"));
          if (!is.rng.setState(o.at("rng").get<std::string>()))
            return fail(what + " carry a malformed random state");
          is.skipped = o.at("skipped").get<std::int64_t>();
          is.error = o.at("error").get<std::string>();
          is.rows.clear();
          for (const auto& r : o.at("rows")) {
            IslandStat row;
            row.island = static_cast<int>(i);
            row.generation = r.at(0).get<std::int64_t>();
            row.evaluations = r.at(1).get<std::int64_t>();
            row.bestFitness = r.at(2).get<double>();
            row.meanFitness = r.at(3).get<double>();
            row.skipped = r.at(4).get<int>();
            is.rows.push_back(row);
          }
          if (is.error.empty() && is.rows.size() != static_cast<size_t>(m_params.syncInterval))
            return fail(what + " carry " + std::to_string(is.rows.size()) + " generations, not " +
                        std::to_string(m_params.syncInterval));
        }
      } catch (const nlohmann::json::exception& e) {
        return fail(what + " are malformed (" + std::string(e.what()) + ")");
      }
    }
    for (size_t i = 0; i < m_islands.size(); ++i)
      if (!seen[i]) return fail("no process sent island " + std::to_string(i));
    return success();
  }

  /// EvolveParams::objects: learns the final filter's object filter on the images it trained on;
  /// when it raises the training MCC, the final filter with it becomes the run's final row (the
  /// vote's row, or a new one), scored on its filtered masks.
  Result<void> addObjects(Summary& summary) const {
    try {
      const ObjectFit fit = learnObjects(summary.best, m_voteTrain, m_params.objectMargin, m_params.objectGrowth);
      if (!fit.bounds.active()) return success();
      NewBest nb;
      if (!summary.finalRows.empty()) {
        nb = summary.finalRows.back();
      } else {
        nb.island = kEnsembleIsland;
        nb.generation = m_generation;
        nb.evaluations = m_evaluations;
        nb.seconds = m_secondsBefore;
      }
      nb.genome = summary.best;
      nb.genome.objects = fit.bounds;
      nb.train = maskScore(nb.genome, fit.after);  // the learner counted the filtered masks exactly
      nb.validation = m_data.validation.empty() ? Score{} : scoreMasks(nb.genome, m_data.validation);
      summary.best = nb.genome;
      summary.train = nb.train;
      summary.validation = nb.validation;
      if (summary.finalRows.empty())
        summary.finalRows.push_back(std::move(nb));
      else
        summary.finalRows.back() = std::move(nb);
    } catch (const cv::Exception& e) {
      return fail(std::string("the final filter's object filter cannot be learnt: ") + e.what());
    }
    return success();
  }

  bool byValidation() const { return m_params.selection == "validation"; }
  /// Group g's final filter (EvolveParams::selection).
  const SharedBest& finalOf(size_t g) const {
    return byValidation() && m_final[g].valid ? m_final[g] : m_best[g];
  }

  /// A genome's score on group `group`'s validation images (none: a default Score).
  Score scoreValidation(const Genome& g, size_t group) {
    const auto& e = m_validation[folds() ? group : 0];
    if (!e) return Score{};
    return e->setParent(g);
  }

  /// With folds, the vote's validation: every group's final filter on its own fold, the pixels
  /// pooled, so that no image is scored by a member that trained on it.
  Score outOfFold() const {
    imaging::Confusion c;
    for (size_t g = 0; g < m_best.size(); ++g)
      if (finalOf(g).valid) c += finalOf(g).validation.confusion;
    return scoreConfusion(c);
  }

  /// The group of island i (EvolveParams::ensemble) and a group's islands [first, last).
  size_t groupOf(size_t i) const {
    for (size_t g = 0; g + 1 < m_best.size(); ++g)
      if (static_cast<int>(i) < groupIslands(g).second) return g;
    return m_best.size() - 1;
  }
  std::pair<int, int> groupIslands(size_t g) const {
    return islandsOf(static_cast<int>(g), static_cast<int>(m_best.size()), m_params.islands);
  }
  /// The groups' final filters (EvolveParams::selection), one per group that has a best.
  std::vector<Genome> members() const {
    std::vector<Genome> out;
    for (size_t g = 0; g < m_best.size(); ++g)
      if (finalOf(g).valid) out.push_back(finalOf(g).genome);
    return out;
  }

  /// The vote of the groups' final filters, scored on the images they trained on (with folds,
  /// every labelled image; not validation); scored again only when a group's final filter
  /// changed since the last call.
  Result<NewBest> vote() {
    const std::vector<Genome> now = members();
    if (now == m_votedMembers) return m_vote;
    HANDEYE_TRY(v, voteGenome(now));
    NewBest nb;
    nb.island = kEnsembleIsland;
    try {
      Evaluator e(m_voteTrain, scoringOptions());
      nb.train = e.setParent(*v);
    } catch (const cv::Exception& e) {
      return fail(std::string("the ensemble's vote cannot be evaluated: ") + e.what());
    }
    v->inverted = nb.train.inverted;
    nb.genome = *v;
    m_vote = nb;
    m_votedMembers = now;
    return nb;
  }

  /// The target-fitness stop rule: one group's best, or with several groups their vote (the
  /// run's final filter), scored again only when a group's final filter changed.
  Result<bool> targetReached() {
    if (m_best.size() == 1) return m_best[0].valid && m_best[0].train.fitness <= m_params.targetFitness;
    if (m_params.targetFitness < 0) return false;  // fitness is never negative: no vote needed
    if (members().empty()) return false;
    HANDEYE_TRY(v, vote());
    return v->train.fitness <= m_params.targetFitness;
  }

  /// In island order: an island strictly better than its group's shared best becomes it (a new
  /// best, validated now); then the migration of the run's island model (see evolution.h),
  /// within each group.
  void synchronise(std::vector<NewBest>& bests, double now) {
    std::vector<bool> changed(m_best.size(), false);
    for (size_t i = 0; i < m_islands.size(); ++i) {
      Island& is = m_islands[i];
      SharedBest& best = m_best[groupOf(i)];
      SharedBest& final = m_final[groupOf(i)];
      if (!best.valid || is.score.fitness < best.train.fitness) {
        best.valid = true;
        best.island = static_cast<int>(i);
        best.genome = is.parent;
        best.train = is.score;
        best.validation = scoreValidation(is.parent, groupOf(i));
        changed[groupOf(i)] = true;
        NewBest nb;
        nb.generation = m_generation;
        nb.evaluations = m_evaluations;
        nb.island = static_cast<int>(i);
        nb.seconds = now;
        nb.genome = best.genome;
        nb.train = best.train;
        nb.validation = best.validation;
        bests.push_back(std::move(nb));
        // The same rule as finalBestIndex(): the highest validation MCC, ties to the later.
        if (!final.valid || best.validation.mcc >= final.validation.mcc) final = best;
      }
    }
    for (size_t g = 0; g < m_best.size(); ++g)
      if (changed[g]) updateWeights(g);
    const double margin = m_params.migrationMargin;
    auto worse = [&](const Island& is, double fitness) { return is.score.fitness > fitness + margin; };
    for (size_t g = 0; g < m_best.size(); ++g) {
      const auto [first, last] = groupIslands(g);
      const SharedBest& best = m_best[g];
      if (m_params.migration == "best-to-all") {
        for (int i = first; i < last; ++i)
          if (worse(m_islands[size_t(i)], best.train.fitness)) adoptInto(m_islands[size_t(i)], best.genome, best.train);
      } else if (m_params.migration == "best-to-worst") {
        int worst = first;
        for (int i = first + 1; i < last; ++i)
          if (m_islands[size_t(i)].score.fitness > m_islands[size_t(worst)].score.fitness) worst = i;
        if (worse(m_islands[size_t(worst)], best.train.fitness))
          adoptInto(m_islands[size_t(worst)], best.genome, best.train);
      } else {  // ring, from the parents as they were before anyone migrated
        const int n = last - first;
        std::vector<Genome> parents;
        std::vector<Score> scores;
        for (int i = first; i < last; ++i) {
          parents.push_back(m_islands[size_t(i)].parent);
          scores.push_back(m_islands[size_t(i)].score);
        }
        for (int k = 0; k < n; ++k) {
          const int donor = (k + n - 1) % n;
          if (donor != k && worse(m_islands[size_t(first + k)], scores[size_t(donor)].fitness))
            adoptInto(m_islands[size_t(first + k)], parents[size_t(donor)], scores[size_t(donor)]);
        }
      }
    }
    m_distinctParents = distinctParents();
  }

  /// Adopting rebuilds the island's parent cache; not an evaluation. The island takes `known`,
  /// the score `g` has on the training set, now; the cache is rebuilt when its next epoch
  /// starts, on its own thread, so that the sequential synchronisation stays short (another
  /// process's island: by its owner).
  void adoptInto(Island& is, const Genome& g, const Score& known) {
    is.score = known;
    is.adoptPending = is.local;
    is.parent = g;
    is.parent.inverted = is.score.inverted;
    is.parent.threshold = is.score.threshold;
  }

  void adoptNow(Island& is, const Genome& g) {
    is.score = is.evaluator->adopt(g);
    is.parent = g;
    is.parent.inverted = is.score.inverted;
    is.parent.threshold = is.score.threshold;
  }

  int distinctParents() const {
    int distinct = 0;
    for (size_t i = 0; i < m_islands.size(); ++i) {
      bool seen = false;
      for (size_t j = 0; j < i && !seen; ++j) seen = m_islands[j].parent == m_islands[i].parent;
      distinct += seen ? 0 : 1;
    }
    return distinct;
  }

  std::string checkpoint(double now) const {
    nlohmann::json islands = nlohmann::json::array();
    for (const Island& is : m_islands)
      islands.push_back({{"parent", detail::genomeToObject(is.parent)},
                         {"fitness", is.score.fitness},
                         {"rng", is.rng.state()}});
    auto shared = [](const SharedBest& b) {
      return b.valid ? nlohmann::json{{"genome", detail::genomeToObject(b.genome)},
                                      {"island", b.island},
                                      {"fitness", b.train.fitness}}
                     : nlohmann::json(nullptr);
    };
    const cv::Size size = m_data.train.front().mask.size();
    nlohmann::json j = {{"format", "handeye-cgp-checkpoint"},
                        {"engine", kEngineVersion},
                        {"params", detail::paramsToObject(m_params)},
                        {"dataset",
                         {{"train", m_data.train.size()},
                          {"validation", m_data.validation.size()},
                          {"width", size.width},
                          {"height", size.height}}},
                        {"generation", m_generation},
                        {"evaluations", m_evaluations},
                        {"skipped", m_skipped},
                        {"seconds", now},
                        {"islands", islands}};
    if (m_best.size() == 1) {
      j["best"] = shared(m_best[0]);
      j["final"] = shared(m_final[0]);
    } else {
      nlohmann::json groups = nlohmann::json::array();
      for (size_t g = 0; g < m_best.size(); ++g)
        groups.push_back({{"best", shared(m_best[g])}, {"final", shared(m_final[g])}});
      j["groups"] = groups;
    }
    return j.dump();
  }

  EvolveParams m_params;
  MutationSpec m_spec;
  Dataset m_data;
  std::vector<Dataset> m_groups;      ///< per group: what it trains and validates on
  std::vector<Sample> m_voteTrain;    ///< what the vote is trained on: the groups' training images
  std::vector<std::vector<std::int64_t>> m_foreground;  ///< [group][training image] foreground pixels
  std::vector<std::vector<double>> m_weights;  ///< [group][training image] see updateWeights()
  std::vector<std::vector<std::unique_ptr<Evaluator>>> m_scorers;  ///< [group] see scoreOnAll()
  std::mutex m_scorerMutex;
  std::vector<std::unique_ptr<Evaluator>> m_weightScorers;  ///< [group, or 0 when shared] see updateWeights()
  IslandTransport* m_transport = nullptr;
  std::vector<Island> m_islands;
  std::vector<std::unique_ptr<Evaluator>> m_validation;  ///< per group with folds, else [0] for all
  std::vector<SharedBest> m_best;   ///< per group (EvolveParams::ensemble)
  std::vector<SharedBest> m_final;  ///< per group: the validation-selected new best (kept whatever the selection)
  std::int64_t m_generation = 0;
  std::int64_t m_evaluations = 0;
  std::int64_t m_skipped = 0;
  int m_distinctParents = 0;
  std::vector<Genome> m_votedMembers;  ///< the members of the last vote() scored
  NewBest m_vote;                      ///< that vote, with its training score
  double m_secondsBefore = 0.0;
};

}  // namespace

std::size_t finalBestIndex(const std::vector<double>& validationMccs, bool byValidation) {
  if (validationMccs.empty()) return 0;
  if (!byValidation) return validationMccs.size() - 1;
  std::size_t chosen = 0;
  for (std::size_t k = 1; k < validationMccs.size(); ++k)
    if (validationMccs[k] >= validationMccs[chosen]) chosen = k;
  return chosen;
}

int groupCount(const EvolveParams& p) { return std::max(1, std::min(p.ensemble, p.islands)); }

bool groupsOnFolds(const EvolveParams& p) { return p.groupData == "folds" && groupCount(p) > 1; }

Result<std::vector<Dataset>> groupDatasets(const EvolveParams& params, const Dataset& all) {
  const int groups = groupCount(params);
  if (!groupsOnFolds(params)) return std::vector<Dataset>(static_cast<size_t>(groups), all);
  std::vector<const Sample*> labelled;
  for (const Sample& s : all.train) labelled.push_back(&s);
  for (const Sample& s : all.validation) labelled.push_back(&s);
  const int n = static_cast<int>(labelled.size());
  if (n < groups)
    return fail("--group-data folds needs a fold per group: " + std::to_string(groups) +
                " groups but " + std::to_string(n) + " labelled images (label more, lower --ensemble, "
                "or use --group-data shared)");
  std::vector<Dataset> out(static_cast<size_t>(groups));
  for (int g = 0; g < groups; ++g) {
    const auto [first, last] = islandsOf(g, groups, n);
    std::int64_t foreground = 0, pixels = 0;
    for (int k = 0; k < n; ++k) {
      const bool held = k >= first && k < last;
      (held ? out[size_t(g)].validation : out[size_t(g)].train).push_back(*labelled[size_t(k)]);
      if (!held) {
        foreground += cv::countNonZero(labelled[size_t(k)]->mask);
        pixels += static_cast<std::int64_t>(labelled[size_t(k)]->mask.total());
      }
    }
    if (foreground == 0 || foreground == pixels)
      return fail("--group-data folds: group " + std::to_string(g) + " would train on images " +
                  (foreground == 0 ? "with no foreground" : "with no background") + " (its fold holds '" +
                  labelled[size_t(first)]->name +
                  (last - first > 1 ? "' to '" + labelled[size_t(last - 1)]->name : std::string()) +
                  "'); label more images or use --group-data shared");
  }
  return out;
}

std::size_t finalRowIndex(const std::vector<double>& validationMccs, const std::vector<int>& islands,
                          bool byValidation) {
  // A final row holds for the new bests before it: it is the last row of a run that ended or was
  // paused. New bests after it (a run resumed since, then killed): the new-best rule over them all.
  if (!islands.empty() && islands.back() == kEnsembleIsland) return islands.size() - 1;
  std::vector<double> mccs;
  std::vector<std::size_t> rows;
  for (std::size_t k = 0; k < validationMccs.size(); ++k)
    if (k >= islands.size() || islands[k] != kEnsembleIsland) {
      mccs.push_back(validationMccs[k]);
      rows.push_back(k);
    }
  return rows.empty() ? 0 : rows[finalBestIndex(mccs, byValidation)];
}

std::size_t finalRowIndexOfRun(const std::vector<double>& validationMccs, const std::vector<int>& islands,
                               const std::string& settingsJson) {
  auto params = paramsFromJson(settingsJson);
  return finalRowIndex(validationMccs, islands, params.ok() && params->selection == "validation");
}

std::vector<int> drawSubset(const std::vector<double>& weights, int n, int k, Rng& rng) {
  if (!weights.empty()) n = static_cast<int>(weights.size());
  k = std::clamp(k, 0, n);
  std::vector<int> order(static_cast<size_t>(n));
  for (int j = 0; j < n; ++j) order[size_t(j)] = j;
  for (int j = 0; j < k; ++j) {
    int pick = j;
    if (weights.empty()) {
      pick = rng.uniformInt(j, n - 1);
    } else {
      double sum = 0;
      for (int q = j; q < n; ++q) sum += weights[size_t(order[size_t(q)])];
      double r = rng.uniform01() * sum;
      for (; pick + 1 < n; ++pick) {
        r -= weights[size_t(order[size_t(pick)])];
        if (r < 0) break;
      }
    }
    std::swap(order[size_t(j)], order[size_t(pick)]);
  }
  order.resize(size_t(k));
  std::sort(order.begin(), order.end());
  return order;
}

std::pair<int, int> islandsOf(int rank, int size, int islands) {
  if (size <= 0 || rank < 0 || rank >= size) return {0, 0};
  const int base = islands / size, extra = islands % size;
  const int first = rank * base + std::min(rank, extra);
  return {first, first + base + (rank < extra ? 1 : 0)};
}

namespace {
Result<void> checkTransport(const IslandTransport* t, const EvolveParams& p) {
  if (t == nullptr) return success();
  if (t->size() < 1 || t->rank() < 0 || t->rank() >= t->size())
    return fail("transport rank " + std::to_string(t->rank()) + " of " + std::to_string(t->size()) +
                " is not a process of the run");
  if (t->size() > p.islands)
    return fail(std::to_string(t->size()) + " processes but only " + std::to_string(p.islands) +
                " islands; start at most " + std::to_string(p.islands) +
                " ranks or raise --islands");
  return success();
}
}  // namespace

Result<std::unique_ptr<Evolution>> Evolution::create(const EvolveParams& params, Dataset dataset,
                                                     IslandTransport* transport) {
  HANDEYE_TRY(p, checkParams(params));
  HANDEYE_TRY(t, checkTransport(transport, params));
  HANDEYE_TRY(d, checkDataset(dataset));
  HANDEYE_TRY(spec, mutationSpec(params));
  HANDEYE_TRY(groups, groupDatasets(params, dataset));
  try {
    auto e = std::make_unique<EvolutionImpl>(params, spec.value(), std::move(dataset),
                                             std::move(groups.value()), transport);
    e->initialise();
    return std::unique_ptr<Evolution>(std::move(e));
  } catch (const cv::Exception& e) {
    return fail(std::string("the initial population cannot be evaluated: ") + e.what());
  }
}

Result<std::unique_ptr<Evolution>> Evolution::resume(const std::string& checkpointJson,
                                                     Dataset dataset, IslandTransport* transport) {
  const nlohmann::json j = nlohmann::json::parse(checkpointJson, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return fail("checkpoint JSON does not parse");
  if (j.value("format", std::string()) != "handeye-cgp-checkpoint")
    return fail("checkpoint JSON is not a handeye-cgp-checkpoint");
  if (j.value("engine", std::string()) != kEngineVersion)
    return fail("checkpoint was written by engine version '" + j.value("engine", std::string()) +
                "', this is version '" + kEngineVersion + "'");
  if (!j.contains("params")) return fail("checkpoint has no params");
  HANDEYE_TRY(params, detail::paramsFromObject(j.at("params")));
  HANDEYE_TRY(p, checkParams(params.value()));
  HANDEYE_TRY(t, checkTransport(transport, params.value()));
  HANDEYE_TRY(d, checkDataset(dataset));
  HANDEYE_TRY(spec, mutationSpec(params.value()));
  HANDEYE_TRY(groups, groupDatasets(params.value(), dataset));
  try {
    const auto& ds = j.at("dataset");
    const cv::Size size = dataset.train.front().mask.size();
    if (ds.at("train").get<size_t>() != dataset.train.size() || ds.at("width").get<int>() != size.width ||
        ds.at("height").get<int>() != size.height)
      return fail("checkpoint was taken on " + std::to_string(ds.at("train").get<size_t>()) +
                  " training images of " + std::to_string(ds.at("width").get<int>()) + "x" +
                  std::to_string(ds.at("height").get<int>()) + ", not on this dataset");
    auto e = std::make_unique<EvolutionImpl>(params.value(), spec.value(), std::move(dataset),
                                             std::move(groups.value()), transport);
    HANDEYE_TRY(r, e->restore(j));
    return std::unique_ptr<Evolution>(std::move(e));
  } catch (const nlohmann::json::exception& e) {
    return fail("checkpoint is malformed (" + std::string(e.what()) + ")");
  } catch (const cv::Exception& e) {
    return fail(std::string("the checkpoint's genomes cannot be evaluated: ") + e.what());
  }
}

}  // namespace handeye::cgp
