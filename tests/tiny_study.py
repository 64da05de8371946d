"""The tiny study that the workflow and cluster tests run: the demo config shrunk."""

from pathlib import Path

import yaml


def tiny_config(root: Path) -> dict:
    """The demo study shrunk: two small scenes per material, one small sample sheared to 2 %."""
    cfg = yaml.safe_load((root / "config" / "config.yaml").read_text())
    for mat in cfg["materials"].values():
        mat["scenes"].update(count=2, image_size_px=256)
        mat["scenes"]["mm_per_px"] *= 2
    cfg["samples"] = {"T10C": {"coarse": "cobble", "sand_content_percent": 10}}
    cfg["dem"]["boxes"]["demo"] = {"width_m": 0.04, "height_m": 0.08}
    cfg["dem"].update(final_axial_strain=0.02, output_strain_interval=0.01, checkpoint_strain_interval=0.01)
    return cfg
