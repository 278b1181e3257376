#include "locatecommands.h"

#include "capturelogic.h"
#include "loclogic.h"

#include <handeye/api/invocation.h>

#include <nlohmann/json.hpp>

#include <QCommandLineParser>
#include <QFileInfo>
#include <QRegularExpression>

#include <cmath>
#include <optional>

namespace handeye::localization {

namespace {

using nlohmann::json;

QString q(const std::string& s) { return QString::fromStdString(s); }
std::string s(const QString& t) { return t.toStdString(); }

// A locate command's run: api::Invocation (usage errors exit 2) and its JSON result line.
struct Invocation : api::Invocation {
  Invocation(api::CommandIO& io_, const QString& name, const QString& description)
      : api::Invocation(io_, "handeye locate " + name, description, 2) {}
  void printJson(json j) {
    j["ok"] = true;
    io.out << q(j.dump()) << '\n';
    io.out.flush();
  }
};

Result<std::unique_ptr<project::Project>> openProject(const QString& path, bool readOnly) {
  if (!QFileInfo::exists(path)) return fail("project '" + s(path) + "' does not exist");
  auto p = project::Project::open(s(path), readOnly);
  if (!p.ok()) return fail(p.message());
  return std::move(*p);
}

Result<std::uint64_t> seedOption(const QCommandLineParser& parser) {
  if (!parser.isSet("seed")) return std::uint64_t(1);
  bool ok = false;
  const qulonglong v = parser.value("seed").toULongLong(&ok);
  if (!ok) return fail("--seed '" + s(parser.value("seed")) + "' is not a non-negative integer");
  return std::uint64_t(v);
}

Result<int> intOption(const QCommandLineParser& parser, const QString& name, int fallback, int lo, int hi) {
  if (!parser.isSet(name)) return fallback;
  bool ok = false;
  const int v = parser.value(name).toInt(&ok);
  if (!ok || v < lo || v > hi)
    return fail("--" + s(name) + " '" + s(parser.value(name)) + "' is not an integer in [" +
                std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return v;
}

QString fixed(const json& v, int digits = 3) {
  if (!v.is_number()) return "-";
  return QString::number(v.get<double>(), 'f', digits);
}

void printStored(api::CommandIO& io, const StoredDataset& st) {
  io.out << "dataset '" << q(st.name) << "' (id " << st.id << "): " << st.rows << " rows, " << st.train
         << " train, " << st.test << " test";
  if (st.relative) io.out << ", " << st.relative << " relative (Table 3)";
  io.out << ", " << st.flagged << " outside the Table 1 limits (kept, flagged), " << st.rejected
         << " rejected\n";
  io.out.flush();
}

json storedJson(const StoredDataset& st) {
  return json{{"dataset", st.name}, {"id", st.id}, {"rows", st.rows}, {"train", st.train}, {"test", st.test},
              {"relative", st.relative}, {"flagged", st.flagged}, {"rejected", st.rejected}};
}

// ---- simulate / import / capture -------------------------------------------------------------

int simulateCommand(const QStringList& args, api::CommandIO& io) {
  Invocation inv(io, "simulate",
                 "Simulates a dataset with the iCub-like robot simulator and stores it: 'table' is "
                 "section 5.1's grid (32 reference points 6 cm apart, 32 poses each, plus the "
                 "Table 3 moves), '3d' section 5.2's 1036 random points. Noise: encoders 0.1 deg, "
                 "centroids 0.5 px; the cameras carry mounting errors the CAD model does not know.");
  inv.positional("project", "The project file (*.handeye).", "PROJECT");
  inv.parser.addOption({"dataset", "Which dataset: table or 3d (default table).", "KIND", "table"});
  inv.parser.addOption({"name", "Name of the stored dataset (default: the kind).", "NAME"});
  inv.parser.addOption({"seed", "Seed of poses and noise (default 1).", "N"});
  if (auto rc = inv.parse(args, 1, 1)) return *rc;
  auto seed = seedOption(inv.parser);
  if (!seed.ok()) return inv.usageError(q(seed.message()));
  const std::string kind = s(inv.parser.value("dataset"));
  if (kind != "table" && kind != "3d") return inv.usageError(q("--dataset '" + kind + "' is not table or 3d"));
  auto p = openProject(inv.pos().at(0), false);
  if (!p.ok()) return inv.error(p.message());
  auto st = simulate(**p, kind, *seed, s(inv.parser.value("name")));
  if (!st.ok()) return inv.error(st.message());
  if (io.json) inv.printJson(storedJson(*st));
  else printStored(io, *st);
  return 0;
}

int importCommand(const QStringList& args, api::CommandIO& io) {
  Invocation inv(io, "import",
                 "Imports a dataset from CSV: a header row naming v0..v12 (pixels, degrees) and "
                 "p0..p2 (metres) in any order, optional 'split' (train/test) and 'point' columns. "
                 "Columns are separated by commas, or by semicolons or tabs (then a decimal comma "
                 "is read too, as spreadsheets of many locales save). Every row is checked first; "
                 "nothing is stored when one is bad.");
  inv.positional("project", "The project file (*.handeye).", "PROJECT");
  inv.positional("csv", "The CSV file.", "CSV");
  inv.parser.addOption({"name", "Name of the stored dataset (default: the file name).", "NAME"});
  inv.parser.addOption({"kind", "table (x, y targets) or 3d; default: table when every p2 is equal.", "KIND"});
  inv.parser.addOption({"image-size", "Camera image size for the Table 1 limits (default 320x240).", "WxH", "320x240"});
  inv.parser.addOption({"seed", "Seed of the 80/20 split of rows without a split (default 1).", "N"});
  if (auto rc = inv.parse(args, 2, 2)) return *rc;
  auto seed = seedOption(inv.parser);
  if (!seed.ok()) return inv.usageError(q(seed.message()));
  const QStringList wh = inv.parser.value("image-size").split('x');
  bool okW = false, okH = false;
  const int w = wh.size() == 2 ? wh[0].toInt(&okW) : 0, h = wh.size() == 2 ? wh[1].toInt(&okH) : 0;
  if (!okW || !okH || w < 1 || h < 1 || w > 8192 || h > 8192)
    return inv.usageError("--image-size '" + inv.parser.value("image-size") + "' is not WxH such as 320x240");
  auto p = openProject(inv.pos().at(0), false);
  if (!p.ok()) return inv.error(p.message());
  auto st = importCsv(**p, s(inv.pos().at(1)), s(inv.parser.value("name")), s(inv.parser.value("kind")),
                      *seed, w, h);
  if (!st.ok()) return inv.error(st.message());
  if (io.json) inv.printJson(storedJson(*st));
  else printStored(io, *st);
  return 0;
}

int captureCommand(const QStringList& args, api::CommandIO& io) {
  Invocation inv(io, "capture",
                 "Builds a dataset from image pairs: a filter (a colour threshold, or the best "
                 "filter of an evolution run) segments the left and right image, the largest "
                 "blob's centroid gives v0..v3, the encoders v4..v12. A row is rejected, with the "
                 "reason stored, when the object is missing in an image or the blobs are ambiguous.");
  inv.positional("project", "The project file (*.handeye).", "PROJECT");
  inv.parser.addOption({"filter", "'threshold' (red colour threshold) or an evolution run id.", "RUN|threshold", "threshold"});
  inv.parser.addOption({"from-simulator", "Render image pairs of the table grid with the simulator."});
  inv.parser.addOption({"replay", "Replay a recorded folder (frames.csv + NAME_left.png / NAME_right.png).", "DIR"});
  inv.parser.addOption({"poses", "Simulator: poses per reference point (default 4).", "N"});
  inv.parser.addOption({"name", "Name of the stored dataset (default 'capture').", "NAME"});
  inv.parser.addOption({"seed", "Seed (default 1).", "N"});
  if (auto rc = inv.parse(args, 1, 1)) return *rc;
  auto seed = seedOption(inv.parser);
  if (!seed.ok()) return inv.usageError(q(seed.message()));
  const bool sim = inv.parser.isSet("from-simulator"), replay = inv.parser.isSet("replay");
  if (sim == replay) return inv.usageError("give exactly one of --from-simulator and --replay DIR");
  auto poses = intOption(inv.parser, "poses", 4, 1, 100);
  if (!poses.ok()) return inv.usageError(q(poses.message()));
  auto p = openProject(inv.pos().at(0), false);
  if (!p.ok()) return inv.error(p.message());
  CaptureRequest req;
  req.filter = s(inv.parser.value("filter"));
  req.replayDir = s(inv.parser.value("replay"));
  req.posesPerPoint = *poses;
  req.seed = *seed;
  req.name = inv.parser.isSet("name") ? s(inv.parser.value("name")) : "capture";
  auto st = capture(**p, req);
  if (!st.ok()) return inv.error(st.message());
  if (io.json) {
    json j = storedJson(st->stored);
    j["reasons"] = st->reasons;
    inv.printJson(j);
  } else {
    printStored(io, st->stored);
    for (const auto& [reason, n] : st->reasons) io.out << "  rejected " << n << ": " << q(reason) << '\n';
    io.out.flush();
  }
  return 0;
}

// ---- train / sweep ---------------------------------------------------------------------------

int trainCommand(const QStringList& args, api::CommandIO& io) {
  Invocation inv(io, "train",
                 "Trains a model on a dataset's training rows and stores it. ann: the paper's "
                 "networks (one 13-H-1 sigmoid network per axis, back-propagation with learning "
                 "rate 0.35 and momentum 0.1, stopped when a held-out 25 % of the training rows "
                 "converges; 10 runs, the best by held-out error is kept). ann3: one 3-output "
                 "network, two tanh layers of 32, Adam. gp: symbolic regression.");
  inv.positional("project", "The project file (*.handeye).", "PROJECT");
  inv.parser.addOption({"model", "ann, ann3 or gp (default ann).", "MODEL", "ann"});
  inv.parser.addOption({"dataset", "Dataset name (default: the newest).", "NAME"});
  inv.parser.addOption({"seed", "Seed (default 1).", "N"});
  inv.parser.addOption({"hidden", "Hidden neurons (ann default 10; 'auto': the size among 5, 10, ..., 30 with "
                        "the lowest error on the held-out training rows, 3 runs each; ann3: width of both "
                        "layers, default 32).", "N|auto"});
  inv.parser.addOption({"runs", "Independent runs (ann default 10, ann3 default 3).", "N"});
  inv.parser.addOption({"generations", "GP generations per axis (default 120).", "N"});
  if (auto rc = inv.parse(args, 1, 1)) return *rc;
  auto seed = seedOption(inv.parser);
  if (!seed.ok()) return inv.usageError(q(seed.message()));
  auto hidden = inv.parser.value("hidden") == "auto" ? Result<int>(kHiddenAuto) : intOption(inv.parser, "hidden", 0, 1, 256);
  if (!hidden.ok()) return inv.usageError(q(hidden.message()));
  auto runs = intOption(inv.parser, "runs", 0, 1, 100);
  if (!runs.ok()) return inv.usageError(q(runs.message()));
  auto generations = intOption(inv.parser, "generations", 0, 1, 100000);
  if (!generations.ok()) return inv.usageError(q(generations.message()));
  const std::string model = s(inv.parser.value("model"));
  if (model != "ann" && model != "ann3" && model != "gp")
    return inv.usageError(q("--model '" + model + "' is not ann, ann3 or gp"));
  auto p = openProject(inv.pos().at(0), false);
  if (!p.ok()) return inv.error(p.message());
  TrainRequest req{s(inv.parser.value("dataset")), model, *seed, *hidden, *runs, *generations};
  std::string lastStage;
  auto r = train(**p, req, [&](const std::string& stage, const localize::CurvePoint*) {
    if (stage != lastStage && !io.json) {
      io.err << "train " << q(model) << ": " << q(stage) << '\n';
      io.err.flush();
      lastStage = stage;
    }
    return true;
  });
  if (!r.ok()) return inv.error(r.message());
  if (io.json) {
    json j = *r;
    j.erase("curve");
    inv.printJson(j);
    return 0;
  }
  const json& j = *r;
  io.out << "model " << j["model_id"].get<long long>() << " (" << q(model) << ") on dataset '" << q(j["dataset"].get<std::string>())
         << "', " << j["train_rows"].get<long long>() << " training rows, " << j["test_rows"].get<long long>() << " test rows\n";
  const QString metric = q(j["metric"].get<std::string>());
  if (j.contains("hidden_selection")) {
    io.out << "hidden size by held-out RMSE (best of " << kSelectionRuns << " runs):";
    for (const auto& row : j["hidden_selection"])
      io.out << ' ' << row["hidden"].get<int>() << ": " << fixed(row["validation_rmse_cm"]) << " cm;";
    io.out << " chosen " << j["settings"]["hidden"][0].get<int>() << '\n';
  }
  if (j.contains("runs")) {
    int i = 0;
    for (const auto& run : j["runs"])
      io.out << "  run " << ++i << ": " << run["epochs"].get<int>() << " epochs, held-out RMSE "
             << fixed(run["validation_rmse_cm"]) << " cm, test " << metric << " " << fixed(run["test_mean_cm"]) << '\n';
    io.out << "kept run " << j["chosen_run"].get<int>() << " (lowest held-out error): test " << metric << " "
           << fixed(j["test_mean_cm"]) << "; best of runs " << fixed(j["test_best_of_runs_cm"]) << ", average "
           << fixed(j["test_average_of_runs_cm"]) << '\n';
  } else {
    const char* axes[] = {"x", "y", "z"};
    int k = 0;
    for (const auto& f : j["formulas"]) io.out << "  " << axes[k++] << " = " << q(f.get<std::string>()) << '\n';
    io.out << "test " << metric << " " << fixed(j["test_mean_cm"]) << '\n';
  }
  io.out.flush();
  return 0;
}

int sweepCommand(const QStringList& args, api::CommandIO& io) {
  Invocation inv(io, "sweep",
                 "Fig. 7: the paper's network with 1..30 hidden neurons, 10 trials each; prints the "
                 "minimum, mean and maximum test error of the x axis.");
  inv.positional("project", "The project file (*.handeye).", "PROJECT");
  inv.parser.addOption({"dataset", "Dataset name (default: the newest).", "NAME"});
  inv.parser.addOption({"from", "Fewest hidden neurons (default 1).", "N"});
  inv.parser.addOption({"to", "Most hidden neurons (default 30).", "N"});
  inv.parser.addOption({"trials", "Trainings per size (default 10).", "N"});
  inv.parser.addOption({"seed", "Seed (default 1).", "N"});
  if (auto rc = inv.parse(args, 1, 1)) return *rc;
  auto seed = seedOption(inv.parser);
  if (!seed.ok()) return inv.usageError(q(seed.message()));
  auto from = intOption(inv.parser, "from", 1, 1, 256);
  auto to = intOption(inv.parser, "to", 30, 1, 256);
  auto trials = intOption(inv.parser, "trials", 10, 1, 1000);
  for (auto* r : {&from, &to, &trials})
    if (!r->ok()) return inv.usageError(q(r->message()));
  auto p = openProject(inv.pos().at(0), true);
  if (!p.ok()) return inv.error(p.message());
  auto r = sweep(**p, s(inv.parser.value("dataset")), *from, *to, *trials, *seed, [&](int h, int t) {
    if (t == 0 && !io.json) {
      io.err << "sweep: " << h << " hidden neurons\n";
      io.err.flush();
    }
    return true;
  });
  if (!r.ok()) return inv.error(r.message());
  if (io.json) {
    inv.printJson(*r);
    return 0;
  }
  io.out << "hidden  min (cm)  mean (cm)  max (cm)   [test |x error|, " << (*r)["trials"].get<int>() << " trials]\n";
  for (const auto& row : (*r)["rows"])
    io.out << QString("%1  %2  %3  %4\n")
                  .arg(row["hidden"].get<int>(), 6)
                  .arg(fixed(row["min_cm"]), 8)
                  .arg(fixed(row["mean_cm"]), 9)
                  .arg(fixed(row["max_cm"]), 8);
  io.out.flush();
  return 0;
}

// ---- evaluate / export -----------------------------------------------------------------------

int evaluateCommand(const QStringList& args, api::CommandIO& io) {
  Invocation inv(io, "evaluate",
                 "Evaluates the newest model of each kind, the stereo-triangulation baseline (CAD "
                 "model) and, for simulated data, the noise floor (the true model) on the test and "
                 "training rows: Table 2 (cm), per-axis errors (mm), Table 3 and the Fig. 8 scatter. "
                 "Stores the evaluation in the project.");
  inv.positional("project", "The project file (*.handeye).", "PROJECT");
  inv.parser.addOption({"dataset", "Dataset name (default: the newest).", "NAME"});
  inv.parser.addOption({"scatter", "Also write the Fig. 8 scatter plot to this PNG.", "FILE.png"});
  if (auto rc = inv.parse(args, 1, 1)) return *rc;
  auto p = openProject(inv.pos().at(0), false);
  if (!p.ok()) return inv.error(p.message());
  auto r = evaluate(**p, s(inv.parser.value("dataset")), s(inv.parser.value("scatter")));
  if (!r.ok()) return inv.error(r.message());
  if (io.json) {
    inv.printJson(*r);
    return 0;
  }
  const json& j = *r;
  std::vector<std::string> names;
  for (const char* n : {"ann", "ann3", "gp", "baseline", "floor"})
    if (j["models"].contains(n)) names.push_back(n);
  io.out << "dataset '" << q(j["dataset"].get<std::string>()) << "' (" << q(j["kind"].get<std::string>()) << "): "
         << j["test_rows"].get<long long>() << " test rows, " << j["train_rows"].get<long long>() << " training rows\n";
  io.out << "baseline = stereo triangulation through the CAD model; floor = triangulation through the "
            "simulator's true model from the same noisy inputs\n";
  for (const char* split : {"test", "train"}) {
    io.out << '\n' << (std::string(split) == "test" ? "Table 2, test rows" : "Table 2, training rows") << QString(26, ' ');
    for (const auto& n : names) io.out << QString("%1").arg(q(n), 10);
    io.out << '\n';
    const std::pair<const char*, const char*> lines[] = {
        {"Average 2D Error (cm)", "mean_2d_cm"}, {"Median 2D Error (cm)", "median_2d_cm"},
        {"Standard Deviation (cm)", "std_2d_cm"}, {"Average Error X (cm)", "mean_x_cm"},
        {"Median Error X (cm)", "median_x_cm"}, {"Standard Deviation X (cm)", "std_x_cm"},
        {"Average Error Y (cm)", "mean_y_cm"}, {"Median Error Y (cm)", "median_y_cm"},
        {"Standard Deviation Y (cm)", "std_y_cm"}};
    for (const auto& [label, key] : lines) {
      io.out << QString("  %1").arg(label, -42);
      for (const auto& n : names) io.out << QString("%1").arg(fixed(j["models"][n][split][key]), 10);
      io.out << '\n';
    }
    const char* axes[] = {"X", "Y", "Z"};
    for (int k = 0; k < 3; ++k) {
      io.out << QString("  %1").arg(QString("Mean |error| %1 (mm)").arg(axes[k]), -42);
      for (const auto& n : names) io.out << QString("%1").arg(fixed(j["models"][n][split]["mean_abs_mm"][k], 1), 10);
      io.out << '\n';
    }
  }
  if (j.contains("relative") && !j["relative"].empty()) {
    io.out << "\nTable 3, relative moves at a fixed pose (estimated |dx|, |dy| in cm)\n    dX    dY";
    for (const auto& n : names) io.out << QString("%1").arg(q(n), 14);
    io.out << '\n';
    for (const auto& row : j["relative"]) {
      io.out << QString("%1%2").arg(row["dx_cm"].get<double>(), 6, 'f', 0).arg(row["dy_cm"].get<double>(), 6, 'f', 0);
      for (const auto& n : names)
        io.out << (row.contains(n) ? QString("   %1 %2").arg(fixed(row[n][0], 2), 5).arg(fixed(row[n][1], 2), 5)
                                   : QString(14, ' '));
      io.out << '\n';
    }
  }
  if (j.contains("scatter")) io.out << "\nscatter plot (Fig. 8): " << q(j["scatter"].get<std::string>()) << '\n';
  io.out.flush();
  return 0;
}

int exportCommand(const QStringList& args, api::CommandIO& io) {
  Invocation inv(io, "export",
                 "Exports the newest model of a kind for the robot: MODEL.json and a dependency-free "
                 "C++ header MODEL.h; networks also as MODEL.onnx (input 'features' [N, 13] raw "
                 "pixels and degrees, output 'position' [N, axes] metres), GP formulas as MODEL.txt.");
  inv.positional("project", "The project file (*.handeye).", "PROJECT");
  inv.positional("model", "ann, ann3 or gp.", "MODEL");
  inv.parser.addOption({"out", "Output folder (created when missing).", "DIR"});
  inv.parser.addOption({"dataset", "Dataset name (default: the newest).", "NAME"});
  if (auto rc = inv.parse(args, 2, 2)) return *rc;
  if (!inv.parser.isSet("out")) return inv.usageError("missing --out DIR");
  const std::string model = s(inv.pos().at(1));
  if (model != "ann" && model != "ann3" && model != "gp")
    return inv.usageError(q("model '" + model + "' is not ann, ann3 or gp"));
  auto p = openProject(inv.pos().at(0), true);
  if (!p.ok()) return inv.error(p.message());
  auto r = exportModel(**p, s(inv.parser.value("dataset")), model, s(inv.parser.value("out")));
  if (!r.ok()) return inv.error(r.message());
  if (io.json) {
    inv.printJson(json{{"model", model}, {"files", *r}});
    return 0;
  }
  for (const auto& f : *r) io.out << "wrote " << q(f) << '\n';
  io.out.flush();
  return 0;
}

}  // namespace

QList<api::Command> locateCommands() {
  return {
      {"locate", "simulate", "Simulate the table or 3D localization dataset", simulateCommand},
      {"locate", "import", "Import a localization dataset from CSV", importCommand},
      {"locate", "capture", "Capture a dataset from image pairs (simulator or a recorded folder)", captureCommand},
      {"locate", "train", "Train an ANN, ann3 or GP localization model", trainCommand},
      {"locate", "sweep", "Fig. 7: test error against the number of hidden neurons", sweepCommand},
      {"locate", "evaluate", "Table 2 / Table 3 / Fig. 8 for every trained model, baseline and noise floor", evaluateCommand},
      {"locate", "export", "Export a model as JSON, C++ header and ONNX (or formula text)", exportCommand},
  };
}

}  // namespace handeye::localization
