// Engine implementation: one class template per (execution space, contact law), instantiated for every
// backend the Kokkos install enables. All device work is here and in the headers beside it.
#include <Kokkos_Core.hpp>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "grainstate/kernels/contact_forces.hpp"
#include "grainstate/kernels/engine.hpp"
#include "grainstate/kernels/integrator.hpp"
#include "grainstate/kernels/neighbor_list.hpp"
#include "grainstate/kernels/particles.hpp"

namespace gs {
// A named namespace and public members: CUDA's extended lambdas may not live in anonymous namespaces or
// private member functions.
namespace detail {

Vec3 to_vec3(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }

template <class Law>
Law make_law(const MaterialParams& m);

template <>
FrictionlessHertz make_law<FrictionlessHertz>(const MaterialParams& m) {
  return FrictionlessHertz{HertzNormal{contact::effective_young(m)}, ViscousDamping{m.damping_ratio}, NoFriction{}};
}

template <>
FrictionalHertzMindlin make_law<FrictionalHertzMindlin>(const MaterialParams& m) {
  return FrictionalHertzMindlin{HertzNormal{contact::effective_young(m)}, ViscousDamping{m.damping_ratio},
                                MindlinTangential{contact::effective_shear(m), m.friction}};
}

template <class Space, class Law>
class EngineImpl final : public Engine {
  using memory_space = typename Space::memory_space;
  using Particles = ParticleViews<Space>;
  using Vectors = typename Particles::Vectors;
  using Scalars = typename Particles::Scalars;
  using IntView = typename NeighborList<Space>::IntView;
  using History = TangentialHistory<memory_space>;
  using Output = SlotOutput<memory_space, Law::has_friction>;
  // what the time-step kernels take (rows.hpp): the same memory, strides known at compile time
  using VRows = Rows<3>;
  using PRows = Rows<4>;  // x | radius, v | mass
  using OutputRows = SlotRows<Output::kWidth>;
  static constexpr bool kFriction = Law::has_friction;
  // how the slots' forces reach the particles (contact_forces.hpp): frictional on one thread, scatter; else
  // slot rows and a gather
  static constexpr bool kScatter = force_sum_for<Space, Law>() == ForceSum::Scatter;
  using Sink = std::conditional_t<kScatter, ParticleSums<kFriction>, OutputRows>;
  // list slots per work item of the pair loop: a vectorised loop on host backends, one slot per GPU thread
  static constexpr int kChunk = std::is_same<memory_space, Kokkos::HostSpace>::value ? 256 : 1;
  // particles per work item of the integrator's reductions (reducers.hpp, Chunked)
  static constexpr int kParticleChunk = std::is_same<memory_space, Kokkos::HostSpace>::value ? 128 : 1;

 public:
  EngineImpl(const State& s, const std::vector<Contact>* history, const EngineConfig& c, const std::string& name)
      : name_(name), config_(c), law_(make_law<Law>(c.material)) {
    particles_.upload(s.particles, kFriction);
    cell_.L = to_vec3(s.cell.length);
    cell_.rate = to_vec3(s.cell.rate);
    report_.step = s.step;
    report_.time = s.time;
    report_.dt = c.time_step;
    double rmax = 0;
    for (double r : s.particles.radius) rmax = r > rmax ? r : rmax;
    contact_range_ = 2.0 * rmax;
    rebuild();
    if constexpr (kFriction)
      if (history) seed_history(*history);
    compute_forces<true>();
    kick(0.0);
  }

  // Restart: every View as it was, no force evaluation (forces, torques and reductions are restored).
  EngineImpl(const EngineCheckpoint& ck, const EngineConfig& c, const std::string& name)
      : name_(name), config_(c), law_(make_law<Law>(c.material)) {
    if (kFriction != !ck.torque.empty())
      throw std::runtime_error("checkpoint and engine disagree on the contact model (frictional or not)");
    particles_.upload(ck.state.particles, kFriction);
    cell_.L = to_vec3(ck.state.cell.length);
    cell_.rate = to_vec3(ck.state.cell.rate);
    contact_range_ = ck.contact_range;
    upload_vectors(particles_.f, ck.force);
    if constexpr (kFriction) upload_vectors(particles_.torque, ck.torque);
    neighbors_.restore(ck.offsets, ck.neighbors, ck.reduced_at_build, to_vec3(ck.length_at_build), ck.builds,
                       ck.cutoff, ck.skin);
    size_slot_output();
    if constexpr (kFriction) {
      const std::size_t slots = ck.neighbors.size();
      if (ck.history_force.size() != slots || ck.history_overlap.size() != slots)
        throw std::runtime_error("checkpoint history does not match its neighbour list");
      history_ = History::allocate(slots);
      upload_vectors(history_.force, ck.history_force);
      auto ho = Kokkos::create_mirror_view(history_.overlap);
      for (std::size_t k = 0; k < slots; ++k) ho(k) = ck.history_overlap[k];
      Kokkos::deep_copy(history_.overlap, ho);
    }
    std::vector<double> sc = ck.scalars;
    if (sc.size() != scalar_fields(nullptr))
      throw std::runtime_error("checkpoint scalars have the wrong length (written by another version?)");
    scalar_fields(&sc);
  }

  // The step report and the contact virial as one list of doubles: out == nullptr counts them; a list of the
  // right length is read into the fields when `restore`, else the fields are appended to it.
  std::size_t scalar_fields(std::vector<double>* io, bool restore = true) {
    std::vector<double*> f = {&report_.time, &report_.dt, &report_.kinetic_energy, &report_.loaded_kinetic_energy,
                              &report_.rotational_energy, &report_.elastic_energy, &report_.dissipated_energy,
                              &report_.friction_work, &report_.tangential_energy, &report_.stiffness_loss,
                              &report_.max_force, &report_.max_torque,
                              &report_.max_overlap_ratio, &report_.max_contact_frequency, &report_.affine_modulus,
                              &report_.mean_mobilised_friction};
    for (auto& v : report_.stress) f.push_back(&v);
    for (auto& v : contact_virial_) f.push_back(&v);
    const std::size_t n_ints = 5;
    if (!io) return f.size() + n_ints;
    if (restore) {
      for (std::size_t k = 0; k < f.size(); ++k) *f[k] = (*io)[k];
      report_.step = static_cast<std::int64_t>((*io)[f.size()]);
      report_.contacts = static_cast<int>((*io)[f.size() + 1]);
      report_.rebuilds = static_cast<int>((*io)[f.size() + 2]);
      report_.sliding_contacts = static_cast<int>((*io)[f.size() + 3]);
      report_.collisions = static_cast<std::int64_t>((*io)[f.size() + 4]);
      for (int a = 0; a < 3; ++a) {
        report_.length[a] = cell_.L[a];
        report_.rate[a] = cell_.rate[a];
      }
      report_.finite = true;
    } else {
      for (double* v : f) io->push_back(*v);
      for (double v : {static_cast<double>(report_.step), static_cast<double>(report_.contacts),
                       static_cast<double>(report_.rebuilds), static_cast<double>(report_.sliding_contacts),
                       static_cast<double>(report_.collisions)})
        io->push_back(v);
    }
    return f.size() + n_ints;
  }

  EngineCheckpoint checkpoint() const override {
    EngineCheckpoint ck;
    particles_.download(ck.state.particles);  // unwrapped, as on the device
    for (int a = 0; a < 3; ++a) {
      ck.state.cell.length[a] = cell_.L[a];
      ck.state.cell.rate[a] = cell_.rate[a];
      ck.length_at_build[a] = neighbors_.lengths_at_build()[a];
    }
    ck.state.time = report_.time;
    ck.state.step = report_.step;
    ck.force = download_vectors(particles_.f, particles_.size());
    if constexpr (kFriction) ck.torque = download_vectors(particles_.torque, particles_.size());
    auto ho = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), neighbors_.offsets);
    ck.offsets.assign(ho.data(), ho.data() + ho.extent(0));
    const int total = ck.offsets.empty() ? 0 : ck.offsets.back();
    auto hn = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), neighbors_.neighbors);
    ck.neighbors.assign(hn.data(), hn.data() + total);
    ck.reduced_at_build = download_vectors(neighbors_.reduced_at_build(), particles_.size());
    ck.builds = neighbors_.builds;
    ck.cutoff = neighbors_.cutoff;
    ck.skin = neighbors_.skin;
    ck.contact_range = contact_range_;
    if constexpr (kFriction) {
      ck.history_force = download_vectors(history_.force, total);
      auto hh = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), history_.overlap);
      ck.history_overlap.assign(hh.data(), hh.data() + total);
    }
    const_cast<EngineImpl*>(this)->scalar_fields(&ck.scalars, false);
    return ck;
  }

  template <class V>
  static std::vector<Vec3d> download_vectors(const V& v, int n) {
    auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), v);
    std::vector<Vec3d> out(n);
    for (int i = 0; i < n; ++i)
      for (int a = 0; a < 3; ++a) out[i][a] = h(i, a);
    return out;
  }
  template <class V>
  static void upload_vectors(const V& v, const std::vector<Vec3d>& in) {
    auto h = Kokkos::create_mirror_view(v);
    for (std::size_t i = 0; i < in.size() && i < v.extent(0); ++i)
      for (int a = 0; a < 3; ++a) h(i, a) = in[i][a];
    Kokkos::deep_copy(v, h);
  }

  std::string backend() const override { return name_; }
  bool frictional() const override { return kFriction; }
  int concurrency() const override { return Space().concurrency(); }
  const StepReport& report() const override { return report_; }
  void set_cell_control(const CellControl& c) override { config_.cell = c; }
  void set_time_step(double dt) override { report_.dt = dt; }
  void set_material(const MaterialParams& m) override {
    config_.material = m;
    law_ = make_law<Law>(m);
  }

  void rebuild_neighbors() override { rebuild(); }

  const StepReport& advance(std::int64_t n) override {
    // the snapshot diagnostics of the pair loop (energies, extremes, counts) on the last step only
    for (std::int64_t k = 0; k < n; ++k) {
      step(k + 1 == n);
      if (!report_.finite) break;
    }
    return report_;
  }

  State state() const override {
    State s;
    particles_.download(s.particles);
    // wrap positions on the way out (the device copy is wrapped at the next list build)
    for (auto& p : s.particles.position)
      for (int a = 0; a < 3; ++a) p[a] -= cell_.L[a] * std::floor(p[a] / cell_.L[a]);
    for (int a = 0; a < 3; ++a) {
      s.cell.length[a] = cell_.L[a];
      s.cell.rate[a] = cell_.rate[a];
    }
    s.time = report_.time;
    s.step = report_.step;
    return s;
  }

  Snapshot snapshot() const override {
    Snapshot snap;
    snap.state = state();
    auto hf = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), particles_.f);
    snap.force.resize(particles_.size());
    for (int i = 0; i < particles_.size(); ++i)
      for (int a = 0; a < 3; ++a) snap.force[i][a] = hf(i, a);
    snap.contacts = extract_contacts();
    return snap;
  }

  std::size_t device_bytes() const override {
    auto bytes = [](const auto& v) { return v.span() * sizeof(typename std::decay_t<decltype(v)>::value_type); };
    const auto& p = particles_;
    std::size_t b = bytes(p.x) + bytes(p.v) + bytes(p.f) + bytes(p.radius) + bytes(p.mass) + bytes(p.id);
    b += bytes(p.omega) + bytes(p.torque) + bytes(history_.force) + bytes(history_.overlap);
    b += bytes(output_.slot);
    return b + neighbors_.bytes();
  }
  double neighbor_seconds() const override { return neighbor_seconds_; }

 public:  // (implementation class; see the namespace comment)
  void rebuild() {
    Kokkos::Timer t;
    if constexpr (kFriction) {
      // keep the old rows and their history, build, then carry the history over by partner (rows are
      // sorted by partner index, so matching is a merge)
      IntView old_offsets, old_neighbors;
      if (neighbors_.builds > 0) {
        old_offsets = IntView("gs::history::old_offsets", neighbors_.offsets.extent(0));
        old_neighbors = IntView("gs::history::old_neighbors", neighbors_.neighbors.extent(0));
        Kokkos::deep_copy(old_offsets, neighbors_.offsets);
        Kokkos::deep_copy(old_neighbors, neighbors_.neighbors);
      }
      const History old = history_;
      neighbors_.build(particles_.x, cell_, contact_range_, config_.skin);
      const IntView perm = sort_due() ? sort_particles() : IntView();
      const int slots = static_cast<int>(neighbors_.neighbors.extent(0));
      history_ = History::allocate(slots);
      if (old_offsets.extent(0) > 0) {
        if (perm.extent(0) > 0) carry_history_permuted(old, old_offsets, old_neighbors, perm);
        else carry_history(old, old_offsets, old_neighbors);
      }
    } else {
      neighbors_.build(particles_.x, cell_, contact_range_, config_.skin);
      if (sort_due()) sort_particles();
    }
    size_slot_output();
    neighbor_seconds_ += t.seconds();
    report_.rebuilds = neighbors_.builds;
  }

  void size_slot_output() {
    if constexpr (kScatter) return;  // no slot rows
    const std::size_t cap = neighbors_.neighbors.extent(0);
    if (output_.slot.extent(0) >= cap) return;
    output_.slot = decltype(output_.slot)("gs::slots::output", cap);
  }

  // Tangential forces of a state file's contacts (pairs i < j by index) into the list slots they occupy.
  void seed_history(const std::vector<Contact>& contacts) {
    auto offs = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), neighbors_.offsets);
    auto neigh = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), neighbors_.neighbors);
    auto hf = Kokkos::create_mirror_view(history_.force);
    auto ho = Kokkos::create_mirror_view(history_.overlap);
    Kokkos::deep_copy(hf, 0.0);
    Kokkos::deep_copy(ho, 0.0);
    const int n = particles_.size();
    for (const auto& c : contacts) {
      if (c.i < 0 || c.j <= c.i || c.j >= n)
        throw std::runtime_error("contact history names a pair outside the sample or not ordered i < j");
      const int* first = neigh.data() + offs(c.i);
      const int* last = neigh.data() + offs(c.i + 1);
      const int* at = std::lower_bound(first, last, c.j);  // rows are sorted by partner
      if (at == last || *at != c.j) continue;              // no longer within the list's range
      const int k = static_cast<int>(at - neigh.data());
      for (int a = 0; a < 3; ++a) hf(k, a) = c.tangential_force[a];
      ho(k) = c.overlap;
    }
    Kokkos::deep_copy(history_.force, hf);
    Kokkos::deep_copy(history_.overlap, ho);
  }

  // Never at the first build: until then particle indices are the caller's, in which a state's contact list
  // seeds the history and snapshots of the starting configuration are read.
  bool sort_due() const {
    return config_.sort_interval > 0 && neighbors_.builds > 1 && neighbors_.builds % config_.sort_interval == 0;
  }

  // Reorders the particles in the bin order of the list just built, then builds the list again in the new
  // indices; returns the permutation (new i = old perm(i)).
  IntView sort_particles() {
    IntView perm("gs::sort::perm", particles_.size());
    Kokkos::deep_copy(perm, Kokkos::subview(neighbors_.bin_order(), std::make_pair(0, particles_.size())));
    particles_.permute(perm);
    --neighbors_.builds;  // one logical rebuild
    neighbors_.build(particles_.x, cell_, contact_range_, config_.skin);
    return perm;
  }

  // History carry-over across a sort: new pair (i, j) was old pair (perm(i), perm(j)), stored under the smaller
  // old index; when that was j's, the stored force (on the partner from the owner) changes sign.
  void carry_history_permuted(const History& old, const IntView& oo, const IntView& on, const IntView& perm) {
    const History now = history_;
    const auto no = neighbors_.offsets;
    const auto nn = neighbors_.neighbors;
    Kokkos::parallel_for("grainstate::history::carry_sorted", Kokkos::RangePolicy<Space>(0, particles_.size()),
                         KOKKOS_LAMBDA(int i) {
                           for (int k = no(i); k < no(i + 1); ++k) {
                             const int a = perm(i), b = perm(nn(k));
                             const int owner = a < b ? a : b, partner = a < b ? b : a;
                             const double sign = a < b ? 1.0 : -1.0;
                             int lo = oo(owner), hi = oo(owner + 1);  // rows are sorted by partner
                             while (lo < hi) {
                               const int mid = (lo + hi) / 2;
                               if (on(mid) < partner) lo = mid + 1;
                               else hi = mid;
                             }
                             if (lo < oo(owner + 1) && on(lo) == partner) {
                               for (int c = 0; c < 3; ++c) now.force(k, c) = sign * old.force(lo, c);
                               now.overlap(k) = old.overlap(lo);
                             }
                           }
                         });
  }

  void carry_history(const History& old, const IntView& oo, const IntView& on) {
    const History now = history_;
    const auto no = neighbors_.offsets;
    const auto nn = neighbors_.neighbors;
    Kokkos::parallel_for("grainstate::history::carry", Kokkos::RangePolicy<Space>(0, particles_.size()),
                         KOKKOS_LAMBDA(int i) {
                           int a = oo(i);
                           const int ae = oo(i + 1);
                           for (int k = no(i); k < no(i + 1); ++k) {
                             const int j = nn(k);
                             while (a < ae && on(a) < j) ++a;
                             if (a < ae && on(a) == j) {
                               for (int c = 0; c < 3; ++c) now.force(k, c) = old.force(a, c);
                               now.overlap(k) = old.overlap(a);
                             }
                           }
                         });
  }

  // Cell dynamics (host scalars only), then the device half kick + drift + remap.
  void step(bool full) {
    const double dt = report_.dt;
    const double V = cell_.volume();
    Vec3 Lnew = cell_.L, rate = cell_.rate;
    double Ln[3], rt[3];
    for (int a = 0; a < 3; ++a) {
      const auto& ax = config_.cell.axis[a];
      double r = rate[a];
      if (ax.mode == AxisControl::Mode::Stress) {
        const double area = V / cell_.L[a];
        const double M = config_.cell.mass;
        const double k = V * report_.affine_modulus / (cell_.L[a] * cell_.L[a]);
        const double eta = 2.0 * config_.cell.damping * std::sqrt(k * M);
        // semi-implicit in the damping term: stable for any eta
        const double ldot = (r * cell_.L[a] + dt * area * (report_.stress[a] - ax.value) / M) / (1.0 + dt * eta / M);
        r = ldot / cell_.L[a];
        const double cap = config_.cell.max_strain_rate;
        r = r > cap ? cap : (r < -cap ? -cap : r);
      } else {
        r = -ax.value;
      }
      rt[a] = r;
      Ln[a] = cell_.L[a] * (1.0 + r * dt);
    }
    Lnew = {Ln[0], Ln[1], Ln[2]};
    rate = {rt[0], rt[1], rt[2]};
    const Vec3 scale = {Lnew.x / cell_.L.x, Lnew.y / cell_.L.y, Lnew.z / cell_.L.z};
    cell_.L = Lnew;
    cell_.rate = rate;

    double max_d2 = 0;
    using Half = KickDrift<PRows, VRows, Scalars, kFriction>;
    const int n = particles_.size();
    const VRows f = rows_of<3>(particles_.f), torque = rows_of<3>(particles_.torque);
    const Half half{rows_of<4>(particles_.x), rows_of<4>(particles_.v), f, particles_.mass,
                    rows_of<3>(neighbors_.reduced_at_build()), scale, cell_.L, dt, rows_of<3>(particles_.omega),
                    torque, particles_.radius};
    if constexpr (kScatter) {  // the pair loop adds into f and torque: clear them once used
      using Drift = Chunked<Fused<Half, ClearSums<VRows, kFriction>, double>, double, kParticleChunk>;
      reduce_items<Space>("grainstate::integrate::kick_drift", Drift::work_items(n),
                          Drift{{half, {f, torque}}, n}, max_d2, drift_partials_);
    } else {
      using Drift = Chunked<Half, double, kParticleChunk>;
      reduce_items<Space>("grainstate::integrate::kick_drift", Drift::work_items(n), Drift{half, n}, max_d2,
                          drift_partials_);
    }
    max_d2 = max_d2 > 0.0 ? max_d2 : 0.0;
    if (neighbors_.needs_rebuild(std::sqrt(max_d2), cell_)) rebuild();
    if (full) compute_forces<true>();
    else compute_forces<false>();
    kick(dt);
    report_.step += 1;
    report_.time += dt;
  }

  template <bool Full>
  void compute_forces() {
    Kokkos::Profiling::pushRegion("grainstate::contacts");
    const int slots = neighbors_.slots;
    PairStats stats;
    using Kernel = PairForces<Law, PRows, VRows, Scalars, IntView, HistoryColumns, Sink, Full, kChunk>;
    reduce_items<Space>(kFriction ? "grainstate::contacts::hertz_mindlin" : "grainstate::contacts::hertz",
                        (slots + kChunk - 1) / kChunk,
                        Kernel{law_, cell_, rows_of<4>(particles_.x), rows_of<4>(particles_.v),
                               rows_of<3>(particles_.omega), particles_.radius, particles_.mass, neighbors_.owner,
                               neighbors_.neighbors, columns_of(history_), sink(), report_.dt, slots},
                        stats, pair_partials_);
    if constexpr (kFriction) {
      report_.friction_work += stats.sum[kFrictionWork];
      report_.stiffness_loss += stats.sum[kStiffnessLoss];
      report_.collisions += static_cast<std::int64_t>(stats.sum[kNewContacts]);
      if constexpr (Full) {
        report_.sliding_contacts = static_cast<int>(stats.sum[kSliding]);
        report_.mean_mobilised_friction =
            stats.sum[kContacts] > 0 ? stats.sum[kMobilised] / stats.sum[kContacts] : 0.0;
        report_.tangential_energy = stats.sum[kTangentialEnergy];
      }
    }
    Kokkos::Profiling::popRegion();
    for (int k = 0; k < 6; ++k) contact_virial_[k] = stats.sum[k];
    report_.dissipated_energy += stats.sum[kDampingPower] * report_.dt;
    if constexpr (Full) {
      // (the cell damping uses affine_modulus between full evaluations: at most one advance() old)
      report_.elastic_energy = stats.sum[kElastic];
      report_.affine_modulus = stats.sum[kStiffnessVirial] / (5.0 * cell_.volume());
      report_.contacts = static_cast<int>(stats.sum[kContacts]);
      report_.max_overlap_ratio = stats.max[kOverlapRatio] > 0 ? stats.max[kOverlapRatio] : 0.0;
      report_.max_contact_frequency = stats.max[kFrequency2] > 0 ? std::sqrt(stats.max[kFrequency2]) : 0.0;
    }
  }

  Sink sink() const {
    if constexpr (kScatter) return {rows_of<3>(particles_.f), rows_of<3>(particles_.torque)};
    else return rows_of(output_);
  }

  void kick(double dt) {
    KickStats stats;
    using Half = Kick<PRows, VRows, Scalars, kFriction>;
    const int n = particles_.size();
    const VRows f = rows_of<3>(particles_.f), torque = rows_of<3>(particles_.torque);
    const Half half{rows_of<4>(particles_.v), f, particles_.mass, dt, rows_of<3>(particles_.omega), torque,
                    particles_.radius};
    if constexpr (kScatter) {  // the sums are in f and torque already
      using Finish = ScaleCouples<VRows, Scalars, kFriction>;
      using Pass = Chunked<Fused<Finish, Half, KickStats>, KickStats, kParticleChunk>;
      reduce_items<Space>("grainstate::integrate::gather_kick", Pass::work_items(n),
                          Pass{{Finish{torque, particles_.radius}, half}, n}, stats, kick_partials_);
    } else {
      using Gather = GatherForces<VRows, Scalars, IntView, OutputRows, kFriction>;
      using Pass = Chunked<Fused<Gather, Half, KickStats>, KickStats, kParticleChunk>;
      reduce_items<Space>("grainstate::integrate::gather_kick", Pass::work_items(n),
                          Pass{{Gather{f, torque, particles_.radius, neighbors_.offsets, neighbors_.in_offsets,
                                       neighbors_.in_slots, rows_of(output_)},
                                half},
                               n},
                          stats, kick_partials_);
    }
    const double V = cell_.volume();
    double ke = 0;
    for (int k = 0; k < 6; ++k) report_.stress[k] = (contact_virial_[k] + stats.sum[k]) / V;
    for (int k = 0; k < 3; ++k) ke += 0.5 * stats.sum[k];
    report_.kinetic_energy = ke;
    report_.loaded_kinetic_energy = stats.sum[kLoadedKinetic];
    report_.max_force = std::sqrt(stats.max[kForce2] > 0 ? stats.max[kForce2] : 0.0);
    if constexpr (kFriction) {
      report_.rotational_energy = stats.sum[kRotational];
      report_.max_torque = std::sqrt(stats.max[kTorque2] > 0 ? stats.max[kTorque2] : 0.0);
    }
    for (int a = 0; a < 3; ++a) {
      report_.length[a] = cell_.L[a];
      report_.rate[a] = cell_.rate[a];
    }
    bool finite = stats.max[kNonFinite] <= 0.0 && std::isfinite(ke);
    for (double s : report_.stress) finite = finite && std::isfinite(s);
    report_.finite = finite;
  }

  std::vector<Contact> extract_contacts() const {
    const int n = particles_.size();
    IntView count("gs::contacts::count", n + 1);
    auto x = particles_.x;
    auto v = particles_.v;
    auto r = particles_.radius;
    auto m = particles_.mass;
    auto offs = neighbors_.offsets;
    auto neigh = neighbors_.neighbors;
    const Cell cell = cell_;
    const Law law = law_;
    using Range = Kokkos::RangePolicy<Space>;
    Kokkos::parallel_for("grainstate::contacts::count", Range(0, n), KOKKOS_LAMBDA(int i) {
      int c = 0;
      PairState<double> p;
      for (int k = offs(i); k < offs(i + 1); ++k) c += touching_pair(cell, x, v, r, m, i, neigh(k), p) ? 1 : 0;
      count(i) = c;
    });
    exclusive_scan<Space>("grainstate::contacts::scan", count, count, n);
    int total = 0;
    Kokkos::deep_copy(total, Kokkos::subview(count, n));
    Kokkos::View<int* [2], memory_space> pairs("gs::contacts::pairs", total);
    Kokkos::View<double* [9], memory_space> data("gs::contacts::data", total);
    const History hist = history_;
    constexpr bool friction = kFriction;
    Kokkos::parallel_for("grainstate::contacts::fill", Range(0, n), KOKKOS_LAMBDA(int i) {
      int c = count(i);
      PairState<double> p;
      for (int k = offs(i); k < offs(i + 1); ++k) {
        const int j = neigh(k);
        if (!touching_pair(cell, x, v, r, m, i, j, p)) continue;
        pairs(c, 0) = i;
        pairs(c, 1) = j;
        data(c, 0) = p.geometry.overlap;
        data(c, 1) = law.normal_force(p.geometry).force;
        data(c, 2) = p.branch.x;
        data(c, 3) = p.branch.y;
        data(c, 4) = p.branch.z;
        for (int a = 0; a < 3; ++a) data(c, 5 + a) = friction ? hist.force(k, a) : 0.0;
        data(c, 8) = friction ? law.friction_limit(p.geometry) : 0.0;
        ++c;
      }
    });
    auto hp = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), pairs);
    auto hd = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), data);
    std::vector<Contact> out(total);
    for (int c = 0; c < total; ++c) {
      out[c].i = hp(c, 0);
      out[c].j = hp(c, 1);
      out[c].overlap = hd(c, 0);
      out[c].normal_force = hd(c, 1);
      out[c].branch = {hd(c, 2), hd(c, 3), hd(c, 4)};
      out[c].tangential_force = {hd(c, 5), hd(c, 6), hd(c, 7)};
      const double ft = std::sqrt(hd(c, 5) * hd(c, 5) + hd(c, 6) * hd(c, 6) + hd(c, 7) * hd(c, 7));
      out[c].sliding = kFriction && ft >= hd(c, 8) * (1.0 - 1e-9) && ft > 0;
    }
    return out;
  }

  std::string name_;
  EngineConfig config_;
  Law law_;
  Particles particles_;
  NeighborList<Space> neighbors_{kScatter ? IncomingSlots::Skip : IncomingSlots::Index};
  History history_;
  Output output_;
  // per-work-item values of the time step's reductions (reducers.hpp, reduce_items)
  PartialValues<double> drift_partials_;
  PartialValues<PairStats> pair_partials_;
  PartialValues<KickStats> kick_partials_;
  Cell cell_{};
  double contact_range_ = 0;
  double contact_virial_[6] = {0, 0, 0, 0, 0, 0};
  double neighbor_seconds_ = 0;
  StepReport report_;
};

template <class Space, class... Source>
std::unique_ptr<Engine> make_for_space(const EngineConfig& c, const std::string& name, const Source&... s) {
  const bool frictional = c.model == ContactModel::Frictional ||
                          (c.model == ContactModel::Auto && c.material.friction > 0.0);
  if (!frictional && c.material.friction > 0.0)
    throw std::runtime_error("friction > 0 requested with the frictionless contact model");
  if (frictional) return std::make_unique<EngineImpl<Space, FrictionalHertzMindlin>>(s..., c, name);
  return std::make_unique<EngineImpl<Space, FrictionlessHertz>>(s..., c, name);
}

}  // namespace detail

std::vector<std::string> available_backends() {
  std::vector<std::string> b;
#ifdef KOKKOS_ENABLE_SERIAL
  b.push_back("serial");
#endif
#ifdef KOKKOS_ENABLE_OPENMP
  b.push_back("openmp");
#endif
#ifdef KOKKOS_ENABLE_CUDA
  b.push_back("cuda");
#endif
  return b;
}

namespace detail {
template <class... Source>
std::unique_ptr<Engine> make_engine_from(const EngineConfig& c, const Source&... s) {
  if (!(c.time_step > 0)) throw std::runtime_error("time step must be positive");
  std::string b = c.backend;
  if (b == "default") b = available_backends().back();
#ifdef KOKKOS_ENABLE_SERIAL
  if (b == "serial") return make_for_space<Kokkos::Serial>(c, b, s...);
#endif
#ifdef KOKKOS_ENABLE_OPENMP
  if (b == "openmp") return make_for_space<Kokkos::OpenMP>(c, b, s...);
#endif
#ifdef KOKKOS_ENABLE_CUDA
  if (b == "cuda") return make_for_space<Kokkos::Cuda>(c, b, s...);
#endif
  std::string list;
  for (const auto& n : available_backends()) list += " " + n;
  throw std::runtime_error("backend '" + c.backend + "' is not available in this Kokkos build (available:" + list +
                           ")");
}
}  // namespace detail

std::unique_ptr<Engine> make_engine(const State& s, const EngineConfig& c) {
  if (s.particles.size() == 0) throw std::runtime_error("the sample has no particles");
  return detail::make_engine_from(c, s, static_cast<const std::vector<Contact>*>(nullptr));
}

std::unique_ptr<Engine> make_engine(const State& s, const EngineConfig& c, const std::vector<Contact>& history) {
  if (s.particles.size() == 0) throw std::runtime_error("the sample has no particles");
  return detail::make_engine_from(c, s, &history);
}

std::unique_ptr<Engine> make_engine(const EngineCheckpoint& ck, const EngineConfig& c) {
  if (ck.state.particles.size() == 0) throw std::runtime_error("the checkpoint has no particles");
  EngineConfig cc = c;
  cc.model = ck.torque.empty() ? ContactModel::Frictionless : ContactModel::Frictional;
  if (cc.model == ContactModel::Frictionless && cc.material.friction > 0)
    throw std::runtime_error("the checkpoint was written by a frictionless engine; it cannot continue with friction");
  return detail::make_engine_from(cc, ck);
}

}  // namespace gs
