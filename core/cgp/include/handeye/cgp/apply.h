#pragma once
// Applying an evolved filter to an image: the same path the exported main.cpp takes. No Qt.

#include <handeye/cgp/genome.h>
#include <handeye/common/result.h>
#include <handeye/imaging/imaging.h>

#include <opencv2/core.hpp>

namespace handeye::cgp {

/// What applyFilter computes for one image.
struct ApplyResult {
  cv::Mat output;       ///< CV_32FC1 filter output at the working size
  cv::Mat maskWorking;  ///< 0/255 CV_8UC1 thresholded output at the working size
  cv::Mat mask;         ///< maskWorking at the image's size (INTER_NEAREST when they differ)
  /// CV_8UC3 Fig. 5 overlay at the image's size (imaging::confusionOverlay): green true
  /// positive, red false negative, blue false positive; prediction in green without truth.
  cv::Mat overlay;
  bool hasTruth = false;         ///< a truth mask was given
  imaging::Confusion confusion;  ///< mask vs. truth at the image's size (when hasTruth)
};

/// Runs `g` on an 8-bit grey, BGR or BGRA image: cgprt::splitInputs at `working` (INTER_AREA;
/// empty = the image's own size), runFilter, thresholdOutput, then up-sampling of the mask with
/// INTER_NEAREST to the image's size -- bit for bit what an exported program writes. `truth`
/// (optional, CV_8UC1 non-zero = foreground, the image's size) adds the confusion counts.
/// Fails on an invalid genome, an empty image, an image that is not 8-bit with 1, 3 or 4
/// channels ("image is 16-bit with 3 channels; expected 8-bit grey, BGR or BGRA"), a bad working
/// size, a truth mask of another size ("truth mask is 640x480 but its image is 320x240"), or
/// an OpenCV error (message quoted).
Result<ApplyResult> applyFilter(const Genome& g, const cv::Mat& image8u, cv::Size working,
                                const cv::Mat& truth = cv::Mat());

}  // namespace handeye::cgp
