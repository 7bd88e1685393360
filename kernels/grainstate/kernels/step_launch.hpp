#pragma once
// How an engine's time loop launches its reductions on a host backend (host_team.hpp).

namespace gs {

enum class StepLaunch {
  Session,    // the steps between two list builds in one launch (the default)
  PerKernel,  // a launch per reduction (Kokkos Tools see every kernel by its name)
};

}  // namespace gs
