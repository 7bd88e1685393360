#pragma once
// The cell's dynamics under a CellControl (engine.hpp): host scalars only, one call per time step, before
// the particles drift in the new cell.
#include <array>

#include "grainstate/kernels/engine.hpp"
#include "grainstate/kernels/fire.hpp"

namespace gs {

// Edges (m) and logarithmic strain rates Ldot / L (1/s) of the orthorhombic cell.
struct CellMotion {
  std::array<double, 3> length{}, rate{};
};

// The cell after one step dt. Per axis, with L, V and the rate of `now`:
//  - Stress: M dLdot/dt = A (sigma_aa - target) - eta Ldot, A = V / L, eta = 2 damping sqrt(k M) with
//    k = V affine_modulus / L^2; semi-implicit in the damping (stable for any eta); the new rate is capped at
//    +-max_strain_rate. (stress: the total stress, Voigt order, compression > 0.)
//  - StrainRate: rate = -value (compression > 0).
// Then L_new = L (1 + rate dt).
CellMotion advance_cell(const CellControl& control, const CellMotion& now, const std::array<double, 6>& stress,
                        double affine_modulus, double dt);

// FIRE (fire.hpp) on the cell: per stress-controlled axis the coordinate Q_a = ell ln L_a (ell =
// cell.length), its velocity u_a = ell rate_a and force G_a = (virial_aa - target_a V) / ell, with
// virial the contact stress times V (compression > 0) and mass cell.mass. Strain-rate axes are not
// degrees of freedom: they follow their rate as in advance_cell.
FireSums fire_cell_sums(const CellControl& control, const CellMotion& now, const std::array<double, 6>& virial,
                        const FireCell& cell);
// The cell after `move`: u <- keep u + dt G / M, mixed, capped at max_strain_rate ell;
// ln L <- ln L - back rate + dt u / ell.
CellMotion fire_cell_move(const CellControl& control, const CellMotion& now, const std::array<double, 6>& virial,
                          const FireCell& cell, const FireMove& move);
// The cell after a back move (fire_back_move): each stress-controlled axis steps back, ln L <- ln L - back
// rate, its rate reversed (the rate whose affine displacement over `back` is that step); the other axes stay,
// at rate 0.
CellMotion fire_cell_back(const CellControl& control, const CellMotion& now, double back);

}  // namespace gs
