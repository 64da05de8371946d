"""One function per workflow rule: what ``workflow/scripts/*.py`` and ``gsm`` verbs call.

Each takes the validated config section(s) its rule declares as ``params`` (so that a
changed knob reruns exactly the rules that use it), turns them into the stage's settings
object, does the work and writes its outputs atomically. Progress goes to stderr, which
the rule scripts send to the rule's log.
"""

from __future__ import annotations

import logging
import os
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from gsmtools.library.draw import draw_selection
from gsmtools.library.measure_file import measure_outlines
from gsmtools.library.stats import stats_figure
from gsmtools.library.store import build_library, read_library
from gsmtools.recognition.contours import ContourSettings, extract_ground_truth
from gsmtools.scenes.shape_model import ShapeModel
from gsmtools.scenes.synthetic import SceneSettings, generate_scenes, write_preview, write_scenes
from gsmtools.shapes.indexes import ShapeIndexSettings

log = logging.getLogger("gsmtools")

PathLike = str | os.PathLike


def _progress() -> None:
    """Send INFO messages of gsmtools to stderr (once)."""
    if not log.handlers:
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("%(asctime)s %(message)s", "%H:%M:%S"))
        log.addHandler(handler)
        log.setLevel(logging.INFO)


def make_scenes(material: str, material_cfg: Mapping[str, Any], seed: int, out_scenes: PathLike, out_preview: PathLike) -> None:
    """Rule ``scenes``: seeded synthetic scenes of one material, and a preview picture.

    Parameters
    ----------
    material : str
        ballast, cobble or sand.
    material_cfg : mapping
        ``materials.<material>`` of the config (``scenes`` and ``shape`` are used).
    seed : int
        Seed of this material's scenes (see :func:`gsmtools.config.derived_seed`).
    """
    _progress()
    settings = SceneSettings(**material_cfg["scenes"], shape=ShapeModel(**material_cfg["shape"]))
    log.info("generating %d %s scenes of %d px (seed %d)", settings.count, material, settings.image_size_px, seed)
    scenes = generate_scenes(material, settings, seed)
    visible = sum(int(s.fully_visible.sum()) for s in scenes)
    log.info("%d particles, %d fully visible", sum(len(s.classes) for s in scenes), visible)
    write_scenes(out_scenes, material, scenes, {"material": dict(material_cfg), "seed": seed})
    write_preview(out_preview, scenes)
    log.info("wrote %s and %s", out_scenes, out_preview)


def make_contours(scenes_path: PathLike, contours_cfg: Mapping[str, Any], out_path: PathLike) -> None:
    """Rule ``contours``: contours (mm) of the fully visible particles of a scenes file."""
    _progress()
    cfg = dict(contours_cfg)
    source = cfg.pop("source")
    if source != "ground_truth":
        raise ValueError(f"contours.source {source!r} is not available; use 'ground_truth'")
    n = extract_ground_truth(scenes_path, out_path, ContourSettings(**cfg), {"contours": dict(contours_cfg)})
    log.info("wrote %d contours from %s to %s", n, scenes_path, out_path)


def make_library(contours_path: PathLike, shapes_cfg: Mapping[str, Any], library_name: str, out_path: PathLike) -> None:
    """Rule ``library``: shape indexes of every contour, stored as the library ``library_name``."""
    _progress()
    settings = ShapeIndexSettings(**shapes_cfg)
    lib = build_library(contours_path, out_path, settings, {"shapes": dict(shapes_cfg), "library": library_name})
    if lib.library_name != library_name:
        raise ValueError(
            f"{contours_path}: material {lib.material!r} makes library {lib.library_name}, "
            f"but the config names it {library_name}; fix materials.{lib.material}.library"
        )
    log.info("%s: %d records, mean EI %.3f, AI %.3f, Rg %.4f", library_name, len(lib), lib.EI.mean(), lib.AI.mean(), lib.Rg.mean())


def library_name_for(cfg: Mapping[str, Any], contours_path: PathLike) -> str:
    """The configured library name of the material recorded in a contours file."""
    with h5py.File(contours_path, "r") as f:
        material = str(f.attrs["material"])
    if material not in cfg["materials"]:
        raise ValueError(f"{contours_path} holds material {material!r}, which the config does not list")
    return cfg["materials"][material]["library"]


def make_library_sheet(library_path: PathLike, out_png: PathLike) -> None:
    """Rule ``library_sheet``: a picture of the library's contours with their indexes."""
    lib = read_library(library_path)
    draw_selection(out_png, lib, np.arange(len(lib)))


def make_library_stats(library_paths: Sequence[PathLike], bins: int, out_png: PathLike, out_json: PathLike) -> None:
    """Rule ``library_stats``: paper Fig. 11 and the fitted normal and Lorentz parameters."""
    _progress()
    stats_figure([Path(p) for p in library_paths], out_png, out_json, bins=bins)
    log.info("wrote %s and %s", out_png, out_json)


def measure_outline_file(in_path: PathLike, out_path: PathLike, shapes_cfg: Mapping[str, Any] | None) -> int:
    """``gsm shapes measure``: indexes of outlines from a DXF or CSV file; returns the count."""
    settings = ShapeIndexSettings(**shapes_cfg) if shapes_cfg is not None else ShapeIndexSettings()
    return len(measure_outlines(in_path, out_path, settings))
