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

namespace {
double cell_force(const CellControl& control, const CellMotion& now, const std::array<double, 6>& virial,
                  const FireCell& cell, int a) {
  const auto& L = now.length;
  return (virial[a] - control.axis[a].value * L[0] * L[1] * L[2]) / cell.length;
}
}  // namespace

FireSums fire_cell_sums(const CellControl& control, const CellMotion& now, const std::array<double, 6>& virial,
                        const FireCell& cell) {
  FireSums s;
  for (int a = 0; a < 3; ++a) {
    if (control.axis[a].mode != AxisControl::Mode::Stress) continue;
    const double G = cell_force(control, now, virial, cell, a);
    const double u = cell.length * now.rate[a];
    s.power += G * u;
    s.force2 += G * G;
    s.velocity2 += u * u;
    s.velocity_force += u * G / cell.mass;
    s.accel2 += G * G / (cell.mass * cell.mass);
  }
  return s;
}

CellMotion fire_cell_move(const CellControl& control, const CellMotion& now, const std::array<double, 6>& virial,
                          const FireCell& cell, const FireMove& move) {
  CellMotion next;
  const double ell = cell.length;
  for (int a = 0; a < 3; ++a) {
    const double L = now.length[a];
    if (control.axis[a].mode != AxisControl::Mode::Stress) {
      next.rate[a] = -control.axis[a].value;
      next.length[a] = L * (1.0 + next.rate[a] * move.dt);
      continue;
    }
    const double G = cell_force(control, now, virial, cell, a);
    double u = move.keep * ell * now.rate[a] + move.dt * G / cell.mass;
    u = move.mix_v * u + move.mix_f * G;
    double r = u / ell;
    const double cap = control.max_strain_rate;
    r = r > cap ? cap : (r < -cap ? -cap : r);
    next.rate[a] = r;
    next.length[a] = L * std::exp(move.dt * r - move.back * now.rate[a]);
  }
  return next;
}

CellMotion fire_cell_back(const CellControl& control, const CellMotion& now, double back) {
  CellMotion next;
  for (int a = 0; a < 3; ++a) {
    const bool stress = control.axis[a].mode == AxisControl::Mode::Stress;
    next.rate[a] = stress ? -now.rate[a] : 0.0;
    next.length[a] = stress ? now.length[a] * std::exp(-back * now.rate[a]) : now.length[a];
  }
  return next;
}

}  // namespace gs
