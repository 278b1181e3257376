#include <handeye/localize/features.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <random>

namespace handeye::localize {

const std::array<const char*, kFeatures>& featureNames() {
  static const std::array<const char*, kFeatures> names = {
      "v0", "v1", "v2", "v3", "v4", "v5", "v6", "v7", "v8", "v9", "v10", "v11", "v12"};
  return names;
}

const std::array<const char*, kTargets>& targetNames() {
  static const std::array<const char*, kTargets> names = {"p0", "p1", "p2"};
  return names;
}

const std::array<const char*, kFeatures>& featureLabels() {
  static const std::array<const char*, kFeatures> labels = {
      "left image x (px)",       "left image y (px)",     "right image x (px)",
      "right image y (px)",      "neck 0 / pitch (deg)",  "neck 1 / roll (deg)",
      "neck 2 / yaw (deg)",      "eyes 3 / tilt (deg)",   "eyes 4 / version (deg)",
      "eyes 5 / vergence (deg)", "torso 0 / yaw (deg)",   "torso 1 / roll (deg)",
      "torso 2 / pitch (deg)"};
  return labels;
}

const char* splitName(Split s) {
  switch (s) {
    case Split::Train: return "train";
    case Split::Test: return "test";
    case Split::Relative: return "relative";
    case Split::Unassigned: break;
  }
  return "";
}

Result<Split> parseSplit(const std::string& text) {
  if (text.empty()) return Split::Unassigned;
  if (text == "train") return Split::Train;
  if (text == "test") return Split::Test;
  if (text == "relative") return Split::Relative;
  return fail("split '" + text + "' is not train, test or relative");
}

FeatureLimits FeatureLimits::table1(int w, int h) {
  FeatureLimits l;
  // Table 1 (paper 002): image limits are the image size; the paper's images were 640x480.
  l.min = {0, 0, 0, 0, -25, -25, -10, -20, -15, 0, -20, -20, 0};
  l.max = {double(w), double(h), double(w), double(h), 25, 25, 10, 20, 15, 5, 20, 20, 50};
  return l;
}

bool FeatureLimits::contains(const Features& v) const {
  for (int i = 0; i < kFeatures; ++i)
    if (v[i] < min[i] || v[i] > max[i]) return false;
  return true;
}

Features FeatureLimits::scale(const Features& v) const {
  Features s;
  for (int i = 0; i < kFeatures; ++i) s[i] = 2.0 * (v[i] - min[i]) / (max[i] - min[i]) - 1.0;
  return s;
}

Result<void> checkRows(std::vector<Sample>& rows, const FeatureLimits& limits, int first) {
  std::map<std::vector<double>, int> seen;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    Sample& r = rows[i];
    const int number = first + int(i);
    if (!r.rejection.empty()) continue;
    for (int k = 0; k < kFeatures; ++k)
      if (!std::isfinite(r.v[k]))
        return fail("row " + std::to_string(number) + ": " + featureNames()[k] +
                    " is not a finite number");
    for (int k = 0; k < kTargets; ++k)
      if (!std::isfinite(r.p[k]))
        return fail("row " + std::to_string(number) + ": " + targetNames()[k] +
                    " is not a finite number");
    std::vector<double> key(r.v.begin(), r.v.end());
    key.insert(key.end(), r.p.begin(), r.p.end());
    auto [it, inserted] = seen.emplace(std::move(key), number);
    if (!inserted)
      return fail("row " + std::to_string(number) + " duplicates row " + std::to_string(it->second));
    if (limits.contains(r.v)) r.flags &= ~std::uint32_t(kOutsideLimits);
    else r.flags |= kOutsideLimits;
  }
  return success();
}

void assignSplit(std::vector<Sample>& rows, std::uint64_t seed, double testFraction) {
  std::vector<int> free;
  for (std::size_t i = 0; i < rows.size(); ++i)
    if (rows[i].rejection.empty() && rows[i].split == Split::Unassigned) free.push_back(int(i));
  std::mt19937_64 rng(seed);
  std::shuffle(free.begin(), free.end(), rng);
  const std::size_t nTest = std::size_t(std::lround(testFraction * double(free.size())));
  for (std::size_t k = 0; k < free.size(); ++k)
    rows[free[k]].split = k < nTest ? Split::Test : Split::Train;
}

std::vector<int> rowsOf(const std::vector<Sample>& rows, Split split) {
  std::vector<int> out;
  for (std::size_t i = 0; i < rows.size(); ++i)
    if (rows[i].rejection.empty() && rows[i].split == split) out.push_back(int(i));
  return out;
}

}  // namespace handeye::localize
