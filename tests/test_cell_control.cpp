// The cell dynamics on their own (host scalars): stress control expands a cell whose stress exceeds the
// target and contracts one below it, the strain-rate cap holds, strain-rate control gives L (1 - r dt).
#include <gtest/gtest.h>

#include <cmath>

#include "grainstate/kernels/cell_control.hpp"

namespace {

gs::CellControl stress_control(double target) {
  gs::CellControl c;
  for (auto& a : c.axis) a = {gs::AxisControl::Mode::Stress, target};
  c.mass = 1e-4;
  c.max_strain_rate = 50;
  c.damping = 1.0;
  return c;
}

const gs::CellMotion kAtRest{{1e-2, 1e-2, 1e-2}, {0, 0, 0}};
constexpr double kDt = 1e-8, kModulus = 1e9;

TEST(CellControl, StressAboveTheTargetExpandsAndBelowContracts) {
  const auto c = stress_control(1e5);
  const gs::CellMotion up = gs::advance_cell(c, kAtRest, {2e5, 2e5, 2e5, 0, 0, 0}, kModulus, kDt);
  const gs::CellMotion down = gs::advance_cell(c, kAtRest, {5e4, 5e4, 5e4, 0, 0, 0}, kModulus, kDt);
  const gs::CellMotion held = gs::advance_cell(c, kAtRest, {1e5, 1e5, 1e5, 0, 0, 0}, kModulus, kDt);
  for (int a = 0; a < 3; ++a) {
    EXPECT_GT(up.rate[a], 0.0);
    EXPECT_GT(up.length[a], kAtRest.length[a]);
    EXPECT_LT(down.rate[a], 0.0);
    EXPECT_LT(down.length[a], kAtRest.length[a]);
    EXPECT_EQ(held.rate[a], 0.0) << "at the target and at rest the cell stays";
    EXPECT_EQ(held.length[a], kAtRest.length[a]);
  }
}

TEST(CellControl, OneAxisAtATime) {
  auto c = stress_control(1e5);
  const gs::CellMotion m = gs::advance_cell(c, kAtRest, {2e5, 1e5, 1e5, 0, 0, 0}, kModulus, kDt);
  EXPECT_GT(m.rate[0], 0.0);
  EXPECT_EQ(m.rate[1], 0.0);
  EXPECT_EQ(m.rate[2], 0.0);
}

TEST(CellControl, StrainRateCapHolds) {
  auto c = stress_control(0.0);
  c.max_strain_rate = 3.0;
  const gs::CellMotion m = gs::advance_cell(c, kAtRest, {1e12, -1e12, 1e12, 0, 0, 0}, 0.0, 1e-3);
  EXPECT_EQ(m.rate[0], 3.0);
  EXPECT_EQ(m.rate[1], -3.0);
  EXPECT_EQ(m.length[0], kAtRest.length[0] * (1.0 + 3.0 * 1e-3));
  EXPECT_EQ(m.length[1], kAtRest.length[1] * (1.0 - 3.0 * 1e-3));
}

TEST(CellControl, DampingSlowsTheResponse) {
  auto c = stress_control(1e5);
  const gs::CellMotion moving{kAtRest.length, {1.0, 1.0, 1.0}};
  c.damping = 0.0;
  const double free = gs::advance_cell(c, moving, {1e5, 1e5, 1e5, 0, 0, 0}, kModulus, kDt).rate[0];
  c.damping = 1.0;
  const double damped = gs::advance_cell(c, moving, {1e5, 1e5, 1e5, 0, 0, 0}, kModulus, kDt).rate[0];
  EXPECT_EQ(free, 1.0) << "at the target stress an undamped cell keeps its rate";
  EXPECT_LT(damped, free);
  EXPECT_GT(damped, 0.0) << "semi-implicit: the damping never reverses the motion";
}

TEST(CellControl, StrainRateModeGivesLTimesOneMinusRateDt) {
  gs::CellControl c;
  c.axis[0] = {gs::AxisControl::Mode::StrainRate, 2.0};   // compression
  c.axis[1] = {gs::AxisControl::Mode::StrainRate, -1.0};  // extension
  c.axis[2] = {gs::AxisControl::Mode::StrainRate, 0.0};
  const double dt = 1e-4;
  const gs::CellMotion m = gs::advance_cell(c, {{1.0, 2.0, 3.0}, {5, 5, 5}}, {9e9, 9e9, 9e9, 0, 0, 0}, kModulus, dt);
  EXPECT_EQ(m.rate[0], -2.0);
  EXPECT_EQ(m.rate[1], 1.0);
  EXPECT_EQ(m.rate[2], 0.0);
  EXPECT_EQ(m.length[0], 1.0 * (1.0 - 2.0 * dt));
  EXPECT_EQ(m.length[1], 2.0 * (1.0 + 1.0 * dt));
  EXPECT_EQ(m.length[2], 3.0);
}

}  // namespace
