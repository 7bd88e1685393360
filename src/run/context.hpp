#pragma once
// What the stages of a run drive: the engine and its configuration, the sample's scales, the material and
// target pressure in force, the equilibrium criterion, the blow-up guard and the output (log, VTK frames,
// progress lines, checkpoints). One context per run_scene call.
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "grainstate/io.hpp"
#include "grainstate/kernels/engine.hpp"
#include "grainstate/run.hpp"
#include "grainstate/scene.hpp"
#include "run/blow_up_guard.hpp"
#include "run/method_share.hpp"
#include "run/output_schedule.hpp"
#include "run/resume_position.hpp"
#include "run/stopping_rule.hpp"

namespace gs::run {

double seconds_since(Clock::time_point t0);

// Scales of the sample the run starts from: mean diameter, largest radius, smallest, mean and total mass.
struct SampleScales {
  double d_mean = 0, r_max = 0, m_min = 0, m_mean = 0, m_total = 0;
};
SampleScales scales_of(const ParticleData& p);
// stable_time_step (run.hpp) from the scales.
double stable_time_step(const Scene& scene, const SampleScales& sc, double pressure, double omega_observed);

// When an equilibration gives up: at step `last`, or at the first check at which the cell is shorter than
// `min_length` along an axis (0: no such limit), i.e. a sample strained past a limit.
struct Budget {
  std::int64_t last = 0;
  std::array<double, 3> min_length{};
  bool strained(const StepReport& r) const;  // whether the cell of `r` is shorter than min_length on an axis
  bool exceeded_by(const StepReport& r) const { return r.step >= last || strained(r); }
};

// How an equilibration ended.
struct Equilibration {
  bool reached = false;               // the Agnolin-Roux criterion holds
  bool strained_out = false;          // ended by the budget's min_length
  std::int64_t fire_stalled_at = -1;  // the check at which FIRE stalled (damped dynamics after it); -1: none
};

class RunContext {
 public:
  // The sample (a checkpoint, a state file or a new gas), its engine, then the output folder and log.
  RunContext(const Scene& scene, const RunOptions& options);
  RunContext(const RunContext&) = delete;
  RunContext& operator=(const RunContext&) = delete;

  const Scene& scene;
  const RunOptions& options;
  SampleScales scales;
  double n_particles = 0;
  double solid_volume = 0;
  std::int64_t first_step = 0;  // the engine's step when this process started (a state carries its count)

  MaterialParams material;  // in force: the scene's, with the stages' overrides so far
  // The configuration of the engines the run builds: its time step is the run's first, its cell control the
  // last one set, its skin the one in force (use_skin). Its material is set to the one in force by
  // rebuild_engine before each build (stages change the live engine's through set_material); the shake stage
  // builds its own engine from a copy with its own material.
  EngineConfig config;
  // The pressure of the last compress or triaxial stage; before one, the first stage's, or the default
  // pressure (1e4 Pa) when the scene starts with a dilate or shake stage.
  double target = 0;
  std::unique_ptr<Engine> engine;  // replaced by replace_engine only
  AgnolinRoux equilibrium;

  // A resumed run: where its checkpoint stood.
  bool resuming() const { return resume_.has_value(); }
  const ResumePosition& resume_position() const { return *resume_; }
  // The stage now running, and the step it began at: what checkpoints record.
  void begin_stage(std::size_t index, std::int64_t first_step);
  void restart_stage_at(std::int64_t first_step) { position_.stage_first_step = first_step; }
  const ResumePosition& position() const { return position_; }
  // The kinetic energy the stage now running puts in on purpose (raises the blow-up guard's limit for the rest
  // of the run; the guard names its key until the next begin_stage).
  void set_energy_source(EnergySource source) { guard_.set_source(std::move(source)); }
  // The progress of a stage that records rows as it goes (triaxial, stress_path, shear), recorded by checkpoints;
  // reset by begin_stage.
  StageProgress& stage_progress(StageProgress start);

  // The Verlet skin from now on, a fraction of the largest diameter (numerics.skin, a stage's `skin`): of
  // config, so of every engine built later; the live engine's is the caller's to set (Engine::set_skin).
  void use_skin(double fraction) { config.skin = fraction * 2.0 * scales.r_max; }
  // The cell's inertia from now on, in units of the sample's mass (numerics.cell_mass_factor, a stage's
  // cell_mass_factor): of config.cell, so of the stress controls made from it (stress_control).
  void use_cell_mass(double factor) { config.cell.mass = factor * scales.m_total; }
  // The cap on the cell's strain rates, as an inertia number (numerics.max_inertia_number, a stage's
  // max_inertia_number), for the stress controls made from now on.
  double max_inertia_number = 0;
  // The target pressure and isotropic stress control to it (config.cell): of the three normal stresses
  // (CellShape::Box), or also of the three shear stresses, to zero (CellShape::Free: the cell tilts); the live
  // engine's cell control is the caller's to set.
  void hold_pressure(double pressure, CellShape shape = CellShape::Box);
  bool writes() const { return !options.out_dir.empty(); }
  // Stress control of the three axes (the cell stays a box: zero shear rates); the strain-rate cap refers to
  // the mean of `sigma`.
  CellControl stress_control(const std::array<double, 3>& sigma) const;
  // Stress control of every component, normal and shear, to `sigma` (Voigt order xx yy zz yz xz xy; the
  // strain-rate cap refers to the mean normal stress); `strain` marks the components held at zero strain rate
  // instead (e.g. an oedometer's lateral strains).
  CellControl stress_control(const std::array<double, 6>& sigma, const std::array<bool, 6>& strain) const;
  // The engine's time step for the target pressure and the stiffest contact frequency seen.
  void retime(double omega_observed);
  // After a check in stage `stage`: the blow-up guard, the time step, then log row, frame, progress line and
  // checkpoint when due. `done`: the stage reached its goal (its last log row). Not done and at or past
  // RunOptions::stop_after: a checkpoint, then RunStopped.
  void after_check(const std::string& stage, const StepReport& r, bool done);
  // Steps under the cell control config.cell (set on the engine) until the Agnolin-Roux criterion holds for its
  // stress-controlled components or the budget is spent, by `method` (a stage's `method` key); a check past the budget's min_length is never one in equilibrium. FIRE
  // that stalls (fire.stall_steps) hands the rest to damped dynamics. The engine steps by damped dynamics
  // afterwards.
  Equilibration equilibrate(const std::string& stage, const Budget& budget, RelaxationMethod method);
  // The engine's relaxation for a stage's `method`: Cundall's alpha from [cundall]; FIRE's cell coordinates
  // scaled by N a and fire.cell_mass m_mean / N.
  Relaxation relaxation(RelaxationMethod method) const;

  // The run goes back to `earlier`, a checkpoint of its engine at an earlier step: the engine is rebuilt from it
  // with config (its material set to the one in force, its cell control to `cell`). The steps run since it
  // count in steps_undone().
  void go_back_to(const EngineCheckpoint& earlier, const CellControl& cell);
  // A new engine from `start` (a State, or an EngineCheckpoint of this run's engine) with config, its material
  // set to the one in force.
  template <class Start>
  void rebuild_engine(const Start& start) {
    config.material = material;
    replace_engine(make_engine(start, config));
  }
  // `next` steps from now on, in place of the engine (whose steps_by_threads count on in steps_by_threads()).
  void replace_engine(std::unique_ptr<Engine> next);
  // Steps this process ran in step sessions of each team size (Engine::steps_by_threads), over its engines.
  std::vector<std::int64_t> steps_by_threads() const;
  // Steps this process ran and then went back over (go_back_to): with the engine's step count since
  // first_step, the steps it ran.
  std::int64_t steps_undone() const { return steps_undone_; }

  // The rattler rule of the material in force (backbone_min_contacts), and the measurements of `snap` by it.
  int min_contacts() const { return backbone_min_contacts(material.friction); }
  analysis::Measurements measure(const Snapshot& snap) const;

  // A VTK frame of the engine's state (none when the last frame is of this step) and the series of its files.
  void write_frame();
  // DIR/checkpoint.h5, from which --resume continues the run.
  void write_checkpoint();
  // A checkpoint of the run as it stands at `path` (also a state file), e.g. a triaxial level's state to go
  // back to; the output schedule does not count it. `engine_now`: the engine's checkpoint() at this step, when
  // the caller has it already.
  void write_checkpoint_to(const std::string& path);
  void write_checkpoint_to(const std::string& path, const EngineCheckpoint& engine_now);
  void flush_log();

  // The stage's steps by its relaxation method and by damped dynamics so far (reset by begin_stage).
  const MethodShare& stage_share() const { return stage_share_; }
  bool prints() const { return options.verbosity != Verbosity::Quiet; }

 private:
  struct Start;  // what the run starts from
  static Start load_start(const Scene& scene, const RunOptions& options);
  RunContext(const Scene& scene, const RunOptions& options, Start start);
  void write_log_row(const StepReport& r);
  void print_progress(const std::string& stage, const StepReport& r);
  // The switch to `method` at the handover (Verbosity::Verbose).
  void print_handover(const std::string& stage, RelaxationMethod method);
  // The switch back to damped dynamics, with the criteria missed at the handover tolerances (`lost`, the
  // handover rule's record) restated in the stopping rule's units.
  void print_handover_lost(const std::string& stage, double factor, const Unmet& lost);
  // The switch from stalled FIRE to damped dynamics, with the watch's last mark.
  void print_stall(const std::string& stage);

  std::optional<ResumePosition> resume_;
  ResumePosition position_;
  BlowUpGuard guard_;
  std::optional<OutputSchedule> schedule_;
  std::unique_ptr<CsvLog> log_;
  std::int64_t steps_undone_ = 0;
  std::vector<std::int64_t> steps_by_threads_;  // of the engines replaced so far
  MethodShare since_progress_, stage_share_;     // since the last progress line; in the stage now running
};

}  // namespace gs::run
