// gsmtools: fix gsm/damping/body, PFC local (Cundall) damping of every body: rigid clumps as
// bodies, lone discs as themselves.
//
//   fix ID group gsm/damping/body alpha centres affine conserve
//
//   alpha   = damping coefficient in [0, 1)
//   centres = ID of a `compute rigid/local ... bodies mol x y` of the fix rigid/small that
//             integrates the clumps (columns: body id, centre of mass x, y)
//   affine  = 0: velocities in the lab frame (PFC's); 1: relative to the affine velocity field
//             of the four walls, read each step from the equal-style variables xlo xhi ylo yhi
//   conserve = 0: the law as is (PFC's); 1: the damping forces' sum over the group, which would
//             push the whole sample against its walls, is taken back from every disc in
//             proportion to its mass (a uniform acceleration: the bodies' relative motion is
//             damped as before, the group's momentum is not)
//
// Bodies are the atoms' molecule ids. Each step (post_force, after every force fix defined
// before it) the net force F and the net moment M about the centre of mass X of every body
// of the group are summed over its discs (disc torques included, as fix rigid/small adds
// them), and the body gets
//
//   F_d,k = -alpha |F_k| sign(V_k - A_k(X)),   M_d = -alpha |M| sign(omega)
//
// with V the velocity of its centre of mass, omega its angular velocity and A the affine
// field (zero in the lab frame): A_x(x) = u_xlo + (x - xlo) / (xhi - xlo) (u_xhi - u_xlo), A_y
// likewise, u the walls' velocities over the last step. F_d is shared equally by the discs;
// disc torques make the moment of the shares about X exactly M_d. V follows from any disc
// of a clump: v_i = V + omega z x (r_i - X) (fix rigid/small sets the discs' velocities and
// omega from the body's), so V = mean_i(v_i - omega z x r_i) + omega z x X. A clump's damping
// is worked out once per body, then added to its discs; a lone disc is its own body (its force,
// torque, velocity and spin, no sums: most bodies of a sand-bearing sample). Quasi-2D only (z
// forces and torques are left alone), x and y not periodic.
//
// Clumps whose discs lie on several MPI ranks have their partial sums, and the centre of
// mass that only the owning rank's compute rigid/local lists, added up in one MPI_Allreduce
// over those clumps only. The same law as gsmtools.dem.damping.BodyDamping, which is the
// fallback when this plugin cannot be compiled.
//
// The walls' last positions and velocities go into LAMMPS restart files (restart_global): a
// stage resumed from one (gsmtools.dem.checkpoint) damps its first step as the run it
// continues would have, not with walls at rest.

#include "atom.h"
#include "comm.h"
#include "compute.h"
#include "domain.h"
#include "error.h"
#include "fix.h"
#include "input.h"
#include "lammps.h"
#include "modify.h"
#include "update.h"
#include "variable.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

namespace LAMMPS_NS {

namespace {
constexpr int NWALLSTATE = 9;    // restart: the step of the walls' state, their positions and velocities
constexpr int NSUM = 9;    // fx fy moment-about-origin sum(x) sum(y) sum(vx + w y) sum(vy - w x) sum(w) count

double sign(double v) { return (v > 0.0) - (v < 0.0); }
}    // namespace

class FixDampingBody : public Fix {
 public:
  FixDampingBody(LAMMPS *lmp, int narg, char **arg) : Fix(lmp, narg, arg)
  {
    if (narg != 7)
      error->all(FLERR,
                 "Illegal fix gsm/damping/body command: fix ID group gsm/damping/body alpha centres affine conserve");
    alpha = std::stod(arg[3]);
    if (!(alpha >= 0.0 && alpha < 1.0)) error->all(FLERR, "fix gsm/damping/body: alpha must lie in [0, 1)");
    centres_id = arg[4];
    affine = std::stoi(arg[5]) != 0;
    conserve = std::stoi(arg[6]) != 0;
    restart_global = 1;
  }

  int setmask() override { return FixConst::POST_FORCE; }

  void init() override
  {
    centres = modify->get_compute_by_id(centres_id);
    if (!centres || !centres->local_flag || centres->size_local_cols < 3)
      error->all(FLERR, "fix gsm/damping/body: compute {} must be a rigid/local compute of mol x y", centres_id);
    if (!atom->molecule || !atom->torque_flag || !atom->omega_flag)
      error->all(FLERR, "fix gsm/damping/body needs molecule ids, per-atom torque and omega");
    if (domain->xperiodic || domain->yperiodic) error->all(FLERR, "fix gsm/damping/body: x and y must not be periodic");
    if (affine) {
      const char *names[4] = {"xlo", "xhi", "ylo", "yhi"};
      for (int k = 0; k < 4; k++) {
        wall_var[k] = input->variable->find(names[k]);
        if (wall_var[k] < 0 || !input->variable->equalstyle(wall_var[k]))
          error->all(FLERR, "fix gsm/damping/body: affine frame needs an equal-style variable {}", names[k]);
      }
    }
    // bodies are indexed by molecule id; count the discs of each over all ranks
    tagint local_max = 0;
    for (int i = 0; i < atom->nlocal; i++)
      if (atom->mask[i] & groupbit) local_max = std::max(local_max, atom->molecule[i]);
    tagint global_max = 0;
    MPI_Allreduce(&local_max, &global_max, 1, MPI_LMP_TAGINT, MPI_MAX, world);
    nbody = (int) global_max + 1;
    std::vector<double> local_count(nbody, 0.0);
    for (int i = 0; i < atom->nlocal; i++)
      if (atom->mask[i] & groupbit) local_count[atom->molecule[i]] += 1.0;
    ndiscs.assign(nbody, 0.0);
    MPI_Allreduce(local_count.data(), ndiscs.data(), nbody, MPI_DOUBLE, MPI_SUM, world);
    sums.assign((size_t) nbody * NSUM, 0.0);
    com.assign((size_t) nbody * 2, 0.0);
    shares.assign((size_t) nbody * 3, 0.0);
    owned.assign(nbody, 0);
  }

  void setup(int vflag) override { post_force(vflag); }

  void write_restart(FILE *fp) override
  {
    if (comm->me != 0) return;
    double list[NWALLSTATE] = {(double) wall_step};
    std::copy_n(wall_x, 4, list + 1);
    std::copy_n(wall_u, 4, list + 5);
    int size = (int) sizeof(list);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(list, sizeof(double), NWALLSTATE, fp);
  }

  void restart(char *buf) override
  {
    const double *list = (const double *) buf;
    wall_step = (bigint) list[0];
    std::copy_n(list + 1, 4, wall_x);
    std::copy_n(list + 5, 4, wall_u);
  }

  void post_force(int) override
  {
    if (alpha == 0.0) return;
    double **x = atom->x, **v = atom->v, **f = atom->f, **omega = atom->omega, **torque = atom->torque;
    int *mask = atom->mask;
    tagint *molecule = atom->molecule;
    const double *rmass = atom->rmass;
    const int nlocal = atom->nlocal;

    // reset what the last step touched (clumps only: a lone disc needs no sums)
    for (int b : touched) {
      std::fill_n(&sums[(size_t) b * NSUM], NSUM, 0.0);
      com[2 * b] = com[2 * b + 1] = 0.0;
      owned[b] = 0;
    }
    touched.clear();

    for (int i = 0; i < nlocal; i++) {
      if (!(mask[i] & groupbit)) continue;
      const int b = (int) molecule[i];
      if (ndiscs[b] == 1.0) continue;
      double *s = &sums[(size_t) b * NSUM];
      if (s[8] == 0.0) touched.push_back(b);
      const double w = omega[i][2];
      s[0] += f[i][0];
      s[1] += f[i][1];
      s[2] += x[i][0] * f[i][1] - x[i][1] * f[i][0] + torque[i][2];
      s[3] += x[i][0];
      s[4] += x[i][1];
      s[5] += v[i][0] + w * x[i][1];
      s[6] += v[i][1] - w * x[i][0];
      s[7] += w;
      s[8] += 1.0;
    }

    if (centres->invoked_local != update->ntimestep) centres->compute_local();
    centres->invoked_flag |= Compute::INVOKED_LOCAL;
    for (int r = 0; r < centres->size_local_rows; r++) {
      const double *row = centres->array_local[r];
      const int b = (int) row[0];
      if (b <= 0 || b >= nbody) continue;
      com[2 * b] = row[1];
      com[2 * b + 1] = row[2];
      owned[b] = 1;
    }

    if (comm->nprocs > 1) share_split_bodies();
    // the affine field A(X) = a + s (X - X_lo) on each axis (zero in the lab frame)
    double a[2] = {0.0, 0.0}, slope[2] = {0.0, 0.0}, origin[2] = {0.0, 0.0};
    if (affine) {
      update_walls();
      for (int k = 0; k < 2; k++) {
        a[k] = wall_u[2 * k];
        slope[k] = (wall_u[2 * k + 1] - wall_u[2 * k]) / (wall_x[2 * k + 1] - wall_x[2 * k]);
        origin[k] = wall_x[2 * k];
      }
    }

    // each clump's damping, once per body: the share of one disc of its force and its moment
    for (int b : touched) {
      const double *s = &sums[(size_t) b * NSUM];
      const double n = ndiscs[b], here = s[8];
      const double cx = com[2 * b], cy = com[2 * b + 1];
      const double w = s[7] / here;
      const double vx = s[5] / here - w * cy - a[0] - slope[0] * (cx - origin[0]);
      const double vy = s[6] / here + w * cx - a[1] - slope[1] * (cy - origin[1]);
      const double fx = s[0], fy = s[1];
      const double moment = s[2] - (cx * fy - cy * fx);
      const double dx = -alpha * std::fabs(fx) * sign(vx);
      const double dy = -alpha * std::fabs(fy) * sign(vy);
      const double dm = -alpha * std::fabs(moment) * sign(w);
      const double lever_x = s[3] / n - cx, lever_y = s[4] / n - cy;
      double *share = &shares[(size_t) b * 3];
      share[0] = dx / n;
      share[1] = dy / n;
      share[2] = (dm - (lever_x * dy - lever_y * dx)) / n;
    }

    double applied[3] = {0.0, 0.0, 0.0};    // damping force applied on this rank, N/m, and the discs' mass
    for (int i = 0; i < nlocal; i++) {
      if (!(mask[i] & groupbit)) continue;
      const int b = (int) molecule[i];
      double dx, dy;
      if (ndiscs[b] == 1.0) {    // a lone disc is its own body: its own force, moment and velocity
        dx = -alpha * std::fabs(f[i][0]) * sign(v[i][0] - a[0] - slope[0] * (x[i][0] - origin[0]));
        dy = -alpha * std::fabs(f[i][1]) * sign(v[i][1] - a[1] - slope[1] * (x[i][1] - origin[1]));
        torque[i][2] -= alpha * std::fabs(torque[i][2]) * sign(omega[i][2]);
      } else {
        const double *share = &shares[(size_t) b * 3];
        dx = share[0];
        dy = share[1];
        torque[i][2] += share[2];
      }
      f[i][0] += dx;
      f[i][1] += dy;
      if (conserve) {
        applied[0] += dx;
        applied[1] += dy;
        applied[2] += rmass[i];
      }
    }
    if (!conserve) return;
    double total[3];
    MPI_Allreduce(applied, total, 3, MPI_DOUBLE, MPI_SUM, world);
    if (total[2] <= 0.0) return;
    const double ax = total[0] / total[2], ay = total[1] / total[2];
    for (int i = 0; i < nlocal; i++) {
      if (!(mask[i] & groupbit)) continue;
      f[i][0] -= ax * rmass[i];
      f[i][1] -= ay * rmass[i];
    }
  }

 private:
  // wall positions now and their velocities over the last step (once per step: a run's set-up
  // calls post_force again on the step the last run ended on)
  void update_walls()
  {
    const bigint step = update->ntimestep;
    if (step == wall_step) return;
    double now[4];
    for (int k = 0; k < 4; k++) now[k] = input->variable->compute_equal(wall_var[k]);
    for (int k = 0; k < 4; k++)
      wall_u[k] = wall_step >= 0 ? (now[k] - wall_x[k]) / ((step - wall_step) * update->dt) : 0.0;
    std::copy_n(now, 4, wall_x);
    wall_step = step;
  }

  // bodies with discs on this rank but not all of them: add their sums (and the owner's
  // centre of mass) over the ranks that hold them
  void share_split_bodies()
  {
    std::vector<int> split;
    for (int b : touched)
      if (sums[(size_t) b * NSUM + 8] < ndiscs[b]) split.push_back(b);
    int nsplit = (int) split.size();
    std::vector<int> counts(comm->nprocs), offsets(comm->nprocs, 0);
    MPI_Allgather(&nsplit, 1, MPI_INT, counts.data(), 1, MPI_INT, world);
    int total = 0;
    for (int p = 0; p < comm->nprocs; p++) {
      offsets[p] = total;
      total += counts[p];
    }
    if (total == 0) return;
    std::vector<int> all(total);
    MPI_Allgatherv(split.data(), nsplit, MPI_INT, all.data(), counts.data(), offsets.data(), MPI_INT, world);
    std::sort(all.begin(), all.end());
    all.erase(std::unique(all.begin(), all.end()), all.end());
    const int width = NSUM + 2;
    std::vector<double> block(all.size() * width, 0.0), sum(all.size() * width, 0.0);
    for (size_t k = 0; k < all.size(); k++) {
      const int b = all[k];
      std::copy_n(&sums[(size_t) b * NSUM], NSUM, &block[k * width]);
      if (owned[b]) {
        block[k * width + NSUM] = com[2 * b];
        block[k * width + NSUM + 1] = com[2 * b + 1];
      }
    }
    MPI_Allreduce(block.data(), sum.data(), (int) block.size(), MPI_DOUBLE, MPI_SUM, world);
    for (size_t k = 0; k < all.size(); k++) {
      const int b = all[k];
      if (sums[(size_t) b * NSUM + 8] == 0.0) continue;    // not held here: nothing to apply
      std::copy_n(&sum[k * width], NSUM, &sums[(size_t) b * NSUM]);
      com[2 * b] = sum[k * width + NSUM];
      com[2 * b + 1] = sum[k * width + NSUM + 1];
    }
  }

  double alpha = 0.0;
  bool affine = false;
  bool conserve = false;
  int wall_var[4] = {-1, -1, -1, -1};
  double wall_x[4] = {0.0, 0.0, 0.0, 0.0}, wall_u[4] = {0.0, 0.0, 0.0, 0.0};
  bigint wall_step = -1;
  std::string centres_id;
  Compute *centres = nullptr;
  int nbody = 0;
  std::vector<double> ndiscs, sums, com, shares;
  std::vector<char> owned;
  std::vector<int> touched;
};

void *gsm_create_fix_damping_body(void *lmp, int argc, char **argv)
{
  return new FixDampingBody((LAMMPS *) lmp, argc, argv);
}

}    // namespace LAMMPS_NS
