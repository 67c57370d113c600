/* ----------------------------------------------------------------------
   DM2 package for LAMMPS: fix dm2/heat

   T_i += (de_i + dQ_i) / (cv M_i) each step, with
   de_i  the energy the pairs of pair dm2 dissipated into element i in the
         step (half of each pair's, Eq. 12), and
   dQ_i  = sum over linked or contacting neighbours j of
           lambda (T_j - T_i) / r_ij * A * dt (Eq. 13), A = d x 1 (2D),
           pi d^2 / 4 (3D), d the mean diameter of the two elements.
   The temperature is LAMMPS' per-atom temperature (fix property/atom
   temperature), communicated to ghost elements once it changed (the end
   of each step) and when new ghosts are made (reneighbouring), so that the
   pair style's tension yield and the conduction see current values.
------------------------------------------------------------------------- */

#include "fix_dm2_heat.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix_neigh_history.h"
#include "force.h"
#include "math_const.h"
#include "memory.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "dm2_args.h"
#include "fix_dm2_history.h"
#include "group.h"
#include "modify.h"
#include "pair_dm2.h"
#include "update.h"

#include <cmath>
#include <cstring>
#include <vector>

using namespace LAMMPS_NS;
using namespace FixConst;

static constexpr double CV_SI_LO = 50.0, CV_SI_HI = 20000.0;

/* ---------------------------------------------------------------------- */

FixDM2Heat::FixDM2Heat(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), pair(nullptr)
{
  if (narg < 5) utils::missing_cmd_args(FLERR, "fix dm2/heat", error);
  cv = DM2Args::number(FLERR, lmp, "Fix dm2/heat", "cv", arg[3]);
  lambda = DM2Args::number(FLERR, lmp, "Fix dm2/heat", "lambda", arg[4]);
  if (cv <= 0.0) error->all(FLERR, "Fix dm2/heat cv must be > 0, got {}", arg[3]);
  // in SI units, the specific heats of solids lie between ~100 and ~4000 J/(kg K)
  if (strcmp(update->unit_style, "si") == 0 && (cv < CV_SI_LO || cv > CV_SI_HI) &&
      comm->me == 0)
    error->warning(FLERR, "Fix dm2/heat cv {} J/(kg K) is outside {}-{} J/(kg K), the range of "
                          "the specific heats of solids (copper 385): is it in the units of "
                          "units si?", arg[3], CV_SI_LO, CV_SI_HI);
  if (lambda < 0.0) error->all(FLERR, "Fix dm2/heat lambda must be >= 0, got {}", arg[4]);

  tref = 300.0;
  conduction = 1;
  DM2Args::Once once;
  int iarg = 5;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "tref") == 0 || strcmp(arg[iarg], "conduction") == 0)
      once.check(FLERR, lmp, "Fix dm2/heat", arg[iarg]);
    if (strcmp(arg[iarg], "tref") == 0) {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "fix dm2/heat tref", error);
      tref = DM2Args::number(FLERR, lmp, "Fix dm2/heat", "tref", arg[iarg + 1]);
      if (tref < 0.0) error->all(FLERR, "Fix dm2/heat tref must be >= 0, got {}", arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "conduction") == 0) {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "fix dm2/heat conduction", error);
      conduction = utils::logical(FLERR, arg[iarg + 1], false, lmp);
      iarg += 2;
    } else {
      error->all(FLERR, "Unknown fix dm2/heat keyword {}: allowed are tref and conduction",
                 arg[iarg]);
    }
  }

  scalar_flag = 1;
  extscalar = 1;
  global_freq = 1;
  comm_forward = 1;
}

FixDM2Heat::~FixDM2Heat()
{
  // the pair style stops conducting when the fix goes (if it is still the same style). When
  // LAMMPS itself is deleted, Force goes before Modify (force is then a null pointer): no pair
  auto *p = (force && force->pair) ? dynamic_cast<PairDM2 *>(force->pair_match("dm2", 1, 0))
                                   : nullptr;
  if (p) p->request_conduction(0.0, 0);
}

int FixDM2Heat::setmask()
{
  return PRE_FORCE | POST_FORCE;
}

/* ---------------------------------------------------------------------- */

void FixDM2Heat::init()
{
  // several fixes dm2/heat (e.g. materials of different cv) must heat disjoint groups: an
  // element in two would take every step's dissipation twice; and one at most conducts (the
  // pair conducts for one fix: its lambda, within its group)
  const auto heats = modify->get_fix_by_style("^dm2/heat$");
  if (heats.size() > 1) {
    int nconduct = 0, groupbits = 0, overlap = 0;
    for (auto *h : heats) {
      auto *heat = dynamic_cast<FixDM2Heat *>(h);
      if (heat && heat->conduction && heat->lambda > 0.0) nconduct++;
      for (int i = 0; i < atom->nlocal; i++)
        if ((atom->mask[i] & h->groupbit) && (atom->mask[i] & groupbits)) overlap = 1;
      groupbits |= h->groupbit;
    }
    int overlap_all = 0;
    MPI_Allreduce(&overlap, &overlap_all, 1, MPI_INT, MPI_MAX, world);
    if (overlap_all)
      error->all(FLERR, "Fix dm2/heat: {} fixes dm2/heat are defined (IDs {} and {}) and an "
                        "element is in the groups of two: each element may be heated by one fix "
                        "dm2/heat (give them disjoint groups), a second would heat it twice",
                 heats.size(), heats[0]->id, heats[1]->id);
    if (nconduct > 1)
      error->all(FLERR, "Fix dm2/heat: {} of the {} fixes dm2/heat conduct (lambda > 0, "
                        "conduction yes): one at most may (pair dm2 conducts for one fix)",
                 nconduct, heats.size());
  }
  if (!(update->dt > 0.0) || !std::isfinite(update->dt))
    error->all(FLERR, "Fix dm2/heat: the time step must be a finite number > 0, got {}",
               update->dt);
  if (!atom->temperature_flag)
    error->all(FLERR, "Fix dm2/heat needs a per-atom temperature: use "
                      "fix property/atom temperature ghost yes (and set its initial value)");
  if (!atom->rmass_flag || !atom->radius_flag)
    error->all(FLERR, "Fix dm2/heat requires atom attributes rmass and radius (atom_style sphere)");
  pair = dynamic_cast<PairDM2 *>(force->pair_match("dm2", 1, 0));
  if (!pair) error->all(FLERR, "Fix dm2/heat requires pair style dm2");
  {
    // the heat capacity cv M of the lightest element of the group: a normal number > 0
    double mlo = 1.0e300, mall;
    for (int i = 0; i < atom->nlocal; i++)
      if (atom->mask[i] & groupbit) mlo = MIN(mlo, atom->rmass[i]);
    MPI_Allreduce(&mlo, &mall, 1, MPI_DOUBLE, MPI_MIN, world);
    if (mall < 1.0e300 && !(std::isnormal(cv * mall) && cv * mall > 0.0))
      error->all(FLERR, "Fix dm2/heat: the heat capacity cv M = {} x {} of the lightest element "
                        "is not a normal number > 0: cv must be > 0 and of the order of the "
                        "material's (copper 385 J/(kg K))", cv, mall);
  }
  pair->request_peratom(PairDM2::PERATOM_DISS);
  pair->request_conduction(conduction ? lambda : 0.0, groupbit);

  // explicit conduction is stable while dt z g / (cv M) < 1 (Gershgorin bound
  // of the discrete Laplacian, forward Euler), g = lambda A / r at r = max(rmin, r0/2)
  if (conduction && lambda > 0.0) {
    double mloc = 1.0e300, dloc = 0.0;
    for (int i = 0; i < atom->nlocal; i++)
      if (atom->mask[i] & groupbit) {
        mloc = MIN(mloc, atom->rmass[i]);
        dloc = MAX(dloc, 2.0 * atom->radius[i]);
      }
    double mmin, dmax;
    MPI_Allreduce(&mloc, &mmin, 1, MPI_DOUBLE, MPI_MIN, world);
    MPI_Allreduce(&dloc, &dmax, 1, MPI_DOUBLE, MPI_MAX, world);
    // only pairs of types present in the group conduct
    const int nt = atom->ntypes;
    std::vector<int> here(nt + 1, 0), all(nt + 1, 0);
    for (int i = 0; i < atom->nlocal; i++)
      if (atom->mask[i] & groupbit) here[atom->type[i]] = 1;
    MPI_Allreduce(here.data(), all.data(), nt + 1, MPI_INT, MPI_MAX, world);
    double rmin = 1.0e300;
    for (int i = 1; i <= nt; i++)
      for (int j = i; j <= nt; j++)
        if (force->pair->setflag[i][j] && all[i] && all[j])
          for (int gb = 0; gb < 2; gb++) {
            // an unlinked contact cannot come much closer than r0 / 2 (its repulsion is
            // then 12 times its cohesion): a pair that never links (tiny rmin) counts there
            const auto &c = pair->coeffs(i, j, gb);
            rmin = MIN(rmin, MAX(c.rmin, 0.5 * c.r0));
          }
    if (dmax > 0.0 && mmin < 1.0e300 && rmin < 1.0e300) {
      const int dim3 = domain->dimension == 3;
      const double z = DM2::lattice_neighbours(domain->dimension);
      const double gmax = DM2::conductance(lambda, DM2::section_area(dmax, dim3), rmin);
      const double dtmax = cv * mmin / (z * gmax);
      if (comm->me == 0)
        utils::logmesg(lmp, "Fix dm2/heat: conduction stable for dt < {:.4g} (dt = {:.4g})\n",
                       dtmax, update->dt);
      if (update->dt >= dtmax)
        error->all(FLERR,
                   "Fix dm2/heat: explicit conduction is unstable at time step {:.4g}: it must "
                   "be below cv M / (z lambda A / rmin) = {:.4g}; reduce the time step or lambda",
                   update->dt, dtmax);
    }
  }
}

/* ---------------------------------------------------------------------- */

void FixDM2Heat::setup_pre_force(int vflag)
{
  pre_force(vflag);
}

// the dissipation tallied by the force computation of the setup is heat of
// the first half kick; conduction starts with the first step
void FixDM2Heat::setup(int)
{
  // a temperature never set is 0 K everywhere: warn (the run may mean it, it rarely does)
  {
    int nonzero = 0, any = 0, all[2];
    for (int i = 0; i < atom->nlocal; i++)
      if (atom->mask[i] & groupbit) {
        any = 1;
        if (atom->temperature[i] != 0.0) nonzero = 1;
      }
    const int mine[2] = {nonzero, any};
    MPI_Allreduce(mine, all, 2, MPI_INT, MPI_MAX, world);
    if (all[1] && !all[0] && comm->me == 0)
      error->warning(FLERR, "Fix dm2/heat {}: every temperature of group {} is 0: the run starts "
                            "at 0 K (tref {}); set the initial temperature, e.g. set group {} "
                            "temperature {}", id, group->names[igroup], tref,
                     group->names[igroup], tref);
  }
  update_temperature(0);
}

// the ghosts' temperatures are current from the end of the previous step
// (update_temperature); only a step that reneighboured made new ghosts, whose
// values borders() carries only with "ghost yes": send them then
void FixDM2Heat::pre_force(int)
{
  if (neighbor->ago == 0) comm->forward_comm(this);
}

void FixDM2Heat::post_force(int)
{
  update_temperature(conduction);
}

/* ---------------------------------------------------------------------- */

void FixDM2Heat::update_temperature(int conduct)
{
  double *temperature = atom->temperature;
  double *rmass = atom->rmass;
  int *mask = atom->mask;
  const int nlocal = atom->nlocal;

  // the conducted heat of the step was tallied by the pair loop (request_conduction);
  // in the setup (conduct = 0) only the dissipation of the first half kick counts
  const double *heat = (conduct && lambda > 0.0) ? pair->tally->heat : nullptr;
  const double *ediss = pair->tally->dissipated;
  for (int i = 0; i < nlocal; i++)
    if (mask[i] & groupbit)
      temperature[i] += (ediss[i] + (heat ? heat[i] : 0.0)) / (cv * rmass[i]);

  comm->forward_comm(this);
}

/* ---------------------------------------------------------------------- */

double FixDM2Heat::thermal_energy()
{
  double one = 0.0;
  for (int i = 0; i < atom->nlocal; i++)
    if (atom->mask[i] & groupbit) one += cv * atom->rmass[i] * (atom->temperature[i] - tref);
  double all;
  MPI_Allreduce(&one, &all, 1, MPI_DOUBLE, MPI_SUM, world);
  return all;
}

double FixDM2Heat::compute_scalar()
{
  return thermal_energy();
}

/* ---------------------------------------------------------------------- */

int FixDM2Heat::pack_forward_comm(int n, int *list, double *buf, int, int *)
{
  for (int i = 0; i < n; i++) buf[i] = atom->temperature[list[i]];
  return n;
}

void FixDM2Heat::unpack_forward_comm(int n, int first, double *buf)
{
  for (int i = 0; i < n; i++) atom->temperature[first + i] = buf[i];
}

double FixDM2Heat::memory_usage()
{
  return 0.0;    // the conducted heat is the pair style's per-atom array
}
