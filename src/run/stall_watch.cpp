#include "run/stall_watch.hpp"

#include <algorithm>

namespace gs::run {

double worst_ratio(const Unmet& u) { return std::max({u.force, u.torque, u.stress, u.kinetic}); }

bool StallWatch::check(const Unmet& u, std::int64_t step, std::int64_t stall_steps) {
  if (stalled()) return true;
  const double w = worst_ratio(u);
  if (mark_step < 0 || w <= 0.5 * mark) {
    mark = w;
    mark_step = step;
    return false;
  }
  if (stall_steps > 0 && step - mark_step >= stall_steps) stalled_at = step;
  return stalled();
}

}  // namespace gs::run
