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

#include "dm2_pair_tally.h"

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

  // what the pairs tally per element besides forces, for fix dm2/heat and the computes
  DM2PairTally *tally;
  enum { PERATOM_DISS = DM2PairTally::DISSIPATION, PERATOM_LINKS = DM2PairTally::LINKS };
  void request_peratom(int flag);
  void request_stress(int flag);
  void request_conduction(double lambda, int groupbit);
  void record_events(int flag);
  std::vector<DM2BreakEvent> &events();

  const DM2::Coeffs &coeffs(int itype, int jtype, int gb) const
  {
    return coeff_table[index(itype, jtype, gb)];
  }
  double dissipated_total() const { return ediss_cum; }
  class FixDM2History *history_fix() const { return fix_history; }
  int history_size() const { return nhist; }

 protected:
  double cut_global;
  double rlink;
  int fastpath;    // 1: the inline cases of the loop where they apply; 0: the general law
  int damp_full;   // contact/damping full: 1, the central damping of an unlinked contact is
                   //   not limited (it may pull); limited (default): 0 (Coeffs::limit_damping)
  void apply_damping_mode();    // sets Coeffs::limit_damping of every coefficient set
  double **contactsq;    // r0^2 of each type pair: unlinked pairs interact only inside
  int linkinit_pending;    // link/init requested and not yet applied
  int enforce2d_all;       // a fix enforce2d acts on every element
  int linkinit_done;       // the initial links were made (kept in restarts)
  int gb_used;             // a gb/ keyword was given for some type pair

  std::vector<DM2::Coeffs> coeff_table;    // [(ntypes+1)^2][2]: interior, grain boundary
  int ntp1;    // ntypes + 1, stride of coeff_table
  int index(int i, int j, int gb) const { return 2 * (i * ntp1 + j) + gb; }

  class FixDummy *fix_dummy;
  class FixDM2History *fix_history;
  int nhist;    // history values per pair: the size of a layout (DM2::layout_slots)

  double ediss_cum;               // cumulative dissipated energy of this rank's pairs
  double nbreak_cum, nlink_cum;   // cumulative broken bonds and new links
  // checkpoints (restart files written during a run, e.g. by the restart command): they
  // carry the global cumulative values, and a run that starts at the step a checkpoint
  // was written at continues that step (SETUP_CONTINUE) instead of starting afresh
  double checkpoint_cum[3];       // ediss_cum, nbreak_cum, nlink_cum summed over the ranks
  bigint checkpoint_cum_step;     // the step checkpoint_cum was summed at (-1: never)
  bigint continue_step;           // step of the checkpoint read (-1: none to continue)
  int continue_cum_pending;       // the checkpoint's cumulative values are still to restore
  int setup_mode() const;         // DM2::SetupMode of the current force computation
  int restart_ncoeff;             // coefficients per set in the restart file being read

  void allocate();

  // the pair loop (pair_dm2.cpp)
  struct LoopSums {    // what the loop adds up over its pairs
    double dissipated = 0.0;    // energy dissipated (half for pairs with a ghost, newton off)
    double links = 0.0;         // links now (counted on energy steps)
    double force = 0.0;         // sum of the x forces on the owned elements (check_step)
  };
  struct PairRef {    // a pair of the neighbour list
    int i, j, gb;
    double rsq;
    double del[3];    // x_j - x_i
  };
  template <int HistSize> void dispatch(LoopSums &sums);
  template <int EVFLAG, int NEWTON_PAIR, int HistSize, int TALLY> void eval(LoopSums &sums);
  void eval_general(LoopSums &sums);
  void pair_state(int i, int j, double rsq, const double *del, DM2::PairState &s) const;
  int pair_general(const PairRef &p, const DM2::Coeffs &c, double *hist, int &touch,
                   double *fi, LoopSums &sums);
  template <int EVFLAG, int NEWTON_PAIR, int TALLY, bool Planar>
  void tally_pair(DM2PairTally::ElementSums &si, LoopSums &sums, int i, int j,
                  bool j_owned, bool linked, double ediss, double rinv, double epot,
                  const DM2::Vec<Planar> &del, const DM2::Vec<Planar> &f);
  void check_planar() const;

  // the checks (pair_dm2_checks.cpp)
  void check_timestep();
  void check_inputs();    // init: time step, masses, integrator, skin, link/init, r0 vs radii
  // every step: positions, velocities and forces of the owned elements finite (an error
  // naming them if not), and the compression time-step warning (check_compression)
  void check_step(double force_sum);
  bool state_finite() const;
  [[noreturn]] void report_nonfinite();
  // compression beyond r_crit (r0/r > qwarn of its coefficient set): noted by the general
  // law's pairs (the inline cases take none closer than r_crit), warned once per run on a
  // reneighbouring or the last step
  std::vector<double> qwarn_table;    // per coefficient set: r0/r_crit (INFINITY: none)
  std::vector<double> xcrit_table;    // r_crit / r0 per coefficient set (0: none)
  double comp_worst;                  // largest (r0/r) / qwarn seen since the last check
  double comp_q;                      // r0/r of that pair
  int comp_set;                       // its coefficient set
  bigint comp_step;                   // and its step
  int comp_warned, comp_active;
  double dt_mmin;                     // smallest element mass (check_timestep)
  void note_compression(double q, int k);
  void check_compression();
};

}    // namespace LAMMPS_NS

#endif
#endif
