#pragma once
// cgpruntime: the CGP-IP function set (paper 000, Table I) on single-channel CV_32F images.
// This header and cgpruntime.cpp depend on OpenCV only (core, imgproc, video, features2d) and
// are copied verbatim into every exported filter, so an exported program computes exactly
// what the engine computed. The reference table resources/cgp-functions.tsv documents every
// function (meaning, parameters read, OpenCV call); a test checks table and code agree.

#include <opencv2/core.hpp>

#include <string_view>

namespace cgprt {

/// Node parameters of Table II: a real p0, integers p1, p2 in [-16, 16], Gabor frequency in
/// [0, 16] and orientation in [-8, 8]. Functions clamp/map them to valid OpenCV arguments.
struct Params {
  double p0 = 0.0;
  int p1 = 0;
  int p2 = 0;
  int gaborFreq = 0;
  int gaborOrient = 0;
};

/// Which genes a function reads; genes it does not read are neutral (used for reuse caching).
enum Uses : unsigned {
  kUsesA = 1u << 0,       ///< connection 0
  kUsesB = 1u << 1,       ///< connection 1
  kUsesP0 = 1u << 2,
  kUsesP1 = 1u << 3,
  kUsesP2 = 1u << 4,
  kUsesGaborFreq = 1u << 5,
  kUsesGaborOrient = 1u << 6,
  kInputSelect = 1u << 7,  ///< INP / INPP / SKIP: handled by the evaluator (input pointer)
};

/// Per-thread scratch buffers so that steady-state evaluation allocates nothing.
struct Scratch {
  cv::Mat t[6];
};

/// dst = f(a, b, params). dst is reused when it already has a's size and CV_32F type. Every
/// kernel leaves dst finite (no NaN / Inf) and the size and type of a.
using Kernel = void (*)(const cv::Mat& a, const cv::Mat& b, const Params& p, cv::Mat& dst,
                        Scratch& s);

struct FunctionInfo {
  const char* name;  ///< as in Table I, e.g. "gauss", "MorphologyTopHat", or "INP"
  unsigned uses;     ///< Uses bits
  Kernel kernel;     ///< nullptr for input-selection functions
};

/// The whole function set, in a fixed order (the genome's function gene indexes it).
const FunctionInfo* functions();
int functionCount();
/// Index of a function by exact name, -1 when unknown.
int findFunction(std::string_view name);

/// Replaces NaN by 0 and clamps to [-kLimit, kLimit]; every kernel ends with it.
inline constexpr float kLimit = 1.0e6f;
void sanitize(cv::Mat& m);

/// Applies function `index` (not an input-selection one).
inline void apply(int index, const cv::Mat& a, const cv::Mat& b, const Params& p, cv::Mat& dst,
                  Scratch& s) {
  functions()[index].kernel(a, b, p, dst, s);
}

}  // namespace cgprt
