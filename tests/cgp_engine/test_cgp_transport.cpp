// The island model spread over processes (IslandTransport, issue #12) without MPI: every
// "process" is a thread with its own Evolution, exchanging through an in-memory all-gather. Over
// 1 to 4 processes the run must give the single-process run's statistics, new bests,
// checkpoints and final genome, for every migration and when resumed on another process count.
#include <handeye/cgp/evolution.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include <condition_variable>
#include <mutex>
#include <thread>

using namespace handeye;
using namespace handeye::cgp;

namespace {

LabelledImage scene(int seed, bool validation) {
  cv::RNG rng(static_cast<std::uint64_t>(seed) * 7919u + 13u);
  const cv::Size size(32, 24);
  LabelledImage li;
  li.name = "s";
  li.name.append(std::to_string(seed));  // (not "s" + ...: GCC 12 warns falsely, -Wrestrict)
  li.validation = validation;
  li.image = cv::Mat(size, CV_8UC3);
  rng.fill(li.image, cv::RNG::UNIFORM, cv::Scalar::all(20), cv::Scalar::all(90));
  li.mask = cv::Mat::zeros(size, CV_8UC1);
  const cv::Rect r(rng.uniform(0, 22), rng.uniform(0, 14), 8, 8);
  li.image(r).setTo(cv::Scalar(230, 235, 240));
  li.mask(r).setTo(255);
  // Bright distractors outside the square keep the task from being solved in a few epochs.
  for (int k = 0; k < 3; ++k)
    cv::circle(li.image, {rng.uniform(0, 32), rng.uniform(0, 24)}, rng.uniform(1, 4),
               cv::Scalar(rng.uniform(150, 255), rng.uniform(150, 255), rng.uniform(150, 255)), -1);
  return li;
}

Dataset data() {
  auto d = makeDataset({scene(1, false), scene(2, false), scene(3, true)});
  EXPECT_TRUE(d.ok()) << d.message();
  return d.value();
}

EvolveParams params(const std::string& migration) {
  EvolveParams p;
  p.islands = 4;
  p.syncInterval = 10;  // short epochs: several exchanges within the budget
  p.nodes = 20;
  p.seed = 7;
  p.threads = 1;
  p.maxEvaluations = 600;
  p.targetFitness = -1.0;  // only the budget stops it
  p.migration = migration;
  return p;
}

// An all-gather between threads: every round completes when each of `size` parts arrived.
class Bus {
 public:
  explicit Bus(int size) : m_size(size), m_slots(static_cast<size_t>(size)) {}
  std::vector<std::string> allGather(int rank, const std::string& mine) {
    std::unique_lock<std::mutex> lock(m_mutex);
    const std::uint64_t round = m_round;
    m_slots[static_cast<size_t>(rank)] = mine;
    if (++m_arrived == m_size) {
      m_result = m_slots;
      m_arrived = 0;
      ++m_round;
      m_cv.notify_all();
    } else {
      m_cv.wait(lock, [&] { return m_round != round; });
    }
    return m_result;
  }

 private:
  int m_size;
  std::mutex m_mutex;
  std::condition_variable m_cv;
  std::vector<std::string> m_slots, m_result;
  int m_arrived = 0;
  std::uint64_t m_round = 0;
};

class BusTransport final : public IslandTransport {
 public:
  BusTransport(Bus& bus, int rank, int size) : m_bus(bus), m_rank(rank), m_size(size) {}
  int rank() const override { return m_rank; }
  int size() const override { return m_size; }
  Result<std::vector<std::string>> exchange(const std::string& mine, std::int64_t) override {
    ++exchanges;
    return m_bus.allGather(m_rank, mine);
  }
  Result<std::string> decide(const std::string& decision, std::int64_t) override {
    return m_bus.allGather(m_rank, decision).front();
  }
  int exchanges = 0;

 private:
  Bus& m_bus;
  int m_rank, m_size;
};

// What a run stores, without the wall-clock seconds.
struct Log {
  nlohmann::json epochs = nlohmann::json::array();
  std::vector<std::string> checkpoints;  ///< without their seconds
  std::vector<std::string> raw;          ///< as written (to resume from)
  Summary summary;
  std::string error;
};

std::function<bool(const Epoch&)> recorder(Log& log, int stopAfter) {
  return [&log, stopAfter](const Epoch& e) {
    nlohmann::json stats = nlohmann::json::array(), bests = nlohmann::json::array();
    for (const IslandStat& s : e.stats)
      stats.push_back({s.island, s.generation, s.evaluations, s.bestFitness, s.meanFitness, s.skipped});
    for (const NewBest& b : e.bests)
      bests.push_back({b.generation, b.evaluations, b.island, toJson(b.genome), b.train.fitness,
                       b.train.mcc, b.validation.mcc});
    log.epochs.push_back({{"generation", e.generation}, {"evaluations", e.evaluations},
                          {"skipped", e.skipped}, {"distinct", e.distinctParents},
                          {"stats", stats}, {"bests", bests}});
    log.raw.push_back(e.checkpointJson);
    nlohmann::json cp = nlohmann::json::parse(e.checkpointJson);
    cp.erase("seconds");
    log.checkpoints.push_back(cp.dump());
    return stopAfter <= 0 || static_cast<int>(log.epochs.size()) < stopAfter;
  };
}

Log single(const EvolveParams& p, int stopAfter = 0, const std::string& checkpoint = "") {
  Log log;
  auto e = checkpoint.empty() ? Evolution::create(p, data()) : Evolution::resume(checkpoint, data());
  if (!e.ok()) {
    log.error = e.message();
    return log;
  }
  auto s = (*e)->run(recorder(log, stopAfter));
  if (s.ok()) log.summary = *s;
  else log.error = s.message();
  return log;
}

// `size` processes as threads; rank 0's log (the one that stores), and every rank's exchanges.
Log spread(const EvolveParams& p, int size, const std::string& checkpoint = "",
           std::vector<int>* exchanges = nullptr) {
  Bus bus(size);
  std::vector<std::unique_ptr<BusTransport>> transports;
  for (int r = 0; r < size; ++r) transports.push_back(std::make_unique<BusTransport>(bus, r, size));
  std::vector<Log> logs(static_cast<size_t>(size));
  std::vector<std::thread> ranks;
  for (int r = 0; r < size; ++r)
    ranks.emplace_back([&, r] {
      Log& log = logs[static_cast<size_t>(r)];
      auto e = checkpoint.empty() ? Evolution::create(p, data(), transports[size_t(r)].get())
                                  : Evolution::resume(checkpoint, data(), transports[size_t(r)].get());
      if (!e.ok()) {
        log.error = e.message();
        return;
      }
      auto s = (*e)->run(r == 0 ? recorder(log, 0) : std::function<bool(const Epoch&)>());
      if (s.ok()) log.summary = *s;
      else log.error = s.message();
    });
  for (std::thread& t : ranks) t.join();
  if (exchanges)
    for (const auto& t : transports) exchanges->push_back(t->exchanges);
  for (int r = 1; r < size; ++r) {
    EXPECT_EQ(logs[size_t(r)].error, "") << "rank " << r;
    EXPECT_TRUE(logs[size_t(r)].epochs.empty()) << "only rank 0 calls onEpoch";
    // Every rank ends with the same final filter and counts.
    EXPECT_EQ(logs[size_t(r)].summary.best, logs[0].summary.best) << "rank " << r;
    EXPECT_EQ(logs[size_t(r)].summary.evaluations, logs[0].summary.evaluations) << "rank " << r;
  }
  return logs[0];
}

void expectSame(const Log& a, const Log& b, const std::string& what) {
  ASSERT_EQ(a.error, "") << what;
  ASSERT_EQ(b.error, "") << what;
  ASSERT_FALSE(a.epochs.empty()) << what;
  EXPECT_EQ(a.epochs, b.epochs) << what;
  EXPECT_EQ(a.checkpoints, b.checkpoints) << what;
  EXPECT_EQ(a.summary.best, b.summary.best) << what;
  EXPECT_EQ(a.summary.train.fitness, b.summary.train.fitness) << what;
  EXPECT_EQ(a.summary.validation.mcc, b.summary.validation.mcc) << what;
  EXPECT_EQ(a.summary.evaluations, b.summary.evaluations) << what;
  EXPECT_EQ(a.summary.skipped, b.summary.skipped) << what;
  EXPECT_EQ(a.summary.stopReason, b.summary.stopReason) << what;
}

}  // namespace

TEST(IslandTransport, BlocksCoverEveryIslandOnce) {
  for (int islands = 1; islands <= 9; ++islands)
    for (int size = 1; size <= islands; ++size) {
      int next = 0;
      for (int r = 0; r < size; ++r) {
        const auto [first, last] = islandsOf(r, size, islands);
        EXPECT_EQ(first, next) << islands << " islands, " << size << " ranks";
        EXPECT_GE(last - first, islands / size);
        EXPECT_LE(last - first, islands / size + 1);
        next = last;
      }
      EXPECT_EQ(next, islands);
    }
  EXPECT_EQ(islandsOf(2, 3, 8), std::make_pair(6, 8));
}

TEST(IslandTransport, SameRunOverOneToFourProcesses) {
  for (const std::string migration : {"ring", "best-to-all", "best-to-worst"}) {
    const EvolveParams p = params(migration);
    const Log reference = single(p);
    ASSERT_EQ(reference.summary.stopReason, "max evaluations") << reference.error;
    // Several epochs and several new bests, so migration and the exchange both matter.
    EXPECT_GE(reference.epochs.size(), 3u);
    for (int size = 1; size <= 4; ++size) {
      std::vector<int> exchanges;
      const Log spreadLog = spread(p, size, "", &exchanges);
      expectSame(reference, spreadLog, migration + " over " + std::to_string(size) + " processes");
      for (int n : exchanges) EXPECT_EQ(n, static_cast<int>(reference.epochs.size()));
    }
  }
}

TEST(IslandTransport, ResumesOnAnotherNumberOfProcesses) {
  const EvolveParams p = params("ring");
  const Log whole = single(p);
  const Log head = single(p, 2);  // stopped ("cancelled") after two epochs
  ASSERT_EQ(head.epochs.size(), 2u) << head.error;
  // Resume the single process's checkpoint on three processes.
  Log tail = spread(p, 3, head.raw.back());
  ASSERT_EQ(tail.error, "");
  ASSERT_EQ(tail.epochs.size() + 2, whole.epochs.size());
  for (size_t i = 0; i < tail.epochs.size(); ++i) {
    EXPECT_EQ(tail.epochs[i], whole.epochs[i + 2]) << i;
    EXPECT_EQ(tail.checkpoints[i], whole.checkpoints[i + 2]) << i;
  }
  EXPECT_EQ(tail.summary.best, whole.summary.best);
  EXPECT_EQ(tail.summary.evaluations, whole.summary.evaluations);
}

TEST(IslandTransport, MoreProcessesThanIslandsAreRefused) {
  EvolveParams p = params("ring");
  p.islands = 2;
  Bus bus(3);
  BusTransport t(bus, 0, 3);
  EXPECT_EQ(Evolution::create(p, data(), &t).message(),
            "3 processes but only 2 islands; start at most 2 ranks or raise --islands");
}
