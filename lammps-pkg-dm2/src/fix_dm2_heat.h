/* -*- c++ -*- ----------------------------------------------------------
   DM2 package for LAMMPS: fix dm2/heat
   Element temperature from dissipated energy (Eq. 12) and conduction
   between linked or contacting elements (Eq. 13). Documentation:
   doc/fix_dm2_heat.rst
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(dm2/heat,FixDM2Heat);
// clang-format on
#else

#ifndef LMP_FIX_DM2_HEAT_H
#define LMP_FIX_DM2_HEAT_H

#include "fix.h"

namespace LAMMPS_NS {

class FixDM2Heat : public Fix {
 public:
  FixDM2Heat(class LAMMPS *, int, char **);
  ~FixDM2Heat() override;
  int setmask() override;
  void init() override;
  void setup_pre_force(int) override;
  void setup(int) override;
  void pre_force(int) override;
  void post_force(int) override;
  double compute_scalar() override;
  int pack_forward_comm(int, int *, double *, int, int *) override;
  void unpack_forward_comm(int, int, double *) override;
  double memory_usage() override;

  double thermal_energy();    // sum of cv M (T - tref) over the group, all ranks

 private:
  double cv, lambda, tref;
  int conduction;
  class PairDM2 *pair;

  void update_temperature(int conduct);
};

}    // namespace LAMMPS_NS

#endif
#endif
