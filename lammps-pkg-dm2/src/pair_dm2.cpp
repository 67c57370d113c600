/* ----------------------------------------------------------------------
   DM2 package for LAMMPS: pair_style dm2
   The law of one pair is dm2_law.cpp, made of the kernels of dm2_kernels.h;
   its coefficients are declared in dm2_coeffs.h. This file is the pair
   style: the commands, the loop over the neighbour list (the inline cases of
   dm2_kernels.h where they apply, the general law for every other pair), the
   per-pair state in LAMMPS' neighbour history and restart files. What the
   pairs tally per element is dm2_pair_tally.cpp; the input and time-step
   checks are pair_dm2_checks.cpp.
------------------------------------------------------------------------- */

#include "pair_dm2.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "dm2_args.h"
#include "fix_dummy.h"
#include "fix_dm2_history.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "output.h"
#include "update.h"

#include <cmath>
#include <cstring>
#include <string>

using namespace LAMMPS_NS;
using namespace DM2;

static constexpr int NPVECTOR = 4;

/* ---------------------------------------------------------------------- */

PairDM2::PairDM2(LAMMPS *lmp) : Pair(lmp)
{
  single_enable = 1;
  restartinfo = 1;
  no_virial_fdotr_compute = 1;
  centroidstressflag = CENTROID_NOTAVAIL;
  beyond_contact = 1;                 // links are kept beyond contact distance
  nondefault_history_transfer = 1;    // link flag and plastic values are not negated

  single_extra = 3;    // linked, touching (unlinked, r <= r0), open (unlinked, r > r0)
  svector = new double[single_extra];
  nextra = NPVECTOR;
  pvector = new double[nextra];
  for (int k = 0; k < nextra; ++k) pvector[k] = 0.0;

  tally = new DM2PairTally(lmp);
  comm_reverse = tally->comm_size();

  cut_global = 0.0;
  rlink = 0.0;
  fastpath = 1;
  damp_full = 0;
  contactsq = nullptr;
  linkinit_pending = linkinit_done = 0;
  enforce2d_all = 0;
  gb_used = 0;
  ntp1 = 0;
  ediss_cum = nbreak_cum = nlink_cum = 0.0;
  checkpoint_cum[0] = checkpoint_cum[1] = checkpoint_cum[2] = 0.0;
  checkpoint_cum_step = continue_step = -1;
  continue_cum_pending = 0;
  restart_ncoeff = NCOEFF;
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
  delete tally;
  if (!fix_history)
    modify->delete_fix("NEIGH_HISTORY_DM2_DUMMY");
  else
    modify->delete_fix("NEIGH_HISTORY_DM2");
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
    memory->destroy(contactsq);
  }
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

/* ----------------------------------------------------------------------
   requests of the styles that consume the per-element tallies
------------------------------------------------------------------------- */

void PairDM2::request_peratom(int flag)
{
  tally->peratom_wanted |= flag;
}

void PairDM2::request_stress(int flag)
{
  tally->stress_wanted = flag;
}

void PairDM2::request_conduction(double lambda, int groupbit)
{
  tally->lambda = lambda;
  tally->conduct_groupbit = groupbit;
}

void PairDM2::record_events(int flag)
{
  tally->breaks_wanted = flag;
}

std::vector<DM2BreakEvent> &PairDM2::events()
{
  return tally->break_events;
}

/* ---------------------------------------------------------------------- */

void PairDM2::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);
  tally->grow(atom->nmax);

  // the 2D layouts keep no z components: a 2D system must stay in its plane. With fix
  // enforce2d on every element it stays there once it is: checked when the run starts
  // and when ghosts are made anew (reneighbouring), else every step
  if (domain->dimension == 2 && (!enforce2d_all || update->setupflag || neighbor->ago == 0))
    check_planar();
  // Eq. (1) on the steps a per-atom virial is tallied (a dump or compute asked)
  const int nall = atom->nlocal + atom->nghost;
  tally->begin_step(force->newton_pair ? nall : atom->nlocal, vflag_atom);

  if (setup_mode() == SETUP_CONTINUE && continue_cum_pending) {
    // the cumulative values of the checkpoint, held by rank 0 (compute pair sums the ranks)
    const int me0 = comm->me == 0;
    ediss_cum = me0 ? checkpoint_cum[0] : 0.0;
    nbreak_cum = me0 ? checkpoint_cum[1] : 0.0;
    nlink_cum = me0 ? checkpoint_cum[2] : 0.0;
    continue_cum_pending = 0;
  }
  if (!update->setupflag) continue_step = -1;    // a step was made: nothing to continue

  // the setup of a run (and the initial links) through the general law for every pair;
  // the steps of a run through the loop with the inline cases
  LoopSums sums;
  if (!fastpath || update->setupflag || linkinit_pending) eval_general(sums);
  else if (nhist == NHIST_CENTRAL_2D) dispatch<NHIST_CENTRAL_2D>(sums);
  else if (nhist == NHIST_2D) dispatch<NHIST_2D>(sums);
  else if (nhist == NHIST_CENTRAL) dispatch<NHIST_CENTRAL>(sums);
  else dispatch<NHIST>(sums);
  ediss_cum += sums.dissipated;

  if (force->newton_pair && tally->any()) comm->reverse_comm(this);
  if (tally->step.stress) tally->stress_step = update->ntimestep;
  if (linkinit_pending) {
    linkinit_pending = 0;
    linkinit_done = 1;
  }

  pvector[0] = ediss_cum;
  pvector[1] = nbreak_cum;
  pvector[2] = nlink_cum;
  // the links now are counted on the steps energy is tallied, the steps compute pair
  // reads pvector on (the cumulative values are kept up to date every step)
  if (evflag) pvector[3] = sums.links;
  check_step(sums.force);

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

/* ----------------------------------------------------------------------
   the pair loop. A pair whose coefficient set has an inline case (Coeffs::loop_case,
   from the declarations of dm2_coeffs.h) and that stays inside that case's state is
   done by the case's kernel (dm2_kernels.h); every other pair goes through the general
   law (pair_general()). Both give the same results to round-off
   (tests/cpp/test_dm2_fastpath.cpp, bench/forcecheck.py). The loop is compiled for each
   history layout: a central layout has only the central case, a full one only the link
   case; a planar (2D) layout leaves the z components out.
------------------------------------------------------------------------- */

template <int HistSize> void PairDM2::dispatch(LoopSums &sums)
{
  const bool t = tally->any();
  if (evflag) {
    if (force->newton_pair) t ? eval<1, 1, HistSize, 1>(sums) : eval<1, 1, HistSize, 0>(sums);
    else t ? eval<1, 0, HistSize, 1>(sums) : eval<1, 0, HistSize, 0>(sums);
  } else {
    if (force->newton_pair) t ? eval<0, 1, HistSize, 1>(sums) : eval<0, 1, HistSize, 0>(sums);
    else t ? eval<0, 0, HistSize, 1>(sums) : eval<0, 0, HistSize, 0>(sums);
  }
}

template <int EVFLAG, int NEWTON_PAIR, int HistSize, int TALLY>
void PairDM2::eval(LoopSums &sums)
{
  using S = Slots<HistSize>;
  constexpr bool Planar = S::planar;
  using V = Vec<Planar>;
  using A = Axial<Planar>;
  // the history of an element a few ahead is fetched into the cache while this one is
  // done: it is read and written in list order, but from pages the hardware prefetcher
  // does not follow across
  constexpr int PREFETCH_AHEAD = 4;

  double **x = atom->x, **v = atom->v, **f = atom->f;
  double **omega = atom->omega, **torque = atom->torque;
  const double *radius = atom->radius;
  const double *temperature = atom->temperature;    // read only where tmelt > 0
  // molecule IDs only matter when grain-boundary coefficients differ from the interior's
  const tagint *mol = (atom->molecule_flag && gb_used) ? atom->molecule : nullptr;
  const int *type = atom->type;
  const int nlocal = atom->nlocal;
  const double dt = update->dt;
  const bool need_energy = EVFLAG && eflag_either;
  const int inum = list->inum;
  const int *ilist = list->ilist, *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh, **firsttouch = fix_history->firstflag;
  double **firsthist = fix_history->firstvalue;
  LoopSums loop;

  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    if (ii + PREFETCH_AHEAD < inum) {
      const int ia = ilist[ii + PREFETCH_AHEAD];
      const char *h = reinterpret_cast<const char *>(firsthist[ia]);
      const int bytes = numneigh[ia] * HistSize * (int) sizeof(double);
      for (int b = 0; b < bytes; b += 64) __builtin_prefetch(h + b, 1, 3);
    }
    const V xi = V::load(x[i]), vi = V::load(v[i]);
    const A wi = A::load(omega[i]);
    const Coeffs *coeff_row = &coeff_table[index(type[i], 0, 0)];
    const double *contact_sq = contactsq[type[i]];
    const tagint mol_i = mol ? mol[i] : 0;
    const int *jlist = firstneigh[i];
    int *touch = firsttouch[i];
    double *hist_i = firsthist[i];
    V fi{0.0, 0.0, 0.0};
    A ti{0.0, 0.0, 0.0};
    DM2PairTally::ElementSums si;
    if (TALLY) si = tally->element(i);

    for (int jj = 0; jj < numneigh[i]; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      double *hist = hist_i + HistSize * jj;
      const V del = V::load(x[j]) - xi;
      const double rsq = dot(del, del);
      const int jtype = type[j];
      // pairs that neither are linked nor touch cannot interact beyond r0
      if (!touch[jj] && hist[S::link] == 0.0 && rsq > contact_sq[jtype]) continue;

      const int gb = (mol && mol_i != mol[j]) ? 1 : 0;
      const Coeffs &c = coeff_row[2 * jtype + gb];
      const bool linked = hist[S::link] > 0.5;
      auto temperature_ij = [&] { return pair_temperature(temperature[i], temperature[j]); };
      InlineResult<Planar> res;
      bool done = false;
      if (S::central ? c.loop_case == LOOP_CENTRAL : (c.loop_case == LOOP_LINK && linked)) {
        // the square root and the reciprocal of r^2 run side by side; 1/r = r / r^2 needs
        // no second division after the root
        const double r = sqrt(rsq);
        const double rinv = r * (1.0 / rsq);
        if constexpr (S::central)
          done = central_case<S>(c, linked, del, r, rinv, V::load(v[j]) - vi, dt, need_energy,
                                 temperature_ij, hist, res);
        else
          done = link_case<S>(c, del, r, rinv, V::load(v[j]) - vi, wi, A::load(omega[j]),
                              radius[i], radius[j], dt, need_energy, temperature_ij, hist, res);
      }
      if (done) {
        if (!touch[jj]) touch[jj] = 1;
        const bool j_owned = NEWTON_PAIR || j < nlocal;
        fi += res.f;
        if (j_owned) res.f.subtract_from(f[j]);
        if constexpr (!S::central) {
          ti += res.qi * res.n_cross_ftan;
          if (j_owned) (res.qj * res.n_cross_ftan).add_to(torque[j]);
        }
        tally_pair<EVFLAG, NEWTON_PAIR, TALLY>(si, loop, i, j, j_owned, linked, res.ediss,
                                               res.rinv, res.epot, del, res.f);
        continue;
      }

      const PairRef p{i, j, gb, rsq, {del.x, del.y, del.z}};
      double fpair[3];
      if (pair_general(p, coeff_table[index(type[i], jtype, gb)], hist, touch[jj], fpair, loop))
        fi += V::load(fpair);
    }
    fi.add_to(f[i]);
    // check_step: a non-finite pair force on i makes fi.x NaN or inf (an infinite f along
    // y gives NaN in x: 0 x inf), and it stays in the sum
    loop.force += fi.x;
    if constexpr (!S::central) ti.add_to(torque[i]);
    if (TALLY) tally->add_element(i, si);
  }
  sums.dissipated += loop.dissipated;
  sums.links += loop.links;
  sums.force += loop.force;
}

/* ----------------------------------------------------------------------
   what a pair tallies besides its force: dissipation and links of the step, the
   per-element tallies, energy and virial
------------------------------------------------------------------------- */

template <int EVFLAG, int NEWTON_PAIR, int TALLY, bool Planar>
inline void PairDM2::tally_pair(DM2PairTally::ElementSums &si, LoopSums &sums, int i, int j,
                                bool j_owned, bool linked, double ediss, double rinv,
                                double epot, const Vec<Planar> &del, const Vec<Planar> &f)
{
  // a pair with a ghost partner is computed on both ranks with newton off: half each
  const double share = j_owned ? 1.0 : 0.5;
  sums.dissipated += share * ediss;
  if (EVFLAG && linked) sums.links += share;    // read on energy steps only
  if (TALLY) tally->add_pair(si, i, j, j_owned, linked, ediss, rinv);
  if (EVFLAG)
    ev_tally_xyz(i, j, atom->nlocal, NEWTON_PAIR, epot, 0.0, f.x, f.y, f.z, -del.x, -del.y,
                 -del.z);
  if (TALLY && tally->step.stress) {
    const double d[3] = {del.x, del.y, del.z}, fij[3] = {f.x, f.y, f.z};
    tally->add_stress(i, j, j_owned, d, fij);
  }
}

/* ----------------------------------------------------------------------
   every pair through the general law: the setup of a run, the initial links
   (link/init), fastpath no
------------------------------------------------------------------------- */

void PairDM2::eval_general(LoopSums &sums)
{
  double **x = atom->x;
  double **f = atom->f;
  const int *type = atom->type;
  const tagint *mol = atom->molecule_flag ? atom->molecule : nullptr;
  const int *ilist = list->ilist, *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh, **firsttouch = fix_history->firstflag;
  double **firsthist = fix_history->firstvalue;
  const double rlinksq = rlink * rlink;

  for (int ii = 0; ii < list->inum; ii++) {
    const int i = ilist[ii];
    const int *jlist = firstneigh[i];
    int *touch = firsttouch[i];
    for (int jj = 0; jj < numneigh[i]; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      double *hist = &firsthist[i][nhist * jj];
      PairRef p{i, j, (mol && mol[i] != mol[j]) ? 1 : 0, 0.0,
                {x[j][0] - x[i][0], x[j][1] - x[i][1], x[j][2] - x[i][2]}};
      p.rsq = p.del[0] * p.del[0] + p.del[1] * p.del[1] + p.del[2] * p.del[2];
      if (linkinit_pending && !touch[jj] && p.rsq < rlinksq) hist[H_LINK] = 1.0;
      if (!touch[jj] && hist[H_LINK] == 0.0 && p.rsq > contactsq[type[i]][type[j]]) continue;
      double fi[3];
      if (pair_general(p, coeff_table[index(type[i], type[j], p.gb)], hist, touch[jj], fi,
                       sums)) {
        f[i][0] += fi[0];
        f[i][1] += fi[1];
        f[i][2] += fi[2];
        sums.force += fi[0];    // for check_step
      }
    }
  }
}

/* ----------------------------------------------------------------------
   the state of pair i-j for the law: geometry, velocities, spins, mean temperature
------------------------------------------------------------------------- */

void PairDM2::pair_state(int i, int j, double rsq, const double *del, PairState &s) const
{
  for (int k = 0; k < 3; ++k) {
    s.del[k] = del[k];
    s.vi[k] = atom->v[i][k];
    s.vj[k] = atom->v[j][k];
    s.wi[k] = atom->omega[i][k];
    s.wj[k] = atom->omega[j][k];
  }
  s.r = sqrt(rsq);
  s.radi = atom->radius[i];
  s.radj = atom->radius[j];
  s.temp = atom->temperature_flag ? pair_temperature(atom->temperature[i], atom->temperature[j])
                                  : 0.0;
  s.dt = update->dt;
}

/* ----------------------------------------------------------------------
   one pair through the general law (dm2_law.cpp): every state transition,
   tangential forces, the setup of a run. Tallies everything but the force on
   i, which it returns in fi (return value 1 if the pair exerts a force)
------------------------------------------------------------------------- */

int PairDM2::pair_general(const PairRef &p, const Coeffs &c, double *hist, int &touch,
                          double *fi, LoopSums &sums)
{
  const int i = p.i, j = p.j;
  PairState s;
  pair_state(i, j, p.rsq, p.del, s);
  s.setup = setup_mode();
  s.need_energy = eflag_either;
  const int set = (int) (&c - coeff_table.data());
  if (set < (int) qwarn_table.size() && c.r0 > qwarn_table[set] * s.r)
    note_compression(c.r0 / s.r, set);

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

  const bool j_owned = force->newton_pair || j < atom->nlocal;
  const double share = j_owned ? 1.0 : 0.5;
  if (out.event == EV_LINK) {
    nlink_cum += share;
  } else if (out.event) {
    nbreak_cum += share;
    tally->add_break(i, j, j_owned, out.event, p.del);
  }
  sums.dissipated += share * out.ediss;
  if (out.linked) sums.links += share;
  if (tally->any()) {
    // a pair that no longer interacts conducts nothing (rinv 0)
    DM2PairTally::ElementSums si = tally->element(i);
    tally->add_pair(si, i, j, j_owned, out.linked, out.ediss, out.active ? 1.0 / s.r : 0.0);
    tally->add_element(i, si);
  }
  if (!out.active) return 0;

  double **f = atom->f;
  double **torque = atom->torque;
  fi[0] = out.f[0];
  fi[1] = out.f[1];
  fi[2] = out.f[2];
  if (j_owned) {
    f[j][0] -= out.f[0];
    f[j][1] -= out.f[1];
    f[j][2] -= out.f[2];
  }
  if (out.has_torque) {
    torque[i][0] += out.ti[0];
    torque[i][1] += out.ti[1];
    torque[i][2] += out.ti[2];
    if (j_owned) {
      torque[j][0] += out.tj[0];
      torque[j][1] += out.tj[1];
      torque[j][2] += out.tj[2];
    }
  }
  if (evflag)
    ev_tally_xyz(i, j, atom->nlocal, force->newton_pair, out.epot, 0.0, out.f[0], out.f[1],
                 out.f[2], -s.del[0], -s.del[1], -s.del[2]);
  if (tally->step.stress) tally->add_stress(i, j, j_owned, s.del, out.f);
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
   the positional coefficients and the keywords as declared in dm2_coeffs.h
------------------------------------------------------------------------- */

namespace {
// the coefficient of a keyword of DM2_COEFFICIENTS (-1: none)
int coefficient_of(const std::string &keyword)
{
  for (int k = 0; k < NCOEFF; ++k)
    if (keyword == COEFF_SPECS[k].keyword) return k;
  return -1;
}
// the keywords of the coefficients with all of the flags `with` and none of `without`
std::string keywords(int with, int without, const char *prefix)
{
  std::string list;
  for (const auto &spec : COEFF_SPECS)
    if ((spec.flags & with) == with && !(spec.flags & without))
      list += (list.empty() ? "" : " ") + std::string(prefix) + spec.keyword;
  return list;
}
}    // namespace

void PairDM2::coeff(int narg, char **arg)
{
  int npositional = 0;
  for (const auto &spec : COEFF_SPECS)
    if (spec.flags & POSITIONAL) npositional++;
  if (narg < 2 + npositional) utils::missing_cmd_args(FLERR, "pair_coeff dm2", error);
  if (!allocated) allocate();

  int ilo, ihi, jlo, jhi;
  utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
  utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);

  // the positional coefficients: finite numbers (their ranges are checked by Coeffs::setup)
  Coeffs c;
  int iarg = 2;
  for (int k = 0; k < NCOEFF; ++k)
    if (COEFF_SPECS[k].flags & POSITIONAL)
      c.value(k) = DM2Args::number(FLERR, lmp, "Pair_coeff dm2", COEFF_SPECS[k].keyword,
                                   arg[iarg++]);

  // keywords and grain-boundary values (gb/<keyword>; not given: as the interior)
  std::vector<double> gb_value(NCOEFF, 0.0);
  std::vector<bool> gb_given(NCOEFF, false);
  DM2Args::Once once;
  while (iarg < narg) {
    const std::string key = arg[iarg];
    if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "pair_coeff dm2 " + key, error);
    const double val = DM2Args::number(FLERR, lmp, "Pair_coeff dm2", key, arg[iarg + 1]);
    if (val < 0.0)
      error->all(FLERR, "Pair_coeff dm2 {} must be >= 0, got {}", key, arg[iarg + 1]);
    if (key.compare(0, 3, "gb/") == 0) {
      const int k = coefficient_of(key.substr(3));
      if (k < 0 || !(COEFF_SPECS[k].flags & GB))
        error->all(FLERR, "Unknown pair_coeff dm2 keyword {}: allowed grain-boundary keywords "
                          "are {}", key, keywords(GB, 0, "gb/"));
      gb_value[k] = val;
      gb_given[k] = true;
    } else {
      const int k = coefficient_of(key);
      if (k < 0 || (COEFF_SPECS[k].flags & POSITIONAL))
        error->all(FLERR, "Unknown pair_coeff dm2 keyword {}: allowed are {} and {}", key,
                   keywords(0, POSITIONAL, ""), keywords(GB, 0, "gb/"));
      c.value(k) = val;
    }
    once.check(FLERR, lmp, "Pair_coeff dm2", key);
    iarg += 2;
  }
  // a plateau that begins beyond the distance at which the link breaks is never reached
  if (c.rs >= 0.0 && c.rs > c.rmax)
    error->all(FLERR, "Pair_coeff dm2 {} {}: rs {} exceeds rmax {}: rs must satisfy r0 < rs <= "
                      "rmax", arg[0], arg[1], c.rs, c.rmax);
  const double gb_rmax = gb_given[K_rmax] ? gb_value[K_rmax] : c.rmax;
  if (gb_given[K_rs] && gb_value[K_rs] > gb_rmax)
    error->all(FLERR, "Pair_coeff dm2 {} {}: gb/rs {} exceeds the grain-boundary rmax {}: gb/rs "
                      "must satisfy r0 < gb/rs <= gb/rmax", arg[0], arg[1], gb_value[K_rs],
               gb_rmax);

  // (an rs not given is -1 until setup(): the grain-boundary rs then follows gb/rmax)
  Coeffs g = c;
  for (int k = 0; k < NCOEFF; ++k)
    if (gb_given[k]) g.value(k) = gb_value[k];

  c.limit_damping = g.limit_damping = !damp_full;
  const char *msg = c.setup();
  if (msg) error->all(FLERR, "Pair_coeff dm2 {} {}: {}", arg[0], arg[1], msg);
  msg = g.setup();
  if (msg) error->all(FLERR, "Pair_coeff dm2 {} {} grain-boundary values: {}", arg[0], arg[1], msg);
  const double rmaxall = c.rmax > g.rmax ? c.rmax : g.rmax;
  if (cut_global < rmaxall)
    error->all(FLERR, "Pair_coeff dm2 {} {}: rmax {} exceeds the pair_style cutoff {}", arg[0],
               arg[1], rmaxall, cut_global);
  for (int k = 0; k < NCOEFF; ++k)
    if (gb_given[k]) gb_used = 1;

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
   the contact/damping setting of pair_style into every coefficient set, where the law
   (dm2_law.cpp) and the inline cases (dm2_kernels.h) read it
------------------------------------------------------------------------- */

void PairDM2::apply_damping_mode()
{
  for (auto &c : coeff_table) c.limit_damping = !damp_full;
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

/* ----------------------------------------------------------------------
   the coefficients of every type pair, interior and grain boundary, in the order
   of DM2_COEFFICIENTS; the count is in the settings (files without it hold the
   first NCOEFF_LEGACY)
------------------------------------------------------------------------- */

void PairDM2::write_restart(FILE *fp)
{
  write_restart_settings(fp);
  double buf[2 * NCOEFF];
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) {
      fwrite(&setflag[i][j], sizeof(int), 1, fp);
      if (setflag[i][j]) {
        for (int gb = 0; gb < 2; gb++)
          for (int k = 0; k < NCOEFF; ++k)
            buf[gb * NCOEFF + k] = coeff_table[index(i, j, gb)].value(k);
        fwrite(buf, sizeof(double), 2 * NCOEFF, fp);
      }
    }
}

void PairDM2::read_restart(FILE *fp)
{
  read_restart_settings(fp);
  allocate();
  const int me = comm->me;
  std::vector<double> buf(2 * restart_ncoeff);
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) {
      if (me == 0) utils::sfread(FLERR, &setflag[i][j], sizeof(int), 1, fp, nullptr, error);
      MPI_Bcast(&setflag[i][j], 1, MPI_INT, 0, world);
      if (setflag[i][j]) {
        if (me == 0)
          utils::sfread(FLERR, buf.data(), sizeof(double), buf.size(), fp, nullptr, error);
        MPI_Bcast(buf.data(), (int) buf.size(), MPI_DOUBLE, 0, world);
        for (int gb = 0; gb < 2; gb++) {
          Coeffs &c = coeff_table[index(i, j, gb)];
          c = Coeffs();    // coefficients the file does not hold keep their defaults
          for (int k = 0; k < restart_ncoeff && k < NCOEFF; ++k)
            c.value(k) = buf[gb * restart_ncoeff + k];
          c.setup();
        }
      }
    }
  apply_damping_mode();
}

/* ----------------------------------------------------------------------
   the settings: cutoff, link/init distance, whether the initial links were made, and one int
   that holds gb_used in bit 0, the contact/damping setting in bits 1-2 (1 limited, 2 full)
   and in bit 3 whether the file is a checkpoint, followed then by the cumulative dissipated
   energy, broken links and new links of all ranks; bit 4 says that the number of
   coefficients per set follows (else it is NCOEFF_LEGACY).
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
  const int flags =
      (gb_used ? 1 : 0) | ((damp_full ? 2 : 1) << 1) | (checkpoint ? 8 : 0) | 16;
  fwrite(&flags, sizeof(int), 1, fp);
  if (checkpoint) fwrite(checkpoint_cum, sizeof(double), 3, fp);
  fwrite(&NCOEFF, sizeof(int), 1, fp);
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
  restart_ncoeff = NCOEFF_LEGACY;
  if (flags & 16) {
    if (comm->me == 0) utils::sfread(FLERR, &restart_ncoeff, sizeof(int), 1, fp, nullptr, error);
    MPI_Bcast(&restart_ncoeff, 1, MPI_INT, 0, world);
    if (restart_ncoeff < 1 || restart_ncoeff > 1000)
      error->all(FLERR, "Pair style dm2: the restart file holds {} coefficients per set: not a "
                        "pair dm2 restart section", restart_ncoeff);
    if (restart_ncoeff > NCOEFF && comm->me == 0)
      error->warning(FLERR, "Pair style dm2: the restart file holds {} coefficients per set, "
                            "this version knows {}: the others (written by a later version) "
                            "are ignored", restart_ncoeff, NCOEFF);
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
  const double del[3] = {x[j][0] - x[i][0], x[j][1] - x[i][1], x[j][2] - x[i][2]};
  PairState s;
  pair_state(i, j, rsq, del, s);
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
  if (strcmp(str, "ediss_atom") == 0) return (void *) tally->dissipated;
  if (strcmp(str, "nlink_atom") == 0) return (void *) tally->links;
  if (strcmp(str, "heat_atom") == 0) return (void *) tally->heat;
  return nullptr;
}

/* ---------------------------------------------------------------------- */

int PairDM2::pack_reverse_comm(int n, int first, double *buf)
{
  return tally->pack_reverse(n, first, buf);
}

void PairDM2::unpack_reverse_comm(int n, int *list, double *buf)
{
  tally->unpack_reverse(n, list, buf);
}

/* ---------------------------------------------------------------------- */

double PairDM2::memory_usage()
{
  double bytes = Pair::memory_usage();
  bytes += tally->memory_usage();
  bytes += (double) coeff_table.size() * sizeof(Coeffs);
  return bytes;
}
