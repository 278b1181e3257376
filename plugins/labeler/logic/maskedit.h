#pragma once
// Mask editing tools of the labeler on plain cv::Mat masks (CV_8UC1, 0 / 255). No Qt: every
// tool returns the rectangle it changed so that the page repaints and the undo stack stores
// only that rectangle.

#include <handeye/common/result.h>

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace handeye::labeler {

/// Largest image side the labeler accepts (the project refuses larger images too).
inline constexpr int kMaxImageSide = 8192;

/// Checks that `image` is a non-empty 8-bit grey or BGR image no larger than 8192x8192;
/// "image 'a.png' is 0x0", "image 'big.png' is 9000x100, larger than 8192x8192".
Result<void> checkImage(const cv::Mat& image, const std::string& name);
/// Checks that `mask` is non-empty and has the size of its image;
/// "mask 'img_004.png' is 640x480 but its image is 320x240".
Result<void> checkMaskSize(const cv::Mat& mask, cv::Size imageSize, const std::string& name);

/// The before / after pixels of one edit inside `rect` (both CV_8UC1 of rect's size).
struct MaskPatch {
  cv::Rect rect;
  cv::Mat before;
  cv::Mat after;
  /// True when the edit changed nothing.
  bool empty() const { return rect.area() == 0; }
  /// Bytes the patch holds (for memory accounting).
  std::size_t bytes() const { return before.total() + after.total(); }
};

/// The smallest patch holding every pixel where `before` and `after` differ, searched inside
/// `within` (the whole mask when empty). Both masks must have the same size and type.
MaskPatch diffPatch(const cv::Mat& before, const cv::Mat& after, cv::Rect within = {});
/// Writes the patch's `after` (redo) or `before` (undo) pixels into mask; returns the rectangle.
cv::Rect applyPatch(cv::Mat& mask, const MaskPatch& patch, bool undo);

/// Paints (value 255) or erases (value 0) a round brush of `radius` moved from a to b: a thick
/// line with round caps. Returns the changed bounding rectangle clipped to the mask.
cv::Rect paintSegment(cv::Mat& mask, cv::Point a, cv::Point b, int radius, bool erase);
/// Fills (or erases) a closed polygon. Fewer than 3 points change nothing (empty rect).
cv::Rect fillPolygon(cv::Mat& mask, const std::vector<cv::Point>& polygon, bool erase);
/// Default flood fill tolerance of the labeler (per channel, against the clicked pixel): the
/// largest value whose fill stays on the object in the demo images (test_labeler_logic
/// FloodFill.DefaultToleranceStaysOnTheDemoObjects measures it).
inline constexpr int kDefaultFloodTolerance = 8;
/// The region a flood fill from `seed` selects: the 4-connected pixels whose colour differs
/// from the seed pixel's colour by at most `tolerance` per channel (cv::floodFill with
/// FLOODFILL_FIXED_RANGE). `region` becomes a CV_8UC1 0/255 view of the image's size; returns
/// its bounding box. Fails when the seed lies outside the image.
Result<cv::Rect> floodRegion(const cv::Mat& image, cv::Point seed, int tolerance, cv::Mat& region);
/// Adds (or erases) floodRegion(image, seed, tolerance) in `mask`.
/// Fails when the seed lies outside the image or the sizes disagree.
Result<cv::Rect> floodFillSimilar(cv::Mat& mask, const cv::Mat& image, cv::Point seed,
                                  int tolerance, bool erase);
/// GrabCut seeded by strokes: `strokes` is CV_8UC1 with 1 = foreground stroke, 2 = background
/// stroke, 0 = none. Runs cv::grabCut (GC_INIT_WITH_MASK) on a ROI around the strokes grown by
/// `margin` pixels; the ROI's result replaces the mask inside the ROI (strokes win). Fails
/// without both kinds of stroke or when OpenCV refuses the input.
Result<cv::Rect> grabCutStrokes(cv::Mat& mask, const cv::Mat& image, const cv::Mat& strokes,
                                int iterations = 3, int margin = 24);

/// Records one edit: begin() snapshots the mask, touch() accumulates changed rectangles,
/// finish() returns the before / after patch of the union (empty when nothing changed).
class EditRecorder {
 public:
  /// Starts an edit of `mask` (a snapshot is kept until finish()).
  void begin(const cv::Mat& mask);
  /// Whether an edit is open.
  bool active() const { return m_active; }
  /// Adds a changed rectangle.
  void touch(cv::Rect r) { m_dirty |= r; }
  /// The union of touched rectangles so far.
  cv::Rect dirty() const { return m_dirty; }
  /// Closes the edit and returns what changed in `mask` since begin().
  MaskPatch finish(const cv::Mat& mask);
  /// Drops the open edit without a patch.
  void cancel();

 private:
  cv::Mat m_snapshot;
  cv::Rect m_dirty;
  bool m_active = false;
};

}  // namespace handeye::labeler
