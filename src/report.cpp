#include "grainstate/report.hpp"

namespace gs {
namespace {

template <std::size_t N>
nlohmann::json matrix_json(const std::array<std::array<double, N>, N>& t) {
  nlohmann::json j = nlohmann::json::array();
  for (const auto& row : t) j.push_back(row);
  return j;
}

}  // namespace

nlohmann::json fabric_json(const analysis::Fabric& f) {
  return {{"contacts", f.contacts},
          {"chi", f.chi},
          {"chi_force", f.chi_force},
          {"tensor", matrix_json(f.tensor)},
          {"force_weighted", matrix_json(f.force_weighted)}};
}

nlohmann::json histogram_json(const analysis::ForceHistogram& h) {
  return {{"bin_width", h.bin_width}, {"counts", h.counts}, {"above", h.above}, {"mean_force", h.mean_force},
          {"variable", "normal force / mean normal force, backbone contacts; bin k covers [k w, (k+1) w)"}};
}

nlohmann::json order_json(const analysis::BondOrder& o, const analysis::OrderOptions& opt) {
  return {{"crystalline_fraction", o.crystalline_fraction},
          {"crystalline", o.crystalline_count},
          {"mean_q6", o.mean_q6},
          {"global_q6", o.global_q6},
          {"mean_neighbors", o.mean_neighbors},
          {"criterion",
           {{"cutoff_diameters", opt.cutoff},
            {"bond_threshold", opt.bond_threshold},
            {"min_solid_bonds", opt.min_solid_bonds}}}};
}

nlohmann::json moduli_json(const analysis::ElasticModuli& m, const analysis::StiffnessOptions& opt) {
  return {{"bulk_modulus", m.bulk_modulus},
          {"shear_modulus", m.shear_modulus},
          {"c11", m.c11},
          {"c33", m.c33},
          {"v_p", m.v_p},
          {"v_s", m.v_s},
          {"bulk_voigt", m.bulk_voigt},
          {"bulk_reuss", m.bulk_reuss},
          {"shear_voigt", m.shear_voigt},
          {"density", m.density},
          {"stiffness", matrix_json(m.stiffness)},
          {"affine", matrix_json(m.affine)},
          {"particles", m.particles},
          {"backbone_particles", m.backbone_particles},
          {"contacts", m.contacts},
          {"unknowns", m.unknowns},
          {"mechanisms", m.mechanisms},
          {"negative_pivots", m.negative_pivots},
          {"rigid", m.mechanisms == 0 && m.negative_pivots == 0},
          {"sliding_without_tangential_stiffness", m.sliding_free},
          {"seconds", m.seconds},
          {"solver", m.solver},
          {"options",
           {{"young_modulus", opt.material.young_modulus},
            {"poisson_ratio", opt.material.poisson_ratio},
            {"tangential", opt.tangential},
            {"prestress", opt.prestress},
            {"sliding", opt.sliding == analysis::StiffnessOptions::Sliding::Stick ? "stick" : "free"},
            {"backbone_min_contacts", opt.min_contacts}}},
          {"units", "Pa (moduli, Voigt notation with engineering shear strains), kg/m^3, m/s"}};
}

}  // namespace gs
