#pragma once
// Contact fabric and the distribution of normal forces, over the force-carrying backbone contacts.
#include <array>
#include <vector>

#include "grainstate/analysis/coordination.hpp"
#include "grainstate/kernels/state.hpp"

namespace gs::analysis {

using Tensor3 = std::array<std::array<double, 3>, 3>;

struct Fabric {
  int contacts = 0;
  Tensor3 tensor{};          // <n n>, trace 1
  Tensor3 force_weighted{};  // sum F_N n n / sum F_N
  double chi = 0;            // <3 cos^2 theta - 1>, theta from axis 3 (= 3 <n_3^2> - 1)
  double chi_force = 0;      // the same, force-weighted
};
Fabric fabric(const Snapshot& s, const Backbone& b);

// Histogram of F_N / <F_N>: bins [k w, (k+1) w) for k < bins; `above` counts the rest.
struct ForceHistogram {
  double bin_width = 0.1;
  std::vector<int> counts;
  int above = 0;
  double mean_force = 0;  // N
};
ForceHistogram force_histogram(const Snapshot& s, const Backbone& b, double bin_width = 0.1, int bins = 60);

}  // namespace gs::analysis
