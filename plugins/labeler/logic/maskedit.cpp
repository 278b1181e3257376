#include "maskedit.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>

namespace handeye::labeler {

namespace {
std::string sizeText(cv::Size s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }
}  // namespace

Result<void> checkImage(const cv::Mat& image, const std::string& name) {
  if (image.empty() || image.cols <= 0 || image.rows <= 0)
    return fail("image '" + name + "' is " + sizeText({image.cols, image.rows}));
  if (image.cols > kMaxImageSide || image.rows > kMaxImageSide)
    return fail("image '" + name + "' is " + sizeText(image.size()) + ", larger than 8192x8192");
  if (image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3))
    return fail("image '" + name + "' is not an 8-bit grey or colour image");
  return success();
}

Result<void> checkMaskSize(const cv::Mat& mask, cv::Size imageSize, const std::string& name) {
  if (mask.empty()) return fail("mask '" + name + "' is empty");
  if (mask.size() != imageSize)
    return fail("mask '" + name + "' is " + sizeText(mask.size()) + " but its image is " +
                sizeText(imageSize));
  return success();
}

MaskPatch diffPatch(const cv::Mat& before, const cv::Mat& after, cv::Rect within) {
  MaskPatch patch;
  CV_Assert(before.size() == after.size() && before.type() == after.type());
  const cv::Rect whole(0, 0, before.cols, before.rows);
  within = within.area() > 0 ? (within & whole) : whole;
  if (within.area() == 0) return patch;
  cv::Mat diff;
  cv::compare(before(within), after(within), diff, cv::CMP_NE);
  if (before.channels() > 1) diff = diff.reshape(1, diff.rows);  // never for masks
  const cv::Rect box = cv::boundingRect(diff);
  if (box.area() == 0) return patch;
  patch.rect = box + within.tl();
  patch.before = before(patch.rect).clone();
  patch.after = after(patch.rect).clone();
  return patch;
}

cv::Rect applyPatch(cv::Mat& mask, const MaskPatch& patch, bool undo) {
  if (patch.empty()) return {};
  (undo ? patch.before : patch.after).copyTo(mask(patch.rect));
  return patch.rect;
}

cv::Rect paintSegment(cv::Mat& mask, cv::Point a, cv::Point b, int radius, bool erase) {
  radius = std::max(radius, 0);
  const cv::Scalar value(erase ? 0 : 255);
  // A round brush: discs at both ends plus the thick line between them (cv::line's round caps
  // are only approximate for thickness > 1, the discs make the ends exact).
  cv::circle(mask, a, radius, value, cv::FILLED, cv::LINE_8);
  if (a != b) {
    cv::circle(mask, b, radius, value, cv::FILLED, cv::LINE_8);
    cv::line(mask, a, b, value, 2 * radius + 1, cv::LINE_8);
  }
  const cv::Rect box(std::min(a.x, b.x) - radius - 1, std::min(a.y, b.y) - radius - 1,
                     std::abs(a.x - b.x) + 2 * radius + 3, std::abs(a.y - b.y) + 2 * radius + 3);
  return box & cv::Rect(0, 0, mask.cols, mask.rows);
}

cv::Rect fillPolygon(cv::Mat& mask, const std::vector<cv::Point>& polygon, bool erase) {
  if (polygon.size() < 3) return {};
  const std::vector<std::vector<cv::Point>> polys{polygon};
  cv::fillPoly(mask, polys, cv::Scalar(erase ? 0 : 255), cv::LINE_8);
  return cv::boundingRect(polygon) & cv::Rect(0, 0, mask.cols, mask.rows);
}

Result<cv::Rect> floodRegion(const cv::Mat& image, cv::Point seed, int tolerance, cv::Mat& region) {
  if (image.empty()) return fail("flood fill needs an image");
  if (!cv::Rect(0, 0, image.cols, image.rows).contains(seed))
    return fail("flood fill seed (" + std::to_string(seed.x) + ", " + std::to_string(seed.y) +
                ") is outside the image");
  tolerance = std::clamp(tolerance, 0, 255);
  try {
    cv::Mat border = cv::Mat::zeros(image.rows + 2, image.cols + 2, CV_8UC1);
    cv::Rect box;
    const cv::Scalar diff = cv::Scalar::all(tolerance);
    cv::Mat work = image;  // floodFill does not modify the image with FLOODFILL_MASK_ONLY
    // FIXED_RANGE: every pixel is compared with the clicked one, so a slow gradient cannot
    // carry the fill across the whole image; 4-connected, so it does not leak through
    // diagonal gaps.
    cv::floodFill(work, border, seed, cv::Scalar(), &box, diff, diff,
                  4 | cv::FLOODFILL_MASK_ONLY | cv::FLOODFILL_FIXED_RANGE | (255 << 8));
    region = border(cv::Rect(1, 1, image.cols, image.rows));
    return box;
  } catch (const cv::Exception& e) {
    return fail("flood fill failed: " + e.msg);
  }
}

Result<cv::Rect> floodFillSimilar(cv::Mat& mask, const cv::Mat& image, cv::Point seed,
                                  int tolerance, bool erase) {
  if (image.empty() || mask.size() != image.size())
    return fail("flood fill needs a mask of the image's size");
  cv::Mat region;
  HANDEYE_TRY(box, floodRegion(image, seed, tolerance, region));
  mask.setTo(cv::Scalar(erase ? 0 : 255), region);
  return box.value();
}

Result<cv::Rect> grabCutStrokes(cv::Mat& mask, const cv::Mat& image, const cv::Mat& strokes,
                                int iterations, int margin) {
  if (image.empty() || mask.size() != image.size() || strokes.size() != image.size())
    return fail("grabcut needs a mask and strokes of the image's size");
  const cv::Rect fgBox = cv::boundingRect(strokes == 1);
  const cv::Rect bgBox = cv::boundingRect(strokes == 2);
  if (fgBox.area() == 0) return fail("grabcut needs a foreground stroke (left button)");
  if (bgBox.area() == 0) return fail("grabcut needs a background stroke (right button)");
  cv::Rect roi = fgBox | bgBox;
  roi = cv::Rect(roi.x - margin, roi.y - margin, roi.width + 2 * margin, roi.height + 2 * margin) &
        cv::Rect(0, 0, image.cols, image.rows);
  try {
    cv::Mat colour;
    if (image.channels() == 1)
      cv::cvtColor(image(roi), colour, cv::COLOR_GRAY2BGR);
    else
      colour = image(roi).clone();
    // Seed: the current mask as "probably", the strokes as certain.
    cv::Mat gc(roi.size(), CV_8UC1);
    gc.setTo(cv::GC_PR_BGD);
    gc.setTo(cv::GC_PR_FGD, mask(roi) != 0);
    gc.setTo(cv::GC_FGD, strokes(roi) == 1);
    gc.setTo(cv::GC_BGD, strokes(roi) == 2);
    cv::Mat bgModel, fgModel;
    cv::grabCut(colour, gc, cv::Rect(), bgModel, fgModel, std::max(iterations, 1),
                cv::GC_INIT_WITH_MASK);
    cv::Mat fg = (gc == cv::GC_FGD) | (gc == cv::GC_PR_FGD);
    fg.copyTo(mask(roi));
    return roi;
  } catch (const cv::Exception& e) {
    return fail("grabcut failed: " + e.msg);
  }
}

void EditRecorder::begin(const cv::Mat& mask) {
  mask.copyTo(m_snapshot);
  m_dirty = {};
  m_active = true;
}

MaskPatch EditRecorder::finish(const cv::Mat& mask) {
  MaskPatch patch;
  if (m_active && m_dirty.area() > 0 && m_snapshot.size() == mask.size())
    patch = diffPatch(m_snapshot, mask, m_dirty);
  cancel();
  return patch;
}

void EditRecorder::cancel() {
  m_snapshot.release();
  m_dirty = {};
  m_active = false;
}

}  // namespace handeye::labeler
