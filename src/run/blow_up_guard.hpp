#pragma once
// The blow-up guard: after every check, a run whose forces or velocities are not finite, whose largest
// overlap exceeds numerics.max_overlap, whose beads' volume fills the cell (a solid fraction of 1 or more: overlaps
// far beyond the Hertz law's range), or whose kinetic energy exceeds P V stops with a RunError that says what to
// change. A stage that gives the beads kinetic energy on purpose (shake) declares it as an energy
// source: from then on the kinetic-energy limit is P V plus twice the largest such energy (later stages start
// with what is left of it), and while that stage runs a blow-up names the source's key.
#include <optional>
#include <string>

#include "grainstate/kernels/engine.hpp"
#include "grainstate/scene.hpp"

namespace gs::run {

// Kinetic energy a stage puts in (J), and the key and value that set it (e.g. "stages.2.velocity", 0.1).
struct EnergySource {
  double kinetic_energy = 0;
  std::string key;
  double value = 0;
};

class BlowUpGuard {
 public:
  // `solid_volume`: the beads' volume (m^3), which the cell must exceed.
  BlowUpGuard(const NumericsParams& numerics, double solid_volume)
      : numerics_(numerics), solid_volume_(solid_volume) {}
  // Throws RunError naming the stage, the step and the key to change; `target` is the stage's pressure.
  void check(const std::string& stage, const StepReport& r, double target) const;
  // The energy source of the stage now running; end_source() when that stage is over (its energy stays in
  // the limit).
  void set_source(EnergySource source);
  void end_source() { source_.reset(); }

 private:
  NumericsParams numerics_;
  double solid_volume_ = 0;
  std::optional<EnergySource> source_;
  double put_in_ = 0;  // the largest energy a source has put in

};

}  // namespace gs::run
