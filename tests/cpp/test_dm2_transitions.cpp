// Unit tests of the DM2 pair law (lammps-pkg-dm2/src/dm2_law.cpp) at the transitions a pair at
// rest does not exercise: the energy a link releases when it breaks (tension, shear) for a pair
// in motion with a plastic stretch and a shear spring, and the tangential spring carried into a
// new tangent plane when the pair turns. Expected values are written out here from Eq. 5 and the
// state of the pair (std::pow only), or are conservation laws (energy ledger of velocity Verlet
// through a break, at two time steps: second order). Tolerances are stated with each assertion.

#include "dm2_law.h"
#include "dm2_test_pair.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

using namespace DM2;

namespace {



// U(r) + alpha of Eq. 5 (zero at r0), independently of dm2_law.cpp
double eq5_energy(const Coeffs &c, double r)
{
  return c.alpha / (c.n - c.m) * (c.m * std::pow(c.r0 / r, c.n) - c.n * std::pow(c.r0 / r, c.m)) +
         c.alpha;
}

// alpha, r0 not 1 so that a missing factor shows
Coeffs base_coeffs()
{
  Coeffs c;
  c.alpha = 2.0;
  c.m = 1.0;
  c.n = 2.0;
  c.r0 = 1.5;
  c.rmin = 0.9 * c.r0;
  c.rmax = 1.1 * c.r0;
  return c;
}

const V3 NH = unit({2.0, -3.0, 6.0});


// rotation of a about the unit axis k by angle th (Rodrigues)
V3 rotate(const V3 &a, const V3 &k, double th)
{
  return std::cos(th) * a + std::sin(th) * cross(k, a) + (1.0 - std::cos(th)) * dot(k, a) * k;
}

}    // namespace

// ================================================================================================
// the energy a link releases when it breaks

TEST(Dm2Break, TensionBreakReleasesTheEnergyAtTheDriftMidpoint)
{
  // A linked pair with a plastic stretch dp, a shear spring dt_old and a stored damping force,
  // moving apart at vnn (plus a tangential and a spin part), one step past rmax. The bond's
  // force acted until the middle of the last drift, so what it leaves behind is
  //   U(r - dp - vnn dt / 2) + kt |dt_old|^2 / 2 + (second half kick of the stored damping)
  // (model.md §3; the value at r - dp, the end of the drift, is first order in dt: see the
  // ledger test below). The midpoint energy differs from U(r - dp) by ~F vnn dt / 2 = 3e-4 of
  // the released energy here, 1e9 times the round-off (1e-13 relative) the test allows.
  Coeffs c = base_coeffs();
  c.kt = 40.0;
  c.cn = 0.3;
  c.ct = 0.2;
  ASSERT_EQ(c.setup(), nullptr);
  const double dt = 1.0e-3, dp = 0.004 * c.r0, r = c.rmax * (1.0 + 1e-4);
  const V3 t = tangent_of(NH);
  const V3 spring = 0.002 * c.r0 * t;
  const V3 fdprev = 0.05 * NH + 0.01 * t;
  double hist[NHIST] = {};
  hist[H_LINK] = 1.0;
  hist[H_DPL] = dp;
  put(hist + H_DTX, spring);
  put(hist + H_FDX, fdprev);
  PairState s = make_state(NH, r, dt);
  const double vnn = 0.9;
  put(s.vi, -0.3 * NH + 0.2 * t);
  put(s.vj, (vnn - 0.3) * NH - 0.1 * t);
  put(s.wi, 0.7 * cross(NH, t));    // spin: a tangential contact velocity only
  PairResult out;
  compute_pair(c, s, hist, out);
  ASSERT_EQ(out.event, EV_BREAK_TENSION);
  ASSERT_EQ(out.active, 0);
  // contact velocity (Eq. 6): v_j - v_i - (qj w_j + qi w_i) x n; the stored damping force did
  // its second half kick's work on it (ct > 0)
  const double qi = r * s.radi / (s.radi + s.radj);
  const V3 vs = v3(s.vj) - v3(s.vi) - cross(qi * v3(s.wi), NH);
  ASSERT_NEAR(dot(vs, NH), vnn, 1e-15);
  const double expected = eq5_energy(c, r - dp - 0.5 * vnn * dt) +
      0.5 * c.kt * dot(spring, spring) + 0.5 * dt * dot(fdprev, vs);
  EXPECT_NEAR(out.ediss, expected, 1e-13 * expected);
  // the two wrong points this must tell apart: the end of the drift, without dp
  EXPECT_GT(std::fabs(eq5_energy(c, r - dp) - eq5_energy(c, r - dp - 0.5 * vnn * dt)),
            1e-4 * expected);
}

namespace {
// Two elements of mass 1 on the x axis, linked at r0, separating at v0: velocity Verlet as
// LAMMPS does it (setup force, then half kick, drift, force, half kick). Returns the relative
// error (E - E0) / E0 at the end, E = kinetic + epot + sum of ediss, after the bond broke and
// the two fly apart (then E is constant: the error is that of the break and the run before it).
struct BreakLedger {
  double err = 0.0;
  int broke_at = -1;
};
BreakLedger break_ledger(const Coeffs &c, double v0, double dt, int nsteps)
{
  double x[2] = {0.0, c.r0}, v[2] = {-0.5 * v0, 0.5 * v0};
  double hist[NHIST] = {1.0};
  PairResult out;
  auto force = [&](int setup) {
    compute_pair(c, axial_pair(c, x, v, dt, setup), hist, out);
    return out.f[0];
  };
  double f = force(1);
  const double e0 = 0.5 * (v[0] * v[0] + v[1] * v[1]) + out.epot;
  double ediss = out.ediss;
  BreakLedger L;
  for (int step = 1; step <= nsteps; ++step) {
    v[0] += 0.5 * dt * f;
    v[1] -= 0.5 * dt * f;
    x[0] += dt * v[0];
    x[1] += dt * v[1];
    f = force(0);
    v[0] += 0.5 * dt * f;
    v[1] -= 0.5 * dt * f;
    ediss += out.ediss;
    if (out.event == EV_BREAK_TENSION) L.broke_at = step;
    const double e = 0.5 * (v[0] * v[0] + v[1] * v[1]) + out.epot + ediss;
    L.err = (e - e0) / e0;
  }
  return L;
}
}    // namespace

TEST(Dm2Break, VerletLedgerThroughATensionBreakIsSecondOrder)
{
  // Kinetic energy of the relative motion 3x the bond energy at rmax: the pair separates, the
  // bond breaks (after 34 steps at dt = 0.02/omega), the two fly apart. kinetic + epot +
  // released/dissipated must stay at E0 with an error O(dt^2): ~4x smaller at dt / 2. Measured
  // (rs = rmax; rs = 1.05 r0, a plastic stretch before the break): relative errors 6.4e-5 and
  // 1.0e-4 at dt, ratios 4.0 and 3.3 for dt -> dt/2 (the break's phase within the drift is not
  // the same at both steps). With the released energy taken at the end of the drift (r - dp)
  // the errors are 5e-3 .. 8e-3 with ratio 2.0 (first order); at r, 0.24; not released, 0.1 ..
  // 0.33. Bounds: 2e-4 (2x the larger measured error), ratio 2.8 .. 5.5.
  for (double rs : {-1.0, 1.05}) {
    Coeffs c = base_coeffs();
    c.rs = rs < 0.0 ? -1.0 : rs * c.r0;
    ASSERT_EQ(c.setup(), nullptr);
    const double mu = 0.5, omega = std::sqrt(c.kn / mu);
    const double v0 = std::sqrt(2.0 * 3.0 * eq5_energy(c, c.rmax) / mu);
    const double dt = 0.02 / omega;
    const int nsteps = 2000;    // the break comes after ~70 (rs = rmax) or more steps
    const BreakLedger a = break_ledger(c, v0, dt, nsteps);
    const BreakLedger b = break_ledger(c, v0, 0.5 * dt, 2 * nsteps);
    ASSERT_GT(a.broke_at, 0) << "rs " << rs;
    ASSERT_GT(b.broke_at, 0) << "rs " << rs;
    EXPECT_LT(std::fabs(a.err), 2e-4) << "rs " << rs << " dt/2: " << b.err;
    const double ratio = std::fabs(a.err / b.err);
    EXPECT_GT(ratio, 2.8) << "rs " << rs << " errors " << a.err << " " << b.err;
    EXPECT_LT(ratio, 5.5) << "rs " << rs << " errors " << a.err << " " << b.err;
  }
}

TEST(Dm2Break, ShearBreakReleasesTheLinksEnergyLessTheContacts)
{
  // A linked pair at rest radially, its shear spring at the cap kt gammay r, its accumulated
  // plastic shear strain just short of gammares, with a plastic stretch dp, dragged tangentially
  // one more step: the slip (kt gammay r x slip) is dissipated, the strain passes gammares and
  // the link breaks. It releases the energy of the link, U(r - dp) + kt (gammay r)^2 / 2, less
  // what the unlinked pair keeps: U(r) if still in contact (r <= r0), nothing beyond.
  // Exact (round-off, 1e-13 relative); U(r - dp) differs from U(r) by >= 5 % of the released
  // energy here.
  Coeffs c = base_coeffs();
  c.kt = 40.0;
  c.gammay = 0.01;
  c.gammares = 0.05;
  ASSERT_EQ(c.setup(), nullptr);
  const V3 t = tangent_of(NH);
  for (double x : {1.02, 0.97}) {
    const double r = x * c.r0, lim = c.gammay * r, dp = 0.01 * c.r0;
    const double dt = 1.0e-3, u = 0.5, slip = u * dt;
    double hist[NHIST] = {};
    hist[H_LINK] = 1.0;
    hist[H_DPL] = dp;
    hist[H_GPL] = c.gammares - 0.5 * slip / r;
    put(hist + H_DTX, lim * t);
    PairState s = make_state(NH, r, dt);
    put(s.vj, u * t);
    PairResult out;
    compute_pair(c, s, hist, out);
    ASSERT_EQ(out.event, EV_BREAK_SHEAR) << "x " << x;
    const double elink = eq5_energy(c, r - dp) + 0.5 * c.kt * lim * lim;
    const double econtact = r <= c.r0 ? eq5_energy(c, r) : 0.0;
    const double expected = c.kt * lim * slip + elink - econtact;
    EXPECT_NEAR(out.ediss, expected, 1e-13 * expected) << "x " << x;
    EXPECT_GT(std::fabs(eq5_energy(c, r - dp) - eq5_energy(c, r)), 0.05 * expected);
    // what is left is the unlinked contact's energy (or nothing)
    EXPECT_NEAR(out.epot, econtact, 1e-13 * c.alpha) << "x " << x;
  }
}

// ================================================================================================
// the tangential spring turned into the new tangent plane

TEST(Dm2Spring, RotatedSpringKeepsItsMagnitude)
{
  // A linked pair with a shear spring dt_old in its tangent plane turns (no relative motion at
  // the contact point in this step, so nothing is added to the spring): the spring is carried
  // into the new tangent plane along the projection of dt_old, with its length kept (the
  // elastic energy kt |dt|^2 / 2 is neither made nor lost by a rotation). Without the rescaling
  // the length would shrink by the cosine of the tilt (here 0.64 .. 0.98). Round-off: 1e-14.
  Coeffs c = base_coeffs();
  c.kt = 40.0;    // no yield strain: the spring stays elastic
  ASSERT_EQ(c.setup(), nullptr);
  const V3 t = tangent_of(NH), b = cross(NH, t);
  const double mag = 0.003 * c.r0;
  for (double th : {0.2, 0.5, 0.9}) {
    for (const V3 &axis : {t, b, unit(t + 2.0 * b)}) {
      const V3 dt_old = mag * unit(t + 0.5 * b);
      const V3 n2 = rotate(NH, axis, th);
      double hist[NHIST] = {};
      hist[H_LINK] = 1.0;
      put(hist + H_DTX, dt_old);
      PairState s = make_state(n2, c.r0, 1.0e-3);    // at r0: no central force
      PairResult out;
      compute_pair(c, s, hist, out);
      ASSERT_EQ(out.linked, 1);
      const V3 dt_new = v3(hist + H_DTX);
      const V3 proj = dt_old - dot(dt_old, n2) * n2;
      ASSERT_GT(norm(proj), 0.5 * mag);
      const V3 expected = (mag / norm(proj)) * proj;
      EXPECT_NEAR(norm(dt_new), mag, 1e-14 * mag) << "th " << th;
      EXPECT_NEAR(norm(dt_new - expected), 0.0, 1e-14 * mag) << "th " << th;
      EXPECT_NEAR(dot(dt_new, n2), 0.0, 1e-14 * mag) << "th " << th;
      // the force on i is the spring's, kt dt (j's displacement drags i along), tangential
      EXPECT_NEAR(norm(v3(out.f) - c.kt * expected), 0.0, 1e-14 * c.kt * mag) << "th " << th;
      // and its energy is that of the spring before the turn
      EXPECT_NEAR(out.epot, 0.5 * c.kt * mag * mag, 1e-14 * c.kt * mag * mag) << "th " << th;
      EXPECT_EQ(out.ediss, 0.0);
    }
  }
}
