#include "loclogic.h"

#include <handeye/localize/export.h>

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

namespace handeye::localization {

namespace {

using nlohmann::json;
using namespace handeye::localize;

json num(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }

json statsJson(const ErrorStats& s) {
  return json{{"rows", s.rows},
              {"mean_2d_cm", num(s.mean2d)},   {"median_2d_cm", num(s.median2d)}, {"std_2d_cm", num(s.std2d)},
              {"mean_x_cm", num(s.meanX)},     {"median_x_cm", num(s.medianX)},   {"std_x_cm", num(s.stdX)},
              {"mean_y_cm", num(s.meanY)},     {"median_y_cm", num(s.medianY)},   {"std_y_cm", num(s.stdY)},
              {"mean_abs_mm", {num(s.meanAbsMm[0]), num(s.meanAbsMm[1]), num(s.meanAbsMm[2])}},
              {"mean_3d_mm", num(s.mean3d)}};
}



Result<void> writeFile(const std::filesystem::path& f, const std::string& text) {
  std::ofstream out(f, std::ios::binary | std::ios::trunc);
  if (!out) return fail("cannot write '" + f.string() + "'");
  out << text;
  out.close();
  if (!out) return fail("cannot write '" + f.string() + "'");
  return success();
}

const std::vector<std::string> kKinds = {"ann", "ann3", "gp"};

}  // namespace

Result<StoredDataset> simulate(project::Project& p, const std::string& kind, std::uint64_t seed,
                               const std::string& name) {
  return simulateDataset(p, kind, seed, name);
}




Result<StoredDataset> importCsv(project::Project& p, const std::filesystem::path& csv,
                                const std::string& name, const std::string& kind,
                                std::uint64_t seed, int w, int h) {
  HANDEYE_TRY(read, readDatasetCsv(csv, kind, w, h));
  Dataset d = std::move(read.value());
  if (!name.empty()) d.name = name;
  json meta{{"csv", csv.string()}, {"kind", d.kind}};
  return storeDataset(p, std::move(d), "csv", meta, seed);
}

Result<Estimator> estimatorOf(const project::LocModelRecord& m, int axes) {
  if (m.kind == "ann" || m.kind == "ann3") {
    auto model = AnnModel::fromJson(m.modelJson);
    if (!model.ok()) return fail("model " + std::to_string(m.id) + ": " + model.message());
    auto shared = std::make_shared<AnnModel>(std::move(*model));
    return Estimator([shared, axes](const Sample& s) -> std::optional<Target> {
      double y[kTargets] = {0, 0, std::numeric_limits<double>::quiet_NaN()};
      shared->predict(s.v, y);
      if (axes < 3) y[2] = std::numeric_limits<double>::quiet_NaN();
      return Target{y[0], y[1], y[2]};
    });
  }
  if (m.kind == "gp") {
    auto model = GpModel::fromJson(m.modelJson);
    if (!model.ok()) return fail("model " + std::to_string(m.id) + ": " + model.message());
    auto shared = std::make_shared<GpModel>(std::move(*model));
    return Estimator([shared, axes](const Sample& s) -> std::optional<Target> {
      double y[kTargets] = {0, 0, std::numeric_limits<double>::quiet_NaN()};
      shared->predict(s.v, y);
      if (axes < 3) y[2] = std::numeric_limits<double>::quiet_NaN();
      return Target{y[0], y[1], y[2]};
    });
  }
  return fail("unknown model kind '" + m.kind + "'");
}

Result<json> train(project::Project& p, const TrainRequest& req, const TrainProgress& progress) {
  if (std::find(kKinds.begin(), kKinds.end(), req.model) == kKinds.end())
    return fail("--model '" + req.model + "' is not ann, ann3 or gp");
  HANDEYE_TRY(ds, loadDataset(p, req.dataset));
  const Dataset& d = ds->data;
  const auto trainRows = rowsOf(d.rows, Split::Train), testRows = rowsOf(d.rows, Split::Test);
  if (testRows.size() < 5)
    return fail("the test split of dataset '" + d.name + "' has " + std::to_string(testRows.size()) +
                " rows; at least 5 are needed");
  const bool is3d = d.axes() == 3;
  auto headline = [&](const ErrorStats& s) { return is3d ? s.mean3d / 10 : s.mean2d; };  // cm
  json summary, settings;
  project::LocModelRecord rec;
  rec.dataset = ds->record.id;
  rec.kind = req.model;
  rec.seed = req.seed;
  if (req.model == "gp") {
    GpParams gp;
    gp.seed = req.seed;
    if (req.generations > 0) gp.generations = req.generations;
    settings = {{"population", gp.population}, {"generations", gp.generations}, {"max_genes", gp.maxGenes},
                {"max_depth", gp.maxDepth}, {"tournament", gp.tournament}, {"crossover", gp.crossover},
                {"validation_fraction", gp.validationFraction},
                {"functions", {"add", "sub", "mul", "div", "sin", "cos", "abs", "atan2", "min", "max"}}};
    int lastAxis = -1;
    HANDEYE_TRY(model, trainGp(d, trainRows, gp, [&](int axis, int gen, double err) {
      if (!progress) return true;
      if (axis != lastAxis || gen % 20 == 0) {
        lastAxis = axis;
        return progress("gp axis " + std::to_string(axis) + " generation " + std::to_string(gen) +
                        " error " + std::to_string(err * 100) + " cm", nullptr);
      }
      return true;
    }));
    rec.modelJson = model->toJson();
    HANDEYE_TRY(est, estimatorOf(rec, d.axes()));
    const ErrorStats te = errorStats(d, testRows, *est), tr = errorStats(d, trainRows, *est);
    json formulas = json::array(), fronts = json::array();
    for (const auto& f : model->formulas) formulas.push_back(f.text());
    for (const auto& fr : model->fronts) {
      json a = json::array();
      for (const auto& f : fr) a.push_back({{"size", f.size()}, {"train_error_cm", 100 * f.trainError}, {"validation_error_cm", 100 * f.validationError}});
      fronts.push_back(a);
    }
    summary = {{"test_mean_cm", headline(te)}, {"train_mean_cm", headline(tr)}, {"formulas", formulas},
               {"pareto_fronts", fronts}};
  } else {
    if (req.hidden == kHiddenAuto && req.model != "ann")
      return fail("--hidden auto chooses the paper network's size; give ann3 a number");
    json selection;
    int hidden = req.hidden > 0 ? req.hidden : 10;
    if (req.hidden == kHiddenAuto) {
      // The size with the lowest error on the held-out part of the training rows (the part each
      // run stops on); the test rows are never read. kSelectionRuns runs per size.
      selection = json::array();
      double bestRmse = 1e300;
      for (int h : kHiddenCandidates) {
        AnnParams sp = AnnParams::paper(h);
        sp.runs = std::min(kSelectionRuns, req.runs > 0 ? req.runs : sp.runs);
        sp.seed = req.seed;
        if (progress && !progress("choosing the hidden size: " + std::to_string(h) + " neurons", nullptr))
          return fail("training cancelled");
        HANDEYE_TRY(trial, trainAnn(d, trainRows, sp));
        const double rmse = bestRun(*trial).validationRmse;
        selection.push_back({{"hidden", h}, {"validation_rmse_cm", 100 * rmse}});
        if (rmse < bestRmse) {
          bestRmse = rmse;
          hidden = h;
        }
      }
    }
    AnnParams ap = req.model == "ann3" ? AnnParams::ann3() : AnnParams::paper(hidden);
    if (req.model == "ann3" && req.hidden > 0) ap.hidden = {req.hidden, req.hidden};
    if (req.runs > 0) ap.runs = req.runs;
    ap.seed = req.seed;
    settings = {{"hidden", ap.hidden}, {"learning_rate", ap.learningRate}, {"momentum", ap.momentum},
                {"optimizer", ap.adam ? "adam" : "sgd-momentum"}, {"batch", ap.batch},
                {"max_epochs", ap.maxEpochs}, {"patience", ap.patience},
                {"validation_fraction", ap.validationFraction}, {"runs", ap.runs},
                {"activation", req.model == "ann3" ? "tanh" : "sigmoid"}};
    int newest = 0;  // runs train on threads at once: the stage names the newest run started
    HANDEYE_TRY(runs, trainAnn(d, trainRows, ap, [&](int run, const CurvePoint& cp) {
      if (!progress) return true;
      newest = std::max(newest, run + 1);
      return progress("run " + std::to_string(newest) + "/" + std::to_string(ap.runs), &cp);
    }));
    json perRun = json::array();
    double bestTest = 1e300, sumTest = 0;
    for (const AnnRun& r : *runs) {
      auto est = [&r](const Sample& s) -> std::optional<Target> {
        double y[kTargets] = {0, 0, std::numeric_limits<double>::quiet_NaN()};
        r.model.predict(s.v, y);
        return Target{y[0], y[1], y[2]};
      };
      const ErrorStats te = errorStats(d, testRows, est), tr = errorStats(d, trainRows, est);
      perRun.push_back({{"validation_rmse_cm", 100 * r.validationRmse}, {"test_mean_cm", headline(te)},
                        {"train_mean_cm", headline(tr)}, {"epochs", r.model.epochs}});
      bestTest = std::min(bestTest, headline(te));
      sumTest += headline(te);
    }
    const AnnRun& chosen = bestRun(*runs);
    const int chosenIndex = int(&chosen - runs->data());
    json curve = json::array();
    for (const auto& cp : chosen.curve)
      curve.push_back({cp.axis, cp.epoch, 100 * cp.trainRmse, 100 * cp.validationRmse});
    rec.modelJson = chosen.model.toJson();
    if (!selection.is_null()) {
      summary["hidden_selection"] = selection;
      summary["hidden_chosen_by"] = "lowest error on the held-out part of the training rows";
    }
    summary.update(json{{"runs", perRun},
               {"chosen_run", chosenIndex + 1},
               {"chosen_by", "lowest error on the held-out part of the training rows"},
               {"test_mean_cm", perRun[chosenIndex]["test_mean_cm"]},
               {"test_best_of_runs_cm", bestTest},
               {"test_average_of_runs_cm", sumTest / double(runs->size())},
               {"epochs", chosen.model.epochs},
               {"curve", curve},
               {"curve_columns", {"axis", "epoch", "train_rmse_cm", "validation_rmse_cm"}}});
  }
  summary["metric"] = is3d ? "mean 3D error (cm)" : "mean 2D error (cm)";
  summary["train_rows"] = trainRows.size();
  summary["test_rows"] = testRows.size();
  rec.settingsJson = settings.dump();
  rec.summaryJson = summary.dump();
  HANDEYE_TRY(id, p.locStore().addModel(rec));
  summary["model_id"] = *id;
  summary["model"] = req.model;
  summary["dataset"] = d.name;
  summary["settings"] = settings;
  return summary;
}

Result<json> evaluate(project::Project& p, const std::string& dataset, const std::filesystem::path& scatterPng) {
  HANDEYE_TRY(ds, loadDataset(p, dataset));
  const Dataset& d = ds->data;
  const auto trainRows = rowsOf(d.rows, Split::Train), testRows = rowsOf(d.rows, Split::Test);
  if (testRows.size() < 5)
    return fail("the test split of dataset '" + d.name + "' has " + std::to_string(testRows.size()) +
                " rows; at least 5 are needed");
  std::vector<std::pair<std::string, Estimator>> estimators;
  json models = json::object();
  for (const std::string& kind : kKinds) {
    HANDEYE_TRY(m, p.locStore().latestModel(ds->record.id, kind));
    if (!*m) continue;
    HANDEYE_TRY(est, estimatorOf(**m, d.axes()));
    estimators.emplace_back(kind, *est);
  }
  SimulatorParams sp = ds->simulator.value_or(SimulatorParams{});
  const Simulator sim(sp);
  auto flat = [&](Estimator e) -> Estimator {
    if (d.axes() == 3) return e;
    return [e](const Sample& s) -> std::optional<Target> {
      auto t = e(s);
      if (t) (*t)[2] = std::numeric_limits<double>::quiet_NaN();
      return t;
    };
  };
  estimators.emplace_back("baseline", flat(triangulation(sim.nominal())));
  if (ds->simulator) estimators.emplace_back("floor", flat(noiseFloor(sim.truth())));
  json relative = json::array();
  bool hasRelative = !rowsOf(d.rows, Split::Relative).empty();
  std::map<std::string, std::vector<RelativeRow>> rel;
  for (const auto& [name, est] : estimators) {
    int missed = 0;
    const ErrorStats te = errorStats(d, testRows, est, &missed), tr = errorStats(d, trainRows, est);
    models[name] = {{"test", statsJson(te)}, {"train", statsJson(tr)}};
    if (missed) models[name]["test"]["missed"] = missed;
    if (hasRelative) rel[name] = relativeTable(d, est);
  }
  if (hasRelative && !rel.empty()) {
    const auto& first = rel.begin()->second;
    for (std::size_t i = 0; i < first.size(); ++i) {
      json row{{"dx_cm", first[i].dx}, {"dy_cm", first[i].dy}};
      for (const auto& [name, rows] : rel)
        if (i < rows.size()) row[name] = {rows[i].estX, rows[i].estY};
      relative.push_back(row);
    }
  }
  std::vector<std::pair<std::string, Estimator>> panels;
  for (const auto& e : estimators)
    if (e.first != "floor") panels.push_back(e);
  const cv::Mat plot = scatterPlot(d, testRows, panels);
  std::vector<std::uint8_t> png;
  if (!cv::imencode(".png", plot, png)) return fail("cannot encode the scatter plot");
  json result{{"dataset", d.name}, {"kind", d.kind}, {"models", models},
              {"test_rows", testRows.size()}, {"train_rows", trainRows.size()}};
  if (hasRelative) result["relative"] = relative;
  if (ds->simulator) result["simulator"] = simulatorJson(*ds->simulator);
  project::LocEvaluationRecord ev;
  ev.dataset = ds->record.id;
  ev.resultJson = result.dump();
  ev.scatterPng = png;
  if (!scatterPng.empty()) {
    std::ofstream out(scatterPng, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(png.data()), std::streamsize(png.size()));
    out.close();
    if (!out) return fail("cannot write '" + scatterPng.string() + "'");
    result["scatter"] = scatterPng.string();
  }
  if (!p.readOnly()) {
    HANDEYE_TRY(id, p.locStore().addEvaluation(ev));
    result["evaluation_id"] = *id;
  }
  return result;
}

Result<std::vector<std::string>> exportModel(project::Project& p, const std::string& dataset,
                                             const std::string& kind, const std::filesystem::path& dir) {
  if (std::find(kKinds.begin(), kKinds.end(), kind) == kKinds.end())
    return fail("model '" + kind + "' is not ann, ann3 or gp");
  HANDEYE_TRY(ds, loadDataset(p, dataset));
  HANDEYE_TRY(m, p.locStore().latestModel(ds->record.id, kind));
  if (!*m) return fail("dataset '" + ds->record.name + "' has no trained " + kind + " model; run `handeye locate train --model " + kind + "` first");
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return fail("cannot create '" + dir.string() + "': " + ec.message());
  std::vector<std::string> files;
  const std::string ns = "handeye_localize_" + kind;
  auto put = [&](const std::string& name, const std::string& text) -> Result<void> {
    HANDEYE_TRY(w, writeFile(dir / name, text));
    files.push_back((dir / name).string());
    return success();
  };
  HANDEYE_TRY(j, put(kind + ".json", json::parse((*m)->modelJson).dump(2) + "\n"));
  if (kind == "gp") {
    HANDEYE_TRY(model, GpModel::fromJson((*m)->modelJson));
    HANDEYE_TRY(h, put(kind + ".h", gpHeader(*model, ns)));
    HANDEYE_TRY(t, put(kind + ".txt", gpText(*model)));
  } else {
    HANDEYE_TRY(model, AnnModel::fromJson((*m)->modelJson));
    HANDEYE_TRY(header, annHeader(*model, ns));
    HANDEYE_TRY(h, put(kind + ".h", *header));
    HANDEYE_TRY(o, writeOnnx(*model, dir / (kind + ".onnx")));
    files.push_back((dir / (kind + ".onnx")).string());
  }
  return files;
}

Result<json> sweep(project::Project& p, const std::string& dataset, int from, int to, int trials,
                   std::uint64_t seed, const std::function<bool(int, int)>& progress) {
  if (from < 1 || to < from || to > 256) return fail("--from / --to must satisfy 1 <= from <= to <= 256");
  if (trials < 1) return fail("--trials must be at least 1");
  HANDEYE_TRY(ds, loadDataset(p, dataset));
  const Dataset& d = ds->data;
  const auto trainRows = rowsOf(d.rows, Split::Train), testRows = rowsOf(d.rows, Split::Test);
  json rows = json::array();
  for (int h = from; h <= to; ++h) {
    std::vector<double> errs;
    for (int t = 0; t < trials; ++t) {
      if (progress && !progress(h, t)) return fail("sweep cancelled");
      AnnParams ap = AnnParams::paper(h);
      ap.runs = 1;
      ap.seed = seed * 7919 + std::uint64_t(h) * 131 + std::uint64_t(t);
      HANDEYE_TRY(runs, trainAnn(d, trainRows, ap));
      const AnnModel& m = runs->front().model;
      double e = 0;
      for (int r : testRows) e += std::abs(m.predict(d.rows[r].v)[0] - d.rows[r].p[0]);
      errs.push_back(100 * e / double(testRows.size()));
    }
    double mean = 0;
    for (double e : errs) mean += e / double(errs.size());
    rows.push_back({{"hidden", h}, {"min_cm", *std::min_element(errs.begin(), errs.end())},
                    {"mean_cm", mean}, {"max_cm", *std::max_element(errs.begin(), errs.end())}});
  }
  return json{{"dataset", d.name}, {"axis", "x"}, {"trials", trials}, {"metric", "mean |x error| on the test rows (cm)"}, {"rows", rows}};
}

}  // namespace handeye::localization
