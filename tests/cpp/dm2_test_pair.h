// Shared by the C++ tests: 3-vector helpers, and the state of two equal elements on the x
// axis, for the law.
#ifndef DM2_TEST_PAIR_H
#define DM2_TEST_PAIR_H

#include "dm2_law.h"

#include <array>
#include <cmath>

// 3-vectors for the tests' own (independent) geometry
using V3 = std::array<double, 3>;
inline V3 v3(const double *a) { return {a[0], a[1], a[2]}; }
inline V3 operator+(const V3 &a, const V3 &b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
inline V3 operator-(const V3 &a, const V3 &b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline V3 operator*(double s, const V3 &a) { return {s * a[0], s * a[1], s * a[2]}; }
inline double dot(const V3 &a, const V3 &b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline double norm(const V3 &a) { return std::sqrt(dot(a, a)); }
inline V3 cross(const V3 &a, const V3 &b)
{
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline V3 unit(const V3 &a) { return (1.0 / norm(a)) * a; }
inline void put(double *dst, const V3 &a)
{
  for (int k = 0; k < 3; ++k) dst[k] = a[k];
}

// a unit vector normal to nh
inline V3 tangent_of(const V3 &nh) { return unit(cross(nh, {1.0, 0.0, 0.0})); }

// a pair at distance r along the unit direction nh, radii 0.4 r and 0.6 r, at rest
inline DM2::PairState make_state(const V3 &nh, double r, double dt = 1.0e-3)
{
  DM2::PairState s;
  put(s.del, r * nh);
  s.r = r;
  s.radi = 0.4 * r;
  s.radj = 0.6 * r;
  s.dt = dt;
  s.setup = 0;
  return s;
}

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

// The hand-valued pair of test_dm2_contact_damping and test_dm2_damping_close: alpha = 2,
// m = 1, n = 2, r0 = 1.5, rmin = 0.9 r0, rmax = 1.05 r0 (no damping: the tests add theirs and
// call Coeffs::setup). fpre = alpha m n / (r0 (n - m)) = 8/3, so Eq. 5 gives
//   r = 0.95 r0: r0 / r = 20/19, fc = (8/3) (20/19)^2 (1/19) = 3200/20577 (repulsive);
//   r = 1.02 r0: r0 / r = 50/51, fc = (8/3) (50/51)^2 (-1/51) = -20000/397953 (tensile),
// along the unit bond direction NH = (2, -3, 6)/7.
constexpr double HAND_FC95 = 3200.0 / 20577.0;
constexpr double HAND_FC102 = -20000.0 / 397953.0;
const V3 HAND_NH = {2.0 / 7.0, -3.0 / 7.0, 6.0 / 7.0};
inline DM2::Coeffs hand_coeffs()
{
  DM2::Coeffs c;
  c.alpha = 2.0;
  c.m = 1.0;
  c.n = 2.0;
  c.r0 = 1.5;
  c.rmin = 0.9 * c.r0;
  c.rmax = 1.05 * c.r0;
  return c;
}

#endif
