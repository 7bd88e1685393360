#include "campaign/launch.hpp"

#include "run/folder_lock.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

extern char** environ;

namespace gs::campaign {
namespace {

namespace fs = std::filesystem;

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

bool hash_matches(const PlannedRun& r) {
  const auto j = nlohmann::json::parse(read_text(fs::path(r.dir) / "campaign_run.json"), nullptr, false);
  return !j.is_discarded() && j.is_object() && j.value("scene_hash", "") == r.hash;
}

// This process's environment with `extra` (NAME=VALUE) replacing entries of the same names.
std::vector<std::string> child_environment(const std::vector<std::string>& extra) {
  std::map<std::string, std::string> env;
  for (char** e = environ; *e; ++e) {
    const std::string s(*e);
    env[s.substr(0, s.find('='))] = s;
  }
  for (const auto& s : extra) env[s.substr(0, s.find('='))] = s;
  std::vector<std::string> out;
  for (const auto& [k, v] : env) out.push_back(v);
  return out;
}

std::string last_error_line(const std::string& log) {
  std::ifstream in(log);
  std::string line, last;
  while (std::getline(in, line))
    if (line.rfind("error:", 0) == 0) last = line;
  return last;
}

}  // namespace

nlohmann::json to_json(const LaunchSpec& s) { return {{"argv", s.argv}, {"log", s.log}, {"env", s.env}}; }
LaunchSpec launch_from_json(const nlohmann::json& j) {
  return {j.at("argv").get<std::vector<std::string>>(), j.at("log").get<std::string>(),
          j.at("env").get<std::vector<std::string>>()};
}

bool is_complete(const PlannedRun& r) {
  const fs::path summary = fs::path(r.dir) / "summary.json";
  if (!fs::exists(summary) || !hash_matches(r)) return false;
  return !nlohmann::json::parse(read_text(summary), nullptr, false).is_discarded();
}

LaunchSpec prepare_launch(const PlannedRun& r, const std::string& exe, int threads, std::vector<std::string> env) {
  const fs::path dir(r.dir);
  // a run still running in DIR (left by a campaign that was killed) keeps its folder: this run fails, naming it
  { const run::FolderLock in_use(r.dir, "grainstate campaign, readying the folder"); }
  const bool resume = fs::exists(dir / "checkpoint.h5") && !fs::exists(dir / "summary.json") && hash_matches(r);
  if (!resume) fs::remove_all(dir);
  fs::create_directories(dir);
  fs::remove(dir / "summary.json");
  const nlohmann::json record = {{"name", r.name}, {"scene", r.scene}, {"overrides", r.overrides},
                                 {"scene_hash", r.hash}, {"resumed", resume}};
  std::ofstream(dir / "campaign_run.json") << record.dump(2) << "\n";
  LaunchSpec s;
  s.argv = {exe, "run", r.scene, "--out", r.dir, "--threads", std::to_string(threads), "--quiet"};
  if (resume) s.argv.insert(s.argv.end(), {"--resume", (dir / "checkpoint.h5").string()});
  if (!r.overrides.empty()) {  // --set takes every argument after it
    s.argv.push_back("--set");
    s.argv.insert(s.argv.end(), r.overrides.begin(), r.overrides.end());
  }
  s.log = (dir / "run.log").string();
  s.env = std::move(env);
  return s;
}

pid_t spawn_run(const LaunchSpec& s) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, s.log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&fa, STDOUT_FILENO, STDERR_FILENO);
  posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  std::vector<char*> argv, envp;
  std::vector<std::string> env = child_environment(s.env);
  for (const auto& a : s.argv) argv.push_back(const_cast<char*>(a.c_str()));
  for (const auto& e : env) envp.push_back(const_cast<char*>(e.c_str()));
  argv.push_back(nullptr);
  envp.push_back(nullptr);
  // the run in a process group of its own: a Ctrl-C on the terminal reaches the campaign, which passes it on once
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attr, 0);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv[0], &fa, &attr, argv.data(), envp.data());
  posix_spawnattr_destroy(&attr);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) throw std::runtime_error(fmt::format("cannot start '{}': {}", s.argv[0], std::strerror(rc)));
  return pid;
}

Outcome outcome_of(int status, const LaunchSpec& s, double wall_seconds) {
  Outcome o;
  o.wall_seconds = wall_seconds;
  if (WIFEXITED(status)) o.exit_code = WEXITSTATUS(status);
  else if (WIFSIGNALED(status)) o.exit_code = 128 + WTERMSIG(status);
  else o.exit_code = 3;
  if (o.exit_code != 0) {
    o.message = last_error_line(s.log);
    if (o.message.empty() && WIFSIGNALED(status))
      o.message = fmt::format("killed by signal {} ({})", WTERMSIG(status), strsignal(WTERMSIG(status)));
    if (o.message.empty()) o.message = fmt::format("exit code {}", o.exit_code);
  }
  return o;
}

Outcome run_to_end(const LaunchSpec& s) {
  const double t0 = now_seconds();
  pid_t pid = 0;
  try {
    pid = spawn_run(s);
  } catch (const std::exception& e) {
    return {3, e.what(), 0};
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return outcome_of(status, s, now_seconds() - t0);
}

// The running binary itself, even when its file has been replaced since (a rebuild during a campaign).
std::string self_exe() { return "/proc/self/exe"; }

double now_seconds() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace gs::campaign
