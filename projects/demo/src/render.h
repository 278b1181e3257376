#pragma once
// Small deterministic software renderer for the demo scenes: a portable random generator and
// anti-aliased, shaded primitives painted into a float BGR canvas. Private to handeye::demo.

#include <opencv2/core.hpp>

#include <cstdint>
#include <random>
#include <vector>

namespace handeye::demo::detail {

/// std::mt19937_64 output is fixed by the standard, but std distributions are not: these
/// helpers are written out so that the same seed gives the same scene everywhere.
class Rng {
 public:
  /// Seeds the generator.
  explicit Rng(std::uint64_t seed) : m_engine(seed) {}
  /// Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(m_engine() >> 11) * 0x1.0p-53; }
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Uniform integer in [lo, hi].
  int uniformInt(int lo, int hi);
  /// Normal with the given mean and standard deviation (Box-Muller, no cached second value).
  double normal(double mean, double sd);
  /// True with probability p.
  bool chance(double p) { return uniform() < p; }

 private:
  std::mt19937_64 m_engine;
};

/// Shading of a primitive: base colour (BGR, 0..1), ambient share, specular strength/exponent.
struct Material {
  cv::Vec3f color{0.5f, 0.5f, 0.5f};
  float ambient = 0.45f;
  float specular = 0.0f;
  float shininess = 20.0f;
};

/// One shape's coverage (0..1) and colour, composited onto the canvas in one step so that
/// overlapping parts of the same shape (chained capsules) do not darken twice.
struct Layer {
  cv::Mat coverage;  ///< CV_32FC1
  cv::Mat color;     ///< CV_32FC3
  cv::Rect touched;  ///< the part painted since the last composite
  /// Empty layer of the given size.
  explicit Layer(cv::Size size);
};

/// A shaded capsule (segment a-b, radius r) into the layer (max coverage wins).
void capsule(Layer& layer, cv::Point2f a, cv::Point2f b, float r, const Material& m);
/// A shaded ellipsoid cap: centre, semi-axes (a along `angle` radians, b across).
void ellipse(Layer& layer, cv::Point2f c, float a, float b, float angle, const Material& m);
/// A flat-shaded, axis-aligned rounded box with a vertical light gradient.
void box(Layer& layer, cv::Rect2f r, float corner, const Material& m, float gradient = 0.0f);
/// Blends the layer over the canvas (CV_32FC3); optionally accumulates coverage into `mask`
/// (CV_32FC1: mask = mask * (1 - c) + c) or removes it where the layer covers (occlusion).
/// Clears the layer afterwards so that it can be reused for the next shape.
void composite(cv::Mat& canvas, Layer& layer, cv::Mat* mask = nullptr,
               std::vector<cv::Mat*> occluded = {});

/// Smooth value noise in [0, 1] with features about `cell` pixels, `octaves` octaves.
cv::Mat valueNoise(Rng& rng, cv::Size size, float cell, int octaves);
/// Wood-like planks texture (BGR, 0..1).
cv::Mat woodTexture(Rng& rng, cv::Size size);
/// Carpet-like fine grain texture around `base` (BGR, 0..1).
cv::Mat carpetTexture(Rng& rng, cv::Size size, cv::Vec3f base);
/// Painted wall: low-frequency blotches around `base` (BGR, 0..1).
cv::Mat wallTexture(Rng& rng, cv::Size size, cv::Vec3f base);

/// Camera effects on a supersampled float canvas: downsamples by area to `out`, applies a
/// lighting gain and gradient, blur, sensor noise; returns 8-bit BGR.
cv::Mat develop(Rng& rng, const cv::Mat& canvas, cv::Size out);
/// Supersampled coverage -> exact 0/255 mask at `out` (a pixel is foreground when at least
/// half of it is covered).
cv::Mat maskFromCoverage(const cv::Mat& coverage, cv::Size out);

}  // namespace handeye::demo::detail
