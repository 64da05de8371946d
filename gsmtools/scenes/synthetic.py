"""Seeded synthetic scenes of one material with exact ground truth, and the scenes file.

A scene is a square RGB image of particles lying on a ground, with the visible-instance
label map and, per particle, its class, whether it is fully visible and its exact
outline. Particles are drawn from a :class:`~gsmtools.scenes.shape_model.ShapeModel` and
placed one after the other (painter's order: a later particle covers earlier ones).
Each is placed in one of three ways, at random: free (no overlap with those already
placed, 45 %), touching (slid out from a placed particle until it no longer overlaps
it, 30 %) or overlapping (up to 30 % of its area over others, 25 %). Centres are uniform
over the image, so some particles are cut by the border. A particle is *fully visible*
when its whole rasterised mask lies inside the image and no later particle covers any
of its pixels. Everything is determined by the seed: scene ``i`` uses the ``i``-th child
of ``SeedSequence([seed, material index])``. Ballast and cobble scenes may lie on a bed
of fines (``fines_cover``): the ballast-sand and cobble-sand mixtures of the paper.

Scenes file format (one HDF5 file per material, S scenes of H x W pixels, K instances):

``images`` (S, H, W, 3) uint8
    RGB photographs.
``labels`` (S, H, W) int32
    visible-instance maps: 0 ground, k the k-th particle of that scene (1-based).
``instances/scene`` (K,) int64
    scene index of each particle.
``instances/label`` (K,) int64
    its label value in that scene.
``instances/class`` (K,) str
    ``"coarse"`` (ballast, cobble) or ``"sand"``.
``instances/fully_visible`` (K,) bool
    not cut by the border and not covered by another particle.
``instances/outlines/points`` (P, 2) float64, mm; ``instances/outlines/offsets`` (K + 1,)
    exact particle outlines, closed CCW polygons in the physical frame of
    :mod:`gsmtools.shapes.frame` (x right, y up, origin at the image's bottom-left corner).
root attributes ``material`` (str), ``mm_per_px`` (float, mm per pixel), ``units``
(str), plus the provenance attributes of :func:`gsmtools.io.h5.atomic_h5`.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import h5py
import numpy as np
from matplotlib.figure import Figure

from gsmtools.io.atomic import atomic_path
from gsmtools.io.h5 import atomic_h5, read_ragged, write_ragged
from gsmtools.scenes.render import fill_polygon, paint
from gsmtools.scenes.shape_model import DEFAULT_SHAPE_MODELS, ShapeModel
from gsmtools.shapes.frame import mm_to_pixels, pixels_to_mm
from gsmtools.shapes.polygon import ensure_ccw, signed_area

MATERIALS = ("ballast", "cobble", "sand")
CLASS_OF = {"ballast": "coarse", "cobble": "coarse", "sand": "sand"}
_PLACEMENT = (0.45, 0.30, 0.25)  # probabilities of free, touching, overlapping placement
_MAX_OVERLAP = 0.30  # largest covered fraction of an overlapping particle's area
_TRIES = 25


@dataclass(frozen=True)
class SceneSettings:
    """How the scenes of one material are made.

    Parameters
    ----------
    count : int
        Number of scenes.
    image_size_px : int
        Side of the square images, pixels.
    mm_per_px : float
        Scale, millimetres per pixel.
    particles_per_scene : int
        Particles placed in each scene.
    shape : ShapeModel
        Outline model of the particles.
    fines_cover : float
        Fraction of the ground under a bed of fines (ballast-sand and cobble-sand
        scenes), in [0, 0.9]; default 0 (no fines).
    fines_mm : float
        Diameter of a fine grain of that bed, mm (default 1.0).
    """

    count: int
    image_size_px: int
    mm_per_px: float
    particles_per_scene: int
    shape: ShapeModel
    fines_cover: float = 0.0
    fines_mm: float = 1.0

    def __post_init__(self) -> None:
        if self.count < 1:
            raise ValueError(f"count must be >= 1 scene, got {self.count}")
        if self.image_size_px < 32:
            raise ValueError(f"image_size_px must be >= 32, got {self.image_size_px}")
        if not self.mm_per_px > 0:
            raise ValueError(f"mm_per_px must be > 0, got {self.mm_per_px}")
        if self.particles_per_scene < 1:
            raise ValueError(f"particles_per_scene must be >= 1 (an empty scene has no ground truth), "
                             f"got {self.particles_per_scene}")
        if not 0 <= self.fines_cover <= 0.9:
            raise ValueError(f"fines_cover must be in [0, 0.9], got {self.fines_cover}")
        if not self.fines_mm > 0:
            raise ValueError(f"fines_mm must be > 0, got {self.fines_mm}")
        if not isinstance(self.shape, ShapeModel):
            raise ValueError(f"shape must be a ShapeModel, got {type(self.shape).__name__}")
        size_px = self.shape.size_mm_mean / self.mm_per_px
        if size_px > self.image_size_px / 2:
            raise ValueError(
                f"particles of {self.shape.size_mm_mean} mm are {size_px:.0f} px across, more than half the "
                f"{self.image_size_px} px image: none could be fully visible; use a larger mm_per_px or image"
            )
        if size_px < 6:
            raise ValueError(
                f"particles of {self.shape.size_mm_mean} mm are only {size_px:.1f} px across (< 6 px); "
                "use a smaller mm_per_px"
            )


DEFAULT_SCENE_SETTINGS: dict[str, SceneSettings] = {
    "ballast": SceneSettings(6, 512, 0.5, 30, DEFAULT_SHAPE_MODELS["ballast"]),
    "cobble": SceneSettings(6, 512, 0.4, 30, DEFAULT_SHAPE_MODELS["cobble"]),
    "sand": SceneSettings(6, 512, 0.02, 40, DEFAULT_SHAPE_MODELS["sand"]),
}
"""Demo settings: six 512 px scenes of 30 coarse particles (75-80 px across) or 40 sand grains (50 px)."""


@dataclass(frozen=True, eq=False)
class Scene:
    """One synthetic photograph with its ground truth (K particles).

    Parameters
    ----------
    image : (H, W, 3) ndarray of uint8
        RGB photograph.
    labels : (H, W) ndarray of int32
        Visible-instance map: 0 ground, k particle k (1-based, painter's order).
    classes : (K,) ndarray of str
        Class of particle k + 1: ``"coarse"`` or ``"sand"``.
    fully_visible : (K,) ndarray of bool
        Particle k + 1 is inside the image and covered by no other particle.
    outlines : list of K (n, 2) ndarray of float, mm
        Exact outlines, CCW, physical frame (:mod:`gsmtools.shapes.frame`).
    mm_per_px : float
        Scale, millimetres per pixel.
    """

    image: np.ndarray
    labels: np.ndarray
    classes: np.ndarray
    fully_visible: np.ndarray
    outlines: list[np.ndarray]
    mm_per_px: float

    def __post_init__(self) -> None:
        h, w = self.labels.shape
        if self.image.shape != (h, w, 3) or self.image.dtype != np.uint8:
            raise ValueError(f"image must be ({h}, {w}, 3) uint8, got {self.image.shape} {self.image.dtype}")
        if self.labels.dtype != np.int32:
            raise ValueError(f"labels must be int32, got {self.labels.dtype}")
        k = len(self.outlines)
        if self.classes.shape != (k,) or self.fully_visible.shape != (k,):
            raise ValueError(f"classes and fully_visible must have shape ({k},) like the outlines")
        if self.labels.max(initial=0) > k or self.labels.min(initial=0) < 0:
            raise ValueError(f"labels must lie in [0, {k}]")


def generate_scenes(material: str, settings: SceneSettings, seed: int, first: int = 0) -> list[Scene]:
    """Make ``settings.count`` scenes of one material, fully determined by ``seed``.

    Parameters
    ----------
    material : str
        One of :data:`MATERIALS`; sets the colours and the class.
    settings : SceneSettings
    seed : int
        Non-negative seed.
    first : int
        Index of the first scene: scenes ``first`` to ``first + count - 1`` of the seed's
        sequence (disjoint ranges give disjoint train, validation and test splits).

    Returns
    -------
    list of Scene
    """
    if material not in MATERIALS:
        raise ValueError(f"unknown material {material!r}; expected one of {MATERIALS}")
    children = np.random.SeedSequence([seed, MATERIALS.index(material)]).spawn(first + settings.count)[first:]
    return [_one_scene(np.random.default_rng(child), material, settings) for child in children]


def _one_scene(rng: np.random.Generator, material: str, settings: SceneSettings) -> Scene:
    n = settings.image_size_px
    s = settings.mm_per_px
    shapes_rc = [mm_to_pixels(xy, n, s) - mm_to_pixels(np.zeros(2), n, s)
                 for xy in settings.shape.sample(rng, settings.particles_per_scene)]
    placed = [pixels_to_mm(rc, n, s) for rc in _place(rng, shapes_rc, n)]
    return compose_scene(rng, material, placed, n, s, settings.fines_cover, settings.fines_mm)


def compose_scene(
    rng: np.random.Generator,
    material: str,
    outlines: Sequence[np.ndarray],
    image_size_px: int,
    mm_per_px: float,
    fines_cover: float = 0.0,
    fines_mm: float = 1.0,
) -> Scene:
    """Rasterise and paint placed outlines into a scene with its ground truth.

    Parameters
    ----------
    rng : numpy.random.Generator
        Drives the painting (colours, texture, noise).
    material : str
        One of :data:`MATERIALS`.
    outlines : sequence of (n, 2) ndarray of float, mm
        Particle outlines in the physical frame of the image, bottom first.
    image_size_px : int
        Side of the square image, pixels.
    mm_per_px : float
        Scale, millimetres per pixel.
    fines_cover : float
        Fraction of the ground under a bed of fines (:func:`gsmtools.scenes.render.paint`).
    fines_mm : float
        Diameter of a fine grain, mm.

    Returns
    -------
    Scene
    """
    if not outlines:
        raise ValueError("a scene needs at least one particle")
    n = image_size_px
    placed = [mm_to_pixels(xy, n, mm_per_px) for xy in outlines]
    labels = np.zeros((n, n), dtype=np.int32)
    full_counts = []
    for k, rc in enumerate(placed, start=1):
        r0, c0, h, w = _box(rc)
        body = fill_polygon(rc, r0, c0, h, w)
        full_counts.append(int(body.sum()))
        _stamp(labels, body, r0, c0, k)
    visible_counts = np.bincount(labels.ravel(), minlength=len(placed) + 1)[1:]
    full = np.array(full_counts)
    return Scene(
        image=paint(rng, material, (n, n), placed, fines_cover, fines_mm / mm_per_px),
        labels=labels,
        classes=np.full(len(placed), CLASS_OF[material]),
        fully_visible=(visible_counts == full) & (full > 0),
        outlines=[ensure_ccw(xy) for xy in outlines],
        mm_per_px=float(mm_per_px),
    )


def _box(rc: np.ndarray) -> tuple[int, int, int, int]:
    """Pixel window (row0, col0, height, width) that holds every pixel centre inside ``rc``."""
    r0, c0 = np.floor(rc.min(axis=0)).astype(int)
    r1, c1 = np.ceil(rc.max(axis=0)).astype(int) + 1
    return int(r0), int(c0), int(r1 - r0), int(c1 - c0)


def _clip(labels: np.ndarray, body: np.ndarray, r0: int, c0: int) -> tuple[tuple[slice, slice], np.ndarray]:
    """The part of a window mask that falls inside the image: image slices and mask part."""
    h, w = labels.shape
    bh, bw = body.shape
    ra, ca = max(r0, 0), max(c0, 0)
    rb, cb = min(r0 + bh, h), min(c0 + bw, w)
    if rb <= ra or cb <= ca:
        return (slice(0, 0), slice(0, 0)), body[:0, :0]
    return (slice(ra, rb), slice(ca, cb)), body[ra - r0 : rb - r0, ca - c0 : cb - c0]


def _stamp(labels: np.ndarray, body: np.ndarray, r0: int, c0: int, value: int) -> None:
    """Write ``value`` into ``labels`` where the window mask ``body`` is set."""
    win, part = _clip(labels, body, r0, c0)
    labels[win][part] = value


def _place(rng: np.random.Generator, shapes_rc: list[np.ndarray], n: int) -> list[np.ndarray]:
    """Translate each centred outline (row, col) into an n x n image, in painter's order."""
    occupied = np.zeros((n, n), dtype=bool)
    placed: list[np.ndarray] = []
    for rc in shapes_rc:
        area = abs(signed_area(rc))
        mode = rng.choice(3, p=_PLACEMENT)
        best, best_overlap = None, np.inf
        for _ in range(_TRIES):
            if mode == 1 and placed:
                candidate = _slide_out(rng, rc, placed[rng.integers(len(placed))], occupied)
            else:
                candidate = rc + rng.uniform(0, n, 2)
            overlap = _overlap(occupied, candidate) / area
            if overlap < best_overlap:
                best, best_overlap = candidate, overlap
            if overlap <= (_MAX_OVERLAP if mode == 2 else 0.0):
                break
        placed.append(best)
        r0, c0, h, w = _box(best)
        win, part = _clip(occupied, fill_polygon(best, r0, c0, h, w), r0, c0)
        occupied[win] |= part
    return placed


def _overlap(occupied: np.ndarray, rc: np.ndarray) -> int:
    """Number of pixels of outline ``rc`` already occupied."""
    r0, c0, h, w = _box(rc)
    win, part = _clip(occupied, fill_polygon(rc, r0, c0, h, w), r0, c0)
    return int(np.count_nonzero(occupied[win] & part))


def _slide_out(rng: np.random.Generator, rc: np.ndarray, anchor: np.ndarray, occupied: np.ndarray) -> np.ndarray:
    """Put centred outline ``rc`` next to ``anchor``: nearest free distance along a random direction."""
    direction = rng.normal(size=2)
    direction /= np.linalg.norm(direction)
    centre = anchor.mean(axis=0)
    lo, hi = 0.0, np.ptp(anchor, axis=0).max() + np.ptp(rc, axis=0).max()
    for _ in range(7):  # bisection on the distance between centres
        mid = 0.5 * (lo + hi)
        if _overlap(occupied, rc + centre + mid * direction):
            lo = mid
        else:
            hi = mid
    return rc + centre + hi * direction


def write_scenes(
    path: str | os.PathLike,
    material: str,
    scenes: Sequence[Scene],
    provenance: Mapping[str, Any] | None = None,
) -> None:
    """Write the scenes of one material to one HDF5 file (format in the module docstring).

    Parameters
    ----------
    path : path-like
    material : str
    scenes : sequence of Scene
        All of the same image size and scale.
    provenance : mapping, optional
        Config values stored with the file.
    """
    if not scenes:
        raise ValueError(f"no scenes to write to {os.fspath(path)}")
    if len({sc.labels.shape for sc in scenes}) != 1 or len({sc.mm_per_px for sc in scenes}) != 1:
        raise ValueError("all scenes of a file must share the image size and mm_per_px")
    h, w = scenes[0].labels.shape
    with atomic_h5(path, provenance) as f:
        f.attrs["material"] = material
        f.attrs["mm_per_px"] = float(scenes[0].mm_per_px)
        f.attrs["units"] = "images: RGB uint8; labels: instance ids; outlines: mm (x right, y up); mm_per_px: mm"
        f.create_dataset("images", data=np.stack([sc.image for sc in scenes]), chunks=(1, h, w, 3),
                         compression="gzip", compression_opts=1)
        f.create_dataset("labels", data=np.stack([sc.labels for sc in scenes]), chunks=(1, h, w),
                         compression="gzip", compression_opts=1)
        inst = f.create_group("instances")
        inst.create_dataset("scene", data=np.concatenate(
            [np.full(len(sc.outlines), i, dtype=np.int64) for i, sc in enumerate(scenes)]))
        inst.create_dataset("label", data=np.concatenate(
            [np.arange(1, len(sc.outlines) + 1, dtype=np.int64) for sc in scenes]))
        inst.create_dataset("class", data=np.concatenate([sc.classes for sc in scenes]).astype(object),
                            dtype=h5py.string_dtype())
        inst.create_dataset("fully_visible", data=np.concatenate([sc.fully_visible for sc in scenes]))
        write_ragged(inst.create_group("outlines"), [xy for sc in scenes for xy in sc.outlines], unit="mm")


def read_scenes(path: str | os.PathLike) -> list[Scene]:
    """Read a scenes file written by :func:`write_scenes`."""
    with h5py.File(path, "r") as f:
        images = f["images"][...]
        labels = f["labels"][...]
        mm_per_px = float(f.attrs["mm_per_px"])
        inst = f["instances"]
        scene_of = inst["scene"][...]
        label = inst["label"][...]
        classes = np.asarray(inst["class"].asstr()[...], dtype=str)
        visible = inst["fully_visible"][...].astype(bool)
        outlines = read_ragged(inst["outlines"])
    scenes = []
    for i in range(len(images)):
        rows = np.nonzero(scene_of == i)[0]
        rows = rows[np.argsort(label[rows])]
        scenes.append(Scene(images[i], labels[i], classes[rows], visible[rows],
                            [outlines[j] for j in rows], mm_per_px))
    return scenes


def write_preview(path: str | os.PathLike, scenes: Sequence[Scene], max_scenes: int = 4) -> None:
    """Save a PNG of the first scenes with their fully visible particles outlined.

    Parameters
    ----------
    path : path-like
        PNG file.
    scenes : sequence of Scene
    max_scenes : int
        Number of scenes shown (in a row of panels).
    """
    shown = list(scenes[:max_scenes])
    if not shown:
        raise ValueError("no scenes to preview")
    fig = Figure(figsize=(4.2 * len(shown), 4.6), dpi=110, layout="constrained")
    for i, (sc, ax) in enumerate(zip(shown, np.atleast_1d(fig.subplots(1, len(shown))))):
        h = sc.labels.shape[0]
        ax.imshow(sc.image)
        for k in np.nonzero(sc.fully_visible)[0]:
            rc = mm_to_pixels(sc.outlines[k], h, sc.mm_per_px)
            ax.plot(np.append(rc[:, 1], rc[0, 1]), np.append(rc[:, 0], rc[0, 0]), color="lime", lw=0.8)
        ax.set_title(f"scene {i}: {int(sc.fully_visible.sum())} of {len(sc.outlines)} fully visible", fontsize=9)
        ax.set_axis_off()
    with atomic_path(path) as tmp:
        fig.savefig(tmp)

