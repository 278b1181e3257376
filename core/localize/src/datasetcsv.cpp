// Reading a localization dataset from a CSV file (`locate import`): the header names v0..v12
// and p0..p2 in any order, optionally split and point.

#include <handeye/common/csv.h>
#include <handeye/localize/features.h>

#include <cmath>
#include <string>
#include <vector>

namespace handeye::localize {

Result<Dataset> readDatasetCsv(const std::filesystem::path& file, const std::string& kind, int imageWidth,
                               int imageHeight) {
  if (!kind.empty() && kind != "table" && kind != "3d") return fail("--kind '" + kind + "' is not table or 3d");
  const std::string what = "CSV '" + file.string() + "'";
  HANDEYE_TRY(opened, csv::Table::open(file, what, csv::Table::Places::RowsAndLines));
  csv::Table& table = opened.value();
  std::vector<std::string> needed(featureNames().begin(), featureNames().end());
  needed.insert(needed.end(), targetNames().begin(), targetNames().end());
  HANDEYE_TRY(named, table.require(needed, "(the header must name v0..v12 and p0..p2)"));
  Dataset d;
  d.name = file.stem().string();
  d.imageWidth = imageWidth;
  d.imageHeight = imageHeight;
  while (true) {
    HANDEYE_TRY(more, table.next());
    if (!more.value()) break;
    Sample s;
    for (int k = 0; k < kFeatures; ++k) {
      HANDEYE_TRY(v, table.number(featureNames()[k]));
      s.v[k] = v.value();
    }
    for (int k = 0; k < kTargets; ++k) {
      HANDEYE_TRY(v, table.number(targetNames()[k]));
      s.p[k] = v.value();
    }
    if (table.has("split")) {
      auto split = parseSplit(table.text("split"));
      if (!split) return fail(table.where() + ": " + split.message());
      s.split = split.value();
    }
    if (table.has("point") && !table.text("point").empty()) {
      HANDEYE_TRY(point, table.integer("point", 0, 1000000000, "a reference-point number"));
      s.point = static_cast<int>(point.value());
    }
    d.rows.push_back(std::move(s));
  }
  if (d.rows.empty()) return fail(what + " has a header but no data rows: the dataset would be empty");
  // Duplicates and values outside the limits, named by CSV row.
  std::vector<Sample> checked = d.rows;
  if (auto ok = checkRows(checked, d.limits()); !ok) return fail(what + " " + ok.message());
  if (kind.empty()) {
    bool flat = true;
    for (const Sample& s : d.rows) flat = flat && s.p[2] == d.rows.front().p[2];
    d.kind = flat ? "table" : "3d";
  } else {
    d.kind = kind;
  }
  return d;
}

}  // namespace handeye::localize
