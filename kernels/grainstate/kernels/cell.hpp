#pragma once
#include "grainstate/kernels/simd.hpp"

namespace gs {

// Periodic orthorhombic cell [0,L) per axis. Trivially copyable: kernels capture it by value.
struct Cell {
  Vec3 L;          // edge lengths
  Vec3 rate;       // logarithmic strain rates  Ldot / L  (affine velocity field  v = rate ⊙ x)

  KOKKOS_INLINE_FUNCTION double volume() const { return L.x * L.y * L.z; }
  KOKKOS_INLINE_FUNCTION double min_edge() const {
    double m = L.x < L.y ? L.x : L.y;
    return m < L.z ? m : L.z;
  }
  // Minimum image of a separation vector, for |d_a| < 1.5 L_a: positions are wrapped into the cell at every
  // list build and move less than the skin between builds, and every edge exceeds twice the interaction
  // range, so one shift by an edge suffices (no division, no floor).
  template <class T>
  KOKKOS_INLINE_FUNCTION static T nearest(T d, double L) {
    const double half = 0.5 * L;
    return select(d > half, d - L, select(d < -half, d + L, d));
  }
  template <class T>
  KOKKOS_INLINE_FUNCTION V3<T> minimum_image(V3<T> d) const {
    return {nearest(d.x, L.x), nearest(d.y, L.y), nearest(d.z, L.z)};
  }
  KOKKOS_INLINE_FUNCTION Vec3 wrap(Vec3 p) const {
    using kmath::floor;
    p.x -= L.x * floor(p.x / L.x);
    p.y -= L.y * floor(p.y / L.y);
    p.z -= L.z * floor(p.z / L.z);
    // floor can return p == L after rounding; fold it back.
    if (p.x >= L.x) p.x -= L.x;
    if (p.y >= L.y) p.y -= L.y;
    if (p.z >= L.z) p.z -= L.z;
    return p;
  }
};

}  // namespace gs
