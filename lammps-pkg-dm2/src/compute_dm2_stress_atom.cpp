/* ----------------------------------------------------------------------
   DM2 package for LAMMPS: compute dm2/stress/atom
   Columns, 2D: sxx sxy syx syy press; 3D: sxx sxy sxz syx syy syz szx szy szz
   press. s_ab: section normal a, force component b; tension positive;
   press = -(sxx + syy)/2 in 2D, -(sxx + syy + szz)/3 in 3D.
   The stress is tallied by pair dm2 during the force computation of the
   steps on which this compute is invoked (LAMMPS' per-atom virial request).
------------------------------------------------------------------------- */

#include "compute_dm2_stress_atom.h"

#include "atom.h"
#include "domain.h"
#include "dm2_args.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "pair_dm2.h"
#include "math_const.h"
#include "update.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using MathConst::MY_PI;

ComputeDM2StressAtom::ComputeDM2StressAtom(LAMMPS *lmp, int narg, char **arg) :
    Compute(lmp, narg, arg), nmax(0), dim3(0), scale(1.0), values(nullptr), pair(nullptr)
{
  dim3 = domain->dimension == 3;
  // cross-section A of Eq. (1): the paper's d x 1 (2D) / pi d^2/4 (3D), or in 2D the
  // packing area (2 sqrt(3) / pi) d, for which the orientation average of Eq. (1) over a
  // dense hexagonal packing equals its virial stress
  scale = 1.0;
  DM2Args::Once once;
  int iarg = 3;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "area") == 0) {
      once.check(FLERR, lmp, "Compute dm2/stress/atom", arg[iarg]);
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "compute dm2/stress/atom area", error);
      if (strcmp(arg[iarg + 1], "paper") == 0) {
        scale = 1.0;
      } else if (strcmp(arg[iarg + 1], "packing") == 0) {
        if (dim3) error->all(FLERR, "Compute dm2/stress/atom area packing is defined in 2D only");
        scale = MY_PI / (2.0 * sqrt(3.0));
      } else {
        error->all(FLERR, "Compute dm2/stress/atom area must be paper or packing, got {}",
                   arg[iarg + 1]);
      }
      iarg += 2;
    } else {
      error->all(FLERR, "Unknown compute dm2/stress/atom keyword {}: allowed is area", arg[iarg]);
    }
  }
  peratom_flag = 1;
  size_peratom_cols = dim3 ? 10 : 5;
  pressatomflag = 1;    // ask for the per-atom virial pass on the steps we are used
  timeflag = 1;
}

ComputeDM2StressAtom::~ComputeDM2StressAtom()
{
  // force is null once LAMMPS deletes Force (before Modify): the pair is gone then
  if (pair && force && force->pair == pair) pair->request_stress(0);
  memory->destroy(values);
}

void ComputeDM2StressAtom::init()
{
  pair = dynamic_cast<PairDM2 *>(force->pair_match("dm2", 1, 0));
  if (!pair) error->all(FLERR, "Compute dm2/stress/atom requires pair style dm2");
  pair->request_stress(1);
}

void ComputeDM2StressAtom::compute_peratom()
{
  invoked_peratom = update->ntimestep;
  if (pair->tally->stress_step != update->ntimestep)
    error->all(FLERR, "Compute dm2/stress/atom: the stress was not tallied on step {}: use it "
                      "only on steps of a dump, thermo or fix output that invokes it",
               update->ntimestep);
  if (atom->nmax > nmax) {
    memory->destroy(values);
    nmax = atom->nmax;
    memory->create(values, nmax, size_peratom_cols, "dm2/stress/atom:values");
    array_atom = values;
  }
  const int *mask = atom->mask;
  double **sig = pair->tally->stress;
  for (int i = 0; i < atom->nlocal; i++) {
    double *v = values[i];
    if (!(mask[i] & groupbit)) {
      for (int k = 0; k < size_peratom_cols; ++k) v[k] = 0.0;
      continue;
    }
    if (dim3) {
      for (int k = 0; k < 9; ++k) v[k] = scale * sig[i][k];
      v[9] = -(v[0] + v[4] + v[8]) / 3.0;
    } else {
      v[0] = scale * sig[i][0];    // xx
      v[1] = scale * sig[i][1];    // xy
      v[2] = scale * sig[i][3];    // yx
      v[3] = scale * sig[i][4];    // yy
      v[4] = -(v[0] + v[3]) / 2.0;
    }
  }
}

double ComputeDM2StressAtom::memory_usage()
{
  return (double) nmax * size_peratom_cols * sizeof(double);
}
