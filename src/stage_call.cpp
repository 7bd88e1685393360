#include "stage_call.hpp"

#include <fmt/format.h>

#include "run/output_folder.hpp"
#include "stages/stages.hpp"

namespace gs::run {
namespace {

// The end of a stage: its progress lines, its summary entry's outcome and measurements, its state file.
void finish_stage(RunContext& ctx, const StageParams& stage, const StageResult& sr, nlohmann::json& sj) {
  const auto& opt = ctx.options;
  if (ctx.prints()) {
    const char* what = std::visit([&](const auto& p) { return stage_of(p).end_text(sr.equilibrium); }, stage.params);
    const std::string share = ctx.stage_share().describe();
    fmt::print(stderr, "[{}] {} after {} steps ({:.1f} s{})\n", stage.name, what, sr.steps, sr.wall_seconds,
               share.empty() ? "" : "; " + share);
    if (sj.contains("unmet"))
      fmt::print(stderr, "[{}] unmet at the last check: {} (raise stages.{}.max_steps, or the tolerance named)\n",
                 stage.name, sj["unmet"].get<std::string>(), stage.entry);
  }
  sj["steps"] = sr.steps;
  sj["equilibrium"] = sr.equilibrium;
  sj["wall_seconds"] = sr.wall_seconds;
  if (!stage.save_state && !traits_of(stage).measured) return;
  const Snapshot snap = ctx.engine->snapshot();
  const auto m = ctx.measure(snap);
  const auto mj = measurements_json(m);
  for (const char* key : {"phi", "z_star", "z", "rattler_fraction", "pressure", "bulk_voigt", "bulk_reuss"})
    sj[key] = mj[key];
  if (ctx.writes() && stage.save_state) {
    const std::string file = saved_state_file(stage.name);
    write_state(saved_state_path(opt.out_dir, file), snap, {ctx.scene.source_text, sj.dump(), stage.name});
    sj["state"] = file;
  }
}

}  // namespace

void enter_stage(RunContext& ctx, const StageParams& stage) {
  if (stage.friction) ctx.material.friction = *stage.friction;
  if (stage.damping_ratio) ctx.material.damping_ratio = *stage.damping_ratio;
  if (stage.skin) ctx.use_skin(*stage.skin);
  if (stage.max_inertia_number) ctx.max_inertia_number = *stage.max_inertia_number;
  if (stage.cell_mass_factor) ctx.use_cell_mass(*stage.cell_mass_factor);
}

void replay_stage(RunContext& ctx, const StageParams& stage) {
  std::visit([&](const auto& p) { stage_of(p).replay(ctx); }, stage.params);
}

StageResult run_stage(RunContext& ctx, std::size_t k, bool resumed, nlohmann::json& sj) {
  const auto& stage = ctx.scene.stages[k];
  const auto t_stage = Clock::now();
  // the material and skin in force, on the engine the stage steps (a resumed stage's: the checkpoint's)
  if (resumed || !traits_of(stage).builds_engine) {
    ctx.engine->set_material(ctx.material);
    ctx.engine->set_skin(ctx.config.skin);
  }
  StageResult sr;
  sr.name = stage.name;
  sj = {{"name", stage.name}, {"type", kind_name(stage.kind())}};
  const std::int64_t first = resumed ? ctx.resume_position().stage_first_step : ctx.engine->report().step;
  ctx.begin_stage(k, first);
  const StageRun s{stage, k, first, resumed};
  const auto out = std::visit([&](const auto& p) { return stage_of(p).run(ctx, s, sj); }, stage.params);
  sr.equilibrium = out.goal_reached;
  sr.steps = out.steps;
  sr.wall_seconds = seconds_since(t_stage);
  finish_stage(ctx, stage, sr, sj);
  return sr;
}

}  // namespace gs::run
