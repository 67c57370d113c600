/* -*- c++ -*- ----------------------------------------------------------
   DM2 package for LAMMPS: compute dm2/break/local
   The links broken since the previous invocation, one row per event.
   Documentation: doc/compute_dm2_break_local.rst
------------------------------------------------------------------------- */

#ifdef COMPUTE_CLASS
// clang-format off
ComputeStyle(dm2/break/local,ComputeDM2BreakLocal);
// clang-format on
#else

#ifndef LMP_COMPUTE_DM2_BREAK_LOCAL_H
#define LMP_COMPUTE_DM2_BREAK_LOCAL_H

#include "compute.h"

namespace LAMMPS_NS {

class ComputeDM2BreakLocal : public Compute {
 public:
  ComputeDM2BreakLocal(class LAMMPS *, int, char **);
  ~ComputeDM2BreakLocal() override;
  void init() override;
  void compute_local() override;
  double memory_usage() override;

 private:
  int nmax;
  double **rows;
  class PairDM2 *pair;
};

}    // namespace LAMMPS_NS

#endif
#endif
