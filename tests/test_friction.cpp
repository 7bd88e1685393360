// The frictional contact model: Mindlin tangential stiffness, Coulomb cap, Elata-Berryman correction,
// rolling, the mu = 0 limit, and contact history across neighbour-list rebuilds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "grainstate/analysis/measurements.hpp"
#include "grainstate/initial.hpp"
#include "grainstate/kernels/contact_law.hpp"
#include "grainstate/kernels/engine.hpp"
#include "testing_samples.hpp"

namespace {

using gs::testing::kDensity;
using gs::testing::kDiameter;
using gs::testing::kPoisson;
using gs::testing::kYoung;
using gs::testing::squeezed_gas;

gs::MindlinTangential mindlin(double mu, bool eb = true) {
  const double g = kYoung / (2 * (1 + kPoisson));
  return {g / (2 * (2 - kPoisson)), mu, eb};
}
const double kEStar = kYoung / (2 * (1 - kPoisson * kPoisson));
gs::PairGeometry geom(double h) { return {h, std::sqrt(kDiameter / 4 * h), 1e-6, 0.0}; }
double hertz(double h) { return gs::HertzNormal{kEStar}.force(geom(h)); }

TEST(Mindlin, StiffnessRatioMatchesTheFormula) {
  const auto t = mindlin(0.3);
  for (double h : {1e-8, 1e-6}) {
    const double kn = gs::HertzNormal{kEStar}.stiffness(geom(h));
    EXPECT_NEAR(t.stiffness(geom(h)) / kn, 2 * (1 - kPoisson) / (2 - kPoisson), 1e-12);
  }
  EXPECT_NEAR(2 * (1 - kPoisson) / (2 - kPoisson), 0.8235, 1e-4);  // physics.md
}

TEST(Mindlin, SticksBelowCoulombAndSlidesAtIt) {
  const auto t = mindlin(0.3);
  const double h = 1e-7, fn = hertz(h), kt = t.stiffness(geom(h));
  const gs::Vec3 n{0, 0, 1};
  gs::Vec3 ft{};
  const double du = 1e-3 * 0.3 * fn / kt;  // 1000 increments reach the threshold
  int first_slide = -1;
  for (int k = 0; k < 1500; ++k) {
    const auto r = t.update(ft, n, {du, 0, 0}, geom(h), h, fn);
    ft = r.force;
    if (k < 990) {
      EXPECT_FALSE(r.sliding);
      EXPECT_NEAR(-ft.x, kt * du * (k + 1), 1e-9 * fn) << "elastic: F_T = K_T u";
    }
    if (r.sliding && first_slide < 0) first_slide = k;
  }
  EXPECT_NEAR(first_slide, 999, 1);
  EXPECT_NEAR(std::sqrt(gs::norm2(ft)), 0.3 * fn, 1e-12 * fn) << "sliding at mu F_N";
  EXPECT_LT(ft.x, 0.0) << "opposes the displacement of j relative to i";
  // reversing the motion unloads elastically at once
  const auto back = t.update(ft, n, {-du, 0, 0}, geom(h), h, fn);
  EXPECT_FALSE(back.sliding);
  EXPECT_NEAR(back.force.x, ft.x + kt * du, 1e-9 * fn);
}

// (1) tangential load at high overlap, (2) normal unloading, (3) tangential unloading, (4) normal reloading:
// a closed displacement cycle. Returns (final stored energy) - (work done on the contact).
double energy_created(bool eb) {
  const auto t = mindlin(10.0, eb);  // never slides
  const gs::Vec3 n{0, 0, 1};
  const double h1 = 2e-7, h0 = 0.5e-7, U = 2e-8;
  const int steps = 2000;
  gs::Vec3 ft{};
  double h = h1, work = 0;
  auto move_u = [&](double du_total) {
    for (int k = 0; k < steps; ++k) {
      const double du = du_total / steps;
      const auto r = t.update(ft, n, {du, 0, 0}, geom(h), h, hertz(h));
      // force on j is r.force; j moves by du: work done on the contact = - F_T . du (trapezoid)
      work += -0.5 * (ft.x + r.force.x) * du;
      ft = r.force;
    }
  };
  auto move_h = [&](double h_to) {
    for (int k = 0; k < steps; ++k) {
      const double hn = h + (h_to - h1 + h1 - h) / (steps - k);
      const auto r = t.update(ft, n, {0, 0, 0}, geom(hn), h, hertz(hn));
      ft = r.force;
      h = hn;
    }
  };
  move_u(U);
  move_h(h0);
  move_u(-U);
  move_h(h1);
  const double stored = gs::norm2(ft) / (2 * t.stiffness(geom(h)));
  return stored - work;  // the Hertz normal work is zero over the closed cycle
}

TEST(Mindlin, ElataBerrymanClosedCycleCreatesNoEnergy) {
  const double with = energy_created(true), without = energy_created(false);
  EXPECT_LE(with, 1e-20);     // no energy created (the correction dissipates a little)
  EXPECT_GT(without, 1e-18);  // without the correction the same cycle creates energy
  std::printf("[ info ] closed cycle: energy created %.3g J with the correction, %.3g J without\n", with, without);
}

// ---- through the engine --------------------------------------------------------------------
gs::EngineConfig cfg(const std::string& backend, double mu, gs::ContactModel model) {
  gs::EngineConfig c = gs::testing::squeezed_gas_config(backend);
  c.material.friction = mu;
  c.model = model;
  return c;
}

GS_BACKEND_SUITE(FrictionBackend);

TEST_P(FrictionBackend, RollingWithoutSlidingLoadsNoTangentialForce) {
  gs::State s;
  s.particles.resize(2);
  const double L = 10 * kDiameter, m = kDensity * M_PI * kDiameter * kDiameter * kDiameter / 6, V = 0.01;
  s.cell.length = {L, L, L};
  s.particles.angular_velocity.assign(2, {0, 0, 0});
  for (int i = 0; i < 2; ++i) {
    s.particles.id[i] = i;
    s.particles.radius[i] = kDiameter / 2;
    s.particles.mass[i] = m;
    s.particles.position[i] = {L / 2 + i * (kDiameter - 1e-7), L / 2, L / 2};
    s.particles.velocity[i] = {0, 0, 0};
  }
  auto run = [&](bool rolling) {
    auto st = s;
    st.particles.velocity[1] = {0, V, 0};
    if (rolling) st.particles.angular_velocity[1] = {0, 0, V / (kDiameter / 2)};
    auto c = cfg(GetParam(), 0.5, gs::ContactModel::Frictional);
    c.material.damping_ratio = 0;
    for (auto& a : c.cell.axis) a = {gs::AxisControl::Mode::StrainRate, 0.0};
    c.time_step = 1e-9;
    auto e = gs::make_engine(st, c);
    e->advance(20);
    const auto snap = e->snapshot();
    EXPECT_EQ(snap.contacts.size(), 1u);
    return std::sqrt(snap.contacts.at(0).tangential_force[0] * snap.contacts.at(0).tangential_force[0] +
                     snap.contacts.at(0).tangential_force[1] * snap.contacts.at(0).tangential_force[1] +
                     snap.contacts.at(0).tangential_force[2] * snap.contacts.at(0).tangential_force[2]);
  };
  const double sliding = run(false), rolling = run(true);
  EXPECT_GT(sliding, 0.0);
  EXPECT_LT(rolling, 1e-6 * sliding);
}

TEST_P(FrictionBackend, ZeroFrictionReproducesTheFrictionlessEngine) {
  const auto s = squeezed_gas(300, 21);
  auto a = gs::make_engine(s, cfg(GetParam(), 0.0, gs::ContactModel::Frictionless));
  auto b = gs::make_engine(s, cfg(GetParam(), 0.0, gs::ContactModel::Frictional));
  EXPECT_FALSE(a->frictional());
  EXPECT_TRUE(b->frictional());
  a->advance(300);
  b->advance(300);
  const auto sa = a->state(), sb = b->state();
  for (std::size_t i = 0; i < sa.particles.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      ASSERT_NEAR(sa.particles.position[i][k], sb.particles.position[i][k], 1e-15);
      ASSERT_NEAR(sb.particles.angular_velocity[i][k], 0.0, 1e-300);
    }
  EXPECT_NEAR(a->report().pressure(), b->report().pressure(), 1e-9 * a->report().pressure());
  EXPECT_TRUE(sa.particles.angular_velocity.empty()) << "a frictionless engine has no rotations";
  EXPECT_LT(a->device_bytes(), b->device_bytes());
}

// (and a sorting engine does not sort at a forced rebuild: no force evaluation follows it to put the forces in
// the new order)
TEST_P(FrictionBackend, HistorySurvivesAForcedRebuild) {
 for (int sort : {0, 1}) {
  SCOPED_TRACE("sort_interval " + std::to_string(sort));
  const auto s = squeezed_gas(300, 22);
  auto c = cfg(GetParam(), 0.3, gs::ContactModel::Auto);
  c.sort_interval = sort;
  auto a = gs::make_engine(s, c);
  auto b = gs::make_engine(s, c);
  a->advance(200);
  b->advance(200);
  ASSERT_GT(a->report().rebuilds, 1) << "a sort would be due";
  const auto before = a->snapshot();
  a->rebuild_neighbors();
  const auto after = a->snapshot();
  EXPECT_EQ(before.state.particles.id, after.state.particles.id);
  std::map<std::pair<int, int>, gs::Vec3d> ft;
  for (const auto& c : before.contacts) ft[{c.i, c.j}] = c.tangential_force;
  ASSERT_EQ(before.contacts.size(), after.contacts.size());
  int loaded = 0;
  for (const auto& c : after.contacts) {
    ASSERT_TRUE(ft.count({c.i, c.j}));
    EXPECT_EQ((ft[{c.i, c.j}]), c.tangential_force);
    loaded += c.tangential_force[0] != 0.0;
  }
  EXPECT_GT(loaded, 100);
  // and the trajectory goes on as if nothing had happened
  a->advance(200);
  b->advance(200);
  const auto sa = a->state(), sb = b->state();
  std::map<std::int64_t, std::size_t> in_b;  // a sorting engine's order depends on its rebuilds' steps
  for (std::size_t i = 0; i < sb.particles.size(); ++i) in_b[sb.particles.id[i]] = i;
  for (std::size_t i = 0; i < sa.particles.size(); ++i)
    for (int k = 0; k < 3; ++k)
      ASSERT_NEAR(sa.particles.position[i][k], sb.particles.position[in_b.at(sa.particles.id[i])][k], 1e-15);
  EXPECT_GT(a->report().sliding_contacts, 0);
 }
}

// A new skin rebuilds the list now: every contact and its tangential history kept, fewer slots for a smaller
// skin, the trajectory that of the old list to round-off. A list already built with the skin (a checkpoint's)
// is kept.
TEST_P(FrictionBackend, NewSkinRebuildsTheListAndKeepsTheContacts) {
  const auto s = squeezed_gas(300, 24);
  const auto c = cfg(GetParam(), 0.3, gs::ContactModel::Auto);
  auto a = gs::make_engine(s, c);
  auto b = gs::make_engine(s, c);
  a->advance(200);
  b->advance(200);
  const auto before = a->snapshot();
  const int slots = static_cast<int>(a->checkpoint().neighbors.neighbors.size());
  const int builds = a->report().rebuilds;
  a->set_skin(c.skin);
  EXPECT_EQ(a->report().rebuilds, builds) << "the list already has this skin";
  const double skin = 0.25 * c.skin;
  a->set_skin(skin);
  EXPECT_EQ(a->report().rebuilds, builds + 1);
  const auto ck = a->checkpoint();
  EXPECT_EQ(ck.neighbors.skin, skin);
  EXPECT_LT(static_cast<int>(ck.neighbors.neighbors.size()), slots);
  const auto after = a->snapshot();
  std::map<std::pair<int, int>, gs::Vec3d> ft;
  for (const auto& k : before.contacts) ft[{k.i, k.j}] = k.tangential_force;
  ASSERT_EQ(before.contacts.size(), after.contacts.size());
  for (const auto& k : after.contacts) {
    ASSERT_TRUE(ft.count({k.i, k.j}));
    EXPECT_EQ((ft[{k.i, k.j}]), k.tangential_force);
  }
  // an engine restored from a checkpoint of that list keeps it, whatever skin its configuration had
  auto restored = gs::make_engine(ck, c);
  restored->set_skin(skin);
  EXPECT_EQ(restored->report().rebuilds, builds + 1);
  a->advance(200);
  b->advance(200);
  restored->advance(200);
  const auto sa = a->state(), sb = b->state(), sr = restored->state();
  std::map<std::int64_t, std::size_t> in_b;  // a sorting engine's order depends on its rebuilds' steps
  for (std::size_t i = 0; i < sb.particles.size(); ++i) in_b[sb.particles.id[i]] = i;
  for (std::size_t i = 0; i < sa.particles.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      ASSERT_NEAR(sa.particles.position[i][k], sb.particles.position[in_b.at(sa.particles.id[i])][k], 1e-15);
      ASSERT_EQ(sa.particles.position[i][k], sr.particles.position[i][k]);
    }
  EXPECT_EQ(a->report().rebuilds, restored->report().rebuilds);
}

TEST_P(FrictionBackend, StressIncludesTangentialForces) {
  const auto s = squeezed_gas(300, 23);
  auto c = cfg(GetParam(), 0.3, gs::ContactModel::Auto);
  c.material.damping_ratio = 0.0;
  auto e = gs::make_engine(s, c);
  e->advance(150);
  const auto snap = e->snapshot();
  double ft_max = 0;
  for (const auto& k : snap.contacts) ft_max = std::max(ft_max, std::fabs(k.tangential_force[0]));
  ASSERT_GT(ft_max, 0.0);
  const auto t = gs::analysis::stress_tensor(snap);
  const auto& r = e->report().stress;
  const double scale = std::fabs(r[0] + r[1] + r[2]) / 3;
  const int ab[6][2] = {{0, 0}, {1, 1}, {2, 2}, {1, 2}, {0, 2}, {0, 1}};
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(r[k], t[ab[k][0]][ab[k][1]], 1e-9 * scale) << "component " << k;
}

}  // namespace

namespace {

// Restart identity at the engine level: continuing from a checkpoint gives the uninterrupted trajectory
// bit for bit, frictionless and frictional, across neighbour rebuilds (and spatial sorts) that happen after
// the restart.
GS_BACKEND_SUITE(RestartBackend);

TEST_P(RestartBackend, CheckpointContinuesBitForBit) {
  for (int sort : {0, 2})  // 2: a resumed engine must sort at the uninterrupted one's builds, not one off
  for (double mu : {0.0, 0.3}) {
    SCOPED_TRACE("sort_interval " + std::to_string(sort));
    const auto s = squeezed_gas(300, 31);
    auto c = cfg(GetParam(), mu, gs::ContactModel::Auto);
    c.sort_interval = sort;
    auto a = gs::make_engine(s, c);
    a->advance(250);
    const auto ck = a->checkpoint();
    a->advance(400);
    auto b = gs::make_engine(ck, c);
    EXPECT_EQ(b->report().step, 250);
    b->advance(400);
    const auto sa = a->state(), sb = b->state();
    EXPECT_GT(a->report().rebuilds, ck.neighbors.builds + 1) << "the test should cross two rebuilds";
    EXPECT_EQ(a->report().rebuilds, b->report().rebuilds);
    for (std::size_t i = 0; i < sa.particles.size(); ++i)
      for (int k = 0; k < 3; ++k) {
        ASSERT_EQ(sa.particles.position[i][k], sb.particles.position[i][k]) << "mu " << mu << " particle " << i;
        ASSERT_EQ(sa.particles.velocity[i][k], sb.particles.velocity[i][k]);
        if (mu > 0) ASSERT_EQ(sa.particles.angular_velocity[i][k], sb.particles.angular_velocity[i][k]);
      }
    EXPECT_EQ(sa.cell.length, sb.cell.length);
    EXPECT_EQ(a->report().stress, b->report().stress);
  }
}

}  // namespace

namespace {

// A state file's contacts carry the tangential history: an engine seeded from a snapshot starts with the same
// tangential forces, and so the same stress, as the engine that wrote it (an unseeded one starts with none).
GS_BACKEND_SUITE(SeedBackend);

TEST_P(SeedBackend, SnapshotContactsSeedTheTangentialHistory) {
 for (int sort : {0, 1}) {  // a sorting engine must not reorder before the history is seeded in the state's indices
  SCOPED_TRACE("sort_interval " + std::to_string(sort));
  const auto s = squeezed_gas(300, 37);
  auto c = cfg(GetParam(), 0.3, gs::ContactModel::Auto);
  c.material.damping_ratio = 0.0;  // normal forces (and so the Coulomb caps) independent of velocities
  c.sort_interval = sort;
  auto a = gs::make_engine(s, c);
  a->advance(300);
  auto snap = a->snapshot();
  // at rest, the first force evaluation adds no tangential increment: the seeded forces are the stored ones
  for (auto& v : snap.state.particles.velocity) v = {0, 0, 0};
  for (auto& w : snap.state.particles.angular_velocity) w = {0, 0, 0};
  snap.state.cell.rate = {0, 0, 0};
  auto seeded = gs::make_engine(snap.state, c, snap.contacts);
  auto bare = gs::make_engine(snap.state, c);
  const auto ss = seeded->snapshot(), sb = bare->snapshot();
  ASSERT_EQ(ss.contacts.size(), snap.contacts.size());
  double ft = 0, dt = 0, db = 0;
  for (std::size_t k = 0; k < snap.contacts.size(); ++k) {
    ASSERT_EQ(ss.contacts[k].i, snap.contacts[k].i);
    ASSERT_EQ(ss.contacts[k].j, snap.contacts[k].j);
    for (int a3 = 0; a3 < 3; ++a3) {
      ft = std::max(ft, std::fabs(snap.contacts[k].tangential_force[a3]));
      dt = std::max(dt, std::fabs(ss.contacts[k].tangential_force[a3] - snap.contacts[k].tangential_force[a3]));
      db = std::max(db, std::fabs(sb.contacts[k].tangential_force[a3]));
    }
  }
  ASSERT_GT(ft, 0.0);
  EXPECT_LE(dt, 1e-9 * ft);
  EXPECT_EQ(db, 0.0) << "an unseeded engine starts from no tangential force";
  const auto expect = gs::analysis::stress_tensor(snap);  // the writer's contacts, no kinetic part
  const double p = std::fabs(expect[0][0] + expect[1][1] + expect[2][2]) / 3;
  const int ab[6][2] = {{0, 0}, {1, 1}, {2, 2}, {1, 2}, {0, 2}, {0, 1}};
  for (int k = 0; k < 6; ++k)
    EXPECT_NEAR(seeded->report().stress[k], expect[ab[k][0]][ab[k][1]], 1e-9 * p) << "component " << k;
 }
}

}  // namespace

namespace {

// The energy ledger of the frictional engine at fixed cell: kinetic (translation and rotation), normal and
// tangential elastic energy, viscous and sliding dissipation, and the tangential energy lost as K_T follows
// the overlap (Elata-Berryman) add up to a constant. The dissipation sums are first-order quadratures, so
// the residual halves with the time step; the stiffness term is far larger than the residual (it is needed).
GS_BACKEND_SUITE(LedgerBackend);

double ledger(const gs::StepReport& r) {
  return r.kinetic_energy + r.rotational_energy + r.elastic_energy + r.tangential_energy + r.dissipated_energy +
         r.friction_work + r.stiffness_loss;
}

TEST_P(LedgerBackend, FrictionalEnergyBalanceCloses) {
  auto s = squeezed_gas(300, 41);
  for (auto& v : s.particles.velocity)
    for (double& x : v) x *= 30;  // 0.3 m/s: many collisions, sliding and rolling
  double drift_at[2] = {0, 0};
  int run = 0;
  for (double dt : {2e-8, 1e-8}) {
    auto c = cfg(GetParam(), 0.3, gs::ContactModel::Auto);
    c.time_step = dt;
    for (auto& a : c.cell.axis) a = {gs::AxisControl::Mode::StrainRate, 0.0};
    auto e = gs::make_engine(s, c);
    const double e0 = ledger(e->report());
    const auto& r = e->advance(static_cast<std::int64_t>(4e-5 / dt));
    const double drift = std::fabs(ledger(r) - e0) / e0;
    std::printf("[ info ] dt %.0e: slip %.3g J, stiffness loss %.3g J, viscous %.3g J, tangential %.3g J of %.3g J; "
                "ledger drift %.2e\n", dt, r.friction_work, r.stiffness_loss, r.dissipated_energy,
                r.tangential_energy, e0, drift);
    EXPECT_GT(r.friction_work, 1e-3 * e0) << "the test must slide";
    EXPECT_GT(r.sliding_contacts, 0);
    EXPECT_GT(r.stiffness_loss / e0, 3 * drift) << "without the stiffness term the ledger would not close";
    EXPECT_LT(drift, 5e-3);
    drift_at[run++] = drift;
  }
  EXPECT_LT(drift_at[1], 0.6 * drift_at[0]) << "the residual is a discretisation error: it shrinks with dt";
}

}  // namespace

namespace {

// Spatial sorting at every list build reorders the particles (ids follow them) and carries the tangential
// history with them, flipping its sign where a pair's owner changes: the trajectory is the unsorted one up
// to round-off (the summation order changes), frictionless and frictional.
GS_BACKEND_SUITE(SortBackend);

TEST_P(SortBackend, SortingKeepsTheTrajectory) {
  for (double mu : {0.0, 0.3}) {
    const auto s = squeezed_gas(300, 43);
    auto c = cfg(GetParam(), mu, gs::ContactModel::Auto);
    auto plain = gs::make_engine(s, c);
    c.sort_interval = 1;
    auto sorted = gs::make_engine(s, c);
    plain->advance(300);
    sorted->advance(300);
    ASSERT_GT(sorted->report().rebuilds, 2) << "the test must cross rebuilds";
    const auto a = plain->state(), b = sorted->state();
    std::map<std::int64_t, std::size_t> at;
    for (std::size_t i = 0; i < b.particles.size(); ++i) at[b.particles.id[i]] = i;
    int moved = 0;
    double dx = 0;
    for (std::size_t i = 0; i < a.particles.size(); ++i) {
      const std::size_t k = at.at(a.particles.id[i]);
      moved += k != i;
      for (int d = 0; d < 3; ++d) {
        double r = a.particles.position[i][d] - b.particles.position[k][d];
        r -= a.cell.length[d] * std::round(r / a.cell.length[d]);
        dx = std::max(dx, std::fabs(r));
        if (mu > 0) EXPECT_NEAR(a.particles.angular_velocity[i][d], b.particles.angular_velocity[k][d], 1e-6);
      }
    }
    EXPECT_GT(moved, 100) << "the sort must reorder";
    EXPECT_LT(dx, 1e-12) << "mu " << mu;
    const double p = std::fabs(plain->report().pressure());
    for (int k = 0; k < 6; ++k) EXPECT_NEAR(sorted->report().stress[k], plain->report().stress[k], 1e-8 * p) << k;
  }
}

}  // namespace

namespace {

// Every particle sums its contact forces in one fixed order: from slot rows by a gather (no atomics), or, in
// the one-thread frictional engine, added in the pair loop in that same order (force_sinks.hpp,
// ParticleSums). So at a prescribed strain rate — where no reduced quantity feeds back into the motion — the
// trajectory is the same bit for bit on every backend and at any thread count, frictional and frictionless.
GS_BACKEND_SUITE(InvarianceBackend);

TEST_P(InvarianceBackend, TrajectoryIsBitwiseTheSerialOne) {
  // strain rate: the cell is prescribed; stress: the cell follows the reduced stress, so the reductions too
  // must be bitwise the serial ones (each work item's partial value, summed in item order: reducers.hpp)
  // and with spatial sorting at every list build (the sort's order must not depend on the backend either)
  // and whether the steps between list builds run in sessions or a launch per reduction (host_team.hpp), and
  // in sessions of every thread or of the team size the engine picks as it goes (thread_choice.hpp: its
  // first 16 advances on every thread, then 4 on one)
  struct Launch {
    gs::StepLaunch launch;
    gs::StepThreads threads;
    const char* name;
  };
  for (const Launch launch : {Launch{gs::StepLaunch::Session, gs::StepThreads::All, "sessions"},
                              Launch{gs::StepLaunch::PerKernel, gs::StepThreads::All, "a launch per reduction"},
                              Launch{gs::StepLaunch::Session, gs::StepThreads::Fastest, "sessions, fastest team"}})
  for (int sort : {0, 1})
  for (const auto mode : {gs::AxisControl::Mode::StrainRate, gs::AxisControl::Mode::Stress})
    for (double mu : {0.0, 0.3}) {
      SCOPED_TRACE("sort_interval " + std::to_string(sort));
      SCOPED_TRACE(launch.name);
      const bool stress = mode == gs::AxisControl::Mode::Stress;
      const auto s = squeezed_gas(300, 17);
      auto c = cfg("serial", mu, gs::ContactModel::Auto);
      c.sort_interval = sort;
      if (!stress)
        for (auto& a : c.cell.axis) a = {gs::AxisControl::Mode::StrainRate, 20.0};  // compression
      c.launch = gs::StepLaunch::PerKernel;
      auto reference = gs::make_engine(s, c);
      c.backend = GetParam();
      c.launch = launch.launch;
      c.threads = launch.threads;
      auto other = gs::make_engine(s, c);
      int builds_alone = 0;  // list builds inside advances on a team of one (run on Serial: rebuild())
      for (int k = 0; k < 40; ++k) {
        reference->advance(10);
        const int before = other->report().rebuilds;
        other->advance(10);
        if (other->report().threads == 1) builds_alone += other->report().rebuilds - before;
      }
      ASSERT_GT(other->report().rebuilds, 2) << "the test must cross rebuilds";
      ASSERT_GT(other->report().contacts, 300);
      const auto& by = other->steps_by_threads();
      if (launch.threads == gs::StepThreads::Fastest && by.size() > 2) {  // sessions of several threads
        ASSERT_TRUE(by[1] > 0 && by.back() > 0) << "the team size must change";
        // on two threads the first probe (advances 17 to 20) is on one, whatever the timings
        if (by.size() == 3) ASSERT_GT(builds_alone, 0) << "the test must cross list builds on a team of one";
      }
      const auto a = reference->state(), b = other->state();
      for (int d = 0; d < 3; ++d) ASSERT_EQ(a.cell.length[d], b.cell.length[d]) << "mu " << mu;
      for (std::size_t i = 0; i < a.particles.size(); ++i)
        for (int d = 0; d < 3; ++d) {
          ASSERT_EQ(a.particles.position[i][d], b.particles.position[i][d]) << "mu " << mu << " particle " << i;
          ASSERT_EQ(a.particles.velocity[i][d], b.particles.velocity[i][d]) << "mu " << mu << " particle " << i;
          if (mu > 0) ASSERT_EQ(a.particles.angular_velocity[i][d], b.particles.angular_velocity[i][d]);
        }
      for (int k = 0; k < 6; ++k) ASSERT_EQ(reference->report().stress[k], other->report().stress[k]);
      std::printf("[ info ] %s, %d threads, %s, mu %.1f: %d contacts, bitwise equal to serial\n", GetParam().c_str(),
                  other->concurrency(), stress ? "stress-controlled" : "strain rate", mu, other->report().contacts);
    }
}

// The one-thread scatter keeps no slot rows (six doubles per slot) and no incoming-slot index (one int per
// slot and per particle): the serial frictional engine holds that much less than a gathering one.
TEST(ForceSum, SerialFrictionalEngineHoldsNoSlotRows) {
  const auto backends = gs::available_backends();
  if (std::find(backends.begin(), backends.end(), "openmp") == backends.end() ||
      std::find(backends.begin(), backends.end(), "serial") == backends.end())
    GTEST_SKIP() << "needs the serial and openmp backends";
  const auto s = squeezed_gas(300, 23);
  auto serial = gs::make_engine(s, cfg("serial", 0.3, gs::ContactModel::Auto));
  auto openmp = gs::make_engine(s, cfg("openmp", 0.3, gs::ContactModel::Auto));
  serial->advance(20);
  openmp->advance(20);
  const auto slots = static_cast<std::size_t>(serial->snapshot().contacts.size());  // a lower bound
  EXPECT_GE(openmp->device_bytes(), serial->device_bytes() + slots * (6 * sizeof(double) + sizeof(int)) +
                                        s.particles.size() * sizeof(int));
}

}  // namespace

namespace {

// The host pair loop evaluates four or eight slots at once in SIMD lanes on every step but the last of an advance(),
// which runs one slot at a time (it also gathers the diagnostics). Both are the same law, so advancing
// 1 step at a time (scalar only) and 200 at once (lanes) give the same trajectory to round-off (the
// compiler may fuse multiply-adds differently in the two).
GS_BACKEND_SUITE(LanesBackend);

TEST_P(LanesBackend, LanesAgreeWithOneSlotAtATime) {
  for (double mu : {0.0, 0.3}) {
    const auto s = squeezed_gas(300, 23);
    auto c = cfg(GetParam(), mu, gs::ContactModel::Auto);
    for (auto& a : c.cell.axis) a = {gs::AxisControl::Mode::StrainRate, 20.0};
    auto scalar = gs::make_engine(s, c);
    auto lanes = gs::make_engine(s, c);
    for (int k = 0; k < 200; ++k) scalar->advance(1);
    lanes->advance(200);
    ASSERT_GT(lanes->report().rebuilds, 1);
    const auto a = scalar->state(), b = lanes->state();
    double dx = 0, dv = 0, vmax = 0;
    for (std::size_t i = 0; i < a.particles.size(); ++i)
      for (int d = 0; d < 3; ++d) {
        dx = std::max(dx, std::fabs(a.particles.position[i][d] - b.particles.position[i][d]));
        dv = std::max(dv, std::fabs(a.particles.velocity[i][d] - b.particles.velocity[i][d]));
        vmax = std::max(vmax, std::fabs(a.particles.velocity[i][d]));
      }
    EXPECT_LT(dx, 1e-15) << "mu " << mu;  // m, beads of 1 mm
    EXPECT_LT(dv, 1e-9 * vmax) << "mu " << mu;
    const double p = std::fabs(scalar->report().pressure());
    for (int k = 0; k < 6; ++k) EXPECT_NEAR(lanes->report().stress[k], scalar->report().stress[k], 1e-9 * p) << k;
    EXPECT_NEAR(lanes->report().friction_work, scalar->report().friction_work,
                1e-9 * std::fabs(scalar->report().friction_work) + 1e-30);
    EXPECT_EQ(lanes->report().collisions, scalar->report().collisions);
    std::printf("[ info ] mu %.1f: lanes vs one slot at a time: |dx| %.2e m, |dv| %.2e of %.2e m/s\n", mu, dx, dv,
                vmax);
  }
}

}  // namespace

namespace {

// sample.replicate: the tiled sample is the same material state — the same stress tensor (contact forces
// with their tangential history, counted on the replica's contacts), 8 times the contacts — and it evolves
// alike (the stress after 50 more steps agrees too).
GS_BACKEND_SUITE(ReplicateBackend);

TEST_P(ReplicateBackend, TiledFrictionalStateHasTheSameStress) {
  auto c = cfg(GetParam(), 0.3, gs::ContactModel::Frictional);
  auto e = gs::make_engine(squeezed_gas(200, 31), c);
  e->advance(400);
  const gs::Snapshot s = e->snapshot();
  ASSERT_GT(s.contacts.size(), 200u);
  double ft = 0;
  for (const auto& k : s.contacts) ft = std::max(ft, std::fabs(k.tangential_force[0]));
  ASSERT_GT(ft, 0.0) << "the test needs tangential history";
  gs::Snapshot tiled = s;
  gs::replicate(tiled, 2);
  ASSERT_EQ(tiled.state.particles.size(), 8 * s.state.particles.size());
  ASSERT_EQ(tiled.contacts.size(), 8 * s.contacts.size());
  for (auto& a : c.cell.axis) a = {gs::AxisControl::Mode::StrainRate, 0.0};
  auto one = gs::make_engine(s.state, c, s.contacts);
  auto eight = gs::make_engine(tiled.state, c, tiled.contacts);
  for (int round = 0; round < 2; ++round) {
    const auto &r1 = one->report(), &r8 = eight->report();
    EXPECT_EQ(r8.contacts, 8 * r1.contacts) << "round " << round;
    const double p = std::fabs(r1.pressure());
    for (int k = 0; k < 6; ++k) EXPECT_NEAR(r8.stress[k], r1.stress[k], 1e-9 * p) << "round " << round << " " << k;
    EXPECT_NEAR(r8.tangential_energy, 8 * r1.tangential_energy, 1e-9 * 8 * r1.tangential_energy);
    one->advance(50);
    eight->advance(50);
  }
  std::printf("[ info ] %zu beads, %zu contacts -> %zu beads: P %.6g vs %.6g Pa\n", s.state.particles.size(),
              s.contacts.size(), tiled.state.particles.size(), one->report().pressure(), eight->report().pressure());
}

}  // namespace

