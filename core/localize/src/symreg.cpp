// Multi-gene symbolic regression (section 4.2 of paper 002 used Eureqa, whose function set and
// error-vs-size Pareto front this follows). Each individual's linear constants are fitted by
// least squares on every evaluation, so evolution searches the shape and the data sets the
// scale; the trees' own constants are evolved.
#include <handeye/localize/symreg.h>

#include <handeye/common/numbers.h>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <numeric>
#include <random>

namespace handeye::localize {

namespace {

using nlohmann::json;
using Col = std::vector<double>;

int arity(GpNode::Op op) {
  switch (op) {
    case GpNode::Var: case GpNode::Const: return 0;
    case GpNode::Sin: case GpNode::Cos: case GpNode::Abs: return 1;
    default: return 2;
  }
}

const char* opName(GpNode::Op op) {
  switch (op) {
    case GpNode::Add: return "add"; case GpNode::Sub: return "sub"; case GpNode::Mul: return "mul";
    case GpNode::Div: return "div"; case GpNode::Sin: return "sin"; case GpNode::Cos: return "cos";
    case GpNode::Abs: return "abs"; case GpNode::Atan2: return "atan2"; case GpNode::Min: return "min";
    case GpNode::Max: return "max"; case GpNode::Var: return "var"; case GpNode::Const: return "const";
  }
  return "?";
}

double apply(GpNode::Op op, double a, double b) {
  switch (op) {
    case GpNode::Add: return a + b;
    case GpNode::Sub: return a - b;
    case GpNode::Mul: return a * b;
    case GpNode::Div: return std::abs(b) < 1e-9 ? 1.0 : a / b;  // protected division
    case GpNode::Sin: return std::sin(a);
    case GpNode::Cos: return std::cos(a);
    case GpNode::Abs: return std::abs(a);
    case GpNode::Atan2: return std::atan2(a, b);
    case GpNode::Min: return std::min(a, b);
    case GpNode::Max: return std::max(a, b);
    default: return 0;
  }
}

std::size_t subtreeEnd(const GpTree& t, std::size_t i) {
  int need = 1;
  while (need > 0) {
    need += arity(t[i].op) - 1;
    ++i;
  }
  return i;
}

double evalAt(const GpTree& t, std::size_t& i, const Features& v) {
  const GpNode& n = t[i++];
  if (n.op == GpNode::Var) return v[n.var];
  if (n.op == GpNode::Const) return n.value;
  const double a = evalAt(t, i, v);
  const double b = arity(n.op) == 2 ? evalAt(t, i, v) : 0.0;
  return apply(n.op, a, b);
}

Col evalCols(const GpTree& t, std::size_t& i, const std::vector<Col>& cols, std::size_t n) {
  const GpNode& node = t[i++];
  if (node.op == GpNode::Var) return cols[node.var];
  if (node.op == GpNode::Const) return Col(n, node.value);
  Col a = evalCols(t, i, cols, n);
  if (arity(node.op) == 2) {
    const Col b = evalCols(t, i, cols, n);
    for (std::size_t k = 0; k < n; ++k) a[k] = apply(node.op, a[k], b[k]);
  } else {
    for (std::size_t k = 0; k < n; ++k) a[k] = apply(node.op, a[k], 0);
  }
  return a;
}

std::string fmt(double x, int digits) { return numbers::general(x + 0.0, digits); }  // + 0.0: no "-0"

std::string treeText(const GpTree& t, std::size_t& i, int digits, bool cpp) {
  const GpNode& n = t[i++];
  if (n.op == GpNode::Var) return cpp ? "v[" + std::to_string(n.var) + "]" : "v" + std::to_string(n.var);
  if (n.op == GpNode::Const) return n.value < 0 ? "(" + fmt(n.value, digits) + ")" : fmt(n.value, digits);
  const std::string a = treeText(t, i, digits, cpp);
  if (arity(n.op) == 1) {
    const std::string f = n.op == GpNode::Abs ? (cpp ? "std::abs" : "abs") : (cpp ? std::string("std::") + opName(n.op) : opName(n.op));
    return f + "(" + a + ")";
  }
  const std::string b = treeText(t, i, digits, cpp);
  switch (n.op) {
    case GpNode::Add: return "(" + a + " + " + b + ")";
    case GpNode::Sub: return "(" + a + " - " + b + ")";
    case GpNode::Mul: return a + "*" + b;
    case GpNode::Div: return cpp ? "pdiv(" + a + ", " + b + ")" : a + "/" + b;
    case GpNode::Atan2: return (cpp ? "std::atan2(" : "atan2(") + a + ", " + b + ")";
    case GpNode::Min: return (cpp ? "std::min(" : "min(") + a + ", " + b + ")";
    case GpNode::Max: return (cpp ? "std::max(" : "max(") + a + ", " + b + ")";
    default: return "?";
  }
}

std::string stripParens(std::string s) {
  if (s.size() > 2 && s.front() == '(' && s.back() == ')') {
    int depth = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      depth += s[i] == '(' ? 1 : s[i] == ')' ? -1 : 0;
      if (depth == 0 && i + 1 < s.size()) return s;
    }
    return s.substr(1, s.size() - 2);
  }
  return s;
}

struct Individual {
  std::vector<GpTree> genes;
  std::vector<double> coef;
  double error = 1e300;
  int size = 0;
};

class Engine {
 public:
  Engine(const std::vector<Col>& cols, const Col& y, const GpParams& p, std::uint64_t seed)
      : m_cols(cols), m_y(y), m_n(y.size()), m_p(p), m_rng(seed) {}

  GpNode randomTerminal() {
    GpNode n;
    if (uniform() < 0.8) {
      n.op = GpNode::Var;
      n.var = int(m_rng() % kFeatures);
    } else {
      n.op = GpNode::Const;
      n.value = std::round((uniform() * 10 - 5) * 100) / 100;
    }
    return n;
  }
  void grow(GpTree& t, int depth) {
    if (depth <= 0 || uniform() < 0.35) {
      t.push_back(randomTerminal());
      return;
    }
    static const GpNode::Op ops[] = {GpNode::Add, GpNode::Sub, GpNode::Mul, GpNode::Div, GpNode::Sin,
                                     GpNode::Cos, GpNode::Abs, GpNode::Atan2, GpNode::Min, GpNode::Max};
    GpNode n;
    n.op = ops[m_rng() % 10];
    t.push_back(n);
    for (int k = 0; k < arity(n.op); ++k) grow(t, depth - 1);
  }
  GpTree randomTree(int depth) {
    GpTree t;
    grow(t, depth);
    return t;
  }
  Individual randomIndividual() {
    Individual ind;
    const int g = 1 + int(m_rng() % m_p.maxGenes);
    for (int k = 0; k < g; ++k) ind.genes.push_back(randomTree(1 + int(m_rng() % m_p.maxDepth)));
    return ind;
  }

  // Least-squares constants and the mean absolute error on the fitted rows.
  void evaluate(Individual& ind) {
    const int g = int(ind.genes.size());
    Eigen::MatrixXd A(m_n, g + 1);
    A.col(0).setOnes();
    for (int k = 0; k < g; ++k) {
      std::size_t i = 0;
      const Col c = evalCols(ind.genes[k], i, m_cols, m_n);
      bool finite = true;
      for (std::size_t r = 0; r < m_n; ++r) {
        if (!std::isfinite(c[r]) || std::abs(c[r]) > 1e12) finite = false;
        A(r, k + 1) = c[r];
      }
      if (!finite) A.col(k + 1).setZero();
    }
    const Eigen::Map<const Eigen::VectorXd> y(m_y.data(), Eigen::Index(m_n));
    Eigen::MatrixXd AtA = A.transpose() * A;
    AtA.diagonal().array() += 1e-10 * (AtA.diagonal().array() + 1.0);
    const Eigen::VectorXd c = AtA.ldlt().solve(A.transpose() * y);
    const Eigen::VectorXd res = A * c - y;
    ind.coef.assign(c.data(), c.data() + c.size());
    ind.error = res.allFinite() ? res.cwiseAbs().mean() : 1e300;
    ind.size = 0;
    for (const auto& t : ind.genes) ind.size += int(t.size());
    ind.size += g + 1;
    if (!c.allFinite()) ind.error = 1e300;
    ++m_evaluations;
    auto it = m_front.find(ind.size);
    if (it == m_front.end() || ind.error < it->second.error) m_front[ind.size] = ind;
  }

  const Individual& tournament(const std::vector<Individual>& pop) {
    const Individual* best = nullptr;
    for (int k = 0; k < m_p.tournament; ++k) {
      const Individual& c = pop[m_rng() % pop.size()];
      if (!best || c.error < best->error || (c.error == best->error && c.size < best->size)) best = &c;
    }
    return *best;
  }

  void mutate(Individual& ind) {
    const double r = uniform();
    if (r < 0.15 && int(ind.genes.size()) < m_p.maxGenes) {
      ind.genes.push_back(randomTree(1 + int(m_rng() % m_p.maxDepth)));
      return;
    }
    if (r < 0.25 && ind.genes.size() > 1) {
      ind.genes.erase(ind.genes.begin() + long(m_rng() % ind.genes.size()));
      return;
    }
    GpTree& t = ind.genes[m_rng() % ind.genes.size()];
    const std::size_t at = m_rng() % t.size();
    if (r < 0.55 && t[at].op == GpNode::Const) {
      t[at].value *= 1 + 0.2 * (uniform() - 0.5);
      return;
    }
    if (r < 0.55 && t[at].op == GpNode::Var) {
      t[at].var = int(m_rng() % kFeatures);
      return;
    }
    const std::size_t end = subtreeEnd(t, at);
    GpTree sub = randomTree(1 + int(m_rng() % 3));
    GpTree out(t.begin(), t.begin() + long(at));
    out.insert(out.end(), sub.begin(), sub.end());
    out.insert(out.end(), t.begin() + long(end), t.end());
    if (out.size() <= kMaxGeneNodes) t = std::move(out);
  }

  Individual crossover(const Individual& a, const Individual& b) {
    Individual c = a;
    GpTree& t = c.genes[m_rng() % c.genes.size()];
    const GpTree& s = b.genes[m_rng() % b.genes.size()];
    const std::size_t at = m_rng() % t.size(), from = m_rng() % s.size();
    const std::size_t end = subtreeEnd(t, at), fromEnd = subtreeEnd(s, from);
    GpTree out(t.begin(), t.begin() + long(at));
    out.insert(out.end(), s.begin() + long(from), s.begin() + long(fromEnd));
    out.insert(out.end(), t.begin() + long(end), t.end());
    if (out.size() <= kMaxGeneNodes) t = std::move(out);
    return c;
  }

  Result<void> run(const std::function<bool(int, double)>& progress) {
    std::vector<Individual> pop;
    for (int i = 0; i < m_p.population; ++i) {
      pop.push_back(randomIndividual());
      evaluate(pop.back());
    }
    for (int gen = 0; gen < m_p.generations; ++gen) {
      std::sort(pop.begin(), pop.end(), [](const Individual& x, const Individual& y) { return x.error < y.error; });
      if (progress && !progress(gen, pop.front().error)) return fail("training cancelled");
      std::vector<Individual> next(pop.begin(), pop.begin() + 2);  // elitism
      while (int(next.size()) < m_p.population) {
        Individual child = uniform() < m_p.crossover ? crossover(tournament(pop), tournament(pop))
                                                     : tournament(pop);
        if (uniform() < 0.5 || next.size() % 2) mutate(child);
        evaluate(child);
        next.push_back(std::move(child));
      }
      pop = std::move(next);
    }
    return success();
  }

  /// The Pareto front: members better than every smaller one, by size.
  std::vector<Individual> front() const {
    std::vector<Individual> out;
    double best = 1e300;
    for (const auto& [size, ind] : m_front)
      if (ind.error < best) {
        best = ind.error;
        out.push_back(ind);
      }
    return out;
  }

 private:
  static constexpr std::size_t kMaxGeneNodes = 31;
  double uniform() { return double(m_rng() >> 11) * 0x1.0p-53; }
  const std::vector<Col>& m_cols;
  const Col& m_y;
  std::size_t m_n;
  GpParams m_p;
  std::mt19937_64 m_rng;
  std::map<int, Individual> m_front;
  std::int64_t m_evaluations = 0;
};

json treeJson(const GpTree& t) {
  json a = json::array();
  for (const GpNode& n : t) {
    if (n.op == GpNode::Var) a.push_back("v" + std::to_string(n.var));
    else if (n.op == GpNode::Const) a.push_back(n.value);
    else a.push_back(opName(n.op));
  }
  return a;
}

Result<GpTree> treeFromJson(const json& a) {
  GpTree t;
  static const std::map<std::string, GpNode::Op> ops = {
      {"add", GpNode::Add}, {"sub", GpNode::Sub}, {"mul", GpNode::Mul}, {"div", GpNode::Div},
      {"sin", GpNode::Sin}, {"cos", GpNode::Cos}, {"abs", GpNode::Abs}, {"atan2", GpNode::Atan2},
      {"min", GpNode::Min}, {"max", GpNode::Max}};
  for (const json& e : a) {
    GpNode n;
    if (e.is_number()) {
      n.op = GpNode::Const;
      n.value = e.get<double>();
    } else {
      const std::string s = e.get<std::string>();
      if (s.size() > 1 && s[0] == 'v') {
        n.op = GpNode::Var;
        n.var = std::atoi(s.c_str() + 1);
        if (n.var < 0 || n.var >= kFeatures) return fail("formula JSON: unknown input '" + s + "'");
      } else {
        auto it = ops.find(s);
        if (it == ops.end()) return fail("formula JSON: unknown function '" + s + "'");
        n.op = it->second;
      }
    }
    t.push_back(n);
  }
  // Well-formed prefix expression?
  int need = 1;
  for (const GpNode& n : t) {
    if (need <= 0) return fail("formula JSON: a gene has trailing nodes");
    need += arity(n.op) - 1;
  }
  if (need != 0) return fail("formula JSON: a gene is incomplete");
  return t;
}

}  // namespace

int GpFormula::size() const {
  int s = int(coef.size());
  for (const auto& g : genes) s += int(g.size());
  return s;
}

double GpFormula::evaluate(const Features& v) const {
  double y = coef.empty() ? 0.0 : coef[0];
  for (std::size_t k = 0; k < genes.size(); ++k) {
    std::size_t i = 0;
    const double g = evalAt(genes[k], i, v);
    if (coef[k + 1] != 0.0) y += coef[k + 1] * g;
  }
  return y;
}

std::string GpFormula::text() const {
  std::string s = fmt(coef.empty() ? 0.0 : coef[0], 4);
  for (std::size_t k = 0; k < genes.size(); ++k) {
    if (coef[k + 1] == 0.0) continue;
    std::size_t i = 0;
    const std::string g = stripParens(treeText(genes[k], i, 4, false));
    const double c = coef[k + 1];
    const bool simple = g.find_first_of(" ") == std::string::npos;
    s += (c < 0 ? " - " : " + ") + fmt(std::abs(c), 4) + "*" + (simple ? g : "(" + g + ")");
  }
  return s;
}

std::string GpFormula::cpp() const {
  std::string s = fmt(coef.empty() ? 0.0 : coef[0], 17);
  for (std::size_t k = 0; k < genes.size(); ++k) {
    if (coef[k + 1] == 0.0) continue;
    std::size_t i = 0;
    s += " + (" + fmt(coef[k + 1], 17) + ") * (" + treeText(genes[k], i, 17, true) + ")";
  }
  return s;
}

void GpModel::predict(const Features& v, double* out) const {
  for (int k = 0; k < axes; ++k) out[k] = formulas[k].evaluate(v);
}

std::string GpModel::toJson() const {
  auto formulaJson = [](const GpFormula& f) {
    json genes = json::array();
    for (const auto& g : f.genes) genes.push_back(treeJson(g));
    return json{{"genes", genes}, {"coef", f.coef}, {"train_error", f.trainError},
                {"validation_error", f.validationError}, {"size", f.size()}, {"text", f.text()}};
  };
  json fs = json::array(), fr = json::array();
  for (const auto& f : formulas) fs.push_back(formulaJson(f));
  for (const auto& front : fronts) {
    json a = json::array();
    for (const auto& f : front) a.push_back(formulaJson(f));
    fr.push_back(a);
  }
  return json{{"format", "handeye-localize-gp/1"}, {"axes", axes}, {"inputs", featureNames()},
              {"formulas", fs}, {"fronts", fr}}.dump();
}

Result<GpModel> GpModel::fromJson(const std::string& text) {
  try {
    const json j = json::parse(text);
    GpModel m;
    m.axes = j.at("axes").get<int>();
    auto parse = [](const json& f) -> Result<GpFormula> {
      GpFormula out;
      for (const json& g : f.at("genes")) {
        HANDEYE_TRY(t, treeFromJson(g));
        out.genes.push_back(std::move(*t));
      }
      out.coef = f.at("coef").get<std::vector<double>>();
      if (out.coef.size() != out.genes.size() + 1) return fail("formula JSON: needs one coefficient per gene plus one");
      out.trainError = f.value("train_error", 0.0);
      out.validationError = f.value("validation_error", 0.0);
      return out;
    };
    for (const json& f : j.at("formulas")) {
      HANDEYE_TRY(p, parse(f));
      m.formulas.push_back(std::move(*p));
    }
    if (int(m.formulas.size()) != m.axes) return fail("formula JSON: needs one formula per axis");
    if (j.contains("fronts"))
      for (const json& front : j.at("fronts")) {
        std::vector<GpFormula> a;
        for (const json& f : front) {
          HANDEYE_TRY(p, parse(f));
          a.push_back(std::move(*p));
        }
        m.fronts.push_back(std::move(a));
      }
    return m;
  } catch (const std::exception& e) {
    return fail(std::string("formula JSON: ") + e.what());
  }
}

Result<GpModel> trainGp(const Dataset& data, const std::vector<int>& train, const GpParams& p,
                        const GpProgress& progress) {
  if (train.size() < 10)
    return fail("training needs at least 10 rows, the dataset has " + std::to_string(train.size()));
  if (p.population < 4 || p.generations < 1 || p.maxGenes < 1 || p.maxDepth < 1)
    return fail("bad GP settings: population >= 4, generations, genes and depth >= 1");
  std::mt19937_64 rng(p.seed);
  std::vector<int> idx = train;
  std::shuffle(idx.begin(), idx.end(), rng);
  const std::size_t nHold = std::size_t(std::lround(p.validationFraction * double(idx.size())));
  const std::vector<int> hold(idx.begin(), idx.begin() + long(nHold)), fit(idx.begin() + long(nHold), idx.end());
  std::vector<Col> cols(kFeatures, Col(fit.size()));
  for (std::size_t r = 0; r < fit.size(); ++r)
    for (int k = 0; k < kFeatures; ++k) cols[k][r] = data.rows[fit[r]].v[k];
  GpModel model;
  model.axes = data.axes();
  for (int axis = 0; axis < model.axes; ++axis) {
    Col y(fit.size());
    for (std::size_t r = 0; r < fit.size(); ++r) y[r] = data.rows[fit[r]].p[axis];
    Engine engine(cols, y, p, rng());
    HANDEYE_TRY(done, engine.run([&](int gen, double err) { return !progress || progress(axis, gen, err); }));
    std::vector<GpFormula> front;
    for (const auto& ind : engine.front()) {
      GpFormula f;
      f.genes = ind.genes;
      f.coef = ind.coef;
      f.trainError = ind.error;
      double e = 0;
      for (int r : hold) e += std::abs(f.evaluate(data.rows[r].v) - data.rows[r].p[axis]);
      f.validationError = hold.empty() ? f.trainError : e / double(hold.size());
      front.push_back(std::move(f));
    }
    if (front.empty()) return fail("symbolic regression found no finite formula");
    const auto best = std::min_element(front.begin(), front.end(), [](const GpFormula& a, const GpFormula& b) {
      return a.validationError < b.validationError;
    });
    model.formulas.push_back(*best);
    model.fronts.push_back(std::move(front));
  }
  return model;
}

}  // namespace handeye::localize
