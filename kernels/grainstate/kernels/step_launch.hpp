#pragma once
// How an engine's time loop launches its reductions on a host backend (host_team.hpp), and on how many threads.

namespace gs {

enum class StepLaunch {
  Session,    // the steps between two list builds in one launch (the default)
  PerKernel,  // a launch per reduction (Kokkos Tools see every kernel by its name)
};

enum class StepThreads {
  All,      // every session's team is every thread of the backend (the default)
  Fastest,  // the team size that the engine measures to be fastest, re-measured as it runs (thread_choice.hpp)
};

}  // namespace gs
