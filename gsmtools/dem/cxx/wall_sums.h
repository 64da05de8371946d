// gsmtools: sums over the discs of a group of what the wall fixes (fix wall/gran/region ...
// contacts) hold per disc, shared by compute gsm/wall/forces and fix gsm/lateral/servo.
//
// A wall fix's per-atom array (its `contacts` keyword) has, per disc: 1 the contact flag,
// 2-4 the force of the wall on the disc (N/m), 5-7 the contact point, 8 the disc radius.

#ifndef GSM_WALL_SUMS_H
#define GSM_WALL_SUMS_H

#include "error.h"
#include "fix.h"
#include "modify.h"

#include <string>

namespace LAMMPS_NS {
namespace gsm {

// the wall fix `id`, checked to hold the per-atom contact array described above
inline Fix *wall_fix(Modify *modify, Error *error, const std::string &id, const char *style)
{
  Fix *fix = modify->get_fix_by_id(id);
  if (!fix) error->all(FLERR, "{}: no fix {}", style, id);
  if (!fix->peratom_flag || fix->size_peratom_cols < 4 || fix->peratom_freq != 1)
    error->all(FLERR, "{}: fix {} must be a wall/gran/region fix with the contacts keyword", style, id);
  return fix;
}

// add over the local discs of `groupbit`, in their index order, column `col` of each fix's
// per-atom array into sums[k] and (when counts is not null) its contact flags into counts[k]
inline void add_wall_columns(int nlocal, const int *mask, int groupbit, Fix *const *fixes, const int *cols,
                             int nwalls, double *sums, double *counts)
{
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    for (int k = 0; k < nwalls; k++) {
      const double *row = fixes[k]->array_atom[i];
      sums[k] += row[cols[k]];
      if (counts) counts[k] += row[0];
    }
  }
}

}    // namespace gsm
}    // namespace LAMMPS_NS

#endif
