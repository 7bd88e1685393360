#pragma once
// Samples shared by the tests: hand-made crystals with their Hertz contacts, and one small equilibrated
// procedure-A packing (made once per test process).
#include <filesystem>
#include <string>

#include "grainstate/kernels/state.hpp"

namespace gs::testing {

enum class Lattice { SimpleCubic, FaceCentredCubic };

// `cells`^3 cubic unit cells, nearest-neighbour distance d (< a: every nearest pair overlaps by a - d),
// diameter a; contacts found by brute force (minimum image), Hertz normal forces.
Snapshot lattice_snapshot(Lattice lattice, int cells, double d, double a, double density, double young,
                          double poisson);

// Every overlapping pair of a state (i < j), with Hertz normal forces and no tangential forces.
std::vector<Contact> brute_force_contacts(const State& s, double young, double poisson);

// 300 beads, procedure A (frictionless) at 10 kPa, seed 3: made on first use, kept in the build tree.
const Snapshot& small_a_state();
std::string small_a_state_path();  // its state file (made if needed)

// A path in the temporary folder that no other test process uses (ctest -j runs tests side by side).
std::filesystem::path scratch_path(const std::string& name);

}  // namespace gs::testing
