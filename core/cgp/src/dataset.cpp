// makeDataset: checks the labelled images of a run at the entry point (STYLE.md 7) and turns
// them into the seven CGP-IP input planes at working size (compact 8-bit planes).
#include <handeye/cgp/evolution.h>

#include <opencv2/core.hpp>

#include <string>

namespace handeye::cgp {
namespace {

std::string sizeText(cv::Size s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }

}  // namespace

Result<Dataset> makeDataset(const std::vector<LabelledImage>& images, cv::Size workingSize,
                            bool requireValidation) {
  if (workingSize.width < 0 || workingSize.height < 0 ||
      (workingSize.width == 0) != (workingSize.height == 0))
    return fail("working size " + sizeText(workingSize) + " is invalid (give both sides or none)");
  Dataset dataset;
  const LabelledImage* first = nullptr;
  std::int64_t foreground = 0, pixels = 0;
  for (const LabelledImage& li : images) {
    if (li.image.empty()) return fail("image '" + li.name + "' is empty");
    if (li.mask.empty()) continue;  // unlabelled images take no part in a run
    if (li.image.depth() != CV_8U || (li.image.channels() != 1 && li.image.channels() != 3))
      return fail("image '" + li.name + "' is not 8-bit grey or BGR");
    if (li.mask.type() != CV_8UC1)
      return fail("mask of '" + li.name + "' is not an 8-bit single-channel image");
    if (li.mask.size() != li.image.size())
      return fail("mask of '" + li.name + "' is " + sizeText(li.mask.size()) + " but its image is " +
                  sizeText(li.image.size()));
    if (first == nullptr) {
      first = &li;
    } else if (li.image.size() != first->image.size()) {
      return fail("image '" + li.name + "' is " + sizeText(li.image.size()) + " but '" + first->name +
                  "' is " + sizeText(first->image.size()) + "; all images of a run must have one size");
    }
    Sample s;
    s.name = li.name;
    try {
      auto inputs = imaging::inputChannels8(li.image, workingSize);
      if (!inputs.ok()) return fail("image '" + li.name + "': " + inputs.message());
      s.inputs = std::move(inputs.value());
      const cv::Size size = s.inputs[0].size();
      cv::Mat binary = (li.mask != 0);  // 0/255
      s.mask = size == binary.size() ? binary : imaging::resizeMask(binary, size);
    } catch (const cv::Exception& e) {
      return fail("image '" + li.name + "' cannot be prepared: " + e.what());
    }
    if (li.validation) {
      dataset.validation.push_back(std::move(s));
    } else {
      foreground += cv::countNonZero(s.mask);
      pixels += static_cast<std::int64_t>(s.mask.total());
      dataset.train.push_back(std::move(s));
    }
  }
  if (dataset.train.empty()) return fail("no training image has a mask");
  if (foreground == 0) return fail("the masks of the training images are all background");
  if (foreground == pixels) return fail("the masks of the training images are all foreground");
  if (requireValidation && dataset.validation.empty())
    return fail("the validation set is empty (mark at least one image as validation)");
  return dataset;
}

}  // namespace handeye::cgp
