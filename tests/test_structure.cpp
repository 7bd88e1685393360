// Fabric, force distribution and bond-orientational order: exact values on hand-made networks and
// crystals, near-zero values on disordered samples.
#include <gtest/gtest.h>

#include <cmath>

#include "grainstate/analysis/fabric.hpp"
#include "grainstate/analysis/order.hpp"
#include "grainstate/initial.hpp"
#include "grainstate/scene.hpp"
#include "testing_samples.hpp"

namespace {

using gs::testing::kDensity;
using gs::testing::kDiameter;
using gs::testing::kPoisson;
using gs::testing::kYoung;

gs::Snapshot stretched_cubic(double sx, double sy) {
  auto s = gs::testing::lattice_snapshot(gs::testing::Lattice::SimpleCubic, 4, kDiameter * (1 - 1e-4), kDiameter, kDensity, kYoung, kPoisson);
  for (auto& x : s.state.particles.position) x[0] *= sx, x[1] *= sy;
  s.state.cell.length[0] *= sx;
  s.state.cell.length[1] *= sy;
  s.contacts = gs::testing::brute_force_contacts(s.state, kYoung, kPoisson);
  return s;
}

TEST(Fabric, HandMadeAnisotropicNetworksAreExact) {
  struct Case {
    double sx, sy, chi;
    std::size_t contacts;
  };
  // cubic: chi = 0; x opened: bonds along y and z, <n3^2> = 1/2, chi = 1/2; x and y opened: chains along 3, chi = 2
  for (const Case& c : {Case{1.0, 1.0, 0.0, 192}, Case{1.01, 1.0, 0.5, 128}, Case{1.01, 1.01, 2.0, 64}}) {
    const auto s = stretched_cubic(c.sx, c.sy);
    ASSERT_EQ(s.contacts.size(), c.contacts);
    const auto b = gs::analysis::find_backbone(static_cast<int>(s.state.particles.size()), s.contacts, 1);
    const auto f = gs::analysis::fabric(s, b);
    EXPECT_NEAR(f.chi, c.chi, 1e-12);
    EXPECT_NEAR(f.chi_force, c.chi, 1e-12);
    EXPECT_NEAR(f.tensor[0][0] + f.tensor[1][1] + f.tensor[2][2], 1.0, 1e-12);
  }
}

TEST(Fabric, IsotropicPackingHasNoAnisotropy) {
  const auto& s = gs::testing::small_a_state();
  const auto b = gs::analysis::find_backbone(static_cast<int>(s.state.particles.size()), s.contacts, 4);
  const auto f = gs::analysis::fabric(s, b);
  // ~900 contacts: the statistical spread of chi is sqrt(0.8 / 900) = 0.03
  EXPECT_LT(std::fabs(f.chi), 0.15);
  EXPECT_LT(std::fabs(f.chi_force), 0.2);
  for (int x = 0; x < 3; ++x)
    for (int y = 0; y < 3; ++y) EXPECT_NEAR(f.tensor[x][y], x == y ? 1.0 / 3 : 0.0, 0.06);

  const auto h = gs::analysis::force_histogram(s, b, 0.1, 60);
  int total = h.above;
  double mean = 0;
  for (std::size_t k = 0; k < h.counts.size(); ++k) {
    total += h.counts[k];
    mean += h.counts[k] * (k + 0.5) * h.bin_width;
  }
  EXPECT_EQ(total, b.backbone_contacts);
  EXPECT_NEAR(mean / (total - h.above), 1.0, 0.1);  // histogram of F / <F>
  EXPECT_GT(h.counts[0] + h.counts[1] + h.counts[2], 0) << "weak forces are frequent in a random packing";
}

TEST(BondOrder, CrystalsHaveTheirKnownQ6) {
  const auto fcc =
      gs::testing::lattice_snapshot(gs::testing::Lattice::FaceCentredCubic, 3, kDiameter * (1 - 1e-4), kDiameter, kDensity, kYoung, kPoisson);
  const auto o = gs::analysis::bond_order(fcc.state);
  EXPECT_NEAR(o.global_q6, 0.57452, 1e-4);
  EXPECT_NEAR(o.mean_q6, 0.57452, 1e-4);
  EXPECT_NEAR(o.mean_neighbors, 12.0, 1e-12);
  EXPECT_EQ(o.crystalline_count, 108);
  const auto sc = gs::testing::lattice_snapshot(gs::testing::Lattice::SimpleCubic, 4, kDiameter, kDiameter, kDensity, kYoung, kPoisson);
  EXPECT_NEAR(gs::analysis::bond_order(sc.state).mean_q6, 0.35355, 1e-4);
}

TEST(BondOrder, DisorderedSamplesAreNotCrystalline) {
  gs::SampleParams sp;
  sp.particles = 2000;
  sp.solid_fraction = 0.35;
  const auto gas = gs::make_granular_gas(sp);
  const auto g = gs::analysis::bond_order(gas);
  EXPECT_LT(g.crystalline_fraction, 0.005);
  EXPECT_LT(g.global_q6, 0.05);
  const auto a = gs::analysis::bond_order(gs::testing::small_a_state().state);
  std::printf("[ info ] A (300 beads): %.2f %% crystalline, <q6> %.3f, Q6 %.3f, %.2f neighbours\n",
              100 * a.crystalline_fraction, a.mean_q6, a.global_q6, a.mean_neighbors);
  EXPECT_LT(a.crystalline_fraction, 0.05);
}

// The 2000-bead gas is 14 cutoffs wide, so bond_order bins: its bond count equals the all-pairs count.
TEST(BondOrder, BinnedSearchFindsEveryBond) {
  gs::SampleParams sp;
  sp.particles = 2000;
  sp.solid_fraction = 0.34;
  sp.seed = 5;
  const auto gas = gs::make_granular_gas(sp);
  const auto& x = gas.particles.position;
  const auto& L = gas.cell.length;
  const double rc = 1.3 * sp.diameter;
  long pairs = 0;
  for (std::size_t i = 0; i < x.size(); ++i)
    for (std::size_t j = i + 1; j < x.size(); ++j) {
      double d2 = 0;
      for (int k = 0; k < 3; ++k) {
        double r = x[j][k] - x[i][k];
        r -= L[k] * std::round(r / L[k]);
        d2 += r * r;
      }
      pairs += d2 < rc * rc;
    }
  ASSERT_GT(L[0] / rc, 3.0);
  const auto o = gs::analysis::bond_order(gas);
  EXPECT_NEAR(o.mean_neighbors * x.size() / 2.0, static_cast<double>(pairs), 1e-6);
}

}  // namespace
