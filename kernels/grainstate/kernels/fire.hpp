#pragma once
// The FIRE 2.0 controller (engine.hpp, FireParams): host scalars only. Once per step it reads the sums of
// the last force evaluation over every degree of freedom (beads and cell coordinates) and decides the
// step: whether to reset (F.v <= 0: half a step back, velocities zeroed, mixing restarted and, after the
// first n_delay steps, the step shrunk),
// the step size, and the mixing v <- (1 - alpha) v' + alpha |v'| F / |F| of the Euler velocity
// v' = keep v + dt F / m.
#include <cmath>

#include "grainstate/kernels/engine.hpp"

namespace gs {

// Sums over the degrees of freedom at the current positions, before the step: the power F.v and what
// |v'|^2 = keep |v|^2 + 2 dt keep v.F/m + dt^2 |F/m|^2 needs for any step size dt and keep in {0, 1}
// (keep^2 = keep there; the back move's keep = -1 mixes nothing).
struct FireSums {
  double power = 0;         // sum F.v
  double force2 = 0;        // sum |F|^2
  double velocity2 = 0;     // sum |v|^2
  double velocity_force = 0;  // sum v.F / m
  double accel2 = 0;        // sum |F / m|^2
  FireSums& operator+=(const FireSums& o) {
    power += o.power, force2 += o.force2, velocity2 += o.velocity2;
    velocity_force += o.velocity_force, accel2 += o.accel2;
    return *this;
  }
};

// The mixing of a move whose keep and dt are set: |v'| from the sums, mix_v = 1 - alpha, mix_f = alpha |v'| / |F|.
inline void fire_mix(const FireState& s, const FireSums& sums, FireMove& m) {
  const double v2 = m.keep * (sums.velocity2 + 2.0 * m.dt * sums.velocity_force) + m.dt * m.dt * sums.accel2;
  m.mix_v = 1.0 - s.alpha;
  m.mix_f = sums.force2 > 0 && v2 > 0 ? s.alpha * std::sqrt(v2 / sums.force2) : 0.0;
}

// The state a FIRE relaxation starts from under `params` and the stable step dt0.
inline FireState fire_start(const FireParams& params, double dt0) {
  FireState s;
  s.active = true;
  s.base_dt = dt0;
  s.alpha = params.alpha_start;
  return s;
}

// `dt` within FIRE's bounds dt_min dt0 .. dt_max dt0.
inline double fire_bounded(const FireParams& p, const FireState& s, double dt) {
  const double lo = p.dt_min * s.base_dt, hi = p.dt_max * s.base_dt;
  return dt < lo ? lo : (dt > hi ? hi : dt);
}

// Decides the step from the sums (FIRE 2.0, Guenole et al. 2020, algorithm 2 with the initial delay) and
// advances the controller's state; `dt` is the step now in force (StepReport::dt), updated.
inline FireMove fire_decide(const FireParams& p, FireState& s, const FireSums& sums, double& dt) {
  FireMove m;
  if (sums.power > 0) {
    ++s.positive;
    if (s.positive > p.n_delay) {
      dt *= p.f_inc;
      s.alpha *= p.f_alpha;
    }
  } else {
    s.positive = 0;
    ++s.resets;
    if (s.steps >= p.n_delay) {  // no shrinking during the initial delay
      dt *= p.f_dec;
      s.alpha = p.alpha_start;
    }
    dt = fire_bounded(p, s, dt);
    m.reset = true;
    m.back = 0.5 * dt;
    m.keep = 0;
  }
  dt = fire_bounded(p, s, dt);
  ++s.steps;
  m.dt = dt;
  fire_mix(s, sums, m);
  return m;
}

// A reset's first half on an engine with tangential history: the back step x <- x - back v alone, the
// velocities reversed (keep = -1), so that the force evaluation after it, with `back` as its step, adds the
// back step's displacement to the history.
inline FireMove fire_back_move(double back) {
  FireMove m;
  m.reset = true;
  m.back = back;
  m.keep = -1;
  return m;
}

// A reset's second half: the step dt from rest (v = 0) with the sums of the evaluation after the back move.
inline FireMove fire_from_rest(const FireState& s, const FireSums& sums, double dt) {
  FireMove m;
  m.keep = 0;
  m.dt = dt;
  fire_mix(s, sums, m);
  return m;
}

}  // namespace gs
