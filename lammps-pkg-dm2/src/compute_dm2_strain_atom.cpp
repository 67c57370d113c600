/* ----------------------------------------------------------------------
   DM2 package for LAMMPS: compute dm2/strain/atom

   For each interacting pair (linked or in contact) m-k, with n the unit
   vector from m to k, L their distance and v_s the relative velocity of k
   with respect to m at the contact point (Eq. 6, rotation included), the
   strain increment of Eq. (3) over one step is
     de_ab = (1/2) (du_a n_b + du_b n_a) / L,  du = v_s dt,
   averaged over the l interacting neighbours of the element (Eq. 4). This
   compute outputs the rate de/dt (1/time) and, from the antisymmetric part
   of the same average, the rotation rate w_ab = (1/2)(v_a n_b - v_b n_a)/L.
   Columns, 2D: exx eyy exy wxy; 3D: exx eyy ezz exy exz eyz wxy wxz wyz.
   Elements with no interacting neighbour get 0.
   With fabric yes the average is multiplied by the inverse of the fabric
   tensor <n (x) n>, which turns it into the least-squares velocity gradient
   (Eq. 4 as published gives half the strain rate of a uniform deformation
   in an isotropic 2D neighbourhood, where <n (x) n> = I/2, and a third in 3D).
------------------------------------------------------------------------- */

#include "compute_dm2_strain_atom.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "dm2_args.h"
#include "error.h"
#include "fix_neigh_history.h"
#include "force.h"
#include "memory.h"
#include "neigh_list.h"
#include "fix_dm2_history.h"
#include "pair_dm2.h"
#include "update.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;

static constexpr int NSUM = 16;    // 3 x 3 gradient sum, count, 6 of the fabric n (x) n

ComputeDM2StrainAtom::ComputeDM2StrainAtom(LAMMPS *lmp, int narg, char **arg) :
    Compute(lmp, narg, arg), nmax(0), dim3(0), sum(nullptr), values(nullptr), pair(nullptr)
{
  dim3 = domain->dimension == 3;
  fabric = 0;
  DM2Args::Once once;
  int iarg = 3;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "fabric") == 0) {
      once.check(FLERR, lmp, "Compute dm2/strain/atom", arg[iarg]);
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "compute dm2/strain/atom fabric", error);
      fabric = utils::logical(FLERR, arg[iarg + 1], false, lmp);
      iarg += 2;
    } else {
      error->all(FLERR, "Unknown compute dm2/strain/atom keyword {}: allowed is fabric", arg[iarg]);
    }
  }
  peratom_flag = 1;
  size_peratom_cols = dim3 ? 9 : 4;
  comm_forward = 6;
  comm_reverse = NSUM;
}

ComputeDM2StrainAtom::~ComputeDM2StrainAtom()
{
  memory->destroy(sum);
  memory->destroy(values);
}

void ComputeDM2StrainAtom::init()
{
  pair = dynamic_cast<PairDM2 *>(force->pair_match("dm2", 1, 0));
  if (!pair) error->all(FLERR, "Compute dm2/strain/atom requires pair style dm2");
}

void ComputeDM2StrainAtom::compute_peratom()
{
  invoked_peratom = update->ntimestep;
  if (atom->nmax > nmax) {
    memory->destroy(sum);
    memory->destroy(values);
    nmax = atom->nmax;
    memory->create(sum, nmax, NSUM, "dm2/strain/atom:sum");
    memory->create(values, nmax, size_peratom_cols, "dm2/strain/atom:values");
    array_atom = values;
  }
  // ghost velocities and spins as they are now (end of the step)
  comm->forward_comm(this);

  double **x = atom->x, **v = atom->v, **omega = atom->omega;
  double *radius = atom->radius;
  const int nlocal = atom->nlocal;
  const int newton_pair = force->newton_pair;
  const int nclear = newton_pair ? nlocal + atom->nghost : nlocal;
  for (int i = 0; i < nclear; i++)
    for (int k = 0; k < NSUM; ++k) sum[i][k] = 0.0;

  NeighList *list = pair->list;
  int **firsttouch = pair->history_fix()->firstflag;
  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    const int *jlist = list->firstneigh[i];
    const int *touch = firsttouch[i];
    for (int jj = 0; jj < list->numneigh[i]; jj++) {
      if (!touch[jj]) continue;
      const int j = jlist[jj] & NEIGHMASK;
      using V3 = DM2::Vec<false>;
      using A3 = DM2::Axial<false>;
      const V3 del = V3::load(x[j]) - V3::load(x[i]);
      const double r = sqrt(dot(del, del));
      const V3 nv = (1.0 / r) * del;
      const double qi = DM2::contact_arm(r, radius[i], radius[j]);
      const V3 vc = DM2::contact_velocity(V3::load(v[j]) - V3::load(v[i]), A3::load(omega[i]),
                                          A3::load(omega[j]), qi, r - qi, nv);
      const double n[3] = {nv.x, nv.y, nv.z}, vs[3] = {vc.x, vc.y, vc.z};
      // the pair adds the same v_s (x) n / L to both elements (both signs flip for k)
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) {
          const double g = vs[a] * n[b] / r;
          sum[i][3 * a + b] += g;
          if (newton_pair || j < nlocal) sum[j][3 * a + b] += g;
        }
      const double nn[6] = {n[0] * n[0], n[1] * n[1], n[2] * n[2],
                            n[0] * n[1], n[0] * n[2], n[1] * n[2]};
      sum[i][9] += 1.0;
      for (int k = 0; k < 6; ++k) sum[i][10 + k] += nn[k];
      if (newton_pair || j < nlocal) {
        sum[j][9] += 1.0;
        for (int k = 0; k < 6; ++k) sum[j][10 + k] += nn[k];
      }
    }
  }
  if (newton_pair) comm->reverse_comm(this);

  const int *mask = atom->mask;
  for (int i = 0; i < nlocal; i++) {
    double *out = values[i];
    for (int k = 0; k < size_peratom_cols; ++k) out[k] = 0.0;
    if (!(mask[i] & groupbit) || sum[i][9] == 0.0) continue;
    const double l = sum[i][9];
    double grad[3][3];
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) grad[a][b] = sum[i][3 * a + b] / l;
    if (fabric && !fabric_inverse(sum[i], l, grad)) continue;
    auto g = [&](int a, int b) { return grad[a][b]; };
    auto e = [&](int a, int b) { return 0.5 * (g(a, b) + g(b, a)); };
    auto rot = [&](int a, int b) { return 0.5 * (g(a, b) - g(b, a)); };
    if (dim3) {
      out[0] = e(0, 0);
      out[1] = e(1, 1);
      out[2] = e(2, 2);
      out[3] = e(0, 1);
      out[4] = e(0, 2);
      out[5] = e(1, 2);
      out[6] = rot(0, 1);
      out[7] = rot(0, 2);
      out[8] = rot(1, 2);
    } else {
      out[0] = e(0, 0);
      out[1] = e(1, 1);
      out[2] = e(0, 1);
      out[3] = rot(0, 1);
    }
  }
}

/* ----------------------------------------------------------------------
   fabric yes: grad <- grad N^-1 with N = <n (x) n>, the least-squares velocity
   gradient of the neighbourhood (exact for a uniform deformation); returns 0
   when N is singular (fewer than dimension independent neighbour directions)
------------------------------------------------------------------------- */

int ComputeDM2StrainAtom::fabric_inverse(const double *s, double l, double grad[3][3]) const
{
  double N[3][3] = {{s[10] / l, s[13] / l, s[14] / l},
                    {s[13] / l, s[11] / l, s[15] / l},
                    {s[14] / l, s[15] / l, s[12] / l}};
  double inv[3][3] = {{0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}};
  if (!dim3) {
    const double det = N[0][0] * N[1][1] - N[0][1] * N[1][0];
    if (fabs(det) < 1.0e-8) return 0;
    inv[0][0] = N[1][1] / det;
    inv[1][1] = N[0][0] / det;
    inv[0][1] = -N[0][1] / det;
    inv[1][0] = -N[1][0] / det;
  } else {
    const double det = N[0][0] * (N[1][1] * N[2][2] - N[1][2] * N[2][1]) -
        N[0][1] * (N[1][0] * N[2][2] - N[1][2] * N[2][0]) +
        N[0][2] * (N[1][0] * N[2][1] - N[1][1] * N[2][0]);
    if (fabs(det) < 1.0e-12) return 0;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) {
        const int a1 = (b + 1) % 3, a2 = (b + 2) % 3, b1 = (a + 1) % 3, b2 = (a + 2) % 3;
        inv[a][b] = (N[a1][b1] * N[a2][b2] - N[a1][b2] * N[a2][b1]) / det;
      }
  }
  double out[3][3];
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) {
      out[a][b] = 0.0;
      for (int c = 0; c < 3; ++c) out[a][b] += grad[a][c] * inv[c][b];
    }
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) grad[a][b] = out[a][b];
  return 1;
}

int ComputeDM2StrainAtom::pack_forward_comm(int n, int *list, double *buf, int, int *)
{
  int m = 0;
  for (int i = 0; i < n; i++) {
    const int j = list[i];
    for (int k = 0; k < 3; ++k) buf[m++] = atom->v[j][k];
    for (int k = 0; k < 3; ++k) buf[m++] = atom->omega[j][k];
  }
  return m;
}

void ComputeDM2StrainAtom::unpack_forward_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++) {
    for (int k = 0; k < 3; ++k) atom->v[i][k] = buf[m++];
    for (int k = 0; k < 3; ++k) atom->omega[i][k] = buf[m++];
  }
}

int ComputeDM2StrainAtom::pack_reverse_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++)
    for (int k = 0; k < NSUM; ++k) buf[m++] = sum[i][k];
  return m;
}

void ComputeDM2StrainAtom::unpack_reverse_comm(int n, int *list, double *buf)
{
  int m = 0;
  for (int i = 0; i < n; i++)
    for (int k = 0; k < NSUM; ++k) sum[list[i]][k] += buf[m++];
}

double ComputeDM2StrainAtom::memory_usage()
{
  return (double) nmax * (NSUM + size_peratom_cols) * sizeof(double);
}
