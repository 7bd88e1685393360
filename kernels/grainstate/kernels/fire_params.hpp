#pragma once
// The parameters of FIRE relaxation, shared by the scene (the [fire] section) and the engine, and the move a
// FIRE step makes (fire.hpp decides it, the kernels apply it).

namespace gs {

// FIRE 2.0 (Bitzek et al., PRL 97 170201, 2006; Guenole et al., Comput. Mater. Sci. 175 109584, 2020):
// semi-implicit Euler steps whose velocities are mixed towards the force, the step grown while the power
// F.v stays positive and, when it turns non-positive, half a step taken back and the velocities zeroed.
// The degrees of freedom: the bead positions, the spins of a frictional engine (as r omega, with force T / r)
// and, per stress-controlled axis, the cell coordinate Q_a = ell ln L_a (FireCell), whose force is
// V (sigma_aa,contacts - target_a) / ell. Frictionless, the minimised function is the enthalpy
// U + sum_a target_a V ln L_a (docs/relaxation.md derives the scaling); with friction the tangential forces
// have no potential, and FIRE is a search for force and torque balance.
struct FireParams {
  double dt_max = 4.0;        // largest step, in units of the stable step dt0 (Engine::set_time_step)
  double dt_min = 0.02;       // smallest step, in units of dt0
  double dt_start = 1.0;      // the step FIRE starts with, in units of dt0
  double f_inc = 1.1;         // step growth after n_delay steps uphill-free
  double f_dec = 0.5;         // step shrink at a reset
  double alpha_start = 0.25;  // mixing at a reset
  double f_alpha = 0.9;       // mixing decay while the power stays positive
  int n_delay = 20;           // steps with F.v > 0 before the step grows (and, from the start, before it shrinks)
};

// The cell coordinates' scale and inertia under FIRE (the run uses N a and fire.cell_mass m_mean / N).
struct FireCell {
  double length = 1.0;  // m
  double mass = 1.0;    // kg
};

// One FIRE step as every degree of freedom applies it:
//   x <- x - back v;  v <- keep v + dt F / m;  v <- mix_v v + mix_f F;  x <- x + dt v.
struct FireMove {
  bool reset = false;
  double back = 0;   // 0.5 dt at a reset, else 0
  double keep = 1;   // 0 at a reset, else 1; -1 in a back move (fire_back_move)
  double dt = 0;
  double mix_v = 1;  // 1 - alpha
  double mix_f = 0;  // alpha |v'| / |F| (0 when F = 0)
};

}  // namespace gs
