// Procedure A on a small sample, end to end through the CLI: frictionless compression of a gas to
// equilibrium at 10 kPa, then the outputs and `analyze`.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

namespace fs = std::filesystem;

TEST(ProcedureA, SmallSampleReachesRandomClosePacking) {
  const fs::path out = fs::temp_directory_path() / "gs_procedure_a";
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
  EXPECT_LE(j["max_force_ratio"].get<double>(), 1e-4);
  // physics.md: Reuss <= Voigt for the bulk modulus bounds
  EXPECT_LE(j["bulk_reuss"].get<double>(), j["bulk_voigt"].get<double>());
  for (const char* f : {"state.h5", "log.csv", "particles.pvd", "contacts.pvd", "particles_00000.vtu",
                        "particles_contacts_00000.vtp"})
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
