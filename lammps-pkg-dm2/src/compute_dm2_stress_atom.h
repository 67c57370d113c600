/* -*- c++ -*- ----------------------------------------------------------
   DM2 package for LAMMPS: compute dm2/stress/atom
   Per-element stress of Eq. (1) of Yano & Horie (1999). Documentation:
   doc/compute_dm2_stress_atom.rst
------------------------------------------------------------------------- */

#ifdef COMPUTE_CLASS
// clang-format off
ComputeStyle(dm2/stress/atom,ComputeDM2StressAtom);
// clang-format on
#else

#ifndef LMP_COMPUTE_DM2_STRESS_ATOM_H
#define LMP_COMPUTE_DM2_STRESS_ATOM_H

#include "compute.h"

namespace LAMMPS_NS {

class ComputeDM2StressAtom : public Compute {
 public:
  ComputeDM2StressAtom(class LAMMPS *, int, char **);
  ~ComputeDM2StressAtom() override;
  void init() override;
  void compute_peratom() override;
  double memory_usage() override;

 private:
  int nmax, dim3;
  double scale;    // A of the tally / A chosen
  double **values;
  class PairDM2 *pair;
};

}    // namespace LAMMPS_NS

#endif
#endif
