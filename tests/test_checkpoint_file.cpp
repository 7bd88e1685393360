// Checkpoint and state files: a checkpoint round-trips every field of the engine's state through its HDF5
// layout, and the format version is checked (older state files read, older checkpoints are refused with a
// message naming the versions).
#include <gtest/gtest.h>
#include <hdf5.h>

#include <filesystem>
#include <functional>
#include <string>

#include "grainstate/io.hpp"
#include "grainstate/kernels/engine.hpp"
#include "testing_samples.hpp"

namespace {

namespace fs = std::filesystem;

void set_version(const std::string& path, int version) {
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  const hid_t a = H5Aopen(f, "version", H5P_DEFAULT);
  ASSERT_GE(a, 0);
  EXPECT_GE(H5Awrite(a, H5T_NATIVE_INT, &version), 0);
  H5Aclose(a);
  H5Fclose(f);
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const gs::IoError& e) {
    return e.what();
  }
  return "";
}

void expect_same_report(const gs::StepReport& a, const gs::StepReport& b) {
  EXPECT_EQ(a.step, b.step);
  EXPECT_EQ(a.time, b.time);
  EXPECT_EQ(a.dt, b.dt);
  EXPECT_EQ(a.stress, b.stress);
  EXPECT_EQ(a.kinetic_energy, b.kinetic_energy);
  EXPECT_EQ(a.loaded_kinetic_energy, b.loaded_kinetic_energy);
  EXPECT_EQ(a.rotational_energy, b.rotational_energy);
  EXPECT_EQ(a.friction_work, b.friction_work);
  EXPECT_EQ(a.tangential_energy, b.tangential_energy);
  EXPECT_EQ(a.stiffness_loss, b.stiffness_loss);
  EXPECT_EQ(a.sliding_contacts, b.sliding_contacts);
  EXPECT_EQ(a.collisions, b.collisions);
  EXPECT_EQ(a.mean_mobilised_friction, b.mean_mobilised_friction);
  EXPECT_EQ(a.elastic_energy, b.elastic_energy);
  EXPECT_EQ(a.dissipated_energy, b.dissipated_energy);
  EXPECT_EQ(a.max_force, b.max_force);
  EXPECT_EQ(a.max_torque, b.max_torque);
  EXPECT_EQ(a.max_overlap_ratio, b.max_overlap_ratio);
  EXPECT_EQ(a.max_contact_frequency, b.max_contact_frequency);
  EXPECT_EQ(a.affine_modulus, b.affine_modulus);
  EXPECT_EQ(a.contacts, b.contacts);
  EXPECT_EQ(a.rebuilds, b.rebuilds);
  EXPECT_EQ(a.length, b.length);
  EXPECT_EQ(a.rate, b.rate);
}

TEST(CheckpointFile, EveryFieldRoundTripsAndTheRestartContinuesBitForBit) {
  const fs::path dir = gs::testing::scratch_path("gs_checkpoint_file");
  fs::create_directories(dir);
  for (double mu : {0.0, 0.3}) {
    auto c = gs::testing::squeezed_gas_config("serial");
    c.material.friction = mu;
    auto e = gs::make_engine(gs::testing::squeezed_gas(200, 7), c);
    e->advance(150);
    const gs::EngineCheckpoint ck = e->checkpoint();
    const std::string path = (dir / "checkpoint.h5").string();
    gs::write_checkpoint(path, ck, e->snapshot(), {"[sample]\n", "{}", "A"}, {1, 40, "{}"});
    gs::RunPosition pos;
    const gs::EngineCheckpoint back = gs::read_checkpoint(path, &pos);
    EXPECT_EQ(pos.stage, 1);
    EXPECT_EQ(pos.stage_first_step, 40);
    EXPECT_EQ(back.state.particles.position, ck.state.particles.position);
    EXPECT_EQ(back.state.particles.velocity, ck.state.particles.velocity);
    EXPECT_EQ(back.state.particles.angular_velocity, ck.state.particles.angular_velocity);
    EXPECT_EQ(back.state.cell.length, ck.state.cell.length);
    EXPECT_EQ(back.state.cell.rate, ck.state.cell.rate);
    EXPECT_EQ(back.force, ck.force);
    EXPECT_EQ(back.torque, ck.torque);
    EXPECT_EQ(back.contact_range, ck.contact_range);
    EXPECT_EQ(back.contact_virial, ck.contact_virial);
    expect_same_report(back.report, ck.report);
    EXPECT_EQ(back.neighbors.offsets, ck.neighbors.offsets);
    EXPECT_EQ(back.neighbors.neighbors, ck.neighbors.neighbors);
    EXPECT_EQ(back.neighbors.reduced_at_build, ck.neighbors.reduced_at_build);
    EXPECT_EQ(back.neighbors.length_at_build, ck.neighbors.length_at_build);
    EXPECT_EQ(back.neighbors.builds, ck.neighbors.builds);
    EXPECT_EQ(back.neighbors.cutoff, ck.neighbors.cutoff);
    EXPECT_EQ(back.neighbors.skin, ck.neighbors.skin);
    EXPECT_EQ(back.history.force, ck.history.force);
    EXPECT_EQ(back.history.overlap, ck.history.overlap);
    EXPECT_EQ(back.frictional(), mu > 0);

    auto from_memory = gs::make_engine(ck, c);
    auto from_file = gs::make_engine(back, c);
    e->advance(100);
    from_memory->advance(100);
    from_file->advance(100);
    EXPECT_EQ(from_file->state().particles.position, e->state().particles.position) << "mu " << mu;
    EXPECT_EQ(from_memory->state().particles.position, e->state().particles.position) << "mu " << mu;
    expect_same_report(from_file->report(), e->report());
  }
  fs::remove_all(dir);
}

TEST(CheckpointFile, OlderStateFilesReadAndOlderCheckpointsAreRefusedByVersion) {
  const fs::path dir = gs::testing::scratch_path("gs_file_versions");
  fs::create_directories(dir);
  auto e = gs::make_engine(gs::testing::squeezed_gas(100, 3), gs::testing::squeezed_gas_config("serial"));
  e->advance(10);
  const gs::Snapshot snap = e->snapshot();
  const std::string state = (dir / "state.h5").string(), ck = (dir / "checkpoint.h5").string();
  gs::write_state(state, snap, {"[sample]\n", "{}", "A"});
  gs::write_checkpoint(ck, e->checkpoint(), snap, {"[sample]\n", "{}", "A"}, {});

  set_version(state, 1);
  EXPECT_EQ(gs::read_state(state).state.particles.position, snap.state.particles.position)
      << "version 1 state files read";
  set_version(state, 3);
  const std::string newer = error_of([&] { gs::read_state(state); });
  EXPECT_NE(newer.find("version 3"), std::string::npos) << newer;
  EXPECT_NE(newer.find("versions 1 to 2"), std::string::npos) << newer;

  set_version(ck, 1);
  EXPECT_NO_THROW(gs::read_state(ck)) << "its state part still reads";
  const std::string older = error_of([&] { gs::read_checkpoint(ck, nullptr); });
  EXPECT_NE(older.find("version 1"), std::string::npos) << older;
  EXPECT_NE(older.find("version 2"), std::string::npos) << older;
  fs::remove_all(dir);
}

}  // namespace
