/* ----------------------------------------------------------------------
   DM2 package for LAMMPS: the per-pair history store of pair dm2
   (see fix_dm2_history.h for why it differs from FixNeighHistory)
------------------------------------------------------------------------- */

#include "fix_dm2_history.h"

#include "atom.h"
#include "comm.h"
#include "dm2_law.h"
#include "error.h"
#include "my_page.h"

#include <vector>

using namespace LAMMPS_NS;

void FixDM2History::post_neighbor()
{
  FixNeighHistory::post_neighbor();
  packed = 0;
}

void FixDM2History::post_run()
{
  FixNeighHistory::post_run();
  packed = 1;
}

void FixDM2History::write_restart(FILE *fp)
{
  // during a run (restart command) the neighbour list is current: pack now;
  // after a run the packed per-atom arrays are current and have migrated
  if (!packed) pre_exchange();
  if (comm->me == 0) {
    int size = 0;
    fwrite(&size, sizeof(int), 1, fp);
  }
}

/* ----------------------------------------------------------------------
   per-atom data of a restart file, written with dnum_old values per pair:
   an atom's record is [size, npartner, (tag, dnum_old values) x npartner].
   Converted to the layout of this run when the two differ (DM2::layout_slots:
   each layout has its own size); the slots the present layout lacks (the
   tangential ones in a run without tangential forces, the z components in
   2D: zero there) are left out, those the file lacks start at zero.
------------------------------------------------------------------------- */

void FixDM2History::unpack_restart(int nlocal, int nth)
{
  double **extra = atom->extra;
  int m = 0;
  for (int i = 0; i < nth; i++) m += static_cast<int>(extra[nlocal][m]);
  const int size = static_cast<int>(extra[nlocal][m]);
  const int np = static_cast<int>(extra[nlocal][m + 1]);
  const int dold = np > 0 ? (size - 2) / np - 1 : dnum;
  if (dold == dnum) {
    FixNeighHistory::unpack_restart(nlocal, nth);
    return;
  }
  if (!DM2::layout_slots(dold) || !DM2::layout_slots(dnum))
    error->one(FLERR, "Pair dm2 history in the restart file has {} values per pair; "
                      "{}, {}, {} or {} expected", dold, (int) DM2::NHIST_CENTRAL_2D,
               (int) DM2::NHIST_CENTRAL, (int) DM2::NHIST_2D, (int) DM2::NHIST);

  if (ipage_atom == nullptr) allocate_pages();
  m += 2;
  npartner[nlocal] = np;
  maxpartner = MAX(maxpartner, np);
  partner[nlocal] = ipage_atom->get(np);
  valuepartner[nlocal] = dpage_atom->get(dnum * np);
  for (int n = 0; n < np; n++) {
    partner[nlocal][n] = static_cast<tagint>(ubuf(extra[nlocal][m++]).i);
    DM2::convert_history(&extra[nlocal][m], dold, &valuepartner[nlocal][dnum * n], dnum);
    m += dold;
  }
}

/* ----------------------------------------------------------------------
   more values per pair, between runs. After a run the history is packed in
   the per-atom arrays (post_run); a fix made in this process that has not
   run yet has no partners. The pages are made anew for the new size; the
   per-neighbour arrays are rebuilt from the per-atom ones by the next
   post_neighbor() (setup of the next run).
------------------------------------------------------------------------- */

void FixDM2History::widen(int nnew)
{
  if (nnew <= dnum) return;
  const int nold = dnum;
  if (!DM2::layout_slots(nold) || !DM2::layout_slots(nnew))
    error->all(FLERR, "Pair dm2 history: cannot widen {} values per pair to {}", nold, nnew);
  if (!packed)
    error->all(FLERR, "Pair dm2 history can only be widened between runs");

  const int nlocal = atom->nlocal;
  std::vector<int> np(nlocal);
  std::vector<tagint> ids;
  std::vector<double> vals;
  for (int i = 0; i < nlocal; i++) {
    np[i] = npartner[i];
    for (int n = 0; n < np[i]; n++) {
      ids.push_back(partner[i][n]);
      for (int k = 0; k < dnum; k++) vals.push_back(valuepartner[i][dnum * n + k]);
    }
  }

  dnum = nnew;
  dnumbytes = dnum * sizeof(double);
  delete[] zeroes;
  zeroes = new double[dnum];
  for (int k = 0; k < dnum; k++) zeroes[k] = 0.0;
  pgsize = 0;    // makes allocate_pages() create the pages with the new size
  allocate_pages();

  size_t a = 0, b = 0;
  maxpartner = 0;
  for (int i = 0; i < nlocal; i++) {
    npartner[i] = np[i];
    maxpartner = MAX(maxpartner, np[i]);
    partner[i] = ipage_atom->get(np[i]);
    valuepartner[i] = dpage_atom->get(dnum * np[i]);
    for (int n = 0; n < np[i]; n++) {
      partner[i][n] = ids[a++];
      DM2::convert_history(&vals[b], nold, &valuepartner[i][dnum * n], dnum);
      b += nold;
    }
  }
  // the per-neighbour arrays (firstvalue) were in the old pages: nothing reads them
  // before the next neighbour list is built (setup of the next run) makes them anew
}
