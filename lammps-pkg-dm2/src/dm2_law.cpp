/* ----------------------------------------------------------------------
   DM2 package for LAMMPS: the interaction law of one pair of elements.
   See dm2_law.h and doc/pair_dm2.rst for the equations and decisions; the
   formulas themselves are the kernels of dm2_kernels.h.
------------------------------------------------------------------------- */

#include "dm2_law.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace DM2 {

using V3 = Vec<false>;
using A3 = Axial<false>;

namespace {
  inline void zero_history(double *hist)
  {
    for (int k = 0; k < NHIST; ++k) hist[k] = 0.0;
  }

  // the inline case of the pair loop a coefficient set can use: every coefficient off its
  // default must be one the case handles at any value (dm2_coeffs.h). Called at the end of
  // setup(), where an rs not given (-1) has become rmax: rs is compared as resolved
  int choose_loop_case(const Coeffs &c)
  {
    if (!(c.alpha > 0.0)) return LOOP_GENERAL;
    bool central = true, link = c.kt > 0.0;
    for (int k = 0; k < NCOEFF; ++k) {
      if (c.value(k) == COEFF_SPECS[k].defval) continue;
      if (!(COEFF_SPECS[k].flags & IN_CENTRAL)) central = false;
      if (!(COEFF_SPECS[k].flags & IN_LINK)) link = false;
    }
    if (central) return LOOP_CENTRAL;
    return link ? LOOP_LINK : LOOP_GENERAL;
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
  static std::string message;    // (setup runs on the thread that parses the input)
  for (int k = 0; k < NCOEFF; ++k)
    if ((COEFF_SPECS[k].flags & NONNEG) && value(k) < 0.0) {
      message = std::string(COEFF_SPECS[k].keyword) + " must be >= 0";
      return message.c_str();
    }
  if (mu > 0.0 && kt <= 0.0) return "mu > 0 needs a friction spring kt > 0";
  if (gammares >= 0.0 && gammay < 0.0) return "gammares needs a yield strain gammay";

  fpre = alpha * m * n / (r0 * (n - m));
  epre = alpha / (n - m);
  kn = alpha * m * n / (r0 * r0);
  m1n2 = (m == 1.0 && n == 2.0);
  central_only = (kt == 0.0 && ct == 0.0 && mu == 0.0);
  xpeak = std::pow((n + 1.0) / (m + 1.0), 1.0 / (n - m));
  tmelt_inv = tmelt > 0.0 ? 1.0 / tmelt : 0.0;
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
  set_compression_bound(0.0);
  loop_case = choose_loop_case(*this);
  return nullptr;
}

void Coeffs::set_compression_bound(double r)
{
  rlink_inline = r;
  rmin_inline = std::max(rmin, r);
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
    const double dfdr = stiffness(c, r);    // d(-F)/dr
    double rn = (dfdr > 0.0) ? r - g / dfdr : 0.5 * (lo + hi);
    if (!(rn > lo && rn < hi)) rn = 0.5 * (lo + hi);
    if (std::fabs(rn - r) <= 1.0e-15 * c.r0) return rn;
    r = rn;
  }
  return r;
}

/* ----------------------------------------------------------------------
   The force the pair applied in the step its history was stored at, from that
   history alone: the central force of the stored rest length, the stored damping
   force, the stored tangential spring. Used at the start of a run that continues
   that step (SETUP_CONTINUE: a checkpoint read back), where the velocities are
   full-step ones and a damping force made from them would differ from the one the
   step applied. Nothing is changed or dissipated: the step already tallied it.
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
  const V3 n = (1.0 / r) * V3::load(s.del);
  // a link on the yield plateau was left at its yield length (r - plastic_stretch = ry): no
  // cap again, the temperatures have moved on since the step
  const double reff = linked ? r - hist[H_DPL] : r;
  const double f_central = central_force(c, reff);
  const V3 t = V3::load(hist + H_DTX);
  const V3 fdamp = V3::load(hist + H_FDX);
  // the damping force is central without tangential damping (ct = 0): no tangential part
  // made of its round-off, which would give torques the step did not apply
  const double fdn = dot(fdamp, n);
  const V3 ftan = (c.ct > 0.0 ? fdamp - fdn * n : V3{0.0, 0.0, 0.0}) + c.kt * t;
  out.has_torque = c.ct > 0.0 || c.kt > 0.0;
  pair_force(f_central, fdn, n, ftan).store(out.f);
  const double qi = contact_arm(r, s.radi, s.radj);
  const A3 tn = cross(n, ftan);
  (qi * tn).store(out.ti);
  ((r - qi) * tn).store(out.tj);
  out.fcentral = f_central;
  out.epot = central_energy(c, reff) + spring_energy(c, dot(t, t));
  out.active = 1;
}

/* ----------------------------------------------------------------------
   the law of one step; a pair of the central loop case that stays in its state
   takes the loop's inline case (the same kernels, fewer branches)
------------------------------------------------------------------------- */

void compute_pair(const Coeffs &c, const PairState &s, double *hist, PairResult &out)
{
  if (c.loop_case == LOOP_CENTRAL && !s.setup) {
    InlineResult<false> res;
    const V3 del = V3::load(s.del);
    const V3 dv = V3::load(s.vj) - V3::load(s.vi);
    const bool linked = hist[H_LINK] > 0.5;
    if (central_case<Slots<NHIST>>(c, linked, del, s.r, 1.0 / s.r, dv, s.dt, s.need_energy,
                                   [&] { return s.temp; }, hist, res)) {
      res.f.store(out.f);
      for (int k = 0; k < 3; ++k) out.ti[k] = out.tj[k] = 0.0;
      // (a link's plastic stretch is kept by the inline case: its effective length)
      out.fcentral = linked && hist[H_DPL] != 0.0 ? central_force(c, s.r - hist[H_DPL])
                                                   : force_m1n2(c, c.r0 * res.rinv);
      out.epot = res.epot;
      out.ediss = res.ediss;
      out.event = EV_NONE;
      out.linked = linked ? 1 : 0;
      out.active = 1;
      out.has_torque = 0;
      hist[H_DTX] = hist[H_DTY] = hist[H_DTZ] = 0.0;
      return;
    }
  }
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
  double plastic_stretch = hist[H_DPL];
  double plastic_shear = hist[H_GPL];
  V3 t = V3::load(hist + H_DTX);
  const V3 fdprev = V3::load(hist + H_FDX);
  const double espring_old = spring_energy(c, dot(t, t));

  // unit normal from i to j and the relative velocity at the contact point (Eq. 6)
  const double rinv = 1.0 / r;
  const V3 n = rinv * V3::load(s.del);
  const double qi = contact_arm(r, s.radi, s.radj);
  const double qj = r - qi;
  const V3 dv = V3::load(s.vj) - V3::load(s.vi);
  const V3 vs = contact_velocity(dv, A3::load(s.wi), A3::load(s.wj), qi, qj, n);
  const double vn = dot(vs, n);
  const V3 vt = vs - vn * n;

  // the second half kick of the previous step's damping force (half_kick_work). At the
  // start of a run there is none: the stored force carries weight 1/2 and v is the
  // full-step velocity, so that the first kick is also exact
  const double wprev = s.setup ? 0.0 : previous_damping_work(c, s.dt, fdprev, vs, dv);
  const double dinc = s.setup ? 0.0 : s.dt;

  // Table I: an unlinked pair links only when r <= rmin
  if (!linked && r <= c.rmin) {
    linked = true;
    plastic_stretch = plastic_shear = 0.0;
    out.event = EV_LINK;
  }
  // Table I: a linked pair breaks when r > rmax; its stored energy is released.
  // The bond's force acted until the middle of the last drift (its last half
  // kick), so the energy it leaves behind is U at the midpoint of the drift
  // (second order in dt; U at the end of the drift would be first order)
  if (linked && r > c.rmax) {
    out.ediss += central_energy(c, r - plastic_stretch - 0.5 * vn * dinc) + espring_old + wprev;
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

  // tangential spring: carried into the current tangent plane with its length kept,
  // plus this step's tangential motion
  const bool spring = c.kt > 0.0 && (linked || c.mu > 0.0);
  const double mag_old = std::sqrt(dot(t, t));    // the spring's length at the step's start
  if (spring) {
    t = rotate_spring(t, n) + dinc * vt;
  } else {
    out.ediss += espring_old;    // a spring that no longer applies lets go
    t = V3{0.0, 0.0, 0.0};
  }

  // shear resistance of a linked pair: elastic-perfectly-plastic in gamma = |t| / r
  if (linked && spring && c.gammay >= 0.0) {
    const double lim = c.gammay * r;
    const double mag = std::sqrt(dot(t, t));
    if (mag > lim) {
      out.ediss += slip_spring(c, t, mag, mag_old, lim);
      plastic_shear += (mag - lim) * rinv;
      if (c.gammares >= 0.0 && plastic_shear > c.gammares) {
        // broken by shear: release the bond's energy less what the unlinked
        // contact keeps (the repulsive branch, if still in contact)
        const double elinked = central_energy(c, r - plastic_stretch) + spring_energy(c, lim * lim);
        const double eunlinked = r <= c.r0 ? central_energy(c, r) : 0.0;
        out.ediss += elinked - eunlinked;
        out.event = EV_BREAK_SHEAR;
        linked = false;
        plastic_stretch = plastic_shear = 0.0;
        t = V3{0.0, 0.0, 0.0};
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
  double f_central, epot;
  if (linked) {
    double reff = r - plastic_stretch;
    f_central = central_force(c, reff);
    if (f_central < 0.0) {
      const double cap = yield_force(c, s.temp);
      if (-f_central > cap) {
        // at the 0 K yield force (no temperature dependence) the root is rs itself
        const double ry = cap == c.fys ? c.rs : tensile_root(c, cap);
        out.ediss += cap * (reff - ry);    // plastic stretch at the yield force
        plastic_stretch = r - ry;
        reff = ry;
        f_central = -cap;
      }
    }
    epot = central_energy(c, reff);
  } else {
    f_central = central_force(c, r);    // r <= r0: repulsive branch only
    epot = central_energy(c, r);
  }

  const double fdn = central_damping(c, linked, vn, f_central);

  // Coulomb friction of an unlinked contact caps its spring at mu |F_n|
  if (!linked && spring) {
    double fnormal = f_central - fdn;    // repulsive normal force on the pair (>= 0 when limited)
    if (fnormal < 0.0) fnormal = 0.0;
    const double lim = c.mu * fnormal / c.kt;
    const double mag = std::sqrt(dot(t, t));
    if (mag > lim) out.ediss += slip_spring(c, t, mag, mag_old, lim);
  }

  // damping at the contact point, Eqs. (6) and (14): the force applied (limited or not) is
  // the one tallied and stored; at the start of a run with weight 1/2 (see wprev)
  V3 fdamp = damping_force(c, fdn, n, vt);
  if (s.setup) fdamp = 0.5 * fdamp;
  out.ediss += wprev + half_kick_work(s.dt, fdamp, vs);

  // assemble: force on i, torques from the tangential part
  const V3 ftan = tangential_force(c, vt, t);
  pair_force(f_central, fdn, n, ftan).store(out.f);
  const A3 tn = cross(n, ftan);
  (qi * tn).store(out.ti);
  (qj * tn).store(out.tj);

  out.fcentral = f_central;
  out.epot = epot + spring_energy(c, dot(t, t));
  out.linked = linked ? 1 : 0;
  out.active = 1;

  hist[H_LINK] = linked ? 1.0 : 0.0;
  t.store(hist + H_DTX);
  hist[H_DPL] = plastic_stretch;
  hist[H_GPL] = plastic_shear;
  fdamp.store(hist + H_FDX);
}

}    // namespace DM2
