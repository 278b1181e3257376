#pragma once
// cgpruntime: the CGP-IP function set (paper 000, Table I) on single-channel CV_32F images.
// This header and cgpruntime.cpp depend on OpenCV only (core, imgproc, video, features2d) and
// are copied verbatim into every exported filter, so an exported program computes exactly
// what the engine computed. The reference table resources/cgp-functions.tsv documents every
// function (meaning, parameters read, OpenCV call); a test checks table and code agree.

#include <opencv2/core.hpp>

#include <array>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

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
  /// The same function for CV_32FC1 inputs that are already finite within [-kLimit, kLimit]
  /// (splitInputs' planes and every kernel's output are): where the function cannot leave that
  /// range (max, min, erosion, dilation, shifts, thresholds ...) it skips the final sanitising
  /// pass. On such inputs its result is bit-identical to `kernel`'s; the engine uses it.
  Kernel kernelInRange;
};

/// The whole function set, in a fixed order (the genome's function gene indexes it).
const FunctionInfo* functions();
int functionCount();
/// Index of a function by exact name, -1 when unknown.
int findFunction(std::string_view name);

/// Whether gauss and unsharpen blur by the runtime's own AVX2 + FMA code, which gives the bits
/// of cv::GaussianBlur (checked once per process against this OpenCV; widths that are a multiple
/// of 8, two rows or more, whole images); otherwise they call cv::GaussianBlur.
bool fastGaussActive();

/// Replaces NaN by 0 and clamps to [-kLimit, kLimit]; every kernel ends with it.
inline constexpr float kLimit = 1.0e6f;
void sanitize(cv::Mat& m);

// Kernel behaviour in detail (functions engineer): dst may be the same Mat as a or b; a b that
// is empty or not of a's size is replaced by a; non-CV_32FC1 inputs are converted (first
// channel); an empty a gives an empty dst; "const" reads only a's size, not its pixels; an
// OpenCV exception inside a kernel gives an all-zero dst. Kernels never throw.
/// Applies function `index` (not an input-selection one).
inline void apply(int index, const cv::Mat& a, const cv::Mat& b, const Params& p, cv::Mat& dst,
                  Scratch& s) {
  functions()[index].kernel(a, b, p, dst, s);
}

// ---- Additions (functions engineer): input channels and named wrappers for exported code ----

/// Brings any imgcodecs result (8/16-bit, float; 1 to 4 channels) to 8-bit grey or BGR as
/// handeye imports image files: 16-bit values / 257 rounded, float files in [0, 1] times 255
/// (other floats saturated), BGRA to BGR (the alpha dropped), 2 channels to the first. Read
/// with cv::imread(path, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR), which also turns a camera
/// JPEG upright by its EXIF orientation, and pass the result here: the pixels handeye stores.
cv::Mat toEightBit(const cv::Mat& image);

/// The name of page `index` (from 0) of a file of `count` pages whose stem is `stem`, as
/// handeye stores an image stack's pages and names their masks: the stem itself for a file of
/// one page, else the stem, '_' and the page's number from 1 in at least 3 digits
/// ("stack_001" ... "stack_040"). Read a multi-page TIFF with cv::imreadmulti.
std::string pageName(const std::string& stem, int index, int count);

/// Splits an 8-bit image into the 7 program inputs grey, R, G, B, H, S, V as CV_32FC1 in
/// [0, 255] (grey via COLOR_BGR2GRAY, HSV via COLOR_BGR2HSV with H scaled by 255/180). A
/// 3-channel image is BGR, a 4-channel one BGRA; a 1-channel image gives R = G = B = V = grey
/// and H = S = 0; other depths are saturate-converted to 8 bits first. When `working` is
/// non-empty the image is first resized to it with INTER_AREA. An empty or unusable image
/// leaves all seven outputs empty (never throws).
void splitInputs(const cv::Mat& image8u, cv::Size working, std::array<cv::Mat, 7>& out);

/// The same seven inputs in their compact 8-bit form (CV_8UC1, a quarter of the memory):
/// grey, R, G, B, OpenCV's hue in [0, 180), S, V; for a 1-channel image the grey planes share
/// one buffer. inputToFloat(out[k], k, f) gives exactly splitInputs' plane k. Same failure rule.
void splitInputs8(const cv::Mat& image8u, cv::Size working, std::array<cv::Mat, 7>& out);
/// Input plane `k` as CV_32FC1: a CV_32FC1 plane is shared as it is; a CV_8UC1 plane of
/// splitInputs8 is converted (the hue, k = 4, scaled by 255/180), bit-identical to splitInputs.
void inputToFloat(const cv::Mat& plane, int k, cv::Mat& out);

/// Number of program inputs the input-selection functions cycle over (grey, R, G, B, H, S, V).
inline constexpr int kInputCount = 7;

/// Input pointer after an input-selection function: INP returns input[ptr] then ptr + 1,
/// INPP returns input[ptr] then ptr - 1, SKIP first moves ptr by p1 then returns input[ptr]
/// (all mod kInputCount, non-negative). `selected` receives the input index to return.
/// Returns false (and leaves ptr) when `index` is not an input-selection function.
bool selectInput(int index, const Params& p, int& ptr, int& selected);

// ---- The object filter: the connected components a final mask keeps ------------------------

/// The shape of one 8-connected component of a mask.
struct ObjectShape {
  double area = 0.0;        ///< pixels
  double width = 0.0;       ///< 2 x the largest Euclidean distance of a pixel to the background
  double elongation = 1.0;  ///< sqrt of the ratio of the pixel coordinates' covariance eigenvalues
};

/// Intervals a component's shape must lie in to stay foreground (closed; the defaults keep all).
struct ObjectBounds {
  static constexpr double kNone = std::numeric_limits<double>::infinity();
  double minArea = 0.0, maxArea = kNone;
  double minWidth = 0.0, maxWidth = kNone;
  double minElongation = 0.0, maxElongation = kNone;
  /// After the components are kept: the mask grows by this many pixels (city-block: one 3x3
  /// cross dilation per pixel), or shrinks by -grow (erosion). 0: it stays as kept.
  int grow = 0;
  /// Whether any bound can drop a component (the defaults cannot).
  bool dropsComponents() const {
    return minArea > 0.0 || maxArea < kNone || minWidth > 0.0 || maxWidth < kNone || minElongation > 0.0 ||
           maxElongation < kNone;
  }
  /// Whether the filter changes any mask: it can drop components or it grows or shrinks them.
  bool active() const { return dropsComponents() || grow != 0; }
  bool keeps(const ObjectShape& s) const {
    return s.area >= minArea && s.area <= maxArea && s.width >= minWidth && s.width <= maxWidth &&
           s.elongation >= minElongation && s.elongation <= maxElongation;
  }
  bool operator==(const ObjectBounds&) const = default;
};

/// Labels the 8-connected components of a CV_8UC1 mask (non-zero = foreground) into `labels`
/// (CV_32SC1, 0 = background, components 1..n in cv::connectedComponents' order) and returns
/// their shapes (element k - 1 for label k). The width comes from cv::distanceTransform
/// (DIST_L2, DIST_MASK_PRECISE); the elongation from the second moments of the pixels, each a
/// unit square (a single pixel, a square or a disc is 1, a 1 x n line n). An empty mask gives
/// no shapes.
std::vector<ObjectShape> objectShapes(const cv::Mat& mask8u, cv::Mat& labels);

/// Clears, in place, every component of a 0/255 CV_8UC1 mask whose shape `bounds` does not keep,
/// then grows or shrinks what is left by bounds.grow (growMask). Inactive bounds leave the mask
/// as it is.
void keepObjects(cv::Mat& mask8u, const ObjectBounds& bounds);
/// keepObjects without the growth: clears every component whose shape `bounds` does not keep.
void dropObjects(cv::Mat& mask8u, const ObjectBounds& bounds);
/// Grows a 0/255 CV_8UC1 mask in place by `steps` pixels in city-block distance (`steps` 3x3
/// cross dilations), or shrinks it by -steps (erosions; outside the image counts as
/// foreground, so the border does not erode). 0 leaves it as it is.
void growMask(cv::Mat& mask8u, int steps);

/// Readable value-returning wrappers used by exported code, e.g.
/// `cv::Mat node7 = cgprt::fn::gauss(node3, {.p1 = 7, .p2 = -7});`. Each calls the same kernel
/// the engine runs (with a thread-local Scratch), so results are bit-identical. Table
/// resources/cgp-functions.tsv and docs/cgp-functions.md describe each one.
namespace fn {
/// |a - b|
cv::Mat absdiff(const cv::Mat& a, const cv::Mat& b, const Params& p);
/// a + b
cv::Mat add(const cv::Mat& a, const cv::Mat& b, const Params& p);
/// a + p0
cv::Mat addc(const cv::Mat& a, const Params& p);
/// (a + b) / 2
cv::Mat avg(const cv::Mat& a, const cv::Mat& b, const Params& p);
/// Canny edges (0 / 255) of a at <= 160 columns normalised to 8 bits; thresholds from p1, p2
cv::Mat canny(const cv::Mat& a, const Params& p);
/// Forward DCT of a (even-padded, cropped back)
cv::Mat dCTFwdReal(const cv::Mat& a, const Params& p);
/// Inverse DCT of a (even-padded, cropped back)
cv::Mat dCTInvReal(const cv::Mat& a, const Params& p);
/// Dilation with a (2|p1|+1)^2 square
cv::Mat dilate(const cv::Mat& a, const Params& p);
/// a / b (0 where b = 0)
cv::Mat div(const cv::Mat& a, const cv::Mat& b, const Params& p);
/// Erosion with a (2|p1|+1)^2 square
cv::Mat erode(const cv::Mat& a, const Params& p);
/// exp(min(a, 88))
cv::Mat exp(const cv::Mat& a, const Params& p);
/// Hough circles of a drawn as filled discs
cv::Mat findCircles(const cv::Mat& a, const Params& p);
/// Outer contours of a > mean(a) with area >= p1^2, filled
cv::Mat findShapes(const cv::Mat& a, const Params& p);
/// Gabor filter (isotropic envelope), wavelength 2 + 0.75 gaborFreq, angle gaborOrient pi / 8
cv::Mat gabor(const cv::Mat& a, const Params& p);
/// Gaussian blur, kernel 2|p1|+1
cv::Mat gauss(const cv::Mat& a, const Params& p);
/// Shi-Tomasi corners of a drawn as discs
cv::Mat goodFeaturesToTrack(const cv::Mat& a, const Params& p);
/// GrabCut foreground (0 / 255) seeded from a > mean(a)
cv::Mat grabCut(const cv::Mat& a, const Params& p);
/// Laplacian, aperture from p1
cv::Mat laplace(const cv::Mat& a, const Params& p);
/// Box mean over a (2|p1|+3)^2 window
cv::Mat localAvg(const cv::Mat& a, const Params& p);
/// Local maximum over a (2|p1|+1) x (2|p2|+1) window
cv::Mat localMax(const cv::Mat& a, const Params& p);
/// Local minimum over a (2|p1|+1) x (2|p2|+1) window
cv::Mat localMin(const cv::Mat& a, const Params& p);
/// (a - local mean) / local standard deviation
cv::Mat localNormalize(const cv::Mat& a, const Params& p);
/// log(max(|a|, 1e-6))
cv::Mat log(const cv::Mat& a, const Params& p);
/// max(a, b)
cv::Mat max(const cv::Mat& a, const cv::Mat& b, const Params& p);
/// min(a, b)
cv::Mat min(const cv::Mat& a, const cv::Mat& b, const Params& p);
/// a * b
cv::Mat mul(const cv::Mat& a, const cv::Mat& b, const Params& p);
/// a * p0
cv::Mat mulc(const cv::Mat& a, const Params& p);
/// Nearest-neighbour down- and up-sampling by |p1| + 2
cv::Mat nearestNeighbourImg(const cv::Mat& a, const Params& p);
/// Min-max normalisation to [0, 255]
cv::Mat normalize(const cv::Mat& a, const Params& p);
/// Standardisation (a - mean) / stddev
cv::Mat normalize2(const cv::Mat& a, const Params& p);
/// a / max|a| (range [-1, 1])
cv::Mat normalizeImage(const cv::Mat& a, const Params& p);
/// Farneback optical-flow magnitude from b to a at reduced resolution
cv::Mat opticFlow(const cv::Mat& a, const cv::Mat& b, const Params& p);
/// |a| ^ clamp(p0, -16, 16)
cv::Mat pow(const cv::Mat& a, const Params& p);
/// pyrDown then pyrUp back to a's size (a smoothed copy)
cv::Mat pyrDown(const cv::Mat& a, const Params& p);
/// pyrUp of a's centred half-size region to a's size (2x zoom)
cv::Mat pyrUp(const cv::Mat& a, const Params& p);
/// Area down-sampling by |p1| + 2 and bilinear up-sampling back
cv::Mat reScale(const cv::Mat& a, const Params& p);
/// Zoom about the centre by 2^(p1 / 8)
cv::Mat resize(const cv::Mat& a, const Params& p);
/// Gabor filter at half resolution, up-sampled back
cv::Mat resizeThenGabor(const cv::Mat& a, const Params& p);
/// One of 8 fixed 3x3 kernels chosen by p1 mod 8
cv::Mat runConvolutionKernel(const cv::Mat& a, const Params& p);
/// SIFT keypoints of a drawn as discs of their relative response
cv::Mat sIFTa(const cv::Mat& a, const Params& p);
/// Moves content by (p1, p2) pixels, edges replicated
cv::Mat shift(const cv::Mat& a, const Params& p);
/// Moves content one pixel down
cv::Mat shiftDown(const cv::Mat& a, const Params& p);
/// Moves content one pixel left
cv::Mat shiftLeft(const cv::Mat& a, const Params& p);
/// Moves content one pixel right
cv::Mat shiftRight(const cv::Mat& a, const Params& p);
/// Moves content one pixel up
cv::Mat shiftUp(const cv::Mat& a, const Params& p);
/// Bilateral filter, diameter 3 (|p1| <= 8) or 5, colour sigma 5 (|p2| + 1)
cv::Mat smoothBilataral(const cv::Mat& a, const Params& p);
/// Box blur with a (2|p1|+1) x (2|p2|+1) kernel
cv::Mat smoothBlur(const cv::Mat& a, const Params& p);
/// Median blur 3x3 (|p1| <= 8) or 5x5
cv::Mat smoothMedian(const cv::Mat& a, const Params& p);
/// |d/dx| + |d/dy| (Sobel, aperture from p1)
cv::Mat sobel(const cv::Mat& a, const Params& p);
/// d/dx (Sobel, aperture from p1)
cv::Mat sobelx(const cv::Mat& a, const Params& p);
/// d/dy (Sobel, aperture from p1)
cv::Mat sobely(const cv::Mat& a, const Params& p);
/// sqrt(|a|)
cv::Mat sqrt(const cv::Mat& a, const Params& p);
/// a - b
cv::Mat sub(const cv::Mat& a, const cv::Mat& b, const Params& p);
/// a - p0
cv::Mat subc(const cv::Mat& a, const Params& p);
/// 255 where a > p0, else 0
cv::Mat threshold(const cv::Mat& a, const Params& p);
/// 0 where a > p0, else 255
cv::Mat thresholdInv(const cv::Mat& a, const Params& p);
/// 2a - gauss(a) (unsharp mask), kernel 2|p1|+1
cv::Mat unsharpen(const cv::Mat& a, const Params& p);
/// Black-hat (close - a), square 2|p1|+1
cv::Mat MorphologyBlackHat(const cv::Mat& a, const Params& p);
/// Closing, square 2|p1|+1
cv::Mat MorphologyClose(const cv::Mat& a, const Params& p);
/// Morphological gradient (dilate - erode), square 2|p1|+1
cv::Mat MorphologyGradient(const cv::Mat& a, const Params& p);
/// Opening, square 2|p1|+1
cv::Mat MorphologyOpen(const cv::Mat& a, const Params& p);
/// Top-hat (a - open), square 2|p1|+1
cv::Mat MorphologyTopHat(const cv::Mat& a, const Params& p);
/// "const": an image of `size` filled with p0 (clamped to [-kLimit, kLimit], NaN -> 0)
cv::Mat constant(cv::Size size, const Params& p);
}  // namespace fn

}  // namespace cgprt
