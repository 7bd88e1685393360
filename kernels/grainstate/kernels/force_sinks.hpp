#pragma once
// Where the pair loop puts each slot's force, and how the particles' net forces and torques come out of it:
// slot rows and a gather (any thread count), or sums added into the particles' rows (one thread). Both add
// the same terms in the same order, so the same bits.
#include "grainstate/kernels/lane_memory.hpp"
#include "grainstate/kernels/rows.hpp"

namespace gs {

// Where the pair loop puts each slot's force F (on j from i) and, when Frictional, its couple C = n x F_T
// (torque on i -r_i C, on j -r_j C). Two sinks, chosen per execution space and law at compile time (ForceSum below):
//  - SlotRows (any thread count): one row per slot, [F] or [F C]; GatherForces then sums every particle's
//    incoming slots and its own, in list order. No scatter, no atomics, the same bits at any thread count.
//  - ParticleSums (one thread: the Serial backend, frictional laws): adds F and C into both particles' force
//    and couple rows at once, slot after slot. Each particle then receives its incoming slots (all have
//    smaller indices: their owners precede it) and then its own, in list order: the gather's order, so the
//    same bits as SlotRows, without writing, re-reading or indexing a row per slot (48 B per slot).
template <class MemSpace, bool Frictional>
struct SlotOutput {
  static constexpr int kForce = 0, kCouple = 3, kWidth = Frictional ? 6 : 3;
  Kokkos::View<double* [kWidth], MemSpace> slot;
};

template <int Width>
struct SlotRows {
  static constexpr int kForce = 0, kCouple = 3;
  Rows<Width> slot;
  KOKKOS_INLINE_FUNCTION void prefetch_partner(int) const {}  // slots are written in order
  KOKKOS_INLINE_FUNCTION void deposit(int k, int, int, const Vec3& f) const { store3(slot, k, f, kForce); }
  KOKKOS_INLINE_FUNCTION void deposit(int k, int, int, const Vec3& f, const Vec3& c) const {
    store3(slot, k, f, kForce);
    store3(slot, k, c, kCouple);
  }
#if GS_HAVE_LANES
  inline void deposit_lanes(int k0, const int (&)[kLanes], const int (&)[kLanes], const V3<Pack>& f) const {
    store_slot_rows(slot, k0, f);
  }
  inline void deposit_lanes(int k0, const int (&)[kLanes], const int (&)[kLanes], const V3<Pack>& f,
                            const V3<Pack>& c) const {
    store_slot_rows(slot, k0, f, c);
  }
#endif
};
template <class MemSpace, bool Frictional>
SlotRows<SlotOutput<MemSpace, Frictional>::kWidth> rows_of(const SlotOutput<MemSpace, Frictional>& o) {
  return {rows_of<SlotOutput<MemSpace, Frictional>::kWidth>(o.slot)};
}

// force and (Frictional) couple: the particles' force and torque rows, zero before the pair loop (KickDrift
// clears them); the kick turns the couple sums into torques (ScaleCouples).
template <bool Frictional>
struct ParticleSums {
  Rows<3> force, couple;  // couple: Frictional only
  // the partner rows a later group will update (the owners' are read in order, and prefetched by the hardware)
  KOKKOS_INLINE_FUNCTION void prefetch_partner(int j) const {
    force.prefetch_for_update(j);
    if constexpr (Frictional) couple.prefetch_for_update(j);
  }
  KOKKOS_INLINE_FUNCTION void deposit(int, int i, int j, const Vec3& f) const {
    add3(force, j, f);
    sub3(force, i, f);
  }
  KOKKOS_INLINE_FUNCTION void deposit(int k, int i, int j, const Vec3& f, const Vec3& c) const {
    deposit(k, i, j, f);
    add3(couple, i, c);
    add3(couple, j, c);
  }
  KOKKOS_INLINE_FUNCTION static void add3(const Rows<3>& r, int i, const Vec3& a) {
    double* p = r.data + 3 * i;
    p[0] += a.x;
    p[1] += a.y;
    p[2] += a.z;
  }
  KOKKOS_INLINE_FUNCTION static void sub3(const Rows<3>& r, int i, const Vec3& a) {
    double* p = r.data + 3 * i;
    p[0] -= a.x;
    p[1] -= a.y;
    p[2] -= a.z;
  }
#if GS_HAVE_LANES
  // The lanes' rows leave through a stack buffer (one transposition, as slot rows do), then are added slot
  // after slot. The owner's sums stay in registers while consecutive lanes share it (owners ascend, and a
  // partner is never the current owner: j > i), so every particle still sees the same additions in the same
  // order.
  inline void deposit_lanes(int, const int (&ia)[kLanes], const int (&ja)[kLanes], const V3<Pack>& f) const {
    alignas(64) double fr[3 * kLanes];
    store_slot_rows(Rows<3>{fr}, 0, f);
    add_rows<false>(ia, ja, fr, nullptr);
  }
  inline void deposit_lanes(int, const int (&ia)[kLanes], const int (&ja)[kLanes], const V3<Pack>& f,
                            const V3<Pack>& c) const {
    alignas(64) double fr[3 * kLanes], cr[3 * kLanes];
    store_slot_rows(Rows<3>{fr}, 0, f);
    store_slot_rows(Rows<3>{cr}, 0, c);
    add_rows<true>(ia, ja, fr, cr);
  }
  template <bool Couple>
  inline void add_rows(const int (&ia)[kLanes], const int (&ja)[kLanes], const double* fr, const double* cr) const {
    int i = ia[0];
    Vec3 fi = load3(force, i), ci{};
    if constexpr (Couple) ci = load3(couple, i);
    for (int l = 0; l < kLanes; ++l) {
      if (ia[l] != i) {
        store3(force, i, fi);
        if constexpr (Couple) store3(couple, i, ci);
        i = ia[l];
        fi = load3(force, i);
        if constexpr (Couple) ci = load3(couple, i);
      }
      const Vec3 fl{fr[3 * l], fr[3 * l + 1], fr[3 * l + 2]};
      add3(force, ja[l], fl);
      fi = fi - fl;
      if constexpr (Couple) {
        const Vec3 cl{cr[3 * l], cr[3 * l + 1], cr[3 * l + 2]};
        add3(couple, ja[l], cl);
        ci = ci + cl;
      }
    }
    store3(force, i, fi);
    if constexpr (Couple) store3(couple, i, ci);
  }
#endif
};

// Which sink an engine uses: the scatter where one thread runs the pair loop in slot order, for frictional
// laws (it writes no slot rows, 48 B per slot, and reads no incoming slots scattered through memory);
// frictionless engines gather everywhere (three doubles per slot, fewer than the scatter's lane-by-lane
// additions). Both give the same bits (see ParticleSums).
enum class ForceSum { Gather, Scatter };
template <class Space, class Law>
constexpr ForceSum force_sum_for() {
#ifdef KOKKOS_ENABLE_SERIAL
  if constexpr (std::is_same<Space, Kokkos::Serial>::value && Law::frictional) return ForceSum::Scatter;
#endif
  return ForceSum::Gather;
}

// Net force (and, Frictional, torque) of every particle from the slots in which it is the partner, then from
// those it owns (minus: they hold the force on the partner), in list order: the order in which ParticleSums adds
// them.
template <class Vectors, class Scalars, class IntView, class Output, bool Frictional>
struct GatherForces {
  Vectors f, torque;
  Scalars radius;
  IntView offsets, in_offsets, in_slots;
  Output out;

  KOKKOS_INLINE_FUNCTION void operator()(int i) const {
    Vec3 fi{}, ci{};
    for (int m = in_offsets(i); m < in_offsets(i + 1); ++m) {
      const int k = in_slots(m);
      fi = fi + load3(out.slot, k, Output::kForce);
      if constexpr (Frictional) ci = ci + load3(out.slot, k, Output::kCouple);
    }
    for (int k = offsets(i); k < offsets(i + 1); ++k) {
      fi = fi - load3(out.slot, k, Output::kForce);
      if constexpr (Frictional) ci = ci + load3(out.slot, k, Output::kCouple);
    }
    store3(f, i, fi);
    if constexpr (Frictional) store3(torque, i, -radius(i) * ci);
  }
};

// ParticleSums' end of the step: torque = -r x (sum of the couples), as GatherForces computes it.
template <class Vectors, class Scalars, bool Frictional>
struct ScaleCouples {
  Vectors torque;
  Scalars radius;
  KOKKOS_INLINE_FUNCTION void operator()(int i) const {
    if constexpr (Frictional) store3(torque, i, -radius(i) * load3(torque, i));
  }
};

}  // namespace gs
