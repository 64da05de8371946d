"""Checkpoints of a DEM stage: what one holds, which one may be resumed, and the lock on its folder.

A stage keeps, in its checkpoint folder (``results/runs/{sample}/checkpoints/``):

``{stage}.ckpt.h5``
    The run file's layout (:mod:`gsmtools.dem.runfile`) with ``state/`` (the assembly at the
    checkpoint) instead of ``final_state/``, and the root attributes (all JSON)
    ``identity`` (:func:`identity`: what must not have changed for it to be resumed),
    ``extra`` (figures of the stage's start, e.g. ``height0`` m), ``carried``
    (:meth:`~gsmtools.dem.simulation.Simulation.resume_state`), ``loop`` (the stage loop's
    own state, :func:`~gsmtools.dem.stages.pack`) and ``restart`` (names and SHA-256 of the
    restart files below).
``{stage}.{step}.restart``, ``{stage}.{step}.restart.rigid``
    The LAMMPS restart file of that checkpoint (the discs with their contacts' tangential
    history, the step and the time) and LAMMPS' file of its rigid bodies (none without).
``{stage}.lock``
    Held by the driver running the stage (:class:`StageLock`).
``{stage}.lammps/``
    The stage's LAMMPS input files.

The HDF5 file is written last and atomically and names its restart file, so an interrupted
write leaves the previous checkpoint whole; restart files it does not name are removed
after it. The stage removes its checkpoint and its input files when it finishes.
"""

from __future__ import annotations

import datetime as _dt
import errno
import fcntl
import functools
import hashlib
import json
import os
import socket
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from gsmtools import __version__
from gsmtools.dem.deck import read_templates
from gsmtools.dem.runfile import read_frames, write_frames, write_history
from gsmtools.dem.stages import HISTORY_FIELDS, Recorder, StageParams
from gsmtools.dem.state import ATOM_FIELDS, BODY_FIELDS, AssemblyState, read_state, write_state
from gsmtools.io.h5 import atomic_h5

_IDENTITY_PARTS = {"start": "another start file (its assembly changed: a new sample or packing)",
                   "params": "other stage parameters (a knob of dem changed)",
                   "code": "another version of gsmtools (its DEM code or deck templates changed)"}


def state_digest(state: AssemblyState, body_class: np.ndarray) -> str:
    """Hash of an assembly: every atom and body field, the walls, the time and the body classes."""
    h = hashlib.sha256()
    for table, fields in ((state.atoms, ATOM_FIELDS), (state.bodies, BODY_FIELDS)):
        for name in fields:
            values = np.ascontiguousarray(table[name])
            h.update(f"{name}:{values.dtype.str}:{values.shape}".encode())
            h.update(values.tobytes())
    h.update(np.asarray(state.walls, dtype=np.float64).tobytes())
    h.update(np.float64(state.time).tobytes())
    h.update("\n".join(np.asarray(body_class).astype(str).tolist()).encode())
    return h.hexdigest()[:16]


@functools.lru_cache(maxsize=1)
def code_digest() -> str:
    """Hash of the gsmtools version, the deck templates and the DEM code (``gsmtools/dem``, the
    compiled plugin's source included): a checkpoint made by other code is not resumed."""
    h = hashlib.sha256(__version__.encode())
    for name, text in sorted(read_templates().items()):
        h.update(f"{name}\n{text}".encode())
    dem = Path(__file__).resolve().parent
    for path in sorted([*dem.glob("*.py"), *dem.glob("cxx/*")]):
        h.update(path.relative_to(dem).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def identity(params: StageParams, state: AssemblyState, body_class: np.ndarray) -> dict[str, str]:
    """What a checkpoint is resumed only with: the same start (the assembly the stage started from),
    the same parameters and the same code."""
    return {"start": state_digest(state, body_class), "params": params.digest(), "code": code_digest()}


def file_digest(path: Path) -> str:
    """SHA-256 of a file's contents."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def restart_path(folder: Path, stage: str, step: int) -> Path:
    """Where the restart file of a checkpoint at ``step`` goes."""
    return folder / f"{stage}.{int(step)}.restart"


def _restart_files(folder: Path, stage: str) -> list[Path]:
    return sorted(folder.glob(f"{stage}.*.restart")) + sorted(folder.glob(f"{stage}.*.restart.rigid"))


@dataclass
class Checkpoint:
    """A checkpoint read back: where and how the stage resumes."""

    state: AssemblyState
    recorder: Recorder
    extra: dict
    carried: dict
    loop: dict
    restart_file: Path


def write_checkpoint(path: Path, ident: dict[str, str], recorder: Recorder, state: AssemblyState, extra: dict,
                     carried: dict, loop: dict, restart_file: Path) -> None:
    """Write a checkpoint atomically (rank 0), after its restart file; then remove older restart files."""
    rigid = restart_file.with_name(restart_file.name + ".rigid")
    restart = {"file": restart_file.name, "sha256": file_digest(restart_file)}
    if rigid.exists():
        restart.update(rigid_file=rigid.name, rigid_sha256=file_digest(rigid))
    with atomic_h5(path) as f:
        f.attrs.update(identity=json.dumps(ident, sort_keys=True), extra=json.dumps(extra),
                       carried=json.dumps(carried), loop=json.dumps(loop), restart=json.dumps(restart))
        write_history(f, recorder)
        write_frames(f, recorder)
        write_state(f.create_group("state"), state)
    keep = {restart_file, rigid}
    for old in _restart_files(path.parent, path.name.split(".")[0]):
        if old not in keep:
            old.unlink(missing_ok=True)


def read_checkpoint(path: Path, ident: dict[str, str], body_class: np.ndarray) -> tuple[Checkpoint | None, str]:
    """The checkpoint at ``path`` if it may be resumed, else None and why not (a sentence naming the file)."""
    try:
        with h5py.File(path, "r") as f:
            if "identity" not in f.attrs:
                return None, f"checkpoint {path} was written by an older gsmtools (it records no identity)"
            theirs = json.loads(f.attrs["identity"])
            changed = [why for key, why in _IDENTITY_PARTS.items() if theirs.get(key) != ident[key]]
            if changed:
                return None, f"checkpoint {path} was made from {' and from '.join(changed)}"
            restart = json.loads(f.attrs["restart"])
            history = {k: list(f[f"history/{k}"][...]) for k in HISTORY_FIELDS}
            frames = read_frames(f)
            state = read_state(f["state"])
            extra, carried, loop = (json.loads(f.attrs[k]) for k in ("extra", "carried", "loop"))
    except (OSError, KeyError, ValueError, TypeError) as exc:  # h5py: OSError; a missing member: KeyError
        return None, f"checkpoint {path} is unreadable ({type(exc).__name__}: {exc})"
    for name, digest in ((restart["file"], restart["sha256"]),
                         (restart.get("rigid_file"), restart.get("rigid_sha256"))):
        if name is None:
            continue
        file = path.parent / name
        if not file.exists():
            return None, f"checkpoint {path}: its restart file {file} is missing"
        if file_digest(file) != digest:
            return None, (f"checkpoint {path}: its restart file {file} is damaged "
                          "(its SHA-256 differs from the one recorded)")
    recorder = Recorder(body_class, history, frames, len(frames))
    return Checkpoint(state, recorder, extra, carried, loop, path.parent / restart["file"]), ""


def remove_checkpoint(path: Path) -> None:
    """Remove a stage's checkpoint and its restart files (rank 0)."""
    path.unlink(missing_ok=True)
    for old in _restart_files(path.parent, path.name.split(".")[0]):
        old.unlink(missing_ok=True)


class StageLock:
    """An exclusive lock (``flock``) on ``{stage}.lock`` of a checkpoint folder, held by the driver
    that runs the stage: a second driver on the same folder is refused.

    The kernel releases the lock when the holder's process ends, however it ends (a killed or
    aborted driver leaves the file, unlocked: no stale lock); the file records the holder for
    the refusal's message, and a driver that finishes removes it.
    """

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self._fd: int | None = None

    def acquire(self) -> str | None:
        """Take the lock; None if taken, else the refusal (naming the file and its holder)."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            holder = os.read(fd, 512).decode(errors="replace").strip() or "another process"
            os.close(fd)
            if exc.errno not in (errno.EAGAIN, errno.EACCES, errno.EWOULDBLOCK):
                raise
            return (f"checkpoint folder {self.path.parent} is in use: {self.path} is locked by {holder}; two drivers "
                    f"on one stage would overwrite each other's checkpoints: wait for that one to finish, or stop it")
        now = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
        os.ftruncate(fd, 0)
        os.write(fd, f"pid {os.getpid()} on {socket.gethostname()} since {now}\n".encode())
        self._fd = fd
        return None

    def release(self) -> None:
        """Remove the file and release the lock (a driver that waits for none cannot lock the
        removed file: it opens a new one)."""
        if self._fd is not None:
            self.path.unlink(missing_ok=True)
            os.close(self._fd)  # closing the descriptor releases the lock
            self._fd = None

