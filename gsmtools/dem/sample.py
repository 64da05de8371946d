"""Stage 1 of the biaxial test: a loose gravel-sand sample of multi-disc bodies, without overlap.

The number of bodies is chosen so that, once the servo walls have packed the sample into the
target ``W x H`` box, its solid area fraction is about ``packed_solid_fraction``: the bodies'
total solid area is ``packed_solid_fraction * W * H``, of which ``sand_content`` is sand (paper
3.1: sand content by solid area, i.e. by mass). A body's solid area is ``pi/4 d_eq^2``, the area
of its polygon, which is also what its mass uses.

**The loose box.** Bodies are generated in a box of the same aspect ratio as the target, each side
scaled by ``sqrt(loose_factor)`` (its area is ``loose_factor * W * H``, its solid fraction
``packed_solid_fraction / loose_factor``), with its lower left corner at the origin. Keeping the
aspect ratio lets the isotropic wall servo of stage 2 compress it evenly towards ``W x H``;
stretching the height only would need an anisotropic packing stage. Coarse bodies are placed
first, then sand into the gaps (:mod:`gsmtools.dem.placement`); no gravity.

HDF5 layout of :func:`write_sample`
-----------------------------------
Root attributes: the provenance of :func:`gsmtools.io.h5.write_provenance`, and

``box`` : (4,) float, m
    ``(xlo, xhi, ylo, yhi)`` of the generation box;
``width_m``, ``height_m`` : float, m
    target packed box.

``bodies/<field>``, shape (B,), one row per body, ``unit`` attribute on each dataset:

=============  ========  ===================================================================
field          unit      meaning
=============  ========  ===================================================================
body_id        1         1-based id (coarse bodies first, then sand)
body_class     1         ``b"coarse"`` or ``b"sand"`` (ASCII bytes)
template       1         index into the templates of that class
number         1         shape-library record number of the template
d_eq           m         equivalent diameter (polygon area = pi/4 d_eq^2)
x, y           m         centre of mass
angle          rad       rotation of the template frame, in [0, 2 pi)
mass           kg/m      per metre of thickness: density * pi/4 * d_eq^2
inertia        kg m      polar moment of inertia per metre: density * J * d_eq^4
n_discs        1         discs (atoms) of the body
=============  ========  ===================================================================

``atoms/<field>``, shape (A,), grouped by body in ``body_id`` order:

=============  ========  ===================================================================
atom_id        1         1-based id
atom_body      1         ``body_id`` of the owner
atom_type      1         1: disc of a coarse body, 2: disc of a sand body
atom_x         m         disc centre
atom_y         m         disc centre
atom_radius    m         disc radius
=============  ========  ===================================================================
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import h5py
import numpy as np

from gsmtools.dem.placement import BoxFullError, Placement, place_bodies
from gsmtools.io.h5 import atomic_h5

DISC_POLAR_MOMENT = math.pi / 32
"""J / d^4 of a disc, the least polar moment of any shape of area pi/4 d^2."""

BODY_FIELDS = {
    "body_id": "1",
    "body_class": "1",
    "template": "1",
    "number": "1",
    "d_eq": "m",
    "x": "m",
    "y": "m",
    "angle": "rad",
    "mass": "kg/m",
    "inertia": "kg m",
    "n_discs": "1",
}
"""Per-body fields of :class:`Sample` and their units (HDF5 group ``bodies``)."""

ATOM_FIELDS = {
    "atom_id": "1",
    "atom_body": "1",
    "atom_type": "1",
    "atom_x": "m",
    "atom_y": "m",
    "atom_radius": "m",
}
"""Per-atom fields of :class:`Sample` and their units (HDF5 group ``atoms``)."""

ATOM_TYPE = {"coarse": 1, "sand": 2}
"""Class code of the discs of each body class in the sample file (``atoms/atom_type``).

Not the LAMMPS atom type: that follows the disc count (:func:`gsmtools.dem.state.state_from_sample`:
a body of several discs is a rigid body, type 1, whatever its class; a lone disc is type 2),
so a sand grain made of several discs is a rigid clump that the analysis still counts as sand."""


@dataclass(frozen=True, eq=False)
class BodyTemplates:
    """Multi-disc templates of one material, in units of the equivalent diameter.

    Any object with these three attributes can be passed to :func:`generate_sample`.

    Attributes
    ----------
    xyr : list of (k_t, 3) ndarray of float, units of d_eq
        Discs ``(x, y, r)`` of template ``t`` in its body frame, whose origin is the centroid of
        the true polygon (the centre of mass); ``r > 0``.
    polar_moment : (T,) ndarray of float
        ``J / d_eq^4`` of the true polygon about its centroid (its area is pi/4 by definition of
        d_eq); at least that of a disc, pi/32.
    number : (T,) ndarray of int
        Shape-library record number of each template.
    """

    xyr: Sequence[np.ndarray]
    polar_moment: np.ndarray
    number: np.ndarray

    def __post_init__(self) -> None:
        xyr = [np.asarray(a, dtype=np.float64) for a in self.xyr]
        j = np.asarray(self.polar_moment, dtype=np.float64).reshape(-1)
        number = np.asarray(self.number).reshape(-1)
        if not xyr or not len(xyr) == len(j) == len(number):
            raise ValueError(
                f"templates: need T >= 1 and as many xyr ({len(xyr)}), polar_moment ({len(j)}), "
                f"number ({len(number)})"
            )
        for t, a in enumerate(xyr):
            if a.ndim != 2 or a.shape[1] != 3 or len(a) == 0 or not np.isfinite(a).all() or (a[:, 2] <= 0).any():
                raise ValueError(f"templates: xyr[{t}] must be a (k >= 1, 3) finite array with r > 0, got {a.shape}")
        if not np.isfinite(j).all() or (j < DISC_POLAR_MOMENT * (1.0 - 1e-6)).any():
            raise ValueError(f"templates: polar_moment must be J / d_eq^4 >= pi/32 (a disc's), got min {j.min():g}")
        if not np.issubdtype(number.dtype, np.integer):
            raise ValueError(f"templates: number must be integer record numbers, got {number.dtype}")
        object.__setattr__(self, "xyr", xyr)
        object.__setattr__(self, "polar_moment", j)
        object.__setattr__(self, "number", number.astype(np.int64))

    def __len__(self) -> int:
        return len(self.xyr)


@dataclass(frozen=True)
class SampleSpec:
    """What to generate; validated on construction.

    Attributes
    ----------
    width_m, height_m : float, m
        Target packed box ``W x H``.
    coarse_size_m : float, m
        d_eq of the coarse bodies (paper: 7.5e-3).
    fine_size_m : float, m
        d_eq of the sand bodies (paper: 1.5e-3).
    sand_content : float
        Sand fraction of the solid area, 0..1.
    density_kg_m3 : float, kg/m^3
        Solid density (paper: 2600).
    packed_solid_fraction : float
        Estimated solid area fraction after packing, in (0, 1): the bodies' total solid area is
        ``packed_solid_fraction * W * H``.
    loose_factor : float
        Area of the generation box over ``W * H``, > 1 (each side scaled by its square root).
        The default 1.8 gives a generation solid fraction of 0.44 at the default
        ``packed_solid_fraction``: random sequential placement of discs saturates near 0.547,
        less next to walls, and 0.50 (factor 1.6) already fails in small boxes of round bodies.
    seed : int
        Seed of the numpy Generator that draws templates, angles and positions.
    """

    width_m: float
    height_m: float
    coarse_size_m: float = 7.5e-3
    fine_size_m: float = 1.5e-3
    sand_content: float = 0.0
    density_kg_m3: float = 2600.0
    packed_solid_fraction: float = 0.80
    loose_factor: float = 1.8
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("width_m", "height_m", "coarse_size_m", "fine_size_m", "density_kg_m3"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number, got {value!r}")
        if not 0.0 <= self.sand_content <= 1.0:
            raise ValueError(f"sand_content must be in [0, 1] (a fraction of solid area), got {self.sand_content!r}")
        if not 0.0 < self.packed_solid_fraction < 1.0:
            raise ValueError(f"packed_solid_fraction must be in (0, 1), got {self.packed_solid_fraction!r}")
        if not (math.isfinite(self.loose_factor) and self.loose_factor > 1.0):
            raise ValueError(f"loose_factor must be > 1 (generation box area / W H), got {self.loose_factor!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ValueError(f"seed must be a non-negative integer, got {self.seed!r}")

    @property
    def box(self) -> tuple[float, float, float, float]:
        """``(xlo, xhi, ylo, yhi)`` of the generation box, m."""
        s = math.sqrt(self.loose_factor)
        return (0.0, s * self.width_m, 0.0, s * self.height_m)


def body_counts(spec: SampleSpec) -> tuple[int, int]:
    """Numbers of coarse and sand bodies for ``spec``.

    The coarse count is the nearest integer to ``(1 - SC) A / a_c`` with
    ``A = packed_solid_fraction W H`` and ``a_c = pi/4 d_c^2``; the sand count is then the
    integer that brings the sand share of the solid area closest to ``SC``.

    Returns
    -------
    (int, int)
        ``(n_coarse, n_sand)``.

    Raises
    ------
    ValueError
        If the box holds less than half a coarse body's area although ``sand_content < 1``.
    """
    area = spec.packed_solid_fraction * spec.width_m * spec.height_m
    a_c = math.pi / 4 * spec.coarse_size_m**2
    a_s = math.pi / 4 * spec.fine_size_m**2
    sc = spec.sand_content
    if sc == 1.0:
        return 0, round(area / a_s)
    n_c = round((1.0 - sc) * area / a_c)
    if n_c == 0:
        raise ValueError(
            f"the target box {spec.width_m:g} m x {spec.height_m:g} m holds no coarse body of "
            f"{spec.coarse_size_m:g} m at sand_content {sc:g}: enlarge width_m / height_m"
        )
    return n_c, round(sc / (1.0 - sc) * n_c * a_c / a_s)


@dataclass(frozen=True, eq=False)
class Sample:
    """A generated sample: bodies and their discs (atoms), SI units, per metre of thickness.

    Attributes
    ----------
    box : (xlo, xhi, ylo, yhi) of float, m
        Generation box.
    width_m, height_m : float, m
        Target packed box.
    body_id, body_class, template, number, d_eq, x, y, angle, mass, inertia, n_discs : (B,) ndarray
        Per body; see :data:`BODY_FIELDS` and the module docstring for units.
    atom_id, atom_body, atom_type, atom_x, atom_y, atom_radius : (A,) ndarray
        Per disc, grouped by body in ``body_id`` order; see :data:`ATOM_FIELDS`.
    """

    box: tuple[float, float, float, float]
    width_m: float
    height_m: float
    body_id: np.ndarray
    body_class: np.ndarray
    template: np.ndarray
    number: np.ndarray
    d_eq: np.ndarray
    x: np.ndarray
    y: np.ndarray
    angle: np.ndarray
    mass: np.ndarray
    inertia: np.ndarray
    n_discs: np.ndarray
    atom_id: np.ndarray
    atom_body: np.ndarray
    atom_type: np.ndarray
    atom_x: np.ndarray
    atom_y: np.ndarray
    atom_radius: np.ndarray

    def __post_init__(self) -> None:
        b = {f: len(getattr(self, f)) for f in BODY_FIELDS}
        a = {f: len(getattr(self, f)) for f in ATOM_FIELDS}
        if len(set(b.values())) > 1 or len(set(a.values())) > 1:
            raise ValueError(f"sample arrays differ in length: bodies {b}, atoms {a}")
        if int(np.sum(self.n_discs)) != a["atom_id"]:
            raise ValueError(f"n_discs sums to {int(np.sum(self.n_discs))} but there are {a['atom_id']} atoms")

    @property
    def n_bodies(self) -> int:
        return len(self.body_id)

    @property
    def n_atoms(self) -> int:
        return len(self.atom_id)

    @property
    def n_coarse(self) -> int:
        return int(np.count_nonzero(self.body_class == "coarse"))

    @property
    def n_sand(self) -> int:
        return int(np.count_nonzero(self.body_class == "sand"))

    @property
    def body_area(self) -> np.ndarray:
        """(B,) ndarray of float, m^2: solid (polygon) area pi/4 d_eq^2 of each body."""
        return math.pi / 4 * self.d_eq**2

    @property
    def sand_content_by_area(self) -> float:
        """Sand share of the total solid area (0 for an empty sample)."""
        area = self.body_area
        total = float(area.sum())
        return float(area[self.body_class == "sand"].sum()) / total if total > 0 else 0.0

    @property
    def solid_fraction(self) -> float:
        """Total solid area over the generation box area."""
        xlo, xhi, ylo, yhi = self.box
        return float(self.body_area.sum()) / ((xhi - xlo) * (yhi - ylo))


def generate_sample(
    spec: SampleSpec,
    coarse: BodyTemplates | None,
    sand: BodyTemplates | None,
    max_failures: int = 20_000,
) -> Sample:
    """Place coarse bodies, then sand into the gaps, in the generation box, without overlap.

    Templates are drawn uniformly with replacement, angles uniformly in ``[0, 2 pi)``, positions
    uniformly over the poses that fit (see :mod:`gsmtools.dem.placement`).

    Parameters
    ----------
    spec : SampleSpec
    coarse, sand : BodyTemplates or any object with ``xyr``, ``polar_moment``, ``number``
        Templates of each class; ``coarse`` may be None when ``sand_content == 1`` and ``sand``
        when ``sand_content == 0``.
    max_failures : int
        Rejected candidates in a row after which the box counts as too full.

    Returns
    -------
    Sample

    Raises
    ------
    ValueError
        If templates are missing for a class that is needed, if a body cannot fit in the
        generation box (enlarge ``width_m`` / ``height_m``), or if the box is too full to place
        every body (raise ``loose_factor`` or lower ``packed_solid_fraction``).
    """
    n_c, n_s = body_counts(spec)
    rng = np.random.default_rng(spec.seed)
    classes = []
    obstacles: Placement | None = None
    for name, templates, size, n in (
        ("coarse", coarse, spec.coarse_size_m, n_c),
        ("sand", sand, spec.fine_size_m, n_s),
    ):
        if n == 0:
            continue
        if templates is None:
            raise ValueError(
                f"sand_content {spec.sand_content:g} needs {n} {name} bodies but no {name} templates were given"
            )
        templates = _as_templates(templates)
        queue = rng.integers(len(templates), size=n)
        placement = _place_class(spec, name, [a * size for a in templates.xyr], queue, rng, obstacles, max_failures)
        classes.append((name, templates, size, queue, placement))
        obstacles = placement  # sand goes into the gaps between the coarse bodies
    return _assemble(spec, classes)


def _as_templates(obj: Any) -> BodyTemplates:
    if isinstance(obj, BodyTemplates):
        return obj
    return BodyTemplates(xyr=list(obj.xyr), polar_moment=obj.polar_moment, number=obj.number)


def _place_class(spec, name, shapes, queue, rng, obstacles, max_failures) -> Placement:
    box = spec.box
    try:
        return place_bodies(box, shapes, queue, rng, obstacles=obstacles, max_failures=max_failures)
    except BoxFullError as err:
        raise ValueError(
            f"{name} bodies: {err} (generation solid fraction "
            f"{spec.packed_solid_fraction / spec.loose_factor:.3f}); raise loose_factor "
            f"(now {spec.loose_factor:g}) or lower packed_solid_fraction (now {spec.packed_solid_fraction:g})"
        ) from err
    except ValueError as err:
        raise ValueError(
            f"{name} bodies do not fit in the generation box {box[1]:g} m x {box[3]:g} m ({err}): "
            "enlarge width_m / height_m"
        ) from err


def _assemble(spec: SampleSpec, classes: list) -> Sample:
    """Concatenate the per-class placements into body and atom tables."""
    cols: dict[str, list[np.ndarray]] = {f: [] for f in (*BODY_FIELDS, "atom_type", "atom_x", "atom_y", "atom_radius")}
    for name, templates, size, queue, p in classes:
        n = len(queue)
        d = np.full(n, float(size))
        cols["body_class"].append(np.full(n, name))
        cols["template"].append(queue)
        cols["number"].append(templates.number[queue])
        cols["d_eq"].append(d)
        cols["x"].append(p.x)
        cols["y"].append(p.y)
        cols["angle"].append(p.angle)
        cols["mass"].append(spec.density_kg_m3 * math.pi / 4 * d**2)
        cols["inertia"].append(spec.density_kg_m3 * templates.polar_moment[queue] * d**4)
        cols["n_discs"].append(p.n_discs)
        cols["atom_type"].append(np.full(len(p.disc_x), ATOM_TYPE[name]))
        cols["atom_x"].append(p.disc_x)
        cols["atom_y"].append(p.disc_y)
        cols["atom_radius"].append(p.disc_r)
    empty = {"body_class": np.zeros(0, dtype="<U6")}
    out = {f: np.concatenate(v) if v else empty.get(f, np.zeros(0)) for f, v in cols.items() if f != "body_id"}
    for f in ("template", "number", "n_discs", "atom_type"):
        out[f] = out[f].astype(np.int64)
    b, a = len(out["x"]), len(out["atom_x"])
    body_id = np.arange(1, b + 1, dtype=np.int64)
    return Sample(
        box=spec.box,
        width_m=spec.width_m,
        height_m=spec.height_m,
        body_id=body_id,
        atom_id=np.arange(1, a + 1, dtype=np.int64),
        atom_body=np.repeat(body_id, out["n_discs"]),
        **out,
    )


def write_sample(path: str | os.PathLike, sample: Sample, provenance: Mapping[str, Any] | None = None) -> None:
    """Write ``sample`` to an HDF5 file atomically, in the layout of the module docstring.

    Parameters
    ----------
    path : path-like
        Destination ``.h5`` file.
    sample : Sample
    provenance : mapping, optional
        Config values that made the sample (root attribute ``config``).
    """
    with atomic_h5(path, provenance) as f:
        f.attrs["box"] = np.asarray(sample.box, dtype=np.float64)
        f.attrs["width_m"] = sample.width_m
        f.attrs["height_m"] = sample.height_m
        for group, fields in (("bodies", BODY_FIELDS), ("atoms", ATOM_FIELDS)):
            g = f.create_group(group)
            for name, unit in fields.items():
                data = getattr(sample, name)
                if name == "body_class":
                    data = data.astype("S")
                g.create_dataset(name, data=data).attrs["unit"] = unit


def read_sample(path: str | os.PathLike) -> Sample:
    """Read a sample written by :func:`write_sample`.

    Parameters
    ----------
    path : path-like

    Returns
    -------
    Sample
    """
    with h5py.File(path, "r") as f:
        fields = {name: f["bodies"][name][...] for name in BODY_FIELDS}
        fields.update({name: f["atoms"][name][...] for name in ATOM_FIELDS})
        fields["body_class"] = fields["body_class"].astype(str)
        box = tuple(float(v) for v in f.attrs["box"])
        return Sample(box=box, width_m=float(f.attrs["width_m"]), height_m=float(f.attrs["height_m"]), **fields)
