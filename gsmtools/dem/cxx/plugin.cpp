// gsmtools: the LAMMPS plugin of the project, one shared object with three styles:
//   fix gsm/damping/body       PFC local damping of every body (fix_damping_body.cpp)
//   compute gsm/wall/forces    the four walls' forces and contacts in one pass (compute_wall_forces.cpp)
//   fix gsm/lateral/servo      the lateral walls' servo of shearing (fix_lateral_servo.cpp)
// loaded by `plugin load` (templates/plugin.lmp), built by gsmtools.dem.plugins.

#include "lammps.h"

namespace LAMMPS_NS {
void *gsm_create_fix_damping_body(void *lmp, int argc, char **argv);
void *gsm_create_compute_wall_forces(void *lmp, int argc, char **argv);
void *gsm_create_fix_lateral_servo(void *lmp, int argc, char **argv);
}    // namespace LAMMPS_NS

// ---- the plugin interface of LAMMPS (the layout of its lammpsplugin.h, which the wheel does not ship)
extern "C" {
typedef void *(lammpsplugin_factory2)(void *, int, char **);
typedef struct {
  const char *version;
  const char *style;
  const char *name;
  const char *info;
  const char *author;
  union {
    void *(*v1)(void *);
    lammpsplugin_factory2 *v2;
  } creator;
  void *handle;
} lammpsplugin_t;
typedef void (*lammpsplugin_regfunc)(lammpsplugin_t *, void *);

static void register_style(void *lmp, void *handle, void *regfunc, const char *style, const char *name,
                           const char *info, lammpsplugin_factory2 *creator)
{
  lammpsplugin_t plugin;
  plugin.version = ((LAMMPS_NS::LAMMPS *) lmp)->version;    // built against this very library
  plugin.style = style;
  plugin.name = name;
  plugin.info = info;
  plugin.author = "gsmtools";
  plugin.creator.v2 = creator;
  plugin.handle = handle;
  ((lammpsplugin_regfunc) regfunc)(&plugin, lmp);
}

void lammpsplugin_init(void *lmp, void *handle, void *regfunc)
{
  register_style(lmp, handle, regfunc, "fix", "gsm/damping/body",
                 "gsmtools: PFC local damping of every body, rigid clumps as bodies",
                 &LAMMPS_NS::gsm_create_fix_damping_body);
  register_style(lmp, handle, regfunc, "compute", "gsm/wall/forces",
                 "gsmtools: the four walls' forces and contact counts in one pass",
                 &LAMMPS_NS::gsm_create_compute_wall_forces);
  register_style(lmp, handle, regfunc, "fix", "gsm/lateral/servo",
                 "gsmtools: servo of the lateral walls of shearing",
                 &LAMMPS_NS::gsm_create_fix_lateral_servo);
}
}
