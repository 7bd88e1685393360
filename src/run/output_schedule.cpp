#include "run/output_schedule.hpp"

namespace gs::run {
namespace {
double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }
}  // namespace

OutputSchedule::OutputSchedule(const OutputParams& params, bool writes, bool progress, std::int64_t step,
                               OutputMarks marks, Clock::time_point now)
    : params_(params),
      writes_(writes),
      progress_(progress),
      marks_(std::move(marks)),
      last_checkpoint_(step),
      t_progress_(now),
      progress_step_(step) {}

bool OutputSchedule::log_due(std::int64_t step, bool stage_done) const {
  return writes_ && (marks_.last_log < 0 || step - marks_.last_log >= params_.log_interval || stage_done);
}

bool OutputSchedule::frame_due(std::int64_t step) const {
  return writes_ && params_.vtk_interval > 0 && step - marks_.last_vtk >= params_.vtk_interval;
}

bool OutputSchedule::progress_due(Clock::time_point now) const {
  return progress_ && params_.progress_seconds > 0 && seconds(now - t_progress_) >= params_.progress_seconds;
}

double OutputSchedule::progress_rate(std::int64_t step, Clock::time_point now) const {
  return (step - progress_step_) / seconds(now - t_progress_);
}

void OutputSchedule::progressed(std::int64_t step, Clock::time_point now) {
  t_progress_ = now;
  progress_step_ = step;
}

bool OutputSchedule::checkpoint_due(std::int64_t step) const {
  return writes_ && params_.checkpoint_interval > 0 && step - last_checkpoint_ >= params_.checkpoint_interval;
}

}  // namespace gs::run
