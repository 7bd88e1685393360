#pragma once
// Contact laws composed of parts (MercuryDPM style): a normal elastic part, a normal dissipative part
// and a friction part. Each part is a small trivially copyable struct; the pair loop only sees the
// composed law. A part that does nothing (NoFriction) removes its work at compile time.
#include "grainstate/kernels/vec3.hpp"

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

// Simplified Cattaneo-Mindlin-Deresiewicz: K_T = 8 G* sqrt(R* h), incremental elastic update from the
// tangential displacement increment, Coulomb cap mu F_N, and the Elata-Berryman rescaling of the stored
// force by K_T(h) / K_T(h_prev) when the overlap decreases (no energy created in closed cycles).
struct MindlinTangential {
  static constexpr bool enabled = true;
  double g_star;  // G* = (sum (2 - nu)/G)^-1
  double mu;
  bool elata_berryman = true;  // off only to show, in a test, the energy a closed cycle creates without it

  KOKKOS_INLINE_FUNCTION double stiffness(const PairGeometry& g) const { return 8.0 * g_star * g.sqrt_rh; }

  struct Result {
    Vec3 force;         // on j from i, in the tangent plane
    bool sliding;
    double dissipation; // J, frictional work of this step (sliding only)
    double energy;      // J, |F_T|^2 / (2 K_T) stored at the end of the step
    double stiffness_loss;  // J, stored energy lost as K_T follows the overlap at fixed (or, Elata-Berryman,
                            // rescaled) F_T: |F|^2/(2 K_T(h_prev)) - |F'|^2/(2 K_T(h)) >= 0 (the ledger's term)
  };
  // ft: stored force (previous step, old tangent plane); n: current normal (i -> j); du: tangential
  // displacement increment of j relative to i at the contact point; h_prev: overlap at the previous step
  // (0 for a new contact); fn: current normal force.
  KOKKOS_INLINE_FUNCTION Result update(Vec3 ft, Vec3 n, Vec3 du, const PairGeometry& g, double h_prev,
                                       double fn) const {
    const double kt = stiffness(g);
    const double inv_kt = kt > 0.0 ? 1.0 / kt : 0.0;  // the one division of the energies below
    double loss = 0.0;
    const double f2_old = norm2(ft);
    if (f2_old > 0.0) {
      // keep the stored force in the current tangent plane, preserving its magnitude
      ft = ft - dot(ft, n) * n;
      const double f2_new = norm2(ft);
      if (f2_new > 0.0) ft = kmath::sqrt(f2_old / f2_new) * ft;
      if (h_prev > 0.0) {
        const double root = kmath::sqrt(g.overlap / h_prev);     // K_T(h) / K_T(h_prev), K_T ~ sqrt(h)
        if (elata_berryman && g.overlap < h_prev) ft = root * ft;  // Elata-Berryman
        loss = 0.5 * (f2_old * root - norm2(ft)) * inv_kt;         // |F|^2/(2 K_prev) - |F'|^2/(2 K)
      }
    }
    const Vec3 trial = ft - kt * du;
    const double cap = mu * fn;
    const double t2 = norm2(trial);
    // one return with selects, not one per branch: the compiler keeps the result in registers
    Result res;
    res.sliding = t2 > cap * cap;
    const double t = res.sliding ? kmath::sqrt(t2) : 0.0;
    res.force = (res.sliding ? cap / t : 1.0) * trial;
    // work dissipated by the slip: (|trial| - cap) * cap / K_T (elastic energy not stored)
    res.dissipation = res.sliding ? (t - cap) * cap * inv_kt : 0.0;
    res.energy = 0.5 * (res.sliding ? cap * cap : t2) * inv_kt;
    res.stiffness_loss = loss;
    return res;
  }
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
  // Coulomb limit mu F_N of the current normal force (0 without friction).
  KOKKOS_INLINE_FUNCTION double friction_limit(const PairGeometry& g) const {
    if constexpr (has_friction) return friction.mu * normal_force(g).force;
    return 0.0;
  }
};

using FrictionlessHertz = ContactLaw<HertzNormal, ViscousDamping, NoFriction>;
using FrictionalHertzMindlin = ContactLaw<HertzNormal, ViscousDamping, MindlinTangential>;

}  // namespace gs
