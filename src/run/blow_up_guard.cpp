#include "run/blow_up_guard.hpp"

#include <fmt/format.h>

#include <algorithm>

#include "grainstate/run.hpp"

namespace gs::run {

void BlowUpGuard::set_source(EnergySource source) {
  put_in_ = std::max(put_in_, source.kinetic_energy);
  source_ = std::move(source);
}

void BlowUpGuard::check(const std::string& stage, const StepReport& r, double target) const {
  const auto& num = numerics_;
  const double V = r.volume();
  // What to change: the source's key for a stage that drives the beads, else the integration's settings.
  const std::string source =
      source_ ? fmt::format("lower {} (now {:g}), which drives the collisions", source_->key, source_->value) : "";
  if (!r.finite)
    throw RunError(fmt::format(
        "stage '{}', step {}: non-finite forces or velocities (NaN/Inf). The time step ({:.3g} s) is too "
        "large for the contact stiffness: {}",
        stage, r.step, r.dt,
        source_ ? source : fmt::format("lower numerics.time_step_factor (now {})", num.time_step_factor)));
  if (r.max_overlap_ratio > num.max_overlap)
    throw RunError(fmt::format(
        "stage '{}', step {}: runaway overlap h/d = {:.3g} exceeds numerics.max_overlap = {} (P = {:.3g} Pa, "
        "target {:.3g} Pa). {}",
        stage, r.step, r.max_overlap_ratio, num.max_overlap, r.pressure(), target,
        source_ ? "The collisions crush the contacts: " + source + ", or raise numerics.max_overlap"
                : "The sample is being crushed faster than contacts can respond: lower numerics.max_inertia_number "
                  "or numerics.time_step_factor, or raise numerics.max_overlap for very high pressures"));
  if (!(solid_volume_ < V))
    throw RunError(fmt::format(
        "stage '{}', step {}: the beads' volume fills the cell (solid fraction {:.4g} >= 1 at P = {:.3g} Pa, target "
        "{:.3g} Pa): the contacts overlap far beyond the range of the Hertz law; lower the pressure",
        stage, r.step, solid_volume_ / V, r.pressure(), target));
  const double limit = target * V + 2 * put_in_;
  if (r.kinetic_energy > limit)
    throw RunError(fmt::format(
        "stage '{}', step {}: runaway kinetic energy ({:.3g} J > {:.3g} J{}): the integration is unstable; {}",
        stage, r.step, r.kinetic_energy, limit, put_in_ > 0 ? ", P V plus twice the energy shaking put in" : " = P V",
        source_ ? source + ", or numerics.time_step_factor"
                : fmt::format("lower numerics.time_step_factor (now {})", num.time_step_factor)));
}

}  // namespace gs::run
