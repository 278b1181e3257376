#pragma once
// Feed-forward networks for localization (paper 002 section 3.2): inputs scaled to [-1, 1] by
// the Table 1 limits, sigmoid hidden neurons, bias terms, linear outputs, trained by
// back-propagation with early stopping on a held-out part of the training rows. "ann" is the
// paper's design (one 13-H-1 network per axis, online back-propagation, learning rate 0.35,
// momentum 0.1); "ann3" goes beyond it (one 3-output network, two wider tanh layers, Adam,
// mini-batches). No Qt.

#include <handeye/common/result.h>
#include <handeye/localize/features.h>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace handeye::localize {

enum class Activation { Sigmoid, Tanh };

/// A fully connected network: hidden layers with `activation`, a linear output layer.
class Mlp {
 public:
  struct Layer {
    int in = 0, out = 0;
    std::vector<double> w;  ///< out x in, row-major
    std::vector<double> b;  ///< out
  };
  static constexpr int kMaxWidth = 256;

  Mlp() = default;
  /// sizes = {inputs, hidden..., outputs}; weights drawn from N(0, 1) / sqrt(fan-in) * `init`
  /// (init = sqrt(fan-in) gives PyBrain's N(0, 1)).
  Mlp(std::vector<int> sizes, Activation activation, std::uint64_t seed);
  int inputs() const { return m_layers.empty() ? 0 : m_layers.front().in; }
  int outputs() const { return m_layers.empty() ? 0 : m_layers.back().out; }
  Activation activation() const { return m_activation; }
  const std::vector<Layer>& layers() const { return m_layers; }
  std::vector<Layer>& layers() { return m_layers; }
  /// y = net(x); no allocation.
  void forward(const double* x, double* y) const;
  /// Number of weights and biases.
  int parameterCount() const;

 private:
  std::vector<Layer> m_layers;
  Activation m_activation = Activation::Sigmoid;
};

/// One point of a training curve: root-mean-square errors in metres on the rows the network
/// learns from and on the held-out rows that decide when to stop.
struct CurvePoint {
  int run = 0;   ///< the training run (0-based)
  int axis = 0;  ///< the axis of a per-axis network; -1 for a network of all axes
  int epoch = 0;
  double trainRmse = 0;
  double validationRmse = 0;
};

/// How a network is trained. Defaults: the paper's ("ann").
struct AnnParams {
  std::string kind = "ann";             ///< "ann" (paper) or "ann3"
  std::vector<int> hidden = {10};       ///< hidden layer widths
  double learningRate = 0.35;           ///< section 5.1
  double momentum = 0.1;                ///< section 5.1
  bool adam = false;                    ///< ann3: Adam with mini-batches instead
  int batch = 1;                        ///< 1 = online updates (PyBrain's BackpropTrainer)
  int maxEpochs = 4000;
  int patience = 200;                   ///< stop after this many epochs without a better
                                        ///< held-out error (convergence)
  double validationFraction = 0.25;     ///< part of the training rows held out (PyBrain's
                                        ///< trainUntilConvergence default)
  int runs = 10;                        ///< independent runs; the best by held-out error is kept
  std::uint64_t seed = 1;
  int threads = 0;                      ///< runs trained at once; 0 = hardware concurrency
                                        ///< (the result does not depend on it)
  /// The paper's network (13-H-1 per axis, sigmoid, online back-propagation).
  static AnnParams paper(int hiddenNeurons = 10);
  /// The beyond-the-paper network: 13-32-32-axes, tanh, Adam (lr 0.003, halved on plateaus),
  /// batches of 8, patience 400 epochs.
  static AnnParams ann3();
};

/// A trained localization network: raw features (pixels, degrees) in, metres out.
struct AnnModel {
  std::string kind = "ann";
  FeatureLimits limits;
  int axes = 2;
  std::vector<double> targetMin, targetMax;  ///< per axis; outputs are scaled by these
  std::vector<Mlp> nets;                     ///< one per axis ("ann") or one for all ("ann3")
  int epochs = 0;                            ///< epochs trained (sum over the per-axis nets)

  /// Position (axes values, metres) from raw features.
  void predict(const Features& v, double* out) const;
  std::vector<double> predict(const Features& v) const;
  /// JSON: {"kind", "axes", "limits": {"min", "max"}, "target_min", "target_max",
  /// "activation", "nets": [{"layers": [{"in", "out", "w", "b"}]}], "epochs"}.
  std::string toJson() const;
  /// Parses toJson()'s output; a message names what is missing or malformed.
  static Result<AnnModel> fromJson(const std::string& text);
};

/// One independent training run of a model.
struct AnnRun {
  AnnModel model;
  double validationRmse = 0;  ///< metres, over all axes, on the held-out training rows
  std::vector<CurvePoint> curve;
};

/// Progress: the run, the latest curve point; return false to cancel.
using AnnProgress = std::function<bool(int run, const CurvePoint& point)>;

/// Trains params.runs independent runs on the training rows (`train` indexes `rows`); for each,
/// the same validationFraction part of them (drawn from the seed) is held out in every run to
/// stop on and to compare the runs; runs train on `threads` threads. Fails on fewer than 10 training
/// rows, on a cancelled progress and on bad parameters.
Result<std::vector<AnnRun>> trainAnn(const Dataset& data, const std::vector<int>& train,
                                     const AnnParams& params, const AnnProgress& progress = {});

/// The run with the lowest held-out error.
const AnnRun& bestRun(const std::vector<AnnRun>& runs);

}  // namespace handeye::localize
