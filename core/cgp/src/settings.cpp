// The settings table. A new setting is one line here plus its field in EvolveParams.
#include <handeye/cgp/settings.h>

#include <handeye/common/numbers.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <type_traits>

namespace handeye::cgp {
namespace {

using P = EvolveParams;
constexpr double kBig = 1.8446744073709552e19;  // what an uint64 seed can hold

std::string number(double v) {
  // The shortest text that reads back to v.
  for (int digits = 1; digits <= 17; ++digits) {
    const std::string shortText = numbers::general(v, digits);
    if (numbers::strtod(shortText.c_str(), nullptr) == v) return shortText;
  }
  return numbers::general(v, 17);
}

}  // namespace

const std::vector<Setting>& settings() {
  // Table II / III.C of paper 000 give the "paper" column.
  static const std::vector<Setting> table = {
      {"islands", "islands", "Islands", &P::islands, 1, 1024, {},
       "separate populations, synchronised every sync-interval generations", "8"},
      {"nodes", "nodes", "Nodes", &P::nodes, 1, 10000, {}, "genome length in nodes", "50"},
      {"offspring", "offspring", "Offspring", &P::offspring, 1, 1000, {},
       "offspring per generation (the lambda of 1+lambda)", "4"},
      {"mutation", "mutation", "Mutation", &P::mutation, 0, 0, {"single-active", "point"},
       "single-active: redraw genes until one the active graph reads changed; point: "
       "mutation-rate of all genes", "point"},
      {"mutationRate", "mutation-rate", "Mutation rate", &P::mutationRate, 1e-9, 1, {},
       "share of all genes redrawn per offspring by point mutation", "0.1"},
      {"p0RedrawRate", "p0-redraw-rate", "p0 redraw rate", &P::p0RedrawRate, 0, 1, {},
       "probability that a mutated p0 is redrawn in [-16, 16] instead of nudged by [-2, 2]", "0"},
      {"threshold", "threshold", "Threshold", &P::threshold, 0, 0, {"auto", "gene"},
       "auto: the cut of the output with the best training MCC; gene: an evolved gene in [0, 255]",
       "gene"},
      {"thresholdMutationRate", "threshold-mutation-rate", "Threshold mutation",
       &P::thresholdMutationRate, 0, 1, {}, "probability that the threshold gene is redrawn", "0.01"},
      {"migration", "migration", "Migration", &P::migration, 0, 0, {"ring", "best-to-worst", "best-to-all"},
       "ring: island i adopts island i-1's parent; best-to-worst: the best replaces the worst "
       "island; best-to-all: every worse island adopts the best", "best-to-all"},
      {"migrationMargin", "migration-margin", "Migration margin", &P::migrationMargin, 0, 1, {},
       "an island adopts a migrant only when worse by more than this fitness", "0"},
      {"screening", "screening", "Screening", &P::screening, 0, 0, {"exact", "off"},
       "exact: stop scoring an offspring once it cannot reach its parent (same run, less work); "
       "off: score every image", "off"},
      {"selection", "selection", "Final filter", &P::selection, 0, 0, {"validation", "train"},
       "validation: of the new bests, the one with the best validation MCC; train: the last "
       "(best training fitness)", "train"},
      {"fitness", "fitness", "Fitness", &P::fitness, 0, 0, {"pooled", "per-image"},
       "pooled: 1 - |MCC| of all pixels together; per-image: 1 - |mean of each image's MCC| (every "
       "image counts the same; no screening with the automatic threshold)", "pooled"},
      {"ensemble", "ensemble", "Ensemble", &P::ensemble, 1, 64, {},
       "independent groups of islands (at most one per island); the final filter is the majority "
       "vote of their filters (1 = one group: the final filter is a new best)", "1"},
      {"groupData", "group-data", "Group data", &P::groupData, 0, 0, {"shared", "folds"},
       "shared: every group trains on the training images and chooses on the validation images; "
       "folds: the labelled images are split into one fold per group, each group chooses on its "
       "fold and trains on the others", "shared"},
      {"objects", "objects", "Object filter", &P::objects, 0, 0, {"shape", "off"},
       "shape: the final filter keeps only the connected components whose area, width and "
       "elongation lie in intervals learnt on the training images (not with --group-data folds); "
       "off: every component", "off"},
      {"objectMargin", "object-margin", "Object margin", &P::objectMargin, 0, 1000, {},
       "where the training images leave a side of an object filter's interval open, it closes "
       "this factor beyond the objects kept (the area: its square); 0 = open", ""},
      {"objectGrowth", "object-growth", "Object growth", &P::objectGrowth, 0, 16, {},
       "the object filter then grows or shrinks what it keeps by up to this many pixels, the "
       "growth with the best training MCC (0 = never)", ""},
      {"subset", "subset", "Image subset", &P::subset, 0, 1000000, {},
       "each island searches each epoch on this many training images, drawn afresh per island and "
       "epoch; new bests are scored on all (0 = all images)", ""},
      {"subsetDraw", "subset-draw", "Subset draw", &P::subsetDraw, 0, 0, {"hard", "uniform"},
       "hard: images drawn in proportion to the shared best's error on them; uniform: alike", ""},
      {"syncInterval", "sync-interval", "Sync interval", &P::syncInterval, 1, 1000000, {},
       "generations between island synchronisations", "10"},
      {"seed", "seed", "Seed", &P::seed, 0, kBig, {}, "random seed: the same seed and settings give the same run",
       ""},
      {"maxEvaluations", "max-evaluations", "Max evaluations", &P::maxEvaluations, 0, kBig, {},
       "stop after this many evaluations (0 = no limit)", ""},
      {"maxSeconds", "max-seconds", "Max seconds", &P::maxSeconds, 0, 1e9, {},
       "stop after this many seconds (0 = no limit; breaks reproducibility)", ""},
      {"targetFitness", "target-fitness", "Target fitness", &P::targetFitness, -1, 1, {},
       "stop when the best training fitness 1 - |MCC| (with an ensemble: the vote's) is at most this", ""},
      {"threads", "threads", "Threads", &P::threads, 0, 1024, {},
       "worker threads (0 = all cores); results do not depend on it", ""},
  };
  return table;
}

const Setting* findSetting(const std::string& name) {
  for (const Setting& s : settings())
    if (name == s.key || name == s.option) return &s;
  return nullptr;
}

std::string settingText(const EvolveParams& p, const Setting& s) {
  return std::visit(
      [&](auto member) -> std::string {
        const auto& v = p.*member;
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, std::string>)
          return v;
        else if constexpr (std::is_same_v<T, double>)
          return number(v);
        else
          return std::to_string(v);
      },
      s.field);
}

Result<void> setSetting(EvolveParams& p, const Setting& s, const std::string& text) {
  const std::string what = std::string("--") + s.option + " '" + text + "'";
  return std::visit(
      [&](auto member) -> Result<void> {
        auto& v = p.*member;
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, std::string>) {
          std::string list;
          for (const char* c : s.choices) {
            if (text == c) {
              v = text;
              return success();
            }
            list += (list.empty() ? "" : ", ") + std::string(c);
          }
          return fail(what + " is not one of " + list);
        } else if constexpr (!std::is_same_v<T, double>) {
          T i{};
          const char* end = text.data() + text.size();
          auto [ptr, ec] = std::from_chars(text.data(), end, i);
          if (ec == std::errc::result_out_of_range)
            return fail(what + " is outside [" + number(s.min) + ", " + number(s.max) + "]");
          if (ec != std::errc() || ptr != end) return fail(what + " is not an integer");
          if (!(static_cast<double>(i) >= s.min && static_cast<double>(i) <= s.max))
            return fail(what + " is outside [" + number(s.min) + ", " + number(s.max) + "]");
          v = i;
          return success();
        } else {
          double d = 0;
          const char* end = text.data() + text.size();
          auto [ptr, ec] = std::from_chars(text.data(), end, d);
          if (ec != std::errc() || ptr != end || !std::isfinite(d))
            return fail(what + " is not a number");
          if (!(d >= s.min && d <= s.max))
            return fail(what + " is outside [" + number(s.min) + ", " + number(s.max) + "]");
          v = static_cast<T>(d);
          return success();
        }
      },
      s.field);
}

Result<void> checkSettings(const EvolveParams& p) {
  for (const Setting& s : settings()) {
    const std::string value = settingText(p, s);
    if (s.isChoice()) {
      bool ok = false;
      std::string list;
      for (const char* c : s.choices) {
        ok = ok || value == c;
        list += (list.empty() ? "" : ", ") + std::string(c);
      }
      if (!ok) return fail(std::string(s.key) + " '" + value + "' is not one of " + list);
      continue;
    }
    const double v = std::visit(
        [&](auto member) -> double {
          if constexpr (std::is_same_v<std::decay_t<decltype(p.*member)>, std::string>)
            return 0.0;
          else
            return static_cast<double>(p.*member);
        },
        s.field);
    if (!(v >= s.min && v <= s.max))
      return fail(std::string(s.key) + " = " + value + " is outside [" + number(s.min) + ", " + number(s.max) + "]");
  }
  return success();
}

}  // namespace handeye::cgp
