"""The parameters of each DEM stage, from the validated ``dem`` config section and the sample.

:data:`STAGE_KNOBS` says which ``dem`` knobs each step reads (a rule gets only these as
params, so that changing a shearing knob reruns shearing and not packing);
:func:`stage_params` turns them into the stage's parameters (SI units): the timestep from
the lightest body as integrated, the mass scaling of the fines, and the quasi-static check
of the loading rate.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

import numpy as np

from gsmtools.config import SAMPLE_KNOBS
from gsmtools.dem.sample import read_sample
from gsmtools.dem.timestep import inertial_number, stable_timestep

_COMMON_KNOBS = ("kn_particle_N_m", "kn_wall_N_m", "kn_ks_ratio", "local_damping", "local_damping_frame",
                 "local_damping_conserves_momentum",
                 "contact_damping_ratio",
                 "confining_stress_Pa", "timestep_factor", "max_stage_steps")
STAGE_KNOBS = {
    "pack": (*_COMMON_KNOBS, "friction_packing", "stress_tolerance", "unbalanced_force_ratio",
             "packing_fines_mass_scaling", "packed_solid_fraction"),
    "shear": (*_COMMON_KNOBS, "friction_shearing", "wall_friction_shearing", "axial_strain_rate_per_s",
              "final_axial_strain", "output_strain_interval", "checkpoint_strain_interval", "max_inertial_number",
              "coarse_size_m", "density_kg_m3", "shearing_fines_mass_scaling"),
}
"""The ``dem`` knobs each step reads."""


def dem_knobs(dem_cfg: Mapping[str, Any], step: str) -> dict[str, Any]:
    """The subset of ``dem`` that ``step`` ("sample", "pack" or "shear") depends on."""
    keys = SAMPLE_KNOBS if step == "sample" else STAGE_KNOBS[step]
    return {k: dem_cfg[k] for k in keys}


FAST_APPROACH_MARGIN = 0.05
"""Packing: the walls close in fast until the solid fraction is this far below
``dem.packed_solid_fraction`` (frictionless packings of these bodies jam above it)."""


def fines_mass_scale(sample) -> float:
    """Factor that makes the heaviest sand body as heavy as the lightest coarse body (>= 1).

    A stage that scales the fines multiplies the mass and inertia of the sand bodies by it;
    the timestep, set by the lightest body, grows by its square root (5x for sand of 1.5 mm
    among gravel of 7.5 mm). Packing may: the packed state is a static equilibrium, which
    masses do not enter. Shearing may too (``dem.shearing_fines_mass_scaling``): the sand's
    inertial number stays at or below the gravel's (``rate d_sand sqrt(s rho / p)`` with
    ``s ~ (d_gravel / d_sand)^2``), and what it changes in the results is measured
    (``bench/quasi_static.py``). 1 for a sample of one class.
    """
    coarse, sand = sample.mass[sample.body_class == "coarse"], sample.mass[sample.body_class == "sand"]
    if len(coarse) == 0 or len(sand) == 0:
        return 1.0
    return max(1.0, float(coarse.min() / sand.max()))


def stage_params(stage: str, knobs: Mapping[str, Any], sample_path: str | os.PathLike) -> tuple[dict[str, Any], float]:
    """Parameters of a DEM stage from its knobs (:func:`dem_knobs`): timestep and quasi-static check.

    Returns the parameters (the fields of :class:`gsmtools.dem.stages.PackParams` or
    :class:`~gsmtools.dem.stages.ShearParams`) and the
    inertial number of the loading rate (0 for packing).

    Raises
    ------
    ValueError
        When the loading rate's inertial number exceeds ``dem.max_inertial_number``.
    """
    sample = read_sample(sample_path)
    k_max = max(knobs["kn_particle_N_m"], knobs["kn_wall_N_m"])
    scaled = knobs["packing_fines_mass_scaling"] if stage == "pack" else knobs["shearing_fines_mass_scaling"]
    scale = fines_mass_scale(sample) if scaled else 1.0
    masses = np.where(sample.body_class == "sand", scale, 1.0) * sample.mass
    dt = stable_timestep(float(np.min(masses)), k_max, knobs["timestep_factor"])
    params = {"stage": stage, "timestep_s": dt, "max_steps": knobs["max_stage_steps"], "fines_mass_scale": scale,
              "local_damping_affine": 1.0 if knobs["local_damping_frame"] == "affine" else 0.0,
              "local_damping_conserves_momentum": 1.0 if knobs["local_damping_conserves_momentum"] else 0.0,
              **{k: knobs[k] for k in ("kn_particle_N_m", "kn_wall_N_m", "kn_ks_ratio", "local_damping",
                                       "contact_damping_ratio", "confining_stress_Pa")}}
    if stage == "pack":
        params.update(friction=knobs["friction_packing"], wall_friction=knobs["friction_packing"],
                      stress_tolerance=knobs["stress_tolerance"],
                      unbalanced_force_ratio=knobs["unbalanced_force_ratio"],
                      solid_area_m2=float(sample.body_area.sum()),
                      fast_approach_solid_fraction=max(0.0, knobs["packed_solid_fraction"] - FAST_APPROACH_MARGIN))
        return params, 0.0
    rate = knobs["axial_strain_rate_per_s"]
    inertial = inertial_number(rate, knobs["coarse_size_m"], knobs["density_kg_m3"], knobs["confining_stress_Pa"])
    if inertial > knobs["max_inertial_number"]:
        raise ValueError(
            f"dem.axial_strain_rate_per_s = {rate} gives inertial number I = {inertial:.2e} above "
            f"dem.max_inertial_number = {knobs['max_inertial_number']:.1e}: lower the rate, or raise the limit "
            f"knowingly (bench/quasi_static.py measures what a faster rate changes)"
        )
    params.update(friction=knobs["friction_shearing"], wall_friction=knobs["wall_friction_shearing"],
                  axial_strain_rate_per_s=rate, inertial_number=inertial,
                  **{k: knobs[k] for k in ("final_axial_strain", "output_strain_interval",
                                           "checkpoint_strain_interval")})
    return params, inertial
