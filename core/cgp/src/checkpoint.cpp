// JSON of run settings and of the genomes a checkpoint holds. Doubles are written by
// nlohmann-json with round-trip precision, so a resumed run continues bit-exactly.
#include "engineio.h"

#include <handeye/cgp/settings.h>

#include <cgpruntime.h>

#include <cmath>

namespace handeye::cgp {
namespace detail {

nlohmann::json paramsToObject(const EvolveParams& p) {
  nlohmann::json j{{"format", "handeye-cgp-params"}, {"version", 2}};
  for (const Setting& s : settings()) std::visit([&](auto member) { j[s.key] = p.*member; }, s.field);
  j["functions"] = p.functions;
  j["workingSize"] = {p.workingSize.width, p.workingSize.height};
  j["memoryLimit"] = p.memoryLimit;
  return j;
}

Result<EvolveParams> paramsFromObject(const nlohmann::json& j) {
  if (!j.is_object()) return fail("params JSON is not an object");
  EvolveParams p;
  // Settings of version 1 (engine 1) had none of engine 2's search settings: they ran the
  // paper's choices.
  if (j.value("version", 1) < 2) {
    p.threshold = "gene";
    p.mutation = "point";
    p.p0RedrawRate = 0.0;
    p.migration = "best-to-all";
    p.migrationMargin = 0.0;
  }
  std::string key;
  try {
    for (const Setting& s : settings()) {
      key = s.key;
      if (j.contains(s.key)) std::visit([&](auto member) { j.at(s.key).get_to(p.*member); }, s.field);
    }
    key = "functions";
    if (j.contains("functions")) j.at("functions").get_to(p.functions);
    key = "memoryLimit";
    if (j.contains("memoryLimit")) j.at("memoryLimit").get_to(p.memoryLimit);
    key = "workingSize";
    if (j.contains("workingSize")) {
      const auto& w = j.at("workingSize");
      if (!w.is_array() || w.size() != 2) return fail("params JSON: 'workingSize' must be [width, height]");
      p.workingSize = cv::Size(w.at(0).get<int>(), w.at(1).get<int>());
    }
  } catch (const nlohmann::json::exception& e) {
    return fail("params JSON: '" + key + "' has the wrong type (" + e.what() + ")");
  }
  // Runs stored before the selection setting existed kept their last new best.
  if (!j.contains("selection")) p.selection = "train";
  // ... and runs stored before the ensemble setting existed had one group.
  if (!j.contains("ensemble")) p.ensemble = 1;
  // ... and their groups all trained on the training images.
  if (!j.contains("groupData")) p.groupData = "shared";
  // ... and their final filters kept every component.
  if (!j.contains("objects")) p.objects = "off";
  // ... and their object filters set only the bounds that raised the training MCC.
  if (!j.contains("objectMargin")) p.objectMargin = 0.0;
  // ... and never grew what they kept.
  if (!j.contains("objectGrowth")) p.objectGrowth = 0;
  // ... and searched on every training image.
  if (!j.contains("subset")) p.subset = 0;
  return p;
}

nlohmann::json genomeToObject(const Genome& g) {
  nlohmann::json nodes = nlohmann::json::array();
  for (const Node& n : g.nodes)
    nodes.push_back({cgprt::functions()[n.function].name, n.con0, n.con1, n.p0, n.p1, n.p2,
                     n.gaborFreq, n.gaborOrient});
  return {{"threshold", g.threshold}, {"inverted", g.inverted}, {"nodes", nodes}};
}

Result<Genome> genomeFromObject(const nlohmann::json& j, const std::string& what) {
  Genome g;
  try {
    g.threshold = j.at("threshold").get<double>();
    g.inverted = j.at("inverted").get<bool>();
    const auto& nodes = j.at("nodes");
    if (!nodes.is_array() || nodes.empty()) return fail(what + " has no nodes");
    for (size_t i = 0; i < nodes.size(); ++i) {
      const auto& a = nodes[i];
      if (!a.is_array() || a.size() != 8) return fail(what + ": node " + std::to_string(i) + " is malformed");
      Node n;
      const std::string name = a[0].get<std::string>();
      n.function = cgprt::findFunction(name);
      if (n.function < 0)
        return fail(what + ": node " + std::to_string(i) + " has unknown function '" + name + "'");
      n.con0 = a[1].get<int>();
      n.con1 = a[2].get<int>();
      n.p0 = a[3].get<double>();
      n.p1 = a[4].get<int>();
      n.p2 = a[5].get<int>();
      n.gaborFreq = a[6].get<int>();
      n.gaborOrient = a[7].get<int>();
      const int maxCon = static_cast<int>(nodes.size()) + kInputCount;
      if (n.con0 < 1 || n.con0 > maxCon || n.con1 < 1 || n.con1 > maxCon)
        return fail(what + ": node " + std::to_string(i) + " has a connection outside [1, " +
                    std::to_string(maxCon) + "]");
      if (n.p1 < kIntParamMin || n.p1 > kIntParamMax || n.p2 < kIntParamMin || n.p2 > kIntParamMax ||
          n.gaborFreq < kGaborFreqMin || n.gaborFreq > kGaborFreqMax ||
          n.gaborOrient < kGaborOrientMin || n.gaborOrient > kGaborOrientMax || !std::isfinite(n.p0))
        return fail(what + ": node " + std::to_string(i) + " has a parameter outside Table II's range");
      g.nodes.push_back(n);
    }
  } catch (const nlohmann::json::exception& e) {
    return fail(what + " is malformed (" + std::string(e.what()) + ")");
  }
  if (!std::isfinite(g.threshold)) return fail(what + " has a non-finite threshold");
  return g;
}

}  // namespace detail

std::string toJson(const EvolveParams& p) { return detail::paramsToObject(p).dump(); }

Result<EvolveParams> paramsFromJson(const std::string& json) {
  nlohmann::json j = nlohmann::json::parse(json, nullptr, false);
  if (j.is_discarded()) return fail("params JSON does not parse");
  return detail::paramsFromObject(j);
}

}  // namespace handeye::cgp
