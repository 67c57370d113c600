// The fast path of the common case (no tangential force, no state transition) gives the same
// forces, energies, dissipation and history as the general law, to round-off.

#include "dm2_law.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace DM2;

namespace {

Coeffs copper(double cn)
{
  Coeffs c;
  c.alpha = 54.23e-3;
  c.m = 1.0;
  c.n = 2.0;
  c.r0 = 1.0e-6;
  c.rmin = 0.9e-6;
  c.rmax = 1.01e-6;
  c.cn = cn;
  EXPECT_EQ(c.setup(), nullptr);
  return c;
}

}    // namespace

TEST(Dm2FastPath, SameResultsAsTheGeneralLaw)
{
  std::mt19937 gen(12345);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int m : {1, 2}) {
    Coeffs c = copper(25.9);
    if (m == 2) {    // general exponents take the pow() branch
      c.m = 1.5;
      c.n = 3.7;
      ASSERT_EQ(c.setup(), nullptr);
    }
    ASSERT_TRUE(c.central_only);
    // m = 1, n = 2 takes the inline central case (compute_pair's route through central_case);
    // other powers take the general law by both routes (only m = 1 tests the inline case)
    ASSERT_EQ(c.loop_case, m == 1 ? LOOP_CENTRAL : LOOP_GENERAL);
    int fast_cases = 0, stretched_cases = 0;
    for (int trial = 0; trial < 4000; ++trial) {
      PairState s;
      const double r = c.r0 * (0.85 + 0.2 * (u(gen) + 1.0) / 2.0);    // 0.85 .. 1.05 r0
      const double th = M_PI * u(gen);
      s.del[0] = r * std::cos(th);
      s.del[1] = r * std::sin(th);
      s.r = std::sqrt(s.del[0] * s.del[0] + s.del[1] * s.del[1]);
      s.radi = 0.5e-6 * (1.0 + 0.1 * u(gen));
      s.radj = 0.5e-6 * (1.0 + 0.1 * u(gen));
      for (int k = 0; k < 2; ++k) {
        s.vi[k] = 50.0 * u(gen);
        s.vj[k] = 50.0 * u(gen);
      }
      s.wi[2] = 1.0e8 * u(gen);
      s.wj[2] = 1.0e8 * u(gen);
      s.dt = 1.0e-11;
      s.setup = 0;
      double h1[NHIST] = {}, h2[NHIST] = {};
      h1[H_LINK] = h2[H_LINK] = (trial % 3 != 0) ? 1.0 : 0.0;
      // every other link carries a plastic stretch (a link left on its yield plateau, as the
      // compacted specimens have them): 0 .. 0.01 r0, so that r - stretch spans both sides of
      // rfast and r both sides of rmax
      if (h1[H_LINK] > 0.5 && trial % 2 == 0)
        h1[H_DPL] = h2[H_DPL] = 0.01 * c.r0 * (u(gen) + 1.0) / 2.0;
      h1[H_FDX] = h2[H_FDX] = 100.0 * u(gen);
      h1[H_FDY] = h2[H_FDY] = 100.0 * u(gen);
      PairResult a, b;
      compute_pair(c, s, h1, a);
      compute_pair_general(c, s, h2, b);
      const double fscale = 1.0 + std::fabs(b.f[0]) + std::fabs(b.f[1]);
      // round-off of the same arithmetic in another order: 1e-12 relative
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(a.f[k], b.f[k], 1e-12 * fscale);
        EXPECT_NEAR(a.ti[k], b.ti[k], 1e-12 * fscale * r);
        EXPECT_NEAR(a.tj[k], b.tj[k], 1e-12 * fscale * r);
      }
      EXPECT_NEAR(a.epot, b.epot, 1e-12 * (c.alpha + std::fabs(b.epot)));
      EXPECT_NEAR(a.fcentral, b.fcentral, 1e-12 * fscale);
      EXPECT_NEAR(a.ediss, b.ediss, 1e-12 * (1e-12 + std::fabs(b.ediss)) + 1e-25);
      EXPECT_EQ(a.linked, b.linked);
      EXPECT_EQ(a.active, b.active);
      EXPECT_EQ(a.event, b.event);
      for (int k = 0; k < NHIST; ++k) EXPECT_NEAR(h1[k], h2[k], 1e-12 * (1.0 + std::fabs(h2[k])));
      if (a.active && a.event == EV_NONE && s.r > c.rmin && s.r <= c.rmax) {
        ++fast_cases;
        if (h2[H_DPL] != 0.0) ++stretched_cases;
      }
    }
    EXPECT_GT(fast_cases, 1000) << "the comparison did not exercise the fast path";
    EXPECT_GT(stretched_cases, 300) << "no plastically stretched link stayed in its state";
  }
}
