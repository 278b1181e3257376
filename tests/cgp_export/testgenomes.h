#pragma once
// Genomes and images shared by the cgp_export tests.

#include <handeye/cgp/genome.h>

#include <cgpruntime.h>

#include <opencv2/core.hpp>

#include <array>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace testing_cgp {

using handeye::cgp::Genome;
using handeye::cgp::Node;

/// Index of a function by name; -1 when the function set lacks it (tests then fail loudly).
inline int fid(const char* name) { return cgprt::findFunction(name); }

/// A node running `name` with connections c0, c1 and parameters.
inline Node node(const char* name, int c0, int c1, double p0 = 0.0, int p1 = 0, int p2 = 0, int gf = 0,
                 int go = 0) {
  Node n;
  n.function = fid(name);
  n.con0 = c0;
  n.con1 = c1;
  n.p0 = p0;
  n.p1 = p1;
  n.p2 = p2;
  n.gaborFreq = gf;
  n.gaborOrient = go;
  return n;
}

/// Connection from node i to program input k.
inline int toInput(int i, int k) { return i + 1 + k; }

/// A genome in which every function of the set is active: the functions that read no node
/// (input selection, "const") come first, then every other function reads the previous node
/// (a, or b for functions reading only b) and, when it reads b, one of the non-reading nodes
/// still unread or else an input.
inline Genome chainOfEveryFunction() {
  std::vector<int> nonReaders, readers;
  for (int f = 0; f < cgprt::functionCount(); ++f) {
    const unsigned u = cgprt::functions()[f].uses;
    if ((u & cgprt::kInputSelect) || !(u & (cgprt::kUsesA | cgprt::kUsesB)))
      nonReaders.push_back(f);
    else
      readers.push_back(f);
  }
  Genome g;
  auto params = [](Node& n, int i) {
    n.p0 = ((i * 37) % 200) / 10.0 - 10.0 + 0.125;
    n.p1 = (i * 5) % 33 - 16;
    n.p2 = (i * 7) % 33 - 16;
    n.gaborFreq = i % 17;
    n.gaborOrient = i % 17 - 8;
  };
  std::vector<int> pending;
  for (int f : nonReaders) {
    const int i = static_cast<int>(g.nodes.size());
    Node n;
    n.function = f;
    n.con0 = toInput(i, i % 7);
    n.con1 = toInput(i, (i + 3) % 7);
    params(n, i);
    g.nodes.push_back(n);
    pending.push_back(i);
  }
  // The first reader reads the last non-reader through its chain connection.
  if (!pending.empty()) pending.pop_back();
  for (int f : readers) {
    const int i = static_cast<int>(g.nodes.size());
    const unsigned u = cgprt::functions()[f].uses;
    Node n;
    n.function = f;
    params(n, i);
    n.con0 = toInput(i, i % 7);
    n.con1 = toInput(i, (i + 2) % 7);
    if (i > 0) {
      if (u & cgprt::kUsesA) {
        n.con0 = 1;
        if ((u & cgprt::kUsesB) && !pending.empty()) {
          n.con1 = i - pending.back();
          pending.pop_back();
        }
      } else {
        n.con1 = 1;
      }
    }
    g.nodes.push_back(n);
  }
  g.threshold = 0.0;
  return g;
}

/// A random valid genome with `count` nodes; connections reach at most `reach` back.
inline Genome randomGenome(std::uint64_t seed, int count, int reach) {
  std::mt19937_64 rng(seed);
  auto uniform = [&](int lo, int hi) { return lo + static_cast<int>(rng() % static_cast<std::uint64_t>(hi - lo + 1)); };
  Genome g;
  for (int i = 0; i < count; ++i) {
    Node n;
    n.function = uniform(0, cgprt::functionCount() - 1);
    n.con0 = uniform(1, reach);
    n.con1 = uniform(1, reach);
    n.p0 = static_cast<double>(uniform(-2000000, 2000000)) / 65536.0;
    n.p1 = uniform(-16, 16);
    n.p2 = uniform(-16, 16);
    n.gaborFreq = uniform(0, 16);
    n.gaborOrient = uniform(-8, 8);
    g.nodes.push_back(n);
  }
  g.threshold = uniform(0, 255) + 0.5;
  g.inverted = uniform(0, 1) == 1;
  return g;
}

/// Seven CV_32FC1 inputs of `size`, each filled with a constant (input k = values[k]).
inline std::array<cv::Mat, 7> constantInputs(cv::Size size, const std::array<float, 7>& values) {
  std::array<cv::Mat, 7> in;
  for (int k = 0; k < 7; ++k) in[static_cast<std::size_t>(k)] = cv::Mat(size, CV_32FC1, cv::Scalar(values[static_cast<std::size_t>(k)]));
  return in;
}

/// Seven CV_32FC1 inputs with uniform random values in [0, 255].
inline std::array<cv::Mat, 7> randomInputs(cv::Size size, std::uint64_t seed) {
  cv::RNG rng(seed);
  std::array<cv::Mat, 7> in;
  for (auto& m : in) {
    m.create(size, CV_32FC1);
    rng.fill(m, cv::RNG::UNIFORM, 0.0, 255.0);
  }
  return in;
}

/// A synthetic 8-bit BGR scene: gradient background, a few filled shapes, noise.
inline cv::Mat syntheticImage(cv::Size size, std::uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat img(size, CV_8UC3);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x)
      img.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uchar>(x * 255 / size.width), static_cast<uchar>(y * 255 / size.height),
                                          static_cast<uchar>((x + y) % 256));
  for (int s = 0; s < 5; ++s) {
    const cv::Point c(rng.uniform(0, size.width), rng.uniform(0, size.height));
    const cv::Scalar color(rng.uniform(0, 256), rng.uniform(0, 256), rng.uniform(0, 256));
    const int r = rng.uniform(3, std::max(4, size.width / 4));
    if (s % 2) {
      for (int y = std::max(0, c.y - r); y < std::min(size.height, c.y + r); ++y)
        for (int x = std::max(0, c.x - r); x < std::min(size.width, c.x + r); ++x)
          if ((x - c.x) * (x - c.x) + (y - c.y) * (y - c.y) <= r * r)
            img.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uchar>(color[0]), static_cast<uchar>(color[1]), static_cast<uchar>(color[2]));
    } else {
      img(cv::Rect(c, cv::Size(r, r)) & cv::Rect(cv::Point(0, 0), size)).setTo(color);
    }
  }
  cv::Mat noise(size, CV_8UC3);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 24);
  img += noise;
  return img;
}

}  // namespace testing_cgp
