// LAMMPS data files (atom_style sphere) of a state, for running LAMMPS on the identical configuration.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "grainstate/io.hpp"

namespace gs {

void write_lammps_data(const std::string& path, const Snapshot& s) {
  const auto& p = s.state.particles;
  const auto& L = s.state.cell.length;
  // LAMMPS's box is static: the cell's affine flow is left out, which is refused once it is faster than the
  // motion the file does carry (an equilibrated state's residual cell rate is not).
  double affine = 0, fastest = 0;
  for (int a = 0; a < 3; ++a) affine = std::max(affine, std::fabs(s.state.cell.rate[a]) * L[a]);
  for (const auto& v : p.velocity) fastest = std::max(fastest, std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]));
  if (affine > fastest)
    throw IoError(fmt::format("cannot write '{}': the cell is deforming (affine velocity {:.3g} m/s across it, "
                              "faster than any bead's {:.3g} m/s); LAMMPS's static box would lose that flow",
                              path, affine, fastest));
  std::string out = fmt::format(
      "LAMMPS data file written by grainstate (atom_style sphere), step {}\n\n{} atoms\n1 atom types\n\n"
      "0 {:.17g} xlo xhi\n0 {:.17g} ylo yhi\n0 {:.17g} zlo zhi\n\nAtoms # sphere\n\n",
      s.state.step, p.size(), L[0], L[1], L[2]);
  // LAMMPS ids are the beads' own ids + 1: the same bead keeps its LAMMPS id in every export, whatever the
  // engine's memory order (spatial sorting reorders it).
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double d = 2.0 * p.radius[i];
    const double density = p.mass[i] / (M_PI / 6.0 * d * d * d);
    double x[3];
    for (int a = 0; a < 3; ++a) x[a] = p.position[i][a] - L[a] * std::floor(p.position[i][a] / L[a]);
    out += fmt::format("{} 1 {:.17g} {:.17g} {:.17g} {:.17g} {:.17g}\n", p.id[i] + 1, d, density, x[0], x[1], x[2]);
  }
  out += "\nVelocities\n\n";
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto& v = p.velocity[i];
    const Vec3d w = p.angular_velocity.size() == p.size() ? p.angular_velocity[i] : Vec3d{0, 0, 0};
    out += fmt::format("{} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g}\n", p.id[i] + 1, v[0], v[1], v[2], w[0],
                       w[1], w[2]);
  }
  write_text_file(path, out);
}

}  // namespace gs
