#include "scene/schema.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>

namespace gs::schema {

bool Range::contains(double v) const {
  const bool lo_ok = lo_open ? v > lo : v >= lo;
  const bool hi_ok = hi_open ? v < hi : v <= hi;
  return lo_ok && hi_ok;
}

std::string Range::text() const {
  std::string out;
  if (std::isinf(hi) && std::isinf(lo)) {
    out = "";
  } else if (std::isinf(hi) && lo == 0) {
    out = lo_open ? "must be positive" : "must be non-negative";
  } else if (std::isinf(hi)) {
    out = lo_open ? fmt::format("must exceed {:g}", lo) : fmt::format("must be at least {:g}", lo);
  } else {
    out = fmt::format("must lie in {}{:g}, {:g}{}", lo_open ? '(' : '[', lo, hi, hi_open ? ')' : ']');
  }
  if (*note) out += fmt::format("{}({})", out.empty() ? "" : " ", note);
  return out;
}

Range any(const char* note) { return Range{-INFINITY, INFINITY, false, false, note}; }
Range positive(const char* note) { return Range{0, INFINITY, true, false, note}; }
Range non_negative(const char* note) { return Range{0, INFINITY, false, false, note}; }
Range at_least(double n, const char* note) { return Range{n, INFINITY, false, false, note}; }
Range above(double x, const char* note) { return Range{x, INFINITY, true, false, note}; }
Range in(double lo, double hi, const char* brackets, const char* note) {
  return Range{lo, hi, brackets[0] == '(', brackets[1] == ')', note};
}

namespace {

// Keys that more than one stage kind (or a stage and a section) has: one range and doc line for all.
const Range kPressureRange = positive("Pa");
const char* const kPressureDoc =
    "target pressure P (Pa; shear: sigma_yy); compress: a list expands into a sweep, one stage per value";
const Range kMaxStepsRange = at_least(1);
const Range kSkinRange = in(0, 1, "(]", "fraction of the largest diameter");
const char* const kMethodDoc =
    "how the stage equilibrates: damped dynamics, local (Cundall) damping or FIRE (docs/relaxation.md)";
const char* const kMaxStepsDoc = "step budget (triaxial: per level); an exhausted budget ends the stage unmet";
const char* const kModuliTangentialDoc =
    "tangential stiffness K_T in the stage's moduli: auto (with friction), on (frictionless too), off (central)";

}  // namespace

const std::vector<Field<SampleParams>>& sample_fields() {
  using S = SampleParams;
  static const std::vector<Field<S>> f = {
      {"from", &S::from, any(), "a state file to start from instead of a gas"},
      {"replicate", &S::replicate, in(1, 64, "[]"), "with `from`: tile the state n x n x n times"},
      {"particles", &S::particles, in(0, kMaxParticles, "[]", "at most 10^8 beads"), "number of spheres of the gas (at least 2)"},
      {"diameter", &S::diameter, positive("m"), "mean diameter a (m)"},
      {"polydispersity", &S::polydispersity, in(0, 0.5, "[)"), "relative half-width of the uniform diameters"},
      {"density", &S::density, positive("kg/m^3"), "bead mass density (kg/m^3)"},
      {"solid_fraction", &S::solid_fraction, in(0, 0.45, "(]", "random insertion of a gas"),
       "solid fraction of the initial gas"},
      {"velocity", &S::velocity, non_negative("m/s"), "RMS of the random initial velocities per component (m/s)"},
      {"seed", &S::seed, any(), "seed of the portable random generator"},
  };
  return f;
}

const std::vector<Field<MaterialParams>>& material_fields() {
  using S = MaterialParams;
  static const std::vector<Field<S>> f = {
      {"young_modulus", &S::young_modulus, positive("Pa"), "Young's modulus E (Pa)"},
      {"poisson_ratio", &S::poisson_ratio, in(-1, 0.5, "()"), "Poisson's ratio"},
      {"damping_ratio", &S::damping_ratio, in(0, 2, "[]"), "normal viscous damping, a fraction of critical"},
      {"friction", &S::friction, non_negative(), "Coulomb friction coefficient (0: frictionless engine)"},
  };
  return f;
}

const std::vector<Field<NumericsParams>>& numerics_fields() {
  using S = NumericsParams;
  static const std::vector<Field<S>> f = {
      {"time_step_factor", &S::time_step_factor, in(0, 2, "(]", "units of 1/omega_max"),
       "dt = factor / omega of the stiffest contact"},
      {"skin", &S::skin, kSkinRange, "Verlet skin / largest diameter"},
      {"cell_mass_factor", &S::cell_mass_factor, positive(), "inertia of each cell edge / total particle mass"},
      {"cell_damping", &S::cell_damping, non_negative(), "cell damping, a fraction of critical"},
      {"max_inertia_number", &S::max_inertia_number, positive(), "caps the cell strain rate at I sqrt(a P / m)"},
      {"max_overlap", &S::max_overlap, in(0, 1, "()"), "blow-up guard: largest overlap / diameter allowed"},
      {"sort_interval", &S::sort_interval, non_negative("0: never sort"),
       "spatial sort of the particles every this many list builds"},
      {"backend", &S::backend, any(), "serial, openmp, cuda or default"},
  };
  return f;
}

const std::vector<Field<FireSceneParams>>& fire_fields() {
  using S = FireSceneParams;
  static const std::vector<Field<S>> f = {
      {"dt_max", &S::dt_max, positive("units of the stable step dt0"), "largest FIRE step / dt0"},
      {"dt_min", &S::dt_min, positive("units of the stable step dt0"), "smallest FIRE step / dt0"},
      {"dt_start", &S::dt_start, positive("units of the stable step dt0"), "first FIRE step / dt0"},
      {"f_inc", &S::f_inc, above(1), "step growth per step once n_delay steps had F.v > 0"},
      {"f_dec", &S::f_dec, in(0, 1, "()"), "step shrink at a reset (F.v <= 0)"},
      {"alpha_start", &S::alpha_start, in(0, 1, "()"), "velocity mixing at a reset"},
      {"f_alpha", &S::f_alpha, in(0, 1, "(]"), "mixing decay per step once n_delay steps had F.v > 0"},
      {"n_delay", &S::n_delay, at_least(0), "steps with F.v > 0 before the step grows"},
      {"cell_mass", &S::cell_mass, positive("units of m_mean / N"), "inertia of each cell coordinate N a ln L"},
      {"handover", &S::handover, non_negative("0: FIRE from the first step"),
       "FIRE while the criterion with every tolerance times this holds, damped dynamics otherwise"},
      {"stall_steps", &S::stall_steps, non_negative("0: never"),
       "steps of FIRE without the worst criterion halving after which the equilibration goes on damped"},
  };
  return f;
}

const std::vector<Field<CundallSceneParams>>& cundall_fields() {
  using S = CundallSceneParams;
  static const std::vector<Field<S>> f = {
      {"damping", &S::damping, in(0, 1, "()"), "Cundall's alpha: -alpha |F_k| sgn(v_k) on every force component"},
      {"handover", &S::handover, non_negative("0: local damping from the first step"),
       "local damping while the criterion with every tolerance times this holds, damped dynamics otherwise"},
  };
  return f;
}

const std::vector<Field<EquilibriumParams>>& equilibrium_fields() {
  using S = EquilibriumParams;
  static const std::vector<Field<S>> f = {
      {"force_tolerance", &S::force_tolerance, positive(), "max net force <= tol a^2 P (torque: tol a^3 P)"},
      {"stress_tolerance", &S::stress_tolerance, positive(), "controlled stresses within tol P of their targets"},
      {"kinetic_tolerance", &S::kinetic_tolerance, positive(), "KE of loaded particles <= tol x elastic energy"},
      {"check_interval", &S::check_interval, at_least(1), "steps between checks (and time-step updates)"},
  };
  return f;
}

const std::vector<Field<OutputParams>>& output_fields() {
  using S = OutputParams;
  static const std::vector<Field<S>> f = {
      {"log_interval", &S::log_interval, at_least(1), "steps between rows of log.csv"},
      {"vtk_interval", &S::vtk_interval, non_negative(), "steps between VTK frames (0: final state only)"},
      {"progress_seconds", &S::progress_seconds, non_negative(), "seconds between progress lines (0: none)"},
      {"checkpoint_interval", &S::checkpoint_interval, non_negative(),
       "steps between updates of DIR/checkpoint.h5 (0: at the end only)"},
  };
  return f;
}

const std::vector<Field<StageParams>>& stage_fields() {
  using S = StageParams;
  static const std::vector<Field<S>> f = {
      {"name", &S::name, any(), "label in progress lines, summary and state file"},
      {"friction", &S::friction, non_negative(), "Coulomb friction from this stage on"},
      {"damping_ratio", &S::damping_ratio, in(0, 2, "[]"), "normal damping ratio from this stage on"},
      {"skin", &S::skin, kSkinRange, "Verlet skin / largest diameter from this stage on"},
      {"max_inertia_number", &S::max_inertia_number, positive(),
       "numerics.max_inertia_number from this stage on"},
      {"cell_mass_factor", &S::cell_mass_factor, positive(), "numerics.cell_mass_factor from this stage on"},
      {"save_state", &S::save_state, any(), "write DIR/states/NAME.h5 at the end of the stage"},
  };
  return f;
}

const std::vector<Field<CompressParams>>& kind_fields(const CompressParams*) {
  using S = CompressParams;
  static const std::vector<Field<S>> f = {
      {"pressure", &S::pressure, kPressureRange, kPressureDoc},
      {"max_steps", &S::max_steps, kMaxStepsRange, kMaxStepsDoc},
      {"method", &S::method, any(kMethodWords), kMethodDoc},
      {"moduli", &S::moduli, any(), "stiffness-matrix moduli (B, G, V_P, V_S) of the stage's final state"},
      {"moduli_tangential", &S::moduli_tangential, any(kTangentialWords), kModuliTangentialDoc},
      {"cell", &S::cell, any(kCellShapeWords),
       "box: the cell stays orthorhombic (its shear stresses not controlled); free: the shear stresses held at "
       "zero too, the cell tilts"},
  };
  return f;
}

const std::vector<Field<TriaxialParams>>& kind_fields(const TriaxialParams*) {
  using S = TriaxialParams;
  static const std::vector<Field<S>> f = {
      {"pressure", &S::pressure, kPressureRange, kPressureDoc},
      {"max_steps", &S::max_steps, kMaxStepsRange, kMaxStepsDoc},
      {"stress_step", &S::stress_step, in(0, 0.5, "()"), "sigma_3 rises by this fraction of P per level"},
      {"max_ratio", &S::max_ratio, above(1), "no level beyond this sigma_3 / sigma_1"},
      {"failure_strain", &S::failure_strain, in(0, 1, "[)", "0: none"),
       "a level fails once the axial strain eps_3 since the stage began exceeds this"},
      {"moduli", &S::moduli, any(), "stiffness-matrix moduli at every level"},
      {"moduli_tangential", &S::moduli_tangential, any(kTangentialWords), kModuliTangentialDoc},
      {"method", &S::method, any(kMethodWords), kMethodDoc},
  };
  return f;
}

const std::vector<Field<DilateParams>>& kind_fields(const DilateParams*) {
  using S = DilateParams;
  static const std::vector<Field<S>> f = {
      {"factor", &S::factor, in(1, 1.5, "()"), "scale factor of every coordinate and the cell"},
  };
  return f;
}

const std::vector<Field<ShakeParams>>& kind_fields(const ShakeParams*) {
  using S = ShakeParams;
  static const std::vector<Field<S>> f = {
      {"max_steps", &S::max_steps, kMaxStepsRange, kMaxStepsDoc},
      {"collisions_per_particle", &S::collisions_per_particle, positive(), "collision target per bead"},
      {"velocity", &S::velocity, positive("m/s"), "RMS random velocity per component (m/s)"},
  };
  return f;
}

const std::vector<Field<ShearParams>>& kind_fields(const ShearParams*) {
  using S = ShearParams;
  static const std::vector<Field<S>> f = {
      {"pressure", &S::pressure, kPressureRange, kPressureDoc},
      {"inertia_number", &S::inertia_number, in(0, 1, "(]"), "the shear rate as I = gamma_dot d sqrt(rho / P)"},
      {"strain", &S::strain, positive(), "the total shear strain gamma"},
      {"record_strain", &S::record_strain, positive(), "a row of DIR/shear.csv every this much gamma"},
      {"lateral", &S::lateral, any(kLateralWords),
       "sigma_xx and sigma_zz held at the pressure (stress) or Lx and Lz fixed (strain)"},
  };
  return f;
}

const std::vector<Field<StressPathParams>>& kind_fields(const StressPathParams*) {
  using S = StressPathParams;
  static const std::vector<Field<S>> f = {
      {"stresses", &S::stresses, any("a list of symmetric 3 x 3 arrays of numbers, Pa, compression > 0"),
       "the levels' target stress tensors (with increments: each level's increment)"},
      {"increments", &S::increments, any(), "each entry added to the previous target (the first to P I)"},
      {"fixed_strain", &S::fixed_strain, any(kComponentWords),
       "the components held at zero strain rate instead of at their target"},
      {"max_steps", &S::max_steps, kMaxStepsRange, kMaxStepsDoc},
      {"failure_strain", &S::failure_strain, in(0, 1, "[)", "0: none"),
       "a level fails once a cell edge has shortened by this fraction since the stage began"},
      {"method", &S::method, any(kMethodWords), kMethodDoc},
  };
  return f;
}

const char* const kTypeDoc = "the stage kind: compress, triaxial, dilate, shake, shear or stress_path";
const char* const kTypeError =
    "must be \"compress\", \"dilate\", \"shake\", \"shear\", \"stress_path\" or \"triaxial\"";

std::optional<StageKind> stage_kind(const std::string& name) {
  for (StageKind k : {StageKind::Compress, StageKind::Triaxial, StageKind::Dilate, StageKind::Shake,
                      StageKind::Shear, StageKind::StressPath})
    if (name == kind_name(k)) return k;
  return std::nullopt;
}

namespace {

template <class S>
KeyInfo info_of(const std::string& section, const Field<S>& f) {
  static const S defaults{};
  KeyInfo k{section, f.key, "", f.range.text(), "", "", f.doc};
  std::visit(
      [&](auto m) {
        using T = std::decay_t<decltype(defaults.*m)>;
        const T& v = defaults.*m;
        if constexpr (std::is_same_v<T, bool>) {
          k.type = "boolean", k.default_value = v ? "true" : "false";
        } else if constexpr (std::is_same_v<T, std::string>) {
          k.type = "string", k.default_value = v.empty() ? "(none)" : "\"" + v + "\"";
        } else if constexpr (IsWordKey<T>::value) {
          k.type = "string", k.default_value = std::string("\"") + WordKey<T>::word(v) + "\"";
        } else if constexpr (std::is_same_v<T, std::optional<double>>) {
          k.type = "number", k.default_value = "unchanged";
        } else if constexpr (std::is_same_v<T, std::vector<StressVoigt>>) {
          k.type = "array of 3 x 3 arrays of numbers", k.default_value = "(none)";
        } else if constexpr (std::is_same_v<T, CellComponents>) {
          k.type = "array of strings", k.default_value = "[]";
        } else if constexpr (std::is_floating_point_v<T>) {
          k.type = "number", k.default_value = fmt::format("{:g}", v);
        } else {
          k.type = "integer", k.default_value = fmt::format("{}", v);
        }
      },
      f.member);
  return k;
}

template <class S>
void append(std::vector<KeyInfo>& out, const std::string& section, const std::vector<Field<S>>& fields) {
  for (const auto& f : fields) out.push_back(info_of(section, f));
}

// A kind's rows, merged with the rows of the same key in other kinds ("compress, triaxial").
template <class P>
void append_kind(std::vector<KeyInfo>& out, StageKind kind) {
  for (const auto& f : kind_fields(static_cast<const P*>(nullptr))) {
    KeyInfo k = info_of("stages", f);
    auto same = std::find_if(out.begin(), out.end(), [&](const KeyInfo& o) { return o.section == "stages" && o.key == k.key; });
    if (same == out.end()) {
      k.kinds = kind_name(kind);
      out.push_back(k);
    } else {
      same->kinds += std::string(", ") + kind_name(kind);
    }
  }
}

}  // namespace

std::vector<KeyInfo> scene_keys() {
  std::vector<KeyInfo> out = {{"", "name", "string", "", "\"scene\"", "", "used in progress lines and the summary"}};
  append(out, "sample", sample_fields());
  append(out, "material", material_fields());
  append(out, "numerics", numerics_fields());
  append(out, "fire", fire_fields());
  append(out, "cundall", cundall_fields());
  append(out, "equilibrium", equilibrium_fields());
  append(out, "output", output_fields());
  out.push_back({"stages", "type", "string", "compress, triaxial, dilate, shake, shear, stress_path", "\"compress\"",
                 "", kTypeDoc});
  append(out, "stages", stage_fields());
  append_kind<CompressParams>(out, StageKind::Compress);
  append_kind<TriaxialParams>(out, StageKind::Triaxial);
  append_kind<DilateParams>(out, StageKind::Dilate);
  append_kind<ShakeParams>(out, StageKind::Shake);
  append_kind<ShearParams>(out, StageKind::Shear);
  append_kind<StressPathParams>(out, StageKind::StressPath);
  return out;
}

}  // namespace gs::schema
