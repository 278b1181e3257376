// Reading and writing the recording folder layout (recording.h).

#include <handeye/mesh/recording.h>

#include <handeye/common/csv.h>
#include <handeye/common/numbers.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>

namespace handeye::mesh {

namespace fs = std::filesystem;

namespace {

std::string quoted(const fs::path& p) { return "'" + p.string() + "'"; }



std::string fmt(double v, int digits) { return numbers::fixed(v, digits); }

Result<cv::Mat> readPng(const fs::path& file, int flags, const std::string& what) {
  if (!fs::exists(file)) return fail(what + " " + quoted(file) + " does not exist");
  cv::Mat m;
  try {
    m = cv::imread(file.string(), flags);
  } catch (const cv::Exception& e) {
    return fail(what + " " + quoted(file) + " cannot be read: " + e.msg);
  }
  if (m.empty()) return fail(what + " " + quoted(file) + " is not a readable image");
  return m;
}

// The rows of a CSV file with `columns` (any order, others ignored) as numbers, nan and inf
// included (a ToF zone without a reading); the callers check the values they use.
Result<std::vector<std::vector<double>>> readTable(const fs::path& file,
                                                   const std::vector<std::string>& columns,
                                                   std::vector<int>* lineNumbers) {
  HANDEYE_TRY(opened, csv::Table::open(file, quoted(file)));
  csv::Table& table = opened.value();
  HANDEYE_TRY(named, table.require(columns, "(header: " + columns.front() + "," + columns[1] + ",...)"));
  std::vector<std::vector<double>> rows;
  while (true) {
    HANDEYE_TRY(more, table.next());
    if (!more.value()) break;
    std::vector<double> row(columns.size());
    for (std::size_t c = 0; c < columns.size(); ++c) {
      HANDEYE_TRY(v, table.number(columns[c], false));
      row[c] = v.value();
    }
    rows.push_back(row);
    if (lineNumbers) lineNumbers->push_back(table.line());
  }
  return rows;
}

Result<Eigen::Quaterniond> quaternion(const std::vector<double>& row, int at, const fs::path& file,
                                      int lineNo, const std::string& what) {
  const Eigen::Quaterniond q(row[at], row[at + 1], row[at + 2], row[at + 3]);
  const double n = q.coeffs().norm();
  if (!std::isfinite(n) || std::abs(n - 1.0) > 1e-3)
    return fail(quoted(file) + " line " + std::to_string(lineNo) + " (" + what +
                "): quaternion has length " + fmt(n, 3) + ", expected 1");
  return q.normalized();
}

std::string viewFile(int k) { return "view_" + std::to_string(k) + ".png"; }

}  // namespace

std::vector<std::string> viewsCsvColumns() {
  std::vector<std::string> c{"view", "qw", "qx", "qy", "qz", "fx", "fy", "cx", "cy"};
  for (int j = 0; j < 8; ++j)
    for (int i = 0; i < 8; ++i) c.push_back("d" + std::to_string(j) + std::to_string(i));
  return c;
}

ViewInput viewInput(const RecordedView& v) {
  ViewInput in;
  in.index = v.index;
  in.mask = v.mask;
  in.orientation = v.orientation;
  in.intrinsics = v.intrinsics;
  in.depth = v.depth;
  return in;
}

Result<Recording> readRecording(const fs::path& dirIn) {
  const fs::path dir = dirIn.has_filename() ? dirIn : dirIn.parent_path();
  if (!fs::is_directory(dir)) return fail("recording folder " + quoted(dir) + " does not exist");
  Recording rec;
  rec.name = dir.filename().string();
  const fs::path csv = dir / "views.csv";
  if (!fs::exists(csv)) return fail(quoted(dir) + " has no views.csv, so it is not a recording");
  std::vector<int> lines;
  HANDEYE_TRY(rows, readTable(csv, viewsCsvColumns(), &lines));
  if (rows->empty()) return fail(quoted(csv) + " has no views");
  std::set<int> seen;
  for (std::size_t r = 0; r < rows->size(); ++r) {
    const auto& row = (*rows)[r];
    RecordedView v;
    if (row[0] != std::floor(row[0]) || row[0] < 0 || row[0] > 1e6)
      return fail(quoted(csv) + " line " + std::to_string(lines[r]) + ": view '" + numbers::general(row[0]) +
                  "' is not a view number");
    v.index = int(row[0]);
    if (!seen.insert(v.index).second)
      return fail(quoted(csv) + " line " + std::to_string(lines[r]) + ": view " +
                  std::to_string(v.index) + " appears twice");
    HANDEYE_TRY(q, quaternion(row, 1, csv, lines[r], "view " + std::to_string(v.index)));
    v.orientation = *q;
    v.intrinsics = {row[5], row[6], row[7], row[8]};
    if (!(v.intrinsics.fx > 0 && v.intrinsics.fy > 0 && std::isfinite(v.intrinsics.fx) &&
          std::isfinite(v.intrinsics.fy) && std::isfinite(v.intrinsics.cx) && std::isfinite(v.intrinsics.cy)))
      return fail(quoted(csv) + " line " + std::to_string(lines[r]) +
                  ": fx, fy must be positive and fx, fy, cx, cy finite");
    for (int z = 0; z < 64; ++z) v.depth[z] = row[9 + z];
    HANDEYE_TRY(image, readPng(dir / "images" / viewFile(v.index), cv::IMREAD_COLOR, "image"));
    HANDEYE_TRY(mask, readPng(dir / "masks" / viewFile(v.index), cv::IMREAD_GRAYSCALE, "mask"));
    if (mask->size() != image->size())
      return fail("mask " + quoted(dir / "masks" / viewFile(v.index)) + " is " +
                  std::to_string(mask->cols) + "x" + std::to_string(mask->rows) + " but its image is " +
                  std::to_string(image->cols) + "x" + std::to_string(image->rows));
    v.image = *image;
    v.mask = *mask > 0;
    const fs::path gt = dir / "gt_masks" / viewFile(v.index);
    if (fs::exists(gt)) {
      HANDEYE_TRY(g, readPng(gt, cv::IMREAD_GRAYSCALE, "ground-truth mask"));
      if (g->size() != image->size())
        return fail("ground-truth mask " + quoted(gt) + " differs in size from its image");
      v.gtMask = *g > 0;
    }
    rec.views.push_back(std::move(v));
  }
  const fs::path xyz = dir / "ground_truth.xyz";
  if (fs::exists(xyz)) {
    std::ifstream in(xyz);
    std::string line;
    int lineNo = 0;
    while (std::getline(in, line)) {
      ++lineNo;
      if (line.find_first_not_of(" \r\t") == std::string::npos || line[0] == '#') continue;
      std::istringstream ss(line);
      double x, y, z;
      if (!(ss >> x >> y >> z) || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
        return fail(quoted(xyz) + " line " + std::to_string(lineNo) + " is not 'x y z' in mm");
      rec.groundTruth.emplace_back(x, y, z);
    }
  }
  const fs::path approach = dir / "approach.csv";
  if (fs::exists(approach)) {
    std::vector<int> al;
    HANDEYE_TRY(arows, readTable(approach, {"frame", "qw", "qx", "qy", "qz", "distance_mm"}, &al));
    for (std::size_t r = 0; r < arows->size(); ++r) {
      const auto& row = (*arows)[r];
      if (row[0] != std::floor(row[0]) || row[0] < 0 || row[0] > 1e9) {
        return fail(quoted(approach) + " line " + std::to_string(al[r]) + ": frame '" + numbers::general(row[0]) +
                    "' is not a frame number");
      }
      if (!std::isfinite(row[5])) {
        return fail(quoted(approach) + " line " + std::to_string(al[r]) + ": distance_mm is not a finite number");
      }
      HANDEYE_TRY(q, quaternion(row, 1, approach, al[r], "frame " + fmt(row[0], 0)));
      rec.approach.push_back({int(row[0]), *q, row[5]});
    }
  }
  rec.object = rec.name.substr(0, rec.name.find('-'));
  const fs::path meta = dir / "recording.json";
  if (fs::exists(meta)) {
    std::ifstream in(meta);
    std::stringstream ss;
    ss << in.rdbuf();
    const auto j = nlohmann::json::parse(ss.str(), nullptr, false);
    if (j.is_discarded() || !j.is_object()) return fail(quoted(meta) + " is not a JSON object");
    if (j.contains("object")) {
      if (!j["object"].is_string() || j["object"].get<std::string>().empty())
        return fail(quoted(meta) + ": \"object\" must be a non-empty string");
      rec.object = j["object"].get<std::string>();
    }
    rec.metaJson = j.dump();
  }
  return rec;
}

Result<void> writeRecording(const Recording& rec, const fs::path& dir) {
  std::error_code ec;
  for (const char* sub : {"images", "masks", "gt_masks"}) {
    fs::create_directories(dir / sub, ec);
    if (ec) return fail("cannot create " + quoted(dir / sub) + ": " + ec.message());
  }
  std::ofstream csv(dir / "views.csv");
  if (!csv) return fail("cannot write " + quoted(dir / "views.csv"));
  const auto cols = viewsCsvColumns();
  for (std::size_t i = 0; i < cols.size(); ++i) csv << (i ? "," : "") << cols[i];
  csv << "\n";
  auto num = [](double v, int digits) { return numbers::fixed(v, digits); };
  bool anyGt = false;
  for (const auto& v : rec.views) {
    const auto& q = v.orientation;
    csv << v.index << "," << num(q.w(), 9) << "," << num(q.x(), 9) << "," << num(q.y(), 9) << ","
        << num(q.z(), 9) << "," << num(v.intrinsics.fx, 4) << "," << num(v.intrinsics.fy, 4) << ","
        << num(v.intrinsics.cx, 4) << "," << num(v.intrinsics.cy, 4);
    for (double d : v.depth) csv << "," << num(d, 2);
    csv << "\n";
    if (!cv::imwrite((dir / "images" / viewFile(v.index)).string(), v.image) ||
        !cv::imwrite((dir / "masks" / viewFile(v.index)).string(), v.mask))
      return fail("cannot write the images of view " + std::to_string(v.index) + " into " + quoted(dir));
    if (!v.gtMask.empty()) {
      anyGt = true;
      if (!cv::imwrite((dir / "gt_masks" / viewFile(v.index)).string(), v.gtMask))
        return fail("cannot write the ground-truth mask of view " + std::to_string(v.index));
    }
  }
  if (!anyGt) fs::remove(dir / "gt_masks", ec);
  if (!csv.flush()) return fail("cannot write " + quoted(dir / "views.csv"));
  if (!rec.groundTruth.empty()) {
    std::ofstream xyz(dir / "ground_truth.xyz");
    for (const auto& p : rec.groundTruth) xyz << num(p.x(), 3) << " " << num(p.y(), 3) << " " << num(p.z(), 3) << "\n";
    if (!xyz.flush()) return fail("cannot write " + quoted(dir / "ground_truth.xyz"));
  }
  if (!rec.approach.empty()) {
    std::ofstream a(dir / "approach.csv");
    a << "frame,qw,qx,qy,qz,distance_mm\n";
    for (const auto& f : rec.approach)
      a << f.frame << "," << num(f.orientation.w(), 9) << "," << num(f.orientation.x(), 9) << ","
        << num(f.orientation.y(), 9) << "," << num(f.orientation.z(), 9) << "," << num(f.distanceMm, 2) << "\n";
    if (!a.flush()) return fail("cannot write " + quoted(dir / "approach.csv"));
  }
  auto meta = nlohmann::json::parse(rec.metaJson, nullptr, false);
  if (meta.is_discarded() || !meta.is_object()) meta = nlohmann::json::object();
  meta["object"] = rec.object;
  std::ofstream m(dir / "recording.json");
  m << meta.dump(2) << "\n";
  if (!m.flush()) return fail("cannot write " + quoted(dir / "recording.json"));
  return success();
}

}  // namespace handeye::mesh
