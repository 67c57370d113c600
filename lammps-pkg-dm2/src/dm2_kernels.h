/* -*- c++ -*- ----------------------------------------------------------
   DM2 package for LAMMPS: the formulas of the pair law, each written once.

   Yano & Horie, Phys. Rev. B 59, 13672 (1999), Sec. II. Small inline
   kernels (central force and energy of Eq. 5, the contact point and its
   relative velocity of Eq. 6, the damping force and the work of its half
   kicks, the tangential spring, its slip under friction or shear yield,
   the tension yield force, conduction of Eq. 13), and from them the two
   inline cases of the pair loop. The general law (dm2_law.cpp) with every
   state transition, the pair loop (pair_dm2.cpp) and fix dm2/heat use
   them; nothing here knows LAMMPS.

   Vectors of a planar (2D) system: Vec<true> lies in the plane (its z is
   zero and not computed), Axial<true> (spins, torques) is normal to it (only
   its z is computed). In 3D both are full 3-vectors.
------------------------------------------------------------------------- */

#ifndef DM2_KERNELS_H
#define DM2_KERNELS_H

#include "dm2_coeffs.h"
#include "dm2_history.h"

#include <cmath>

#if defined(__GNUC__)
#define DM2_INLINE inline __attribute__((always_inline))
#else
#define DM2_INLINE inline
#endif

namespace DM2 {

/* ---------------------------------------------------------------------- */
// vectors

template <bool Planar> struct Vec {
  double x, y, z;
  static DM2_INLINE Vec load(const double *a) { return {a[0], a[1], Planar ? 0.0 : a[2]}; }
  DM2_INLINE void store(double *a) const
  {
    a[0] = x;
    a[1] = y;
    if (!Planar) a[2] = z;
  }
  DM2_INLINE void add_to(double *a) const
  {
    a[0] += x;
    a[1] += y;
    if (!Planar) a[2] += z;
  }
  DM2_INLINE void subtract_from(double *a) const
  {
    a[0] -= x;
    a[1] -= y;
    if (!Planar) a[2] -= z;
  }
  DM2_INLINE Vec &operator+=(const Vec &b)
  {
    x += b.x;
    y += b.y;
    if (!Planar) z += b.z;
    return *this;
  }
};

template <bool Planar> struct Axial {
  double x, y, z;
  static DM2_INLINE Axial load(const double *a)
  {
    return Planar ? Axial{0.0, 0.0, a[2]} : Axial{a[0], a[1], a[2]};
  }
  DM2_INLINE void store(double *a) const
  {
    if (!Planar) {
      a[0] = x;
      a[1] = y;
    }
    a[2] = z;
  }
  DM2_INLINE void add_to(double *a) const
  {
    if (!Planar) {
      a[0] += x;
      a[1] += y;
    }
    a[2] += z;
  }
  DM2_INLINE Axial &operator+=(const Axial &b)
  {
    if (!Planar) {
      x += b.x;
      y += b.y;
    }
    z += b.z;
    return *this;
  }
};

template <bool P> DM2_INLINE Vec<P> operator+(const Vec<P> &a, const Vec<P> &b)
{
  return {a.x + b.x, a.y + b.y, P ? 0.0 : a.z + b.z};
}
template <bool P> DM2_INLINE Vec<P> operator-(const Vec<P> &a, const Vec<P> &b)
{
  return {a.x - b.x, a.y - b.y, P ? 0.0 : a.z - b.z};
}
template <bool P> DM2_INLINE Vec<P> operator*(double s, const Vec<P> &a)
{
  return {s * a.x, s * a.y, P ? 0.0 : s * a.z};
}
template <bool P> DM2_INLINE double dot(const Vec<P> &a, const Vec<P> &b)
{
  return P ? a.x * b.x + a.y * b.y : a.x * b.x + a.y * b.y + a.z * b.z;
}
template <bool P> DM2_INLINE Axial<P> operator+(const Axial<P> &a, const Axial<P> &b)
{
  return P ? Axial<P>{0.0, 0.0, a.z + b.z} : Axial<P>{a.x + b.x, a.y + b.y, a.z + b.z};
}
template <bool P> DM2_INLINE Axial<P> operator*(double s, const Axial<P> &a)
{
  return P ? Axial<P>{0.0, 0.0, s * a.z} : Axial<P>{s * a.x, s * a.y, s * a.z};
}
// w x a of an axial w and a polar a
template <bool P> DM2_INLINE Vec<P> cross(const Axial<P> &w, const Vec<P> &a)
{
  if constexpr (P) return {-w.z * a.y, w.z * a.x, 0.0};
  else return {w.y * a.z - w.z * a.y, w.z * a.x - w.x * a.z, w.x * a.y - w.y * a.x};
}
// a x b of two polar vectors
template <bool P> DM2_INLINE Axial<P> cross(const Vec<P> &a, const Vec<P> &b)
{
  if constexpr (P) return {0.0, 0.0, a.x * b.y - a.y * b.x};
  else return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

/* ---------------------------------------------------------------------- */
// the central potential of Eq. (5), U(r) + alpha: measured from the bonded equilibrium
// U(r0) = -alpha; force positive = repulsive

// m = 1, n = 2 (the paper's powers), in q = r0 / r
DM2_INLINE double force_m1n2(const Coeffs &c, double q)
{
  return c.fpre * q * q * (q - 1.0);
}
DM2_INLINE double energy_m1n2(const Coeffs &c, double q)
{
  return c.alpha * (1.0 - q) * (1.0 - q);
}

// (q from 1/r, as compute_pair's inline case makes it: the same q, the same force)
inline double central_force(const Coeffs &c, double r)
{
  const double q = c.r0 * (1.0 / r);
  if (c.m1n2) return force_m1n2(c, q);
  return c.fpre * (std::pow(q, c.n + 1.0) - std::pow(q, c.m + 1.0));
}

inline double central_energy(const Coeffs &c, double r)
{
  const double q = c.r0 * (1.0 / r);
  if (c.m1n2) return energy_m1n2(c, q);
  return c.epre * (c.m * std::pow(q, c.n) - c.n * std::pow(q, c.m)) + c.alpha;
}

// U''(r): the stiffness of the central potential at r, = -dF/dr
inline double stiffness(const Coeffs &c, double r)
{
  const double q = c.r0 / r;
  return c.kn / (c.n - c.m) * ((c.n + 1.0) * std::pow(q, c.n + 2.0) -
                               (c.m + 1.0) * std::pow(q, c.m + 2.0));
}

// the tension yield force of a link at pair temperature temp (Fig. 3b): fys at 0 K,
// falling linearly to zero at tmelt (tmelt = 0: no temperature dependence)
DM2_INLINE double yield_force(const Coeffs &c, double temp)
{
  if (c.tmelt <= 0.0) return c.fys;
  const double frac = 1.0 - temp * c.tmelt_inv;
  return frac > 0.0 ? c.fys * frac : 0.0;
}

/* ---------------------------------------------------------------------- */
// the contact point and the damping there, Eq. (6)

// distance of the contact point from the centre of i along n: r R_i / (R_i + R_j)
DM2_INLINE double contact_arm(double r, double radi, double radj)
{
  if (radi == radj) return 0.5 * r;
  const double rsum = radi + radj;
  return rsum > 0.0 ? r * radi / rsum : 0.5 * r;
}

// velocity of j relative to i at the contact point: v_j - v_i - (q_j w_j + q_i w_i) x n
template <bool P>
DM2_INLINE Vec<P> contact_velocity(const Vec<P> &dv, const Axial<P> &wi, const Axial<P> &wj,
                                   double qi, double qj, const Vec<P> &n)
{
  return dv - cross(qj * wj + qi * wi, n);
}

// central damping force c_n v_n along n (positive when the pair separates), with
// c_n = cn + cn/close while the pair closes (v_n < 0) and cn while it opens. An unlinked
// contact (f_central >= 0, the repulsive branch) does not pull with contact/damping limited:
// its damping is at most f_central, so that f_central - damping >= 0. Links are never limited
// (they carry tension). InCase: the inline case calling (dm2_coeffs.h, case_uses), 0 for the
// general law.
template <int InCase = 0>
DM2_INLINE double central_damping(const Coeffs &c, bool linked, double vn, double f_central)
{
  double f = c.cn * vn;
  if constexpr (case_uses(InCase, K_cn_close)) {
    // vn while the pair closes, else 0, in arithmetic (exact): no branch on the sign of vn,
    // which changes at random from pair to pair
    const double vn_closing = 0.5 * (vn - std::fabs(vn));
    f += c.cn_close * vn_closing;
  }
  return (!linked && c.limit_damping && f > f_central) ? f_central : f;
}

// the damping force at the contact point on i, Eqs. (6) and (14): fdn along n (from
// central_damping) and c_t v_t
template <bool P>
DM2_INLINE Vec<P> damping_force(const Coeffs &c, double fdn, const Vec<P> &n, const Vec<P> &vt)
{
  return fdn * n + c.ct * vt;
}

// the tangential force on i: tangential damping and the spring t
template <bool P>
DM2_INLINE Vec<P> tangential_force(const Coeffs &c, const Vec<P> &vt, const Vec<P> &t)
{
  return c.ct * vt + c.kt * t;
}

// the total force on i: the central potential force (f_central > 0: repulsion, along -n), the
// central damping fdn along n, and the tangential force
template <bool P>
DM2_INLINE Vec<P> pair_force(double f_central, double fdn, const Vec<P> &n, const Vec<P> &ftan)
{
  return (fdn - f_central) * n + ftan;
}
template <bool P> DM2_INLINE Vec<P> pair_force(double f_central, double fdn, const Vec<P> &n)
{
  return (fdn - f_central) * n;
}

// the largest damping rate of a coefficient set (mass/time), for the time-step bound
inline double damping_rate_bound(const Coeffs &c)
{
  const double cn_max = c.cn + c.cn_close;
  return cn_max > c.ct ? cn_max : c.ct;
}

// Velocity Verlet applies a force in two half kicks, one on each side of the force
// evaluation; the work of a damping force F over both is F . (v_before + v_after) dt / 2.
// A step tallies the first half with its own force and the second half of the previous
// step's force (stored in the history) with its velocity.
DM2_INLINE double half_kick_work(double dt, double f, double v)
{
  return 0.5 * dt * f * v;
}
template <bool P> DM2_INLINE double half_kick_work(double dt, const Vec<P> &f, const Vec<P> &v)
{
  return half_kick_work(dt, 1.0, dot(f, v));
}
// the previous step's damping force works on the velocity at the contact point when it has
// a tangential part (ct > 0); a central force acts through both centres, exerts no torque
// and works on the relative translational velocity dv alone
template <bool P>
DM2_INLINE double previous_damping_work(const Coeffs &c, double dt, const Vec<P> &fprev,
                                        const Vec<P> &vcontact, const Vec<P> &dv)
{
  return half_kick_work(dt, fprev, c.ct > 0.0 ? vcontact : dv);
}

/* ---------------------------------------------------------------------- */
// the tangential spring (shear resistance of links, friction spring of contacts)

// the spring turned into the tangent plane of n with its length kept
template <bool P> DM2_INLINE Vec<P> rotate_spring(const Vec<P> &t, const Vec<P> &n)
{
  const double mag2 = dot(t, t);
  if (!(mag2 > 0.0)) return t;
  if constexpr (P) {
    // in the plane the tangent is e = z x n, and the result is sign(t . e) |t| e; without a
    // branch on the sign (either way as often)
    const double te = t.y * n.x - t.x * n.y;
    const double len = std::copysign(std::sqrt(mag2), te) * (te != 0.0 ? 1.0 : 0.0);
    return {-len * n.y, len * n.x, 0.0};
  } else {
    const Vec<P> tp = t - dot(t, n) * n;
    const double m2 = dot(tp, tp);
    return (m2 > 0.0 ? std::sqrt(mag2 / m2) : 0.0) * tp;
  }
}

// the spring slips back to the length lim (friction cap or shear yield); returns the energy
// dissipated: the spring force over the slip, which went from kt |t_old| at the start of the
// step to the cap kt lim (the trapezoid, as the two half kicks apply it)
template <bool P>
DM2_INLINE double slip_spring(const Coeffs &c, Vec<P> &t, double mag, double mag_old, double lim)
{
  t = (mag > 0.0 ? lim / mag : 0.0) * t;
  return 0.5 * c.kt * (mag_old + lim) * (mag - lim);
}

DM2_INLINE double spring_energy(const Coeffs &c, double t2)
{
  return 0.5 * c.kt * t2;
}

/* ---------------------------------------------------------------------- */
// the time-step bounds (pair dm2 prints and checks them at every run)

// neighbours of an element in a close-packed lattice: the z of the Gershgorin bound
inline double lattice_neighbours(int dimension)
{
  return dimension == 2 ? 6.0 : 12.0;
}
// the stiffness that sets the elastic bound of a set: U''(r) (at r0: kn), or the rotation of
// the tangential spring, 2.5 kt
inline double stiffness_bound(const Coeffs &c, double u2)
{
  return u2 > 2.5 * c.kt ? u2 : 2.5 * c.kt;
}
// Gershgorin: the largest frequency of a lattice of z neighbours of mass m and stiffness k is at
// most sqrt(2 z k / m); velocity Verlet is stable below 2 / that
inline double elastic_dt_bound(double k, double m, double z)
{
  return 2.0 / std::sqrt(2.0 * z * k / m);
}

/* ---------------------------------------------------------------------- */
// heat conduction, Eq. (13)

// the section of a pair of elements of diameter sum d: d x unit depth (2D), pi d^2 / 4 (3D)
DM2_INLINE double section_area(double d, bool dim3)
{
  return dim3 ? 0.78539816339744830962 * d * d : d;
}

// heat conducted from j into i in a step: lambda dt (T_j - T_i) / r A
DM2_INLINE double conducted_heat(double lambda_dt, double ti, double tj, double rinv, double area)
{
  return lambda_dt * (tj - ti) * rinv * area;
}
// the conductance lambda A / r of a pair (what conducted_heat multiplies by dt (T_j - T_i))
inline double conductance(double lambda, double area, double r)
{
  return lambda * area / r;
}

// the temperature of a pair, for its tension yield force: the mean of its elements'
DM2_INLINE double pair_temperature(double ti, double tj)
{
  return 0.5 * (ti + tj);
}

/* ---------------------------------------------------------------------- */
// the inline cases of the pair loop: a pair that stays inside its state in a step, with
// the general law's result to round-off (tests/cpp/test_dm2_fastpath.cpp); false, with
// nothing changed, sends the pair to the general law

// a link within rfast (dm2_coeffs.h) is below its tension yield force: always at 0 K (rfast <=
// rs), else tested (compression or tension is as likely: without a branch); the temperature
// of the pair is asked for only then
template <class PairTemperature>
DM2_INLINE bool below_yield(const Coeffs &c, double f_central, PairTemperature temperature_of_pair)
{
  return c.tmelt <= 0.0 ||
      ((f_central >= 0.0) | (-f_central <= yield_force(c, temperature_of_pair())));
}

template <bool P> struct InlineResult {
  Vec<P> f;                  // force on i (j gets -f)
  Axial<P> n_cross_ftan;    // n x (tangential force): the torque on i is q_i times it, on j q_j
  double qi, qj;             // the contact arms
  double rinv;               // 1 / r
  double epot;               // potential energy (0 unless asked for)
  double ediss;              // energy dissipated in the step
};

// LOOP_CENTRAL: no tangential force; linked with r <= rmax (closer than rmin too: a link has
// no event there), its effective length r - plastic stretch <= rfast and below the yield
// force, or an unlinked contact with rmin < r <= r0. The normal relative velocity does not
// depend on spin (w x n is normal to n): dv . n.
// temperature_of_pair() is called only for a temperature-dependent yield force.
// del = x_j - x_i, r = |del|, rinv = 1/r
template <class S, class PairTemperature>
DM2_INLINE bool central_case(const Coeffs &c, bool linked, const Vec<S::planar> &del, double r,
                             double rinv, const Vec<S::planar> &dv, double dt, bool need_energy,
                             PairTemperature temperature_of_pair, double *hist,
                             InlineResult<S::planar> &out)
{
  using V = Vec<S::planar>;
  // the tensile force grows up to rs <= xpeak r0: below the 0 K yield force up to rfast.
  // A link stretched plastically acts at its effective length r - plastic stretch (which
  // stays below rfast) and breaks at r > rmax; an unlinked pair has no plastic stretch
  const double rhi = linked ? c.rfast : c.r0;
  const double stretch = linked ? hist[S::plastic_stretch] : 0.0;
  const double reff = r - stretch;
  const double rlo = linked ? c.rlink_inline : c.rmin_inline;
  if (!((r > rlo) & (reff <= rhi) & (r <= c.rmax))) return false;
  const double q = stretch == 0.0 ? c.r0 * rinv : c.r0 * (1.0 / reff);
  const double f_central = force_m1n2(c, q);
  if (linked && !below_yield(c, f_central, temperature_of_pair)) return false;
  // (n = del / r is not formed: dv . del runs beside the root and the division of 1/r, and
  // the forces along n are made from del; the pair loop is faster by 10 % so)
  const double vn = dot(dv, del) * rinv;
  const double fdn = central_damping<IN_CENTRAL>(c, linked, vn, f_central);
  // the stored damping force is central (ct = 0): it works on dv
  out.ediss = previous_damping_work(c, dt, V::load(hist + S::damping_force), dv, dv) +
      half_kick_work(dt, fdn, vn);    // (the work of fdn n on dv . n = vn)
  ((fdn * rinv) * del).store(hist + S::damping_force);    // damping_force(): no ct part
  out.f = pair_force(f_central * rinv, fdn * rinv, del);
  out.rinv = rinv;
  out.epot = need_energy ? energy_m1n2(c, q) : 0.0;
  return true;
}

// LOOP_LINK: a link of the full model (shear spring, tangential damping) that stays elastic:
// r <= rmax, r - plastic stretch <= rfast, below the yield force and the spring below
// its yield strain after this step's increment. The history is written only once the pair
// is known to stay in this state.
template <class S, class PairTemperature>
DM2_INLINE bool link_case(const Coeffs &c, const Vec<S::planar> &del, double r, double rinv,
                          const Vec<S::planar> &dv, const Axial<S::planar> &wi,
                          const Axial<S::planar> &wj, double radi, double radj, double dt,
                          bool need_energy, PairTemperature temperature_of_pair, double *hist,
                          InlineResult<S::planar> &out)
{
  static_assert(!S::central, "the link case needs a layout with the tangential spring");
  using V = Vec<S::planar>;
  const double stretch = hist[S::plastic_stretch];    // (see central_case)
  const double reff = r - stretch;
  if (!((r > c.rlink_inline) & (reff <= c.rfast) & (r <= c.rmax))) return false;
  const V n = rinv * del;
  const double qi = contact_arm(r, radi, radj);
  const double qj = r - qi;
  const V vs = contact_velocity(dv, wi, wj, qi, qj, n);
  const double vn = dot(vs, n);
  const V vt = vs - vn * n;
  const V t = rotate_spring(V::load(hist + S::spring), n) + dt * vt;
  const double lim = c.gammay * r;
  const double q = stretch == 0.0 ? c.r0 * rinv : c.r0 * (1.0 / reff);
  const double f_central = force_m1n2(c, q);
  const double t2 = dot(t, t);
  if (!((c.gammay < 0.0 || t2 <= lim * lim) && below_yield(c, f_central, temperature_of_pair)))
    return false;
  const double fdn = central_damping<IN_LINK>(c, true, vn, f_central);
  const V fdamp = damping_force(c, fdn, n, vt);
  out.ediss = previous_damping_work(c, dt, V::load(hist + S::damping_force), vs, dv) +
      half_kick_work(dt, fdamp, vs);
  t.store(hist + S::spring);
  fdamp.store(hist + S::damping_force);
  const V ftan = tangential_force(c, vt, t);
  out.f = pair_force(f_central, fdn, n, ftan);
  out.n_cross_ftan = cross(n, ftan);
  out.qi = qi;
  out.qj = qj;
  out.rinv = rinv;
  out.epot = need_energy ? energy_m1n2(c, q) + spring_energy(c, t2) : 0.0;
  return true;
}

}    // namespace DM2

#endif
