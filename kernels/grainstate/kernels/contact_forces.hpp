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
  out.distance = dist;
  out.geometry = {h, kmath::sqrt(rstar * h), mi * mj / (mi + mj), -dot(vrel, n)};
  return true;
}

// Reduced quantities: sums then maxima.
enum PairSum { kSxx, kSyy, kSzz, kSyz, kSxz, kSxy, kElastic, kContacts, kDampingPower, kPairSums };
enum PairMax { kOverlapRatio, kFrequency2, kPairMaxes };
using PairStats = SumMax<kPairSums, kPairMaxes>;

template <class Space, class Law, class Vectors, class Scalars, class IntView, class Scatter>
struct PairForces {
  Law law;
  Cell cell;
  Vectors x, v;
  Scalars radius, mass;
  IntView offsets, neighbors;
  Scatter force;

  KOKKOS_INLINE_FUNCTION void operator()(int i, PairStats& acc) const {
    auto f = force.access();
    Vec3 fi{};
    for (int k = offsets(i); k < offsets(i + 1); ++k) {
      const int j = neighbors(k);
      PairState p;
      if (!touching_pair(cell, x, v, radius, mass, i, j, p)) continue;
      const auto nf = law.normal_force(p.geometry);
      const Vec3 fj = nf.force * p.normal;  // force on j from i
      fi = fi - fj;
      f(j, 0) += fj.x;
      f(j, 1) += fj.y;
      f(j, 2) += fj.z;
      // contact virial F ⊗ branch (symmetric for central forces)
      const double w = nf.force * p.distance;
      acc.sum[kSxx] += w * p.normal.x * p.normal.x;
      acc.sum[kSyy] += w * p.normal.y * p.normal.y;
      acc.sum[kSzz] += w * p.normal.z * p.normal.z;
      acc.sum[kSyz] += w * p.normal.y * p.normal.z;
      acc.sum[kSxz] += w * p.normal.x * p.normal.z;
      acc.sum[kSxy] += w * p.normal.x * p.normal.y;
      acc.sum[kElastic] += law.normal.energy(p.geometry);
      acc.sum[kContacts] += 1.0;
      acc.sum[kDampingPower] += (nf.force - nf.elastic) * p.geometry.overlap_rate;
      const double rmin = radius(i) < radius(j) ? radius(i) : radius(j);
      const double ratio = p.geometry.overlap / (2.0 * rmin);
      if (ratio > acc.max[kOverlapRatio]) acc.max[kOverlapRatio] = ratio;
      const double w2 = nf.stiffness / p.geometry.reduced_mass;
      if (w2 > acc.max[kFrequency2]) acc.max[kFrequency2] = w2;
    }
    f(i, 0) += fi.x;
    f(i, 1) += fi.y;
    f(i, 2) += fi.z;
  }
};

}  // namespace gs
