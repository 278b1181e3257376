#pragma once
// Image channels, masks, overlays and segmentation metrics shared by every plugin. No Qt.

#include <handeye/common/result.h>

#include <opencv2/core.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace handeye::imaging {

/// The seven CGP-IP inputs of an image (paper 000, III.B): grey, R, G, B, H, S, V.
enum class Channel { Grey = 0, Red, Green, Blue, Hue, Saturation, Value };
inline constexpr int kChannelCount = 7;
/// "grey", "red", "green", "blue", "hue", "saturation", "value".
const char* channelName(Channel c);

/// Splits an 8-bit grey or BGR image into the seven inputs as CV_32FC1 planes with values in
/// [0, 255] (hue scaled from OpenCV's [0, 180) to [0, 255)). When `working` is non-empty the
/// image is first resized to it (INTER_AREA). A grey image gives R = G = B = V = grey, H = S = 0.
Result<std::array<cv::Mat, kChannelCount>> inputChannels(const cv::Mat& image,
                                                         cv::Size working = {});
/// The same inputs in their compact form (cgprt::splitInputs8): CV_8UC1 planes, the hue in
/// OpenCV's [0, 180); cgprt::inputToFloat turns plane k into inputChannels' plane k exactly.
Result<std::array<cv::Mat, kChannelCount>> inputChannels8(const cv::Mat& image,
                                                          cv::Size working = {});

/// Resizes a binary mask (non-zero = foreground) to `size` with nearest neighbour; result 0/255.
cv::Mat resizeMask(const cv::Mat& mask, cv::Size size);

/// Pixel counts of predicted vs. truth (non-zero = foreground); both CV_8UC1, same size.
struct Confusion {
  std::int64_t tp = 0, fp = 0, tn = 0, fn = 0;
  Confusion& operator+=(const Confusion& o) {
    tp += o.tp; fp += o.fp; tn += o.tn; fn += o.fn;
    return *this;
  }
};
/// Counts the confusion matrix. Sizes must match (asserts; check at the entry point).
Confusion confusion(const cv::Mat& predicted, const cv::Mat& truth);
/// Matthews correlation coefficient in [-1, 1]; 0 when the denominator is 0 (paper 000, eq. 1).
double mcc(const Confusion& c);
/// TP / (TP + FP + FN) (paper 003, eq. 1); 0 when undefined... except 1 when both are empty.
double iou(const Confusion& c);
/// TP / (TP + FP); 0 when nothing is predicted.
double precision(const Confusion& c);
/// TP / (TP + FN); 0 when nothing is true.
double recall(const Confusion& c);

/// What a prediction's errors are made of, object by object (objects: 8-connected components).
/// A truth object is missed when no predicted pixel touches it; a predicted object is false when
/// it touches no truth pixel. `withoutFalse` is the confusion with the false objects removed,
/// `boundariesOnly` with the missed objects added as well: what is left there is error at the
/// edges of the objects that were found. mcc(pixels) <= mcc(withoutFalse) <= mcc(boundariesOnly)
/// (each step only removes false positives or adds true positives): the first gap is what a
/// perfect choice of objects could gain, the second what finding every missed object could.
struct ObjectErrors {
  int truthObjects = 0;      ///< components of the truth
  int missedObjects = 0;     ///< truth components without a predicted pixel
  int predictedObjects = 0;  ///< components of the prediction
  int falseObjects = 0;      ///< predicted components without a truth pixel
  Confusion pixels;          ///< the prediction as it is
  Confusion withoutFalse;    ///< the false objects removed
  Confusion boundariesOnly;  ///< the false objects removed and the missed objects added
  /// Truth components with at least one predicted pixel.
  int foundObjects() const { return truthObjects - missedObjects; }
  ObjectErrors& operator+=(const ObjectErrors& o);
};
/// Counts them for one image; both CV_8UC1 (non-zero = foreground), same size (asserts).
ObjectErrors objectErrors(const cv::Mat& predicted, const cv::Mat& truth);

/// Fig. 5 overlay on the grey version of `image`: green true positive, red false negative,
/// blue false positive. Returns CV_8UC3 BGR. `truth` may be empty (then prediction in green).
cv::Mat confusionOverlay(const cv::Mat& image, const cv::Mat& predicted, const cv::Mat& truth);
/// Blends `color` (BGR) over the mask's pixels with `alpha` in [0, 1]. Returns CV_8UC3.
cv::Mat maskOverlay(const cv::Mat& image, const cv::Mat& mask, const cv::Scalar& color,
                    double alpha);

/// A COCO run-length encoding (column-major, counts start with background).
struct Rle {
  int height = 0;                     ///< rows of the mask
  int width = 0;                      ///< columns of the mask
  std::vector<std::uint32_t> counts;  ///< alternating background / foreground run lengths
};
/// Encodes a mask (non-zero = foreground) exactly as pycocotools' rleEncode.
Rle encodeRle(const cv::Mat& mask);
/// Decodes to a CV_8UC1 0/255 mask; fails when the counts do not add up to height*width.
Result<cv::Mat> decodeRle(const Rle& rle);
/// COCO's compressed string form of the counts (as pycocotools' rleToString writes it).
std::string rleToString(const Rle& rle);
/// Parses pycocotools' compressed string; fails on invalid characters, truncated numbers or
/// counts that do not add up to height*width.
Result<Rle> rleFromString(const std::string& s, int height, int width);

/// Outer polygons (and holes) of a mask, as COCO-style flat [x0,y0,x1,y1,...] lists. The
/// vertices lie on pixel corners (the crack boundary between foreground and background), so
/// rasterisePolygons(size, maskPolygons(m)) gives back exactly m, holes and 1-px parts included.
std::vector<std::vector<double>> maskPolygons(const cv::Mat& mask);
/// How rasterisePolygons combines several polygons.
enum class PolygonFill {
  EvenOdd,  ///< all together under the even-odd rule: a polygon inside another is a hole
  Union,    ///< each filled on its own, then united (pycocotools' rule for one COCO object)
};
/// Fills polygons into a CV_8UC1 0/255 mask of `size`: pixel (x, y) is set when its centre
/// (x + 0.5, y + 0.5) is inside (pixel-corner coordinates, as COCO bboxes; a point may lie
/// anywhere in [0, width] x [0, height]). Each polygon is filled under the even-odd rule.
/// Fails when a polygon has fewer than 3 points or a point lies outside the image.
Result<cv::Mat> rasterisePolygons(cv::Size size, const std::vector<std::vector<double>>& polys,
                                  PolygonFill fill = PolygonFill::EvenOdd);

/// The image files handeye reads, by extension (lower case, no dot): png, jpg, jpeg, bmp,
/// tif, tiff, webp, pgm, ppm, pnm. Folder imports, drops and file dialogs take these.
const std::vector<std::string>& imageExtensions();
/// "png, jpg, jpeg, ..." for messages and help texts.
std::string imageExtensionsText();
/// True when `extension` (any case, with or without the dot: "PNG", ".webp") is one of them.
bool isImageExtension(std::string extension);

/// The width and height an image file declares in its header (PNG, JPEG, BMP, and a TIFF's
/// first page), read without decoding it: importers refuse a size they cannot take before a
/// small file that declares a huge one makes the decoder allocate gigabytes. nullopt for other
/// formats (WebP, PNM) and for a header that does not parse (the decoder then says what is
/// wrong). The format is told by the file's content, as imread tells it. A JPEG's EXIF
/// orientation is not applied (readImage turns the image; readMask does not).
std::optional<cv::Size> declaredSize(const std::string& path);
/// The same for a file's bytes in memory.
std::optional<cv::Size> declaredSize(const std::uint8_t* bytes, std::size_t size);

/// Reads an image file (PNG, JPEG, BMP, TIFF, WebP, PNM) with imgcodecs as 8-bit grey or BGR, turned
/// upright by its EXIF orientation as other tools and imread(IMREAD_COLOR) show it.
/// "image 'a.png' does not decode" / "image 'a.png' is 0x0".
Result<cv::Mat> readImage(const std::string& path);
/// Which pixels of a mask file are the class: the labels of a label image (one file per image
/// whose pixel values or colours say the class, as ilastik's, CVAT's, Pascal VOC's and
/// labelme2voc's exports are), or every non-zero pixel of a 0/non-zero mask.
struct MaskValues {
  enum class Kind {
    Auto,        ///< 0/non-zero masks; a lossless file that holds several labels is refused
    AnyNonZero,  ///< every non-zero pixel, whatever its value
    Values,      ///< grey values, or palette indices in a palette PNG
    Colors,      ///< colours (RGB)
  };
  Kind kind = Kind::Auto;
  std::vector<int> values;                         ///< Kind::Values
  std::vector<std::array<std::uint8_t, 3>> colors; ///< Kind::Colors, as R, G, B
};
/// Parses "" or "auto", "any", values "1" / "1,2" (0 to 65535), or colours "#800000" /
/// "#800000,#00ff00" (values and colours cannot be mixed); the error names what is wrong.
Result<MaskValues> parseMaskValues(const std::string& text);
/// One line on what parseMaskValues reads, for the CLI's option and the import dialogs.
const char* maskValuesHelp();
/// The text parseMaskValues reads back: "auto", "any", "1,2", "#800000,#00ff00".
std::string maskValuesText(const MaskValues& values);

/// Reads a mask file as CV_8UC1 0/255; a transparent pixel is background. Which pixels are
/// foreground follows `values`:
/// - Auto: any non-zero pixel (colour files: any channel non-zero; JPEG files, whose
///   compression rings around edges, any channel above half the brightest). A lossless file
///   with two or more non-zero labels (values or colours), each on at least 16 pixels and 1 %
///   of its non-zero pixels, is refused naming its largest labels ("mask 'a.png' holds several
///   labels: 1 (5120 px), 2 (3004 px) ..."): taken together they would merge classes, or, in an
///   ilastik export without zeros, label every pixel.
/// - AnyNonZero: any non-zero pixel (JPEG: above half the brightest).
/// - Values: pixels of one of the values (grey files, or colour files whose pixels are all
///   grey), or of one of the palette indices of a palette PNG.
/// - Colors: pixels of exactly one of the colours (8-bit colour files; grey files match grey
///   colours).
/// Values and colours need a lossless file: a JPEG is refused for them.
Result<cv::Mat> readMask(const std::string& path, const MaskValues& values = {});

/// How many pages an image file holds: a multi-page TIFF (an image stack, as napari, ilastik,
/// ImageJ and many cameras save them) its pages, any other file 1.
int pageCount(const std::string& path);
/// The name a file's page is stored under: the file's stem for a one-page file, else the stem
/// and the page's number from 1, in at least 3 digits ("stack_001" ... "stack_040"); the
/// exported filters' cgprt::pageName, which names their masks so.
std::string pageName(const std::string& stem, int index, int count);
/// Every page of an image file, each as readImage reads a file ("image 'a.tif' page 3 does
/// not decode").
Result<std::vector<cv::Mat>> readImagePages(const std::string& path);
/// Every page of a mask file, each as readMask reads a file.
Result<std::vector<cv::Mat>> readMaskPages(const std::string& path, const MaskValues& values = {});
/// A decoded mask image (1 to 4 channels, any depth) as CV_8UC1 0/255: foreground where any
/// colour channel is above `cut` (0: any non-zero, negative values too), background where a
/// 4th (alpha) channel is 0.
cv::Mat maskFromPixels(const cv::Mat& decoded, double cut = 0.0);
/// Writes a PNG; "cannot write 'x.png': ..." on failure.
Result<void> writePng(const std::string& path, const cv::Mat& image);

}  // namespace handeye::imaging
