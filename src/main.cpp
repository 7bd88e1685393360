// grainstate command line:
//   grainstate run SCENE --out DIR [--set KEY=VALUE]... [--backend B] [--threads N] [--resume CKPT] [--quiet]
//   grainstate analyze STATE.h5 [--friction MU] [--q6-cutoff X] [--q6-bond X] [--q6-bonds N]
//   grainstate moduli STATE.h5 [--tangential auto|on|off] [--prestress] [--sliding stick|free] [--probe]
//   grainstate export-lammps STATE.h5 OUT.data
//   grainstate backends
//   grainstate campaign CAMPAIGN.toml --out DIR [--jobs J] [--threads T] / grainstate report DIR (docs/campaign.md)
// Exit codes: 0 success, 1 bad input (scene, options, files), 2 the run failed (blow-up, a cell squeezed below
// twice the interaction range), 3 internal error.
#include <CLI/CLI.hpp>
#include <Kokkos_Core.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <optional>

#include "campaign/cli.hpp"
#include "grainstate/io.hpp"
#include "grainstate/kernels/errors.hpp"
#include "grainstate/probe.hpp"
#include "grainstate/report.hpp"
#include "grainstate/run.hpp"
#include "grainstate/scene.hpp"

namespace {

// Kokkos renamed its thread-count flag in 3.7.
std::string kokkos_threads_flag(int n) {
#if KOKKOS_VERSION >= 30700
  return "--kokkos-num-threads=" + std::to_string(n);
#else
  return "--kokkos-threads=" + std::to_string(n);
#endif
}

// The material and friction of the run that wrote a state: from its scene text and summary.
struct StateMaterial {
  gs::MaterialParams material;
  bool frictional_state = false;
};
StateMaterial state_material(const gs::StateFileInfo& info, const std::string& path, double friction_override) {
  StateMaterial s;
  if (!info.scene_toml.empty()) {
    const auto scene = gs::parse_scene(info.scene_toml, path + " (scene stored in the state)");
    s.material = scene.material;
  }
  double mu = friction_override;
  if (mu < 0) {  // the friction in force at the end of the run that wrote the state
    mu = s.material.friction;
    const auto params = nlohmann::json::parse(info.parameters, nullptr, false);
    if (!params.is_discarded() && params.contains("friction")) mu = params["friction"].get<double>();
  }
  s.material.friction = mu;
  s.frictional_state = mu > 0;
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  // Thread binding keeps OpenMP threads on their cores (and silences Kokkos' warning); users may override.
  setenv("OMP_PROC_BIND", "spread", 0);
  setenv("OMP_PLACES", "threads", 0);

  CLI::App app{"grainstate: dense sphere packings by DEM (Hertz-Mindlin, periodic stress-controlled cell)"};
  app.require_subcommand(1);
  int threads = 0;
  app.add_option("--threads", threads, "host threads for the OpenMP backend (default: all cores / OMP_NUM_THREADS)");

  auto* run = app.add_subcommand("run", "run a scene file");
  std::string scene_path, out_dir, backend;
  std::vector<std::string> overrides;
  bool quiet = false;
  run->add_option("scene", scene_path, "scene file (TOML); see docs/scene.md")->required();
  run->add_option("--out,-o", out_dir, "output folder (created)")->required();
  run->add_option("--set", overrides, "override a scene key, e.g. --set sample.particles=1000")->take_all();
  run->add_option("--backend", backend, "serial | openmp | cuda | default (overrides numerics.backend)");
  run->add_flag("--quiet,-q", quiet, "no progress lines");
  run->add_option("--threads", threads, "host threads for the OpenMP backend");
  std::string resume;
  run->add_option("--resume", resume,
                  "continue an interrupted run of the same scene from its checkpoint (DIR/checkpoint.h5), bit for bit "
                  "on the same backend and thread count");

  auto* analyze = app.add_subcommand("analyze", "print the measurements of a state file as JSON");
  std::string state_path;
  analyze->add_option("state", state_path, "state file (state.h5)")->required();
  double analyze_friction = -1;
  analyze->add_option("--friction", analyze_friction,
                      "friction coefficient deciding the rattler rule (default: from the state's scene)");
  gs::analysis::OrderOptions order_opt;
  analyze->add_option("--q6-cutoff", order_opt.cutoff, "bond length for q6, in mean diameters")
      ->check(CLI::PositiveNumber)->capture_default_str();
  analyze->add_option("--q6-bond", order_opt.bond_threshold, "normalised q6 product making a bond solid-like")
      ->capture_default_str();
  analyze->add_option("--q6-bonds", order_opt.min_solid_bonds, "solid-like bonds making a particle crystalline")
      ->check(CLI::NonNegativeNumber)->capture_default_str();

  auto* moduli = app.add_subcommand("moduli", "elastic moduli of an equilibrium state from its stiffness matrix (JSON)");
  std::string moduli_path, tangential = "auto", sliding = "stick";
  bool prestress = false, probe = false;
  double moduli_friction = -1;
  moduli->add_option("state", moduli_path, "state file (state.h5)")->required();
  moduli->add_option("--tangential", tangential,
                     "tangential stiffness K_T and rotations: auto (when the state is frictional), on (also for "
                     "frictionless states, as the letter does for A), off (central forces only)")
      ->check(CLI::IsMember({"auto", "on", "off"}))->capture_default_str();
  moduli->add_flag("--prestress", prestress, "include the geometric (prestress) terms of the normal forces");
  moduli->add_option("--sliding", sliding,
                     "contacts at the Coulomb limit: stick (elastic, as for small reversible increments) or free "
                     "(no tangential stiffness)")
      ->check(CLI::IsMember({"stick", "free"}))->capture_default_str();
  moduli->add_option("--friction", moduli_friction, "friction deciding the rattler rule (default: from the state)");
  moduli->add_flag("--probe", probe,
                   "also probe C_ab (a, b <= 3) with the dynamic engine (+-1e-6 axial strains, re-equilibrated); "
                   "includes prestress, so compare with --prestress");

  auto* export_lammps = app.add_subcommand("export-lammps", "write a state as a LAMMPS data file (atom_style sphere)");
  std::string export_in, export_out;
  export_lammps->add_option("state", export_in, "state file (state.h5)")->required();
  export_lammps->add_option("data", export_out, "LAMMPS data file to write")->required();

  auto* backends = app.add_subcommand("backends", "list the Kokkos backends this build can run");
  const auto campaigns = gs::campaign::add_subcommands(app);  // campaign, report: no Kokkos in this process

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  if (campaigns->selected()) return campaigns->execute();

  // Kokkos takes its own arguments; we pass only the thread count.
  std::vector<std::string> kargs = {argv[0]};
  if (threads > 0) kargs.push_back(kokkos_threads_flag(threads));
  std::vector<char*> kargv;
  for (auto& s : kargs) kargv.push_back(s.data());
  int kargc = static_cast<int>(kargv.size());
  // Kokkos starts every backend it was built with: a CUDA build needs a usable GPU even for --backend serial.
  std::optional<Kokkos::ScopeGuard> kokkos;
  try {
    kokkos.emplace(kargc, kargv.data());
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: cannot start Kokkos {}.{}.{}: {}\n", KOKKOS_VERSION / 10000, KOKKOS_VERSION / 100 % 100,
               KOKKOS_VERSION % 100, e.what());
    return 1;
  }

  try {
    if (*backends) {
      for (const auto& b : gs::available_backends()) std::cout << b << "\n";
      return 0;
    }
    if (*analyze) {
      gs::StateFileInfo info;
      const auto snap = gs::read_state(state_path, &info);
      const double mu = state_material(info, state_path, analyze_friction).material.friction;
      const auto m = gs::analysis::measure(snap, gs::backbone_min_contacts(mu));
      auto j = gs::measurements_json(m);
      j["state"] = state_path;
      j["step"] = snap.state.step;
      j["time"] = snap.state.time;
      j["fabric"] = gs::fabric_json(gs::analysis::fabric(snap, m.backbone));
      j["force_histogram"] = gs::histogram_json(gs::analysis::force_histogram(snap, m.backbone));
      j["bond_order"] = gs::order_json(gs::analysis::bond_order(snap.state, order_opt), order_opt);
      std::cout << j.dump(2) << "\n";
      return 0;
    }
    if (*export_lammps) {
      gs::write_lammps_data(export_out, gs::read_state(export_in));
      fmt::print("wrote {} ({})\n", export_out, "atom_style sphere; read_data it in LAMMPS");
      return 0;
    }
    if (*moduli) {
      gs::StateFileInfo info;
      const auto snap = gs::read_state(moduli_path, &info);
      const auto sm = state_material(info, moduli_path, moduli_friction);
      gs::analysis::StiffnessOptions so;
      so.material = sm.material;
      so.tangential = tangential == "on" || (tangential == "auto" && sm.frictional_state);
      so.prestress = prestress;
      so.sliding = sliding == "free" ? gs::analysis::StiffnessOptions::Sliding::Free
                                     : gs::analysis::StiffnessOptions::Sliding::Stick;
      so.min_contacts = gs::backbone_min_contacts(sm.material.friction);
      const auto meas = gs::analysis::measure(snap, so.min_contacts);
      const auto m = gs::analysis::elastic_moduli(snap, so, meas);
      auto j = gs::moduli_json(m, so);
      j["state"] = moduli_path;
      j["pressure"] = meas.pressure;
      j["phi"] = meas.solid_fraction;
      j["z_star"] = meas.backbone.z_star;
      j["rattler_fraction"] = meas.backbone.rattler_fraction;
      if (probe) {
        gs::MaterialParams pm = sm.material;
        // a frictionless state probed with tangential stiffness: friction too large to slide
        if (so.tangential && !sm.frictional_state) pm.friction = 1e3;
        if (!so.tangential) pm.friction = 0;
        const auto d = gs::probe_moduli(snap, pm, gs::ProbeOptions{});
        j["probe"] = {{"c", d.c}, {"converged", d.converged}, {"steps", d.steps}, {"seconds", d.seconds},
                      {"note", "c[b][a] = d sigma_b / d eps_a from the dynamic engine, prestress included"}};
      }
      std::cout << j.dump(2) << "\n";
      return 0;
    }
    if (*run) {
      const gs::Scene scene = gs::load_scene(scene_path, overrides);
      if (std::filesystem::exists(out_dir + "/state.h5") && !quiet)
        fmt::print(stderr, "note: '{}' holds an earlier run; its files will be replaced\n", out_dir);
      gs::RunOptions opt;
      opt.out_dir = out_dir;
      opt.progress = !quiet;
      opt.backend = backend;
      opt.resume = resume;
      const auto res = gs::run_scene(scene, opt);
      fmt::print("{}: phi {:.4f}  z* {:.3f}  x0 {:.2f} %  P {:.4g} Pa  equilibrium {}  steps {}  {:.1f} s\n",
                 scene.name, res.measurements.solid_fraction, res.measurements.backbone.z_star,
                 100 * res.measurements.backbone.rattler_fraction, res.measurements.pressure,
                 res.equilibrium ? "yes" : "NO", res.steps, res.wall_seconds);
      fmt::print("wrote {}/state.h5, checkpoint.h5, summary.json, log.csv, particles.pvd, contacts.pvd\n", out_dir);
      return 0;
    }
  } catch (const gs::SceneError& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 1;
  } catch (const gs::IoError& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 1;
  } catch (const gs::RunError& e) {
    fmt::print(stderr, "error: the run stopped: {}\n", e.what());
    return 2;
  } catch (const gs::SimulationError& e) {
    fmt::print(stderr, "error: the run stopped: {}\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 3;
  }
  return 0;
}
