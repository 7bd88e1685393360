#pragma once
// One reduction pass that sums some scalars and takes the maximum of others, so a kernel that
// already touches every pair (or particle) returns all the controller needs in a single launch.
#include <cfloat>

#include "grainstate/kernels/compat.hpp"

namespace gs {

template <int NS, int NM>
struct SumMax {
  double sum[NS];
  double max[NM];
};

template <int NS, int NM, class Space = Kokkos::HostSpace>
struct SumMaxReducer {
  using reducer = SumMaxReducer;
  using value_type = SumMax<NS, NM>;
  using result_view_type = Kokkos::View<value_type, Space, Kokkos::MemoryUnmanaged>;

 private:
  result_view_type value_;

 public:
  KOKKOS_INLINE_FUNCTION explicit SumMaxReducer(value_type& v) : value_(&v) {}
  KOKKOS_INLINE_FUNCTION void join(value_type& d, const value_type& s) const {
    for (int k = 0; k < NS; ++k) d.sum[k] += s.sum[k];
    for (int k = 0; k < NM; ++k) d.max[k] = d.max[k] < s.max[k] ? s.max[k] : d.max[k];
  }
#if GS_NEEDS_VOLATILE_JOIN
  KOKKOS_INLINE_FUNCTION void join(volatile value_type& d, const volatile value_type& s) const {
    for (int k = 0; k < NS; ++k) d.sum[k] += s.sum[k];
    for (int k = 0; k < NM; ++k) d.max[k] = d.max[k] < s.max[k] ? s.max[k] : d.max[k];
  }
#endif
  KOKKOS_INLINE_FUNCTION void init(value_type& v) const {
    for (int k = 0; k < NS; ++k) v.sum[k] = 0.0;
    for (int k = 0; k < NM; ++k) v.max[k] = -DBL_MAX;
  }
  KOKKOS_INLINE_FUNCTION value_type& reference() const { return *value_.data(); }
  KOKKOS_INLINE_FUNCTION result_view_type view() const { return value_; }
  KOKKOS_INLINE_FUNCTION bool references_scalar() const { return true; }
};

}  // namespace gs
