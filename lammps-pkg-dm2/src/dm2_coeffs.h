/* -*- c++ -*- ----------------------------------------------------------
   DM2 package for LAMMPS: the coefficients of the pair law, declared once.

   DM2_COEFFICIENTS lists every coefficient of pair_coeff dm2 with its
   keyword, its default, and flags: how pair_coeff reads it, whether it has
   a grain-boundary variant, and which inline cases of the pair loop
   compute the law for any value of it. From this one list come the
   members of Coeffs, the parsing of pair_coeff and its error messages,
   the restart files, and the choice of the loop case of a coefficient set.
   Adding a coefficient is one line here, its use in dm2_kernels.h (or the
   general law) and its documentation.
------------------------------------------------------------------------- */

#ifndef DM2_COEFFS_H
#define DM2_COEFFS_H

namespace DM2 {

enum CoeffFlag {
  POSITIONAL = 1,    // read in list order after "pair_coeff I J" (else: a "keyword value" pair)
  GB = 2,            // has a grain-boundary variant, keyword gb/<keyword>
  // the inline cases of the pair loop that give the general law's result for any value of the
  // coefficient; a coefficient set with a coefficient off its default that a case does not
  // handle goes through the general law
  IN_CENTRAL = 4,    // the central case (no tangential force: linked pairs and contacts)
  IN_LINK = 8,       // the link case of the full model (elastic links with a shear spring)
  IN_BOTH = IN_CENTRAL | IN_LINK,
  NONNEG = 16        // must be >= 0 (Coeffs::setup; pair_coeff refuses negative keywords too)
};

// X(member, keyword, default, flags): the order is that of the positional arguments and of
// the restart files (new coefficients go at the end)
#define DM2_COEFFICIENTS(X)                                                                       \
  /* central potential, Eq. (5): energy (per unit depth in 2D), powers, distances */              \
  X(alpha, "alpha", 0.0, POSITIONAL | GB | IN_BOTH)                                               \
  X(m, "m", 1.0, POSITIONAL)                                                                      \
  X(n, "n", 2.0, POSITIONAL)                                                                      \
  X(r0, "r0", 0.0, POSITIONAL | IN_BOTH)                                                          \
  X(rmin, "rmin", 0.0, POSITIONAL | IN_BOTH)                                                      \
  X(rmax, "rmax", 0.0, POSITIONAL | GB | IN_BOTH)                                                 \
  /* central damping at the contact point, Eq. (6) (mass/time) */                                 \
  X(cn, "cn", 0.0, POSITIONAL | IN_BOTH | NONNEG)                                                 \
  /* tangential damping (mass/time) and tangential stiffness (force/distance) */                  \
  X(ct, "ct", 0.0, IN_LINK | NONNEG)                                                              \
  X(kt, "kt", 0.0, GB | IN_LINK | NONNEG)                                                         \
  /* shear yield strain and plastic shear strain at break (< 0: none); no effect w/o kt */        \
  X(gammay, "gammay", -1.0, GB | IN_BOTH)                                                         \
  X(gammares, "gammares", -1.0, GB | IN_BOTH)                                                     \
  /* Coulomb friction of unlinked contacts (which the link case leaves to the general law) */     \
  X(mu, "mu", 0.0, IN_LINK | NONNEG)                                                              \
  /* start of the tension plateau (< 0: rmax) and the temperature where it vanishes */            \
  X(rs, "rs", -1.0, GB | IN_BOTH)                                                                 \
  X(tmelt, "tmelt", 0.0, IN_BOTH | NONNEG)                                                        \
  /* central damping coefficient added to cn while the pair closes (mass/time) */                 \
  X(cn_close, "cn/close", 0.0, NONNEG)

// K_<member>: the index of a coefficient in DM2_COEFFICIENTS
#define DM2_COEFF_INDEX(member, keyword, defval, flags) K_##member,
enum CoeffIndex { DM2_COEFFICIENTS(DM2_COEFF_INDEX) };
#undef DM2_COEFF_INDEX

struct CoeffSpec {
  const char *keyword;
  double defval;
  int flags;
};

#define DM2_COEFF_SPEC(member, keyword, defval, flags) {keyword, defval, flags},
constexpr CoeffSpec COEFF_SPECS[] = {DM2_COEFFICIENTS(DM2_COEFF_SPEC)};
#undef DM2_COEFF_SPEC
constexpr int NCOEFF = sizeof(COEFF_SPECS) / sizeof(COEFF_SPECS[0]);
// whether the code of inline case `in_case` (IN_CENTRAL or IN_LINK; 0: the general law) needs
// coefficient k: a case runs only for sets with every coefficient it does not handle at its
// default, so a kernel may leave such a coefficient out of the case (if constexpr)
constexpr bool case_uses(int in_case, int k)
{
  return in_case == 0 || (COEFF_SPECS[k].flags & in_case) != 0;
}
// restart files written before the coefficient count was stored hold the first 14
constexpr int NCOEFF_LEGACY = 14;

// how the pair loop computes the pairs of a coefficient set
enum LoopCase {
  LOOP_GENERAL = 0,    // the general law (dm2_law.cpp) for every pair
  LOOP_CENTRAL = 1,    // inline while in its state: no tangential force (the paper's model)
  LOOP_LINK = 2        // inline for elastic links of the full model, else the general law
};

struct Coeffs {
#define DM2_COEFF_MEMBER(member, keyword, defval, flags) double member = defval;
  DM2_COEFFICIENTS(DM2_COEFF_MEMBER)
#undef DM2_COEFF_MEMBER

  // the central damping of an unlinked contact is limited so that its normal force never
  // pulls (pair_style keyword contact/damping: limited, the default; full: unlimited)
  bool limit_damping = true;

  // derived by setup()
  double fpre = 0.0;         // alpha m n / (r0 (n - m))
  double epre = 0.0;         // alpha / (n - m)
  double fys = 0.0;          // tensile central force at rs (the 0 K yield force)
  double tmelt_inv = 0.0;    // 1 / tmelt (0: no temperature dependence)
  double xpeak = 0.0;        // r/r0 of the largest tensile force
  double kn = 0.0;           // U''(r0) = alpha m n / r0^2
  bool m1n2 = false;         // integer-power fast path m = 1, n = 2
  double rfast = 0.0;        // links of effective length up to here stay elastic: min(rmax, rs),
                             // rmax if tmelt > 0
  bool central_only = false;    // no tangential force (kt = ct = mu = 0): the paper's runs
  int loop_case = LOOP_GENERAL;
  // the inline cases take unlinked pairs beyond rmin_inline and links (which have no event at
  // rmin) beyond rlink_inline: the distance of pair dm2's compression warning while it is
  // armed, else 0 (closer pairs go to the general law, which notes them). Set by
  // set_compression_bound(), which keeps rmin_inline = max(rmin, rlink_inline)
  double rmin_inline = 0.0;
  double rlink_inline = 0.0;
  void set_compression_bound(double r);

  // coefficient k of DM2_COEFFICIENTS
  double &value(int k);
  double value(int k) const { return const_cast<Coeffs *>(this)->value(k); }

  // compute the derived values; returns nullptr or a message naming the
  // first inconsistent coefficient
  const char *setup();
};

inline double &Coeffs::value(int k)
{
#define DM2_COEFF_MEMBER_PTR(member, keyword, defval, flags) &Coeffs::member,
  static constexpr double Coeffs::*members[] = {DM2_COEFFICIENTS(DM2_COEFF_MEMBER_PTR)};
#undef DM2_COEFF_MEMBER_PTR
  return this->*members[k];
}

}    // namespace DM2

#endif
