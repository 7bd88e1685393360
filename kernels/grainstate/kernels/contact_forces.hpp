#pragma once
// The pair loop: applies a contact law to every touching pair of the half Verlet list, scatters the
// forces, and reduces what the controller needs (contact stress, energies, extreme values).
#include <Kokkos_ScatterView.hpp>

#include "grainstate/kernels/cell.hpp"
#include "grainstate/kernels/contact_law.hpp"
#include "grainstate/kernels/reducers.hpp"

namespace gs {

struct PairState {
  Vec3 branch;  // from i to j, minimum image
  Vec3 normal;  // branch / |branch|
  Vec3 vrel;    // v_j - v_i + affine flow (centre velocities)
  double distance;
  PairGeometry geometry;
};

// Geometry of pair (i, j); false when the spheres do not touch. The relative velocity includes the
// affine cell flow, rate ⊙ branch.
template <class Vectors, class Scalars>
KOKKOS_INLINE_FUNCTION bool touching_pair(const Cell& cell, const Vectors& x, const Vectors& v,
                                          const Scalars& radius, const Scalars& mass, int i, int j,
                                          PairState& out) {
  const Vec3 d = cell.minimum_image(load3(x, j) - load3(x, i));
  const double range = radius(i) + radius(j);
  const double d2 = norm2(d);
  if (d2 >= range * range) return false;
  const double dist = kmath::sqrt(d2);
  const double h = range - dist;
  const Vec3 n = (1.0 / dist) * d;
  const Vec3 vrel = load3(v, j) - load3(v, i) + hadamard(cell.rate, d);
  const double rstar = radius(i) * radius(j) / range;
  const double mi = mass(i), mj = mass(j);
  out.branch = d;
  out.normal = n;
  out.vrel = vrel;
  out.distance = dist;
  out.geometry = {h, kmath::sqrt(rstar * h), mi * mj / (mi + mj), -dot(vrel, n)};
  return true;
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

// Full = false: only what every step needs (forces, torques, history, the contact virial for the cell
// controller, and the cumulative dissipation and collision sums); Full = true adds the snapshot diagnostics
// (energies, contact count, mobilised friction, extreme overlap and contact frequency, stiffness virial),
// which the engine evaluates on the last step of each advance() only.
template <class Space, class Law, class Vectors, class Scalars, class IntView, class Scatter, class History,
          bool Full>
struct PairForces {
  Law law;
  Cell cell;
  Vectors x, v, omega;
  Scalars radius, mass;
  IntView offsets, neighbors;
  Scatter force, torque;
  History history;
  double dt;

  KOKKOS_INLINE_FUNCTION void operator()(int i, PairStats& acc) const {
    auto f = force.access();
    Vec3 fi{};
    [[maybe_unused]] Vec3 ti{};
    for (int k = offsets(i); k < offsets(i + 1); ++k) {
      const int j = neighbors(k);
      PairState p;
      if (!touching_pair(cell, x, v, radius, mass, i, j, p)) {
        if constexpr (Law::has_friction) {
          history.force(k, 0) = history.force(k, 1) = history.force(k, 2) = 0.0;
          history.overlap(k) = 0.0;
        }
        continue;
      }
      const auto nf = law.normal_force(p.geometry);
      Vec3 fj = nf.force * p.normal;  // force on j from i
      if constexpr (Law::has_friction) {
        const double ri = radius(i), rj = radius(j);
        const Vec3 spin = ri * load3(omega, i) + rj * load3(omega, j);
        const Vec3 vc = p.vrel - cross(spin, p.normal);  // relative velocity at the contact point
        const Vec3 du = dt * (vc - dot(vc, p.normal) * p.normal);
        if (history.overlap(k) == 0.0) acc.sum[kNewContacts] += 1.0;  // a collision begins
        const auto tr = law.friction.update(load3(history.force, k), p.normal, du, p.geometry, history.overlap(k),
                                            nf.force);
        store3(history.force, k, tr.force);
        history.overlap(k) = p.geometry.overlap;
        fj = fj + tr.force;
        const Vec3 nxt = cross(p.normal, tr.force);
        auto t = torque.access();
        ti = ti - ri * nxt;
        t(j, 0) -= rj * nxt.x;
        t(j, 1) -= rj * nxt.y;
        t(j, 2) -= rj * nxt.z;
        acc.sum[kFrictionWork] += tr.dissipation;
        if constexpr (Full) {
          const double cap = law.friction.mu * nf.force;
          acc.sum[kSliding] += tr.sliding ? 1.0 : 0.0;
          acc.sum[kMobilised] += cap > 0 ? kmath::sqrt(norm2(tr.force)) / cap : 0.0;
          acc.sum[kTangentialEnergy] += tr.energy;
        }
        acc.sum[kStiffnessLoss] += tr.stiffness_loss;
      }
      fi = fi - fj;
      f(j, 0) += fj.x;
      f(j, 1) += fj.y;
      f(j, 2) += fj.z;
      // contact virial F ⊗ branch, symmetric part
      const Vec3 d = p.branch;
      acc.sum[kSxx] += fj.x * d.x;
      acc.sum[kSyy] += fj.y * d.y;
      acc.sum[kSzz] += fj.z * d.z;
      acc.sum[kSyz] += 0.5 * (fj.y * d.z + fj.z * d.y);
      acc.sum[kSxz] += 0.5 * (fj.x * d.z + fj.z * d.x);
      acc.sum[kSxy] += 0.5 * (fj.x * d.y + fj.y * d.x);
      acc.sum[kDampingPower] += (nf.force - nf.elastic) * p.geometry.overlap_rate;
      if constexpr (Full) {
        acc.sum[kElastic] += law.normal.energy(p.geometry);
        acc.sum[kContacts] += 1.0;
        acc.sum[kStiffnessVirial] += nf.stiffness * p.distance * p.distance;
        const double rmin = radius(i) < radius(j) ? radius(i) : radius(j);
        const double ratio = p.geometry.overlap / (2.0 * rmin);
        if (ratio > acc.max[kOverlapRatio]) acc.max[kOverlapRatio] = ratio;
        const double w2 = nf.stiffness / p.geometry.reduced_mass;
        if (w2 > acc.max[kFrequency2]) acc.max[kFrequency2] = w2;
      }
    }
    f(i, 0) += fi.x;
    f(i, 1) += fi.y;
    f(i, 2) += fi.z;
    if constexpr (Law::has_friction) {
      auto t = torque.access();
      t(i, 0) += ti.x;
      t(i, 1) += ti.y;
      t(i, 2) += ti.z;
    }
  }
};

}  // namespace gs
