/* -*- c++ -*- ----------------------------------------------------------
   DM2 package for LAMMPS: the interaction law of one pair of elements.

   This file knows nothing of LAMMPS, neighbour lists or MPI. It holds the
   DM2 law of Yano & Horie, Phys. Rev. B 59, 13672 (1999), Sec. II:
   bond states (Table I), central potential force (Eq. 5), temperature
   dependent tension yield (Fig. 3b), elastic-perfectly-plastic shear
   resistance (Fig. 3c), Coulomb friction, central and tangential damping
   at the contact point (Eq. 6), and the energy each of them dissipates.
   The coefficients are declared in dm2_coeffs.h, the history layouts in
   dm2_history.h, the formulas the law is made of in dm2_kernels.h; this
   file adds the states and their transitions (Table I).
------------------------------------------------------------------------- */

#ifndef DM2_LAW_H
#define DM2_LAW_H

#include "dm2_coeffs.h"
#include "dm2_history.h"
#include "dm2_kernels.h"

namespace DM2 {

// what happened to the pair's link in this step
enum Event { EV_NONE = 0, EV_LINK = 1, EV_BREAK_TENSION = 2, EV_BREAK_SHEAR = 3 };

// r at which the tensile force of the bond equals f (r0 <= r <= xpeak r0)
double tensile_root(const Coeffs &c, double f);

enum SetupMode { SETUP_STEP = 0, SETUP_START = 1, SETUP_CONTINUE = 2 };

struct PairState {
  // geometry: del = x_j - x_i, r = |del|, radii of i and j
  double del[3] = {0.0, 0.0, 0.0};
  double r = 0.0;
  double radi = 0.0, radj = 0.0;
  // velocities and angular velocities
  double vi[3] = {0.0, 0.0, 0.0}, vj[3] = {0.0, 0.0, 0.0};
  double wi[3] = {0.0, 0.0, 0.0}, wj[3] = {0.0, 0.0, 0.0};
  double temp = 0.0;     // pair temperature for the yield force
  double dt = 0.0;       // time step (for history increments and dissipation)
  int setup = 0;         // SETUP_STEP (0) in a step; SETUP_START (1) at the start of a run:
                         //   forces from the stored state, no increment of the tangential
                         //   displacement; SETUP_CONTINUE (2) at the start of a run that
                         //   continues the step the history was stored at (a checkpoint):
                         //   the force that step applied, nothing changed or dissipated
  int need_energy = 1;   // 0: epot may be left out (no energy tally this step)
};

struct PairResult {
  double f[3];           // total force on i (j gets -f)
  double ti[3], tj[3];   // torques on i and j
  double fcentral;       // central potential force, positive = repulsive
  double epot;           // potential energy of the pair after the step
  double ediss;          // energy dissipated by the pair in this step
  int linked;            // link state after the step
  int event;             // Event
  int active;            // 1 if the pair keeps history (linked or in contact)
  int has_torque;        // 0 if the torques are zero (no tangential force)
};

// Advance the pair by one step: update its history hist[NHIST] and return
// forces, torques, energies. hist of a pair never seen before is all zero.
// Returns after zeroing everything for pairs that do not interact.
void compute_pair(const Coeffs &c, const PairState &s, double *hist, PairResult &out);
// the same law without the fast path of the common case (for tests and benchmarks)
void compute_pair_general(const Coeffs &c, const PairState &s, double *hist, PairResult &out);

}    // namespace DM2

#endif
