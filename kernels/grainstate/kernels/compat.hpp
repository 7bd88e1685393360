#pragma once
// The few places where the Kokkos API differs between 3.4 and 4.x/5.x. Everything else in grainstate
// uses the API common to all of them.
#include <Kokkos_Core.hpp>

namespace gs::kmath {
#if KOKKOS_VERSION >= 30700
using Kokkos::cbrt;
using Kokkos::fabs;
using Kokkos::floor;
using Kokkos::isfinite;
using Kokkos::pow;
using Kokkos::sqrt;
#else
using Kokkos::Experimental::cbrt;
using Kokkos::Experimental::fabs;
using Kokkos::Experimental::floor;
using Kokkos::Experimental::isfinite;
using Kokkos::Experimental::pow;
using Kokkos::Experimental::sqrt;
#endif
}  // namespace gs::kmath

// Reducer joins: Kokkos < 4 calls the volatile overload, later versions the plain one (and 5.x drops
// volatile support). GS_VOLATILE_JOIN expands to the extra overload only where it is needed.
#if KOKKOS_VERSION < 40000
#define GS_NEEDS_VOLATILE_JOIN 1
#else
#define GS_NEEDS_VOLATILE_JOIN 0
#endif

