#pragma once
// IO at the edges: HDF5 states, VTK frames for ParaView, JSON summaries, CSV logs.
// Every file is written to a temporary name in the same folder and renamed into place, so an
// interrupted run never leaves a half-written file behind.
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "grainstate/analysis/measurements.hpp"
#include "grainstate/kernels/state.hpp"

namespace gs {

struct IoError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct StateFileInfo {
  std::string scene_toml;   // the scene that made the state
  std::string parameters;   // JSON of the resolved parameters
  std::string stage;        // name of the last stage run
};

void write_state(const std::string& path, const Snapshot& s, const StateFileInfo& info);
Snapshot read_state(const std::string& path, StateFileInfo* info = nullptr);

// Checkpoints: the engine's complete state plus where the run loop stands. Layout: a state file (so
// `analyze` and `sample.from` read it too) with groups /checkpoint/{engine,neighbors,history} and attributes
// run_stage (index), run_stage_first_step, run_progress (JSON of the loop's output bookkeeping).
struct RunPosition {
  int stage = 0;                     // index into the scene's stages
  std::int64_t stage_first_step = 0; // step at which that stage began
  std::string progress;              // JSON: log/VTK bookkeeping
};
void write_checkpoint(const std::string& path, const EngineCheckpoint& ck, const Snapshot& view,
                      const StateFileInfo& info, const RunPosition& pos);
EngineCheckpoint read_checkpoint(const std::string& path, RunPosition* pos, StateFileInfo* info = nullptr);

// A frame: particles (.vtu) and contact network (.vtp) named <stem>_<index>.vt?; returns their file names.
struct VtkFrame {
  std::string particles, contacts;
  double time;
};
VtkFrame write_vtk_frame(const std::string& dir, const std::string& stem, int index, const Snapshot& s,
                         const analysis::Measurements& m);
void write_pvd(const std::string& path, const std::vector<VtkFrame>& frames, bool contacts);

// LAMMPS data file (atom_style sphere: id type diameter density x y z; Velocities with angular velocities),
// atom ids 1..N in index order. Contact history is not part of the format. Refuses a deforming cell.
void write_lammps_data(const std::string& path, const Snapshot& s);

// Atomic text write.
void write_text_file(const std::string& path, const std::string& text);

// CSV time series; the header is written on open.
class CsvLog {
 public:
  CsvLog() = default;
  CsvLog(const std::string& path, const std::vector<std::string>& columns, bool append = false);
  ~CsvLog();
  CsvLog(const CsvLog&) = delete;
  CsvLog& operator=(const CsvLog&) = delete;
  void row(const std::vector<double>& values);
  void flush();

 private:
  std::FILE* f_ = nullptr;
};

}  // namespace gs
