#pragma once
// Lanes for the host pair loop: four list slots evaluated at once in SIMD registers (GCC/Clang vector
// extensions on x86-64 with AVX, which GRAINSTATE_NATIVE enables on such machines). Device passes, other
// compilers and builds without AVX evaluate one slot at a time (GS_HAVE_LANES is 0); only the pair loop's
// translation unit instantiates anything on lanes. The contact law is written once, on `double` or on a
// Pack, with the operations below and those in vec3.hpp.
#include "grainstate/kernels/vec3.hpp"

#if (defined(__GNUC__) || defined(__clang__)) && !defined(__CUDA_ARCH__) && !defined(__HIP_DEVICE_COMPILE__) && \
    !defined(__NVCC__) && defined(__x86_64__) && defined(__AVX__)
#define GS_HAVE_LANES 1
#include <immintrin.h>
#else
#define GS_HAVE_LANES 0
#endif

#if GS_HAVE_LANES
namespace gs {

constexpr int kLanes = 4;
typedef double Pack __attribute__((vector_size(8 * kLanes)));
using PackMask = decltype(Pack{} < Pack{});  // lanes of all ones (true) or zeros

inline Pack splat(double v) { return Pack{v, v, v, v}; }
inline Pack select(PackMask c, Pack a, Pack b) { return c ? a : b; }
inline Pack select(PackMask c, double a, Pack b) { return c ? splat(a) : b; }
inline Pack select(PackMask c, Pack a, double b) { return c ? a : splat(b); }
inline Pack select(PackMask c, double a, double b) { return c ? splat(a) : splat(b); }
inline Pack lane_sqrt(Pack a) { return (Pack)_mm256_sqrt_pd((__m256d)a); }
inline Pack lane_max(Pack a, Pack b) { return a > b ? a : b; }
inline double lane_sum(Pack a) { return (a[0] + a[1]) + (a[2] + a[3]); }

}  // namespace gs
#endif
