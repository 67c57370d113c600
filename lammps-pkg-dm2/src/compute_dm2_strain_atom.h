/* -*- c++ -*- ----------------------------------------------------------
   DM2 package for LAMMPS: compute dm2/strain/atom
   Per-element strain rate of Eqs. (3)-(4) of Yano & Horie (1999) and the
   rotation rate from the antisymmetric part. Documentation:
   doc/compute_dm2_strain_atom.rst
------------------------------------------------------------------------- */

#ifdef COMPUTE_CLASS
// clang-format off
ComputeStyle(dm2/strain/atom,ComputeDM2StrainAtom);
// clang-format on
#else

#ifndef LMP_COMPUTE_DM2_STRAIN_ATOM_H
#define LMP_COMPUTE_DM2_STRAIN_ATOM_H

#include "compute.h"

namespace LAMMPS_NS {

class ComputeDM2StrainAtom : public Compute {
 public:
  ComputeDM2StrainAtom(class LAMMPS *, int, char **);
  ~ComputeDM2StrainAtom() override;
  void init() override;
  void compute_peratom() override;
  int pack_forward_comm(int, int *, double *, int, int *) override;
  void unpack_forward_comm(int, int, double *) override;
  int pack_reverse_comm(int, int, double *) override;
  void unpack_reverse_comm(int, int *, double *) override;
  double memory_usage() override;

 private:
  int nmax, dim3, fabric;
  int fabric_inverse(const double *, double, double[3][3]) const;
  double **sum;       // per element: velocity-gradient sum (9), count, fabric sum (6)
  double **values;
  class PairDM2 *pair;
};

}    // namespace LAMMPS_NS

#endif
#endif
