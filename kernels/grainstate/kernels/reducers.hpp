#pragma once
// One reduction pass that sums some scalars and takes the maximum of others, so a kernel that
// already touches every pair (or particle) returns all the controller needs in a single launch.
#include <cfloat>
#include <stdexcept>
#include <type_traits>

#include "grainstate/kernels/compat.hpp"
#include "grainstate/kernels/host_team.hpp"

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

// A per-particle reduction functor f(i, value) run over chunks of `Chunk` consecutive indices per work item
// (host backends; Chunk = 1 on GPUs): each chunk reduces into a private value, which the compiler keeps in
// registers, and joins it into the backend's once. (The backend's value lives in memory, and the kernel's
// stores of doubles into Views could alias it: every update would be a load and a store.) Value: a SumMax,
// or a double reduced with Kokkos::Max.
KOKKOS_INLINE_FUNCTION void reset_private(double& v) { v = -DBL_MAX; }
KOKKOS_INLINE_FUNCTION void join_private(double& d, double s) { d = d < s ? s : d; }
template <int NS, int NM>
KOKKOS_INLINE_FUNCTION void reset_private(SumMax<NS, NM>& v) {
  for (int k = 0; k < NS; ++k) v.sum[k] = 0.0;
  for (int k = 0; k < NM; ++k) v.max[k] = -DBL_MAX;
}
template <int NS, int NM>
KOKKOS_INLINE_FUNCTION void join_private(SumMax<NS, NM>& d, const SumMax<NS, NM>& s) {
  for (int k = 0; k < NS; ++k) d.sum[k] += s.sum[k];
  for (int k = 0; k < NM; ++k) d.max[k] = d.max[k] < s.max[k] ? s.max[k] : d.max[k];
}

// The work items of `n` indices in chunks of `chunk` (the last one shorter).
inline int chunk_count(int n, int chunk) { return (n + chunk - 1) / chunk; }

template <class F, class Value, int Chunk>
struct Chunked {
  F f;
  int n;
  static int work_items(int n) { return chunk_count(n, Chunk); }
  KOKKOS_INLINE_FUNCTION void operator()(int chunk, Value& acc) const {
    Value local;
    reset_private(local);
    const int begin = chunk * Chunk;
    const int end = begin + Chunk < n ? begin + Chunk : n;
    for (int i = begin; i < end; ++i) f(i, local);
    join_private(acc, local);
  }
};

// The reduction of a chunked functor f(item, value) over `items` work items, in a result that does not
// depend on the thread count or on which thread ran which item. Host backends: each item's value into
// partial(item), then partial(0) + partial(1) + ... in item order on the host (identical on Serial and
// OpenMP at any thread count). The items are dealt out in one contiguous share per thread, the same at every
// launch (each thread finds their rows in its own cache and takes no lock to claim them; docs/performance.md):
// by the session's team while `session` is active (host_team.hpp), else by a statically scheduled
// parallel_for. Devices: parallel_reduce.
// partial is the caller's scratch, grown here when too short outside a session (reserve_items).
template <class Value>
struct PartialValues {
  Kokkos::View<Value*, Kokkos::HostSpace> partial;
};
template <int NS, int NM, class Space>
SumMaxReducer<NS, NM> device_reducer(SumMax<NS, NM>& v, Space) {
  return SumMaxReducer<NS, NM>(v);
}
template <class Space>
Kokkos::Max<double> device_reducer(double& v, Space) {
  return Kokkos::Max<double>(v);
}

// Grows the scratch to hold `items` values, without initialisation. Never inside a step session: freeing the
// old View fences, which Kokkos 4 and later refuse inside a launch (host_team.hpp).
template <class Value>
void reserve_items(PartialValues<Value>& scratch, int items) {
  if (scratch.partial.extent(0) < static_cast<std::size_t>(items))
    scratch.partial = Kokkos::View<Value*, Kokkos::HostSpace>(
        Kokkos::view_alloc(Kokkos::WithoutInitializing, "grainstate::partial_values"), items + items / 4 + 16);
}

template <class Space, class F, class Value>
void reduce_items(StepSession<Space>& session, const char* label, int items, const F& f, Value& result,
                  PartialValues<Value>& scratch) {
  using memory_space = typename Space::memory_space;
  if constexpr (std::is_same<memory_space, Kokkos::HostSpace>::value) {
    if (scratch.partial.extent(0) < static_cast<std::size_t>(items)) {
      if (session.active())
        throw std::logic_error("grainstate: a reduction's partial values must be sized before a step session");
      reserve_items(scratch, items);
    }
    const auto& partial = scratch.partial;
    const auto values = [&](int begin, int end) {
      for (int c = begin; c < end; ++c) {
        Value v;
        reset_private(v);
        f(c, v);
        partial(c) = v;
      }
    };
    if (session.active()) {
      session.run_shares(items, values);
    } else {
      const int threads = Space().concurrency();
      Kokkos::RangePolicy<Space, Kokkos::Schedule<Kokkos::Static>> policy(0, items);
      policy.set_chunk_size(items > 0 ? (items + threads - 1) / threads : 1);
      Kokkos::parallel_for(label, policy, [=](int c) { values(c, c + 1); });
      Kokkos::fence();
    }
    reset_private(result);
    for (int c = 0; c < items; ++c) join_private(result, partial(c));
  } else {
    Kokkos::parallel_reduce(label, Kokkos::RangePolicy<Space>(0, items), f, device_reducer(result, Space()));
  }
}

}  // namespace gs
