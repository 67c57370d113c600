/* ----------------------------------------------------------------------
   DM2 package for LAMMPS: what pair dm2 tallies per element besides forces.
   See dm2_pair_tally.h.
------------------------------------------------------------------------- */

#include "dm2_pair_tally.h"

#include "atom.h"
#include "domain.h"
#include "memory.h"
#include "update.h"

#include <cmath>

using namespace LAMMPS_NS;

DM2PairTally::DM2PairTally(LAMMPS *lmp) :
    Pointers(lmp), peratom_wanted(0), stress_wanted(0), lambda(0.0), conduct_groupbit(0),
    breaks_wanted(0), dissipated(nullptr), links(nullptr), heat(nullptr), stress(nullptr),
    stress_step(-1), step(), nmax(0)
{
}

DM2PairTally::~DM2PairTally()
{
  memory->destroy(dissipated);
  memory->destroy(links);
  memory->destroy(heat);
  memory->destroy(stress);
}

/* ---------------------------------------------------------------------- */

void DM2PairTally::grow(int n)
{
  if (n > nmax) {
    nmax = n;
    memory->destroy(dissipated);
    memory->destroy(links);
    memory->destroy(heat);
    memory->create(dissipated, nmax, "pair:dm2:dissipated");
    memory->create(links, nmax, "pair:dm2:links");
    memory->create(heat, nmax, "pair:dm2:heat");
    if (stress) {
      memory->destroy(stress);
      memory->create(stress, nmax, 9, "pair:dm2:stress");
    }
  }
  // the stress array is made at the first request, then grown with the others
  if (stress_wanted && !stress) memory->create(stress, nmax, 9, "pair:dm2:stress");
}

void DM2PairTally::begin_step(int nclear, bool stress_step_wanted)
{
  step.peratom = peratom_wanted != 0;
  step.links = (peratom_wanted & LINKS) != 0;
  step.conduct = lambda > 0.0;
  step.conduct_all = conduct_groupbit == 1;    // group all: no mask test
  step.stress = stress_wanted && stress_step_wanted;
  step.dim3 = domain->dimension == 3;
  step.lambda_dt = lambda * update->dt;
  step.mask = atom->mask;
  step.radius = atom->radius;
  step.temperature = atom->temperature;
  if (step.peratom || step.conduct)
    for (int i = 0; i < nclear; i++) dissipated[i] = links[i] = heat[i] = 0.0;
  if (step.stress)
    for (int i = 0; i < nclear; i++)
      for (int k = 0; k < 9; ++k) stress[i][k] = 0.0;
}

/* ---------------------------------------------------------------------- */

int DM2PairTally::pack_reverse(int n, int first, double *buf) const
{
  const bool peratom = step.peratom || step.conduct;
  int m = 0;
  for (int i = first; i < first + n; i++) {
    if (peratom) {
      buf[m++] = dissipated[i];
      buf[m++] = links[i];
      buf[m++] = heat[i];
    }
    if (step.stress)
      for (int k = 0; k < 9; ++k) buf[m++] = stress[i][k];
  }
  return m;
}

void DM2PairTally::unpack_reverse(int n, const int *list, const double *buf)
{
  const bool peratom = step.peratom || step.conduct;
  int m = 0;
  for (int i = 0; i < n; i++) {
    const int j = list[i];
    if (peratom) {
      dissipated[j] += buf[m++];
      links[j] += buf[m++];
      heat[j] += buf[m++];
    }
    if (step.stress)
      for (int k = 0; k < 9; ++k) stress[j][k] += buf[m++];
  }
}

/* ----------------------------------------------------------------------
   Eq. (1): A sigma_ab = sum over neighbours k on the +a side of f_b^k - (M/2) a_b
   With a = (sum over all neighbours of f^k) / M (Eq. 2) this is
   sigma_ab = (1/2A) sum_k sign(x_k - x_i)_a f_b^k, and a pair adds the same
   term to both of its elements. A neighbour within 1e-6 r of the section
   plane counts half on each side (sign 0), so that lattice round-off does not
   decide on which side a neighbour lies. A = section_area(2 R) of the element.
------------------------------------------------------------------------- */

void DM2PairTally::add_stress(int i, int j, bool j_owned, const double *del, const double *fij)
{
  const double r = std::sqrt(del[0] * del[0] + del[1] * del[1] + del[2] * del[2]);
  const double tol = 1.0e-6 * r;
  double sgn[3];
  for (int a = 0; a < 3; ++a) sgn[a] = del[a] > tol ? 1.0 : (del[a] < -tol ? -1.0 : 0.0);
  for (int e = 0; e < 2; ++e) {
    const int k = e ? j : i;
    if (e && !j_owned) break;
    const double w = 0.5 / DM2::section_area(2.0 * step.radius[k], step.dim3);
    for (int a = 0; a < 3; ++a)
      if (sgn[a] != 0.0)
        for (int b = 0; b < 3; ++b) stress[k][3 * a + b] += w * sgn[a] * fij[b];
  }
}

/* ---------------------------------------------------------------------- */

void DM2PairTally::add_break(int i, int j, bool j_owned, int kind, const double *del)
{
  // a pair with a ghost partner is computed on both ranks (newton off): listed by the rank
  // of the lower ID's copy
  if (!breaks_wanted || !(j_owned || atom->tag[i] < atom->tag[j])) return;
  DM2BreakEvent e;
  e.time = update->atime + (update->ntimestep - update->atimestep) * update->dt;
  e.id1 = atom->tag[i];
  e.id2 = atom->tag[j];
  for (int k = 0; k < 3; ++k) e.x[k] = atom->x[i][k] + 0.5 * del[k];
  // a grain boundary by the molecule IDs, whether or not its coefficients differ
  e.gb = (atom->molecule_flag && atom->molecule[i] != atom->molecule[j]) ? 1 : 0;
  e.kind = kind;
  break_events.push_back(e);
}

double DM2PairTally::memory_usage() const
{
  double bytes = 3.0 * nmax * sizeof(double);
  if (stress) bytes += 9.0 * nmax * sizeof(double);
  bytes += (double) break_events.capacity() * sizeof(DM2BreakEvent);
  return bytes;
}
