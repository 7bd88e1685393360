#pragma once
// Plain host-side types exchanged between the engine, the analysis and the IO layer. No Kokkos here.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace gs {

using Vec3d = std::array<double, 3>;

struct ParticleData {
  std::vector<std::int64_t> id;  // stable identity (contact history is keyed by it)
  std::vector<Vec3d> position;   // m, wrapped into the cell
  std::vector<Vec3d> velocity;   // m/s, fluctuation about the affine cell flow
  std::vector<double> radius;    // m
  std::vector<double> mass;      // kg
  std::vector<Vec3d> angular_velocity;  // rad/s; empty for frictionless samples (no rotations)
  std::size_t size() const { return id.size(); }
  void resize(std::size_t n) {
    id.resize(n);
    position.resize(n);
    velocity.resize(n);
    radius.resize(n);
    mass.resize(n);
  }
};

struct CellState {
  Vec3d length{1, 1, 1};     // m
  Vec3d rate{0, 0, 0};       // 1/s, dL/dt / L
  double volume() const { return length[0] * length[1] * length[2]; }
};

// Everything a later stage needs to continue from (frictionless: no contact history).
struct State {
  CellState cell;
  ParticleData particles;
  double time = 0.0;
  std::int64_t step = 0;
};

// One contact of the current configuration, as seen from particle index i < j.
struct Contact {
  int i = 0, j = 0;
  double overlap = 0;      // h = Ri + Rj - |branch|, m
  double normal_force = 0; // N, elastic + viscous, >= 0
  Vec3d branch{};          // from centre i to centre j (minimum image), m
  Vec3d tangential_force{};  // N, on j from i (zero when frictionless)
  bool sliding = false;      // |F_T| at the Coulomb limit
};

struct Snapshot {
  State state;
  std::vector<Contact> contacts;
  std::vector<Vec3d> force;  // net force per particle, N
};

// The engine's complete device state: restoring it continues a run bit for bit (same backend and thread
// count). Positions are as on the device (not wrapped); the Verlet list, its reference positions and the
// tangential history are kept slot by slot.
struct EngineCheckpoint {
  State state;
  std::vector<Vec3d> force, torque;        // torque empty for frictionless engines
  std::vector<int> offsets, neighbors;     // CSR half list
  std::vector<Vec3d> reduced_at_build;     // s = x / L at the last build
  Vec3d length_at_build{};
  int builds = 0;
  double cutoff = 0, skin = 0, contact_range = 0;
  std::vector<Vec3d> history_force;        // per list slot (frictional engines)
  std::vector<double> history_overlap;
  std::vector<double> scalars;             // the step report and the contact virial, see engine.cpp
};

}  // namespace gs
