#include "grainstate/run.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>

#include "grainstate/analysis/elasticity.hpp"
#include "grainstate/analysis/fabric.hpp"
#include "grainstate/initial.hpp"
#include "grainstate/io.hpp"

namespace gs {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

struct SampleScales {
  double d_mean = 0, r_max = 0, m_min = 0, m_mean = 0, m_total = 0;
};
SampleScales scales_of(const ParticleData& p) {
  SampleScales s;
  s.m_min = p.mass.empty() ? 0 : p.mass[0];
  for (std::size_t i = 0; i < p.size(); ++i) {
    s.d_mean += 2 * p.radius[i];
    s.r_max = std::max(s.r_max, p.radius[i]);
    s.m_min = std::min(s.m_min, p.mass[i]);
    s.m_total += p.mass[i];
  }
  s.d_mean /= static_cast<double>(p.size());
  s.m_mean = s.m_total / static_cast<double>(p.size());
  return s;
}

nlohmann::json tensor_json(const std::array<std::array<double, 3>, 3>& t) {
  return nlohmann::json::array({{t[0][0], t[0][1], t[0][2]}, {t[1][0], t[1][1], t[1][2]}, {t[2][0], t[2][1], t[2][2]}});
}

const std::vector<std::string> kLogColumns = {
    "step", "time", "dt", "phi", "pressure", "sxx", "syy", "szz", "syz", "sxz", "sxy", "lx", "ly", "lz",
    "kinetic_energy", "elastic_energy", "dissipated_energy", "max_force_ratio", "contacts", "max_overlap_ratio",
    "rebuilds"};

const std::vector<std::string> kTriaxialColumns = {
    "level", "s3_over_s1", "sigma1", "sigma2", "sigma3", "eps1", "eps2", "eps3", "eps_v", "phi", "z_star",
    "rattler_fraction", "chi", "chi_force", "c11", "c33", "c33_over_c11", "bulk_modulus", "shear_modulus", "steps"};

}  // namespace

double stable_time_step(const Scene& scene, const ParticleData& p, double pressure, double omega_observed) {
  const auto sc = scales_of(p);
  const double e_star = contact::effective_young(scene.material);
  const double r_star = 0.5 * sc.r_max;
  const double f_ref = 10.0 * pressure * sc.d_mean * sc.d_mean;
  const double h_ref = contact::hertz_overlap(e_star, r_star, f_ref);
  const double k_ref = contact::hertz_stiffness(e_star, std::sqrt(r_star * h_ref));
  const double omega_ref = std::sqrt(k_ref / (0.5 * sc.m_min));
  return scene.numerics.time_step_factor / std::max(omega_ref, omega_observed);
}

nlohmann::json measurements_json(const analysis::Measurements& m) {
  nlohmann::json j;
  j["particles"] = m.particles;
  j["phi"] = m.solid_fraction;
  j["z"] = m.backbone.z;
  j["z_star"] = m.backbone.z_star;
  j["rattler_fraction"] = m.backbone.rattler_fraction;
  j["rattlers"] = m.backbone.rattlers;
  j["contacts"] = m.contacts;
  j["backbone_contacts"] = m.backbone.backbone_contacts;
  j["pressure"] = m.pressure;
  j["stress"] = tensor_json(m.stress);
  j["mean_normal_force"] = m.mean_normal_force;
  j["max_overlap_ratio"] = m.max_overlap_ratio;
  j["max_force_ratio"] = m.max_force_ratio;
  j["mean_diameter"] = m.mean_diameter;
  j["bulk_voigt"] = m.bulk_voigt;
  j["bulk_reuss"] = m.bulk_reuss;
  j["sliding_fraction"] = m.backbone.backbone_contacts > 0 ? double(m.sliding_contacts) / m.backbone.backbone_contacts : 0.0;
  return j;
}

RunResult run_scene(const Scene& scene, const RunOptions& opt) {
  const auto t_start = Clock::now();
  State initial;
  std::vector<Contact> from_contacts;  // sample.from: the state's contacts carry the tangential history
  EngineCheckpoint resume_ck;
  RunPosition resume_pos;
  const bool resuming = !opt.resume.empty();
  if (resuming) {
    resume_ck = read_checkpoint(opt.resume, &resume_pos);
    if (resume_pos.stage < 0 || resume_pos.stage >= static_cast<int>(scene.stages.size()))
      throw IoError(fmt::format("checkpoint '{}' stands at stage {}, which this scene does not have", opt.resume,
                                resume_pos.stage));
    initial = resume_ck.state;
  } else if (scene.sample.from.empty()) {
    initial = make_granular_gas(scene.sample);
  } else {
    Snapshot from = read_state(scene.sample.from);
    replicate(from, scene.sample.replicate);
    initial = std::move(from.state);
    from_contacts = std::move(from.contacts);
  }
  const auto sc = scales_of(initial.particles);
  const auto& num = scene.numerics;
  const auto& eq = scene.equilibrium;
  const auto n_particles = static_cast<double>(initial.particles.size());

  MaterialParams mat = scene.material;
  // The frictional engine runs when any stage has friction, or shakes (it counts collisions).
  bool frictional = mat.friction > 0;
  for (const auto& st : scene.stages) frictional = frictional || st.type == "shake" || st.friction.value_or(0) > 0;

  EngineConfig ec;
  ec.material = mat;
  ec.model = frictional ? ContactModel::Frictional : ContactModel::Frictionless;
  ec.skin = num.skin * 2.0 * sc.r_max;
  ec.sort_interval = num.sort_interval;
  ec.backend = opt.backend.empty() ? num.backend : opt.backend;
  ec.cell.mass = num.cell_mass_factor * sc.m_total;
  ec.cell.damping = num.cell_damping;
  ec.time_step = stable_time_step(scene, initial.particles, scene.stages.front().pressure, 0.0);
  auto engine = resuming ? make_engine(resume_ck, ec) : make_engine(initial, ec, from_contacts);
  const std::int64_t first_step = engine->report().step;  // a state or checkpoint carries its step count

  // Output folder only once the input has been validated and the sample built.
  const bool write = !opt.out_dir.empty();
  std::unique_ptr<CsvLog> log;
  std::vector<VtkFrame> frames;
  if (write) {
    std::filesystem::create_directories(opt.out_dir);
    log = std::make_unique<CsvLog>(opt.out_dir + "/log.csv", kLogColumns, resuming);
  }
  const double solid_volume = [&] {
    double v = 0;
    for (double r : initial.particles.radius) v += 4.0 / 3.0 * M_PI * r * r * r;
    return v;
  }();
  auto write_frame = [&]() {
    const Snapshot snap = engine->snapshot();
    const auto m = analysis::measure(snap, backbone_min_contacts(mat.friction));
    frames.push_back(write_vtk_frame(opt.out_dir, "particles", static_cast<int>(frames.size()), snap, m));
    write_pvd(opt.out_dir + "/particles.pvd", frames, false);
    write_pvd(opt.out_dir + "/contacts.pvd", frames, true);
  };

  RunResult result;
  std::int64_t last_log = -1, last_vtk = 0, last_checkpoint = engine->report().step;
  int triaxial_level = 0;                          // triaxial stage: level being equilibrated
  std::array<double, 3> triaxial_l0{};             // cell at its start
  nlohmann::json triaxial_rows = nlohmann::json::array();
  if (resuming && !resume_pos.progress.empty()) {
    const auto pj = nlohmann::json::parse(resume_pos.progress);
    last_log = pj.at("last_log");
    last_vtk = pj.at("last_vtk");
    for (const auto& f : pj.at("frames")) frames.push_back({f.at(0), f.at(1), f.at(2)});
    if (pj.contains("triaxial_level")) {
      triaxial_level = pj.at("triaxial_level");
      triaxial_l0 = pj.at("triaxial_l0");
      triaxial_rows = pj.at("triaxial_rows");
    }
  }
  // A checkpoint: the engine, plus where the loop stands (stage, its first step, output bookkeeping).
  auto write_checkpoint_now = [&](std::size_t stage, std::int64_t stage_first) {
    if (!write) return;
    nlohmann::json pj = {{"last_log", last_log}, {"last_vtk", last_vtk}, {"frames", nlohmann::json::array()}};
    for (const auto& f : frames) pj["frames"].push_back({f.particles, f.contacts, f.time});
    if (scene.stages[stage].type == "triaxial") {
      pj["triaxial_level"] = triaxial_level;
      pj["triaxial_l0"] = triaxial_l0;
      pj["triaxial_rows"] = triaxial_rows;
    }
    write_checkpoint(opt.out_dir + "/checkpoint.h5", engine->checkpoint(), engine->snapshot(),
                     {scene.source_text, "{}", scene.stages[stage].name},
                     {static_cast<int>(stage), stage_first, pj.dump()});
    last_checkpoint = engine->report().step;
  };
  auto t_progress = Clock::now();
  std::int64_t progress_step = engine->report().step;
  double target = scene.stages.front().pressure;

  // Common to every stage that integrates: blow-up guard, time step, log, VTK, progress.
  auto after_steps = [&](const StageParams& stage, const StepReport& r, bool done, std::size_t k,
                         std::int64_t stage_first) {
    const double V = r.volume();
    const double force_ratio = r.max_force / (sc.d_mean * sc.d_mean * target);
    if (!r.finite)
      throw RunError(fmt::format(
          "stage '{}', step {}: non-finite forces or velocities (NaN/Inf). The time step ({:.3g} s) is too "
          "large for the contact stiffness: lower numerics.time_step_factor (now {})",
          stage.name, r.step, r.dt, num.time_step_factor));
    if (r.max_overlap_ratio > num.max_overlap)
      throw RunError(fmt::format(
          "stage '{}', step {}: runaway overlap h/d = {:.3g} exceeds numerics.max_overlap = {} (P = {:.3g} Pa, "
          "target {:.3g} Pa). The sample is being crushed faster than contacts can respond: lower "
          "numerics.max_inertia_number or numerics.time_step_factor, or raise numerics.max_overlap for very "
          "high pressures",
          stage.name, r.step, r.max_overlap_ratio, num.max_overlap, r.pressure(), target));
    if (r.kinetic_energy > target * V)
      throw RunError(fmt::format(
          "stage '{}', step {}: runaway kinetic energy ({:.3g} J > P V = {:.3g} J): the integration is unstable; "
          "lower numerics.time_step_factor (now {})",
          stage.name, r.step, r.kinetic_energy, target * V, num.time_step_factor));
    engine->set_time_step(stable_time_step(scene, initial.particles, target, r.max_contact_frequency));
    if (log && (last_log < 0 || r.step - last_log >= scene.output.log_interval || done)) {
      log->row({static_cast<double>(r.step), r.time, r.dt, solid_volume / V, r.pressure(), r.stress[0], r.stress[1],
                r.stress[2], r.stress[3], r.stress[4], r.stress[5], r.length[0], r.length[1], r.length[2],
                r.kinetic_energy, r.elastic_energy, r.dissipated_energy, force_ratio, static_cast<double>(r.contacts),
                r.max_overlap_ratio, static_cast<double>(r.rebuilds)});
      last_log = r.step;
    }
    if (write && scene.output.vtk_interval > 0 && r.step - last_vtk >= scene.output.vtk_interval) {
      write_frame();
      last_vtk = r.step;
    }
    if (opt.progress && scene.output.progress_seconds > 0 &&
        seconds_since(t_progress) >= scene.output.progress_seconds) {
      const double rate = (r.step - progress_step) / seconds_since(t_progress);
      fmt::print(stderr,
                 "[{}] step {:>9}  t {:.4e} s  phi {:.5f}  P/P0 {:.5f}  Fmax/(a2P) {:.2e}  z {:.3f}  KE/Eel {:.1e}  "
                 "{:.0f} steps/s\n",
                 stage.name, r.step, r.time, solid_volume / V, r.pressure() / target, force_ratio,
                 2.0 * r.contacts / n_particles, r.elastic_energy > 0 ? r.loaded_kinetic_energy / r.elastic_energy : 0.0,
                 rate);
      t_progress = Clock::now();
      progress_step = r.step;
    }
    if (scene.output.checkpoint_interval > 0 && r.step - last_checkpoint >= scene.output.checkpoint_interval)
      write_checkpoint_now(k, stage_first);
  };

  nlohmann::json stage_json = nlohmann::json::array();
  // Stress control of the three axes; the strain-rate cap refers to the mean target.
  auto stress_control = [&](const std::array<double, 3>& sigma) {
    CellControl cc;
    for (int a = 0; a < 3; ++a) cc.axis[a] = {AxisControl::Mode::Stress, sigma[a]};
    const double P = (sigma[0] + sigma[1] + sigma[2]) / 3.0;
    cc.mass = ec.cell.mass;
    cc.damping = num.cell_damping;
    cc.max_strain_rate = num.max_inertia_number * std::sqrt(sc.d_mean * P / sc.m_mean);
    return cc;
  };

  // The equilibrium criteria at the last check, each as value / tolerance (<= 1: met): what a stage that
  // exhausts its steps reports.
  struct Unmet {
    double force = 0, torque = 0, stress = 0, kinetic = 0;
    bool no_contacts = false;  // the kinetic criterion needs particles in contact
    std::string describe() const {
      std::string out = no_contacts ? "no contacts at all" : "";
      auto add = [&](double ratio, const char* what, const char* key) {
        if (ratio > 1.0) out += fmt::format("{}{} at {:.3g} x equilibrium.{}", out.empty() ? "" : "; ", what, ratio, key);
      };
      add(force, "max net force", "force_tolerance");
      add(torque, "max net torque", "force_tolerance");
      add(stress, "stress deviation", "stress_tolerance");
      add(kinetic, "kinetic energy of loaded particles", "kinetic_tolerance");
      return out;
    }
  } unmet;
  // Steps until equilibrium (Agnolin-Roux) under stress control to `sigma`, or until step `last`.
  auto equilibrate = [&](const StageParams& stage, const std::array<double, 3>& sigma, std::size_t k,
                         std::int64_t first, std::int64_t last) {
    unmet = Unmet{};
    while (engine->report().step < last) {
      const auto& r = engine->advance(std::min<std::int64_t>(eq.check_interval, last - engine->report().step));
      // Only the controlled components: an orthorhombic cell cannot relax shear stresses, which a finite
      // random packing carries at the level of its fluctuations (reported, not tested).
      bool stress_ok = true;
      double deviation = 0;
      for (int a = 0; a < 3; ++a) {
        stress_ok = stress_ok && std::fabs(r.stress[a] - sigma[a]) <= eq.stress_tolerance * target;
        deviation = std::max(deviation, std::fabs(r.stress[a] - sigma[a]) / target);
      }
      const double force_ratio = r.max_force / (sc.d_mean * sc.d_mean * target);
      const double torque_ratio = r.max_torque / (sc.d_mean * sc.d_mean * sc.d_mean * target);
      const bool force_ok = force_ratio <= eq.force_tolerance && torque_ratio <= eq.force_tolerance;
      // free-flying rattlers carry no force and do not count
      const bool kinetic_ok = r.contacts > 0 && r.loaded_kinetic_energy <= eq.kinetic_tolerance * r.elastic_energy;
      unmet = {force_ratio / eq.force_tolerance, torque_ratio / eq.force_tolerance, deviation / eq.stress_tolerance,
               r.elastic_energy > 0 ? r.loaded_kinetic_energy / (eq.kinetic_tolerance * r.elastic_energy) : 0.0,
               r.contacts == 0};
      const bool done = stress_ok && force_ok && kinetic_ok;
      after_steps(stage, r, done, k, first);
      if (done) return true;
    }
    return false;
  };

  // Triaxial compression at constant mean stress P: level n has sigma_3 = P (1 + n step), sigma_1 = sigma_2 =
  // P (1 - n step / 2), each equilibrated within max_steps; the stage ends at the first level that is not
  // (or beyond max_ratio). One row of DIR/triaxial.csv per equilibrated level.
  auto run_triaxial = [&](const StageParams& stage, std::size_t k, std::int64_t first, bool resumed,
                          nlohmann::json& sj) {
    const double P = stage.pressure;
    target = P;
    if (!resumed) {
      triaxial_level = 0;
      triaxial_l0 = engine->report().length;
      triaxial_rows = nlohmann::json::array();
    }
    std::unique_ptr<CsvLog> csv;
    if (write)
      csv = std::make_unique<CsvLog>(opt.out_dir + "/triaxial.csv", kTriaxialColumns, resumed);
    double sustained = 0, failed = 0;
    for (const auto& row : triaxial_rows) sustained = row.at(1).get<double>();
    bool ok = true;
    EngineCheckpoint last_ok;  // the last equilibrated level: the stage ends there
    std::array<double, 3> last_sigma{P, P, P};
    for (;; ++triaxial_level) {
      const double x = stage.stress_step * triaxial_level;
      const std::array<double, 3> sigma = {P * (1 - x / 2), P * (1 - x / 2), P * (1 + x)};
      const double ratio = sigma[2] / sigma[0];
      if (ratio > stage.max_ratio * (1 + 1e-12)) break;
      ec.cell = stress_control(sigma);
      engine->set_cell_control(ec.cell);
      const std::int64_t level_first = engine->report().step;
      if (!equilibrate(stage, sigma, k, first, level_first + stage.max_steps)) {
        failed = ratio;
        ok = false;
        if (opt.progress)
          fmt::print(stderr, "[{}] sigma3/sigma1 = {:.4f}: no equilibrium within {} steps; the largest sustained "
                     "ratio is {:.4f}{}\n", stage.name, ratio, stage.max_steps, sustained,
                     triaxial_rows.empty() ? "" : " (the stage ends in that level's state)");
        if (!last_ok.state.particles.id.empty()) {
          ec.cell = stress_control(last_sigma);
          engine = make_engine(last_ok, ec);
        }
        break;
      }
      last_ok = engine->checkpoint();
      last_sigma = sigma;
      const Snapshot snap = engine->snapshot();
      const auto m = analysis::measure(snap, backbone_min_contacts(mat.friction));
      const auto fab = analysis::fabric(snap, m.backbone);
      double c11 = 0, c33 = 0, bulk = 0, shear = 0;
      if (stage.moduli) {
        analysis::StiffnessOptions so;
        so.material = scene.material;
        so.tangential = mat.friction > 0;
        so.min_contacts = backbone_min_contacts(mat.friction);
        const auto em = analysis::elastic_moduli(snap, so, m);
        c11 = 0.5 * (em.stiffness[0][0] + em.stiffness[1][1]);
        c33 = em.c33;
        bulk = em.bulk_modulus;
        shear = em.shear_modulus;
      }
      const auto& r = engine->report();
      std::array<double, 3> eps{};
      for (int a = 0; a < 3; ++a) eps[a] = (triaxial_l0[a] - r.length[a]) / triaxial_l0[a];
      const std::vector<double> row = {static_cast<double>(triaxial_level), ratio, m.stress[0][0], m.stress[1][1],
                                       m.stress[2][2], eps[0], eps[1], eps[2], eps[0] + eps[1] + eps[2],
                                       m.solid_fraction, m.backbone.z_star, m.backbone.rattler_fraction, fab.chi,
                                       fab.chi_force, c11, c33, c33 > 0 ? c33 / c11 : 0.0, bulk, shear,
                                       static_cast<double>(r.step - level_first)};
      if (csv) {
        csv->row(row);
        csv->flush();
      }
      triaxial_rows.push_back(row);
      sustained = ratio;
      if (opt.progress)
        fmt::print(stderr, "[{}] sigma3/sigma1 = {:.4f} in equilibrium after {} steps: eps3 {:.3e}  phi {:.5f}  "
                   "z* {:.3f}  chi {:.4f}  C33/C11 {:.4f}\n", stage.name, ratio, r.step - level_first, eps[2],
                   m.solid_fraction, m.backbone.z_star, fab.chi, c33 > 0 ? c33 / c11 : 0.0);
    }
    sj["largest_sustained_ratio"] = sustained;
    sj["failed_ratio"] = failed;
    sj["levels"] = triaxial_rows.size();
    sj["columns"] = kTriaxialColumns;
    sj["rows"] = triaxial_rows;
    return ok || !last_ok.state.particles.id.empty();
  };
  std::size_t last_stage = 0;
  std::int64_t last_stage_first = engine->report().step;
  const std::size_t k0 = resuming ? static_cast<std::size_t>(resume_pos.stage) : 0;
  for (std::size_t k = 0; k < scene.stages.size(); ++k) {
    const auto& stage = scene.stages[k];
    const auto t_stage = Clock::now();
    if (stage.friction) mat.friction = *stage.friction;
    if (stage.damping_ratio) mat.damping_ratio = *stage.damping_ratio;
    if (k < k0) {  // done before the checkpoint: replay only what later stages inherit
      if (stage.type == "compress" || stage.type == "triaxial") {
        target = stage.pressure;
        ec.cell = stress_control({target, target, target});
      }
      continue;
    }
    const bool resumed_here = resuming && k == k0;
    engine->set_material(mat);
    StageResult sr;
    sr.name = stage.name;
    nlohmann::json sj = {{"name", stage.name}, {"type", stage.type}};
    const std::int64_t first = resumed_here ? resume_pos.stage_first_step : engine->report().step;
    last_stage = k;
    last_stage_first = first;

    if (stage.type == "dilate" && resumed_here) {
      sr.equilibrium = true;
    } else if (stage.type == "dilate") {
      // scale every coordinate and the cell: all contacts open
      State s = engine->state();
      for (auto& x : s.particles.position)
        for (double& v : x) v *= stage.factor;
      for (double& L : s.cell.length) L *= stage.factor;
      s.cell.rate = {0, 0, 0};
      ec.material = mat;
      engine = make_engine(s, ec);
      sr.equilibrium = true;
      sj["contacts_after"] = engine->report().contacts;
    } else if (stage.type == "shake") {
      // elastic, frictionless collisions at constant volume from random velocities
      EngineConfig shake = ec;
      shake.material = mat;
      shake.material.friction = 0;
      shake.material.damping_ratio = 0;
      for (auto& ax : shake.cell.axis) ax = {AxisControl::Mode::StrainRate, 0.0};
      if (resumed_here) {
        engine->set_material(shake.material);
        engine->set_cell_control(shake.cell);
      } else {
        State s = engine->state();
        Random rng(scene.sample.seed * 1000003ull + k);
        randomize_velocities(s.particles, stage.velocity, rng);
        s.particles.angular_velocity.assign(s.particles.size(), {0, 0, 0});
        s.cell.rate = {0, 0, 0};
        engine = make_engine(s, shake);
      }
      const std::int64_t shake_first = resumed_here ? first : engine->report().step;
      last_stage_first = shake_first;
      double max_overlap = 0;
      while (engine->report().step - shake_first < stage.max_steps) {
        const auto& r = engine->advance(eq.check_interval);
        max_overlap = std::max(max_overlap, r.max_overlap_ratio);
        const bool done = 2.0 * r.collisions / n_particles >= stage.collisions_per_particle;
        after_steps(stage, r, done, k, shake_first);
        if (done) {
          sr.equilibrium = true;
          break;
        }
      }
      sj["collisions_per_particle"] = 2.0 * engine->report().collisions / n_particles;
      sj["max_overlap_ratio"] = max_overlap;
      ec.material = mat;
      engine->set_material(mat);
      engine->set_cell_control(ec.cell);
      sr.steps = engine->report().step - shake_first;
    } else if (stage.type == "triaxial") {
      sr.equilibrium = run_triaxial(stage, k, first, resumed_here, sj);
      sr.steps = engine->report().step - first;
    } else {  // compress
      target = stage.pressure;
      ec.cell = stress_control({target, target, target});
      engine->set_cell_control(ec.cell);
      if (!resumed_here)
        engine->set_time_step(stable_time_step(scene, initial.particles, target, engine->report().max_contact_frequency));
      sr.equilibrium = equilibrate(stage, {target, target, target}, k, first, first + stage.max_steps);
      sr.steps = engine->report().step - first;
      if (!sr.equilibrium) sj["unmet"] = unmet.describe();
    }
    sr.wall_seconds = seconds_since(t_stage);
    if (opt.progress) {
      const char* what = stage.type == "dilate"     ? "dilated"
                         : stage.type == "triaxial" ? "triaxial loading ended"
                         : sr.equilibrium       ? (stage.type == "shake" ? "collision target reached" : "equilibrium reached")
                                                : "step budget (max_steps) exhausted WITHOUT reaching its goal";
      fmt::print(stderr, "[{}] {} after {} steps ({:.1f} s)\n", stage.name, what, sr.steps, sr.wall_seconds);
      if (sj.contains("unmet"))
        fmt::print(stderr, "[{}] unmet at the last check: {} (raise stages.{}.max_steps, or the tolerance named)\n",
                   stage.name, sj["unmet"].get<std::string>(), k);
    }
    sj["steps"] = sr.steps;
    sj["equilibrium"] = sr.equilibrium;
    sj["wall_seconds"] = sr.wall_seconds;
    if (stage.save_state || stage.type == "compress" || stage.type == "triaxial") {
      const Snapshot snap = engine->snapshot();
      const auto m = analysis::measure(snap, backbone_min_contacts(mat.friction));
      const auto mj = measurements_json(m);
      for (const char* key : {"phi", "z_star", "z", "rattler_fraction", "pressure", "bulk_voigt", "bulk_reuss"})
        sj[key] = mj[key];
      if (write && stage.save_state) {
        std::filesystem::create_directories(opt.out_dir + "/states");
        const std::string path = opt.out_dir + "/states/" + stage.name + ".h5";
        write_state(path, snap, {scene.source_text, sj.dump(), stage.name});
        sj["state"] = "states/" + stage.name + ".h5";
      }
    }
    stage_json.push_back(sj);
    result.stages.push_back(sr);
  }
  if (log) log->flush();

  result.final = engine->snapshot();
  result.measurements = analysis::measure(result.final, backbone_min_contacts(mat.friction));
  result.equilibrium = result.stages.back().equilibrium;
  result.steps = engine->report().step;
  result.wall_seconds = seconds_since(t_start);

  const auto& r = engine->report();
  auto& j = result.summary;
  j = measurements_json(result.measurements);
  j["scene"] = scene.name;
  j["equilibrium"] = result.equilibrium;
  j["steps"] = result.steps;
  j["time"] = r.time;
  j["wall_seconds"] = result.wall_seconds;
  j["target_pressure"] = target;
  j["kappa"] = contact::stiffness_number(scene.material, target);
  j["backend"] = engine->backend();
  j["concurrency"] = engine->concurrency();
  j["neighbor_rebuilds"] = r.rebuilds;
  j["neighbor_seconds"] = engine->neighbor_seconds();
  j["device_bytes"] = engine->device_bytes();
  // steps run by this process (`steps` counts from the first state of the sample's history)
  j["particle_steps_per_second"] = static_cast<double>(result.steps - first_step) * n_particles / result.wall_seconds;
  j["seed"] = scene.sample.seed;
  j["kinetic_energy"] = r.kinetic_energy;
  j["elastic_energy"] = r.elastic_energy;
  j["frictional"] = engine->frictional();
  j["friction"] = mat.friction;
  j["mean_mobilised_friction"] = r.mean_mobilised_friction;
  j["energy"] = {{"kinetic", r.kinetic_energy}, {"rotational", r.rotational_energy}, {"normal_elastic", r.elastic_energy},
                 {"tangential_elastic", r.tangential_energy}, {"viscous_dissipated", r.dissipated_energy},
                 {"sliding_dissipated", r.friction_work}, {"tangential_stiffness_loss", r.stiffness_loss},
                 {"note", "J; cumulative terms since the last engine start (a stage that rebuilds it: dilate, "
                          "shake); the sum is conserved at fixed cell up to O(dt)"}};
  j["stages"] = stage_json;

  if (write) {
    write_frame();
    write_checkpoint_now(last_stage, last_stage_first);
    StateFileInfo info{scene.source_text, j.dump(), scene.stages.back().name};
    write_state(opt.out_dir + "/state.h5", result.final, info);
    write_text_file(opt.out_dir + "/summary.json", j.dump(2) + "\n");
  }
  return result;
}

}  // namespace gs
