#include "render.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace handeye::demo::detail {

namespace {

constexpr double kPi = 3.14159265358979323846;

// Light from the upper left, slightly in front; Blinn half vector towards the viewer.
const cv::Vec3f kLight = cv::normalize(cv::Vec3f(-0.45f, -0.55f, 0.70f));
const cv::Vec3f kHalf = cv::normalize(kLight + cv::Vec3f(0.f, 0.f, 1.f));

cv::Vec3f shade(const Material& m, cv::Vec3f n) {
  const float diffuse = std::max(0.f, n.dot(kLight));
  const float lit = m.ambient + (1.f - m.ambient) * diffuse;
  const float spec = m.specular > 0.f ? m.specular * std::pow(std::max(0.f, n.dot(kHalf)),
                                                              m.shininess)
                                      : 0.f;
  return m.color * lit + cv::Vec3f(spec, spec, spec);
}

void put(Layer& layer, int x, int y, float cov, const cv::Vec3f& color) {
  float& c = layer.coverage.at<float>(y, x);
  if (cov <= c) return;
  c = cov;
  layer.color.at<cv::Vec3f>(y, x) = color;
}

cv::Rect clipBox(const Layer& layer, float x0, float y0, float x1, float y1) {
  const int w = layer.coverage.cols, h = layer.coverage.rows;
  const int ix0 = std::max(0, static_cast<int>(std::floor(x0)) - 1);
  const int iy0 = std::max(0, static_cast<int>(std::floor(y0)) - 1);
  const int ix1 = std::min(w - 1, static_cast<int>(std::ceil(x1)) + 1);
  const int iy1 = std::min(h - 1, static_cast<int>(std::ceil(y1)) + 1);
  if (ix1 < ix0 || iy1 < iy0) return {};
  return {ix0, iy0, ix1 - ix0 + 1, iy1 - iy0 + 1};
}

cv::Rect touch(Layer& layer, const cv::Rect& r) {
  layer.touched = layer.touched.empty() ? r : (r.empty() ? layer.touched : (layer.touched | r));
  return r;
}

}  // namespace

int Rng::uniformInt(int lo, int hi) {
  const double span = static_cast<double>(hi) - lo + 1.0;
  const int v = lo + static_cast<int>(std::floor(uniform() * span));
  return std::min(v, hi);
}

double Rng::normal(double mean, double sd) {
  const double u1 = 1.0 - uniform();  // (0, 1]: log is finite
  const double u2 = uniform();
  return mean + sd * std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}

Layer::Layer(cv::Size size)
    : coverage(size, CV_32FC1, cv::Scalar(0)), color(size, CV_32FC3, cv::Scalar(0, 0, 0)) {}

void capsule(Layer& layer, cv::Point2f a, cv::Point2f b, float r, const Material& m) {
  const cv::Rect box = touch(layer, clipBox(layer, std::min(a.x, b.x) - r, std::min(a.y, b.y) - r,
                               std::max(a.x, b.x) + r, std::max(a.y, b.y) + r));
  const cv::Point2f ab = b - a;
  const float len2 = std::max(1e-6f, ab.dot(ab));
  for (int y = box.y; y < box.y + box.height; ++y) {
    for (int x = box.x; x < box.x + box.width; ++x) {
      const cv::Point2f p(x + 0.5f, y + 0.5f);
      const float t = std::clamp((p - a).dot(ab) / len2, 0.f, 1.f);
      const cv::Point2f d = p - (a + t * ab);
      const float dist = std::sqrt(d.dot(d));
      const float cov = std::clamp(r - dist + 0.5f, 0.f, 1.f);
      if (cov <= 0.f) continue;
      const float nx = d.x / r, ny = d.y / r;
      const float nz = std::sqrt(std::max(0.f, 1.f - nx * nx - ny * ny));
      put(layer, x, y, cov, shade(m, cv::normalize(cv::Vec3f(nx, ny, nz + 1e-3f))));
    }
  }
}

void ellipse(Layer& layer, cv::Point2f c, float a, float b, float angle, const Material& m) {
  const float ca = std::cos(angle), sa = std::sin(angle);
  const float reach = std::max(a, b) + 1.f;
  const cv::Rect box = touch(layer, clipBox(layer, c.x - reach, c.y - reach, c.x + reach, c.y + reach));
  for (int y = box.y; y < box.y + box.height; ++y) {
    for (int x = box.x; x < box.x + box.width; ++x) {
      const float px = x + 0.5f - c.x, py = y + 0.5f - c.y;
      const float u = px * ca + py * sa, v = -px * sa + py * ca;
      const float q = std::sqrt((u * u) / (a * a) + (v * v) / (b * b));
      // Distance to the rim ~ (q - 1) / |grad q|.
      const float gu = u / (a * a), gv = v / (b * b);
      const float grad = std::max(1e-6f, std::sqrt(gu * gu + gv * gv) / std::max(q, 1e-6f));
      const float cov = std::clamp(0.5f - (q - 1.f) / grad, 0.f, 1.f);
      if (cov <= 0.f) continue;
      const float nu = u / a, nv = v / b;
      const float nx = nu * ca - nv * sa, ny = nu * sa + nv * ca;
      const float nz = std::sqrt(std::max(0.f, 1.f - nx * nx - ny * ny));
      put(layer, x, y, cov, shade(m, cv::normalize(cv::Vec3f(nx, ny, nz + 1e-3f))));
    }
  }
}

void box(Layer& layer, cv::Rect2f r, float corner, const Material& m, float gradient) {
  const cv::Rect bb = touch(layer, clipBox(layer, r.x, r.y, r.x + r.width, r.y + r.height));
  const float hx = r.width / 2, hy = r.height / 2;
  const float cx = r.x + hx, cy = r.y + hy;
  for (int y = bb.y; y < bb.y + bb.height; ++y) {
    for (int x = bb.x; x < bb.x + bb.width; ++x) {
      // Signed distance to a rounded box.
      const float qx = std::abs(x + 0.5f - cx) - (hx - corner);
      const float qy = std::abs(y + 0.5f - cy) - (hy - corner);
      const float outside = std::hypot(std::max(qx, 0.f), std::max(qy, 0.f));
      const float inside = std::min(std::max(qx, qy), 0.f);
      const float dist = outside + inside - corner;
      const float cov = std::clamp(0.5f - dist, 0.f, 1.f);
      if (cov <= 0.f) continue;
      const float g = 1.f + gradient * ((y + 0.5f - cy) / std::max(1.f, hy));
      put(layer, x, y, cov, m.color * (g * (m.ambient + (1.f - m.ambient) * 0.8f)));
    }
  }
}

void composite(cv::Mat& canvas, Layer& layer, cv::Mat* mask, std::vector<cv::Mat*> occluded) {
  const cv::Rect t = layer.touched;
  for (int y = t.y; y < t.y + t.height; ++y) {
    cv::Vec3f* row = canvas.ptr<cv::Vec3f>(y);
    const float* cov = layer.coverage.ptr<float>(y);
    const cv::Vec3f* col = layer.color.ptr<cv::Vec3f>(y);
    float* mk = mask ? mask->ptr<float>(y) : nullptr;
    for (int x = t.x; x < t.x + t.width; ++x) {
      const float c = cov[x];
      if (c <= 0.f) continue;
      row[x] = row[x] * (1.f - c) + col[x] * c;
      if (mk) mk[x] = mk[x] * (1.f - c) + c;
      for (cv::Mat* o : occluded) o->at<float>(y, x) *= (1.f - c);
    }
  }
  if (!t.empty()) {
    layer.coverage(t).setTo(0);
    layer.color(t).setTo(cv::Scalar(0, 0, 0));
  }
  layer.touched = cv::Rect();
}

cv::Mat valueNoise(Rng& rng, cv::Size size, float cell, int octaves) {
  cv::Mat sum(size, CV_32FC1, cv::Scalar(0));
  float amplitude = 1.f, total = 0.f;
  for (int o = 0; o < octaves; ++o) {
    const int gw = std::max(2, static_cast<int>(size.width / cell) + 2);
    const int gh = std::max(2, static_cast<int>(size.height / cell) + 2);
    cv::Mat grid(gh, gw, CV_32FC1);
    for (int y = 0; y < gh; ++y)
      for (int x = 0; x < gw; ++x) grid.at<float>(y, x) = static_cast<float>(rng.uniform());
    cv::Mat up;
    cv::resize(grid, up, size, 0, 0, cv::INTER_CUBIC);
    sum += up * amplitude;
    total += amplitude;
    amplitude *= 0.5f;
    cell = std::max(1.f, cell / 2.f);
  }
  sum /= total;
  cv::min(cv::max(sum, 0.0), 1.0, sum);
  return sum;
}

cv::Mat woodTexture(Rng& rng, cv::Size size) {
  const cv::Mat warp = valueNoise(rng, size, 60.f, 3);
  const cv::Mat grain = valueNoise(rng, size, 3.f, 2);
  const float freq = static_cast<float>(rng.uniform(0.05, 0.11));
  const float plank = static_cast<float>(rng.uniform(50, 90));
  const cv::Vec3f light(static_cast<float>(rng.uniform(0.35, 0.45)),
                        static_cast<float>(rng.uniform(0.50, 0.60)),
                        static_cast<float>(rng.uniform(0.65, 0.78)));
  const cv::Vec3f dark = light * static_cast<float>(rng.uniform(0.45, 0.6));
  cv::Mat out(size, CV_32FC3);
  std::vector<float> plankShade(size.height / static_cast<int>(plank) + 2);
  for (float& s : plankShade) s = static_cast<float>(rng.uniform(0.8, 1.1));
  for (int y = 0; y < size.height; ++y) {
    const int p = static_cast<int>(y / plank);
    const float seam = std::fmod(static_cast<float>(y), plank) < 1.5f ? 0.55f : 1.f;
    for (int x = 0; x < size.width; ++x) {
      const float rings = 0.5f + 0.5f * std::sin((y * 0.35f + x * 0.02f) * freq * 6.f +
                                                 9.f * warp.at<float>(y, x) + p * 2.1f);
      const float t = 0.7f * rings + 0.3f * grain.at<float>(y, x);
      out.at<cv::Vec3f>(y, x) = (dark * (1.f - t) + light * t) * (plankShade[p] * seam);
    }
  }
  return out;
}

cv::Mat carpetTexture(Rng& rng, cv::Size size, cv::Vec3f base) {
  const cv::Mat blotch = valueNoise(rng, size, 40.f, 2);
  cv::Mat out(size, CV_32FC3);
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) {
      const float fibre = static_cast<float>(rng.uniform(0.78, 1.18));
      const float b = 0.85f + 0.3f * blotch.at<float>(y, x);
      out.at<cv::Vec3f>(y, x) = base * (fibre * b);
    }
  }
  cv::GaussianBlur(out, out, cv::Size(3, 3), 0.7);
  return out;
}

cv::Mat wallTexture(Rng& rng, cv::Size size, cv::Vec3f base) {
  const cv::Mat blotch = valueNoise(rng, size, 80.f, 4);
  cv::Mat out(size, CV_32FC3);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x)
      out.at<cv::Vec3f>(y, x) = base * (0.9f + 0.2f * blotch.at<float>(y, x));
  return out;
}

cv::Mat develop(Rng& rng, const cv::Mat& canvas, cv::Size out) {
  cv::Mat small;
  cv::resize(canvas, small, out, 0, 0, cv::INTER_AREA);
  // Lighting: global gain, a linear gradient and a slight colour cast per image.
  const float gain = static_cast<float>(rng.uniform(0.78, 1.12));
  const float gx = static_cast<float>(rng.uniform(-0.35, 0.35));
  const float gy = static_cast<float>(rng.uniform(-0.3, 0.3));
  const cv::Vec3f cast(static_cast<float>(rng.uniform(0.94, 1.06)), 1.f,
                       static_cast<float>(rng.uniform(0.94, 1.06)));
  for (int y = 0; y < small.rows; ++y) {
    for (int x = 0; x < small.cols; ++x) {
      const float g = gain * (1.f + gx * (x / static_cast<float>(out.width) - 0.5f) +
                              gy * (y / static_cast<float>(out.height) - 0.5f));
      cv::Vec3f& p = small.at<cv::Vec3f>(y, x);
      p = cv::Vec3f(p[0] * cast[0], p[1] * cast[1], p[2] * cast[2]) * g;
    }
  }
  const double sigma = rng.uniform(0.35, 1.1);
  cv::GaussianBlur(small, small, cv::Size(0, 0), sigma);
  const double noise = rng.uniform(1.5, 3.5);
  cv::Mat result(out, CV_8UC3);
  for (int y = 0; y < small.rows; ++y) {
    for (int x = 0; x < small.cols; ++x) {
      const cv::Vec3f& p = small.at<cv::Vec3f>(y, x);
      cv::Vec3b& q = result.at<cv::Vec3b>(y, x);
      for (int k = 0; k < 3; ++k) {
        q[k] = cv::saturate_cast<std::uint8_t>(p[k] * 255.0 + rng.normal(0.0, noise));
      }
    }
  }
  return result;
}

cv::Mat maskFromCoverage(const cv::Mat& coverage, cv::Size out) {
  cv::Mat small;
  cv::resize(coverage, small, out, 0, 0, cv::INTER_AREA);
  cv::Mat mask;
  cv::compare(small, 0.5, mask, cv::CMP_GE);
  return mask;
}

}  // namespace handeye::demo::detail
