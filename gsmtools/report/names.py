"""Names the workflow needs when the Snakefile is parsed, without loading matplotlib."""

from __future__ import annotations

STUDY_FIGURES = ("fig13_friction_angle", "fig14_peak_residual", "fig15_volumetric_strain", "fig16_normal_force",
                 "fig17_coordination", "fig18_coordination_parts", "fig19_sliding", "fig20_eq28",
                 "fig21_anisotropy", "fig22_anisotropy_sc")
"""File stems of the study figures, in the paper's order."""
