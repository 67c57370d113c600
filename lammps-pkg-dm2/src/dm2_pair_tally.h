/* -*- c++ -*- ----------------------------------------------------------
   DM2 package for LAMMPS: what pair dm2 tallies per element besides forces,
   for the styles that consume it.

     dissipated[i]   energy the pairs of element i dissipated in the step,
                     half of each pair's (fix dm2/heat, compute dm2/atom)
     links[i]        number of links of element i (compute dm2/atom)
     heat[i]         heat conducted into element i in the step, Eq. (13)
                     (fix dm2/heat with conduction)
     stress[i]       the stress of Eq. (1), stress[i][3a+b] with a the section
                     normal and b the force component (compute dm2/stress/atom),
                     on steps with a per-atom virial request
     break_events    the links broken since the consumer took them last
                     (compute dm2/break/local)

   Each is tallied only while a consumer asked for it. The arrays hold the
   owned elements after the pair style's reverse communication.
------------------------------------------------------------------------- */

#ifndef LMP_DM2_PAIR_TALLY_H
#define LMP_DM2_PAIR_TALLY_H

#include "dm2_kernels.h"
#include "pointers.h"

#include <vector>

namespace LAMMPS_NS {

struct DM2BreakEvent {
  double time;
  tagint id1, id2;
  double x[3];    // midpoint of the pair
  int gb;         // 1 if the two elements belong to different grains
  int kind;       // DM2::EV_BREAK_TENSION or DM2::EV_BREAK_SHEAR
};

class DM2PairTally : protected Pointers {
 public:
  DM2PairTally(class LAMMPS *);
  ~DM2PairTally() override;

  // what the consumers asked for (requests of dissipation and links accumulate)
  enum { DISSIPATION = 1, LINKS = 2 };
  int peratom_wanted;
  int stress_wanted;
  double lambda;          // conductivity of fix dm2/heat (0: no conduction)
  int conduct_groupbit;   // and its group
  int breaks_wanted;

  double *dissipated, *links, *heat;
  double **stress;
  bigint stress_step;    // the step the stress was tallied on (-1: never)
  std::vector<DM2BreakEvent> break_events;

  // what the step tallies, set by begin_step()
  struct Step {
    bool peratom, links, conduct, conduct_all, stress, dim3;
    double lambda_dt;
    const int *mask;
    const double *radius, *temperature;
  };
  Step step;

  void grow(int nmax);
  // start the tallies of a step: zero the arrays of the nclear first elements
  void begin_step(int nclear, bool stress_step_wanted);
  bool any() const { return step.peratom || step.conduct || step.stress; }
  int comm_size() const { return 3 + 9; }
  int pack_reverse(int n, int first, double *buf) const;
  void unpack_reverse(int n, const int *list, const double *buf);
  double memory_usage() const;

  // what the pairs of element i add to it, summed over its pairs before it is added
  struct ElementSums {
    double dissipated = 0.0, links = 0.0, heat = 0.0;
    double radius = 0.0, temperature = 0.0;
  };
  ElementSums element(int i) const
  {
    ElementSums s;
    s.radius = step.radius[i];
    s.temperature = step.conduct ? step.temperature[i] : 0.0;
    return s;
  }
  void add_element(int i, const ElementSums &s)
  {
    if (step.peratom) {
      dissipated[i] += s.dissipated;
      if (step.links) links[i] += s.links;
    }
    if (step.conduct) heat[i] += s.heat;
  }

  // the per-element share of one pair: dissipation, links, conducted heat; j's share only
  // if j is owned (or newton_pair)
  void add_pair(ElementSums &si, int i, int j, bool j_owned, bool linked, double ediss,
                double rinv)
  {
    if (step.peratom) {
      si.dissipated += 0.5 * ediss;
      if (j_owned) dissipated[j] += 0.5 * ediss;
      if (step.links && linked) {
        si.links += 1.0;
        if (j_owned) links[j] += 1.0;
      }
    }
    if (step.conduct &&
        (step.conduct_all ||
         ((step.mask[i] & conduct_groupbit) && (step.mask[j] & conduct_groupbit)))) {
      const double area = DM2::section_area(si.radius + step.radius[j], step.dim3);
      const double dq =
          DM2::conducted_heat(step.lambda_dt, si.temperature, step.temperature[j], rinv, area);
      si.heat += dq;
      if (j_owned) heat[j] -= dq;
    }
  }
  int nmax;    // length of the per-element arrays

  // Eq. (1) of pair i-j with del = x_j - x_i and the force fij on i
  void add_stress(int i, int j, bool j_owned, const double *del, const double *fij);
  // a link of i and j broke (kind: DM2::Event); listed once, by the rank that owns the pair
  void add_break(int i, int j, bool j_owned, int kind, const double *del);
};

}    // namespace LAMMPS_NS

#endif
