// Unit tests of the DM2 pair law (lammps-pkg-dm2/src/dm2_law.cpp), without LAMMPS.
//
// Every test compares the law with an analytic value or a conservation law written out here,
// independently of the law's own formulas (lammps-pkg-dm2/doc/model.md §3; Yano & Horie, PRB 59,
// 13672, Eqs. 5, 6, 14, Table I, Fig. 3). The tolerance of each assertion and its reason are
// stated next to it.
//
// Conventions of the law (dm2_law.h): del = x_j - x_i, n = del / r; PairResult::f is the force on
// i (j gets -f); fcentral > 0 is repulsive; epot = U(r) + alpha (zero at r0).

#include "dm2_law.h"
#include "dm2_test_pair.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <utility>
#include <vector>

using namespace DM2;

namespace {


constexpr double EPS = std::numeric_limits<double>::epsilon();


// ---- Eq. (5) written out independently of dm2_law.cpp (std::pow only) ----

// repulsive central force (> 0 pushes the two elements apart); Eq. 5 gives the force on i along
// n_ij as -(alpha m n / (r0 (n - m))) [(r/r0)^-(n+1) - (r/r0)^-(m+1)], i.e. minus this value
double eq5_force(double alpha, double m, double n, double r0, double r)
{
  return alpha * m * n / (r0 * (n - m)) *
         (std::pow(r / r0, -(n + 1.0)) - std::pow(r / r0, -(m + 1.0)));
}
// U(r) of Eq. 5, U(r0) = -alpha
double eq5_energy(double alpha, double m, double n, double r0, double r)
{
  return alpha / (n - m) * (m * std::pow(r0 / r, n) - n * std::pow(r0 / r, m));
}
// k-th derivative of (r0/r)^p with respect to r: (-1)^k p (p+1)..(p+k-1) (r0/r)^p / r^k
double dpow(double p, int k, double r0, double r)
{
  double f = std::pow(r0 / r, p);
  for (int j = 0; j < k; ++j) f *= -(p + j) / r;
  return f;
}
double eq5_energy_deriv(double alpha, double m, double n, double r0, double r, int k)
{
  return alpha / (n - m) * (m * dpow(n, k, r0, r) - n * dpow(m, k, r0, r));
}

// coefficients of a pair: alpha, r0 deliberately not 1 so that a missing factor shows
Coeffs make_coeffs(double m = 1.0, double n = 2.0)
{
  Coeffs c;
  c.alpha = 2.0;
  c.m = m;
  c.n = n;
  c.r0 = 1.5;
  c.rmin = 0.9 * c.r0;
  c.rmax = 1.05 * c.r0;
  return c;
}


const V3 NH = unit({2.0, -3.0, 6.0});    // |(2,-3,6)| = 7

// a unit vector perpendicular to nh

}    // namespace

// ================================================================================================
// Coeffs::setup()

TEST(Dm2Setup, ValidCoefficientsAndDerivedValues)
{
  Coeffs c = make_coeffs(1.5, 3.7);
  c.rmax = 1.1 * c.r0;
  ASSERT_EQ(c.setup(), nullptr);
  const double a = c.alpha, m = c.m, n = c.n, r0 = c.r0;
  // derived values against their definitions: a few ulps of round-off, 1e-14 relative
  EXPECT_NEAR(c.kn, a * m * n / (r0 * r0), 1e-14 * c.kn);
  EXPECT_NEAR(c.fpre, a * m * n / (r0 * (n - m)), 1e-14 * c.fpre);
  EXPECT_NEAR(c.epre, a / (n - m), 1e-14 * c.epre);
  EXPECT_NEAR(c.xpeak, std::pow((n + 1) / (m + 1), 1 / (n - m)), 1e-14);
  // rs defaults to rmax, and the 0 K yield force is the tension at rs (1e-13: pow round-off)
  EXPECT_EQ(c.rs, c.rmax);
  EXPECT_NEAR(c.fys, -eq5_force(a, m, n, r0, c.rmax), 1e-13 * c.fpre);
  EXPECT_FALSE(c.m1n2);
  Coeffs c12 = make_coeffs(1.0, 2.0);
  ASSERT_EQ(c12.setup(), nullptr);
  EXPECT_TRUE(c12.m1n2);
}

TEST(Dm2Setup, RejectsInconsistentCoefficients)
{
  // each case: a modification of a valid set and a word the message must contain
  struct Case {
    const char *what;
    void (*modify)(Coeffs &);
    const char *word;
  };
  const std::vector<Case> cases = {
      {"n == m", [](Coeffs &c) { c.n = c.m; }, "n"},
      {"n < m", [](Coeffs &c) { c.m = 3.0; c.n = 2.0; }, "n"},
      {"alpha == 0", [](Coeffs &c) { c.alpha = 0.0; }, "alpha"},
      {"alpha < 0", [](Coeffs &c) { c.alpha = -1.0; }, "alpha"},
      {"rmin > r0", [](Coeffs &c) { c.rmin = 1.01 * c.r0; }, "rmin"},
      {"rmax < r0", [](Coeffs &c) { c.rmax = 0.99 * c.r0; }, "rmax"},
      {"cn < 0", [](Coeffs &c) { c.cn = -0.1; }, "cn"},
      {"ct < 0", [](Coeffs &c) { c.ct = -0.1; }, "ct"},
      {"kt < 0", [](Coeffs &c) { c.kt = -1.0; }, "kt"},
      {"mu > 0, kt = 0", [](Coeffs &c) { c.mu = 0.3; c.kt = 0.0; }, "kt"},
  };
  for (const auto &k : cases) {
    Coeffs c = make_coeffs();
    ASSERT_EQ(c.setup(), nullptr) << "base set must be valid";
    c = make_coeffs();
    k.modify(c);
    const char *msg = c.setup();
    ASSERT_NE(msg, nullptr) << k.what << " accepted";
    EXPECT_NE(std::string(msg).find(k.word), std::string::npos) << k.what << ": " << msg;
  }
}

// ================================================================================================
// 1. Central force and energy, Eq. (5)

TEST(Dm2Central, ForceAndEnergyMatchEq5)
{
  const std::vector<std::pair<double, double>> mn = {{1, 2}, {2, 4}, {6, 12}, {1.5, 3.7}};
  for (const auto &p : mn) {
    Coeffs c = make_coeffs(p.first, p.second);
    ASSERT_EQ(c.setup(), nullptr);
    const double a = c.alpha, m = c.m, n = c.n, r0 = c.r0;
    for (int i = 0; i <= 45; ++i) {
      const double r = r0 * (0.85 + 0.01 * i);
      const double fref = eq5_force(a, m, n, r0, r);
      const double eref = eq5_energy(a, m, n, r0, r) + a;
      // the same formula evaluated in another order: round-off of pow and of the difference of
      // two terms of size <= fpre (0.85)^-(n+1) ~ 10 fpre for n = 12; 1e-13 of that scale
      const double fscale = c.fpre * std::pow(0.85, -(n + 1));
      EXPECT_NEAR(central_force(c, r), fref, 1e-13 * fscale) << "m=" << m << " n=" << n
                                                                << " r/r0=" << r / r0;
      // energy: U + alpha is a difference of terms of size ~ alpha (0.85)^-n; 1e-13 of that
      const double escale = a * std::pow(0.85, -n) * n / (n - m);
      EXPECT_NEAR(central_energy(c, r), eref, 1e-13 * escale) << "m=" << m << " n=" << n
                                                                 << " r/r0=" << r / r0;
    }
    // zero of force and energy at r0: both formulas give an exact 0 there, allow 1e-15 scale
    EXPECT_NEAR(central_force(c, r0), 0.0, 1e-15 * c.fpre);
    EXPECT_NEAR(central_energy(c, r0), 0.0, 1e-15 * a);
  }
  // the m = 1, n = 2 convention quoted in the brief: U + alpha = alpha (1 - r0/r)^2
  Coeffs c = make_coeffs(1.0, 2.0);
  ASSERT_EQ(c.setup(), nullptr);
  for (double x : {0.85, 0.9, 1.1, 1.3}) {
    const double r = x * c.r0, q = 1.0 - c.r0 / r;
    EXPECT_NEAR(central_energy(c, r), c.alpha * q * q, 1e-14 * c.alpha);    // round-off
  }
}

TEST(Dm2Central, ForceIsMinusEnergyDerivative)
{
  const std::vector<std::pair<double, double>> mn = {{1, 2}, {2, 4}, {6, 12}, {1.5, 3.7}};
  for (const auto &p : mn) {
    Coeffs c = make_coeffs(p.first, p.second);
    ASSERT_EQ(c.setup(), nullptr);
    const double a = c.alpha, m = c.m, n = c.n, r0 = c.r0;
    const double h = 1.0e-4 * r0;
    for (int i = 0; i <= 45; ++i) {
      const double r = r0 * (0.85 + 0.01 * i);
      const double ep = central_energy(c, r + h), em = central_energy(c, r - h);
      const double fd = -(ep - em) / (2.0 * h);
      // central difference: (U(r+h) - U(r-h)) / 2h = U'(r) + h^2/6 U'''(xi), xi in [r-h, r+h];
      // bound U''' by its largest value at r-h, r, r+h times 1.1 (h/r = 1e-4: U''' varies by
      // ~1e-3 across the interval); plus round-off ~ 4 eps |U| / h of the two evaluations
      double u3 = 0.0;
      for (double x : {r - h, r, r + h})
        u3 = std::max(u3, std::fabs(eq5_energy_deriv(a, m, n, r0, x, 3)));
      const double tol = 1.1 * h * h / 6.0 * u3 + 4.0 * EPS * std::max(std::fabs(ep),
                                                                         std::fabs(em)) / h;
      EXPECT_NEAR(central_force(c, r), fd, tol) << "m=" << m << " n=" << n << " r/r0=" << r / r0;
    }
    // U''(r0) = alpha m n / r0^2 = Coeffs::kn, by a second central difference:
    // (U(r0+h) - 2U(r0) + U(r0-h)) / h^2 = U'' + h^2/12 U''''(xi); round-off ~ 8 eps alpha / h^2
    const double h2 = 1.0e-3 * r0;
    const double d2 = (central_energy(c, r0 + h2) - 2.0 * central_energy(c, r0) +
                       central_energy(c, r0 - h2)) / (h2 * h2);
    const double u4 = std::max(std::fabs(eq5_energy_deriv(a, m, n, r0, r0 - h2, 4)),
                               std::fabs(eq5_energy_deriv(a, m, n, r0, r0 + h2, 4)));
    EXPECT_NEAR(d2, a * m * n / (r0 * r0), 1.1 * h2 * h2 / 12.0 * u4 + 8.0 * EPS * a / (h2 * h2));
    EXPECT_NEAR(c.kn, a * m * n / (r0 * r0), 1e-14 * c.kn);    // definition, round-off
  }
}

// ================================================================================================
// 2. Table I: every transition, two elements at rest

namespace {
struct Table1 : public ::testing::Test {
  Coeffs c;
  double hist[NHIST] = {};
  PairResult out{};
  void SetUp() override
  {
    c = make_coeffs();
    c.rmax = 1.1 * c.r0;
    ASSERT_EQ(c.setup(), nullptr);
  }
  void at(double r)
  {
    PairState s = make_state(NH, r);
    compute_pair(c, s, hist, out);
  }
  // force on i is exactly central: -fc n with fc from Eq. 5; 1e-13 of fpre: pow round-off
  void expect_central(double r, const char *what)
  {
    const double fref = eq5_force(c.alpha, c.m, c.n, c.r0, r);
    EXPECT_NEAR(out.fcentral, fref, 1e-13 * c.fpre) << what << " r/r0=" << r / c.r0;
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(out.f[k], -fref * NH[k], 1e-13 * c.fpre) << what << " r/r0=" << r / c.r0;
    EXPECT_NEAR(out.epot, eq5_energy(c.alpha, c.m, c.n, c.r0, r) + c.alpha, 1e-13 * c.alpha);
  }
  void expect_no_force(const char *what)
  {
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(out.f[k], 0.0) << what;    // exactly zero: the law returns early
      EXPECT_EQ(out.ti[k], 0.0) << what;
      EXPECT_EQ(out.tj[k], 0.0) << what;
    }
    EXPECT_EQ(out.epot, 0.0) << what;
    EXPECT_EQ(out.active, 0) << what;
  }
};
}    // namespace

TEST_F(Table1, UnlinkedInContactIsRepulsiveOnlyAndDoesNotLink)
{
  for (double x : {0.95, 0.91, 1.0}) {
    std::fill(hist, hist + NHIST, 0.0);
    at(x * c.r0);
    expect_central(x * c.r0, "unlinked contact");
    EXPECT_GE(out.fcentral, 0.0);    // repulsive (or zero at r0)
    EXPECT_EQ(out.event, EV_NONE);
    EXPECT_EQ(out.linked, 0);
    EXPECT_EQ(out.active, 1);
    EXPECT_EQ(hist[H_LINK], 0.0);
  }
}

TEST_F(Table1, UnlinkedAtOrBelowRminLinks)
{
  for (double r : {c.rmin, 0.85 * c.r0}) {
    std::fill(hist, hist + NHIST, 0.0);
    at(r);
    EXPECT_EQ(out.event, EV_LINK) << "r/r0=" << r / c.r0;
    EXPECT_EQ(out.linked, 1);
    EXPECT_EQ(hist[H_LINK], 1.0);
    expect_central(r, "new link");
    // a linked pair compressed further stays linked without a second link event
    at(r * 0.99);
    EXPECT_EQ(out.event, EV_NONE);
    EXPECT_EQ(out.linked, 1);
  }
}

TEST_F(Table1, LinkedPairFeelsTensionUpToRmax)
{
  for (double r : {0.95 * c.r0, 1.02 * c.r0, 1.07 * c.r0, c.rmax}) {
    std::fill(hist, hist + NHIST, 0.0);
    hist[H_LINK] = 1.0;
    at(r);
    expect_central(r, "linked");
    if (r > c.r0) {    // tension: i pulled towards j
      EXPECT_LT(out.fcentral, 0.0);
      EXPECT_GT(dot(v3(out.f), NH), 0.0);
    }
    EXPECT_EQ(out.event, EV_NONE);
    EXPECT_EQ(out.linked, 1);
    EXPECT_EQ(out.active, 1);
    EXPECT_EQ(hist[H_LINK], 1.0);
  }
}

TEST_F(Table1, LinkedPairBreaksPastRmaxAndReleasesItsEnergy)
{
  const double r = c.rmax * (1.0 + 1e-9);
  hist[H_LINK] = 1.0;
  at(r);
  EXPECT_EQ(out.event, EV_BREAK_TENSION);
  EXPECT_EQ(out.linked, 0);
  expect_no_force("broken");
  for (int k = 0; k < NHIST; ++k) EXPECT_EQ(hist[k], 0.0) << "slot " << k;
  // released energy: U(r) + alpha of the bond at the breaking distance (1e-13: round-off)
  const double eb = eq5_energy(c.alpha, c.m, c.n, c.r0, r) + c.alpha;
  EXPECT_GT(eb, 0.0);
  EXPECT_NEAR(out.ediss, eb, 1e-13 * eb);
}

TEST_F(Table1, UnlinkedBeyondR0HasNoForce)
{
  for (double x : {1.0 + 1e-12, 1.05, 1.1, 2.0}) {
    std::fill(hist, hist + NHIST, 0.0);
    at(x * c.r0);
    expect_no_force("unlinked beyond r0");
    EXPECT_EQ(out.event, EV_NONE);
    EXPECT_EQ(out.linked, 0);
    EXPECT_EQ(out.ediss, 0.0);
  }
}

TEST_F(Table1, FullCycleBrokenPairRelinksOnlyAtRmin)
{
  // approach from afar, link at rmin, pull apart, break, come back: repulsive only until rmin
  struct Stage {
    double x;       // r / r0
    int linked;     // expected link state after the step
    int event;      // expected event
    int active;     // expected activity
  };
  const std::vector<Stage> path = {
      {1.20, 0, EV_NONE, 0},   {1.05, 0, EV_NONE, 0}, {0.95, 0, EV_NONE, 1},
      {0.90, 1, EV_LINK, 1},   {0.95, 1, EV_NONE, 1}, {1.05, 1, EV_NONE, 1},
      {1.10, 1, EV_NONE, 1},   {1.11, 0, EV_BREAK_TENSION, 0},
      {1.05, 0, EV_NONE, 0},   {0.97, 0, EV_NONE, 1}, {0.9001, 0, EV_NONE, 1},
      {1.02, 0, EV_NONE, 0},   {0.95, 0, EV_NONE, 1}, {0.89, 1, EV_LINK, 1},
      {1.05, 1, EV_NONE, 1},
  };
  for (const auto &st : path) {
    const double r = st.x * c.r0;
    at(r);
    EXPECT_EQ(out.linked, st.linked) << "r/r0=" << st.x;
    EXPECT_EQ(out.event, st.event) << "r/r0=" << st.x;
    EXPECT_EQ(out.active, st.active) << "r/r0=" << st.x;
    if (st.active) {
      expect_central(r, "cycle");
      if (!st.linked) {
        EXPECT_GE(out.fcentral, 0.0) << "unlinked contact must not pull";
      }
    } else {
      expect_no_force("cycle, inactive");
    }
  }
}

// ================================================================================================
// 3. Damping at the contact point, Eqs. (6) and (14)

namespace {
// linked pair at r = r0 (zero central force), only damping on
Coeffs damping_coeffs(double cn, double ct)
{
  Coeffs c = make_coeffs();
  c.cn = cn;
  c.ct = ct;
  EXPECT_EQ(c.setup(), nullptr);
  return c;
}
}    // namespace

TEST(Dm2Damping, CentralDampingIsCnTimesNormalVelocity)
{
  const Coeffs c = damping_coeffs(0.7, 0.0);
  // j approaches i along n at speed u: the force on i points away from j (along -n)
  {
    double hist[NHIST] = {1.0};
    PairState s = make_state(NH, c.r0);
    const double u = 0.3;
    put(s.vj, -u * NH);
    PairResult out;
    compute_pair(c, s, hist, out);
    // f_i = cn v_n n with v_n = -u; round-off only (1e-14 of cn u)
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(out.f[k], -c.cn * u * NH[k], 1e-14 * c.cn * u);
    EXPECT_LT(dot(v3(out.f), NH), 0.0);    // pushes i away from j
  }
  // arbitrary velocities: only the normal part of v_j - v_i matters when ct = 0
  {
    double hist[NHIST] = {1.0};
    PairState s = make_state(NH, c.r0);
    const V3 vi = {0.3, -0.2, 0.5}, vj = {-0.4, 0.1, 0.25};
    put(s.vi, vi);
    put(s.vj, vj);
    PairResult out;
    compute_pair(c, s, hist, out);
    const double vn = dot(vj - vi, NH);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(out.f[k], c.cn * vn * NH[k], 1e-14 * c.cn);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(out.ti[k], 0.0, 1e-15);    // central: no torque
  }
}

TEST(Dm2Damping, TangentialDampingIsCtTimesTangentialVelocity)
{
  const Coeffs c = damping_coeffs(0.7, 0.4);
  double hist[NHIST] = {1.0};
  PairState s = make_state(NH, c.r0);
  const V3 vi = {0.3, -0.2, 0.5}, vj = {-0.4, 0.1, 0.25};
  put(s.vi, vi);
  put(s.vj, vj);
  PairResult out;
  compute_pair(c, s, hist, out);
  const V3 vrel = vj - vi;
  const double vn = dot(vrel, NH);
  const V3 vt = vrel - vn * NH;
  const V3 fexp = c.cn * vn * NH + c.ct * vt;
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(out.f[k], fexp[k], 1e-14);    // round-off, |f| ~ 0.5
  // torques of the tangential force at the contact point q_ij n from i and -q_ji n from j
  const double qi = s.r * s.radi / (s.radi + s.radj), qj = s.r * s.radj / (s.radi + s.radj);
  const V3 ti = cross(qi * NH, c.ct * vt), tj = cross(-qj * NH, -1.0 * (c.ct * vt));
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(out.ti[k], ti[k], 1e-14);
    EXPECT_NEAR(out.tj[k], tj[k], 1e-14);
  }
}

TEST(Dm2Damping, DissipationPerStepIsCnVn2PlusCtVt2TimesDt)
{
  const Coeffs c = damping_coeffs(0.7, 0.4);
  const V3 vi = {0.3, -0.2, 0.5}, vj = {-0.4, 0.1, 0.25};
  const V3 vrel = vj - vi;
  const double vn = dot(vrel, NH);
  const V3 vt = vrel - vn * NH;
  const V3 fd = c.cn * vn * NH + c.ct * vt;    // damping force on i
  const double dt = 2.0e-3;
  // setup = 0 and the stored damping force of the previous step equal to this one: the work of
  // the two half kicks is (cn vn^2 + ct vt^2) dt; round-off, 1e-13 relative
  {
    double hist[NHIST] = {1.0};
    hist[H_FDX] = fd[0];
    hist[H_FDY] = fd[1];
    hist[H_FDZ] = fd[2];
    PairState s = make_state(NH, c.r0, dt);
    put(s.vi, vi);
    put(s.vj, vj);
    PairResult out;
    compute_pair(c, s, hist, out);
    const double expect = (c.cn * vn * vn + c.ct * dot(vt, vt)) * dt;
    EXPECT_NEAR(out.ediss, expect, 1e-13 * expect);
    // the damping force of this step is stored for the next one
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(hist[H_FDX + k], fd[k], 1e-14);
  }
  // setup = 1 (start of a run): a quarter of the step's work is tallied and half the force is
  // stored, so that the next step's tally completes the first half kick exactly (see the law)
  {
    double hist[NHIST] = {1.0};
    PairState s = make_state(NH, c.r0, dt);
    s.setup = 1;
    put(s.vi, vi);
    put(s.vj, vj);
    PairResult out;
    compute_pair(c, s, hist, out);
    const double expect = 0.25 * (c.cn * vn * vn + c.ct * dot(vt, vt)) * dt;
    EXPECT_NEAR(out.ediss, expect, 1e-13 * expect);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(hist[H_FDX + k], 0.5 * fd[k], 1e-14);
    // the force applied at setup is the full damping force
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(out.f[k], fd[k], 1e-14);
  }
}

TEST(Dm2Damping, RotationEntersTheContactVelocity)
{
  const Coeffs c = damping_coeffs(0.7, 0.4);
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    double hist[NHIST] = {1.0};
    PairState s = make_state(NH, c.r0);
    s.radi = 0.3 * c.r0;    // unequal radii: q_ij != q_ji
    s.radj = 0.8 * c.r0;
    const V3 vi = {u(rng), u(rng), u(rng)}, vj = {u(rng), u(rng), u(rng)};
    V3 wi = {u(rng), u(rng), u(rng)}, wj = {u(rng), u(rng), u(rng)};
    if (trial < 5) wj = {0, 0, 0};    // i spinning alone, then both
    put(s.vi, trial < 10 ? V3{0, 0, 0} : vi);
    put(s.vj, trial < 10 ? V3{0, 0, 0} : vj);
    put(s.wi, wi);
    put(s.wj, wj);
    PairResult out;
    compute_pair(c, s, hist, out);
    // relative velocity of the contact point, from the velocities of the two material points
    // there: x_i + q_ij n (on i) and x_j - q_ji n (on j), q_ij = r R_i / (R_i + R_j)
    const double qij = s.r * s.radi / (s.radi + s.radj), qji = s.r * s.radj / (s.radi + s.radj);
    const V3 vci = v3(s.vi) + cross(wi, qij * NH);
    const V3 vcj = v3(s.vj) + cross(wj, -qji * NH);
    const V3 vs = vcj - vci;
    // the same by Eq. 6: v_s = v_j - v_i - (q_ji w_j + q_ij w_i) x n
    const V3 vs6 = v3(s.vj) - v3(s.vi) - cross(qji * wj + qij * wi, NH);
    for (int k = 0; k < 3; ++k) ASSERT_NEAR(vs[k], vs6[k], 1e-14);    // test's own algebra
    const double vn = dot(vs, NH);
    const V3 vt = vs - vn * NH;
    const V3 fexp = c.cn * vn * NH + c.ct * vt;
    // |f| <~ 3 (cn, ct < 1, |v| < 3): round-off 1e-14
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(out.f[k], fexp[k], 1e-14) << "trial " << trial;
    if (trial < 10) {    // pure rotation: the contact velocity is tangential
      EXPECT_NEAR(dot(v3(out.f), NH), 0.0, 1e-14);
    }
  }
}

// ================================================================================================
// 4. Coulomb friction of an unlinked contact

namespace {
Coeffs friction_coeffs()
{
  Coeffs c = make_coeffs();
  c.mu = 0.4;
  c.kt = 50.0;
  c.cn = 0.5;
  EXPECT_EQ(c.setup(), nullptr);
  return c;
}
}    // namespace

TEST(Dm2Friction, SpringCappedAtMuTimesNormalForce)
{
  // contact/damping limited (the default) and full: the friction cap is the same (it clips the
  // normal force at zero), the normal force differs only when cn vn > fc
  for (bool limited : {true, false}) {
    Coeffs c = friction_coeffs();
    c.limit_damping = limited;
    ASSERT_EQ(c.setup(), nullptr);
    const V3 t = tangent_of(NH);
    const double r = 0.95 * c.r0;
    const double fc = eq5_force(c.alpha, c.m, c.n, c.r0, r);
    ASSERT_GT(fc, 0.0);
    // (vn, expected repulsive normal force): no normal motion; approaching (damping adds to the
    // repulsion); separating so fast that the net normal force would be attractive: zero when
    // limited, attractive with full damping; no friction either way
    const std::vector<std::pair<double, double>> cases = {
        {0.0, fc}, {-0.2, fc + 0.2 * c.cn}, {2.0 * fc / c.cn, 0.0}};
    for (const auto &cs : cases) {
      const double vn = cs.first, fn = cs.second, cap = c.mu * fn;
      double hist[NHIST] = {};
      const double u = 0.5, dt = 1.0e-3, ds = u * dt;    // imposed sliding of j along t
      double delta = 0.0;                                 // expected elastic displacement
      int capped = 0;
      for (int step = 0; step < 400; ++step) {
        const double sgn = step < 300 ? 1.0 : -1.0;      // reverse the sliding at step 300
        PairState s = make_state(NH, r, dt);
        put(s.vj, sgn * u * t + vn * NH);
        PairResult out;
        compute_pair(c, s, hist, out);
        ASSERT_EQ(out.linked, 0);
        ASSERT_EQ(out.active, 1);
        // expected: elastic-perfectly-plastic spring along t, |kt delta| <= mu Fn
        delta += sgn * ds;
        if (c.kt * std::fabs(delta) > cap) {
          delta = (delta > 0 ? 1.0 : -1.0) * cap / c.kt;
          ++capped;
        }
        const V3 f = v3(out.f);
        const double fnorm = dot(f, NH), ftan = dot(f, t);
        // normal force on i: cn vn - fc (repulsive = negative along n), the damping limited to
        // fc for a limited contact; round-off 1e-13
        const double fdn = limited ? std::min(c.cn * vn, fc) : c.cn * vn;
        EXPECT_NEAR(fnorm, fdn - fc, 1e-13) << (limited ? "limited" : "full");
        // tangential force kt delta, dragging i along j's sliding; its magnitude never exceeds
        // mu |F_n| (1e-12: round-off of the rescaling of the spring)
        EXPECT_NEAR(ftan, c.kt * delta, 1e-12) << "step " << step << " vn " << vn;
        EXPECT_LE(std::fabs(ftan), cap * (1.0 + 1e-12) + 1e-15) << "step " << step;
        EXPECT_NEAR(norm(f - fnorm * NH - ftan * t), 0.0, 1e-13);    // nothing else
      }
      if (fn > 0.0) {
        EXPECT_GT(capped, 100) << "the test must reach steady sliding";
      }
    }
  }
}

TEST(Dm2Friction, SteadySlidingDissipatesMuFnTimesSlip)
{
  // imposed steady sliding (positions fixed, j sliding at u along t, no normal motion, no
  // tangential damping): once the spring is at its cap mu Fn, the force on j is the constant
  // -mu Fn t and the spring energy is constant, so the energy dissipated per step must be the
  // work of the driver, mu Fn u dt, exactly (up to round-off).
  const Coeffs c = friction_coeffs();
  const V3 t = tangent_of(NH);
  const double r = 0.95 * c.r0;
  const double fn = eq5_force(c.alpha, c.m, c.n, c.r0, r), cap = c.mu * fn;
  double hist[NHIST] = {};
  const double u = 0.5, dt = 1.0e-3, ds = u * dt;
  double esum = 0.0, slip = 0.0;
  int nsteady = 0;
  for (int step = 0; step < 400; ++step) {
    PairState s = make_state(NH, r, dt);
    put(s.vj, u * t);
    PairResult out;
    compute_pair(c, s, hist, out);
    if (step >= 200) {    // the spring reached the cap after cap / (kt ds) ~ 11 steps
      ASSERT_NEAR(std::fabs(dot(v3(out.f), t)), cap, 1e-12 * cap);
      esum += out.ediss;
      slip += ds;
      ++nsteady;
    }
  }
  // 1e-9 relative: the expected value is exact, round-off of 200 sums is ~1e-14
  EXPECT_NEAR(esum, cap * slip, 1e-9 * cap * slip)
      << "relative excess " << (esum - cap * slip) / (cap * slip) << " over " << nsteady
      << " steps; kt ds / (2 mu Fn) = " << 0.5 * c.kt * ds / cap;
}

// ================================================================================================
// 5. Shear resistance of a linked pair

namespace {
Coeffs shear_coeffs()
{
  Coeffs c = make_coeffs();
  c.rmax = 1.1 * c.r0;
  c.kt = 40.0;
  c.gammay = 0.01;
  c.gammares = 0.05;
  EXPECT_EQ(c.setup(), nullptr);
  return c;
}
}    // namespace

TEST(Dm2Shear, ElasticPerfectlyPlasticAndBreaksPastGammares)
{
  const Coeffs c = shear_coeffs();
  const V3 t = tangent_of(NH);
  // r > r0: the broken pair is out of contact; r < r0: it stays a contact (repulsive only)
  for (double x : {1.02, 0.97}) {
    const double r = x * c.r0, lim = c.gammay * r;
    const double u = 0.37, dt = 1.0e-3, ds = u * dt;    // lim / ds not an integer
    double hist[NHIST] = {1.0};
    double delta = 0.0, gpl = 0.0;    // expected elastic displacement and plastic strain
    bool broke = false;
    int step = 0;
    for (; step < 2000 && !broke; ++step) {
      PairState s = make_state(NH, r, dt);
      put(s.vj, u * t);
      PairResult out;
      compute_pair(c, s, hist, out);
      // expected: delta grows by ds; past gammay r the excess is slip, gpl += slip / r
      delta += ds;
      if (delta > lim) {
        gpl += (delta - lim) / r;
        delta = lim;
      }
      if (gpl > c.gammares) {
        broke = true;
        EXPECT_EQ(out.event, EV_BREAK_SHEAR) << "x " << x << " step " << step;
        EXPECT_EQ(out.linked, 0);
        EXPECT_EQ(hist[H_LINK], 0.0);
        if (r > c.r0) {
          EXPECT_EQ(out.active, 0);
          for (int k = 0; k < 3; ++k) EXPECT_EQ(out.f[k], 0.0);
          for (int k = 0; k < NHIST; ++k) EXPECT_EQ(hist[k], 0.0);
        } else {
          // what remains is an unlinked contact: the repulsive central force only
          EXPECT_EQ(out.active, 1);
          const double fref = eq5_force(c.alpha, c.m, c.n, c.r0, r);
          for (int k = 0; k < 3; ++k) EXPECT_NEAR(out.f[k], -fref * NH[k], 1e-13 * c.fpre);
          // and it stays unlinked afterwards (rmin < r)
          PairState s2 = make_state(NH, r, dt);
          compute_pair(c, s2, hist, out);
          EXPECT_EQ(out.linked, 0);
          EXPECT_EQ(out.event, EV_NONE);
        }
        break;
      }
      ASSERT_EQ(out.event, EV_NONE) << "x " << x << " step " << step << " gpl " << gpl;
      ASSERT_EQ(out.linked, 1);
      const double ftan = dot(v3(out.f), t);
      // tangential force kt delta (dragging i along j), capped at kt gammay r; round-off 1e-12
      EXPECT_NEAR(ftan, c.kt * delta, 1e-12) << "x " << x << " step " << step;
      EXPECT_LE(ftan, c.kt * lim * (1.0 + 1e-12));
      // accumulated plastic strain: sum of slip / r; round-off of the sums, 1e-12
      EXPECT_NEAR(hist[H_GPL], gpl, 1e-12) << "x " << x << " step " << step;
      // the torques of the tangential force: q n x f_t on both elements (same sign)
      const double qi = r * s.radi / (s.radi + s.radj);
      const V3 ti = cross(qi * NH, ftan * t);
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(out.ti[k], ti[k], 1e-12);
    }
    EXPECT_TRUE(broke) << "x " << x;
    // closed form: step k (from 0) has a trial displacement (k + 1) ds, and
    // gpl = ((k + 1) ds - gammay r) / r > gammares first at k = floor((gammay + gammares) r / ds)
    const int kbreak = static_cast<int>(std::floor((c.gammay + c.gammares) * r / ds));
    EXPECT_EQ(step, kbreak) << "x " << x;
  }
}

TEST(Dm2Shear, SteadySlipDissipatesYieldForceTimesSlip)
{
  // imposed steady shear of a linked pair past yield: the tangential force is the constant
  // kt gammay r and the shear spring energy is constant, so the energy dissipated per step must
  // equal the work of the driver, kt gammay r u dt (exact; round-off only)
  Coeffs c = shear_coeffs();
  c.gammares = -1.0;    // never breaks
  ASSERT_EQ(c.setup(), nullptr);
  const V3 t = tangent_of(NH);
  const double r = c.r0, cap = c.kt * c.gammay * r;
  const double u = 0.3, dt = 1.0e-3, ds = u * dt;
  double hist[NHIST] = {1.0};
  double esum = 0.0, slip = 0.0;
  for (int step = 0; step < 400; ++step) {
    PairState s = make_state(NH, r, dt);
    put(s.vj, u * t);
    PairResult out;
    compute_pair(c, s, hist, out);
    if (step >= 200) {    // yield is reached after gammay r / ds = 50 steps
      ASSERT_NEAR(dot(v3(out.f), t), cap, 1e-12 * cap);
      esum += out.ediss;
      slip += ds;
    }
  }
  // 1e-9 relative: exact expectation, round-off of the sums ~1e-14
  EXPECT_NEAR(esum, cap * slip, 1e-9 * cap * slip)
      << "relative excess " << (esum - cap * slip) / (cap * slip)
      << "; kt ds / (2 kt gammay r) = " << 0.5 * ds / (c.gammay * r);
}

// ================================================================================================
// 6. Tension yield plateau

namespace {
Coeffs yield_coeffs()
{
  Coeffs c = make_coeffs();
  c.rs = 1.04 * c.r0;
  c.rmax = 1.3 * c.r0;
  c.tmelt = 1000.0;
  EXPECT_EQ(c.setup(), nullptr);
  return c;
}
// tension -F(r) of Eq. 5 (> 0 for r0 < r) and the distance where it equals f, by bisection
double tension(const Coeffs &c, double r) { return -eq5_force(c.alpha, c.m, c.n, c.r0, r); }
double bisect_root(const Coeffs &c, double f)
{
  const double xp = std::pow((c.n + 1) / (c.m + 1), 1 / (c.n - c.m));
  double lo = c.r0, hi = xp * c.r0;
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    (tension(c, mid) > f ? hi : lo) = mid;
  }
  return 0.5 * (lo + hi);
}
}    // namespace

TEST(Dm2Yield, YieldForceFallsLinearlyWithTemperature)
{
  const Coeffs c = yield_coeffs();
  const double f0 = tension(c, c.rs);    // f(rs), Eq. 5 at rs
  ASSERT_GT(f0, 0.0);
  // 1e-13 relative: round-off of pow
  EXPECT_NEAR(yield_force(c, 0.0), f0, 1e-13 * f0);
  EXPECT_NEAR(yield_force(c, 250.0), 0.75 * f0, 1e-13 * f0);
  EXPECT_NEAR(yield_force(c, 0.5 * c.tmelt), 0.5 * f0, 1e-13 * f0);
  EXPECT_EQ(yield_force(c, c.tmelt), 0.0);
  EXPECT_EQ(yield_force(c, 1.5 * c.tmelt), 0.0);
  Coeffs c0 = yield_coeffs();
  c0.tmelt = 0.0;    // no temperature dependence
  ASSERT_EQ(c0.setup(), nullptr);
  EXPECT_NEAR(yield_force(c0, 5000.0), f0, 1e-13 * f0);
}

TEST(Dm2Yield, TensileRootInvertsTheForce)
{
  const std::vector<std::pair<double, double>> mn = {{1, 2}, {2, 4}, {6, 12}, {1.5, 3.7}};
  for (const auto &p : mn) {
    Coeffs c = make_coeffs(p.first, p.second);
    ASSERT_EQ(c.setup(), nullptr);
    const double xp = std::pow((c.n + 1) / (c.m + 1), 1 / (c.n - c.m));
    const double fmax = tension(c, xp * c.r0);
    for (int i = 1; i < 100; ++i) {
      const double f = fmax * i / 100.0;
      const double r = tensile_root(c, f);
      EXPECT_GE(r, c.r0);
      EXPECT_LE(r, xp * c.r0 * (1 + 1e-14));
      // the force at the root: a few ulps of the force scale, 1e-13 fpre
      EXPECT_NEAR(tension(c, r), f, 1e-13 * c.fpre) << "m=" << c.m << " n=" << c.n << " f=" << f;
      // the root itself (away from the flat peak, where the slope is > 10% of kn): 1e-12 r0
      if (i <= 90) {
        EXPECT_NEAR(r, bisect_root(c, f), 1e-12 * c.r0) << "f/fmax " << i / 100.0;
      }
    }
    EXPECT_EQ(tensile_root(c, 0.0), c.r0);
    EXPECT_NEAR(tensile_root(c, 2.0 * fmax), xp * c.r0, 1e-14 * c.r0);
  }
}

TEST(Dm2Yield, PlateauCapUnloadingAndTemperature)
{
  const Coeffs c = yield_coeffs();
  for (double temp : {0.0, 0.5 * c.tmelt, c.tmelt, 1.5 * c.tmelt}) {
    const double cap = std::max(0.0, tension(c, c.rs) * (1.0 - temp / c.tmelt));
    const double ry = cap > 0.0 ? bisect_root(c, cap) : c.r0;
    double hist[NHIST] = {1.0};
    double dp = 0.0;    // expected plastic stretch
    bool plateau = false;
    auto step_to = [&](double r) {
      PairState s = make_state(NH, r);
      s.temp = temp;
      PairResult out;
      compute_pair(c, s, hist, out);
      return out;
    };
    // load: r0 -> 1.2 r0 (past rs, short of rmax)
    for (int i = 0; i <= 200; ++i) {
      const double r = c.r0 * (1.0 + 0.001 * i);
      const PairResult out = step_to(r);
      ASSERT_EQ(out.linked, 1);
      if (tension(c, r - dp) > cap) {
        dp = r - ry;
        plateau = true;
      }
      const double fexp = std::min(tension(c, r - dp), cap);
      // tension of the bond: elastic, or the cap on the plateau; 1e-12 fpre covers the root
      // solve (the law's Newton and the test's bisection agree to ~1e-15 r0) and pow round-off
      EXPECT_NEAR(-out.fcentral, fexp, 1e-12 * c.fpre) << "T " << temp << " r/r0 " << r / c.r0;
      EXPECT_NEAR(dot(v3(out.f), NH), fexp, 1e-12 * c.fpre);
      EXPECT_LE(-out.fcentral, cap * (1.0 + 1e-12) + 1e-15);
      EXPECT_NEAR(hist[H_DPL], dp, 1e-12 * c.r0) << "T " << temp << " r/r0 " << r / c.r0;
      if (!plateau) {
        EXPECT_EQ(out.ediss, 0.0);    // elastic loading dissipates nothing
      }
    }
    ASSERT_TRUE(plateau);
    if (temp == 0.0) {    // at 0 K the plateau starts at rs
      EXPECT_NEAR(ry, c.rs, 1e-12 * c.r0);
    }
    // unload: 1.2 r0 -> 0.95 r0: elastic along the curve shifted by the plastic stretch
    const double dpl = hist[H_DPL];
    EXPECT_GT(dpl, 0.0);
    for (int i = 0; i <= 250; ++i) {
      const double r = c.r0 * (1.2 - 0.001 * i);
      const PairResult out = step_to(r);
      ASSERT_EQ(out.linked, 1);
      const double fexp = eq5_force(c.alpha, c.m, c.n, c.r0, r - dpl);
      EXPECT_NEAR(out.fcentral, fexp, 1e-12 * c.fpre) << "T " << temp << " r/r0 " << r / c.r0;
      EXPECT_NEAR(out.epot, eq5_energy(c.alpha, c.m, c.n, c.r0, r - dpl) + c.alpha,
                  1e-12 * c.alpha);
      EXPECT_EQ(hist[H_DPL], dpl);    // no plastic change on unloading
      EXPECT_EQ(out.ediss, 0.0);      // nothing dissipated
    }
  }
}

TEST(Dm2Yield, PlateauWorkIsDissipated)
{
  // imposed stretching along the plateau: the bond force is the constant cap, the stored
  // elastic energy U(ry) is constant, so the energy dissipated in a step must equal the work
  // of the driver, cap times the increment of the plastic stretch (exact; round-off only)
  const Coeffs c = yield_coeffs();
  for (double temp : {0.0, 0.5 * c.tmelt}) {
    const double cap = yield_force(c, temp);
    double hist[NHIST] = {1.0};
    const double dr = 1.0e-3 * c.r0;
    double worst = 0.0, esum = 0.0, wsum = 0.0;
    for (int i = 0; i <= 150; ++i) {
      const double dpold = hist[H_DPL];
      PairState s = make_state(NH, c.r0 * (1.0 + 1e-3 * i));
      s.temp = temp;
      PairResult out;
      compute_pair(c, s, hist, out);
      if (dpold > 0.0) {    // on the plateau at both ends of the step
        const double w = cap * (hist[H_DPL] - dpold);
        ASSERT_NEAR(hist[H_DPL] - dpold, dr, 1e-9 * dr);
        worst = std::max(worst, std::fabs(out.ediss - w) / w);
        esum += out.ediss;
        wsum += w;
      }
    }
    // 1e-9 relative: exact expectation
    EXPECT_NEAR(esum, wsum, 1e-9 * wsum)
        << "T " << temp << ": worst relative excess per step " << worst;
  }
}

// A link whose two elements are at different temperatures. The law takes one temperature per
// pair (PairState::temp); pair dm2 makes it from the elements' temperatures with
// pair_temperature() (dm2_kernels.h), in pair_state() for the general law and in the pair loop
// for the inline case's yield test. The documented rule (doc/pair_dm2.rst, Tension yield) is the
// mean, T = (T_i + T_j) / 2. These tests check that rule and the yield force of the pair made
// with it as pair dm2 makes it; the same pair inside LAMMPS (both call sites of the pair style):
// tests/python/test_yield_temperature.py.

TEST(Dm2Yield, PairTemperatureIsTheMeanOfItsElements)
{
  // exact: the sums and their halves are exact in binary for these values. A rule that takes
  // one element's temperature, the hotter or the colder gives 200 or 800 for the first two
  EXPECT_EQ(pair_temperature(200.0, 800.0), 500.0);
  EXPECT_EQ(pair_temperature(800.0, 200.0), 500.0);
  EXPECT_EQ(pair_temperature(0.0, 1000.0), 500.0);
  EXPECT_EQ(pair_temperature(1356.0, 0.0), 678.0);
  EXPECT_EQ(pair_temperature(300.0, 300.0), 300.0);
}

TEST(Dm2Yield, LinkOfTwoTemperaturesYieldsAtTheirMean)
{
  const Coeffs c = yield_coeffs();    // tmelt = 1000 K
  const double tcold = 200.0, thot = 800.0;
  const double f0 = tension(c, c.rs);    // the 0 K yield force, Eq. 5 at rs
  // Fig. 3b at the mean temperature 500 K: f0 / 2. The values other rules would give: the
  // colder element's (min) 0.8 f0, the hotter element's (max) 0.2 f0
  const double cap = f0 * (1.0 - 0.5 * (tcold + thot) / c.tmelt);
  const double wrong[] = {f0 * (1.0 - tcold / c.tmelt), f0 * (1.0 - thot / c.tmelt)};
  // tolerance 1e-12 cap: on the plateau the law returns its yield force itself, fys (1 - T /
  // tmelt), whose fys (the integer-power Eq. 5 at rs) and factor differ from the test's pow()
  // form by a few ulps (~1e-15 relative; it holds at 2e-15 cap); the wrong rules are 0.6 cap away
  const double tol = 1e-12 * cap;
  for (double w : wrong) ASSERT_GT(std::fabs(w - cap), 1e11 * tol);
  const double ry = bisect_root(c, cap);    // where the elastic tension reaches the cap
  ASSERT_LT(ry, c.rs);

  // i the colder element, then the hotter one
  for (const auto &tij : {std::make_pair(tcold, thot), std::make_pair(thot, tcold)}) {
    // the pair's temperature as pair dm2 makes it (pair_state(): s.temp = pair_temperature())
    const double temp = pair_temperature(tij.first, tij.second);
    // the inline case's yield test with the pair loop's lambda (pair_dm2.cpp, temperature_ij):
    // a tension between the cap at the mean and the cap at the colder element is above yield
    auto temperature_ij = [&] { return pair_temperature(tij.first, tij.second); };
    EXPECT_TRUE(below_yield(c, -0.9 * cap, temperature_ij));
    EXPECT_FALSE(below_yield(c, -1.1 * cap, temperature_ij)) << "Ti " << tij.first;
    EXPECT_FALSE(below_yield(c, -0.5 * (cap + wrong[0]), temperature_ij)) << "Ti " << tij.first;

    // load the link from r0 to 1.2 r0 (past rs, short of rmax) in steps of 0.001 r0, through
    // compute_pair (the inline central case while elastic, the general law on the plateau)
    double hist[NHIST] = {1.0};
    int on_plateau = 0;
    for (int k = 0; k <= 200; ++k) {
      const double r = c.r0 * (1.0 + 0.001 * k);
      PairState s = make_state(NH, r);
      s.temp = temp;
      PairResult out;
      compute_pair(c, s, hist, out);
      ASSERT_EQ(out.linked, 1);
      const double fexp = std::min(tension(c, r), cap);
      // elastic part: 1e-12 fpre as in PlateauCapUnloadingAndTemperature (pow round-off)
      EXPECT_NEAR(-out.fcentral, fexp, r < ry ? 1e-12 * c.fpre : tol)
          << "Ti " << tij.first << " Tj " << tij.second << " r/r0 " << r / c.r0;
      if (r <= ry) continue;
      ++on_plateau;
      // on the plateau: the force on i along n is the cap at the mean temperature, not the
      // yield force at either element's temperature (nor at the hotter or the colder)
      EXPECT_NEAR(dot(v3(out.f), NH), cap, tol) << "Ti " << tij.first << " r/r0 " << r / c.r0;
      for (double w : wrong) EXPECT_GT(std::fabs(-out.fcentral - w), 0.5 * std::fabs(w - cap));
      // the plastic stretch puts the elastic length at ry, where the tension is the cap
      EXPECT_NEAR(hist[H_DPL], r - ry, 1e-12 * c.r0) << "Ti " << tij.first;
    }
    // the plateau starts at ry ~ 1.02 r0: 180 of the 201 steps are on it
    EXPECT_GT(on_plateau, 150);
    // and at rest on it the general law (start of a run) gives the same force
    PairState s = make_state(NH, 1.2 * c.r0);
    s.temp = temp;
    s.setup = SETUP_START;
    PairResult out;
    compute_pair(c, s, hist, out);
    EXPECT_NEAR(-out.fcentral, cap, tol);
  }
}

// ================================================================================================
// 7. Angular momentum of the pair

TEST(Dm2Momentum, TorquesBalanceTheMomentOfThePairForces)
{
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> u(-1.0, 1.0), pos(-10.0, 10.0);
  for (int linked = 1; linked >= 0; --linked) {
    Coeffs c = make_coeffs();
    c.rmax = 1.1 * c.r0;
    c.cn = 0.7;
    c.ct = 0.3;
    c.kt = 5.0;
    if (linked) {
      c.gammay = 0.05;
    } else {
      c.mu = 0.5;
    }
    ASSERT_EQ(c.setup(), nullptr);
    int ntan = 0;
    for (int trial = 0; trial < 1000; ++trial) {
      const V3 nh = unit({u(rng), u(rng), u(rng)});
      const double x = linked ? 0.92 + 0.16 * (0.5 + 0.5 * u(rng))    // rmin < r < rmax
                              : 0.91 + 0.08 * (0.5 + 0.5 * u(rng));   // rmin < r < r0
      const double r = x * c.r0;
      PairState s = make_state(nh, r, 1.0e-2);
      s.radi = c.r0 * (0.3 + 0.2 * u(rng));
      s.radj = c.r0 * (0.3 + 0.2 * u(rng));
      put(s.vi, {u(rng), u(rng), u(rng)});
      put(s.vj, {u(rng), u(rng), u(rng)});
      put(s.wi, {u(rng), u(rng), u(rng)});
      put(s.wj, {u(rng), u(rng), u(rng)});
      double hist[NHIST] = {};
      hist[H_LINK] = linked;
      for (int k = 0; k < 3; ++k) hist[H_DTX + k] = 0.02 * c.r0 * u(rng);
      for (int k = 0; k < 3; ++k) hist[H_FDX + k] = u(rng);
      PairResult out;
      compute_pair(c, s, hist, out);
      ASSERT_EQ(out.linked, linked);
      ASSERT_EQ(out.active, 1);
      const V3 xi = {pos(rng), pos(rng), pos(rng)};
      const V3 xj = xi + v3(s.del);
      const V3 f = v3(out.f), ti = v3(out.ti), tj = v3(out.tj);
      const V3 l = ti + tj + cross(xi, f) + cross(xj, -1.0 * f);
      // relative 1e-12 of the largest moment in the sum: round-off of the cross products
      const double scale = (norm(xi) + norm(xj)) * norm(f) + norm(ti) + norm(tj);
      EXPECT_LE(norm(l), 1e-12 * scale) << (linked ? "linked" : "contact") << " trial " << trial;
      if (norm(ti) > 1e-3 * norm(f)) ++ntan;
    }
    EXPECT_GT(ntan, 900) << "the tangential forces must be exercised";
  }
}

// ================================================================================================
// 8. Energy of a pair integrated with velocity Verlet

namespace {
struct Ledger {
  double max_err = 0.0;      // max over steps of |E - E0| / E0, E = kinetic + epot + sum ediss
  double final_err = 0.0;    // (E - E0) / E0 at the end
  double ediss = 0.0;        // cumulative dissipated energy
  double dpl = 0.0;          // plastic stretch at the end
};

// Two elements of mass mass on the x axis, linked, starting at r0 with relative velocity v0
// (j moving away). Velocity Verlet as LAMMPS does it: forces at setup from x0, v0 (s.setup = 1);
// then per step a half kick, a drift, the force from the new positions and the half-step
// velocities (s.setup = 0), a half kick. The law tallies the damping work of each kick (wprev and
// wfirst), so E at an integer step k >= 1 is compared with E0 = kinetic + epot at t = 0 (the
// setup tally already holds a quarter of the first kick's work, which has not happened at t = 0).
Ledger verlet(const Coeffs &c, double mass, double v0, double dt, int nsteps)
{
  double x[2] = {0.0, c.r0}, v[2] = {-0.5 * v0, 0.5 * v0};
  double hist[NHIST] = {1.0};
  PairResult out;
  auto force = [&](int setup) {
    compute_pair(c, axial_pair(c, x, v, dt, setup), hist, out);
    return out.f[0];    // force on i; j gets the opposite
  };
  double f = force(1);
  const double e0 = 0.5 * mass * (v[0] * v[0] + v[1] * v[1]) + out.epot;
  Ledger L;
  L.ediss = out.ediss;
  for (int step = 1; step <= nsteps; ++step) {
    v[0] += 0.5 * dt * f / mass;
    v[1] -= 0.5 * dt * f / mass;
    x[0] += dt * v[0];
    x[1] += dt * v[1];
    f = force(0);
    v[0] += 0.5 * dt * f / mass;
    v[1] -= 0.5 * dt * f / mass;
    EXPECT_EQ(out.linked, 1) << "the bond must not break in this test";
    L.ediss += out.ediss;
    const double e = 0.5 * mass * (v[0] * v[0] + v[1] * v[1]) + out.epot + L.ediss;
    L.final_err = (e - e0) / e0;
    L.max_err = std::max(L.max_err, std::fabs(L.final_err));
  }
  L.dpl = hist[H_DPL];
  return L;
}
}    // namespace

TEST(Dm2Energy, UndampedOscillationConservesEnergyToSecondOrder)
{
  for (const auto &p : std::vector<std::pair<double, double>>{{1, 2}, {1.5, 3.7}}) {
    Coeffs c = make_coeffs(p.first, p.second);
    c.rmax = 1.2 * c.r0;
    ASSERT_EQ(c.setup(), nullptr);
    const double mass = 1.0, mu = 0.5 * mass;
    const double omega = std::sqrt(c.kn / mu);    // relative coordinate: mu r'' = -kn (r - r0)
    const double v0 = 0.05 * c.r0 * omega;        // amplitude 5% of r0: no break, mild anharmony
    const double dt = 0.02 / omega;               // ~314 steps per period
    const int nsteps = 4000;                      // ~13 periods
    const Ledger a = verlet(c, mass, v0, dt, nsteps);
    const Ledger b = verlet(c, mass, v0, 0.5 * dt, 2 * nsteps);
    // velocity Verlet on an oscillator: kinetic + potential oscillates with relative amplitude
    // (omega dt)^2 / 4 = 1e-4 (harmonic value); x1.5 for the anharmonicity of a 5% amplitude
    EXPECT_LT(a.max_err, 1.5 * 0.25 * std::pow(omega * dt, 2)) << "m=" << c.m << " n=" << c.n;
    EXPECT_EQ(a.ediss, 0.0);    // nothing to dissipate
    // second order: the error shrinks ~4x when dt halves (3..5 allows the sampling of maxima)
    const double ratio = a.max_err / b.max_err;
    EXPECT_GT(ratio, 3.0) << "m=" << c.m << " n=" << c.n;
    EXPECT_LT(ratio, 5.0) << "m=" << c.m << " n=" << c.n;
  }
}

TEST(Dm2Energy, DampedOscillationLedgerIsSecondOrder)
{
  Coeffs c = make_coeffs();
  c.rmax = 1.2 * c.r0;
  const double mass = 1.0, mu = 0.5 * mass;
  const double omega = std::sqrt(2.0 * c.alpha / (c.r0 * c.r0) / mu);
  // damping rate of the relative coordinate 2 cn / mass = 0.1 omega: the energy falls by e^-8
  // over the run, so most of it goes through the damping ledger
  c.cn = 0.05 * omega * mass;
  ASSERT_EQ(c.setup(), nullptr);
  const double v0 = 0.05 * c.r0 * omega, dt = 0.02 / omega;
  const int nsteps = 4000;
  const Ledger a = verlet(c, mass, v0, dt, nsteps);
  const Ledger b = verlet(c, mass, v0, 0.5 * dt, 2 * nsteps);
  const double e0 = 0.5 * mu * v0 * v0;
  EXPECT_GT(a.ediss, 0.99 * e0);    // the run does dissipate (almost) everything
  // bounded by the conservative Verlet error (omega dt)^2 / 4 of the remaining energy plus the
  // O(dt^2) lag of the damping tally (a quarter kick); 1.5 (omega dt)^2 / 4 covers both
  EXPECT_LT(a.max_err, 1.5 * 0.25 * std::pow(omega * dt, 2));
  const double ratio = a.max_err / b.max_err;
  EXPECT_GT(ratio, 3.0);    // second order: ~4x
  EXPECT_LT(ratio, 5.0);
}

TEST(Dm2Energy, YieldPlateauLedgerIsSecondOrder)
{
  // a bond stretched by the free motion of the two elements onto the tension plateau and back:
  // kinetic + epot + dissipated must be conserved to second order in dt, as without yield
  Coeffs c = make_coeffs();
  c.rs = 1.03 * c.r0;
  c.rmax = 1.4 * c.r0;
  ASSERT_EQ(c.setup(), nullptr);
  const double mass = 1.0, mu = 0.5 * mass;
  const double omega = std::sqrt(c.kn / mu);
  // kinetic energy of the relative motion 6x the elastic energy at rs: the bond runs ~0.07 r0
  // along the plateau, then oscillates elastically about r0 + dpl
  const double erel = 6.0 * (eq5_energy(c.alpha, c.m, c.n, c.r0, c.rs) + c.alpha);
  const double v0 = std::sqrt(2.0 * erel / mu), dt = 0.02 / omega;
  const int nsteps = 4000;
  const Ledger a = verlet(c, mass, v0, dt, nsteps);
  const Ledger b = verlet(c, mass, v0, 0.5 * dt, 2 * nsteps);
  ASSERT_GT(a.dpl, 0.05 * c.r0);    // the plateau was reached
  // the conservative Verlet error (omega dt)^2 / 4 = 1e-4 of the energy, x1.5
  EXPECT_LT(a.max_err, 1.5 * 0.25 * std::pow(omega * dt, 2))
      << "final relative error " << a.final_err << " (dt), " << b.final_err << " (dt/2)";
  EXPECT_GT(a.max_err / b.max_err, 3.0) << "error ratio for dt -> dt/2 (4 = second order)";
}
