// Shared by the C++ tests: the state of two equal elements on the x axis, for the law.
#ifndef DM2_TEST_PAIR_H
#define DM2_TEST_PAIR_H

#include "dm2_law.h"

#include <cmath>

// elements at x[0], x[1] with velocities v[0], v[1] along x, radii r0/2
inline DM2::PairState axial_pair(const DM2::Coeffs &c, const double x[2], const double v[2],
                                 double dt, int setup)
{
  DM2::PairState s;
  s.del[0] = x[1] - x[0];
  s.r = std::fabs(s.del[0]);
  s.radi = s.radj = 0.5 * c.r0;
  s.vi[0] = v[0];
  s.vj[0] = v[1];
  s.dt = dt;
  s.setup = setup;
  return s;
}

#endif
