#pragma once
// Exports of trained localization models for a robot: every export takes the 13 raw features
// in the order v0..v12 (pixels, degrees) and returns the position in metres (x, y for a table
// model, x, y, z for a 3D one); the Table 1 scaling is inside. No Qt.

#include <handeye/common/result.h>
#include <handeye/localize/ann.h>
#include <handeye/localize/symreg.h>

#include <filesystem>
#include <string>
#include <vector>

namespace handeye::localize {

/// The network as plain dense layers over raw features: the input scaling folded into the
/// first layer, the output scaling into the last, and per-axis networks merged side by side
/// (block-diagonal output layer). Evaluates to the same values as AnnModel::predict.
struct DenseLayer {
  int in = 0, out = 0;
  std::vector<double> w;  ///< out x in, row-major
  std::vector<double> b;
  bool activated = true;  ///< false for the (linear) output layer
};
Result<std::vector<DenseLayer>> denseLayers(const AnnModel& model);

/// A dependency-free C++17 header: `namespace <ns> { constexpr int kAxes; inline void
/// predict(const double v[13], double out[kAxes]); }`.
Result<std::string> annHeader(const AnnModel& model, const std::string& ns);
/// The GP formulas as a dependency-free C++17 header with the same predict() signature.
std::string gpHeader(const GpModel& model, const std::string& ns);
/// The GP formulas as text, one line per axis: "x = ...".
std::string gpText(const GpModel& model);

/// Writes the network as ONNX (opset 11): input "features" float [N, 13], output "position"
/// float [N, axes]; Gemm / Sigmoid or Tanh nodes built with the ONNX library's protobuf classes.
Result<void> writeOnnx(const AnnModel& model, const std::filesystem::path& file);

}  // namespace handeye::localize
