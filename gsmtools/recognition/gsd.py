"""Grain-size distribution (GSD) of the recognised grains of each photo.

What field users compare with sieving: per photo, the percentiles D16, D50 and D84 of

- the **b-axis**, taken as the minimum Feret (caliper) diameter of the grain's contour
  (:func:`gsmtools.shapes.indexes.feret_diameters`): the intermediate axis a square-mesh
  sieve passes, as far as a photo of a bed can show it (the grain's c-axis points into
  the picture);
- the **equivalent diameter** sqrt(4 A / pi) of the contour's area A,

in mm, *by number* of grains (numpy's linear interpolation between order statistics),
with the count. Image-based counts differ from sieve masses by a weighting (by number vs
by mass) and by what a photo hides (grains under others, fines below the smallest
size): convert before comparing (e.g. Mair et al. 2023, ESPL, doi:10.1002/esp.5755).

Format (group ``gsd`` of a contours file, :func:`gsmtools.recognition.contours.write_contours`;
M photos, N contours as in ``records``):

``gsd/image`` (M,) str
    the photo (its ``records/source`` without ``#scene=``).
``gsd/count`` (M,) int64
    grains of the photo in the file.
``gsd/b_axis_mm``, ``gsd/d_equiv_mm`` (M, 3) float64, mm
    D16, D50, D84 of each photo (NaN without grains).
``gsd/grain_b_axis_mm``, ``gsd/grain_d_equiv_mm`` (N,) float64, mm
    each contour's b-axis and equivalent diameter, in the order of ``records``.
attributes ``percentiles`` ([16, 50, 84]), ``basis`` (``"number"``), ``b_axis`` and
``d_equiv`` (the definitions above).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass

import h5py
import numpy as np
from matplotlib.figure import Figure

from gsmtools.io.atomic import atomic_path
from gsmtools.shapes.indexes import feret_diameters
from gsmtools.shapes.polygon import resample_batch, signed_area

PERCENTILES = (16, 50, 84)
B_AXIS = "minimum Feret (caliper) diameter of the contour, mm"
D_EQUIV = "equivalent diameter sqrt(4 A / pi) of the contour's area A, mm"
_FERET_POINTS = 256


def grain_measures(contours: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """b-axis (minimum Feret diameter) and equivalent diameter (N,) of closed contours (n, 2) in mm."""
    if not len(contours):
        return np.zeros(0), np.zeros(0)
    area = np.array([abs(signed_area(c)) for c in contours])
    feret_min, _ = feret_diameters(resample_batch(contours, _FERET_POINTS))
    return feret_min, np.sqrt(4 * area / np.pi)


def percentiles(values: np.ndarray) -> np.ndarray:
    """D16, D50, D84 (3,) of sizes by number; NaN when empty."""
    values = np.asarray(values, dtype=np.float64)
    return np.percentile(values, PERCENTILES) if values.size else np.full(len(PERCENTILES), np.nan)


@dataclass(frozen=True)
class GrainSizes:
    """The GSD of a contours file (module docstring: one field per dataset)."""

    image: np.ndarray
    count: np.ndarray
    b_axis_mm: np.ndarray
    d_equiv_mm: np.ndarray
    grain_b_axis_mm: np.ndarray
    grain_d_equiv_mm: np.ndarray

    @classmethod
    def of(cls, contours: Sequence[np.ndarray], image_of: Sequence[str], images: Sequence[str]) -> GrainSizes:
        """From the contours (mm), the photo of each (N,), and the photos in order (M,) (photos without
        grains included)."""
        b, d = grain_measures(contours)
        which = np.asarray(image_of, dtype=str)
        rows = [which == im for im in images]
        return cls(image=np.asarray(images, dtype=str), count=np.array([int(r.sum()) for r in rows], dtype=np.int64),
                   b_axis_mm=np.array([percentiles(b[r]) for r in rows]).reshape(-1, 3),
                   d_equiv_mm=np.array([percentiles(d[r]) for r in rows]).reshape(-1, 3),
                   grain_b_axis_mm=b, grain_d_equiv_mm=d)

    def write(self, group: h5py.Group) -> None:
        """Datasets and attributes of the module docstring into an (empty) HDF5 group."""
        group.attrs["percentiles"] = np.array(PERCENTILES, dtype=np.int64)
        group.attrs["basis"] = "number"
        group.attrs["b_axis"] = B_AXIS
        group.attrs["d_equiv"] = D_EQUIV
        group.create_dataset("image", data=self.image.astype(object), dtype=h5py.string_dtype())
        group.create_dataset("count", data=self.count)
        for name in ("b_axis_mm", "d_equiv_mm", "grain_b_axis_mm", "grain_d_equiv_mm"):
            group.create_dataset(name, data=getattr(self, name)).attrs["unit"] = "mm"

    @classmethod
    def read(cls, path: str | os.PathLike) -> GrainSizes:
        """The ``gsd`` group of a contours file."""
        with h5py.File(path, "r") as f:
            if "gsd" not in f:
                raise ValueError(f"{os.fspath(path)} has no grain-size distribution (group gsd); it was written "
                                 "before gsm recognise wrote one, or from synthetic scenes")
            g = f["gsd"]
            return cls(image=np.asarray(g["image"].asstr()[...], dtype=str), count=g["count"][...],
                       **{k: g[k][...] for k in ("b_axis_mm", "d_equiv_mm", "grain_b_axis_mm", "grain_d_equiv_mm")})


def gsd_figure(sizes: GrainSizes, image_of: Sequence[str], out_png: str | os.PathLike, title: str = "") -> None:
    """Cumulative distributions (percent finer by number) of b-axis and equivalent diameter, one curve
    per photo with D16/D50/D84 marked and listed; saved atomically as PNG.

    ``image_of`` (N,) is the photo of each grain, as given to :meth:`GrainSizes.of`.
    """
    which = np.asarray(image_of, dtype=str)
    fig = Figure(figsize=(10, 4.2), dpi=110, layout="constrained")
    axes = fig.subplots(1, 2, sharey=True)
    for ax, grain, pct, label in ((axes[0], sizes.grain_b_axis_mm, sizes.b_axis_mm, "b-axis (minimum Feret), mm"),
                                  (axes[1], sizes.grain_d_equiv_mm, sizes.d_equiv_mm, "equivalent diameter, mm")):
        for k, im in enumerate(sizes.image):
            values = np.sort(grain[which == im])
            if not values.size:
                continue
            finer = 100 * np.arange(1, values.size + 1) / values.size
            name = os.path.basename(str(im))
            line, = ax.step(values, finer, where="post",
                            label=f"{name}: n={values.size}, D16/50/84 = {pct[k, 0]:.1f}/{pct[k, 1]:.1f}/"
                                  f"{pct[k, 2]:.1f} mm")
            ax.plot(pct[k], PERCENTILES, "o", color=line.get_color(), ms=4)
        ax.set_xscale("log")
        ax.set_xlabel(label)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7, loc="lower right")
    axes[0].set_ylabel("percent finer by number")
    axes[0].set_ylim(0, 100)
    fig.suptitle(title or "grain-size distribution of the recognised grains", fontsize=10)
    with atomic_path(out_png) as tmp:
        fig.savefig(tmp)
