// The central damping law with cn/close (Coeffs::cn_close): c_n = cn + cn/close while the pair
// closes (v_n < 0), cn while it opens. The hand-valued pair of dm2_test_pair.h (hand_coeffs),
// cn = 0.7, cn/close = 0.5. The inline cases of the pair loop do not handle cn/close (its flags in
// DM2_COEFFICIENTS): a set with cn/close > 0 takes the general law, and the inline cases leave
// the term out. Checked: both routes of the law (compute_pair, compute_pair_general), the loop
// case chosen, and the inline link case against the general law on random elastic links.

#include "dm2_law.h"
#include "dm2_test_pair.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace DM2;

namespace {

const V3 NH = HAND_NH;
constexpr double FC95 = HAND_FC95, FC102 = HAND_FC102;
constexpr double CN = 0.7, CNC = 0.5, DT = 1.0e-3;

Coeffs coeffs(double cn, double cnc, double kt = 0.0, double ct = 0.0)
{
  Coeffs c = hand_coeffs();
  c.cn = cn;
  c.cn_close = cnc;
  c.kt = kt;
  c.ct = ct;
  EXPECT_EQ(c.setup(), nullptr);
  return c;
}

PairState state(double x, double vn)
{
  PairState s = make_state(NH, x * 1.5, DT);
  s.radi = s.radj = 0.5 * s.r;
  put(s.vj, vn * NH);
  return s;
}

// the normal force on i (f . n) and the dissipation of a step with no stored damping force
// (0.5 dt fdn vn) from both routes; O(1) forces: 1e-15 is a few ulps
void expect_normal_force(const Coeffs &c, const PairState &s, double link, double fn,
                         double fdn, const char *what)
{
  for (int route = 0; route < 2; ++route) {
    double h[NHIST] = {};
    h[H_LINK] = link;
    PairResult o;
    if (route == 0) compute_pair(c, s, h, o);
    else compute_pair_general(c, s, h, o);
    const double vn = dot(v3(s.vj) - v3(s.vi), NH);
    EXPECT_NEAR(dot(v3(o.f), NH), fn, 1e-15) << what << " route " << route;
    EXPECT_NEAR(o.ediss, 0.5 * DT * fdn * vn, 1e-18) << what << " route " << route;
    EXPECT_NEAR(dot(v3(h + H_FDX), NH), fdn, 1e-15) << what << " route " << route;
  }
}

}    // namespace

TEST(Dm2DampingClose, SetsWithCnCloseTakeTheGeneralLaw)
{
  // cn/close is handled by no inline case: a set that uses it goes through the general law,
  // one that leaves it at 0 keeps its inline case
  EXPECT_FALSE(case_uses(IN_CENTRAL, K_cn_close));
  EXPECT_FALSE(case_uses(IN_LINK, K_cn_close));
  EXPECT_TRUE(case_uses(0, K_cn_close));
  EXPECT_EQ(coeffs(CN, CNC).loop_case, LOOP_GENERAL);
  EXPECT_EQ(coeffs(CN, CNC, 5.0, 0.3).loop_case, LOOP_GENERAL);
  EXPECT_EQ(coeffs(CN, 0.0).loop_case, LOOP_CENTRAL);
  EXPECT_EQ(coeffs(CN, 0.0, 5.0, 0.3).loop_case, LOOP_LINK);
  EXPECT_DOUBLE_EQ(damping_rate_bound(coeffs(CN, CNC)), CN + CNC);
  EXPECT_DOUBLE_EQ(damping_rate_bound(coeffs(CN, 0.0, 5.0, 2.0)), 2.0);
}

TEST(Dm2DampingClose, ClosingAndOpeningContacts)
{
  const Coeffs c = coeffs(CN, CNC);
  // closing at 0.5: (cn + cn/close) vn = -0.6 adds to the repulsion
  expect_normal_force(c, state(0.95, -0.5), 0.0, -0.6 - FC95, -0.6, "contact closing");
  // opening slowly at 0.1: cn vn = 0.07 only
  expect_normal_force(c, state(0.95, 0.1), 0.0, 0.07 - FC95, 0.07, "contact opening");
  // opening fast at 0.5: cn vn = 0.35 > fc, limited to fc (contact/damping limited)
  expect_normal_force(c, state(0.95, 0.5), 0.0, 0.0, FC95, "contact opening fast");
  // cn 0: an opening contact is not damped at all
  expect_normal_force(coeffs(0.0, CNC), state(0.95, 0.1), 0.0, -FC95, 0.0, "cn 0, opening");
  expect_normal_force(coeffs(0.0, CNC), state(0.95, -0.1), 0.0, -0.05 - FC95, -0.05,
                      "cn 0, closing");
}

TEST(Dm2DampingClose, ClosingAndOpeningLinks)
{
  const Coeffs c = coeffs(CN, CNC);
  // a link stretched to 1.02 r0: closing at 0.2 is damped by 1.2, opening by 0.7 (never
  // limited)
  expect_normal_force(c, state(1.02, -0.2), 1.0, -0.24 - FC102, -0.24, "link closing");
  expect_normal_force(c, state(1.02, 0.2), 1.0, 0.14 - FC102, 0.14, "link opening");
}

TEST(Dm2DampingClose, LinkCaseEqualsTheGeneralLaw)
{
  // random elastic links of the full model (shear spring, tangential damping; cn/close 0, as
  // the link case runs only then): the inline link case of the pair loop gives the general
  // law's force, torques, dissipation and history; 1e-12 relative: the same kernels in
  // another order of a few operations
  Coeffs c = coeffs(CN, 0.0, 40.0, 0.3);
  c.gammay = 0.05;
  ASSERT_EQ(c.setup(), nullptr);
  std::mt19937 gen(2468);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int closing = 0, opening = 0, inline_cases = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const V3 nh = unit({u(gen), u(gen), u(gen)});
    PairState s = make_state(nh, c.r0 * (0.95 + 0.09 * (u(gen) + 1.0) / 2.0), DT);
    for (int k = 0; k < 3; ++k) {
      s.vi[k] = 0.3 * u(gen);
      s.vj[k] = 0.3 * u(gen);
      s.wi[k] = 0.2 * u(gen);
      s.wj[k] = 0.2 * u(gen);
    }
    double hg[NHIST] = {}, hi[NHIST] = {};
    hg[H_LINK] = hi[H_LINK] = 1.0;
    const V3 t = 1.0e-3 * tangent_of(nh);
    put(hg + H_DTX, t);
    put(hi + H_DTX, t);
    for (int k = 0; k < 3; ++k) hg[H_FDX + k] = hi[H_FDX + k] = 0.1 * u(gen);

    using V = Vec<false>;
    using A = Axial<false>;
    InlineResult<false> in;
    const bool done = link_case<Slots<NHIST>>(
        c, V::load(s.del), s.r, 1.0 / s.r, V::load(s.vj) - V::load(s.vi), A::load(s.wi),
        A::load(s.wj), s.radi, s.radj, s.dt, true, [] { return 0.0; }, hi, in);
    PairResult g;
    compute_pair_general(c, s, hg, g);
    if (!done) continue;    // yielded, beyond rs: the general law's business
    ++inline_cases;
    const double vn = dot(v3(s.vj) - v3(s.vi) - cross(0.5 * s.r * (v3(s.wj) + v3(s.wi)), nh), nh);
    (vn < 0.0 ? closing : opening)++;
    const double fscale = 1.0 + norm(v3(g.f));
    EXPECT_NEAR(in.f.x, g.f[0], 1e-12 * fscale);
    EXPECT_NEAR(in.f.y, g.f[1], 1e-12 * fscale);
    EXPECT_NEAR(in.f.z, g.f[2], 1e-12 * fscale);
    const V3 ti = in.qi * V3{in.n_cross_ftan.x, in.n_cross_ftan.y, in.n_cross_ftan.z};
    const V3 tj = in.qj * V3{in.n_cross_ftan.x, in.n_cross_ftan.y, in.n_cross_ftan.z};
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(ti[k], g.ti[k], 1e-12 * fscale * s.r);
      EXPECT_NEAR(tj[k], g.tj[k], 1e-12 * fscale * s.r);
    }
    EXPECT_NEAR(in.epot, g.epot, 1e-12 * (c.alpha + std::fabs(g.epot)));
    EXPECT_NEAR(in.ediss, g.ediss, 1e-12 * std::fabs(g.ediss) + 1e-18);
    for (int k = 0; k < NHIST; ++k) EXPECT_NEAR(hi[k], hg[k], 1e-12 * (1.0 + std::fabs(hg[k])));
  }
  EXPECT_GT(inline_cases, 1000);
  EXPECT_GT(closing, 300);
  EXPECT_GT(opening, 300);
}
