#pragma once
// Lanes for the host pair loop: kLanes list slots evaluated at once in SIMD registers (GCC/Clang vector
// extensions on x86-64: eight with AVX-512, four with AVX). The lane count is a build-time choice per CPU
// (GS_LANES, build_features.hpp; CMake option GRAINSTATE_LANES). Device passes, other compilers and builds
// without AVX evaluate one slot at a time (GS_HAVE_LANES is 0); only the pair loop's translation unit
// instantiates anything on lanes. The contact law is written once, on `double` or on a Pack, with the
// operations below and those in vec3.hpp. The lane count changes no bits of a slot's result (every lane does
// the scalar arithmetic; -ffp-contract=off), only the order in which the pair loop adds its per-step sums.
#include <utility>

#include "grainstate/kernels/build_features.hpp"
#include "grainstate/kernels/vec3.hpp"

#if GS_SIMD_LANES > 1
#define GS_HAVE_LANES 1
#include <immintrin.h>
#else
#define GS_HAVE_LANES 0
#endif

#if GS_HAVE_LANES
namespace gs {

constexpr int kLanes = GS_SIMD_LANES;
typedef double Pack __attribute__((vector_size(8 * kLanes)));
using PackMask = decltype(Pack{} < Pack{});  // lanes of all ones (true) or zeros

inline Pack splat(double v) { return Pack{} + v; }
inline Pack select(PackMask c, Pack a, Pack b) { return c ? a : b; }
inline Pack select(PackMask c, double a, Pack b) { return c ? splat(a) : b; }
inline Pack select(PackMask c, Pack a, double b) { return c ? a : splat(b); }
inline Pack select(PackMask c, double a, double b) { return c ? splat(a) : splat(b); }
#if GS_SIMD_LANES == 8
// (GCC 12 warns, wrongly, that the intrinsic's _mm512_undefined_pd() pass-through is uninitialised)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
inline Pack lane_sqrt(Pack a) { return (Pack)_mm512_sqrt_pd((__m512d)a); }
#pragma GCC diagnostic pop
#else
inline Pack lane_sqrt(Pack a) { return (Pack)_mm256_sqrt_pd((__m256d)a); }
#endif
inline Pack lane_max(Pack a, Pack b) { return a > b ? a : b; }
// Pairwise: ((a0 + a1) + (a2 + a3)) [+ ((a4 + a5) + (a6 + a7))].
__attribute__((always_inline)) inline double lane_sum(Pack a) {
  double s[kLanes];
  for (int l = 0; l < kLanes; ++l) s[l] = a[l];
  for (int w = 1; w < kLanes; w *= 2)
    for (int l = 0; l + w < kLanes; l += 2 * w) s[l] += s[l + w];
  return s[0];
}

using LaneIndex = std::make_index_sequence<kLanes>;

}  // namespace gs
#endif
