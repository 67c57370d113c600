/* ----------------------------------------------------------------------
   DM2 package for LAMMPS: the checks of pair_style dm2 — input (init), the
   stable time step and the compression warning, and finite state every step.
------------------------------------------------------------------------- */

#include "pair_dm2.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix_nve_sphere.h"
#include "force.h"
#include "group.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "update.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>

using namespace LAMMPS_NS;
using namespace DM2;

static constexpr double SAFE_DT_FRACTION = 0.25;
static constexpr double BIG = 1.0e300;
// r0 of a type pair within this range of the contact distance R_i + R_j of its elements
static constexpr double R0_CONTACT_LO = 0.8, R0_CONTACT_HI = 1.25;

/* ----------------------------------------------------------------------
   print the stable time step of the stiffest pair and warn above a safe fraction
   Gershgorin bound on the largest frequency of a lattice of z neighbours:
   omega^2 <= 2 z k / M, with k the largest of U''(r0) and 2.5 kt (rotation),
   and the explicit-damping bound dt <= M / (z cn)
------------------------------------------------------------------------- */

void PairDM2::check_timestep()
{
  double mlocal = BIG;
  for (int i = 0; i < atom->nlocal; i++) mlocal = MIN(mlocal, atom->rmass[i]);
  double mmin;
  MPI_Allreduce(&mlocal, &mmin, 1, MPI_DOUBLE, MPI_MIN, world);
  // the compression check of the run (check_compression): off until set up below
  qwarn_table.assign(coeff_table.size(), INFINITY);
  xcrit_table.assign(coeff_table.size(), 0.0);
  comp_worst = comp_q = 0.0;
  comp_step = -1;
  comp_warned = comp_active = 0;
  dt_mmin = mmin;
  // the sets of type pairs i > j are those of j, i (as init_one makes them after this)
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i + 1; j <= atom->ntypes; j++)
      if (setflag[i][j])
        for (int gb = 0; gb < 2; gb++) coeff_table[index(j, i, gb)] = coeff_table[index(i, j, gb)];
  for (auto &c : coeff_table) c.set_compression_bound(0.0);
  if (mmin >= BIG || mmin <= 0.0) return;

  double kmax = 0.0, cmax = 0.0;
  for (const auto &c : coeff_table) {
    if (c.alpha <= 0.0) continue;
    kmax = MAX(kmax, stiffness_bound(c, c.kn));
    cmax = MAX(cmax, damping_rate_bound(c));
  }
  if (kmax <= 0.0) return;
  const double z = lattice_neighbours(domain->dimension);
  const double dt_elastic = elastic_dt_bound(kmax, mmin, z);
  const double dt_damp = cmax > 0.0 ? mmin / (z * cmax) : BIG;
  const double dt_crit = MIN(dt_elastic, dt_damp);
  if (comm->me == 0)
    utils::logmesg(lmp,
                   "Pair dm2 stable time step: {:.4g} (elastic {:.4g}, damping {:.4g}); "
                   "time step {:.4g} is {:.3g} of it\n",
                   dt_crit, dt_elastic, dt_damp < BIG ? dt_damp : INFINITY, update->dt,
                   update->dt / dt_crit);
  if (update->dt > SAFE_DT_FRACTION * dt_crit && comm->me == 0)
    error->warning(FLERR, "Pair dm2: time step {:.4g} exceeds {} of the stable bound {:.4g}",
                   update->dt, SAFE_DT_FRACTION, dt_crit);

  // a compressed pair is stiffer: U''(r) grows as r falls below r0. The time step exceeds
  // the safe fraction of the elastic bound (elastic_dt_bound) where U''(r) > kcrit; the
  // distance r_crit where U''(r_crit) = kcrit is found once per coefficient set, and the
  // loops note pairs closer than it (r0/r > r0/r_crit = qwarn)
  // (kcrit: elastic_dt_bound(kcrit, mmin, z) = dt / SAFE_DT_FRACTION)
  const double kcrit = mmin * (2.0 * SAFE_DT_FRACTION / update->dt) *
      (2.0 * SAFE_DT_FRACTION / update->dt) / (2.0 * z);
  for (size_t k = 0; k < coeff_table.size(); ++k) {
    const Coeffs &c = coeff_table[k];
    // a set already stiff enough at r0 for a warning above (or none) is not checked again
    if (c.alpha <= 0.0 || stiffness_bound(c, c.kn) >= kcrit) continue;
    // U''(x r0) decreases in x: bisection for U''(x r0) = kcrit
    double lo = 0.0, hi = 1.0;
    for (int it = 0; it < 200 && hi - lo > 1.0e-12; ++it) {
      const double x = 0.5 * (lo + hi);
      if (stiffness(c, x * c.r0) > kcrit) lo = x; else hi = x;
    }
    xcrit_table[k] = hi;
    qwarn_table[k] = 1.0 / hi;
    comp_active = 1;
    // the inline cases leave pairs closer than r_crit to the general law, which notes them
    coeff_table[k].set_compression_bound(hi * c.r0);
  }
}

void PairDM2::note_compression(double q, int set)
{
  const double w = q / qwarn_table[set];
  if (w > comp_worst) {
    comp_worst = w;
    comp_q = q;
    comp_set = set;
    comp_step = update->ntimestep;
  }
}

/* ----------------------------------------------------------------------
   the compression check: on reneighbouring steps and the last step of a run the largest
   compression beyond r_crit noted by the loops (all ranks) is warned once per run
------------------------------------------------------------------------- */

void PairDM2::check_compression()
{
  struct {
    double value;
    int rank;
  } mine{comp_worst, comm->me}, worst{0.0, 0};
  MPI_Allreduce(&mine, &worst, 1, MPI_DOUBLE_INT, MPI_MAXLOC, world);
  if (worst.value <= 1.0) return;
  double info[3] = {comp_q, (double) comp_set, (double) comp_step};
  MPI_Bcast(info, 3, MPI_DOUBLE, worst.rank, world);
  comp_warned = 1;
  comp_active = 0;
  const double xcrit = xcrit_table[(int) info[1]];
  for (auto &q : qwarn_table) q = INFINITY;
  for (auto &x : xcrit_table) x = 0.0;
  for (auto &c : coeff_table) c.set_compression_bound(0.0);
  if (comm->me != 0) return;
  const Coeffs &c = coeff_table[(int) info[1]];
  const double r = c.r0 / info[0];
  const double z = lattice_neighbours(domain->dimension);
  const double bound = elastic_dt_bound(stiffness_bound(c, stiffness(c, r)), dt_mmin, z);
  const double bound0 = elastic_dt_bound(stiffness_bound(c, c.kn), dt_mmin, z);
  error->warning(FLERR,
                 "Pair dm2: at step {} a pair was compressed to r/r0 = {:.4g} (below r_crit/r0 "
                 "= {:.4g}), where the time step {:.4g} exceeds {} of the stable bound {:.4g} "
                 "of the local stiffness U''(r) (the bound at r0 is {:.4g}): the integration "
                 "gains energy there; reduce the time step (warned once per run)",
                 (bigint) info[2], r / c.r0, xcrit, update->dt,
                 SAFE_DT_FRACTION, bound, bound0);
}

/* ----------------------------------------------------------------------
   the checks of every step, after the pair loop
------------------------------------------------------------------------- */

void PairDM2::check_step(double force_sum)
{
  // every step: the sum of the pair forces of the loop (NaN or inf in one stays in it);
  // positions and velocities when a run starts, on reneighbouring steps and at its end
  const bool full = update->setupflag || neighbor->ago == 0 ||
      update->ntimestep >= update->laststep;
  // (a NaN distance or velocity also makes the dissipation of its pair NaN: ediss_cum)
  if (!std::isfinite(force_sum + ediss_cum) || (full && !state_finite())) report_nonfinite();
  if (comp_active && !comp_warned && full) check_compression();
}

/* ----------------------------------------------------------------------
   positions and velocities of the owned elements are finite: one pass over the two
   contiguous arrays that vectorizes (an integer or-reduction: a double is inf or NaN
   when its exponent bits are all set, and then adding one to its exponent carries
   into the sign bit)
------------------------------------------------------------------------- */

bool PairDM2::state_finite() const
{
  const int n3 = 3 * atom->nlocal;
  if (n3 == 0) return true;
  constexpr uint64_t EXP = 0x7ff0000000000000ULL, ONE = 0x0010000000000000ULL;
  uint64_t acc = 0;
  for (const double *a : {atom->x[0], atom->v[0]}) {
    for (int k = 0; k < n3; ++k) {
      uint64_t u;
      memcpy(&u, a + k, sizeof(u));
      acc |= (u & EXP) + ONE;
    }
  }
  return (acc >> 63) == 0;
}

void PairDM2::report_nonfinite()
{
  const int nlocal = atom->nlocal;
  double **x = atom->x, **v = atom->v, **f = atom->f;
  auto finite3 = [](const double *a) {
    return std::isfinite(a[0]) && std::isfinite(a[1]) && std::isfinite(a[2]);
  };
  std::string ids, what;
  int nbad = 0;
  bool bx = false, bv = false, bf = false;
  for (int i = 0; i < nlocal; i++) {
    const bool fx = finite3(x[i]), fv = finite3(v[i]), ff = finite3(f[i]);
    if (fx && fv && ff) continue;
    bx |= !fx;
    bv |= !fv;
    bf |= !ff;
    if (nbad < 10) ids += fmt::format(" {}", atom->tag[i]);
    nbad++;
  }
  if (nbad > 10) ids += fmt::format(" ... ({} in all on this rank)", nbad);
  for (const char *w : {bx ? "position" : nullptr, bv ? "velocity" : nullptr,
                        bf ? "force" : nullptr})
    if (w) what += (what.empty() ? " " : ", ") + std::string(w);
  // the likely causes: elements at the same point (r = 0), an element without mass
  std::string cause;
  const int *ilist = list ? list->ilist : nullptr;
  for (int ii = 0; ilist && ii < list->inum && cause.size() < 200; ii++) {
    const int i = ilist[ii];
    for (int jj = 0; jj < list->numneigh[i]; jj++) {
      const int j = list->firstneigh[i][jj] & NEIGHMASK;
      const double dx = x[j][0] - x[i][0], dy = x[j][1] - x[i][1], dz = x[j][2] - x[i][2];
      if (dx * dx + dy * dy + dz * dz == 0.0)
        cause += fmt::format(" elements {} and {} are at the same point (r = 0);", atom->tag[i],
                             atom->tag[j]);
    }
  }
  for (int i = 0; i < nlocal && cause.size() < 400; i++)
    if (!(atom->rmass[i] > 0.0) || !std::isfinite(atom->rmass[i]))
      cause += fmt::format(" element {} has mass {};", atom->tag[i], atom->rmass[i]);
  if (nbad == 0)
    error->one(FLERR,
               "Pair dm2: a non-finite pair force or dissipated energy in the pair loop at step "
               "{}, though the positions, velocities and forces of this rank's elements are "
               "finite (a ghost element's velocity or position?): the run is stopped",
               update->ntimestep);
  error->one(FLERR,
             "Pair dm2: non-finite{} of element(s){} at step {}:{} the run is stopped (two "
             "elements at the same point, a zero mass or an unstable time step make forces, "
             "velocities and positions infinite or NaN)",
             what, ids, update->ntimestep, cause.empty() ? "" : cause);
}

/* ----------------------------------------------------------------------
   input checks of init_style: what the commands cannot check one by one
------------------------------------------------------------------------- */

namespace {
// the moment-of-inertia factor of a fix nve/sphere: 0.5 with the disc option, 0.4 without
struct NVESphereInertia : public FixNVESphere {
  static double of(FixNVESphere *fix) { return fix->*(&NVESphereInertia::inertia); }
};
}    // namespace

void PairDM2::check_inputs()
{
  // the time step
  if (!(update->dt > 0.0) || !std::isfinite(update->dt))
    error->all(FLERR, "Pair style dm2: the time step must be a finite number > 0, got {} "
                      "(timestep command)", update->dt);

  // every element has a finite mass > 0
  if (atom->rmass_flag) {
    tagint bad = MAXTAGINT, badall;
    for (int i = 0; i < atom->nlocal; i++)
      if (!(atom->rmass[i] > 0.0) || !std::isnormal(atom->rmass[i]))
        bad = MIN(bad, atom->tag[i]);
    MPI_Allreduce(&bad, &badall, 1, MPI_LMP_TAGINT, MPI_MIN, world);
    if (badall != MAXTAGINT)
      error->all(FLERR, "Pair style dm2: element {} has a mass that is not a finite normal number "
                        "> 0 (at step {}): every element needs a mass > 0 (set ... mass, or "
                        "density with a diameter > 0)", badall, update->ntimestep);
  }

  // 2D: the elements are discs, integrated by fix nve/sphere disc
  if (domain->dimension == 2)
    for (const auto &fix : modify->get_fix_by_style("^nve/sphere")) {
      auto *nve = dynamic_cast<FixNVESphere *>(fix);
      if (nve && NVESphereInertia::of(nve) != 0.5)
        error->all(FLERR, "Pair style dm2 in 2D: fix {} (nve/sphere) integrates the elements "
                          "as spheres (inertia 0.4 M R^2): add the disc option, fix {} {} "
                          "nve/sphere disc", fix->id, fix->id, group->names[fix->igroup]);
    }

  // the neighbour skin: the default of the unit style may be far off the elements' size
  if (neighbor->skin > 10.0 * cut_global)
    error->all(FLERR, "Pair style dm2: the neighbor skin {} is {:.3g} times the pair cutoff {} "
                      "(the default of units {} is too large for these elements?): set it "
                      "with the neighbor command, e.g. neighbor {:.3g} bin",
               neighbor->skin, neighbor->skin / cut_global, cut_global, update->unit_style,
               0.2 * cut_global);

  // link/init links pairs it would break at once beyond rmax
  const int nt = atom->ntypes;
  if (linkinit_pending && allocated)
    for (int i = 1; i <= nt; i++)
      for (int j = i; j <= nt; j++) {
        if (!setflag[i][j]) continue;
        const Coeffs &c = coeff_table[index(i, j, 0)];
        const Coeffs &g = coeff_table[index(i, j, 1)];
        if (rlink > c.rmax)
          error->all(FLERR, "Pair style dm2 link/init {} exceeds rmax {} of pair_coeff {} {}: "
                            "the pairs it links beyond rmax break at the first step; link/init "
                            "must be <= rmax", rlink, c.rmax, i, j);
        if (gb_used && rlink > g.rmax && comm->me == 0)
          error->warning(FLERR, "Pair style dm2 link/init {} exceeds the grain-boundary rmax {} "
                                "of pair_coeff {} {}: grain-boundary pairs closer than link/init "
                                "but beyond gb/rmax are linked and break at the first step",
                         rlink, g.rmax, i, j);
      }

  // r0 against the contact distance R_i + R_j of the elements of each type pair
  if (atom->radius_flag && allocated) {
    std::vector<double> rlo(nt + 1, BIG), rhi(nt + 1, -BIG), alo(nt + 1), ahi(nt + 1);
    for (int i = 0; i < atom->nlocal; i++) {
      const int t = atom->type[i];
      rlo[t] = MIN(rlo[t], atom->radius[i]);
      rhi[t] = MAX(rhi[t], atom->radius[i]);
    }
    MPI_Allreduce(rlo.data(), alo.data(), nt + 1, MPI_DOUBLE, MPI_MIN, world);
    MPI_Allreduce(rhi.data(), ahi.data(), nt + 1, MPI_DOUBLE, MPI_MAX, world);
    for (int i = 1; i <= nt && comm->me == 0; i++)
      for (int j = i; j <= nt; j++) {
        if (!setflag[i][j] || alo[i] >= BIG || alo[j] >= BIG) continue;
        const double dlo = alo[i] + alo[j], dhi = ahi[i] + ahi[j];
        const double r0 = coeff_table[index(i, j, 0)].r0;
        if (r0 < R0_CONTACT_LO * dlo || r0 > R0_CONTACT_HI * dhi)
          error->warning(FLERR, "Pair style dm2: r0 {} of pair_coeff {} {} is not within {}-{} "
                                "of the contact distance R_i + R_j = {:.4g}{} of the elements "
                                "of types {} and {}: elements at contact are then far from r0 "
                                "(links break or push at the first step); set the diameters "
                                "(set type N diameter) or r0 and rmax to match",
                         r0, i, j, R0_CONTACT_LO, R0_CONTACT_HI, dlo,
                         dhi > dlo ? fmt::format(" to {:.4g}", dhi) : std::string(), i, j);
      }
  }
}

