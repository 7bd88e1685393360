// Single-contact laws against their formulas, and two-sphere collisions through the whole engine.
#include <gtest/gtest.h>

#include <cmath>

#include "grainstate/kernels/contact_law.hpp"
#include "grainstate/kernels/engine.hpp"
#include "testing_samples.hpp"

namespace {

using gs::testing::kDensity;
using gs::testing::kDiameter;
using gs::testing::kPoisson;
using gs::testing::kYoung;

gs::FrictionlessHertz law(double zeta) {
  const double e_star = kYoung / (2 * (1 - kPoisson * kPoisson));
  return {gs::HertzNormal{e_star}, gs::ViscousDamping{zeta}, gs::NoFriction{}};
}

TEST(HertzNormal, ForceAndStiffnessMatchTheFormula) {
  const auto l = law(0.0);
  const double e_tilde = kYoung / (1 - kPoisson * kPoisson);
  for (double h_over_a : {1e-6, 5e-5, 1e-3, 2e-2}) {
    const double h = h_over_a * kDiameter;
    const double rstar = kDiameter / 4;  // identical spheres of diameter a
    gs::PairGeometry g{h, std::sqrt(rstar * h), 0.5, 0.0};
    const double f_formula = e_tilde * std::sqrt(kDiameter) / 3.0 * std::pow(h, 1.5);  // physics.md, identical spheres
    EXPECT_NEAR(l.normal.force(g), f_formula, 1e-12 * f_formula);
    EXPECT_NEAR(l.normal.stiffness(g), 1.5 * f_formula / h, 1e-12 * f_formula / h);
    // stiffness is the derivative of the force
    const double dh = 1e-6 * h;
    gs::PairGeometry gp{h + dh, std::sqrt(rstar * (h + dh)), 0.5, 0.0};
    gs::PairGeometry gm{h - dh, std::sqrt(rstar * (h - dh)), 0.5, 0.0};
    EXPECT_NEAR((l.normal.force(gp) - l.normal.force(gm)) / (2 * dh), l.normal.stiffness(g),
                1e-6 * l.normal.stiffness(g));
    // energy is the integral of the force: dE/dh = F
    EXPECT_NEAR((l.normal.energy(gp) - l.normal.energy(gm)) / (2 * dh), l.normal.force(g), 1e-6 * f_formula);
  }
}

TEST(ViscousDamping, IsAFractionOfCritical) {
  const auto l = law(0.5);
  const double h = 1e-7, rstar = kDiameter / 4, m = 1e-6, hdot = 1e-3;
  gs::PairGeometry g{h, std::sqrt(rstar * h), m, hdot};
  const auto r = l.normal_force(g);
  EXPECT_NEAR(r.force - r.elastic, 0.5 * 2 * std::sqrt(m * r.stiffness) * hdot, 1e-12);
  // separating fast: the total force is clipped at zero, never attractive
  gs::PairGeometry sep{h, std::sqrt(rstar * h), m, -10.0};
  EXPECT_EQ(l.normal_force(sep).force, 0.0);
}

// Two spheres in a large fixed cell, approaching head-on at relative speed 2 u.
struct Collision {
  double ke_before, ke_after, max_energy_error;
};

Collision collide(const std::string& backend, double zeta, double dt_factor) {
  gs::State s;
  s.particles.resize(2);
  const double L = 10 * kDiameter, u = 0.05, m = kDensity * M_PI * kDiameter * kDiameter * kDiameter / 6;
  s.cell.length = {L, L, L};
  for (int i = 0; i < 2; ++i) {
    s.particles.id[i] = i;
    s.particles.radius[i] = kDiameter / 2;
    s.particles.mass[i] = m;
    s.particles.position[i] = {L / 2 + (i ? 0.501 : -0.501) * kDiameter, L / 2, L / 2};  // gap 0.002 d
    s.particles.velocity[i] = {i ? -u : u, 0, 0};
  }
  gs::EngineConfig c;
  c.material.damping_ratio = zeta;
  c.backend = backend;
  c.skin = 0.2 * kDiameter;
  for (auto& a : c.cell.axis) a = {gs::AxisControl::Mode::StrainRate, 0.0};
  // stiffest contact of this collision: estimate from the maximum Hertz overlap for this energy
  const double e_star = kYoung / (2 * (1 - kPoisson * kPoisson)), rstar = kDiameter / 4, mstar = m / 2;
  const double hmax = std::pow(15.0 * mstar * (2 * u) * (2 * u) / (16.0 * e_star * std::sqrt(rstar)), 0.4);
  const double omega = std::sqrt(2 * e_star * std::sqrt(rstar * hmax) / mstar);
  c.time_step = dt_factor / omega;
  auto e = gs::make_engine(s, c);
  Collision out{e->report().kinetic_energy, 0, 0};
  const double e0 = out.ke_before;
  // step until the contact has begun and ended
  bool touched = false;
  for (int k = 0; k < 1000000; ++k) {
    const auto& r = e->advance(1);
    if (zeta == 0.0) {
      out.max_energy_error = std::max(out.max_energy_error, std::fabs(r.kinetic_energy + r.elastic_energy - e0) / e0);
    }
    touched = touched || r.contacts > 0;
    if (touched && r.contacts == 0) break;
  }
  EXPECT_TRUE(touched);
  EXPECT_EQ(e->report().contacts, 0) << "the spheres should have separated";
  out.ke_after = e->report().kinetic_energy;
  return out;
}

GS_BACKEND_SUITE(PerBackend);

TEST_P(PerBackend, ElasticCollisionConservesEnergy) {
  const auto c = collide(GetParam(), 0.0, 0.01);
  EXPECT_NEAR(c.ke_after / c.ke_before, 1.0, 1e-6);
  EXPECT_LT(c.max_energy_error, 1e-3);  // the Verlet shadow-energy wobble during contact, (omega dt)^2 scale
}

TEST_P(PerBackend, RestitutionDecreasesWithDamping) {
  double last = 1.0;
  for (double zeta : {0.05, 0.2, 0.5, 0.98}) {
    const auto c = collide(GetParam(), zeta, 0.02);
    const double e = std::sqrt(c.ke_after / c.ke_before);
    EXPECT_LT(e, last) << "zeta = " << zeta;
    EXPECT_GT(e, 0.0);
    last = e;
  }
  EXPECT_LT(last, 0.2);  // near-critical damping leaves little rebound
}

}  // namespace
