/* -*- c++ -*- ----------------------------------------------------------
   DM2 package for LAMMPS: pair_style dm2
   The discrete-element model DM2 of Yano & Horie, Phys. Rev. B 59, 13672 (1999).
   Documentation: doc/pair_dm2.rst
------------------------------------------------------------------------- */

#ifdef PAIR_CLASS
// clang-format off
PairStyle(dm2,PairDM2);
// clang-format on
#else

#ifndef LMP_PAIR_DM2_H
#define LMP_PAIR_DM2_H

#include "dm2_law.h"
#include "pair.h"

#include <vector>

namespace LAMMPS_NS {

class PairDM2 : public Pair {
 public:
  PairDM2(class LAMMPS *);
  ~PairDM2() override;

  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double init_one(int, int) override;
  void write_restart(FILE *) override;
  void read_restart(FILE *) override;
  void write_restart_settings(FILE *) override;
  void read_restart_settings(FILE *) override;
  double single(int, int, int, int, double, double, double, double &) override;
  void *extract(const char *, int &) override;
  void transfer_history(double *, double *, int, int) override;
  int pack_reverse_comm(int, int, double *) override;
  void unpack_reverse_comm(int, int *, double *) override;
  double memory_usage() override;

  // per-atom results of the last force computation (owned atoms)
  double *ediss_atom;    // energy dissipated in the step, half of each pair's
  double *nlink_atom;    // number of links of the element

  // broken-bond events recorded since the last call of take_events()
  struct BreakEvent {
    double time;
    tagint id1, id2;
    double x[3];    // midpoint of the pair
    int gb;         // 1 if the two elements belong to different grains
    int kind;       // DM2::EV_BREAK_TENSION or DM2::EV_BREAK_SHEAR
  };
  void record_events(int flag) { record_events_flag = flag; }
  std::vector<BreakEvent> &events() { return event_list; }

  const DM2::Coeffs &coeffs(int itype, int jtype, int gb) const
  {
    return coeff_table[index(itype, jtype, gb)];
  }
  double dissipated_total() const { return ediss_cum; }

 protected:
  double cut_global;
  double rlink;
  double **contactsq;    // r0^2 of each type pair: unlinked pairs interact only inside
  int linkinit_pending;    // link/init requested and not yet applied
  int linkinit_done;       // the initial links were made (kept in restarts)
  int gb_used;             // a gb/ keyword was given for some type pair

  std::vector<DM2::Coeffs> coeff_table;    // [(ntypes+1)^2][2]: interior, grain boundary
  int ntp1;    // ntypes + 1, stride of coeff_table
  int index(int i, int j, int gb) const { return 2 * (i * ntp1 + j) + gb; }

  class FixDummy *fix_dummy;
  class FixNeighHistory *fix_history;

  int nmax;
  double ediss_cum;               // cumulative dissipated energy of this rank's pairs
  double nbreak_cum, nlink_cum;   // cumulative broken bonds and new links
  int record_events_flag;
  std::vector<BreakEvent> event_list;

  void allocate();
  void grow_peratom();
  void check_timestep();
};

}    // namespace LAMMPS_NS

#endif
#endif
