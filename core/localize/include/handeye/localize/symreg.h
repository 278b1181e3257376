#pragma once
// Symbolic regression by genetic programming (paper 002 section 4.2, which used Eureqa): an
// expression per axis over the 13 unscaled features, built from add, sub, mul, div, sin, cos,
// abs, atan2, min and max. An individual is a few expression trees ("genes") combined linearly,
// y = c0 + c1 g1(v) + ... + ck gk(v), whose constants c are fitted by least squares on every
// evaluation; fitness is the mean absolute error, and a Pareto front of error against size
// (node count) is kept, as Eureqa shows it. The result prints as a readable formula like
// equations (2) and (3) and as a C++ function. A separate small engine: core/cgp's genome is an
// image-filter graph, not a scalar expression. No Qt.

#include <handeye/common/result.h>
#include <handeye/localize/features.h>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace handeye::localize {

/// One node of an expression in prefix order.
struct GpNode {
  enum Op : std::uint8_t { Var, Const, Add, Sub, Mul, Div, Sin, Cos, Abs, Atan2, Min, Max };
  Op op = Const;
  int var = 0;       ///< Var: feature index 0..12
  double value = 0;  ///< Const
};

/// An expression tree in prefix order.
using GpTree = std::vector<GpNode>;

/// y = coef[0] + sum_k coef[k + 1] * genes[k](v).
struct GpFormula {
  std::vector<GpTree> genes;
  std::vector<double> coef;
  double trainError = 0;       ///< mean absolute error (metres) on the rows it was fitted to
  double validationError = 0;  ///< mean absolute error on held-out training rows
  int size() const;            ///< nodes of all genes plus one per coefficient
  double evaluate(const Features& v) const;
  /// "0.1527*v4 + 0.0111*v10 - 0.0296*v11 + 17.81" style text, coefficients to 4 significant digits.
  std::string text() const;
  /// A C++ expression of `double v[13]` that computes the formula exactly (17 digits).
  std::string cpp() const;
};

/// The model of all axes.
struct GpModel {
  int axes = 2;
  std::vector<GpFormula> formulas;           ///< the chosen formula per axis
  std::vector<std::vector<GpFormula>> fronts;  ///< per axis: the Pareto front (error vs size)
  void predict(const Features& v, double* out) const;
  std::string toJson() const;
  static Result<GpModel> fromJson(const std::string& text);
};

struct GpParams {
  int population = 300;
  int generations = 120;
  int maxGenes = 8;
  int maxDepth = 4;
  int tournament = 4;
  double crossover = 0.6;
  double validationFraction = 0.25;  ///< held out to choose from the Pareto front
  std::uint64_t seed = 1;
};

/// Progress: axis, generation, best training error; false cancels.
using GpProgress = std::function<bool(int axis, int generation, double bestError)>;

/// Evolves one formula per axis on the training rows; the formula kept for each axis is the
/// Pareto-front member with the lowest held-out error. Fails on fewer than 10 rows or when
/// cancelled.
Result<GpModel> trainGp(const Dataset& data, const std::vector<int>& train, const GpParams& params,
                        const GpProgress& progress = {});

}  // namespace handeye::localize
