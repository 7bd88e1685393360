#pragma once
// A Kokkos Tools profiling region open for the lifetime of the object: closed on every way out of the scope,
// an exception included. `open` false: no region. Code that may run inside a step session (host_team.hpp) opens
// none there: Kokkos 4 and later fence at every region while a tool is loaded, and a fence inside the session's
// own launch waits for that launch, for ever.
#include <Kokkos_Core.hpp>
#include <string>

namespace gs {

class ScopedRegion {
 public:
  explicit ScopedRegion(const std::string& label, bool open = true) : open_(open) {
    if (open_) Kokkos::Profiling::pushRegion(label);
  }
  ~ScopedRegion() {
    if (open_) Kokkos::Profiling::popRegion();
  }
  ScopedRegion(const ScopedRegion&) = delete;
  ScopedRegion& operator=(const ScopedRegion&) = delete;

 private:
  bool open_;
};

}  // namespace gs
