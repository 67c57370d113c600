/* -*- c++ -*- ----------------------------------------------------------
   DM2 package for LAMMPS: the interaction law of one pair of elements.

   This file knows nothing of LAMMPS, neighbour lists or MPI. It holds the
   DM2 law of Yano & Horie, Phys. Rev. B 59, 13672 (1999), Sec. II:
   bond states (Table I), central potential force (Eq. 5), temperature
   dependent tension yield (Fig. 3b), elastic-perfectly-plastic shear
   resistance (Fig. 3c), Coulomb friction, central and tangential damping
   at the contact point (Eq. 6), and the energy each of them dissipates.
   The pair style (pair_dm2.cpp) only loops over neighbours and tallies.
------------------------------------------------------------------------- */

#ifndef DM2_LAW_H
#define DM2_LAW_H

#include <cmath>

namespace DM2 {

// per-pair history slots (kept by LAMMPS' fix NEIGH_HISTORY)
// the fix negates every value when it stores the partner's copy, so scalar
// slots are read through fabs() and only the vector slots carry a sign
enum HistorySlot {
  H_LINK = 0,    // 1 = linked, 0 = not linked
  H_DTX = 1,     // elastic tangential displacement of j relative to i
  H_DTY = 2,     //   at the contact point (shear spring / friction spring)
  H_DTZ = 3,
  H_DPL = 4,     // plastic stretch of the bond from tension yield (>= 0)
  H_GPL = 5,     // accumulated plastic shear strain (>= 0)
  H_FDX = 6,     // damping force on i of the previous step, for the
  H_FDY = 7,     //   dissipated work of the velocity-Verlet kicks
  H_FDZ = 8,
  NHIST = 9
};

// The layouts of the stored history. The general law works on the full one (NHIST
// values); a run stores only what it can use: no tangential slots when no coefficient
// set has tangential forces (kt = ct = mu = 0, the paper's model: they stay zero), no z
// components in 2D (pair dm2 requires a 2D system to stay in its plane, where they stay
// zero). Each layout has its own size, so the size of a stored history names its
// layout (restart files); slot k of a layout is full-layout slot layout_slots(n)[k].
// The link flag is slot 0 of every layout.
enum CentralSlot { C_LINK = 0, C_DPL = 1, C_FDX = 2, C_FDY = 3, C_FDZ = 4 };
enum PlanarSlot { P_LINK = 0, P_DTX = 1, P_DTY = 2, P_DPL = 3, P_GPL = 4, P_FDX = 5, P_FDY = 6 };
constexpr int NHIST_CENTRAL = 5;       // 3D, central forces only
constexpr int NHIST_CENTRAL_2D = 4;    // 2D, central forces only
constexpr int NHIST_2D = 7;            // 2D, full model
constexpr int SLOTS_FULL[NHIST] = {0, 1, 2, 3, 4, 5, 6, 7, 8};
constexpr int SLOTS_CENTRAL[NHIST_CENTRAL] = {H_LINK, H_DPL, H_FDX, H_FDY, H_FDZ};
constexpr int SLOTS_CENTRAL_2D[NHIST_CENTRAL_2D] = {H_LINK, H_DPL, H_FDX, H_FDY};
constexpr int SLOTS_2D[NHIST_2D] = {H_LINK, H_DTX, H_DTY, H_DPL, H_GPL, H_FDX, H_FDY};

// full-layout slots of the layout of n values, nullptr if no layout has n values
inline const int *layout_slots(int n)
{
  switch (n) {
    case NHIST: return SLOTS_FULL;
    case NHIST_CENTRAL: return SLOTS_CENTRAL;
    case NHIST_CENTRAL_2D: return SLOTS_CENTRAL_2D;
    case NHIST_2D: return SLOTS_2D;
    default: return nullptr;
  }
}

// the layout a run needs
inline int layout_size(int dimension, bool central_only)
{
  if (dimension == 2) return central_only ? NHIST_CENTRAL_2D : NHIST_2D;
  return central_only ? NHIST_CENTRAL : NHIST;
}

// slots that change sign in the partner's copy of the history (vectors of j relative to i)
inline bool slot_is_vector(int full_slot)
{
  return full_slot == H_DTX || full_slot == H_DTY || full_slot == H_DTZ || full_slot == H_FDX ||
      full_slot == H_FDY || full_slot == H_FDZ;
}

// history of layout nfrom in layout nto: slots nto lacks are left out, those nfrom lacks
// are zero (both sizes must name layouts)
inline void convert_history(const double *src, int nfrom, double *dst, int nto)
{
  const int *from = layout_slots(nfrom), *to = layout_slots(nto);
  double full[NHIST] = {};
  for (int k = 0; k < nfrom; ++k) full[from[k]] = src[k];
  for (int k = 0; k < nto; ++k) dst[k] = full[to[k]];
}

// what happened to the pair's link in this step
enum Event { EV_NONE = 0, EV_LINK = 1, EV_BREAK_TENSION = 2, EV_BREAK_SHEAR = 3 };

struct Coeffs {
  // central potential, Eq. (5)
  double alpha = 0.0;    // energy (per unit depth in 2D)
  double m = 1.0, n = 2.0;
  double r0 = 0.0, rmin = 0.0, rmax = 0.0;
  // damping, Eq. (6)
  double cn = 0.0;       // central damping coefficient (mass/time)
  double ct = 0.0;       // tangential damping coefficient (mass/time)
  // shear resistance of linked pairs and friction spring of contacts
  double kt = 0.0;       // tangential stiffness (force/distance)
  double gammay = -1.0;  // yield shear strain; < 0: no shear yield
  double gammares = -1.0;// accumulated plastic shear strain at break; < 0: never
  double mu = 0.0;       // Coulomb friction coefficient of unlinked contacts
  // tension yield
  double rs = -1.0;      // distance at which the tension plateau starts; < 0: rmax
  double tmelt = 0.0;    // temperature where the yield force vanishes; 0: no T dependence
  // central damping of an unlinked contact limited so that its normal force never pulls:
  // applied c_n v_n at most the repulsive central force (pair_style keyword contact/damping,
  // limited = true, the default; full = false, c_n v_n unlimited). Links are never limited.
  bool limit_damping = true;

  // derived by setup()
  double fpre = 0.0;     // alpha m n / (r0 (n - m))
  double epre = 0.0;     // alpha / (n - m)
  double fys = 0.0;      // tensile central force at rs (the 0 K yield force)
  double xpeak = 0.0;    // r/r0 of the largest tensile force
  double kn = 0.0;       // U''(r0) = alpha m n / r0^2
  bool m1n2 = false;     // integer-power fast path m = 1, n = 2
  double rfast = 0.0;    // links up to here stay elastic: min(rmax, rs), rmax if tmelt > 0
  bool central_only = false;    // no tangential force (kt = ct = mu = 0): the paper's runs

  // compute the derived values; returns nullptr or a message naming the
  // first inconsistent coefficient
  const char *setup();
};

// central potential force (positive = repulsive) and energy U(r) + alpha,
// i.e. measured from the bonded equilibrium U(r0) = -alpha
inline double central_force(const Coeffs &c, double r)
{
  const double inv = c.r0 / r;
  if (c.m1n2) return c.fpre * inv * inv * (inv - 1.0);
  return c.fpre * (std::pow(inv, c.n + 1.0) - std::pow(inv, c.m + 1.0));
}

inline double central_energy(const Coeffs &c, double r)
{
  const double inv = c.r0 / r;
  if (c.m1n2) return c.alpha * (1.0 - inv) * (1.0 - inv);
  return c.epre * (c.m * std::pow(inv, c.n) - c.n * std::pow(inv, c.m)) + c.alpha;
}

// central damping force c_n v_n along n (positive when the pair separates); an unlinked
// contact (fc >= 0, the repulsive branch) does not pull: with limit_damping its damping is at
// most fc, so that fc - damping >= 0. Links are never limited (they carry tension).
inline double central_damping(const Coeffs &c, bool linked, double vn, double fc)
{
  const double f = c.cn * vn;
  return (!linked && c.limit_damping && f > fc) ? fc : f;
}

// tension yield force at pair temperature temp (0 K value when tmelt = 0)
inline double yield_force(const Coeffs &c, double temp)
{
  if (c.tmelt <= 0.0) return c.fys;
  const double frac = 1.0 - temp / c.tmelt;
  return frac > 0.0 ? c.fys * frac : 0.0;
}
// r at which the tensile force of the bond equals f (r0 <= r <= xpeak r0)
double tensile_root(const Coeffs &c, double f);

enum SetupMode { SETUP_STEP = 0, SETUP_START = 1, SETUP_CONTINUE = 2 };

struct PairState {
  // geometry: del = x_j - x_i, r = |del|, radii of i and j
  double del[3] = {0.0, 0.0, 0.0};
  double r = 0.0;
  double radi = 0.0, radj = 0.0;
  // velocities and angular velocities
  double vi[3] = {0.0, 0.0, 0.0}, vj[3] = {0.0, 0.0, 0.0};
  double wi[3] = {0.0, 0.0, 0.0}, wj[3] = {0.0, 0.0, 0.0};
  double temp = 0.0;     // pair temperature for the yield force
  double dt = 0.0;       // time step (for history increments and dissipation)
  int setup = 0;         // SETUP_STEP (0) in a step; SETUP_START (1) at the start of a run:
                         //   forces from the stored state, no increment of the tangential
                         //   displacement; SETUP_CONTINUE (2) at the start of a run that
                         //   continues the step the history was stored at (a checkpoint):
                         //   the force that step applied, nothing changed or dissipated
  int need_energy = 1;   // 0: epot may be left out (no energy tally this step)
};

struct PairResult {
  double f[3];           // total force on i (j gets -f)
  double ti[3], tj[3];   // torques on i and j
  double fcentral;       // central potential force, positive = repulsive
  double epot;           // potential energy of the pair after the step
  double ediss;          // energy dissipated by the pair in this step
  int linked;            // link state after the step
  int event;             // Event
  int active;            // 1 if the pair keeps history (linked or in contact)
  int has_torque;        // 0 if the torques are zero (no tangential force)
};

// Advance the pair by one step: update its history hist[NHIST] and return
// forces, torques, energies. hist of a pair never seen before is all zero.
// Returns after zeroing everything for pairs that do not interact.
void compute_pair(const Coeffs &c, const PairState &s, double *hist, PairResult &out);
// the same law without the fast path of the common case (for tests and benchmarks)
void compute_pair_general(const Coeffs &c, const PairState &s, double *hist, PairResult &out);

}    // namespace DM2

#endif
