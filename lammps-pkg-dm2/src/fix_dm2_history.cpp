/* ----------------------------------------------------------------------
   DM2 package for LAMMPS: the per-pair history store of pair dm2
   (see fix_dm2_history.h for why it differs from FixNeighHistory)
------------------------------------------------------------------------- */

#include "fix_dm2_history.h"

#include "comm.h"

using namespace LAMMPS_NS;

void FixDM2History::post_neighbor()
{
  FixNeighHistory::post_neighbor();
  packed = 0;
}

void FixDM2History::post_run()
{
  FixNeighHistory::post_run();
  packed = 1;
}

void FixDM2History::write_restart(FILE *fp)
{
  // during a run (restart command) the neighbour list is current: pack now;
  // after a run the packed per-atom arrays are current and have migrated
  if (!packed) pre_exchange();
  if (comm->me == 0) {
    int size = 0;
    fwrite(&size, sizeof(int), 1, fp);
  }
}
