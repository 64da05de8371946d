"""Run files: one HDF5 file per DEM stage, and the checkpoint it resumes from.

Layout of a run file (SI units; 2D quantities per metre of thickness):

``history/`` (T rows, one per servo interval)
    ``time`` (T,) s; ``step`` (T,); ``axial_strain`` (T,); ``walls`` (T, 4) m, wall
    positions (xlo, xhi, ylo, yhi); ``wall_force`` (T, 4) N/m, force each wall pushes into
    the sample; ``wall_stress`` (T, 4) Pa; ``wall_contacts`` (T, 4); ``max_speed`` (T,) m/s.
``frames/NNNN/`` (one per output strain; attrs ``axial_strain``, ``time`` s, ``walls`` m)
    ``bodies/``: ``id``, ``class`` ("coarse" / "sand"), ``x``, ``y`` m (centre of mass),
    ``angle`` rad (rigid bodies; 0 for a lone disc, whose rotation LAMMPS does not track
    and which does not change its shape), ``vx``, ``vy`` m/s, ``omega`` rad/s, ``mass`` kg/m.
    ``contacts/``: disc-disc contacts, ``atom1``, ``atom2``, ``body1``, ``body2``, ``point``
    (C, 2) m, ``normal`` (C, 2) unit vector from atom 2 to atom 1, ``fn`` (C,) N/m normal
    force (compression positive), ``ft`` (C, 2) N/m tangential force on atom 1, ``overlap``
    (C,) m, ``sliding`` (C,) bool (|ft| at the Coulomb limit mu fn).
    ``wall_contacts/``: ``wall`` (0 xlo, 1 xhi, 2 ylo, 3 yhi), ``atom``, ``body``, ``point``
    (W, 2) m, ``force`` (W, 2) N/m on the disc.
``final_state/``: the :class:`~gsmtools.dem.state.AssemblyState` at the end (the next
stage starts from it).
Root attributes: ``stage``, ``params`` (JSON), ``summary`` (JSON of the reported figures),
plus the provenance of :func:`gsmtools.io.h5.atomic_h5`.

A checkpoint has the same layout with ``state/`` (where to resume) instead of
``final_state/`` (:mod:`gsmtools.dem.checkpoint`).
"""

from __future__ import annotations

import json
import os
from typing import Any

import h5py
import numpy as np

from gsmtools.dem.stages import FRAME_TABLES, HISTORY_FIELDS, Recorder
from gsmtools.dem.state import AssemblyState, read_state, write_state
from gsmtools.io.h5 import atomic_h5

_UNITS = {"time": "s", "step": "1", "axial_strain": "1", "walls": "m", "wall_force": "N/m", "wall_stress": "Pa",
          "wall_contacts": "1", "max_speed": "m/s"}


def write_frames(f: h5py.File, recorder: Recorder) -> None:
    for k, frame in enumerate(recorder.frames):
        g = f.create_group(f"frames/{k:04d}")
        g.attrs.update(axial_strain=frame["strain"], time=frame["time"], walls=frame["walls"])
        for group in FRAME_TABLES:
            sub = g.create_group(group)
            for key, values in frame[group].items():
                values = np.asarray(values)
                if values.dtype.kind in "US":
                    sub.create_dataset(key, data=values.astype("S"))
                else:
                    sub.create_dataset(key, data=values, compression="gzip", shuffle=True)


def write_history(f: h5py.File, recorder: Recorder) -> None:
    for key in HISTORY_FIELDS:
        d = f.create_dataset(f"history/{key}", data=np.array(recorder.history[key], dtype=np.float64))
        d.attrs["unit"] = _UNITS[key]


def write_run(path: str | os.PathLike, stage: str, params_json: str, recorder: Recorder, final: AssemblyState,
              body_class: np.ndarray, summary: dict[str, Any], provenance: dict[str, Any]) -> None:
    """Write the run file of a finished stage atomically."""
    with atomic_h5(path, provenance) as f:
        f.attrs.update(stage=stage, params=params_json, summary=json.dumps(summary, sort_keys=True))
        write_history(f, recorder)
        write_frames(f, recorder)
        write_state(f.create_group("final_state"), final)
        f.create_dataset("body_class", data=np.asarray(body_class).astype("S"))


def read_frames(f: h5py.File) -> list[dict[str, Any]]:
    """The frames of a run file or checkpoint, as :class:`~gsmtools.dem.stages.Recorder` holds them."""
    return [_read_frame(f[f"frames/{k}"]) for k in sorted(f["frames"], key=int)] if "frames" in f else []


def _read_frame(g: h5py.Group) -> dict[str, Any]:
    """A frame as :class:`~gsmtools.dem.stages.Recorder` holds it."""
    frame = {name: {k: g[name][k][...] for k in g[name]} for name in FRAME_TABLES}
    frame["bodies"]["class"] = frame["bodies"]["class"].astype(str)
    frame.update(strain=float(g.attrs["axial_strain"]), time=float(g.attrs["time"]), walls=g.attrs["walls"][...])
    return frame


def read_final_state(path: str | os.PathLike) -> tuple[AssemblyState, np.ndarray]:
    """Final state of a finished stage and the class of each body."""
    with h5py.File(path, "r") as f:
        return read_state(f["final_state"]), f["body_class"][...].astype(str)
