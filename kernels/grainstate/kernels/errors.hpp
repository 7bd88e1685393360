#pragma once
// Errors the kernels raise on the host side of a launch.
#include <stdexcept>

namespace gs {

// A state the simulation itself runs into, not bad input and not a bug: e.g. a cell squeezed below twice
// the interaction range. The CLI reports it like a blow-up (exit code 2).
struct SimulationError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace gs
