#pragma once
// The pair loop: applies a contact law to every touching pair of the half Verlet list, scatters the
// forces, and reduces what the controller needs (contact stress, energies, extreme values).
#include "grainstate/kernels/cell.hpp"
#include "grainstate/kernels/contact_law.hpp"
#include "grainstate/kernels/reducers.hpp"

namespace gs {

struct PairState {
  Vec3 branch;  // from i to j, minimum image
  Vec3 normal;  // branch / |branch|
  Vec3 vrel;    // v_j - v_i + affine flow (centre velocities)
  double distance;
  bool touching;
  PairGeometry geometry;  // overlap zero when apart (then every force of the law is zero)
};

// Geometry of pair (i, j), computed without a branch on contact. The relative velocity includes the affine
// cell flow, rate ⊙ branch; R* and m* share one division.
template <class Vectors, class Scalars>
KOKKOS_INLINE_FUNCTION PairState pair_state(const Cell& cell, const Vectors& x, const Vectors& v,
                                            const Scalars& radius, const Scalars& mass, int i, int j) {
  const double ri = radius(i), rj = radius(j), mi = mass(i), mj = mass(j);
  const Vec3 d = cell.minimum_image(load3(x, j) - load3(x, i));
  const double d2 = norm2(d);
  const double range = ri + rj, msum = mi + mj;
  const bool touch = d2 < range * range;
  const double dist = kmath::sqrt(d2);
  const double inv = 1.0 / (range * msum);
  const double rstar = ri * rj * msum * inv, mstar = mi * mj * range * inv;
  const double h = touch ? range - dist : 0.0;
  const Vec3 n = (1.0 / dist) * d;
  const Vec3 vrel = load3(v, j) - load3(v, i) + hadamard(cell.rate, d);
  PairState out;  // member by member: aggregate copies would keep it in memory
  out.branch.x = d.x;
  out.branch.y = d.y;
  out.branch.z = d.z;
  out.normal.x = n.x;
  out.normal.y = n.y;
  out.normal.z = n.z;
  out.vrel.x = vrel.x;
  out.vrel.y = vrel.y;
  out.vrel.z = vrel.z;
  out.distance = dist;
  out.touching = touch;
  out.geometry.overlap = h;
  out.geometry.sqrt_rh = kmath::sqrt(rstar * h);
  out.geometry.reduced_mass = mstar;
  out.geometry.overlap_rate = -dot(vrel, n);
  return out;
}

// Geometry of pair (i, j); false when the spheres do not touch (passes outside the pair loop).
template <class Vectors, class Scalars>
KOKKOS_INLINE_FUNCTION bool touching_pair(const Cell& cell, const Vectors& x, const Vectors& v,
                                          const Scalars& radius, const Scalars& mass, int i, int j,
                                          PairState& out) {
  out = pair_state(cell, x, v, radius, mass, i, j);
  return out.touching;
}

// Reduced quantities: sums then maxima.
enum PairSum {
  kSxx, kSyy, kSzz, kSyz, kSxz, kSxy, kElastic, kContacts, kDampingPower,
  kSliding, kMobilised, kFrictionWork, kStiffnessVirial, kNewContacts, kTangentialEnergy, kStiffnessLoss, kPairSums
};
enum PairMax { kOverlapRatio, kFrequency2, kPairMaxes };
using PairStats = SumMax<kPairSums, kPairMaxes>;

// Tangential contact history, one entry per Verlet-list slot (frictional engines only).
template <class MemSpace>
struct TangentialHistory {
  Kokkos::View<double* [3], MemSpace> force;  // stored F_T (on j from i)
  Kokkos::View<double*, MemSpace> overlap;    // h at the last step (0: not touching)
};

// What the pair loop writes per list slot, read back by GatherForces: no scatter, no atomics, and every
// particle sums its contributions in one fixed order (the same result at any thread count).
template <class MemSpace>
struct SlotOutput {
  Kokkos::View<double* [3], MemSpace> force;   // on j from i (zero when apart)
  Kokkos::View<double* [3], MemSpace> couple;  // n x F_T; torque on i is -r_i couple, on j -r_j couple
};

// One slot's contribution to the reductions (the Full members are dead code unless Full).
struct SlotResult {
  Vec3 force, branch;
  double damping_power, friction_work, stiffness_loss, new_contact;
  double elastic, contact, stiffness_virial, sliding, mobilised, tangential_energy, overlap_ratio, frequency2;
};

// The pair loop over list slots, `Chunk` consecutive slots per work item (host backends: a chunk is a loop
// the compiler vectorises; GPUs: Chunk = 1, one slot per thread). Every slot is evaluated without a branch
// on contact: a pair apart gets zero overlap, which makes every force, energy and the stored history zero.
// Full = false: only what every step needs (forces, torques, history, the contact virial for the cell
// controller, and the cumulative dissipation and collision sums); Full = true adds the snapshot diagnostics
// (energies, contact count, mobilised friction, extreme overlap and contact frequency, stiffness virial),
// which the engine evaluates on the last step of each advance() only.
template <class Law, class Vectors, class Scalars, class IntView, class History, class Output, bool Full,
          int Chunk>
struct PairForces {
  Law law;
  Cell cell;
  Vectors x, v, omega;
  Scalars radius, mass;
  IntView owner, neighbors;
  History history;
  Output out;
  double dt;
  int slots;

  // Slots k0 .. k0 + B - 1, stage by stage: each stage runs over the B slots before the next begins, so the
  // long dependency chains of one slot (square roots, divisions) overlap with those of the others instead of
  // waiting for each other. lw, c and step are the caller's locals: stores of doubles below could alias
  // members, which the compiler would then reload at every slot.
  template <int B>
  KOKKOS_INLINE_FUNCTION void evaluate(int k0, const Law& lw, const Cell& c, double step, SlotResult (&r)[B]) const {
    PairState p[B];
    typename Law::NormalResult nf[B];
    for (int s = 0; s < B; ++s) p[s] = pair_state(c, x, v, radius, mass, owner(k0 + s), neighbors(k0 + s));
    for (int s = 0; s < B; ++s) {
      nf[s] = lw.normal_force(p[s].geometry);
      r[s] = SlotResult{};
      r[s].force = nf[s].force * p[s].normal;
      r[s].branch = p[s].branch;
      r[s].damping_power = (nf[s].force - nf[s].elastic) * p[s].geometry.overlap_rate;
    }
    if constexpr (Law::has_friction) {
      for (int s = 0; s < B; ++s) {
        const int k = k0 + s, i = owner(k), j = neighbors(k);
        const Vec3 n = p[s].normal;
        const Vec3 spin = radius(i) * load3(omega, i) + radius(j) * load3(omega, j);
        const Vec3 vc = p[s].vrel - cross(spin, n);  // relative velocity at the contact point
        const Vec3 du = step * (vc - dot(vc, n) * n);
        const double h_prev = history.overlap(k);
        const auto tr = lw.friction.update(load3(history.force, k), n, du, p[s].geometry, h_prev, nf[s].force);
        store3(history.force, k, tr.force);
        history.overlap(k) = p[s].geometry.overlap;
        store3(out.couple, k, cross(n, tr.force));
        r[s].force = r[s].force + tr.force;
        r[s].friction_work = tr.dissipation;
        r[s].stiffness_loss = tr.stiffness_loss;
        r[s].new_contact = p[s].touching && h_prev == 0.0 ? 1.0 : 0.0;  // a collision begins
        if constexpr (Full) {
          const double cap = lw.friction.mu * nf[s].force;
          r[s].sliding = p[s].touching && tr.sliding ? 1.0 : 0.0;
          r[s].mobilised = cap > 0 ? kmath::sqrt(norm2(tr.force)) / cap : 0.0;
          r[s].tangential_energy = tr.energy;
        }
      }
    }
    for (int s = 0; s < B; ++s) {
      store3(out.force, k0 + s, r[s].force);
      if constexpr (Full) {
        const PairGeometry& g = p[s].geometry;
        const double ri = radius(owner(k0 + s)), rj = radius(neighbors(k0 + s));
        r[s].elastic = lw.normal.energy(g);
        r[s].contact = p[s].touching ? 1.0 : 0.0;
        r[s].stiffness_virial = nf[s].stiffness * p[s].distance * p[s].distance;
        r[s].overlap_ratio = g.overlap / (2.0 * (ri < rj ? ri : rj));
        r[s].frequency2 = nf[s].stiffness / g.reduced_mass;
      }
    }
  }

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
    constexpr int B = Chunk >= kBlock ? kBlock : 1;
    int k = begin;
    for (; k + B <= end; k += B) {
      SlotResult r[B];
      evaluate<B>(k, lw, c, step, r);
      for (int s = 0; s < B; ++s) accumulate(r[s], local);
    }
    for (; k < end; ++k) {
      SlotResult r[1];
      evaluate<1>(k, lw, c, step, r);
      accumulate(r[0], local);
    }
    for (int m = 0; m < kPairSums; ++m) acc.sum[m] += local.sum[m];
    for (int m = 0; m < kPairMaxes; ++m) acc.max[m] = acc.max[m] < local.max[m] ? local.max[m] : acc.max[m];
  }
  static constexpr int kBlock = Law::has_friction ? 4 : 1;  // slots evaluated side by side (host chunks; measured)
};

// Net force (and, Spin, torque) of every particle from the slots it owns (minus: they hold the force on the
// partner) and those in which it is the partner, in list order.
template <class Vectors, class Scalars, class IntView, class Output, bool Spin>
struct GatherForces {
  Vectors f, torque;
  Scalars radius;
  IntView offsets, in_offsets, in_slots;
  Output out;

  KOKKOS_INLINE_FUNCTION void operator()(int i) const {
    Vec3 fi{}, ci{};
    for (int k = offsets(i); k < offsets(i + 1); ++k) {
      fi = fi - load3(out.force, k);
      if constexpr (Spin) ci = ci + load3(out.couple, k);
    }
    for (int m = in_offsets(i); m < in_offsets(i + 1); ++m) {
      const int k = in_slots(m);
      fi = fi + load3(out.force, k);
      if constexpr (Spin) ci = ci + load3(out.couple, k);
    }
    store3(f, i, fi);
    if constexpr (Spin) store3(torque, i, -radius(i) * ci);
  }
};

}  // namespace gs
