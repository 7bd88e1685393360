#pragma once
#include <type_traits>
// The one owner of particle data on the device: a struct of Views. Kernels take the Views they need,
// never this struct.
#include <cstdint>

#include "grainstate/kernels/allocation.hpp"
#include "grainstate/kernels/compat.hpp"
#include "grainstate/kernels/state.hpp"

namespace gs {

template <class Space>
struct ParticleViews {
  using memory_space = typename Space::memory_space;
  using Vectors = Kokkos::View<double* [3], memory_space>;
  // Rows of four: three components and, in the fourth column, a copy of the particle's radius (x) or mass
  // (v), written once by upload() and moved with the row by permute(); the integrator writes columns 0-2
  // only. A row is then 32 aligned bytes, never split between cache lines, and the host pair loop reads a
  // partner's radius and mass with its position and velocity (one 256-bit load each; lane_memory.hpp).
  using Padded = Kokkos::View<double* [4], memory_space>;
  using Scalars = Kokkos::View<double*, memory_space>;
  static constexpr int kPad = 3;  // the column of x holding the radius, of v the mass

  Padded x, v;                // position | radius, velocity (fluctuation) | mass
  Vectors f;                  // net force
  Vectors omega, torque;      // angular velocity, net torque: allocated for frictional engines only
  Scalars radius, mass;
  Kokkos::View<std::int64_t*, memory_space> id;

  int size() const { return static_cast<int>(x.extent(0)); }

  explicit ParticleViews(int n = 0)
      : x("grainstate::x", n), v("grainstate::v", n), f("grainstate::f", n), radius("grainstate::radius", n),
        mass("grainstate::mass", n), id("grainstate::id", n) {}

  bool frictional() const { return omega.extent(0) > 0; }

  // Reorders the particles: new i = old perm(i) (a spatial sort), run by Exec. Forces and torques are not
  // carried: the engine sorts only between the drift and the next force evaluation, which recomputes them.
  template <class Exec = Space, class IntView>
  void permute(const IntView& perm) {
    permuted<Exec>(x, perm, "grainstate::x");
    permuted<Exec>(v, perm, "grainstate::v");
    if (frictional()) permuted<Exec>(omega, perm, "grainstate::omega");
    permuted<Exec>(radius, perm, "grainstate::radius");
    permuted<Exec>(mass, perm, "grainstate::mass");
    permuted<Exec>(id, perm, "grainstate::id");
  }

  // out(i) = in(perm(i)), row by row (a named functor: CUDA allows no device lambda inside a generic one).
  template <class V, class IntView>
  struct Permuted {
    V out, in;
    IntView perm;
    KOKKOS_INLINE_FUNCTION void operator()(int i) const {
      if constexpr (std::is_same<typename V::data_type, typename V::value_type*>::value) {
        out(i) = in(perm(i));
      } else {
        for (int c = 0; c < static_cast<int>(V::static_extent(1)); ++c) out(i, c) = in(perm(i), c);
      }
    }
  };
  template <class Exec, class V, class IntView>
  void permuted(V& a, const IntView& perm, const char* label) {
    V out(unset_on<Exec>(label), size());
    Kokkos::parallel_for("grainstate::sort", Kokkos::RangePolicy<Exec>(0, size()),
                         Permuted<V, IntView>{out, a, perm});
    a = out;
  }

  void upload(const ParticleData& p, bool frictional) {
    const int n = static_cast<int>(p.size());
    *this = ParticleViews(n);
    if (frictional) {
      omega = Vectors("grainstate::omega", n);
      torque = Vectors("grainstate::torque", n);
      if (p.angular_velocity.size() == p.size()) {
        auto ho = Kokkos::create_mirror_view(omega);
        for (int i = 0; i < n; ++i)
          for (int a = 0; a < 3; ++a) ho(i, a) = p.angular_velocity[i][a];
        Kokkos::deep_copy(omega, ho);
      }
    }
    auto hx = Kokkos::create_mirror_view(x);
    auto hv = Kokkos::create_mirror_view(v);
    auto hr = Kokkos::create_mirror_view(radius);
    auto hm = Kokkos::create_mirror_view(mass);
    auto hid = Kokkos::create_mirror_view(id);
    for (int i = 0; i < n; ++i) {
      for (int a = 0; a < 3; ++a) {
        hx(i, a) = p.position[i][a];
        hv(i, a) = p.velocity[i][a];
      }
      hx(i, kPad) = hr(i) = p.radius[i];
      hv(i, kPad) = hm(i) = p.mass[i];
      hid(i) = p.id[i];
    }
    Kokkos::deep_copy(x, hx);
    Kokkos::deep_copy(v, hv);
    Kokkos::deep_copy(radius, hr);
    Kokkos::deep_copy(mass, hm);
    Kokkos::deep_copy(id, hid);
  }

  void download(ParticleData& p) const {
    const int n = size();
    p.resize(n);
    auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), x);
    auto hv = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), v);
    auto hr = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), radius);
    auto hm = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), mass);
    auto hid = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), id);
    for (int i = 0; i < n; ++i) {
      for (int a = 0; a < 3; ++a) {
        p.position[i][a] = hx(i, a);
        p.velocity[i][a] = hv(i, a);
      }
      p.radius[i] = hr(i);
      p.mass[i] = hm(i);
      p.id[i] = hid(i);
    }
    p.angular_velocity.clear();
    if (frictional()) {
      auto ho = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), omega);
      p.angular_velocity.resize(n);
      for (int i = 0; i < n; ++i)
        for (int a = 0; a < 3; ++a) p.angular_velocity[i][a] = ho(i, a);
    }
  }
};

}  // namespace gs
