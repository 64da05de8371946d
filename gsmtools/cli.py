"""The ``gsm`` command: thin verbs over the package.

::

    gsm doctor
    gsm config validate [CONFIG]
    gsm config init [PATH]
    gsm scenes generate --material M --out SCENES.h5 [--preview P.png] [--config CONFIG]
    gsm contours extract SCENES.h5 --out CONTOURS.h5 [--config CONFIG]
    gsm recognise FOLDER (--mm-per-px X | --board) --out CONTOURS.h5 [--method unet|classical|grains] [--material M]
                  [--size-mm MIN MAX] [--polarity lighter|darker|auto] [--gsd-png GSD.png]
                  [--score-threshold S] [--weights GRAINS.pt] [--config CONFIG]
    gsm library build CONTOURS.h5 --out LIB.h5 [--config CONFIG]
    gsm library query LIB.h5 [--size LO:HI] [--ei LO:HI] [--ai LO:HI] [--rg LO:HI] [--out sel.dxf] [--png sel.png]
    gsm library stats LIB.h5 [LIB.h5 ...] --png FIG.png --json STATS.json [--bins N]
    gsm shapes measure FILE(.dxf|.csv) --out OUT(.csv|.json) [--config CONFIG]
    gsm clumps LIB.h5 --out CLUMPS.h5 [--png P.png] [--config CONFIG]
    gsm sample NAME --coarse CLUMPS.h5 [--sand CLUMPS.h5] --out SAMPLE.h5 [--png P.png] [--config CONFIG]
    gsm pack SAMPLE.h5 --out PACK.h5 [--ranks N] [--checkpoint DIR] [--config CONFIG]
    gsm shear PACK.h5 [--sample SAMPLE.h5] --out SHEAR.h5 [--ranks N] [--checkpoint DIR] [--config CONFIG]
    gsm analyse NAME SHEAR.h5 [--pack PACK.h5] --out ANALYSIS.h5 [--config CONFIG]
    gsm export RUN.h5 --out DIR

Every verb that takes ``--config`` validates the whole config before it does any work.
Without ``--config`` it reads ``config/config.yaml`` of the working folder, else the
packaged demo config (``gsm config init`` copies it out to edit), and says on stderr which.
Numeric options are checked by the argument parser (``--mm-per-px 0``, ``nan`` or ``-1`` are
refused). Errors are printed as one message (no traceback) and give exit status 2; an
unexpected one names the verb and the exception's type, and ``GSM_DEBUG=1`` shows its
traceback.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from gsmtools.config import STUDY_CONFIG, ConfigError, default_config_path, derived_seed, load_config, study_config_path


def _number(text: str) -> float:
    """argparse type: a finite number."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def _positive(text: str) -> float:
    """argparse type: a finite number > 0."""
    value = _number(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"{text} is not allowed; give a number > 0")
    return value


def _fraction(text: str) -> float:
    """argparse type: a number in [0, 1]."""
    value = _number(text)
    if not 0 <= value <= 1:
        raise argparse.ArgumentTypeError(f"{text} is not allowed; give a number from 0 to 1")
    return value


def _count(text: str) -> int:
    """argparse type: a whole number >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text} is not allowed; give a whole number >= 1")
    return value


def _config(args: argparse.Namespace) -> dict:
    """The validated config of ``--config``, else of the fallback of :func:`study_config_path`, which is named
    on stderr."""
    if args.config is None:
        args.config = study_config_path()
        print(f"gsm: config {args.config}", file=sys.stderr)
    return load_config(args.config)


def _entry(cfg: dict, section: str, name: str, config_path: Path) -> dict:
    """``cfg[section][name]``, or a ConfigError that lists the names the config has."""
    if name not in cfg[section]:
        raise ConfigError(f"{section[:-1]} {name!r} is not in {config_path}; choose one of {sorted(cfg[section])}")
    return cfg[section][name]


def _add_config(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", type=Path, help=f"study config (default: {STUDY_CONFIG} if this folder has one, "
                   "else the packaged demo config)")


def cmd_doctor(args: argparse.Namespace) -> int:
    from gsmtools.doctor import report, run_checks

    text, status = report(run_checks())
    print(text)
    return status


def cmd_config_validate(args: argparse.Namespace) -> int:
    path = study_config_path(args.file)
    cfg = load_config(path)
    print(f"{path}: valid ({len(cfg['materials'])} materials, {len(cfg['samples'])} samples)")
    return 0


def cmd_config_init(args: argparse.Namespace) -> int:
    if args.path.exists():
        raise ValueError(f"{args.path} exists; give another path, or remove it first")
    args.path.parent.mkdir(parents=True, exist_ok=True)
    args.path.write_text(default_config_path().read_text())
    print(f"wrote {args.path} (the demo study's config; every key is described in gsmtools/config_schema.yaml)")
    return 0


def cmd_scenes_generate(args: argparse.Namespace) -> int:
    from gsmtools.pipeline import make_scenes

    cfg = _config(args)
    material = _entry(cfg, "materials", args.material, args.config)
    preview = args.preview or args.out.with_name(args.out.stem + "_preview.png")
    make_scenes(args.material, material, derived_seed(cfg, "scenes", args.material), args.out, preview)
    return 0


def cmd_contours_extract(args: argparse.Namespace) -> int:
    from gsmtools.pipeline import make_contours, material_config

    cfg = _config(args)
    make_contours(args.scenes, cfg["contours"], args.out, cfg["recognition"],
                  body_class=material_config(cfg, args.scenes)["class"])
    return 0


def cmd_recognise(args: argparse.Namespace) -> int:
    from gsmtools.pipeline import recognise_photos

    if (args.mm_per_px is None) == (not args.board):
        raise ValueError("give the scale with --mm-per-px X, or --board when a calibration board is in every picture")
    if args.weights is not None and args.method != "grains":
        raise ValueError("--weights names grain segmenter weights; it goes with --method grains")
    gsd_png = args.gsd_png or args.out.with_name(args.out.stem + "_gsd.png")
    n_images, n = recognise_photos(args.folder, args.out, args.method, args.material, args.mm_per_px, _config(args),
                                   args.score_threshold, args.size_mm, args.polarity, gsd_png, args.weights)
    print(f"recognised {n} particles in {n_images} images of {args.folder}; wrote {args.out} (grain sizes in its "
          f"group gsd) and {gsd_png}")
    return 0


def cmd_library_build(args: argparse.Namespace) -> int:
    from gsmtools.pipeline import make_library, material_config

    cfg = _config(args)
    make_library(args.contours, cfg["shapes"], material_config(cfg, args.contours)["library"], args.out)
    return 0


def cmd_library_query(args: argparse.Namespace) -> int:
    from gsmtools.library.query import query_library

    ranges = {k: v for k, v in (("size", args.size), ("EI", args.ei), ("AI", args.ai), ("Rg", args.rg)) if v}
    sel = query_library(args.library, ranges, out_dxf=args.out, out_png=args.png)
    print(f"{len(sel.number)} of the library's records match {ranges or 'no ranges'}")
    for path in (args.out, args.png):
        if path:
            print(f"wrote {path}")
    return 0


def cmd_library_stats(args: argparse.Namespace) -> int:
    from gsmtools.pipeline import make_library_stats

    make_library_stats(args.libraries, args.bins, args.png, args.json)
    print(f"wrote {args.png} and {args.json}")
    return 0


def cmd_shapes_measure(args: argparse.Namespace) -> int:
    from gsmtools.pipeline import measure_outline_file

    shapes = _config(args)["shapes"] if args.config is not None else None
    n = measure_outline_file(args.file, args.out, shapes)
    print(f"measured {n} contours from {args.file} into {args.out}")
    return 0


def cmd_clumps(args: argparse.Namespace) -> int:
    from gsmtools.clumps.knobs import clump_knobs
    from gsmtools.pipeline import make_clump_templates, material_config

    cfg = _config(args)
    png = args.png or args.out.with_suffix(".png")
    knobs = clump_knobs(cfg["clumps"], material_config(cfg, args.library)["class"])
    make_clump_templates(args.library, knobs, args.out, png)
    print(f"wrote {args.out} and {png}")
    return 0


def cmd_sample(args: argparse.Namespace) -> int:
    from gsmtools.dem.params import dem_knobs
    from gsmtools.pipeline import make_sample

    cfg = _config(args)
    sample = _entry(cfg, "samples", args.name, args.config)
    png = args.png or args.out.with_suffix(".png")
    make_sample(sample, dem_knobs(cfg["dem"], "sample"), derived_seed(cfg, "sample", args.name),
                args.coarse, args.sand, args.out, png)
    print(f"wrote {args.out} and {png}")
    return 0


def _run_stage(args: argparse.Namespace, stage: str, start: Path, sample_h5: Path) -> int:
    """Write the stage's parameters next to ``--out`` and run the MPI driver on ``--ranks`` ranks."""
    from gsmtools.dem.launch import run_driver
    from gsmtools.dem.params import dem_knobs
    from gsmtools.pipeline import make_stage_params

    cfg = _config(args)
    params = args.out.with_suffix(".json")
    checkpoint = args.checkpoint or args.out.with_name(args.out.stem + "_checkpoints")
    make_stage_params(stage, dem_knobs(cfg["dem"], stage), sample_h5, params)
    status = run_driver(args.ranks, [stage, str(start), str(args.out), "--params", str(params), "--checkpoint",
                                     str(checkpoint)])
    if status != 0:
        raise ValueError(f"{stage} of {start} stopped with exit status {status} (its messages are above); the same "
                         f"command resumes from the checkpoint in {checkpoint} where one was written")
    if checkpoint.is_dir() and not any(checkpoint.iterdir()):
        checkpoint.rmdir()
    print(f"wrote {args.out} (parameters in {params})")
    return 0


def cmd_pack(args: argparse.Namespace) -> int:
    return _run_stage(args, "pack", args.sample, args.sample)


def cmd_shear(args: argparse.Namespace) -> int:
    sample_h5 = args.sample or args.pack.with_name("sample.h5")
    if not sample_h5.is_file():
        raise ValueError(f"{sample_h5} is not a file; give the sample the packing started from with --sample")
    return _run_stage(args, "shear", args.pack, sample_h5)


def cmd_analyse(args: argparse.Namespace) -> int:
    from gsmtools.pipeline import make_analysis

    cfg = _config(args)
    make_analysis(args.shear, args.pack, args.name, _entry(cfg, "samples", args.name, args.config), cfg["analysis"],
                  args.out)
    print(f"wrote {args.out}")
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    from gsmtools.dem.export import export_run

    done = export_run(args.run, args.out)
    print(f"wrote {done.bodies} and {done.discs} ({len(done.frames)} frames, extended XYZ for OVITO), "
          f"{done.collection} and {done.frames[0].name} ... {done.frames[-1].name} (contacts, VTU for ParaView)")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="gsm", description="gsmtools: gravel-sand mixtures from photographs to DEM.")
    verbs = parser.add_subparsers(dest="verb", required=True)

    verbs.add_parser("doctor", help="check the installation").set_defaults(func=cmd_doctor)

    config = verbs.add_parser("config", help="study configs").add_subparsers(dest="action", required=True)
    p = config.add_parser("validate", help="validate a config against the schema")
    p.add_argument("file", type=Path, nargs="?", help=f"config file (default: {STUDY_CONFIG} if this folder has "
                   "one, else the packaged demo config)")
    p.set_defaults(func=cmd_config_validate)
    p = config.add_parser("init", help="write the demo study's config to edit for your own study")
    p.add_argument("path", type=Path, nargs="?", default=STUDY_CONFIG, help="where (default: %(default)s)")
    p.set_defaults(func=cmd_config_init)

    scenes = verbs.add_parser("scenes", help="synthetic scenes").add_subparsers(dest="action", required=True)
    p = scenes.add_parser("generate", help="seeded synthetic scenes of one material with ground truth")
    p.add_argument("--material", required=True)
    p.add_argument("--out", type=Path, required=True, help="scenes HDF5 file")
    p.add_argument("--preview", type=Path, help="preview PNG (default: next to --out)")
    _add_config(p)
    p.set_defaults(func=cmd_scenes_generate)

    contours = verbs.add_parser("contours", help="particle contours").add_subparsers(dest="action", required=True)
    p = contours.add_parser("extract", help="contours (mm) of the fully visible particles of a scenes file")
    p.add_argument("scenes", type=Path)
    p.add_argument("--out", type=Path, required=True)
    _add_config(p)
    p.set_defaults(func=cmd_contours_extract)

    p = verbs.add_parser("recognise", help="contours (mm) of the particles in a folder of photographs")
    p.add_argument("folder", type=Path, help="folder of .png/.jpg/.tif photographs")
    p.add_argument("--mm-per-px", type=_positive, help="scale of the photographs, mm per pixel (> 0)")
    p.add_argument("--board", action="store_true", help="find the scale from the calibration board in each photo")
    p.add_argument("--out", type=Path, required=True, help="contours file U_m (HDF5) for `gsm library build`")
    p.add_argument("--method", choices=["unet", "classical", "grains"], default="unet",
                   help="detector + U-Net (shipped weights; whole particles for shape libraries), the classical "
                   "watershed baseline, or the grain segmenter (every visible grain of a real photo, touching ones "
                   "split; docs/recognition.md: the grain segmenter)")
    p.add_argument("--material", default="cobble", choices=["ballast", "cobble", "sand"],
                   help="whose weights and class to use (default: %(default)s)")
    p.add_argument("--score-threshold", type=_fraction, help="least detection score kept (default: the config's "
                   "recognition.detector.score_threshold; on real photos the count follows it, "
                   "docs/recognition.md); for --method grains the least interior probability of a grain's core "
                   "(recognition.grains.interior_threshold)")
    p.add_argument("--weights", type=Path, help="--method grains: segmenter weights other than the shipped ones")
    p.add_argument("--gsd-png", type=Path, help="figure of each photo's grain-size distribution (default: next to "
                   "--out, named <out stem>_gsd.png)")
    p.add_argument("--size-mm", type=_positive, nargs=2, metavar=("MIN", "MAX"),
                   help="equivalent diameters of the grains to find, mm: the networks look at each photo resampled "
                   "to this range, and only particles in it are kept (docs/recognition.md: your own photos); "
                   "--method grains without it looks for grains from min_grain_px (16) pixels across to half the "
                   "photo's shorter side")
    p.add_argument("--polarity", choices=["lighter", "darker", "auto"],
                   help="classical: particles lighter or darker than the ground (default: the config's "
                   "recognition.classical.polarity)")
    _add_config(p)
    p.set_defaults(func=cmd_recognise)

    library = verbs.add_parser("library", help="shape libraries").add_subparsers(dest="action", required=True)
    p = library.add_parser("build", help="measure a contours file into a shape library")
    p.add_argument("contours", type=Path)
    p.add_argument("--out", type=Path, required=True)
    _add_config(p)
    p.set_defaults(func=cmd_library_build)
    p = library.add_parser("query", help="select records by ranges; draw them and export DXF")
    p.add_argument("library", type=Path)
    for flag, what in (("--size", "equivalent diameter, mm"), ("--ei", "EI"), ("--ai", "AI"), ("--rg", "Rg")):
        p.add_argument(flag, metavar="LO:HI", help=f"range of {what}; either end may be left open")
    p.add_argument("--out", type=Path, help="DXF file of the selected contours (closed polylines, mm)")
    p.add_argument("--png", type=Path, help="picture of the selection")
    p.set_defaults(func=cmd_library_query)
    p = library.add_parser("stats", help="densities of EI, AI, Rg with normal and Lorentz fits (paper Fig. 11)")
    p.add_argument("libraries", type=Path, nargs="+")
    p.add_argument("--png", type=Path, required=True)
    p.add_argument("--json", type=Path, required=True)
    p.add_argument("--bins", type=_count, default=20, help="histogram bins (default: %(default)s)")
    p.set_defaults(func=cmd_library_stats)

    shapes = verbs.add_parser("shapes", help="shape indexes").add_subparsers(dest="action", required=True)
    p = shapes.add_parser("measure", help="EI, AI, Rg and size of outlines from a DXF or CSV file")
    p.add_argument("file", type=Path, help="DXF with closed polylines, or CSV with columns contour_id,x,y (mm)")
    p.add_argument("--out", type=Path, required=True, help="CSV or JSON, by suffix")
    p.add_argument("--config", type=Path, default=None, help="take the shape-index settings from this config")
    p.set_defaults(func=cmd_shapes_measure)

    p = verbs.add_parser("clumps", help="multisphere clump templates of a shape library")
    p.add_argument("library", type=Path)
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--png", type=Path, help="picture of some templates (default: next to --out)")
    _add_config(p)
    p.set_defaults(func=cmd_clumps)

    p = verbs.add_parser("sample", help="a DEM sample of the config's Table 1, placed loose in its box")
    p.add_argument("name", help="sample name in the config, e.g. SC10B")
    p.add_argument("--coarse", type=Path, required=True, help="clump templates of the coarse material")
    p.add_argument("--sand", type=Path, help="clump templates of the sand (needed when SC > 0)")
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--png", type=Path)
    _add_config(p)
    p.set_defaults(func=cmd_sample)

    for stage, start, what in (("pack", "sample", "a generated sample (`gsm sample`)"),
                               ("shear", "pack", "a packing run file (`gsm pack`)")):
        p = verbs.add_parser(stage, help=f"the {stage} stage of the biaxial test in LAMMPS, from {what}, as rule "
                             f"{stage} runs it (docs/dem.md)")
        p.add_argument(start, type=Path, help=f"{what.split(' (')[0]}, HDF5")
        if stage == "shear":
            p.add_argument("--sample", type=Path, help="the sample it was packed from, for the timestep (default: "
                           "sample.h5 next to the packing, as the rules lay them out)")
        p.add_argument("--out", type=Path, required=True, help=f"{stage} run file (HDF5); its parameters are written "
                       "next to it as JSON")
        p.add_argument("--ranks", type=_count, default=1, help="MPI ranks (default: %(default)s)")
        p.add_argument("--checkpoint", type=Path, help="checkpoint folder; a stopped run resumes from it (default: "
                       "<out stem>_checkpoints next to --out)")
        _add_config(p)
        p.set_defaults(func=cmd_pack if stage == "pack" else cmd_shear)

    p = verbs.add_parser("analyse", help="macro and micro analysis of a shearing run file (paper Eqs. 13-28)")
    p.add_argument("name", help="sample name in the config, e.g. SC10B")
    p.add_argument("shear", type=Path, help="the sample's shearing run file")
    p.add_argument("--pack", type=Path, help="its packing run file (its summary is kept with the analysis)")
    p.add_argument("--out", type=Path, required=True, help="analysis HDF5 file")
    _add_config(p)
    p.set_defaults(func=cmd_analyse)

    p = verbs.add_parser("export", help="a run file's frames for OVITO (extended XYZ) and ParaView (VTU contacts)")
    p.add_argument("run", type=Path, help="a packing or shearing run file")
    p.add_argument("--out", type=Path, required=True, help="folder for bodies.xyz, discs.xyz, contacts.pvd and "
                   "contacts_NNNN.vtu (format in gsmtools/dem/export.py)")
    p.set_defaults(func=cmd_export)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``gsm`` console script."""
    args = build_parser().parse_args(argv)
    verb = " ".join(v for v in (args.verb, getattr(args, "action", None)) if v)
    try:
        return args.func(args)
    except Exception as exc:  # one message and exit status 2; the traceback on request
        if os.environ.get("GSM_DEBUG", "") not in ("", "0"):
            raise
        if isinstance(exc, (ConfigError, ValueError, OSError)):  # the errors that name their file or key
            print(f"gsm {verb}: error: {exc}", file=sys.stderr)
        else:
            print(f"gsm {verb}: unexpected error: {type(exc).__name__}: {exc}; rerun with GSM_DEBUG=1 for the "
                  "traceback (and report it, with the input, if the input looks right)", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
