"""One function per workflow rule: what ``workflow/scripts/*.py`` and ``gsm`` verbs call.

Each takes the validated config section(s) its rule declares as ``params`` (so that a
changed knob reruns exactly the rules that use it), turns them into the stage's settings
object, does the work and writes its outputs atomically. Progress goes to stderr, which
the rule scripts send to the rule's log.
"""

from __future__ import annotations

import functools
import json
import logging
import os
import sys
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import h5py
import numpy as np

from gsmtools.analysis.frames import read_run
from gsmtools.analysis.run import AnalysisSettings, analyse_run
from gsmtools.analysis.series import read_series, write_series
from gsmtools.analysis.table import write_table
from gsmtools.dem.params import stage_params
from gsmtools.dem.sample import BodyTemplates, SampleSpec, generate_sample, write_sample
from gsmtools.dem.stages import StageParams
from gsmtools.io.atomic import atomic_path
from gsmtools.io.h5 import open_h5
from gsmtools.library.measure_file import measure_outlines
from gsmtools.library.store import build_library, read_library
from gsmtools.recognition import shipped_weights
from gsmtools.scenes.shape_model import ShapeModel
from gsmtools.shapes.indexes import ShapeIndexSettings

if TYPE_CHECKING:  # drawing and image modules load matplotlib / OpenCV: each rule's function imports its own
    from gsmtools.scenes.synthetic import SceneSettings

log = logging.getLogger("gsmtools")

PathLike = str | os.PathLike


def _progress() -> None:
    """Send INFO messages of gsmtools to stderr (once)."""
    if not log.handlers:
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("%(asctime)s %(message)s", "%H:%M:%S"))
        log.addHandler(handler)
        log.setLevel(logging.INFO)


def scene_settings(material_cfg: Mapping[str, Any]) -> SceneSettings:
    """Scene settings of ``materials.<material>`` (its ``scenes`` and ``shape``)."""
    from gsmtools.scenes.synthetic import SceneSettings

    return SceneSettings(**material_cfg["scenes"], shape=ShapeModel(**material_cfg["shape"]))


def make_scenes(material: str, material_cfg: Mapping[str, Any], seed: int, out_scenes: PathLike,
                out_preview: PathLike) -> None:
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
    from gsmtools.scenes.synthetic import generate_scenes, write_preview, write_scenes

    _progress()
    settings = scene_settings(material_cfg)
    log.info("generating %d %s scenes of %d px (seed %d)", settings.count, material, settings.image_size_px, seed)
    scenes = generate_scenes(material, settings, seed)
    visible = sum(int(s.fully_visible.sum()) for s in scenes)
    log.info("%d particles, %d fully visible", sum(len(s.classes) for s in scenes), visible)
    write_scenes(out_scenes, material, scenes, {"material": dict(material_cfg), "seed": seed})
    write_preview(out_preview, scenes)
    log.info("wrote %s and %s", out_scenes, out_preview)


def make_contours(scenes_path: PathLike, contours_cfg: Mapping[str, Any], out_path: PathLike,
                  recognition_cfg: Mapping[str, Any] | None = None, inputs: Mapping[str, PathLike] | None = None, *,
                  body_class: str) -> None:
    """Rule ``contours``: contours (mm) U_m of the particles of a scenes file.

    ``contours.source`` chooses how: ``ground_truth`` (masks of the fully visible
    particles), ``unet`` (the U-Net on the boxes of ``inputs["detections"]``, or of a
    detection run here when that is absent) or ``classical`` (the OpenCV baseline,
    ``recognition.classical``). ``inputs`` may name ``detections``, ``detector`` and
    ``unet`` files (``grains`` for source ``grains``, the grain segmenter,
    ``recognition.grains``); missing weights are the shipped ones. ``body_class`` (the
    config's ``materials.<material>.class``) is the class the classical and grain
    recognisers give their contours.
    """
    from gsmtools.recognition.contours import ContourSettings, extract_ground_truth

    _progress()
    cfg = dict(contours_cfg)
    source = cfg.pop("source")
    settings = ContourSettings(**cfg)
    provenance = {"contours": dict(contours_cfg), "recognition": dict(recognition_cfg or {})}
    if source == "ground_truth":
        n = extract_ground_truth(scenes_path, out_path, settings, provenance)
    elif recognition_cfg is None:
        raise ValueError(f"contours.source {source!r} needs the config's recognition section")
    else:
        from gsmtools.recognition.classical import ClassicalRecogniser, ClassicalSettings
        from gsmtools.recognition.recognise import classical_contours, scene_contours, unet_contours

        with h5py.File(scenes_path, "r") as f:
            material = str(f.attrs["material"])
        if source == "classical":
            rec = ClassicalRecogniser(ClassicalSettings(**recognition_cfg["classical"], cls=body_class))
            n = classical_contours(scenes_path, rec, settings, out_path, provenance)
        elif source == "grains":  # no size range: min_grain_px to half a scene's side (gsmtools.recognition.grains)
            weights = dict(inputs or {}).get("grains", shipped_weights("grains"))
            rec = grain_recogniser(weights, recognition_cfg["grains"], None, None, body_class,
                                   min_area_px=settings.min_area_px)
            n = scene_contours(scenes_path, rec, "grains", settings, out_path, provenance)
        else:
            files = dict(inputs or {})
            detector = files.get("detector", shipped_weights("detector", material))
            unet = files.get("unet", shipped_weights("unet", material))
            with tempfile.TemporaryDirectory() as tmp:
                detections = files.get("detections")
                if detections is None:  # no D_m given (the gsm verb): detect into a scratch file
                    detections = Path(tmp) / "detections.h5"
                    make_detections(scenes_path, detector, recognition_cfg["detector"], detections)
                n = unet_contours(scenes_path, detections, detector, unet, settings, out_path, provenance)
    log.info("wrote %d contours (%s) from %s to %s", n, source, scenes_path, out_path)


def make_detections(scenes_path: PathLike, detector_path: PathLike, detector_cfg: Mapping[str, Any],
                    out_path: PathLike) -> None:
    """Rule ``detections``: boxes and scores D_m of the YOLO-style detector on every image of a scenes file."""
    _progress()
    from gsmtools.recognition.recognise import detect_scenes

    n = detect_scenes(scenes_path, detector_path, detector_cfg["score_threshold"], detector_cfg["nms_iou"], out_path,
                      {"detector": dict(detector_cfg), "weights": os.fspath(detector_path)}, detector_cfg["flip_tta"])
    log.info("wrote %d boxes from %s to %s", n, scenes_path, out_path)


def recognise_photos(folder: PathLike, out_path: PathLike, method: str, material: str, mm_per_px: float | None,
                     cfg: Mapping[str, Any], score_threshold: float | None = None,
                     size_range_mm: tuple[float, float] | None = None, polarity: str | None = None,
                     gsd_png: PathLike | None = None, grains_weights: PathLike | None = None) -> tuple[int, int]:
    """``gsm recognise``: contours of the particles in a folder of photographs, with each
    photo's grain-size distribution; returns (images, contours).

    ``mm_per_px`` None: each photo's scale comes from its calibration board. ``method``
    ``unet`` uses the shipped weights of ``material``; ``classical`` the baseline with
    ``recognition.classical``; ``grains`` the grain segmenter (``recognition.grains``,
    shipped weights or ``grains_weights``). ``score_threshold`` overrides
    ``recognition.detector.score_threshold`` (unet) or ``recognition.grains.interior_threshold``
    (grains); ``polarity`` overrides ``recognition.classical.polarity``. ``size_range_mm``
    (smallest, largest equivalent diameter, mm): the networks see each photo resampled to
    it (unet: the range's geometric mean becomes their median training particle; grains:
    the smallest becomes ``min_grain_px``), and only particles in the range are kept
    (gsmtools.recognition.recognise.within_sizes); without it the grain segmenter finds
    the zoom from each photo. ``gsd_png``: where to draw the grain-size distributions.
    """
    from gsmtools.recognition.contours import ContourSettings

    _progress()
    from gsmtools.recognition.classical import ClassicalRecogniser, ClassicalSettings
    from gsmtools.recognition.recognise import NeuralRecogniser, recognise_folder

    rec_cfg = cfg["recognition"]
    if material not in cfg["materials"]:
        raise ValueError(f"material {material!r} is not in the config's materials {sorted(cfg['materials'])}; "
                         "give --material one of them, or a --config that lists it")
    cls = cfg["materials"][material]["class"]
    det = rec_cfg["detector"]
    if method not in ("unet", "classical", "grains"):
        raise ValueError(f"method must be 'unet', 'classical' or 'grains', got {method!r}")
    weights = {"unet": (shipped_weights("detector", material), shipped_weights("unet", material)),
               "grains": (Path(grains_weights) if grains_weights is not None else shipped_weights("grains"),),
               "classical": ()}[method]
    for w in weights:
        if not w.exists():
            raise FileNotFoundError(f"{w} is missing; rebuild the weights with `make weights`")

    @functools.lru_cache(maxsize=4)
    def recogniser_for(scale: float):
        """The recogniser for photos of ``scale`` mm/px (the networks resample to their training scale)."""
        if method == "classical":
            classical = {**rec_cfg["classical"], **({} if polarity is None else {"polarity": polarity})}
            return ClassicalRecogniser(ClassicalSettings(**classical, cls=cls))
        if method == "grains":
            return grain_recogniser(weights[0], rec_cfg["grains"], scale, size_range_mm, cls, score_threshold)
        threshold = det["score_threshold"] if score_threshold is None else score_threshold
        return NeuralRecogniser(*weights, threshold, det["nms_iou"], scale, size_range_mm, det["flip_tta"])

    contour_cfg = {k: v for k, v in cfg["contours"].items() if k != "source"}
    return recognise_folder(folder, out_path, recogniser_for, method, material, mm_per_px,
                            ContourSettings(**contour_cfg), size_range_mm, gsd_png)


def grain_recogniser(weights: PathLike, grains_cfg: Mapping[str, Any], mm_per_px: float | None,
                     size_range_mm: Sequence[float] | None, cls: str, interior_threshold: float | None = None,
                     min_area_px: int = 20):
    """The grain segmenter's recogniser with the knobs of ``recognition.grains``."""
    from gsmtools.recognition.grains import GrainRecogniser

    threshold = grains_cfg["interior_threshold"] if interior_threshold is None else interior_threshold
    return GrainRecogniser(weights, mm_per_px, size_range_mm, threshold, grains_cfg["foreground_threshold"],
                           grains_cfg["tile_px"], grains_cfg["overlap_px"], min_area_px, cls)


def _recipe_scenes(material: str, material_cfg: Mapping[str, Any], recognition_cfg: Mapping[str, Any], seed: int):
    """Training recipe and the train and validation scenes of a material (gsmtools.recognition.training)."""
    from gsmtools.recognition.training import Recipe, split_scenes

    recipe = Recipe(**recognition_cfg["recipes"][recognition_cfg["recipe"]])
    settings = scene_settings(material_cfg)
    log.info("recipe %s: %d train and %d validation scenes of %s (seed %d)", recognition_cfg["recipe"],
             recipe.train_scenes, recipe.val_scenes, material, seed)
    return recipe, settings, split_scenes(material, settings, seed, recipe, "train"), \
        split_scenes(material, settings, seed, recipe, "val")


def make_detector_weights(material: str, material_cfg: Mapping[str, Any], recognition_cfg: Mapping[str, Any],
                          seed: int, out_weights: PathLike, out_loss_png: PathLike, out_map_png: PathLike) -> None:
    """Rule ``train_detector``: train the detector of one material; weights, loss and mAP curves (paper Figs. 6-7)."""
    _progress()
    from gsmtools.recognition.checkpoint import save_weights
    from gsmtools.recognition.detector import DetectorArch
    from gsmtools.recognition.training import median_particle_px, plot_history, train_detector

    recipe, settings, train, val = _recipe_scenes(material, material_cfg, recognition_cfg, seed)
    det = recognition_cfg["detector"]
    arch = DetectorArch(input_px=det["input_px"], width=det["width"])
    model, history = train_detector(train, val, arch, recipe, seed, det["score_threshold"], det["nms_iou"])
    save_weights(out_weights, "detector", arch, model.state_dict(), history,
                 {"material": material, "mm_per_px": settings.mm_per_px, "image_px": settings.image_size_px,
                  "particle_px": median_particle_px(train), "seed": seed, "recipe": recognition_cfg["recipe"]})
    plot_history(history, [("loss", ("train_loss", "val_loss"))], f"detector {material}: loss", out_loss_png)
    plot_history(history, [("validation", ("precision", "recall", "map50"))], f"detector {material}: precision, "
                 "recall, mAP@0.5", out_map_png)
    log.info("best validation mAP@0.5 %.3f; wrote %s", max(history["map50"]), out_weights)


def make_unet_weights(material: str, material_cfg: Mapping[str, Any], recognition_cfg: Mapping[str, Any],
                      seed: int, out_weights: PathLike, out_png: PathLike) -> None:
    """Rule ``train_unet``: train the U-Net of one material; weights and loss/IoU curves."""
    _progress()
    from gsmtools.recognition.checkpoint import save_weights
    from gsmtools.recognition.training import plot_history, train_unet
    from gsmtools.recognition.unet import UNetArch

    recipe, settings, train, val = _recipe_scenes(material, material_cfg, recognition_cfg, seed)
    unet = dict(recognition_cfg["unet"])
    epochs = unet.pop("epochs")
    photometric = material in unet.pop("photometric_materials")
    arch = UNetArch(**unet)
    model, history = train_unet(train, val, arch, recipe, epochs, seed, photometric=photometric)
    save_weights(out_weights, "unet", arch, model.state_dict(), history,
                 {"material": material, "mm_per_px": settings.mm_per_px, "image_px": settings.image_size_px,
                  "seed": seed, "recipe": recognition_cfg["recipe"]})
    plot_history(history, [("loss", ("train_loss", "val_loss")), ("median mask IoU", ("val_iou",))],
                 f"U-Net {material}", out_png)
    log.info("best median validation IoU %.4f; wrote %s", max(history["val_iou"]), out_weights)


def train_grain_segmenter(grains_cfg: Mapping[str, Any], materials_cfg: Mapping[str, Any], seed: int,
                          state_path: PathLike | None = None):
    """The grain segmenter trained as ``recognition.grains`` says; returns the model, its
    history and the extra entries of its weights file (gsmtools.recognition.grain_training).
    With ``state_path``, a training stopped midway resumes from its saved state."""
    from gsmtools.recognition.grain_training import GrainRecipe, median_view_px, train_segmenter, training_views
    from gsmtools.recognition.segmenter import SegmenterArch

    synthetic = grains_cfg["synthetic"]
    material = synthetic["material"]
    settings = None
    if synthetic["train_scenes"] + synthetic["val_scenes"]:
        if material not in materials_cfg:
            raise ValueError(f"recognition.grains.synthetic.material {material!r} is not among the config's materials")
        settings = scene_settings(materials_cfg[material])
    recipe = GrainRecipe(**grains_cfg["recipe"])
    arch = SegmenterArch(**grains_cfg["arch"])
    train, val = training_views(grains_cfg["sets"], synthetic, settings, grains_cfg["min_grain_px"], seed)
    model, history = train_segmenter([(views, wt) for _, views, wt in train], val, arch, recipe,
                                     grains_cfg["min_grain_px"], seed, state_path)
    full = [v for _, views, _ in train for v in views if not v.partial] or [v for _, views, _ in train for v in views]
    extra = {"min_grain_px": float(grains_cfg["min_grain_px"]), "boundary_px": recipe.boundary_px,
             "median_view_px": median_view_px(full, grains_cfg["min_grain_px"]), "seed": seed,
             "recipe": dict(grains_cfg["recipe"]), "config": _plain(grains_cfg),
             "train_photos": [v.name for _, views, _ in train for v in views if not v.name.startswith("synthetic")],
             "val_sets": list(val)}
    return model, history, extra


def _plain(value: Any) -> Any:
    """A config value as plain dicts, lists, str and numbers (what ``torch.load(weights_only=True)`` reads back)."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def grain_state_path(weights: PathLike) -> Path:
    """Where the training of the weights file ``weights`` keeps its state until it ends: ``<stem>.training.pt``."""
    weights = Path(weights)
    return weights.with_name(weights.stem + ".training.pt")


def make_grain_weights(grains_cfg: Mapping[str, Any], materials_cfg: Mapping[str, Any], seed: int,
                       out_weights: PathLike, out_png: PathLike) -> None:
    """Rule ``train_grains``: train the grain segmenter; weights and training curves. A
    training stopped midway (a lost session, a killed job) resumes from the state it left
    beside the weights (:func:`grain_state_path`) when the rule runs again."""
    _progress()
    from gsmtools.recognition.checkpoint import save_weights
    from gsmtools.recognition.grain_training import plot_training
    from gsmtools.recognition.segmenter import SegmenterArch

    model, history, extra = train_grain_segmenter(grains_cfg, materials_cfg, seed, grain_state_path(out_weights))
    save_weights(out_weights, "grains", SegmenterArch(**grains_cfg["arch"]), model.state_dict(), history, extra)
    plot_training(history, out_png)
    log.info("wrote %s (%d training photos)", out_weights, len(extra["train_photos"]))


def make_library(contours_path: PathLike, shapes_cfg: Mapping[str, Any], library_name: str, out_path: PathLike) -> None:
    """Rule ``library``: shape indexes of every contour, stored as the library ``library_name``."""
    _progress()
    settings = ShapeIndexSettings(**shapes_cfg)
    lib = build_library(contours_path, out_path, settings, library_name,
                        {"shapes": dict(shapes_cfg), "library": library_name})
    log.info("%s: %d records, mean EI %.3f, AI %.3f, Rg %.4f", library_name, len(lib), lib.EI.mean(), lib.AI.mean(),
             lib.Rg.mean())


def material_config(cfg: Mapping[str, Any], path: PathLike) -> Mapping[str, Any]:
    """Config of the material recorded (root attribute ``material``) in a contours or library file."""
    with open_h5(path, "contours or library file", attrs=["material"]) as f:
        material = str(f.attrs["material"])
    if material not in cfg["materials"]:
        raise ValueError(f"{path} holds material {material!r}, which the config does not list")
    return cfg["materials"][material]


def make_library_sheet(library_path: PathLike, out_png: PathLike) -> None:
    """Rule ``library_sheet``: a picture of the library's contours with their indexes."""
    from gsmtools.library.draw import draw_selection

    lib = read_library(library_path)
    draw_selection(out_png, lib, np.arange(len(lib)))


def make_library_stats(library_paths: Sequence[PathLike], bins: int, out_png: PathLike, out_json: PathLike) -> None:
    """Rule ``library_stats``: paper Fig. 11 and the fitted normal and Lorentz parameters."""
    from gsmtools.library.stats import stats_figure

    _progress()
    stats_figure([Path(p) for p in library_paths], out_png, out_json, bins=bins)
    log.info("wrote %s and %s", out_png, out_json)


def measure_outline_file(in_path: PathLike, out_path: PathLike, shapes_cfg: Mapping[str, Any] | None) -> int:
    """``gsm shapes measure``: indexes of outlines from a DXF or CSV file; returns the count."""
    _progress()  # skipped DXF entities are reported as warnings
    settings = ShapeIndexSettings(**shapes_cfg) if shapes_cfg is not None else ShapeIndexSettings()
    return len(measure_outlines(in_path, out_path, settings))


# ---- DEM ---------------------------------------------------------------------------------


def make_clump_templates(library_path: PathLike, knobs: Mapping[str, Any], out_h5: PathLike,
                         out_png: PathLike) -> None:
    """Rule ``clumps``: multisphere templates of every library contour, and a picture of some.

    ``knobs`` is :func:`gsmtools.clumps.knobs.clump_knobs` of the material's body class.
    """
    from gsmtools.clumps.build import draw_templates, make_clumps
    from gsmtools.clumps.shape_error import ShapeTolerance

    _progress()
    tolerance = ShapeTolerance(knobs["max_ei_error"], knobs["max_hausdorff"], knobs["min_area_iou"])
    log.info("%s: fitting clumps to %s%s", library_path, tolerance,
             " (every particle one disc: clumps.sand_as_discs)" if knobs["discs_only"] else "")
    templates = make_clumps(library_path, out_h5, tolerance, knobs["max_discs"], {"clumps": dict(knobs)},
                            discs_only=knobs["discs_only"])
    draw_templates(out_png, templates)
    log.info("%s: %d templates, %.2f discs per body (%d single discs), %d miss the tolerance; median |dEI| %.3f, "
             "Hausdorff %.3f d_eq, area IoU %.3f", library_path, len(templates.number), templates.n_discs.mean(),
             int(np.sum(templates.n_discs == 1)), int(np.sum(templates.converged == 0)),
             float(np.median(np.abs(templates.EI - templates.EI_ref))), float(np.median(templates.hausdorff)),
             float(np.median(templates.area_iou)))


def make_clump_error_figure(clump_paths: Sequence[PathLike], out_png: PathLike) -> None:
    """Rule ``clump_errors``: per-body shape errors of every clump file, one figure (beside Fig. 11)."""
    from gsmtools.clumps.templates import read_templates
    from gsmtools.report.clump_errors import clump_error_figure

    _progress()
    clump_error_figure([read_templates(p) for p in clump_paths], out_png)
    log.info("wrote %s", out_png)


def _body_templates(path: PathLike) -> BodyTemplates:
    from gsmtools.clumps.templates import read_templates

    t = read_templates(path)
    return BodyTemplates(xyr=list(t.discs), polar_moment=t.polar_moment, number=t.number)


def sample_spec(sample_cfg: Mapping[str, Any], knobs: Mapping[str, Any], seed: int) -> SampleSpec:
    """The generation spec of one sample of the study (``knobs``: :func:`dem_knobs` of "sample")."""
    box = knobs["boxes"][knobs["scale"]]
    return SampleSpec(width_m=box["width_m"], height_m=box["height_m"], coarse_size_m=knobs["coarse_size_m"],
                      fine_size_m=knobs["fine_size_m"], sand_content=sample_cfg["sand_content_percent"] / 100.0,
                      density_kg_m3=knobs["density_kg_m3"], packed_solid_fraction=knobs["packed_solid_fraction"],
                      loose_factor=knobs["loose_factor"], seed=seed)


def make_sample(sample_cfg: Mapping[str, Any], knobs: Mapping[str, Any], seed: int, coarse_clumps: PathLike,
                sand_clumps: PathLike | None, out_h5: PathLike, out_png: PathLike) -> None:
    """Rule ``sample``: bodies drawn from the templates, placed loose in the generation box."""
    from gsmtools.dem.plot import write_preview_png

    _progress()
    spec = sample_spec(sample_cfg, knobs, seed)
    coarse = _body_templates(coarse_clumps) if spec.sand_content < 1 else None
    sand = _body_templates(sand_clumps) if sand_clumps is not None and spec.sand_content > 0 else None
    sample = generate_sample(spec, coarse, sand)
    write_sample(out_h5, sample, {"sample": dict(sample_cfg), "seed": seed})
    write_preview_png(out_png, sample)
    log.info("sample: %d coarse and %d sand bodies, %d discs, SC %.4f by area", sample.n_coarse, sample.n_sand,
             sample.n_atoms, sample.sand_content_by_area)


def make_stage_params(stage: str, knobs: Mapping[str, Any], sample_path: PathLike, out_json: PathLike) -> None:
    """Rules ``pack_params`` / ``shear_params``: the JSON the MPI driver reads."""
    _progress()
    params, inertial = stage_params(stage, knobs, sample_path)
    StageParams.from_dict(params)  # validated before any run
    with atomic_path(out_json) as tmp:
        tmp.write_text(json.dumps(params, indent=2, sort_keys=True))
    log.info("%s: timestep %.3e s, inertial number of the loading rate %.2e", stage, params["timestep_s"], inertial)


# ---- analysis and report -------------------------------------------------------------------


def make_analysis(shear_path: PathLike, pack_path: PathLike | None, sample: str, sample_cfg: Mapping[str, Any],
                  analysis_cfg: Mapping[str, Any], out_h5: PathLike) -> None:
    """Rule ``analysis``: every macro and micro quantity of one sample over axial strain.

    The packing run file (optional) gives the packing's summary (unbalanced-force ratio) to the report.
    """
    _progress()
    settings = AnalysisSettings(**analysis_cfg)
    pack_summary = read_run(pack_path).summary if pack_path is not None else None
    result = analyse_run(shear_path, settings, pack_summary=pack_summary)
    write_series(out_h5, sample, dict(sample_cfg), result, dict(analysis_cfg))
    s = result.summary
    log.info("%s: phi_p %.1f deg, phi_c %.1f deg, Z %.2f at the critical state, Eq. 28 residual %.1f %%, "
             "contact vs wall stress within %.2f %% (packed frame) / %.2f %% (all frames)", sample, s["phi_p"],
             s["phi_c"], s["Z_cs"], 100 * s["eq28_relative_residual_cs"], 100 * s["packed_stress_difference"],
             100 * s["max_stress_difference"])


def make_analysis_table(analysis_paths: Sequence[PathLike], out_csv: PathLike, out_md: PathLike) -> None:
    """Rule ``analysis_table``: the study table (CSV and Markdown) of every analysed sample."""
    _progress()
    write_table([read_series(p) for p in analysis_paths], out_csv, out_md)
    log.info("wrote %s and %s", out_csv, out_md)


def make_study_figures(analysis_paths: Sequence[PathLike], out_paths: Mapping[str, PathLike]) -> None:
    """Rule ``study_figures``: the analogues of paper Figs. 13-22 (stems in ``report.figures.STUDY_FIGURES``)."""
    from gsmtools.report.figures import study_figures

    _progress()
    study_figures([read_series(p) for p in analysis_paths], dict(out_paths))
    log.info("wrote %d figures", len(out_paths))


def make_sample_figures(shear_path: PathLike, sample: str, out_rose: PathLike, out_chains: PathLike) -> None:
    """Rule ``sample_figures``: rose diagrams and force chains of one sample, start and end of shearing."""
    from gsmtools.report.figures import sample_figures

    _progress()
    sample_figures(shear_path, sample, out_rose, out_chains)
    log.info("wrote %s and %s", out_rose, out_chains)


def make_report(cfg: Mapping[str, Any], analysis_paths: Sequence[PathLike], clump_paths: Sequence[PathLike],
                figure_paths: Sequence[PathLike], table_csv: PathLike, out_html: PathLike,
                measured: Sequence[PathLike] = ()) -> None:
    """Rule ``report``: ``results/report/index.html``, the study read top to bottom (with the project's
    bench results it quotes, ``measured``: bench/results/clump_mechanics.json, reference.json)."""
    from gsmtools.report.page import write_report

    _progress()
    write_report(cfg, analysis_paths, clump_paths, figure_paths, table_csv, out_html, measured)
    log.info("wrote %s", out_html)
