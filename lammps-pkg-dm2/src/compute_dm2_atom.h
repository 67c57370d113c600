/* -*- c++ -*- ----------------------------------------------------------
   DM2 package for LAMMPS: compute dm2/atom
   Per-element link count and dissipated energy of the last step of pair dm2.
   Documentation: doc/compute_dm2_atom.rst
------------------------------------------------------------------------- */

#ifdef COMPUTE_CLASS
// clang-format off
ComputeStyle(dm2/atom,ComputeDM2Atom);
// clang-format on
#else

#ifndef LMP_COMPUTE_DM2_ATOM_H
#define LMP_COMPUTE_DM2_ATOM_H

#include "compute.h"

namespace LAMMPS_NS {

class ComputeDM2Atom : public Compute {
 public:
  ComputeDM2Atom(class LAMMPS *, int, char **);
  ~ComputeDM2Atom() override;
  void init() override;
  void compute_peratom() override;
  double memory_usage() override;

 private:
  int nmax;
  double **values;
  class PairDM2 *pair;
};

}    // namespace LAMMPS_NS

#endif
#endif
