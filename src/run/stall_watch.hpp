#pragma once
// Whether a FIRE equilibration still makes progress. Its measure is the worst Agnolin-Roux criterion (the
// largest of Unmet's ratios, value / tolerance): each check of FIRE that brings it to half its value at the
// last such mark or lower sets a new mark. A watch that has seen no mark for `stall_steps` steps of FIRE has
// stalled: the equilibration gives FIRE up and goes on by damped dynamics (RunContext::equilibrate). The
// watch is part of where a run stands (ResumePosition), so a resumed run gives up where the uninterrupted
// one did.
#include <cstdint>

#include "run/stopping_rule.hpp"

namespace gs::run {

// The largest of the four criteria's ratios.
double worst_ratio(const Unmet& u);

struct StallWatch {
  double mark = 0;                  // the worst ratio at the last mark
  std::int64_t mark_step = -1;      // the step of the last mark; -1: FIRE has not been checked since its start
  std::int64_t stalled_at = -1;     // the check at which FIRE stalled; -1: it has not

  // FIRE starts (again, after a lost handover): the next check sets the first mark.
  void restart() { mark_step = -1; }
  // A check of FIRE at `step` with the criteria `u`; true once FIRE has stalled, at this check or an earlier
  // one (stall_steps 0: never).
  bool check(const Unmet& u, std::int64_t step, std::int64_t stall_steps);
  bool stalled() const { return stalled_at >= 0; }
  bool idle() const { return mark_step < 0 && stalled_at < 0; }  // nothing a checkpoint needs to keep
};

}  // namespace gs::run
