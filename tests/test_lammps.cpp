// Agreement with LAMMPS on the identical configuration: grainstate writes a LAMMPS data file, LAMMPS
// (pair_style granular, hertz/material, tangential mindlin, no damping) evaluates the forces at step 0, and
// every bead's net force matches ours to 1e-10 relative. Skipped when no `lmp` was found at configure time
// (tools/provision.sh installs Debian's lammps).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "grainstate/initial.hpp"
#include "grainstate/io.hpp"
#include "grainstate/kernels/engine.hpp"
#include "testing_paths.hpp"
#include "testing_samples.hpp"

namespace {

namespace fs = std::filesystem;

// LAMMPS dump (custom id fx fy fz, sorted by id) -> forces by LAMMPS id - 1.
std::vector<gs::Vec3d> read_dump_forces(const fs::path& path, std::size_t n) {
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line) && line.rfind("ITEM: ATOMS", 0) != 0) {
  }
  std::vector<gs::Vec3d> f(n);
  for (std::size_t k = 0; k < n; ++k) {
    long id;
    gs::Vec3d v;
    in >> id >> v[0] >> v[1] >> v[2];
    if (!in || id < 1 || static_cast<std::size_t>(id) > n) return {};
    f[id - 1] = v;
  }
  return f;
}

TEST(Lammps, ForcesAgreeOnTheFirstStep) {
#ifndef GRAINSTATE_LMP
  GTEST_SKIP() << "no LAMMPS executable (lmp) found when configuring";
#else
  const fs::path dir = gs::testing::scratch_path("gs_lammps_forces");
  fs::remove_all(dir);
  fs::create_directories(dir);
  // a squeezed gas: many overlapping pairs of unequal overlap, polydisperse radii
  gs::SampleParams sp;
  sp.particles = 600;
  sp.solid_fraction = 0.33;
  sp.polydispersity = 0.2;
  sp.seed = 11;
  gs::State s = gs::testing::squeezed_gas(sp, 0.86);
  for (auto& v : s.particles.velocity) v = {0, 0, 0};
  // ids in reverse index order: the data file must carry the beads' ids, not their places in memory
  const std::size_t n = s.particles.size();
  for (std::size_t i = 0; i < n; ++i) s.particles.id[i] = static_cast<std::int64_t>(n - 1 - i);
  gs::Snapshot snap;
  snap.state = s;
  gs::write_lammps_data((dir / "config.data").string(), snap);

  const double E = gs::testing::kYoung, nu = gs::testing::kPoisson, mu = 0.3;
  std::ostringstream material;
  material.precision(17);
  material << " -var E " << E << " -var nu " << nu << " -var mu " << mu;
  const std::string cmd = std::string(GRAINSTATE_LMP) + " -in " + GRAINSTATE_SOURCE_DIR + "/bench/lammps/in.forces" +
                          " -var data " + (dir / "config.data").string() + " -var dump " + (dir / "forces.dump").string() +
                          material.str() + " -log none -screen none";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const auto lmp = read_dump_forces(dir / "forces.dump", s.particles.size());
  ASSERT_EQ(lmp.size(), s.particles.size()) << "unreadable dump " << (dir / "forces.dump");

  gs::EngineConfig c;
  c.material = {E, nu, 0.0, mu};
  c.skin = 1e-4;
  c.time_step = 1e-8;
  for (auto& a : c.cell.axis) a = {gs::AxisControl::Mode::StrainRate, 0.0};
  auto e = gs::make_engine(s, c);
  const auto ours = e->snapshot();
  ASSERT_GT(ours.contacts.size(), s.particles.size()) << "the test needs a dense contact network";
  double fmean = 0;
  for (const auto& f : lmp) fmean += std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]) / lmp.size();
  double worst = 0;
  for (std::size_t i = 0; i < ours.force.size(); ++i) {
    const auto& l = lmp[static_cast<std::size_t>(ours.state.particles.id[i])];  // LAMMPS id = our id + 1
    const double mag = std::sqrt(l[0] * l[0] + l[1] * l[1] + l[2] * l[2]);
    double diff = 0;
    for (int a = 0; a < 3; ++a) diff = std::max(diff, std::fabs(ours.force[i][a] - l[a]));
    worst = std::max(worst, diff / std::max(mag, 1e-3 * fmean));
  }
  std::printf("[ info ] %zu beads, %zu contacts: largest relative force difference %.2e\n", lmp.size(),
              ours.contacts.size(), worst);
  EXPECT_LE(worst, 1e-10);
  fs::remove_all(dir);
#endif
}

}  // namespace

namespace {

// The data file: header counts and box, one Atoms line per bead (diameter, density giving the bead's mass),
// velocities; a deforming cell is refused (LAMMPS velocities would lack the affine flow), nothing written.
TEST(Lammps, DataFileHoldsTheStateAndRefusesADeformingCell) {
  const fs::path dir = gs::testing::scratch_path("gs_lammps_data");
  fs::remove_all(dir);
  fs::create_directories(dir);
  gs::SampleParams sp;
  sp.particles = 20;
  sp.seed = 4;
  gs::Snapshot snap;
  snap.state = gs::make_granular_gas(sp);
  gs::write_lammps_data((dir / "a.data").string(), snap);
  std::ifstream in(dir / "a.data");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  EXPECT_NE(text.find("20 atoms"), std::string::npos);
  EXPECT_NE(text.find("Atoms # sphere"), std::string::npos);
  EXPECT_NE(text.find("Velocities"), std::string::npos);
  std::istringstream lines(text.substr(text.find("Atoms # sphere") + 15));
  long id, type;
  double d, rho, x, y, z;
  lines >> id >> type >> d >> rho >> x >> y >> z;
  const auto& p = snap.state.particles;
  EXPECT_EQ(id, p.id[0] + 1);
  EXPECT_NEAR(d, 2 * p.radius[0], 1e-15);
  EXPECT_NEAR(rho * M_PI / 6 * d * d * d, p.mass[0], 1e-12 * p.mass[0]);
  snap.state.cell.rate = {0, 0, 1.0};
  EXPECT_THROW(gs::write_lammps_data((dir / "b.data").string(), snap), gs::IoError);
  EXPECT_FALSE(fs::exists(dir / "b.data"));
  fs::remove_all(dir);
}

}  // namespace
