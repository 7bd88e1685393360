#pragma once
// The STREAM triad a(i) = b(i) + q c(i) over three arrays of doubles, with OpenMP threads: the memory
// bandwidth a streaming loop reaches, in GB/s (10^9 bytes/s), counting 24 bytes per element (two reads, one
// write; STREAM's convention, which leaves out the write-allocate read of a). The arrays are first touched by
// the threads that stream them (static schedule), so each thread's pages are near it.
#include <algorithm>
#include <chrono>
#include <cstddef>
#include <memory>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace gs::bench {

struct TriadResult {
  double best_gbps = 0;  // best of the repeats
  double median_gbps = 0;
  int threads = 1;
  std::size_t bytes = 0;  // the three arrays together
};

inline TriadResult stream_triad(std::size_t elements, int threads, int repeats) {
  // allocated, not yet touched
  const std::unique_ptr<double[]> a(new double[elements]), b(new double[elements]), c(new double[elements]);
  double* pa = a.get();
  double* pb = b.get();
  double* pc = c.get();
  const long n = static_cast<long>(elements);
#pragma omp parallel for schedule(static) num_threads(threads)
  for (long i = 0; i < n; ++i) {
    pa[i] = 0.0;
    pb[i] = 1.0;
    pc[i] = 2.0;
  }
  const double q = 3.0;
  std::vector<double> gbps;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
#pragma omp parallel for schedule(static) num_threads(threads)
    for (long i = 0; i < n; ++i) pa[i] = pb[i] + q * pc[i];
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    gbps.push_back(24.0 * static_cast<double>(n) / s * 1e-9);
  }
  TriadResult t;
  std::sort(gbps.begin(), gbps.end());
  t.best_gbps = gbps.back();
  t.median_gbps = gbps[gbps.size() / 2];
  t.threads = threads;
  t.bytes = 3 * elements * sizeof(double);
  // the result is read, so that the loop is not dropped
  if (pa[n / 2] != 7.0) t.best_gbps = -1;
  return t;
}

}  // namespace gs::bench
