#include "run/context.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <csignal>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include <sys/resource.h>
#include <unistd.h>

#include "grainstate/analysis/measurements.hpp"
#include "grainstate/initial.hpp"
#include "grainstate/lammps_import.hpp"
#include "run/output_folder.hpp"

namespace gs::run {
namespace {

const std::vector<std::string> kLogColumns = {
    "step", "time", "dt", "phi", "pressure", "sxx", "syy", "szz", "syz", "sxz", "sxy", "lx", "ly", "lz",
    "kinetic_energy", "elastic_energy", "dissipated_energy", "max_force_ratio", "contacts", "max_overlap_ratio",
    "rebuilds", "tilt_yz", "tilt_xz", "tilt_xy"};

// The target before any compress or triaxial stage: the first stage's pressure, the default pressure for a
// scene that starts with a dilate or shake stage.
double initial_target(const Scene& scene) {
  const auto& first = scene.stages.front().params;
  if (const auto* c = std::get_if<CompressParams>(&first)) return c->pressure;
  if (const auto* t = std::get_if<TriaxialParams>(&first)) return t->pressure;
  if (const auto* h = std::get_if<ShearParams>(&first)) return h->pressure;
  return CompressParams{}.pressure;
}

// The pressure scales a stage holds the cell at, with the key that sets each (compress, triaxial, shear: its
// `pressure`; stress_path: each level's, from `stresses`), for the check of their time steps; none for dilate and
// shake.
std::vector<std::pair<std::string, double>> stage_pressures(const Scene& scene, std::size_t k) {
  const auto& params = scene.stages[k].params;
  const std::string key = fmt::format("stages.{}.pressure", scene.stages[k].entry);
  if (const auto* c = std::get_if<CompressParams>(&params)) return {{key, c->pressure}};
  if (const auto* t = std::get_if<TriaxialParams>(&params)) return {{key, t->pressure}};
  if (const auto* h = std::get_if<ShearParams>(&params)) return {{key, h->pressure}};
  std::vector<std::pair<std::string, double>> out;
  if (const auto* sp = std::get_if<StressPathParams>(&params)) {
    const double before = pressure_before_stage(scene, k);
    const auto targets = stress_path_targets(*sp, before);
    for (std::size_t l = 0; l < targets.size(); ++l)
      out.emplace_back(fmt::format("stages.{}.stresses[{}]", scene.stages[k].entry, l),
                       stress_path_scale(*sp, targets[l], before));
  }
  return out;
}

double solid_volume_of(const ParticleData& p) {
  double v = 0;
  for (double r : p.radius) v += 4.0 / 3.0 * M_PI * r * r * r;
  return v;
}

// The memory a run of `beads` beads needs at least (the engine's Views, the host copies and the analysis of its
// snapshots: 1 kB a bead, about twice what a frictionless engine alone holds), against what this process may
// have: the physical memory and its address-space limit (ulimit -v). A sample that cannot fit is bad input,
// refused before anything is allocated; `what` says where its size comes from.
void check_memory_for(double beads, const std::string& what) {
  constexpr double kBytesPerBead = 1024;
  if (beads > kMaxParticles)
    throw SceneError(fmt::format("{} makes {:.3g} beads, more than the {:.0e} a run takes", what, beads, kMaxParticles));
  double avail = static_cast<double>(sysconf(_SC_PHYS_PAGES)) * static_cast<double>(sysconf(_SC_PAGE_SIZE));
  struct rlimit lim {};
  if (getrlimit(RLIMIT_AS, &lim) == 0 && lim.rlim_cur != RLIM_INFINITY)
    avail = std::min(avail, static_cast<double>(lim.rlim_cur));
  if (avail > 0 && beads * kBytesPerBead > avail)
    throw SceneError(fmt::format("{} makes {:.3g} beads, which need at least {:.3g} GB; this process may use {:.3g} GB",
                                 what, beads, beads * kBytesPerBead / 1e9, avail / 1e9));
}

// The frictional engine runs when any stage has friction, or shakes (it counts collisions).
bool needs_frictional_engine(const Scene& scene) {
  bool frictional = scene.material.friction > 0;
  for (const auto& st : scene.stages)
    frictional = frictional || st.kind() == StageKind::Shake || st.friction.value_or(0) > 0;
  return frictional;
}

}  // namespace

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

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

double stable_time_step(const Scene& scene, const SampleScales& sc, double pressure, double omega_observed) {
  const double e_star = contact::effective_young(scene.material);
  const double r_star = 0.5 * sc.r_max;
  const double f_ref = 10.0 * pressure * sc.d_mean * sc.d_mean;
  const double h_ref = contact::hertz_overlap(e_star, r_star, f_ref);
  const double k_ref = contact::hertz_stiffness(e_star, std::sqrt(r_star * h_ref));
  const double omega_ref = std::sqrt(k_ref / (0.5 * sc.m_min));
  return scene.numerics.time_step_factor / std::max(omega_ref, omega_observed);
}

namespace {
// Every stress-controlled stage's time step must be a positive finite number before anything runs: an
// absurd modulus, density or pressure (e.g. 1e-308) is bad input, named, not a blow-up.
void check_time_steps(const Scene& scene, const SampleScales& sc) {
  for (std::size_t k = 0; k < scene.stages.size(); ++k)
    for (const auto& [key, pressure] : stage_pressures(scene, k)) {
      const double dt = stable_time_step(scene, sc, pressure, 0.0);
      if (!(dt > 0) || !std::isfinite(dt))
        throw SceneError(fmt::format(
            "the time step of stage '{}' is {:g} s: material.young_modulus ({:g} Pa), sample.density (bead mass {:g} "
            "kg) and {} ({:g} Pa) give no finite contact stiffness or period; check them",
            scene.stages[k].name, dt, scene.material.young_modulus, sc.m_min, key, pressure));
    }
}
}  // namespace

struct RunContext::Start {
  State initial;
  std::vector<Contact> history;  // sample.from: the state's contacts carry the tangential history
  EngineCheckpoint checkpoint;   // a resumed run's engine
  std::optional<ResumePosition> resume;
};

RunContext::RunContext(const Scene& s, const RunOptions& o) : RunContext(s, o, load_start(s, o)) {}

RunContext::RunContext(const Scene& s, const RunOptions& o, Start start)
    : scene(s),
      options(o),
      scales(scales_of(start.initial.particles)),
      n_particles(static_cast<double>(start.initial.particles.size())),
      solid_volume(solid_volume_of(start.initial.particles)),
      material(s.material),
      target(initial_target(s)),
      equilibrium(s.equilibrium, scales.d_mean),
      resume_(std::move(start.resume)),
      guard_(s.numerics, solid_volume) {
  const auto& num = scene.numerics;
  config.material = material;
  config.model = needs_frictional_engine(scene) ? ContactModel::Frictional : ContactModel::Frictionless;
  use_skin(num.skin);
  max_inertia_number = num.max_inertia_number;
  config.sort_interval = num.sort_interval;
  config.backend = options.backend.empty() ? num.backend : options.backend;
  config.threads = options.threads;
  config.max_team = options.max_team;
  use_cell_mass(num.cell_mass_factor);
  config.cell.damping = num.cell_damping;
  check_time_steps(scene, scales);
  config.time_step = stable_time_step(scene, scales, target, 0.0);
  engine = resuming() ? make_engine(start.checkpoint, config) : make_engine(start.initial, config, start.history);
  first_step = engine->report().step;
  // Output folder only once the input has been validated and the sample built.
  if (writes()) {
    if (options.overwrite) clear_run_outputs(options.out_dir);
    std::filesystem::create_directories(options.out_dir);
    const std::string log = options.out_dir + "/log.csv";
    log_ = resuming() ? std::make_unique<CsvLog>(log, kLogColumns, resume_->output.last_log)
                      : std::make_unique<CsvLog>(log, kLogColumns);
  }
  schedule_.emplace(scene.output, writes(), prints(), first_step,
                    resuming() ? resume_->output : OutputMarks{}, Clock::now());
}

RunContext::Start RunContext::load_start(const Scene& scene, const RunOptions& opt) {
  if (opt.stop_after >= 0 && opt.out_dir.empty())
    throw std::invalid_argument("RunOptions::stop_after needs an output folder for its checkpoint");
  RunContext::Start s;
  if (!opt.resume.empty()) {
    RunPosition pos;
    s.checkpoint = read_checkpoint(opt.resume, &pos);
    if (pos.stage < 0 || pos.stage >= static_cast<int>(scene.stages.size()))
      throw IoError(fmt::format("checkpoint '{}' stands at stage {}, which this scene does not have", opt.resume,
                                pos.stage));
    try {
      s.resume = from_run_position(pos);
    } catch (const nlohmann::json::exception& e) {  // checksummed, so written so by another program
      throw IoError(fmt::format("checkpoint '{}': its run_progress text is not a run's position: {}", opt.resume,
                                e.what()));
    }
    s.initial = s.checkpoint.state;
  } else if (scene.sample.from.empty()) {
    check_memory_for(scene.sample.particles, fmt::format("sample.particles = {}", scene.sample.particles));
    s.initial = make_granular_gas(scene.sample);
  } else {
    Snapshot from = is_lammps_data_path(scene.sample.from) ? read_lammps_data(scene.sample.from)
                                                           : read_state(scene.sample.from);
    const double copies = std::pow(static_cast<double>(scene.sample.replicate), 3);
    check_memory_for(static_cast<double>(from.state.particles.size()) * copies,
                     fmt::format("sample.replicate = {} of the {} beads of '{}'", scene.sample.replicate,
                                 from.state.particles.size(), scene.sample.from));
    replicate(from, scene.sample.replicate);
    s.initial = std::move(from.state);
    s.history = std::move(from.contacts);
  }
  return s;
}

void RunContext::begin_stage(std::size_t index, std::int64_t first) {
  position_.stage = static_cast<int>(index);
  position_.stage_first_step = first;
  position_.stage_progress.reset();
  position_.fire_watch = StallWatch{};
  guard_.end_source();
  stage_share_ = since_progress_ = MethodShare{};
}

StageProgress& RunContext::stage_progress(StageProgress start) { return position_.stage_progress.emplace(std::move(start)); }

CellControl RunContext::stress_control(const std::array<double, 3>& sigma) const {
  CellControl cc;
  for (int a = 0; a < 3; ++a) cc.axis[a] = {AxisControl::Mode::Stress, sigma[a]};
  const double P = (sigma[0] + sigma[1] + sigma[2]) / 3.0;
  cc.mass = config.cell.mass;
  cc.damping = scene.numerics.cell_damping;
  cc.max_strain_rate = max_inertia_number * std::sqrt(scales.d_mean * P / scales.m_mean);
  return cc;
}

void RunContext::hold_pressure(double pressure, CellShape shape) {
  target = pressure;
  config.cell = stress_control({target, target, target});
  if (shape == CellShape::Free)
    for (auto& c : config.cell.shear) c = {AxisControl::Mode::Stress, 0.0};
}

CellControl RunContext::stress_control(const std::array<double, 6>& sigma, const std::array<bool, 6>& strain) const {
  CellControl cc = stress_control({sigma[0], sigma[1], sigma[2]});
  for (int k = 0; k < 6; ++k) {
    AxisControl& c = k < 3 ? cc.axis[k] : cc.shear[k - 3];
    c = strain[k] ? AxisControl{AxisControl::Mode::StrainRate, 0.0} : AxisControl{AxisControl::Mode::Stress, sigma[k]};
  }
  return cc;
}

void RunContext::retime(double omega_observed) {
  engine->set_time_step(stable_time_step(scene, scales, target, omega_observed));
}

void RunContext::after_check(const std::string& stage, const StepReport& r, bool done) {
  guard_.check(stage, r, target);
  retime(r.max_contact_frequency);
  if (schedule_->log_due(r.step, done)) {
    write_log_row(r);
    schedule_->logged(r.step);
  }
  if (schedule_->frame_due(r.step)) write_frame();
  if (schedule_->progress_due(Clock::now())) {
    print_progress(stage, r);
    schedule_->progressed(r.step, Clock::now());
  }
  // Not at the check that ends an equilibration: the stage records that level or pressure after this, and a
  // checkpoint taken here would resume into the same equilibration again.
  if (done) return;
  if (options.interrupt != nullptr && *options.interrupt != 0) {
    const int sig = *options.interrupt;
    const char* name = sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : "a signal";
    if (!writes()) throw RunStopped(fmt::format("interrupted by {} at step {} (no output folder: nothing saved)", name, r.step));
    write_checkpoint();
    throw RunStopped(fmt::format("interrupted by {} at step {}: {}/checkpoint.h5 holds the run; continue it with "
                                 "--resume {}/checkpoint.h5",
                                 name, r.step, options.out_dir, options.out_dir));
  }
  if (options.stop_after >= 0 && r.step >= options.stop_after) {
    write_checkpoint();
    throw RunStopped(fmt::format("stopped at step {} (--stop-after {}): {}/checkpoint.h5 holds the run; continue it "
                                 "with --resume {}/checkpoint.h5",
                                 r.step, options.stop_after, options.out_dir, options.out_dir));
  }
  if (schedule_->checkpoint_due(r.step)) write_checkpoint();
}

Relaxation RunContext::relaxation(RelaxationMethod method) const {
  Relaxation r;
  r.method = method;
  if (method == RelaxationMethod::Cundall) r.local_damping = scene.cundall.damping;
  if (method != RelaxationMethod::Fire) return r;
  r.fire = scene.fire;
  r.cell.length = n_particles * scales.d_mean;
  r.cell.mass = scene.fire.cell_mass * scales.m_mean / n_particles;
  return r;
}

bool Budget::strained(const StepReport& r) const {
  return r.length[0] < min_length[0] || r.length[1] < min_length[1] || r.length[2] < min_length[2];
}

Equilibration RunContext::equilibrate(const std::string& stage, const Budget& budget, RelaxationMethod method) {
  equilibrium.reset();
  const CellControl control = config.cell;
  engine->set_cell_control(control);
  // Cundall and FIRE stages run their method while the handover criterion (every tolerance times the handover
  // factor) holds and damped dynamics while it does not: the gas is compacted by damped dynamics, the static
  // packing relaxed by the method, and a packing that starts to rearrange again (its largest force, stresses or
  // kinetic energy back past the handover tolerances) goes back to damped dynamics until it is static again.
  // FIRE that stalls (StallWatch) is given up: damped dynamics to the end of the equilibration.
  // The choice is made before each block of check_interval steps from the engine's report and the stall watch
  // alone, so a run resumed from a checkpoint chooses as the uninterrupted one did (FIRE's own state and the
  // watch are in the checkpoint).
  const bool fire = method == RelaxationMethod::Fire;
  const double factor = fire ? scene.fire.handover : scene.cundall.handover;
  EquilibriumParams loose = scene.equilibrium;
  loose.force_tolerance *= factor;
  loose.stress_tolerance *= factor;
  loose.kinetic_tolerance *= factor;
  AgnolinRoux handover(loose, scales.d_mean);
  const auto relaxes = [&] { return factor == 0 || handover.met(engine->report(), control, target); };
  // A resumed FIRE stage goes on with its FIRE state and stall watch. A resumed Cundall stage takes up the
  // method its first block runs without a progress line: the interrupted run announced that switch (unless it
  // fell on the very step of the checkpoint). The trajectory does not depend on this.
  const bool resumed_here = resuming() && engine->report().step == first_step;
  StallWatch& watch = position_.fire_watch;
  watch = resumed_here ? resume_->fire_watch : StallWatch{};
  bool relaxing =
      fire ? engine->fire_state().active : method == RelaxationMethod::Cundall && resumed_here && relaxes();
  engine->set_relaxation(relaxing ? relaxation(method) : Relaxation{});
  since_progress_.method = stage_share_.method = method;
  bool done = false;
  while (!done && !budget.exceeded_by(engine->report())) {
    if (method != RelaxationMethod::Damped) {
      const bool relax = !watch.stalled() && relaxes();
      if (relax != relaxing) {
        engine->set_relaxation(relax ? relaxation(method) : Relaxation{});
        relaxing = relax;
        if (relax && fire) watch.restart();
        if (watch.stalled()) {
          if (prints()) print_stall(stage);
        } else {
          ++since_progress_.switches;
          ++stage_share_.switches;
          if (options.verbosity == Verbosity::Verbose) {
            if (relax)
              print_handover(stage, method);
            else
              print_handover_lost(stage, factor, handover.unmet());
          }
        }
      }
    }
    const std::int64_t before = engine->report().step;
    const auto& r = engine->advance(
        std::min<std::int64_t>(scene.equilibrium.check_interval, budget.last - engine->report().step));
    since_progress_.count(r.step - before, relaxing);
    stage_share_.count(r.step - before, relaxing);
    done = equilibrium.met(r, control, target) && !budget.strained(r);
    if (fire && relaxing && !done) watch.check(equilibrium.unmet(), r.step, scene.fire.stall_steps);
    after_check(stage, r, done);
  }
  engine->set_relaxation(Relaxation{});
  const Equilibration out{done, !done && budget.strained(engine->report()), watch.stalled_at};
  watch = StallWatch{};
  return out;
}

void RunContext::write_log_row(const StepReport& r) {
  log_->row({static_cast<double>(r.step), r.time, r.dt, solid_volume / r.volume(), r.pressure(), r.stress[0],
             r.stress[1], r.stress[2], r.stress[3], r.stress[4], r.stress[5], r.length[0], r.length[1], r.length[2],
             r.kinetic_energy, r.elastic_energy, r.dissipated_energy, equilibrium.force_ratio(r, target),
             static_cast<double>(r.contacts), r.max_overlap_ratio, static_cast<double>(r.rebuilds), r.tilt[0], r.tilt[1],
             r.tilt[2]});
}

void RunContext::print_handover(const std::string& stage, RelaxationMethod method) {
  fmt::print(stderr, "[{}] step {:>9}  handover: {} from here\n", stage, engine->report().step, method_word(method));
}

void RunContext::print_handover_lost(const std::string& stage, double factor, const Unmet& lost) {
  Unmet u = lost;
  for (double* x : {&u.force, &u.torque, &u.stress, &u.kinetic}) *x = *x > 1.0 ? *x * factor : 0.0;
  fmt::print(stderr, "[{}] step {:>9}  handover criterion lost ({}): damped dynamics until it holds again\n", stage,
             engine->report().step, u.describe());
}

void RunContext::print_stall(const std::string& stage) {
  const StallWatch& w = position_.fire_watch;
  fmt::print(stderr,
             "[{}] step {:>9}  FIRE stalled: its worst criterion has not halved in {} steps (fire.stall_steps; "
             "{:.3g} x its tolerance at step {}, {}): damped dynamics to the end of this equilibration\n",
             stage, engine->report().step, w.stalled_at - w.mark_step, w.mark, w.mark_step,
             equilibrium.unmet().describe());
}

void RunContext::replace_engine(std::unique_ptr<Engine> next) {
  steps_by_threads_ = steps_by_threads();
  engine = std::move(next);
}

std::vector<std::int64_t> RunContext::steps_by_threads() const {
  std::vector<std::int64_t> sum = steps_by_threads_;
  const auto& now = engine->steps_by_threads();
  if (sum.size() < now.size()) sum.resize(now.size(), 0);
  for (std::size_t t = 0; t < now.size(); ++t) sum[t] += now[t];
  return sum;
}

void RunContext::print_progress(const std::string& stage, const StepReport& r) {
  const FireState& f = engine->fire_state();
  const std::string share = since_progress_.describe();
  fmt::print(stderr,
             "[{}] step {:>9}  t {:.4e} s  phi {:.5f}  P/P0 {:.5f}  Fmax/(a2P) {:.2e}  z {:.3f}  KE/Eel {:.1e}  "
             "{:.0f} steps/s{}{}{}\n",
             stage, r.step, r.time, solid_volume / r.volume(), r.pressure() / target,
             equilibrium.force_ratio(r, target), 2.0 * r.contacts / n_particles,
             r.elastic_energy > 0 ? r.loaded_kinetic_energy / r.elastic_energy : 0.0,
             schedule_->progress_rate(r.step, Clock::now()),
             r.threads > 0 ? fmt::format(" on {} thread{}", r.threads, r.threads == 1 ? "" : "s") : "",
             share.empty() ? "" : "  " + share,
             f.active ? fmt::format("  (FIRE dt/dt0 {:.3f} alpha {:.2e} resets {} in {} steps)", r.dt / f.base_dt,
                                    f.alpha, f.resets, f.steps)
                      : "");
  since_progress_ = MethodShare{since_progress_.method};
}

void RunContext::go_back_to(const EngineCheckpoint& earlier, const CellControl& cell) {
  steps_undone_ += engine->report().step - earlier.state.step;
  config.cell = cell;
  rebuild_engine(earlier);
}

analysis::Measurements RunContext::measure(const Snapshot& snap) const {
  return analysis::measure(snap, min_contacts());
}

void RunContext::write_frame() {
  auto& frames = schedule_->frames();
  const std::int64_t step = engine->report().step;
  if (!frames.empty() && frames.back().step == step) return;
  const Snapshot snap = engine->snapshot();
  const auto m = measure(snap);
  frames.push_back(write_vtk_frame(options.out_dir, static_cast<int>(frames.size()), snap, m));
  write_pvd(options.out_dir + "/particles.pvd", frames, &VtkFrame::particles);
  write_pvd(options.out_dir + "/contacts.pvd", frames, &VtkFrame::contacts);
  write_pvd(options.out_dir + "/cell.pvd", frames, &VtkFrame::cell);
  schedule_->framed(step);
}

// A checkpoint: the engine, plus where the loop stands (stage, its first step, output bookkeeping).
void RunContext::write_checkpoint() {
  if (!writes()) return;
  write_checkpoint_to(options.out_dir + "/checkpoint.h5");
  schedule_->checkpointed(engine->report().step);
}

void RunContext::write_checkpoint_to(const std::string& path) { write_checkpoint_to(path, engine->checkpoint()); }

void RunContext::write_checkpoint_to(const std::string& path, const EngineCheckpoint& engine_now) {
  if (engine_now.state.step != engine->report().step)
    throw std::logic_error("write_checkpoint_to: the engine checkpoint is not of the engine's current step");
  flush_log();  // every row the checkpoint counts is in log.csv
  ResumePosition pos = position_;
  pos.output = schedule_->marks();
  gs::write_checkpoint(path, engine_now, engine->snapshot(),
                       {scene.source_text, "{}", scene.stages[pos.stage].name}, to_run_position(pos));
}

void RunContext::flush_log() {
  if (log_) log_->flush();
}

}  // namespace gs::run
