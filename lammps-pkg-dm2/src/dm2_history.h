/* -*- c++ -*- ----------------------------------------------------------
   DM2 package for LAMMPS: the per-pair history and its layouts.
------------------------------------------------------------------------- */

#ifndef DM2_HISTORY_H
#define DM2_HISTORY_H

namespace DM2 {

// per-pair history slots (kept by LAMMPS' fix NEIGH_HISTORY); the partner's copy has the
// vector slots negated and the scalar slots as they are (PairDM2::transfer_history)
enum HistorySlot {
  H_LINK = 0,    // 1 = linked, 0 = not linked
  H_DTX = 1,     // elastic tangential displacement of j relative to i
  H_DTY = 2,     //   at the contact point (shear spring / friction spring)
  H_DTZ = 3,
  H_DPL = 4,     // plastic stretch of the bond from tension yield (>= 0)
  H_GPL = 5,     // accumulated plastic shear strain (>= 0)
  H_FDX = 6,     // damping force on i of the previous step, for the
  H_FDY = 7,     //   dissipated work of the velocity-Verlet kicks
  H_FDZ = 8,
  NHIST = 9
};

// The layouts of the stored history. The general law works on the full one (NHIST
// values); a run stores only what it can use: no tangential slots when no coefficient
// set has tangential forces (kt = ct = mu = 0, the paper's model: they stay zero), no z
// components in 2D (pair dm2 requires a 2D system to stay in its plane, where they stay
// zero). Each layout has its own size, so the size of a stored history names its
// layout (restart files); slot k of a layout is full-layout slot layout_slots(n)[k].
// The link flag is slot 0 of every layout.
enum CentralSlot { C_LINK = 0, C_DPL = 1, C_FDX = 2, C_FDY = 3, C_FDZ = 4 };
enum PlanarSlot { P_LINK = 0, P_DTX = 1, P_DTY = 2, P_DPL = 3, P_GPL = 4, P_FDX = 5, P_FDY = 6 };
constexpr int NHIST_CENTRAL = 5;       // 3D, central forces only
constexpr int NHIST_CENTRAL_2D = 4;    // 2D, central forces only
constexpr int NHIST_2D = 7;            // 2D, full model
constexpr int SLOTS_FULL[NHIST] = {0, 1, 2, 3, 4, 5, 6, 7, 8};
constexpr int SLOTS_CENTRAL[NHIST_CENTRAL] = {H_LINK, H_DPL, H_FDX, H_FDY, H_FDZ};
constexpr int SLOTS_CENTRAL_2D[NHIST_CENTRAL_2D] = {H_LINK, H_DPL, H_FDX, H_FDY};
constexpr int SLOTS_2D[NHIST_2D] = {H_LINK, H_DTX, H_DTY, H_DPL, H_GPL, H_FDX, H_FDY};

// full-layout slots of the layout of n values, nullptr if no layout has n values
constexpr const int *layout_slots(int n)
{
  switch (n) {
    case NHIST: return SLOTS_FULL;
    case NHIST_CENTRAL: return SLOTS_CENTRAL;
    case NHIST_CENTRAL_2D: return SLOTS_CENTRAL_2D;
    case NHIST_2D: return SLOTS_2D;
    default: return nullptr;
  }
}

// the layout a run needs
constexpr int layout_size(int dimension, bool central_only)
{
  if (dimension == 2) return central_only ? NHIST_CENTRAL_2D : NHIST_2D;
  return central_only ? NHIST_CENTRAL : NHIST;
}

// slots that change sign in the partner's copy of the history (vectors of j relative to i)
constexpr bool slot_is_vector(int full_slot)
{
  return full_slot == H_DTX || full_slot == H_DTY || full_slot == H_DTZ || full_slot == H_FDX ||
      full_slot == H_FDY || full_slot == H_FDZ;
}

// history of layout nfrom in layout nto: slots nto lacks are left out, those nfrom lacks
// are zero (both sizes must name layouts)
inline void convert_history(const double *src, int nfrom, double *dst, int nto)
{
  const int *from = layout_slots(nfrom), *to = layout_slots(nto);
  double full[NHIST] = {};
  for (int k = 0; k < nfrom; ++k) full[from[k]] = src[k];
  for (int k = 0; k < nto; ++k) dst[k] = full[to[k]];
}

// the slots of a layout of HistSize values, for the inline cases of the pair loop
template <int HistSize> struct Slots {
  static constexpr bool central = HistSize == NHIST_CENTRAL || HistSize == NHIST_CENTRAL_2D;
  static constexpr bool planar = HistSize == NHIST_CENTRAL_2D || HistSize == NHIST_2D;
  static_assert(layout_slots(HistSize) != nullptr, "HistSize must be the size of a layout");
  static constexpr int size = HistSize;
  static constexpr int link = H_LINK;
  static constexpr int plastic_stretch =
      central ? (int) C_DPL : (planar ? (int) P_DPL : (int) H_DPL);
  static constexpr int damping_force =
      central ? (int) C_FDX : (planar ? (int) P_FDX : (int) H_FDX);
  // the tangential spring (layouts with tangential forces only)
  static constexpr int spring = planar ? (int) P_DTX : (int) H_DTX;
};

}    // namespace DM2

#endif
