#pragma once
// Tangential contact history (frictional engines): its storage, one entry per Verlet-list slot; how a state
// file's contacts seed it; and how it follows the pairs when the list is rebuilt (and the particles resorted).
// Rows of a half list are sorted by partner, so a pair is found by a merge or a binary search.
#include <Kokkos_Core.hpp>
#include <algorithm>
#include <stdexcept>
#include <vector>

#include "grainstate/kernels/allocation.hpp"
#include "grainstate/kernels/rows.hpp"
#include "grainstate/kernels/state.hpp"

namespace gs {

// Column-major: only the pair loop reads and writes it, slot after slot, and moves each column's lanes in
// one vector access.
template <class MemSpace>
struct TangentialHistory {
  using Force = Kokkos::View<double* [3], Kokkos::LayoutLeft, MemSpace>;
  using Overlap = Kokkos::View<double*, MemSpace>;
  Force force;      // stored F_T (on j from i)
  Overlap overlap;  // h at the last step (0: not touching)
  // Zeroed by Exec.
  template <class Exec = typename MemSpace::execution_space>
  static TangentialHistory allocate(std::size_t slots) {
    return {Force(zeroed_on<Exec>("grainstate::history::force"), slots),
            Overlap(zeroed_on<Exec>("grainstate::history::overlap"), slots)};
  }
};

// What the pair loop takes: the same memory, strides known at compile time (rows.hpp).
struct HistoryColumns {
  Columns<3> force;
  Columns<1> overlap;
};
template <class MemSpace>
HistoryColumns columns_of(const TangentialHistory<MemSpace>& h) {
  return {columns_of<3>(h.force), columns_of<1>(h.overlap)};
}

// The CSR rows of a half list: the partners j > i of particle i at slots offsets(i) .. offsets(i + 1) - 1,
// ascending.
template <class IntView>
struct ListRows {
  IntView offsets, neighbors;
};

// A copy of a list's rows, kept across the rebuild that replaces them, made by Exec.
template <class Exec, class IntView>
ListRows<IntView> copy_rows(const IntView& offsets, const IntView& neighbors) {
  ListRows<IntView> r{IntView(unset_on<Exec>("grainstate::history::old_offsets"), offsets.extent(0)),
                      IntView(unset_on<Exec>("grainstate::history::old_neighbors"), neighbors.extent(0))};
  Kokkos::deep_copy(Exec(), r.offsets, offsets);
  Kokkos::deep_copy(Exec(), r.neighbors, neighbors);
  Exec().fence();
  return r;
}

// Tangential forces of a state file's contacts (pairs i < j by index) into the list slots they occupy;
// every other slot starts with none. A pair no longer within the list's range is dropped.
template <class MemSpace, class IntView>
void seed_history(const TangentialHistory<MemSpace>& history, const ListRows<IntView>& rows, int n,
                  const std::vector<Contact>& contacts) {
  auto offs = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), rows.offsets);
  auto neigh = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), rows.neighbors);
  auto hf = Kokkos::create_mirror_view(history.force);
  auto ho = Kokkos::create_mirror_view(history.overlap);
  Kokkos::deep_copy(hf, 0.0);
  Kokkos::deep_copy(ho, 0.0);
  for (const auto& c : contacts) {
    if (c.i < 0 || c.j <= c.i || c.j >= n)
      throw std::runtime_error("contact history names a pair outside the sample or not ordered i < j");
    const int* first = neigh.data() + offs(c.i);
    const int* last = neigh.data() + offs(c.i + 1);
    const int* at = std::lower_bound(first, last, c.j);
    if (at == last || *at != c.j) continue;
    const int k = static_cast<int>(at - neigh.data());
    for (int a = 0; a < 3; ++a) hf(k, a) = c.tangential_force[a];
    ho(k) = c.overlap;
  }
  Kokkos::deep_copy(history.force, hf);
  Kokkos::deep_copy(history.overlap, ho);
}

// History carry-over across a rebuild in the same particle indices: each new row merged with the old one.
// Slots of pairs new to the list keep what `to` holds (zero when freshly allocated). Exec: where it runs.
template <class Exec, class MemSpace, class IntView>
void carry_history(const TangentialHistory<MemSpace>& from, const ListRows<IntView>& old_rows,
                   const TangentialHistory<MemSpace>& to, const ListRows<IntView>& new_rows, int n) {
  const auto oo = old_rows.offsets, on = old_rows.neighbors;
  const auto no = new_rows.offsets, nn = new_rows.neighbors;
  const TangentialHistory<MemSpace> old = from, now = to;
  Kokkos::parallel_for("grainstate::history::carry", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int i) {
    int a = oo(i);
    const int ae = oo(i + 1);
    for (int k = no(i); k < no(i + 1); ++k) {
      const int j = nn(k);
      while (a < ae && on(a) < j) ++a;
      if (a < ae && on(a) == j) {
        for (int c = 0; c < 3; ++c) now.force(k, c) = old.force(a, c);
        now.overlap(k) = old.overlap(a);
      }
    }
  });
}

// History carry-over across a sort: new pair (i, j) was old pair (perm(i), perm(j)), stored under the smaller
// old index; when that was j's, the stored force (on the partner from the owner) changes sign.
template <class Exec, class MemSpace, class IntView>
void carry_history_sorted(const TangentialHistory<MemSpace>& from, const ListRows<IntView>& old_rows,
                          const TangentialHistory<MemSpace>& to, const ListRows<IntView>& new_rows,
                          const IntView& perm, int n) {
  const auto oo = old_rows.offsets, on = old_rows.neighbors;
  const auto no = new_rows.offsets, nn = new_rows.neighbors;
  const TangentialHistory<MemSpace> old = from, now = to;
  Kokkos::parallel_for("grainstate::history::carry_sorted", Kokkos::RangePolicy<Exec>(0, n),
                       KOKKOS_LAMBDA(int i) {
                         for (int k = no(i); k < no(i + 1); ++k) {
                           const int a = perm(i), b = perm(nn(k));
                           const int owner = a < b ? a : b, partner = a < b ? b : a;
                           const double sign = a < b ? 1.0 : -1.0;
                           int lo = oo(owner), hi = oo(owner + 1);
                           while (lo < hi) {
                             const int mid = (lo + hi) / 2;
                             if (on(mid) < partner) lo = mid + 1;
                             else hi = mid;
                           }
                           if (lo < oo(owner + 1) && on(lo) == partner) {
                             for (int c = 0; c < 3; ++c) now.force(k, c) = sign * old.force(lo, c);
                             now.overlap(k) = old.overlap(lo);
                           }
                         }
                       });
}

}  // namespace gs
