// Speed of the learnt localization (paper 002: "light enough for embedded use").
//   BM_TrainPaperAnn: one 13-10-1 network (one axis) on the simulator's table set, 819 rows of
//     which 614 are fitted and 205 held out, online back-propagation for exactly 1800 epochs
//     (the paper's average; early stopping off so every iteration does the same work).
//   BM_PredictAnn / BM_PredictAnn3 / BM_PredictGp: 10,000 rows of raw features through the
//     kept model (Table 1 scaling included); items/s = rows/s, so 1 / items_per_second = time
//     per row.
//   BM_PredictOnnxDnn: the exported ONNX network in OpenCV's dnn module, 10,000 rows a batch.
#include <handeye/localize/ann.h>
#include <handeye/localize/export.h>
#include <handeye/localize/simulator.h>
#include <handeye/localize/symreg.h>

#include <benchmark/benchmark.h>

#include <opencv2/dnn.hpp>

#include <filesystem>

using namespace handeye::localize;

namespace {

const Dataset& table() {
  static const Dataset d = [] {
    Dataset t = Simulator().tableDataset();
    assignSplit(t.rows, 1);
    return t;
  }();
  return d;
}

std::vector<Features> tenThousandRows() {
  std::vector<Features> rows;
  const Dataset& d = table();
  for (int i = 0; i < 10000; ++i) rows.push_back(d.rows[i % d.rows.size()].v);
  return rows;
}

AnnModel trained(const AnnParams& base) {
  AnnParams p = base;
  p.runs = 1;
  p.maxEpochs = 60;
  return trainAnn(table(), rowsOf(table().rows, Split::Train), p)->front().model;
}

void BM_TrainPaperAnn(benchmark::State& state) {
  Dataset one = table();
  one.kind = "table";
  AnnParams p = AnnParams::paper(10);
  p.runs = 1;
  p.maxEpochs = 1800;
  p.patience = 1 << 30;  // run all 1800 epochs
  const auto rows = rowsOf(one.rows, Split::Train);
  for (auto _ : state) {
    // Both table axes are trained by trainAnn; report per network (one axis).
    auto r = trainAnn(one, rows, p);
    benchmark::DoNotOptimize(r.ok());
  }
  state.counters["networks"] = 2;
  state.counters["epochs"] = 1800;
  state.counters["rows"] = double(rows.size());
}
BENCHMARK(BM_TrainPaperAnn)->Unit(benchmark::kSecond)->Iterations(1);

template <class Model>
void predictAll(benchmark::State& state, const Model& m) {
  const auto rows = tenThousandRows();
  double out[3];
  for (auto _ : state) {
    for (const Features& v : rows) {
      m.predict(v, out);
      benchmark::DoNotOptimize(out[0]);
    }
  }
  state.SetItemsProcessed(state.iterations() * std::int64_t(rows.size()));
}

void BM_PredictAnn(benchmark::State& state) { predictAll(state, trained(AnnParams::paper(10))); }
BENCHMARK(BM_PredictAnn)->Unit(benchmark::kMillisecond);

void BM_PredictAnn3(benchmark::State& state) { predictAll(state, trained(AnnParams::ann3())); }
BENCHMARK(BM_PredictAnn3)->Unit(benchmark::kMillisecond);

void BM_PredictGp(benchmark::State& state) {
  GpParams p;
  p.generations = 20;
  auto m = trainGp(table(), rowsOf(table().rows, Split::Train), p);
  predictAll(state, *m);
}
BENCHMARK(BM_PredictGp)->Unit(benchmark::kMillisecond);

void BM_PredictOnnxDnn(benchmark::State& state) {
  const auto file = std::filesystem::temp_directory_path() / "bench_localize_ann.onnx";
  if (!writeOnnx(trained(AnnParams::paper(10)), file).ok()) {
    state.SkipWithError("cannot write the ONNX file");
    return;
  }
  cv::dnn::Net net = cv::dnn::readNetFromONNX(file.string());
  const auto rows = tenThousandRows();
  cv::Mat in(int(rows.size()), 13, CV_32F);
  for (int r = 0; r < in.rows; ++r)
    for (int k = 0; k < 13; ++k) in.at<float>(r, k) = float(rows[r][k]);
  for (auto _ : state) {
    net.setInput(in);
    cv::Mat out = net.forward();
    benchmark::DoNotOptimize(out.data);
  }
  state.SetItemsProcessed(state.iterations() * std::int64_t(rows.size()));
  std::filesystem::remove(file);
}
BENCHMARK(BM_PredictOnnxDnn)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
