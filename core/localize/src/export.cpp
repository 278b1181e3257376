// Exports for the robot. The network exports fold the Table 1 scaling into the first layer
// (x_scaled = a * x + c, so W x_scaled + b = (W a) x + (W c + b)) and the output scaling into
// the last, so a robot feeds raw encoder and pixel values and reads metres.
#include <handeye/localize/export.h>

#include <handeye/common/numbers.h>

#include <onnx/onnx_pb.h>

#include <cstdio>
#include <fstream>
#include <sstream>

namespace handeye::localize {

namespace {

std::string num(double x) { return numbers::general(x, 17); }

const char* axisName(int k) { return k == 0 ? "x" : k == 1 ? "y" : "z"; }

}  // namespace

Result<std::vector<DenseLayer>> denseLayers(const AnnModel& m) {
  if (m.nets.empty()) return fail("the network has no layers");
  std::vector<double> a(kFeatures), c(kFeatures), r(m.axes), t0(m.axes);
  for (int i = 0; i < kFeatures; ++i) {
    const double span = m.limits.max[i] - m.limits.min[i];
    a[i] = 2.0 / span;
    c[i] = -1.0 - 2.0 * m.limits.min[i] / span;
  }
  for (int k = 0; k < m.axes; ++k) {
    r[k] = 0.5 * (m.targetMax[k] - m.targetMin[k]);
    t0[k] = m.targetMin[k] + r[k];
  }
  std::vector<DenseLayer> out;
  if (m.nets.size() == 1) {
    for (const auto& l : m.nets[0].layers()) out.push_back({l.in, l.out, l.w, l.b, true});
  } else {
    // Per-axis networks side by side: each must have one hidden layer and one output.
    int hidden = 0;
    for (const Mlp& n : m.nets) {
      if (n.layers().size() != 2 || n.outputs() != 1)
        return fail("per-axis networks must have one hidden layer and one output to be merged");
      hidden += n.layers()[0].out;
    }
    DenseLayer h{kFeatures, hidden, std::vector<double>(std::size_t(hidden) * kFeatures), std::vector<double>(hidden), true};
    DenseLayer o{hidden, int(m.nets.size()), std::vector<double>(std::size_t(hidden) * m.nets.size(), 0.0),
                 std::vector<double>(m.nets.size()), false};
    int at = 0;
    for (std::size_t k = 0; k < m.nets.size(); ++k) {
      const auto& l0 = m.nets[k].layers()[0];
      const auto& l1 = m.nets[k].layers()[1];
      for (int j = 0; j < l0.out; ++j) {
        for (int i = 0; i < kFeatures; ++i) h.w[std::size_t(at + j) * kFeatures + i] = l0.w[std::size_t(j) * kFeatures + i];
        h.b[at + j] = l0.b[j];
        o.w[k * std::size_t(hidden) + std::size_t(at + j)] = l1.w[j];
      }
      o.b[k] = l1.b[0];
      at += l0.out;
    }
    out = {h, o};
  }
  out.back().activated = false;
  if (out.back().out != m.axes) return fail("the network does not give one output per axis");
  // Fold the input scaling into layer 0.
  DenseLayer& f = out.front();
  for (int o = 0; o < f.out; ++o) {
    double bias = f.b[o];
    for (int i = 0; i < kFeatures; ++i) {
      bias += f.w[std::size_t(o) * kFeatures + i] * c[i];
      f.w[std::size_t(o) * kFeatures + i] *= a[i];
    }
    f.b[o] = bias;
  }
  // Fold the output scaling into the last layer.
  DenseLayer& l = out.back();
  for (int k = 0; k < l.out; ++k) {
    for (int i = 0; i < l.in; ++i) l.w[std::size_t(k) * l.in + i] *= r[k];
    l.b[k] = l.b[k] * r[k] + t0[k];
  }
  return out;
}

Result<std::string> annHeader(const AnnModel& m, const std::string& ns) {
  HANDEYE_TRY(layers, denseLayers(m));
  const bool sigmoid = m.nets.front().activation() == Activation::Sigmoid;
  std::ostringstream s;
  s << "// Object localization network exported by handeye (" << m.kind << ", " << m.axes
    << " axes). Dependency-free C++17.\n"
    << "// Input: the 13 raw features v0..v12 (left x, left y, right x, right y in pixels; neck 0-2,\n"
    << "// eyes 3-5, torso 0-2 encoders in degrees). Output: the object position in metres\n"
    << "// (x, y" << (m.axes > 2 ? ", z" : "") << ") in the robot's frame. The Table 1 scaling is folded into the first\n"
    << "// layer; the limits it used were:\n//   min:";
  for (double v : m.limits.min) s << ' ' << v;
  s << "\n//   max:";
  for (double v : m.limits.max) s << ' ' << v;
  s << "\n#pragma once\n#include <cmath>\n\nnamespace " << ns << " {\n\n"
    << "constexpr int kInputs = 13;\nconstexpr int kAxes = " << m.axes << ";\n\n";
  for (std::size_t l = 0; l < layers->size(); ++l) {
    const DenseLayer& d = (*layers)[l];
    s << "constexpr double kW" << l << "[" << d.out * d.in << "] = {";
    for (std::size_t i = 0; i < d.w.size(); ++i) s << (i ? ", " : "") << (i % 6 == 0 ? "\n    " : "") << num(d.w[i]);
    s << "};\nconstexpr double kB" << l << "[" << d.out << "] = {";
    for (std::size_t i = 0; i < d.b.size(); ++i) s << (i ? ", " : "") << (i % 6 == 0 ? "\n    " : "") << num(d.b[i]);
    s << "};\n";
  }
  int width = 0;
  for (const auto& d : *layers) width = std::max(width, d.out);
  s << "\n/// out[k] = position along axis k (metres) for the raw features v.\n"
    << "inline void predict(const double v[kInputs], double out[kAxes]) {\n"
    << "  double a[" << width << "]" << (layers->size() > 2 ? ", b[" + std::to_string(width) + "]" : std::string()) << ";\n"
    << "  const double* in = v;\n";
  for (std::size_t l = 0; l < layers->size(); ++l) {
    const DenseLayer& d = (*layers)[l];
    const std::string dst = l + 1 == layers->size() ? "out" : (l % 2 == 0 ? "a" : "b");
    s << "  for (int o = 0; o < " << d.out << "; ++o) {\n"
      << "    double z = kB" << l << "[o];\n"
      << "    for (int i = 0; i < " << d.in << "; ++i) z += kW" << l << "[o * " << d.in << " + i] * in[i];\n";
    if (d.activated)
      s << "    " << dst << "[o] = " << (sigmoid ? "1.0 / (1.0 + std::exp(-z))" : "std::tanh(z)") << ";\n";
    else
      s << "    " << dst << "[o] = z;\n";
    s << "  }\n";
    if (l + 1 < layers->size()) s << "  in = " << dst << ";\n";
  }
  s << "}\n\n}  // namespace " << ns << "\n";
  return s.str();
}

std::string gpText(const GpModel& m) {
  std::string s;
  for (int k = 0; k < m.axes; ++k) s += std::string(axisName(k)) + " = " + m.formulas[k].text() + "\n";
  return s;
}

std::string gpHeader(const GpModel& m, const std::string& ns) {
  std::ostringstream s;
  s << "// Object localization formulas found by handeye's symbolic regression. Dependency-free C++17.\n"
    << "// Input: the 13 raw features v0..v12 (pixels, degrees); output: metres in the robot's frame.\n";
  for (int k = 0; k < m.axes; ++k) s << "//   " << axisName(k) << " = " << m.formulas[k].text() << "\n";
  s << "#pragma once\n#include <algorithm>\n#include <cmath>\n\nnamespace " << ns << " {\n\n"
    << "constexpr int kInputs = 13;\nconstexpr int kAxes = " << m.axes << ";\n\n"
    << "/// Protected division, as in the search: 1 when |b| < 1e-9.\n"
    << "inline double pdiv(double a, double b) { return std::abs(b) < 1e-9 ? 1.0 : a / b; }\n\n"
    << "inline void predict(const double v[kInputs], double out[kAxes]) {\n";
  for (int k = 0; k < m.axes; ++k) s << "  out[" << k << "] = " << m.formulas[k].cpp() << ";\n";
  s << "}\n\n}  // namespace " << ns << "\n";
  return s.str();
}

Result<void> writeOnnx(const AnnModel& m, const std::filesystem::path& file) {
  HANDEYE_TRY(layers, denseLayers(m));
  const bool sigmoid = m.nets.front().activation() == Activation::Sigmoid;
  onnx::ModelProto model;
  model.set_ir_version(7);
  model.set_producer_name("handeye");
  model.set_producer_version("0.1.0");
  model.set_doc_string("object localization (" + m.kind + "): raw features v0..v12 -> metres");
  auto* opset = model.add_opset_import();
  opset->set_domain("");
  opset->set_version(11);
  onnx::GraphProto* g = model.mutable_graph();
  g->set_name("handeye_localize_" + m.kind);
  auto addValue = [](onnx::ValueInfoProto* v, const std::string& name, int cols) {
    v->set_name(name);
    auto* t = v->mutable_type()->mutable_tensor_type();
    t->set_elem_type(onnx::TensorProto::FLOAT);
    t->mutable_shape()->add_dim()->set_dim_param("N");
    t->mutable_shape()->add_dim()->set_dim_value(cols);
  };
  addValue(g->add_input(), "features", kFeatures);
  addValue(g->add_output(), "position", m.axes);
  std::string prev = "features";
  for (std::size_t l = 0; l < layers->size(); ++l) {
    const DenseLayer& d = (*layers)[l];
    // Names built by append: GCC 12's -Wrestrict misfires on "W" + std::to_string(l).
    const std::string index = std::to_string(l);
    std::string w = "W", b = "B", z = "position", dense = "dense", actName = "act", h = "h";
    w += index;
    b += index;
    dense += index;
    actName += index;
    h += index;
    auto* tw = g->add_initializer();
    tw->set_name(w);
    tw->set_data_type(onnx::TensorProto::FLOAT);
    tw->add_dims(d.out);
    tw->add_dims(d.in);
    for (double x : d.w) tw->add_float_data(float(x));
    auto* tb = g->add_initializer();
    tb->set_name(b);
    tb->set_data_type(onnx::TensorProto::FLOAT);
    tb->add_dims(d.out);
    for (double x : d.b) tb->add_float_data(float(x));
    const bool last = l + 1 == layers->size();
    if (!last) {
      z = "z";
      z += index;
    }
    auto* gemm = g->add_node();
    gemm->set_op_type("Gemm");
    gemm->set_name(dense);
    gemm->add_input(prev);
    gemm->add_input(w);
    gemm->add_input(b);
    gemm->add_output(z);
    auto* tr = gemm->add_attribute();
    tr->set_name("transB");
    tr->set_type(onnx::AttributeProto::INT);
    tr->set_i(1);
    prev = z;
    if (d.activated) {
      auto* act = g->add_node();
      act->set_op_type(sigmoid ? "Sigmoid" : "Tanh");
      act->set_name(actName);
      act->add_input(z);
      act->add_output(h);
      prev = h;
    }
  }
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  if (!out) return fail("cannot write '" + file.string() + "'");
  if (!model.SerializeToOstream(&out)) return fail("cannot write '" + file.string() + "': serialisation failed");
  out.close();
  if (!out) return fail("cannot write '" + file.string() + "'");
  return success();
}

}  // namespace handeye::localize
