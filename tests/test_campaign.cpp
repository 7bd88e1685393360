// Campaigns: the same summaries as single runs (locally with --jobs, and under mpirun), dependencies run after
// their sources, an interrupted campaign completes only what is missing, aggregation, bad campaign files.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "campaign/cli.hpp"
#include "campaign/ledger.hpp"
#include "campaign/report.hpp"
#include "grainstate/scene.hpp"
#include "run/folder_lock.hpp"
#include "testing_paths.hpp"
#include "testing_samples.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const std::string kScenes = std::string(GRAINSTATE_SOURCE_DIR) + "/scenes/";

// Three procedure-A preparations of 150 beads and a two-pressure sweep from the first: four runs, one
// depending on another. Short budgets: the runs end unequilibrated, which is all the comparisons need.
std::string small_campaign() {
  return "name = \"small\"\n"
         "[[runs]]\nname = \"A\"\nletter = \"A\"\nscene = \"" + kScenes + "procedure_A.toml\"\n"
         "set = [\"sample.particles=150\", \"stages.0.max_steps=2000\", \"output.progress_seconds=0\"]\n"
         "[runs.matrix]\n\"sample.seed\" = [1, 2, 3]\n"
         "[[runs]]\nname = \"sweep\"\nfrom = \"A_seed1\"\nplot = \"sweep\"\nscene = \"" + kScenes + "sweep.toml\"\n"
         "set = [\"stages.0.pressure=[1e4, 1e5]\", \"stages.0.max_steps=1000\"]\n";
}
const char* kRuns[] = {"A_seed1", "A_seed2", "A_seed3", "sweep_seed1"};

using gs::testing::read_text;

using gs::testing::run_cli;

// A summary without the keys that measure the machine rather than the run (at any depth).
json comparable(json j) {
  if (j.is_object()) {
    for (const char* k : {"wall_seconds", "particle_steps_per_second", "neighbor_seconds"}) j.erase(k);
    for (auto& [k, v] : j.items()) v = comparable(v);
  } else if (j.is_array()) {
    for (auto& v : j) v = comparable(v);
  }
  return j;
}
json summary(const fs::path& run_dir) { return comparable(json::parse(read_text(run_dir / "summary.json"))); }

// The runs listed in DIR/campaign.json, by name.
std::map<std::string, json> runs_of(const fs::path& campaign_dir) {
  const json c = json::parse(read_text(campaign_dir / "campaign.json"));
  std::map<std::string, json> runs;
  for (const auto& run : c.at("runs")) runs[run.at("name").get<std::string>()] = run;
  return runs;
}

// Made once per test process: the campaign file, the four runs one by one with `grainstate run`, and the
// campaign with --jobs 2.
struct Reference {
  fs::path root, file, singles, local;
  Reference() {
    root = gs::testing::scratch_path("gs_campaign_ref");
    fs::remove_all(root);
    fs::create_directories(root);
    file = root / "small.toml";
    std::ofstream(file) << small_campaign();
    singles = root / "singles";
    for (int seed = 1; seed <= 3; ++seed)
      EXPECT_EQ(run_cli({"run", kScenes + "procedure_A.toml", "--threads", "1", "--quiet", "--out",
                         (singles / kRuns[seed - 1]).string(), "--set", "sample.particles=150", "stages.0.max_steps=2000",
                         "output.progress_seconds=0", "sample.seed=" + std::to_string(seed)})
                    .code,
                0);
    // --out before --set: --set takes every argument after it
    EXPECT_EQ(run_cli({"run", kScenes + "sweep.toml", "--out", (singles / "sweep_seed1").string(), "--threads", "1",
                       "--quiet", "--set", "stages.0.pressure=[1e4, 1e5]", "stages.0.max_steps=1000",
                       "sample.from=" + (singles / "A_seed1" / "state.h5").string()})
                  .code,
              0);
    local = root / "local";
    const auto r = run_cli({"campaign", file.string(), "--out", local.string(), "--jobs", "2", "--threads", "1", "--quiet"});
    EXPECT_EQ(r.code, 0) << r.err;
  }
  ~Reference() { fs::remove_all(root); }
};
const Reference& reference() {
  static const Reference r;
  return r;
}

void expect_summaries_match_singles(const fs::path& campaign_dir) {
  for (const char* name : kRuns)
    EXPECT_EQ(summary(campaign_dir / "runs" / name), summary(reference().singles / name)) << name;
}

TEST(Campaign, JobsGiveTheSummariesOfSingleRuns) {
  expect_summaries_match_singles(reference().local);
  const auto runs = runs_of(reference().local);
  ASSERT_EQ(runs.size(), 4u);
  for (const auto& [name, r] : runs) EXPECT_EQ(r.at("state"), "done") << name;
  EXPECT_TRUE(fs::exists(reference().local / "table.md"));
  EXPECT_TRUE(fs::exists(reference().local / "table.csv"));
}

TEST(Campaign, MpiRanksGiveTheSummariesOfSingleRunsAndRespectDependencies) {
  if (!gs::campaign::built_with_mpi()) GTEST_SKIP() << "this grainstate was built without MPI";
  if (std::system("command -v mpirun > /dev/null 2>&1") != 0) GTEST_SKIP() << "no mpirun on the PATH";
  const fs::path out = reference().root / "mpi";
  const auto r = run_cli({"campaign", reference().file.string(), "--out", out.string(), "--threads", "1", "--quiet"},
                         {{"mpirun", "-n", "3", "--oversubscribe"},
                          {"OMPI_ALLOW_RUN_AS_ROOT=1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1",
                           "OMPI_MCA_rmaps_base_oversubscribe=1"}});
  ASSERT_EQ(r.code, 0) << r.err;
  expect_summaries_match_singles(out);
  auto runs = runs_of(out);
  EXPECT_GE(runs["sweep_seed1"]["started"].get<double>(), runs["A_seed1"]["finished"].get<double>());
  EXPECT_NE(runs["A_seed1"]["host"], "local");
  EXPECT_EQ(read_text(out / "table.md"), read_text(reference().local / "table.md"));
}

// Under mpirun every rank ends when rank 0 has nothing to hand out: a dry run, and a campaign whose output folder
// another process holds (exit 1, the folder named).
TEST(Campaign, UnderMpirunADryRunAndAFolderInUseEndEveryRank) {
  if (!gs::campaign::built_with_mpi()) GTEST_SKIP() << "this grainstate was built without MPI";
  if (std::system("command -v mpirun > /dev/null 2>&1") != 0) GTEST_SKIP() << "no mpirun on the PATH";
  gs::testing::CliOptions mpi{{"mpirun", "-n", "2", "--oversubscribe"},
                              {"OMPI_ALLOW_RUN_AS_ROOT=1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1",
                               "OMPI_MCA_rmaps_base_oversubscribe=1"},
                              std::chrono::seconds(120),
                              ""};
  const fs::path dry = reference().root / "mpi_dry";
  const auto d = run_cli({"campaign", reference().file.string(), "--out", dry.string(), "--dry-run"}, mpi);
  ASSERT_TRUE(d.exited) << "a rank did not end";
  EXPECT_EQ(d.code, 0) << d.err;
  EXPECT_FALSE(fs::exists(dry));

  const fs::path held = reference().root / "mpi_held";
  const gs::run::FolderLock lock(held.string(), "the test");
  const auto h = run_cli({"campaign", reference().file.string(), "--out", held.string(), "--quiet"}, mpi);
  ASSERT_TRUE(h.exited) << "a rank did not end";
  EXPECT_EQ(h.code, 1) << h.err;
  EXPECT_NE(h.err.find(held.string()), std::string::npos) << h.err;
}

// The CLI built without MPI (GRAINSTATE_MPI=OFF, or no MPI found) runs a campaign on this machine with the
// same summaries, and refuses to start under a launcher, where every rank would run the whole campaign.
TEST(Campaign, BuildWithoutMpiRunsOnOneMachineAndRefusesALauncher) {
  gs::testing::CliOptions without_mpi;
  without_mpi.program = GRAINSTATE_CLI_WITHOUT_MPI;
  const fs::path out = reference().root / "without_mpi";
  const auto r = run_cli({"campaign", reference().file.string(), "--out", out.string(), "--jobs", "2", "--threads", "1",
                          "--quiet"},
                         without_mpi);
  ASSERT_EQ(r.code, 0) << r.err;
  expect_summaries_match_singles(out);
  EXPECT_EQ(read_text(out / "table.md"), read_text(reference().local / "table.md"));

  without_mpi.env = {"OMPI_COMM_WORLD_SIZE=2"};  // what mpirun sets for its ranks
  const fs::path launched = reference().root / "without_mpi_launched";
  const auto l = run_cli({"campaign", reference().file.string(), "--out", launched.string(), "--quiet"}, without_mpi);
  EXPECT_EQ(l.code, 1) << l.err;
  EXPECT_NE(l.err.find("built without MPI"), std::string::npos) << l.err;
  EXPECT_FALSE(fs::exists(launched));
}

bool complete_json(const fs::path& p) {
  return fs::exists(p) && !json::parse(read_text(p), nullptr, false).is_discarded();
}

TEST(Campaign, KilledAndRestartedCompletesOnlyWhatIsMissing) {
  const fs::path out = reference().root / "killed";
  const pid_t pid = fork();
  if (pid == 0) {
    setpgid(0, 0);
    execl(GRAINSTATE_CLI, GRAINSTATE_CLI, "campaign", reference().file.c_str(), "--out", out.c_str(), "--jobs", "1",
          "--threads", "1", "--quiet", static_cast<char*>(nullptr));
    _exit(127);
  }
  setpgid(pid, pid);
  const auto t0 = std::chrono::steady_clock::now();
  while (!complete_json(out / "runs" / "A_seed1" / "summary.json") &&
         std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60))
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  kill(-pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  std::map<std::string, fs::file_time_type> finished;
  for (const char* name : kRuns) {
    const fs::path s = out / "runs" / name / "summary.json";
    if (complete_json(s)) finished[name] = fs::last_write_time(s);
  }
  ASSERT_TRUE(finished.count("A_seed1"));
  EXPECT_LT(finished.size(), 4u) << "the campaign ended before it was killed";

  const auto r = run_cli({"campaign", reference().file.string(), "--out", out.string(), "--jobs", "1", "--threads", "1", "--quiet"});
  ASSERT_EQ(r.code, 0) << r.err;
  for (const auto& [name, mtime] : finished) EXPECT_EQ(fs::last_write_time(out / "runs" / name / "summary.json"), mtime) << name;
  auto runs = runs_of(out);
  for (const char* name : kRuns) EXPECT_EQ(runs[name]["state"], finished.count(name) ? "skipped" : "done") << name;
  EXPECT_EQ(read_text(out / "table.md"), read_text(reference().local / "table.md"));
  EXPECT_EQ(read_text(out / "table.csv"), read_text(reference().local / "table.csv"));
  expect_summaries_match_singles(out);
}

// Ten beads: the cell falls below twice the interaction range, the run stops with exit code 2. The others go
// on; the run that starts from the failed one is not run.
TEST(Campaign, AFailedRunIsRecordedAndDoesNotStopTheOthers) {
  const fs::path dir = gs::testing::scratch_path("gs_campaign_fail");
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "c.toml") << "[[runs]]\nname = \"tiny\"\nscene = \"" + kScenes + "procedure_A.toml\"\n"
                                   "set = [\"sample.particles=10\"]\n"
                                   "[[runs]]\nname = \"after\"\nfrom = \"tiny\"\nscene = \"" + kScenes + "sweep.toml\"\n"
                                   "[[runs]]\nname = \"ok\"\nscene = \"" + kScenes + "procedure_A.toml\"\n"
                                   "set = [\"sample.particles=100\", \"stages.0.max_steps=500\"]\n";
  const auto r = run_cli({"campaign", (dir / "c.toml").string(), "--out", (dir / "out").string(), "--quiet"});
  EXPECT_EQ(r.code, 2) << r.err;
  auto runs = runs_of(dir / "out");
  EXPECT_EQ(runs["tiny"]["state"], "failed");
  EXPECT_EQ(runs["tiny"]["exit_code"], 2);
  EXPECT_NE(runs["tiny"]["message"].get<std::string>().find("twice the interaction range"), std::string::npos)
      << runs["tiny"]["message"];
  EXPECT_EQ(runs["after"]["state"], "failed");
  EXPECT_NE(runs["after"]["message"].get<std::string>().find("tiny"), std::string::npos);
  EXPECT_EQ(runs["ok"]["state"], "done");
  fs::remove_all(dir);
}

// A run of higher priority starts first among the ready ones, and the run it starts from inherits its
// priority; equals start in plan order.
TEST(Campaign, PriorityOrdersReadyRunsAndRaisesTheirSources) {
  const fs::path dir = gs::testing::scratch_path("gs_campaign_priority");
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string text = "[[runs]]\nname = \"A\"\nscene = \"" + kScenes + "procedure_A.toml\"\n"
                           "[runs.matrix]\n\"sample.seed\" = [1, 2, 3]\n"
                           "[[runs]]\nname = \"T\"\nfrom = \"A_seed2\"\npriority = 1\nscene = \"" + kScenes + "sweep.toml\"\n";
  const auto plan = gs::campaign::make_plan(gs::campaign::parse_campaign_text(text, "t.toml", kScenes), dir.string());
  ASSERT_EQ(plan.runs.size(), 4u);
  std::map<std::string, int> index, priority;
  for (std::size_t k = 0; k < plan.runs.size(); ++k) {
    index[plan.runs[k].name] = static_cast<int>(k);
    priority[plan.runs[k].name] = plan.runs[k].priority;
  }
  EXPECT_EQ(priority, (std::map<std::string, int>{{"A_seed1", 0}, {"A_seed2", 1}, {"A_seed3", 0}, {"T_seed2", 1}}));
  gs::campaign::Ledger ledger(plan, false);
  const int first = ledger.next_ready();
  EXPECT_EQ(first, index["A_seed2"]);
  ledger.started(first, "local");
  const int second = ledger.next_ready();
  EXPECT_EQ(second, index["A_seed1"]);
  ledger.started(second, "local");
  ledger.finished(first, gs::campaign::Outcome{0, "", 1.0});
  EXPECT_EQ(ledger.next_ready(), index["T_seed2"]);  // ahead of A_seed3, earlier in the plan
  fs::remove_all(dir);
}

// The letter's and the quick campaigns relax each run by its procedure's measured method
// (docs/relaxation.md): A by local damping, D by FIRE behind the handover at 100, C's frictional compression
// and the frictional sweeps by FIRE behind the handover at 10, B, A's sweep and the triaxial loading by damped
// dynamics.
TEST(Campaign, LetterRelaxesEachRunByItsProceduresMethod) {
  struct Method {
    std::string word;
    double handover = 0;  // FIRE's
  };
  const std::map<std::string, Method> expected = {
      {"A", {"cundall"}},          {"B", {"damped"}},           {"C", {"fire", 10}},         {"D", {"fire", 100}},
      {"sweep_A", {"damped"}},     {"sweep_B", {"fire", 10}},   {"sweep_C", {"fire", 10}},   {"sweep_D", {"fire", 10}},
      {"triaxial_A", {"damped"}}};
  for (const std::string campaign : {"letter", "quick"}) {
    const fs::path dir = gs::testing::scratch_path("gs_campaign_" + campaign);
    const auto plan = gs::campaign::make_plan(
        gs::campaign::parse_campaign(std::string(GRAINSTATE_SOURCE_DIR) + "/campaigns/" + campaign + ".toml"),
        dir.string());
    std::map<std::string, int> seen;
    for (const auto& run : plan.runs) {
      ASSERT_TRUE(expected.count(run.group)) << campaign << ": " << run.name;
      const gs::Scene scene = gs::parse_scene(run.scene_text, run.name);
      const gs::StageParams& last = scene.stages.back();
      const Method& m = expected.at(run.group);
      EXPECT_EQ(gs::method_word(*gs::stage_method(last.params)), m.word)
          << campaign << ": " << run.name << ", stage " << last.name;
      if (m.word == "fire") EXPECT_EQ(scene.fire.handover, m.handover) << campaign << ": " << run.name;
      ++seen[run.group];
    }
    EXPECT_EQ(seen.size(), expected.size()) << campaign;
    EXPECT_EQ(seen["C"], seen["A"]) << campaign << ": a C run on every A state";
  }
}

// The letter evaluates A's moduli with tangential stiffness: both campaigns' sweeps compute K_T moduli at every
// pressure, the frictionless sweep of A by `moduli_tangential = "on"`, so that their figure draws "A (K_T)".
TEST(Campaign, SweepsComputeTheLettersModuli) {
  for (const std::string campaign : {"letter", "quick"}) {
    const auto plan = gs::campaign::make_plan(
        gs::campaign::parse_campaign(std::string(GRAINSTATE_SOURCE_DIR) + "/campaigns/" + campaign + ".toml"),
        gs::testing::scratch_path("gs_campaign_moduli_" + campaign).string());
    int sweeps = 0;
    for (const auto& run : plan.runs) {
      if (run.group.rfind("sweep_", 0) != 0) continue;
      ++sweeps;
      const gs::Scene scene = gs::parse_scene(run.scene_text, run.name);
      if (run.group == "sweep_A") EXPECT_EQ(scene.material.friction, 0.0) << campaign << ": " << run.name;
      for (const auto& stage : scene.stages) {
        const auto& c = std::get<gs::CompressParams>(stage.params);
        EXPECT_TRUE(c.moduli) << campaign << ": " << run.name << ", stage " << stage.name;
        EXPECT_TRUE(gs::takes_tangential(c.moduli_tangential, scene.material.friction > 0))
            << campaign << ": " << run.name << ", stage " << stage.name;
      }
    }
    EXPECT_EQ(sweeps, 4) << campaign;
  }
}

TEST(Campaign, MeanAndSampleStandardDeviation) {
  const auto s = gs::campaign::mean_sd({1, 2, 3, 4});
  EXPECT_EQ(s.n, 4);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.sd, std::sqrt(5.0 / 3.0));
  const auto one = gs::campaign::mean_sd({0.637});
  EXPECT_EQ(one.n, 1);
  EXPECT_DOUBLE_EQ(one.mean, 0.637);
  EXPECT_TRUE(std::isnan(one.sd));
  EXPECT_EQ(gs::campaign::mean_sd({}).n, 0);
}

// Rows per group and per value of the matrix keys not averaged over; runs without a summary left out.
TEST(Campaign, AggregationOverSeedsSplitBySize) {
  const json campaign = {
      {"report", {{"keys", {"phi", "z_star"}}, {"over", {"sample.seed"}}}},
      {"groups", {{{"name", "A"}, {"letter", "A"}, {"table", true}}, {{"name", "sw"}, {"letter", ""}, {"table", false}}}},
      {"runs",
       {{{"name", "a1"}, {"group", "A"}, {"coords", {{"sample.seed", "1"}, {"sample.particles", "100"}}}},
        {{"name", "a2"}, {"group", "A"}, {"coords", {{"sample.seed", "2"}, {"sample.particles", "100"}}}},
        {{"name", "a3"}, {"group", "A"}, {"coords", {{"sample.seed", "3"}, {"sample.particles", "100"}}}},
        {{"name", "b1"}, {"group", "A"}, {"coords", {{"sample.seed", "1"}, {"sample.particles", "200"}}}},
        {{"name", "s1"}, {"group", "sw"}, {"coords", {{"sample.seed", "1"}}}}}}};
  const std::map<std::string, json> summaries = {{"a1", {{"phi", 0.630}, {"z_star", 6.0}}},
                                                 {"a2", {{"phi", 0.640}, {"z_star", 6.2}}},
                                                 {"b1", {{"phi", 0.620}, {"z_star", 5.0}}},
                                                 {"s1", {{"phi", 0.7}, {"z_star", 7.0}}}};
  const auto rows = gs::campaign::aggregate(campaign, summaries);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].label, "A (sample.particles = 100)");
  EXPECT_EQ(rows[0].runs, 2);
  EXPECT_DOUBLE_EQ(rows[0].stats.at("phi").mean, 0.635);
  EXPECT_NEAR(rows[0].stats.at("phi").sd, std::sqrt(2 * 0.005 * 0.005), 1e-15);
  EXPECT_NEAR(rows[0].stats.at("z_star").sd, std::sqrt(2 * 0.1 * 0.1), 1e-14);
  EXPECT_EQ(rows[1].label, "A (sample.particles = 200)");
  EXPECT_EQ(rows[1].runs, 1);
  const auto md = gs::campaign::table_markdown(rows, {"phi", "z_star"});
  EXPECT_NE(md.find("0.6350 ± 0.0071"), std::string::npos) << md;
  EXPECT_NE(md.find("0.637 ± 0.002"), std::string::npos) << md;  // the letter's A beside it
}

// ---- bad campaign files: an error naming the key or run, exit 1, nothing written -------------------------
class BadCampaign : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = gs::testing::scratch_path("gs_campaign_bad");
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  // Runs a campaign file made of `text`; expects exit 1, `needle` in the message, no output folder.
  void expect_error(const std::string& text, const std::string& needle) {
    std::ofstream(dir_ / "c.toml") << text;
    const auto r = run_cli({"campaign", (dir_ / "c.toml").string(), "--out", (dir_ / "out").string()});
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir_ / "out"));
  }
  static std::string group(const std::string& name, const std::string& extra = "") {
    return "[[runs]]\nname = \"" + name + "\"\nscene = \"" + kScenes + "procedure_A.toml\"\n" + extra;
  }
  fs::path dir_;
};

TEST_F(BadCampaign, UnknownKey) { expect_error(group("A", "sede = 3\n"), "sede"); }
TEST_F(BadCampaign, UnknownTopLevelKey) { expect_error("jobs = 3\n" + group("A"), "jobs"); }
TEST_F(BadCampaign, UnknownDependency) { expect_error(group("A") + group("S", "from = \"B\"\n"), "'B'"); }
TEST_F(BadCampaign, Cycle) {
  expect_error(group("A", "from = \"S\"\n") + group("S", "from = \"A\"\n"), "cycle");
}
TEST_F(BadCampaign, BadOverrideNamesTheRunAndKey) {
  expect_error(group("A", "[runs.matrix]\n\"sample.particels\" = [100, 200]\n"), "sample.particels");
  const auto err = run_cli({"campaign", (dir_ / "c.toml").string(), "--out", (dir_ / "out").string()}).err;
  EXPECT_NE(err.find("A_particels100"), std::string::npos) << err;
}
TEST_F(BadCampaign, BadValueInASetOfOneRun) {
  expect_error(group("A") + group("B", "set = [\"stages.0.pressure=-1\"]\n"), "stages.0.pressure");
}
TEST_F(BadCampaign, PriorityMustBeAnInteger) { expect_error(group("A", "priority = \"high\"\n"), "priority"); }
TEST_F(BadCampaign, MissingScene) {
  expect_error("[[runs]]\nname = \"A\"\nscene = \"nope.toml\"\n", "nope.toml");
}

}  // namespace

// Every shipped campaign (campaigns/*.toml) plans, and every run's scene parses: a key or value that a scene or
// campaign no longer takes fails here, not hours into a campaign.
TEST(Campaign, EveryShippedCampaignPlansAndItsScenesParse) {
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(std::string(GRAINSTATE_SOURCE_DIR) + "/campaigns")) {
    if (entry.path().extension() != ".toml") continue;
    ++files;
    const auto plan = gs::campaign::make_plan(gs::campaign::parse_campaign(entry.path().string()),
                                              gs::testing::scratch_path("gs_campaign_shipped").string());
    EXPECT_FALSE(plan.runs.empty()) << entry.path();
    for (const auto& run : plan.runs) EXPECT_NO_THROW(gs::parse_scene(run.scene_text, run.name)) << run.name;
  }
  EXPECT_GE(files, 8);
}

// The protocol maps (docs/validation.md): every point of campaigns/protocol_B, _C and _D has five seeds or more of
// 4000 beads, every parameter two values or more, none of them the shipped recipe's (a run of its own), and
// each campaign one sound-speed sweep (its group ends in "_sound").
TEST(Campaign, ProtocolMapsHaveAtLeastFiveSeedsOf4000BeadsPerPoint) {
  for (const std::string procedure : {"B", "C", "D"}) {
    const std::string campaign = "protocol_" + procedure;
    const auto plan = gs::campaign::make_plan(
        gs::campaign::parse_campaign(std::string(GRAINSTATE_SOURCE_DIR) + "/campaigns/" + campaign + ".toml"),
        gs::testing::scratch_path("gs_campaign_" + campaign).string());
    std::map<std::string, std::set<std::string>> seeds;           // point -> seeds
    std::map<std::string, std::set<std::string>> values;          // parameter -> values
    int sweeps = 0;
    for (const auto& run : plan.runs) {
      const gs::Scene scene = gs::parse_scene(run.scene_text, run.name);
      if (run.group.size() > 6 && run.group.compare(run.group.size() - 6, 6, "_sound") == 0) {
        ++sweeps;
        continue;
      }
      ASSERT_TRUE(run.coords.count("sample.seed")) << campaign << ": " << run.name << " has no seed";
      std::string point = run.group;
      for (const auto& [key, value] : run.coords)
        if (key != "sample.seed") {
          point += " " + key + "=" + value;
          values[key].insert(value);
        }
      seeds[point].insert(run.coords.at("sample.seed"));
      if (!scene.sample.from.empty()) continue;  // C: the A state's size
      EXPECT_EQ(scene.sample.particles, 4000) << campaign << ": " << run.name;
    }
    EXPECT_EQ(sweeps, 1) << campaign;
    for (const auto& [point, s] : seeds) EXPECT_GE(s.size(), 5u) << campaign << ": " << point;
    EXPECT_GE(values.size(), procedure == "B" ? 3u : 5u) << campaign;
    for (const auto& [key, v] : values) {
      EXPECT_GE(v.size(), 2u) << campaign << ": " << key;
      const std::string scene = procedure == "C" ? "vibrate" : "procedure_" + procedure;
      const gs::Scene shipped = gs::load_scene(std::string(GRAINSTATE_SOURCE_DIR) + "/scenes/" + scene + ".toml", {});
      for (const auto& value : v)  // a value the shipped scene has changes nothing: its scene text is the same
        EXPECT_NE(gs::load_scene(std::string(GRAINSTATE_SOURCE_DIR) + "/scenes/" + scene + ".toml",
                                 {key + "=" + value})
                      .source_text,
                  shipped.source_text)
            << campaign << ": " << key << " = " << value;
    }
  }
}
