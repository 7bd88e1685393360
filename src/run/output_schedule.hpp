#pragma once
// When a run writes: a log.csv row at its first check, every output.log_interval steps and at the end of each
// stage; a VTK frame every output.vtk_interval steps (0: none during the run); a progress line every
// output.progress_seconds of wall time; a checkpoint every output.checkpoint_interval steps. Decisions and
// bookkeeping only: the run context does the writing.
#include <chrono>
#include <cstdint>

#include "grainstate/scene.hpp"
#include "run/resume_position.hpp"

namespace gs::run {

using Clock = std::chrono::steady_clock;

class OutputSchedule {
 public:
  // writes: an output folder exists (log, frames, checkpoints); progress: progress lines wanted. `step` is
  // where the run starts, `marks` what earlier runs of it wrote (a resumed run's checkpoint).
  OutputSchedule(const OutputParams& params, bool writes, bool progress, std::int64_t step, OutputMarks marks,
                 Clock::time_point now);

  bool log_due(std::int64_t step, bool stage_done) const;
  void logged(std::int64_t step) { marks_.last_log = step; }
  bool frame_due(std::int64_t step) const;
  void framed(std::int64_t step) { marks_.last_vtk = step; }
  bool progress_due(Clock::time_point now) const;
  // Steps per second since the last progress line (progressed() then makes the new line the last).
  double progress_rate(std::int64_t step, Clock::time_point now) const;
  void progressed(std::int64_t step, Clock::time_point now);
  bool checkpoint_due(std::int64_t step) const;
  void checkpointed(std::int64_t step) { last_checkpoint_ = step; }

  const OutputMarks& marks() const { return marks_; }
  std::vector<VtkFrame>& frames() { return marks_.frames; }

 private:
  OutputParams params_;
  bool writes_, progress_;
  OutputMarks marks_;
  std::int64_t last_checkpoint_;
  Clock::time_point t_progress_;
  std::int64_t progress_step_;
};

}  // namespace gs::run
