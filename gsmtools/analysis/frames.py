"""Read the frames of a run file (format: :mod:`gsmtools.dem.runfile`) for analysis.

Errors name the file: a missing file, a run file without frames, or a frame that lacks
its bodies, contacts or wall contacts raise :class:`RunFileError`.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import h5py
import numpy as np

TABLES = {
    "bodies": ("id", "class", "x", "y", "angle", "mass"),
    "contacts": ("body1", "body2", "point", "normal", "fn", "ft"),
    "wall_contacts": ("wall", "body", "point", "force"),
}


class RunFileError(ValueError):
    """A run file that cannot be analysed; the message names the file and what is missing."""


@dataclass(frozen=True, eq=False)
class Frame:
    """One recorded instant of a run (SI units, per metre of thickness).

    Attributes
    ----------
    index : int
        Frame number in the run file.
    axial_strain : float
        Axial strain (Eq. 17) the stage recorded with the frame.
    time : float
        Simulated time, s.
    walls : (4,) ndarray of float
        Wall positions xlo, xhi, ylo, yhi, m.
    bodies, contacts, wall_contacts : dict of str to ndarray
        The frame's tables as :mod:`gsmtools.dem.runfile` documents them (``class`` as str).
    """

    index: int
    axial_strain: float
    time: float
    walls: np.ndarray
    bodies: dict[str, np.ndarray]
    contacts: dict[str, np.ndarray]
    wall_contacts: dict[str, np.ndarray]


@dataclass(frozen=True, eq=False)
class RunFile:
    """A run file's stage, parameters, summary and wall history; frames are read lazily.

    ``history`` holds ``time`` (T,) s, ``axial_strain`` (T,), ``walls`` (T, 4) m and
    ``wall_stress`` (T, 4) Pa (xlo, xhi, ylo, yhi).
    """

    path: str
    stage: str
    params: dict[str, Any]
    summary: dict[str, Any]
    history: dict[str, np.ndarray]
    n_frames: int

    def frames(self) -> Iterator[Frame]:
        """Every frame in order."""
        with _open(self.path) as f:
            for k, name in enumerate(sorted(f["frames"], key=int)):
                yield _read_frame(self.path, f["frames"][name], k)

    def frame(self, k: int) -> Frame:
        """Frame ``k`` (negative counts from the end)."""
        with _open(self.path) as f:
            names = sorted(f["frames"], key=int)  # by number: "10000" follows "9999"
            return _read_frame(self.path, f["frames"][names[k]], k % len(names))


def _open(path: str) -> h5py.File:
    try:
        return h5py.File(path, "r")
    except (FileNotFoundError, OSError) as exc:
        raise RunFileError(f"{path}: cannot open the run file ({exc})") from None


def read_run(path: str | os.PathLike) -> RunFile:
    """Open a run file and check it has what the analysis needs."""
    path = str(path)
    with _open(path) as f:
        missing = [k for k in ("frames", "history") if k not in f]
        if missing:
            raise RunFileError(f"{path}: run file has no {' or '.join(missing)} group (not a finished stage?)")
        n = len(f["frames"])
        if n == 0:
            raise RunFileError(f"{path}: run file holds no frames")
        history = {k: f["history"][k][...] for k in ("time", "axial_strain", "walls", "wall_stress")}
        return RunFile(path=path, stage=str(f.attrs.get("stage", "")), params=json.loads(f.attrs.get("params", "{}")),
                       summary=json.loads(f.attrs.get("summary", "{}")), history=history, n_frames=n)


def _read_frame(path: str, g: h5py.Group, k: int) -> Frame:
    tables = {}
    for name, keys in TABLES.items():
        if name not in g:
            raise RunFileError(f"{path}: frame {g.name} has no {name} table")
        lacking = [key for key in keys if key not in g[name]]
        if lacking:
            raise RunFileError(f"{path}: frame {g.name}/{name} lacks {lacking}")
        tables[name] = {key: g[name][key][...] for key in g[name]}
    tables["bodies"]["class"] = tables["bodies"]["class"].astype(str)
    return Frame(index=k, axial_strain=float(g.attrs["axial_strain"]), time=float(g.attrs["time"]),
                 walls=np.asarray(g.attrs["walls"], dtype=np.float64), **tables)
