#include <handeye/cgp/apply.h>

#include <cgpruntime.h>

#include <opencv2/imgproc.hpp>

#include <string>

namespace handeye::cgp {
namespace {

std::string sizeText(cv::Size s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }

std::string depthText(int depth) {
  switch (depth) {
    case CV_8U: case CV_8S: return "8-bit";
    case CV_16U: case CV_16S: return "16-bit";
    case CV_32S: return "32-bit integer";
    case CV_32F: return "32-bit float";
    case CV_64F: return "64-bit float";
    default: return "depth " + std::to_string(depth);
  }
}

}  // namespace

Result<ApplyResult> applyFilter(const Genome& g, const cv::Mat& image, cv::Size working,
                                const cv::Mat& truth) {
  if (auto v = validate(g); !v) return fail("cannot apply an invalid genome: " + v.message());
  if (image.empty()) return fail("image is empty");
  if (image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3 && image.channels() != 4))
    return fail("image is " + depthText(image.depth()) + " with " + std::to_string(image.channels()) +
                " channels; expected 8-bit grey, BGR or BGRA");
  if (working.width < 0 || working.height < 0 || (working.width == 0) != (working.height == 0))
    return fail("working size " + sizeText(working) + " must be positive in both dimensions or 0x0");
  if (!truth.empty()) {
    if (truth.size() != image.size())
      return fail("truth mask is " + sizeText(truth.size()) + " but its image is " + sizeText(image.size()));
    if (truth.type() != CV_8UC1) return fail("truth mask must be 8-bit single-channel");
  }
  const cv::Size size = working.empty() ? image.size() : working;
  ApplyResult r;
  try {
    std::array<cv::Mat, kInputCount> in;
    cgprt::splitInputs(image, size, in);
    if (in[0].empty()) return fail("image " + sizeText(image.size()) + " could not be split into inputs");
    r.output = runFilter(g, in);
    r.maskWorking = thresholdOutput(g, r.output);
    // Exactly the exported segment(): no resize when the sizes agree, else nearest neighbour.
    if (r.maskWorking.size() == image.size())
      r.mask = r.maskWorking;
    else
      cv::resize(r.maskWorking, r.mask, image.size(), 0, 0, cv::INTER_NEAREST);
    r.hasTruth = !truth.empty();
    if (r.hasTruth) r.confusion = imaging::confusion(r.mask, truth);
    r.overlay = imaging::confusionOverlay(image, r.mask, truth);
  } catch (const cv::Exception& e) {
    return fail("applying the filter to a " + sizeText(image.size()) + " image failed: " + e.what());
  }
  return r;
}

}  // namespace handeye::cgp
