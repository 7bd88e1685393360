#pragma once
// View allocations whose initialisation runs on a given execution space, so that work run on Serial for an
// OpenMP engine (a list build on a team of one, engine_impl.hpp) does not launch the OpenMP pool to zero
// its Views.
#include <Kokkos_Core.hpp>
#include <string>

namespace gs {

// Zeroed by Exec.
template <class Exec>
auto zeroed_on(const char* label) {
  return Kokkos::view_alloc(Exec(), std::string(label));
}

// Left unset (the caller writes every entry before any is read), on Exec's instance.
template <class Exec>
auto unset_on(const char* label) {
  return Kokkos::view_alloc(Exec(), Kokkos::WithoutInitializing, std::string(label));
}

}  // namespace gs
