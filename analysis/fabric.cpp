#include "grainstate/analysis/fabric.hpp"

#include <cmath>

namespace gs::analysis {

Fabric fabric(const Snapshot& s, const Backbone& b) {
  Fabric f;
  double fsum = 0;
  for (std::size_t c = 0; c < s.contacts.size(); ++c) {
    if (!b.active_contact[c]) continue;
    const auto& k = s.contacts[c];
    const double d = std::sqrt(k.branch[0] * k.branch[0] + k.branch[1] * k.branch[1] + k.branch[2] * k.branch[2]);
    for (int x = 0; x < 3; ++x)
      for (int y = 0; y < 3; ++y) {
        const double nn = k.branch[x] * k.branch[y] / (d * d);
        f.tensor[x][y] += nn;
        f.force_weighted[x][y] += k.normal_force * nn;
      }
    fsum += k.normal_force;
    ++f.contacts;
  }
  if (f.contacts == 0) return f;
  for (int x = 0; x < 3; ++x)
    for (int y = 0; y < 3; ++y) {
      f.tensor[x][y] /= f.contacts;
      f.force_weighted[x][y] = fsum > 0 ? f.force_weighted[x][y] / fsum : 0.0;
    }
  f.chi = 3.0 * f.tensor[2][2] - 1.0;
  f.chi_force = 3.0 * f.force_weighted[2][2] - 1.0;
  return f;
}

ForceHistogram force_histogram(const Snapshot& s, const Backbone& b, double bin_width, int bins) {
  ForceHistogram h;
  h.bin_width = bin_width;
  h.counts.assign(bins, 0);
  double sum = 0;
  int n = 0;
  for (std::size_t c = 0; c < s.contacts.size(); ++c)
    if (b.active_contact[c]) {
      sum += s.contacts[c].normal_force;
      ++n;
    }
  if (n == 0) return h;
  h.mean_force = sum / n;
  for (std::size_t c = 0; c < s.contacts.size(); ++c) {
    if (!b.active_contact[c]) continue;
    const auto k = static_cast<long>(std::floor(s.contacts[c].normal_force / h.mean_force / bin_width));
    if (k >= 0 && k < bins) ++h.counts[k];
    else ++h.above;
  }
  return h;
}

}  // namespace gs::analysis
