#include "stages/stages.hpp"

namespace gs::run {

const char* const kBudgetExhausted = "step budget (max_steps) exhausted WITHOUT reaching its goal";

void CompressStage::replay(RunContext& ctx) const { ctx.hold_pressure(p_.pressure); }

StageOutcome CompressStage::run(RunContext& ctx, const StageRun& s, nlohmann::json& entry) const {
  ctx.hold_pressure(p_.pressure);
  ctx.engine->set_cell_control(ctx.config.cell);
  if (!s.resumed) ctx.retime(ctx.engine->report().max_contact_frequency);
  const double P = ctx.target;
  StageOutcome out;
  out.goal_reached = ctx.equilibrate(s.stage.name, {P, P, P}, s.first_step + p_.max_steps, p_.method);
  out.steps = ctx.engine->report().step - s.first_step;
  if (!out.goal_reached) entry["unmet"] = ctx.equilibrium.unmet().describe();
  return out;
}

const char* CompressStage::end_text(bool reached) { return reached ? "equilibrium reached" : kBudgetExhausted; }

}  // namespace gs::run
