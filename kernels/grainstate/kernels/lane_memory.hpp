#pragma once
// Moving the host pair loop's lanes between memory and Packs (simd.hpp): kLanes list slots at once.
//  - rows of the particle Views at the lanes' particle indices: x | radius and v | mass (Rows<4>), omega
//    (Rows<3>): gathers;
//  - the lanes' consecutive slot rows (SlotOutput: [F] or [F C]): contiguous stores;
//  - the lanes' consecutive entries of column-major per-slot data (the tangential history): one vector
//    load or store per column.
// With eight lanes and GS_ROW_TRANSPOSE (build_features.hpp; it needs AVX-512VL), rows move by transposition:
// one 256-bit load per row (x | radius and v | mass are rows of four; omega's rows of three are read with a
// masked load, so its last row is safe) and a few permutations, and eight slot rows leave as three (width 3)
// or six (width 6) full vector stores.
// Elsewhere a pack is built from one braced list of scalar loads, and stored lane by lane.
#include <utility>

#include "grainstate/kernels/rows.hpp"
#include "grainstate/kernels/simd.hpp"

#if GS_HAVE_LANES
namespace gs {

// A pack is loaded as one braced list over an index_sequence, {v(at[0], c), v(at[1], c), ...}: lane-by-lane
// stores would build it in memory and stall its reload, and a lambda per lane may be left out of line by GCC.
template <class View, std::size_t... L>
KOKKOS_FORCEINLINE_FUNCTION Pack gather(const View& v, const int (&at)[kLanes], int c, std::index_sequence<L...>) {
  return Pack{v(at[L], c)...};
}

#if GS_LANES_TRANSPOSED
typedef double Quad __attribute__((vector_size(32)));
// One row as four doubles: rows of three by a masked load (their fourth element is not read, and reads zero).
template <int W>
KOKKOS_FORCEINLINE_FUNCTION Quad load_row(const double* p) {
  static_assert(W == 3 || W == 4, "load_row: rows of three or four");
  if constexpr (W == 3) {
    return (Quad)_mm256_maskz_loadu_pd(0x7, p);
  } else {
    Quad a;
    __builtin_memcpy(&a, p, sizeof(Quad));
    return a;
  }
}
KOKKOS_FORCEINLINE_FUNCTION Pack join(Quad a, Quad b) { return __builtin_shufflevector(a, b, 0, 1, 2, 3, 4, 5, 6, 7); }

// Rows at[0..7] of a View of rows of three or four, transposed: the packs of the first three columns, and
// (w not null) of the fourth.
template <int W, class T>
KOKKOS_FORCEINLINE_FUNCTION V3<Pack> transpose_rows(const Rows<W, T>& v, const int (&at)[kLanes], Pack* w) {
  const Pack p0 = join(load_row<W>(v.data + W * at[0]), load_row<W>(v.data + W * at[1]));  // x0 y0 z0 w0 x1 ..
  const Pack p1 = join(load_row<W>(v.data + W * at[2]), load_row<W>(v.data + W * at[3]));
  const Pack p2 = join(load_row<W>(v.data + W * at[4]), load_row<W>(v.data + W * at[5]));
  const Pack p3 = join(load_row<W>(v.data + W * at[6]), load_row<W>(v.data + W * at[7]));
  const Pack xy0 = __builtin_shufflevector(p0, p1, 0, 4, 8, 12, 1, 5, 9, 13);  // x0..x3 y0..y3
  const Pack xy1 = __builtin_shufflevector(p2, p3, 0, 4, 8, 12, 1, 5, 9, 13);  // x4..x7 y4..y7
  const Pack zw0 = __builtin_shufflevector(p0, p1, 2, 6, 10, 14, 3, 7, 11, 15);
  const Pack zw1 = __builtin_shufflevector(p2, p3, 2, 6, 10, 14, 3, 7, 11, 15);
  if (w) *w = __builtin_shufflevector(zw0, zw1, 4, 5, 6, 7, 12, 13, 14, 15);
  return {__builtin_shufflevector(xy0, xy1, 0, 1, 2, 3, 8, 9, 10, 11),
          __builtin_shufflevector(xy0, xy1, 4, 5, 6, 7, 12, 13, 14, 15),
          __builtin_shufflevector(zw0, zw1, 0, 1, 2, 3, 8, 9, 10, 11)};
}
template <class T>
KOKKOS_FORCEINLINE_FUNCTION V3<Pack> gather3(const Rows<3, T>& v, const int (&at)[kLanes]) {
  return transpose_rows(v, at, nullptr);
}
template <class T>
KOKKOS_FORCEINLINE_FUNCTION void gather4(const Rows<4, T>& v, const int (&at)[kLanes], V3<Pack>& xyz, Pack& w) {
  xyz = transpose_rows(v, at, &w);
}

// Eight rows [a_l b_l c_l] from three columns: 24 consecutive doubles, two permutations per vector stored.
KOKKOS_FORCEINLINE_FUNCTION void store_rows3(double* p, Pack a, Pack b, Pack c) {
  const Pack o0 = __builtin_shufflevector(__builtin_shufflevector(a, b, 0, 8, 0, 1, 9, 0, 2, 10), c,  //
                                          0, 1, 8, 3, 4, 9, 6, 7);     // a0 b0 c0 a1 b1 c1 a2 b2
  const Pack o1 = __builtin_shufflevector(__builtin_shufflevector(a, b, 0, 3, 11, 0, 4, 12, 0, 5), c,  //
                                          10, 1, 2, 11, 4, 5, 12, 7);  // c2 a3 b3 c3 a4 b4 c4 a5
  const Pack o2 = __builtin_shufflevector(__builtin_shufflevector(a, b, 13, 0, 6, 14, 0, 7, 15, 0), c,  //
                                          0, 13, 2, 3, 14, 5, 6, 15);  // b5 c5 a6 b6 c6 a7 b7 c7
  __builtin_memcpy(p, &o0, sizeof(Pack));
  __builtin_memcpy(p + 8, &o1, sizeof(Pack));
  __builtin_memcpy(p + 16, &o2, sizeof(Pack));
}

// Slot rows k0 .. k0 + 7 of width 3 ([F]) or 6 ([F C]: as sixteen rows of three, F and C alternating).
KOKKOS_FORCEINLINE_FUNCTION void store_slot_rows(const Rows<3>& o, int k0, const V3<Pack>& f) {
  store_rows3(o.data + 3 * k0, f.x, f.y, f.z);
}
KOKKOS_FORCEINLINE_FUNCTION Pack interleave_low(Pack u, Pack w) {
  return __builtin_shufflevector(u, w, 0, 8, 1, 9, 2, 10, 3, 11);
}
KOKKOS_FORCEINLINE_FUNCTION Pack interleave_high(Pack u, Pack w) {
  return __builtin_shufflevector(u, w, 4, 12, 5, 13, 6, 14, 7, 15);
}
KOKKOS_FORCEINLINE_FUNCTION void store_slot_rows(const Rows<6>& o, int k0, const V3<Pack>& f, const V3<Pack>& c) {
  store_rows3(o.data + 6 * k0, interleave_low(f.x, c.x), interleave_low(f.y, c.y), interleave_low(f.z, c.z));
  store_rows3(o.data + 6 * k0 + 24, interleave_high(f.x, c.x), interleave_high(f.y, c.y),
              interleave_high(f.z, c.z));
}

#else  // lane by lane

template <class View>
KOKKOS_FORCEINLINE_FUNCTION V3<Pack> gather3(const View& v, const int (&at)[kLanes]) {
  return {gather(v, at, 0, LaneIndex{}), gather(v, at, 1, LaneIndex{}), gather(v, at, 2, LaneIndex{})};
}
template <class T>
KOKKOS_FORCEINLINE_FUNCTION void gather4(const Rows<4, T>& v, const int (&at)[kLanes], V3<Pack>& xyz, Pack& w) {
  xyz = gather3(v, at);
  w = gather(v, at, 3, LaneIndex{});
}
template <int W>
KOKKOS_FORCEINLINE_FUNCTION void store_row_lanes(const Rows<W>& o, int k0, int c0, const V3<Pack>& a) {
  for (int l = 0; l < kLanes; ++l) {
    o(k0 + l, c0) = a.x[l];
    o(k0 + l, c0 + 1) = a.y[l];
    o(k0 + l, c0 + 2) = a.z[l];
  }
}
KOKKOS_FORCEINLINE_FUNCTION void store_slot_rows(const Rows<3>& o, int k0, const V3<Pack>& f) {
  store_row_lanes(o, k0, 0, f);
}
KOKKOS_FORCEINLINE_FUNCTION void store_slot_rows(const Rows<6>& o, int k0, const V3<Pack>& f, const V3<Pack>& c) {
  store_row_lanes(o, k0, 0, f);
  store_row_lanes(o, k0, 3, c);
}
#endif

// Columns: one (unaligned) vector load or store per column.
KOKKOS_FORCEINLINE_FUNCTION Pack load_column(const double* p) {
  Pack a;
  __builtin_memcpy(&a, p, sizeof(Pack));
  return a;
}
KOKKOS_FORCEINLINE_FUNCTION void store_column(double* p, const Pack& a) { __builtin_memcpy(p, &a, sizeof(Pack)); }
template <int W>
KOKKOS_FORCEINLINE_FUNCTION V3<Pack> load_lanes3(const Columns<W>& v, int k0) {
  return {load_column(v.column(0) + k0), load_column(v.column(1) + k0), load_column(v.column(2) + k0)};
}
template <int W>
KOKKOS_FORCEINLINE_FUNCTION void store_lanes3(const Columns<W>& v, int k0, const V3<Pack>& a) {
  store_column(v.column(0) + k0, a.x);
  store_column(v.column(1) + k0, a.y);
  store_column(v.column(2) + k0, a.z);
}

}  // namespace gs
#endif
