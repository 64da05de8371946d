"""Load and validate a study config before anything runs.

The schema (``gsmtools/config_schema.yaml``, also reachable as ``config/schema.yaml``) types
and ranges every knob and forbids unknown keys; :func:`validate_config` adds the checks that
span several keys. Every failure raises :class:`ConfigError` whose message names the key,
the value, and what is allowed.
"""

from __future__ import annotations

import copy
import zlib
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

import yaml
from numpy.random import SeedSequence
from jsonschema import Draft202012Validator
from jsonschema.exceptions import ValidationError


class ConfigError(ValueError):
    """A config value that is not allowed; the message names the key and the fix."""


def load_schema() -> dict[str, Any]:
    """The study schema as a dictionary."""
    text = resources.files("gsmtools").joinpath("config_schema.yaml").read_text()
    return yaml.safe_load(text)


def load_config(path: str | Path) -> dict[str, Any]:
    """Read a YAML config file and validate it; return the validated dictionary."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except FileNotFoundError:
        raise ConfigError(f"config file {path} does not exist") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"config file {path} is not valid YAML: {exc}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"config file {path} must hold a mapping of keys, not {type(data).__name__}")
    try:
        return validate_config(data)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None


def _key(error: ValidationError) -> str:
    return ".".join(str(p) for p in error.absolute_path) or "(top level)"


def _schema_hint(error: ValidationError) -> str:
    schema = error.schema if isinstance(error.schema, dict) else {}
    parts = []
    if "enum" in schema:
        parts.append("one of " + ", ".join(repr(v) for v in schema["enum"]))
    bounds = [
        (">=", schema.get("minimum")),
        (">", schema.get("exclusiveMinimum")),
        ("<=", schema.get("maximum")),
        ("<", schema.get("exclusiveMaximum")),
    ]
    if any(v is not None for _, v in bounds):
        parts.append(" and ".join(f"{op} {v}" for op, v in bounds if v is not None))
    if "type" in schema and "enum" not in schema:
        article = "an" if str(schema["type"])[0] in "aeiou" else "a"
        parts.insert(0, f"{article} {schema['type']}")
    if "description" in schema:
        parts.append(f"({schema['description']})")
    return "; allowed: " + " ".join(parts) if parts else ""


def _format(error: ValidationError) -> str:
    key = _key(error)
    if error.validator == "additionalProperties":
        allowed = sorted(error.schema.get("properties", {}))
        unknown = sorted(set(error.instance) - set(allowed))
        where = key if key != "(top level)" else "the top level"
        return f"unknown key(s) {', '.join(map(repr, unknown))} under {where}; allowed keys: {', '.join(allowed)}"
    if error.validator == "required":
        return f"config key '{key}': {error.message}"
    if error.validator in ("pattern", "propertyNames"):
        return f"config key '{key}': {error.message}"
    return f"config key '{key}': {error.instance!r} is not allowed{_schema_hint(error)}"


def _cross_checks(cfg: Mapping[str, Any]) -> list[str]:
    """Rules that involve more than one key."""
    problems = []
    materials = cfg["materials"]
    for name, sample in cfg["samples"].items():
        if sample["coarse"] not in materials:
            problems.append(f"config key 'samples.{name}.coarse': {sample['coarse']!r} is not among materials {sorted(materials)}")
        if sample["sand_content_percent"] > 0 and "sand" not in materials:
            problems.append(f"config key 'samples.{name}.sand_content_percent': sand content needs a 'sand' material")
    shapes = cfg["shapes"]
    for knob in ("ai_harmonics", "rg_harmonics"):
        if 2 * shapes[knob] >= shapes["resample_points"]:
            problems.append(
                f"config key 'shapes.{knob}': {shapes[knob]} harmonics need resample_points > {2 * shapes[knob]} "
                f"(now {shapes['resample_points']}); lower {knob} or raise shapes.resample_points"
            )
    if shapes["ai_increments"] < 8 * shapes["ai_harmonics"]:
        problems.append(
            f"config key 'shapes.ai_increments': {shapes['ai_increments']} increments cannot resolve "
            f"{shapes['ai_harmonics']} harmonics; use at least {8 * shapes['ai_harmonics']} (8 per period)"
        )
    recognition = cfg["recognition"]
    if recognition["recipe"] not in recognition["recipes"]:
        problems.append(f"config key 'recognition.recipe': {recognition['recipe']!r} is not among recognition.recipes "
                        f"{sorted(recognition['recipes'])}")
    problems += _grain_checks(recognition["grains"], materials)
    dem = cfg["dem"]
    if dem["fine_size_m"] >= dem["coarse_size_m"]:
        problems.append(
            f"config key 'dem.fine_size_m': {dem['fine_size_m']} must be smaller than dem.coarse_size_m ({dem['coarse_size_m']})"
        )
    for knob in ("output_strain_interval", "checkpoint_strain_interval"):
        if dem[knob] > dem["final_axial_strain"]:
            problems.append(
                f"config key 'dem.{knob}': {dem[knob]} exceeds dem.final_axial_strain ({dem['final_axial_strain']})"
            )
    for name, box in dem["boxes"].items():
        if box["width_m"] < 4 * dem["coarse_size_m"] or box["height_m"] < 4 * dem["coarse_size_m"]:
            problems.append(f"config key 'dem.boxes.{name}': a box must be at least 4 coarse diameters wide and high")
    return problems


def _grain_checks(grains: Mapping[str, Any], materials: Mapping[str, Any]) -> list[str]:
    """Rules of ``recognition.grains`` that involve more than one key."""
    key = "config key 'recognition.grains"
    problems = []
    unit = 2 ** grains["arch"]["depth"]
    for knob in ("tile_px",):
        if grains[knob] % unit:
            problems.append(f"{key}.{knob}': {grains[knob]} must be a multiple of 2**arch.depth = {unit}")
    if grains["recipe"]["crop_px"] % unit:
        problems.append(f"{key}.recipe.crop_px': {grains['recipe']['crop_px']} must be a multiple of 2**arch.depth = {unit}")
    if 2 * grains["overlap_px"] >= grains["tile_px"]:
        problems.append(f"{key}.overlap_px': {grains['overlap_px']} must be below tile_px / 2 ({grains['tile_px'] / 2:g})")
    synthetic = grains["synthetic"]
    if synthetic["train_scenes"] + synthetic["val_scenes"] and synthetic["material"] not in materials:
        problems.append(f"{key}.synthetic.material': {synthetic['material']!r} is not among materials {sorted(materials)}")
    ranges = [("synthetic", synthetic["size_mm"])] + [(f"sets.{i}", s["size_mm"]) for i, s in enumerate(grains["sets"])]
    for where, (lo, hi) in ranges:
        if not lo < hi:
            problems.append(f"{key}.{where}.size_mm': the smallest size {lo} must be below the largest {hi}")
    for i, s in enumerate(grains["sets"]):
        if ("mm_per_px" in s) == ("mm_per_px_csv" in s):
            problems.append(f"{key}.sets.{i}': give the scale as mm_per_px or mm_per_px_csv (one of them)")
        if s["format"] == "coco" and "coco" not in s:
            problems.append(f"{key}.sets.{i}.coco': format coco needs the COCO file")
    if not any(s["split"] == "train" for s in grains["sets"]) and not synthetic["train_scenes"]:
        problems.append(f"{key}.sets': no training set (split: train) and no synthetic training scenes")
    return problems


def validate_config(cfg: Mapping[str, Any]) -> dict[str, Any]:
    """Validate ``cfg`` against the schema and the cross-key rules.

    Returns
    -------
    dict
        A deep copy of ``cfg``.

    Raises
    ------
    ConfigError
        Listing every problem found, one per line, each naming its key.
    """
    cfg = copy.deepcopy(dict(cfg))
    validator = Draft202012Validator(load_schema())
    errors = sorted(validator.iter_errors(cfg), key=lambda e: list(map(str, e.absolute_path)))
    problems = [_format(e) for e in errors]
    if not problems:
        problems = _cross_checks(cfg)
    if problems:
        raise ConfigError("invalid config:\n  " + "\n  ".join(problems))
    return cfg


def derived_seed(cfg: Mapping[str, Any], *names: str) -> int:
    """A 32-bit seed derived from the study seed and a path of names (stable across runs).

    ``derived_seed(cfg, "scenes", "ballast")`` always gives the same number for the same
    study seed, and different numbers for different names.
    """
    words = [cfg["study"]["seed"], *(zlib.crc32(n.encode()) for n in names)]
    # mixed by a SeedSequence so that nearby names give unrelated seeds
    return int(SeedSequence(words).generate_state(1)[0])
