#pragma once
// The figures of paper 002: Table 2 (average, median and standard deviation of the 2D error and
// of the X and Y errors, in cm), the 3D per-axis errors in mm (section 5.2), Table 3 (relative
// errors when the block moves by +-1, +-2 cm at a fixed pose) and Fig. 8 (estimated vs true
// positions). Also the classical baseline (stereo triangulation through the CAD model) and the
// noise floor (triangulation through the simulator's true model from the same noisy inputs).
// No Qt.

#include <handeye/localize/features.h>
#include <handeye/localize/kinematics.h>

#include <opencv2/core.hpp>

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace handeye::localize {

/// Table 2's figures over a set of rows; NaN where an axis is absent.
struct ErrorStats {
  int rows = 0;
  double mean2d = 0, median2d = 0, std2d = 0;  ///< cm, error in the x-y plane
  double meanX = 0, medianX = 0, stdX = 0;     ///< cm, |x error|
  double meanY = 0, medianY = 0, stdY = 0;     ///< cm, |y error|
  double meanAbsMm[3] = {0, 0, 0};             ///< mm per axis; z is NaN for a table model
  double mean3d = 0;                           ///< mm, Euclidean 3D error (NaN for table)
};

/// A model's estimate for a row (metres, x y [z]); nullopt when it cannot estimate.
using Estimator = std::function<std::optional<Target>(const Sample&)>;

/// Stats of `estimate` on the rows `rows` of `data`; rows it cannot estimate are skipped and
/// counted in `missed` when given.
ErrorStats errorStats(const Dataset& data, const std::vector<int>& rows, const Estimator& estimate,
                      int* missed = nullptr);

/// Triangulation through `model` from the row's features (v0..v3 pixels, v4..v12 encoders).
Estimator triangulation(const HeadModel& model);
/// The noise floor's estimator: triangulation through the true model (which the features were
/// generated with), from the same noisy features.
Estimator noiseFloor(const HeadModel& truth);

/// One line of Table 3: the commanded move and the estimated move (|dx|, |dy| in cm).
struct RelativeRow {
  double dx = 0, dy = 0;          ///< commanded, cm
  double estX = 0, estY = 0;      ///< estimated |move| along x and y, cm
};
/// Table 3 from the dataset's Relative rows (the row whose point id is 1000, offset 0, is the
/// reference); empty when the dataset has none.
std::vector<RelativeRow> relativeTable(const Dataset& data, const Estimator& estimate);

/// Fig. 8: one panel per estimator (title, estimator), true positions as red squares and the
/// estimates as blue dots in the x-y plane. A BGR image.
cv::Mat scatterPlot(const Dataset& data, const std::vector<int>& rows,
                    const std::vector<std::pair<std::string, Estimator>>& panels);

}  // namespace handeye::localize
