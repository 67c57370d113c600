/* ----------------------------------------------------------------------
   DM2 package for LAMMPS: compute dm2/energy
   vector: 1 translational kinetic, 2 rotational kinetic, 3 potential
   (pair dm2), 4 thermal Sum cv M (T - tref) of fix dm2/heat, or, without
   that fix, the energy pair dm2 has dissipated, 5 the sum of 1-4.
   scalar: the sum (element 5).
------------------------------------------------------------------------- */

#include "compute_dm2_energy.h"

#include "atom.h"
#include "domain.h"
#include "dm2_args.h"
#include "error.h"
#include "fix_dm2_heat.h"
#include "force.h"
#include "modify.h"
#include "pair_dm2.h"
#include "update.h"

#include <cstring>

using namespace LAMMPS_NS;

ComputeDM2Energy::ComputeDM2Energy(LAMMPS *lmp, int narg, char **arg) :
    Compute(lmp, narg, arg), pair(nullptr), heat(nullptr)
{
  if (strcmp(arg[1], "all") != 0)
    error->all(FLERR, "Compute dm2/energy must use group all, got group {}", arg[1]);
  // moment of inertia factor: discs (fix nve/sphere disc) in 2D, spheres in 3D
  inertia = domain->dimension == 2 ? 0.5 : 0.4;
  DM2Args::Once once;
  int iarg = 3;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "inertia") == 0) {
      once.check(FLERR, lmp, "Compute dm2/energy", arg[iarg]);
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "compute dm2/energy inertia", error);
      inertia = DM2Args::number(FLERR, lmp, "Compute dm2/energy", "inertia", arg[iarg + 1]);
      if (inertia != 0.4 && inertia != 0.5)
        error->all(FLERR, "Compute dm2/energy inertia must be 0.5 (disc) or 0.4 (sphere), got {}",
                   arg[iarg + 1]);
      iarg += 2;
    } else {
      error->all(FLERR, "Unknown compute dm2/energy keyword {}: allowed is inertia", arg[iarg]);
    }
  }
  scalar_flag = vector_flag = 1;
  size_vector = 5;
  vector = new double[size_vector];
  extscalar = extvector = 1;
  peflag = 1;    // ask LAMMPS for the energy tally on the steps we are used
  timeflag = 1;
}

ComputeDM2Energy::~ComputeDM2Energy()
{
  delete[] vector;
}

void ComputeDM2Energy::init()
{
  pair = dynamic_cast<PairDM2 *>(force->pair_match("dm2", 1, 0));
  if (!pair) error->all(FLERR, "Compute dm2/energy requires pair style dm2");
  auto fixes = modify->get_fix_by_style("^dm2/heat$");
  if (fixes.size() > 1) error->all(FLERR, "Compute dm2/energy: more than one fix dm2/heat");
  heat = fixes.empty() ? nullptr : dynamic_cast<FixDM2Heat *>(fixes.front());
}

void ComputeDM2Energy::compute_vector()
{
  invoked_vector = update->ntimestep;
  if (update->eflag_global != invoked_vector)
    error->all(FLERR, "Compute dm2/energy: energy was not tallied on step {}", invoked_vector);

  double one[3] = {0.0, 0.0, 0.0};
  double **v = atom->v, **omega = atom->omega;
  double *rmass = atom->rmass, *radius = atom->radius;
  for (int i = 0; i < atom->nlocal; i++) {
    one[0] += 0.5 * rmass[i] * (v[i][0] * v[i][0] + v[i][1] * v[i][1] + v[i][2] * v[i][2]);
    const double w2 = omega[i][0] * omega[i][0] + omega[i][1] * omega[i][1] +
        omega[i][2] * omega[i][2];
    one[1] += 0.5 * inertia * rmass[i] * radius[i] * radius[i] * w2;
  }
  one[2] = pair->eng_vdwl + pair->eng_coul;
  double all[3];
  MPI_Allreduce(one, all, 3, MPI_DOUBLE, MPI_SUM, world);
  double thermal;
  if (heat) {
    thermal = heat->thermal_energy();
  } else {
    const double mine = pair->dissipated_total();
    MPI_Allreduce(&mine, &thermal, 1, MPI_DOUBLE, MPI_SUM, world);
  }
  vector[0] = all[0] * force->mvv2e;
  vector[1] = all[1] * force->mvv2e;
  vector[2] = all[2];
  vector[3] = thermal;
  vector[4] = vector[0] + vector[1] + vector[2] + vector[3];
}

double ComputeDM2Energy::compute_scalar()
{
  invoked_scalar = update->ntimestep;
  compute_vector();
  return vector[4];
}
