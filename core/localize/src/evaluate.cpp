#include <handeye/localize/evaluate.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace handeye::localize {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void stats(std::vector<double> v, double& mean, double& median, double& sd) {
  if (v.empty()) {
    mean = median = sd = kNaN;
    return;
  }
  double s = 0;
  for (double x : v) s += x;
  mean = s / double(v.size());
  double ss = 0;
  for (double x : v) ss += (x - mean) * (x - mean);
  sd = v.size() > 1 ? std::sqrt(ss / double(v.size() - 1)) : 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  median = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

ErrorStats errorStats(const Dataset& data, const std::vector<int>& rows, const Estimator& estimate,
                      int* missed) {
  std::vector<double> e2, ex, ey, ez, e3;
  int miss = 0;
  const bool has3d = data.kind != "table";
  for (int r : rows) {
    const Sample& s = data.rows[r];
    auto p = estimate(s);
    if (!p) {
      ++miss;
      continue;
    }
    const double dx = (*p)[0] - s.p[0], dy = (*p)[1] - s.p[1], dz = (*p)[2] - s.p[2];
    e2.push_back(100 * std::hypot(dx, dy));
    ex.push_back(100 * std::abs(dx));
    ey.push_back(100 * std::abs(dy));
    ez.push_back(1000 * std::abs(dz));
    e3.push_back(1000 * std::sqrt(dx * dx + dy * dy + dz * dz));
  }
  ErrorStats st;
  st.rows = int(e2.size());
  stats(e2, st.mean2d, st.median2d, st.std2d);
  stats(ex, st.meanX, st.medianX, st.stdX);
  stats(ey, st.meanY, st.medianY, st.stdY);
  st.meanAbsMm[0] = st.meanX * 10;
  st.meanAbsMm[1] = st.meanY * 10;
  double m, med, sd;
  stats(ez, m, med, sd);
  st.meanAbsMm[2] = has3d ? m : kNaN;
  stats(e3, m, med, sd);
  st.mean3d = has3d ? m : kNaN;
  if (missed) *missed = miss;
  return st;
}

Estimator triangulation(const HeadModel& model) {
  return [model](const Sample& s) -> std::optional<Target> {
    auto p = model.triangulate({s.v[0], s.v[1]}, {s.v[2], s.v[3]}, jointsFromFeatures(&s.v[4]));
    if (!p || !p->allFinite()) return std::nullopt;
    return Target{p->x(), p->y(), p->z()};
  };
}

Estimator noiseFloor(const HeadModel& truth) { return triangulation(truth); }

std::vector<RelativeRow> relativeTable(const Dataset& data, const Estimator& estimate) {
  std::vector<RelativeRow> out;
  const Sample* ref = nullptr;
  for (const Sample& s : data.rows)
    if (s.split == Split::Relative && s.point == 1000 && s.rejection.empty()) ref = &s;
  if (!ref) return out;
  auto p0 = estimate(*ref);
  if (!p0) return out;
  for (const Sample& s : data.rows) {
    if (s.split != Split::Relative || !s.rejection.empty()) continue;
    auto p = estimate(s);
    if (!p) continue;
    RelativeRow r;
    r.dx = std::round(100 * (s.p[0] - ref->p[0]) * 10) / 10;
    r.dy = std::round(100 * (s.p[1] - ref->p[1]) * 10) / 10;
    r.estX = 100 * std::abs((*p)[0] - (*p0)[0]);
    r.estY = 100 * std::abs((*p)[1] - (*p0)[1]);
    out.push_back(r);
  }
  return out;
}

cv::Mat scatterPlot(const Dataset& data, const std::vector<int>& rows,
                    const std::vector<std::pair<std::string, Estimator>>& panels) {
  const int W = 420, H = 420, margin = 50;
  const int n = std::max<int>(1, int(panels.size()));
  cv::Mat img(H, W * n, CV_8UC3, cv::Scalar(255, 255, 255));
  // Common range over the true positions, 3 cm of room.
  double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
  for (int r : rows) {
    x0 = std::min(x0, data.rows[r].p[0]);
    x1 = std::max(x1, data.rows[r].p[0]);
    y0 = std::min(y0, data.rows[r].p[1]);
    y1 = std::max(y1, data.rows[r].p[1]);
  }
  if (rows.empty()) x0 = y0 = -0.1, x1 = y1 = 0.1;
  const double span = std::max(x1 - x0, y1 - y0) + 0.06;
  const double cxm = 0.5 * (x0 + x1), cym = 0.5 * (y0 + y1);
  for (int k = 0; k < int(panels.size()); ++k) {
    const int ox = k * W;
    // Plot y (right) horizontally and x (backward) vertically, as seen from above the robot.
    auto to = [&](double x, double y) {
      const double u = (y - cym) / span + 0.5, v = (x - cxm) / span + 0.5;
      return cv::Point(ox + margin + int(u * (W - 2 * margin)), margin + int(v * (H - 2 * margin)));
    };
    cv::rectangle(img, cv::Point(ox + margin, margin), cv::Point(ox + W - margin, H - margin),
                  cv::Scalar(160, 160, 160));
    cv::putText(img, panels[k].first, cv::Point(ox + margin, 30), cv::FONT_HERSHEY_SIMPLEX, 0.6,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    cv::putText(img, "y (m) ->", cv::Point(ox + W - margin - 70, H - 20), cv::FONT_HERSHEY_SIMPLEX,
                0.45, cv::Scalar(60, 60, 60), 1, cv::LINE_AA);
    cv::putText(img, "x", cv::Point(ox + 20, H / 2), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                cv::Scalar(60, 60, 60), 1, cv::LINE_AA);
    for (int r : rows) {
      auto p = panels[k].second(data.rows[r]);
      if (!p) continue;
      cv::circle(img, to((*p)[0], (*p)[1]), 2, cv::Scalar(200, 60, 0), cv::FILLED, cv::LINE_AA);
    }
    for (int r : rows) {
      const cv::Point c = to(data.rows[r].p[0], data.rows[r].p[1]);
      cv::rectangle(img, c - cv::Point(3, 3), c + cv::Point(3, 3), cv::Scalar(0, 0, 220), cv::FILLED);
    }
  }
  return img;
}

}  // namespace handeye::localize
