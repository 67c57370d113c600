/* ----------------------------------------------------------------------
   DM2 package for LAMMPS: compute dm2/atom
   columns: 1 = number of links of the element, 2 = energy dissipated by its
   pairs in the last step (half of each pair's), both from pair dm2
------------------------------------------------------------------------- */

#include "compute_dm2_atom.h"

#include "atom.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "pair_dm2.h"
#include "update.h"

using namespace LAMMPS_NS;

/* ---------------------------------------------------------------------- */

ComputeDM2Atom::ComputeDM2Atom(LAMMPS *lmp, int narg, char **arg) :
    Compute(lmp, narg, arg), nmax(0), values(nullptr), pair(nullptr)
{
  if (narg != 3) error->all(FLERR, "Compute dm2/atom takes no arguments: compute ID group dm2/atom");
  peratom_flag = 1;
  size_peratom_cols = 2;
}

ComputeDM2Atom::~ComputeDM2Atom()
{
  memory->destroy(values);
}

/* ---------------------------------------------------------------------- */

void ComputeDM2Atom::init()
{
  pair = dynamic_cast<PairDM2 *>(force->pair_match("dm2", 1, 0));
  if (!pair) error->all(FLERR, "Compute dm2/atom requires pair style dm2");
  pair->request_peratom(PairDM2::PERATOM_DISS | PairDM2::PERATOM_LINKS);
}

/* ---------------------------------------------------------------------- */

void ComputeDM2Atom::compute_peratom()
{
  invoked_peratom = update->ntimestep;
  if (atom->nmax > nmax) {
    memory->destroy(values);
    nmax = atom->nmax;
    memory->create(values, nmax, size_peratom_cols, "dm2/atom:values");
    array_atom = values;
  }
  const int nlocal = atom->nlocal;
  const int *mask = atom->mask;
  const bool have = pair->tally->links != nullptr;
  for (int i = 0; i < nlocal; i++) {
    if (have && (mask[i] & groupbit)) {
      values[i][0] = pair->tally->links[i];
      values[i][1] = pair->tally->dissipated[i];
    } else {
      values[i][0] = values[i][1] = 0.0;
    }
  }
}

/* ---------------------------------------------------------------------- */

double ComputeDM2Atom::memory_usage()
{
  return (double) nmax * size_peratom_cols * sizeof(double);
}
