#include <handeye/cgp/objects.h>

#include <handeye/common/numbers.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>

namespace handeye::cgp {

namespace {

constexpr int kFeatures = 3;
constexpr std::size_t kMaxCuts = 512;
/// The smallest area, width and elongation a component can have (one pixel: area 1, width 2;
/// every shape: elongation 1).
constexpr std::array<double, kFeatures> kSmallest{1.0, 2.0, 1.0};

double feature(const cgprt::ObjectShape& s, int f) {
  return f == 0 ? s.area : f == 1 ? s.width : s.elongation;
}
double& lowBound(cgprt::ObjectBounds& b, int f) {
  return f == 0 ? b.minArea : f == 1 ? b.minWidth : b.minElongation;
}
double& highBound(cgprt::ObjectBounds& b, int f) {
  return f == 0 ? b.maxArea : f == 1 ? b.maxWidth : b.maxElongation;
}

double mccOf(std::int64_t tp, std::int64_t fp, std::int64_t positives, std::int64_t negatives) {
  imaging::Confusion c;
  c.tp = tp;
  c.fp = fp;
  c.fn = positives - tp;
  c.tn = negatives - fp;
  return imaging::mcc(c);
}

}  // namespace

void ObjectLearner::add(const cv::Mat& predicted, const cv::Mat& truth) {
  CV_Assert(predicted.type() == CV_8UC1 && truth.type() == CV_8UC1 && predicted.size() == truth.size());
  cv::Mat labels;
  const std::vector<cgprt::ObjectShape> shapes = cgprt::objectShapes(predicted, labels);
  const std::size_t first = m_parts.size();
  for (const cgprt::ObjectShape& s : shapes) m_parts.push_back(Part{s, 0, 0});
  const std::int64_t fg = cv::countNonZero(truth);
  m_positives += fg;
  m_negatives += static_cast<std::int64_t>(truth.total()) - fg;
  if (shapes.empty()) return;
  for (int y = 0; y < labels.rows; ++y) {
    const int* l = labels.ptr<int>(y);
    const unsigned char* t = truth.ptr<unsigned char>(y);
    for (int x = 0; x < labels.cols; ++x) {
      if (l[x] == 0) continue;
      Part& p = m_parts[first + static_cast<std::size_t>(l[x] - 1)];
      (t[x] ? p.tp : p.fp) += 1;
    }
  }
}

imaging::Confusion ObjectLearner::confusionOf(const cgprt::ObjectBounds& b) const {
  imaging::Confusion c;
  for (const Part& p : m_parts)
    if (b.keeps(p.shape)) {
      c.tp += p.tp;
      c.fp += p.fp;
    }
  c.fn = m_positives - c.tp;
  c.tn = m_negatives - c.fp;
  return c;
}

ObjectFit ObjectLearner::learn(double margin) const {
  ObjectFit fit;
  fit.before = confusionOf(fit.bounds);
  fit.after = fit.before;
  const double start = imaging::mcc(fit.before);
  double bestMcc = start;

  // One feature's best interval with the other bounds fixed; returns whether it raised `mcc`.
  auto ascend = [&](cgprt::ObjectBounds& b, int f, double& mcc) {
    cgprt::ObjectBounds others = b;
    lowBound(others, f) = 0.0;
    highBound(others, f) = cgprt::ObjectBounds::kNone;
    std::vector<const Part*> kept;
    for (const Part& p : m_parts)
      if (others.keeps(p.shape)) kept.push_back(&p);
    if (kept.empty()) return false;
    std::stable_sort(kept.begin(), kept.end(),
                     [f](const Part* a, const Part* c) { return feature(a->shape, f) < feature(c->shape, f); });
    // Groups of equal values, merged into at most kMaxCuts runs of neighbouring values.
    std::vector<double> lo, hi;           // each group's lowest and highest value
    std::vector<std::int64_t> tp{0}, fp{0};  // prefix sums over the groups
    const std::size_t per = (kept.size() + kMaxCuts - 1) / kMaxCuts;
    for (std::size_t i = 0; i < kept.size();) {
      std::size_t j = std::min(kept.size(), i + per);
      while (j < kept.size() && feature(kept[j]->shape, f) == feature(kept[j - 1]->shape, f)) ++j;
      lo.push_back(feature(kept[i]->shape, f));
      hi.push_back(feature(kept[j - 1]->shape, f));
      std::int64_t t = 0, p = 0;
      for (std::size_t k = i; k < j; ++k) {
        t += kept[k]->tp;
        p += kept[k]->fp;
      }
      tp.push_back(tp.back() + t);
      fp.push_back(fp.back() + p);
      i = j;
    }
    // Components the other bounds drop count neither way; the interval [i, j] of groups is kept.
    const std::size_t m = lo.size();
    std::size_t bi = 0, bj = 0;
    bool raised = false;
    for (std::size_t i = 0; i < m; ++i)
      for (std::size_t j = i; j < m; ++j) {
        const double v = mccOf(tp[j + 1] - tp[i], fp[j + 1] - fp[i], m_positives, m_negatives);
        if (v > mcc + 1e-12) {
          mcc = v;
          bi = i;
          bj = j;
          raised = true;
        }
      }
    if (!raised) return false;
    lowBound(b, f) = bi == 0 ? 0.0 : std::sqrt(hi[bi - 1] * lo[bi]);
    highBound(b, f) = bj + 1 == m ? cgprt::ObjectBounds::kNone : std::sqrt(hi[bj] * lo[bj + 1]);
    return true;
  };

  std::array<int, kFeatures> order{0, 1, 2};
  do {
    cgprt::ObjectBounds b;
    double mcc = start;
    for (bool raised = true; raised;) {
      raised = false;
      for (int f : order) raised = ascend(b, f, mcc) || raised;
    }
    // The bounds chosen; the MCC they give is counted again (a bound at a midpoint keeps the
    // same components as the interval it came from).
    const imaging::Confusion c = confusionOf(b);
    if (imaging::mcc(c) > bestMcc + 1e-12) {
      bestMcc = imaging::mcc(c);
      fit.bounds = b;
      fit.after = c;
    }
  } while (std::next_permutation(order.begin(), order.end()));
  if (margin >= 1.0) addMargins(fit, margin);
  return fit;
}

void ObjectLearner::addMargins(ObjectFit& fit, double margin) const {
  // The range of each feature over the components the bounds keep that are mostly object.
  std::array<double, kFeatures> low, high;
  low.fill(std::numeric_limits<double>::infinity());
  high.fill(-std::numeric_limits<double>::infinity());
  bool any = false;
  for (const Part& p : m_parts)
    if (p.tp > p.fp && fit.bounds.keeps(p.shape)) {
      any = true;
      for (int f = 0; f < kFeatures; ++f) {
        low[f] = std::min(low[f], feature(p.shape, f));
        high[f] = std::max(high[f], feature(p.shape, f));
      }
    }
  if (!any) return;
  double mcc = imaging::mcc(fit.after);
  // Each bound in turn, kept only when the training MCC does not fall (it drops nothing, or
  // only what is mostly background).
  auto tryBound = [&](double& bound, double value, bool lower) {
    if (lower ? value <= bound : value >= bound) return;
    const double old = bound;
    bound = value;
    const imaging::Confusion c = confusionOf(fit.bounds);
    if (imaging::mcc(c) >= mcc - 1e-12) {
      mcc = std::max(mcc, imaging::mcc(c));
      fit.after = c;
    } else {
      bound = old;
    }
  };
  for (int f = 0; f < kFeatures; ++f) {
    const double factor = f == 0 ? margin * margin : margin;  // area grows with the square of size
    // A lower bound at or below the smallest value any component has would drop nothing.
    if (low[f] / factor > kSmallest[f]) tryBound(lowBound(fit.bounds, f), low[f] / factor, true);
    tryBound(highBound(fit.bounds, f), high[f] * factor, false);
  }
}

GrowthLearner::GrowthLearner(const cgprt::ObjectBounds& bounds, int maxGrow) : m_bounds(bounds) {
  m_bounds.grow = 0;
  m_grows.push_back(0);
  for (int k = 1; k <= maxGrow; ++k) {
    m_grows.push_back(k);
    m_grows.push_back(-k);
  }
  m_counts.resize(m_grows.size());
}

void GrowthLearner::add(const cv::Mat& predicted, const cv::Mat& truth) {
  CV_Assert(predicted.type() == CV_8UC1 && truth.type() == CV_8UC1 && predicted.size() == truth.size());
  cv::Mat kept = predicted.clone();
  cgprt::keepObjects(kept, m_bounds);
  for (std::size_t k = 0; k < m_grows.size(); ++k) {
    cv::Mat grown = kept.clone();
    cgprt::growMask(grown, m_grows[k]);
    m_counts[k] += imaging::confusion(grown, truth);
  }
}

ObjectFit GrowthLearner::choose(ObjectFit fit) const {
  std::size_t best = 0;
  for (std::size_t k = 1; k < m_grows.size(); ++k)
    if (imaging::mcc(m_counts[k]) > imaging::mcc(m_counts[best]) + 1e-12) best = k;
  fit.bounds.grow = m_grows[best];
  fit.after = m_counts[best];
  return fit;
}

std::string describeObjects(const cgprt::ObjectBounds& b) {
  if (!b.active()) return "every component";
  auto number = [](double v) { return v >= 100.0 ? numbers::fixed(v, 0) : numbers::general(v, 3); };
  std::string s;
  auto add = [&](const char* name, double lo, double hi) {
    const bool hasLo = lo > 0.0, hasHi = hi < cgprt::ObjectBounds::kNone;
    if (!hasLo && !hasHi) return;
    s += (s.empty() ? "" : ", ") + std::string(name);
    if (hasLo && hasHi)
      s += " " + number(lo) + "-" + number(hi);
    else
      s += hasLo ? " >= " + number(lo) : " <= " + number(hi);
  };
  add("area", b.minArea, b.maxArea);
  add("width", b.minWidth, b.maxWidth);
  add("elongation", b.minElongation, b.maxElongation);
  if (b.grow != 0) {
    const int n = b.grow > 0 ? b.grow : -b.grow;
    s += (s.empty() ? "any shape" : "") + std::string(b.grow > 0 ? ", grown by " : ", shrunk by ") +
         std::to_string(n) + (n == 1 ? " pixel" : " pixels");
  }
  return s;
}

ObjectFit learnObjectFilter(std::size_t count, const MaskSource& mask, double margin, int maxGrow) {
  cv::Mat predicted, truth;
  ObjectLearner learner;
  for (std::size_t i = 0; i < count; ++i) {
    mask(i, predicted, truth);
    learner.add(predicted, truth);
  }
  const ObjectFit fit = learner.learn(margin);
  if (maxGrow <= 0) return fit;
  GrowthLearner growth(fit.bounds, maxGrow);
  for (std::size_t i = 0; i < count; ++i) {
    mask(i, predicted, truth);
    growth.add(predicted, truth);
  }
  return growth.choose(fit);
}

ObjectFit learnObjects(const Genome& g, const std::vector<Sample>& samples, double margin, int maxGrow) {
  Genome plain = g;
  plain.objects = cgprt::ObjectBounds{};
  return learnObjectFilter(
      samples.size(),
      [&](std::size_t i, cv::Mat& predicted, cv::Mat& truth) {
        predicted = thresholdOutput(plain, runFilter(plain, samples[i].inputs));
        truth = samples[i].mask;
      },
      margin, maxGrow);
}

Score scoreMasks(const Genome& g, const std::vector<Sample>& samples) {
  imaging::Confusion c;
  for (const Sample& s : samples) c += imaging::confusion(thresholdOutput(g, runFilter(g, s.inputs)), s.mask);
  return maskScore(g, c);
}

Score maskScore(const Genome& g, const imaging::Confusion& c) {
  Score out;
  out.mcc = imaging::mcc(c);
  out.fitness = 1.0 - out.mcc;
  out.iou = imaging::iou(c);
  out.precision = imaging::precision(c);
  out.recall = imaging::recall(c);
  out.inverted = g.inverted;
  out.threshold = g.threshold;
  out.confusion = c;
  return out;
}

}  // namespace handeye::cgp
