#pragma once
// The state of every run of a campaign, written to OUT/campaign.json (atomically: .tmp, then rename) after
// every change, and a progress line on stderr. campaign.json also carries what `grainstate report` needs
// (groups, report keys, each run's folder and matrix coordinates).
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "campaign/launch.hpp"
#include "campaign/plan.hpp"

namespace gs::campaign {

// Interrupted: stopped by a signal with a checkpoint (exit code 4); the campaign started again resumes it.
enum class Status { Pending, Running, Done, Failed, Skipped, Interrupted };
const char* status_name(Status s);

struct RunRecord {
  Status status = Status::Pending;
  int exit_code = -1;
  std::string message;
  double wall_seconds = 0;
  double started = 0, finished = 0;  // seconds since the epoch (0: not yet)
  std::string host;                  // where it ran (MPI: the rank)
};

class Ledger {
 public:
  Ledger(const Plan& plan, bool progress);

  const Plan& plan() const { return plan_; }
  const RunRecord& operator[](std::size_t k) const { return records_[k]; }
  std::size_t size() const { return records_.size(); }

  // Runs already complete become Skipped; returns how many.
  int mark_complete_runs();
  // The ready Pending run (source Done or Skipped) of highest priority, the first in the plan among equals
  // (-1: none now); Pending runs whose source failed are marked Failed on the way.
  int next_ready();
  bool finished() const;  // nothing Pending or Running
  bool any(Status s) const;  // whether some run has status s

  void started(int k, const std::string& host);
  void finished(int k, const Outcome& o);

  void set_capacity(int runs_at_once) { capacity_ = runs_at_once; }  // for the estimate of the time left
  void write() const;     // OUT/campaign.json
  void progress() const;  // one line on stderr (when enabled)

 private:
  nlohmann::json to_json() const;
  const Plan& plan_;
  std::vector<RunRecord> records_;
  bool progress_;
  double t0_;
  int capacity_ = 1;
};

}  // namespace gs::campaign
