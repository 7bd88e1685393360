// Throughput of the frictionless engine on dense packings: particle-steps per second and bytes per
// particle, for 4k, 32k and 256k beads, on the serial backend (1 thread) and OpenMP (all threads).
//
//   build/bin/bench_dense_steps [--steps N] [--sizes 4096,32768,262144] [--backends serial,openmp] [--friction MU]
//                               [--lammps DIR] [--sort N] [--packing FILE.h5]
//
// --lammps DIR also writes each size's packing as DIR/packing_<N>.data (LAMMPS atom_style sphere), so that
// bench/lammps_side_by_side.sh times LAMMPS on the identical configuration. --sort N reorders the
// particles spatially every N list builds (EngineConfig::sort_interval). --packing FILE.h5 reads the base
// packing from FILE.h5 when it exists and otherwise prepares it and writes it there (saves the 42000
// preparation steps when comparing builds).
//
// The packing: a 16^3 simple-cubic lattice (spacing 1.6 d, jitter 0.2 d) compressed at constant strain
// rate to Phi = 0.645 over 40000 steps of 2e-8 s and relaxed 2000 steps (the protocol of the LAMMPS
// reference run, shared/lammps/in.dense_hertz_mindlin), then tiled periodically (2^3 copies: 32k, 4^3: 256k). Tiling a
// periodic packing gives the same local structure at every size, so the numbers compare like for like.
#include <Kokkos_Core.hpp>
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "grainstate/initial.hpp"
#include "grainstate/io.hpp"
#include "grainstate/kernels/engine.hpp"

namespace {

constexpr double kD = 1e-3, kRho = 2500, kDt = 2e-8;

double g_friction = 0.0;  // --friction MU: time the Hertz-Mindlin engine instead
int g_sort = 0;           // --sort N: spatial sort every N list builds

gs::EngineConfig base_config(const std::string& backend) {
  gs::EngineConfig c;
  c.backend = backend;
  c.material.friction = g_friction;
  c.sort_interval = g_sort;
  c.skin = 0.1 * kD;
  c.time_step = kDt;
  c.material.damping_ratio = 0.5;
  for (auto& a : c.cell.axis) a = {gs::AxisControl::Mode::StrainRate, 0.0};
  return c;
}

gs::State lattice_packing() {
  const int n = 16;
  const double s = 1.6 * kD;
  gs::Random rng(4321);
  gs::State st;
  st.particles.resize(n * n * n);
  st.cell.length = {n * s, n * s, n * s};
  int k = 0;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x, ++k) {
        st.particles.id[k] = k;
        st.particles.radius[k] = kD / 2;
        st.particles.mass[k] = kRho * M_PI * kD * kD * kD / 6;
        st.particles.position[k] = {(x + 0.5) * s + 0.2 * kD * (2 * rng.uniform() - 1),
                                    (y + 0.5) * s + 0.2 * kD * (2 * rng.uniform() - 1),
                                    (z + 0.5) * s + 0.2 * kD * (2 * rng.uniform() - 1)};
        st.particles.velocity[k] = {0, 0, 0};
      }
  const double phi0 = st.particles.size() * M_PI * kD * kD * kD / 6 / st.cell.volume();
  const double ratio = std::cbrt(phi0 / 0.645);
  auto c = base_config("default");
  for (auto& a : c.cell.axis) a = {gs::AxisControl::Mode::StrainRate, -std::log(ratio) / (40000 * kDt)};
  auto e = gs::make_engine(st, c);
  e->advance(40000);
  for (auto& a : c.cell.axis) a = {gs::AxisControl::Mode::StrainRate, 0.0};
  e->set_cell_control(c.cell);
  e->advance(2000);
  return e->state();
}

gs::State tile(const gs::State& s, int m) {
  gs::State t = s;
  const std::size_t n = s.particles.size();
  t.particles.resize(n * m * m * m);
  std::size_t k = 0;
  for (int z = 0; z < m; ++z)
    for (int y = 0; y < m; ++y)
      for (int x = 0; x < m; ++x)
        for (std::size_t i = 0; i < n; ++i, ++k) {
          t.particles.id[k] = static_cast<std::int64_t>(k);
          t.particles.radius[k] = s.particles.radius[i];
          t.particles.mass[k] = s.particles.mass[i];
          t.particles.velocity[k] = s.particles.velocity[i];
          const int off[3] = {x, y, z};
          for (int a = 0; a < 3; ++a)
            t.particles.position[k][a] = s.particles.position[i][a] + off[a] * s.cell.length[a];
        }
  for (int a = 0; a < 3; ++a) t.cell.length[a] = s.cell.length[a] * m;
  return t;
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string p; std::getline(ss, p, ',');) out.push_back(p);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  setenv("OMP_PROC_BIND", "spread", 0);
  setenv("OMP_PLACES", "threads", 0);
  Kokkos::ScopeGuard guard(argc, argv);
  long steps = 1000;
  std::vector<std::string> sizes = {"4096", "32768", "262144"}, backends = gs::available_backends();
  std::string lammps_dir, packing_file;
  for (int i = 1; i + 1 < argc; ++i) {
    if (!std::strcmp(argv[i], "--steps")) steps = std::atol(argv[++i]);
    else if (!std::strcmp(argv[i], "--sizes")) sizes = split(argv[++i]);
    else if (!std::strcmp(argv[i], "--backends")) backends = split(argv[++i]);
    else if (!std::strcmp(argv[i], "--friction")) g_friction = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--lammps")) lammps_dir = argv[++i];
    else if (!std::strcmp(argv[i], "--sort")) g_sort = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--packing")) packing_file = argv[++i];
  }
  const double mu = g_friction;
  gs::State base;
  if (!packing_file.empty() && std::filesystem::exists(packing_file)) {
    base = gs::read_state(packing_file).state;
    fmt::print(stderr, "read the base packing from {}\n", packing_file);
  } else {
    fmt::print(stderr, "preparing the dense 4096-bead packing (42000 steps)...\n");
    g_friction = 0.0;  // the packing is prepared frictionless either way
    base = lattice_packing();
    g_friction = mu;
    if (!packing_file.empty()) {
      gs::Snapshot snap;
      snap.state = base;
      gs::write_state(packing_file, snap, {});
    }
  }
  fmt::print("{} engine (mu = {})\n\n", mu > 0 ? "Hertz-Mindlin" : "frictionless Hertz", mu);
  fmt::print("| beads | backend | threads | steps | contacts/bead | rebuilds | rebuild share | particle-steps/s | bytes/bead |\n");
  fmt::print("|---:|---|---:|---:|---:|---:|---:|---:|---:|\n");
  for (const auto& sz : sizes) {
    const int m = static_cast<int>(std::lround(std::cbrt(std::stod(sz) / base.particles.size())));
    const auto st = tile(base, std::max(1, m));
    if (!lammps_dir.empty()) {
      gs::Snapshot snap;
      snap.state = st;
      gs::write_lammps_data(fmt::format("{}/packing_{}.data", lammps_dir, st.particles.size()), snap);
    }
    for (const auto& b : backends) {
      auto e = gs::make_engine(st, base_config(b));
      e->advance(20);  // warm-up
      const int r0 = e->report().rebuilds;
      const double nb0 = e->neighbor_seconds();
      const auto t0 = std::chrono::steady_clock::now();
      e->advance(steps);
      const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const double n = static_cast<double>(st.particles.size());
      fmt::print("| {} | {} | {} | {} | {:.2f} | {} | {:.1f} % | {:.3g} | {:.0f} |\n", st.particles.size(), b,
                 e->concurrency(), steps, e->report().contacts / n, e->report().rebuilds - r0,
                 100 * (e->neighbor_seconds() - nb0) / sec, n * steps / sec, e->device_bytes() / n);
    }
  }
  return 0;
}
