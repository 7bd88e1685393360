#pragma once
// Local bond-orientational order (Steinhardt q6) and crystalline particles by the criterion of ten Wolde,
// Ruiz-Montero and Frenkel as used for hard spheres (Auer and Frenkel): bonds join centres closer than
// `cutoff` mean diameters; q6m(i) = <Y6m(r_ij)>_j; bond i-j is solid-like when the normalised product
// Re sum_m q6m(i) q6m(j)* / (|q6(i)| |q6(j)|) exceeds `bond_threshold`; a particle is crystalline with at
// least `min_solid_bonds` solid-like bonds. The usual hard-sphere cutoff 1.4 sigma is lowered to 1.3 a by
// default: at Phi ~ 0.64 the second FCC shell lies at sqrt(2) a = 1.414 a.
#include <vector>

#include "grainstate/kernels/state.hpp"

namespace gs::analysis {

struct OrderOptions {
  double cutoff = 1.3;          // mean diameters
  double bond_threshold = 0.7;
  int min_solid_bonds = 8;
};

struct BondOrder {
  std::vector<double> q6;             // per particle, sqrt(4 pi / 13 sum_m |q6m|^2) (0 without neighbours)
  std::vector<int> solid_bonds;       // per particle
  std::vector<char> crystalline;      // per particle
  int crystalline_count = 0;
  double crystalline_fraction = 0;
  double mean_q6 = 0;
  double global_q6 = 0;               // Q6 of all bonds together (FCC 0.5745, ~0 for isotropic disorder)
  double mean_neighbors = 0;
};

BondOrder bond_order(const State& s, const OrderOptions& opt = {});

}  // namespace gs::analysis
