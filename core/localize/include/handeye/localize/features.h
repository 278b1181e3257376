#pragma once
// The feature vector of Table 1 (paper 002): v0..v3 = the object's centre in the left and right
// image (pixels), v4..v12 = the nine encoders in degrees (neck 0-2, eyes 3-5, torso 0-2), and
// the targets p0..p2 = the object's position in CSWorld (metres). No Qt.

#include <handeye/common/result.h>

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace handeye::localize {

inline constexpr int kFeatures = 13;
inline constexpr int kTargets = 3;

using Features = std::array<double, kFeatures>;
using Target = std::array<double, kTargets>;

/// The column names v0..v12 and p0..p2, in this order.
const std::array<const char*, kFeatures>& featureNames();
const std::array<const char*, kTargets>& targetNames();
/// What each feature is, e.g. "left image x (px)", "neck 0 / pitch (deg)".
const std::array<const char*, kFeatures>& featureLabels();

/// Row flags (a bit set).
enum RowFlag : std::uint32_t {
  kOutsideLimits = 1u << 0,  ///< a feature lies outside the Table 1 limits (kept, flagged)
};

/// Which part of a dataset a row belongs to.
enum class Split { Unassigned, Train, Test, Relative };
/// "train", "test", "relative" or "" (unassigned).
const char* splitName(Split s);
/// Inverse of splitName; "" gives Unassigned; anything else fails.
Result<Split> parseSplit(const std::string& text);

/// One dataset row: features, the true position and its bookkeeping.
struct Sample {
  Features v{};
  Target p{};
  int point = -1;               ///< reference-point id, -1 when none
  Split split = Split::Unassigned;
  std::uint32_t flags = 0;      ///< RowFlag bits
  int pose = -1;                ///< pose id within its point (simulator), -1 when none
  /// Simulator ground truth (not features): the true joint angles in degrees, for the noise
  /// floor. Empty for real data.
  std::vector<double> trueJoints;
  std::string rejection;        ///< non-empty: the row was rejected (object missing, ...)
};

/// Per-feature scaling limits (Table 1). The image limits are the image size (the paper: "the
/// limits are based on the image size ... and the joint limits"); the joint limits are the
/// range of the robot's stochastic controller.
struct FeatureLimits {
  Features min{};
  Features max{};
  /// Table 1's joint limits with image limits 0..width, 0..height.
  static FeatureLimits table1(int imageWidth, int imageHeight);
  /// True when every feature lies in [min, max].
  bool contains(const Features& v) const;
  /// Features mapped linearly to [-1, 1] (min -> -1, max -> +1).
  Features scale(const Features& v) const;
};

/// A dataset: rows and what they were made from.
struct Dataset {
  std::string name;
  std::string kind = "table";  ///< "table" (x, y targets; z fixed) or "3d"
  int imageWidth = 320;
  int imageHeight = 240;
  std::vector<Sample> rows;
  /// Number of target axes a model learns: 2 for a table set, 3 for a 3D one.
  int axes() const { return kind == "table" ? 2 : 3; }
  FeatureLimits limits() const { return FeatureLimits::table1(imageWidth, imageHeight); }
};

/// Checks rows for non-finite values and exact duplicates (features and targets), and flags
/// rows outside the limits. Errors name the row number (1-based, `firstRowNumber` for the
/// first row): "row 7: v3 is not a finite number", "row 9 duplicates row 4".
Result<void> checkRows(std::vector<Sample>& rows, const FeatureLimits& limits,
                       int firstRowNumber = 1);

/// Reads a dataset from a CSV file (what `locate import` stores): a header naming v0..v12 and
/// p0..p2 in any order, optionally `split` (train, test, relative or empty) and `point` (a
/// reference-point number or empty); checkRows() on every row. `kind` "" is "table" when every
/// p2 is equal, else "3d". The dataset is named after the file's stem. Errors name the row and
/// line: "CSV 'a.csv' row 7 (line 8): v12 'abc' is not a number".
Result<Dataset> readDatasetCsv(const std::filesystem::path& file, const std::string& kind, int imageWidth,
                               int imageHeight);

/// Splits unassigned rows 80/20 into train/test at random (seeded); rows that carry a split keep
/// it. Rejected rows stay unassigned.
void assignSplit(std::vector<Sample>& rows, std::uint64_t seed, double testFraction = 0.2);

/// Indices of usable (not rejected) rows with the given split.
std::vector<int> rowsOf(const std::vector<Sample>& rows, Split split);

}  // namespace handeye::localize
