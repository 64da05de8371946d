"""The ``clumps`` config knobs that the templates of one body class depend on (config/schema.yaml).

Kept apart from the generator so that the workflow can ask for them when the Snakefile is
parsed without loading OpenCV.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any


def clump_knobs(clumps_cfg: Mapping[str, Any], body_class: str) -> dict[str, Any]:
    """The ``clumps`` knobs that the templates of one body class ("coarse" or "sand") depend on."""
    return {"max_ei_error": clumps_cfg[f"max_ei_error_{body_class}"],
            "max_hausdorff": clumps_cfg[f"max_hausdorff_{body_class}"],
            "min_area_iou": clumps_cfg[f"min_area_iou_{body_class}"], "max_discs": clumps_cfg["max_discs"],
            "discs_only": body_class == "sand" and bool(clumps_cfg["sand_as_discs"])}
