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
   it is read (pair dm2 stores only what a run can use: DM2::layout_slots,
   4 or 7 values per pair in 2D, 5 or 9 in 3D).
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

  // between runs: from the present layout to one of nnew values (DM2::layout_slots),
  // every value kept in its slot, the new slots starting at zero
  void widen(int nnew);

 private:
  int packed;    // 1 while the per-atom arrays are current: before the first neighbour
                 //   list, after read_restart, after post_run()
};

}    // namespace LAMMPS_NS

#endif
#endif
