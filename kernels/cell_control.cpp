#include "grainstate/kernels/cell_control.hpp"

#include <cmath>

namespace gs {

CellMotion advance_cell(const CellControl& control, const CellMotion& now, const std::array<double, 6>& stress,
                        double affine_modulus, double dt) {
  const auto& L = now.length;
  const double V = L[0] * L[1] * L[2];
  CellMotion next;
  for (int a = 0; a < 3; ++a) {
    const AxisControl& ax = control.axis[a];
    double r = now.rate[a];
    if (ax.mode == AxisControl::Mode::Stress) {
      const double area = V / L[a];
      const double M = control.mass;
      const double k = V * affine_modulus / (L[a] * L[a]);
      const double eta = 2.0 * control.damping * std::sqrt(k * M);
      const double ldot = (r * L[a] + dt * area * (stress[a] - ax.value) / M) / (1.0 + dt * eta / M);
      r = ldot / L[a];
      const double cap = control.max_strain_rate;
      r = r > cap ? cap : (r < -cap ? -cap : r);
    } else {
      r = -ax.value;
    }
    next.rate[a] = r;
    next.length[a] = L[a] * (1.0 + r * dt);
  }
  return next;
}

}  // namespace gs
