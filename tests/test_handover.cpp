// The revocable handover of Cundall and FIRE stages (RunContext::equilibrate), per method: a stage runs its
// method while the handover criterion holds and damped dynamics while it does not, and a run resumed across
// those switches is the uninterrupted run.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <sstream>
#include <string>

#include "grainstate/io.hpp"
#include "testing_samples.hpp"

namespace {

namespace fs = std::filesystem;

// The first checkpoint of the recompression below comes after its first handover and no later than its first
// loss of the handover criterion, by either method (GoesBackToDampedDynamicsWhileThePackingRearranges checks
// both).
constexpr std::int64_t kCheckpointAfterFirstHandover = 6000;

// A jammed 300-bead state recompressed to 10 P by `method` at handover 1000, a checkpoint every
// kCheckpointAfterFirstHandover steps.
gs::testing::RunArgs recompression(const std::string& method) {
  return gs::testing::small_a_recompression(
      {"stages.0.method=\"" + method + "\"", method + ".handover=1000",
       "output.checkpoint_interval=" + std::to_string(kCheckpointAfterFirstHandover)});
}

std::size_t occurrences(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + what.size())) ++n;
  return n;
}

// The step of the first progress line ("[stage] step N ...") of `err` that contains `what`; -1 if none does.
std::int64_t first_step_with(const std::string& err, const std::string& what) {
  std::istringstream in(err);
  for (std::string line; std::getline(in, line);) {
    const auto at = line.find("] step ");
    if (line.find(what) != std::string::npos && at != std::string::npos) return std::stoll(line.substr(at + 7));
  }
  return -1;
}

class Handover : public ::testing::TestWithParam<std::string> {};

// The recompressed state is handed over to the method once the criterion holds with its tolerances times
// 1000, goes back to damped dynamics when a rearrangement lifts its kinetic energy or its largest force past
// the handover tolerances, and is handed over again after every loss; the stage ends by the method.
TEST_P(Handover, GoesBackToDampedDynamicsWhileThePackingRearranges) {
  const std::string method = GetParam();
  const fs::path dir = gs::testing::fresh_scratch_dir("gs_handover_revoked_" + method);
  auto args = recompression(method)(dir, {});
  args.erase(std::find(args.begin(), args.end(), "--quiet"));  // the handovers are progress lines
  const auto run = gs::testing::run_cli(args);
  ASSERT_EQ(run.code, 0) << run.err;
  const std::string handover = "handover: " + method + " from here", loss = "handover criterion lost (";
  const std::size_t losses = occurrences(run.err, loss);
  EXPECT_GE(losses, 1u) << run.err;
  EXPECT_EQ(occurrences(run.err, handover), losses + 1) << "a handover after every loss, and the stage ends by "
                                                         << method << ": " << run.err;
  const std::int64_t start = gs::testing::small_a_state().state.step;
  EXPECT_LT(first_step_with(run.err, handover) - start, kCheckpointAfterFirstHandover) << run.err;
  EXPECT_GE(first_step_with(run.err, loss) - start, kCheckpointAfterFirstHandover) << run.err;
  fs::remove_all(dir);
}

// Killed at its first checkpoint (after the first handover, while the method acts, no later than the first
// loss), the resumed run goes back to damped dynamics and is handed over again where the uninterrupted one
// did; a resumed FIRE stage goes on with the checkpoint's FIRE state.
TEST_P(Handover, ResumedAcrossRevokedHandoversIsTheUninterruptedRun) {
  const std::string method = GetParam();
  const fs::path dir = gs::testing::fresh_scratch_dir("gs_handover_resume_" + method);
  gs::testing::expect_resumed_after_kill_is_uninterrupted(dir, recompression(method), [&](const fs::path& ck) {
    gs::RunPosition pos;
    if (method == "fire")
      EXPECT_TRUE(gs::read_checkpoint(ck.string(), &pos).fire.active) << "the checkpoint was not taken during FIRE";
  });
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Methods, Handover, ::testing::Values("cundall", "fire"),
                         [](const ::testing::TestParamInfo<std::string>& info) { return info.param; });

}  // namespace
