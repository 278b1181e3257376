// The paper's localization network (paper 002 section 3.2 and 5.1) and its wider sibling.
// PyBrain's BackpropTrainer, which the paper used, updates after every sample with
// w += momentum * dw_prev - learningRate * grad(0.5 * (y - t)^2) and stops (trainUntilConvergence)
// when a held-out 25 % of the training rows stops improving; its weights start as N(0, 1).
#include <handeye/localize/ann.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numeric>
#include <random>
#include <mutex>
#include <thread>

namespace handeye::localize {

namespace {

using nlohmann::json;

double act(Activation a, double z) {
  return a == Activation::Sigmoid ? 1.0 / (1.0 + std::exp(-z)) : std::tanh(z);
}
double actDerivFromOutput(Activation a, double y) {
  return a == Activation::Sigmoid ? y * (1.0 - y) : 1.0 - y * y;
}

struct Buffers {
  std::vector<std::vector<double>> w, b;
  explicit Buffers(const Mlp& net) {
    for (const auto& l : net.layers()) {
      w.emplace_back(l.w.size(), 0.0);
      b.emplace_back(l.b.size(), 0.0);
    }
  }
  void zero() {
    for (auto& v : w) std::fill(v.begin(), v.end(), 0.0);
    for (auto& v : b) std::fill(v.begin(), v.end(), 0.0);
  }
};

// Trains one network on rows `fit` of (X, Y) (scaled), stopping on rows `hold`; keeps the best
// held-out weights. Returns the epochs run, or -1 when cancelled.
int trainNet(Mlp& net, const std::vector<double>& X, const std::vector<double>& Y,
             std::vector<int> fit, const std::vector<int>& hold, const AnnParams& p,
             std::mt19937_64& rng, const std::vector<double>& halfRange, int axisLabel,
             const std::function<bool(const CurvePoint&)>& progress) {
  const int nin = net.inputs(), nout = net.outputs();
  const int L = int(net.layers().size());
  const Activation a = net.activation();
  Buffers grad(net), vel(net), m2(net);
  std::vector<std::vector<double>> acts(L + 1), deltas(L);
  for (int l = 0; l < L; ++l) {
    acts[l + 1].resize(net.layers()[l].out);
    deltas[l].resize(net.layers()[l].out);
  }
  acts[0].resize(nin);
  auto forward = [&](const double* x) {
    std::copy(x, x + nin, acts[0].begin());
    for (int l = 0; l < L; ++l) {
      const auto& ly = net.layers()[l];
      for (int o = 0; o < ly.out; ++o) {
        double z = ly.b[o];
        const double* w = &ly.w[std::size_t(o) * ly.in];
        for (int i = 0; i < ly.in; ++i) z += w[i] * acts[l][i];
        acts[l + 1][o] = l + 1 < L ? act(a, z) : z;
      }
    }
  };
  auto mse = [&](const std::vector<int>& rows) {
    std::vector<double> per(nout, 0.0);
    for (int r : rows) {
      forward(&X[std::size_t(r) * nin]);
      for (int k = 0; k < nout; ++k) {
        const double e = acts[L][k] - Y[std::size_t(r) * nout + k];
        per[k] += e * e;
      }
    }
    // Euclidean RMS in metres (targets were scaled by halfRange).
    double s = 0;
    for (int k = 0; k < nout; ++k) s += per[k] / std::max<std::size_t>(1, rows.size()) * halfRange[k] * halfRange[k];
    return std::sqrt(s);
  };

  const double b1 = 0.9, b2 = 0.999, eps = 1e-8;
  std::int64_t adamStep = 0;
  double lr = p.learningRate;
  auto apply = [&](double scale) {
    ++adamStep;
    for (int l = 0; l < L; ++l) {
      auto& ly = net.layers()[l];
      auto update = [&](std::vector<double>& param, std::vector<double>& g, std::vector<double>& v,
                        std::vector<double>& m) {
        for (std::size_t i = 0; i < param.size(); ++i) {
          const double gi = g[i] * scale;
          if (p.adam) {
            v[i] = b1 * v[i] + (1 - b1) * gi;
            m[i] = b2 * m[i] + (1 - b2) * gi * gi;
            const double vh = v[i] / (1 - std::pow(b1, double(adamStep)));
            const double mh = m[i] / (1 - std::pow(b2, double(adamStep)));
            param[i] -= lr * vh / (std::sqrt(mh) + eps);
          } else {
            v[i] = p.momentum * v[i] - lr * gi;
            param[i] += v[i];
          }
        }
      };
      update(ly.w, grad.w[l], vel.w[l], m2.w[l]);
      update(ly.b, grad.b[l], vel.b[l], m2.b[l]);
    }
    grad.zero();
  };

  Mlp best = net;
  double bestHold = mse(hold);
  int sinceBest = 0, epoch = 0;
  const int batch = std::max(1, p.batch);
  for (epoch = 1; epoch <= p.maxEpochs; ++epoch) {
    std::shuffle(fit.begin(), fit.end(), rng);
    int inBatch = 0;
    for (int r : fit) {
      forward(&X[std::size_t(r) * nin]);
      for (int k = 0; k < nout; ++k) deltas[L - 1][k] = acts[L][k] - Y[std::size_t(r) * nout + k];
      for (int l = L - 1; l >= 0; --l) {
        const auto& ly = net.layers()[l];
        for (int o = 0; o < ly.out; ++o) {
          const double d = deltas[l][o];
          grad.b[l][o] += d;
          double* g = &grad.w[l][std::size_t(o) * ly.in];
          for (int i = 0; i < ly.in; ++i) g[i] += d * acts[l][i];
        }
        if (l > 0) {
          auto& prev = deltas[l - 1];
          std::fill(prev.begin(), prev.end(), 0.0);
          for (int o = 0; o < ly.out; ++o) {
            const double d = deltas[l][o];
            const double* w = &ly.w[std::size_t(o) * ly.in];
            for (int i = 0; i < ly.in; ++i) prev[i] += w[i] * d;
          }
          for (int i = 0; i < ly.in; ++i) prev[i] *= actDerivFromOutput(a, acts[l][i]);
        }
      }
      if (++inBatch == batch) {
        apply(1.0 / batch);
        inBatch = 0;
      }
    }
    if (inBatch > 0) apply(1.0 / inBatch);
    const double h = mse(hold);
    if (!std::isfinite(h)) break;  // diverged: keep the best weights so far
    if (h < bestHold * (1 - 1e-6)) {
      bestHold = h;
      best = net;
      sinceBest = 0;
    } else if (++sinceBest >= p.patience) {
      break;
    } else if (p.adam && p.patience >= 5 && sinceBest % (p.patience / 5) == 0) {
      // Adam (ann3): halve the step on a plateau and continue from the best weights.
      lr *= 0.5;
      net = best;
    }
    if (progress && (epoch % 10 == 0 || epoch == 1)) {
      CurvePoint cp{0, axisLabel, epoch, mse(fit), h};
      if (!progress(cp)) return -1;
    }
  }
  net = best;
  return std::min(epoch, p.maxEpochs);
}

}  // namespace

Mlp::Mlp(std::vector<int> sizes, Activation activation, std::uint64_t seed)
    : m_activation(activation) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  for (std::size_t l = 0; l + 1 < sizes.size(); ++l) {
    Layer ly;
    ly.in = sizes[l];
    ly.out = sizes[l + 1];
    ly.w.resize(std::size_t(ly.in) * ly.out);
    ly.b.resize(ly.out);
    // Sigmoid (the paper's PyBrain): N(0, 1). Tanh: N(0, 1/fan-in) (LeCun), the usual choice for
    // deeper nets; the output layer is always scaled by fan-in.
    const bool last = l + 2 == sizes.size();
    const double sd = (activation == Activation::Sigmoid && !last) ? 1.0 : 1.0 / std::sqrt(double(ly.in));
    for (double& w : ly.w) w = sd * n01(rng);
    for (double& b : ly.b) b = (activation == Activation::Sigmoid && !last) ? n01(rng) : 0.0;
    m_layers.push_back(std::move(ly));
  }
}

void Mlp::forward(const double* x, double* y) const {
  double bufA[kMaxWidth], bufB[kMaxWidth];
  const double* in = x;
  double* out = bufA;
  const int L = int(m_layers.size());
  for (int l = 0; l < L; ++l) {
    const Layer& ly = m_layers[l];
    double* dst = l + 1 == L ? y : out;
    for (int o = 0; o < ly.out; ++o) {
      double z = ly.b[o];
      const double* w = &ly.w[std::size_t(o) * ly.in];
      for (int i = 0; i < ly.in; ++i) z += w[i] * in[i];
      dst[o] = l + 1 < L ? act(m_activation, z) : z;
    }
    in = dst;
    out = (out == bufA) ? bufB : bufA;
  }
}

int Mlp::parameterCount() const {
  int n = 0;
  for (const auto& l : m_layers) n += int(l.w.size() + l.b.size());
  return n;
}

AnnParams AnnParams::paper(int hiddenNeurons) {
  AnnParams p;
  p.hidden = {hiddenNeurons};
  return p;
}

AnnParams AnnParams::ann3() {
  AnnParams p;
  p.kind = "ann3";
  p.hidden = {32, 32};
  p.adam = true;
  p.learningRate = 0.003;
  p.momentum = 0;
  p.batch = 8;
  p.maxEpochs = 3000;
  p.patience = 400;
  p.runs = 3;
  return p;
}

void AnnModel::predict(const Features& v, double* out) const {
  const Features s = limits.scale(v);
  if (kind == "ann3" || nets.size() == 1) {
    double y[kTargets];
    nets.front().forward(s.data(), y);
    for (int k = 0; k < axes; ++k) out[k] = targetMin[k] + (y[k] + 1.0) * 0.5 * (targetMax[k] - targetMin[k]);
    return;
  }
  for (int k = 0; k < axes; ++k) {
    double y;
    nets[k].forward(s.data(), &y);
    out[k] = targetMin[k] + (y + 1.0) * 0.5 * (targetMax[k] - targetMin[k]);
  }
}

std::vector<double> AnnModel::predict(const Features& v) const {
  std::vector<double> out(axes);
  predict(v, out.data());
  return out;
}

std::string AnnModel::toJson() const {
  json nets_ = json::array();
  for (const Mlp& n : nets) {
    json layers = json::array();
    for (const auto& l : n.layers()) layers.push_back({{"in", l.in}, {"out", l.out}, {"w", l.w}, {"b", l.b}});
    nets_.push_back({{"layers", layers}});
  }
  json j{{"format", "handeye-localize-ann/1"},
         {"kind", kind},
         {"axes", axes},
         {"inputs", featureNames()},
         {"limits", {{"min", limits.min}, {"max", limits.max}}},
         {"target_min", targetMin},
         {"target_max", targetMax},
         {"activation", nets.empty() || nets.front().activation() == Activation::Sigmoid ? "sigmoid" : "tanh"},
         {"epochs", epochs},
         {"nets", nets_}};
  return j.dump();
}

Result<AnnModel> AnnModel::fromJson(const std::string& text) {
  try {
    const json j = json::parse(text);
    AnnModel m;
    m.kind = j.at("kind").get<std::string>();
    m.axes = j.at("axes").get<int>();
    if (m.axes < 1 || m.axes > kTargets) return fail("network JSON: axes must be 1 to 3");
    m.limits.min = j.at("limits").at("min").get<Features>();
    m.limits.max = j.at("limits").at("max").get<Features>();
    m.targetMin = j.at("target_min").get<std::vector<double>>();
    m.targetMax = j.at("target_max").get<std::vector<double>>();
    m.epochs = j.value("epochs", 0);
    const Activation a = j.at("activation").get<std::string>() == "tanh" ? Activation::Tanh : Activation::Sigmoid;
    if (int(m.targetMin.size()) != m.axes || int(m.targetMax.size()) != m.axes)
      return fail("network JSON: target_min / target_max need one value per axis");
    for (const json& n : j.at("nets")) {
      std::vector<int> sizes;
      for (const json& l : n.at("layers")) {
        if (sizes.empty()) sizes.push_back(l.at("in").get<int>());
        sizes.push_back(l.at("out").get<int>());
      }
      Mlp net(sizes, a, 0);
      std::size_t k = 0;
      for (const json& l : n.at("layers")) {
        auto& ly = net.layers()[k++];
        ly.w = l.at("w").get<std::vector<double>>();
        ly.b = l.at("b").get<std::vector<double>>();
        if (ly.w.size() != std::size_t(ly.in) * ly.out || ly.b.size() != std::size_t(ly.out) ||
            ly.out > Mlp::kMaxWidth)
          return fail("network JSON: a layer's weights do not match its size");
      }
      if (net.inputs() != kFeatures) return fail("network JSON: a network must take 13 inputs");
      m.nets.push_back(std::move(net));
    }
    const int outs = m.nets.empty() ? 0 : (m.nets.size() == 1 ? m.nets[0].outputs() : int(m.nets.size()));
    if (outs != m.axes) return fail("network JSON: the networks do not give one output per axis");
    return m;
  } catch (const std::exception& e) {
    return fail(std::string("network JSON: ") + e.what());
  }
}

Result<std::vector<AnnRun>> trainAnn(const Dataset& data, const std::vector<int>& train,
                                     const AnnParams& p, const AnnProgress& progress) {
  if (train.size() < 10)
    return fail("training needs at least 10 rows, the dataset has " + std::to_string(train.size()));
  if (p.runs < 1 || p.maxEpochs < 1 || p.patience < 1 || p.learningRate <= 0 || p.hidden.empty())
    return fail("bad training settings: runs, epochs, patience, learning rate and hidden layers must be positive");
  for (int h : p.hidden)
    if (h < 1 || h > Mlp::kMaxWidth)
      return fail("hidden layers must have 1 to " + std::to_string(Mlp::kMaxWidth) + " neurons");
  const int axes = data.axes();
  const FeatureLimits limits = data.limits();
  AnnModel base;
  base.kind = p.kind;
  base.limits = limits;
  base.axes = axes;
  base.targetMin.assign(axes, 1e300);
  base.targetMax.assign(axes, -1e300);
  for (int r : train)
    for (int k = 0; k < axes; ++k) {
      base.targetMin[k] = std::min(base.targetMin[k], data.rows[r].p[k]);
      base.targetMax[k] = std::max(base.targetMax[k], data.rows[r].p[k]);
    }
  for (int k = 0; k < axes; ++k)
    if (base.targetMax[k] - base.targetMin[k] < 1e-9) {  // a constant target: widen its range
      base.targetMin[k] -= 0.5;
      base.targetMax[k] += 0.5;
    }
  const std::size_t n = train.size();
  std::vector<double> X(n * kFeatures), Y(n * axes), half(axes);
  for (int k = 0; k < axes; ++k) half[k] = 0.5 * (base.targetMax[k] - base.targetMin[k]);
  for (std::size_t i = 0; i < n; ++i) {
    const Sample& s = data.rows[train[i]];
    const Features sc = limits.scale(s.v);
    std::copy(sc.begin(), sc.end(), X.begin() + i * kFeatures);
    for (int k = 0; k < axes; ++k) Y[i * axes + k] = (s.p[k] - base.targetMin[k]) / half[k] - 1.0;
  }
  // Runs are independent (each its own seed and held-out part), so they run on threads; the
  // result does not depend on their number. Progress calls are serialised.
  std::vector<AnnRun> runs(static_cast<std::size_t>(p.runs));
  std::mutex progressMutex;
  std::atomic<bool> stop{false};
  std::atomic<int> nextRun{0};
  auto oneRun = [&](int run) -> bool {
    // Every run holds out the same rows (drawn from the seed alone), so the runs' held-out
    // errors compare like with like when the best run, or the hidden size, is chosen by them.
    std::mt19937_64 rng(p.seed * 1000003ull + std::uint64_t(run));
    std::vector<int> idx(n);
    std::iota(idx.begin(), idx.end(), 0);
    std::mt19937_64 splitRng(p.seed * 1000003ull);
    std::shuffle(idx.begin(), idx.end(), splitRng);
    const std::size_t nHold = std::max<std::size_t>(1, std::size_t(std::lround(p.validationFraction * double(n))));
    std::vector<int> hold(idx.begin(), idx.begin() + nHold), fit(idx.begin() + nHold, idx.end());
    AnnRun out;
    out.model = base;
    auto cb = [&](CurvePoint cp) {
      cp.run = run;
      out.curve.push_back(cp);
      if (stop.load()) return false;
      if (progress) {
        const std::lock_guard<std::mutex> lock(progressMutex);
        if (!progress(run, cp)) stop = true;
      }
      return !stop.load();
    };
    std::vector<int> sizes = {kFeatures};
    sizes.insert(sizes.end(), p.hidden.begin(), p.hidden.end());
    const Activation a = p.kind == "ann3" ? Activation::Tanh : Activation::Sigmoid;
    if (p.kind == "ann3") {
      sizes.push_back(axes);
      Mlp net(sizes, a, rng());
      const int e = trainNet(net, X, Y, fit, hold, p, rng, half, -1, cb);
      if (e < 0) return false;
      out.model.epochs = e;
      out.model.nets.push_back(std::move(net));
    } else {
      sizes.push_back(1);
      for (int k = 0; k < axes; ++k) {
        std::vector<double> Yk(n);
        for (std::size_t i = 0; i < n; ++i) Yk[i] = Y[i * axes + k];
        Mlp net(sizes, a, rng());
        const int e = trainNet(net, X, Yk, fit, hold, p, rng, {half[k]}, k, cb);
        if (e < 0) return false;
        out.model.epochs += e;
        out.model.nets.push_back(std::move(net));
      }
    }
    // Held-out error of the whole model (metres, Euclidean RMS over its axes).
    double s = 0;
    for (int r : hold) {
      double y[kTargets];
      out.model.predict(data.rows[train[r]].v, y);
      for (int k = 0; k < axes; ++k) s += (y[k] - data.rows[train[r]].p[k]) * (y[k] - data.rows[train[r]].p[k]);
    }
    out.validationRmse = std::sqrt(s / double(hold.size()));
    runs[static_cast<std::size_t>(run)] = std::move(out);
    return true;
  };
  auto worker = [&] {
    for (int run = nextRun++; run < p.runs && !stop.load(); run = nextRun++)
      if (!oneRun(run)) stop = true;
  };
  const int hw = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  const int threads = std::min(p.runs, p.threads > 0 ? p.threads : hw);
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  if (stop.load()) return fail("training cancelled");
  return runs;
}

const AnnRun& bestRun(const std::vector<AnnRun>& runs) {
  return *std::min_element(runs.begin(), runs.end(), [](const AnnRun& a, const AnnRun& b) {
    return a.validationRmse < b.validationRmse;
  });
}

}  // namespace handeye::localize
