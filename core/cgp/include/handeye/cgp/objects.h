#pragma once
// The object filter of a final filter: which connected components of its thresholded masks stay
// foreground, learnt from labelled images (ilastik's object classification, in its simplest
// form: an interval per shape feature). No Qt.

#include <handeye/cgp/evolution.h>
#include <handeye/cgp/genome.h>
#include <handeye/imaging/imaging.h>

#include <cgpruntime.h>

#include <opencv2/core.hpp>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace handeye::cgp {

/// What learnObjects() found: the bounds, and the pooled confusion of the masks before and
/// after them.
struct ObjectFit {
  cgprt::ObjectBounds bounds;  ///< inactive when no bounds raise the MCC
  imaging::Confusion before, after;
};

/// Collects the components of predicted masks against their truth, then chooses the bounds.
class ObjectLearner {
 public:
  /// Adds one predicted 0/255 mask and its truth (CV_8UC1, non-zero = foreground, same size).
  void add(const cv::Mat& predicted, const cv::Mat& truth);
  /// The intervals of area, width and elongation (cgprt::ObjectShape) that maximise the MCC of
  /// the kept components over every mask added, pooled. Coordinate ascent: one feature's best
  /// interval at a time (exhaustive over the components' values, at most 512 candidate cuts per
  /// feature), until no feature raises the MCC, from each of the six feature orders; the best
  /// end wins. A bound lies halfway (geometrically) between the last kept and the first dropped
  /// value, so that new images' components a little outside the labelled ones' range keep their
  /// side.
  ///
  /// `margin` (EvolveParams::objectMargin; 0: none) bounds the sides the training images leave
  /// open: the components kept that are mostly object span some range of each feature; a bound
  /// a factor `margin` beyond that range (`margin` squared for the area, which grows with the
  /// square of the size) is set where it lowers the training MCC by nothing (it drops nothing,
  /// or only components that are mostly background), and where it is tighter than the bound
  /// found above. New images' components far larger, wider, thinner or longer than any object
  /// the filter kept are then dropped, where the training images had no such component to
  /// learn from. Without a margin, bounds that do not raise the MCC are not set: a filter that
  /// gains nothing stays inactive.
  ObjectFit learn(double margin) const;
  std::size_t components() const { return m_parts.size(); }

 private:
  struct Part {
    cgprt::ObjectShape shape;
    std::int64_t tp = 0, fp = 0;  ///< its pixels that are foreground / background in truth
  };
  /// The pooled confusion of the masks added with the components `b` drops cleared.
  imaging::Confusion confusionOf(const cgprt::ObjectBounds& b) const;
  /// learn()'s margins, added to `fit` (its bounds and `after`).
  void addMargins(ObjectFit& fit, double margin) const;

  std::vector<Part> m_parts;
  std::int64_t m_positives = 0, m_negatives = 0;  ///< truth pixels of every mask added
};

/// Chooses ObjectBounds::grow for bounds learnt by ObjectLearner: of the growths 0, 1, -1, 2,
/// -2 ... up to +-maxGrow pixels (cgprt::growMask), the first with the largest pooled MCC of
/// the masks through the bounds; every candidate is counted as the masks are added, so nothing
/// is kept but the counts. A growth is chosen only when it raises the MCC.
class GrowthLearner {
 public:
  GrowthLearner(const cgprt::ObjectBounds& bounds, int maxGrow);
  /// Adds one predicted 0/255 mask and its truth (CV_8UC1, non-zero = foreground, same size).
  void add(const cv::Mat& predicted, const cv::Mat& truth);
  /// `fit` (the bounds given to the constructor) with the chosen growth and its confusion.
  ObjectFit choose(ObjectFit fit) const;

 private:
  cgprt::ObjectBounds m_bounds;
  std::vector<int> m_grows;                   ///< the candidates, 0 first
  std::vector<imaging::Confusion> m_counts;  ///< per candidate, pooled
};

/// Fills image i's predicted 0/255 mask and its truth (CV_8UC1, non-zero = foreground).
using MaskSource = std::function<void(std::size_t i, cv::Mat& predicted, cv::Mat& truth)>;
/// The whole object filter of `count` masks: ObjectLearner::learn(margin), then, when
/// maxGrow > 0, GrowthLearner on the same masks. `mask` is called once per image for the
/// bounds and once more for the growth, so that no mask need be kept.
ObjectFit learnObjectFilter(std::size_t count, const MaskSource& mask, double margin, int maxGrow);

/// The bounds as a user reads them, e.g. "area >= 31.5, elongation <= 1.97", "width 2.5-14",
/// "area <= 3130" (3 significant digits, whole numbers from 100), "area >= 31.5, grown by 1
/// pixel", "any shape, shrunk by 2 pixels"; "every component" when inactive.
std::string describeObjects(const cgprt::ObjectBounds& b);

/// learnObjects of a final filter's masks (runFilter, thresholdOutput with its threshold and
/// inversion, without its own object filter) on `samples`; `margin` as ObjectLearner::learn;
/// then, when maxGrow > 0, GrowthLearner on the same masks (computed again: only counts are kept).
ObjectFit learnObjects(const Genome& g, const std::vector<Sample>& samples, double margin, int maxGrow);

/// A genome scored on its masks as they are (runFilter, thresholdOutput with its inversion and
/// object filter; never inverted again): the pooled confusion of `samples`, its MCC (negative
/// when the masks anti-correlate), IoU, precision and recall; the genome's own threshold and
/// inversion.
Score scoreMasks(const Genome& g, const std::vector<Sample>& samples);
/// The Score scoreMasks() gives for masks of `g` whose pooled confusion is `c`.
Score maskScore(const Genome& g, const imaging::Confusion& c);

}  // namespace handeye::cgp
