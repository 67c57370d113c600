/* -*- c++ -*- ----------------------------------------------------------
   DM2 package for LAMMPS: the per-pair history store of pair dm2.

   LAMMPS' FixNeighHistory, with one change: the write_restart command
   migrates atoms (pbc, exchange, borders) before it asks fixes for their
   restart data, and FixNeighHistory::write_restart() then re-packs the pair
   history from a neighbour list whose atom indices no longer match, which
   loses or misassigns pairs. At the end of a run post_run() has already
   packed the history into per-atom arrays, and those migrate with the atoms,
   so this fix does not re-pack until the next neighbour list is built.
   It also changes the number of values per pair with the data kept: widen()
   between runs, and a restart written with another number is converted as
   it is read (pair dm2 uses a compact layout for the model without
   tangential forces, DM2::NHIST_CENTRAL values, and the full one otherwise).
   Internal style, created by pair dm2 (not for input decks).
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(DM2_NEIGH_HISTORY,FixDM2History);
// clang-format on
#else

#ifndef LMP_FIX_DM2_HISTORY_H
#define LMP_FIX_DM2_HISTORY_H

#include "fix_neigh_history.h"

namespace LAMMPS_NS {

class FixDM2History : public FixNeighHistory {
 public:
  FixDM2History(class LAMMPS *lmp, int narg, char **arg) :
      FixNeighHistory(lmp, narg, arg), packed(1)
  {
  }
  void post_neighbor() override;
  void post_run() override;
  void write_restart(FILE *) override;
  void unpack_restart(int, int) override;

  // between runs: from the compact layout (nold values per pair) to the full one
  // (nnew values); old slot k goes to new slot map[k], the others start at zero
  void widen(int nnew, const int *map, int nold);

 private:
  int packed;    // 1 while the per-atom arrays are current: before the first neighbour
                 //   list, after read_restart, after post_run()
};

}    // namespace LAMMPS_NS

#endif
#endif
