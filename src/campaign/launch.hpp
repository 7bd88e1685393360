#pragma once
// One run as a child process of this binary: `grainstate run SCENE --out DIR --threads T --quiet [--resume]
// --set ...`, its stdout and stderr in DIR/run.log. A crash or blow-up of the child ends only that run.
#include <sys/types.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "campaign/plan.hpp"
#include "grainstate/run.hpp"  // kExitStopped

namespace gs::campaign {

struct LaunchSpec {
  std::vector<std::string> argv;
  std::string log;                    // DIR/run.log
  std::vector<std::string> env;       // NAME=VALUE set for the child on top of this process's environment
};
nlohmann::json to_json(const LaunchSpec& s);
LaunchSpec launch_from_json(const nlohmann::json& j);

struct Outcome {
  int exit_code = 0;    // the child's; 128 + N when killed by signal N
  std::string message;  // the last "error:" line of run.log ("" when it succeeded)
  double wall_seconds = 0;
};

// True when DIR/summary.json is complete JSON and DIR/campaign_run.json holds this run's hash.
bool is_complete(const PlannedRun& r);

// Readies DIR for the run: a checkpoint of the same resolved scene is resumed, anything else is removed;
// DIR/campaign_run.json records the hash. `exe`: this binary; `env`: e.g. OMP_PLACES for the child.
LaunchSpec prepare_launch(const PlannedRun& r, const std::string& exe, int threads, std::vector<std::string> env);

pid_t spawn_run(const LaunchSpec& s);                            // throws std::runtime_error when it cannot
Outcome outcome_of(int wait_status, const LaunchSpec& s, double wall_seconds);
Outcome run_to_end(const LaunchSpec& s);                         // spawn and wait

std::string self_exe();                                          // "/proc/self/exe"
double now_seconds();                                            // wall clock, seconds since the epoch

}  // namespace gs::campaign
