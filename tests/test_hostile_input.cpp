// Hostile input, seeded: a scene fuzzer and a state-file corrupter drive the CLI and assert that every
// invocation ends by itself with exit code 0, 1 or 2 (never a signal, never a hang); that exit 1 names a key
// or a file and leaves nothing in --out; and that exit 0 leaves a complete run with finite numbers.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "grainstate/io.hpp"
#include "testing_paths.hpp"
#include "testing_samples.hpp"

namespace fs = std::filesystem;

namespace {

using gs::testing::CliOutcome;

// The CLI on one OpenMP thread, killed after `limit`.
CliOutcome cli(const std::vector<std::string>& args, std::chrono::seconds limit = std::chrono::seconds(60)) {
  return gs::testing::run_cli(args, {{}, {"OMP_NUM_THREADS=1"}, limit});
}

bool empty_or_absent(const fs::path& dir) { return !fs::exists(dir) || (fs::is_directory(dir) && fs::is_empty(dir)); }

// A numeric value of a summary that is not finite is written as null by the JSON library.
bool has_null(const nlohmann::json& j) {
  if (j.is_null()) return true;
  if (j.is_structured())
    for (const auto& v : j)
      if (has_null(v)) return true;
  return false;
}

const char* kBase = R"(name = "fuzz"
[sample]
particles = 60
solid_fraction = 0.3
seed = 1
[material]
friction = 0.0
[numerics]
backend = "serial"
[equilibrium]
check_interval = 50
[[stages]]
name = "compress"
pressure = 1e4
max_steps = 400
[output]
progress_seconds = 0
)";

// Keys of every section and of a stage, and hostile values for them.
const std::vector<std::string> kKeys = {
    "name", "sample.particles", "sample.diameter", "sample.polydispersity", "sample.density",
    "sample.solid_fraction", "sample.velocity", "sample.seed", "sample.from", "sample.replicate",
    "material.young_modulus", "material.poisson_ratio", "material.damping_ratio", "material.friction",
    "numerics.time_step_factor", "numerics.skin", "numerics.cell_mass_factor", "numerics.cell_damping",
    "numerics.max_inertia_number", "numerics.max_overlap", "numerics.sort_interval", "numerics.backend",
    "equilibrium.force_tolerance", "equilibrium.stress_tolerance", "equilibrium.kinetic_tolerance",
    "equilibrium.check_interval", "stages.0.type", "stages.0.name", "stages.0.pressure", "stages.0.max_steps",
    "stages.0.friction", "stages.0.damping_ratio", "stages.0.skin", "stages.0.max_inertia_number", "stages.0.cell_mass_factor", "stages.0.save_state", "stages.0.factor",
    "stages.0.collisions_per_particle", "stages.0.velocity", "stages.0.stress_step", "stages.0.max_ratio",
    "stages.0.moduli", "stages.0.method", "stages.0.failure_strain", "output.log_interval", "output.vtk_interval",
    "output.progress_seconds", "output.checkpoint_interval", "sample.unknown_key", "numerics.nope"};
const std::vector<std::string> kValues = {
    "-1", "0", "1", "2", "0.5", "1e308", "-1e308", "1e-320", "nan", "inf", "-inf", "\"text\"", "\"\"", "true",
    "[1, 2]", "[]", "{a = 1}", "4294967346", "2147483647", "9223372036854775807", "-9223372036854775808",
    "\"../../escaped\"", "\"a/b\"", "\"shake\"", "\"dilate\"", "\"triaxial\"", "\"compress\"", "1.2", "1.5",
    "1.8", "0.49", "0.44", "100", "3", "[1e4, 1e4]", "\"cuda\"", "\"quantum\""};

std::string random_value(std::mt19937_64& rng) {
  if (rng() % 10 == 0) return "\"" + std::string(1 + rng() % 3000, 'x') + "\"";  // long strings
  return kValues[rng() % kValues.size()];
}

// One hostile scene: a few overrides of known keys with hostile values, or a byte-level corruption.
struct FuzzCase {
  std::string text;
  std::vector<std::string> overrides;
};
FuzzCase make_case(std::mt19937_64& rng) {
  FuzzCase c{kBase, {}};
  switch (rng() % 6) {
    case 0: {  // truncate
      c.text.resize(rng() % c.text.size());
      break;
    }
    case 1: {  // replace bytes
      for (int k = 0; k < 3; ++k) c.text[rng() % c.text.size()] = static_cast<char>(rng() % 256);
      break;
    }
    case 2: {  // many stages
      const int n = 1 + static_cast<int>(rng() % 40);
      for (int k = 0; k < n; ++k)
        c.text += "[[stages]]\npressure = 2e4\nmax_steps = " + std::to_string(1 + rng() % 100) + "\n";
      break;
    }
    default: {
      const int n = 1 + static_cast<int>(rng() % 3);
      for (int k = 0; k < n; ++k) c.overrides.push_back(kKeys[rng() % kKeys.size()] + "=" + random_value(rng));
    }
  }
  return c;
}

// What a message must name on exit 1: the scene, a key, an option or a file.
bool names_something(const std::string& err, const std::string& scene) {
  if (err.find(scene) != std::string::npos) return true;
  for (const char* word : {"sample", "material", "numerics", "equilibrium", "stages", "output", "name", "--set",
                           "--out", "--threads", "--no-such-option", "backend", "'"})
    if (err.find(word) != std::string::npos) return true;
  return false;
}

void check_outcome(const CliOutcome& o, const fs::path& out, const std::string& scene, const std::string& what) {
  ASSERT_TRUE(o.exited) << what << (o.timed_out ? ": hung" : ": killed by signal " + std::to_string(o.code))
                        << "\n" << o.err;
  ASSERT_TRUE(o.code == 0 || o.code == 1 || o.code == 2) << what << ": exit " << o.code << "\n" << o.err;
  if (o.code == 1) {
    EXPECT_TRUE(names_something(o.err, scene)) << what << ": exit 1 names nothing\n" << o.err;
    EXPECT_TRUE(empty_or_absent(out)) << what << ": exit 1 left files in --out\n" << o.err;
  }
  if (o.code == 0) {
    ASSERT_TRUE(fs::exists(out / "state.h5")) << what;
    std::ifstream in(out / "summary.json");
    const auto j = nlohmann::json::parse(in, nullptr, false);
    ASSERT_FALSE(j.is_discarded()) << what << ": summary.json does not parse";
    EXPECT_FALSE(has_null(j)) << what << ": summary.json holds non-finite numbers";
  }
}

TEST(HostileInput, SceneFuzzerNeverCrashesNorLosesOutput) {
  const fs::path dir = gs::testing::scratch_path("gs_scene_fuzz");
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::mt19937_64 rng(20261216);
  const int cases = 160;
  for (int k = 0; k < cases; ++k) {
    const FuzzCase c = make_case(rng);
    const fs::path scene = dir / "scene.toml";
    const fs::path out = dir / "out";
    fs::remove_all(out);
    std::ofstream(scene, std::ios::binary) << c.text;
    std::vector<std::string> args = {"run", scene.string(), "--out", out.string(), "--quiet"};
    if (!c.overrides.empty()) {
      args.push_back("--set");
      args.insert(args.end(), c.overrides.begin(), c.overrides.end());
    }
    std::string what = "case " + std::to_string(k);
    for (const auto& o : c.overrides) what += " --set " + o.substr(0, 80);
    const auto o = cli(args);
    check_outcome(o, out, scene.string(), what);
  }
  fs::remove_all(dir);
}

// Inputs a hostile but fair user tried, each with the outcome it must have: exit 1 naming the key, option
// or file (and nothing written), or exit 2 with the blow-up diagnosis (a run that started and failed).
struct KnownCase {
  std::vector<std::string> args;  // after "run SCENE", with "OUT" standing for the output folder
  int code;
  std::string named;  // a text the message must contain
};

TEST(HostileInput, KnownCasesEndWithTheRightCodeAndMessage) {
  const fs::path dir = gs::testing::scratch_path("gs_known_cases");
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path scene = dir / "scene.toml";
  std::ofstream(scene) << kBase;
  std::ofstream(dir / "a_file") << "x";
  std::string sweep = "stages.0.pressure=[";
  for (int k = 1; k <= 200; ++k) sweep += std::to_string(k) + "e3" + (k < 200 ? "," : "]");
  const std::vector<KnownCase> cases = {
      {{"--out", "", "--quiet"}, 1, "--out"},
      {{"--out", (dir / "a_file").string(), "--quiet"}, 1, "a_file"},
      {{"--out", "OUT", "--quiet", "--set", "stages.0.name=\"../../escaped\"", "stages.0.save_state=true"}, 1,
       "stages.0.name"},
      {{"--out", "OUT", "--quiet", "--set", "stages.0.name=\"a/b\""}, 1, "stages.0.name"},
      {{"--out", "OUT", "--quiet", "--set", "sample.particles=4294967346"}, 1, "sample.particles"},
      {{"--out", "OUT", "--quiet", "--set", "sample.particles=2147483647"}, 1, "sample.particles"},
      {{"--out", "OUT", "--quiet", "--set", "sample.particles=200", "sample.polydispersity=0.49"}, 1,
       "sample.solid_fraction"},
      {{"--out", "OUT", "--quiet", "--set", "sample.particles=200", "sample.solid_fraction=0.44"}, 1,
       "sample.solid_fraction"},
      {{"--out", "OUT", "--quiet", "--set", "material.young_modulus=1e-308"}, 1, "material.young_modulus"},
      {{"--out", "OUT", "--quiet", "--set", "sample.density=1e-308"}, 1, "sample.density"},
      {{"--out", "OUT", "--quiet", "--set", "stages.0.pressure=1e-320"}, 1, "stages.0.pressure"},
      {{"--out", "OUT", "--quiet", "--backend", "quantum"}, 1, "quantum"},
      {{"--out", "OUT", "--quiet", "--set", "stages.0.factor=1.1"}, 1, "stages.0.factor"},
      {{"--out", "OUT", "--quiet", "--set", "sample.particles=200", "numerics.time_step_factor=1.5",
        "stages.0.max_steps=20000"}, 2, "numerics.time_step_factor"},
      {{"--out", "OUT", "--quiet", "--set", "sample.particles=200", "numerics.time_step_factor=1.2",
        "stages.0.max_steps=20000"}, 2, "numerics.time_step_factor"},
      {{"--out", "OUT", "--quiet", "--set", "sample.particles=200", "numerics.time_step_factor=2",
        "stages.0.max_steps=20000"}, 2, "numerics.time_step_factor"},
      {{"--out", "OUT", "--quiet", "--set", sweep, "stages.0.max_steps=1"}, 0, ""},
      {{"--out", "OUT", "--quiet", "--set", "stages.0.pressure=[1e4, 2e4, 1e4]", "stages.0.save_state=true"}, 1,
       "stages.0.pressure"},
      {{"--out", "OUT", "--quiet", "--set", "material.young_modulus=1e308"}, 1, "material.young_modulus"},
      // usage errors are bad input
      {{"--out", "OUT", "--quiet", "--no-such-option"}, 1, "--no-such-option"},
      {{"--quiet", "--out"}, 1, "--out"},
      {{"--out", "OUT", "--quiet", "--threads", "many"}, 1, "--threads"},
  };
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const fs::path out = dir / "out";
    fs::remove_all(out);
    std::vector<std::string> args = {"run", scene.string()};
    for (const auto& a : cases[k].args) args.push_back(a == "OUT" ? out.string() : a);
    std::string what = "case " + std::to_string(k) + ":";
    for (const auto& a : cases[k].args) what += " " + a.substr(0, 60);
    const auto o = cli(args);
    check_outcome(o, out, scene.string(), what);
    EXPECT_EQ(o.code, cases[k].code) << what << "\n" << o.err;
    EXPECT_NE(o.err.find(cases[k].named), std::string::npos) << what << "\n" << o.err;
  }
  EXPECT_FALSE(fs::exists(dir.parent_path() / "escaped.h5")) << "a stage name wrote outside --out";
  // an equilibrated state (its cell keeps a residual strain rate) exports to LAMMPS
  const auto lmp = cli({"export-lammps", gs::testing::small_a_state_path(), (dir / "a.data").string()});
  EXPECT_EQ(lmp.code, 0) << lmp.err;
  EXPECT_TRUE(fs::exists(dir / "a.data"));
  // scene files that are not regular files: refused at once, named
  for (const std::string& bad : std::vector<std::string>{"/dev/zero", dir.string()}) {
    const auto o = cli({"run", bad, "--out", (dir / "out").string()}, std::chrono::seconds(20));
    ASSERT_TRUE(o.exited) << bad << (o.timed_out ? ": hung" : ": signal");
    EXPECT_EQ(o.code, 1) << bad << "\n" << o.err;
    EXPECT_NE(o.err.find("not a regular file"), std::string::npos) << bad << "\n" << o.err;
  }
  fs::remove_all(dir);
}

// A valid small state, then copies with bytes flipped, zeroed or cut off, given to every command that reads
// a state file.
TEST(HostileInput, CorruptedStateFilesNeverCrash) {
  const fs::path dir = gs::testing::scratch_path("gs_state_corrupter");
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path good = gs::testing::small_a_state_path();
  std::ifstream in(good, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  ASSERT_GT(bytes.size(), 1000u);
  std::mt19937_64 rng(7);
  const fs::path scene = dir / "scene.toml";
  std::ofstream(scene) << kBase;
  for (int k = 0; k < 30; ++k) {
    std::string b = bytes;
    switch (k % 3) {
      case 0:
        for (int f = 0; f < 1 + k; ++f) b[rng() % b.size()] ^= static_cast<char>(1u << (rng() % 8));
        break;
      case 1: {
        const std::size_t at = rng() % b.size(), len = std::min<std::size_t>(b.size() - at, 64 + rng() % 4096);
        std::fill_n(b.begin() + static_cast<std::ptrdiff_t>(at), len, '\0');
        break;
      }
      default:
        b.resize(rng() % b.size());
    }
    const fs::path bad = dir / ("bad" + std::to_string(k) + ".h5");
    std::ofstream(bad, std::ios::binary) << b;
    const fs::path out = dir / "out";
    const std::vector<std::vector<std::string>> commands = {
        {"analyze", bad.string()},
        {"moduli", bad.string()},
        {"export-lammps", bad.string(), (dir / "x.data").string()},
        {"run", scene.string(), "--out", out.string(), "--quiet", "--set", "sample.from=\"" + bad.string() + "\"",
         "stages.0.max_steps=50"}};
    for (const auto& args : commands) {
      fs::remove_all(out);
      const auto o = cli(args);
      const std::string what = "file " + std::to_string(k) + " " + args[0];
      ASSERT_TRUE(o.exited) << what << (o.timed_out ? ": hung" : ": killed by signal " + std::to_string(o.code))
                            << "\n" << o.err;
      ASSERT_TRUE(o.code == 0 || o.code == 1 || o.code == 2) << what << ": exit " << o.code << "\n" << o.err;
      if (o.code == 1) EXPECT_NE(o.err.find(bad.filename().string()), std::string::npos) << what << "\n" << o.err;
    }
    fs::remove(bad);
  }
  fs::remove_all(dir);
}

}  // namespace

namespace {

using gs::testing::read_text;

// A fresh scratch folder holding a scene (`text`), and runs of that scene into its output folder `out`.
struct SceneFolder {
  explicit SceneFolder(const std::string& name, const std::string& text = kBase)
      : dir(gs::testing::fresh_scratch_dir(name)), scene(dir / "scene.toml"), out(dir / "out") {
    std::ofstream(scene) << text;
  }
  ~SceneFolder() { fs::remove_all(dir); }
  // run SCENE --out OUT --quiet, then `extra`
  CliOutcome run(const std::vector<std::string>& extra) const {
    std::vector<std::string> a = {"run", scene.string(), "--out", out.string(), "--quiet"};
    a.insert(a.end(), extra.begin(), extra.end());
    return cli(a);
  }
  fs::path dir, scene, out;
};

// The CLI started in the background (stdout and stderr discarded), on one thread.
pid_t spawn_cli(const std::vector<std::string>& args) { return gs::testing::spawn_cli(args, {"OMP_NUM_THREADS=1"}); }

// `run` = {"run", SCENE, options...} with --out OUT and `extra` after the scene.
std::vector<std::string> with_out(const std::vector<std::string>& run, const fs::path& out,
                                  const std::vector<std::string>& extra = {}) {
  std::vector<std::string> a = {run[0], run[1], "--out", out.string()};
  a.insert(a.end(), extra.begin(), extra.end());
  a.insert(a.end(), run.begin() + 2, run.end());
  return a;
}

TEST(HostileInput, LogAfterAKillAndResumeIsTheUninterruptedOne) {
  const fs::path dir = gs::testing::fresh_scratch_dir("gs_kill_resume");
  const std::vector<std::string> run = {"run", std::string(GRAINSTATE_SOURCE_DIR) + "/scenes/procedure_A.toml",
                                        "--backend", "serial", "--quiet", "--set", "sample.particles=200",
                                        "stages.0.max_steps=40000", "output.checkpoint_interval=500",
                                        "output.log_interval=200"};
  ASSERT_EQ(cli(with_out(run, dir / "whole")).code, 0);
  const std::string whole = read_text(dir / "whole" / "log.csv");
  for (int delay_ms : {0, 150}) {
    const fs::path out = dir / ("killed" + std::to_string(delay_ms));
    const pid_t pid = spawn_cli(with_out(run, out));
    // kill it some time after its first checkpoint, mid-run
    const auto t0 = std::chrono::steady_clock::now();
    while (!fs::exists(out / "checkpoint.h5") && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(30))
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
    kill(pid, SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
    if (WIFEXITED(status)) {  // finished before the kill: nothing to check
      ADD_FAILURE() << "the run finished before it was killed (" << delay_ms << " ms)";
      continue;
    }
    const auto resumed = cli(with_out(run, out, {"--resume", (out / "checkpoint.h5").string()}));
    ASSERT_EQ(resumed.code, 0) << resumed.err;
    const std::string log = read_text(out / "log.csv");
    std::istringstream rows(log);
    std::string header, row;
    std::getline(rows, header);
    const auto fields = std::count(header.begin(), header.end(), ',');
    while (std::getline(rows, row)) EXPECT_EQ(std::count(row.begin(), row.end(), ','), fields) << row;
    EXPECT_EQ(log, whole) << "killed after " << delay_ms << " ms";
  }
  fs::remove_all(dir);
}

// triaxial.csv after SIGKILL and --resume: a level recorded after the checkpoint the run resumes from is not
// written twice; the file is the uninterrupted run's.
TEST(HostileInput, TriaxialCsvAfterAKillAndResumeIsTheUninterruptedOne) {
  const fs::path dir = gs::testing::fresh_scratch_dir("gs_triaxial_resume");
  const std::vector<std::string> run = {"run", std::string(GRAINSTATE_SOURCE_DIR) + "/scenes/triaxial_A.toml",
                                        "--backend", "serial", "--quiet", "--set",
                                        "sample.from=\"" + gs::testing::small_a_state_path() + "\"",
                                        "stages.0.max_steps=1", "stages.1.max_ratio=1.04", "stages.1.moduli=false",
                                        "output.checkpoint_interval=1"};  // a checkpoint at every check
  ASSERT_EQ(cli(with_out(run, dir / "whole")).code, 0);
  const std::string whole = read_text(dir / "whole" / "triaxial.csv");
  ASSERT_EQ(std::count(whole.begin(), whole.end(), '\n'), 3) << whole;  // header, 1, 1.03
  const fs::path out = dir / "killed";
  const pid_t pid = spawn_cli(with_out(run, out));
  // killed as soon as the first level is recorded: mostly before the next check writes a checkpoint, and in
  // any case before the second level (~100 000 steps) is recorded
  const auto t0 = std::chrono::steady_clock::now();
  for (;;) {
    const std::string csv = fs::exists(out / "triaxial.csv") ? read_text(out / "triaxial.csv") : "";
    if (std::count(csv.begin(), csv.end(), '\n') >= 2 || std::chrono::steady_clock::now() - t0 > std::chrono::seconds(60))
      break;
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_FALSE(WIFEXITED(status)) << "the run finished before it was killed";
  const auto resumed = cli(with_out(run, out, {"--resume", (out / "checkpoint.h5").string()}));
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  EXPECT_EQ(read_text(out / "triaxial.csv"), whole);
  EXPECT_EQ(read_text(out / "log.csv"), read_text(dir / "whole" / "log.csv"));
  fs::remove_all(dir);
}

// A run into the folder of another run is refused unless --overwrite, which removes that run's outputs (and
// only those); --resume continues in its own folder.
TEST(HostileInput, AReusedOutputFolderIsRefusedOrOverwritten) {
  const SceneFolder f("gs_reused_out");
  const fs::path& out = f.out;
  auto run = [&](const std::vector<std::string>& extra) { return f.run(extra); };
  ASSERT_EQ(run({"--set", "output.vtk_interval=100", "stages.0.save_state=true"}).code, 0);
  ASSERT_TRUE(fs::exists(out / "particles_00002.vtu"));
  ASSERT_TRUE(fs::exists(out / "states" / "compress.h5"));
  std::ofstream(out / "notes.txt") << "mine";
  std::ofstream(out / "states" / "mine.txt") << "mine too";

  const auto refused = run({});
  EXPECT_EQ(refused.code, 1) << refused.err;
  EXPECT_NE(refused.err.find(out.string()), std::string::npos) << refused.err;
  EXPECT_NE(refused.err.find("--overwrite"), std::string::npos) << refused.err;
  EXPECT_TRUE(fs::exists(out / "particles_00002.vtu")) << "a refused run changed the folder";

  const auto overwritten = run({"--overwrite"});
  EXPECT_EQ(overwritten.code, 0) << overwritten.err;
  EXPECT_FALSE(fs::exists(out / "particles_00002.vtu")) << "the earlier run's frames stayed";
  EXPECT_FALSE(fs::exists(out / "states" / "compress.h5")) << "the earlier run's states stayed";
  EXPECT_TRUE(fs::exists(out / "state.h5"));
  EXPECT_EQ(read_text(out / "notes.txt"), "mine") << "--overwrite removed a file a run does not write";
  EXPECT_TRUE(fs::exists(out / "states" / "mine.txt"));

  const auto resumed = run({"--resume", (out / "checkpoint.h5").string()});
  EXPECT_EQ(resumed.code, 0) << "a run resumes in its own folder\n" << resumed.err;
  const auto both = run({"--overwrite", "--resume", (out / "checkpoint.h5").string()});
  EXPECT_EQ(both.code, 1) << both.err;
  EXPECT_NE(both.err.find("--overwrite"), std::string::npos) << both.err;
  EXPECT_TRUE(fs::exists(out / "checkpoint.h5"));
}

// --resume compares the resolved scene with the checkpoint's, key by key.
TEST(HostileInput, ResumeWithAnotherSceneIsRefusedNamingTheKeys) {
  const SceneFolder f("gs_resume_other_scene");
  // a run, then resumed from its checkpoint with `set`
  auto run = [&](const std::vector<std::string>& set) {
    std::vector<std::string> a;
    if (!set.empty()) a = {"--resume", (f.out / "checkpoint.h5").string(), "--set"};
    a.insert(a.end(), set.begin(), set.end());
    return f.run(a);
  };
  ASSERT_EQ(run({}).code, 0);
  const auto changed = run({"material.young_modulus=5e10", "sample.particles=70"});
  EXPECT_EQ(changed.code, 1) << changed.err;
  EXPECT_NE(changed.err.find("material.young_modulus"), std::string::npos) << changed.err;
  EXPECT_NE(changed.err.find("sample.particles"), std::string::npos) << changed.err;
  // a frictionless checkpoint with a frictional scene
  const auto friction = run({"material.friction=0.3"});
  EXPECT_EQ(friction.code, 1) << friction.err;
  EXPECT_NE(friction.err.find("material.friction"), std::string::npos) << friction.err;
  const auto stage = run({"stages.0.pressure=2e4"});
  EXPECT_EQ(stage.code, 1) << stage.err;
  EXPECT_NE(stage.err.find("stages.0.pressure"), std::string::npos) << stage.err;
  // when progress lines and checkpoints come may change
  const auto allowed = run({"output.progress_seconds=1", "output.checkpoint_interval=100"});
  EXPECT_EQ(allowed.code, 0) << allowed.err;
  // a checkpoint whose run position is not JSON of one (checksummed: written so, not damaged): bad input
  const std::string ck = (f.out / "checkpoint.h5").string();
  gs::RunPosition pos;
  gs::StateFileInfo info;
  const auto engine = gs::read_checkpoint(ck, &pos, &info);
  const gs::Snapshot view = gs::read_state(ck);
  for (const std::string progress : {"[1, 2", "{\"last_log\": \"soon\"}"}) {
    pos.progress = progress;
    gs::write_checkpoint(ck, engine, view, info, pos);
    const auto bad = f.run({"--resume", ck});
    EXPECT_EQ(bad.code, 1) << progress << ": " << bad.err;
    EXPECT_NE(bad.err.find("run_progress"), std::string::npos) << bad.err;
  }
}

// A shake stage drives its collisions with stages.N.velocity: fast shaking runs, and one that crushes the
// contacts names that key, not the time step factor.
TEST(HostileInput, ViolentShakingNamesTheShakeVelocity) {
  std::string text = kBase;
  text.replace(text.find("max_steps = 400"), 15, "max_steps = 3000");
  text += "[[stages]]\ntype = \"shake\"\ncollisions_per_particle = 5\nmax_steps = 3000\n";
  const SceneFolder f("gs_violent_shake", text);
  for (const auto& [velocity, code] : std::vector<std::pair<std::string, int>>{{"10", 0}, {"1000", 2}}) {
    fs::remove_all(f.out);
    const auto o = f.run({"--set", "stages.1.velocity=" + velocity});
    EXPECT_EQ(o.code, code) << velocity << "\n" << o.err;
    EXPECT_EQ(o.err.find("time_step_factor"), std::string::npos) << velocity << "\n" << o.err;
    if (code == 2) EXPECT_NE(o.err.find("stages.1.velocity"), std::string::npos) << o.err;
  }
}

// export-lammps into a folder, or into a folder that does not exist: exit 1, and no temporary file left.
TEST(HostileInput, ExportLammpsLeavesNoTemporaryFile) {
  const fs::path dir = gs::testing::fresh_scratch_dir("gs_export_tmp");
  fs::create_directories(dir / "target");
  for (const fs::path& target : {dir / "target", dir / "missing" / "a.data"}) {
    const auto o = cli({"export-lammps", gs::testing::small_a_state_path(), target.string()});
    EXPECT_EQ(o.code, 1) << target << "\n" << o.err;
    EXPECT_NE(o.err.find(target.string()), std::string::npos) << o.err;
    EXPECT_FALSE(fs::exists(target.string() + ".tmp")) << target;
  }
  fs::remove_all(dir);
}

TEST(HostileInput, UsageErrorsExitOne) {
  for (const std::vector<std::string>& args :
       std::vector<std::vector<std::string>>{{}, {"bogus"}, {"run"}, {"analyze"}, {"backends", "--nope"},
                                             {"--threads"}, {"moduli", "x.h5", "--tangential", "maybe"}}) {
    const auto o = cli(args);
    std::string what;
    for (const auto& a : args) what += " " + a;
    EXPECT_EQ(o.code, 1) << what << "\n" << o.err;
  }
  const std::string scene = std::string(GRAINSTATE_SOURCE_DIR) + "/scenes/default.toml";
  for (const char* step : {"-1", "soon"}) {
    const auto o = cli({"run", scene, "--out", gs::testing::scratch_path("gs_stop_after").string(), "--stop-after",
                        step});
    EXPECT_EQ(o.code, 1) << step << "\n" << o.err;
    EXPECT_NE(o.err.find("--stop-after"), std::string::npos) << o.err;
  }
  EXPECT_EQ(cli({"--help"}).code, 0);
  EXPECT_EQ(cli({"run", "--help"}).code, 0);
}

}  // namespace
