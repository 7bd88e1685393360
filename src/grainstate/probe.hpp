#pragma once
// Dynamic probing of elastic moduli: the engine strains an equilibrium state by +-eps along each axis
// (a slow ramp at prescribed strain rate, so tangential springs see the affine motion), re-equilibrates
// the particles at fixed cell, and reads the stress: C_ba = (sigma_b(+eps) - sigma_b(-eps)) / (2 eps).
// An independent check of the stiffness-matrix moduli (analysis/elasticity.hpp).
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "grainstate/kernels/engine.hpp"
#include "grainstate/kernels/state.hpp"

namespace gs {

struct ProbeOptions {
  double strain = 1e-6;              // eps (compression > 0), small against h/a
  double force_tolerance = 1e-7;     // relaxed when max |F_i| <= tol a^2 P (and the kinetic energy is negligible)
  std::int64_t ramp_steps = 2000;    // steps over which the strain is applied
  std::int64_t max_steps = 3000000;  // per relaxation
  std::vector<int> axes = {0, 1, 2};  // strained axes (each costs two relaxations)
  std::string backend = "default";
};

struct ProbeResult {
  std::array<std::array<double, 3>, 3> c{};  // Pa: c[b][a] = d sigma_bb / d eps_a (Voigt C_ba, a, b < 3)
  bool converged = true;                     // every relaxation met the tolerance
  std::int64_t steps = 0;
  std::vector<std::int64_t> relaxation_steps;  // the base state's, then two per strained axis
  double seconds = 0;
};

// `material` as in the engine (friction > 0 runs the frictional engine from the state's contact history).
ProbeResult probe_moduli(const Snapshot& s, const MaterialParams& material, const ProbeOptions& opt);

}  // namespace gs
