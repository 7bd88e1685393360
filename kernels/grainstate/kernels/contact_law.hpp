#pragma once
// Contact laws composed of parts (MercuryDPM style): a normal elastic part, a normal dissipative part
// and a friction part. Each part is a small trivially copyable struct; the pair loop only sees the
// composed law. A part that does nothing (NoFriction) removes its work at compile time.
#include "grainstate/kernels/compat.hpp"

namespace gs {

// Geometry and kinematics of one touching pair, computed once by the pair loop.
struct PairGeometry {
  double overlap;        // h > 0
  double sqrt_rh;        // sqrt(R* h)
  double reduced_mass;   // m* = mi mj / (mi + mj)
  double overlap_rate;   // dh/dt (> 0 while approaching)
};

// Hertz: F_N = (4/3) E* sqrt(R*) h^(3/2) = (4/3) E* sqrt(R* h) h;  K_N = dF_N/dh = 2 E* sqrt(R* h).
struct HertzNormal {
  double e_star;  // E* = (sum (1 - nu^2)/E)^-1
  KOKKOS_INLINE_FUNCTION double force(const PairGeometry& g) const {
    return (4.0 / 3.0) * e_star * g.sqrt_rh * g.overlap;
  }
  KOKKOS_INLINE_FUNCTION double stiffness(const PairGeometry& g) const {
    return 2.0 * e_star * g.sqrt_rh;
  }
  // Stored elastic energy  (8/15) E* sqrt(R*) h^(5/2) = (2/5) F_N h.
  KOKKOS_INLINE_FUNCTION double energy(const PairGeometry& g) const {
    return 0.4 * force(g) * g.overlap;
  }
};

// Viscous normal damping at a fraction zeta of the critical value: alpha_N = zeta 2 sqrt(m* K_N).
struct ViscousDamping {
  double zeta;
  KOKKOS_INLINE_FUNCTION double force(const PairGeometry& g, double kn) const {
    return zeta * 2.0 * kmath::sqrt(g.reduced_mass * kn) * g.overlap_rate;
  }
};

struct NoFriction {
  static constexpr bool enabled = false;
};

template <class Normal, class Damping, class Friction>
struct ContactLaw {
  Normal normal;
  Damping damping;
  Friction friction;
  static constexpr bool has_friction = Friction::enabled;

  // Normal force magnitude: elastic + viscous, never attractive.
  struct NormalResult {
    double force, elastic, stiffness;
  };
  KOKKOS_INLINE_FUNCTION NormalResult normal_force(const PairGeometry& g) const {
    const double fe = normal.force(g);
    const double kn = normal.stiffness(g);
    double fn = fe + damping.force(g, kn);
    fn = fn > 0.0 ? fn : 0.0;
    return {fn, fe, kn};
  }
};

using FrictionlessHertz = ContactLaw<HertzNormal, ViscousDamping, NoFriction>;

}  // namespace gs
