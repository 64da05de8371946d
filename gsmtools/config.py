"""Load and validate a study config before anything runs.

The schema (``gsmtools/config_schema.yaml``, also reachable as ``config/schema.yaml``) types
and ranges every knob and forbids unknown keys; :func:`validate_config` adds the checks that
span several keys. Every failure raises :class:`ConfigError` whose message names the key,
the value, and what is allowed.

Stricter than YAML and JSON Schema alone:

- a number must be finite (``.nan`` and ``.inf`` are refused) and an integer key takes
  only integers (``2.0`` is refused, although JSON Schema counts it as an integer);
- a key given twice in one mapping of a file is refused with both line numbers (YAML
  itself lets the last one win);
- a file larger than :data:`MAX_CONFIG_BYTES`, or a config that expands to more than
  :data:`MAX_CONFIG_VALUES` values (YAML aliases can make a small file expand
  exponentially, the "billion laughs"), is refused before it is walked;
- a sample whose box and body sizes imply more than :data:`MAX_BODIES` bodies is refused
  before anything is allocated.
"""

from __future__ import annotations

import copy
import math
import reprlib
import zlib
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

import yaml
from jsonschema import Draft202012Validator, validators
from jsonschema.exceptions import ValidationError
from numpy.random import SeedSequence

MAX_CONFIG_BYTES = 1_000_000
"""Largest config file read, bytes (the demo's is 6 kB)."""

MAX_CONFIG_VALUES = 100_000
"""Most values (mappings, lists and scalars, aliases counted as often as they are used) a
config may expand to; the demo's holds about 300."""

SAMPLE_KNOBS = ("scale", "boxes", "coarse_size_m", "fine_size_m", "density_kg_m3", "packed_solid_fraction",
                "loose_factor")
"""The ``dem`` knobs that make a sample (box, body sizes, density, placement): shared by every
sample of a study, so a sample's own ``dem`` (or a sweep) may not change them."""

MAX_SWEEP_POINTS = 1000
"""Most samples one sweep may expand into."""

MAX_BODIES = 10_000_000
"""Most bodies one sample may hold (estimate: :func:`estimated_bodies`). The
paper's largest samples (0.60 m x 1.20 m, SC = 30 %) hold about 1.1e5; a box or size that
gives more than 1e7 is almost always a typo (a box in mm, a size in m too small)."""


class ConfigError(ValueError):
    """A config value that is not allowed; the message names the key and the fix."""


class _ConfigLoader(yaml.SafeLoader):
    """YAML's safe loader, refusing a key given twice in one mapping (naming both lines)."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        first_line: dict[tuple[str, str], int] = {}
        for key_node, _ in node.value:
            if not isinstance(key_node, yaml.ScalarNode) or key_node.tag == "tag:yaml.org,2002:merge":
                continue
            line = key_node.start_mark.line + 1
            key = (key_node.tag, key_node.value)
            if key in first_line:
                raise ConfigError(f"key {key_node.value!r} is given twice in one mapping, at lines "
                                  f"{first_line[key]} and {line}; keep one of them")
            first_line[key] = line
        return super().construct_mapping(node, deep=deep)


def read_yaml(path: str | Path) -> Any:
    """The data of a YAML file, read with the checks of the module docstring.

    Raises
    ------
    ConfigError
        Naming the file: missing, too large, not YAML, a key given twice, or expanding to
        too many values.
    """
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_CONFIG_BYTES:
            raise ConfigError(f"config file {path} has {size} bytes, more than the {MAX_CONFIG_BYTES} a config may "
                              "have; is it the right file?")
        text = path.read_text()
    except FileNotFoundError:
        raise ConfigError(f"config file {path} does not exist") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"config file {path} cannot be read ({exc})") from None
    try:
        data = yaml.load(text, Loader=_ConfigLoader)  # noqa: S506 (a SafeLoader subclass)
    except ConfigError as exc:
        raise ConfigError(f"config file {path}: {exc}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"config file {path} is not valid YAML: {exc}") from None
    except RecursionError:
        raise ConfigError(f"config file {path} is nested too deeply to be a config") from None
    _check_expansion(data, f"config file {path}")
    return data


def _check_expansion(data: Any, where: str) -> None:
    """Refuse ``data`` when it expands to more than MAX_CONFIG_VALUES values, or holds itself.

    Shared parts (YAML aliases) are counted each time they are used, but each is walked once,
    so the check takes time in proportion to the file, however much it expands.
    """
    size: dict[int, int] = {}
    open_: set[int] = set()
    stack = [(data, False)]
    while stack:
        obj, done = stack.pop()
        if not isinstance(obj, (dict, list)):
            continue
        children = [*obj.keys(), *obj.values()] if isinstance(obj, dict) else obj
        if done:
            open_.discard(id(obj))
            size[id(obj)] = 1 + sum(size.get(id(c), 1) for c in children)
            if size[id(obj)] > MAX_CONFIG_VALUES:
                raise ConfigError(f"{where} expands to more than {MAX_CONFIG_VALUES} values (YAML aliases * repeating "
                                  "large parts?); a study config holds a few hundred: write the values out")
        elif id(obj) in open_:
            raise ConfigError(f"{where} contains itself (a YAML alias * inside its own anchor &)")
        elif id(obj) not in size:
            open_.add(id(obj))
            stack.append((obj, True))
            stack.extend((c, False) for c in children)


def _finite_number(checker: Any, instance: Any) -> bool:
    return isinstance(instance, (int, float)) and not isinstance(instance, bool) and math.isfinite(instance)


def _strict_integer(checker: Any, instance: Any) -> bool:
    return isinstance(instance, int) and not isinstance(instance, bool)


_Validator = validators.extend(
    Draft202012Validator,
    type_checker=Draft202012Validator.TYPE_CHECKER.redefine_many(
        {"number": _finite_number, "integer": _strict_integer}),
)
"""JSON Schema validation where a number is finite and an integer is written as one."""

_REPR = reprlib.Repr()
_REPR.maxstring = _REPR.maxother = 60
_REPR.maxlist = _REPR.maxdict = 4
_REPR.maxlevel = 2
_short = _REPR.repr
"""repr of a value, cut short (a value in a message is never longer than a line)."""


def load_schema() -> dict[str, Any]:
    """The study schema as a dictionary."""
    text = resources.files("gsmtools").joinpath("config_schema.yaml").read_text()
    return yaml.safe_load(text)


STUDY_CONFIG = Path("config/config.yaml")
"""Where a study keeps its config, relative to the folder it runs in (Snakemake's convention)."""


def default_config_path() -> Path:
    """The packaged demo study config (the repository's ``config/config.yaml`` links to it)."""
    return Path(__file__).with_name("default_config.yaml")


def sand_material(cfg: Mapping[str, Any]) -> str | None:
    """Name of the study's sand: the material of class ``sand`` (at most one, :func:`validate_config`)."""
    return next((m for m, mcfg in cfg["materials"].items() if mcfg["class"] == "sand"), None)


def study_config_path(path: str | Path | None = None) -> Path:
    """The config a command uses: ``path`` when given, else the working folder's
    ``config/config.yaml``, else the packaged demo config (so ``gsm`` works outside a study)."""
    if path is not None:
        return Path(path)
    return STUDY_CONFIG if STUDY_CONFIG.is_file() else default_config_path()


def load_config(path: str | Path) -> dict[str, Any]:
    """Read a YAML config file and validate it; return the validated dictionary."""
    path = Path(path)
    data = read_yaml(path)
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
        kind = {"number": "a finite number", "integer": "an integer (no decimal point)"}
        parts.insert(0, kind.get(schema["type"], f"a {schema['type']}"))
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
    if error.validator == "pattern":
        return f"config key '{key}': {_short(error.instance)} does not match {error.validator_value!r}"
    if error.validator == "propertyNames":
        return f"config key '{key}': {error.message}"
    return f"config key '{key}': {_short(error.instance)} is not allowed{_schema_hint(error)}"


def _cross_checks(cfg: Mapping[str, Any]) -> list[str]:
    """Rules that involve more than one key."""
    problems = []
    materials = cfg["materials"]
    sands = [m for m, mcfg in materials.items() if mcfg["class"] == "sand"]
    if len(sands) > 1:
        problems.append(f"config key 'materials': {sands} are all of class sand; a study has one sand (the fines of "
                        "every sample), so give the others class coarse")
    for name, sample in cfg["samples"].items():
        if sample["coarse"] not in materials:
            problems.append(f"config key 'samples.{name}.coarse': {sample['coarse']!r} is not among materials "
                            f"{sorted(materials)}")
        elif materials[sample["coarse"]]["class"] != "coarse":
            problems.append(f"config key 'samples.{name}.coarse': material {sample['coarse']!r} is of class sand; "
                            "name a material of class coarse")
        if sample["sand_content_percent"] > 0 and not sands:
            problems.append(f"config key 'samples.{name}.sand_content_percent': sand content needs a material of "
                            "class sand")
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
            f"config key 'dem.fine_size_m': {dem['fine_size_m']} must be smaller than dem.coarse_size_m "
            f"({dem['coarse_size_m']})"
        )
    for knob in ("output_strain_interval", "checkpoint_strain_interval"):
        if dem[knob] > dem["final_axial_strain"]:
            problems.append(
                f"config key 'dem.{knob}': {dem[knob]} exceeds dem.final_axial_strain ({dem['final_axial_strain']})"
            )
    inertial = (dem["axial_strain_rate_per_s"] * dem["coarse_size_m"]
                * math.sqrt(dem["density_kg_m3"] / dem["confining_stress_Pa"]))
    if inertial > dem["max_inertial_number"]:
        problems.append(
            f"config key 'dem.axial_strain_rate_per_s': {dem['axial_strain_rate_per_s']} /s gives the inertial number "
            f"I = rate d sqrt(rho / p) = {inertial:.2e}, above dem.max_inertial_number = "
            f"{dem['max_inertial_number']:.1e} (quasi-static: 1e-3); lower the rate to at most "
            f"{dem['max_inertial_number'] / inertial * dem['axial_strain_rate_per_s']:.3g} /s, "
            f"or raise the limit knowingly"
        )
    for name, box in dem["boxes"].items():
        if box["width_m"] < 4 * dem["coarse_size_m"] or box["height_m"] < 4 * dem["coarse_size_m"]:
            problems.append(f"config key 'dem.boxes.{name}': a box must be at least 4 coarse diameters wide and high")
    if not problems:
        problems = _body_count_checks(cfg)
    return problems


def estimated_bodies(cfg: Mapping[str, Any], sample: str) -> tuple[float, float]:
    """Coarse and sand bodies of a sample, before rounding: ``(n_coarse, n_sand)``.

    The bodies' solid area ``packed_solid_fraction W H`` (of the box ``dem.scale`` picks)
    split by sand content: ``n_coarse = (1 - SC) A / a_c``, ``n_sand = SC A / a_s``, with
    ``a = pi d^2 / 4``; :func:`gsmtools.dem.sample.body_counts` rounds the same counts
    (tests/reliability hold the two together).
    """
    dem = cfg["dem"]
    box = dem["boxes"][dem["scale"]]
    area = dem["packed_solid_fraction"] * box["width_m"] * box["height_m"]
    sc = cfg["samples"][sample]["sand_content_percent"] / 100
    return ((1 - sc) * area / (math.pi / 4 * dem["coarse_size_m"] ** 2),
            sc * area / (math.pi / 4 * dem["fine_size_m"] ** 2))


def _body_count_checks(cfg: Mapping[str, Any]) -> list[str]:
    """Samples too large to generate: the estimated body count against MAX_BODIES."""
    dem = cfg["dem"]
    box = dem["boxes"][dem["scale"]]
    problems = []
    for name in cfg["samples"]:
        n_coarse, n_sand = estimated_bodies(cfg, name)
        if n_coarse + n_sand > MAX_BODIES:
            problems.append(
                f"config key 'samples.{name}': its {box['width_m']:g} m x {box['height_m']:g} m box (dem.boxes."
                f"{dem['scale']}) would hold about {n_coarse + n_sand:.2g} bodies ({n_coarse:.2g} coarse of "
                f"{dem['coarse_size_m']:g} m, {n_sand:.2g} sand of {dem['fine_size_m']:g} m at solid fraction "
                f"{dem['packed_solid_fraction']:g}), more than the {MAX_BODIES:.0e} a sample may hold "
                "(gsmtools.config.MAX_BODIES); check the box (metres) and dem.coarse_size_m, dem.fine_size_m"
            )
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
        problems.append(f"{key}.recipe.crop_px': {grains['recipe']['crop_px']} must be a multiple of "
                        f"2**arch.depth = {unit}")
    if 2 * grains["overlap_px"] >= grains["tile_px"]:
        problems.append(f"{key}.overlap_px': {grains['overlap_px']} must be below tile_px / 2 "
                        f"({grains['tile_px'] / 2:g})")
    synthetic = grains["synthetic"]
    if synthetic["train_scenes"] + synthetic["val_scenes"] and synthetic["material"] not in materials:
        problems.append(f"{key}.synthetic.material': {synthetic['material']!r} is not among materials "
                        f"{sorted(materials)}")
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
    _check_expansion(cfg, "the config")
    cfg = copy.deepcopy(dict(cfg))
    validator = _Validator(load_schema())
    errors = sorted(validator.iter_errors(cfg), key=lambda e: list(map(str, e.absolute_path)))
    problems = [_format(e) for e in errors]
    if not problems:
        problems = _expand_sweeps(cfg) or _sample_dem_problems(cfg, validator) or _cross_checks(cfg)
    if problems:
        raise ConfigError("invalid config:\n  " + "\n  ".join(problems))
    return cfg


def sample_dem(cfg: Mapping[str, Any], sample: str) -> dict[str, Any]:
    """The ``dem`` section as sample ``sample`` sees it: the study's, with the sample's own values over it."""
    return {**cfg["dem"], **cfg["samples"][sample].get("dem", {})}


def _sweep_values(spec: Any) -> list[Any]:
    """A sweep's values: the list given, or ``from, from + step, ...`` up to ``to`` of a range."""
    if isinstance(spec, list):
        return spec
    n = math.floor((spec["to"] - spec["from"]) / spec["step"] + 1e-9)
    return [float(f"{spec['from'] + k * spec['step']:.12g}") for k in range(max(n + 1, 0))]


def _token(value: Any) -> str:
    """A value as a piece of a sample name: 0.3 -> 0p3, 2e5 -> 200000, True -> true."""
    text = str(value).lower() if isinstance(value, bool) else f"{value:g}"
    return text.replace(".", "p").replace("+", "").replace("-", "m")


def sweep_sample_name(coarse: str, sand_content: float, dem: Mapping[str, Any]) -> str:
    """Name of a sweep's sample as the paper names its samples: ``SC25B`` (25 % sand in ballast),
    ``SC20C-friction_shearing-0p3`` (20 % in cobble, shearing friction 0.3)."""
    return f"SC{_token(sand_content)}{coarse[0].upper()}" + "".join(f"-{k}-{_token(v)}" for k, v in sorted(dem.items()))


def _expand_sweeps(cfg: dict[str, Any]) -> list[str]:
    """Add the samples of every sweep to ``cfg["samples"]``; the problems found (a sweep too large or
    empty, a name a sample already holds with other values). A point without dem values that a
    sample of the same coarse material and sand content already is stays that sample, with the
    sample's own dem values."""
    problems = []
    for sweep, spec in cfg.get("sweeps", {}).items():
        contents = _sweep_values(spec["sand_content_percent"])
        knobs = {k: _sweep_values(v) for k, v in spec.get("dem", {}).items()}
        points = [{}]
        for knob, values in sorted(knobs.items()):
            points = [{**p, knob: v} for p in points for v in values]
        total = len(spec["coarse"]) * len(contents) * len(points)
        if total == 0 or total > MAX_SWEEP_POINTS:
            problems.append(f"config key 'sweeps.{sweep}': {total} samples; a sweep gives 1 to {MAX_SWEEP_POINTS} "
                            "(check each range's from, to and step)")
            continue
        bad = [c for c in contents if not 0 <= c <= 100]
        if bad:
            problems.append(f"config key 'sweeps.{sweep}.sand_content_percent': {bad} outside 0-100 %")
            continue
        for coarse in spec["coarse"]:
            for sc in contents:
                for dem in points:
                    name = sweep_sample_name(coarse, sc, dem)
                    entry = {"coarse": coarse, "sand_content_percent": sc, **({"dem": dem} if dem else {})}
                    held = cfg["samples"].setdefault(name, entry)
                    # a point of no dem values that samples holds is that sample, its own dem values kept
                    # (e.g. a study whose SC30C shears at a rate of its own)
                    if held != entry and (dem or {k: v for k, v in held.items() if k != "dem"} != entry):
                        problems.append(f"config key 'sweeps.{sweep}': it makes sample {name}, which samples "
                                        f"holds with other values ({cfg['samples'][name]}); rename that sample")
    return problems


def _sample_dem_problems(cfg: Mapping[str, Any], validator: Any) -> list[str]:
    """A sample's own ``dem`` values: dem keys other than those that make a sample, valid as the dem section."""
    problems = []
    for name, sample in cfg["samples"].items():
        own = sample.get("dem")
        if not own:  # the study's dem section, validated already
            continue
        key = f"samples.{name}.dem"
        fixed = sorted(set(own) & set(SAMPLE_KNOBS))
        if fixed:
            problems.append(f"config key '{key}': {fixed} make the sample and are the same for every sample; set "
                            "them in the dem section")
            continue
        alone = {k: v for k, v in sample.items() if k != "dem"}
        probe = {**cfg, "dem": sample_dem(cfg, name), "samples": {name: alone}}
        probe.pop("sweeps", None)
        for error in validator.iter_errors(probe):
            if error.absolute_path and error.absolute_path[0] == "dem":
                text = _format(error).replace("config key 'dem", f"config key '{key}", 1)
                problems.append(text.replace(" under dem;", f" under {key};", 1))
    return problems


def typed_overrides(values: Mapping[str, Any]) -> dict[str, Any]:
    """Values given on Snakemake's command line, typed as the config file would type them.

    Snakemake reads a nested value of ``--config`` (``--config 'dem={mpi_tasks: 2}'``) with
    YAML's base loader, which leaves every scalar a string (``'2'``); each such string that
    YAML would read as a number or a boolean is turned into one here (``2``), as in a file.

    Raises
    ------
    ConfigError
        When the values expand to too many (YAML aliases; see the module docstring).
    """
    _check_expansion(dict(values), "the --config values")

    def typed(value: Any) -> Any:
        if isinstance(value, dict):
            return {k: typed(v) for k, v in value.items()}
        if isinstance(value, list):
            return [typed(v) for v in value]
        if isinstance(value, str):
            try:
                scalar = yaml.safe_load(value)
            except yaml.YAMLError:
                return value
            return scalar if isinstance(scalar, (bool, int, float)) else value
        return value

    return typed(dict(values))


def derived_seed(cfg: Mapping[str, Any], *names: str) -> int:
    """A 32-bit seed derived from the study seed and a path of names (stable across runs).

    ``derived_seed(cfg, "scenes", "ballast")`` always gives the same number for the same
    study seed, and different numbers for different names.
    """
    words = [cfg["study"]["seed"], *(zlib.crc32(n.encode()) for n in names)]
    # mixed by a SeedSequence so that nearby names give unrelated seeds
    return int(SeedSequence(words).generate_state(1)[0])


def replicate_runs(cfg: Mapping[str, Any]) -> list[str]:
    """Names of every run of the study: each sample, then its replicates ``{sample}_r2``, ``{sample}_r3``, ...

    Replicate 1 of a sample is the sample's own name (its files and seed are the same whatever
    ``study.replicates`` is, so raising it runs only the new replicates); replicate k > 1 is
    ``{sample}_r{k}``, a name that no sample may have (the schema refuses it).
    """
    count = int(cfg["study"].get("replicates", 1))
    return [name if k == 1 else f"{name}_r{k}" for name in cfg["samples"] for k in range(1, count + 1)]


def run_sample(run: str) -> tuple[str, int]:
    """The sample and replicate number of a run name of :func:`replicate_runs`: ``("SC10B", 2)`` for ``SC10B_r2``."""
    base, sep, k = run.rpartition("_r")
    if sep and k.isdigit() and int(k) >= 2:
        return base, int(k)
    return run, 1
