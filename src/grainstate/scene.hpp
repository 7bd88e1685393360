#pragma once
// Scene files: TOML text -> validated, unit-checked parameters. The keys, their ranges and doc lines are one
// table (src/scene/schema.hpp), every key of it documented in docs/scene.md (tested); unknown keys, keys of
// another stage kind, wrong types and out-of-range values are errors that name the key.
#include <array>
#include <cstdint>
#include <optional>
#include <type_traits>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include "grainstate/kernels/contact_formulas.hpp"
#include "grainstate/kernels/fire_params.hpp"
#include "grainstate/kernels/relaxation_method.hpp"

namespace gs {

struct SceneError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The most beads a run takes (sample.particles, and sample.replicate^3 times a state's).
inline constexpr double kMaxParticles = 1e8;

struct SampleParams {
  std::string from;             // a state file to start from (the gas keys are then ignored)
  int replicate = 1;            // with `from`: tile the state n x n x n times
  int particles = 4000;
  double diameter = 1e-3;       // m, mean diameter
  double polydispersity = 0.0;  // relative half-width of a uniform diameter distribution, [0, 0.5)
  double density = 2500.0;      // kg/m^3
  double solid_fraction = 0.30; // initial granular gas
  double velocity = 0.0;        // m/s, RMS of random initial velocities (per component)
  std::uint64_t seed = 1;
};

struct NumericsParams {
  double time_step_factor = 0.2;    // dt = factor / max sqrt(K_N / m*)
  double skin = 0.1;                // Verlet skin / largest diameter
  double cell_mass_factor = 1.0;    // cell inertia M / total particle mass
  double cell_damping = 0.0;        // cell damping, fraction of critical on the affine cell stiffness
  double max_inertia_number = 1e-2; // caps |dL/dt| / L at I sqrt(a P / m)
  double max_overlap = 0.1;         // blow-up: largest h / diameter allowed
  int sort_interval = 10;           // spatial sort of the particles every this many list builds (0: never)
  std::string backend = "default";
};

struct EquilibriumParams {
  double force_tolerance = 1e-4;    // max |F_i| <= tol a^2 P and max |torque_i| <= tol a^3 P
  double stress_tolerance = 1e-4;   // |sigma_aa - target| <= tol P (controlled components)
  double kinetic_tolerance = 1e-6;  // KE (particles in contact) <= tol * elastic energy in the contacts
  int check_interval = 100;         // steps between checks
};

// The kinds of stage, in the order of StageKindParams' alternatives.
enum class StageKind { Compress, Triaxial, Dilate, Shake, Shear, StressPath };
const char* kind_name(StageKind kind);  // "compress", "triaxial", "dilate", "shake", "shear", "stress_path"

// The [fire] section: FIRE's step schedule (FireParams, engine.hpp) for every stage relaxed by FIRE, and the
// inertia of the cell coordinates in units of m_mean / N.
// `handover`: a FIRE stage runs damped dynamics until the Agnolin-Roux criterion holds with every tolerance
// times this factor (the gas jammed and carrying its target), then FIRE while it holds (0: FIRE from the start).
// `stall_steps`: FIRE whose worst criterion has not halved for this many steps has stalled, and the rest of
// that equilibration (the stage, a pressure of a sweep, a triaxial level) runs damped dynamics (0: never).
struct FireSceneParams : FireParams {
  double cell_mass = 1.0;
  double handover = 100.0;
  std::int64_t stall_steps = 50000;
};

// The [cundall] section: Cundall's local damping for every stage with method = "cundall". `damping`: alpha in
// (0, 1); `handover`: such a stage runs damped dynamics until the Agnolin-Roux criterion holds with every
// tolerance times this factor, then the local damping while it holds (0: from the start), as for FIRE.
struct CundallSceneParams {
  double damping = 0.3;
  double handover = 100.0;
};

// How a stress-controlled stage equilibrates, the words of its `method` key: "damped" (velocity Verlet with the
// contact dashpots), "cundall" (the same steps, Cundall's local damping in place of the dashpots, after a damped
// handover) or "fire" (FIRE relaxation after a damped handover).
extern const char* const kMethodWords;  // the allowed words, for messages and docs
const char* method_word(RelaxationMethod m);
std::optional<RelaxationMethod> method_of_word(const std::string& word);  // none: not a method's word

// Whether a stage's stiffness-matrix moduli take the contacts' tangential stiffness K_T (and the rotations), the
// words of its `moduli_tangential` key, as those of `grainstate moduli --tangential`: "auto" (when the material
// has friction), "on" (also for a frictionless state: its contacts mobilise K_T under small increments, as the
// letter evaluates A) or "off" (central forces only).
enum class TangentialStiffness { Auto, On, Off };
extern const char* const kTangentialWords;  // the allowed words, for messages and docs
const char* tangential_word(TangentialStiffness t);
std::optional<TangentialStiffness> tangential_of_word(const std::string& word);  // none: not one of the words
bool takes_tangential(TangentialStiffness t, bool frictional);  // On, or Auto with friction

// The cell of a compress stage, the words of its `cell` key: "box" (the three normal stresses held; the cell
// stays orthorhombic and its shear stresses are not controlled) or "free" (the three shear stresses held at
// zero too: the cell tilts as the packing needs; the criterion checks all six components).
enum class CellShape { Box, Free };
extern const char* const kCellShapeWords;
const char* cell_shape_word(CellShape c);

// The keys whose values are words: one trait per enum, read, documented and compared alike (scene.cpp,
// schema.cpp, compare.cpp).
template <class E>
struct WordKey;
template <>
struct WordKey<RelaxationMethod> {
  static constexpr RelaxationMethod values[] = {RelaxationMethod::Damped, RelaxationMethod::Cundall,
                                                RelaxationMethod::Fire};
  static const char* word(RelaxationMethod m) { return method_word(m); }
  static const char* words() { return kMethodWords; }
};
template <>
struct WordKey<TangentialStiffness> {
  static constexpr TangentialStiffness values[] = {TangentialStiffness::Auto, TangentialStiffness::On,
                                                   TangentialStiffness::Off};
  static const char* word(TangentialStiffness t) { return tangential_word(t); }
  static const char* words() { return kTangentialWords; }
};
template <>
struct WordKey<CellShape> {
  static constexpr CellShape values[] = {CellShape::Box, CellShape::Free};
  static const char* word(CellShape c) { return cell_shape_word(c); }
  static const char* words() { return kCellShapeWords; }
};
// The normal stresses of a shear stage across the flow (xx, the flow direction, and zz, the vorticity
// direction), the words of its `lateral` key: "stress" (held at the stage's pressure) or "strain" (held at zero
// strain rate: Lx and Lz fixed).
enum class Lateral { Stress, Strain };
extern const char* const kLateralWords;
const char* lateral_word(Lateral l);
template <>
struct WordKey<Lateral> {
  static constexpr Lateral values[] = {Lateral::Stress, Lateral::Strain};
  static const char* word(Lateral l) { return lateral_word(l); }
  static const char* words() { return kLateralWords; }
};
template <class E, class = void>
struct IsWordKey : std::false_type {};
template <class E>
struct IsWordKey<E, std::void_t<decltype(WordKey<E>::values)>> : std::true_type {};
// The value whose word is `word`; none: not one of them.
template <class E>
std::optional<E> of_word(const std::string& word) {
  for (E v : WordKey<E>::values)
    if (word == WordKey<E>::word(v)) return v;
  return std::nullopt;
}

// Each kind owns its keys; a key of another kind in a stage is an error naming it.
struct CompressParams {  // isotropic stress control to `pressure` until equilibrium
  double pressure = 1e4;  // Pa
  std::int64_t max_steps = 2000000;
  RelaxationMethod method = RelaxationMethod::Damped;
  bool moduli = false;  // stiffness-matrix moduli (B, G, V_P, V_S) of the final state in the summary entry
  TangentialStiffness moduli_tangential = TangentialStiffness::Auto;  // K_T in those moduli
  CellShape cell = CellShape::Box;
};
struct TriaxialParams {  // constant mean stress, sigma_3 raised level by level
  double pressure = 1e4;           // Pa, the constant mean stress P
  std::int64_t max_steps = 2000000;  // budget per level
  double stress_step = 0.02;       // sigma_3 rises by this fraction of P per level (sigma_1 = sigma_2 fall by half)
  double max_ratio = 3.0;          // last level at or below this sigma_3 / sigma_1
  double failure_strain = 0.0;     // a level fails once the axial strain eps_3 since the stage began exceeds
                                   // this (0: only max_steps ends a level)
  bool moduli = true;              // stiffness-matrix moduli (C11, C33) at every level
  TangentialStiffness moduli_tangential = TangentialStiffness::Auto;  // K_T in those moduli
  RelaxationMethod method = RelaxationMethod::Damped;
};
struct DilateParams {  // every coordinate and the cell scaled: all contacts open
  double factor = 1.005;
};
struct ShakeParams {  // random velocities, then elastic frictionless collisions at constant volume
  std::int64_t max_steps = 2000000;
  double collisions_per_particle = 50;  // stop after this many collisions per particle on average
  double velocity = 0.1;                // RMS random velocity per component (m/s)
};
struct ShearParams {  // simple shear v_x = gamma_dot y at constant sigma_yy, by damped dynamics
  double pressure = 1e4;         // Pa, sigma_yy (and, with lateral = "stress", sigma_xx and sigma_zz)
  double inertia_number = 1e-2;  // I = gamma_dot d sqrt(rho / pressure): the shear rate
  double strain = 2.0;           // total shear strain gamma = integral of gamma_dot dt
  double record_strain = 0.01;   // a row of DIR/shear.csv every this much gamma
  Lateral lateral = Lateral::Stress;
};

// The components of the cell's stress and strain, Voigt order: xx yy zz yz xz xy.
inline constexpr const char* kComponentNames[6] = {"xx", "yy", "zz", "yz", "xz", "xy"};
extern const char* const kComponentWords;  // the names, for messages and docs
// A stress tensor in the engine's Voigt order (Pa, compression > 0).
using StressVoigt = std::array<double, 6>;
// A set of components (by Voigt index), read as a list of their names, e.g. ["xx", "yy"].
struct CellComponents {
  std::array<bool, 6> in{};
  bool operator==(const CellComponents& o) const { return in == o.in; }
};
struct StressPathParams {  // a list of target stress tensors, each equilibrated within max_steps
  std::vector<StressVoigt> stresses;   // the levels' targets (or, with increments, their increments)
  bool increments = false;             // each entry is added to the previous target (the first to P I)
  CellComponents fixed_strain;         // held at zero strain rate instead of at their target
  std::int64_t max_steps = 2000000;    // budget per level
  double failure_strain = 0.0;         // a level fails once a cell edge has shortened by this fraction since
                                       // the stage began (0: only max_steps ends a level)
  RelaxationMethod method = RelaxationMethod::Damped;
};
using StageKindParams =
    std::variant<CompressParams, TriaxialParams, DilateParams, ShakeParams, ShearParams, StressPathParams>;
// The `method` of a compress, triaxial or stress_path stage; none for the other kinds.
std::optional<RelaxationMethod> stage_method(const StageKindParams& p);

// A stress_path stage's target tensors, level by level: its entries, or with increments their running sums from
// the isotropic `pressure` in force before the stage.
std::vector<StressVoigt> stress_path_targets(const StressPathParams& p, double pressure);
// The pressure scale of a level of target `target` (its tolerances, time step and strain-rate cap): the mean of
// its stress-controlled normal targets; `pressure` (the one in force before the stage) when every normal
// component is held at fixed strain.
double stress_path_scale(const StressPathParams& p, const StressVoigt& target, double pressure);

// Stages run in order on one sample. Material overrides (friction, damping_ratio), the Verlet skin, the
// strain-rate cap and the cell's inertia hold from their stage on.
struct StageParams {
  std::string name;
  std::size_t entry = 0;                // its [[stages]] entry in the scene file, the k of stages.k.KEY (a
                                        // pressure list makes several stages of one entry)
  std::optional<double> friction;       // unset: unchanged
  std::optional<double> damping_ratio;  // unset: unchanged
  std::optional<double> skin;           // Verlet skin / largest diameter; unset: unchanged
  std::optional<double> max_inertia_number;  // the cell's strain-rate cap (numerics'); unset: unchanged
  std::optional<double> cell_mass_factor;    // the cell's inertia (numerics'); unset: unchanged
  bool save_state = false;              // write DIR/states/NAME.h5 at the end of the stage
  StageKindParams params;               // the kind and its own keys
  StageKind kind() const { return static_cast<StageKind>(params.index()); }
};

struct OutputParams {
  std::int64_t log_interval = 1000;  // steps between log.csv rows
  std::int64_t vtk_interval = 0;     // steps between VTK frames (0: final state only)
  double progress_seconds = 2.0;     // seconds between progress lines (0: none)
  std::int64_t checkpoint_interval = 0;  // steps between DIR/checkpoint.h5 updates (0: at the end only)
};

struct Scene {
  std::string name = "scene";
  std::string source_text;  // the TOML as given, after overrides (stored in state.h5)
  SampleParams sample;
  MaterialParams material;  // the engine's struct (contact_formulas.hpp)
  NumericsParams numerics;
  FireSceneParams fire;
  CundallSceneParams cundall;
  EquilibriumParams equilibrium;
  std::vector<StageParams> stages;
  OutputParams output;
};

// The target pressure in force when stage k of `scene` begins: that of the last compress, triaxial or shear
// stage before it, else the default pressure (1e4 Pa), as RunContext::target holds it.
double pressure_before_stage(const Scene& scene, std::size_t k);

// Reads, applies `key=value` overrides (e.g. "sample.particles=1000", "stages.0.pressure=2e4"), validates.
Scene load_scene(const std::string& path, const std::vector<std::string>& overrides = {});
Scene parse_scene(const std::string& text, const std::string& origin,
                  const std::vector<std::string>& overrides = {});

}  // namespace gs
