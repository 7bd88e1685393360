// Memory bandwidth of this machine: the STREAM triad (stream_triad.hpp) on 1 .. T OpenMP threads.
//
//   build/bin/stream_triad [--mib M] [--repeats R] [--threads T]
//
// M (default 256): MiB per array (three arrays; keep 3 M well above the last-level cache). R (default 10):
// timed passes, after one that touches the pages; the best and the median are printed. T (default: all
// OpenMP threads).
#include <fmt/format.h>

#include <cstdlib>
#include <cstring>

#include "stream_triad.hpp"

int main(int argc, char** argv) {
  std::size_t mib = 256;
  int repeats = 10, threads = 1;
#ifdef _OPENMP
  threads = omp_get_max_threads();
#endif
  for (int i = 1; i + 1 < argc; ++i) {
    if (!std::strcmp(argv[i], "--mib")) mib = std::strtoul(argv[++i], nullptr, 10);
    else if (!std::strcmp(argv[i], "--repeats")) repeats = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--threads")) threads = std::atoi(argv[++i]);
  }
  if (mib == 0 || repeats < 1 || threads < 1) {
    fmt::print(stderr, "stream_triad: --mib, --repeats and --threads must be positive\n");
    return 1;
  }
  const std::size_t n = mib * 1024 * 1024 / sizeof(double);
  fmt::print("| threads | arrays | best GB/s | median GB/s |\n|---:|---:|---:|---:|\n");
  for (int t = 1; t <= threads; ++t) {
    const auto r = gs::bench::stream_triad(n, t, repeats);
    fmt::print("| {} | 3 x {} MiB | {:.1f} | {:.1f} |\n", t, mib, r.best_gbps, r.median_gbps);
  }
  return 0;
}
