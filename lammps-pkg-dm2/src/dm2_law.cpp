/* ----------------------------------------------------------------------
   DM2 package for LAMMPS: the interaction law of one pair of elements.
   See dm2_law.h and doc/pair_dm2.rst for the equations and decisions.
------------------------------------------------------------------------- */

#include "dm2_law.h"

#include <cmath>

namespace DM2 {

namespace {
  inline double dot3(const double *a, const double *b)
  {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  }
  inline void cross3(const double *a, const double *b, double *c)
  {
    c[0] = a[1] * b[2] - a[2] * b[1];
    c[1] = a[2] * b[0] - a[0] * b[2];
    c[2] = a[0] * b[1] - a[1] * b[0];
  }
  inline void zero_history(double *hist)
  {
    for (int k = 0; k < NHIST; ++k) hist[k] = 0.0;
  }
}    // namespace

const char *Coeffs::setup()
{
  if (!(alpha > 0.0)) return "alpha must be > 0";
  if (!(m > 0.0)) return "m must be > 0";
  if (!(n > m)) return "n must be > m";
  if (n > 100.0) return "n must satisfy m < n <= 100";
  if (!(r0 > 0.0)) return "r0 must be > 0";
  if (!(rmin > 0.0) || rmin > r0) return "rmin must satisfy 0 < rmin <= r0";
  if (rmax < r0) return "rmax must be >= r0";
  if (cn < 0.0) return "cn must be >= 0";
  if (ct < 0.0) return "ct must be >= 0";
  if (kt < 0.0) return "kt must be >= 0";
  if (mu < 0.0) return "mu must be >= 0";
  if (mu > 0.0 && kt <= 0.0) return "mu > 0 needs a friction spring kt > 0";
  if (gammares >= 0.0 && gammay < 0.0) return "gammares needs a yield strain gammay";
  if (tmelt < 0.0) return "tmelt must be >= 0";

  fpre = alpha * m * n / (r0 * (n - m));
  epre = alpha / (n - m);
  kn = alpha * m * n / (r0 * r0);
  m1n2 = (m == 1.0 && n == 2.0);
  central_only = (kt == 0.0 && ct == 0.0 && mu == 0.0);
  xpeak = std::pow((n + 1.0) / (m + 1.0), 1.0 / (n - m));
  if (!std::isfinite(fpre) || !std::isfinite(kn) || !std::isfinite(epre) || !(kn > 0.0))
    return "the stiffness U''(r0) = alpha m n / r0^2 is not a finite positive number: alpha, "
           "m, n or r0 is out of range";
  if (rs < 0.0) rs = rmax;
  // rs = r0 only with rmax = r0: the link breaks at any tension, there is no plateau
  if (!(rs > r0) && !(rs == r0 && rmax == r0))
    return "rs must satisfy r0 < rs <= rmax (rs = r0 only when rmax = r0)";
  if (rs > xpeak * r0)
    return "rs must not lie beyond the largest tensile force, r0 ((n+1)/(m+1))^(1/(n-m))";
  fys = -central_force(*this, rs);
  rfast = (tmelt > 0.0 || rs > rmax) ? rmax : rs;
  return nullptr;
}

double tensile_root(const Coeffs &c, double f)
{
  double lo = c.r0, hi = c.xpeak * c.r0;
  if (f <= 0.0) return lo;
  if (f >= -central_force(c, hi)) return hi;
  // Newton from the linear estimate, kept inside the bracket [lo, hi]
  double r = c.r0 + f / c.kn;
  if (r >= hi) r = 0.5 * (lo + hi);
  for (int it = 0; it < 100; ++it) {
    const double g = -central_force(c, r) - f;
    if (g > 0.0) hi = r; else lo = r;
    const double x = c.r0 / r;
    double dfdr;    // d(-F)/dr
    if (c.m1n2)
      dfdr = c.fpre / c.r0 * (3.0 * x * x * x * x - 2.0 * x * x * x);
    else
      dfdr = c.fpre / c.r0 * ((c.n + 1.0) * std::pow(x, c.n + 2.0) -
                              (c.m + 1.0) * std::pow(x, c.m + 2.0));
    double rn = (dfdr > 0.0) ? r - g / dfdr : 0.5 * (lo + hi);
    if (!(rn > lo && rn < hi)) rn = 0.5 * (lo + hi);
    if (std::fabs(rn - r) <= 1.0e-15 * c.r0) return rn;
    r = rn;
  }
  return r;
}

/* ----------------------------------------------------------------------
   The common case, kept apart for speed: a pair of a coefficient set with no
   tangential force (the paper's runs), away from every transition of its
   state (linked with rmin < r <= rmax, no plastic stretch, not yielding; or
   unlinked in contact with rmin < r <= r0), outside the setup of a run. It
   gives the results of the general law below to round-off (a test compares
   them); false sends the pair to the general law.
------------------------------------------------------------------------- */

static inline bool central_pair(const Coeffs &c, const PairState &s, double *hist,
                                PairResult &out)
{
  const double r = s.r;
  const bool linked = hist[H_LINK] > 0.5;
  if (!(r > c.rmin)) return false;
  if (linked) {
    if (r > c.rmax || hist[H_DPL] != 0.0) return false;
  } else if (r > c.r0) {
    return false;
  }
  const double fc = central_force(c, r);
  if (linked && fc < 0.0 && -fc > yield_force(c, s.temp)) return false;

  const double rinv = 1.0 / r;
  const double nv[3] = {s.del[0] * rinv, s.del[1] * rinv, s.del[2] * rinv};
  const double rsum = s.radi + s.radj;
  const double qi = rsum > 0.0 ? r * s.radi / rsum : 0.5 * r;
  const double qj = r - qi;
  double w[3], wxn[3], vs[3];
  for (int k = 0; k < 3; ++k) w[k] = qj * s.wj[k] + qi * s.wi[k];
  cross3(w, nv, wxn);
  for (int k = 0; k < 3; ++k) vs[k] = s.vj[k] - s.vi[k] - wxn[k];
  const double vnn = dot3(vs, nv);
  const double fdprev[3] = {hist[H_FDX], hist[H_FDY], hist[H_FDZ]};
  const double fdn = central_damping(c, linked, vnn, fc);
  const double fdamp[3] = {fdn * nv[0], fdn * nv[1], fdn * nv[2]};
  // the previous damping force was central (through both centres): no torque, so its
  // work is done on the relative translational velocity only
  const double dv[3] = {s.vj[0] - s.vi[0], s.vj[1] - s.vi[1], s.vj[2] - s.vi[2]};
  out.ediss = 0.5 * s.dt * dot3(fdprev, dv) + 0.5 * s.dt * fdn * vnn;
  const double fnorm = fdn - fc;
  for (int k = 0; k < 3; ++k) {
    out.f[k] = fnorm * nv[k];
    out.ti[k] = out.tj[k] = 0.0;
  }
  out.fcentral = fc;
  out.epot = s.need_energy ? central_energy(c, r) : 0.0;
  out.event = EV_NONE;
  out.linked = linked ? 1 : 0;
  out.active = 1;
  out.has_torque = 0;
  hist[H_DTX] = hist[H_DTY] = hist[H_DTZ] = 0.0;
  hist[H_FDX] = fdamp[0];
  hist[H_FDY] = fdamp[1];
  hist[H_FDZ] = fdamp[2];
  return true;
}

/* ----------------------------------------------------------------------
   The force the pair applied in the step its history was stored at, from that
   history alone: the central force of the stored rest length, the stored damping force, the stored tangential
   spring. Used at the start of a run that continues that step (SETUP_CONTINUE:
   a checkpoint read back), where the velocities are full-step ones and a damping
   force made from them would differ from the one the step applied. Nothing is
   changed or dissipated: the step already tallied it.
------------------------------------------------------------------------- */

static void stored_pair(const Coeffs &c, const PairState &s, const double *hist, PairResult &out)
{
  const double r = s.r;
  const bool linked = hist[H_LINK] > 0.5;
  out.linked = linked ? 1 : 0;
  if (!linked && r > c.r0) {
    out.active = 0;
    out.has_torque = 0;
    return;
  }
  const double rinv = 1.0 / r;
  const double nv[3] = {s.del[0] * rinv, s.del[1] * rinv, s.del[2] * rinv};
  const double reff = linked ? r - hist[H_DPL] : r;
  // a link on the yield plateau was left at its yield length (reff = ry): no cap again, the
  // temperatures have moved on since the step
  const double fc = central_force(c, reff);
  const double dt[3] = {hist[H_DTX], hist[H_DTY], hist[H_DTZ]};
  const double fdamp[3] = {hist[H_FDX], hist[H_FDY], hist[H_FDZ]};
  // the damping force is central without tangential damping (ct = 0): no tangential part
  // made of its round-off, which would give torques the step did not apply
  const double fdn = dot3(fdamp, nv);
  double ftan[3];
  for (int k = 0; k < 3; ++k) ftan[k] = (c.ct > 0.0 ? fdamp[k] - fdn * nv[k] : 0.0) + c.kt * dt[k];
  out.has_torque = c.ct > 0.0 || c.kt > 0.0;
  const double fnorm = fdn - fc;
  for (int k = 0; k < 3; ++k) out.f[k] = fnorm * nv[k] + ftan[k];
  const double rsum = s.radi + s.radj;
  const double qi = rsum > 0.0 ? r * s.radi / rsum : 0.5 * r;
  double nxf[3];
  cross3(nv, ftan, nxf);
  for (int k = 0; k < 3; ++k) {
    out.ti[k] = qi * nxf[k];
    out.tj[k] = (r - qi) * nxf[k];
  }
  out.fcentral = fc;
  out.epot = central_energy(c, reff) + 0.5 * c.kt * dot3(dt, dt);
  out.active = 1;
}

void compute_pair(const Coeffs &c, const PairState &s, double *hist, PairResult &out)
{
  if (c.central_only && !s.setup && central_pair(c, s, hist, out)) return;
  compute_pair_general(c, s, hist, out);
}

void compute_pair_general(const Coeffs &c, const PairState &s, double *hist, PairResult &out)
{
  for (int k = 0; k < 3; ++k) out.f[k] = out.ti[k] = out.tj[k] = 0.0;
  out.fcentral = out.epot = out.ediss = 0.0;
  out.event = EV_NONE;
  out.has_torque = 1;
  if (s.setup == SETUP_CONTINUE) {
    stored_pair(c, s, hist, out);
    return;
  }

  const double r = s.r;
  bool linked = hist[H_LINK] > 0.5;
  double dp = hist[H_DPL];
  double gpl = hist[H_GPL];
  double dt[3] = {hist[H_DTX], hist[H_DTY], hist[H_DTZ]};
  const double fdprev[3] = {hist[H_FDX], hist[H_FDY], hist[H_FDZ]};
  const double espring_old = 0.5 * c.kt * dot3(dt, dt);

  // unit normal from i to j and the relative velocity at the contact point (Eq. 6)
  const double rinv = 1.0 / r;
  const double nv[3] = {s.del[0] * rinv, s.del[1] * rinv, s.del[2] * rinv};
  const double rsum = s.radi + s.radj;
  const double qi = rsum > 0.0 ? r * s.radi / rsum : 0.5 * r;
  const double qj = r - qi;
  double w[3], wxn[3];
  for (int k = 0; k < 3; ++k) w[k] = qj * s.wj[k] + qi * s.wi[k];
  cross3(w, nv, wxn);
  double vs[3];
  for (int k = 0; k < 3; ++k) vs[k] = s.vj[k] - s.vi[k] - wxn[k];
  const double vnn = dot3(vs, nv);
  double vt[3];
  for (int k = 0; k < 3; ++k) vt[k] = vs[k] - vnn * nv[k];

  // velocity Verlet applies a force in two half kicks, one on each side of
  // the force evaluation; the work of a damping force F over both is exactly
  // F . (v_before + v_after) / 2 dt. The first half is tallied now with this
  // step's force, the second with the next step's velocity (wprev). At the
  // start of a run the stored force carries weight 1/2 and v is the full-step
  // velocity, so that the first kick is also exact.
  // A damping force with no tangential part (ct = 0) acts through both centres and
  // exerts no torque: its work is done on the translational velocities alone.
  double dv[3];
  for (int k = 0; k < 3; ++k) dv[k] = s.vj[k] - s.vi[k];
  const double wprev = s.setup ? 0.0 : 0.5 * s.dt * dot3(fdprev, c.ct > 0.0 ? vs : dv);
  const double dinc = s.setup ? 0.0 : s.dt;

  // Table I: an unlinked pair links only when r <= rmin
  if (!linked && r <= c.rmin) {
    linked = true;
    dp = gpl = 0.0;
    out.event = EV_LINK;
  }
  // Table I: a linked pair breaks when r > rmax; its stored energy is released.
  // The bond's force acted until the middle of the last drift (its last half
  // kick), so the energy it leaves behind is U at the midpoint of the drift
  // (second order in dt; U at the end of the drift would be first order)
  if (linked && r > c.rmax) {
    out.ediss += central_energy(c, r - dp - 0.5 * vnn * dinc) + espring_old + wprev;
    out.event = EV_BREAK_TENSION;
    zero_history(hist);
    out.linked = 0;
    out.active = 0;
    return;
  }
  // an unlinked pair beyond contact does not interact; a friction spring
  // left from the contact releases its energy
  if (!linked && r > c.r0) {
    out.ediss += espring_old + wprev;
    zero_history(hist);
    out.linked = 0;
    out.active = 0;
    return;
  }

  // tangential spring: carry the elastic displacement into the current tangent
  // plane with its magnitude kept, then add this step's tangential motion
  const bool spring = c.kt > 0.0 && (linked || c.mu > 0.0);
  double mag_old = 0.0;    // the spring's elongation at the start of the step
  if (spring) {
    const double mag2 = dot3(dt, dt);
    mag_old = std::sqrt(mag2);
    if (mag2 > 0.0) {
      const double proj = dot3(dt, nv);
      for (int k = 0; k < 3; ++k) dt[k] -= proj * nv[k];
      const double m2 = dot3(dt, dt);
      const double scale = m2 > 0.0 ? std::sqrt(mag2 / m2) : 0.0;
      for (int k = 0; k < 3; ++k) dt[k] *= scale;
    }
    for (int k = 0; k < 3; ++k) dt[k] += vt[k] * dinc;
  } else {
    out.ediss += espring_old;    // a spring that no longer applies lets go
    dt[0] = dt[1] = dt[2] = 0.0;
  }

  // shear resistance of a linked pair: elastic-perfectly-plastic in gamma = |dt| / r
  if (linked && spring && c.gammay >= 0.0) {
    const double lim = c.gammay * r;
    const double mag = std::sqrt(dot3(dt, dt));
    if (mag > lim) {
      const double scale = lim / mag;
      // the slip dissipates the spring force over it, which went from kt |dt_old| to the cap
      // kt lim in the step: the trapezoid (as the two half kicks apply it; the cap alone at
      // the end of the step would make the ledger first order where the cap changes)
      out.ediss += 0.5 * c.kt * (mag_old + lim) * (mag - lim);
      for (int k = 0; k < 3; ++k) dt[k] *= scale;
      gpl += (mag - lim) * rinv;
      if (c.gammares >= 0.0 && gpl > c.gammares) {
        // broken by shear: release the bond's energy less what the unlinked
        // contact keeps (the repulsive branch, if still in contact)
        const double elinked = central_energy(c, r - dp) + 0.5 * c.kt * lim * lim;
        const double eunlinked = r <= c.r0 ? central_energy(c, r) : 0.0;
        out.ediss += elinked - eunlinked;
        out.event = EV_BREAK_SHEAR;
        linked = false;
        dp = gpl = 0.0;
        dt[0] = dt[1] = dt[2] = 0.0;
        if (r > c.r0) {
          out.ediss += wprev;
          zero_history(hist);
          out.linked = 0;
          out.active = 0;
          return;
        }
      }
    }
  }

  // central potential force, Eq. (5), with the tension yield plateau for links
  double fc, epot;
  if (linked) {
    double reff = r - dp;
    fc = central_force(c, reff);
    if (fc < 0.0) {
      const double cap = yield_force(c, s.temp);
      if (-fc > cap) {
        // at the 0 K yield force (no temperature dependence) the root is rs itself
        const double ry = cap == c.fys ? c.rs : tensile_root(c, cap);
        out.ediss += cap * (reff - ry);    // plastic stretch at the yield force
        dp = r - ry;
        reff = ry;
        fc = -cap;
      }
    }
    epot = central_energy(c, reff);
  } else {
    fc = central_force(c, r);    // r <= r0: repulsive branch only
    epot = central_energy(c, r);
  }

  const double fdn = central_damping(c, linked, vnn, fc);

  // Coulomb friction of an unlinked contact caps its spring at mu |F_n|
  if (!linked && spring) {
    double fnormal = fc - fdn;    // repulsive normal force on the pair (>= 0 when limited)
    if (fnormal < 0.0) fnormal = 0.0;
    const double lim = c.mu * fnormal / c.kt;
    const double mag = std::sqrt(dot3(dt, dt));
    if (mag > lim) {
      // Coulomb slip: the trapezoid of the spring force over the slip, as for shear yield
      out.ediss += 0.5 * c.kt * (mag_old + lim) * (mag - lim);
      const double scale = mag > 0.0 ? lim / mag : 0.0;
      for (int k = 0; k < 3; ++k) dt[k] *= scale;
    }
  }

  // damping at the contact point, Eqs. (6) and (14); its dissipation is the
  // work of the half kicks of this and last step's damping force (see wprev)
  double fdamp[3];
  // (the damping force applied, limited or not, is the one tallied and stored)
  for (int k = 0; k < 3; ++k) fdamp[k] = fdn * nv[k] + c.ct * vt[k];
  const double wfirst = (s.setup ? 0.25 : 0.5) * s.dt * dot3(fdamp, vs);
  out.ediss += wprev + wfirst;
  if (s.setup)
    for (int k = 0; k < 3; ++k) fdamp[k] *= 0.5;

  // assemble: force on i, torques from the tangential part
  double ftan[3];
  for (int k = 0; k < 3; ++k) ftan[k] = c.ct * vt[k] + c.kt * dt[k];
  const double fnorm = fdn - fc;
  for (int k = 0; k < 3; ++k) out.f[k] = fnorm * nv[k] + ftan[k];
  double nxf[3];
  cross3(nv, ftan, nxf);
  for (int k = 0; k < 3; ++k) {
    out.ti[k] = qi * nxf[k];
    out.tj[k] = qj * nxf[k];
  }

  epot += 0.5 * c.kt * dot3(dt, dt);
  out.fcentral = fc;
  out.epot = epot;
  out.linked = linked ? 1 : 0;
  out.active = 1;

  hist[H_LINK] = linked ? 1.0 : 0.0;
  hist[H_DTX] = dt[0];
  hist[H_DTY] = dt[1];
  hist[H_DTZ] = dt[2];
  hist[H_DPL] = dp;
  hist[H_GPL] = gpl;
  hist[H_FDX] = fdamp[0];
  hist[H_FDY] = fdamp[1];
  hist[H_FDZ] = fdamp[2];
}

}    // namespace DM2
