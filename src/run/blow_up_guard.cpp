#include "run/blow_up_guard.hpp"

#include <fmt/format.h>

#include "grainstate/run.hpp"

namespace gs::run {

void BlowUpGuard::check(const std::string& stage, const StepReport& r, double target) const {
  const auto& num = numerics_;
  const double V = r.volume();
  if (!r.finite)
    throw RunError(fmt::format(
        "stage '{}', step {}: non-finite forces or velocities (NaN/Inf). The time step ({:.3g} s) is too "
        "large for the contact stiffness: lower numerics.time_step_factor (now {})",
        stage, r.step, r.dt, num.time_step_factor));
  if (r.max_overlap_ratio > num.max_overlap)
    throw RunError(fmt::format(
        "stage '{}', step {}: runaway overlap h/d = {:.3g} exceeds numerics.max_overlap = {} (P = {:.3g} Pa, "
        "target {:.3g} Pa). The sample is being crushed faster than contacts can respond: lower "
        "numerics.max_inertia_number or numerics.time_step_factor, or raise numerics.max_overlap for very "
        "high pressures",
        stage, r.step, r.max_overlap_ratio, num.max_overlap, r.pressure(), target));
  if (r.kinetic_energy > target * V)
    throw RunError(fmt::format(
        "stage '{}', step {}: runaway kinetic energy ({:.3g} J > P V = {:.3g} J): the integration is unstable; "
        "lower numerics.time_step_factor (now {})",
        stage, r.step, r.kinetic_energy, target * V, num.time_step_factor));
}

}  // namespace gs::run
