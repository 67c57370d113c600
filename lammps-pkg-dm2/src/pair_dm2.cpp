/* ----------------------------------------------------------------------
   DM2 package for LAMMPS: pair_style dm2
   The law of one pair lives in dm2_law.cpp; this file loops over the
   neighbour list, keeps the per-pair state in LAMMPS' neighbour history,
   and tallies forces, torques, energy, virial and dissipation.
------------------------------------------------------------------------- */

#include "pair_dm2.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "dm2_args.h"
#include "fix_dummy.h"
#include "fix_nve_sphere.h"
#include "group.h"
#include "fix_dm2_history.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "output.h"
#include "math_const.h"
#include "update.h"

#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>

using namespace LAMMPS_NS;
using namespace DM2;
using MathConst::MY_PI4;

static constexpr double SAFE_DT_FRACTION = 0.25;
static constexpr int NPVECTOR = 4;
static constexpr double BIG = 1.0e300;
// r0 of a type pair within this range of the contact distance R_i + R_j of its elements
static constexpr double R0_CONTACT_LO = 0.8, R0_CONTACT_HI = 1.25;

/* ---------------------------------------------------------------------- */

PairDM2::PairDM2(LAMMPS *lmp) : Pair(lmp)
{
  single_enable = 1;
  restartinfo = 1;
  no_virial_fdotr_compute = 1;
  centroidstressflag = CENTROID_NOTAVAIL;
  beyond_contact = 1;                 // links are kept beyond contact distance
  nondefault_history_transfer = 1;    // link flag and plastic values are not negated
  comm_reverse = 3 + 9;    // dissipation, links, conducted heat, and the stress when requested

  single_extra = 3;    // linked, touching (unlinked, r <= r0), open (unlinked, r > r0)
  svector = new double[single_extra];
  nextra = NPVECTOR;
  pvector = new double[nextra];
  for (int k = 0; k < nextra; ++k) pvector[k] = 0.0;

  cut_global = 0.0;
  rlink = 0.0;
  fastpath = 1;
  damp_full = 0;
  contactsq = nullptr;
  linkinit_pending = linkinit_done = 0;
  enforce2d_all = 0;
  gb_used = 0;
  ntp1 = 0;
  nmax = 0;
  ediss_atom = nlink_atom = heat_atom = nullptr;
  cond_lambda = 0.0;
  cond_groupbit = 0;
  sigma_atom = nullptr;
  stress_step = -1;
  stress_flag = reverse_stress = 0;
  peratom_flag = reverse_peratom = 0;
  ediss_cum = nbreak_cum = nlink_cum = 0.0;
  checkpoint_cum[0] = checkpoint_cum[1] = checkpoint_cum[2] = 0.0;
  checkpoint_cum_step = continue_step = -1;
  continue_cum_pending = 0;
  record_events_flag = 0;
  fsum_step = 0.0;
  comp_worst = comp_q = 0.0;
  comp_set = 0;
  comp_step = -1;
  comp_warned = comp_active = 0;
  dt_mmin = 0.0;

  // placeholder so that the history fix keeps its place in the fix list. The ID is
  // fixed (not numbered by pair instance): a restart read in another process must find
  // the history under the name it was written with, whatever pair styles came before
  fix_history = nullptr;
  nhist = NHIST;
  if (modify->get_fix_by_id("NEIGH_HISTORY_DM2_DUMMY") ||
      modify->get_fix_by_id("NEIGH_HISTORY_DM2"))
    error->all(FLERR, "Pair style dm2 can be defined once: a second instance (e.g. two dm2 "
                      "sub-styles of pair hybrid) is not supported");
  fix_dummy = dynamic_cast<FixDummy *>(modify->add_fix("NEIGH_HISTORY_DM2_DUMMY all DUMMY"));
}

/* ---------------------------------------------------------------------- */

PairDM2::~PairDM2()
{
  if (copymode) return;
  delete[] svector;
  delete[] pvector;
  if (!fix_history)
    modify->delete_fix("NEIGH_HISTORY_DM2_DUMMY");
  else
    modify->delete_fix("NEIGH_HISTORY_DM2");
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
    memory->destroy(contactsq);
  }
  memory->destroy(ediss_atom);
  memory->destroy(nlink_atom);
  memory->destroy(heat_atom);
  memory->destroy(sigma_atom);
}

/* ---------------------------------------------------------------------- */

void PairDM2::allocate()
{
  allocated = 1;
  const int np1 = ntp1 = atom->ntypes + 1;
  memory->create(setflag, np1, np1, "pair:setflag");
  for (int i = 1; i < np1; i++)
    for (int j = i; j < np1; j++) setflag[i][j] = 0;
  memory->create(cutsq, np1, np1, "pair:cutsq");
  memory->create(contactsq, np1, np1, "pair:contactsq");
  coeff_table.assign(2 * np1 * np1, Coeffs());
}

/* ---------------------------------------------------------------------- */

void PairDM2::grow_peratom()
{
  if (atom->nmax > nmax) {
    nmax = atom->nmax;
    memory->destroy(ediss_atom);
    memory->destroy(nlink_atom);
    memory->create(ediss_atom, nmax, "pair:ediss_atom");
    memory->create(nlink_atom, nmax, "pair:nlink_atom");
    memory->destroy(heat_atom);
    memory->create(heat_atom, nmax, "pair:heat_atom");
    if (sigma_atom) {
      memory->destroy(sigma_atom);
      memory->create(sigma_atom, nmax, 9, "pair:sigma_atom");
    }
  }
  if (stress_flag && !sigma_atom) memory->create(sigma_atom, nmax, 9, "pair:sigma_atom");
}

/* ---------------------------------------------------------------------- */

void PairDM2::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);
  grow_peratom();

  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;
  const int newton_pair = force->newton_pair;
  const int nclear = newton_pair ? nall : nlocal;
  // the 2D layouts keep no z components: a 2D system must stay in its plane. With fix
  // enforce2d on every element it stays there once it is: checked when the run starts
  // and when ghosts are made anew (reneighbouring), else every step
  if (domain->dimension == 2 && (!enforce2d_all || update->setupflag || neighbor->ago == 0))
    check_planar();
  if (peratom_flag)
    for (int i = 0; i < nclear; i++) ediss_atom[i] = nlink_atom[i] = heat_atom[i] = 0.0;

  // Eq. (1) on the steps a per-atom virial is tallied (a dump or compute asked)
  const int dostress = stress_flag && vflag_atom;
  if (dostress)
    for (int i = 0; i < nclear; i++)
      for (int k = 0; k < 9; ++k) sigma_atom[i][k] = 0.0;

  // the setup of a run (and the initial links) through the general law for every pair;
  // the steps of a run through the loop with the inline common case
  double nlinks_now = 0.0;
  const int mode = setup_mode();
  if (mode == SETUP_CONTINUE && continue_cum_pending) {
    // the cumulative values of the checkpoint, held by rank 0 (compute pair sums the ranks)
    const int me0 = comm->me == 0;
    ediss_cum = me0 ? checkpoint_cum[0] : 0.0;
    nbreak_cum = me0 ? checkpoint_cum[1] : 0.0;
    nlink_cum = me0 ? checkpoint_cum[2] : 0.0;
    continue_cum_pending = 0;
  }
  if (!update->setupflag) continue_step = -1;    // a step was made: nothing to continue
  if (!fastpath || update->setupflag || linkinit_pending) nlinks_now = eval_general(dostress);
  else if (nhist == NHIST_CENTRAL_2D) nlinks_now = dispatch<NHIST_CENTRAL_2D, true>(dostress);
  else if (nhist == NHIST_2D) nlinks_now = dispatch<NHIST_2D, true>(dostress);
  else if (nhist == NHIST_CENTRAL) nlinks_now = dispatch<NHIST_CENTRAL, false>(dostress);
  else nlinks_now = dispatch<NHIST, false>(dostress);

  if (newton_pair && (peratom_flag || dostress)) {
    reverse_peratom = peratom_flag;
    reverse_stress = dostress;
    comm->reverse_comm(this);
    reverse_peratom = reverse_stress = 0;
  }
  if (dostress) stress_step = update->ntimestep;
  if (linkinit_pending) {
    linkinit_pending = 0;
    linkinit_done = 1;
  }

  pvector[0] = ediss_cum;
  pvector[1] = nbreak_cum;
  pvector[2] = nlink_cum;
  // the links now are counted on the steps energy is tallied, the steps compute pair
  // reads pvector on (the cumulative values are kept up to date every step)
  if (evflag) pvector[3] = nlinks_now;
  check_step();

  // a restart file written at the end of this step (during a run) is a checkpoint: it
  // carries the cumulative values of all ranks (write_restart_settings runs on rank 0 only)
  if (update->whichflag && output->restart_flag && output->next_restart == update->ntimestep) {
    MPI_Allreduce(pvector, checkpoint_cum, 3, MPI_DOUBLE, MPI_SUM, world);
    checkpoint_cum_step = update->ntimestep;
  }
}

/* ----------------------------------------------------------------------
   how the pairs start: in a step, at the start of a run afresh, or at the start of a
   run that continues the step of the checkpoint it was read from (the step number is
   the checkpoint's and no step was made since; a reset_timestep starts afresh)
------------------------------------------------------------------------- */

int PairDM2::setup_mode() const
{
  if (!update->setupflag) return SETUP_STEP;
  if (continue_step >= 0 && update->ntimestep == continue_step) return SETUP_CONTINUE;
  return SETUP_START;
}

/* ----------------------------------------------------------------------
   the pair loop. A pair of a coefficient set without tangential forces (the
   paper's model) that stays inside its state (linked with rmin < r <= rmax,
   no plastic stretch and below the yield force; or an unlinked contact with
   rmin < r <= r0) is done inline here: central force and central damping (that of an
   unlinked contact limited to its repulsion with contact/damping limited), no
   spin (a central force has no torque, and the central component of the
   contact-point velocity does not depend on spin). Every other pair goes
   through the general law (pair_general()). Both give the same results to
   round-off (tests/cpp/test_dm2_fastpath.cpp, bench/forcecheck.py).
   Returns the number of links now (half for pairs with a ghost, newton off).
------------------------------------------------------------------------- */

template <int HN, bool D2> double PairDM2::dispatch(int dostress)
{
  const int extra = peratom_flag || dostress || cond_lambda > 0.0;
  if (evflag) {
    if (force->newton_pair)
      return extra ? eval<1, 1, HN, 1, D2>(dostress) : eval<1, 1, HN, 0, D2>(0);
    return extra ? eval<1, 0, HN, 1, D2>(dostress) : eval<1, 0, HN, 0, D2>(0);
  }
  if (force->newton_pair)
    return extra ? eval<0, 1, HN, 1, D2>(dostress) : eval<0, 1, HN, 0, D2>(0);
  return extra ? eval<0, 0, HN, 1, D2>(dostress) : eval<0, 0, HN, 0, D2>(0);
}

/* ----------------------------------------------------------------------
   a 2D run: every element of this rank, ghosts included, lies in one plane and
   moves in it (no z velocity, spin about z only), as fix enforce2d keeps it.
   The loop then leaves the z components out (they are zero and stay zero), and
   the 2D history layouts keep none. An error if not (PairDM2::compute says when
   it is checked).
------------------------------------------------------------------------- */

void PairDM2::check_planar() const
{
  const int nall = atom->nlocal + atom->nghost;
  if (nall == 0) return;
  // the per-atom arrays are contiguous (3 values per atom): read them flat
  const double *x = atom->x[0], *v = atom->v[0], *omega = atom->omega[0];
  const double z0 = x[2];
  int flat = 1;
  for (int k = 0; k < 3 * nall; k += 3)
    flat &= (x[k + 2] == z0) & (v[k + 2] == 0.0) & (omega[k] == 0.0) & (omega[k + 1] == 0.0);
  if (flat) return;
  for (int i = 0; i < nall; i++)
    if (x[3 * i + 2] != z0 || v[3 * i + 2] != 0.0 || omega[3 * i] != 0.0 ||
        omega[3 * i + 1] != 0.0)
      error->one(FLERR,
                 "Pair dm2 in 2D: element {} is out of the plane of the others or moves out "
                 "of it (z {:.8g} vs {:.8g}, vz {:.4g}, spin x {:.4g} y {:.4g}); a 2D system "
                 "must stay in its plane: start it there (z velocity, x and y spin 0) and keep "
                 "it there with fix enforce2d",
                 atom->tag[i], x[3 * i + 2], z0, v[3 * i + 2], omega[3 * i], omega[3 * i + 1]);
}

double PairDM2::eval_general(int dostress)
{
  double **x = atom->x;
  const int *type = atom->type;
  const tagint *mol = atom->molecule_flag ? atom->molecule : nullptr;
  const int inum = list->inum;
  const int *ilist = list->ilist;
  const int *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;
  int **firsttouch = fix_history->firstflag;
  double **firsthist = fix_history->firstvalue;
  const int linkinit = linkinit_pending;
  const double rlinksq = rlink * rlink;
  double **f = atom->f;
  double nlinks_now = 0.0, ediss_sum = 0.0;

  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const int itype = type[i];
    const int *jlist = firstneigh[i];
    int *touch = firsttouch[i];
    for (int jj = 0; jj < numneigh[i]; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      double *hist = &firsthist[i][nhist * jj];
      const double dx = x[j][0] - x[i][0];
      const double dy = x[j][1] - x[i][1];
      const double dz = x[j][2] - x[i][2];
      const double rsq = dx * dx + dy * dy + dz * dz;
      if (linkinit && !touch[jj] && rsq < rlinksq) hist[H_LINK] = 1.0;
      if (!touch[jj] && hist[H_LINK] == 0.0 && rsq > contactsq[itype][type[j]]) continue;
      const int gb = (mol && mol[i] != mol[j]) ? 1 : 0;
      const Coeffs &c = coeff_table[index(itype, type[j], gb)];
      double fi[3];
      if (pair_general(i, j, gb, c, rsq, dx, dy, dz, hist, touch[jj], fi, nlinks_now, ediss_sum,
                       dostress)) {
        f[i][0] += fi[0];
        f[i][1] += fi[1];
        f[i][2] += fi[2];
        fsum_step += fi[0];    // for check_step
      }
    }
  }
  ediss_cum += ediss_sum;
  return nlinks_now;
}

namespace {
// sums and products of the z components vanish in a planar 2D system (D2): left out
template <bool D2> inline double dot3(double ax, double ay, double az, double bx, double by,
                                      double bz)
{
  if constexpr (D2) return ax * bx + ay * by;
  else return ax * bx + ay * by + az * bz;
}
}    // namespace

/* ----------------------------------------------------------------------
   what the inline loop tallies for a pair besides its force: dissipation, links,
   conducted heat (fix dm2/heat), energy and virial, Eq. (1) stress
------------------------------------------------------------------------- */

template <int EVFLAG, int NEWTON_PAIR, int EXTRA, bool D2>
inline void PairDM2::tally_inline(const TallyState &ts, ISide &is, int i, int j, int jown,
                                  bool linked, double ed, double rinv, double epot, double dx,
                                  double dy, double dz, double fx, double fy, double fz,
                                  double &ediss_sum, double &nlinks_now)
{
  const double factor = jown ? 1.0 : 0.5;
  ediss_sum += factor * ed;
  if (EVFLAG && linked) nlinks_now += factor;    // read on energy steps only
  if (EXTRA && ts.doatom) {
    is.ediss += 0.5 * ed;
    if (jown) ediss_atom[j] += 0.5 * ed;
    if (ts.dolinks && linked) {
      is.nlink += 1.0;
      if (jown) nlink_atom[j] += 1.0;
    }
  }
  if (EXTRA && ts.cond &&
      (ts.cond_all || ((ts.mask[i] & cond_groupbit) && (ts.mask[j] & cond_groupbit)))) {
    // Eq. (13): lambda (T_j - T_i) / r A dt, A = d (2D) or pi d^2 / 4 (3D)
    const double dsum = is.radi + ts.radius[j];
    const double area = (!D2 && ts.dim3) ? MY_PI4 * dsum * dsum : dsum;
    const double dq = ts.cond_k * (ts.temperature[j] - is.ti) * rinv * area;
    is.heat += dq;
    if (jown) heat_atom[j] -= dq;
  }
  if (EVFLAG) ev_tally_xyz(i, j, atom->nlocal, NEWTON_PAIR, epot, 0.0, fx, fy, fz, -dx, -dy, -dz);
  if (EXTRA && ts.dostress) {
    const double del[3] = {dx, dy, dz}, fij[3] = {fx, fy, fz};
    tally_stress(i, j, atom->nlocal, NEWTON_PAIR, ts.dim3, del, fij);
  }
}

template <int EVFLAG, int NEWTON_PAIR, int HN, int EXTRA, bool D2>
double PairDM2::eval(int dostress)
{
  constexpr int PREFETCH_AHEAD = 4;
  // history slots of the layout in use (HN values per pair: 4 or 7 in 2D, 5 or 9 in 3D)
  constexpr bool CENTRAL = HN == NHIST_CENTRAL || HN == NHIST_CENTRAL_2D;
  static_assert(D2 == (HN == NHIST_CENTRAL_2D || HN == NHIST_2D), "2D layouts go with D2");
  constexpr int S_LINK = H_LINK;
  constexpr int S_DPL = CENTRAL ? (int) C_DPL : (D2 ? (int) P_DPL : (int) H_DPL);
  constexpr int S_FDX = CENTRAL ? (int) C_FDX : (D2 ? (int) P_FDX : (int) H_FDX);
  constexpr int S_DTX = D2 ? (int) P_DTX : (int) H_DTX;

  double **x = atom->x;
  double **v = atom->v;
  double **f = atom->f;
  double **omega = atom->omega;
  double **torque = atom->torque;
  const double *radius = atom->radius;
  const double *temperature = atom->temperature;    // read only where tmelt > 0
  // molecule IDs only matter when grain-boundary coefficients differ from the interior's
  const tagint *mol = (atom->molecule_flag && gb_used) ? atom->molecule : nullptr;
  const int *type = atom->type;
  const int nlocal = atom->nlocal;
  const double dt = update->dt;
  TallyState ts;
  ts.doatom = EXTRA && peratom_flag;
  ts.dolinks = EXTRA && (peratom_flag & PERATOM_LINKS);
  ts.cond = EXTRA && cond_lambda > 0.0;
  ts.cond_all = cond_groupbit == 1;    // group all: no mask test
  ts.dostress = EXTRA && dostress;
  ts.dim3 = domain->dimension == 3;
  ts.mask = atom->mask;
  ts.radius = atom->radius;
  ts.temperature = atom->temperature;
  ts.cond_k = cond_lambda * dt;
  const double halfdt = 0.5 * dt;
  const int eflag = eflag_either;

  const int inum = list->inum;
  const int *ilist = list->ilist;
  const int *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;
  int **firsttouch = fix_history->firstflag;
  double **firsthist = fix_history->firstvalue;
  if (fast_table.size() != coeff_table.size()) build_fast_table();
  const FastCoeff *ftable = fast_table.data();
  double nlinks_now = 0.0, ediss_sum = 0.0, fsum = 0.0;

  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const int itype = type[i];
    const int *jlist = firstneigh[i];
    const int jnum = numneigh[i];
    int *touch = firsttouch[i];
    double *allhist = firsthist[i];
    // the history of an element a few ahead, on its way into the cache while this one
    // is done (it is read and written in list order, but from pages the hardware
    // prefetcher does not follow across)
    if (ii + PREFETCH_AHEAD < inum) {
      const int ia = ilist[ii + PREFETCH_AHEAD];
      const char *h = reinterpret_cast<const char *>(firsthist[ia]);
      const int bytes = numneigh[ia] * HN * (int) sizeof(double);
      for (int b = 0; b < bytes; b += 64) __builtin_prefetch(h + b, 1, 3);
    }
    const double xi = x[i][0], yi = x[i][1], zi = x[i][2];
    const double vxi = v[i][0], vyi = v[i][1], vzi = v[i][2];
    const FastCoeff *frow = ftable + 2 * itype * ntp1;
    const double *csq = contactsq[itype];
    const tagint moli = mol ? mol[i] : 0;
    double fxi = 0.0, fyi = 0.0, fzi = 0.0;
    double txi = 0.0, tyi = 0.0, tzi = 0.0;
    const double wix = omega[i][0], wiy = omega[i][1], wiz = omega[i][2];
    const double radi = radius[i];
    ISide is{0.0, 0.0, 0.0, radi, (EXTRA && ts.cond) ? temperature[i] : 0.0};

    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      double *hist = &allhist[HN * jj];
      const double dx = x[j][0] - xi;
      const double dy = x[j][1] - yi;
      const double dz = D2 ? 0.0 : x[j][2] - zi;
      const double rsq = dot3<D2>(dx, dy, dz, dx, dy, dz);
      const int jtype = type[j];

      const double link = hist[S_LINK];
      // pairs that neither are linked nor touch cannot interact beyond r0
      if (!touch[jj] && link == 0.0 && rsq > csq[jtype]) continue;

      const int gb = (mol && moli != mol[j]) ? 1 : 0;
      const FastCoeff &fc = frow[2 * jtype + gb];

      if (CENTRAL && fc.ok) {
        // the square root and the reciprocal of r^2 run side by side; 1/r = r / r^2
        // needs no second division after the root
        const double r = sqrt(rsq);
        const double rsqinv = 1.0 / rsq;
        const bool linked = link > 0.5;
        // inside the state: rmin < r <= r0 unlinked; linked rmin < r <= rmax, no plastic
        // stretch (zero for unlinked pairs), below the yield force: r <= min(rmax, rs)
        // (the tensile force grows up to rs <= xpeak r0)
        const double rhi = linked ? fc.rhi : fc.r0;
        if ((r > fc.rmin) & (r <= rhi) & (hist[S_DPL] == 0.0)) {
          const double rinv = r * rsqinv;
          const double q = fc.r0 * rinv;
          const double fcen = fc.fpre * q * q * (q - 1.0);
          // a temperature-dependent yield force (tmelt > 0): below it or the general law
          // (compression or tension is as likely: tested without a branch)
          if (fc.tmelt <= 0.0 || !linked ||
              ((fcen >= 0.0) | (-fcen <= yield_cap(fc, temperature[i], temperature[j])))) {
            const double dvx = v[j][0] - vxi;
            const double dvy = v[j][1] - vyi;
            const double dvz = D2 ? 0.0 : v[j][2] - vzi;
            const double vn = dot3<D2>(dvx, dvy, dvz, dx, dy, dz) * rinv;
            // contact/damping limited: an unlinked contact does not pull, its damping is at
            // most the repulsion fcen >= 0 (links are not limited)
            const double fdn0 = fc.cn * vn;
            const double fdcap = (linked || !fc.dlimit) ? BIG : fcen;
            const double fdn = fdn0 > fdcap ? fdcap : fdn0;
            const double fdr = fdn * rinv;
            const double fdx = fdr * dx, fdy = fdr * dy, fdz = fdr * dz;
            // damping work of the previous step's second half kick and this one's first
            const double ed = halfdt *
                (dot3<D2>(hist[S_FDX], hist[S_FDX + 1], D2 ? 0.0 : hist[S_FDX + 2], dvx, dvy,
                          dvz) +
                 fdn * vn);
            hist[S_FDX] = fdx;
            hist[S_FDX + 1] = fdy;
            if (!D2) hist[S_FDX + 2] = fdz;    // no z slot in 2D
            if (!touch[jj]) touch[jj] = 1;

            const double fr = (fdn - fcen) * rinv;
            const double fx = fr * dx, fy = fr * dy, fz = fr * dz;
            fxi += fx;
            fyi += fy;
            if (!D2) fzi += fz;
            const int jown = NEWTON_PAIR || j < nlocal;
            if (jown) {
              f[j][0] -= fx;
              f[j][1] -= fy;
              if (!D2) f[j][2] -= fz;
            }
            const double epot =
                (EVFLAG && eflag) ? fc.alpha * (1.0 - q) * (1.0 - q) : 0.0;
            tally_inline<EVFLAG, NEWTON_PAIR, EXTRA, D2>(ts, is, i, j, jown, linked, ed, rinv,
                                                         epot, dx, dy, dz, fx, fy, fz, ediss_sum,
                                                         nlinks_now);
            continue;
          }
        }
      } else if (!CENTRAL && fc.full && link > 0.5) {
        // a link of the full model (shear resistance, tangential damping) that stays
        // elastic: rmin < r <= min(rmax, rs), no plastic stretch, the shear spring below
        // its yield strain after this step's increment. Same steps as the general law;
        // the history is written only once the pair is known to stay in this state.
        const double r = sqrt(rsq);
        if ((r > fc.rmin) & (r <= fc.rhi) & (hist[S_DPL] == 0.0)) {
          const double rsqinv = 1.0 / rsq;
          const double rinv = r * rsqinv;
          const double nx = dx * rinv, ny = dy * rinv, nz = dz * rinv;
          const double radj = radius[j];
          const double rsum = radi + radj;
          // contact point at r R_i / (R_i + R_j): the middle for equal radii
          const double qi = radi == radj ? 0.5 * r : (rsum > 0.0 ? r * radi / rsum : 0.5 * r);
          const double qj = r - qi;
          const double *wj = omega[j];
          const double dvx = v[j][0] - vxi, dvy = v[j][1] - vyi;
          const double dvz = D2 ? 0.0 : v[j][2] - vzi;
          // velocity of j relative to i at the contact point, Eq. (6): v_j - v_i - w x n
          // with w = qj w_j + qi w_i (in a planar system w and w x n have one component)
          double vsx, vsy, vsz = 0.0;
          if constexpr (D2) {
            const double wz = qj * wj[2] + qi * wiz;
            vsx = dvx + wz * ny;
            vsy = dvy - wz * nx;
          } else {
            const double wx = qj * wj[0] + qi * wix, wy = qj * wj[1] + qi * wiy,
                         wz = qj * wj[2] + qi * wiz;
            vsx = dvx - (wy * nz - wz * ny);
            vsy = dvy - (wz * nx - wx * nz);
            vsz = dvz - (wx * ny - wy * nx);
          }
          const double vnn = dot3<D2>(vsx, vsy, vsz, nx, ny, nz);
          const double vtx = vsx - vnn * nx, vty = vsy - vnn * ny, vtz = vsz - vnn * nz;
          // the shear spring turned into the present tangent plane, length kept, plus
          // this step's tangential motion
          double tx = hist[S_DTX], ty = hist[S_DTX + 1], tz = D2 ? 0.0 : hist[S_DTX + 2];
          const double mag2 = dot3<D2>(tx, ty, tz, tx, ty, tz);
          if (D2 && mag2 > 0.0) {
            // in the plane the tangent is e = z x n: the spring turned into it with its length
            // kept is sign(dt . e) |dt| e (what the projection and rescaling below give)
            // without a branch: the sign of dt . e is that of the spring, either way as often
            const double te = ty * nx - tx * ny;
            const double sl = std::copysign(sqrt(mag2), te) * (te != 0.0 ? 1.0 : 0.0);
            tx = -sl * ny;
            ty = sl * nx;
          } else if (mag2 > 0.0) {
            const double proj = dot3<D2>(tx, ty, tz, nx, ny, nz);
            tx -= proj * nx;
            ty -= proj * ny;
            tz -= proj * nz;
            const double m2 = dot3<D2>(tx, ty, tz, tx, ty, tz);
            const double scale = m2 > 0.0 ? sqrt(mag2 / m2) : 0.0;
            tx *= scale;
            ty *= scale;
            tz *= scale;
          }
          tx += vtx * dt;
          ty += vty * dt;
          tz += vtz * dt;
          const double lim = fc.gammay * r;
          const double q = fc.r0 * rinv;
          const double fcen = fc.fpre * q * q * (q - 1.0);
          const double t2 = dot3<D2>(tx, ty, tz, tx, ty, tz);
          // (compression or tension is as likely: tested without a branch)
          if ((fc.gammay < 0.0 || t2 <= lim * lim) &&
              (fc.tmelt <= 0.0 ||
               ((fcen >= 0.0) | (-fcen <= yield_cap(fc, temperature[i], temperature[j]))))) {
            const double fdn = fc.cn * vnn;
            const double fdx = fdn * nx + fc.ct * vtx, fdy = fdn * ny + fc.ct * vty,
                         fdz = fdn * nz + fc.ct * vtz;
            // damping work of the previous step's second half kick and this one's first: at
            // the contact point when the damping has a tangential part (ct > 0), else on
            // the translational velocities (a central force has no torque), as the law
            const double fpx = hist[S_FDX], fpy = hist[S_FDX + 1],
                         fpz = D2 ? 0.0 : hist[S_FDX + 2];
            const double wprev = fc.ct > 0.0 ? dot3<D2>(fpx, fpy, fpz, vsx, vsy, vsz)
                                             : dot3<D2>(fpx, fpy, fpz, dvx, dvy, dvz);
            const double ed = halfdt * (wprev + dot3<D2>(fdx, fdy, fdz, vsx, vsy, vsz));
            hist[S_DTX] = tx;
            hist[S_DTX + 1] = ty;
            hist[S_FDX] = fdx;
            hist[S_FDX + 1] = fdy;
            if (!D2) {    // no z slots in 2D
              hist[S_DTX + 2] = tz;
              hist[S_FDX + 2] = fdz;
            }
            if (!touch[jj]) touch[jj] = 1;

            const double ftx = fc.ct * vtx + fc.kt * tx, fty = fc.ct * vty + fc.kt * ty,
                         ftz = fc.ct * vtz + fc.kt * tz;
            const double fnorm = fdn - fcen;
            const double fx = fnorm * nx + ftx, fy = fnorm * ny + fty, fz = fnorm * nz + ftz;
            const double cx = ny * ftz - nz * fty, cy = nz * ftx - nx * ftz,
                         cz = nx * fty - ny * ftx;
            fxi += fx;
            fyi += fy;
            tzi += qi * cz;
            if (!D2) {
              fzi += fz;
              txi += qi * cx;
              tyi += qi * cy;
            }
            const int jown = NEWTON_PAIR || j < nlocal;
            if (jown) {
              f[j][0] -= fx;
              f[j][1] -= fy;
              torque[j][2] += qj * cz;
              if (!D2) {
                f[j][2] -= fz;
                torque[j][0] += qj * cx;
                torque[j][1] += qj * cy;
              }
            }
            const double epot = (EVFLAG && eflag)
                ? fc.alpha * (1.0 - q) * (1.0 - q) + 0.5 * fc.kt * t2 : 0.0;
            tally_inline<EVFLAG, NEWTON_PAIR, EXTRA, D2>(ts, is, i, j, jown, true, ed, rinv,
                                                         epot, dx, dy, dz, fx, fy, fz, ediss_sum,
                                                         nlinks_now);
            continue;
          }
        }
      }

      double fpair[3];
      const Coeffs &c = coeff_table[index(itype, jtype, gb)];
      if (pair_general(i, j, gb, c, rsq, dx, dy, dz, hist, touch[jj], fpair, nlinks_now,
                       ediss_sum, dostress)) {
        fxi += fpair[0];
        fyi += fpair[1];
        fzi += fpair[2];
      }
    }
    f[i][0] += fxi;
    f[i][1] += fyi;
    f[i][2] += fzi;
    // check_step: a non-finite pair force on i makes fxi NaN or inf (an infinite f along
    // y gives NaN in x: 0 x inf), and it stays in the sum
    fsum += fxi;
    if (!CENTRAL) {
      torque[i][0] += txi;
      torque[i][1] += tyi;
      torque[i][2] += tzi;
    }
    if (EXTRA) {
      if (ts.doatom) {
        ediss_atom[i] += is.ediss;
        if (ts.dolinks) nlink_atom[i] += is.nlink;
      }
      if (ts.cond) heat_atom[i] += is.heat;
    }
  }
  ediss_cum += ediss_sum;
  fsum_step += fsum;
  return nlinks_now;
}

/* ----------------------------------------------------------------------
   the values the inline loop needs, per type pair and interior/grain boundary;
   ok = 0 sends every pair of the set to the general law: tangential forces,
   a temperature-dependent yield, powers other than m = 1, n = 2
------------------------------------------------------------------------- */

void PairDM2::build_fast_table()
{
  fast_table.assign(coeff_table.size(), FastCoeff());
  for (size_t k = 0; k < coeff_table.size(); ++k) {
    const Coeffs &c = coeff_table[k];
    FastCoeff &f = fast_table[k];
    const bool simple = c.alpha > 0.0 && c.m1n2;
    f.ok = (simple && c.central_only) ? 1 : 0;
    f.dlimit = c.limit_damping ? 1 : 0;
    // links with a shear spring (kt > 0), with or without tangential damping
    f.full = (simple && !c.central_only && c.kt > 0.0) ? 1 : 0;
    f.ct = c.ct;
    f.kt = c.kt;
    f.gammay = c.gammay;
    f.tmelt = c.tmelt;
    f.fys = c.fys;
    f.tmelt_inv = c.tmelt > 0.0 ? 1.0 / c.tmelt : 0.0;
    // a pair closer than r_crit (check_compression) goes through the general law, which
    // notes it: no test in the inline loop (r_crit is usually below rmin)
    f.rmin = c.rmin;
    if (k < xcrit_table.size() && xcrit_table[k] * c.r0 > f.rmin) f.rmin = xcrit_table[k] * c.r0;
    f.rhi = c.rfast;
    f.r0 = c.r0;
    f.fpre = c.fpre;
    f.cn = c.cn;
    f.alpha = c.alpha;
  }
}

/* ----------------------------------------------------------------------
   one pair through the general law (dm2_law.cpp): every state transition,
   tangential forces, the setup of a run. Tallies everything but the force on
   i, which it returns in fi (return value 1 if the pair exerts a force)
------------------------------------------------------------------------- */

int PairDM2::pair_general(int i, int j, int gb, const Coeffs &c, double rsq, double dx,
                          double dy, double dz, double *hist, int &touch, double *fi,
                          double &nlinks_now, double &ediss_sum, int dostress)
{
  double **x = atom->x;
  double **v = atom->v;
  double **omega = atom->omega;
  const int nlocal = atom->nlocal;
  const int newton_pair = force->newton_pair;

  PairState s;
  s.dt = update->dt;
  s.setup = setup_mode();
  s.need_energy = eflag_either;
  s.del[0] = dx;
  s.del[1] = dy;
  s.del[2] = dz;
  s.r = sqrt(rsq);
  {
    const int k = (int) (&c - coeff_table.data());
    if (k < (int) qwarn_table.size() && c.r0 > qwarn_table[k] * s.r)
      note_compression(c.r0 / s.r, k);
  }
  s.radi = atom->radius[i];
  s.radj = atom->radius[j];
  for (int k = 0; k < 3; ++k) {
    s.vi[k] = v[i][k];
    s.vj[k] = v[j][k];
    s.wi[k] = omega[i][k];
    s.wj[k] = omega[j][k];
  }
  s.temp = atom->temperature_flag ? 0.5 * (atom->temperature[i] + atom->temperature[j]) : 0.0;

  PairResult out;
  if (nhist == NHIST) {
    compute_pair_general(c, s, hist, out);
  } else {
    double full[NHIST];
    convert_history(hist, nhist, full, NHIST);
    compute_pair_general(c, s, full, out);
    convert_history(full, NHIST, hist, nhist);
  }
  touch = out.active;
  if (!out.active && out.ediss == 0.0) return 0;

  const int jown = newton_pair || j < nlocal;
  const double factor = jown ? 1.0 : 0.5;
  if (out.event) {
    if (out.event == EV_LINK) {
      nlink_cum += factor;
    } else {
      nbreak_cum += factor;
      if (record_events_flag && (jown || atom->tag[i] < atom->tag[j])) {
        BreakEvent e;
        e.time = update->atime + (update->ntimestep - update->atimestep) * update->dt;
        e.id1 = atom->tag[i];
        e.id2 = atom->tag[j];
        for (int k = 0; k < 3; ++k) e.x[k] = x[i][k] + 0.5 * s.del[k];
        // a grain boundary by the molecule IDs, whether or not its coefficients differ
        e.gb = (atom->molecule_flag && atom->molecule[i] != atom->molecule[j]) ? 1 : gb;
        e.kind = out.event;
        event_list.push_back(e);
      }
    }
  }
  ediss_sum += factor * out.ediss;
  if (out.linked) nlinks_now += factor;
  if (peratom_flag) {
    ediss_atom[i] += 0.5 * out.ediss;
    if (out.linked) nlink_atom[i] += 1.0;
    if (jown) {
      ediss_atom[j] += 0.5 * out.ediss;
      if (out.linked) nlink_atom[j] += 1.0;
    }
  }
  if (!out.active) return 0;
  if (cond_lambda > 0.0) conduct(i, j, jown, 1.0 / s.r);

  double **f = atom->f;
  double **torque = atom->torque;
  fi[0] = out.f[0];
  fi[1] = out.f[1];
  fi[2] = out.f[2];
  if (jown) {
    f[j][0] -= out.f[0];
    f[j][1] -= out.f[1];
    f[j][2] -= out.f[2];
  }
  if (out.has_torque) {
    torque[i][0] += out.ti[0];
    torque[i][1] += out.ti[1];
    torque[i][2] += out.ti[2];
    if (jown) {
      torque[j][0] += out.tj[0];
      torque[j][1] += out.tj[1];
      torque[j][2] += out.tj[2];
    }
  }
  if (evflag)
    ev_tally_xyz(i, j, nlocal, newton_pair, out.epot, 0.0, out.f[0], out.f[1], out.f[2],
                 -s.del[0], -s.del[1], -s.del[2]);
  if (dostress) tally_stress(i, j, nlocal, newton_pair, domain->dimension == 3, s.del, out.f);
  return 1;
}

/* ----------------------------------------------------------------------
   pair_style dm2 cutoff [link/init rlink] [fastpath yes|no] [contact/damping limited|full]
------------------------------------------------------------------------- */

void PairDM2::settings(int narg, char **arg)
{
  if (narg < 1) utils::missing_cmd_args(FLERR, "pair_style dm2", error);
  cut_global = DM2Args::number(FLERR, lmp, "Pair style dm2", "cutoff", arg[0]);
  fastpath = 1;
  damp_full = 0;
  if (cut_global <= 0.0)
    error->all(FLERR, "Pair style dm2 cutoff must be > 0, got {}", arg[0]);

  DM2Args::Once once;
  int iarg = 1;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "link/init") == 0 || strcmp(arg[iarg], "fastpath") == 0 ||
        strcmp(arg[iarg], "contact/damping") == 0)
      once.check(FLERR, lmp, "Pair style dm2", arg[iarg]);
    if (strcmp(arg[iarg], "link/init") == 0) {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "pair_style dm2 link/init", error);
      rlink = DM2Args::number(FLERR, lmp, "Pair style dm2", "link/init", arg[iarg + 1]);
      if (rlink <= 0.0)
        error->all(FLERR, "Pair style dm2 link/init distance must be > 0, got {}", arg[iarg + 1]);
      if (rlink > cut_global)
        error->all(FLERR, "Pair style dm2 link/init distance {} exceeds the cutoff {}", rlink,
                   cut_global);
      if (linkinit_done) {
        if (comm->me == 0)
          error->warning(FLERR, "Pair style dm2 link/init ignored: the initial links were made "
                                "before (restart or earlier run) and are kept as they are");
      } else {
        linkinit_pending = 1;
      }
      iarg += 2;
    } else if (strcmp(arg[iarg], "fastpath") == 0) {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "pair_style dm2 fastpath", error);
      fastpath = utils::logical(FLERR, arg[iarg + 1], false, lmp);
      iarg += 2;
    } else if (strcmp(arg[iarg], "contact/damping") == 0) {
      if (iarg + 2 > narg)
        utils::missing_cmd_args(FLERR, "pair_style dm2 contact/damping", error);
      if (strcmp(arg[iarg + 1], "limited") == 0) damp_full = 0;
      else if (strcmp(arg[iarg + 1], "full") == 0) damp_full = 1;
      else
        error->all(FLERR, "Pair style dm2 contact/damping must be limited or full, got {}",
                   arg[iarg + 1]);
      iarg += 2;
    } else {
      error->all(FLERR, "Unknown pair_style dm2 keyword {}: allowed are link/init, fastpath "
                        "and contact/damping", arg[iarg]);
    }
  }
  apply_damping_mode();

  // a later cutoff must still cover every rmax set before
  if (allocated) {
    for (auto &c : coeff_table)
      if (c.alpha > 0.0 && c.rmax > cut_global)
        error->all(FLERR, "Pair style dm2 cutoff {} is less than an rmax {} set by pair_coeff",
                   cut_global, c.rmax);
  }
}

/* ----------------------------------------------------------------------
   pair_coeff I J alpha m n r0 rmin rmax cn [keyword value ...]
------------------------------------------------------------------------- */

void PairDM2::coeff(int narg, char **arg)
{
  if (narg < 9) utils::missing_cmd_args(FLERR, "pair_coeff dm2", error);
  if (!allocated) allocate();

  int ilo, ihi, jlo, jhi;
  utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
  utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);

  // the positional coefficients: finite numbers (their ranges are checked by Coeffs::setup)
  static const char *const names[7] = {"alpha", "m", "n", "r0", "rmin", "rmax", "cn"};
  double pos[7];
  for (int k = 0; k < 7; ++k)
    pos[k] = DM2Args::number(FLERR, lmp, "Pair_coeff dm2", names[k], arg[2 + k]);
  Coeffs c;
  c.alpha = pos[0];
  c.m = pos[1];
  c.n = pos[2];
  c.r0 = pos[3];
  c.rmin = pos[4];
  c.rmax = pos[5];
  c.cn = pos[6];

  // grain-boundary values: < 0 means "same as the interior"
  double gb_alpha = -1.0, gb_rmax = -1.0, gb_rs = -1.0, gb_kt = -1.0;
  double gb_gammay = -1.0, gb_gammares = -1.0;
  int gb_given = 0;

  DM2Args::Once once;
  int iarg = 9;
  while (iarg < narg) {
    const std::string key = arg[iarg];
    if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "pair_coeff dm2 " + key, error);
    const double val = DM2Args::number(FLERR, lmp, "Pair_coeff dm2", key, arg[iarg + 1]);
    if (val < 0.0)
      error->all(FLERR, "Pair_coeff dm2 {} must be >= 0, got {}", key, arg[iarg + 1]);
    if (key == "ct") c.ct = val;
    else if (key == "kt") c.kt = val;
    else if (key == "gammay") c.gammay = val;
    else if (key == "gammares") c.gammares = val;
    else if (key == "mu") c.mu = val;
    else if (key == "rs") c.rs = val;
    else if (key == "tmelt") c.tmelt = val;
    else if (key.compare(0, 3, "gb/") == 0) {
      gb_given = 1;
      if (key == "gb/alpha") gb_alpha = val;
      else if (key == "gb/rmax") gb_rmax = val;
      else if (key == "gb/rs") gb_rs = val;
      else if (key == "gb/kt") gb_kt = val;
      else if (key == "gb/gammay") gb_gammay = val;
      else if (key == "gb/gammares") gb_gammares = val;
      else
        error->all(FLERR, "Unknown pair_coeff dm2 keyword {}: allowed grain-boundary keywords are "
                          "gb/alpha gb/rmax gb/rs gb/kt gb/gammay gb/gammares", key);
    } else
      error->all(FLERR, "Unknown pair_coeff dm2 keyword {}: allowed are ct kt gammay gammares "
                        "mu rs tmelt and gb/alpha gb/rmax gb/rs gb/kt gb/gammay gb/gammares",
                 key);
    once.check(FLERR, lmp, "Pair_coeff dm2", key);
    iarg += 2;
  }
  // a plateau that begins beyond the distance at which the link breaks is never reached
  if (c.rs >= 0.0 && c.rs > c.rmax)
    error->all(FLERR, "Pair_coeff dm2 {} {}: rs {} exceeds rmax {}: rs must satisfy r0 < rs <= "
                      "rmax", arg[0], arg[1], c.rs, c.rmax);
  if (gb_rs >= 0.0 && gb_rs > (gb_rmax >= 0.0 ? gb_rmax : c.rmax))
    error->all(FLERR, "Pair_coeff dm2 {} {}: gb/rs {} exceeds the grain-boundary rmax {}: gb/rs "
                      "must satisfy r0 < gb/rs <= gb/rmax", arg[0], arg[1], gb_rs,
               gb_rmax >= 0.0 ? gb_rmax : c.rmax);

  Coeffs g = c;
  if (gb_alpha >= 0.0) g.alpha = gb_alpha;
  if (gb_rmax >= 0.0) {
    g.rmax = gb_rmax;
    if (gb_rs < 0.0 && c.rs < 0.0) g.rs = -1.0;    // rs follows rmax unless given
  }
  if (gb_rs >= 0.0) g.rs = gb_rs;
  if (gb_kt >= 0.0) g.kt = gb_kt;
  if (gb_gammay >= 0.0) g.gammay = gb_gammay;
  if (gb_gammares >= 0.0) g.gammares = gb_gammares;

  c.limit_damping = g.limit_damping = !damp_full;
  const char *msg = c.setup();
  if (msg) error->all(FLERR, "Pair_coeff dm2 {} {}: {}", arg[0], arg[1], msg);
  msg = g.setup();
  if (msg) error->all(FLERR, "Pair_coeff dm2 {} {} grain-boundary values: {}", arg[0], arg[1], msg);
  const double rmaxall = c.rmax > g.rmax ? c.rmax : g.rmax;
  if (cut_global < rmaxall)
    error->all(FLERR, "Pair_coeff dm2 {} {}: rmax {} exceeds the pair_style cutoff {}", arg[0],
               arg[1], rmaxall, cut_global);
  if (gb_given) gb_used = 1;

  int count = 0;
  for (int i = ilo; i <= ihi; i++) {
    for (int j = MAX(jlo, i); j <= jhi; j++) {
      coeff_table[index(i, j, 0)] = c;
      coeff_table[index(i, j, 1)] = g;
      setflag[i][j] = 1;
      count++;
    }
  }
  if (count == 0) error->all(FLERR, "Incorrect args for pair coefficients");
}

/* ---------------------------------------------------------------------- */

void PairDM2::init_style()
{
  // fix enforce2d on group all keeps a 2D system in its plane (check_planar)
  enforce2d_all = 0;
  for (const auto &fix : modify->get_fix_by_style("^enforce2d"))
    if (fix->igroup == 0) enforce2d_all = 1;

  if (!atom->radius_flag || !atom->rmass_flag || !atom->omega_flag || !atom->torque_flag)
    error->all(FLERR, "Pair style dm2 requires atom attributes radius, rmass, omega and torque "
                      "(atom_style sphere)");
  if (comm->ghost_velocity == 0)
    error->all(FLERR, "Pair style dm2 requires ghost atoms to store velocity: "
                      "use comm_modify vel yes");
  if (gb_used && !atom->molecule_flag)
    error->all(FLERR, "Pair style dm2 grain-boundary (gb/) coefficients need molecule IDs: use "
                      "fix property/atom mol ghost yes, or an atom style with molecule IDs");
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++)
      if (setflag[i][j]) {
        const Coeffs &c = coeff_table[index(i, j, 0)];
        const Coeffs &g = coeff_table[index(i, j, 1)];
        if ((c.tmelt > 0.0 || g.tmelt > 0.0) && !atom->temperature_flag)
          error->all(FLERR, "Pair style dm2 tmelt needs a per-atom temperature: use "
                            "fix property/atom temperature ghost yes (or fix dm2/heat)");
      }
  check_inputs();

  apply_damping_mode();
  fast_table.clear();    // coefficients may have changed: rebuilt at the next compute

  // a plain half list out to the cutoff; every pair in it may keep history
  neighbor->add_request(this, NeighConst::REQ_DEFAULT);

  // the per-pair history: the compact layout while no coefficient set has tangential
  // forces, else the full one. A history made compact (an earlier run in this process)
  // is widened in place when tangential forces are switched on; a restart written with
  // the other layout is converted as it is read (FixDM2History)
  bool central = true;
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++)
      if (setflag[i][j])
        for (int gb = 0; gb < 2; gb++)
          if (!coeff_table[index(i, j, gb)].central_only) central = false;
  const int need = layout_size(domain->dimension, central);
  if (fix_history == nullptr) {
    nhist = need;
    auto cmd = fmt::format("NEIGH_HISTORY_DM2 all DM2_NEIGH_HISTORY {}", nhist);
    fix_history = dynamic_cast<FixDM2History *>(
        modify->replace_fix("NEIGH_HISTORY_DM2_DUMMY", cmd, 1));
    fix_history->pair = this;
    fix_history->use_bit_flag = 0;
  } else {
    fix_history = dynamic_cast<FixDM2History *>(modify->get_fix_by_id("NEIGH_HISTORY_DM2"));
    if (!fix_history) error->all(FLERR, "Could not find pair dm2 fix neigh history ID");
    fix_history->use_bit_flag = 0;
    nhist = fix_history->get_dnum();
    // only a central layout is widened, to the full one of the dimension (never narrowed)
    if (need > nhist) {
      fix_history->widen(need);
      nhist = need;
    }
  }

  check_timestep();
}

/* ----------------------------------------------------------------------
   U''(r) of a coefficient set: the stiffness of the central potential at r
------------------------------------------------------------------------- */

static double stiffness(const Coeffs &c, double r)
{
  const double x = r / c.r0;
  return c.kn / (c.n - c.m) *
      ((c.n + 1.0) * std::pow(x, -(c.n + 2.0)) - (c.m + 1.0) * std::pow(x, -(c.m + 2.0)));
}

/* ----------------------------------------------------------------------
   print the stable time step of the stiffest pair and warn above a safe fraction
   Gershgorin bound on the largest frequency of a lattice of z neighbours:
   omega^2 <= 2 z k / M, with k the largest of U''(r0) and 2.5 kt (rotation),
   and the explicit-damping bound dt <= M / (z cn)
------------------------------------------------------------------------- */

void PairDM2::check_timestep()
{
  double mlocal = BIG;
  for (int i = 0; i < atom->nlocal; i++) mlocal = MIN(mlocal, atom->rmass[i]);
  double mmin;
  MPI_Allreduce(&mlocal, &mmin, 1, MPI_DOUBLE, MPI_MIN, world);
  // the compression check of the run (check_compression): off until set up below
  qwarn_table.assign(coeff_table.size(), INFINITY);
  xcrit_table.assign(coeff_table.size(), 0.0);
  comp_worst = comp_q = 0.0;
  comp_step = -1;
  comp_warned = comp_active = 0;
  dt_mmin = mmin;
  if (mmin >= BIG || mmin <= 0.0) return;

  double kmax = 0.0, cmax = 0.0;
  for (const auto &c : coeff_table) {
    if (c.alpha <= 0.0) continue;
    kmax = MAX(kmax, MAX(c.kn, 2.5 * c.kt));
    cmax = MAX(cmax, MAX(c.cn, c.ct));
  }
  if (kmax <= 0.0) return;
  const double z = (domain->dimension == 2) ? 6.0 : 12.0;
  const double dt_elastic = 2.0 / sqrt(2.0 * z * kmax / mmin);
  const double dt_damp = cmax > 0.0 ? mmin / (z * cmax) : BIG;
  const double dt_crit = MIN(dt_elastic, dt_damp);
  if (comm->me == 0)
    utils::logmesg(lmp,
                   "Pair dm2 stable time step: {:.4g} (elastic {:.4g}, damping {:.4g}); "
                   "time step {:.4g} is {:.3g} of it\n",
                   dt_crit, dt_elastic, dt_damp < BIG ? dt_damp : INFINITY, update->dt,
                   update->dt / dt_crit);
  if (update->dt > SAFE_DT_FRACTION * dt_crit && comm->me == 0)
    error->warning(FLERR, "Pair dm2: time step {:.4g} exceeds {} of the stable bound {:.4g}",
                   update->dt, SAFE_DT_FRACTION, dt_crit);

  // a compressed pair is stiffer: U''(r) grows as r falls below r0. The time step exceeds
  // the safe fraction of the elastic bound 2/sqrt(2 z U''(r)/M) where U''(r) > kcrit; the
  // distance r_crit where U''(r_crit) = kcrit is found once per coefficient set, and the
  // loops note pairs closer than it (r0/r > r0/r_crit = qwarn)
  const double kcrit = mmin * (2.0 * SAFE_DT_FRACTION / update->dt) *
      (2.0 * SAFE_DT_FRACTION / update->dt) / (2.0 * z);
  for (size_t k = 0; k < coeff_table.size(); ++k) {
    const Coeffs &c = coeff_table[k];
    // a set already stiff enough at r0 for a warning above (or none) is not checked again
    if (c.alpha <= 0.0 || MAX(c.kn, 2.5 * c.kt) >= kcrit) continue;
    // U''(x r0) decreases in x: bisection for U''(x r0) = kcrit
    double lo = 0.0, hi = 1.0;
    for (int it = 0; it < 200 && hi - lo > 1.0e-12; ++it) {
      const double x = 0.5 * (lo + hi);
      if (stiffness(c, x * c.r0) > kcrit) lo = x; else hi = x;
    }
    xcrit_table[k] = hi;
    qwarn_table[k] = 1.0 / hi;
    comp_active = 1;
  }
}

bigint PairDM2::update_step() const
{
  return update->ntimestep;
}

/* ----------------------------------------------------------------------
   the compression check: on reneighbouring steps and the last step of a run the largest
   compression beyond r_crit noted by the loops (all ranks) is warned once per run
------------------------------------------------------------------------- */

void PairDM2::check_compression()
{
  struct {
    double value;
    int rank;
  } mine{comp_worst, comm->me}, worst{0.0, 0};
  MPI_Allreduce(&mine, &worst, 1, MPI_DOUBLE_INT, MPI_MAXLOC, world);
  if (worst.value <= 1.0) return;
  double info[3] = {comp_q, (double) comp_set, (double) comp_step};
  MPI_Bcast(info, 3, MPI_DOUBLE, worst.rank, world);
  comp_warned = 1;
  comp_active = 0;
  const double xcrit = xcrit_table[(int) info[1]];
  for (auto &q : qwarn_table) q = INFINITY;
  for (auto &x : xcrit_table) x = 0.0;
  fast_table.clear();    // rebuilt at the next step with the usual rmin
  if (comm->me != 0) return;
  const Coeffs &c = coeff_table[(int) info[1]];
  const double r = c.r0 / info[0];
  const double z = (domain->dimension == 2) ? 6.0 : 12.0;
  const double kloc = MAX(stiffness(c, r), 2.5 * c.kt);
  const double bound = 2.0 / sqrt(2.0 * z * kloc / dt_mmin);
  const double bound0 = 2.0 / sqrt(2.0 * z * MAX(c.kn, 2.5 * c.kt) / dt_mmin);
  error->warning(FLERR,
                 "Pair dm2: at step {} a pair was compressed to r/r0 = {:.4g} (below r_crit/r0 "
                 "= {:.4g}), where the time step {:.4g} exceeds {} of the stable bound {:.4g} "
                 "of the local stiffness U''(r) (the bound at r0 is {:.4g}): the integration "
                 "gains energy there; reduce the time step (warned once per run)",
                 (bigint) info[2], r / c.r0, xcrit, update->dt,
                 SAFE_DT_FRACTION, bound, bound0);
}

/* ----------------------------------------------------------------------
   the checks of every step, after the pair loop
------------------------------------------------------------------------- */

void PairDM2::check_step()
{
  // every step: the sum of the pair forces of the loop (NaN or inf in one stays in it);
  // positions and velocities when a run starts, on reneighbouring steps and at its end
  const bool full = update->setupflag || neighbor->ago == 0 ||
      update->ntimestep >= update->laststep;
  // (a NaN distance or velocity also makes the dissipation of its pair NaN: ediss_cum)
  if (!std::isfinite(fsum_step + ediss_cum) || (full && !state_finite())) report_nonfinite();
  fsum_step = 0.0;
  if (comp_active && !comp_warned && full) check_compression();
}

/* ----------------------------------------------------------------------
   positions and velocities of the owned elements are finite: one pass over the two
   contiguous arrays that vectorizes (an integer or-reduction: a double is inf or NaN
   when its exponent bits are all set, and then adding one to its exponent carries
   into the sign bit)
------------------------------------------------------------------------- */

bool PairDM2::state_finite() const
{
  const int n3 = 3 * atom->nlocal;
  if (n3 == 0) return true;
  constexpr uint64_t EXP = 0x7ff0000000000000ULL, ONE = 0x0010000000000000ULL;
  uint64_t acc = 0;
  for (const double *a : {atom->x[0], atom->v[0]}) {
    for (int k = 0; k < n3; ++k) {
      uint64_t u;
      memcpy(&u, a + k, sizeof(u));
      acc |= (u & EXP) + ONE;
    }
  }
  return (acc >> 63) == 0;
}

void PairDM2::report_nonfinite()
{
  const int nlocal = atom->nlocal;
  double **x = atom->x, **v = atom->v, **f = atom->f;
  auto finite3 = [](const double *a) {
    return std::isfinite(a[0]) && std::isfinite(a[1]) && std::isfinite(a[2]);
  };
  std::string ids, what;
  int nbad = 0;
  bool bx = false, bv = false, bf = false;
  for (int i = 0; i < nlocal; i++) {
    const bool fx = finite3(x[i]), fv = finite3(v[i]), ff = finite3(f[i]);
    if (fx && fv && ff) continue;
    bx |= !fx;
    bv |= !fv;
    bf |= !ff;
    if (nbad < 10) ids += fmt::format(" {}", atom->tag[i]);
    nbad++;
  }
  if (nbad > 10) ids += fmt::format(" ... ({} in all on this rank)", nbad);
  for (const char *w : {bx ? "position" : nullptr, bv ? "velocity" : nullptr,
                        bf ? "force" : nullptr})
    if (w) what += (what.empty() ? " " : ", ") + std::string(w);
  // the likely causes: elements at the same point (r = 0), an element without mass
  std::string cause;
  const int *ilist = list ? list->ilist : nullptr;
  for (int ii = 0; ilist && ii < list->inum && cause.size() < 200; ii++) {
    const int i = ilist[ii];
    for (int jj = 0; jj < list->numneigh[i]; jj++) {
      const int j = list->firstneigh[i][jj] & NEIGHMASK;
      const double dx = x[j][0] - x[i][0], dy = x[j][1] - x[i][1], dz = x[j][2] - x[i][2];
      if (dx * dx + dy * dy + dz * dz == 0.0)
        cause += fmt::format(" elements {} and {} are at the same point (r = 0);", atom->tag[i],
                             atom->tag[j]);
    }
  }
  for (int i = 0; i < nlocal && cause.size() < 400; i++)
    if (!(atom->rmass[i] > 0.0) || !std::isfinite(atom->rmass[i]))
      cause += fmt::format(" element {} has mass {};", atom->tag[i], atom->rmass[i]);
  if (nbad == 0)
    error->one(FLERR,
               "Pair dm2: a non-finite pair force or dissipated energy in the pair loop at step "
               "{}, though the positions, velocities and forces of this rank's elements are "
               "finite (a ghost element's velocity or position?): the run is stopped",
               update->ntimestep);
  error->one(FLERR,
             "Pair dm2: non-finite{} of element(s){} at step {}:{} the run is stopped (two "
             "elements at the same point, a zero mass or an unstable time step make forces, "
             "velocities and positions infinite or NaN)",
             what, ids, update->ntimestep, cause.empty() ? "" : cause);
}

/* ----------------------------------------------------------------------
   input checks of init_style: what the commands cannot check one by one
------------------------------------------------------------------------- */

namespace {
// the moment-of-inertia factor of a fix nve/sphere: 0.5 with the disc option, 0.4 without
struct NVESphereInertia : public FixNVESphere {
  static double of(FixNVESphere *fix) { return fix->*(&NVESphereInertia::inertia); }
};
}    // namespace

void PairDM2::check_inputs()
{
  // the time step
  if (!(update->dt > 0.0) || !std::isfinite(update->dt))
    error->all(FLERR, "Pair style dm2: the time step must be a finite number > 0, got {} "
                      "(timestep command)", update->dt);

  // every element has a finite mass > 0
  if (atom->rmass_flag) {
    tagint bad = MAXTAGINT, badall;
    for (int i = 0; i < atom->nlocal; i++)
      if (!(atom->rmass[i] > 0.0) || !std::isnormal(atom->rmass[i]))
        bad = MIN(bad, atom->tag[i]);
    MPI_Allreduce(&bad, &badall, 1, MPI_LMP_TAGINT, MPI_MIN, world);
    if (badall != MAXTAGINT)
      error->all(FLERR, "Pair style dm2: element {} has a mass that is not a finite normal number "
                        "> 0 (at step {}): every element needs a mass > 0 (set ... mass, or "
                        "density with a diameter > 0)", badall, update->ntimestep);
  }

  // 2D: the elements are discs, integrated by fix nve/sphere disc
  if (domain->dimension == 2)
    for (const auto &fix : modify->get_fix_by_style("^nve/sphere")) {
      auto *nve = dynamic_cast<FixNVESphere *>(fix);
      if (nve && NVESphereInertia::of(nve) != 0.5)
        error->all(FLERR, "Pair style dm2 in 2D: fix {} (nve/sphere) integrates the elements "
                          "as spheres (inertia 0.4 M R^2): add the disc option, fix {} {} "
                          "nve/sphere disc", fix->id, fix->id, group->names[fix->igroup]);
    }

  // the neighbour skin: the default of the unit style may be far off the elements' size
  if (neighbor->skin > 10.0 * cut_global)
    error->all(FLERR, "Pair style dm2: the neighbor skin {} is {:.3g} times the pair cutoff {} "
                      "(the default of units {} is too large for these elements?): set it "
                      "with the neighbor command, e.g. neighbor {:.3g} bin",
               neighbor->skin, neighbor->skin / cut_global, cut_global, update->unit_style,
               0.2 * cut_global);

  // link/init links pairs it would break at once beyond rmax
  const int nt = atom->ntypes;
  if (linkinit_pending && allocated)
    for (int i = 1; i <= nt; i++)
      for (int j = i; j <= nt; j++) {
        if (!setflag[i][j]) continue;
        const Coeffs &c = coeff_table[index(i, j, 0)];
        const Coeffs &g = coeff_table[index(i, j, 1)];
        if (rlink > c.rmax)
          error->all(FLERR, "Pair style dm2 link/init {} exceeds rmax {} of pair_coeff {} {}: "
                            "the pairs it links beyond rmax break at the first step; link/init "
                            "must be <= rmax", rlink, c.rmax, i, j);
        if (gb_used && rlink > g.rmax && comm->me == 0)
          error->warning(FLERR, "Pair style dm2 link/init {} exceeds the grain-boundary rmax {} "
                                "of pair_coeff {} {}: grain-boundary pairs closer than link/init "
                                "but beyond gb/rmax are linked and break at the first step",
                         rlink, g.rmax, i, j);
      }

  // r0 against the contact distance R_i + R_j of the elements of each type pair
  if (atom->radius_flag && allocated) {
    std::vector<double> rlo(nt + 1, BIG), rhi(nt + 1, -BIG), alo(nt + 1), ahi(nt + 1);
    for (int i = 0; i < atom->nlocal; i++) {
      const int t = atom->type[i];
      rlo[t] = MIN(rlo[t], atom->radius[i]);
      rhi[t] = MAX(rhi[t], atom->radius[i]);
    }
    MPI_Allreduce(rlo.data(), alo.data(), nt + 1, MPI_DOUBLE, MPI_MIN, world);
    MPI_Allreduce(rhi.data(), ahi.data(), nt + 1, MPI_DOUBLE, MPI_MAX, world);
    for (int i = 1; i <= nt && comm->me == 0; i++)
      for (int j = i; j <= nt; j++) {
        if (!setflag[i][j] || alo[i] >= BIG || alo[j] >= BIG) continue;
        const double dlo = alo[i] + alo[j], dhi = ahi[i] + ahi[j];
        const double r0 = coeff_table[index(i, j, 0)].r0;
        if (r0 < R0_CONTACT_LO * dlo || r0 > R0_CONTACT_HI * dhi)
          error->warning(FLERR, "Pair style dm2: r0 {} of pair_coeff {} {} is not within {}-{} "
                                "of the contact distance R_i + R_j = {:.4g}{} of the elements "
                                "of types {} and {}: elements at contact are then far from r0 "
                                "(links break or push at the first step); set the diameters "
                                "(set type N diameter) or r0 and rmax to match",
                         r0, i, j, R0_CONTACT_LO, R0_CONTACT_HI, dlo,
                         dhi > dlo ? fmt::format(" to {:.4g}", dhi) : std::string(), i, j);
      }
  }
}

/* ----------------------------------------------------------------------
   the contact/damping setting of pair_style into every coefficient set, where the law
   (dm2_law.cpp) and the inline loop (through the fast table) read it
------------------------------------------------------------------------- */

void PairDM2::apply_damping_mode()
{
  for (auto &c : coeff_table) c.limit_damping = !damp_full;
  fast_table.clear();
}

/* ---------------------------------------------------------------------- */

double PairDM2::init_one(int i, int j)
{
  if (setflag[i][j] == 0)
    error->all(FLERR, "Pair style dm2 has no mixing rule: set pair_coeff {} {} explicitly", i, j);
  coeff_table[index(j, i, 0)] = coeff_table[index(i, j, 0)];
  coeff_table[index(j, i, 1)] = coeff_table[index(i, j, 1)];
  // contact range of unlinked pairs (r0); links are kept out to rmax <= cutoff
  const Coeffs &c = coeff_table[index(i, j, 0)];
  const Coeffs &g = coeff_table[index(i, j, 1)];
  const double rc = MAX(c.r0, g.r0);
  contactsq[j][i] = contactsq[i][j] = rc * rc;
  return cut_global;
}

/* ---------------------------------------------------------------------- */

static constexpr int NCOEFF = 14;

static void pack_coeffs(const Coeffs &c, double *buf)
{
  const double v[NCOEFF] = {c.alpha, c.m,  c.n,        c.r0,  c.rmin, c.rmax, c.cn,
                            c.ct,    c.kt, c.gammay,   c.gammares, c.mu, c.rs, c.tmelt};
  for (int k = 0; k < NCOEFF; ++k) buf[k] = v[k];
}

static void unpack_coeffs(const double *buf, Coeffs &c)
{
  c.alpha = buf[0];
  c.m = buf[1];
  c.n = buf[2];
  c.r0 = buf[3];
  c.rmin = buf[4];
  c.rmax = buf[5];
  c.cn = buf[6];
  c.ct = buf[7];
  c.kt = buf[8];
  c.gammay = buf[9];
  c.gammares = buf[10];
  c.mu = buf[11];
  c.rs = buf[12];
  c.tmelt = buf[13];
  c.setup();
}

void PairDM2::write_restart(FILE *fp)
{
  write_restart_settings(fp);
  double buf[2 * NCOEFF];
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) {
      fwrite(&setflag[i][j], sizeof(int), 1, fp);
      if (setflag[i][j]) {
        pack_coeffs(coeff_table[index(i, j, 0)], buf);
        pack_coeffs(coeff_table[index(i, j, 1)], buf + NCOEFF);
        fwrite(buf, sizeof(double), 2 * NCOEFF, fp);
      }
    }
}

void PairDM2::read_restart(FILE *fp)
{
  read_restart_settings(fp);
  allocate();
  const int me = comm->me;
  double buf[2 * NCOEFF];
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) {
      if (me == 0) utils::sfread(FLERR, &setflag[i][j], sizeof(int), 1, fp, nullptr, error);
      MPI_Bcast(&setflag[i][j], 1, MPI_INT, 0, world);
      if (setflag[i][j]) {
        if (me == 0) utils::sfread(FLERR, buf, sizeof(double), 2 * NCOEFF, fp, nullptr, error);
        MPI_Bcast(buf, 2 * NCOEFF, MPI_DOUBLE, 0, world);
        unpack_coeffs(buf, coeff_table[index(i, j, 0)]);
        unpack_coeffs(buf + NCOEFF, coeff_table[index(i, j, 1)]);
      }
    }
  apply_damping_mode();
}

/* ----------------------------------------------------------------------
   the settings: cutoff, link/init distance, whether the initial links were made, and one int
   that holds gb_used in bit 0, the contact/damping setting in bits 1-2 (1 limited, 2 full)
   and in bit 3 whether the file is a checkpoint, followed then by the cumulative dissipated
   energy, broken links and new links of all ranks.
   Files written before contact/damping existed have 0 there (gb_used was 0 or 1): they are
   read with the default, limited. The layout of the file is otherwise unchanged, so old and
   new files are read alike (LAMMPS' restart sections carry no size to grow them by).
------------------------------------------------------------------------- */

void PairDM2::write_restart_settings(FILE *fp)
{
  fwrite(&cut_global, sizeof(double), 1, fp);
  fwrite(&rlink, sizeof(double), 1, fp);
  const int done = linkinit_done || linkinit_pending ? 1 : 0;
  fwrite(&done, sizeof(int), 1, fp);
  // a checkpoint (written at the end of a step of a run): bit 3, then its cumulative values
  const int checkpoint = update->whichflag && checkpoint_cum_step == update->ntimestep;
  const int flags = (gb_used ? 1 : 0) | ((damp_full ? 2 : 1) << 1) | (checkpoint ? 8 : 0);
  fwrite(&flags, sizeof(int), 1, fp);
  if (checkpoint) fwrite(checkpoint_cum, sizeof(double), 3, fp);
}

void PairDM2::read_restart_settings(FILE *fp)
{
  int flags = 0;
  if (comm->me == 0) {
    utils::sfread(FLERR, &cut_global, sizeof(double), 1, fp, nullptr, error);
    utils::sfread(FLERR, &rlink, sizeof(double), 1, fp, nullptr, error);
    utils::sfread(FLERR, &linkinit_done, sizeof(int), 1, fp, nullptr, error);
    utils::sfread(FLERR, &flags, sizeof(int), 1, fp, nullptr, error);
  }
  MPI_Bcast(&cut_global, 1, MPI_DOUBLE, 0, world);
  MPI_Bcast(&rlink, 1, MPI_DOUBLE, 0, world);
  MPI_Bcast(&linkinit_done, 1, MPI_INT, 0, world);
  MPI_Bcast(&flags, 1, MPI_INT, 0, world);
  if (flags & 8) {
    if (comm->me == 0) utils::sfread(FLERR, checkpoint_cum, sizeof(double), 3, fp, nullptr, error);
    MPI_Bcast(checkpoint_cum, 3, MPI_DOUBLE, 0, world);
    continue_step = update->ntimestep;    // the header (read before) set the step
    continue_cum_pending = 1;
  } else {
    continue_step = -1;
    continue_cum_pending = 0;
  }
  gb_used = flags & 1;
  const int damping = (flags >> 1) & 3;    // 0: written before contact/damping existed
  if (damping > 2) error->all(FLERR, "Pair style dm2: unknown contact/damping in restart file");
  damp_full = damping == 2 ? 1 : 0;
  linkinit_pending = 0;
  apply_damping_mode();
}

/* ----------------------------------------------------------------------
   the history of the partner: tangential displacement reversed, the rest kept
------------------------------------------------------------------------- */

void PairDM2::transfer_history(double *source, double *target, int, int)
{
  const int *slot = layout_slots(nhist);
  for (int k = 0; k < nhist; ++k) target[k] = slot_is_vector(slot[k]) ? -source[k] : source[k];
}

/* ----------------------------------------------------------------------
   force and energy of one pair in its present state, history left unchanged
   fforce: central + normal damping force along del = x_i - x_j, divided by r
   svector: the state of the pair, exactly one of the three is 1
     [0] linked
     [1] touching: unlinked and in contact (r <= r0), the repulsive contact force acts
     [2] open: unlinked and r > r0 (within the cutoff, no interaction)
------------------------------------------------------------------------- */

double PairDM2::single(int i, int j, int itype, int jtype, double rsq, double, double,
                       double &fforce)
{
  fforce = 0.0;
  svector[0] = svector[1] = 0.0;
  svector[2] = 1.0;
  double hist[NHIST] = {}, stored[NHIST] = {};

  // find the stored history of the pair in the half list (either direction)
  bool found = false;
  if (list && fix_history) {
    const int *jlist = list->firstneigh[i];
    for (int jj = 0; jj < list->numneigh[i] && !found; jj++)
      if ((jlist[jj] & NEIGHMASK) == j) {
        for (int k = 0; k < nhist; ++k) stored[k] = fix_history->firstvalue[i][nhist * jj + k];
        found = true;
      }
    if (!found && j < atom->nlocal) {
      jlist = list->firstneigh[j];
      for (int jj = 0; jj < list->numneigh[j] && !found; jj++)
        if ((jlist[jj] & NEIGHMASK) == i) {
          transfer_history(&fix_history->firstvalue[j][nhist * jj], stored, jtype, itype);
          found = true;
        }
    }
  }
  convert_history(stored, nhist, hist, NHIST);

  double **x = atom->x;
  PairState s;
  for (int k = 0; k < 3; ++k) {
    s.del[k] = x[j][k] - x[i][k];
    s.vi[k] = atom->v[i][k];
    s.vj[k] = atom->v[j][k];
    s.wi[k] = atom->omega[i][k];
    s.wj[k] = atom->omega[j][k];
  }
  s.r = sqrt(rsq);
  s.radi = atom->radius[i];
  s.radj = atom->radius[j];
  s.temp = atom->temperature_flag ? 0.5 * (atom->temperature[i] + atom->temperature[j]) : 0.0;
  s.dt = update->dt;
  s.setup = 1;
  const int gb = (atom->molecule_flag && atom->molecule[i] != atom->molecule[j]) ? 1 : 0;

  PairResult out;
  compute_pair(coeff_table[index(itype, jtype, gb)], s, hist, out);
  // the state as the law leaves it: a pair that links at r <= rmin is linked; an unlinked pair
  // is active exactly when r <= r0 of its coefficient set (a link past rmax breaks: open)
  svector[0] = out.linked ? 1.0 : 0.0;
  svector[1] = (!out.linked && out.active) ? 1.0 : 0.0;
  svector[2] = (!out.linked && !out.active) ? 1.0 : 0.0;
  if (!out.active) return 0.0;
  // component of the force on i along n = (x_j - x_i)/r, turned into LAMMPS' fforce
  double fn = 0.0;
  for (int k = 0; k < 3; ++k) fn += out.f[k] * s.del[k];
  fforce = -fn / rsq;
  return out.epot;
}

/* ---------------------------------------------------------------------- */

void *PairDM2::extract(const char *str, int &dim)
{
  dim = 0;
  if (strcmp(str, "cut_global") == 0) return (void *) &cut_global;
  if (strcmp(str, "rlink") == 0) return (void *) &rlink;
  if (strcmp(str, "ediss_cumulative") == 0) return (void *) &ediss_cum;
  // per-atom arrays of the last force computation (length nlocal)
  dim = 1;
  if (strcmp(str, "ediss_atom") == 0) return (void *) ediss_atom;
  if (strcmp(str, "nlink_atom") == 0) return (void *) nlink_atom;
  if (strcmp(str, "heat_atom") == 0) return (void *) heat_atom;
  return nullptr;
}

/* ---------------------------------------------------------------------- */

int PairDM2::pack_reverse_comm(int n, int first, double *buf)
{
  int m = 0;
  const int last = first + n;
  for (int i = first; i < last; i++) {
    if (reverse_peratom) {
      buf[m++] = ediss_atom[i];
      buf[m++] = nlink_atom[i];
      buf[m++] = heat_atom[i];
    }
    if (reverse_stress)
      for (int k = 0; k < 9; ++k) buf[m++] = sigma_atom[i][k];
  }
  return m;
}

void PairDM2::unpack_reverse_comm(int n, int *list, double *buf)
{
  int m = 0;
  for (int i = 0; i < n; i++) {
    const int j = list[i];
    if (reverse_peratom) {
      ediss_atom[j] += buf[m++];
      nlink_atom[j] += buf[m++];
      heat_atom[j] += buf[m++];
    }
    if (reverse_stress)
      for (int k = 0; k < 9; ++k) sigma_atom[j][k] += buf[m++];
  }
}

/* ----------------------------------------------------------------------
   Eq. (13) for fix dm2/heat: heat lambda (T_j - T_i) / r A dt from j into i
   over a linked or contacting pair of elements of the fix's group,
   A = d x 1 (2D), pi d^2 / 4 (3D), d = R_i + R_j
------------------------------------------------------------------------- */

void PairDM2::conduct(int i, int j, int jown, double rinv)
{
  const int *mask = atom->mask;
  if (!(mask[i] & cond_groupbit) || !(mask[j] & cond_groupbit)) return;
  const double *temperature = atom->temperature;
  const double d = atom->radius[i] + atom->radius[j];
  const double area = domain->dimension == 3 ? MY_PI4 * d * d : d;
  const double dq = (cond_lambda * update->dt) * (temperature[j] - temperature[i]) * rinv * area;
  heat_atom[i] += dq;
  if (jown) heat_atom[j] -= dq;
}

/* ----------------------------------------------------------------------
   Eq. (1): A sigma_ab = sum over neighbours k on the +a side of f_b^k - (M/2) a_b
   With a = (sum over all neighbours of f^k) / M (Eq. 2) this is
   sigma_ab = (1/2A) sum_k sign(x_k - x_i)_a f_b^k, and a pair adds the same
   term to both of its elements. A neighbour within 1e-6 r of the section
   plane counts half on each side (sign 0), so that lattice round-off does not
   decide on which side a neighbour lies. A = d x 1 (2D), pi d^2 / 4 (3D).
------------------------------------------------------------------------- */

void PairDM2::tally_stress(int i, int j, int nlocal, int newton_pair, int dim3,
                           const double *del, const double *fij)
{
  const double r = sqrt(del[0] * del[0] + del[1] * del[1] + del[2] * del[2]);
  const double tol = 1.0e-6 * r;
  double sgn[3];
  for (int a = 0; a < 3; ++a) sgn[a] = del[a] > tol ? 1.0 : (del[a] < -tol ? -1.0 : 0.0);
  const double *radius = atom->radius;
  for (int e = 0; e < 2; ++e) {
    const int k = e ? j : i;
    if (e && !(newton_pair || j < nlocal)) break;
    const double d = 2.0 * radius[k];
    const double area = dim3 ? MY_PI4 * d * d : d;
    const double w = 0.5 / area;
    for (int a = 0; a < 3; ++a)
      if (sgn[a] != 0.0)
        for (int b = 0; b < 3; ++b) sigma_atom[k][3 * a + b] += w * sgn[a] * fij[b];
  }
}

/* ---------------------------------------------------------------------- */

double PairDM2::memory_usage()
{
  double bytes = Pair::memory_usage();
  bytes += 3.0 * nmax * sizeof(double);    // ediss_atom, nlink_atom, heat_atom
  if (sigma_atom) bytes += 9.0 * nmax * sizeof(double);
  bytes += (double) coeff_table.size() * sizeof(Coeffs);
  bytes += (double) fast_table.size() * sizeof(FastCoeff);
  bytes += (double) event_list.capacity() * sizeof(BreakEvent);
  return bytes;
}
