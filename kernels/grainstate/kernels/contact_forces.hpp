#pragma once
// The pair loop: applies a contact law to every slot of the half Verlet list (pairs apart contribute zero),
// writes each slot's force, and reduces what the controller needs (contact stress, energies, extreme
// values); the force gather then sums every particle's slots.
#include "grainstate/kernels/cell.hpp"
#include "grainstate/kernels/contact_law.hpp"
#include "grainstate/kernels/lane_memory.hpp"
#include "grainstate/kernels/reducers.hpp"
#include "grainstate/kernels/rows.hpp"

namespace gs {

template <class T>
struct PairState {
  V3<T> branch;  // from i to j, minimum image
  V3<T> normal;  // branch / |branch|
  V3<T> vrel;    // v_j - v_i + affine flow (centre velocities)
  T distance;
  decltype(T() < T()) touching;
  Geometry<T> geometry;  // overlap zero when apart (then every force of the law is zero)
};

// Centre data of the two ends of a pair (or of one pair per lane).
template <class T>
struct PairEnds {
  V3<T> xi, xj, vi, vj;
  T ri, rj, mi, mj;
};

template <class Vectors, class Scalars>
KOKKOS_INLINE_FUNCTION PairEnds<double> load_ends(const Vectors& x, const Vectors& v, const Scalars& radius,
                                                  const Scalars& mass, int i, int j) {
  return {load3(x, i), load3(x, j), load3(v, i), load3(v, j), radius(i), radius(j), mass(i), mass(j)};
}

// Geometry of a pair, computed without a branch on contact. The relative velocity includes the affine
// cell flow, rate ⊙ branch; R* and m* share one division.
template <class T>
KOKKOS_INLINE_FUNCTION PairState<T> pair_state(const Cell& cell, const PairEnds<T>& e) {
  PairState<T> out;
  out.branch = cell.minimum_image(e.xj - e.xi);
  const V3<T> d = out.branch;
  const T d2 = norm2(d);
  const T range = e.ri + e.rj, msum = e.mi + e.mj;
  out.touching = d2 < range * range;
  out.distance = lane_sqrt(d2);
  const T inv = 1.0 / (range * msum);
  const T rstar = e.ri * e.rj * msum * inv;
  out.geometry.reduced_mass = e.mi * e.mj * range * inv;
  out.geometry.overlap = select(out.touching, range - out.distance, 0.0);
  out.normal = (1.0 / out.distance) * d;
  out.vrel = e.vj - e.vi + V3<T>{cell.rate.x * d.x, cell.rate.y * d.y, cell.rate.z * d.z};
  out.geometry.sqrt_rh = lane_sqrt(rstar * out.geometry.overlap);
  out.geometry.overlap_rate = -dot(out.vrel, out.normal);
  return out;
}

// Geometry of pair (i, j); false when the spheres do not touch (passes outside the pair loop).
template <class Vectors, class Scalars>
KOKKOS_INLINE_FUNCTION bool touching_pair(const Cell& cell, const Vectors& x, const Vectors& v,
                                          const Scalars& radius, const Scalars& mass, int i, int j,
                                          PairState<double>& out) {
  out = pair_state(cell, load_ends(x, v, radius, mass, i, j));
  return out.touching;
}

// Reduced quantities: sums then maxima.
enum PairSum {
  kSxx, kSyy, kSzz, kSyz, kSxz, kSxy, kElastic, kContacts, kDampingPower,
  kSliding, kMobilised, kFrictionWork, kStiffnessVirial, kNewContacts, kTangentialEnergy, kStiffnessLoss, kPairSums
};
enum PairMax { kOverlapRatio, kFrequency2, kPairMaxes };
using PairStats = SumMax<kPairSums, kPairMaxes>;

// Tangential contact history, one entry per Verlet-list slot (frictional engines only). Column-major: only
// the pair loop reads and writes it, slot after slot, and moves each column's lanes in one vector access.
template <class MemSpace>
struct TangentialHistory {
  using Force = Kokkos::View<double* [3], Kokkos::LayoutLeft, MemSpace>;
  using Overlap = Kokkos::View<double*, MemSpace>;
  Force force;      // stored F_T (on j from i)
  Overlap overlap;  // h at the last step (0: not touching)
  static TangentialHistory allocate(std::size_t slots) {
    return {Force("gs::history::force", slots), Overlap("gs::history::overlap", slots)};
  }
};

// Where the pair loop puts each slot's force F (on j from i) and, Spin, its couple C = n x F_T (torque on
// i -r_i C, on j -r_j C). Two sinks, chosen per execution space and law at compile time (ForceSum below):
//  - SlotRows (any thread count): one row per slot, [F] or [F C]; GatherForces then sums every particle's
//    incoming slots and its own, in list order. No scatter, no atomics, the same bits at any thread count.
//  - ParticleSums (one thread: the Serial backend, frictional laws): adds F and C into both particles' force
//    and couple rows at once, slot after slot. Each particle then receives its incoming slots (all have
//    smaller indices: their owners precede it) and then its own, in list order: the gather's order, so the
//    same bits as SlotRows, without writing, re-reading or indexing a row per slot (48 B per slot).
template <class MemSpace, bool Spin>
struct SlotOutput {
  static constexpr int kForce = 0, kCouple = 3, kWidth = Spin ? 6 : 3;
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
template <class MemSpace, bool Spin>
SlotRows<SlotOutput<MemSpace, Spin>::kWidth> rows_of(const SlotOutput<MemSpace, Spin>& o) {
  return {rows_of<SlotOutput<MemSpace, Spin>::kWidth>(o.slot)};
}

// force and (Spin) couple: the particles' force and torque rows, zero before the pair loop (KickDrift clears
// them); the kick turns the couple sums into torques (ScaleCouples).
template <bool Spin>
struct ParticleSums {
  Rows<3> force, couple;  // couple: Spin only
  // the partner rows a later group will update (the owners' are read in order, and prefetched by the hardware)
  KOKKOS_INLINE_FUNCTION void prefetch_partner(int j) const {
    force.prefetch_for_update(j);
    if constexpr (Spin) couple.prefetch_for_update(j);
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
// laws. Measured one thread, bench_dense_steps, the two alternating: frictional -3 % at 4k beads, +11 % at
// 262k, +18 % at 1.4M (the gather's scattered reads of incoming slots miss the cache there), and 724 -> 453
// B per bead; frictionless -5 to -17 % (its pair loop is short, and the scatter's lane-by-lane additions
// weigh more than the gather of three doubles per slot), so frictionless engines gather everywhere.
enum class ForceSum { Gather, Scatter };
template <class Space, class Law>
constexpr ForceSum force_sum_for() {
#ifdef KOKKOS_ENABLE_SERIAL
  if constexpr (std::is_same<Space, Kokkos::Serial>::value && Law::has_friction) return ForceSum::Scatter;
#endif
  return ForceSum::Gather;
}

struct HistoryColumns {
  Columns<3> force;
  Columns<1> overlap;
};
template <class MemSpace>
HistoryColumns columns_of(const TangentialHistory<MemSpace>& h) {
  return {columns_of<3>(h.force), columns_of<1>(h.overlap)};
}

// One slot's contribution to the reductions (the Full members are dead code unless Full).
struct SlotResult {
  Vec3 force, branch;
  double damping_power, friction_work, stiffness_loss, new_contact;
  double elastic, contact, stiffness_virial, sliding, mobilised, tangential_energy, overlap_ratio, frequency2;
};

#if GS_HAVE_LANES
// The sums every step needs, one lane each.
struct LaneSums {
  Pack sxx{}, syy{}, szz{}, syz{}, sxz{}, sxy{}, damping{}, friction{}, loss{}, fresh{};
};
// How many slots ahead the pair loop prefetches the partners' rows.
constexpr int kPrefetchSlots = 64;
#endif

// The pair loop over list slots, `Chunk` consecutive slots per work item (host backends: kLanes slots at
// a time in SIMD lanes, simd.hpp; GPUs: Chunk = 1, one slot per thread). Every slot is evaluated without
// a branch on contact: a pair apart gets zero overlap, which makes every force, energy and the stored
// history zero. Full = false: only what every step needs (forces, torques, history, the contact virial for
// the cell controller, and the cumulative dissipation and collision sums); Full = true adds the snapshot
// diagnostics (energies, contact count, mobilised friction, extreme overlap and contact frequency, stiffness
// virial), which the engine evaluates on the last step of each advance() only, one slot at a time.
// Padded: the rows of x | radius and v | mass (ParticleViews::Padded), Vectors: those of omega.
template <class Law, class Padded, class Vectors, class Scalars, class IntView, class History, class Output,
          bool Full, int Chunk>
struct PairForces {
  Law law;
  Cell cell;
  Padded x, v;
  Vectors omega;
  Scalars radius, mass;
  IntView owner, neighbors;
  History history;
  Output out;
  double dt;
  int slots;

  // lw, c and step are the caller's locals: stores of doubles below could alias members, which the compiler
  // would then reload at every slot.
  KOKKOS_INLINE_FUNCTION SlotResult evaluate(int k, const Law& lw, const Cell& c, double step) const {
    const int i = owner(k), j = neighbors(k);
    const PairState<double> p = pair_state(c, load_ends(x, v, radius, mass, i, j));
    const PairGeometry g = p.geometry;
    const Vec3 n = p.normal;
    const auto nf = lw.normal_force(g);
    SlotResult r{};
    r.force = nf.force * n;
    r.branch = p.branch;
    r.damping_power = (nf.force - nf.elastic) * g.overlap_rate;
    if constexpr (Law::has_friction) {
      const Vec3 spin = radius(i) * load3(omega, i) + radius(j) * load3(omega, j);
      const Vec3 vc = p.vrel - cross(spin, n);  // relative velocity at the contact point
      const Vec3 du = step * (vc - dot(vc, n) * n);
      const double h_prev = history.overlap(k);
      const auto tr = lw.friction.update(load3(history.force, k), n, du, g, h_prev, nf.force);
      store3(history.force, k, tr.force);
      history.overlap(k) = g.overlap;
      r.force = r.force + tr.force;
      out.deposit(k, i, j, r.force, cross(n, tr.force));
      r.friction_work = tr.dissipation;
      r.stiffness_loss = tr.stiffness_loss;
      r.new_contact = p.touching && h_prev == 0.0 ? 1.0 : 0.0;  // a collision begins
      if constexpr (Full) {
        const double cap = lw.friction.mu * nf.force;
        r.sliding = p.touching && tr.sliding ? 1.0 : 0.0;
        r.mobilised = cap > 0 ? kmath::sqrt(norm2(tr.force)) / cap : 0.0;
        r.tangential_energy = tr.energy;
      }
    }
    if constexpr (!Law::has_friction) out.deposit(k, i, j, r.force);
    if constexpr (Full) {
      r.elastic = lw.normal.energy(g);
      r.contact = p.touching ? 1.0 : 0.0;
      r.stiffness_virial = nf.stiffness * p.distance * p.distance;
      const double rmin = radius(i) < radius(j) ? radius(i) : radius(j);
      r.overlap_ratio = g.overlap / (2.0 * rmin);
      r.frequency2 = nf.stiffness / g.reduced_mass;
    }
    return r;
  }

#if GS_HAVE_LANES
  // The same for slots k0 .. k0 + kLanes - 1, in lanes: the same arithmetic, so the same bits, as evaluate().
  // (Splitting it in two loops over the chunk, geometry then friction, to shorten the loop body was 6 % slower.)
  inline void evaluate_lanes(int k0, const Law& lw, const Cell& c, double step, LaneSums& s) const {
    int ia[kLanes], ja[kLanes];
    for (int l = 0; l < kLanes; ++l) {
      ia[l] = owner(k0 + l);
      ja[l] = neighbors(k0 + l);
    }
    // the partners of a later group: their rows are scattered (the list's own streams are prefetched by the
    // hardware); +7 % at 262k beads, nothing at 4k
    if (k0 + kPrefetchSlots + kLanes <= slots)
      for (int l = 0; l < kLanes; ++l) {
        const int jp = neighbors(k0 + kPrefetchSlots + l);
        x.prefetch(jp);
        v.prefetch(jp);
        if constexpr (Law::has_friction) omega.prefetch(jp);
        out.prefetch_partner(jp);
      }
    PairEnds<Pack> e;  // radius and mass from the rows' fourth column (particles.hpp)
    gather4(x, ia, e.xi, e.ri);
    gather4(x, ja, e.xj, e.rj);
    gather4(v, ia, e.vi, e.mi);
    gather4(v, ja, e.vj, e.mj);
    const PairState<Pack> p = pair_state(c, e);
    const V3<Pack> n = p.normal;
    const auto nf = lw.normal_force(p.geometry);
    V3<Pack> f = nf.force * n;
    s.damping += (nf.force - nf.elastic) * p.geometry.overlap_rate;
    if constexpr (Law::has_friction) {
      const V3<Pack> spin = e.ri * gather3(omega, ia) + e.rj * gather3(omega, ja);
      const V3<Pack> vc = p.vrel - cross(spin, n);
      const V3<Pack> du = step * (vc - dot(vc, n) * n);
      const Pack h_prev = load_column(history.overlap.data + k0);
      const V3<Pack> ft = load_lanes3(history.force, k0);
      const auto tr = lw.friction.template evolve<Pack>(ft, n, du, p.geometry, h_prev, nf.force);
      store_lanes3(history.force, k0, tr.force);
      store_column(history.overlap.data + k0, p.geometry.overlap);
      f = f + tr.force;
      out.deposit_lanes(k0, ia, ja, f, cross(n, tr.force));
      s.friction += tr.dissipation;
      s.loss += tr.stiffness_loss;
      s.fresh += select(p.touching & (h_prev == 0.0), 1.0, 0.0);
    }
    if constexpr (!Law::has_friction) out.deposit_lanes(k0, ia, ja, f);
    const V3<Pack> d = p.branch;
    s.sxx += f.x * d.x;
    s.syy += f.y * d.y;
    s.szz += f.z * d.z;
    s.syz += 0.5 * (f.y * d.z + f.z * d.y);
    s.sxz += 0.5 * (f.x * d.z + f.z * d.x);
    s.sxy += 0.5 * (f.x * d.y + f.y * d.x);
  }
#endif

  KOKKOS_INLINE_FUNCTION static void accumulate(const SlotResult& r, PairStats& acc) {
    const Vec3 f = r.force, d = r.branch;
    acc.sum[kSxx] += f.x * d.x;
    acc.sum[kSyy] += f.y * d.y;
    acc.sum[kSzz] += f.z * d.z;
    acc.sum[kSyz] += 0.5 * (f.y * d.z + f.z * d.y);
    acc.sum[kSxz] += 0.5 * (f.x * d.z + f.z * d.x);
    acc.sum[kSxy] += 0.5 * (f.x * d.y + f.y * d.x);
    acc.sum[kDampingPower] += r.damping_power;
    acc.sum[kFrictionWork] += r.friction_work;
    acc.sum[kStiffnessLoss] += r.stiffness_loss;
    acc.sum[kNewContacts] += r.new_contact;
    if constexpr (Full) {
      acc.sum[kElastic] += r.elastic;
      acc.sum[kContacts] += r.contact;
      acc.sum[kStiffnessVirial] += r.stiffness_virial;
      acc.sum[kSliding] += r.sliding;
      acc.sum[kMobilised] += r.mobilised;
      acc.sum[kTangentialEnergy] += r.tangential_energy;
      if (r.overlap_ratio > acc.max[kOverlapRatio]) acc.max[kOverlapRatio] = r.overlap_ratio;
      if (r.frequency2 > acc.max[kFrequency2]) acc.max[kFrequency2] = r.frequency2;
    }
  }

  KOKKOS_INLINE_FUNCTION void operator()(int chunk, PairStats& acc) const {
    const Cell c = cell;
    const Law lw = law;
    const double step = dt;
    const int begin = chunk * Chunk;
    const int end = begin + Chunk < slots ? begin + Chunk : slots;
    PairStats local;  // private: the compiler keeps it in registers
    for (auto& e : local.sum) e = 0.0;
    for (auto& e : local.max) e = 0.0;
    int k = begin;
#if GS_HAVE_LANES
    if constexpr (!Full && Chunk >= kLanes) {
      LaneSums s;
      for (; k + kLanes <= end; k += kLanes) evaluate_lanes(k, lw, c, step, s);
      local.sum[kSxx] = lane_sum(s.sxx);
      local.sum[kSyy] = lane_sum(s.syy);
      local.sum[kSzz] = lane_sum(s.szz);
      local.sum[kSyz] = lane_sum(s.syz);
      local.sum[kSxz] = lane_sum(s.sxz);
      local.sum[kSxy] = lane_sum(s.sxy);
      local.sum[kDampingPower] = lane_sum(s.damping);
      local.sum[kFrictionWork] = lane_sum(s.friction);
      local.sum[kStiffnessLoss] = lane_sum(s.loss);
      local.sum[kNewContacts] = lane_sum(s.fresh);
    }
#endif
    for (; k < end; ++k) accumulate(evaluate(k, lw, c, step), local);
    for (int m = 0; m < kPairSums; ++m) acc.sum[m] += local.sum[m];
    for (int m = 0; m < kPairMaxes; ++m) acc.max[m] = acc.max[m] < local.max[m] ? local.max[m] : acc.max[m];
  }
};

// Net force (and, Spin, torque) of every particle from the slots in which it is the partner, then from those
// it owns (minus: they hold the force on the partner), in list order: the order in which ParticleSums adds
// them.
template <class Vectors, class Scalars, class IntView, class Output, bool Spin>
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
      if constexpr (Spin) ci = ci + load3(out.slot, k, Output::kCouple);
    }
    for (int k = offsets(i); k < offsets(i + 1); ++k) {
      fi = fi - load3(out.slot, k, Output::kForce);
      if constexpr (Spin) ci = ci + load3(out.slot, k, Output::kCouple);
    }
    store3(f, i, fi);
    if constexpr (Spin) store3(torque, i, -radius(i) * ci);
  }
};

// ParticleSums' end of the step: torque = -r x (sum of the couples), as GatherForces computes it.
template <class Vectors, class Scalars, bool Spin>
struct ScaleCouples {
  Vectors torque;
  Scalars radius;
  KOKKOS_INLINE_FUNCTION void operator()(int i) const {
    if constexpr (Spin) store3(torque, i, -radius(i) * load3(torque, i));
  }
};

}  // namespace gs
