#pragma once
// Elastic moduli of an equilibrium contact network from its stiffness matrix (host, Eigen).
//
// Unknowns: the displacement u_i of every backbone particle and, when contacts have tangential stiffness,
// its rotation theta_i (scaled to a length, phi_i = a theta_i, so both blocks have the same units); the
// macroscopic strain e (Voigt: e11 e22 e33 g23 g13 g12, engineering shears) is imposed. Contact c between
// i and j (n from i to j, branch r, radii Ri, Rj) has relative centre displacement du = u_j - u_i + E r and
// contact-point displacement delta = du - (Ri theta_i + Rj theta_j) x n (the engine's kinematics); its
// energy is
//     W_c = 1/2 K_N (n.du)^2 + 1/2 K_T |P delta|^2 [ - 1/2 (F_N / |r|) |P du|^2 ]   P = 1 - n n,
// the bracket being the geometric (prestress) term of the normal force, included on request (relative
// order 1/kappa; the tangential forces' geometric terms are neglected). Minimising W over the particle
// unknowns at fixed e (one sparse LDL^T factorisation, six right-hand sides) gives W = V/2 e.C.e.
// Rattlers (backbone rule) are removed; the remaining zero modes (the three rigid translations of the
// periodic sample, and any local mechanism) are handled by a regularisation 1e-10 x mean diagonal: they do
// not couple to the strain (translations exactly), so the moduli do not depend on it. The factorisation is
// CHOLMOD's supernodal Cholesky when built with it; if that fails (an unstable, indefinite matrix) or CHOLMOD
// is absent, Eigen's simplicial LDL^T, whose pivots count negative modes and mechanisms.
#include <array>
#include <string>

#include "grainstate/analysis/measurements.hpp"
#include "grainstate/kernels/contact_formulas.hpp"
#include "grainstate/kernels/state.hpp"

namespace gs::analysis {

struct StiffnessOptions {
  MaterialParams material;       // E and nu: K_N = 2 E* sqrt(R* h), K_T = 8 G* sqrt(R* h) (contact_formulas.hpp)
  bool tangential = true;       // K_T in the contacts, rotations as unknowns; false: central forces only
  bool prestress = false;       // geometric terms of the normal forces
  enum class Sliding { Stick, Free };
  Sliding sliding = Sliding::Stick;  // contacts at the Coulomb limit: elastic like the others (small
                                     // increments, unloading), or no tangential stiffness
  int min_contacts = 4;         // backbone rule: 4 frictionless, 2 frictional
  enum class Solver { Auto, SimplicialLDLT };
  Solver solver = Solver::Auto;  // Auto: CHOLMOD when built with it; SimplicialLDLT always counts pivots
};

using Voigt6 = std::array<std::array<double, 6>, 6>;

struct ElasticModuli {
  Voigt6 stiffness{};   // Pa, C in Voigt notation (relaxed)
  Voigt6 affine{};      // Pa, without relaxation (Voigt bound of the network)
  double bulk_modulus = 0, shear_modulus = 0;  // B = sum_{ab<=3} C_ab / 9; G = isotropic (Voigt) average of C
  double c11 = 0, c33 = 0;                     // oedometric moduli C_1111, C_3333
  double bulk_voigt = 0, shear_voigt = 0;      // B and G of the affine tensor
  double bulk_reuss = 0;                       // (a P / 2) <F> / <F h> (physics.md; frictionless states)
  double density = 0;                          // kg/m^3, mass of the packing / V
  double v_p = 0, v_s = 0;                     // m/s: sqrt((B + 4G/3)/rho_p), sqrt(G/rho_p)
  int particles = 0, backbone_particles = 0, contacts = 0, sliding_free = 0;
  int unknowns = 0;
  // Pivots of the factorisation below 1e-8 x the mean diagonal beyond the 3 rigid translations: floppy modes of
  // the backbone (> 0: a state that is not rigid, e.g. not in equilibrium or hypostatic; its "moduli" are those
  // of the regularisation, not elastic moduli).
  int mechanisms = 0;
  int negative_pivots = 0;  // > 0: the network is unstable under its prestress
  std::string solver;     // cholmod-supernodal-llt | eigen-simplicial-ldlt (fallback, and when
                          // CHOLMOD is absent or the matrix is not positive definite)
  double seconds = 0;     // assembly + factorisation + solve
};

// Isotropic averages of a Voigt stiffness (engineering shears).
double bulk_of(const Voigt6& c);
double shear_of(const Voigt6& c);

ElasticModuli elastic_moduli(const Snapshot& s, const StiffnessOptions& opt);
// The same, given the snapshot's measurements (backbone and pressure) with opt.min_contacts already made.
ElasticModuli elastic_moduli(const Snapshot& s, const StiffnessOptions& opt, const Measurements& meas);

}  // namespace gs::analysis
