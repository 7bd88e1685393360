// What a reduction costs on the host backends beside its work: the engine's reduce_items (reducers.hpp) of
// a trivial per-item value over one item per thread, launched by itself and posted to a step session
// (host_team.hpp), in microseconds per reduction.
//
//   build/bin/bench_launch_overhead [--reductions N]      # N (default 200000) per measurement
//
// Run it with OMP_NUM_THREADS=1 and 2 to compare thread counts; each line is the best of three.
#include <Kokkos_Core.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>

#include "grainstate/kernels/reducers.hpp"

namespace {

struct Item {
  KOKKOS_INLINE_FUNCTION void operator()(int c, double& v) const { v = v < c ? c : v; }
};

template <class Space>
double microseconds_per_reduction(gs::StepLaunch launch, long reductions) {
  gs::StepSession<Space> session(launch);
  gs::PartialValues<double> partials;
  const int items = Space().concurrency();
  gs::reserve_items(partials, items);  // a session allocates nothing (host_team.hpp)
  double best = 1e300, sink = 0;
  for (int repeat = 0; repeat < 3; ++repeat) {
    const auto t0 = std::chrono::steady_clock::now();
    session.run("bench::session", [&] {
      for (long k = 0; k < reductions; ++k) {
        double v = 0;
        gs::reduce_items(session, "bench::reduction", items, Item{}, v, partials);
        sink += v;
      }
    });
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  if (sink < 0) fmt::print("{}\n", sink);
  return best / reductions * 1e6;
}

template <class Space>
void report(const char* name, long reductions) {
  fmt::print("| {} | {} | {:.3f} | {:.3f} |\n", name, Space().concurrency(),
             microseconds_per_reduction<Space>(gs::StepLaunch::PerKernel, reductions),
             microseconds_per_reduction<Space>(gs::StepLaunch::Session, reductions));
}

}  // namespace

int main(int argc, char** argv) {
  setenv("OMP_PROC_BIND", "spread", 0);
  setenv("OMP_PLACES", "threads", 0);
  Kokkos::ScopeGuard guard(argc, argv);
  long reductions = 200000;
  for (int i = 1; i + 1 < argc; ++i)
    if (!std::strcmp(argv[i], "--reductions")) reductions = std::atol(argv[++i]);
  if (reductions < 1) {
    fmt::print(stderr, "bench_launch_overhead: --reductions must be positive\n");
    return 1;
  }
  fmt::print("| backend | threads | µs per reduction, a launch each | µs per reduction, in a session |\n");
  fmt::print("|---|---:|---:|---:|\n");
#ifdef KOKKOS_ENABLE_SERIAL
  report<Kokkos::Serial>("serial", reductions);
#endif
#ifdef KOKKOS_ENABLE_OPENMP
  report<Kokkos::OpenMP>("openmp", reductions);
#endif
  return 0;
}
