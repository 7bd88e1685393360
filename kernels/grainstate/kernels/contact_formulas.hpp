#pragma once
// The contact physics, written once: the material (one struct, the scene's and the engine's), the mixing
// rules of two identical materials, and the Hertz-Mindlin force, stiffness and energy. Stateless functions
// shared by the kernels (contact_law.hpp composes them), the stiffness-matrix analysis, the probe, the
// time-step estimate and the stress measurement. Kokkos-free; the formulas the pair loop calls are
// host+device under nvcc and are templates on T (double, or a Pack of SIMD lanes).
#include <cmath>

#if defined(__CUDACC__) || defined(__HIPCC__)
#define GS_FORMULA __host__ __device__ inline
#else
#define GS_FORMULA inline
#endif

namespace gs {

struct MaterialParams {
  double young_modulus = 70e9;  // Pa
  double poisson_ratio = 0.3;
  double damping_ratio = 0.98;  // fraction zeta of critical normal damping
  double friction = 0.0;        // Coulomb mu (0: frictionless engine)
};

namespace contact {

// Mixing of two identical materials: E* = (sum (1 - nu^2) / E)^-1, G* = (sum (2 - nu) / G)^-1.
GS_FORMULA double effective_young(const MaterialParams& m) {
  return m.young_modulus / (2.0 * (1.0 - m.poisson_ratio * m.poisson_ratio));
}
GS_FORMULA double shear_modulus(const MaterialParams& m) { return m.young_modulus / (2.0 * (1.0 + m.poisson_ratio)); }
GS_FORMULA double effective_shear(const MaterialParams& m) {
  return shear_modulus(m) / (2.0 * (2.0 - m.poisson_ratio));
}
// R* = Ri Rj / (Ri + Rj), and the reduced mass alike.
GS_FORMULA double reduced(double a, double b) { return a * b / (a + b); }

// Hertz, with s = sqrt(R* h): F_N = (4/3) E* s h, K_N = dF_N/dh = 2 E* s, stored energy (2/5) F_N h.
template <class T>
GS_FORMULA T hertz_force(double e_star, const T& s, const T& h) {
  return (4.0 / 3.0) * e_star * s * h;
}
template <class T>
GS_FORMULA T hertz_stiffness(double e_star, const T& s) {
  return 2.0 * e_star * s;
}
template <class T>
GS_FORMULA T hertz_energy(const T& force, const T& h) {
  return 0.4 * force * h;
}
// Mindlin's tangential stiffness K_T = 8 G* sqrt(R* h).
template <class T>
GS_FORMULA T mindlin_stiffness(double g_star, const T& s) {
  return 8.0 * g_star * s;
}

// The contact's share of the stress virial: F (x) d symmetrised, Voigt order xx yy zz yz xz xy, added to
// s[0] .. s[5] (F on j from i, d the branch from i to j; the contact stress is the sum over contacts over the
// volume). F and d are anything indexed by [] (V3 of doubles or of lanes, std::array); S is their scalar.
template <class S, class V>
GS_FORMULA void add_virial(S* s, const V& f, const V& d) {
  s[0] += f[0] * d[0];
  s[1] += f[1] * d[1];
  s[2] += f[2] * d[2];
  s[3] += 0.5 * (f[1] * d[2] + f[2] * d[1]);
  s[4] += 0.5 * (f[0] * d[2] + f[2] * d[0]);
  s[5] += 0.5 * (f[0] * d[1] + f[1] * d[0]);
}

// Host only: the overlap at which a Hertz contact carries `force`, h = (3 F / (4 E* sqrt(R*)))^(2/3).
inline double hertz_overlap(double e_star, double r_star, double force) {
  return std::pow(3.0 * force / (4.0 * e_star * std::sqrt(r_star)), 2.0 / 3.0);
}
// kappa = (E / ((1 - nu^2) P))^(2/3): the letter's stiffness number.
inline double stiffness_number(const MaterialParams& m, double pressure) {
  return std::pow(m.young_modulus / (1 - std::pow(m.poisson_ratio, 2)) / pressure, 2.0 / 3.0);
}

}  // namespace contact
}  // namespace gs
