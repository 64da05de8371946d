// gsmtools: compute gsm/wall/forces, the force each of the four walls exerts on the discs of a
// group and its number of contacts, in one pass over the discs.
//
//   compute ID group gsm/wall/forces wxlo wxhi wylo wyhi
//
// The four arguments are the wall fixes (fix wall/gran/region ... contacts) of the walls
// xlo, xhi, ylo, yhi. Global vector of 8: 1-4 the x force on the discs of the xlo and xhi
// walls and the y force of the ylo and yhi walls (N/m, summed over the group, the sign as the
// fix reports it: force on the discs), 5-8 the number of discs each wall touches. It is what
// four `compute reduce sum f_w..[2 or 3] f_w..[1]` give (templates/wall_forces.lmp), summed
// in the same order, at a quarter of the passes over the discs.

#include "atom.h"
#include "compute.h"
#include "update.h"

#include "wall_sums.h"

#include <algorithm>
#include <string>

namespace LAMMPS_NS {

class ComputeWallForces : public Compute {
 public:
  ComputeWallForces(LAMMPS *lmp, int narg, char **arg) : Compute(lmp, narg, arg)
  {
    if (narg != 7)
      error->all(FLERR, "Illegal compute gsm/wall/forces command: compute ID group gsm/wall/forces wxlo wxhi wylo wyhi");
    for (int k = 0; k < 4; k++) ids[k] = arg[3 + k];
    vector_flag = 1;
    size_vector = 8;
    extvector = 0;
    vector = values;
  }

  void init() override
  {
    for (int k = 0; k < 4; k++) fixes[k] = gsm::wall_fix(modify, error, ids[k], "compute gsm/wall/forces");
  }

  void compute_vector() override
  {
    invoked_vector = update->ntimestep;
    double local[8] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    const int cols[4] = {1, 1, 2, 2};    // x force for the x walls, y force for the y walls
    gsm::add_wall_columns(atom->nlocal, atom->mask, groupbit, fixes, cols, 4, local, local + 4);
    MPI_Allreduce(local, values, 8, MPI_DOUBLE, MPI_SUM, world);
  }

 private:
  std::string ids[4];
  Fix *fixes[4] = {nullptr, nullptr, nullptr, nullptr};
  double values[8] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
};

void *gsm_create_compute_wall_forces(void *lmp, int argc, char **argv)
{
  return new ComputeWallForces((LAMMPS *) lmp, argc, argv);
}

}    // namespace LAMMPS_NS
