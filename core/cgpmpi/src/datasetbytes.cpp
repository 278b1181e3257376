// The engine's dataset as bytes: for every sample its name, size, the seven input planes (each
// with its type: CV_8UC1 as makeDataset builds them, or CV_32FC1) and the CV_8UC1 mask, exactly
// as rank 0 built them from the project.
#include <handeye/cgpmpi/transport.h>

#include <opencv2/core.hpp>

#include <cstring>

namespace handeye::cgpmpi {
namespace {

constexpr char kMagic[8] = {'H', 'E', 'D', 'S', 'E', 'T', '0', '2'};

void put(std::string& out, std::uint64_t v) { out.append(reinterpret_cast<const char*>(&v), sizeof v); }

void putMat(std::string& out, const cv::Mat& m) {
  const cv::Mat c = m.isContinuous() ? m : m.clone();
  out.append(reinterpret_cast<const char*>(c.data), c.total() * c.elemSize());
}

void putSamples(std::string& out, const std::vector<cgp::Sample>& samples) {
  put(out, samples.size());
  for (const cgp::Sample& s : samples) {
    put(out, s.name.size());
    out += s.name;
    put(out, static_cast<std::uint64_t>(s.mask.cols));
    put(out, static_cast<std::uint64_t>(s.mask.rows));
    for (const cv::Mat& plane : s.inputs) {
      put(out, static_cast<std::uint64_t>(plane.type()));
      putMat(out, plane);
    }
    putMat(out, s.mask);
  }
}

struct Reader {
  const std::string& bytes;
  std::size_t at = 0;
  bool get(std::uint64_t& v) {
    if (bytes.size() - at < sizeof v) return false;
    std::memcpy(&v, bytes.data() + at, sizeof v);
    at += sizeof v;
    return true;
  }
  bool take(void* dst, std::size_t n) {
    if (bytes.size() - at < n) return false;
    std::memcpy(dst, bytes.data() + at, n);
    at += n;
    return true;
  }
};

Result<void> getSamples(Reader& in, std::vector<cgp::Sample>& samples) {
  const std::string bad = "the dataset sent by rank 0 is malformed";
  std::uint64_t n = 0;
  if (!in.get(n) || n > in.bytes.size()) return fail(bad);
  for (std::uint64_t k = 0; k < n; ++k) {
    cgp::Sample s;
    std::uint64_t len = 0, w = 0, h = 0;
    if (!in.get(len) || len > in.bytes.size() - in.at) return fail(bad);
    s.name.assign(in.bytes.data() + in.at, len);
    in.at += len;
    if (!in.get(w) || !in.get(h) || w == 0 || h == 0 || w > 1u << 16 || h > 1u << 16) return fail(bad);
    const cv::Size size(static_cast<int>(w), static_cast<int>(h));
    for (cv::Mat& plane : s.inputs) {
      std::uint64_t type = 0;
      if (!in.get(type) || (type != CV_8UC1 && type != CV_32FC1)) return fail(bad);
      plane.create(size, static_cast<int>(type));
      if (!in.take(plane.data, plane.total() * plane.elemSize())) return fail(bad);
    }
    s.mask.create(size, CV_8UC1);
    if (!in.take(s.mask.data, s.mask.total())) return fail(bad);
    samples.push_back(std::move(s));
  }
  return success();
}

}  // namespace

std::string packDataset(const cgp::Dataset& dataset) {
  std::string out(kMagic, sizeof kMagic);
  putSamples(out, dataset.train);
  putSamples(out, dataset.validation);
  return out;
}

Result<cgp::Dataset> unpackDataset(const std::string& bytes) {
  if (bytes.size() < sizeof kMagic || std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0)
    return fail("the dataset sent by rank 0 is not a handeye dataset");
  Reader in{bytes, sizeof kMagic};
  cgp::Dataset d;
  HANDEYE_TRY(t, getSamples(in, d.train));
  HANDEYE_TRY(v, getSamples(in, d.validation));
  if (in.at != bytes.size()) return fail("the dataset sent by rank 0 has trailing bytes");
  return d;
}

}  // namespace handeye::cgpmpi
