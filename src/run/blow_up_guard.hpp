#pragma once
// The blow-up guard: after every check, a run whose forces or velocities are not finite, whose largest
// overlap exceeds numerics.max_overlap, or whose kinetic energy exceeds P V stops with a RunError that says
// what to change.
#include <string>

#include "grainstate/kernels/engine.hpp"
#include "grainstate/scene.hpp"

namespace gs::run {

class BlowUpGuard {
 public:
  explicit BlowUpGuard(const NumericsParams& numerics) : numerics_(numerics) {}
  // Throws RunError naming the stage, the step and the key to change; `target` is the stage's pressure.
  void check(const std::string& stage, const StepReport& r, double target) const;

 private:
  NumericsParams numerics_;
};

}  // namespace gs::run
