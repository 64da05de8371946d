"""HDF5 helpers: atomic files, provenance attributes and ragged arrays.

Every HDF5 file gsmtools writes carries, as root attributes,

``gsmtools_version`` : str
    version of the package that wrote it;
``config`` : str
    JSON of the config values that made it (the section the writer was given);
``created_utc`` : str
    ISO-8601 time stamp.

Ragged collections of contours are stored as one ``points`` array of shape (P, 2) and an
``offsets`` array of shape (N + 1,): item ``i`` is ``points[offsets[i]:offsets[i + 1]]``.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import json
import os
from collections.abc import Iterator, Mapping, Sequence
from typing import Any

import h5py
import numpy as np

from gsmtools import __version__
from gsmtools.io.atomic import atomic_path


@contextlib.contextmanager
def atomic_h5(path: str | os.PathLike, provenance: Mapping[str, Any] | None = None) -> Iterator[h5py.File]:
    """Open a new HDF5 file for writing that appears at ``path`` only if the block succeeds.

    Parameters
    ----------
    path : path-like
        Destination file.
    provenance : mapping, optional
        Config values that made the file; stored as JSON in the ``config`` attribute.
    """
    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w") as f:
            write_provenance(f, provenance or {})
            yield f


def write_provenance(f: h5py.File, provenance: Mapping[str, Any]) -> None:
    """Store version, config JSON and a time stamp as root attributes of ``f``."""
    f.attrs["gsmtools_version"] = __version__
    f.attrs["config"] = json.dumps(provenance, sort_keys=True, default=_json_default)
    f.attrs["created_utc"] = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def read_provenance(f: h5py.File) -> dict[str, Any]:
    """Return the config dictionary stored by :func:`write_provenance`."""
    return json.loads(f.attrs.get("config", "{}"))


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"cannot store {type(obj).__name__} in provenance")


def write_ragged(group: h5py.Group, items: Sequence[np.ndarray], unit: str = "mm") -> None:
    """Write a list of (n_i, 2) arrays as ``points`` (P, 2) and ``offsets`` (N + 1,) datasets."""
    arrays = [np.asarray(a, dtype=np.float64).reshape(-1, 2) for a in items]
    offsets = np.zeros(len(arrays) + 1, dtype=np.int64)
    offsets[1:] = np.cumsum([len(a) for a in arrays])
    points = np.concatenate(arrays) if arrays else np.zeros((0, 2))
    d = group.create_dataset("points", data=points, compression="gzip", shuffle=True)
    d.attrs["unit"] = unit
    d.attrs["shape"] = "(P, 2): x, y"
    group.create_dataset("offsets", data=offsets)


def read_ragged(group: h5py.Group) -> list[np.ndarray]:
    """Inverse of :func:`write_ragged`: a list of (n_i, 2) float64 arrays."""
    points = group["points"][...]
    offsets = group["offsets"][...]
    return [points[offsets[i] : offsets[i + 1]] for i in range(len(offsets) - 1)]
