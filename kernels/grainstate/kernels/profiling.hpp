#pragma once
// A Kokkos Tools profiling region open for the lifetime of the object: closed on every way out of the scope,
// an exception included.
#include <Kokkos_Core.hpp>
#include <string>

namespace gs {

class ScopedRegion {
 public:
  explicit ScopedRegion(const std::string& label) { Kokkos::Profiling::pushRegion(label); }
  ~ScopedRegion() { Kokkos::Profiling::popRegion(); }
  ScopedRegion(const ScopedRegion&) = delete;
  ScopedRegion& operator=(const ScopedRegion&) = delete;
};

}  // namespace gs
