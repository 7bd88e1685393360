// Built and run by tools/kokkos.sh after it installs a Kokkos: a default-constructed View must carry an empty,
// untracked reference count and go out of scope cleanly. GCC 12 miscompiles the mdspan-based View of Kokkos'
// development branch of June 2025 (the View of Kokkos 5): the count's word is 0, and the destructor crashes
// (docs/performance.md, "Kokkos versions and the CUDA build"). Exit 0: the View is sound.
#include <Kokkos_Core.hpp>

#include <cstdio>

int main(int argc, char** argv) {
  Kokkos::ScopeGuard guard(argc, argv);
  {
    const Kokkos::View<int*, Kokkos::HostSpace> empty;
    if (empty.use_count() != 0 || empty.data() != nullptr) {
      std::fprintf(stderr, "a default-constructed View is not empty\n");
      return 1;
    }
  }  // the destructor of a miscompiled View crashes here
  const Kokkos::View<int*, Kokkos::HostSpace> v("canary", 4);
  return v.use_count() == 1 ? 0 : 1;
}
