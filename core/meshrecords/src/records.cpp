#include <handeye/meshrecords/records.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cmath>

namespace handeye::meshrecords {

using nlohmann::json;
using project::Id;
using mesh::Vec3;

namespace {

std::vector<std::uint8_t> png(const cv::Mat& m) {
  std::vector<std::uint8_t> out;
  if (!m.empty()) cv::imencode(".png", m, out);
  return out;
}

Result<cv::Mat> unpng(const std::vector<std::uint8_t>& bytes, int flags, const std::string& what) {
  if (bytes.empty()) return cv::Mat();
  cv::Mat m;
  try {
    m = cv::imdecode(bytes, flags);
  } catch (const cv::Exception& e) {
    return fail(what + " cannot be decoded: " + e.msg);
  }
  if (m.empty()) return fail(what + " cannot be decoded");
  return m;
}

std::vector<Vec3> toPoints(const std::vector<float>& xyz) {
  std::vector<Vec3> out;
  for (std::size_t i = 0; i + 2 < xyz.size(); i += 3) out.emplace_back(xyz[i], xyz[i + 1], xyz[i + 2]);
  return out;
}

}  // namespace

Result<Id> storeRecording(project::Project& p, const mesh::Recording& rec, const std::string& source) {
  project::MeshRecordingRecord r;
  r.name = rec.name;
  r.object = rec.object.empty() ? rec.name : rec.object;
  r.source = source;
  r.metaJson = rec.metaJson;
  json approach = json::array();
  for (const auto& f : rec.approach)
    approach.push_back({f.frame, f.orientation.w(), f.orientation.x(), f.orientation.y(), f.orientation.z(),
                        std::isfinite(f.distanceMm) ? f.distanceMm : -1.0});
  r.approachJson = approach.dump();
  for (const auto& g : rec.groundTruth)
    r.groundTruth.insert(r.groundTruth.end(), {float(g.x()), float(g.y()), float(g.z())});
  std::vector<project::MeshViewRecord> views;
  for (const auto& v : rec.views) {
    project::MeshViewRecord s;
    s.view = v.index;
    s.qw = v.orientation.w(), s.qx = v.orientation.x(), s.qy = v.orientation.y(), s.qz = v.orientation.z();
    s.fx = v.intrinsics.fx, s.fy = v.intrinsics.fy, s.cx = v.intrinsics.cx, s.cy = v.intrinsics.cy;
    s.width = v.mask.cols, s.height = v.mask.rows;
    for (int i = 0; i < 64; ++i) s.depth[i] = v.depth[i];
    s.imagePng = png(v.image);
    s.maskPng = png(v.mask);
    s.gtMaskPng = png(v.gtMask);
    views.push_back(std::move(s));
  }
  return p.meshStore().addRecording(r, views);
}

Result<mesh::Recording> loadRecording(project::Project& p, Id id) {
  auto store = p.meshStore();
  HANDEYE_TRY(r, store.recording(id));
  HANDEYE_TRY(views, store.views(id));
  mesh::Recording rec;
  rec.name = r->name;
  rec.object = r->object;
  rec.metaJson = r->metaJson;
  rec.groundTruth = toPoints(r->groundTruth);
  const auto approach = json::parse(r->approachJson, nullptr, false);
  if (approach.is_array())
    for (const auto& a : approach)
      if (a.is_array() && a.size() == 6)
        rec.approach.push_back({a[0].get<int>(),
                                Eigen::Quaterniond(a[1].get<double>(), a[2].get<double>(), a[3].get<double>(),
                                                   a[4].get<double>()),
                                a[5].get<double>()});
  for (const auto& s : *views) {
    mesh::RecordedView v;
    v.index = s.view;
    v.orientation = Eigen::Quaterniond(s.qw, s.qx, s.qy, s.qz);
    v.intrinsics = {s.fx, s.fy, s.cx, s.cy};
    for (int i = 0; i < 64; ++i) v.depth[i] = s.depth[i];
    const std::string what = "view " + std::to_string(s.view) + " of recording '" + r->name + "'";
    HANDEYE_TRY(image, unpng(s.imagePng, cv::IMREAD_COLOR, "the image of " + what));
    HANDEYE_TRY(mask, unpng(s.maskPng, cv::IMREAD_GRAYSCALE, "the mask of " + what));
    HANDEYE_TRY(gt, unpng(s.gtMaskPng, cv::IMREAD_GRAYSCALE, "the ground-truth mask of " + what));
    v.image = *image, v.mask = *mask, v.gtMask = *gt;
    rec.views.push_back(std::move(v));
  }
  return rec;
}

}  // namespace handeye::meshrecords
