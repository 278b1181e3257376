#include "evolvecommands.h"

#include "bestpreview.h"
#include "mpirun.h"
#include "runartefacts.h"
#include "runcontroller.h"

#include <handeye/cgp/evolution.h>
#include <handeye/cgp/objects.h>
#include <handeye/cgp/settings.h>
#include <handeye/project/project.h>

#include <handeye/api/invocation.h>

#include <nlohmann/json.hpp>

#include <QCommandLineParser>
#include <QFileInfo>
#include <QRegularExpression>
#include <QTextStream>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <csignal>
#include <limits>
#include <map>
#include <optional>

namespace handeye::evolution {

namespace {

using nlohmann::json;
using project::Id;

QString q(const std::string& s) { return QString::fromStdString(s); }
std::string s(const QString& t) { return t.toStdString(); }

// An evolve command's run: api::Invocation; usage errors exit 1, as evolve's always have.
struct Invocation : api::Invocation {
  Invocation(api::CommandIO& io_, const QString& name, const QString& description)
      : api::Invocation(io_, "handeye evolve " + name, description, 1) {}
};

// ---- option parsing --------------------------------------------------------------------------

Result<Id> runIdArgument(const QString& text) {
  bool ok = false;
  const qlonglong v = text.toLongLong(&ok);
  if (!ok || v <= 0) return fail("run '" + s(text) + "' is not a run id (a positive integer)");
  return Id(v);
}

// Opens a project that must exist (Project::open would also report it; this names the file).
Result<std::unique_ptr<project::Project>> openProject(const QString& path, bool readOnly) {
  if (!QFileInfo::exists(path)) return fail("project '" + s(path) + "' does not exist");
  auto p = project::Project::open(s(path), readOnly);
  if (!p.ok()) return fail(p.message());
  return std::move(*p);
}

// "1G", "512M", "64k" or plain bytes (binary units); 0 = no limit.
Result<std::size_t> byteSize(const std::string& text) {
  const std::string bad = "--memory-limit '" + text + "' is not a size such as 512M or 1G";
  if (text.empty()) return fail(bad);
  std::size_t end = 0;
  while (end < text.size() && std::isdigit(static_cast<unsigned char>(text[end]))) ++end;
  if (end == 0 || end > 15) return fail(bad);
  const unsigned long long n = std::stoull(text.substr(0, end));
  const std::string unit = text.substr(end);
  unsigned shift = 0;
  if (unit == "k" || unit == "K") shift = 10;
  else if (unit == "m" || unit == "M") shift = 20;
  else if (unit == "g" || unit == "G") shift = 30;
  else if (!unit.empty()) return fail(bad);
  if (shift > 0 && n > (std::numeric_limits<unsigned long long>::max() >> shift)) return fail(bad);
  return static_cast<std::size_t>(n << shift);
}

// ---- run / resume output ---------------------------------------------------------------------

json scoreObject(const cgp::Score& sc) {
  return json{{"fitness", sc.fitness}, {"mcc", sc.mcc}, {"iou", sc.iou}};
}

int printOutcome(Invocation& inv, const RunOutcome& o, bool hasValidation) {
  const auto& sm = o.summary;
  if (inv.io.json) {
    json j{{"ok", true},
           {"run", o.runId},
           {"status", o.status},
           {"stopReason", sm.stopReason},
           {"evaluations", sm.evaluations},
           {"skipped", sm.skipped},
           {"peakMemoryBytes", sm.peakMemoryBytes},
           {"generations", sm.generations},
           {"skipped", sm.skipped},
           {"distinctParents", sm.distinctParents},
           {"seconds", sm.seconds},
           {"train", scoreObject(sm.train)},
           {"validation", hasValidation ? scoreObject(sm.validation) : json(nullptr)},
           {"genomeArtefact", o.genomeArtefact},
           {"genome", json::parse(cgp::toJson(sm.best))}};
    inv.io.out << q(j.dump()) << '\n';
  } else {
    inv.io.out << "run " << o.runId << ' ' << q(o.status) << " (" << q(sm.stopReason) << "): "
               << sm.evaluations << " evaluations (" << sm.skipped << " unchanged offspring skipped), "
               << sm.generations << " generations, " << QString::number(sm.seconds, 'f', 1) << " s, peak memory "
               << QString::number(double(sm.peakMemoryBytes) / (1024.0 * 1024.0), 'f', 0) << " MB\n";
    inv.io.out << "best training   MCC " << QString::number(sm.train.mcc, 'f', 4) << "  IoU "
               << QString::number(sm.train.iou, 'f', 4) << '\n';
    if (hasValidation)
      inv.io.out << (o.outOfFold ? "out-of-fold MCC     " : "best validation MCC ")
                 << QString::number(sm.validation.mcc, 'f', 4) << "  IoU "
                 << QString::number(sm.validation.iou, 'f', 4)
                 << (o.outOfFold ? "  (each group's filter on its own fold)" : "") << '\n';
    else
      inv.io.out << "validation: none\n";
    if (sm.best.objects.active())
      inv.io.out << "object filter: keeps components with " << cgp::describeObjects(sm.best.objects).c_str()
                 << " (the scores above are with it)\n";
    if (o.status == "paused")
      inv.io.out << "resume with: handeye evolve resume <project> " << o.runId << '\n';
  }
  inv.io.out.flush();
  return 0;
}

// Ctrl-C pauses the active run at the next epoch (resumable) instead of killing it mid-write.
RunController* g_interruptTarget = nullptr;
extern "C" void onInterrupt(int) {
  if (g_interruptTarget) g_interruptTarget->requestPause();
}
struct InterruptScope {
  void (*previous)(int) = nullptr;
  explicit InterruptScope(RunController& c) {
    g_interruptTarget = &c;
    previous = std::signal(SIGINT, onInterrupt);
  }
  ~InterruptScope() {
    std::signal(SIGINT, previous ? previous : SIG_DFL);
    g_interruptTarget = nullptr;
  }
};

RunController::ProgressFn progressPrinter(api::CommandIO& io,
                                          std::unique_ptr<api::ProgressPrinter>& printer) {
  return [&io, &printer](const RunProgress& p) {
    if (!printer) printer = std::make_unique<api::ProgressPrinter>(io, "run " + QString::number(p.runId));
    if (p.maxEvaluations > 0)
      printer->update(p.evaluations, p.maxEvaluations);
    else if (p.maxSeconds > 0)
      printer->update(qint64(p.seconds), qint64(std::ceil(p.maxSeconds)));
    else
      printer->update(p.evaluations, 0);
  };
}

// ---- --mpi -------------------------------------------------------------------------------------

void addMpiOptions(Invocation& inv) {
  inv.parser.addOptions({
      {"mpi", "Spread the islands over the ranks of an MPI job (start with mpirun -np N or srun; "
              "rank 0 opens the project and prints, the others print nothing)."},
      {"mpi-timeout", "With --mpi: a rank silent this many seconds beyond the own epoch's duration "
                      "is lost and the run stops, resumable (default 30).", "S"},
  });
}

// Runs the job on this rank; rank 0 prints the outcome as a local run does. `loud` is the real
// output of a rank other than 0 (whose `inv` is silenced): only a lost rank 0 is reported there.
int mpiCommand(Invocation& inv, MpiJob job, api::CommandIO* loud) {
  if (inv.parser.isSet("mpi-timeout")) {
    bool ok = false;
    const double t = inv.parser.value("mpi-timeout").toDouble(&ok);
    if (!ok || !std::isfinite(t) || t <= 0)
      return inv.error("--mpi-timeout '" + s(inv.parser.value("mpi-timeout")) +
                       "' is not a positive number of seconds");
    job.timeoutSeconds = t;
  }
  std::unique_ptr<api::ProgressPrinter> printer;
  MpiOutcome o = runOverMpi(job, progressPrinter(inv.io, printer), [&](const std::string& line) {
    inv.io.err << q(line) << '\n';
    inv.io.err.flush();
  });
  if (printer) printer->finish();
  int rc = 0;
  if (!o.outcome.ok()) {
    rc = 1;
    if (o.rank == 0)
      inv.error(o.outcome.message());
    else if (loud != nullptr && !o.outcome.message().empty()) {
      loud->err << "error: " << q(o.outcome.message()) << '\n';
      loud->err.flush();
    }
  } else if (o.rank == 0) {
    rc = printOutcome(inv, *o.outcome, o.outcome->validationImages > 0);
  }
  endMpi(o.lost, o.notified, rc);
  return rc;
}

// A rank other than 0 of an MPI job prints nothing on stdout: its command works on a silenced
// CommandIO (the real one is kept for a lost rank 0).
struct QuietIO {
  QString out, err;
  QTextStream outStream{&out}, errStream{&err};
  api::CommandIO io;
  explicit QuietIO(const api::CommandIO& real) : io{outStream, errStream, real.json, false} {}
};
bool quietRank(const QStringList& args) { return args.contains("--mpi") && mpiLauncherRank() > 0; }

// ---- evolve run ------------------------------------------------------------------------------

int runCommandOn(const QStringList& args, api::CommandIO& io, api::CommandIO* loud);
int runCommand(const QStringList& args, api::CommandIO& io) {
  if (!quietRank(args)) return runCommandOn(args, io, nullptr);
  QuietIO quiet(io);
  return runCommandOn(args, quiet.io, &io);
}

int runCommandOn(const QStringList& args, api::CommandIO& io, api::CommandIO* loud) {
  Invocation inv(io, "run", "Evolves a CGP-IP filter for one class of a project, storing every "
                            "epoch (statistics, new bests, checkpoint) as it happens.");
  inv.positional("project", "The project file (*.handeye).", "PROJECT");
  // The engine's settings, their help and defaults come from cgp::settings().
  const cgp::EvolveParams defaults;
  for (const cgp::Setting& st : cgp::settings()) {
    QString help = q(st.help);
    help[0] = help[0].toUpper();
    help += " (default " + q(cgp::settingText(defaults, st));
    if (*st.paper) help += "; paper " + q(st.paper);
    help += ").";
    QString value = st.isChoice() ? q(st.choices.front()) : st.isInteger() ? "N" : "X";
    if (st.isChoice()) {
      value.clear();
      for (const char* c : st.choices) value += (value.isEmpty() ? "" : "|") + QString(c);
    }
    inv.parser.addOption({q(st.option), help, value});
  }
  inv.parser.addOptions({
      {"class", "Label class to learn (default: the only class that has masks).", "NAME"},
      {"working-size", "Evaluate at WxH instead of the images' size.", "WxH"},
      {"functions", "Comma-separated function subset (default: all).", "a,b,c"},
      {"allow-no-validation", "Allow a dataset without validation images."},
      {"memory-limit", "Budget for cached node images of all islands, e.g. 512M, 1G (default 768M, "
                       "0 = no limit); results do not depend on it.", "SIZE"},
  });
  addMpiOptions(inv);
  if (auto rc = inv.parse(args, 1, 1)) return *rc;
  const QString projectPath = inv.pos().at(0);

  RunRequest req;
  cgp::EvolveParams& p = req.params;
  for (const cgp::Setting& st : cgp::settings()) {
    if (!inv.parser.isSet(q(st.option))) continue;
    auto r = cgp::setSetting(p, st, s(inv.parser.value(q(st.option))));
    if (!r.ok()) return inv.error(r.message());
  }
  if (inv.parser.isSet("working-size")) {
    auto v = parseSize(s(inv.parser.value("working-size")));
    if (!v.ok()) return inv.error(v.message());
    p.workingSize = *v;
  }
  if (inv.parser.isSet("functions")) {
    for (const QString& f : inv.parser.value("functions").split(',', Qt::SkipEmptyParts))
      p.functions.push_back(s(f.trimmed()));
    if (p.functions.empty()) return inv.error("--functions names no function");
  }
  if (inv.parser.isSet("memory-limit")) {
    auto v = byteSize(s(inv.parser.value("memory-limit")));
    if (!v.ok()) return inv.error(v.message());
    p.memoryLimit = *v;
  }
  req.className = s(inv.parser.value("class"));
  req.allowNoValidation = inv.parser.isSet("allow-no-validation");
  if (inv.parser.isSet("mpi")) {
    MpiJob job;
    job.project = s(projectPath);
    job.request = req;
    return mpiCommand(inv, job, loud);
  }
  if (inv.parser.isSet("mpi-timeout")) return inv.error("--mpi-timeout needs --mpi");

  // Checked here so a missing file is never created by the open below.
  {
    auto opened = openProject(projectPath, true);
    if (!opened.ok()) return inv.error(opened.message());
  }
  RunController controller(s(projectPath));
  InterruptScope interrupt(controller);
  std::unique_ptr<api::ProgressPrinter> printer;
  auto outcome = controller.start(req, progressPrinter(io, printer));
  if (printer) printer->finish();
  if (!outcome.ok()) return inv.error(outcome.message());
  return printOutcome(inv, *outcome, outcome->validationImages > 0);
}

// ---- evolve resume ---------------------------------------------------------------------------

int resumeCommandOn(const QStringList& args, api::CommandIO& io, api::CommandIO* loud);
int resumeCommand(const QStringList& args, api::CommandIO& io) {
  if (!quietRank(args)) return resumeCommandOn(args, io, nullptr);
  QuietIO quiet(io);
  return resumeCommandOn(args, quiet.io, &io);
}

int resumeCommandOn(const QStringList& args, api::CommandIO& io, api::CommandIO* loud) {
  Invocation inv(io, "resume", "Continues a paused, stopped or interrupted run from its latest "
                               "checkpoint; the result equals an uninterrupted run (also on "
                               "another number of MPI ranks).");
  inv.positional("project", "The project file (*.handeye).", "PROJECT");
  inv.positional("run", "The run id (see evolve status).", "RUN");
  addMpiOptions(inv);
  if (auto rc = inv.parse(args, 2, 2)) return *rc;
  auto id = runIdArgument(inv.pos().at(1));
  if (!id.ok()) return inv.error(id.message());
  if (inv.parser.isSet("mpi")) {
    MpiJob job;
    job.project = s(inv.pos().at(0));
    job.resumeRun = *id;
    return mpiCommand(inv, job, loud);
  }
  if (inv.parser.isSet("mpi-timeout")) return inv.error("--mpi-timeout needs --mpi");
  {
    auto opened = openProject(inv.pos().at(0), true);
    if (!opened.ok()) return inv.error(opened.message());
    auto run = findRun(**opened, *id);
    if (!run.ok()) return inv.error(run.message());
  }
  RunController controller(s(inv.pos().at(0)));
  InterruptScope interrupt(controller);
  std::unique_ptr<api::ProgressPrinter> printer;
  auto outcome = controller.resume(*id, progressPrinter(io, printer));
  if (printer) printer->finish();
  if (!outcome.ok()) return inv.error(outcome.message());
  return printOutcome(inv, *outcome, outcome->validationImages > 0);
}

// ---- evolve status ---------------------------------------------------------------------------

struct RunFigures {
  std::int64_t generations = 0;
  std::int64_t evaluations = 0;
  std::int64_t statRows = 0;
  std::optional<project::BestRecord> best;
  std::int64_t bestCount = 0;
  std::optional<project::Checkpoint> checkpoint;
};

// A run evolved with --allow-no-validation has no validation figures (stored as 0): they are
// reported as "none" / null, never as "MCC 0.0000".
bool hasValidation(const project::RunRecord& r) {
  const json ds = json::parse(r.datasetJson, nullptr, false);
  return ds.is_object() && ds.value("validation", 0) > 0;
}

Result<RunFigures> figuresOf(project::Project& p, Id run) {
  RunFigures f;
  HANDEYE_TRY(stats, p.generationStats(run));
  f.statRows = std::int64_t(stats->size());
  for (const auto& st : *stats) {
    f.generations = std::max(f.generations, st.generation);
    f.evaluations = std::max(f.evaluations, st.evaluations);
  }
  HANDEYE_TRY(bests, p.bests(run));
  // New bests only: an ensemble's vote is stored as a row too (island cgp::kEnsembleIsland).
  f.bestCount = std::count_if(bests->begin(), bests->end(),
                              [](const project::BestRecord& b) { return b.island != cgp::kEnsembleIsland; });
  if (!bests->empty()) {
    HANDEYE_TRY(chosen, finalBestOfRun(p, run));
    f.best = *chosen;
  }
  HANDEYE_TRY(cp, p.latestCheckpoint(run));
  if (cp->has_value()) f.checkpoint = **cp;
  return f;
}

int statusCommand(const QStringList& args, api::CommandIO& io) {
  Invocation inv(io, "status", "Lists the runs of a project, or shows one run in detail.");
  inv.positional("project", "The project file (*.handeye).", "PROJECT");
  inv.positional("run", "A run id for the detail view.", "[RUN]");
  if (auto rc = inv.parse(args, 1, 2)) return *rc;
  auto opened = openProject(inv.pos().at(0), true);
  if (!opened.ok()) return inv.error(opened.message());
  project::Project& p = **opened;

  auto runJson = [&](const project::RunRecord& r, const RunFigures& f) {
    json j{{"run", r.id},
           {"status", r.status},
           {"class", r.className},
           {"seed", r.seed},
           {"engineVersion", r.engineVersion},
           {"created", r.created},
           {"updated", r.updated},
           {"generations", f.generations},
           {"evaluations", f.evaluations},
           {"bests", f.bestCount}};
    const bool validation = hasValidation(r);
    j["validation"] = validation;
    if (f.best)
      j["best"] = {{"generation", f.best->generation},
                   {"evaluations", f.best->evaluations},
                   {"trainFitness", f.best->trainFitness},
                   {"trainMcc", f.best->trainMcc},
                   {"trainIou", f.best->trainIou},
                   {"validationMcc", validation ? json(f.best->validationMcc) : json(nullptr)},
                   {"validationIou", validation ? json(f.best->validationIou) : json(nullptr)}};
    if (f.checkpoint)
      j["latestCheckpoint"] = {{"generation", f.checkpoint->generation},
                               {"evaluations", f.checkpoint->evaluations},
                               {"created", f.checkpoint->created}};
    return j;
  };

  if (inv.pos().size() == 1) {
    auto runs = p.runs();
    if (!runs.ok()) return inv.error(runs.message());
    json all = json::array();
    if (!io.json && runs->empty()) io.out << "no runs in '" << inv.pos().at(0) << "'\n";
    for (const auto& r : *runs) {
      auto f = figuresOf(p, r.id);
      if (!f.ok()) return inv.error(f.message());
      if (io.json) {
        all.push_back(runJson(r, *f));
        continue;
      }
      io.out << "run " << r.id << "  " << q(r.status).leftJustified(8) << "  " << q(r.className)
             << "  seed " << r.seed << "  generations " << f->generations << "  evaluations "
             << f->evaluations;
      if (f->best) {
        io.out << "  train MCC " << QString::number(f->best->trainMcc, 'f', 4);
        if (hasValidation(r))
          io.out << "  validation MCC " << QString::number(f->best->validationMcc, 'f', 4);
        else
          io.out << "  validation: none";
      }
      io.out << "  " << q(r.created) << '\n';
    }
    if (io.json) io.out << q(json{{"ok", true}, {"runs", all}}.dump()) << '\n';
    io.out.flush();
    return 0;
  }

  auto id = runIdArgument(inv.pos().at(1));
  if (!id.ok()) return inv.error(id.message());
  auto run = findRun(p, *id);
  if (!run.ok()) return inv.error(run.message());
  auto f = figuresOf(p, *id);
  if (!f.ok()) return inv.error(f.message());
  if (io.json) {
    json j = runJson(*run, *f);
    j["ok"] = true;
    j["settings"] = json::parse(run->settingsJson, nullptr, false);
    json ds = json::parse(run->datasetJson, nullptr, false);
    if (!ds.is_discarded())
      j["dataset"] = {{"train", ds.value("train", 0)}, {"validation", ds.value("validation", 0)}};
    j["result"] = run->resultJson.empty() ? json(nullptr)
                                          : json::parse(run->resultJson, nullptr, false);
    io.out << q(j.dump()) << '\n';
    io.out.flush();
    return 0;
  }
  const json settings = json::parse(run->settingsJson, nullptr, false);
  const json ds = json::parse(run->datasetJson, nullptr, false);
  io.out << "run " << run->id << '\n';
  io.out << "  status:          " << q(run->status) << '\n';
  io.out << "  class:           " << q(run->className) << '\n';
  io.out << "  seed:            " << run->seed << '\n';
  io.out << "  engine version:  " << q(run->engineVersion) << '\n';
  io.out << "  created:         " << q(run->created) << "  updated " << q(run->updated) << '\n';
  if (!settings.is_discarded() && settings.is_object())
    io.out << "  settings:        " << q(settings.dump()) << '\n';
  if (!ds.is_discarded() && ds.is_object())
    io.out << "  dataset:         " << ds.value("train", 0) << " training, "
           << ds.value("validation", 0) << " validation images\n";
  io.out << "  generations:     " << f->generations << '\n';
  io.out << "  evaluations:     " << f->evaluations << '\n';
  io.out << "  statistics rows: " << f->statRows << '\n';
  io.out << "  new bests:       " << f->bestCount << '\n';
  if (f->best) {
    const std::string selection = settings.is_object() ? settings.value("selection", "train") : "train";
    auto params = cgp::paramsFromJson(run->settingsJson);
    const int groups = params.ok() ? cgp::groupCount(*params) : 1;
    const bool byValidation = selection == "validation" && hasValidation(*run);
    const std::string chosen = byValidation ? " (the new best with the highest validation MCC" : " (the last new best";
    std::string why = chosen + ")";
    const bool folds = runValidatesOutOfFold(run->settingsJson);
    const bool finalRow = f->best->island == cgp::kEnsembleIsland;
    const bool vote = finalRow && groups > 1;
    auto genome = cgp::fromJson(f->best->genomeJson);
    const bool objects = genome.ok() && genome->objects.active();
    if (vote)
      why = " (the majority vote of the final filters of " + std::to_string(groups) + " groups" +
            (folds ? ", each trained on the labelled images but its own fold)" : ")");
    else if (finalRow)
      why = chosen + ", with its object filter)";
    else if (groups > 1)
      why = chosen + " of any group: the groups' vote is stored when the run ends)";
    io.out << "  final filter:    fitness " << QString::number(f->best->trainFitness, 'f', 4)
           << " at generation " << f->best->generation << why.c_str() << '\n';
    if (objects)
      io.out << "  object filter:   keeps components with " << cgp::describeObjects(genome->objects).c_str()
             << " (learnt on the training images)\n";
    io.out << "  training MCC     " << QString::number(f->best->trainMcc, 'f', 4) << "  IoU "
           << QString::number(f->best->trainIou, 'f', 4) << '\n';
    if (hasValidation(*run))
      io.out << "  validation MCC   " << QString::number(f->best->validationMcc, 'f', 4)
             << "  IoU " << QString::number(f->best->validationIou, 'f', 4)
             << (vote && folds ? "  (out of fold: each group's filter on its own fold)" : "") << '\n';
  }
  if (!hasValidation(*run)) io.out << "  validation:      none\n";
  if (f->checkpoint)
    io.out << "  checkpoint:      generation " << f->checkpoint->generation << ", "
           << f->checkpoint->evaluations << " evaluations, " << q(f->checkpoint->created)
           << '\n';
  else
    io.out << "  checkpoint:      none\n";
  if (!run->resultJson.empty()) io.out << "  result:          " << q(run->resultJson) << '\n';
  io.out.flush();
  return 0;
}

// ---- evolve export / graph / apply -----------------------------------------------------------

int exportCommand(const QStringList& args, api::CommandIO& io) {
  Invocation inv(io, "export", "Exports the best filter of a run as a standalone C++ folder "
                               "(filter.cpp, cgpruntime, main.cpp, CMakeLists.txt) and stores it "
                               "as an artefact.");
  inv.positional("project", "The project file (*.handeye).", "PROJECT");
  inv.positional("run", "The run id.", "RUN");
  inv.parser.addOption({"out", "Output folder (must be new, empty or an earlier export).", "DIR"});
  inv.parser.addOption({"name", "Name of the exported filter (default run<id>_<class>).", "NAME"});
  if (auto rc = inv.parse(args, 2, 2)) return *rc;
  if (!inv.parser.isSet("out")) return inv.error("missing --out DIR");
  auto id = runIdArgument(inv.pos().at(1));
  if (!id.ok()) return inv.error(id.message());
  {
    auto opened = openProject(inv.pos().at(0), true);
    if (!opened.ok()) return inv.error(opened.message());
  }
  auto opened = openProject(inv.pos().at(0), false);
  if (!opened.ok()) return inv.error(opened.message());
  auto r = exportRun(**opened, *id, s(inv.parser.value("out")), s(inv.parser.value("name")));
  if (!r.ok()) return inv.error(r.message());
  if (io.json) {
    json files = r->files;
    io.out << q(json{{"ok", true}, {"run", *id}, {"dir", r->dir.string()}, {"files", files},
                     {"artefact", r->artefactId}}
                    .dump())
           << '\n';
  } else {
    io.out << "exported run " << *id << " to " << q(r->dir.string()) << " (" << r->files.size()
           << " files, artefact " << r->artefactId << ")\n";
    // Quoted for the shell when needed, so the line can be pasted as it is.
    auto shell = [](const std::string& path) {
      if (path.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789/._-+") ==
          std::string::npos)
        return q(path);
      std::string quoted = "'";
      for (char c : path) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
      return q(quoted + "'");
    };
    const std::string dir = r->dir.string(), build = (r->dir / "build").string();
    io.out << "build it with: cmake -S " << shell(dir) << " -B " << shell(build) << " && cmake --build "
           << shell(build) << "\n";
  }
  io.out.flush();
  return 0;
}

int graphCommand(const QStringList& args, api::CommandIO& io) {
  Invocation inv(io, "graph", "Draws the active graph of a run's best genome (Fig. 9) with a "
                              "thumbnail of every node's output on one image.");
  inv.positional("project", "The project file (*.handeye).", "PROJECT");
  inv.positional("run", "The run id.", "RUN");
  inv.parser.addOption({"out", "Output file: .svg, .png or .dot.", "FILE"});
  inv.parser.addOption({"image", "Project image shown in the thumbnails (default: the first "
                                 "training image of the run).", "NAME"});
  if (auto rc = inv.parse(args, 2, 2)) return *rc;
  if (!inv.parser.isSet("out")) return inv.error("missing --out FILE.svg|png|dot");
  auto id = runIdArgument(inv.pos().at(1));
  if (!id.ok()) return inv.error(id.message());
  auto opened = openProject(inv.pos().at(0), true);
  if (!opened.ok()) return inv.error(opened.message());
  auto r = graphOfRun(**opened, *id, s(inv.parser.value("out")), s(inv.parser.value("image")));
  if (!r.ok()) return inv.error(r.message());
  if (io.json)
    io.out << q(json{{"ok", true}, {"run", *id}, {"out", s(inv.parser.value("out"))},
                     {"image", *r}}
                    .dump())
           << '\n';
  else
    io.out << "wrote " << inv.parser.value("out") << " (thumbnails of '" << q(*r) << "')\n";
  io.out.flush();
  return 0;
}

int applyCommand(const QStringList& args, api::CommandIO& io) {
  Invocation inv(io, "apply", "Applies a run's best filter (or a genome JSON file) to images; "
                              "writes <stem>.png masks and <stem>_overlay.png (Fig. 5 colours) "
                              "where a ground truth exists, and prints the MCC and the objects "
                              "found and false, per image and pooled.");
  inv.positional("project", "The project file (*.handeye).", "PROJECT");
  inv.positional("source", "A run id or a genome JSON file.", "RUN|GENOME.json");
  inv.positional("images", "Image files or project image names.", "IMAGES...");
  inv.parser.addOption({"out", "Output folder (created when missing).", "DIR"});
  if (auto rc = inv.parse(args, 3, -1)) return *rc;
  if (!inv.parser.isSet("out")) return inv.error("missing --out DIR");
  auto opened = openProject(inv.pos().at(0), true);
  if (!opened.ok()) return inv.error(opened.message());
  std::vector<std::string> images;
  for (int i = 2; i < inv.pos().size(); ++i) images.push_back(s(inv.pos().at(i)));
  ApplySource src;
  const QString source = inv.pos().at(1);
  bool isNumber = false;
  source.toLongLong(&isNumber);
  if (isNumber) {
    auto id = runIdArgument(source);
    if (!id.ok()) return inv.error(id.message());
    src.runId = *id;
  } else {
    src.genomeFile = s(source);
  }
  auto r = applyToImages(**opened, src, images, s(inv.parser.value("out")));
  if (!r.ok()) return inv.error(r.message());
  // The images with a ground truth together: pixels pooled (as evolution's fitness counts them)
  // and their objects, to tell missed objects from false ones from boundaries.
  imaging::ObjectErrors all;
  int withTruth = 0;
  for (const auto& it : *r)
    if (!it.overlayFile.empty()) {
      all += it.objects;
      ++withTruth;
    }
  auto f4 = [](double v) { return QString::number(v, 'f', 4); };
  if (io.json) {
    json items = json::array();
    for (const auto& it : *r) {
      json j{{"image", it.image}, {"mask", it.maskFile.string()}, {"foreground", it.foreground}};
      if (!it.overlayFile.empty()) {
        j["overlay"] = it.overlayFile.string();
        j["mcc"] = it.mcc;
        j["iou"] = it.iou;
        j["objects"] = {{"truth", it.objects.truthObjects}, {"missed", it.objects.missedObjects},
                        {"predicted", it.objects.predictedObjects}, {"false", it.objects.falseObjects}};
      }
      items.push_back(j);
    }
    json out{{"ok", true}, {"images", items}};
    if (withTruth > 0)
      out["withTruth"] = {{"images", withTruth},
                          {"mcc", imaging::mcc(all.pixels)},
                          {"iou", imaging::iou(all.pixels)},
                          {"truthObjects", all.truthObjects},
                          {"missedObjects", all.missedObjects},
                          {"predictedObjects", all.predictedObjects},
                          {"falseObjects", all.falseObjects},
                          {"mccWithoutFalseObjects", imaging::mcc(all.withoutFalse)},
                          {"mccBoundariesOnly", imaging::mcc(all.boundariesOnly)}};
    io.out << q(out.dump()) << '\n';
  } else {
    for (const auto& it : *r) {
      io.out << q(it.image) << " -> " << q(it.maskFile.string());
      if (!it.overlayFile.empty())
        io.out << ", " << q(it.overlayFile.string()) << "  MCC " << f4(it.mcc) << "  IoU " << f4(it.iou)
               << "  objects found " << it.objects.foundObjects() << "/"
               << it.objects.truthObjects << ", false " << it.objects.falseObjects;
      io.out << '\n';
    }
    if (withTruth > 0)
      io.out << withTruth << (withTruth == 1 ? " image" : " images") << " with a ground truth, pooled: MCC "
             << f4(imaging::mcc(all.pixels)) << "  IoU " << f4(imaging::iou(all.pixels)) << "  objects found "
             << all.foundObjects() << "/" << all.truthObjects << ", false "
             << all.falseObjects << " of " << all.predictedObjects << "\n"
             << "  MCC without the false objects " << f4(imaging::mcc(all.withoutFalse))
             << ", with the missed objects found too " << f4(imaging::mcc(all.boundariesOnly))
             << " (what is left: the objects' boundaries)\n";
  }
  io.out.flush();
  return 0;
}

}  // namespace

QList<api::Command> evolveCommands() {
  return {
      {"evolve", "run", "Evolve a CGP-IP filter for a class of a project", runCommand},
      {"evolve", "status", "List runs, or show one run in detail", statusCommand},
      {"evolve", "resume", "Continue a paused, stopped or interrupted run from its checkpoint",
       resumeCommand},
      {"evolve", "export", "Export a run's best filter as standalone C++", exportCommand},
      {"evolve", "graph", "Draw a run's best filter as a graph (svg, png, dot)", graphCommand},
      {"evolve", "apply", "Apply a run's best filter to images", applyCommand},
  };
}

}  // namespace handeye::evolution
