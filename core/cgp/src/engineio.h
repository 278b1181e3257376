#pragma once
// Private JSON helpers of the evolution engine (params, genomes inside checkpoints).

#include <handeye/cgp/evolution.h>

#include <nlohmann/json.hpp>

namespace handeye::cgp::detail {

/// EvolveParams as a JSON object.
nlohmann::json paramsToObject(const EvolveParams& p);
/// Reads params from a JSON object; keys missing keep their defaults.
Result<EvolveParams> paramsFromObject(const nlohmann::json& j);
/// A genome with exact doubles and function names: {"threshold","inverted","nodes":[[name,c0,
/// c1,p0,p1,p2,gf,go],...]}.
nlohmann::json genomeToObject(const Genome& g);
/// Parses and validates genomeToObject's form; `what` names it in messages.
Result<Genome> genomeFromObject(const nlohmann::json& j, const std::string& what);

}  // namespace handeye::cgp::detail
