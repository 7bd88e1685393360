// Procedure A on a small sample, end to end through the CLI: frictionless compression of a gas to
// equilibrium at 10 kPa, then the outputs and `analyze`.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>

#include "testing_paths.hpp"
#include "testing_samples.hpp"

namespace fs = std::filesystem;

TEST(ProcedureA, SmallSampleReachesRandomClosePacking) {
  const fs::path out = gs::testing::scratch_path("gs_procedure_a");
  fs::remove_all(out);
  const std::string scene = std::string(GRAINSTATE_SOURCE_DIR) + "/scenes/procedure_A.toml";
  const std::string cmd = std::string(GRAINSTATE_CLI) + " run " + scene + " --out " + out.string() +
                          " --quiet --set sample.particles=300 sample.seed=3 > " + (out.string() + ".txt");
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  std::ifstream in(out / "summary.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_TRUE(j["equilibrium"].get<bool>());
  const double phi = j["phi"], zs = j["z_star"];
  EXPECT_GE(phi, 0.62);
  EXPECT_LE(phi, 0.65);
  EXPECT_GE(zs, 5.9);
  EXPECT_LE(zs, 6.3);
  EXPECT_NEAR(j["pressure"].get<double>(), 1e4, 1e4 * 2e-4);
  EXPECT_LE(j["backbone_force_ratio"].get<double>(), 1e-4);
  // physics.md: Reuss <= Voigt for the bulk modulus bounds
  EXPECT_LE(j["bulk_reuss"].get<double>(), j["bulk_voigt"].get<double>());
  // given no thread count, the steps ran on the team sizes the engine picked ("0": outside sessions, e.g. on a
  // GPU): every step counted once
  std::int64_t counted = 0;
  for (const auto& [threads, steps] : j["steps_by_threads"].items()) {
    EXPECT_GE(std::stoi(threads), 0) << threads;
    counted += steps.get<std::int64_t>();
  }
  EXPECT_EQ(counted, j["steps"].get<std::int64_t>());
  for (const char* f : {"state.h5", "log.csv", "particles.pvd", "contacts.pvd", "cell.pvd", "particles_00000.vtu",
                        "contacts_00000.vtp", "cell_00000.vtp", "particles_00001.vtu"})
    EXPECT_TRUE(fs::exists(out / f)) << f;

  // analyze prints the same measurements
  const std::string acmd = std::string(GRAINSTATE_CLI) + " analyze " + (out / "state.h5").string() + " > " +
                           (out / "analyze.json").string();
  ASSERT_EQ(std::system(acmd.c_str()), 0);
  std::ifstream ain(out / "analyze.json");
  const auto a = nlohmann::json::parse(ain);
  EXPECT_DOUBLE_EQ(a["phi"].get<double>(), phi);
  EXPECT_DOUBLE_EQ(a["z_star"].get<double>(), zs);
  EXPECT_DOUBLE_EQ(a["rattler_fraction"].get<double>(), j["rattler_fraction"].get<double>());
  fs::remove_all(out);
}

#include "grainstate/run.hpp"
#include "grainstate/scene.hpp"

// The stiffest pressure of the letter's range, reached directly from a gas: the time step must follow
// the stiffening contacts (kappa = 84, h/a ~ 2e-2) and the run must end in equilibrium, not a blow-up.
TEST(ProcedureA, DirectCompressionTo100MPaIsStable) {
  auto scene = gs::load_scene(std::string(GRAINSTATE_SOURCE_DIR) + "/scenes/procedure_A.toml",
                              {"sample.particles=200", "stages.0.pressure=1e8", "stages.0.max_steps=400000"});
  gs::RunOptions opt;
  opt.verbosity = gs::Verbosity::Quiet;
  const auto r = gs::run_scene(scene, opt);
  EXPECT_TRUE(r.equilibrium);
  EXPECT_NEAR(r.measurements.pressure, 1e8, 1e8 * 2e-4);
  EXPECT_GT(r.measurements.max_overlap_ratio, 5e-3);  // deflections are large at this pressure
  EXPECT_LT(r.measurements.max_overlap_ratio, 0.1);
  EXPECT_GT(r.measurements.solid_fraction, 0.66);     // far denser than the rigid limit
  EXPECT_GT(r.measurements.backbone.z_star, 6.5);     // z* - 6 grows like P^(1/3)
  std::printf("[ info ] 100 MPa: phi %.4f z* %.3f h/a max %.3g, %lld steps\n", r.measurements.solid_fraction,
              r.measurements.backbone.z_star, r.measurements.max_overlap_ratio, static_cast<long long>(r.steps));
}

// Procedure C on a small sample: A, dilation (every contact opens), elastic frictionless shaking to 50
// collisions per bead with hard-sphere-small overlaps, then compression with mu = 0.3: far fewer contacts
// than A at about the same density (the letter's central finding).
TEST(ProcedureC, VibratedSampleKeepsDensityLosesContacts) {
  auto scene = gs::load_scene(std::string(GRAINSTATE_SOURCE_DIR) + "/scenes/procedure_C.toml",
                              {"sample.particles=250", "sample.seed=2"});
  gs::RunOptions opt;
  opt.verbosity = gs::Verbosity::Quiet;
  const auto r = gs::run_scene(scene, opt);
  ASSERT_EQ(r.stages.size(), 4u);
  for (const auto& s : r.stages) EXPECT_TRUE(s.equilibrium) << s.name;
  const auto& st = r.summary["stages"];
  EXPECT_EQ(st[1]["contacts_after"].get<int>(), 0);
  EXPECT_GE(st[2]["collisions_per_particle"].get<double>(), 50.0);
  EXPECT_LT(st[2]["max_overlap_ratio"].get<double>(), 5e-3);
  const double zA = st[0]["z_star"], phiA = st[0]["phi"];
  const double zC = r.measurements.backbone.z_star, phiC = r.measurements.solid_fraction;
  EXPECT_GT(zA, 5.9);
  EXPECT_LT(zC, 5.2);
  EXPECT_NEAR(phiC, phiA, 0.01);
  EXPECT_GT(r.measurements.backbone.rattler_fraction, 0.04);
  EXPECT_TRUE(r.summary["frictional"].get<bool>());
  std::printf("[ info ] A: phi %.4f z* %.3f -> C: phi %.4f z* %.3f x0 %.3f\n", phiA, zA, phiC, zC,
              r.measurements.backbone.rattler_fraction);
}

// Procedure C's final compression moves a cell a tenth of the sample's mass (docs/validation.md, "Protocol maps"),
// in both of its scenes, and only there: procedure_C.toml's A stage is procedure_A.toml's cell.
TEST(ProcedureC, BothScenesCompressWithATenthOfTheSamplesMass) {
  for (const char* name : {"procedure_C.toml", "vibrate.toml"}) {
    const auto c = gs::load_scene(std::string(GRAINSTATE_SOURCE_DIR) + "/scenes/" + name, {});
    EXPECT_EQ(c.numerics.cell_mass_factor, 1.0) << name;
    ASSERT_TRUE(c.stages.back().cell_mass_factor) << name;
    EXPECT_EQ(*c.stages.back().cell_mass_factor, 0.1) << name;
    for (std::size_t i = 0; i + 1 < c.stages.size(); ++i) EXPECT_FALSE(c.stages[i].cell_mass_factor) << name << " " << i;
  }
}

// Procedure D (its shipped method: damped compression, then FIRE): a cold gas compressed with mu = 0.3 is loose
// and poorly coordinated.
TEST(ProcedureD, FrictionalCompressionIsLooseAndPoorlyCoordinated) {
  auto scene = gs::load_scene(std::string(GRAINSTATE_SOURCE_DIR) + "/scenes/procedure_D.toml",
                              {"sample.particles=250", "sample.seed=1"});
  gs::RunOptions opt;
  opt.verbosity = gs::Verbosity::Quiet;
  const auto r = gs::run_scene(scene, opt);
  EXPECT_TRUE(r.equilibrium);
  EXPECT_LT(r.measurements.solid_fraction, 0.62);
  EXPECT_GT(r.measurements.solid_fraction, 0.55);
  EXPECT_LT(r.measurements.backbone.z_star, 5.2);
  EXPECT_GT(r.measurements.backbone.z_star, 4.0);
}

#include <filesystem>

#include "grainstate/io.hpp"

// Restart identity through the run loop and the checkpoint file: a run interrupted after 3000 steps and
// resumed ends bit for bit where the uninterrupted run ends (frictional scene: history and rotations).
TEST(Restart, InterruptedRunResumesBitForBit) {
  namespace fs = std::filesystem;
  const fs::path root = gs::testing::scratch_path("gs_restart");
  fs::remove_all(root);
  const std::string scene_path = std::string(GRAINSTATE_SOURCE_DIR) + "/scenes/procedure_D.toml";
  const std::vector<std::string> common = {"sample.particles=150", "output.progress_seconds=0"};
  auto with = [&](std::vector<std::string> extra) {
    extra.insert(extra.end(), common.begin(), common.end());
    return gs::load_scene(scene_path, extra);
  };
  gs::RunOptions full, part, resumed;
  full.out_dir = (root / "full").string();
  part.out_dir = (root / "part").string();
  resumed.out_dir = part.out_dir;
  resumed.resume = part.out_dir + "/checkpoint.h5";
  full.verbosity = part.verbosity = resumed.verbosity = gs::Verbosity::Quiet;
  const auto a = gs::run_scene(with({"stages.0.max_steps=8000"}), full);
  gs::run_scene(with({"stages.0.max_steps=3000"}), part);
  const auto b = gs::run_scene(with({"stages.0.max_steps=8000"}), resumed);
  ASSERT_EQ(a.steps, b.steps);
  const auto sa = a.final.state, sb = b.final.state;
  for (std::size_t i = 0; i < sa.particles.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      ASSERT_EQ(sa.particles.position[i][k], sb.particles.position[i][k]) << "particle " << i;
      ASSERT_EQ(sa.particles.angular_velocity[i][k], sb.particles.angular_velocity[i][k]);
    }
  EXPECT_EQ(a.summary["pressure"], b.summary["pressure"]);
  // the checkpoint is also a state file
  EXPECT_NO_THROW(gs::read_state(part.out_dir + "/checkpoint.h5"));
  fs::remove_all(root);
}

// A stage's max_inertia_number caps the cell's strain rate as numerics.max_inertia_number does, from its stage
// on: numerics 0.1 with the stage at 0.01 is the run with numerics 0.01, bit for bit; the stage at 0.001
// compresses more slowly.
TEST(StageKeys, MaxInertiaNumberCapsTheCellFromItsStageOn) {
  const std::string scene_path = std::string(GRAINSTATE_SOURCE_DIR) + "/scenes/procedure_A.toml";
  auto run = [&](std::vector<std::string> extra) {
    extra.insert(extra.end(), {"sample.particles=150", "output.progress_seconds=0", "stages.0.max_steps=400000"});
    gs::RunOptions opt;
    opt.verbosity = gs::Verbosity::Quiet;
    return gs::run_scene(gs::load_scene(scene_path, extra), opt);
  };
  const auto a = run({"numerics.max_inertia_number=0.01"});
  const auto b = run({"numerics.max_inertia_number=0.1", "stages.0.max_inertia_number=0.01"});
  const auto c = run({"numerics.max_inertia_number=0.01", "stages.0.max_inertia_number=0.001"});
  ASSERT_TRUE(a.summary["equilibrium"].get<bool>());
  ASSERT_EQ(a.steps, b.steps);
  for (std::size_t i = 0; i < a.final.state.particles.size(); ++i)
    for (int k = 0; k < 3; ++k)
      ASSERT_EQ(a.final.state.particles.position[i][k], b.final.state.particles.position[i][k]) << "particle " << i;
  EXPECT_GT(c.steps, a.steps + a.steps / 2);
}

namespace {

// Procedure A on 80 beads, then a dilation that sets a stage key, then a compression inheriting it: the stage
// keys' tests run it into folders under one scratch root, also stopped halfway through the compression and
// resumed.
class ThreeStages {
 public:
  ThreeStages(const std::string& name, const std::string& dilate_key, const std::string& compress_keys,
              std::vector<std::string> common)
      : root_(gs::testing::scratch_path(name)), common_(std::move(common)) {
    std::filesystem::remove_all(root_);
    std::ifstream in(std::string(GRAINSTATE_SOURCE_DIR) + "/scenes/procedure_A.toml");
    text_ = std::string(std::istreambuf_iterator<char>(in), {}) +
            "\n[[stages]]\ntype = \"dilate\"\nname = \"dilate\"\nfactor = 1.05\n" + dilate_key +
            "\n\n[[stages]]\ntype = \"compress\"\nname = \"again\"\npressure = 1.0e4\n" + compress_keys;
    common_.insert(common_.end(), {"sample.particles=80", "output.progress_seconds=0"});
  }
  ~ThreeStages() { std::filesystem::remove_all(root_); }

  gs::RunResult run(std::vector<std::string> extra, const std::string& dir) const {
    return gs::run_scene(scene(std::move(extra)), options(dir));
  }
  // The scene as given, stopped halfway through the compression of `full` (its run) and resumed.
  gs::RunResult stopped_and_resumed(const gs::RunResult& full) const {
    auto part = options("part");
    part.stop_after = full.final.state.step - full.stages[2].steps / 2;
    EXPECT_THROW(gs::run_scene(scene({}), part), gs::RunStopped);
    auto resumed = options("part");
    resumed.resume = part.out_dir + "/checkpoint.h5";
    return gs::run_scene(scene({}), resumed);
  }

 private:
  gs::Scene scene(std::vector<std::string> extra) const {
    extra.insert(extra.begin(), common_.begin(), common_.end());
    return gs::parse_scene(text_, "three_stages", extra);
  }
  gs::RunOptions options(const std::string& dir) const {
    gs::RunOptions o;
    o.out_dir = (root_ / dir).string();
    o.verbosity = gs::Verbosity::Quiet;
    return o;
  }
  std::filesystem::path root_;
  std::vector<std::string> common_;
  std::string text_;
};

void expect_same_final_state(const gs::RunResult& r, const gs::RunResult& full) {
  ASSERT_EQ(r.final.state.step, full.final.state.step);
  for (std::size_t i = 0; i < full.final.state.particles.size(); ++i)
    for (int k = 0; k < 3; ++k)
      ASSERT_EQ(r.final.state.particles.position[i][k], full.final.state.particles.position[i][k]) << "bead " << i;
}

}  // namespace

// Given in a stage, max_inertia_number holds in the stages after it, and a run resumed in such a stage keeps it:
// A, then a dilation that sets the cap to 0.003, then a compression inheriting it is the run with the cap also
// given to the compression, bit for bit (and not the run with 0.01 there); stopped in the compression and
// resumed, it is the uninterrupted run.
TEST(StageKeys, MaxInertiaNumberHoldsIntoLaterStagesAndAcrossAResume) {
  const ThreeStages runs("gs_stage_rate_cap", "max_inertia_number = 0.003", "", {});
  const auto full = runs.run({}, "full");
  ASSERT_EQ(full.stages.size(), 3u);
  const auto faster = runs.run({"stages.2.max_inertia_number=0.01"}, "faster");
  EXPECT_NE(faster.stages[2].steps, full.stages[2].steps);  // the cap binds in the compression
  expect_same_final_state(runs.run({"stages.2.max_inertia_number=0.003"}, "given"), full);
  expect_same_final_state(runs.stopped_and_resumed(full), full);
}

// A stage's cell_mass_factor is the cell's inertia as numerics.cell_mass_factor is, from its stage on, across a
// resume: A, then a dilation that sets it to 0.1, then a damped compression inheriting it is the run with
// numerics 0.1 from the start but A's stage given 1.0, bit for bit; the compression differs from the one with
// the cell of the sample's mass; stopped in the compression and resumed, it is the uninterrupted run.
TEST(StageKeys, CellMassFactorHoldsIntoLaterStagesAndAcrossAResume) {
  const ThreeStages runs("gs_stage_cell_mass", "cell_mass_factor = 0.1", "method = \"damped\"\n",
                         {"numerics.cell_mass_factor=1.0"});
  const auto full = runs.run({}, "full");
  ASSERT_EQ(full.stages.size(), 3u);
  const auto heavy = runs.run({"stages.1.cell_mass_factor=1.0"}, "heavy");
  EXPECT_NE(heavy.stages[2].steps, full.stages[2].steps);  // the mass acts in the compression
  expect_same_final_state(runs.run({"numerics.cell_mass_factor=0.1", "stages.0.cell_mass_factor=1.0"}, "numerics"),
                          full);
  expect_same_final_state(runs.stopped_and_resumed(full), full);
}

// Any state file seeds a new scene: the particles and the cell are taken from it, the gas keys ignored.
TEST(Restart, StateFileSeedsANewScene) {
  namespace fs = std::filesystem;
  const fs::path root = gs::testing::scratch_path("gs_seed");
  fs::remove_all(root);
  gs::RunOptions first;
  first.out_dir = (root / "first").string();
  first.verbosity = gs::Verbosity::Quiet;
  const auto a = gs::run_scene(gs::load_scene(std::string(GRAINSTATE_SOURCE_DIR) + "/scenes/procedure_A.toml",
                                              {"sample.particles=120", "stages.0.max_steps=20000"}),
                               first);
  const std::string from = first.out_dir + "/state.h5";
  gs::RunOptions second;
  second.verbosity = gs::Verbosity::Quiet;
  const auto b = gs::run_scene(
      gs::load_scene(std::string(GRAINSTATE_SOURCE_DIR) + "/scenes/procedure_D.toml",
                     {"sample.from=\"" + from + "\"", "sample.particles=7", "stages.0.max_steps=100"}),
      second);
  EXPECT_EQ(b.final.state.particles.size(), 120u) << "sample.particles is ignored with sample.from";
  EXPECT_EQ(b.final.state.step, a.final.state.step + 100) << "the step count goes on from the state";
  EXPECT_TRUE(b.summary["frictional"].get<bool>());
  // the speed counts the 100 steps this run made, not the state's history
  EXPECT_NEAR(b.summary["particle_steps_per_second"].get<double>() * b.wall_seconds, 100.0 * 120, 1e-6 * 12000);
  fs::remove_all(root);
}

#include <sstream>

#include "testing_samples.hpp"

// Triaxial compression of a small A sample at constant P, levels of 0.02 P up to sigma3/sigma1 = 1.1: the
// sample shortens along 3 and widens laterally, the force-weighted fabric turns towards axis 3, C33 > C11,
// Phi stays put. Then a level that cannot be equilibrated (sigma3/sigma1 = 1.75, beyond what a frictionless
// packing sustains): the loading stops there and the run ends in the last level that did equilibrate.
TEST(Triaxial, FrictionlessSampleUnderDeviatoricLoad) {
  const fs::path out = gs::testing::scratch_path("gs_triaxial");
  fs::remove_all(out);
  const std::string from = "sample.from=\"" + gs::testing::small_a_state_path() + "\"";
  const std::string toml = std::string(GRAINSTATE_SOURCE_DIR) + "/scenes/triaxial_A.toml";
  auto scene = gs::load_scene(toml, {from, "stages.0.max_steps=1", "stages.1.max_ratio=1.1"});
  gs::RunOptions opt;
  opt.verbosity = gs::Verbosity::Quiet;
  opt.out_dir = out.string();
  const auto r = gs::run_scene(scene, opt);
  const auto& st = r.summary["stages"][1];
  const auto& rows = st["rows"];
  ASSERT_EQ(rows.size(), 4u) << st.dump();  // 1, 1.03, 1.06, 1.09
  EXPECT_NEAR(st["largest_sustained_ratio"].get<double>(), 1.0928, 1e-4);
  EXPECT_EQ(st["failed_ratio"].get<double>(), 0.0);
  // columns: level s3_over_s1 sigma1 sigma2 sigma3 eps1 eps2 eps3 eps_v phi z_star x0 chi chi_force c11 c33 ...
  const auto& last = rows.back();
  EXPECT_GT(last[7].get<double>(), 0.0) << "eps3: shortened along 3";
  // widened laterally: the mean of axes 1 and 2 (a 300-bead sample's rearrangements may shorten one of them:
  // the sample these kernels make ends at eps1 = +0.0004, eps2 = -0.0033)
  EXPECT_LT(0.5 * (last[5].get<double>() + last[6].get<double>()), 0.0) << "eps1, eps2: widened laterally";
  for (std::size_t k = 1; k < rows.size(); ++k)
    EXPECT_GT(rows[k][13].get<double>(), rows[k - 1][13].get<double>()) << "chi_force grows with the deviator";
  EXPECT_GT(last[16].get<double>(), 1.05) << "C33 / C11";
  EXPECT_NEAR(last[9].get<double>(), rows[0][9].get<double>(), 0.005) << "Phi stays put";
  const auto& s = r.measurements.stress;
  EXPECT_NEAR(s[2][2] / s[0][0], 1.0928, 2e-3);
  EXPECT_NEAR(r.measurements.pressure, 1e4, 2);
  std::ifstream csv(out / "triaxial.csv");
  std::string line;
  int lines = 0;
  while (std::getline(csv, line)) ++lines;
  EXPECT_EQ(lines, 5);

  // a level no frictionless packing sustains (sigma3/sigma1 = 1.4 / 0.8 = 1.75), with a budget ample for the
  // isotropic one: the loading stops at the second level whatever the packing's details
  auto starved = gs::load_scene(toml, {from, "stages.0.max_steps=1", "stages.1.stress_step=0.4",
                                       "stages.1.max_steps=20000", "stages.1.moduli=false",
                                       "stages.1.failure_strain=0"});
  const auto f = gs::run_scene(starved, opt);
  const auto& fs1 = f.summary["stages"][1];
  EXPECT_EQ(fs1["rows"].size(), 1u) << fs1.dump();
  EXPECT_DOUBLE_EQ(fs1["largest_sustained_ratio"].get<double>(), 1.0);
  EXPECT_NEAR(fs1["failed_ratio"].get<double>(), 1.4 / 0.8, 1e-12);
  ASSERT_EQ(fs1["failure"], "no equilibrium within max_steps") << fs1.dump();
  EXPECT_EQ(fs1["steps"].get<std::int64_t>(), fs1["rows"][0][19].get<std::int64_t>() + 20000)
      << "the stage's steps: the isotropic level's and the failed level's budget, which it went back over";
  const double ran = fs1["steps"].get<double>() + f.summary["stages"][0]["steps"].get<double>();
  // the same level with a strain limit and an ample budget: it fails once eps3 passes the limit, long before
  // its budget is spent (later at a larger limit: the sample flows on), and the stage goes back to the
  // isotropic level as before
  const auto limited_level_steps = [&](const std::string& limit) {
    const auto l = gs::run_scene(gs::load_scene(toml, {from, "stages.0.max_steps=1", "stages.1.stress_step=0.4",
                                                       "stages.1.max_steps=2000000", "stages.1.moduli=false",
                                                       "stages.1.failure_strain=" + limit}),
                                 opt);
    const auto& ls1 = l.summary["stages"][1];
    EXPECT_EQ(ls1["failure"], "axial strain beyond failure_strain") << limit << ": " << ls1.dump();
    EXPECT_EQ(ls1["rows"], fs1["rows"]) << limit;
    EXPECT_NEAR(l.measurements.stress[2][2] / l.measurements.stress[0][0], 1.0, 1e-3) << limit;
    return ls1["steps"].get<std::int64_t>() - fs1["rows"][0][19].get<std::int64_t>();
  };
  const std::int64_t at1 = limited_level_steps("0.01"), at2 = limited_level_steps("0.02");
  EXPECT_GT(at1, 0);
  EXPECT_GT(at2, at1) << "the limit ends the level";
  EXPECT_LT(at2, 2000000) << "the limit, not the budget, ends the level";
  EXPECT_NEAR(f.summary["particle_steps_per_second"].get<double>() * f.summary["wall_seconds"].get<double>() /
                  f.summary["particles"].get<double>(),
              ran, 1e-6 * ran)
      << "the throughput counts every step run";
  const auto& fsig = f.measurements.stress;
  EXPECT_NEAR(fsig[2][2] / fsig[0][0], 1.0, 1e-3) << "ends in the isotropic level, not mid-flow";
  fs::remove_all(out);
}

// A run stopped (--stop-after) during a level that will fail, after an equilibrated one, and resumed goes back
// to the equilibrated level's state, as the uninterrupted run does: the resumed stage reads that state from
// states/triaxial_level0.h5 beside the checkpoint, and refuses to resume without it.
TEST(Triaxial, StoppedInALevelThatFailsAndResumedEndsInTheLastSustainedOne) {
  const fs::path dir = gs::testing::fresh_scratch_dir("gs_triaxial_fail_resume");
  const auto args = [](const fs::path& out, const std::vector<std::string>& extra) {
    std::vector<std::string> a = {"run", std::string(GRAINSTATE_SOURCE_DIR) + "/scenes/triaxial_A.toml", "--out",
                                  out.string(), "--backend", "serial", "--quiet"};
    const std::vector<std::string> sets = {"sample.from=\"" + gs::testing::small_a_state_path() + "\"",
                                           "stages.0.max_steps=1", "stages.1.stress_step=0.4",
                                           "stages.1.max_steps=20000", "stages.1.moduli=false",
                                           "stages.1.failure_strain=0", "output.checkpoint_interval=0"};
    for (const std::string& s : sets) a.insert(a.end(), {"--set", s});
    a.insert(a.end(), extra.begin(), extra.end());  // after the sets: a later --set of a key wins
    return a;
  };
  const auto whole = gs::testing::run_cli(args(dir / "whole", {}));
  ASSERT_EQ(whole.code, 0) << whole.err;
  const auto summary = nlohmann::json::parse(gs::testing::read_text(dir / "whole" / "summary.json"));
  const auto& st = summary.at("stages").back();
  ASSERT_EQ(st.at("rows").size(), 1u) << st.dump();
  ASSERT_TRUE(st.contains("failure")) << st.dump();
  ASSERT_TRUE(fs::exists(dir / "whole" / "states" / "triaxial_level0.h5"));
  // the failing level runs its 20 000 steps from the step the run ends at, the isotropic level's end
  const std::int64_t stop = summary.at("steps").get<std::int64_t>() + 5000;
  const fs::path part = dir / "part";
  ASSERT_EQ(gs::testing::run_cli(args(part, {"--stop-after", std::to_string(stop)})).code, 4);
  {  // the loading's list has the stage's own skin (the scene's stages.1.skin), the compression's the scene's
    const auto scene = gs::load_scene(std::string(GRAINSTATE_SOURCE_DIR) + "/scenes/triaxial_A.toml", {});
    ASSERT_TRUE(scene.stages.at(1).skin.has_value());
    ASSERT_NE(*scene.stages.at(1).skin, scene.numerics.skin);
    const auto& beads = gs::testing::small_a_state().state.particles;
    const double d_max = 2.0 * *std::max_element(beads.radius.begin(), beads.radius.end());
    gs::RunPosition pos;
    EXPECT_DOUBLE_EQ(gs::read_checkpoint((part / "checkpoint.h5").string(), &pos).neighbors.skin,
                     *scene.stages.at(1).skin * d_max);
  }
  const auto resumed = gs::testing::run_cli(args(part, {"--resume", (part / "checkpoint.h5").string()}));
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  // a resumed run's summary has the stages from the one it resumed in
  const auto rs = nlohmann::json::parse(gs::testing::read_text(part / "summary.json")).at("stages").back();
  EXPECT_EQ(rs.at("equilibrium"), st.at("equilibrium"));
  EXPECT_EQ(rs.at("rows"), st.at("rows"));
  EXPECT_EQ(rs.at("largest_sustained_ratio"), st.at("largest_sustained_ratio"));
  gs::testing::expect_same_run(dir / "whole", part);

  const fs::path lost = dir / "lost";
  ASSERT_EQ(gs::testing::run_cli(args(lost, {"--stop-after", std::to_string(stop)})).code, 4);
  fs::remove(lost / "states" / "triaxial_level0.h5");
  const auto refused = gs::testing::run_cli(args(lost, {"--resume", (lost / "checkpoint.h5").string()}));
  EXPECT_EQ(refused.code, 1) << refused.err;
  EXPECT_NE(refused.err.find("triaxial_level0.h5"), std::string::npos) << refused.err;

  // a checkpoint whose triaxial rows are not this stage's (checksummed: written so, not damaged): bad input
  const std::string ck = (part / "checkpoint.h5").string();
  ASSERT_EQ(gs::testing::run_cli(args(part, {"--stop-after", std::to_string(stop), "--overwrite"})).code, 4);
  gs::RunPosition pos;
  gs::StateFileInfo info;
  const auto engine = gs::read_checkpoint(ck, &pos, &info);
  const gs::Snapshot view = gs::read_state(ck);
  auto progress = nlohmann::json::parse(pos.progress);
  ASSERT_EQ(progress.at("triaxial_rows").size(), 1u) << pos.progress;
  for (const auto& [rows, what] : std::vector<std::pair<nlohmann::json, std::string>>{
           {nlohmann::json::array({{"level 0"}}), "run_progress"},
           {nlohmann::json::array({{0.0, 1.0}}), "triaxial row 0"},
           {nlohmann::json::array({std::vector<double>(20, 1.0)}), "triaxial row 0"},
           {nlohmann::json::array(), "0 triaxial rows at level 1"}}) {
    progress["triaxial_rows"] = rows;
    pos.progress = progress.dump();
    gs::write_checkpoint(ck, engine, view, info, pos);
    const auto bad = gs::testing::run_cli(args(part, {"--resume", ck}));
    EXPECT_EQ(bad.code, 1) << rows << ": " << bad.err;
    EXPECT_NE(bad.err.find(what), std::string::npos) << rows << ": " << bad.err;
  }

  // a level that a strain limit ends, stopped inside it and resumed: the uninterrupted run
  const std::vector<std::string> limit = {"--set", "stages.1.failure_strain=0.02"};
  const auto strained = gs::testing::run_cli(args(dir / "strained", limit));
  ASSERT_EQ(strained.code, 0) << strained.err;
  const auto ss = nlohmann::json::parse(gs::testing::read_text(dir / "strained" / "summary.json"));
  ASSERT_EQ(ss.at("stages").back().at("failure"), "axial strain beyond failure_strain");
  std::vector<std::string> stop_early = limit;
  stop_early.insert(stop_early.end(), {"--stop-after", std::to_string(ss.at("steps").get<std::int64_t>() + 1000)});
  ASSERT_EQ(gs::testing::run_cli(args(dir / "strained_part", stop_early)).code, 4);
  std::vector<std::string> resume = limit;
  resume.insert(resume.end(), {"--resume", (dir / "strained_part" / "checkpoint.h5").string()});
  ASSERT_EQ(gs::testing::run_cli(args(dir / "strained_part", resume)).code, 0);
  gs::testing::expect_same_run(dir / "strained", dir / "strained_part");
  fs::remove_all(dir);
}

// A level where a small sample flows until its cell is too short for the interaction range fails like a level
// without equilibrium: the loading ends in the last equilibrated level instead of stopping the run. (The
// 60-bead A state made by damped dynamics is one that flows.)
TEST(Triaxial, ALevelThatSqueezesTheCellEndsTheLoading) {
  gs::RunOptions opt;
  opt.verbosity = gs::Verbosity::Quiet;
  const auto a = gs::run_scene(gs::load_scene(std::string(GRAINSTATE_SOURCE_DIR) + "/scenes/procedure_A.toml",
                                              {"sample.particles=60", "stages.0.method=\"damped\""}),
                               opt);
  const fs::path out = gs::testing::fresh_scratch_dir("gs_triaxial_flow");
  gs::write_state((out / "a.h5").string(), a.final, {"", "{}", "A"});
  const auto t = gs::run_scene(
      gs::load_scene(std::string(GRAINSTATE_SOURCE_DIR) + "/scenes/triaxial_A.toml",
                     {"sample.from=\"" + (out / "a.h5").string() + "\"", "stages.0.max_steps=1",
                      "stages.0.method=\"damped\"", "stages.1.stress_step=0.1", "stages.1.moduli=false",
                      "stages.1.failure_strain=0"}),
      opt);
  const auto& st = t.summary["stages"][1];
  ASSERT_TRUE(st.contains("failure")) << st.dump();
  EXPECT_NE(st["failure"].get<std::string>().find("flowed"), std::string::npos) << st.dump();
  const double sustained = st["largest_sustained_ratio"].get<double>();
  EXPECT_GE(sustained, 1.0);
  EXPECT_GT(st["failed_ratio"].get<double>(), sustained);
  const auto& sig = t.measurements.stress;
  EXPECT_NEAR(sig[2][2] / sig[0][0], sustained, 2e-3) << "ends in the last sustained level";
  fs::remove_all(out);
}

// Extreme cases that must run to equilibrium, not blow up: 50 beads (a cell ~4 diameters wide) at 1 kPa
// (kappa = 1.8e5, the softest contacts of the range), and a very rough material, mu = 1, from a cold gas.
TEST(ExtremeCases, TinySoftSampleAndHighFrictionReachEquilibrium) {
  gs::RunOptions opt;
  opt.verbosity = gs::Verbosity::Quiet;
  const auto soft = gs::run_scene(gs::load_scene(std::string(GRAINSTATE_SOURCE_DIR) + "/scenes/procedure_A.toml",
                                                 {"sample.particles=50", "stages.0.pressure=1e3"}),
                                  opt);
  EXPECT_TRUE(soft.equilibrium);
  EXPECT_NEAR(soft.measurements.pressure, 1e3, 1e3 * 2e-4);
  EXPECT_GE(soft.measurements.backbone.z_star, 5.9);  // isostatic or above, frictionless
  EXPECT_LT(soft.measurements.max_overlap_ratio, 1e-4);
  const auto rough = gs::run_scene(gs::load_scene(std::string(GRAINSTATE_SOURCE_DIR) + "/scenes/procedure_D.toml",
                                                  {"sample.particles=100", "material.friction=1.0"}),
                                   opt);
  EXPECT_TRUE(rough.equilibrium);
  EXPECT_LT(rough.measurements.backbone.z_star, 5.0) << "very rough beads jam loose, with few contacts";
  EXPECT_LT(rough.measurements.solid_fraction, 0.61);
}
