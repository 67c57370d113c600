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

#include <cmath>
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
  // per-element stress of Eq. (1), tallied on steps with a per-atom virial request
  // while a compute dm2/stress/atom exists: sigma_atom[i][3a+b], a = section normal,
  // b = force component; stress_step = the step it was tallied on (-1: never)
  double **sigma_atom;
  bigint stress_step;
  void request_stress(int flag) { stress_flag = flag; }
  // the per-element dissipation and link count are tallied only while a consumer
  // (fix dm2/heat, compute dm2/atom) asked for them
  // PERATOM_DISS: ediss_atom, PERATOM_LINKS: nlink_atom as well (requests accumulate)
  enum { PERATOM_DISS = 1, PERATOM_LINKS = 2 };
  void request_peratom(int flag) { peratom_flag |= flag; }
  // conduction of fix dm2/heat, tallied in the pair loop: heat_atom[i] = heat conducted
  // into element i in the step (owned atoms, after the reverse communication); lambda 0: off
  double *heat_atom;
  void request_conduction(double lambda, int groupbit)
  {
    cond_lambda = lambda;
    cond_groupbit = groupbit;
  }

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
  class FixDM2History *history_fix() const { return fix_history; }
  int history_size() const { return nhist; }

 protected:
  double cut_global;
  double rlink;
  int fastpath;    // 1: the inline loop for the common states; 0: the general law for all
  int damp_full;   // contact/damping full: 1, the central damping of an unlinked contact is
                   //   not limited (it may pull); limited (default): 0 (Coeffs::limit_damping)
  void apply_damping_mode();    // sets Coeffs::limit_damping of every coefficient set
  double **contactsq;    // r0^2 of each type pair: unlinked pairs interact only inside
  int linkinit_pending;    // link/init requested and not yet applied
  int enforce2d_all;       // a fix enforce2d acts on every element
  int linkinit_done;       // the initial links were made (kept in restarts)
  int gb_used;             // a gb/ keyword was given for some type pair

  // what the inline loop of eval() reads, per coefficient set
  struct alignas(64) FastCoeff {
    double rmin = 0.0, rhi = 0.0, r0 = 0.0, fpre = 0.0, cn = 0.0, alpha = 0.0;
    double ct = 0.0, kt = 0.0, gammay = -1.0, tmelt = 0.0, fys = 0.0, tmelt_inv = 0.0;
    int ok = 0;      // no tangential forces: the paper's model
    int dlimit = 0;  // the damping of an unlinked contact is limited to its repulsion
    int full = 0;    // links with shear spring and tangential damping
  };
  std::vector<FastCoeff> fast_table;    // built from coeff_table at the first compute
  // the tension yield force of a link at the mean temperature of its elements (tmelt > 0),
  // as DM2::yield_force()
  static double yield_cap(const FastCoeff &c, double ti, double tj)
  {
    const double frac = 1.0 - 0.5 * (ti + tj) * c.tmelt_inv;
    return frac > 0.0 ? c.fys * frac : 0.0;
  }
  void build_fast_table();
  std::vector<DM2::Coeffs> coeff_table;    // [(ntypes+1)^2][2]: interior, grain boundary
  int ntp1;    // ntypes + 1, stride of coeff_table
  int index(int i, int j, int gb) const { return 2 * (i * ntp1 + j) + gb; }

  class FixDummy *fix_dummy;
  class FixDM2History *fix_history;
  int nhist;    // history values per pair: the size of a layout (DM2::layout_slots)

  int nmax;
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
  int record_events_flag;
  int stress_flag;
  int peratom_flag;
  double cond_lambda;
  int cond_groupbit;
  void conduct(int i, int j, int jown, double rinv);
  int reverse_peratom;    // 1 while a reverse communication carries dissipation and links
  int reverse_stress;    // 1 while a reverse communication carries the stress
  std::vector<BreakEvent> event_list;

  void allocate();
  void grow_peratom();
  void check_timestep();
  void check_inputs();    // init: time step, masses, integrator, skin, link/init, r0 vs radii
  // every step: positions, velocities and forces of the owned elements finite (an error
  // naming them if not), and the compression time-step warning (check_compression)
  void check_step();
  bool state_finite() const;
  double fsum_step;    // sum of the pair forces of the step (check_step)
  [[noreturn]] void report_nonfinite();
  // compression beyond r_crit (r0/r > qwarn of its coefficient set): noted in the loops,
  // warned once per run on a reneighbouring or the last step
  std::vector<double> qwarn_table;    // per coefficient set: r0/r_crit (INFINITY: none)
  std::vector<double> xcrit_table;    // r_crit / r0 per coefficient set (0: none)
  double comp_worst;                  // largest (r0/r) / qwarn seen since the last check
  double comp_q;                      // r0/r of that pair
  int comp_set;                       // its coefficient set
  bigint comp_step;                   // and its step
  int comp_warned, comp_active;
  double dt_mmin;                     // smallest element mass (check_timestep)
  void note_compression(double q, int k)
  {
    const double w = q / qwarn_table[k];
    if (w > comp_worst) {
      comp_worst = w;
      comp_q = q;
      comp_set = k;
      comp_step = update_step();
    }
  }
  bigint update_step() const;
  void check_compression();
  void tally_stress(int, int, int, int, int, const double *, const double *);
  struct TallyState {    // per-step values of the inline loop's tallies
    int doatom, dolinks, cond, cond_all, dostress, dim3;
    const int *mask;
    const double *radius, *temperature;
    double cond_k;    // lambda dt
  };
  struct ISide {    // what the pairs of element i add to its per-atom tallies, summed per i
    double ediss, nlink, heat;
    double radi, ti;    // radius and temperature of i
  };
  template <int EVFLAG, int NEWTON_PAIR, int EXTRA, bool D2>
  void tally_inline(const TallyState &ts, ISide &is, int i, int j, int jown, bool linked,
                    double ed,
                    double rinv, double epot, double dx, double dy, double dz, double fx,
                    double fy, double fz, double &ediss_sum, double &nlinks_now);
  template <int HN, bool D2> double dispatch(int dostress);
  template <int EVFLAG, int NEWTON_PAIR, int HN, int EXTRA, bool D2> double eval(int dostress);
  void check_planar() const;
  double eval_general(int dostress);
  int pair_general(int i, int j, int gb, const DM2::Coeffs &c, double rsq, double dx, double dy,
                   double dz, double *hist, int &touch, double *fi, double &nlinks_now,
                   double &ediss_sum, int dostress);
};

}    // namespace LAMMPS_NS

#endif
#endif
