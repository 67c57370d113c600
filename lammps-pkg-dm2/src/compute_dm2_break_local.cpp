/* ----------------------------------------------------------------------
   DM2 package for LAMMPS: compute dm2/break/local
   columns: 1 time, 2 id1, 3 id2, 4-6 x y z of the pair midpoint,
   7 grain boundary (1) or interior (0), 8 cause (1 tension, 2 shear)
   Each event is reported once, by the first invocation after it happened.
------------------------------------------------------------------------- */

#include "compute_dm2_break_local.h"

#include "error.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "pair_dm2.h"
#include "update.h"

using namespace LAMMPS_NS;

static constexpr int NCOLS = 8;

/* ---------------------------------------------------------------------- */

ComputeDM2BreakLocal::ComputeDM2BreakLocal(LAMMPS *lmp, int narg, char **arg) :
    Compute(lmp, narg, arg), nmax(0), rows(nullptr), pair(nullptr)
{
  if (narg != 3)
    error->all(FLERR, "Compute dm2/break/local takes no arguments: "
                      "compute ID all dm2/break/local");
  local_flag = 1;
  size_local_rows = 0;
  size_local_cols = NCOLS;
}

ComputeDM2BreakLocal::~ComputeDM2BreakLocal()
{
  // force is null once LAMMPS deletes Force (before Modify): the pair is gone then
  if (pair && force && force->pair == pair) pair->record_events(0);
  memory->destroy(rows);
}

/* ---------------------------------------------------------------------- */

void ComputeDM2BreakLocal::init()
{
  pair = dynamic_cast<PairDM2 *>(force->pair_match("dm2", 1, 0));
  if (!pair) error->all(FLERR, "Compute dm2/break/local requires pair style dm2");
  pair->record_events(1);
  // the events are handed out once, to the first compute that reads them: a second compute
  // would see none of them
  const auto all = modify->get_compute_by_style("^dm2/break/local$");
  if (all.size() > 1)
    error->all(FLERR, "Compute dm2/break/local: {} computes dm2/break/local are defined (IDs {} "
                      "and {}): each broken link is reported once, to one of them; define one",
               all.size(), all[0]->id, all[1]->id);
}

/* ---------------------------------------------------------------------- */

void ComputeDM2BreakLocal::compute_local()
{
  invoked_local = update->ntimestep;
  auto &ev = pair->events();
  const int n = (int) ev.size();
  if (n > nmax) {
    memory->destroy(rows);
    nmax = n;
    memory->create(rows, nmax, NCOLS, "dm2/break/local:rows");
  }
  for (int k = 0; k < n; ++k) {
    rows[k][0] = ev[k].time;
    rows[k][1] = (double) ev[k].id1;
    rows[k][2] = (double) ev[k].id2;
    rows[k][3] = ev[k].x[0];
    rows[k][4] = ev[k].x[1];
    rows[k][5] = ev[k].x[2];
    rows[k][6] = ev[k].gb;
    rows[k][7] = ev[k].kind == DM2::EV_BREAK_SHEAR ? 2.0 : 1.0;
  }
  ev.clear();
  size_local_rows = n;
  array_local = rows;
}

/* ---------------------------------------------------------------------- */

double ComputeDM2BreakLocal::memory_usage()
{
  return (double) nmax * NCOLS * sizeof(double);
}
