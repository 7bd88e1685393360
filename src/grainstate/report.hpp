#pragma once
// JSON views of the analysis results, shared by `analyze`, `moduli`, the run summary and the triaxial log.
#include <nlohmann/json.hpp>

#include "grainstate/analysis/elasticity.hpp"
#include "grainstate/analysis/fabric.hpp"
#include "grainstate/analysis/order.hpp"

namespace gs {

nlohmann::json fabric_json(const analysis::Fabric& f);
nlohmann::json histogram_json(const analysis::ForceHistogram& h);
nlohmann::json order_json(const analysis::BondOrder& o, const analysis::OrderOptions& opt);
nlohmann::json moduli_json(const analysis::ElasticModuli& m, const analysis::StiffnessOptions& opt);

}  // namespace gs
