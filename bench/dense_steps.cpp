// Throughput of the engines on dense packings: particle-steps per second, memory traffic and bytes per
// particle, for 4k, 32k and 256k beads, on the serial backend (1 thread) and OpenMP (all threads).
//
//   build/bin/bench_dense_steps [--steps N] [--sizes 4096,32768,262144] [--backends serial,openmp] [--friction MU]
//                               [--lammps DIR] [--sort N] [--packing FILE.h5] [--triad-mib M] [--profile]
//                               [--launch session|per-kernel]
//
// --lammps DIR also writes each size's packing as DIR/packing_<N>.data (LAMMPS atom_style sphere), so that
// bench/lammps_side_by_side.sh times LAMMPS on the identical configuration. --sort N reorders the
// particles spatially every N list builds (EngineConfig::sort_interval). --packing FILE.h5 reads the base
// packing from FILE.h5 when it exists and otherwise prepares it and writes it there (saves the 42000
// preparation steps when comparing builds).
//
// The first line names the CPU and the kernels' fast path (build_features()). Memory traffic: the bytes a
// step moves per bead (step_traffic(), from the Views' row sizes and the list's slots per bead at the end of
// the run), the rate that makes at the measured throughput, and its fraction of the STREAM triad's best on
// as many threads (stream_triad.hpp; 3 arrays of M MiB, default 256; --triad-mib 0 skips it). "per
// CPU-second": particle-steps per second of the process's CPU time (a one-thread run's throughput without
// the time it waited for a shared core; with threads, their waits at barriers count).
// --profile adds a table of where the step time goes: the three step kernels (kick + drift, pair loop,
// gather + second kick), timed by Kokkos Tools callbacks, the list rebuilds (Engine::neighbor_seconds), and
// the rest (the host's cell dynamics, launch and reduction overheads). It times a launch per reduction
// (`--launch per-kernel`, whatever --launch says), since the Kokkos Tools see a session as one launch. --launch sets
// EngineConfig::launch (host_team.hpp; default: session).
//
// The packing: a 16^3 simple-cubic lattice (spacing 1.6 d, jitter 0.2 d) compressed at constant strain
// rate to Phi = 0.645 over 40000 steps of 2e-8 s and relaxed 2000 steps (the protocol of the LAMMPS
// reference run, shared/lammps/in.dense_hertz_mindlin), then tiled periodically (2^3 copies: 32k, 4^3: 256k). Tiling a
// periodic packing gives the same local structure at every size, so the numbers compare like for like.
#include <Kokkos_Core.hpp>
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <cstring>
#include <filesystem>
#include <map>
#include <sstream>

#include "grainstate/initial.hpp"
#include "grainstate/io.hpp"
#include "grainstate/kernels/build_features.hpp"
#include "grainstate/kernels/engine.hpp"
#include "stream_triad.hpp"

namespace {

constexpr double kD = 1e-3, kRho = 2500, kDt = 2e-8;

double g_friction = 0.0;  // --friction MU: time the Hertz-Mindlin engine instead
int g_sort = 0;           // --sort N: spatial sort every N list builds
gs::StepLaunch g_launch = gs::StepLaunch::Session;  // --launch per-kernel: a launch per reduction

gs::EngineConfig base_config(const std::string& backend) {
  gs::EngineConfig c;
  c.backend = backend;
  c.material.friction = g_friction;
  c.sort_interval = g_sort;
  c.launch = g_launch;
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

// CPU seconds used by this process (all its threads), and by the calling thread: on a shared machine a
// one-thread run's throughput per CPU second leaves out the time the thread waited for the core.
double cpu_seconds(clockid_t clock) {
  timespec t{};
  clock_gettime(clock, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}
double process_cpu_seconds() { return cpu_seconds(CLOCK_PROCESS_CPUTIME_ID); }

// Wall and calling-thread CPU seconds spent in each kernel (by label) while registered: Kokkos Tools
// callbacks, in-process (the thread that launches runs a share of every host kernel).
namespace kernel_clock {
using Clock = std::chrono::steady_clock;
struct Times {
  double wall = 0, cpu = 0;
};
struct Open {
  std::string name;
  Clock::time_point wall;
  double cpu;
};
std::map<std::string, Times> seconds;
std::map<std::uint64_t, Open> open;
std::uint64_t next_id = 0;
void begin(const char* name, std::uint32_t, std::uint64_t* id) {
  *id = next_id++;
  open[*id] = {name, Clock::now(), cpu_seconds(CLOCK_THREAD_CPUTIME_ID)};
}
void end(std::uint64_t id) {
  const auto it = open.find(id);
  if (it == open.end()) return;
  Times& t = seconds[it->second.name];
  t.wall += std::chrono::duration<double>(Clock::now() - it->second.wall).count();
  t.cpu += cpu_seconds(CLOCK_THREAD_CPUTIME_ID) - it->second.cpu;
  open.erase(it);
}
void set_callbacks(void (*b)(const char*, std::uint32_t, std::uint64_t*), void (*e)(std::uint64_t)) {
  namespace kt = Kokkos::Tools::Experimental;
  kt::set_begin_parallel_for_callback(b);
  kt::set_begin_parallel_reduce_callback(b);
  kt::set_begin_parallel_scan_callback(b);
  kt::set_end_parallel_for_callback(e);
  kt::set_end_parallel_reduce_callback(e);
  kt::set_end_parallel_scan_callback(e);
}
void start() {
  seconds.clear();
  set_callbacks(begin, end);
}
void stop() { set_callbacks(nullptr, nullptr); }
Times prefixed(const std::string& prefix) {
  Times t;
  for (const auto& [name, s] : seconds)
    if (name.rfind(prefix, 0) == 0) {
      t.wall += s.wall;
      t.cpu += s.cpu;
    }
  return t;
}
}  // namespace kernel_clock

struct Options {
  long steps = 1000;
  std::size_t triad_mib = 256;
  bool profile = false;
  std::string lammps_dir;
};
// What the runs found besides their table rows.
struct Findings {
  std::map<int, double> triad;  // the STREAM triad's best GB/s by thread count
  std::string profile_rows;     // the --profile table's rows, printed after the throughput table
};

// The STREAM triad's best on `threads` threads, measured once per thread count (0: not measured).
double triad_gbps(const Options& o, Findings& found, int threads) {
  if (o.triad_mib == 0) return 0;
  if (!found.triad.count(threads))
    found.triad[threads] = gs::bench::stream_triad(o.triad_mib * 1024 * 1024 / sizeof(double), threads, 10).best_gbps;
  return found.triad[threads];
}

// One timed run of `steps` steps of the packing `st` on backend b: a row of the table.
void time_backend(const gs::State& st, const std::string& b, const Options& o, Findings& found) {
  auto e = gs::make_engine(st, base_config(b));
  e->advance(20);  // warm-up
  const int r0 = e->report().rebuilds;
  const double nb0 = e->neighbor_seconds();
  if (o.profile) kernel_clock::start();
  const auto t0 = std::chrono::steady_clock::now();
  const double cpu0 = process_cpu_seconds();
  e->advance(o.steps);
  const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double cpu = process_cpu_seconds() - cpu0;
  if (o.profile) kernel_clock::stop();
  const double n = static_cast<double>(st.particles.size());
  const double rebuild = e->neighbor_seconds() - nb0;
  const auto slots = static_cast<std::size_t>(e->checkpoint().neighbors.offsets.back());
  const gs::StepTraffic traffic = gs::step_traffic(*e, st.particles.size(), slots);
  const double gbps = traffic.total() * o.steps / sec * 1e-9;
  const double triad = triad_gbps(o, found, e->concurrency());
  fmt::print("| {} | {} | {} | {} | {:.2f} | {:.2f} | {} | {:.1f} % | {:.3g} | {:.3g} | {:.0f} | {:.0f} | {:.1f} | {} | {:.0f} |\n",
             st.particles.size(), b, e->concurrency(), o.steps, e->report().contacts / n, slots / n,
             e->report().rebuilds - r0, 100 * rebuild / sec, n * o.steps / sec, n * o.steps / cpu, traffic.total() / n,
             traffic.forces / n, gbps,
             triad > 0 ? fmt::format("{:.0f} %", 100 * gbps / triad) : std::string("–"), e->device_bytes() / n);
  if (o.profile) {
    const auto kick_drift = kernel_clock::prefixed("grainstate::integrate::kick_drift");
    const auto pair = kernel_clock::prefixed("grainstate::contacts::hertz");
    const auto gather = kernel_clock::prefixed("grainstate::integrate::gather_kick");
    const double other = sec - kick_drift.wall - pair.wall - gather.wall - rebuild;
    const double ns = 1e9 / (n * o.steps);
    auto cell = [&](double t) { return fmt::format("{:.1f} % ({:.1f} ns)", 100 * t / sec, t * ns); };
    auto cell_cpu = [&](const kernel_clock::Times& t) {
      return fmt::format("{:.1f} % ({:.1f} ns; CPU {:.1f} ns)", 100 * t.wall / sec, t.wall * ns, t.cpu * ns);
    };
    found.profile_rows += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {:.1f} ns |\n", st.particles.size(),
                                      b, e->concurrency(), cell_cpu(kick_drift), cell_cpu(pair), cell_cpu(gather),
                                      cell(rebuild), cell(other), sec * ns);
  }
}

}  // namespace

int main(int argc, char** argv) {
  setenv("OMP_PROC_BIND", "spread", 0);
  setenv("OMP_PLACES", "threads", 0);
  Kokkos::ScopeGuard guard(argc, argv);
  Options o;
  Findings found;
  std::vector<std::string> sizes = {"4096", "32768", "262144"}, backends = gs::available_backends();
  std::string packing_file;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--profile")) o.profile = true;
    else if (i + 1 == argc) break;
    else if (!std::strcmp(argv[i], "--steps")) o.steps = std::atol(argv[++i]);
    else if (!std::strcmp(argv[i], "--sizes")) sizes = split(argv[++i]);
    else if (!std::strcmp(argv[i], "--backends")) backends = split(argv[++i]);
    else if (!std::strcmp(argv[i], "--friction")) g_friction = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--lammps")) o.lammps_dir = argv[++i];
    else if (!std::strcmp(argv[i], "--sort")) g_sort = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--launch")) {
      const std::string l = argv[++i];
      if (l != "session" && l != "per-kernel") {
        fmt::print(stderr, "--launch: '{}' is neither session nor per-kernel\n", l);
        return 1;
      }
      g_launch = l == "session" ? gs::StepLaunch::Session : gs::StepLaunch::PerKernel;
    }
    else if (!std::strcmp(argv[i], "--packing")) packing_file = argv[++i];
    else if (!std::strcmp(argv[i], "--triad-mib")) o.triad_mib = std::strtoul(argv[++i], nullptr, 10);
  }
  if (o.profile) g_launch = gs::StepLaunch::PerKernel;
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
  fmt::print("{}\n", gs::build_features().summary());
  fmt::print("{} engine (mu = {})\n\n", mu > 0 ? "Hertz-Mindlin" : "frictionless Hertz", mu);
  fmt::print("| beads | backend | threads | steps | contacts/bead | slots/bead | rebuilds | rebuild share | "
             "particle-steps/s | per CPU-second | traffic B/bead/step | of which pair loop | GB/s | of triad | bytes/bead |\n");
  fmt::print("|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (const auto& sz : sizes) {
    const int m = static_cast<int>(std::lround(std::cbrt(std::stod(sz) / base.particles.size())));
    const auto st = tile(base, std::max(1, m));
    if (!o.lammps_dir.empty()) {
      gs::Snapshot snap;
      snap.state = st;
      gs::write_lammps_data(fmt::format("{}/packing_{}.data", o.lammps_dir, st.particles.size()), snap);
    }
    for (const auto& b : backends) time_backend(st, b, o, found);
  }
  if (o.triad_mib > 0) {
    fmt::print("\nSTREAM triad, 3 x {} MiB, best of 10:", o.triad_mib);
    for (const auto& [t, g] : found.triad) fmt::print(" {:.1f} GB/s on {} thread{}", g, t, t > 1 ? "s" : "");
    fmt::print("\n");
  }
  if (o.profile) {
    fmt::print("\nWhere the step time goes (share of the timed run's wall time, ns of wall time per particle-step, "
               "and of the launching thread's CPU time):\n\n");
    fmt::print("| beads | backend | threads | kick + drift | pair loop | gather + kick | list rebuilds | other | step |\n");
    fmt::print("|---:|---|---:|---|---|---|---|---|---:|\n{}", found.profile_rows);
  }
  return 0;
}
