#include "campaign/ledger.hpp"

#include <fmt/format.h>

#include <filesystem>
#include <fstream>

namespace gs::campaign {
namespace {

namespace fs = std::filesystem;

nlohmann::json group_json(const GroupSpec& g) {
  nlohmann::json m = nlohmann::json::array();
  for (const auto& a : g.matrix) m.push_back(a.key);
  return {{"name", g.name}, {"scene", g.scene}, {"from", g.from}, {"letter", g.letter}, {"plot", g.plot},
          {"table", g.table.value_or(g.from.empty())}, {"matrix", m}};
}

}  // namespace

const char* status_name(Status s) {
  switch (s) {
    case Status::Pending: return "pending";
    case Status::Running: return "running";
    case Status::Done: return "done";
    case Status::Failed: return "failed";
    case Status::Skipped: return "skipped";
    case Status::Interrupted: return "interrupted";
  }
  return "?";
}

Ledger::Ledger(const Plan& plan, bool progress)
    : plan_(plan), records_(plan.runs.size()), progress_(progress), t0_(now_seconds()) {}

int Ledger::mark_complete_runs() {
  int n = 0;
  for (std::size_t k = 0; k < records_.size(); ++k)
    if (records_[k].status == Status::Pending && is_complete(plan_.runs[k])) {
      records_[k].status = Status::Skipped;
      records_[k].exit_code = 0;
      records_[k].message = "complete before this campaign started (same resolved scene)";
      ++n;
    }
  return n;
}

int Ledger::next_ready() {
  int best = -1;
  for (std::size_t k = 0; k < records_.size(); ++k) {
    auto& r = records_[k];
    if (r.status != Status::Pending) continue;
    const int s = plan_.runs[k].source;
    if (s < 0 || records_[s].status == Status::Done || records_[s].status == Status::Skipped) {
      if (best < 0 || plan_.runs[k].priority > plan_.runs[best].priority) best = static_cast<int>(k);
    } else if (records_[s].status == Status::Failed) {  // sources come first in the plan: one pass settles chains
      r.status = Status::Failed;
      r.message = fmt::format("not run: its source '{}' failed", plan_.runs[s].name);
    }
  }
  return best;
}

bool Ledger::finished() const {
  for (const auto& r : records_)
    if (r.status == Status::Pending || r.status == Status::Running) return false;
  return true;
}

bool Ledger::any(Status s) const {
  for (const auto& r : records_)
    if (r.status == s) return true;
  return false;
}

void Ledger::started(int k, const std::string& host) {
  records_[k].status = Status::Running;
  records_[k].started = now_seconds();
  records_[k].host = host;
  write();
  progress();
}

void Ledger::finished(int k, const Outcome& o) {
  auto& r = records_[k];
  r.status = o.exit_code == 0 ? Status::Done : o.exit_code == kExitStopped ? Status::Interrupted : Status::Failed;
  r.exit_code = o.exit_code;
  r.message = r.status == Status::Interrupted
                  ? "interrupted with a checkpoint: the campaign started again resumes it"
                  : o.message;
  r.wall_seconds = o.wall_seconds;
  r.finished = now_seconds();
  if (r.status == Status::Failed && progress_)
    fmt::print(stderr, "[campaign] run '{}' failed (exit {}): {}\n", plan_.runs[k].name, o.exit_code, o.message);
  write();
  progress();
}

nlohmann::json Ledger::to_json() const {
  nlohmann::json runs = nlohmann::json::array(), groups = nlohmann::json::array();
  for (const auto& g : plan_.spec.groups) groups.push_back(group_json(g));
  for (std::size_t k = 0; k < records_.size(); ++k) {
    const auto& p = plan_.runs[k];
    const auto& r = records_[k];
    runs.push_back({{"name", p.name}, {"group", p.group}, {"dir", "runs/" + p.name}, {"coords", p.coords},
                    {"source", p.source < 0 ? "" : plan_.runs[p.source].name}, {"scene_hash", p.hash},
                    {"state", status_name(r.status)}, {"exit_code", r.exit_code}, {"message", r.message},
                    {"wall_seconds", r.wall_seconds}, {"started", r.started}, {"finished", r.finished},
                    {"host", r.host}});
  }
  return {{"campaign", plan_.spec.name}, {"file", plan_.spec.path}, {"groups", groups},
          {"report", {{"keys", plan_.spec.report.keys}, {"over", plan_.spec.report.over}}}, {"runs", runs}};
}

void Ledger::write() const {
  const fs::path path = fs::path(plan_.out) / "campaign.json";
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp);
    out << to_json().dump(2) << "\n";
  }
  fs::rename(tmp, path);
}

void Ledger::progress() const {
  if (!progress_) return;
  int done = 0, running = 0, left = 0, failed = 0;
  double busy = 0;  // wall seconds of the runs finished here
  int timed = 0;
  for (const auto& r : records_) {
    if (r.status == Status::Done || r.status == Status::Skipped) ++done;
    if (r.status == Status::Running) ++running;
    if (r.status == Status::Pending) ++left;
    if (r.status == Status::Failed) ++failed;
    if (r.status == Status::Done) busy += r.wall_seconds, ++timed;
  }
  const double elapsed = now_seconds() - t0_;
  std::string estimate = "";
  if (timed > 0 && running + left > 0) {
    const double per_run = busy / timed;  // runs still running are counted as half done
    estimate = fmt::format(", ~{:.0f} s left", per_run * (left + 0.5 * running) / std::max(1, capacity_));
  }
  fmt::print(stderr, "[campaign] {} done, {} running, {} left, {} failed; {:.0f} s elapsed{}\n", done, running, left,
             failed, elapsed, estimate);
}

}  // namespace gs::campaign
