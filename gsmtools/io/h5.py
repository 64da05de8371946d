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

Readers open files with :func:`open_h5`, which names the file and what it lacks when a file
is empty, cut short or of another kind, instead of h5py's ``KeyError``.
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


@contextlib.contextmanager
def open_h5(path: str | os.PathLike, what: str, members: Sequence[str] = (), attrs: Sequence[str] = (),
            fix: str = "make it again") -> Iterator[h5py.File]:
    """Open an HDF5 file for reading, checking first that it holds what the reader needs.

    Parameters
    ----------
    path : path-like
        The file.
    what : str
        What the file should be, for messages: ``"contours file"``, ``"shape library"``.
    members : sequence of str
        Groups or datasets that must exist, e.g. ``"contours/points"``.
    attrs : sequence of str
        Root attributes that must exist.
    fix : str
        How to make the file again, for messages (e.g. the command that writes it).

    Raises
    ------
    FileNotFoundError
        When the file does not exist.
    ValueError
        Naming the file: not HDF5 (empty, cut short, another format), a missing group,
        dataset or attribute (all of them listed), or data that cannot be read.
    """
    name = os.fspath(path)
    if not os.path.exists(name):
        raise FileNotFoundError(f"{name} does not exist")
    try:
        f = h5py.File(name, "r")
    except OSError as exc:
        raise ValueError(f"{name} is not a readable HDF5 {what} ({exc}): it is empty, cut short (an interrupted copy?) "
                         f"or another kind of file; {fix}") from None
    with f:
        missing = [f"group or dataset '{m}'" for m in members if m not in f]
        missing += [f"attribute '{a}'" for a in attrs if a not in f.attrs]
        if missing:
            raise ValueError(f"{name}: this {what} has no {', '.join(missing)} (a partial file, or another kind of "
                             f"HDF5 file?); {fix}")
        try:
            yield f
        except (KeyError, OSError) as exc:
            raise ValueError(f"{name}: cannot read this {what} ({exc}); {fix}") from None


def write_provenance(f: h5py.File, provenance: Mapping[str, Any]) -> None:
    """Store version, config JSON and a time stamp as root attributes of ``f``."""
    f.attrs["gsmtools_version"] = __version__
    f.attrs["config"] = json.dumps(provenance, sort_keys=True, default=_json_default)
    f.attrs["created_utc"] = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")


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
