// gsmtools: fix gsm/lateral/servo, the servo of the two lateral (x) walls of shearing, every
// step, in one pass over the discs near the walls.
//
//   fix ID group gsm/lateral/servo wxlo wxhi rate
//
// wxlo, wxhi: the wall fixes (fix wall/gran/region ... contacts) of the xlo and xhi walls;
// rate: k_I, the servo's integral rate (1/s). Each step (end_of_step) it sums the x force F
// of each wall on the group's discs (N/m) and, with the gains g (m/s per N/m) and the target
// force F_0 (N/m) the driver sets in the internal variables gain_xlo, gain_xhi and force0,
//
//   v = g (F_in - F_0),   sum += dt v,   xopen += dt (v + k_I sum)
//
// F_in the force the wall pushes into the sample (F of xlo, -F of xhi); sum{lo,hi} and
// xopen{lo,hi} are internal variables (system.lmp, lateral_servo.lmp), read and written back
// every step, so that the driver reads the integrals and a resumed stage sets them. The same
// law, in the same floating-point operations, as the two fix controller per wall of
// templates/lateral_servo_law.lmp, which evaluate their equal-style variables and the wall
// force reductions several times a step (a fifth of a step's time on the demo's samples).

#include "atom.h"
#include "input.h"
#include "update.h"
#include "variable.h"

#include "wall_sums.h"

#include <string>

namespace LAMMPS_NS {

class FixLateralServo : public Fix {
 public:
  FixLateralServo(LAMMPS *lmp, int narg, char **arg) : Fix(lmp, narg, arg)
  {
    if (narg != 6) error->all(FLERR, "Illegal fix gsm/lateral/servo command: fix ID group gsm/lateral/servo wxlo wxhi rate");
    ids[0] = arg[3];
    ids[1] = arg[4];
    rate = std::stod(arg[5]);
    if (!(rate >= 0.0)) error->all(FLERR, "fix gsm/lateral/servo: rate must be >= 0");
  }

  int setmask() override { return FixConst::END_OF_STEP; }

  void init() override
  {
    for (int k = 0; k < 2; k++) fixes[k] = gsm::wall_fix(modify, error, ids[k], "fix gsm/lateral/servo");
    const char *names[NVAR] = {"gain_xlo", "gain_xhi", "force0", "sumlo", "sumhi", "xopenlo", "xopenhi"};
    for (int k = 0; k < NVAR; k++) {
      var[k] = input->variable->find(names[k]);
      if (var[k] < 0 || !input->variable->internalstyle(var[k]))
        error->all(FLERR, "fix gsm/lateral/servo needs the internal-style variable {}", names[k]);
    }
  }

  void end_of_step() override
  {
    double local[2] = {0.0, 0.0}, force[2];
    const int cols[2] = {1, 1};
    gsm::add_wall_columns(atom->nlocal, atom->mask, groupbit, fixes, cols, 2, local, nullptr);
    MPI_Allreduce(local, force, 2, MPI_DOUBLE, MPI_SUM, world);
    Variable *v = input->variable;
    const double dt = update->dt, force0 = v->compute_equal(var[2]);
    const double into[2] = {force[0], -force[1]};    // the force each wall pushes into the sample
    for (int k = 0; k < 2; k++) {
      const double speed = v->compute_equal(var[k]) * (into[k] - force0);
      const double sum = v->compute_equal(var[3 + k]) + dt * speed;
      v->internal_set(var[3 + k], sum);
      v->internal_set(var[5 + k], v->compute_equal(var[5 + k]) + dt * (speed + rate * sum));
    }
  }

 private:
  static constexpr int NVAR = 7;
  std::string ids[2];
  Fix *fixes[2] = {nullptr, nullptr};
  double rate = 0.0;
  int var[NVAR] = {-1, -1, -1, -1, -1, -1, -1};
};

void *gsm_create_fix_lateral_servo(void *lmp, int argc, char **argv)
{
  return new FixLateralServo((LAMMPS *) lmp, argc, argv);
}

}    // namespace LAMMPS_NS
