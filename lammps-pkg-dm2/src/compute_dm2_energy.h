/* -*- c++ -*- ----------------------------------------------------------
   DM2 package for LAMMPS: compute dm2/energy
   The energy balance of a DM2 run: kinetic (translation, rotation),
   potential, thermal or dissipated, and their sum. Documentation:
   doc/compute_dm2_energy.rst
------------------------------------------------------------------------- */

#ifdef COMPUTE_CLASS
// clang-format off
ComputeStyle(dm2/energy,ComputeDM2Energy);
// clang-format on
#else

#ifndef LMP_COMPUTE_DM2_ENERGY_H
#define LMP_COMPUTE_DM2_ENERGY_H

#include "compute.h"

namespace LAMMPS_NS {

class ComputeDM2Energy : public Compute {
 public:
  ComputeDM2Energy(class LAMMPS *, int, char **);
  ~ComputeDM2Energy() override;
  void init() override;
  double compute_scalar() override;
  void compute_vector() override;

 private:
  double inertia;
  class PairDM2 *pair;
  class FixDM2Heat *heat;
};

}    // namespace LAMMPS_NS

#endif
#endif
