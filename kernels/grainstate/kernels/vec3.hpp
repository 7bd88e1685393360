#pragma once
#include "grainstate/kernels/compat.hpp"

namespace gs {

// A small value type for 3-vectors inside kernels (registers, not memory layout: Views stay SoA/AoS
// as the memory space prefers).
struct Vec3 {
  double x = 0, y = 0, z = 0;
  KOKKOS_INLINE_FUNCTION double operator[](int a) const { return a == 0 ? x : (a == 1 ? y : z); }
};
KOKKOS_INLINE_FUNCTION Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
KOKKOS_INLINE_FUNCTION Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
KOKKOS_INLINE_FUNCTION Vec3 operator*(double s, Vec3 a) { return {s * a.x, s * a.y, s * a.z}; }
KOKKOS_INLINE_FUNCTION Vec3 hadamard(Vec3 a, Vec3 b) { return {a.x * b.x, a.y * b.y, a.z * b.z}; }
KOKKOS_INLINE_FUNCTION double dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
KOKKOS_INLINE_FUNCTION Vec3 cross(Vec3 a, Vec3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
KOKKOS_INLINE_FUNCTION double norm2(Vec3 a) { return dot(a, a); }

template <class View>
KOKKOS_INLINE_FUNCTION Vec3 load3(const View& v, int i) {
  return {v(i, 0), v(i, 1), v(i, 2)};
}
template <class View>
KOKKOS_INLINE_FUNCTION void store3(const View& v, int i, Vec3 a) {
  v(i, 0) = a.x;
  v(i, 1) = a.y;
  v(i, 2) = a.z;
}

}  // namespace gs
