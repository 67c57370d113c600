// The central damping of an unlinked contact (pair_style dm2 contact/damping,
// Coeffs::limit_damping). Limited (the default): a mere contact never pulls, the damping applied
// is min(cn vn, fc) with fc >= 0 the repulsive central force, so the normal force fc - fdn on
// the pair is never attractive. Full: the damping is cn vn whatever its size (the behaviour
// before the keyword existed). Linked pairs are the same either way. The applied force is the
// one stored for the dissipation tally.
//
// Hand-computed values: the pair of dm2_test_pair.h (hand_coeffs: alpha = 2, m = 1, n = 2,
// r0 = 1.5, its fc at 0.95 r0 and 1.02 r0), cn = 0.7.
// Conventions (dm2_law.h): n = (x_j - x_i) / r, PairResult::f is the force on i, so f . n > 0 is
// an attraction (i pulled towards j) and f . n < 0 a repulsion.

#include "dm2_law.h"
#include "dm2_test_pair.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>

using namespace DM2;

namespace {


const double NHV[3] = {HAND_NH[0], HAND_NH[1], HAND_NH[2]};
const V3 NH = HAND_NH;
const V3 TH = {3.0 / std::sqrt(13.0), 2.0 / std::sqrt(13.0), 0.0};    // perpendicular to NH

constexpr double FC95 = HAND_FC95;      // fc at 0.95 r0 (repulsive)
constexpr double FC102 = HAND_FC102;    // fc at 1.02 r0 (tensile)
constexpr double CN = 0.7;
constexpr double DT = 1.0e-3;

double dotn(const double *a) { return a[0] * NH[0] + a[1] * NH[1] + a[2] * NH[2]; }

Coeffs coeffs(bool limited, double ct = 0.0)
{
  Coeffs c = hand_coeffs();
  c.cn = CN;
  c.ct = ct;
  c.limit_damping = limited;
  EXPECT_EQ(c.setup(), nullptr);
  return c;
}

// i at rest, j moving at vn along n (vn > 0: separating) plus vt along the tangent TH
PairState state(double x, double vn, double vt = 0.0, int setup = 0)
{
  PairState s;
  const double r = x * 1.5;
  for (int k = 0; k < 3; ++k) {
    s.del[k] = r * NH[k];
    s.vj[k] = vn * NH[k] + vt * TH[k];
  }
  s.r = r;
  s.radi = s.radj = 0.5 * r;
  s.dt = DT;
  s.setup = setup;
  return s;
}

struct Both {
  PairResult fast, general;    // compute_pair (the fast path where it applies) and the general law
  double hfast[NHIST], hgeneral[NHIST];
};

Both eval(const Coeffs &c, const PairState &s, double link)
{
  Both b;
  for (int k = 0; k < NHIST; ++k) b.hfast[k] = b.hgeneral[k] = 0.0;
  b.hfast[H_LINK] = b.hgeneral[H_LINK] = link;
  compute_pair(c, s, b.hfast, b.fast);
  compute_pair_general(c, s, b.hgeneral, b.general);
  return b;
}

// the normal force on i (f . n), the stored damping force (along n) and the dissipation of the
// step with no previous damping force (0.5 dt fdn vn), each against a hand value, from both paths;
// the forces are O(1): 1e-15 absolute is a few ulps
void expect_pair(const Both &b, double fn, double fdn, double vn, const char *what)
{
  for (const PairResult *o : {&b.fast, &b.general}) {
    const char *path = o == &b.fast ? "compute_pair" : "compute_pair_general";
    EXPECT_NEAR(dotn(o->f), fn, 1e-15) << what << " " << path;
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(o->f[k], fn * NH[k], 1e-15) << what << " " << path;
    EXPECT_NEAR(o->ediss, 0.5 * DT * fdn * vn, 1e-18) << what << " " << path;
    EXPECT_EQ(o->active, 1) << what;
  }
  for (const double *h : {b.hfast, b.hgeneral})
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(h[H_FDX + k], fdn * NH[k], 1e-15) << what;
}

}    // namespace

TEST(Dm2ContactDamping, HandValuesOfTheCentralForce)
{
  const Coeffs c = coeffs(true);
  const Both b = eval(c, state(0.95, 0.0), 0.0);
  EXPECT_NEAR(b.general.fcentral, FC95, 1e-15);
  const Both l = eval(c, state(1.02, 0.0), 1.0);
  EXPECT_NEAR(l.general.fcentral, FC102, 1e-15);
}

TEST(Dm2ContactDamping, SeparatingContactNeverPullsWhenLimited)
{
  // j leaves i at 0.5: cn vn = 0.35 > fc = 0.1555: the damping is held at fc, the normal force
  // is exactly zero (fc - fc), not an attraction of 0.35 - fc = 0.1945
  const Both b = eval(coeffs(true), state(0.95, 0.5), 0.0);
  expect_pair(b, 0.0, FC95, 0.5, "limited, separating fast");
  EXPECT_EQ(dotn(b.general.f), 0.0);    // fdn - fc with fdn = fc: exactly zero
  EXPECT_EQ(dotn(b.fast.f), 0.0);
  EXPECT_EQ(b.general.linked, 0);
  // the central force itself is unchanged (what compute pair/local and the tallies read)
  EXPECT_NEAR(b.general.fcentral, FC95, 1e-15);
  // slower than fc / cn = 0.222: the damping is below the repulsion and not limited
  expect_pair(eval(coeffs(true), state(0.95, 0.1), 0.0), 0.07 - FC95, 0.07, 0.1,
              "limited, separating slowly");
  // approaching: the damping adds to the repulsion, never limited
  expect_pair(eval(coeffs(true), state(0.95, -0.5), 0.0), -0.35 - FC95, -0.35, -0.5,
              "limited, approaching");
  // at r0 the repulsion is zero: a separating contact feels no force at all
  const Both z = eval(coeffs(true), state(1.0, 0.5), 0.0);
  EXPECT_EQ(dotn(z.general.f), 0.0);
  EXPECT_EQ(dotn(z.fast.f), 0.0);
}

TEST(Dm2ContactDamping, FullReproducesTheUnlimitedForce)
{
  // the force before contact/damping existed: cn vn - fc on i along n, attractive here
  const Both b = eval(coeffs(false), state(0.95, 0.5), 0.0);
  expect_pair(b, 0.35 - FC95, 0.35, 0.5, "full, separating fast");
  EXPECT_GT(dotn(b.general.f), 0.19);    // 0.1945: the contact pulls
  expect_pair(eval(coeffs(false), state(0.95, 0.1), 0.0), 0.07 - FC95, 0.07, 0.1,
              "full, separating slowly");
  expect_pair(eval(coeffs(false), state(0.95, -0.5), 0.0), -0.35 - FC95, -0.35, -0.5,
              "full, approaching");
}

TEST(Dm2ContactDamping, LinkedPairsAreNotLimited)
{
  for (bool limited : {true, false}) {
    // compressed link separating: cn vn - fc = 0.1945 (a link carries tension)
    const Both b = eval(coeffs(limited), state(0.95, 0.5), 1.0);
    expect_pair(b, 0.35 - FC95, 0.35, 0.5, limited ? "link 0.95, limited" : "link 0.95, full");
    EXPECT_EQ(b.general.linked, 1);
    // stretched link separating: tension -fc plus the damping, 0.35 + 0.0503
    const Both t = eval(coeffs(limited), state(1.02, 0.5), 1.0);
    expect_pair(t, 0.35 - FC102, 0.35, 0.5, limited ? "link 1.02, limited" : "link 1.02, full");
  }
}

TEST(Dm2ContactDamping, TangentialDampingIsNotLimited)
{
  // ct = 0.4 and j sliding at 0.3 along TH while separating at 0.5: only the normal part is
  // limited; the tangential force ct vt = 0.12 along TH is the same in both modes
  for (bool limited : {true, false}) {
    const Coeffs c = coeffs(limited, 0.4);
    ASSERT_FALSE(c.central_only);
    double hist[NHIST] = {};
    PairResult out;
    compute_pair(c, state(0.95, 0.5, 0.3), hist, out);
    const double fn = limited ? 0.0 : 0.35 - FC95, fdn = limited ? FC95 : 0.35;
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(out.f[k], fn * NH[k] + 0.12 * TH[k], 1e-15) << (limited ? "limited" : "full");
      EXPECT_NEAR(hist[H_FDX + k], fdn * NH[k] + 0.12 * TH[k], 1e-15);
    }
    // dissipation: 0.5 dt (fdn vn + ct vt^2)
    EXPECT_NEAR(out.ediss, 0.5 * DT * (fdn * 0.5 + 0.12 * 0.3), 1e-18);
  }
}

TEST(Dm2ContactDamping, SetupStoresHalfTheLimitedForce)
{
  // at the setup of a run the force applied is the limited one and half of it is stored
  double hist[NHIST] = {};
  PairResult out;
  compute_pair(coeffs(true), state(0.95, 0.5, 0.0, 1), hist, out);
  EXPECT_EQ(dotn(out.f), 0.0);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(hist[H_FDX + k], 0.5 * FC95 * NH[k], 1e-15);
  EXPECT_NEAR(out.ediss, 0.25 * DT * FC95 * 0.5, 1e-18);
}

// ------------------------------------------------------------------------------------------------
// A bounce of two unlinked elements (mass 1) integrated with velocity Verlet as LAMMPS does it:
// j comes at i from 1.01 r0 at relative speed v0, the contact is compressed to ~0.965 r0 and
// opens again. Kinetic + potential + dissipated must be conserved to the accuracy of the
// integrator (the stored force of the last step is the applied one); the limited contact never
// pulls, the full one does near r0, where the repulsion vanishes and cn vn does not.

namespace {
struct Bounce {
  double max_err = 0.0;        // max over steps of |E - E0| / E0
  double max_pull = -1.0;      // largest f . n on i over the steps in contact (> 0: attraction)
  double ediss = 0.0;          // total dissipated
  double ke_end = 0.0;         // kinetic energy at the end
  double rmin_seen = 1.0e30;
  int contact_steps = 0;
};

Bounce bounce(const Coeffs &c, double v0, double dt, int nsteps)
{
  double x[2] = {0.0, 1.01 * c.r0}, v[2] = {0.5 * v0, -0.5 * v0};
  double hist[NHIST] = {};
  PairResult out;
  auto force = [&](int setup) {
    compute_pair(c, axial_pair(c, x, v, dt, setup), hist, out);
    return out.f[0];
  };
  double f = force(1);
  const double e0 = 0.5 * (v[0] * v[0] + v[1] * v[1]) + out.epot;
  Bounce B;
  B.ediss = out.ediss;
  for (int step = 1; step <= nsteps; ++step) {
    v[0] += 0.5 * dt * f;
    v[1] -= 0.5 * dt * f;
    x[0] += dt * v[0];
    x[1] += dt * v[1];
    f = force(0);
    v[0] += 0.5 * dt * f;
    v[1] -= 0.5 * dt * f;
    EXPECT_EQ(out.linked, 0) << "the contact must not link in this test";
    if (out.active) {
      ++B.contact_steps;
      B.max_pull = std::max(B.max_pull, f);    // n = +x: f > 0 pulls i towards j
    }
    B.rmin_seen = std::min(B.rmin_seen, x[1] - x[0]);
    B.ediss += out.ediss;
    const double ke = 0.5 * (v[0] * v[0] + v[1] * v[1]);
    B.max_err = std::max(B.max_err, std::fabs(ke + out.epot + B.ediss - e0) / e0);
    B.ke_end = ke;
  }
  return B;
}
}    // namespace

TEST(Dm2ContactDamping, BounceLedgerClosesAndOnlyFullPulls)
{
  for (bool limited : {true, false}) {
    Coeffs c = coeffs(limited);
    const double omega = std::sqrt(c.kn / 0.5);    // contact frequency of the reduced mass 1/2
    c.cn = 0.3 * omega;                            // damping ratio cn / (2 sqrt(kn mu)) = 0.3
    ASSERT_EQ(c.setup(), nullptr);
    const double v0 = 0.1, dt = 0.02 / omega;
    const int nsteps = 600;    // ~12 steps to contact, ~170 in contact, then apart
    const Bounce a = bounce(c, v0, dt, nsteps);
    const Bounce h = bounce(c, v0, 0.5 * dt, 2 * nsteps);
    const char *mode = limited ? "limited" : "full";
    ASSERT_GT(a.contact_steps, 100) << mode;
    ASSERT_GT(a.rmin_seen, c.rmin) << mode;
    ASSERT_LT(a.rmin_seen, 0.98 * c.r0) << mode;
    EXPECT_GT(a.ke_end, 0.05 * 0.25 * v0 * v0) << mode << ": the elements must come apart";
    EXPECT_GT(a.ediss, 0.3 * 0.25 * v0 * v0) << mode << ": the damping must matter";
    if (limited) {
      EXPECT_LE(a.max_pull, 0.0) << "a limited contact pulled: " << a.max_pull;
    } else {
      EXPECT_GT(a.max_pull, 1.0e-3 * c.cn * v0) << "the full damping did not pull";
    }
    // the Verlet error of the contact, (omega dt)^2 / 4 = 1e-4 of the energy, x2 for the
    // anharmony and the edge of the contact at r0. Measured: 5.3e-5 at dt, 2.1e-5 at dt/2,
    // 6.4e-6 at dt/4 (both modes; the largest error is in the compression, before the limit
    // acts), i.e. ratios 2.5 and 3.3 on the way to second order's 4: the edge r0, where U''
    // jumps from kn to 0, is crossed at a phase of the step that changes with dt. A history
    // holding the unlimited damping force (the limit applied, the tally not told) makes it 3.8e-2.
    EXPECT_LT(a.max_err, 2.0 * 0.25 * std::pow(omega * dt, 2))
        << mode << ": " << a.max_err << " (dt), " << h.max_err << " (dt/2)";
    EXPECT_GT(a.max_err / h.max_err, 2.0) << mode << ": " << a.max_err << " / " << h.max_err;
    EXPECT_LT(a.max_err / h.max_err, 5.0) << mode << ": " << a.max_err << " / " << h.max_err;
  }
}
